"""The scenario file (assets/scenarios/*.toml, docs/scenarios.md): every table and key with its
type, unit and range. What depends on several keys (the escape speed, the analog step dividing
DLT, the events' order, defaults taken from other keys) is the loader's, sim_core/scenario.py.
An absent optional key is None here: the loader gives it its default."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from sim_core.inputs import CONTROL_MODE_NAMES, FAILURES, PILOT_INPUT_RANGES
from sim_core.schemas.base import FileModel, number, required

EVENT_BUTTONS = ("IC", "TYTI", "OP", "TS", "HOLD", "DUMP", "TRA", "DA_TEST")
EARTH_MODELS = ("oblate_rotating", "spherical_rotating", "spherical_nonrotating")
ATMOSPHERE_MODELS = ("us1962", "exponential", "none")

# the ranges of [initial] (and of a TIC): the local-horizontal equations are singular at the poles
INITIAL_RANGES = {
    "altitude_ft": (0.0, 5.0e6),
    "latitude_deg": (-89.0, 89.0),
    "longitude_deg": (-360.0, 360.0),
    "velocity_fps": (0.0, 1.0e5),
    "flight_path_deg": (-90.0, 90.0),
    "heading_deg": (-360.0, 360.0),
    "alpha_deg": (-180.0, 180.0),
    "beta_deg": (-90.0, 90.0),
    "bank_deg": (-180.0, 180.0),
    "p_dps": (-3600.0, 3600.0),
    "q_dps": (-3600.0, 3600.0),
    "r_dps": (-3600.0, 3600.0),
    "theta_deg": (-90.0, 90.0),
    "phi_deg": (-180.0, 180.0),
    "psi_deg": (-360.0, 360.0),
}


def _initial(key, need=False):
    lo, hi = INITIAL_RANGES[key]
    return required(ge=lo, le=hi) if need else number(ge=lo, le=hi)


class Initial(FileModel):
    """The state at IC: Earth-relative velocity, geocentric latitude, heading from east toward
    north (the seed's sigma); theta/phi/psi (all three or none) replace alpha/beta/bank."""

    altitude_ft: float = _initial("altitude_ft", need=True)
    latitude_deg: float = _initial("latitude_deg", need=True)
    longitude_deg: float = _initial("longitude_deg", need=True)
    velocity_fps: float = _initial("velocity_fps", need=True)
    flight_path_deg: float = _initial("flight_path_deg", need=True)
    heading_deg: float = _initial("heading_deg", need=True)
    alpha_deg: float = _initial("alpha_deg")
    beta_deg: float = _initial("beta_deg")
    bank_deg: float = _initial("bank_deg")
    p_dps: float = _initial("p_dps")
    q_dps: float = _initial("q_dps")
    r_dps: float = _initial("r_dps")
    theta_deg: float = _initial("theta_deg")
    phi_deg: float = _initial("phi_deg")
    psi_deg: float = _initial("psi_deg")


class Target(FileModel):
    latitude_deg: float = number(ge=-90.0, le=90.0, description="default: the initial latitude")
    longitude_deg: float = number(ge=-360.0, le=360.0, description="default: the initial longitude")


class Earth(FileModel):
    model: Literal[EARTH_MODELS] = None
    gm_ft3_s2: float = number(gt=0.0)
    j2: float = number()
    j: float = number()
    re_ft: float = number(gt=0.0)
    e2: float = number(ge=0.0, lt=1.0)
    omega_rad_s: float = number()


class Atmosphere(FileModel):
    model: Literal[ATMOSPHERE_MODELS] = None
    rho0_slug_ft3: float = number(gt=0.0, description="exponential model; default 0.002378")
    scale_height_ft: float = number(gt=0.0, description="exponential model; default 23800")


class Vehicle(FileModel):
    """file = NAME (assets/vehicles/NAME.toml), a sphere (mass_slug, area_ft2, cd), or aero = false."""

    file: str = None
    aero: bool = None
    mass_slug: float = number(gt=0.0)
    area_ft2: float = number(gt=0.0)
    cd: float = number(ge=0.0)
    inertia_slug_ft2: float = number(gt=0.0)
    ixx_slug_ft2: float = number(gt=0.0)
    iyy_slug_ft2: float = number(gt=0.0)
    izz_slug_ft2: float = number(gt=0.0)


class Run(FileModel):
    time_scale: float = Field(default=None, json_schema_extra={"enum": [1, 20]}, description="1 or 20 (default 20)")
    dlt_s: float = number(gt=0.0, le=10.0)
    tf_s: float = required(gt=0.0, le=1.0e6)
    stop_altitude_ft: float = number(ge=-1.0e5)
    stop_velocity_fps: float = number(ge=0.0)
    dump_interval_s: float = number(ge=0.0)
    model: Literal["hybrid", "3dof"] = None
    fidelity: Literal["1965", "ideal"] = None
    howe_compensation: bool = None
    analog_step_s: float = number(gt=0.0, le=0.01)
    converter_bits: float = Field(default=None, ge=0, le=52, multiple_of=1)


class Guidance(FileModel):
    profile: str = Field(default=None, description="a file NAME.csv in assets/profiles/, or \"none\"")


class Dispersion(FileModel):
    density_scale: float = number(gt=0.0, le=10.0)
    cl_scale: float = number(ge=0.0, le=10.0)
    cd_scale: float = number(ge=0.0, le=10.0)
    tdot_sensor_bias_R_s: float = number(ge=-20.0, le=20.0)


class Control(FileModel):
    mode: Literal[CONTROL_MODE_NAMES] = None
    alpha_deg: float = number(ge=-180.0, le=180.0)
    bank_deg: float = number(ge=-180.0, le=180.0)
    tdot_cmd_R_s: float = number(ge=PILOT_INPUT_RANGES["tdot_cmd_R_s"][0], le=PILOT_INPUT_RANGES["tdot_cmd_R_s"][1])
    bank_trim_deg: float = number(ge=PILOT_INPUT_RANGES["bank_trim_deg"][0], le=PILOT_INPUT_RANGES["bank_trim_deg"][1])
    trfcs: str = Field(default=None, description="the control-law file: assets/NAME.toml (default trfcs)")
    guidance: bool = None


class Event(FileModel):
    """t_s and exactly one action: button (hold_s with HOLD), input with value, failure (jet,
    clear), control; or hold_s alone (a HOLD of hold_s seconds). docs/scenarios.md."""

    t_s: float = required(ge=0.0)
    button: Literal[EVENT_BUTTONS] = None
    hold_s: float = number(ge=0.0, le=1.0e6)
    input: Literal[tuple(PILOT_INPUT_RANGES)] = None
    value: float = number()
    failure: Literal[FAILURES] = None
    jet: int = Field(default=None, ge=1, le=6)
    clear: bool = None
    control: Literal[CONTROL_MODE_NAMES] = None


class ScenarioFile(FileModel):
    """A scenario: docs/scenarios.md."""

    title: str = None
    initial: Initial = required()
    target: Target = None
    earth: Earth = None
    atmosphere: Atmosphere = None
    vehicle: Vehicle = required()
    run: Run = required()
    guidance: Guidance = None
    dispersion: Dispersion = None
    control: Control = None
    events: list[Event] = None
