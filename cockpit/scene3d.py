"""The 3D vehicle view: a viser scene on its own port, fed from the core's latest frame.

Scene axes are Earth-fixed (x to the Greenwich meridian on the equator, z to the north pole),
1 unit = 1 km; the Earth is a sphere of the WGS-84 equatorial radius. Four camera modes (``VIEWS``),
chosen from the viser panel's ``view`` dropdown or from the cockpit pages (the ``view3d`` message,
``set_view``); one mode for every viewer, because the scene itself depends on it:

- ``chase`` (default): behind the vehicle along its relative velocity, ``CHASE_ELEVATION_DEG``
  above it and ``CHASE_AZIMUTH_DEG`` to its left, at the distance where the glider's span fills ``CHASE_SPAN_FRACTION`` of the view's
  width (from each viewer's own field of view and aspect), the camera's up the local vertical,
  so alpha, bank and sideslip read against the horizon;
- ``cockpit``: at the nose, looking along the body x axis (up = body -z), wide field of view,
  with the velocity-vector marker;
- ``orbit``: the mouse turns the camera about the vehicle, which it follows;
- ``globe``: the whole Earth, the flown track and the target (altitude drawn ``ALT_EXAGGERATION``
  times, so the skips show against a 6,000 nmi track).

In the three close modes everything is to scale and at the true altitude: the glider of its
vehicle file (cockpit/glider3d.py) with its elevons and rudder deflected as the telemetry says,
the reaction jets' plumes lit while they fire, and a glow on the windward belly scaled by Ts; the
Earth is a fine spherical cap around the point below the vehicle (no facet shows at the limb),
rebuilt as the vehicle moves. The track is a ribbon coloured by a channel picked in the panel
(``track colour``, Ts_R by default, over the dictionary's display range); the target and the
predictor's footprint (``set_footprint``) sit on the surface.

Rotations come from sim_core's attitude kernels (body -> NED direction cosines from the Euler
angles, the velocity direction in NED, matrices to quaternions; ``aero_angles`` reads the drawn
attitude back in the tests) and viser.transforms (the hinge rotations, quaternions to matrices).
The Earth-fixed nodes hang from ``/world``, placed at minus ``anchor``: in the close modes the
scene's origin is the vehicle, so the cameras' coordinates stay small (viser drops a camera move
smaller than 1e-5 of its coordinates, 64 m at the Earth's radius). The view runs in its own thread at ``rate_hz`` (30 by default), pulling the newest
frame from the latest-wins slot: it never blocks the core. If viser cannot start, the server runs
without it and says so (``error``); viser moves to the next free port when the asked one is busy,
and ``status()`` says which.
"""

from __future__ import annotations

import math
import threading
from collections import deque

import numpy as np

from cockpit.glider3d import load_glider
from cockpit.pacing import wall_clock
from cockpit.protocol import TRACK_CHANNELS, VIEWS  # the wire's names are the scene's
from sim_core import variables as C
from sim_core.analog.attitude import aero_angles, dcm_from_euler, quaternion_from_dcm, velocity_direction_ned
from sim_core.digital.earth import WGS84_RE_FT
from sim_core.geometry import ned_basis  # the scene's axes are Earth-fixed: north, east, down columns
from sim_core.units import FT_PER_M

CLOSE_VIEWS = ("chase", "cockpit", "orbit")
UNIT_FT = 1000.0 * FT_PER_M  # 1 km
EARTH_RADIUS_FT = WGS84_RE_FT
R_KM = EARTH_RADIUS_FT / UNIT_FT
ALT_EXAGGERATION = 5.0  # the globe's; the close modes draw the true altitude
CHASE_SPAN_FRACTION = 0.6  # the glider's farthest point out, as a share of the half-width
CHASE_LENGTH_FRACTION = 0.92  # at most, of the half-height (the length stands up at high alpha)
CHASE_ELEVATION_DEG = 12.0
CHASE_AZIMUTH_DEG = 25.0  # from the left-rear quarter: alpha shows as the nose's rise above the path
COCKPIT_FOV_DEG = 60.0  # vertical, at least; wider at high alpha (cockpit_fov_rad) to keep the horizon
CLOSE_FOV_DEG = 50.0
TRACK_CHANNEL = "Ts_R"
TRACK_PERIOD_S = 2.0  # the ribbon is re-sent this often (thousands of segments: the costliest message)
FT_KM = 1.0 / UNIT_FT
# a colour scale for the ribbon (dark blue - teal - yellow - orange - red-white), low to high
_RAMP = np.array([[40, 40, 160], [30, 150, 170], [230, 220, 60], [245, 130, 30], [230, 40, 30], [255, 235, 235]], float)


