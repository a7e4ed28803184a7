"""The lateral guidance (docs/trfcs_design.md, "The cross-range law"): the bank the guidance asks
for is k_cr s(V) CR_E, with s(V) the control-law file's pitch.schedule.cross_range_gain_scale,
inside f3's heating-dependent authority. The kernels are called directly for the law itself
(no flight); two off-heading entries, flown once for the module, for the claim they serve
(issue 11: the target reached from every state whose footprint holds it), where the unscheduled
gain of before banked to its 60 deg authority at once and ended 35 (5 deg off) and 990 nm
(10 deg off) short."""

import copy
import math
import tomllib

import numpy as np
import pytest

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog import trfcs as T
from sim_core.batch import run_batch
from sim_core.machine import load_trfcs, trfcs_path
from sim_core.scenario import scenario_from_dict
from sim_core.studies.entry_claims import entry_metrics
from sim_core.units import FT_PER_NM
from tests.analog.test_hybrid_entry import _doc
from tests.analog.law_files import shipped_law_without_schedules

K_CR_DEG_PER_NM = 0.5
MU_MAX_DEG = 60.0
MU_MIN_LIMIT_DEG = 15.0
K_MU_TDOT_DEG_PER_R_S = 5.0


def _arrays(cr_nm, scale, failure=0):
    y = np.zeros((Y.N_Y, 1))
    w = np.zeros((Y.N_WORDS, 1))
    ap = np.zeros((A.N_AP, 1))
    inp = np.zeros((Y.N_INPUTS, 1))
    sv = np.zeros((T.N_SV, 1))
    w[Y.W_CR_ERR_FT, 0] = cr_nm * FT_PER_NM
    ap[A.AP_K_CR, 0] = math.radians(K_CR_DEG_PER_NM) / FT_PER_NM
    ap[A.AP_MU_MAX, 0] = math.radians(MU_MAX_DEG)
    ap[A.AP_MU_MIN_LIMIT, 0] = math.radians(MU_MIN_LIMIT_DEG)
    ap[A.AP_K_MU_TDOT, 0] = math.radians(K_MU_TDOT_DEG_PER_R_S)
    inp[Y.I_CONTROL_MODE, 0] = Y.CONTROL_AUTO
    inp[Y.I_GUIDANCE_FAIL, 0] = failure
    sv[T.SV_CR_GAIN_SCALE, 0] = scale
    return y, w, inp, ap, sv


def _bank_deg(cr_nm, scale, excess_R_s=0.0, failure=0):
    y, w, inp, ap, sv = _arrays(cr_nm, scale, failure)
    return math.degrees(T.bank_command(y, w, inp, ap, sv, excess_R_s, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0))


def test_the_guidance_bank_is_the_scheduled_gain_times_the_cross_range_error():
    # 300 nm of cross range at a scale of 0.05: 7.5 deg, where the unscheduled gain asked for 150
    # (and got the 60 deg authority); the sign is the seed's (a target to the right, positive)
    assert math.isclose(_bank_deg(300.0, 0.05), K_CR_DEG_PER_NM * 0.05 * 300.0)
    assert math.isclose(_bank_deg(-300.0, 0.05), -K_CR_DEG_PER_NM * 0.05 * 300.0)
    assert _bank_deg(300.0, 0.0) == 0.0  # over the first pull-out the guidance does not bank
    assert math.isclose(_bank_deg(300.0, 1.0), MU_MAX_DEG)  # scale 1: the gain of before


def test_the_authority_still_bounds_the_guidance_and_a_wild_one_stays_inside_it():
    # f3: heating 6 R/s ahead of its command withdraws 30 deg of the 60; a failed ("wild")
    # guidance asks for the most, and gets the authority, no more, wherever it may bank at all
    assert math.isclose(_bank_deg(300.0, 1.0, excess_R_s=6.0), MU_MAX_DEG - 6.0 * K_MU_TDOT_DEG_PER_R_S)
    assert math.isclose(_bank_deg(0.0, 0.02, failure=Y.GUIDANCE_WILD), MU_MAX_DEG)
    assert math.isclose(_bank_deg(0.0, 0.02, excess_R_s=20.0, failure=Y.GUIDANCE_WILD), MU_MIN_LIMIT_DEG)


