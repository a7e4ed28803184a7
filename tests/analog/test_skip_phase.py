"""f3's skip bank as a phase of the entry (guidance.skip_bank_end_climb_ft, sim_core/analog/trfcs.py)
and the down-range bias kept from raising alpha over its speed range (guidance.dr_bias_raise_cut):
the analog state Y_SKIP_PHASE counts the feet climbed, latches once the vehicle has climbed that
far and the heating is back at its reference, and the skip bank is off from then on; the skip
bank's side beyond a cross-range deadband (guidance.skip_bank_side_nm), its climb term
(guidance.k_mu_skip_hdot_deg_per_fps, skip_bank_sink_fps). The kernels are called directly (no
flight): the values in, the rate and the bank out."""

import math

import numpy as np

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog import trfcs as T
from sim_core.units import FT_PER_NM

V_FPS = 24000.0
K_SKIP_DEG_PER_R_S = 100.0


def _arrays(phase_ft, gamma_deg, arm_ft):
    y = np.zeros((Y.N_Y, 1))
    w = np.zeros((Y.N_WORDS, 1))
    ap = np.zeros((A.N_AP, 1))
    inp = np.zeros((Y.N_INPUTS, 1))
    sv = np.zeros((T.N_SV, 1))
    y[Y.Y_SKIP_PHASE, 0] = phase_ft
    y[Y.Y_GAMMA, 0] = math.radians(gamma_deg)
    w[Y.W_V_FPS, 0] = V_FPS
    ap[A.AP_SKIP_END_CLIMB_FT, 0] = arm_ft
    ap[A.AP_K_MU_SKIP, 0] = math.radians(K_SKIP_DEG_PER_R_S)
    ap[A.AP_MU_MAX, 0] = math.radians(60.0)
    ap[A.AP_MU_MIN_LIMIT, 0] = math.radians(15.0)
    inp[Y.I_CONTROL_MODE, 0] = Y.CONTROL_AUTO
    sv[T.SV_SKIP_BANK, 0] = 1.0
    return y, w, ap, inp, sv


