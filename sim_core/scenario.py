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


_NUMBER = (int, float)


class ScenarioError(ValueError):
    """A scenario (or TIC) value that cannot be flown; the message names the key and the reason."""


def _number(section, key, value, lo=None, hi=None, lo_open=False):
    where = f"{section}.{key}"
    if isinstance(value, bool) or not isinstance(value, _NUMBER):
        raise ScenarioError(f"{where}: must be a number (got {value!r})")
    value = float(value)
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: must be finite (got {value!r})")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise ScenarioError(f"{where}: must be {'>' if lo_open else '>='} {lo:g} (got {value:g})")
    if hi is not None and value > hi:
        raise ScenarioError(f"{where}: must be <= {hi:g} (got {value:g})")
    return value


class _Section:
    """Reads one TOML table, tracking which keys were used so leftovers can be refused."""

    def __init__(self, name, table, required=True):
        if table is None:
            if required:
                raise ScenarioError(f"[{name}]: section missing")
            table = {}
        if not isinstance(table, dict):
            raise ScenarioError(f"[{name}]: must be a table (got {table!r})")
        self.name, self.table, self.used = name, table, set()

    def has(self, key):
        return key in self.table

    def number(self, key, default=None, **bounds):
        self.used.add(key)
        if key not in self.table:
            if default is None:
                raise ScenarioError(f"{self.name}.{key}: missing")
            return float(default)
        return _number(self.name, key, self.table[key], **bounds)

    def string(self, key, choices=None, default=None):
        self.used.add(key)
        if key not in self.table:
            if default is None:
                raise ScenarioError(f"{self.name}.{key}: missing")
            return default
        value = self.table[key]
        if not isinstance(value, str):
            raise ScenarioError(f"{self.name}.{key}: must be a string (got {value!r})")
        if choices is not None and value not in choices:
            raise ScenarioError(f"{self.name}.{key}: must be one of {', '.join(choices)} (got {value!r})")
        return value

    def boolean(self, key, default):
        self.used.add(key)
        value = self.table.get(key, default)
        if not isinstance(value, bool):
            raise ScenarioError(f"{self.name}.{key}: must be true or false (got {value!r})")
        return value

    def raw(self, key, default=None):
        self.used.add(key)
        return self.table.get(key, default)

    def done(self):
        extra = sorted(set(self.table) - self.used)
        if extra:
            raise ScenarioError(f"{self.name}.{extra[0]}: unknown key")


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
    errors = []
    fields: dict[str, float] = {}
    bounds = {
        "altitude_ft": dict(lo=0.0, hi=5.0e6),
        "latitude_deg": dict(lo=-89.0, hi=89.0),  # the local-horizontal equations are singular at the poles
        "longitude_deg": dict(lo=-360.0, hi=360.0),
        "velocity_fps": dict(lo=0.0, hi=1.0e5),
        "flight_path_deg": dict(lo=-90.0, hi=90.0),
        "heading_deg": dict(lo=-360.0, hi=360.0),
        "alpha_deg": dict(lo=-180.0, hi=180.0),
        "beta_deg": dict(lo=-90.0, hi=90.0),
        "bank_deg": dict(lo=-180.0, hi=180.0),
        "p_dps": dict(lo=-3600.0, hi=3600.0),
        "q_dps": dict(lo=-3600.0, hi=3600.0),
        "r_dps": dict(lo=-3600.0, hi=3600.0),
        "theta_deg": dict(lo=-90.0, hi=90.0),
        "phi_deg": dict(lo=-180.0, hi=180.0),
        "psi_deg": dict(lo=-360.0, hi=360.0),
    }
    required = ("altitude_ft", "latitude_deg", "longitude_deg", "velocity_fps", "flight_path_deg", "heading_deg")
    if not isinstance(values, dict):
        raise ScenarioError(f"[{section}]: must be a table of initial conditions")
    for key in values:
        if key not in bounds:
            errors.append(f"{section}.{key}: unknown key")
    for key, b in bounds.items():
        if key not in values:
            if key in required:
                errors.append(f"{section}.{key}: missing")
            continue
        try:
            fields[key] = _number(section, key, values[key], **b)
        except ScenarioError as exc:
            errors.append(str(exc))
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


