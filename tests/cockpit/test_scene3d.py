"""The 3D view: the glider's drawn pose against the telemetry, its control surfaces, jets and glow,
the chase camera's framing, the view3d message, and the viser scene running beside the pacing loop
at >= 20 Hz without disturbing it; a busy viser port leaves the server running."""

import asyncio
import itertools
import math
import socket
import time

import httpx
import numpy as np
import pytest

from cockpit import protocol as P
from cockpit.glider3d import load_glider
from cockpit.pacing import LatestSlot
from cockpit.scene3d import (FT_KM, R_KM, VIEWS, Scene3D, chase_camera, drawn_aero_angles_deg, matrix_of, pose_of,
                             project_to_view)
from sim_core import variables as C
from sim_core.analog.attitude import dcm_from_aero_angles, euler_from_dcm
from sim_core.vehicle import load_vehicle
from tests.cockpit.helpers import TOKEN, Client, ServerProcess, free_port, press, run, wait_mode


def _row(**kw):
    row = np.zeros(C.N_CHANNELS)
    for k, v in kw.items():
        row[C.CHANNEL_NAMES.index(k)] = v
    return row


def flight_row(alpha, beta, bank, gamma, sigma, lat=5.0, lon=-120.0, h_ft=240000.0, **kw):
    """A telemetry row whose Euler angles are those of the aerodynamic angles given (the analog
    section reads both off one attitude, so a consistent row has them agree)."""
    c = np.empty((3, 3))
    dcm_from_aero_angles(*(math.radians(x) for x in (alpha, beta, bank, gamma, sigma)), c)
    theta, phi, psi = (math.degrees(x) for x in euler_from_dcm(c))
    return _row(lat_deg=lat, lon_deg=lon, h_ft=h_ft, alpha_deg=alpha, beta_deg=beta, bank_deg=bank, gamma_deg=gamma,
                sigma_deg=sigma, theta_deg=theta, phi_deg=phi, psi_deg=psi, **kw)


ATTITUDES = [(a, b, m, g, s) for a, b, m, g, s in itertools.product((15.0, 38.0, 58.0), (-4.0, 0.0, 3.0),
                                                                    (-60.0, 0.0, 25.0), (-1.5, 0.4), (14.0, 100.0))]


def test_pose_nose_points_along_heading():
    # level, wings level, body heading north (psi = 0) at the equator, lon 0: the nose (body x)
    # points to +z (north) in the Earth-fixed scene, the fin (body -z) up (+x); to scale (1 km units)
    pose = pose_of(_row(lat_deg=0.0, lon_deg=0.0, h_ft=0.0, theta_deg=0.0, phi_deg=0.0, psi_deg=0.0, gamma_deg=0.0,
                        sigma_deg=90.0))
    rot = matrix_of(pose["wxyz"])
    assert np.allclose(rot @ [1, 0, 0], [0, 0, 1], atol=1e-9)
    assert np.allclose(rot @ [0, 0, -1], [1, 0, 0], atol=1e-9)
    assert np.allclose(pose["vel"], [0, 0, 1], atol=1e-9) and np.allclose(pose["up"], [1, 0, 0])
    assert math.isclose(np.linalg.norm(pose["pos"]), 6378.137, rel_tol=1e-9)
    # the true altitude in the close modes, five times on the globe
    up = pose_of(_row(h_ft=100000.0))["pos"][0] - R_KM
    assert math.isclose(up, 100000.0 * FT_KM, rel_tol=1e-9)
    assert math.isclose(pose_of(_row(h_ft=100000.0), 5.0)["pos"][0] - R_KM, 5 * up, rel_tol=1e-9)


@pytest.mark.parametrize("alpha,beta,bank,gamma,sigma", ATTITUDES)
def test_drawn_attitude_reads_back_the_telemetry(alpha, beta, bank, gamma, sigma):
    # the scene's body frame, read back with the attitude kernel, gives the telemetry's angles
    # (to 0.1 deg as the issue asks; the path is exact, so 1e-6 deg is what it achieves)
    row = flight_row(alpha, beta, bank, gamma, sigma)
    pose = pose_of(row)
    a, b, m = drawn_aero_angles_deg(pose["wxyz"], row[C.CH_LAT_DEG], row[C.CH_LON_DEG], gamma, sigma)
    assert abs(a - alpha) < 1e-6 and abs(b - beta) < 1e-6 and abs(m - bank) < 1e-6, (a, b, m)
    # and independently of that kernel: the angle between the drawn nose and the drawn velocity
    # is arccos(cos alpha cos beta), and the drawn body y axis is sin(beta) along the velocity
    nose = matrix_of(pose["wxyz"])[:, 0]
    y = matrix_of(pose["wxyz"])[:, 1]
    assert abs(math.degrees(math.acos(np.clip(nose @ pose["vel"], -1, 1)))
               - math.degrees(math.acos(math.cos(math.radians(alpha)) * math.cos(math.radians(beta))))) < 1e-6
    assert abs(y @ pose["vel"] - math.sin(math.radians(beta))) < 1e-9


