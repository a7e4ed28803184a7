"""f3's two banks beside the guidance's cross-range bank (sim_core/analog/trfcs.py): the skip bank's
side beyond a cross-range deadband (guidance.skip_bank_side_nm) and its climb term
(guidance.k_mu_skip_hdot_deg_per_fps, skip_bank_sink_fps); the range bank of a vehicle long of the
profile (guidance.k_mu_range_deg_per_nm, k_mu_range_i_deg_per_nm_s, schedules range_bank_scale and
range_bank_deadband_nm): its size, its integral and the integral's bounds, its side and its
reversal. The kernels are called directly (no flight): the values in, the rate and the bank out."""

import math

import numpy as np

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog import trfcs as T
from sim_core.units import FT_PER_NM

V_FPS = 24000.0
K_SKIP_DEG_PER_R_S = 100.0


def _arrays(gamma_deg=0.0):
    y = np.zeros((Y.N_Y, 1))
    w = np.zeros((Y.N_WORDS, 1))
    ap = np.zeros((A.N_AP, 1))
    inp = np.zeros((Y.N_INPUTS, 1))
    sv = np.zeros((T.N_SV, 1))
    y[Y.Y_GAMMA, 0] = math.radians(gamma_deg)
    w[Y.W_V_FPS, 0] = V_FPS
    ap[A.AP_K_MU_SKIP, 0] = math.radians(K_SKIP_DEG_PER_R_S)
    ap[A.AP_MU_MAX, 0] = math.radians(60.0)
    ap[A.AP_MU_MIN_LIMIT, 0] = math.radians(15.0)
    inp[Y.I_CONTROL_MODE, 0] = Y.CONTROL_AUTO
    sv[T.SV_SKIP_BANK, 0] = 1.0
    y[Y.Y_TDOT_LEAD, 0] = -1.0  # past the heating's peak (below Ts h(V) = 0 here): the skip bank may act
    return y, w, ap, inp, sv


def _bank_deg(y, w, inp, ap, sv, deficit_R_s):
    return math.degrees(T.bank_command(y, w, inp, ap, sv, -deficit_R_s, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0))


def test_the_skip_bank_takes_the_side_that_closes_a_cross_range_error_beyond_its_deadband():
    # banked +20 deg (Y_MU_CMD), a 30 deg skip bank asked for, the guidance's error -10 nm (its bank -5 deg)
    y, w, ap, inp, sv = _arrays(0.5)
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
    y, w, ap, inp, sv = _arrays(gamma_deg)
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


def test_the_skip_banks_deficit_term_also_waits_for_the_heatings_peak():
    # level, 0.3 R/s of heating below the reference: 100 deg per R/s x 0.3 once past the peak, none before
    y, w, ap, inp, sv = _arrays(0.0)
    w[Y.W_TS_R, 0] = 3500.0
    sv[T.SV_GLIDE_RATE, 0] = -1.0e-4  # the reference: -0.35 R/s
    y[Y.Y_TDOT_LEAD, 0] = 0.5  # the heating still rising (the top of the entry: the thin air's deficit)
    assert _bank_deg(y, w, inp, ap, sv, 0.3) == 0.0
    y[Y.Y_TDOT_LEAD, 0] = -1.0
    assert math.isclose(_bank_deg(y, w, inp, ap, sv, 0.3), 30.0, rel_tol=1e-9)



K_RANGE_DEG_PER_NM = 3.0
K_CR_DEG_PER_NM = 0.5


def _range_arrays(dr_error_nm, cr_error_nm=0.0, mu_now_deg=0.0, integral_deg=0.0, deadband_nm=5.0):
    """Past the skip bank's speed range (its scale 0): the guidance's cross-range bank and the range bank."""
    y, w, ap, inp, sv = _arrays(0.0)
    sv[T.SV_SKIP_BANK, 0] = 0.0
    sv[T.SV_CR_GAIN_SCALE, 0] = 1.0
    sv[T.SV_RANGE_BANK_SCALE, 0] = 1.0
    sv[T.SV_RANGE_BANK_DEADBAND_FT, 0] = deadband_nm * FT_PER_NM
    ap[A.AP_K_CR, 0] = math.radians(K_CR_DEG_PER_NM) / FT_PER_NM
    ap[A.AP_K_MU_RANGE, 0] = math.radians(K_RANGE_DEG_PER_NM) / FT_PER_NM
    ap[A.AP_K_MU_RANGE_I, 0] = math.radians(0.02) / FT_PER_NM
    sv[T.SV_RANGE_BANK_MAX, 0] = math.radians(60.0)
    w[Y.W_DR_ERR_FT, 0] = dr_error_nm * FT_PER_NM
    w[Y.W_CR_ERR_FT, 0] = cr_error_nm * FT_PER_NM
    y[Y.Y_MU_CMD, 0] = math.radians(mu_now_deg)
    y[Y.Y_RANGE_BANK_I, 0] = math.radians(integral_deg)
    return y, w, ap, inp, sv


