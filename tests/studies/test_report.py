"""Reports: a batch folder and a sweep folder give their PNGs and a report.md that links them;
a folder that is neither is refused with a clear error. (What the figures show is checked by
eye and described in docs/studies.md; here only that they are made, non-empty PNGs.)"""

from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from sim_core.batch import run_batch, write_outputs  # noqa: E402
from sim_core.scenario import scenario_from_dict  # noqa: E402
from sim_core.studies.report import corridor_lines, report_dir  # noqa: E402
from sim_core.studies.sweep import run_sweep, spec_from_dict  # noqa: E402
from tests.studies.test_sweep import BASE  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _pngs_linked(out, names):
    md = (out / "report.md").read_text()
    for name in names:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
        assert f"({name})" in md
    return md


def test_run_report(tmp_path):
    res = run_batch(scenario_from_dict(copy.deepcopy(BASE)))
    write_outputs(res, tmp_path)
    report_dir(tmp_path)
    _pngs_linked(tmp_path, ("corridor.png", "time_histories.png", "ground_track.png"))


def test_sweep_report(tmp_path):
    spec = spec_from_dict({"base": BASE, "kind": "footprint", "footprint": {"bank_deg": [-40.0, 0.0, 40.0]}})
    run_sweep(spec, tmp_path, serial=True, progress=False)
    report_dir(tmp_path)
    _pngs_linked(tmp_path, ("footprint.png", "range_crossrange.png"))


def test_monte_carlo_report_gives_statistics_and_dispersions(tmp_path):
    """The statistics in report.md are those of results.csv, recomputed here with the
    standard library (statistics.mean / stdev), independently of the report's numpy."""
    import statistics

    from sim_core.studies.report import result_statistics
    from sim_core.studies.sweep import read_results

    spec = spec_from_dict({"base": BASE, "kind": "monte_carlo", "monte_carlo": {
        "n": 24, "seed": 5, "dispersions": {"initial.flight_path_deg": {"sigma": 0.1},
                                            "dispersion.density_scale": {"sigma": 0.05}}}})
    run_sweep(spec, tmp_path, serial=True, progress=False)
    report_dir(tmp_path)
    md = _pngs_linked(tmp_path, ("footprint.png", "range_crossrange.png", "dispersion.png"))
    rows = read_results(tmp_path / "results.csv")
    stats = result_statistics(rows)
    for col in ("peak_Ts_R", "final_rtg_nm", "end_time_s"):
        values = [r[col] for r in rows]
        assert stats[col]["n"] == 24
        assert stats[col]["mean"] == pytest.approx(statistics.mean(values), rel=1e-12)
        assert stats[col]["std"] == pytest.approx(statistics.stdev(values), rel=1e-9)
        assert stats[col]["min"] == min(values) and stats[col]["max"] == max(values)
        assert f"| `{col}` | 24 | {statistics.mean(values):.4g} |" in md
    assert stats["peak_Ts_R"]["std"] > 0.0  # the dispersions did disperse


def test_corridor_equilibrium_glide_balances_lift():
    """At the equilibrium-glide altitude, q S C_L = m (g - V^2/r) within the 250-ft altitude
    grid's interpolation (log-linear in rho: ~1e-3 relative)."""
    from sim_core.digital.atmosphere import us1962

    v = np.array([10000.0, 20000.0])
    lines = corridor_lines(v, 6309.43, 2690.0, cls=(0.8,))
    h = lines["equilibrium glide C_L = 0.8"]
    r = 20925646.33 + 250000.0
    g = 1.4076443e16 / r**2
    for vi, hi in zip(v, h):
        lift = 0.5 * us1962(hi).rho_slug_ft3 * vi**2 * 2690.0 * 0.8
        assert lift == pytest.approx(6309.43 * (g - vi**2 / r), rel=2e-3)


def test_report_refuses_a_folder_without_results(tmp_path):
    with pytest.raises(ValueError, match="neither telemetry.csv"):
        report_dir(tmp_path)