def test_glider_to_scale_from_the_vehicle_file():
    m = load_glider()
    v = m.body.vertices_ft
    assert math.isclose(v[:, 1].max() - v[:, 1].min(), load_vehicle("trfcs_glider").b_ft, rel_tol=1e-9)
    assert m.span_ft == 78.0 and 120.0 < m.length_ft < 130.0  # the orbiter: 78 ft span, 122 ft + body flap
    for part in (m.body, m.elevon_left, m.elevon_right, m.rudder, m.belly, *m.jets):
        assert part.faces.max() < len(part.vertices_ft) and len(part.faces) > 0


def test_the_page_outline_is_the_vehicle_files():
    # the oscilloscope (web/js/oscilloscope.js) draws the same planform: a drift would show two gliders
    import re
    import tomllib
    from pathlib import Path

    js = (Path(__file__).resolve().parents[2] / "web" / "js" / "oscilloscope.js").read_text()
    text = re.search(r"const half = \[(.*?)\];", js, re.S).group(1)
    half_js = [[float(a), float(b)] for a, b in re.findall(r"\[\s*(-?[\d.]+),\s*(-?[\d.]+)\]", text)]
    doc = tomllib.loads((Path(__file__).resolve().parents[2] / "assets" / "vehicles" / "trfcs_glider.toml").read_text())
    assert half_js == [[float(a), float(b)] for a, b in doc["outline"]["planform_half_ft"]]


@pytest.mark.parametrize("aspect", [1.0, 4 / 3, 16 / 9])
def test_chase_camera_frames_the_glider(aspect):
    # the chase camera's own geometry (the browser test checks it with the browser's camera). The
    # whole glider stays in view, so in a view wider than 16:9 a steeply banked glider (its span
    # standing up) can span less than a quarter of the width
    m = load_glider()
    fov = math.radians(50.0)
    pts_body = m.points_ft() * FT_KM
    for alpha, beta, bank, gamma, sigma in ATTITUDES:
        pose = pose_of(flight_row(alpha, beta, bank, gamma, sigma))
        cam = chase_camera(pose, pts_body, fov, aspect)
        ndc = project_to_view(pose["pos"] + pts_body @ pose["rot"].T, cam["position"], cam["look_at"], cam["up"], fov,
                              aspect)
        width = (ndc[:, 0].max() - ndc[:, 0].min()) / 2
        assert 0.25 <= width and np.abs(ndc).max() < 1.0, (alpha, beta, bank, width)  # big, and all in view
        # the camera is behind (against the velocity) and above the vehicle
        off = cam["position"] - pose["pos"]
        assert off @ pose["vel"] < 0 and off @ pose["up"] > 0


@pytest.fixture
def scene():
    slot = LatestSlot()
    sc = Scene3D(slot, port=free_port()).start()
    assert sc.error is None, sc.error
    yield sc, slot
    sc.stop()


def _settle(sc, slot, row, seq):
    n = sc.updates
    slot.put({"seq": seq, "row": row, "t_s": float(row[C.CH_T_S])})
    deadline = time.monotonic() + 20
    while sc.updates <= n and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.1)
    assert sc.updates > n and sc.error is None, sc.error


