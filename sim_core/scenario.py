"""Scenario files: TOML in, one validated ``Scenario`` out, or a ValueError naming the key.

Validation happens completely before anything runs or is written, so a bad file changes
nothing. Keys are documented in docs/scenarios.md; unknown keys are refused (a typo must not
silently fall back to a default).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim_core.digital.earth import EarthModel, earth_model, radius_from_seed_altitude_ft
from sim_core.dos.timing import DEFAULT_ANALOG_STEP_S, TIME_SCALES, dlt_for_time_scale, ticks_from_seconds
from sim_core.resources import ASSETS_DIR, PROFILES_DIR, SCENARIOS_DIR  # noqa: F401  (re-exported)
from sim_core.inputs import CONTROL_MODE_NAMES, FAILURES, PILOT_INPUT_RANGES
from sim_core.schemas import scenario as schema
from sim_core.schemas.base import given, validate
from sim_core.schemas.scenario import EVENT_BUTTONS, ScenarioFile  # noqa: F401 (EVENT_BUTTONS: public here too)



class ScenarioError(ValueError):
    """A scenario (or TIC) value that cannot be flown; the message names the key and the reason."""


def _or(value, default):
    """A key's value, or its default when the file did not give it (None from the schema)."""
    return default if value is None else value


@dataclass(frozen=True)
class InitialConditions:
    """The state at IC, in the scenario's terms (Earth-relative velocity, seed conventions)."""

    altitude_ft: float
    latitude_deg: float  # geocentric
    longitude_deg: float
    velocity_fps: float  # relative to the rotating Earth
    flight_path_deg: float
    heading_deg: float  # from east toward north (the seed's sigma)
    alpha_deg: float = 0.0
    beta_deg: float = 0.0
    bank_deg: float = 0.0
    p_dps: float = 0.0
    q_dps: float = 0.0
    r_dps: float = 0.0
    # body attitude to the local horizontal; when given, it replaces alpha/beta/bank (a body at
    # rest relative to the air has no aerodynamic angles: NESC case 02)
    theta_deg: float | None = None
    phi_deg: float | None = None
    psi_deg: float | None = None

    @property
    def attitude_from_euler(self):
        return self.theta_deg is not None


INITIAL_KEYS = tuple(InitialConditions.__dataclass_fields__)


@dataclass(frozen=True)
class VehicleChoice:
    kind: str  # "file", "sphere" or "vacuum"
    file: str = ""
    mass_slug: float = 1.0
    area_ft2: float = 1.0
    cd: float = 0.0
    inertia_slug_ft2: float = 1.0
    ixx_slug_ft2: float | None = None  # a point-mass body with principal inertias (NESC brick)
    iyy_slug_ft2: float | None = None
    izz_slug_ft2: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    initial: InitialConditions
    target_lat_deg: float
    target_lon_deg: float
    earth: EarthModel
    atmosphere: str  # "us1962", "exponential", "none"
    rho0_slug_ft3: float
    scale_height_ft: float
    vehicle: VehicleChoice
    time_scale: int
    dlt_s: float
    tf_s: float
    stop_altitude_ft: float
    stop_velocity_fps: float
    dump_interval_s: float
    profile: str  # "none" or a file name in assets/profiles/
    density_scale: float = 1.0
    cl_scale: float = 1.0
    cd_scale: float = 1.0
    tdot_sensor_bias_R_s: float = 0.0  # the nose sensor's temperature rate reads this much high
    control: dict = field(default_factory=dict)  # read by the hybrid machine
    events: tuple = ()  # parse_events(): dicts with t_s and one action, in time order
    model: str = "3dof"  # "hybrid": the three sections; "3dof": the digital section alone
    fidelity: str = "1965"  # "1965": the seed's sample rates, holds and converters; "ideal"
    howe_compensation: bool = False
    analog_step_s: float = DEFAULT_ANALOG_STEP_S
    converter_bits: int = 14
    source: dict = field(default_factory=dict, compare=False)  # the parsed TOML, for the journal

    @property
    def frame_ticks(self):
        return ticks_from_seconds(self.dlt_s, "run.dlt_s")

    @property
    def analog_ticks(self):
        return ticks_from_seconds(self.analog_step_s, "run.analog_step_s")

    @property
    def end_tick(self):
        return ticks_from_seconds(self.tf_s, "run.tf_s")


