"""The vehicle as data: mass, geometry, the DOS 350 function-generator tables, surfaces, jets.

A vehicle lives in ``assets/vehicles/NAME.toml`` (every number sourced there); ``load_vehicle``
validates it and lays the 32 curves out as the kernels want them:

    fg1_x, fg1_y  (4, 16)     one-variable functions, rows FG1_*; x is alpha in degrees
    fg2_x         (4, 16)     alpha breakpoints of each two-variable function, rows FG2_*
    fg2_p         (4, 7)      second variable of each curve: dE in degrees (Cm), Mach (CL, CD, CY_beta)
    fg2_y         (4, 7, 16)  curve values

All float64, C-contiguous and read-only (the dataclass is frozen; so are its tables). Curves are
not padded: the file must give exactly 16 points per curve and 7 curves per two-variable
function, so what the file says is exactly what the generator holds.

Names follow the seed: ``cl`` / ``cd`` are lift / drag (C_L, C_D); ``cl_beta_per_rad``,
``cl_da_per_rad``, ``cl_dr_per_rad`` are rolling-moment derivatives (C_l).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_core.dos.function_generator import (
    CURVES_PER_TWO_VARIABLE_FUNCTION,
    FG1_KEYS,
    FG2_KEYS,
    FG2_P_KEYS,
    POINTS_PER_CURVE,
    check_curve_breakpoints,
    fg1,
    fg2,
)
from sim_core.dos.reaction_jets import N_JETS
from sim_core.resources import VEHICLE_DIR
from sim_core.units import G0_FPS2

FG1_CN_BETA, FG1_CL_BETA, FG1_CN_DA, FG1_CL_DA = 0, 1, 2, 3
FG2_CM, FG2_CL, FG2_CD, FG2_CY_BETA = 0, 1, 2, 3

_MASS_KEYS = ("mass_slug", "ixx_slug_ft2", "iyy_slug_ft2", "izz_slug_ft2")
_GEOMETRY_KEYS = ("s_ft2", "b_ft", "c_ft", "nose_radius_ft")
_SURFACE_KEYS = (
    "de_min_deg", "de_max_deg", "da_max_deg", "dr_max_deg",
    "de_rate_max_deg_s", "da_rate_max_deg_s", "dr_rate_max_deg_s",
)
_RUDDER_KEYS = ("cl_dr_per_rad", "cn_dr_per_rad")


class UnknownVehicleError(ValueError, FileNotFoundError):
    """No such vehicle file. A ValueError like every other bad-vehicle error, and a
    FileNotFoundError for callers that think in files."""


@dataclass(frozen=True, eq=False)  # eq=False: arrays have no single truth value; compare by identity
class Vehicle:
    name: str
    source_path: str | None
    mass_slug: float
    ixx_slug_ft2: float
    iyy_slug_ft2: float
    izz_slug_ft2: float
    s_ft2: float
    b_ft: float
    c_ft: float
    nose_radius_ft: float
    fg1_x: np.ndarray
    fg1_y: np.ndarray
    fg2_x: np.ndarray
    fg2_p: np.ndarray
    fg2_y: np.ndarray
    cl_dr_per_rad: float
    cn_dr_per_rad: float
    de_min_deg: float
    de_max_deg: float
    da_max_deg: float
    dr_max_deg: float
    de_rate_max_deg_s: float
    da_rate_max_deg_s: float
    dr_rate_max_deg_s: float
    jet_moment_ft_lbf: np.ndarray  # (6, 3): (Mx, My, Mz) of jet k = 1..6 in row k - 1
    jet_thrust_lbf: np.ndarray  # (6,)
    jet_isp_s: float
    jet_propellant_slug: float
    jet_min_pulse_s: float
    description: str = ""

    def __post_init__(self):
        shapes = {
            "fg1_x": (4, POINTS_PER_CURVE),
            "fg1_y": (4, POINTS_PER_CURVE),
            "fg2_x": (4, POINTS_PER_CURVE),
            "fg2_p": (4, CURVES_PER_TWO_VARIABLE_FUNCTION),
            "fg2_y": (4, CURVES_PER_TWO_VARIABLE_FUNCTION, POINTS_PER_CURVE),
            "jet_moment_ft_lbf": (N_JETS, 3),
            "jet_thrust_lbf": (N_JETS,),
        }
        for field, shape in shapes.items():
            a = np.ascontiguousarray(getattr(self, field), dtype=np.float64).copy()
            if a.shape != shape:
                raise ValueError(f"Vehicle.{field}: expected shape {shape}, got {a.shape}")
            a.flags.writeable = False  # frozen means frozen: the kernels share these tables
            object.__setattr__(self, field, a)

    @property
    def jet_mass_flow_slug_s(self) -> np.ndarray:
        """Propellant flow of each jet while on, F / (Isp g0)."""
        if self.jet_isp_s <= 0.0:
            return np.zeros(N_JETS)
        return self.jet_thrust_lbf / (self.jet_isp_s * G0_FPS2)


# ------------------------------------------------------------------------------------------------
# Loader
# ------------------------------------------------------------------------------------------------

def _fail(source: str, key: str, reason: str):
    raise ValueError(f"vehicle file {source}: {key}: {reason}")


def _breakpoints(source: str, key: str, xs) -> np.ndarray:
    xs = np.array(xs, dtype=np.float64)
    try:
        check_curve_breakpoints(key, xs)
    except ValueError:
        _fail(source, key, "breakpoints must be strictly increasing")
    return xs


def vehicle_path(name_or_path) -> Path:
    """The vehicle file: assets/vehicles/NAME.toml for a bare name, the path for a path."""
    text = str(name_or_path)
    looks_like_path = isinstance(name_or_path, Path) or "/" in text or "\\" in text or text.endswith(".toml")
    return Path(text) if looks_like_path else VEHICLE_DIR / f"{text}.toml"


def load_vehicle(name_or_path) -> Vehicle:
    """Load ``assets/vehicles/NAME.toml`` for a bare name, or the file at a path."""
    path = vehicle_path(name_or_path)
    if not path.is_file():
        raise UnknownVehicleError(f"unknown vehicle file {path}")
    # the schema (pydantic) only to load a file: the fan's worker imports this module for the
    # table rows alone, and its start-up time is the predictor's
    from sim_core.schemas.base import validate
    from sim_core.schemas.vehicle import VehicleFile

    source = str(path)
    try:
        with path.open("rb") as f:
            doc = tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"vehicle file {path}: invalid TOML: {exc}") from None
    f, errors = validate(VehicleFile, doc)
    if errors:
        raise ValueError("\n".join(f"vehicle file {source}: {line}" for line in errors))
    name = f.name
    description = f.description if f.description is not None else ""
    m = {k: getattr(f.mass, k) for k in _MASS_KEYS}
    g = {k: getattr(f.geometry, k) for k in _GEOMETRY_KEYS}
    rud = {k: getattr(f.rudder, k) for k in _RUDDER_KEYS}

    fg1_x = np.empty((4, POINTS_PER_CURVE))
    fg1_y = np.empty((4, POINTS_PER_CURVE))
    for i, key in enumerate(FG1_KEYS):
        t = getattr(f.fg1, key)
        fg1_x[i] = _breakpoints(source, f"fg1.{key}.alpha_deg", t.alpha_deg)
        fg1_y[i] = np.array(t.values, dtype=np.float64)

    n_curves = CURVES_PER_TWO_VARIABLE_FUNCTION
    fg2_x = np.empty((4, POINTS_PER_CURVE))
    fg2_p = np.empty((4, n_curves))
    fg2_y = np.empty((4, n_curves, POINTS_PER_CURVE))
    for i, (key, p_key) in enumerate(zip(FG2_KEYS, FG2_P_KEYS)):
        base = f"fg2.{key}"
        t = getattr(f.fg2, key)
        fg2_x[i] = _breakpoints(source, f"{base}.alpha_deg", t.alpha_deg)
        fg2_p[i] = _breakpoints(source, f"{base}.{p_key}", getattr(t, p_key))
        for k, curve in enumerate(t.curves):
            fg2_y[i, k] = np.array(curve, dtype=np.float64)

    s = {k: getattr(f.surfaces, k) for k in _SURFACE_KEYS}
    if not s["de_min_deg"] < s["de_max_deg"]:
        _fail(source, "surfaces.de_max_deg", "must exceed surfaces.de_min_deg")
    # The generator holds the end curve beyond the last dE curve: an elevator that travels
    # further would move without changing Cm.
    de_curves = fg2_p[FG2_CM]
    if s["de_min_deg"] < de_curves[0]:
        _fail(source, "surfaces.de_min_deg", f"below the first Cm curve (dE = {de_curves[0]:g} deg)")
    if s["de_max_deg"] > de_curves[-1]:
        _fail(source, "surfaces.de_max_deg", f"above the last Cm curve (dE = {de_curves[-1]:g} deg)")

    jets = f.jets
    isp_s, propellant_slug, min_pulse_s = jets.isp_s, jets.propellant_slug, jets.min_pulse_s
    thrust = np.empty(N_JETS)
    moment = np.empty((N_JETS, 3))
    for k in range(N_JETS):
        jn = f"jet{k + 1}"
        jt = getattr(jets, jn)
        thrust[k] = jt.thrust_lbf
        pos = np.array(jt.position_ft, dtype=np.float64)
        direction = np.array(jt.direction, dtype=np.float64)
        if abs(np.linalg.norm(direction) - 1.0) > 1e-6:  # a unit vector, so thrust_lbf is the thrust
            _fail(source, f"jets.{jn}.direction", "must be a unit vector")
        moment[k] = np.cross(pos, thrust[k] * direction) + 0.0  # + 0.0 turns -0.0 into 0.0

    return Vehicle(
        name=name, source_path=str(path.resolve()), description=description,
        **m, **g,
        fg1_x=fg1_x, fg1_y=fg1_y, fg2_x=fg2_x, fg2_p=fg2_p, fg2_y=fg2_y,
        **rud, **s,
        jet_moment_ft_lbf=moment, jet_thrust_lbf=thrust, jet_isp_s=isp_s,
        jet_propellant_slug=propellant_slug, jet_min_pulse_s=min_pulse_s,
    )


# ------------------------------------------------------------------------------------------------
# A sphere, for the NESC check-cases and ballistic runs
# ------------------------------------------------------------------------------------------------

def sphere_vehicle(mass_slug: float, area_ft2: float, cd: float, inertia_slug_ft2: float = 1.0) -> Vehicle:
    """A sphere: C_D constant, C_L = C_Y = 0, every moment zero, no surfaces, no jets."""
    for key, value in (("mass_slug", mass_slug), ("area_ft2", area_ft2), ("inertia_slug_ft2", inertia_slug_ft2)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"sphere_vehicle: {key} must be positive, got {value!r}")
    if not (math.isfinite(cd) and cd >= 0.0):
        raise ValueError(f"sphere_vehicle: cd must be finite and not negative, got {cd!r}")
    diameter_ft = math.sqrt(4.0 * area_ft2 / math.pi)  # reference lengths only scale zero moments
    alpha_deg = np.linspace(-180.0, 180.0, POINTS_PER_CURVE)  # constant tables: any grid works
    fg2_x = np.tile(alpha_deg, (4, 1))
    fg2_p = np.tile(np.linspace(0.0, 30.0, CURVES_PER_TWO_VARIABLE_FUNCTION), (4, 1))
    fg2_y = np.zeros((4, CURVES_PER_TWO_VARIABLE_FUNCTION, POINTS_PER_CURVE))
    fg2_y[FG2_CD] = cd
    return Vehicle(
        name="sphere", source_path=None, description=f"sphere, C_D = {cd:g}",
        mass_slug=float(mass_slug), ixx_slug_ft2=float(inertia_slug_ft2),
        iyy_slug_ft2=float(inertia_slug_ft2), izz_slug_ft2=float(inertia_slug_ft2),
        s_ft2=float(area_ft2), b_ft=diameter_ft, c_ft=diameter_ft, nose_radius_ft=0.5 * diameter_ft,
        fg1_x=np.tile(alpha_deg, (4, 1)), fg1_y=np.zeros((4, POINTS_PER_CURVE)),
        fg2_x=fg2_x, fg2_p=fg2_p, fg2_y=fg2_y,
        cl_dr_per_rad=0.0, cn_dr_per_rad=0.0,
        de_min_deg=0.0, de_max_deg=0.0, da_max_deg=0.0, dr_max_deg=0.0,
        de_rate_max_deg_s=0.0, da_rate_max_deg_s=0.0, dr_rate_max_deg_s=0.0,
        jet_moment_ft_lbf=np.zeros((N_JETS, 3)), jet_thrust_lbf=np.zeros(N_JETS),
        jet_isp_s=0.0, jet_propellant_slug=0.0, jet_min_pulse_s=0.0,
    )


# ------------------------------------------------------------------------------------------------
# Plain-Python evaluation, for tests and tools (the simulation calls fg1/fg2 inside its kernels)
# ------------------------------------------------------------------------------------------------

def aero_coefficients(vehicle: Vehicle, alpha_deg: float, mach: float, delta_e_deg: float) -> dict:
    """All eight generated coefficients and the rudder constants at one flight condition."""
    a, m, de = float(alpha_deg), float(mach), float(delta_e_deg)
    v = vehicle

    def one(i):
        return float(fg1(a, v.fg1_x[i], v.fg1_y[i]))

    def two(i, p):
        return float(fg2(a, p, v.fg2_x[i], v.fg2_p[i], v.fg2_y[i]))

    return {
        "cl": two(FG2_CL, m),
        "cd": two(FG2_CD, m),
        "cm": two(FG2_CM, de),
        "cy_beta_per_rad": two(FG2_CY_BETA, m),
        "cn_beta_per_rad": one(FG1_CN_BETA),
        "cl_beta_per_rad": one(FG1_CL_BETA),
        "cn_da_per_rad": one(FG1_CN_DA),
        "cl_da_per_rad": one(FG1_CL_DA),
        "cl_dr_per_rad": v.cl_dr_per_rad,
        "cn_dr_per_rad": v.cn_dr_per_rad,
    }