def ramp(u: np.ndarray) -> np.ndarray:
    """(N,) in [0, 1] -> (N, 3) uint8 colours along _RAMP."""
    u = np.clip(np.nan_to_num(np.asarray(u, float)), 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(u.astype(int), len(_RAMP) - 2)
    f = (u - i)[:, None]
    return (_RAMP[i] * (1 - f) + _RAMP[i + 1] * f).astype(np.uint8)


def heat_colour(ts_r: float) -> tuple[tuple[int, int, int], float]:
    """The glow's colour and opacity for a stagnation temperature: none below 1000 R, dull red
    at 2000 R, orange-yellow near the 3,800 R limit (a black body's visible colour, roughly)."""
    u = min(1.0, max(0.0, (ts_r - 1000.0) / 2800.0))
    rgb = (int(120 + 135 * min(1.0, 1.6 * u)), int(20 + 200 * u * u), int(10 + 60 * u ** 3))
    return rgb, 0.9 * min(1.0, 1.5 * u)


def surface_point(lat: float, lon: float, h_ft: float = 0.0, exaggeration: float = 1.0) -> np.ndarray:
    r = (EARTH_RADIUS_FT + exaggeration * h_ft) / UNIT_FT
    return r * np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])


def wxyz_of(matrix: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix, by sim_core's kernel (Shepperd's method)."""
    q = np.empty(4)
    quaternion_from_dcm(np.ascontiguousarray(matrix, dtype=float), q)
    return q


def matrix_of(wxyz) -> np.ndarray:
    import viser.transforms as vtf

    return vtf.SO3(np.asarray(wxyz, float)).as_matrix()


def pose_of(row, exaggeration: float = 1.0) -> dict:
    """The vehicle's pose in scene axes from a telemetry row: position (km), ``rot`` (body ->
    scene), ``wxyz`` of it, the unit relative velocity ``vel``, the local ``up`` and the NED basis."""
    lat, lon = math.radians(row[C.CH_LAT_DEG]), math.radians(row[C.CH_LON_DEG])
    basis = ned_basis(lat, lon)
    c_nb = np.empty((3, 3))
    dcm_from_euler(math.radians(row[C.CH_THETA_DEG]), math.radians(row[C.CH_PHI_DEG]),
                   math.radians(row[C.CH_PSI_DEG]), c_nb)
    rot = basis @ c_nb
    v_ned = np.array(velocity_direction_ned(math.radians(row[C.CH_GAMMA_DEG]), math.radians(row[C.CH_SIGMA_DEG])))
    return {"pos": surface_point(lat, lon, max(0.0, row[C.CH_H_FT]), exaggeration), "rot": rot, "wxyz": wxyz_of(rot),
            "vel": basis @ v_ned, "up": -basis[:, 2], "basis": basis}


def drawn_aero_angles_deg(wxyz, lat_deg: float, lon_deg: float, gamma_deg: float, sigma_deg: float):
    """(alpha, beta, bank) in degrees of a body drawn with scene orientation ``wxyz`` at (lat,
    lon), flying along (gamma, sigma): what the scene shows, read back with sim_core's kernel."""
    basis = ned_basis(math.radians(lat_deg), math.radians(lon_deg))
    c_nb = basis.T @ matrix_of(wxyz)
    vn, ve, vd = velocity_direction_ned(math.radians(gamma_deg), math.radians(sigma_deg))
    a, b, m, *_ = aero_angles(np.ascontiguousarray(c_nb), vn, ve, vd)
    return math.degrees(a), math.degrees(b), math.degrees(m)


def look_rotation(forward, up) -> np.ndarray:
    """Scene rotation of a frame whose x axis is ``forward`` and whose -z is as near ``up`` as it can
    be (a body-like frame: x forward, y right, z down)."""
    x = np.asarray(forward, float) / np.linalg.norm(forward)
    z = -(np.asarray(up, float) - np.dot(up, x) * x)
    if np.linalg.norm(z) < 1e-9:
        z = np.cross(x, [1.0, 0.0, 0.0]) if abs(x[0]) < 0.9 else np.cross(x, [0.0, 1.0, 0.0])
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def chase_camera(pose: dict, points_km: np.ndarray, fov_rad: float, aspect: float) -> dict:
    """Camera position, look-at and up for the chase mode: behind along the velocity, above by
    CHASE_ELEVATION_DEG, to the left by CHASE_AZIMUTH_DEG, at the distance where the glider (its
    body-axis points, km) spans CHASE_SPAN_FRACTION of the width, or farther if its height in the
    view (the length, nose-up at high alpha) would pass CHASE_LENGTH_FRACTION of the height."""
    v, up = pose["vel"], pose["up"]
    u = up - np.dot(up, v) * v
    u = u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-9 else up
    e, az = math.radians(CHASE_ELEVATION_DEG), math.radians(CHASE_AZIMUTH_DEG)
    left = -np.cross(v, u)
    back = math.cos(e) * (-math.cos(az) * v + math.sin(az) * left) + math.sin(e) * u
    # the glider's extent across and up the view, seen along -back (orthographic: it is small)
    right = np.cross(-back, up)
    right /= np.linalg.norm(right)
    view_up = np.cross(right, -back)
    world = np.asarray(points_km, float) @ pose["rot"].T
    tan_v = math.tan(0.5 * fov_rad)
    tan_h = tan_v * max(0.2, aspect)  # tan of the half horizontal field of view
    # a point p (from the c.g.) is seen at x = (p . right) / ((dist - p . back) tan_h) across the view
    # (-1 to 1): the distance puts the farthest-out point at CHASE_SPAN_FRACTION of the half-width,
    # unless a point would pass CHASE_LENGTH_FRACTION of the half-height
    depth = world @ back
    dist = max(float((np.abs(world @ right) / (CHASE_SPAN_FRACTION * tan_h) + depth).max()),
               float((np.abs(world @ view_up) / (CHASE_LENGTH_FRACTION * tan_v) + depth).max()))
    return {"position": pose["pos"] + dist * back, "look_at": pose["pos"], "up": up, "distance_km": dist}


