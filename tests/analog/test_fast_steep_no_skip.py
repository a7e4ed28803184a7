"""No skip at the fast, steep corner of the entry corridor (issue 11; docs/trfcs_design.md, "The
fast, steep corner"): near circular speed the lift at the alpha floor is more than the vehicle
needs, and the shipped law climbs 1,000-12,700 ft after its first pull-out from these states
(since the ninth session, with its own skip bank, 1,200-1,650 ft: docs/trfcs_design.md, "The
skip bank with the predicted range bank").
The skip-bank law (CANDIDATE below) banks that lift sideways, from the end of the pull-out on,
on the side that closes the cross-range error.

Cheap: each entry is flown only over its first TF_S seconds, which hold the first pull-out
and the whole climb after it (the candidate's climb peaks 100-250 s after the pull-out, at t = 300-500 s; the
shipped law's climb passes 1,000 ft by then),
and the shipped law's flights, which show that these states skip, share the one fixture."""

import copy

import pytest

from sim_core.batch import run_batch
from sim_core.scenario import scenario_from_dict
from sim_core.studies.entry_claims import entry_metrics
from tests.analog.test_hybrid_entry import _doc

CANDIDATE = "trfcs_skip_bank"
TF_S = 1000.0
# (gamma deg, V ft/s) at 400,000 ft: inside the corridor, at its fast, steep corner
# (none of them a state the candidate was tuned on: those are the 24,000/24,250/24,500 grid of
# tools/trfcs_heldout.py)
STATES = {"-1.6/24,400": (-1.6, 24400.0), "-1.75/24,350": (-1.75, 24350.0), "-1.9/24,400": (-1.9, 24400.0)}


def _fly(gamma, v, trfcs=None):
    doc = copy.deepcopy(_doc("nominal"))
    doc["initial"].update(flight_path_deg=gamma, velocity_fps=v)
    doc["run"]["tf_s"] = TF_S
    if trfcs:
        doc["control"]["trfcs"] = trfcs
    result = run_batch(scenario_from_dict(doc))
    return entry_metrics(result.rows, result.summary)


@pytest.fixture(scope="module")
def flown():
    return {name: (_fly(*s), _fly(*s, trfcs=CANDIDATE)) for name, s in STATES.items()}


def test_the_shipped_law_skips_at_these_states(flown):
    # the states are where the problem is: the claim's 1,000 ft is passed without the skip bank
    for name, (shipped, _) in flown.items():
        assert shipped["rise_ft"] > 1000.0, (name, shipped["rise_ft"])


def test_the_skip_bank_law_does_not_skip(flown):
    for name, (_, candidate) in flown.items():
        # the bound: the altitude rises less than 1,000 ft after the first pull-out
        assert candidate["rise_ft"] < 1000.0, (name, candidate["rise_ft"])
        # and the pitch motion damped over the flown part: no 5-deg oscillation beyond two cycles
        # (entry_claims.longest_oscillation_swings <= 4; measured 2). The glide claim's 10 deg
        # alpha floor is NOT met at the steeper states (alpha undershoots the 12 deg command floor
        # to 6.5-8.4 deg in the pull-out: docs/trfcs_design.md), so it is not asserted here
        assert candidate["pitch_swings"] <= 4, (name, candidate["pitch_swings"])
        assert candidate["alpha_max_deg"] <= 65.0, (name, candidate["alpha_max_deg"])
