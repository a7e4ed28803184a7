"""No skip at the fast, steep corner of the entry corridor (issue 11; docs/trfcs_design.md, "The
fast, steep corner" and "The first pull-out, optimized"): near circular speed the lift at the
alpha floor is more than the vehicle needs. With the first pull-out's elements as the ninth
session shipped them (NINTH_SESSION_PULLOUT: an 8 s lead on the skip path, a 15 deg floor, the
skip bank's climb term at 1 deg per ft/s) the law climbs 1,200-1,650 ft after its first pull-out
from these states; the shipped law, tuned by the `pullout` optimization study over other states
(assets/optimize/pullout.toml), brings alpha off the ceiling earlier and banks harder as the
climb begins.

Cheap: each entry is flown only over its first TF_S seconds, which hold the first pull-out and
the whole climb after it (it peaks at t = 300-500 s)."""

import copy

import pytest

from sim_core.batch import run_batch
from sim_core.scenario import scenario_from_dict
from sim_core.studies.entry_claims import entry_metrics
from tests.analog.law_files import shipped_law_with
from tests.analog.test_hybrid_entry import _doc

TF_S = 1000.0
# (gamma deg, V ft/s) at 400,000 ft: inside the corridor, at its fast, steep corner; none of them
# a state of the study that tuned the shipped law's pull-out
STATES = {"-1.6/24,400": (-1.6, 24400.0), "-1.75/24,350": (-1.75, 24350.0), "-1.9/24,400": (-1.9, 24400.0)}
# the pull-out's elements of the ninth session's law, at the shipped file's V knots
# (0 ... 20,000, 23,000, 23,500, 24,000, 30,000 ft/s)
NINTH_SESSION_PULLOUT = {
    "pitch.schedule.skip_lead_s": [0.0] * 8 + [8.0] * 4,
    "pitch.schedule.alpha_min": [10.0, 10.0, 14.0] + [15.0] * 9,
    "pitch.k_alpha_hdot_deg_per_fps": 0.0,
    "guidance.mu_max_deg": 60.0,
    "guidance.k_mu_skip_deg_per_R_s": 30.0,
    "guidance.k_mu_skip_hdot_deg_per_fps": 1.0,
    "guidance.skip_bank_sink_fps": 15.0,
}


def _fly(gamma, v, trfcs=None):
    doc = copy.deepcopy(_doc("nominal"))
    doc["initial"].update(flight_path_deg=gamma, velocity_fps=v)
    doc["run"]["tf_s"] = TF_S
    if trfcs:
        doc["control"]["trfcs"] = str(trfcs)
    result = run_batch(scenario_from_dict(doc))
    return entry_metrics(result.rows, result.summary)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    ninth = shipped_law_with(tmp_path_factory.mktemp("law"), NINTH_SESSION_PULLOUT)
    return {name: (_fly(*s), _fly(*s, trfcs=ninth)) for name, s in STATES.items()}


def test_the_ninth_sessions_pullout_skips_at_these_states(flown):
    # the states are where the problem was: the claim's 1,000 ft is passed without this pass
    for name, (_, ninth) in flown.items():
        assert ninth["rise_ft"] > 1000.0, (name, ninth["rise_ft"])


def test_the_shipped_law_does_not_skip(flown):
    for name, (shipped, _) in flown.items():
        # the bound: the altitude rises less than 1,000 ft after the first pull-out
        assert shipped["rise_ft"] < 1000.0, (name, shipped["rise_ft"])
        # and a smooth glide over the flown part: alpha within 10-65 deg after the first minute,
        # no 5-deg oscillation beyond two cycles (entry_claims.longest_oscillation_swings <= 4)
        assert 10.0 <= shipped["alpha_min_deg"] and shipped["alpha_max_deg"] <= 65.0, (name, shipped)
        assert shipped["pitch_swings"] <= 4, (name, shipped["pitch_swings"])