def cockpit_fov_rad(row) -> float:
    """The cockpit view's vertical field: the horizon is alpha + the dip below the nose (at
    alpha = 40 deg and 250,000 ft, ~49 deg), so the field grows to keep it 8 deg inside the edge
    (up to 150 deg: the glider flies at alpha 58 deg in the nominal entry's pull-up)."""
    h_km = max(0.0, row[C.CH_H_FT]) * FT_KM
    below = math.radians(max(0.0, row[C.CH_ALPHA_DEG])) + math.acos(R_KM / (R_KM + h_km))
    return min(math.radians(150.0), max(math.radians(COCKPIT_FOV_DEG), 2.0 * below + math.radians(16.0)))


def cockpit_camera(pose: dict, nose_ft: tuple) -> dict:
    rot = pose["rot"]
    eye = pose["pos"] + rot @ (np.asarray(nose_ft, float) * FT_KM)
    return {"position": eye, "look_at": eye + rot[:, 0] * 10.0, "up": -rot[:, 2]}


def project_to_view(points: np.ndarray, cam_pos, look_at, up, fov_rad: float, aspect: float) -> np.ndarray:
    """Normalised device coordinates (x, y in [-1, 1] across the view) of world points for a
    pinhole camera, as three.js's PerspectiveCamera projects them (vertical fov, aspect)."""
    f = np.asarray(look_at, float) - cam_pos
    f /= np.linalg.norm(f)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(points, float) - cam_pos
    z = d @ f
    t = math.tan(0.5 * fov_rad)
    return np.column_stack([(d @ r) / (z * t * aspect), (d @ u) / (z * t)])


def cap_mesh(theta_max: float, n_rings: int = 90, n_seg: int = 256):
    """A spherical cap of the Earth (km) about the local +z, in a frame whose origin is the surface
    point at its centre: rings every theta_max / n_rings of arc, n_seg around."""
    th = np.linspace(0.0, theta_max, n_rings + 1)[1:]
    ph = np.linspace(0.0, 2 * math.pi, n_seg, endpoint=False)
    st, ct = np.sin(th)[:, None], np.cos(th)[:, None]
    ring = np.stack([R_KM * st * np.cos(ph), R_KM * st * np.sin(ph), R_KM * (ct - 1.0) + 0.0 * ph], axis=-1)
    v = np.concatenate([[[0.0, 0.0, 0.0]], ring.reshape(-1, 3)])
    f = [(0, 1 + k, 1 + (k + 1) % n_seg) for k in range(n_seg)]
    idx = 1 + np.arange(n_rings * n_seg).reshape(n_rings, n_seg)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = np.roll(idx[1:], -1, axis=1), idx[1:]
    quads = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return v.astype(np.float32), np.concatenate([np.asarray(f), quads]).astype(np.uint32)


