"""The 3D view in a real browser with software WebGL (SwiftShader): the camera modes switched from
the pilot's page and from the viser panel, and the chase camera's framing and the drawn attitude
judged from the camera the browser itself reports (its field of view, aspect and pose)."""

from __future__ import annotations

import math
import time

from tests.browser.browser_support import SCREENSHOTS, free_port
from tools.scene3d_shots import wait_client

from cockpit.pacing import LatestSlot
import numpy as np

from cockpit.scene3d import Scene3D, chase_camera, drawn_aero_angles_deg, matrix_of, pose_of, project_to_view
from sim_core import variables as C
from tests.cockpit.test_scene3d import flight_row


def _until(pred, timeout=30.0, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = pred()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"{what}: not reached in {timeout} s")


def _poll(pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.1)
    return False


def test_view_modes_from_the_page_and_from_the_viser_panel(gl_browser, server, instructor):
    ctx = gl_browser.new_context(viewport={"width": 1440, "height": 900})
    errors = []
    try:
        page = ctx.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server.base + "/")
        page.wait_for_function("window.trfcs && window.trfcs.client && window.trfcs.client.state === 'open'",
                               timeout=20000)
        select = page.locator("[data-view-mode]")
        panel = page.frame_locator('[data-view="viser"]').get_by_label("view", exact=True)
        try:  # the viser page inside the 3D panel has built its GUI (software WebGL: slow to start)
            panel.wait_for(timeout=150000)
        except Exception:
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(SCREENSHOTS / "scene3d_panel_timeout.png"))
            raise
        # from the page: the server's view, and the viser panel's dropdown, follow the choice
        for view in ("cockpit", "orbit", "globe", "chase"):
            select.select_option(view)
            _until(lambda: server.status()["scene3d"]["view"] == view, what=f"server view {view}")
            _until(lambda: panel.input_value() == view, what=f"viser panel shows {view}")
        # from the viser panel (a click on its dropdown): the server and the page's choice follow
        for view in ("globe", "cockpit", "orbit", "chase"):
            panel.click()
            page.frame_locator('[data-view="viser"]').get_by_role("option", name=view, exact=True).click()
            _until(lambda: server.status()["scene3d"]["view"] == view, what=f"server view {view} from the panel")
            _until(lambda: select.input_value() == view, what=f"page shows {view}")
        # an observer's page cannot change everyone's view: the server refuses it, nothing changes
        obs = ctx.new_page()
        obs.goto(server.base + "/?view3d=off")
        obs.wait_for_function("window.trfcs.client && window.trfcs.client.hello", timeout=20000)
        assert obs.evaluate("window.trfcs.client.hello.role") == "observer"
        obs.locator("[data-view-mode]").select_option("globe")
        time.sleep(1.5)
        assert server.status()["scene3d"]["view"] == "chase"
    finally:
        ctx.close()
        server.wait_no_pilot()
    assert not errors, errors


def test_chase_view_frames_the_glider_in_the_browsers_own_camera(gl_browser):
    slot = LatestSlot()
    scene = Scene3D(slot, port=free_port()).start()
    assert scene.error is None, scene.error
    page = gl_browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        row0 = flight_row(40.0, 0.0, 0.0, -1.0, 10.0)
        slot.put({"seq": 0, "row": row0, "t_s": 0.0})
        page.goto(scene.url())
        client = wait_client(scene)
        reports = []  # the cameras the browser reports (viser calls this for its messages only)
        # its orientation: viser's wxyz is OpenCV's (look along +z, up along -y)
        client.camera.on_update(lambda cam: reports.append(
            (time.time(), cam.position.copy(), matrix_of(cam.wxyz), cam.fov, cam.aspect)))
        # attitudes of an entry: high alpha wings level, banked, sideslipping, low alpha banked the other way
        for seq, (alpha, beta, bank) in enumerate([(40.0, 0.0, 0.0), (35.0, 2.0, 45.0), (58.0, -3.0, -30.0),
                                                   (18.0, 1.0, -60.0)], start=1):
            row = flight_row(alpha, beta, bank, -1.0, 10.0 + seq, lat=2.0 * seq, lon=-150.0 + 3.0 * seq, t_s=seq)
            t_put = time.time()
            slot.put({"seq": seq, "row": row, "t_s": float(seq)})
            _until(lambda: scene.last_row is not None and scene.last_row[C.CH_T_S] == seq, what="the scene's update")

            def arrived():  # the browser's newest report, once it has come to the chase pose
                fresh = [r for r in reports if r[0] > t_put]
                if not fresh:
                    return None
                _, pos, rot, fov, aspect = fresh[-1]
                pose = pose_of(row)
                pose["pos"] = pose["pos"] - scene.anchor  # the viewer's coordinates: from the scene's origin
                want = chase_camera(pose, scene._outline_km, fov, aspect)
                ahead = np.asarray(want["look_at"]) - want["position"]
                there = (math.dist(pos, want["position"]) < 5e-4  # 0.5 m (a pixel of height changes it 8 cm)
                         and float(rot[:, 2] @ ahead) / np.linalg.norm(ahead) > math.cos(math.radians(0.05)))
                return fresh[-1] if there else None

            # the browser reports its camera when it changes size or is turned, not after every move
            # the server makes: nudge its height by a pixel now and then (and feed the frame again, as
            # the live feed does 30 times a second) until a report shows it at the chase pose
            got, deadline, k = None, time.monotonic() + 90, 0
            while got is None and time.monotonic() < deadline:
                got = _until(arrived, timeout=4, what="") if _poll(arrived, 4.0) else None
                if got is None:
                    k += 1
                    page.set_viewport_size({"width": 1280, "height": 800 + k % 2})
                    slot.put({"seq": 100 * seq + k, "row": row, "t_s": float(seq)})
            assert got is not None, f"the browser's camera never reported the chase pose ({len(reports)} reports)"
            _, pos, rot, fov, aspect = got
            look, up = pos + rot[:, 2], -rot[:, 1]
            # the glider where the scene draws it, seen through that camera
            ndc = project_to_view(scene.drawn_glider_points(), pos, look, up, fov, aspect)
            width = float(np.ptp(ndc[:, 0]) / 2)
            assert width >= 0.25 and np.abs(ndc).max() < 1.0, (alpha, beta, bank, width, aspect)
            a, b, m = drawn_aero_angles_deg(scene.vehicle.wxyz, row[C.CH_LAT_DEG], row[C.CH_LON_DEG],
                                            row[C.CH_GAMMA_DEG], row[C.CH_SIGMA_DEG])
            assert abs(a - alpha) < 0.1 and abs(b - beta) < 0.1 and abs(m - bank) < 0.1, (a, b, m)
            print(f"\nalpha {alpha:+.0f} beta {beta:+.0f} bank {bank:+.0f}: glider spans {width:.2f} of the width "
                  f"(aspect {aspect:.2f}, fov {math.degrees(fov):.0f} deg); drawn {a:.3f} {b:.3f} {m:.3f}")
        assert scene.error is None, scene.error
        time.sleep(2.0)  # software WebGL renders a frame or two a second
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SCREENSHOTS / "scene3d_chase_banked.png"))
    finally:
        page.close()
        scene.stop()