def validate_initial(values: dict, earth: EarthModel, section="initial") -> InitialConditions:
    """Check one set of initial conditions (a scenario's [initial] or a TIC entry).

    Every field is checked and every problem reported, one line each, in a single ScenarioError.
    """
    initial, errors = validate(schema.Initial, values, prefix=section)
    if errors:
        raise ScenarioError("\n".join(errors))
    return _initial_conditions(initial, earth, section)


def _initial_conditions(initial: schema.Initial, earth: EarthModel, section: str) -> InitialConditions:
    """The checks of [initial] that take several keys: Euler angles all or none, below escape."""
    errors = []
    fields = given(initial)
    euler = [k for k in ("theta_deg", "phi_deg", "psi_deg") if k in fields]
    if euler and len(euler) != 3:
        errors.append(f"{section}: give all of theta_deg, phi_deg, psi_deg or none")
    if not errors:
        ic = InitialConditions(**fields)
        lat = math.radians(ic.latitude_deg)
        r = radius_from_seed_altitude_ft(ic.altitude_ft, lat, earth.re_ft, earth.e2)
        # inertial speed: the Earth's rotation adds to the relative velocity's east component
        g, s = math.radians(ic.flight_path_deg), math.radians(ic.heading_deg)
        v = ic.velocity_fps
        ve = v * math.cos(g) * math.cos(s) + r * earth.omega_rad_s * math.cos(lat)
        vn = v * math.cos(g) * math.sin(s)
        vi = math.sqrt(ve * ve + vn * vn + (v * math.sin(g)) ** 2)
        v_escape = math.sqrt(2.0 * earth.gm_ft3_s2 / r)
        if vi >= v_escape:
            errors.append(
                f"{section}.velocity_fps: inertial speed {vi:.0f} ft/s is at or above escape speed "
                f"{v_escape:.0f} ft/s at this altitude"
            )
    if errors:
        raise ScenarioError("\n".join(errors))
    return ic


# the scriptable operator inputs, by the names the scenario keys use (listed in sim_core.inputs)
EVENT_INPUTS = PILOT_INPUT_RANGES
EVENT_FAILURES = FAILURES
EVENT_CONTROLS = CONTROL_MODE_NAMES
_EVENT_ACTIONS = ("button", "input", "failure", "control")