def _range_bank_deg(**kw):
    y, w, ap, inp, sv = _range_arrays(**kw)
    return math.degrees(T.bank_command(y, w, inp, ap, sv, 0.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0))


def test_a_long_vehicle_banks_in_proportion_to_its_error_and_its_integral():
    # 10 nm long, from wings level with no cross range: 3 deg per nm on the side that closes it (+)
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0), 30.0, rel_tol=1e-12)
    # the integral adds its bank; with the vehicle back on the profile it alone holds the bank
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, integral_deg=12.0), 42.0, rel_tol=1e-12)
    assert math.isclose(_range_bank_deg(dr_error_nm=0.0, integral_deg=12.0), 12.0, rel_tol=1e-12)
    # inside f3's authority (60 deg with no heating excess)
    assert math.isclose(_range_bank_deg(dr_error_nm=-30.0, integral_deg=20.0), 60.0, rel_tol=1e-12)
    # short of the profile, no integral: no range bank, the cross-range law's bank alone
    assert math.isclose(_range_bank_deg(dr_error_nm=10.0, cr_error_nm=-4.0), -4.0 * K_CR_DEG_PER_NM, rel_tol=1e-12)
    # the cross-range law's bank wins when it is the larger
    assert math.isclose(_range_bank_deg(dr_error_nm=-1.0, cr_error_nm=-10.0), -5.0, rel_tol=1e-12)


def test_the_range_bank_keeps_its_side_until_the_cross_range_it_opens_passes_the_deadband():
    # from wings level it takes the side that closes the cross-range error (here negative)
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, cr_error_nm=-2.0), -30.0, rel_tol=1e-12)
    # banked right (+20 deg), an error of -2 nm (inside the 5 nm deadband): it keeps its side
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, cr_error_nm=-2.0, mu_now_deg=20.0), 30.0, rel_tol=1e-12)
    # past the deadband: the reversal, to the side that closes it
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, cr_error_nm=-6.0, mu_now_deg=20.0), -30.0, rel_tol=1e-12)
    # an error on its own side, however large, keeps it
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, cr_error_nm=8.0, mu_now_deg=20.0), 30.0, rel_tol=1e-12)
    # with the deadband scheduled to 1 nm the same -2 nm reverses it
    assert math.isclose(_range_bank_deg(dr_error_nm=-10.0, cr_error_nm=-2.0, mu_now_deg=20.0, deadband_nm=1.0), -30.0,
                        rel_tol=1e-12)


def test_the_range_banks_integral_grows_while_long_decays_while_short_and_stays_in_bounds():
    k_i = math.radians(0.02) / FT_PER_NM  # rad per ft per s

    def rate(dr_error_nm, integral_deg, mode=Y.CONTROL_AUTO):
        y, w, ap, inp, sv = _range_arrays(dr_error_nm=dr_error_nm, integral_deg=integral_deg)
        inp[Y.I_CONTROL_MODE, 0] = mode
        return T.range_bank_integral_rate(y, w, inp, ap, sv, 0)

    assert math.isclose(rate(-10.0, 5.0), k_i * 10.0 * FT_PER_NM, rel_tol=1e-12)
    assert math.isclose(rate(4.0, 5.0), -k_i * 4.0 * FT_PER_NM, rel_tol=1e-12)
    # held in [0, mu_max]: no windup past the authority, none below zero
    assert rate(-10.0, 60.0) == 0.0 and rate(4.0, 60.0) < 0.0
    assert rate(4.0, 0.0) == 0.0 and rate(-10.0, 0.0) > 0.0
    # the pilot's (manual) and the fixed modes: the integral stands still
    assert rate(-10.0, 5.0, Y.CONTROL_MANUAL) == 0.0 and rate(-10.0, 5.0, Y.CONTROL_FIXED) == 0.0


