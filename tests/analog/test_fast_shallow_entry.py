"""The fast, shallow side of the entry corridor (issue 11, ninth session; docs/trfcs_design.md,
"Near circular speed"): a vehicle entering at -1.25..-1.55 deg and 24,350-24,480 ft/s pulls out
near 265,000-280,000 ft close to circular speed and floats there, its range to go falling by
thousands of nm while its speed hardly moves. Before the predicted range bank worked near circular
speed, the eighth session's law missed the target from these very states by 17-2,270 nm (at up
to 2.3 g); the range bank now banks the float's lift out of the vertical from the pull-out's
bottom on.

None of these states was in a table the law was tuned on (those were -1.3/24,450, -1.4/24,500 and
-1.5/24,500; tools/trfcs_heldout.py). Whole entries, flown together through the hybrid fan (the
figures are run_batch's to the bit: tests/test_hybrid_fan.py).

Not asserted: the climb after the first pull-out (1,177 and 1,374 ft at two of them, over the
issue's 1,000) and the pitch swings (13 at -1.35/24,480): what the law does not yet meet there."""

import copy

import pytest

from sim_core.studies.entry_claims import fly_metrics_many
from tests.analog.test_hybrid_entry import _doc

# (gamma deg, V ft/s, heading deg) at 400,000 ft
STATES = {"-1.35/24,480": (-1.35, 24480.0, 0.0), "-1.45/24,400": (-1.45, 24400.0, 0.0),
          "-1.25/24,350": (-1.25, 24350.0, 0.0), "-1.55/24,450": (-1.55, 24450.0, 0.0),
          "-1.4/24,420 heading -7": (-1.4, 24420.0, -7.0)}


@pytest.fixture(scope="module")
def flown():
    docs = []
    for gamma, v, psi in STATES.values():
        doc = copy.deepcopy(_doc("nominal"))
        doc["initial"].update(flight_path_deg=gamma, velocity_fps=v, heading_deg=psi)
        docs.append(doc)
    return dict(zip(STATES, fly_metrics_many(docs)))


def test_the_target_is_reached_from_the_fast_shallow_states(flown):
    for name, m in flown.items():
        assert m["end_reason"] == "end_of_entry_velocity", name
        # the issue's <= 10 nm and <= 2 nm (measured 0.7-6.0 nm, cross range 0.2-0.7 nm; the
        # eighth session's law: 17-2,270 nm)
        assert m["final_rtg_nm"] <= 10.0 and abs(m["final_crtg_nm"]) <= 2.0, (name, m["final_rtg_nm"], m["final_crtg_nm"])
        assert abs(m["final_rtg_nm"]) <= 10.0, name  # not past it either


def test_the_peaks_stay_inside_the_bounds_and_alpha_inside_its_band(flown):
    for name, m in flown.items():
        # the bounds (measured nz 1.13-1.42 g, qbar 112-113 psf; the overflights pulled 2.3 g
        # at 171 psf turning back)
        assert m["peak_nz_g"] < 2.5 and m["peak_qbar_psf"] < 200.0, (name, m["peak_nz_g"], m["peak_qbar_psf"])
        # after the first 60 s alpha within 10-65 deg (measured 14.7-58.7)
        assert 10.0 <= m["alpha_min_deg"] and m["alpha_max_deg"] <= 65.0, (name, m["alpha_min_deg"], m["alpha_max_deg"])