EVENT_BUTTONS = ("IC", "TYTI", "OP", "TS", "HOLD", "DUMP", "TRA", "DA_TEST")
EVENT_INPUTS = {"tdot_cmd_R_s": (-50.0, 50.0), "bank_trim_deg": (-90.0, 90.0)}
EVENT_FAILURES = ("guidance_frozen", "guidance_wild", "nose_sensor", "jet_stuck_on", "jet_failed_off", "elevator_stuck")
EVENT_CONTROLS = ("manual", "auto", "fixed")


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
    for i, ev in enumerate(events):
        where = f"events[{i}]"
        if not isinstance(ev, dict):
            raise ScenarioError(f"{where}: must be a table (got {ev!r})")
        if "t_s" not in ev:
            raise ScenarioError(f"{where}.t_s: missing")
        t_s = _number(where, "t_s", ev["t_s"], lo=0.0, hi=tf_s)
        actions = [k for k in ("button", "input", "failure", "control") if k in ev]
        if not actions and "hold_s" in ev:
            actions = ["hold_s"]
        if len(actions) != 1:
            raise ScenarioError(f"{where}: give exactly one of button, input, failure, control, hold_s "
                                f"(got {', '.join(actions) or 'none'})")
        kind = actions[0]
        allowed = {"t_s", kind}
        e = {"kind": "button" if kind == "hold_s" else kind, "t_s": t_s, "index": i}
        if kind in ("button", "hold_s"):
            button = ev.get("button", "HOLD")
            if not isinstance(button, str) or button not in EVENT_BUTTONS:
                raise ScenarioError(f"{where}.button: must be one of {', '.join(EVENT_BUTTONS)} (got {button!r})")
            e["button"] = button
            if "hold_s" in ev:
                allowed.add("hold_s")
                if button != "HOLD":
                    raise ScenarioError(f"{where}.hold_s: goes with button = \"HOLD\" only")
                e["hold_s"] = _number(where, "hold_s", ev["hold_s"], lo=0.0, hi=1.0e6)
        elif kind == "input":
            allowed.add("value")
            name = ev["input"]
            if not isinstance(name, str) or name not in EVENT_INPUTS:
                raise ScenarioError(f"{where}.input: must be one of {', '.join(EVENT_INPUTS)} (got {name!r})")
            if "value" not in ev:
                raise ScenarioError(f"{where}.value: missing")
            lo, hi = EVENT_INPUTS[name]
            e["name"], e["value"] = name, _number(where, "value", ev["value"], lo=lo, hi=hi)
        elif kind == "failure":
            allowed |= {"jet", "clear"}
            name = ev["failure"]
            if not isinstance(name, str) or name not in EVENT_FAILURES:
                raise ScenarioError(f"{where}.failure: must be one of {', '.join(EVENT_FAILURES)} (got {name!r})")
            clear = ev.get("clear", False)
            if not isinstance(clear, bool):
                raise ScenarioError(f"{where}.clear: must be true or false (got {clear!r})")
            e["failure"], e["clear"] = name, clear
            if name.startswith("jet_"):
                jet = ev.get("jet")
                if jet is None and not clear:
                    raise ScenarioError(f"{where}.jet: missing (the jet number 1..6)")
                if jet is not None:
                    if isinstance(jet, bool) or not isinstance(jet, int) or not 1 <= jet <= 6:
                        raise ScenarioError(f"{where}.jet: must be a jet number 1..6 (got {jet!r})")
                    e["jet"] = jet
            elif "jet" in ev:
                raise ScenarioError(f"{where}.jet: only the jet failures take a jet number")
        else:
            value = ev["control"]
            if not isinstance(value, str) or value not in EVENT_CONTROLS:
                raise ScenarioError(f"{where}.control: must be one of {', '.join(EVENT_CONTROLS)} (got {value!r})")
            e["value"] = value
        extra = sorted(set(ev) - allowed)
        if extra:
            raise ScenarioError(f"{where}.{extra[0]}: unknown key")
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


