"""A sample of the issue's corridor Monte Carlo (assets/sweeps/monte_carlo_corridor.toml: C_L and
C_D +-10 %, density +-15 %, the nominal's initial-state and sensor dispersions), flown as the sweep
flies it, through the hybrid fan: its first 32 runs with the shipped TRFCS. The whole 1,000 takes
2 min on 2 cores with the kernels cached (`python run_sim.py sweep monte_carlo_corridor --out DIR
--workers 2`; its figures in docs/trfcs_design.md, "The skip bank with the predicted range bank");
the sample checks the same claims on what a test can afford."""

import numpy as np
import pytest

from sim_core import variables as C
from sim_core.dos.modes import END_REASON_NAMES
from sim_core.hybrid_fan import fly_hybrid_fan
from sim_core.scenario import scenario_from_dict
from sim_core.studies.sweep_spec import load_spec

N_RUNS = 32
TS_LIMIT_R = 3800.0  # the vehicle's (docs/references.md)


@pytest.fixture(scope="module")
def ends():
    spec = load_spec("monte_carlo_corridor")
    runs = spec.runs[:N_RUNS]
    return [r.inputs for r in runs], fly_hybrid_fan([scenario_from_dict(r.doc) for r in runs])


def test_every_run_ends_safely_inside_the_limits(ends):
    _, results = ends
    for end in results:
        assert END_REASON_NAMES[end.end_reason] == "end_of_entry_velocity"
        # the bounds for the Monte Carlo: 3 g, 400 psf, the Ts limit
        assert end.peaks["nz_g"]["value"] < 3.0 and end.peaks["qbar_psf"]["value"] < 400.0
        assert end.peaks["Ts_R"]["value"] < TS_LIMIT_R


def test_the_target_is_reached_from_the_sample(ends):
    inputs, results = ends
    miss = np.array([np.hypot(e.row[C.CH_RTG_NM], e.row[C.CH_CRTG_NM]) for e in results])
    cross = np.array([abs(e.row[C.CH_CRTG_NM]) for e in results])
    # the claim is p99 <= 20 nm over 1,000 runs (measured 16.4; 9 runs over 20, all of L/D under
    # 0.88, short: the heating limit holds them off their best L/D). This sample holds none of
    # those; measured here: max 14.5 nm, cross range within 1.2 nm
    assert np.all(miss <= 20.0), miss
    assert np.median(miss) <= 5.0, np.median(miss)
    assert np.all(cross <= 2.0), cross
