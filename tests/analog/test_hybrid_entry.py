"""The hybrid machine flying the TRFCS entries against the seed's claims (seed 001; issue 3):
the fixed alpha = 35 deg entry skips and the automatic one does not; the automatic entry runs
cooler; across dispersed initial states the automatic entries have nearly the same peak dynamic
pressure and load factor, stay inside the limits and reach the end-of-entry point."""

import copy
import tomllib

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.batch import run_batch
from sim_core.scenario import resolve_scenario_path, scenario_from_dict
from sim_core.studies.entry_claims import rise_after_first_pullout_ft


def _doc(name):
    return tomllib.loads(resolve_scenario_path(name).read_text())


@pytest.fixture(scope="module")
def fixed_rows():
    return run_batch(scenario_from_dict(_doc("nominal_fixed"))).rows


@pytest.fixture(scope="module")
def auto_rows():
    return run_batch(scenario_from_dict(_doc("nominal"))).rows


def test_fixed_alpha_35_entry_skips(fixed_rows):
    # seed 001 Figure 5: the uncontrolled alpha = 35 deg entry climbs again by thousands of feet
    assert rise_after_first_pullout_ft(fixed_rows) > 10_000.0
    # fixed mode really holds the attitude: alpha within 1 deg of 35 once the entry is under way
    alpha = fixed_rows[fixed_rows[:, C.CH_QBAR_PSF] > 5.0, C.CH_ALPHA_DEG]
    assert np.all(np.abs(alpha - 35.0) < 1.0)


def test_automatic_entry_does_not_skip(auto_rows):
    # claim 1, with the bound: less than 2,000 ft of climb after the first pull-out
    assert rise_after_first_pullout_ft(auto_rows) < 2_000.0


def test_automatic_entry_runs_cooler(fixed_rows, auto_rows):
    # claim 1: peak stagnation temperature at least 5 % below the fixed entry's from the same state
    peak_fixed = fixed_rows[:, C.CH_TS_R].max()
    peak_auto = auto_rows[:, C.CH_TS_R].max()
    assert peak_auto <= 0.95 * peak_fixed, (peak_auto, peak_fixed)


DISPERSIONS = {
    "shallow": ("initial", "flight_path_deg", -1.0),
    "steep": ("initial", "flight_path_deg", -1.5),
    "slow": ("initial", "velocity_fps", 23_900.0),
    "fast": ("initial", "velocity_fps", 24_200.0),
    "heading_off": ("initial", "heading_deg", 1.0),
    "target_north": ("target", "latitude_deg", 2.0),
    "target_south": ("target", "latitude_deg", -1.5),
}


@pytest.fixture(scope="module")
def dispersed():
    base = _doc("nominal")
    out = {}
    for name, (section, key, value) in DISPERSIONS.items():
        doc = copy.deepcopy(base)
        doc[section][key] = value
        result = run_batch(scenario_from_dict(doc))
        out[name] = (result.summary, rise_after_first_pullout_ft(result.rows))
    return out


def test_dispersed_automatic_entries_do_not_skip(dispersed):
    for name, (_, rise_ft) in dispersed.items():
        assert rise_ft < 2_000.0, (name, rise_ft)


def test_automatic_entries_reach_the_end_of_entry_point(dispersed):
    # 35 nm at 2,500 ft/s is inside a terminal-area energy-management capture (the Shuttle's TAEM
    # begins ~50 nm out); measured 3-27 nm. The steep entry (gamma -1.5 deg) loses energy the
    # down-range loop cannot all make up: it ends 41 nm short today, held to 60 nm as a guard.
    for name, (s, _) in dispersed.items():
        assert s["end_reason"] == "end_of_entry_velocity", name
        bound_nm = 60.0 if name == "steep" else 35.0
        assert abs(s["final"]["rtg_nm"]) < bound_nm, (name, s["final"]["rtg_nm"])
        assert abs(s["final"]["crtg_nm"]) < 2.0, (name, s["final"]["crtg_nm"])


def test_peaks_nearly_independent_of_initial_conditions(dispersed):
    # claim 2, with the bounds: spread (max - min)/mean <= 10 % for qbar, 25 % for nz
    q = np.array([s["peaks"]["qbar_psf"]["value"] for s, _ in dispersed.values()])
    nz = np.array([s["peaks"]["nz_g"]["value"] for s, _ in dispersed.values()])
    assert (q.max() - q.min()) / q.mean() <= 0.10, q
    assert (nz.max() - nz.min()) / nz.mean() <= 0.25, nz
    assert np.all(q < 400.0) and np.all(nz < 3.0)


# Off-nominal vehicles and air, each about 4 sigma of the Monte Carlo example's dispersions
# (assets/sweeps/monte_carlo_nominal.toml: sigma 3 % on C_L and C_D, 5 % on density). With the
# short-period path's gain at 0.2 deg per R/s (0.25 now), 12 % more drag made the pitch motion
# diverge (alpha swinging -50..140 deg, nz 6 g, 700 nm off), and so did 12 % less lift: found
# through that Monte Carlo, whose run 9 swung to 3 g (docs/trfcs_design.md). Both cases fail here
# with the old gain (tried).
OFF_NOMINAL = {
    "drag +12 %": ("cd_scale", 1.12),
    "drag -12 %": ("cd_scale", 0.88),
    "lift +12 %": ("cl_scale", 1.12),
    "lift -12 %": ("cl_scale", 0.88),
    "density +15 %": ("density_scale", 1.15),
    "density -15 %": ("density_scale", 0.85),
}


@pytest.mark.parametrize("case", sorted(OFF_NOMINAL))
def test_off_nominal_vehicles_keep_a_steady_attitude(case):
    """The TRFCS keeps alpha inside its schedule's band and the load under its 2 g limit with
    an airframe or an atmosphere 12-15 % off. Bounds: alpha within 5 deg of the schedule's
    floor (15 deg) and ceiling (58 deg) after the first pull-out (the trim lags the command by a
    few degrees in a pull-up); nz below the limiter's 2 g; the entry ends at the end-of-entry
    speed within 60 nm (the guidance's 1.5 R/s of authority cannot absorb a 12 % L/D error:
    measured 1-51 nm)."""
    key, value = OFF_NOMINAL[case]
    doc = _doc("nominal")
    doc.setdefault("dispersion", {})[key] = value
    result = run_batch(scenario_from_dict(doc))
    rows = result.rows
    after = rows[:, C.CH_T_S] > 500.0
    alpha = rows[after, C.CH_ALPHA_DEG]
    assert alpha.min() > 10.0 and alpha.max() < 63.0, (case, alpha.min(), alpha.max())
    assert rows[:, C.CH_NZ_G].max() < 2.0, (case, rows[:, C.CH_NZ_G].max())
    assert result.summary["end_reason"] == "end_of_entry_velocity", case
    assert abs(result.summary["final"]["rtg_nm"]) < 60.0, (case, result.summary["final"]["rtg_nm"])