def test_the_schedule_is_the_files_curve_against_speed():
    path = trfcs_path("trfcs")
    sched_doc = tomllib.loads(path.read_text())["pitch"]["schedule"]
    _, table, _ = load_trfcs("trfcs")
    y, w, inp, ap, sv = _arrays(0.0, 0.0)
    for v_fps in (2000.0, 9500.0, 15500.0, 21000.0, 23500.0, 24200.0):
        w[Y.W_V_FPS, 0] = v_fps
        T.schedule_values(y, w, inp, ap, table, sv, 0)
        expected = np.interp(v_fps, sched_doc["v_fps"], sched_doc["cross_range_gain_scale"])
        assert math.isclose(sv[T.SV_CR_GAIN_SCALE, 0], expected, rel_tol=1e-12, abs_tol=1e-15), v_fps


def test_a_file_without_the_schedule_keeps_the_constant_gain(tmp_path):
    _, table, _ = load_trfcs(str(shipped_law_without_schedules(tmp_path, "cross_range_gain_scale")))
    y, w, inp, ap, sv = _arrays(0.0, 0.0)
    w[Y.W_V_FPS, 0] = 24000.0
    T.schedule_values(y, w, inp, ap, table, sv, 0)
    assert sv[T.SV_CR_GAIN_SCALE, 0] == 1.0


@pytest.fixture(scope="module")
def off_heading():
    """heading (deg) -> (claims' figures, summary) of the nominal entry turned that far (from east
    toward north: -5 puts the target 287 nm to the left of the initial track, +10 573 nm right)."""
    out = {}
    for heading_deg in (-5.0, 10.0):
        doc = copy.deepcopy(_doc("nominal"))
        doc["initial"]["heading_deg"] = heading_deg
        result = run_batch(scenario_from_dict(doc))
        out[heading_deg] = entry_metrics(result.rows, result.summary), result.summary
    return out


def test_an_entry_five_degrees_off_heading_reaches_the_target(off_heading):
    m, summary = off_heading[-5.0]
    # the claim, the footprint holding the target (docs/studies.md): <= 10 nm to go and
    # <= 2 nm cross range at the end of entry (measured 3.8 and -0.3 nm; 35 nm short before)
    assert m["end_reason"] == "end_of_entry_velocity"
    assert m["final_rtg_nm"] <= 10.0, m
    assert abs(m["final_crtg_nm"]) <= 2.0, m
    assert summary["target"]["reached"], summary["target"]


def test_an_entry_ten_degrees_off_heading_reaches_the_target(off_heading):
    m, summary = off_heading[10.0]
    # the whole claim now (measured 4.2 nm long, cross range -0.7 nm, with the range bank's
    # predicted part; 11.5 nm before it, 29 nm before the range bank, 990 nm with the unscheduled
    # cross-range gain, which banked to its 60 deg at once)
    assert m["end_reason"] == "end_of_entry_velocity"
    assert abs(m["final_crtg_nm"]) <= 2.0, m
    assert m["final_rtg_nm"] <= 10.0, m
    assert summary["target"]["reached"], summary["target"]


def test_the_turn_keeps_the_entry_smooth(off_heading):
    for heading_deg, (m, _) in off_heading.items():
        # the other claims where they were: no skip (< 1,000 ft; measured 414-433), alpha 10-65 deg
        # after 60 s (measured 14.8-58.6), no 5-deg pitch oscillation beyond two cycles (none),
        # peaks inside the bounds (1.09-1.10 g, 110 psf)
        assert m["rise_ft"] < 1000.0, (heading_deg, m)
        assert 10.0 <= m["alpha_min_deg"] and m["alpha_max_deg"] <= 65.0, (heading_deg, m)
        assert m["pitch_swings"] <= 4, (heading_deg, m)
        assert m["peak_nz_g"] < 2.5 and m["peak_qbar_psf"] < 200.0, (heading_deg, m)
