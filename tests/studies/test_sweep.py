"""Sweeps (issue 7): the results table does not depend on how the runs were scheduled.

Every comparison here is exact (==, row for row, cell for cell): the runs are the same
deterministic numba kernels on the same machine whichever process flies them, and the CSV
cells are repr(float), which round-trips exactly. Any difference is a bug (a run flown with
other inputs, a row lost or duplicated on resume), not rounding, so no tolerance is allowed.
The 3dof runs fly in fans (sim_core.digital.fan) of whatever size the chunking gives: a run
flown in a fan of 1 and in a fan of 10 gives the same row to the bit.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim_core.studies.sweep import SweepError, load_spec, read_results, run_sweep, spec_from_dict

ROOT = Path(__file__).resolve().parents[2]

BASE = {
    "title": "short_fp",
    "initial": {"altitude_ft": 400000.0, "latitude_deg": 0.0, "longitude_deg": 0.0, "velocity_fps": 24000.0,
                "flight_path_deg": -1.2, "heading_deg": 0.0, "alpha_deg": 35.0},
    "target": {"latitude_deg": 0.0, "longitude_deg": 75.0},
    "vehicle": {"file": "trfcs_glider"},
    "run": {"model": "3dof", "time_scale": 20, "tf_s": 4000.0, "stop_altitude_ft": 80000.0,
            "stop_velocity_fps": 2500.0},
}


def footprint_spec(banks=(-60.0, -30.0, 0.0, 30.0, 60.0), alphas=(25.0, 35.0)):
    return spec_from_dict({"title": "fp", "base": BASE, "kind": "footprint",
                           "footprint": {"bank_deg": list(banks), "alpha_deg": list(alphas)}})


def table(path):
    return (Path(path) / "results.csv").read_text()


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    run_sweep(footprint_spec(), out, serial=True, progress=False)
    return table(out)


def test_footprint_rows_are_complete_and_sorted(serial_table, tmp_path):
    (tmp_path / "results.csv").write_text(serial_table)
    rows = read_results(tmp_path / "results.csv")
    assert [r["run_id"] for r in rows] == list(range(10))
    assert {(r["alpha_deg"], r["bank_deg"]) for r in rows} == {(a, b) for a in (25.0, 35.0)
                                                               for b in (-60.0, -30.0, 0.0, 30.0, 60.0)}
    for r in rows:
        assert r["end_reason"] in ("stop_altitude", "end_of_entry_velocity")
        assert np.isfinite(r["downrange_nm"]) and r["peak_qbar_psf"] > 0
    # positive bank turns right, i.e. south for an eastward start (the rotating Earth breaks
    # the mirror symmetry, so only the signs are checked)
    by = {(r["alpha_deg"], r["bank_deg"]): r for r in rows}
    assert by[(35.0, 60.0)]["crossrange_nm"] < 0 < by[(35.0, -60.0)]["crossrange_nm"]


def test_process_pool_equals_serial(serial_table, tmp_path):
    run_sweep(footprint_spec(), tmp_path, workers=2, progress=False, chunk=1)
    assert table(tmp_path) == serial_table


def test_dask_local_cluster_equals_process_pool(serial_table, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    pool_dir = tmp_path / "pool"
    run_sweep(footprint_spec(), pool_dir, workers=2, progress=False)
    assert table(pool_dir) == serial_table
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_sweep(footprint_spec(), tmp_path / "dask", scheduler=cluster.scheduler_address,
                  progress=False, chunk=1)
    assert table(tmp_path / "dask") == table(pool_dir)


def test_resume_after_deleting_rows_reproduces_the_table(serial_table, tmp_path):
    run_sweep(footprint_spec(), tmp_path, workers=2, progress=False)
    path = tmp_path / "results.csv"
    lines = path.read_text().splitlines(keepends=True)
    # drop three finished rows and tear the last one, as a kill mid-write would
    kept = [lines[0]] + [ln for i, ln in enumerate(lines[1:]) if i not in (1, 4, 8)]
    kept[-1] = kept[-1][: len(kept[-1]) // 2]
    path.write_text("".join(kept))
    outcome = run_sweep(footprint_spec(), tmp_path, workers=2, progress=False)
    assert outcome.ran == 4 and outcome.skipped == 6
    assert table(tmp_path) == serial_table


def test_resume_refuses_a_different_spec(tmp_path):
    run_sweep(footprint_spec(banks=(0.0,), alphas=(35.0,)), tmp_path, serial=True, progress=False)
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(footprint_spec(banks=(10.0,), alphas=(35.0,)), tmp_path, serial=True, progress=False)


def test_monte_carlo_draws_are_seeded_and_up_front():
    doc = {"title": "mc", "base": BASE, "kind": "monte_carlo",
           "monte_carlo": {"n": 6, "seed": 3, "dispersions": {
               "initial.flight_path_deg": {"sigma": 0.05},
               "dispersion.density_scale": {"half_width": 0.1}}}}
    a, b = spec_from_dict(doc), spec_from_dict(doc)
    assert [r.inputs for r in a.runs] == [r.inputs for r in b.runs]
    rng = np.random.default_rng(3)
    fpa = -1.2 + 0.05 * rng.standard_normal(6)
    dens = 1.0 + rng.uniform(-0.1, 0.1, 6)
    assert [r.inputs["initial.flight_path_deg"] for r in a.runs] == list(fpa)
    assert [r.inputs["dispersion.density_scale"] for r in a.runs] == list(dens)
    assert a.runs[2].doc["dispersion"]["density_scale"] == dens[2]


def test_grid_is_the_cartesian_product():
    spec = spec_from_dict({"base": BASE, "kind": "grid", "grid": {
        "initial.flight_path_deg": [-1.0, -1.5], "initial.velocity_fps": [23000.0, 23500.0, 24000.0]}})
    assert len(spec.runs) == 6
    assert spec.runs[4].inputs == {"initial.flight_path_deg": -1.5, "initial.velocity_fps": 23500.0}


def test_states_fly_each_table_and_keep_the_base_elsewhere():
    spec = spec_from_dict({"base": BASE, "kind": "states", "states": [
        {}, {"initial.flight_path_deg": -1.8, "initial.velocity_fps": 24450.0}, {"dispersion.cl_scale": 0.9}]})
    assert spec.input_columns == ("initial.flight_path_deg", "initial.velocity_fps", "dispersion.cl_scale")
    base = spec.runs[0].doc
    # an empty table is the base itself; a key another state changes keeps the base's value in the row
    assert spec.runs[0].inputs == {"initial.flight_path_deg": base["initial"]["flight_path_deg"],
                                   "initial.velocity_fps": base["initial"]["velocity_fps"], "dispersion.cl_scale": 1.0}
    assert spec.runs[1].doc["initial"]["flight_path_deg"] == -1.8 and spec.runs[1].doc["initial"]["velocity_fps"] == 24450.0
    assert spec.runs[1].inputs["dispersion.cl_scale"] == 1.0
    assert spec.runs[2].doc["dispersion"]["cl_scale"] == 0.9
    assert spec.runs[2].doc["initial"]["flight_path_deg"] == base["initial"]["flight_path_deg"]


@pytest.mark.parametrize("doc, message", [
    ({"base": BASE, "kind": "fan", "footprint": {}}, "kind: must be one of"),
    ({"base": BASE, "kind": "states", "states": []}, "states: .*at least 1"),
    ({"base": BASE, "kind": "states", "states": [{"initial.flight_path_deg": "steep"}]}, r"states\[0\]"),
    ({"base": BASE, "kind": "states", "states": [{"flight_path_deg": -1.0}]}, r"states\[0\].*must be SECTION.KEY"),
    ({"base": BASE, "kind": "states", "states": [{}, {"initial.flight_path_deg": 95.0}]}, "run 1 .*flight_path_deg: must be <= 90"),
    ({"base": BASE, "kind": "states", "states": [{}, {"initial.bank_deg": 5.0}]}, r"states\[0\]: no \"initial.bank_deg\""),
    ({"base": BASE, "kind": "footprint"}, r"\[footprint\]: section missing"),
    ({"base": BASE, "kind": "footprint", "footprint": {"bank": [0.0]}}, "footprint.bank: unknown key"),
    ({"base": BASE, "kind": "footprint", "footprint": {"bank_deg": [0.0, "x"]}}, r"footprint.bank_deg\[1\]"),
    ({"base": BASE, "kind": "footprint", "footprint": {"bank_deg": [0.0, 400.0]}}, "run 1 .*bank_deg: must be <= 180"),
    ({"base": "no_such_scenario", "kind": "grid", "grid": {"initial.h": [1.0]}}, "base: no scenario"),
    ({"base": BASE, "kind": "grid", "grid": {"initial.altitude": [1.0]}}, "initial.altitude: unknown key"),
    ({"base": BASE, "kind": "grid", "grid": {"altitude_ft": [1.0]}}, "must be SECTION.KEY"),
    ({"base": BASE, "kind": "monte_carlo", "monte_carlo": {"n": 0, "seed": 1, "dispersions": {}}}, "monte_carlo.n"),
    ({"base": BASE, "kind": "monte_carlo", "monte_carlo": {"n": 2, "seed": 1, "dispersions": {
        "initial.flight_path_deg": {"sigma": 0.1, "half_width": 0.1}}}}, "give sigma .*or half_width"),
    ({"base": BASE, "kind": "grid", "grid": {"initial.velocity_fps": [1.0]}, "model": "6dof"}, "model: must be"),
])
def test_bad_spec_names_the_key(doc, message):
    with pytest.raises(SweepError, match=message):
        spec_from_dict(doc)


def test_cli_bad_spec_exits_2_and_writes_nothing(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text('base = "nominal_3dof"\nkind = "footprint"\n[footprint]\nbank_deg = [0.0, 200.0]\n')
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), "sweep", str(spec), "--out", str(out)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: sweep spec bad.toml: run 1 (alpha_deg = 35, bank_deg = 200)")
    assert not out.exists()


def test_cli_sweep_writes_results(tmp_path):
    spec = tmp_path / "fp.toml"
    spec.write_text('base = "nominal_3dof"\nkind = "footprint"\n[footprint]\nbank_deg = [-30.0, 0.0, 30.0]\n')
    proc = subprocess.run([sys.executable, str(ROOT / "run_sim.py"), "sweep", str(spec), "--out", str(tmp_path / "o"),
                           "--workers", "2", "--no-progress"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert [r["bank_deg"] for r in read_results(tmp_path / "o" / "results.csv")] == [-30.0, 0.0, 30.0]


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[2] / "assets" / "sweeps").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_every_example_spec_loads_and_validates_its_runs(path):
    spec = load_spec(path)  # every run's scenario validated on the way
    assert spec.runs and len(spec.runs) == len({r.run_id for r in spec.runs})


def test_the_monte_carlo_example_disperses_the_sensor_bias():
    spec = load_spec("monte_carlo_nominal")
    column = next(c for c in spec.input_columns if "tdot_sensor_bias" in c)
    draws = np.array([r.inputs[column] for r in spec.runs])
    assert abs(draws.mean()) < 0.1 and 0.05 < draws.std() < 0.15  # sigma 0.1 R/s about 0, n = 32


def test_rows_flown_with_telemetry_agree_with_the_fan_rows(serial_table, tmp_path):
    """Kept telemetry needs every frame, so those runs fly one by one in run_batch; without it
    they fly in fans (sim_core.digital.fan). The two differ by rounding only: 1e-9 relative (on
    the scale of 1 for angles and nautical miles), as tests/digital/test_fan.py explains."""
    spec = spec_from_dict({"title": "fp", "base": BASE, "kind": "footprint", "save_telemetry": True,
                           "footprint": {"bank_deg": [-60.0, -30.0, 0.0, 30.0, 60.0], "alpha_deg": [25.0, 35.0]}})
    run_sweep(spec, tmp_path, serial=True, progress=False)
    (tmp_path / "fan.csv").write_text(serial_table)
    fan_rows, batch_rows = read_results(tmp_path / "fan.csv"), read_results(tmp_path / "results.csv")
    assert len(list((tmp_path / "runs").iterdir())) == len(batch_rows) == len(fan_rows) == 10
    for f, b in zip(fan_rows, batch_rows):
        assert f.keys() == b.keys()
        for key, value in f.items():
            if isinstance(value, str) or key == "run_id":
                assert value == b[key], key
            else:
                scale = 1.0 if key.endswith(("_deg", "_nm")) else 0.0
                assert abs(value - b[key]) <= 1e-9 * max(abs(value), abs(b[key]), scale), (key, value, b[key])