class Scene3D:
    def __init__(self, slot, port: int = 8080, host: str = "127.0.0.1", rate_hz: float = 30.0,
                 vehicle: str = "trfcs_glider"):
        self.slot, self.port_asked, self.host, self.rate_hz = slot, port, host, rate_hz
        self.port = None
        self.server = None
        self.error: str | None = None
        self.note: str | None = None
        self.model = load_glider(vehicle)
        self.view = "chase"
        self.track_channel = TRACK_CHANNEL
        self._stop = threading.Event()
        self._thread = None
        self.updates = 0
        self._times = deque(maxlen=128)
        self._cost = deque(maxlen=512)
        self._track_rows = []  # telemetry rows along the flight (every ~1 km, thinned past 4000)
        self._track_last = None  # the newest one's position (true altitude)
        self._track_sent = 0.0  # wall clock of the last ribbon sent
        self._last_t = None
        self._last_seq = None
        self._target = None
        self._footprint = None
        self._dirty = {"view", "track", "target", "footprint"}  # what the next pass must (re)send
        self._dirty_lock = threading.Lock()  # set from the server's and viser's threads
        self._cam_state = {}  # client id -> (view it was set up for, vehicle position last frame)
        self._cap_centre = None
        self._cap_h = None
        self._surface_state = {}
        self.last_pose = None
        self.last_row = None
        self.anchor = np.zeros(3)  # where the scene's origin is, in Earth-fixed km
        self.view_changes = 0

    # -- life -------------------------------------------------------------------------------
    def start(self):
        try:
            import viser

            self.server = viser.ViserServer(host=self.host, port=self.port_asked, verbose=False,
                                            label="TRFCS re-entry glider")
            self.port = self.server.get_port()
            if self.port != self.port_asked:
                self.note = f"port {self.port_asked} busy: the 3D view is on port {self.port}"
            self._build()
        except Exception as exc:  # the cockpit runs without the 3D view
            self.error = f"3D view not available: {exc!r}"
            self.server = None
            return self
        self._thread = threading.Thread(target=self._run, name="trfcs-scene3d", daemon=True)
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self.server is not None:
            try:
                self.server.stop()
            except Exception:
                pass

    def url(self, request_host: str | None = None):
        if self.server is None:
            return None
        host = self.host if self.host not in ("0.0.0.0", "::", "") else (request_host or "127.0.0.1")
        return f"http://{host}:{self.port}/"

    def status(self) -> dict:
        t = self._times
        rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] and wall_clock() - t[-1] < 0.5 else 0.0
        cost = np.fromiter(self._cost, float) if self._cost else np.zeros(1)
        return {"running": self.server is not None and self._thread is not None and self._thread.is_alive(),
                "url": self.url(), "port": self.port, "error": self.error, "note": self.note,
                "updates": self.updates, "rate_hz": rate, "update_p50_ms": float(np.median(cost)) * 1e3,
                "update_max_ms": float(cost.max()) * 1e3,
                "clients": len(self.server.get_clients()) if self.server is not None else 0,
                "view": self.view, "views": list(VIEWS), "track_channel": self.track_channel,
                "altitude_exaggeration": ALT_EXAGGERATION if self.view == "globe" else 1.0, "unit_km": 1}

    # -- commands (any thread) --------------------------------------------------------------
    def set_view(self, view: str):
        """Switch the camera mode (one of VIEWS) for every viewer; the panel's dropdown follows."""
        if view not in VIEWS:
            raise ValueError(f"view {view!r}: one of {', '.join(VIEWS)}")
        if self.server is not None and self._view_dd.value != view:
            self._view_dd.value = view  # calls _on_view, as a click in the panel does
        else:
            self._on_view(view)

    def set_track_channel(self, name: str):
        if name not in TRACK_CHANNELS:
            raise ValueError(f"track_channel {name!r}: not a telemetry channel")
        if self.server is not None and self._track_dd.value != name:
            self._track_dd.value = name
        else:
            self._on_track(name)

    def _mark(self, *what):
        with self._dirty_lock:
            self._dirty.update(what)

    def _on_view(self, view: str):
        if view in VIEWS and view != self.view:
            self.view = view
            self.view_changes += 1
            self._mark("view", "track", "target", "footprint")

    def _on_track(self, name: str):
        if name in C.BY_NAME and name != self.track_channel:
            self.track_channel = name
            self._mark("track")

    def set_target(self, lat_deg: float, lon_deg: float):
        self._target = (float(lat_deg), float(lon_deg))
        self._mark("target")

    def set_footprint(self, msg: dict):
        """The predictor's newest footprint (the ``footprint`` message): its points on the surface."""
        pts = [(p["lat_deg"], p["lon_deg"]) for p in msg.get("points", ())
               if p.get("lat_deg") is not None and math.isfinite(p["lat_deg"]) and math.isfinite(p["lon_deg"])]
        cur = msg.get("current") or {}
        current = (cur["lat_deg"], cur["lon_deg"]) if cur.get("lat_deg") is not None and math.isfinite(
            cur["lat_deg"]) else None
        self._footprint = (pts, current)
        self._mark("footprint")

    def load_track(self, rows):
        """Start the track from these telemetry rows (a replay's past, the screenshots' flight)."""
        self._track_rows = [np.asarray(r, float).copy() for r in rows[:: max(1, len(rows) // 3000)]]
        self._last_t = float(self._track_rows[-1][C.CH_T_S]) if self._track_rows else None
        self._track_last = None if not self._track_rows else surface_point(*(math.radians(self._track_rows[-1][c]) for c in (
            C.CH_LAT_DEG, C.CH_LON_DEG)), self._track_rows[-1][C.CH_H_FT])
        self._mark("track")

    def drawn_glider_points(self) -> np.ndarray:
        """The glider's vertices (body and control surfaces) where the scene draws them, in the
        viewers' coordinates (km from the scene's origin, as their cameras are)."""
        rot = matrix_of(self.vehicle.wxyz)
        pos = np.asarray(self.vehicle.position, float) + np.asarray(self.world.position, float)
        return pos + (self.model.points_ft() * FT_KM) @ rot.T

    def chase_span_fraction(self, client=None) -> float:
        """The share of the view's width the drawn glider spans, from a viewer's own camera as its
        browser reports it (position, look-at, up, field of view and aspect)."""
        clients = [client] if client is not None else list(self.server.get_clients().values())
        cam = clients[0].camera
        ndc = project_to_view(self.drawn_glider_points(), np.asarray(cam.position), np.asarray(cam.look_at),
                              np.asarray(cam.up_direction), cam.fov, cam.aspect)
        return float((ndc[:, 0].max() - ndc[:, 0].min()) / 2.0)

    # -- the scene --------------------------------------------------------------------------
    def _build(self):
        srv = self.server
        s = srv.scene
        s.set_up_direction("+z")
        srv.gui.configure_theme(dark_mode=True, show_share_button=False)
        s.configure_environment_map(None)
        s.configure_default_lights(False)
        s.set_background_image(np.full((4, 4, 3), (6, 8, 18), np.uint8), format="png")
        s.add_light_ambient("/light/ambient", intensity=0.55)
        self._sun = s.add_light_directional("/light/sun", intensity=2.2, position=(0.0, 0.0, 1.0))
        # every Earth-fixed node hangs from /world, placed at -anchor: the scene's origin is the
        # vehicle in the close modes, so the cameras' coordinates stay small (viser drops a camera
        # move smaller than 1e-5 of the coordinates' size: 64 m at the Earth's radius)
        self.world = s.add_frame("/world", show_axes=False)
        self._globe = [s.add_frame("/world/globe", show_axes=False)]
        s.add_icosphere("/world/globe/earth", radius=R_KM, subdivisions=6, color=(38, 78, 140), flat_shading=False,
                        cast_shadow=False, receive_shadow=False)
        segs = []
        for lat in range(-80, 90, 10):
            la = math.radians(lat)
            pts = [surface_point(la, lo, 15000.0) for lo in np.radians(np.arange(0, 361, 2))]
            segs += [[pts[i], pts[i + 1]] for i in range(len(pts) - 1)]
        for lon in range(0, 360, 10):
            lo = math.radians(lon)
            pts = [surface_point(la, lo, 15000.0) for la in np.radians(np.arange(-90, 91, 2))]
            segs += [[pts[i], pts[i + 1]] for i in range(len(pts) - 1)]
        s.add_line_segments("/world/globe/graticule", np.array(segs, np.float32), colors=(95, 135, 180), thickness=1.2,
                            thickness_units="screen")
        # the vehicle: a frame at its pose, its parts (ft -> km) as children
        m, k = self.model, FT_KM
        self.vehicle = s.add_frame("/world/vehicle", show_axes=False)
        mk = lambda name, part, colour, **kw: s.add_mesh_simple(  # noqa: E731
            f"/world/vehicle/{name}", part.vertices_ft * k, part.faces, color=colour, side="double",
            flat_shading=True, cast_shadow=False, receive_shadow=False, position=tuple(np.asarray(part.origin_ft) * k),
            **kw)
        self.glider = mk("body", m.body, (232, 232, 236))
        self.surfaces = {"elevon_left": mk("elevon_left", m.elevon_left, (200, 205, 215)),
                         "elevon_right": mk("elevon_right", m.elevon_right, (200, 205, 215)),
                         "rudder": mk("rudder", m.rudder, (200, 205, 215))}
        self.glow = mk("glow", m.belly, (255, 120, 30), opacity=0.0)
        self.plumes = [mk(f"jet{j + 1}", p, (170, 220, 255), opacity=0.85, visible=False)
                       for j, p in enumerate(m.jets)]
        self._deflect = {}
        self._outline_km = m.points_ft() * k  # what the chase camera frames
        # on the globe the glider is a marker (to scale it would be far below a pixel)
        self.marker = s.add_icosphere("/world/marker", radius=80.0, color=(255, 230, 90), visible=False, cast_shadow=False,
                                      receive_shadow=False)
        # the velocity-vector marker: a ring 0.5 km ahead along the relative velocity, 1.5 deg wide
        ang = np.linspace(0, 2 * math.pi, 41)
        ring = np.stack([np.full_like(ang, 0.5), 0.5 * math.tan(math.radians(1.5)) * np.cos(ang),
                         0.5 * math.tan(math.radians(1.5)) * np.sin(ang)], -1)
        ticks = [[[0.5, 0.0, -0.013], [0.5, 0.0, -0.024]], [[0.5, 0.013, 0.0], [0.5, 0.03, 0.0]],
                 [[0.5, -0.013, 0.0], [0.5, -0.03, 0.0]]]
        segs = np.concatenate([np.stack([ring[:-1], ring[1:]], 1), np.array(ticks)])
        self.vv = s.add_line_segments("/world/vv", segs.astype(np.float32), colors=(90, 255, 120), thickness=2.0,
                                      thickness_units="screen")
        gui = srv.gui
        self._view_dd = gui.add_dropdown("view", VIEWS, initial_value=self.view,
                                         hint="chase / cockpit / orbit (drag to turn) / globe")
        self._view_dd.on_update(lambda ev: self._on_view(ev.target.value))
        self._track_dd = gui.add_dropdown("track colour", TRACK_CHANNELS, initial_value=self.track_channel)
        self._track_dd.on_update(lambda ev: self._on_track(ev.target.value))
        self._info = gui.add_markdown("waiting for telemetry")
        self._legend = gui.add_markdown("")
        srv.on_client_connect(self._on_connect)

    def _on_connect(self, client):
        """A new viewer (viser calls this once its browser has reported its camera: field of view,
        aspect): its camera is set up at the next pass of the view's thread."""
        self._mark("view")

    def _run(self):
        period = 1.0 / self.rate_hz
        next_t = wall_clock()
        last_track_send = 0.0
        while not self._stop.is_set():
            next_t += period
            frame = self.slot.get()
            if frame is not None and (frame.get("seq") != self._last_seq or self._dirty):
                t0 = wall_clock()
                slow = t0 - last_track_send > 0.5
                try:
                    self._update(frame, slow)
                except Exception as exc:  # keep the view alive; say what went wrong
                    self.error = f"update failed: {exc!r}"
                if slow:
                    last_track_send = t0
                self._last_seq = frame.get("seq")
                self.updates += 1
                now = wall_clock()
                self._times.append(now)
                self._cost.append(now - t0)
            delay = next_t - wall_clock()
            if delay < -period:
                next_t = wall_clock()  # fell behind: re-anchor, never burst
            elif delay > 0:
                self._stop.wait(delay)

    # -- per frame --------------------------------------------------------------------------
    def _exaggeration(self) -> float:
        return ALT_EXAGGERATION if self.view == "globe" else 1.0

    def _update(self, frame, slow: bool):
        row = np.asarray(frame["row"], float)
        if not np.isfinite(row[[C.CH_LAT_DEG, C.CH_LON_DEG, C.CH_H_FT, C.CH_THETA_DEG, C.CH_PHI_DEG,
                                C.CH_PSI_DEG, C.CH_GAMMA_DEG, C.CH_SIGMA_DEG]]).all():
            return
        with self._dirty_lock:
            dirty, self._dirty = self._dirty, set()
        t = frame["t_s"]
        if self._last_t is not None and t < self._last_t - 1e-9:
            self._track_rows, self._track_last = [], None  # IC / a new session: a new track
        self._last_t = t
        globe = self.view == "globe"
        pose = pose_of(row, self._exaggeration())
        self.last_pose, self.last_row = pose, row
        s = self.server
        if "view" in dirty:
            for node in self._globe:
                node.visible = globe
            self.vv.visible = self.view == "cockpit" or self.view == "chase"
            if globe:
                self._cap_centre = None
                for name in ("/world/cap/earth", "/world/cap/graticule"):
                    s.scene.add_frame(name, show_axes=False, visible=False)  # hide the cap
        with s.atomic():  # one batch of messages a frame (and one wake-up of viser's loop)
            self._frame(row, pose, dirty, slow, t, globe)

    def _frame(self, row, pose, dirty, slow, t, globe):
        self.anchor = np.zeros(3) if globe else pose["pos"].copy()
        self.world.position = tuple(-self.anchor)
        self.vehicle.position = tuple(pose["pos"])
        self.vehicle.wxyz = tuple(pose["wxyz"])
        self.vehicle.visible = not globe
        self.marker.visible = globe
        if globe:
            self.marker.position = tuple(pose["pos"])
        self._surfaces(row)
        if not globe:
            self.vv.position = tuple(pose["pos"])
            self.vv.wxyz = tuple(wxyz_of(look_rotation(pose["vel"], pose["up"])))
            self._earth_cap(row, pose)
        here = surface_point(math.radians(row[C.CH_LAT_DEG]), math.radians(row[C.CH_LON_DEG]), row[C.CH_H_FT])
        if self._track_last is None or np.linalg.norm(here - self._track_last) > 1.0:  # a point every km
            self._track_rows.append(row.copy())
            self._track_last = here
            if len(self._track_rows) > 4000:
                self._track_rows = self._track_rows[::2]
        if (t_wall := wall_clock()) - self._track_sent > TRACK_PERIOD_S or "track" in dirty:
            if len(self._track_rows) > 1:
                self._send_track()
                self._track_sent = t_wall
        if "target" in dirty:
            self._send_target()
        if "footprint" in dirty:
            self._send_footprint()
        if slow:
            var = C.BY_NAME[self.track_channel]
            self._info.content = (f"t = {t:.1f} s · h = {row[C.CH_H_FT]:,.0f} ft · V = {row[C.CH_V_FPS]:,.0f} ft/s  \n"
                                  f"α = {row[C.CH_ALPHA_DEG]:.1f}° · β = {row[C.CH_BETA_DEG]:.1f}° · "
                                  f"μ = {row[C.CH_BANK_DEG]:.1f}° · Ts = {row[C.CH_TS_R]:,.0f} °R  \n"
                                  + ("altitude ×5 on the globe" if globe else "to scale, true altitude"))
            self._legend.content = (f"track: {var.name} from {var.display_min:g} (blue) to {var.display_max:g} "
                                    f"{var.unit} (white)")
        self._cameras(pose, dirty)

    def _surfaces(self, row):
        de, da, dr = row[C.CH_DELTA_E_DEG], row[C.CH_DELTA_A_DEG], row[C.CH_DELTA_R_DEG]
        import viser.transforms as vtf

        want = {"elevon_left": de + da, "elevon_right": de - da, "rudder": dr}  # delta_a > 0: left down
        parts = {"elevon_left": self.model.elevon_left, "elevon_right": self.model.elevon_right,
                 "rudder": self.model.rudder}
        for name, deg in want.items():
            if not math.isfinite(deg) or abs(self._deflect.get(name, 1e9) - deg) < 0.05:
                continue
            self._deflect[name] = deg
            self.surfaces[name].wxyz = tuple(vtf.SO3.exp(np.asarray(parts[name].axis) * math.radians(deg)).wxyz)
        jets = int(row[C.CH_JETS]) if math.isfinite(row[C.CH_JETS]) else 0
        if jets != self._surface_state.get("jets"):
            for j, plume in enumerate(self.plumes):
                plume.visible = bool(jets >> j & 1)
            self._surface_state["jets"] = jets
        ts = row[C.CH_TS_R]
        # the belly is the windward side while alpha > 0: its Newtonian pressure goes as sin^2 alpha
        heat = ts * min(1.0, max(0.0, math.sin(math.radians(row[C.CH_ALPHA_DEG]))) ** 0.25) if math.isfinite(ts) else 0.0
        if abs(heat - self._surface_state.get("heat", -1e9)) > 15.0:
            rgb, alpha = heat_colour(heat)
            self.glow.color = rgb
            self.glow.opacity = alpha
            self.glow.visible = alpha > 0.01
            self._surface_state["heat"] = heat

    def _earth_cap(self, row, pose):
        """The close modes' Earth: a fine cap around the point below, rebuilt when the vehicle has
        moved a quarter of its margin past the horizon."""
        h_km = max(0.0, row[C.CH_H_FT]) * FT_KM
        theta_h = math.acos(R_KM / (R_KM + h_km))  # the horizon's angular distance
        up = pose["up"]
        if self._cap_centre is not None:
            moved = math.acos(min(1.0, float(np.dot(up, self._cap_centre))))
            if moved < 0.25 * self._cap_margin and abs(theta_h - self._cap_h) < 0.25 * self._cap_margin:
                return
        margin = max(math.radians(2.0), 0.5 * theta_h)
        theta_max = theta_h + margin
        v, f = cap_mesh(theta_max)
        basis = pose["basis"]
        north, east = basis[:, 0], basis[:, 1]
        rot = np.column_stack([east, north, up])  # cap frame: x east, y north, z up
        centre = up * R_KM
        s = self.server.scene
        s.add_mesh_simple("/world/cap/earth", v, f, color=(38, 78, 140), flat_shading=False, side="double",
                          cast_shadow=False, receive_shadow=False, wxyz=tuple(wxyz_of(rot)), position=tuple(centre))
        # the graticule within the cap, every 2 degrees, 100 m above the ground
        lat0, lon0 = math.radians(row[C.CH_LAT_DEG]), math.radians(row[C.CH_LON_DEG])
        span = math.degrees(theta_max)
        segs = []
        step = 2
        for lat in range(int(math.floor((math.degrees(lat0) - span) / step) * step),
                         int(math.degrees(lat0) + span) + step, step):
            if abs(lat) > 89:
                continue
            lons = np.radians(np.arange(math.degrees(lon0) - span / max(0.05, math.cos(math.radians(lat))) - 1,
                                        math.degrees(lon0) + span / max(0.05, math.cos(math.radians(lat))) + 1, 0.1))
            segs += self._cap_lines(np.full(len(lons), math.radians(lat)), lons, centre, rot, up, theta_max)
        lon_span = span / max(0.05, math.cos(lat0)) + 1
        for lon in range(int(math.floor((math.degrees(lon0) - lon_span) / step) * step),
                         int(math.degrees(lon0) + lon_span) + step, step):
            lats = np.radians(np.clip(np.arange(math.degrees(lat0) - span - 1, math.degrees(lat0) + span + 1, 0.1),
                                      -89.9, 89.9))
            segs += self._cap_lines(lats, np.full(len(lats), math.radians(lon)), centre, rot, up, theta_max)
        if segs:
            s.add_line_segments("/world/cap/graticule", np.array(segs, np.float32), colors=(95, 135, 180), thickness=1.0,
                                thickness_units="screen", wxyz=tuple(wxyz_of(rot)), position=tuple(centre))
        self._sun.position = tuple(up + 0.6 * east + 0.3 * north)  # light from above the region, a little east
        self._cap_centre, self._cap_h, self._cap_margin = up.copy(), theta_h, margin

    @staticmethod
    def _cap_lines(lat, lon, centre, rot, up, theta_max):
        """Segments (in the cap's frame) of the polyline through (lat, lon) arrays, inside the cap."""
        r = (EARTH_RADIUS_FT + 330.0) / UNIT_FT  # 100 m above the ground
        pts = r * np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat) + 0 * lon])
        keep = pts @ up / r > math.cos(theta_max)
        local = (pts - centre) @ rot
        both = keep[:-1] & keep[1:]
        return list(np.stack([local[:-1], local[1:]], 1)[both])

    def _send_track(self):
        rows = np.array(self._track_rows + ([self.last_row] if self.last_row is not None else []))
        k = self._exaggeration()
        lat, lon = np.radians(rows[:, C.CH_LAT_DEG]), np.radians(rows[:, C.CH_LON_DEG])
        r = (EARTH_RADIUS_FT + k * np.maximum(0.0, rows[:, C.CH_H_FT])) / UNIT_FT
        pts = r[:, None] * np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
        var = C.BY_NAME[self.track_channel]
        col = ramp((rows[:, C.CHANNEL_NAMES.index(var.name)] - var.display_min) / (var.display_max - var.display_min))
        origin = pts[-1].copy()  # coordinates about the newest point: float32 keeps metres near the vehicle
        local = (pts - origin).astype(np.float32)
        s = self.server.scene
        globe = self.view == "globe"
        s.add_line_segments("/world/track", np.stack([local[:-1], local[1:]], 1), np.stack([col[:-1], col[1:]], 1),
                            thickness=4.0 if globe else 0.08 * self.model.span_ft * FT_KM,  # 6 ft wide beside the glider
                            thickness_units="screen" if globe else "world", position=tuple(origin))
        ground = pts / np.linalg.norm(pts, axis=1, keepdims=True) * (R_KM + 0.3)
        gl = (ground - origin).astype(np.float32)
        s.add_line_segments("/world/ground_track", np.stack([gl[:-1], gl[1:]], 1), colors=(160, 160, 170), thickness=1.5,
                            thickness_units="screen", position=tuple(origin))

    def _send_target(self):
        if self._target is None:
            return
        lat, lon = (math.radians(x) for x in self._target)
        s = self.server.scene
        p = surface_point(lat, lon, 0.0)
        globe = self.view == "globe"
        s.add_icosphere("/world/target", radius=60.0 if globe else 3.0, color=(230, 60, 50), position=tuple(p),
                        cast_shadow=False, receive_shadow=False)
        top = surface_point(lat, lon, 200000.0 if globe else 60000.0, self._exaggeration())
        s.add_line_segments("/world/target_mast", np.array([[p, top]], np.float32), colors=(230, 60, 50), thickness=3.0,
                            thickness_units="screen")
        # a label is drawn over everything: only on the globe, where the target is in sight
        s.add_label("/world/target_label", "target", position=tuple(top), visible=globe)

    def _send_footprint(self):
        if self._footprint is None:
            return
        pts, current = self._footprint
        s = self.server.scene
        if pts:
            xyz = np.array([surface_point(math.radians(a), math.radians(b), 3000.0) for a, b in pts], np.float32)
            origin = xyz.mean(axis=0)
            s.add_point_cloud("/world/footprint", (xyz - origin).astype(np.float32), colors=(255, 220, 80),
                              point_size=30.0 if self.view == "globe" else 6.0, point_shape="circle",
                              precision="float32", position=tuple(origin))
        if current is not None:
            p = surface_point(math.radians(current[0]), math.radians(current[1]), 3000.0)
            s.add_icosphere("/world/footprint_current", radius=20.0 if self.view == "globe" else 4.0, color=(255, 240, 120),
                            position=tuple(p), cast_shadow=False, receive_shadow=False)

    def _cameras(self, pose, dirty):
        clients = self.server.get_clients()
        for cid in set(self._cam_state) - set(clients):
            self._cam_state.pop(cid, None)
        for cid, client in list(clients.items()):
            try:
                self._camera(client, pose, dirty)
            except (AssertionError, ValueError, ZeroDivisionError):
                pass  # a client that has just left

    def _camera(self, client, pose, dirty):
        cam = client.camera
        pose = dict(pose, pos=pose["pos"] - self.anchor)  # in the viewer's coordinates
        state = self._cam_state.get(client.client_id)
        fresh = state is None or state[0] != self.view or "view" in dirty
        view = self.view
        with client.atomic():
            if fresh:
                close = view in CLOSE_VIEWS
                cam.min_orbit_distance = 1e-4 if close else 1.0
                cam.max_orbit_distance = 1e3 if close else 1e5
                cam.near = 0.002 if close else 5.0
                cam.far = 3e4 if close else 1e5
                cam.fov = math.radians(CLOSE_FOV_DEG)
            if view == "chase" or (view == "orbit" and fresh):
                c = chase_camera(pose, self._outline_km, cam.fov, cam.aspect)
                cam.up_direction = tuple(c["up"])
                cam.position = tuple(c["position"])
                cam.look_at = tuple(c["look_at"])
            elif view == "orbit":  # follow the vehicle, keeping the viewer's own offset and turn
                moved = pose["pos"] - state[1]
                cam.position = tuple(np.asarray(cam.position) + moved)
                cam.look_at = tuple(pose["pos"])
                cam.up_direction = tuple(pose["up"])
            elif view == "cockpit":
                cam.fov = cockpit_fov_rad(self.last_row)
                c = cockpit_camera(pose, (self.model.nose_x_ft + 3.0, 0.0, -1.0))  # just ahead of the nose
                cam.up_direction = tuple(c["up"])
                cam.position = tuple(c["position"])
                cam.look_at = tuple(c["look_at"])
            elif fresh:  # globe (anchor at the Earth's centre): once, then the mouse has it
                self._globe_camera(cam, pose)
        self._cam_state[client.client_id] = (view, pose["pos"].copy())

    def _globe_camera(self, cam, pose):
        pts = [pose["pos"] / np.linalg.norm(pose["pos"])]
        if self._track_rows:
            pts.append(pose_of(self._track_rows[0])["up"])
        if self._target is not None:
            la, lo = (math.radians(x) for x in self._target)
            pts.append(surface_point(la, lo) / R_KM)
        mid = np.mean(pts, axis=0)
        mid /= np.linalg.norm(mid)
        spread = max(math.acos(min(1.0, float(np.dot(mid, p)))) for p in pts)
        dist = max(1.1 / math.sin(0.5 * cam.fov), 1.0 + 0.9 * spread / math.tan(0.5 * cam.fov)) * R_KM  # all of it
        # seen from 30 deg toward the pole of the track's hemisphere, so the altitude profile shows
        north = np.array([0.0, 0.0, 1.0]) - mid[2] * mid
        north = north / np.linalg.norm(north) if np.linalg.norm(north) > 1e-6 else np.array([1.0, 0.0, 0.0])
        side = north if mid[2] >= 0 else -north
        eye = math.cos(math.radians(30)) * mid + math.sin(math.radians(30)) * side
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = tuple(eye * dist)
        cam.look_at = tuple(mid * 0.2 * R_KM)  # near the Earth's centre, a little toward the track


__all__ = ["Scene3D", "VIEWS", "chase_camera", "cockpit_camera", "drawn_aero_angles_deg", "pose_of",
           "project_to_view"]