def test_the_range_bank_and_its_integral_stop_at_the_range_banks_own_limit():
    def bank(dr_error_nm, integral_deg):
        y, w, ap, inp, sv = _range_arrays(dr_error_nm=dr_error_nm, integral_deg=integral_deg)
        sv[T.SV_RANGE_BANK_MAX, 0] = math.radians(40.0)
        return math.degrees(T.bank_command(y, w, inp, ap, sv, 0.0, T.climb_rate_fps(w, math.sin(y[Y.Y_GAMMA, 0]), 0), 0))
    assert math.isclose(bank(-10.0, 0.0), 30.0, rel_tol=1e-12)
    assert math.isclose(bank(-20.0, 0.0), 40.0, rel_tol=1e-12)
    assert math.isclose(bank(0.0, 55.0), 40.0, rel_tol=1e-12)  # an integral past the limit counts as the limit
    y, w, ap, inp, sv = _range_arrays(dr_error_nm=-10.0, integral_deg=40.0)
    sv[T.SV_RANGE_BANK_MAX, 0] = math.radians(40.0)
    assert T.range_bank_integral_rate(y, w, inp, ap, sv, 0) == 0.0  # no windup past it


def test_the_range_banks_limit_is_the_bank_of_an_equilibrium_glide_at_its_load_factor():
    vc = 25900.0
    mu_max = math.radians(60.0)
    for v_fps in (2500.0, 5000.0, 10000.0, 15000.0):
        # an independent form: the bank whose vertical lift, at nz g, carries the weight less the
        # centrifugal relief, nz cos(mu) = 1 - (V/Vc)^2
        want = math.acos(min(1.0, (1.0 - (v_fps / vc) ** 2) / 1.2))
        got = T.range_bank_limit(v_fps, mu_max, 1.2, vc, 1.0, 1.0)
        assert math.isclose(got, min(mu_max, want), rel_tol=1e-12), v_fps
        assert math.isclose(1.2 * math.cos(got), 1.0 - (v_fps / vc) ** 2, rel_tol=1e-12) or got == mu_max
    assert math.isclose(math.degrees(T.range_bank_limit(5000.0, mu_max, 1.2, vc, 1.0, 1.0)), 36.65, abs_tol=0.01)
    assert T.range_bank_limit(20000.0, mu_max, 1.2, vc, 1.0, 1.0) == mu_max  # near circular speed: f3's authority
    assert T.range_bank_limit(5000.0, mu_max, 0.0, vc, 1.0, 1.0) == mu_max  # no load-factor limit
    assert T.range_bank_limit(1000.0, mu_max, 0.9, vc, 1.0, 1.0) == 0.0  # a glide needs more than 0.9 g: no range bank


# --- the range bank's predicted part and the L/D estimate (issue 11, session 8) ---

def test_the_predicted_bank_is_the_bank_whose_glide_flies_the_range_to_go():
    # independent form: an equilibrium glide's range from V is proportional to its vertical L/D, so
    # a vehicle of k x the tables' L/D banked to mu flies k cos(mu) RTG_d(V); the bank asked for
    # makes that the range to go plus the reserve
    min_ft = 30.0 * FT_PER_NM
    for rtg_nm, dr_nm, reserve_nm, k in ((2000.0, -300.0, 0.0, 1.0), (2000.0, 0.0, 0.0, 1.17), (900.0, -40.0, 12.0, 1.08),
                                         (150.0, -5.0, 3.0, 1.2)):
        mu = T.range_bank_predicted(rtg_nm * FT_PER_NM, dr_nm * FT_PER_NM, reserve_nm * FT_PER_NM, k, 1.0, min_ft)
        rtg_profile_nm = rtg_nm - dr_nm
        assert math.isclose(k * math.cos(mu) * rtg_profile_nm, rtg_nm + reserve_nm, rel_tol=1e-12), (rtg_nm, k)
    # the nominal vehicle on its profile, a vehicle short of it, one of less L/D: no bank
    assert T.range_bank_predicted(2000.0 * FT_PER_NM, 0.0, 0.0, 1.0, 1.0, min_ft) == 0.0
    assert T.range_bank_predicted(2000.0 * FT_PER_NM, 50.0 * FT_PER_NM, 0.0, 1.0, 1.0, min_ft) == 0.0
    assert T.range_bank_predicted(2000.0 * FT_PER_NM, 0.0, 0.0, 0.9, 1.0, min_ft) == 0.0
    # its gain; off at 0
    full = T.range_bank_predicted(2000.0 * FT_PER_NM, 0.0, 0.0, 1.17, 1.0, min_ft)
    assert math.isclose(T.range_bank_predicted(2000.0 * FT_PER_NM, 0.0, 0.0, 1.17, 0.5, min_ft), 0.5 * full, rel_tol=1e-12)
    assert T.range_bank_predicted(2000.0 * FT_PER_NM, 0.0, 0.0, 1.17, 0.0, min_ft) == 0.0
    # faded out as the profile's range to go falls from 2 min to min (45 nm: half), none below
    half = T.range_bank_predicted(45.0 * FT_PER_NM, 0.0, 0.0, 1.17, 1.0, min_ft)
    assert math.isclose(half, 0.5 * math.acos(1.0 / 1.17), rel_tol=1e-12)
    assert T.range_bank_predicted(25.0 * FT_PER_NM, 0.0, 0.0, 1.17, 1.0, min_ft) == 0.0