def parse_events(events, tf_s: float, model: str) -> tuple:
    """[[events]]: each a table with ``t_s`` and one action (docs/scenarios.md, docs/modes.md):

        button = "HOLD" | "OP" | "DUMP" | "TS" | ...      a pushbutton (hold_s = S: a HOLD of S s)
        hold_s = S                                         a HOLD of S seconds, then OP
        input = "tdot_cmd_R_s" | "bank_trim_deg", value = X   a pilot slider
        failure = NAME [, jet = N] [, clear = true]       an instructor failure
        control = "manual" | "auto" | "fixed"             the control-mode switch

    Returned as plain dicts (kind, t_s, the action's keys) sorted by time, file order kept among
    equal times. Time stands still in HOLD, so the event after a HOLD applies at once whatever
    its t_s; a run must not be left in HOLD or IC with no later OP (refused here)."""
    if not isinstance(events, list):
        raise ScenarioError("[[events]]: must be an array of tables")
    out = []
    for i, raw in enumerate(events):
        where = f"events[{i}]"
        ev, errors = validate(schema.Event, raw, prefix=where)
        if errors:
            raise ScenarioError(errors[0])
        keys = given(ev)
        if ev.t_s > tf_s:
            raise ScenarioError(f"{where}.t_s: must be <= {tf_s:g} (got {ev.t_s:g})")
        actions = [k for k in _EVENT_ACTIONS if k in keys]
        if not actions and "hold_s" in keys:
            actions = ["hold_s"]
        if len(actions) != 1:
            raise ScenarioError(f"{where}: give exactly one of button, input, failure, control, hold_s "
                                f"(got {', '.join(actions) or 'none'})")
        kind = actions[0]
        allowed = {"t_s", kind}
        e = {"kind": "button" if kind == "hold_s" else kind, "t_s": ev.t_s, "index": i}
        if kind in ("button", "hold_s"):
            e["button"] = button = _or(ev.button, "HOLD")
            if "hold_s" in keys:
                allowed.add("hold_s")
                if button != "HOLD":
                    raise ScenarioError(f"{where}.hold_s: goes with button = \"HOLD\" only")
                e["hold_s"] = ev.hold_s
        elif kind == "input":
            allowed.add("value")
            if ev.value is None:
                raise ScenarioError(f"{where}.value: missing")
            lo, hi = EVENT_INPUTS[ev.input]
            if not lo <= ev.value <= hi:
                raise ScenarioError(f"{where}.value: must be within {lo:g}..{hi:g} for {ev.input} (got {ev.value:g})")
            e["name"], e["value"] = ev.input, ev.value
        elif kind == "failure":
            allowed |= {"jet", "clear"}
            clear = _or(ev.clear, False)
            e["failure"], e["clear"] = ev.failure, clear
            if ev.failure.startswith("jet_"):
                if ev.jet is None and not clear:
                    raise ScenarioError(f"{where}.jet: missing (the jet number 1..6)")
                if ev.jet is not None:
                    e["jet"] = ev.jet
            elif ev.jet is not None:
                raise ScenarioError(f"{where}.jet: only the jet failures take a jet number")
        else:
            e["value"] = ev.control
        extra = sorted(set(keys) - allowed)
        if extra:
            raise ScenarioError(f"{where}.{extra[0]}: does not go with {kind}")
        if model == "3dof" and e["kind"] != "button":
            raise ScenarioError(f"{where}.{kind}: the 3dof model has no analog section (no pilot, no TRFCS)")
        out.append(e)
    out.sort(key=lambda e: (e["t_s"], e["index"]))
    running = True  # the batch presses OP at t = 0
    for e in out:
        if e["kind"] == "button":
            if e["button"] == "OP" or "hold_s" in e:
                running = True
            elif e["button"] in ("HOLD", "IC"):
                running = False
    if not running:
        raise ScenarioError(f"events[{out[-1]['index']}]: the run is left stopped ({out[-1]['button']}) with no "
                            "later OP event: add button = \"OP\" or give the HOLD a hold_s")
    return tuple(out)


def _vehicle_choice(veh: schema.Vehicle) -> VehicleChoice:
    """[vehicle]: a file, a vacuum body (aero = false) or a sphere; keys of another kind refused."""
    keys = set(given(veh))
    if veh.file is not None:
        vehicle, used = VehicleChoice(kind="file", file=veh.file), {"file", "aero"}
    elif veh.aero is False:
        vehicle, used = VehicleChoice(kind="vacuum", mass_slug=_or(veh.mass_slug, 1.0)), {"aero", "mass_slug"}
    elif veh.cd is not None or veh.mass_slug is not None:
        for key in ("mass_slug", "area_ft2", "cd"):
            if getattr(veh, key) is None:
                raise ScenarioError(f"vehicle.{key}: missing")
        inertias = ("ixx_slug_ft2", "iyy_slug_ft2", "izz_slug_ft2")
        vehicle = VehicleChoice(
            kind="sphere", mass_slug=veh.mass_slug, area_ft2=veh.area_ft2, cd=veh.cd,
            inertia_slug_ft2=_or(veh.inertia_slug_ft2, 1.0),
            **{k: getattr(veh, k) for k in inertias if getattr(veh, k) is not None},
        )
        used = {"aero", "mass_slug", "area_ft2", "cd", "inertia_slug_ft2", *inertias}
    else:
        raise ScenarioError("vehicle: give file = \"NAME\", a sphere (mass_slug, area_ft2, cd) or aero = false")
    extra = sorted(keys - used)
    if extra:
        raise ScenarioError(f"vehicle.{extra[0]}: does not go with a {vehicle.kind} vehicle")
    if vehicle.kind == "file":
        # resolve exactly as load_vehicle will, so a name that passes here also loads
        from sim_core.vehicle import vehicle_path
        if not vehicle_path(vehicle.file).is_file():
            raise ScenarioError(f"vehicle.file: unknown vehicle file {vehicle.file!r} (not in assets/vehicles/)")
    return vehicle