def test_scene_surfaces_jets_glow_follow_the_telemetry(scene):
    sc, slot = scene
    m = sc.model
    # a trailing-edge corner of each: the elevons' tips, the rudder's root
    te = {"elevon_left": m.elevon_left.vertices_ft[2], "elevon_right": m.elevon_right.vertices_ft[2],
          "rudder": m.rudder.vertices_ft[4]}

    def trailing_edge(name):  # in body axes, where the scene draws it
        part = getattr(m, name)
        return np.asarray(part.origin_ft) + matrix_of(sc.surfaces[name].wxyz) @ te[name]

    rest = {name: trailing_edge(name) for name in te}
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, delta_e_deg=10.0, Ts_R=900.0), 1)
    assert trailing_edge("elevon_left")[2] > rest["elevon_left"][2] + 1.0  # TE down
    assert trailing_edge("elevon_right")[2] > rest["elevon_right"][2] + 1.0
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, delta_a_deg=8.0, delta_r_deg=10.0, jets=0b100101, Ts_R=3400.0), 2)
    assert trailing_edge("elevon_left")[2] > rest["elevon_left"][2] + 0.5  # delta_a > 0: left down,
    assert trailing_edge("elevon_right")[2] < rest["elevon_right"][2] - 0.5  # right up
    assert trailing_edge("rudder")[1] < rest["rudder"][1] - 1.0  # delta_r > 0: trailing edge left
    angle = math.degrees(2 * math.acos(min(1.0, abs(sc.surfaces["rudder"].wxyz[0]))))
    assert abs(angle - 10.0) < 1e-6
    assert [p.visible for p in sc.plumes] == [True, False, True, False, False, True]  # jets 1, 3, 6
    assert sc.glow.visible and sc.glow.opacity > 0.5
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, Ts_R=800.0), 3)
    assert not sc.glow.visible and not any(p.visible for p in sc.plumes)
    # the drawn body frame is the telemetry's (the handle's own quaternion)
    row = flight_row(42.0, 2.0, -35.0, -0.8, 60.0, lat=20.0, lon=80.0)
    _settle(sc, slot, row, 4)
    a, b, mu = drawn_aero_angles_deg(sc.vehicle.wxyz, 20.0, 80.0, -0.8, 60.0)
    assert abs(a - 42.0) < 0.1 and abs(b - 2.0) < 0.1 and abs(mu + 35.0) < 0.1
    assert np.allclose(sc.vehicle.position, pose_of(row)["pos"])


def test_views_switch_and_bad_names_refused(scene):
    sc, slot = scene
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, h_ft=200000.0), 1)
    for view in VIEWS:
        sc.set_view(view)
        assert sc.view == view and sc._view_dd.value == view  # the panel's dropdown follows
    sc._view_dd.value = "cockpit"  # the panel's dropdown, as a click sets it
    assert sc.view == "cockpit" and sc.status()["view"] == "cockpit"
    with pytest.raises(ValueError):
        sc.set_view("top")
    assert sc.view == "cockpit"
    sc.set_track_channel("qbar_psf")
    assert sc.track_channel == "qbar_psf" and sc._track_dd.value == "qbar_psf"
    with pytest.raises(ValueError):
        sc.set_track_channel("mode")
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, h_ft=200000.0, t_s=1.0), 2)
    assert sc.status()["altitude_exaggeration"] == 1.0
    sc.set_view("globe")
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10, h_ft=200000.0, t_s=2.0), 3)
    assert sc.status()["altitude_exaggeration"] == 5.0 and sc.marker.visible and not sc.vehicle.visible
    assert math.isclose(np.linalg.norm(sc.marker.position) - R_KM, 5 * 200000.0 * FT_KM, rel_tol=1e-6)


def test_view3d_message_validated():
    assert P.parse_client_message('{"type": "view3d", "view": "orbit"}').view == "orbit"
    assert P.parse_client_message('{"type": "view3d", "track_channel": "qbar_psf"}').track_channel == "qbar_psf"
    for bad in ('{"type": "view3d"}', '{"type": "view3d", "view": "top"}', '{"type": "view3d", "view": 1}',
                '{"type": "view3d", "track_channel": "mode"}', '{"type": "view3d", "view": "chase", "zoom": 2}'):
        with pytest.raises(P.ProtocolError):
            P.parse_client_message(bad)