def test_the_ld_estimate_filters_the_measured_ld_over_the_tables_and_holds_without_air():
    y, w, ap, inp, sv = _arrays(0.0)
    f = np.zeros((Y.N_FG, 1))
    ap[A.AP_LD_EST_TAU_S, 0] = 20.0
    ap[A.AP_LD_EST_QBAR_MIN_PSF, 0] = 2.0
    y[Y.Y_LD_RATIO, 0] = 1.0
    f[Y.F_CL, 0], f[Y.F_CD, 0] = 0.6, 0.5  # the tables' L/D: 1.2
    w[Y.W_LD_MEAS, 0] = 1.5  # measured: 1.25 x the tables'
    w[Y.W_QBAR_PSF, 0] = 10.0
    assert math.isclose(T.ld_ratio_rate(y, w, f, ap, 0), (1.25 - 1.0) / 20.0, rel_tol=1e-12)
    w[Y.W_QBAR_PSF, 0] = 1.0  # below the accelerometers' threshold: it holds
    assert T.ld_ratio_rate(y, w, f, ap, 0) == 0.0
    w[Y.W_QBAR_PSF, 0] = 10.0
    w[Y.W_LD_MEAS, 0] = 0.0  # no drag measured: no ratio
    assert T.ld_ratio_rate(y, w, f, ap, 0) == 0.0


def test_a_vehicle_of_more_ld_may_bank_that_much_further_under_the_load_factor_limit():
    vc, mu_max = 25900.0, math.radians(60.0)
    for v_fps, k, exponent in ((3000.0, 1.17, 1.0), (8000.0, 1.1, 1.0), (12000.0, 0.9, 1.0), (3000.0, 1.17, 2.0),
                               (5000.0, 1.05, 0.0)):
        got = T.range_bank_limit(v_fps, mu_max, 1.0, vc, k, exponent)
        # nz cos(mu) = 1 - (V/Vc)^2 at nz = 1.0 g x max(1, k)^exponent
        assert math.isclose(max(1.0, k) ** exponent * math.cos(got), 1.0 - (v_fps / vc) ** 2, rel_tol=1e-12), v_fps


def test_the_predicted_part_adds_to_the_error_terms_and_a_failed_guidance_drops_it():
    y, w, ap, inp, sv = _range_arrays(dr_error_nm=-2.0)
    sv[T.SV_RANGE_BANK_FF, 0] = math.radians(25.0)

    def bank():
        return math.degrees(T.bank_command(y, w, inp, ap, sv, 0.0, 0.0, 0))
    assert math.isclose(bank(), 25.0 + 2.0 * K_RANGE_DEG_PER_NM, rel_tol=1e-12)
    y[Y.Y_RANGE_BANK_I, 0] = math.radians(-10.0)  # the integral may take back part of it
    assert math.isclose(bank(), 15.0 + 2.0 * K_RANGE_DEG_PER_NM, rel_tol=1e-12)
    # ... but no further than the predicted part (its rate stops there)
    y[Y.Y_RANGE_BANK_I, 0] = math.radians(-25.0)
    w[Y.W_DR_ERR_FT, 0] = 5.0 * FT_PER_NM
    assert T.range_bank_integral_rate(y, w, inp, ap, sv, 0) == 0.0
    y[Y.Y_RANGE_BANK_I, 0] = 0.0
    w[Y.W_DR_ERR_FT, 0] = -2.0 * FT_PER_NM
    inp[Y.I_GUIDANCE_FAIL, 0] = Y.GUIDANCE_FROZEN
    inp[Y.I_FROZEN_DR_FT, 0] = -2.0 * FT_PER_NM
    assert math.isclose(bank(), 2.0 * K_RANGE_DEG_PER_NM, rel_tol=1e-12)