def scenario_from_dict(doc: dict[str, Any], name="scenario") -> Scenario:
    """Check the document against the scenario schema (every problem one line), then what takes
    several keys, and build the Scenario."""
    if not isinstance(doc, dict):
        raise ScenarioError("scenario: must be a TOML table")
    f, errors = validate(ScenarioFile, doc, section_form=True)
    if errors:
        raise ScenarioError("\n".join(errors))
    empty = schema.Target()  # an absent optional table: every key at its default

    earth_sec = f.earth or schema.Earth()
    overrides = {k: v for k, v in given(earth_sec).items() if k != "model"}
    earth = earth_model(_or(earth_sec.model, "oblate_rotating"), **overrides)

    initial = _initial_conditions(f.initial, earth, "initial")

    target = f.target or empty
    tgt_lat = _or(target.latitude_deg, initial.latitude_deg)
    tgt_lon = _or(target.longitude_deg, initial.longitude_deg)

    atm = f.atmosphere or schema.Atmosphere()
    atm_model = _or(atm.model, "us1962")
    rho0 = _or(atm.rho0_slug_ft3, 0.002378)
    h_scale = _or(atm.scale_height_ft, 23800.0)

    vehicle = _vehicle_choice(f.vehicle)

    run = f.run
    time_scale = _or(run.time_scale, 20)
    if time_scale not in TIME_SCALES:
        raise ScenarioError(f"run.time_scale: must be 1 or 20 (got {time_scale:g})")
    time_scale = int(time_scale)
    dlt_s = float(_or(run.dlt_s, dlt_for_time_scale(time_scale)))
    tf_s = run.tf_s
    stop_alt = _or(run.stop_altitude_ft, 0.0)
    stop_vel = _or(run.stop_velocity_fps, 0.0)
    dump = _or(run.dump_interval_s, 0.0)
    model = _or(run.model, "hybrid" if vehicle.kind == "file" else "3dof")
    fidelity = _or(run.fidelity, "1965")
    howe = _or(run.howe_compensation, False)
    analog_step_s = float(_or(run.analog_step_s, DEFAULT_ANALOG_STEP_S))
    converter_bits = _or(run.converter_bits, 14)
    try:
        analog_ticks = ticks_from_seconds(analog_step_s, "run.analog_step_s")
        if analog_ticks == 0 or ticks_from_seconds(dlt_s, "run.dlt_s") % analog_ticks:
            raise ScenarioError("run.dlt_s: must be a whole number of analog steps")
        ticks_from_seconds(dlt_s, "run.dlt_s")
        ticks_from_seconds(tf_s, "run.tf_s")
        if dump:
            ticks_from_seconds(dump, "run.dump_interval_s")
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None

    profile = _or((f.guidance or schema.Guidance()).profile, "none")
    if profile != "none" and not (PROFILES_DIR / f"{profile}.csv").is_file():
        raise ScenarioError(f"guidance.profile: no profile {profile!r} in {PROFILES_DIR}")

    disp = f.dispersion or schema.Dispersion()
    density_scale = _or(disp.density_scale, 1.0)
    cl_scale = _or(disp.cl_scale, 1.0)
    cd_scale = _or(disp.cd_scale, 1.0)
    tdot_bias = _or(disp.tdot_sensor_bias_R_s, 0.0)

    ctl = f.control or schema.Control()
    control = {
        "mode": _or(ctl.mode, "auto"),
        "alpha_deg": _or(ctl.alpha_deg, initial.alpha_deg),
        "bank_deg": _or(ctl.bank_deg, initial.bank_deg),
        "tdot_cmd_R_s": _or(ctl.tdot_cmd_R_s, 0.0),
        "bank_trim_deg": _or(ctl.bank_trim_deg, 0.0),
        "trfcs": _or(ctl.trfcs, "trfcs"),
        "guidance": _or(ctl.guidance, True),  # false: the guidance loops open (profile tool)
    }
    if model == "3dof" and f.control is not None and control["mode"] != "fixed":
        raise ScenarioError("control.mode: the 3dof model holds the attitude; use mode = \"fixed\" or run.model = \"hybrid\"")
    if model == "3dof" and tdot_bias != 0.0:
        raise ScenarioError("dispersion.tdot_sensor_bias_R_s: the 3dof model has no temperature sensor "
                            "(use model = \"hybrid\")")
    events = parse_events(doc.get("events", []), tf_s=tf_s, model=model)

    return Scenario(
        name=str(_or(f.title, name)),
        initial=initial,
        target_lat_deg=tgt_lat,
        target_lon_deg=tgt_lon,
        earth=earth,
        atmosphere=atm_model,
        rho0_slug_ft3=rho0,
        scale_height_ft=h_scale,
        vehicle=vehicle,
        time_scale=time_scale,
        dlt_s=dlt_s,
        tf_s=tf_s,
        stop_altitude_ft=stop_alt,
        stop_velocity_fps=stop_vel,
        dump_interval_s=dump,
        profile=profile,
        density_scale=density_scale,
        cl_scale=cl_scale,
        cd_scale=cd_scale,
        tdot_sensor_bias_R_s=tdot_bias,
        control=control,
        events=tuple(events),
        model=model,
        fidelity=fidelity,
        howe_compensation=howe,
        analog_step_s=analog_step_s,
        converter_bits=int(converter_bits),
        source=doc,
    )


