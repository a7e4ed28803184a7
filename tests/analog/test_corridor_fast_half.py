"""The automatic TRFCS over the corridor's fast half (issue 11): twelve entry states at 24,050-24,480
ft/s, gamma -0.9 to -2.0 deg, headings -7 to +6 deg, none of them a state of an optimization study
(assets/optimize/pullout*.toml) or of tools/trfcs_heldout.py. Their footprints hold the target
(python -m sim_core.studies.corridor). They fly together in one hybrid fan
(entry_claims.fly_metrics_many: run_batch's figures to the bit, tests/test_hybrid_fan.py), a few
seconds once compiled.

Measured 2026-12-25 (the tenth session's law): climb after the first pull-out 0-562 ft, miss
0.5-5.2 nm, cross range 0.1-0.7 nm, alpha after 60 s 14.0-58.7 deg, at most 2 swings of 5 deg,
peak qbar 111.4-113.4 psf (spread 1.8 %), peak nz 1.11-1.39 g (spread 24 %: -1.35/24,480, a floater
that dives to the profile at 18,000 ft/s and pulls up there, peaks at 1.39; the claim's 10 % is
not met and not asserted: docs/trfcs_design.md, "The first pull-out, optimized")."""

import pytest

from sim_core.scenario import resolve_scenario_path
from sim_core.studies.entry_claims import fly_metrics_many, spread

# gamma deg / V ft/s [/ heading deg] at 400,000 ft
STATES = ("-1.35/24480", "-1.45/24400", "-1.25/24350", "-1.55/24450", "-1.4/24420/-7", "-1.7/24200", "-1.9/24450",
          "-1.6/24480/6", "-2.0/24400", "-1.15/24150", "-1.8/24300/-3", "-0.9/24050/4")


def _doc(label):
    import tomllib

    doc = tomllib.loads(resolve_scenario_path("nominal").read_text())
    values = [float(x) for x in label.split("/")]
    doc["initial"].update(zip(("flight_path_deg", "velocity_fps", "heading_deg"), values))
    return doc


@pytest.fixture(scope="module")
def flown():
    return dict(zip(STATES, fly_metrics_many([_doc(s) for s in STATES])))


def test_no_skip_and_a_smooth_glide(flown):
    for name, m in flown.items():
        assert m["end_reason"] == "end_of_entry_velocity", name
        # the bounds: < 1,000 ft of climb after the first pull-out; after the first 60 s
        # alpha within 10-65 deg and no 5-deg oscillation beyond two cycles (at most 4 swings)
        assert m["rise_ft"] < 1000.0, (name, m["rise_ft"])
        assert 10.0 <= m["alpha_min_deg"] and m["alpha_max_deg"] <= 65.0, (name, m)
        assert m["pitch_swings"] <= 4, (name, m["pitch_swings"])


def test_the_target_is_reached(flown):
    for name, m in flown.items():
        # the bounds at the end of entry: <= 10 nm to go, <= 2 nm of cross range
        assert m["miss_nm"] <= 10.0 and abs(m["final_crtg_nm"]) <= 2.0, (name, m["miss_nm"], m["final_crtg_nm"])


def test_peaks_inside_the_bounds_and_qbar_independent_of_the_state(flown):
    nz = [m["peak_nz_g"] for m in flown.values()]
    qbar = [m["peak_qbar_psf"] for m in flown.values()]
    assert max(nz) < 2.5 and max(qbar) < 200.0, (nz, qbar)
    assert spread(qbar) <= 0.10, qbar  # the claim's (max - min) / mean