def test_the_reserve_is_whole_for_a_vehicle_of_less_ld_and_none_for_the_others():
    from sim_core.machine import load_trfcs  # noqa: PLC0415

    _, table, _ = load_trfcs("trfcs")
    y, w, ap, inp, sv = _arrays(0.0)
    w[Y.W_V_FPS, 0] = 14000.0
    ap[A.AP_RESERVE_LD_SPAN, 0] = 0.1
    reserve = {}
    for k in (0.85, 0.9, 0.95, 1.0, 1.1):
        y[Y.Y_LD_RATIO, 0] = k
        T.schedule_values(y, w, inp, ap, table, sv, 0)
        reserve[k] = sv[T.SV_PROFILE_RESERVE_FT, 0]
    assert reserve[0.85] > 0.0 and math.isclose(reserve[0.85], reserve[0.9], rel_tol=1e-12)
    assert math.isclose(reserve[0.95], 0.5 * reserve[0.9], rel_tol=1e-9)
    assert reserve[1.0] == reserve[1.1] == 0.0
    ap[A.AP_RESERVE_LD_SPAN, 0] = 0.0  # no span: whole for every vehicle
    T.schedule_values(y, w, inp, ap, table, sv, 0)
    assert sv[T.SV_PROFILE_RESERVE_FT, 0] == reserve[0.85]


def test_the_predicted_parts_early_share_waits_for_the_pull_outs_bottom():
    # the gate: none at the sink rate and faster, whole from half of it, linear between; 0: no gate
    sink_fps = 350.0
    for climb_fps, want in ((-500.0, 0.0), (-350.0, 0.0), (-262.5, 0.5), (-175.0, 1.0), (0.0, 1.0), (300.0, 1.0)):
        assert math.isclose(T.range_bank_early_gate(climb_fps, sink_fps), want, abs_tol=1e-12), climb_fps
    assert T.range_bank_early_gate(-2000.0, 0.0) == 1.0


def test_the_predicted_scale_splits_into_the_range_banks_share_and_the_gated_early_share():
    from sim_core.machine import load_trfcs  # noqa: PLC0415

    _, table, _ = load_trfcs("trfcs")
    y, w, ap, inp, sv = _arrays(0.0)
    y[Y.Y_LD_RATIO, 0] = 1.1  # more L/D than the tables: a predicted bank
    ap[A.AP_RANGE_BANK_PREDICT, 0] = 1.0
    ap[A.AP_RANGE_BANK_PREDICT_MIN_FT, 0] = 30.0 * FT_PER_NM
    ap[A.AP_RESERVE_LD_SPAN, 0] = 0.05  # the shipped span: no reserve for a vehicle of more L/D
    ap[A.AP_RANGE_BANK_PREDICT_SINK_FPS, 0] = 350.0
    w[Y.W_RTG_FT, 0] = 3000.0 * FT_PER_NM
    whole = math.acos(1.0 / 1.1)  # on the profile (DR_E = 0, no reserve at this L/D)
    # the shipped schedules: range_bank_scale 1 to 20,000 ft/s and 0 from 23,000, the predicted scale
    # 1 throughout; the early share (predicted - range_bank_scale) x the gate at the words' climb rate
    for v_fps, always, early in ((14000.0, 1.0, 0.0), (21500.0, 0.5, 0.5), (24000.0, 0.0, 1.0)):
        for climb_fps, gate in ((0.0, 1.0), (-262.5, 0.5), (-400.0, 0.0)):
            w[Y.W_V_FPS, 0] = v_fps
            w[Y.W_GAMMA, 0] = math.asin(climb_fps / v_fps)
            T.schedule_values(y, w, inp, ap, table, sv, 0)
            want = (always + early * gate) * whole
            assert math.isclose(sv[T.SV_RANGE_BANK_FF, 0], want, rel_tol=1e-9, abs_tol=1e-15), (v_fps, climb_fps)