def test_the_phase_counts_the_climb_until_the_heating_is_back():
    y, w, ap, _, _ = _arrays(0.0, 0.5, 50.0)
    # climbing, heating below its reference: the rate is the climb rate V sin(gamma)
    assert math.isclose(T.skip_phase_rate(y, ap, -0.2, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0), V_FPS * math.sin(math.radians(0.5)))
    # sinking before the arming climb: nothing (the pull-out's noise near hdot = 0)
    y, w, ap, _, _ = _arrays(20.0, -0.5, 50.0)
    assert T.skip_phase_rate(y, ap, 0.3, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == 0.0
    # armed and the heating back at its reference: the latch's rate, which then runs on by itself
    y, w, ap, _, _ = _arrays(60.0, -0.5, 50.0)
    assert T.skip_phase_rate(y, ap, 0.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == T.SKIP_LATCH_RATE_FT_S
    y, w, ap, _, _ = _arrays(2.0 * T.SKIP_LATCHING_FT, -0.5, 50.0)
    assert T.skip_phase_rate(y, ap, -1.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == T.SKIP_LATCH_RATE_FT_S
    # ended: nothing, whatever the climb or the heating
    y, w, ap, _, _ = _arrays(T.SKIP_ENDED_FT, 2.0, 50.0)
    assert T.skip_phase_rate(y, ap, -1.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == 0.0


def test_an_end_climb_of_zero_keeps_the_standing_skip_bank():
    # the shipped file's 0: the state never moves, so replay and the fan see the old law
    y, w, ap, _, _ = _arrays(0.0, 1.0, 0.0)
    assert T.skip_phase_rate(y, ap, -1.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == 0.0


def test_the_skip_bank_is_off_once_the_phase_has_latched():
    deficit_R_s = 0.3  # heating below its reference: the skip bank asks for 30 deg
    y, w, ap, inp, sv = _arrays(100.0, 0.5, 50.0)
    assert math.isclose(math.degrees(T.bank_command(y, w, inp, ap, sv, -deficit_R_s, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0)),
                        K_SKIP_DEG_PER_R_S * deficit_R_s)
    y, w, ap, inp, sv = _arrays(T.SKIP_LATCHING_FT, 0.5, 50.0)
    assert T.bank_command(y, w, inp, ap, sv, -deficit_R_s, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0) == 0.0  # the guidance's bank (no error)


def _pitch_arrays(dr_error_ft, raise_cut):
    y, w, ap, inp, sv = _arrays(0.0, 0.0, 0.0)
    w[Y.W_DR_ERR_FT, 0] = dr_error_ft
    w[Y.W_TS_R, 0] = 3000.0
    ap[A.AP_K_DR, 0] = 1.0e-4  # R/s per ft
    ap[A.AP_TDOT_BIAS_MAX, 0] = 1.5
    ap[A.AP_K_ALPHA_TDOT_SLOW, 0] = math.radians(10.0)  # rad per R/s
    ap[A.AP_TAU_TDOT_SLOW_S, 0] = 15.0
    ap[A.AP_TS_GUIDANCE_LIMIT_R, 0] = 3600.0
    ap[A.AP_DR_RAISE_CUT, 0] = raise_cut
    ap[A.AP_TS_GUIDANCE_FADE_R, 0] = 100.0
    sv[T.SV_SLOW_SCALE, 0] = sv[T.SV_GUIDANCE_SCALE, 0] = sv[T.SV_GUIDANCE_LONG_SCALE, 0] = 1.0
    sv[T.SV_ALPHA_REF, 0], sv[T.SV_ALPHA_MIN, 0], sv[T.SV_ALPHA_MAX, 0] = math.radians(40.0), 0.0, math.radians(90.0)
    return y, w, inp, ap, sv


def test_the_down_range_bias_may_be_kept_from_raising_alpha_over_the_skip_banks_range():
    # a long vehicle (negative error: a negative bias) raises alpha by k_ph x 1 R/s with the cut at 0,
    # not at all with the cut at 1 (sv skip-bank scale 1); a short one lowers it either way
    def alpha_deg(dr_error_ft, cut):
        y, w, inp, ap, sv = _pitch_arrays(dr_error_ft, cut)
        return math.degrees(T.pitch_command(y, w, inp, ap, sv, 1.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0)[0])
    assert math.isclose(alpha_deg(-1.0e4, 0.0), 50.0)
    assert math.isclose(alpha_deg(-1.0e4, 1.0), 40.0)
    assert math.isclose(alpha_deg(1.0e4, 1.0), 30.0) and math.isclose(alpha_deg(1.0e4, 0.0), 30.0)


def _bank_deg(y, w, inp, ap, sv, deficit_R_s):
    return math.degrees(T.bank_command(y, w, inp, ap, sv, -deficit_R_s, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0))


def test_the_skip_bank_takes_the_side_that_closes_a_cross_range_error_beyond_its_deadband():
    # banked +20 deg (Y_MU_CMD), a 30 deg skip bank asked for, the guidance's error -10 nm (its bank -5 deg)
    y, w, ap, inp, sv = _arrays(0.0, 0.5, 0.0)
    y[Y.Y_MU_CMD, 0] = math.radians(20.0)
    ap[A.AP_K_CR, 0] = math.radians(0.5) / FT_PER_NM
    w[Y.W_CR_ERR_FT, 0] = -10.0 * FT_PER_NM
    # no deadband (0): the skip bank keeps the side it is on, whatever the error
    assert math.isclose(_bank_deg(y, w, inp, ap, sv, 0.3), 30.0)
    # a 15 nm deadband: within it, the side it is on; beyond it, the side that closes the error
    ap[A.AP_SKIP_SIDE_FT, 0] = 15.0 * FT_PER_NM
    assert math.isclose(_bank_deg(y, w, inp, ap, sv, 0.3), 30.0)
    w[Y.W_CR_ERR_FT, 0] = -20.0 * FT_PER_NM
    assert math.isclose(_bank_deg(y, w, inp, ap, sv, 0.3), -30.0)


def test_the_skip_banks_climb_term_counts_from_its_sink_rate_once_the_heating_has_peaked():
    # sinking at 20 ft/s (gamma from V), no heating deficit: only the climb term can bank
    gamma_deg = math.degrees(math.asin(-20.0 / V_FPS))
    y, w, ap, inp, sv = _arrays(0.0, gamma_deg, 0.0)
    ap[A.AP_K_MU_SKIP_HDOT, 0] = math.radians(0.5)  # rad per ft/s
    ap[A.AP_SKIP_SINK_FPS, 0] = 60.0
    w[Y.W_TS_R, 0] = 3500.0
    sv[T.SV_GLIDE_RATE, 0] = -1.0e-4  # the reference: -0.35 R/s
    y[Y.Y_TDOT_LEAD, 0] = 2.0  # heating still rising: the climb term waits
    assert _bank_deg(y, w, inp, ap, sv, 0.0) == 0.0
    y[Y.Y_TDOT_LEAD, 0] = -1.0  # past its peak: 0.5 deg x (60 - 20) ft/s
    assert math.isclose(_bank_deg(y, w, inp, ap, sv, 0.0), 20.0, rel_tol=1e-9)
    ap[A.AP_SKIP_SINK_FPS, 0] = 0.0  # counted from level flight: sinking, nothing
    assert _bank_deg(y, w, inp, ap, sv, 0.0) == 0.0

