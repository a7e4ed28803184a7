"""The schema layer (sim_core/schemas/): each kind of input file refuses an unknown key, a wrong
type, an out-of-range number, a missing required key, inf and nan, through its real loader, each
problem one line naming the key path; the JSON Schemas are valid Draft 2020-12, the shipped
copies in assets/schemas/ are up to date, and every shipped file names its schema and validates
against it (both the JSON Schema, as an editor checks it, and the loader)."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator

from sim_core.machine import load_trfcs
from sim_core.scenario import ScenarioError, load_scenario, scenario_from_dict
from sim_core.schemas import KINDS, json_schema
from sim_core.studies import optimize
from sim_core.studies.sweep import SweepError, load_spec, spec_from_dict
from sim_core.vehicle import load_vehicle
from tests.reference.toml_writer import to_toml
from tools.make_schemas import directive, schema_path, shipped_files

ROOT = Path(__file__).resolve().parents[1]
DELETE = object()


def _toml(path):
    return tomllib.loads(Path(path).read_text())


def _set(doc, path, value):
    *parents, last = path
    for key in parents:
        doc = doc.setdefault(key, {}) if isinstance(doc, dict) else doc[key]
    if value is DELETE:
        del doc[last]
    else:
        doc[last] = value


def _load_scenario(doc, tmp_path):
    return scenario_from_dict(doc)


def _load_vehicle(doc, tmp_path):
    path = tmp_path / "vehicle.toml"
    path.write_text(to_toml(doc))
    return load_vehicle(path)


def _load_trfcs(doc, tmp_path):
    path = tmp_path / "law.toml"
    path.write_text(to_toml(doc))
    return load_trfcs(str(path))


def _load_sweep(doc, tmp_path):
    return spec_from_dict(doc)


def _load_optimize(doc, tmp_path):
    return optimize.spec_from_dict(doc)


GOOD = {
    "scenario": (lambda: _toml(ROOT / "assets/scenarios/nominal.toml"), _load_scenario, ScenarioError),
    "vehicle": (lambda: _toml(ROOT / "assets/vehicles/trfcs_glider.toml"), _load_vehicle, ValueError),
    "trfcs": (lambda: _toml(ROOT / "assets/trfcs.toml"), _load_trfcs, ValueError),
    "sweep": (lambda: _toml(ROOT / "assets/sweeps/grid_entry_corridor.toml"), _load_sweep, SweepError),
    "optimize": (lambda: _toml(ROOT / "assets/optimize/corridor.toml"), _load_optimize, optimize.OptimizeError),
}

# (kind, what, key path in the document, value, the key path the message must name)
CASES = [
    ("scenario", "unknown key", ("run", "tf"), 10.0, "run.tf"),
    ("scenario", "wrong type", ("initial", "heading_deg"), "east", "initial.heading_deg"),
    ("scenario", "out of range", ("dispersion", "cl_scale"), 11.0, "dispersion.cl_scale"),
    ("scenario", "missing", ("initial", "velocity_fps"), DELETE, "initial.velocity_fps"),
    ("scenario", "inf", ("target", "longitude_deg"), math.inf, "target.longitude_deg"),
    ("scenario", "nan", ("control", "tdot_cmd_R_s"), math.nan, "control.tdot_cmd_R_s"),
    ("vehicle", "unknown key", ("jets", "jet2", "thrust"), 1.0, "jets.jet2.thrust"),
    ("vehicle", "wrong type", ("fg2", "cm", "curves", 3, 5), True, "fg2.cm.curves[3][5]"),
    ("vehicle", "out of range", ("jets", "jet4", "thrust_lbf"), -1.0, "jets.jet4.thrust_lbf"),
    ("vehicle", "missing", ("surfaces", "da_rate_max_deg_s"), DELETE, "surfaces.da_rate_max_deg_s"),
    ("vehicle", "inf", ("rudder", "cn_dr_per_rad"), -math.inf, "rudder.cn_dr_per_rad"),
    ("vehicle", "nan", ("fg1", "cl_da_per_rad", "values", 0), math.nan, "fg1.cl_da_per_rad.values[0]"),
    ("trfcs", "misspelt gain", ("pitch", "k_nz_deg_per_gee"), 30.0, "pitch.k_nz_deg_per_gee"),
    ("trfcs", "wrong type", ("lateral", "k1"), "-1.5", "lateral.k1"),
    ("trfcs", "out of range", ("actuators", "tau_s"), 0.0, "actuators.tau_s"),
    ("trfcs", "missing", ("guidance", "k_cr_deg_per_nm"), DELETE, "guidance.k_cr_deg_per_nm"),
    ("trfcs", "inf", ("jets", "qbar_max_psf"), math.inf, "jets.qbar_max_psf"),
    ("trfcs", "nan", ("pitch", "schedule", "alpha_max", 2), math.nan, "pitch.schedule.alpha_max[2]"),
    ("trfcs", "negative cross-range gain scale", ("pitch", "schedule", "cross_range_gain_scale", 3), -0.5,
     "pitch.schedule.cross_range_gain_scale[3]"),
    ("sweep", "unknown key", ("grid_size",), 3, "grid_size"),
    ("sweep", "wrong type", ("save_telemetry",), 1, "save_telemetry"),
    ("sweep", "out of range", ("grid", "initial.velocity_fps"), {"start": 1.0, "stop": 2.0, "step": -1.0},
     'grid."initial.velocity_fps".step'),
    ("sweep", "missing", ("kind",), DELETE, "kind"),
    ("sweep", "inf", ("grid", "initial.velocity_fps"), {"start": 23000.0, "stop": math.inf, "step": 100.0},
     'grid."initial.velocity_fps".stop'),
    ("sweep", "nan", ("grid", "initial.flight_path_deg", 1), math.nan, 'grid."initial.flight_path_deg"[1]'),
    ("optimize", "unknown key", ("constraints", "max.rise_ft", "maximum"), 1.0, 'constraints."max.rise_ft".maximum'),
    ("optimize", "wrong type", ("trials",), "30", "trials"),
    ("optimize", "out of range", ("seed",), -1, "seed"),
    ("optimize", "missing", ("objective", "minimize"), DELETE, "objective.minimize"),
    ("optimize", "inf", ("parameters", "pitch.nz_limit_g", "high"), math.inf, 'parameters."pitch.nz_limit_g".high'),
    ("optimize", "nan", ("penalty",), math.nan, "penalty"),
    ("optimize", "unknown constraint key", ("constraints", "max.peak_Ts"), {"max": 1.0}, 'constraints."max.peak_Ts"'),
    ("optimize", "out of range bound", ("constraints", "max.rise_ft", "scale"), 0.0, 'constraints."max.rise_ft".scale'),
]


@pytest.mark.parametrize("kind, what, path, value, key", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_each_kind_refuses_naming_the_key_path(tmp_path, kind, what, path, value, key):
    make, load, error = GOOD[kind]
    load(make(), tmp_path)  # the unmutated document loads
    doc = copy.deepcopy(make())
    _set(doc, path, value)
    with pytest.raises(error) as info:
        load(doc, tmp_path)
    lines = str(info.value).splitlines()
    assert len(lines) == 1, lines
    assert f"{key}: " in lines[0], lines[0]
    reason = lines[0].split(f"{key}: ", 1)[1]
    assert reason, lines[0]
    if what == "inf" or what == "nan":
        assert "finite" in reason, lines[0]
    if what.endswith("unknown key") or what == "misspelt gain":
        assert "unknown key" in reason


def test_several_problems_are_several_lines(tmp_path):
    doc = _toml(ROOT / "assets/trfcs.toml")
    doc["pitch"]["k_nz_deg_per_gee"] = 1.0
    doc["lateral"]["k2"] = math.nan
    del doc["jets"]["pwm_period_s"]
    with pytest.raises(ValueError) as info:
        _load_trfcs(doc, tmp_path)
    lines = str(info.value).splitlines()
    assert len(lines) == 3, lines
    for key in ("pitch.k_nz_deg_per_gee", "lateral.k2", "jets.pwm_period_s"):
        assert sum(f": {key}: " in line for line in lines) == 1, (key, lines)
        assert all(line.startswith("control-law file law.toml: ") for line in lines)


def test_huge_sweep_range_is_refused_before_any_list():
    doc = _toml(ROOT / "assets/sweeps/grid_entry_corridor.toml")
    doc["grid"]["initial.velocity_fps"] = {"start": 0.0, "stop": 1.0e15, "step": 1.0e-3}
    with pytest.raises(SweepError, match=r'grid\."initial\.velocity_fps": \(stop - start\) / step gives 1e\+18 values'):
        spec_from_dict(doc)


def test_control_law_keys_all_reach_the_machine():
    """Every declared gain sets its analog parameter, so none can fall back silently."""
    from sim_core.analog import params as A
    from sim_core.schemas.control_law import To, ControlLawFile

    values, _, _ = load_trfcs("trfcs")
    declared = [m.index for section in ControlLawFile.model_fields.values()
                for info in section.annotation.model_fields.values() for m in info.metadata if isinstance(m, To)]
    assert sorted(values) == sorted(declared) and len(set(declared)) == len(declared)
    doc = _toml(ROOT / "assets/trfcs.toml")
    assert values[A.AP_K_NZ] == math.radians(doc["pitch"]["k_nz_deg_per_g"])


@pytest.mark.parametrize("kind", list(KINDS))
def test_schema_is_valid_draft_2020_12_and_shipped_up_to_date(kind):
    schema = json_schema(kind)
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert json.loads(schema_path(kind).read_text()) == schema, "run tools/make_schemas.py"


def test_cli_prints_each_schema():
    for kind in (*KINDS, "control-law"):
        proc = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), "schema", kind], capture_output=True,
                              text=True, timeout=60, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr
        schema = json.loads(proc.stdout)
        Draft202012Validator.check_schema(schema)
        assert schema == json_schema(kind)
    proc = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), "schema", "bogus"], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("error: schema: unknown kind 'bogus'") and len(proc.stderr.splitlines()) == 1


SHIPPED = list(shipped_files())


def test_every_kind_has_shipped_files():
    assert {kind for kind, _ in SHIPPED} == set(KINDS)
    assert len(SHIPPED) >= 20


@pytest.mark.parametrize("kind, path", SHIPPED, ids=[p.relative_to(ROOT).as_posix() for _, p in SHIPPED])
def test_shipped_file_names_its_schema_and_validates(kind, path):
    first = path.read_text().splitlines()[0]
    assert first == directive(kind, path)
    target = (path.parent / first.split(" ", 1)[1]).resolve()
    assert target == schema_path(kind).resolve() and target.is_file()
    errors = sorted(Draft202012Validator(json.loads(target.read_text())).iter_errors(_toml(path)), key=str)
    assert not errors, [e.message for e in errors]
    {"scenario": load_scenario, "vehicle": load_vehicle, "trfcs": lambda p: load_trfcs(str(p)),
     "sweep": load_spec, "optimize": optimize.load_spec}[kind](path)


def test_json_schema_refuses_what_the_loader_refuses():
    """The editor's check and the loader's agree on the basic refusals."""
    schema = json_schema("scenario")
    doc = _toml(ROOT / "assets/scenarios/nominal.toml")
    v = Draft202012Validator(schema)
    assert v.is_valid(doc)
    for path, value in ((("run", "tf"), 1.0), (("initial", "heading_deg"), "east"),
                        (("dispersion", "cl_scale"), 11.0), (("initial", "velocity_fps"), DELETE)):
        bad = copy.deepcopy(doc)
        _set(bad, path, value)
        assert not v.is_valid(bad), path


def test_optimize_table_keys_are_checked_by_the_loader_and_the_editor():
    """A constraint's STAT.METRIC and a parameter's SECTION.KEY are keys of their tables: both the
    loader and the JSON Schema (patternProperties, nothing else allowed) refuse a bad one."""
    doc = _toml(ROOT / "assets/optimize/corridor.toml")
    v = Draft202012Validator(json_schema("optimize"))
    assert v.is_valid(doc)
    for table, key, value, reason in (
            ("constraints", "max.peak_Ts", {"max": 1.0}, "must be STAT.METRIC, STAT one of max, min"),
            ("parameters", "pitch", {"low": 0.0, "high": 1.0}, "must be SECTION.KEY, SECTION.KEY[i] or SECTION.KEY[+]")):
        bad = copy.deepcopy(doc)
        bad[table][key] = value
        assert not v.is_valid(bad), key
        with pytest.raises(optimize.OptimizeError) as info:
            optimize.spec_from_dict(bad)
        quoted = f'"{key}"' if "." in key else key
        assert len(info.value.problems) == 1, info.value.problems
        assert info.value.problems[0].startswith(f"{table}.{quoted}: {reason}"), info.value.problems
        assert info.value.problems[0].endswith(f"(got {key!r})"), info.value.problems