def scenario_from_dict(doc: dict[str, Any], name="scenario") -> Scenario:
    if not isinstance(doc, dict):
        raise ScenarioError("scenario: must be a TOML table")
    known = {"title", "initial", "target", "earth", "atmosphere", "vehicle", "run", "guidance", "dispersion",
             "control", "events"}
    for key in doc:
        if key not in known:
            raise ScenarioError(f"[{key}]: unknown section")

    earth_sec = _Section("earth", doc.get("earth"), required=False)
    model = earth_sec.string("model", default="oblate_rotating",
                             choices=("oblate_rotating", "spherical_rotating", "spherical_nonrotating"))
    overrides = {}
    for key, lo in (("gm_ft3_s2", 0.0), ("j2", None), ("j", None), ("re_ft", 0.0), ("e2", None), ("omega_rad_s", None)):
        if earth_sec.has(key):
            overrides[key] = earth_sec.number(key, lo=lo, lo_open=lo is not None)
    earth_sec.done()
    if "e2" in overrides and not 0.0 <= overrides["e2"] < 1.0:
        raise ScenarioError(f"earth.e2: must be in [0, 1) (got {overrides['e2']:g})")
    earth = earth_model(model, **overrides)

    initial = validate_initial(doc.get("initial"), earth) if "initial" in doc else None
    if initial is None:
        raise ScenarioError("[initial]: section missing")

    target = _Section("target", doc.get("target"), required=False)
    tgt_lat = target.number("latitude_deg", default=initial.latitude_deg, lo=-90.0, hi=90.0)
    tgt_lon = target.number("longitude_deg", default=initial.longitude_deg, lo=-360.0, hi=360.0)
    target.done()

    atm = _Section("atmosphere", doc.get("atmosphere"), required=False)
    atm_model = atm.string("model", choices=("us1962", "exponential", "none"), default="us1962")
    rho0 = atm.number("rho0_slug_ft3", default=0.002378, lo=0.0, lo_open=True)
    h_scale = atm.number("scale_height_ft", default=23800.0, lo=0.0, lo_open=True)
    atm.done()

    veh = _Section("vehicle", doc.get("vehicle"))
    if veh.has("file"):
        vehicle = VehicleChoice(kind="file", file=veh.string("file"))
    elif veh.has("aero") and veh.raw("aero") is False:
        vehicle = VehicleChoice(kind="vacuum", mass_slug=veh.number("mass_slug", default=1.0, lo=0.0, lo_open=True))
    elif veh.has("cd") or veh.has("mass_slug"):
        vehicle = VehicleChoice(
            kind="sphere",
            mass_slug=veh.number("mass_slug", lo=0.0, lo_open=True),
            area_ft2=veh.number("area_ft2", lo=0.0, lo_open=True),
            cd=veh.number("cd", lo=0.0),
            inertia_slug_ft2=veh.number("inertia_slug_ft2", default=1.0, lo=0.0, lo_open=True),
            **{k: veh.number(k, lo=0.0, lo_open=True) for k in ("ixx_slug_ft2", "iyy_slug_ft2", "izz_slug_ft2")
               if veh.has(k)},
        )
    else:
        raise ScenarioError("vehicle: give file = \"NAME\", a sphere (mass_slug, area_ft2, cd) or aero = false")
    if veh.has("aero"):
        aero = veh.raw("aero")
        if not isinstance(aero, bool):
            raise ScenarioError(f"vehicle.aero: must be true or false (got {aero!r})")
    veh.done()
    if vehicle.kind == "file":
        # resolve exactly as load_vehicle will, so a name that passes here also loads
        from sim_core.vehicle import _resolve as resolve_vehicle_path
        if not resolve_vehicle_path(vehicle.file).is_file():
            raise ScenarioError(f"vehicle.file: unknown vehicle file {vehicle.file!r} (not in assets/vehicles/)")

    run = _Section("run", doc.get("run"))
    time_scale = run.number("time_scale", default=20)
    if time_scale not in TIME_SCALES:
        raise ScenarioError(f"run.time_scale: must be 1 or 20 (got {time_scale:g})")
    time_scale = int(time_scale)
    dlt_s = run.number("dlt_s", default=dlt_for_time_scale(time_scale), lo=0.0, lo_open=True, hi=10.0)
    tf_s = run.number("tf_s", lo=0.0, lo_open=True, hi=1.0e6)
    stop_alt = run.number("stop_altitude_ft", default=0.0, lo=-1.0e5)
    stop_vel = run.number("stop_velocity_fps", default=0.0, lo=0.0)
    dump = run.number("dump_interval_s", default=0.0, lo=0.0)
    model = run.string("model", choices=("hybrid", "3dof"), default="hybrid" if vehicle.kind == "file" else "3dof")
    fidelity = run.string("fidelity", choices=("1965", "ideal"), default="1965")
    howe = run.boolean("howe_compensation", False)
    analog_step_s = run.number("analog_step_s", default=DEFAULT_ANALOG_STEP_S, lo=0.0, lo_open=True, hi=0.01)
    converter_bits = run.number("converter_bits", default=14, lo=0, hi=52)
    run.done()
    if converter_bits != int(converter_bits):
        raise ScenarioError(f"run.converter_bits: must be a whole number (got {converter_bits:g})")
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

    guidance = _Section("guidance", doc.get("guidance"), required=False)
    profile = guidance.string("profile", default="none")
    guidance.done()
    if profile != "none" and not (PROFILES_DIR / f"{profile}.csv").is_file():
        raise ScenarioError(f"guidance.profile: no profile {profile!r} in {PROFILES_DIR}")

    disp = _Section("dispersion", doc.get("dispersion"), required=False)
    density_scale = disp.number("density_scale", default=1.0, lo=0.0, lo_open=True, hi=10.0)
    cl_scale = disp.number("cl_scale", default=1.0, lo=0.0, hi=10.0)
    cd_scale = disp.number("cd_scale", default=1.0, lo=0.0, hi=10.0)
    tdot_bias = disp.number("tdot_sensor_bias_R_s", default=0.0, lo=-20.0, hi=20.0)
    disp.done()

    ctl = _Section("control", doc.get("control"), required=False)
    control = {
        "mode": ctl.string("mode", choices=("auto", "manual", "fixed"), default="auto"),
        "alpha_deg": ctl.number("alpha_deg", default=initial.alpha_deg, lo=-180.0, hi=180.0),
        "bank_deg": ctl.number("bank_deg", default=initial.bank_deg, lo=-180.0, hi=180.0),
        "tdot_cmd_R_s": ctl.number("tdot_cmd_R_s", default=0.0, lo=-50.0, hi=50.0),
        "bank_trim_deg": ctl.number("bank_trim_deg", default=0.0, lo=-90.0, hi=90.0),
        "trfcs": ctl.string("trfcs", default="trfcs"),
        "guidance": ctl.boolean("guidance", True),  # false: the guidance loops open (profile tool)
    }
    ctl.done()
    if model == "3dof" and "control" in doc and control["mode"] != "fixed":
        raise ScenarioError("control.mode: the 3dof model holds the attitude; use mode = \"fixed\" or run.model = \"hybrid\"")
    if model == "3dof" and tdot_bias != 0.0:
        raise ScenarioError("dispersion.tdot_sensor_bias_R_s: the 3dof model has no temperature sensor "
                            "(use model = \"hybrid\")")
    events = parse_events(doc.get("events", []), tf_s=tf_s, model=model)

    return Scenario(
        name=str(doc.get("title", name)),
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


def load_scenario(path_or_name) -> Scenario:
    path = resolve_scenario_path(path_or_name)
    return scenario_from_dict(read_toml(path, "scenario", ScenarioError), name=path.stem)
