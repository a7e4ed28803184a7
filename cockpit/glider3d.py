"""The glider as 3D meshes, to scale, from its vehicle file: the ``[outline]`` table (the shape the
oscilloscope draws) and the jets' positions and directions.

Everything is in body axes (x forward, y right, z down) and feet, the c.g. at the origin. The
movable parts (two elevons, the rudder) are separate meshes whose vertices are relative to their
hinge's root point, with the hinge axis oriented so that a positive rotation about it is the
telemetry's positive deflection: elevon trailing edge down, rudder trailing edge left (the sign
conventions of assets/vehicles/trfcs_glider.toml). The jets' plumes are cones from the fuselage
skin along the exhaust (opposite the jet's force). Pure numpy; the scene (cockpit/scene3d.py)
places them.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np

from sim_core.vehicle import VEHICLE_DIR, N_JETS


@dataclasses.dataclass(frozen=True)
class Part:
    vertices_ft: np.ndarray  # (V, 3), relative to ``origin_ft``
    faces: np.ndarray  # (F, 3)
    origin_ft: tuple = (0.0, 0.0, 0.0)  # where the part's frame sits in body axes (a hinge's root)
    axis: tuple | None = None  # unit hinge axis in body axes: + rotation = + deflection


@dataclasses.dataclass(frozen=True)
class GliderModel:
    span_ft: float
    length_ft: float
    nose_x_ft: float
    body: Part  # fuselage, fixed wing, fixed fin, body flap
    elevon_left: Part
    elevon_right: Part
    rudder: Part
    belly: Part  # the windward lower surface, a hair below the skin (the heating glow)
    jets: tuple  # six cones, jet k = jets[k - 1]

    def points_ft(self) -> np.ndarray:
        """Every vertex of the body and of the undeflected control surfaces, in body axes."""
        return np.concatenate([self.body.vertices_ft] + [p.vertices_ft + np.asarray(p.origin_ft) for p in
                                                         (self.elevon_left, self.elevon_right, self.rudder)])


def _ear_clip(poly: np.ndarray) -> list:
    """Triangles (index triples) of a simple polygon (N, 2), either winding."""
    idx = list(range(len(poly)))
    area = 0.5 * sum(poly[i - 1, 0] * poly[i, 1] - poly[i, 0] * poly[i - 1, 1] for i in idx)
    sign = 1.0 if area > 0 else -1.0
    out = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    guard = 0
    while len(idx) > 3 and guard < 10000:
        guard += 1
        for k in range(len(idx)):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if sign * cross(a, b, c) <= 1e-12:
                continue  # reflex (or flat) corner: not an ear
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = poly[j]
                if (sign * cross(a, b, p) >= 0 and sign * cross(b, c, p) >= 0 and sign * cross(c, a, p) >= 0):
                    inside = True
                    break
            if not inside:
                out.append((i0, i1, i2))
                idx.pop(k)
                break
        else:  # degenerate polygon: fan the rest
            break
    for k in range(1, len(idx) - 1):
        out.append((idx[0], idx[k], idx[k + 1]))
    return out


def _slab(poly2: np.ndarray, to3, lift) -> tuple[np.ndarray, np.ndarray]:
    """A closed slab over the 2D polygon: to3(p2, level) gives the 3D point of a polygon corner on
    the lower (level 0) or upper (level 1) face; lift is unused by callers that pass to3."""
    n = len(poly2)
    tris = _ear_clip(poly2)
    v = [to3(p, 0) for p in poly2] + [to3(p, 1) for p in poly2]
    f = [(a, b, c) for a, b, c in tris] + [(a + n, c + n, b + n) for a, b, c in tris]
    for i in range(n):
        j = (i + 1) % n
        f += [(i, j, j + n), (i, j + n, i + n)]
    return np.asarray(v, float), np.asarray(f, np.uint32)


def _merge(parts) -> tuple[np.ndarray, np.ndarray]:
    vs, fs, off = [], [], 0
    for v, f in parts:
        vs.append(v)
        fs.append(np.asarray(f, np.int64) + off)
        off += len(v)
    return np.concatenate(vs), np.concatenate(fs).astype(np.uint32)


def _fuselage(frames) -> tuple[np.ndarray, np.ndarray]:
    """A loft through elliptic-topped frames (x, half-width, top z, bottom z), flat bottomed,
    closed at both ends."""
    n = 16
    rings = []
    for x, hw, top, bottom in frames:
        ring = [(x, hw * math.cos(math.pi * i / n), bottom - (bottom - top) * math.sin(math.pi * i / n))
                for i in range(n + 1)]
        ring += [(x, -hw * (1 - 2 * k / 4), bottom) for k in range(1, 4)]  # the flat bottom, left to right
        rings.append(ring)
    m = len(rings[0])
    v = [p for r in rings for p in r]
    f = []
    for a in range(len(rings) - 1):
        for i in range(m):
            j = (i + 1) % m
            p, q, r, s = a * m + i, a * m + j, (a + 1) * m + j, (a + 1) * m + i
            f += [(p, q, r), (p, r, s)]
    for a, flip in ((0, False), (len(rings) - 1, True)):  # end caps: fans from the first point
        for i in range(1, m - 1):
            t = (a * m, a * m + i, a * m + i + 1)
            f.append(t[::-1] if flip else t)
    return np.asarray(v, float), np.asarray(f, np.uint32)


def _cone(apex, direction, length, radius, n=12):
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    u = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(d, u)
    base = np.asarray(apex, float) + length * d
    v = [np.asarray(apex, float)] + [base + radius * (math.cos(2 * math.pi * k / n) * u + math.sin(2 * math.pi * k / n) * w)
                                     for k in range(n)] + [base]
    f = [(0, 1 + k, 1 + (k + 1) % n) for k in range(n)] + [(n + 1, 1 + (k + 1) % n, 1 + k) for k in range(n)]
    return np.asarray(v, float), np.asarray(f, np.uint32)


def _part(v, f, origin=(0.0, 0.0, 0.0), axis=None) -> Part:
    o = np.asarray(origin, float)
    return Part(np.asarray(v, float) - o, np.asarray(f, np.uint32), tuple(float(x) for x in o),
                None if axis is None else tuple(float(x) for x in axis))


def load_glider(name: str = "trfcs_glider") -> GliderModel:
    """The drawn glider of ``assets/vehicles/NAME.toml`` (its ``[outline]`` and ``[jets]``)."""
    path = VEHICLE_DIR / f"{name}.toml"
    with path.open("rb") as fh:
        doc = tomllib.load(fh)
    if "outline" not in doc:
        raise ValueError(f"vehicle file {path}: no [outline] table to draw")
    o = doc["outline"]
    half = np.asarray(o["planform_half_ft"], float)
    belly = float(o["belly_z_ft"])
    t_wing = float(o["wing_thickness_ft"])
    (hr, hr_y), (ht, ht_y) = o["elevon_hinge_ft"]

    def z_low(x):  # the lower surface rises toward the nose (as the oscilloscope draws it)
        return belly if x <= 50 else belly - 2.5 * (x - 50) / 10

    # the fixed wing: the planform with the elevons' bays cut out aft of the hinge line
    right = [tuple(p) for p in half]
    i_te = next(i for i, (x, y) in enumerate(right) if y == max(p[1] for p in right) and x == min(
        p[0] for p in right if p[1] == max(q[1] for q in right)))  # the wing tip's trailing corner
    te_tip, te_root = right[i_te], right[i_te + 1]
    cut = [(ht, te_tip[1]), (hr, hr_y), (te_root[0], hr_y)]
    right_fixed = right[:i_te] + cut + right[i_te + 1:]
    wing_outline = right_fixed + [(x, -y) for x, y in reversed(right_fixed) if y != 0.0]
    wing2 = np.asarray(wing_outline, float)
    wing = _slab(wing2, lambda p, lv: (p[0], p[1], z_low(p[0]) - lv * t_wing * (1.0 if abs(p[1]) < 30 else 0.5)),
                 None)
    fus = _fuselage(o["fuselage_frames_ft"])
    # the fin minus the rudder (x, z at y = 0), extruded to its thickness
    fin = np.asarray(o["fin_ft"], float)
    (rh0x, rh0z), (rh1x, rh1z) = o["rudder_hinge_ft"]
    fin_fixed = np.array([fin[0], fin[1], (rh1x - 0.5, fin[1][1]), (rh1x, rh1z), (rh0x, rh0z)])
    rudder2 = np.array([(rh0x, rh0z), (rh1x, rh1z), (rh1x - 0.5, fin[2][1]), fin[2], fin[3]])
    tf = float(o["fin_thickness_ft"])
    fin_m = _slab(fin_fixed, lambda p, lv: (p[0], (lv - 0.5) * tf, p[1]), None)
    rudder_m = _slab(rudder2, lambda p, lv: (p[0], (lv - 0.5) * tf * 0.8, p[1]), None)
    (fx0, fy), (fx1, _) = o["body_flap_ft"]
    flap2 = np.array([(fx0, -fy), (fx0, fy), (fx1, fy), (fx1, -fy)])
    flap = _slab(flap2, lambda p, lv: (p[0], p[1], belly + 0.5 - lv * 1.0), None)
    body_v, body_f = _merge([wing, fus, fin_m, flap])

    def elevon(sign):
        q = np.array([(hr, hr_y), (ht, ht_y), te_tip, (te_root[0], hr_y)])
        q[:, 1] *= sign
        v, f = _slab(q, lambda p, lv: (p[0], p[1], belly - lv * 0.8 * t_wing * (1.0 - 0.6 * (p[0] < hr - 2))), None)
        root = np.array([hr, sign * hr_y, belly])
        tip = np.array([ht, sign * ht_y, belly])
        axis = (tip - root) * sign  # y > 0 on both sides: + rotation brings the trailing edge down
        return _part(v, f, root, axis / np.linalg.norm(axis))

    r0 = np.array([rh0x, 0.0, rh0z])
    r1 = np.array([rh1x, 0.0, rh1z])
    r_axis = (r0 - r1) / np.linalg.norm(r0 - r1)  # tip to root (body +z mostly): + rotation = TE left
    belly_v, belly_f = _slab(np.asarray(right + [(x, -y) for x, y in reversed(right) if y != 0.0], float),
                             lambda p, lv: (p[0], p[1], z_low(p[0]) + 0.15 - lv * 0.05), None)

    jets = []
    frames = np.asarray(o["fuselage_frames_ft"], float)
    for k in range(1, N_JETS + 1):
        jt = doc["jets"][f"jet{k}"]
        p = np.asarray(jt["position_ft"], float)
        e = -np.asarray(jt["direction"], float)  # exhaust: opposite the force on the vehicle
        hw = float(np.interp(p[0], frames[::-1, 0], frames[::-1, 1]))
        top = float(np.interp(p[0], frames[::-1, 0], frames[::-1, 2]))
        bottom = float(np.interp(p[0], frames[::-1, 0], frames[::-1, 3]))
        skin = p + e * (hw if abs(e[1]) > 0.5 else (p[2] - top if e[2] < 0 else bottom - p[2]))
        jets.append(_part(*_cone(skin, e, 14.0, 2.6)))

    xs = np.concatenate([half[:, 0], [fx1]])
    return GliderModel(
        span_ft=2.0 * float(half[:, 1].max()), length_ft=float(xs.max() - xs.min()), nose_x_ft=float(xs.max()),
        body=_part(body_v, body_f), elevon_left=elevon(-1.0), elevon_right=elevon(1.0),
        rudder=_part(*rudder_m, r0, r_axis), belly=_part(belly_v, belly_f), jets=tuple(jets))


__all__ = ["GliderModel", "Part", "load_glider"]
