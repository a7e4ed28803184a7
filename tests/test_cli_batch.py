"""The command line, as a user runs it: ``python run_sim.py batch SCENARIO.toml --out DIR``.

Good input writes DIR/telemetry.csv (a header of channel names, one row per digital frame) and
DIR/summary.json (end reason and time, the Earth constants, peaks, final state, wall time).
Bad input exits non-zero with exactly one ``error:`` line naming the key, and writes nothing:
a folder that did not exist is not created, and one that did keeps its files untouched.

Each case runs the real CLI in a subprocess on a short digital-only (3dof) scenario.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from sim_core import variables as C
from sim_core.digital.earth import WGS84_E2, WGS84_GM_FT3_S2, WGS84_J2, WGS84_OMEGA_RAD_S, WGS84_RE_FT
from sim_core.dos.modes import Mode

ROOT = Path(__file__).resolve().parents[1]
RUN_SIM = ROOT / "run_sim.py"
TIMEOUT_S = 120

REQUIRED_CHANNELS = ("t_s", "r_ft", "h_ft", "lat_deg", "lon_deg", "v_fps", "gamma_deg", "sigma_deg", "qbar_psf",
                     "nz_g", "Ts_R", "T_R", "Tdot_R_s", "qdot_btu_ft2s", "rtg_nm", "crtg_nm", "dr_err_nm",
                     "cr_err_nm", "alpha_deg", "beta_deg", "bank_deg", "mode")

from tests.short_scenario import BASE_TOML  # noqa: E402
DELETE = object()


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    raise TypeError(value)


def to_toml(doc: dict) -> str:
    """Enough TOML for these scenarios: top-level scalars, then tables of scalars."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for name, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"\n[{name}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def scenario_text(changes=()):
    doc = copy.deepcopy(tomllib.loads(BASE_TOML))
    for section, key, value in changes:
        if value is DELETE:
            del doc[section][key]
        else:
            doc.setdefault(section, {})[key] = value
    text = to_toml(doc)
    assert tomllib.loads(text) is not None  # the writer's own output must parse (nan included)
    return text


def run_cli(scenario_path, out_dir):
    return subprocess.run([sys.executable, str(RUN_SIM), "batch", str(scenario_path), "--out", str(out_dir)],
                          cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT_S)


def read_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    return header, rows


# ------------------------------------------------------------------------------------- good run


@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("good")
    scenario = base / "short.toml"
    scenario.write_text(scenario_text())
    out = base / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine\n")  # a file of the user's in DIR survives a good run
    proc = run_cli(scenario, out)
    assert proc.returncode == 0, proc.stderr
    header, rows = read_csv(out / "telemetry.csv")
    summary = json.loads((out / "summary.json").read_text())
    return dict(proc=proc, out=out, header=header, rows=rows, summary=summary)


def test_good_run_reports_on_stdout_not_stderr(good_run):
    proc = good_run["proc"]
    assert "error" not in proc.stderr.lower()
    assert "Traceback" not in proc.stderr
    assert "tf" in proc.stdout and str(good_run["out"]) in proc.stdout


def test_good_run_writes_only_its_run_folder(good_run):
    out = good_run["out"]
    assert sorted(p.name for p in out.iterdir()) == ["dump.txt", "journal.jsonl", "keep.txt", "summary.json",
                                                     "telemetry.csv", "telemetry.parquet"]
    assert (out / "keep.txt").read_text() == "mine\n"


def test_header_is_the_channel_names_and_has_every_required_channel(good_run):
    header = good_run["header"]
    assert header == list(C.CHANNEL_NAMES)
    assert len(set(header)) == len(header)
    for name in REQUIRED_CHANNELS:
        assert name in header, name
    # units in the names: each channel with a unit says it in a suffix
    for name in ("t_s", "r_ft", "h_ft", "lat_deg", "v_fps", "qbar_psf", "nz_g", "Ts_R", "Tdot_R_s",
                 "qdot_btu_ft2s", "rtg_nm"):
        assert C.BY_NAME[name].unit, name


def test_one_row_per_frame_spaced_dlt(good_run):
    header, rows, summary = good_run["header"], good_run["rows"], good_run["summary"]
    dlt = summary["dlt_s"]
    assert dlt == 1.0  # time_scale 20
    assert all(len(r) == len(header) for r in rows)
    t = [float(r[header.index("t_s")]) for r in rows]
    # the initial-condition row, then one per frame
    assert len(rows) == summary["frames"] + 1 == round(20.0 / dlt) + 1
    assert t[0] == 0.0
    for a, b in zip(t, t[1:]):
        assert b - a == pytest.approx(dlt, abs=1e-9)
    assert t[-1] == pytest.approx(summary["end_time_s"])


def test_mode_column_names_the_mode(good_run):
    header, rows = good_run["header"], good_run["rows"]
    modes = [r[header.index("mode")] for r in rows]
    assert set(modes) <= {m.name for m in Mode}
    assert modes[-1] == "END"
    assert set(modes[:-1]) == {"OP"}


def test_numeric_cells_are_finite_numbers(good_run):
    header, rows = good_run["header"], good_run["rows"]
    i_mode = header.index("mode")
    for r in rows:
        for i, cell in enumerate(r):
            if i != i_mode:
                assert math.isfinite(float(cell)), (header[i], cell)


def test_first_row_is_the_initial_state(good_run):
    header, rows = good_run["header"], good_run["rows"]
    first = dict(zip(header, rows[0]))
    assert float(first["h_ft"]) == pytest.approx(400000.0)
    assert float(first["v_fps"]) == pytest.approx(24000.0)
    assert float(first["gamma_deg"]) == pytest.approx(-1.2)
    assert float(first["alpha_deg"]) == pytest.approx(35.0)
    assert float(first["lat_deg"]) == 0.0 and float(first["lon_deg"]) == 0.0


def test_summary_has_every_field(good_run):
    s = good_run["summary"]
    for key in ("end_reason", "end_time_s", "earth", "peaks", "final", "wall_time_s", "times_real_time"):
        assert key in s, key
    for key in ("gm_ft3_s2", "j", "re_ft", "e2", "omega_rad_s"):
        assert key in s["earth"], key
    for key in ("Ts_R", "nz_g", "qbar_psf", "qdot_btu_ft2s"):
        assert set(s["peaks"][key]) >= {"value", "t_s"}, key
    for key in ("h_ft", "lat_deg", "lon_deg", "rtg_nm", "crtg_nm", "dr_err_nm", "cr_err_nm"):
        assert key in s["final"], key
    # the 20 s run ends on tf far from its target: the verdict says so, and why
    assert s["target"]["reached"] is False and "the run ended on tf" in s["target"]["reason"]


def test_summary_end_and_timing_are_sane(good_run):
    s = good_run["summary"]
    assert s["end_reason"] == "tf"
    assert s["end_time_s"] == pytest.approx(20.0)
    assert s["frames"] == 20
    assert s["wall_time_s"] > 0
    assert s["times_real_time"] > 1.0  # "as fast as possible": a 20 s flight takes well under 20 s
    assert s["times_real_time"] == pytest.approx(s["end_time_s"] / s["wall_time_s"], rel=1e-9)


def test_summary_earth_is_wgs84_with_seed_j(good_run):
    e = good_run["summary"]["earth"]
    assert e["gm_ft3_s2"] == WGS84_GM_FT3_S2
    assert e["re_ft"] == WGS84_RE_FT
    assert e["e2"] == WGS84_E2
    assert e["omega_rad_s"] == WGS84_OMEGA_RAD_S
    assert e["j"] == pytest.approx(1.5 * WGS84_J2, rel=1e-14)
    assert e["j"] == pytest.approx(1.5 * 1.08262982e-3, rel=1e-14)


def test_summary_peaks_match_the_telemetry(good_run):
    header, rows, s = good_run["header"], good_run["rows"], good_run["summary"]
    col = {name: [float(r[header.index(name)]) for r in rows] for name in header if name != "mode"}
    t = col["t_s"]
    for key in ("Ts_R", "nz_g", "qbar_psf", "qdot_btu_ft2s"):
        peak = s["peaks"][key]
        assert peak["value"] == pytest.approx(max(col[key]), rel=1e-12), key
        assert 0.0 <= peak["t_s"] <= s["end_time_s"]
        assert col[key][t.index(peak["t_s"])] == pytest.approx(peak["value"], rel=1e-12)
    # a descending entry heats up and loads up: the peaks are positive
    assert s["peaks"]["Ts_R"]["value"] > 0 and s["peaks"]["qbar_psf"]["value"] > 0


def test_summary_final_matches_the_last_row(good_run):
    header, rows, s = good_run["header"], good_run["rows"], good_run["summary"]
    last = dict(zip(header, rows[-1]))
    for key, value in s["final"].items():
        assert value == pytest.approx(float(last[key]), rel=1e-12, abs=1e-12), key
    f = s["final"]
    assert 80000.0 < f["h_ft"] < 400000.0  # descended, not yet at the stop altitude
    assert 0.0 < f["lon_deg"] < 75.0  # flying east toward the target
    assert f["lat_deg"] == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < f["rtg_nm"] < 75.0 * 60.0 + 1.0  # less than the 75 deg of arc it started with


def test_fine_time_scale_rows_are_spaced_its_dlt(tmp_path):
    scenario = tmp_path / "real_time.toml"
    scenario.write_text(scenario_text([("run", "time_scale", 1), ("run", "tf_s", 2.0)]))
    out = tmp_path / "out"
    proc = run_cli(scenario, out)
    assert proc.returncode == 0, proc.stderr
    header, rows = read_csv(out / "telemetry.csv")
    summary = json.loads((out / "summary.json").read_text())
    dlt = summary["dlt_s"]
    assert dlt == pytest.approx(0.1)
    t = [float(r[0]) for r in rows]
    assert len(rows) == summary["frames"] + 1 == 21
    for a, b in zip(t, t[1:]):
        assert b - a == pytest.approx(dlt, abs=1e-9)


def test_summary_reports_the_earth_actually_used(tmp_path):
    scenario = tmp_path / "round.toml"
    scenario.write_text(scenario_text([("earth", "model", "spherical_nonrotating"), ("run", "tf_s", 5.0)]))
    out = tmp_path / "out"
    proc = run_cli(scenario, out)
    assert proc.returncode == 0, proc.stderr
    e = json.loads((out / "summary.json").read_text())["earth"]
    assert e["model"] == "spherical_nonrotating"
    assert e["j"] == 0.0 and e["e2"] == 0.0 and e["omega_rad_s"] == 0.0
    assert e["gm_ft3_s2"] == WGS84_GM_FT3_S2 and e["re_ft"] == WGS84_RE_FT


# -------------------------------------------------------------------------------------- bad input

UNPARSABLE = "[initial\naltitude_ft = 400000.0\n"

# (id, scenario text, a string the one error line must contain)
BAD_INPUT = [
    ("missing_altitude", scenario_text([("initial", "altitude_ft", DELETE)]), "initial.altitude_ft"),
    ("missing_tf", scenario_text([("run", "tf_s", DELETE)]), "run.tf_s"),
    ("wrong_type_vehicle_file", scenario_text([("vehicle", "file", 3)]), "vehicle.file"),
    ("negative_altitude", scenario_text([("initial", "altitude_ft", -5.0)]), "initial.altitude_ft"),
    ("latitude_120", scenario_text([("initial", "latitude_deg", 120.0)]), "initial.latitude_deg"),
    ("unknown_vehicle", scenario_text([("vehicle", "file", "no_such_glider")]), "vehicle.file"),
    ("vehicle_name_with_suffix", scenario_text([("vehicle", "file", "trfcs_glider.toml")]), "vehicle.file"),
    ("unparsable_toml", UNPARSABLE, "bad.toml"),
    ("unknown_key", scenario_text([("initial", "betta_deg", 0.0)]), "initial.betta_deg"),
    ("unknown_run_key", scenario_text([("run", "foo", 1)]), "run.foo"),
    ("unknown_section", scenario_text([("bogus", "x", 1)]), "bogus"),
    ("velocity_nan", scenario_text([("initial", "velocity_fps", math.nan)]), "initial.velocity_fps"),
    ("velocity_bool", scenario_text([("initial", "velocity_fps", True)]), "initial.velocity_fps"),
    ("time_scale_5", scenario_text([("run", "time_scale", 5)]), "run.time_scale"),
    ("tf_zero", scenario_text([("run", "tf_s", 0.0)]), "run.tf_s"),
    ("heading_east", scenario_text([("initial", "heading_deg", "east")]), "initial.heading_deg"),
    ("above_escape", scenario_text([("initial", "velocity_fps", 60000.0)]), "initial.velocity_fps"),
]


def assert_one_error_line(proc, must_contain):
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), lines[0]
    assert must_contain in lines[0], lines[0]
    assert len(lines[0]) > len("error: ") + len(must_contain) + 5  # a reason, not just the key


