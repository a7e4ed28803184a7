"""The automatic TRFCS from entry states inside the corridor that the design was not tuned on
(issue 11; the corridor: sim_core/studies/corridor.py, docs/studies.md). The claims as numbers
(sim_core/studies/entry_claims.py): no skip, cooler than the fixed alpha = 35 deg entry from
the same state (which skips from each of these), a smooth glide, peaks nearly independent of
the state and inside the bounds, and the target reached where the footprint holds it.

The corridor's fast half: tests/analog/test_corridor_fast_half.py. What the design does not yet
meet across the whole box (the 5 % Ts claim at the fast and the low-L/D states, the nz spread, the
shallow fast corner: docs/trfcs_design.md, "The first pull-out, optimized") is not asserted."""

import copy

import numpy as np
import pytest

from sim_core.batch import run_batch
from sim_core.scenario import scenario_from_dict
from sim_core.studies.entry_claims import entry_metrics, spread
from tests.analog.test_hybrid_entry import _doc

# (gamma deg, V ft/s): inside the corridor; the first has the nominal target in its footprint,
# the other two do not (at 23,500-23,700 ft/s no attitude program flies the 6,459 nm to it)
STATES = {"shallow, nominal speed": (-1.0, 24000.0), "slow": (-1.3, 23700.0), "shallow slow": (-1.0, 23500.0)}
REACHABLE = {"shallow, nominal speed"}


def _fly(gamma, v, fixed=False):
    doc = copy.deepcopy(_doc("nominal"))
    doc["initial"].update(flight_path_deg=gamma, velocity_fps=v)
    if fixed:
        doc["control"] = {"mode": "fixed", "alpha_deg": 35.0, "bank_deg": 0.0}
    result = run_batch(scenario_from_dict(doc))
    return entry_metrics(result.rows, result.summary)


@pytest.fixture(scope="module")
def flown():
    return {name: (_fly(*s), _fly(*s, fixed=True)) for name, s in STATES.items()}


def test_no_skip_and_a_smooth_glide(flown):
    for name, (auto, _) in flown.items():
        # the bounds: < 1,000 ft of climb after the first pull-out (measured 268-595 ft);
        # after the first 60 s alpha within 10-65 deg (measured 14.9-58.7) and no 5-deg
        # oscillation beyond two cycles (measured: no such swing at all)
        assert auto["rise_ft"] < 1000.0, (name, auto["rise_ft"])
        assert 10.0 <= auto["alpha_min_deg"] and auto["alpha_max_deg"] <= 65.0, (name, auto)
        assert auto["pitch_swings"] <= 4, (name, auto["pitch_swings"])
        assert auto["end_reason"] == "end_of_entry_velocity", name


def test_cooler_than_the_fixed_entry_wherever_it_skips(flown):
    for name, (auto, fixed) in flown.items():
        assert fixed["rise_ft"] > 1000.0, name  # the fixed entry skips from each (58,800-75,900 ft)
        # claim 1: at least 5 % lower peak Ts (measured 5.3-6.3 % lower)
        assert auto["peak_Ts_R"] <= 0.95 * fixed["peak_Ts_R"], (name, auto["peak_Ts_R"], fixed["peak_Ts_R"])


def test_peaks_independent_of_the_state_and_inside_the_bounds(flown):
    nz = np.array([a["peak_nz_g"] for a, _ in flown.values()])
    q = np.array([a["peak_qbar_psf"] for a, _ in flown.values()])
    # claim 2 with the bound, 10 % (measured nz 1.08-1.09 g, qbar 112-123 psf)
    assert spread(nz) <= 0.10 and spread(q) <= 0.10, (nz, q)
    assert np.all(nz < 2.5) and np.all(q < 200.0)


def test_the_target_reached_where_the_footprint_holds_it(flown):
    for name in REACHABLE:
        auto, _ = flown[name]
        # the issue's <= 10 nm (measured 3.2 nm since the down-range pass, 10.7 before it);
        # cross range <= 2 nm (measured 0.0)
        assert auto["final_rtg_nm"] <= 10.0, auto["final_rtg_nm"]
        assert abs(auto["final_crtg_nm"]) <= 2.0, auto["final_crtg_nm"]