def resolve_toml_path(path_or_name, folder: Path, error=ValueError, what="file", hint="") -> Path:
    """A path to a file, or the bare name (with or without .toml) of a file in ``folder``;
    ``error`` (a ValueError) "WHAT: no file 'NAME'HINT" when neither exists."""
    path = Path(path_or_name)
    if path.is_file():
        return path
    candidate = folder / (path.name if path.suffix == ".toml" else f"{path.name}.toml")
    if candidate.is_file():
        return candidate
    raise error(f"{what}: no file {str(path_or_name)!r}{hint}")


def read_toml(path: Path, what: str, error=ValueError) -> dict:
    """The parsed file; ``error`` (a ValueError) naming it when it is not valid TOML."""
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} {path.name}: not valid TOML: {exc}") from None


def resolve_scenario_path(path_or_name) -> Path:
    """A path, or the bare name of a file in assets/scenarios/."""
    return resolve_toml_path(path_or_name, SCENARIOS_DIR, ScenarioError, "scenario")


def naming_file(problems, what: str, path: Path) -> list[str]:
    """A file's problems (lines, or an error's text) each prefixed with the file they are about:
    "WHAT NAME: KEY: reason"."""
    lines = str(problems).splitlines() if isinstance(problems, Exception) else list(problems)
    return [f"{what} {Path(path).name}: {line}" for line in lines]


def load_scenario(path_or_name) -> Scenario:
    path = resolve_scenario_path(path_or_name)
    doc = read_toml(path, "scenario", ScenarioError)
    try:
        return scenario_from_dict(doc, name=path.stem)
    except ScenarioError as exc:
        raise ScenarioError("\n".join(naming_file(exc, "scenario", path))) from None