def snapshot(folder: Path):
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.mark.parametrize("text, must_contain", [c[1:] for c in BAD_INPUT], ids=[c[0] for c in BAD_INPUT])
def test_bad_input_one_error_line_and_existing_folder_untouched(tmp_path, text, must_contain):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("do not touch\n")
    (out / "telemetry.csv").write_text("an earlier run's telemetry\n")
    (out / "summary.json").write_text('{"earlier": true}\n')
    before = snapshot(out)
    proc = run_cli(scenario, out)
    assert_one_error_line(proc, must_contain)
    assert snapshot(out) == before


@pytest.mark.parametrize("case", ["latitude_120", "unparsable_toml", "unknown_vehicle", "velocity_nan"])
def test_bad_input_creates_no_folder(tmp_path, case):
    _, text, must_contain = next(c for c in BAD_INPUT if c[0] == case)
    scenario = tmp_path / "bad.toml"
    scenario.write_text(text)
    out = tmp_path / "nested" / "out"
    proc = run_cli(scenario, out)
    assert_one_error_line(proc, must_contain)
    assert not (tmp_path / "nested").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_several_bad_fields_give_one_line_each(tmp_path):
    scenario = tmp_path / "bad.toml"
    scenario.write_text(scenario_text([("initial", "latitude_deg", 120.0), ("initial", "altitude_ft", -5.0),
                                       ("initial", "heading_deg", "east")]))
    out = tmp_path / "out"
    proc = run_cli(scenario, out)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 3 and all(line.startswith("error: ") for line in lines), proc.stderr
    for key in ("initial.latitude_deg", "initial.altitude_ft", "initial.heading_deg"):
        assert sum(key in line for line in lines) == 1
    assert not out.exists()


def test_missing_scenario_file(tmp_path):
    out = tmp_path / "out"
    proc = run_cli(tmp_path / "no_such_scenario.toml", out)
    assert_one_error_line(proc, "no_such_scenario.toml")
    assert not out.exists()


def test_out_that_is_a_file_is_refused_cleanly(tmp_path):
    scenario = tmp_path / "short.toml"
    scenario.write_text(scenario_text())
    out = tmp_path / "out"
    out.write_text("a file, not a folder\n")
    proc = run_cli(scenario, out)
    assert_one_error_line(proc, "--out")
    assert out.read_text() == "a file, not a folder\n"