def test_scene_runs_at_20hz_beside_the_pacer_and_view3d_switches(tmp_path):
    vport = free_port()
    srv = ServerProcess(tmp_path / "runs", viser_port=vport)
    try:
        assert httpx.get(f"http://127.0.0.1:{vport}/", timeout=5).status_code == 200

        async def go():
            c = await Client.connect(srv.url("instructor", TOKEN))
            assert c.hello["viser_url"] == f"http://127.0.0.1:{vport}/"
            assert c.hello["scene3d"]["view"] == "chase"
            assert (await c.request({"type": "time_scale", "value": 20}))["type"] == "ack"
            await press(c, "OP")
            await wait_mode(c, "OP")
            s0 = (await c.request({"type": "debug", "action": "stats"}))["result"]
            views = []
            for view in ("cockpit", "orbit", "globe", "chase"):
                r = await c.request({"type": "view3d", "view": view})
                views.append((r["type"], r.get("result", {}).get("view")))
                await asyncio.sleep(0.75)
            bad = await c.request({"type": "view3d", "view": "top"})
            obs = await Client.connect(srv.url("observer"))
            refused = await obs.request({"type": "view3d", "view": "globe"})
            await obs.close()
            s1 = (await c.request({"type": "debug", "action": "stats"}))["result"]
            await asyncio.sleep(0.2)
            st = srv.status()
            await c.close()
            return s0, s1, st, views, bad, refused

        s0, s1, st, views, bad, refused = run(go())
    finally:
        srv.stop()
    assert views == [("ack", "cockpit"), ("ack", "orbit"), ("ack", "globe"), ("ack", "chase")]
    assert bad["type"] == "error" and refused["type"] == "error"
    scene = st["scene3d"]
    assert scene["running"] and scene["error"] is None and scene["view"] == "chase"
    assert scene["rate_hz"] >= 20.0, scene
    print(f"\nscene3d {scene['rate_hz']:.1f} Hz, update p50 {scene['update_p50_ms']:.2f} ms, max "
          f"{scene['update_max_ms']:.1f} ms; pacer overruns {s1['overruns'] - s0['overruns']} in 3 s, "
          f"p99 {s1['p99_ms']:.2f} ms")


def test_busy_viser_port_server_still_runs(tmp_path):
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    port = busy.getsockname()[1]
    try:
        srv = ServerProcess(tmp_path / "runs", viser_port=port)
        try:
            st = srv.status()
            scene = st["scene3d"]
            # viser moves to the next free port, or the server runs without the view: either way it says so
            assert (scene["running"] and scene["port"] != port and scene["note"]) or scene["error"]
            assert httpx.get(srv.base + "/").status_code == 200
        finally:
            srv.stop()
    finally:
        busy.close()


@pytest.mark.parametrize("alpha", [15.0, 40.0, 58.0])
def test_cockpit_view_looks_along_the_body_and_keeps_the_horizon(alpha):
    from cockpit.scene3d import cockpit_camera, cockpit_fov_rad

    row = flight_row(alpha, 0.0, 20.0, -1.0, 30.0, h_ft=250000.0)
    pose = pose_of(row)
    cam = cockpit_camera(pose, (63.0, 0.0, -1.0))
    look = cam["look_at"] - cam["position"]
    assert np.allclose(look / np.linalg.norm(look), pose["rot"][:, 0], atol=1e-12)  # along body x
    # the horizon straight ahead (the tangent point along the heading) is inside the view
    up = cam["position"] / np.linalg.norm(cam["position"])  # the eye's own vertical
    fwd = pose["vel"] - (pose["vel"] @ up) * up
    fwd /= np.linalg.norm(fwd)
    r = np.linalg.norm(cam["position"])
    dip = math.acos(R_KM / r)
    point = cam["position"] + math.sqrt(r * r - R_KM * R_KM) * (math.cos(dip) * fwd - math.sin(dip) * up)
    assert math.isclose(np.linalg.norm(point), R_KM, rel_tol=1e-9)  # on the Earth's surface
    fov = cockpit_fov_rad(row)
    ndc = project_to_view(point[None, :], cam["position"], cam["look_at"], cam["up"], fov, 1.6)[0]
    assert np.abs(ndc).max() < 1.0, (alpha, math.degrees(fov), ndc)


def test_footprint_and_target_drawn_on_the_surface(scene):
    sc, slot = scene
    sc.set_target(12.0, -80.0)
    sc.set_footprint({"type": "footprint", "points": [{"lat_deg": 10.0 + k, "lon_deg": -85.0 + k} for k in range(5)]
                      + [{"lat_deg": None, "lon_deg": None}, {"lat_deg": float("nan"), "lon_deg": 1.0}],
                      "current": {"lat_deg": 12.5, "lon_deg": -81.0}})
    assert len(sc._footprint[0]) == 5 and sc._footprint[1] == (12.5, -81.0)  # unreachable points left out
    _settle(sc, slot, flight_row(35, 0, 0, -1, 10), 1)
    nodes = sc.server.scene._handle_from_node_name
    for name in ("/world/footprint", "/world/footprint_current", "/world/target"):
        assert name in nodes, name
    dot = nodes["/world/footprint_current"]
    assert math.isclose(np.linalg.norm(np.asarray(dot.position)) - R_KM, 3000.0 * FT_KM, rel_tol=1e-6)
