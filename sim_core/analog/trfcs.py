"""The TRFCS control laws (seed 001 eqs. 56-59), shapes and gains from assets/trfcs.toml.

Pitch (eq. 56, delta_E = f1(Tdot)): the sensor's temperature rate, filtered, against its
command sets the angle of attack the elevator trims to. Its alpha-dot term (eq. 53) damps the
short period; its slow part, which follows the sink rate, damps the skipping phugoid. The command
is the equilibrium-glide temperature rate Ts h(V) plus the guidance's (or the pilot's) bias.
Roll and yaw (eqs. 57-58) are the seed's, and the bank command (eq. 59, mu_c = f3(Tdot)) is the
guidance's bank held inside an authority that shrinks while the heating runs ahead of command:
the guidance is filtered, so the vehicle's safety does not depend on it (claim 3).
"""

import math

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.dos.function_generator import fg1
from sim_core.jit import inline_kernel, kernel


# schedule values of the pitch law (sv), evaluated once per digital frame
SV_ALPHA_REF = 0
SV_ALPHA_MIN = 1
SV_ALPHA_MAX = 2
SV_SLOW_SCALE = 3
SV_GUIDANCE_SCALE = 4
SV_GLIDE_RATE = 5
SV_SKIP_LEAD = 6
SV_SKIP_BANK = 7
SV_HDOT_SCALE = 8
SV_CR_GAIN_SCALE = 9
SV_GUIDANCE_LONG_SCALE = 10
SV_RANGE_BANK_SCALE = 11
SV_RANGE_BANK_DEADBAND_FT = 12
SV_PROFILE_RESERVE_FT = 13
SV_RANGE_BANK_MAX = 14
SV_RANGE_BANK_FF = 15
SV_GUIDANCE_ALPHA = 16  # rad: the down-range loop's (or the pilot's) bias through the slow path, held over a frame
N_SV = 17
# a skip bank keeps the side it is on (a reversal would pass wings level, where the lift climbs);
# from wings level it takes the guidance's (or the pilot's) side
SKIP_BANK_SIDE_RAD = math.radians(1.0)


@kernel
def equilibrium_glide_rate_per_s(v_fps, ld_ref, vc_fps, g0):
    """h(V) = d ln Ts/dt along an equilibrium glide: Ts^4 ~ sqrt(rho) V^3 with rho from
    L = W (1 - V^2/Vc^2), and Vdot = -g (1 - V^2/Vc^2) / (L/D)."""
    if v_fps < 100.0:
        return 0.0
    x = v_fps * v_fps / (vc_fps * vc_fps)
    return -g0 / (4.0 * ld_ref) * (2.0 * (1.0 - x) / v_fps - v_fps / (vc_fps * vc_fps))


@kernel
def range_bank_limit(v_fps, range_bank_max, nz_g, vc_fps, ld_ratio, ld_exponent):
    """The range bank's limit at V: range_bank_max, and (nz_g > 0) no more bank than an equilibrium
    glide flies at nz_g: L cos(mu) = W (1 - V^2/Vc^2), so nz = (1 - V^2/Vc^2) / cos(mu). Near
    circular speed the lift carries little weight and the bank is free; at low speed 1.2 g allows
    37 deg. A vehicle whose L/D estimate is above its tables' (ld_ratio > 1) may pull
    ld_ratio^ld_exponent times more: it needs cos(mu) = 1 / ld_ratio to fly the nominal's glide,
    and with it the nominal's range, and its energy errors a bank beyond that (the limit is on the
    bank an energy error asks for, not on the vehicle's L/D)."""
    if nz_g <= 0.0:
        return range_bank_max
    cos_min = (1.0 - v_fps * v_fps / (vc_fps * vc_fps)) / (nz_g * max(1.0, ld_ratio) ** ld_exponent)
    if cos_min <= 0.0:
        return range_bank_max
    return min(range_bank_max, math.acos(min(1.0, cos_min)))


@kernel
def range_bank_predicted(rtg_ft, dr_error_ft, reserve_ft, ld_ratio, gain, min_ft):
    """The bank whose equilibrium glide flies the range to go (rad, x gain): an equilibrium glide's
    range from V is proportional to its vertical L/D, so a vehicle of ld_ratio x its tables' L/D,
    banked to mu, flies ld_ratio cos(mu) x the nominal's range from V, the profile's RTG_d(V) =
    RTG - DR_E; its aim is the reserve long of the profile, as the down-range loops'. Near circular
    speed the profile's range changes by hundreds of nm per 100 ft/s, so a range error there says
    little in nm and much as this ratio; 0 once the ratio asks for no bank (a vehicle short or of
    less L/D), and faded out as RTG_d falls from 2 min_ft to min_ft, where the ratio of two small
    ranges is noise."""
    rtg_profile_ft = rtg_ft - dr_error_ft
    if gain <= 0.0 or rtg_profile_ft <= min_ft or ld_ratio <= 0.0:
        return 0.0
    ratio = (rtg_ft + reserve_ft) / (ld_ratio * rtg_profile_ft)
    if ratio >= 1.0:
        return 0.0
    return gain * min(1.0, rtg_profile_ft / min_ft - 1.0) * math.acos(max(0.0, ratio))


@inline_kernel
def ld_ratio_rate(y, w, f, ap, s):
    """d/dt of Y_LD_RATIO: a first-order filter of the measured L/D (the digital's word W_LD_MEAS,
    an accelerometer package's reading) over the onboard tables' (the function generator's C_L /
    C_D at the analog's alpha and Mach), held below the dynamic pressure at which the
    accelerations resolve a ratio and while the tables give no drag."""
    x, measured, c_l, c_d = y[Y.Y_LD_RATIO, s], w[Y.W_LD_MEAS, s], f[Y.F_CL, s], f[Y.F_CD, s]
    tau, qbar_min, qbar = ap[A.AP_LD_EST_TAU_S, s], ap[A.AP_LD_EST_QBAR_MIN_PSF, s], w[Y.W_QBAR_PSF, s]
    # one select, no branches: the hybrid fan's laws pass stays a SIMD loop
    valid = (qbar >= qbar_min) & (c_l > 0.0) & (c_d > 0.0) & (measured > 0.0) & (tau > 0.0)
    rate = (measured * c_d / max(c_l, 1e-12) - x) / max(tau, 1e-12)
    return rate if valid else 0.0


@kernel
def clamp(x, lo, hi):
    return min(hi, max(lo, x))


@kernel
def guidance_error(error_ft, inp, frozen_index, s):
    """The guidance error the TRFCS sees: as computed, frozen, or hard-over (instructor failure)."""
    failure = int(inp[Y.I_GUIDANCE_FAIL, s])
    if failure == Y.GUIDANCE_FROZEN:
        return inp[frozen_index, s]
    if failure == Y.GUIDANCE_WILD:
        return 1.0e12  # clamped by the authority limits downstream
    return error_ft


@kernel
def range_bank_early_gate(climb_fps, sink_fps):
    """0..1: the share of the predicted range bank beyond range_bank_scale's, none while the
    vehicle sinks faster than sink_fps, whole from half that sink rate (0: always whole). Near
    circular speed that share banks a vehicle that skips while it skips; before the first pull-out's
    bottom a bank only deepens the pull-out and raises the peak Ts."""
    if sink_fps <= 0.0:
        return 1.0
    return clamp(2.0 * (climb_fps + sink_fps) / sink_fps, 0.0, 1.0)


@kernel
def tdot_command_bias(w, inp, ap, sv, s):
    """R/s: the temperature-rate command's bias, the down-range loop's in the automatic mode (its
    two sides scheduled with V, aimed a reserve long of the profile), the pilot's in the manual,
    faded near the Ts limit and the qbar limiter's onset. ``sv`` holds the frame's schedules
    (schedule_values fills it before this is called)."""
    mode = int(inp[Y.I_CONTROL_MODE, s])
    manual_bias = inp[Y.I_TDOT_CMD_R_S, s]
    guidance_scale, long_scale, reserve_ft = sv[SV_GUIDANCE_SCALE, s], sv[SV_GUIDANCE_LONG_SCALE, s], sv[SV_PROFILE_RESERVE_FT, s]
    dr_error = guidance_error(w[Y.W_DR_ERR_FT, s], inp, Y.I_FROZEN_DR_FT, s)
    ts, qbar = w[Y.W_TS_R, s], w[Y.W_QBAR_PSF, s]
    k_dr, bias_max, ts_limit = ap[A.AP_K_DR, s], ap[A.AP_TDOT_BIAS_MAX, s], ap[A.AP_TS_GUIDANCE_LIMIT_R, s]
    ts_fade, qbar_fade = ap[A.AP_TS_GUIDANCE_FADE_R, s], ap[A.AP_QBAR_GUIDANCE_FADE_PSF, s]
    qbar_limit = ap[A.AP_QBAR_LIMIT_PSF, s]
    if mode == Y.CONTROL_FIXED:
        return 0.0
    if mode == Y.CONTROL_AUTO:
        # the down-range loop is scheduled with V: the entry's first pull-out belongs to the
        # temperature-rate loop alone. Its two sides have schedules of their own: short of the
        # profile (DR_E > 0) the bias lowers alpha toward the best L/D and the vehicle sinks, which
        # is safe as soon as the pull-out is over; long of it the bias raises alpha, and near
        # circular speed the extra lift climbs (a skip), so that side comes in later
        # it aims a reserve long of the nominal's profile (schedule profile_reserve_nm), as the
        # range bank does
        aim_error = dr_error + reserve_ft
        scale = guidance_scale if aim_error >= 0.0 else long_scale
        bias = clamp(k_dr * scale * aim_error, -bias_max, bias_max)
    else:
        bias = manual_bias
    if bias > 0.0:
        # near the temperature limit the guidance (or the pilot) may slow the heating, not hasten
        # it: the allowance fades over the ts_fade R below the limit, so alpha sees no step
        bias *= clamp((ts_limit - ts) / ts_fade, 0.0, 1.0)
        # likewise below the dynamic-pressure limiter's onset: a bias that asks for a dive there
        # only drives the vehicle into the limiter, which then must fight it (the peak qbar
        # overshoots the limit by what the bias is worth)
        if qbar_fade > 0.0:
            bias *= clamp((qbar_limit - qbar) / qbar_fade, 0.0, 1.0)
    return bias


@kernel
def schedule_values(y, w, inp, ap, sched, sv, s):
    """The laws' velocity schedules at the trajectory words' V (held over a digital frame, so the
    machine evaluates them once a frame, not at every analog step), and the range bank's limit and
    feed-forward at the L/D estimate of the frame's start (it moves over tens of seconds)."""
    v, ld_ratio = w[Y.W_V_FPS, s], y[Y.Y_LD_RATIO, s]
    sv[SV_ALPHA_REF, s] = math.radians(fg1(v, sched[0], sched[1]))
    sv[SV_ALPHA_MIN, s] = math.radians(fg1(v, sched[0], sched[2]))
    sv[SV_ALPHA_MAX, s] = math.radians(fg1(v, sched[0], sched[3]))
    sv[SV_SLOW_SCALE, s] = fg1(v, sched[0], sched[4])
    sv[SV_GUIDANCE_SCALE, s] = fg1(v, sched[0], sched[5])
    sv[SV_SKIP_LEAD, s] = fg1(v, sched[0], sched[6])
    sv[SV_SKIP_BANK, s] = fg1(v, sched[0], sched[7])
    sv[SV_HDOT_SCALE, s] = fg1(v, sched[0], sched[8])
    sv[SV_CR_GAIN_SCALE, s] = fg1(v, sched[0], sched[9])
    sv[SV_GUIDANCE_LONG_SCALE, s] = fg1(v, sched[0], sched[10])
    sv[SV_RANGE_BANK_SCALE, s] = fg1(v, sched[0], sched[11])
    sv[SV_RANGE_BANK_DEADBAND_FT, s] = fg1(v, sched[0], sched[12])
    # the reserve is for a vehicle of less L/D than its tables (it cannot hold the profile over the
    # last 8,000 ft/s, where the qbar limiter keeps it from its best L/D); the others aim the profile
    reserve_span = ap[A.AP_RESERVE_LD_SPAN, s]
    reserve_share = 1.0 if reserve_span <= 0.0 else clamp((1.0 - ld_ratio) / reserve_span, 0.0, 1.0)
    sv[SV_PROFILE_RESERVE_FT, s] = reserve_share * fg1(v, sched[0], sched[13])
    sv[SV_RANGE_BANK_MAX, s] = range_bank_limit(v, ap[A.AP_RANGE_BANK_MAX, s], ap[A.AP_RANGE_BANK_NZ_G, s],
                                                ap[A.AP_VC_FPS, s], ld_ratio, ap[A.AP_RANGE_BANK_NZ_LD_EXP, s])
    predicted = range_bank_predicted(w[Y.W_RTG_FT, s], w[Y.W_DR_ERR_FT, s], sv[SV_PROFILE_RESERVE_FT, s], ld_ratio,
                                     ap[A.AP_RANGE_BANK_PREDICT, s], ap[A.AP_RANGE_BANK_PREDICT_MIN_FT, s])
    # the predicted part's scale (schedule range_bank_predicted_scale): the share range_bank_scale
    # also gives is always on; what it gives beyond (near circular speed) waits for the pull-out's
    # bottom, read from the words' climb rate (here, once a frame, not in the laws pass: one more
    # load there and LLVM no longer vectorises it)
    predicted_scale, range_scale = fg1(v, sched[0], sched[14]), sv[SV_RANGE_BANK_SCALE, s]
    early_gate = range_bank_early_gate(v * math.sin(w[Y.W_GAMMA, s]), ap[A.AP_RANGE_BANK_PREDICT_SINK_FPS, s])
    sv[SV_RANGE_BANK_FF, s] = (min(predicted_scale, range_scale)
                               + max(0.0, predicted_scale - range_scale) * early_gate) * predicted
    sv[SV_GLIDE_RATE, s] = equilibrium_glide_rate_per_s(v, ap[A.AP_LD_REF, s], ap[A.AP_VC_FPS, s], ap[A.AP_G0_FPS2, s])
    # the temperature-rate command's bias reads only the words, the inputs and the schedules: it is
    # held over a frame as they are, so the laws pass does not recompute it at every analog step
    sv[SV_GUIDANCE_ALPHA, s] = ap[A.AP_K_ALPHA_TDOT_SLOW, s] * fg1(v, sched[0], sched[15]) * tdot_command_bias(w, inp, ap, sv, s)


@inline_kernel
def climb_rate_fps(w, sin_gamma, s):
    """V sin(gamma), ft/s: the climb rate the pitch law and the skip bank read, computed once per
    analog step from the attitude's sin(gamma) (analog_attitude's, vecmath's sine: the hybrid
    fan's step is SIMD code, and both laws must see the same value)."""
    return w[Y.W_V_FPS, s] * sin_gamma


@inline_kernel
def pitch_command(y, w, inp, ap, sv, nz_g, climb_fps, s):
    """(alpha_cmd rad, heating above the unbiased reference R/s) of the pitch channel; ``sv`` from
    ``schedule_values`` for the current words, ``climb_fps`` from ``climb_rate_fps``."""
    # every array is read before the first branch or return: numba then prunes the reference
    # counting of the arguments (two atomic operations per array and call, every analog step)
    alpha_ref, alpha_min, alpha_max = sv[SV_ALPHA_REF, s], sv[SV_ALPHA_MIN, s], sv[SV_ALPHA_MAX, s]
    slow_scale, glide_rate, guidance_alpha = sv[SV_SLOW_SCALE, s], sv[SV_GLIDE_RATE, s], sv[SV_GUIDANCE_ALPHA, s]
    mode = int(inp[Y.I_CONTROL_MODE, s])
    fixed_alpha = inp[Y.I_FIXED_ALPHA, s]
    ts, qbar = w[Y.W_TS_R, s], w[Y.W_QBAR_PSF, s]
    tdot_f, tdot_s, q = y[Y.Y_TDOT_F, s], y[Y.Y_TDOT_S, s], y[Y.Y_Q, s]
    lead_s, tdot_lead, tau_slow = sv[SV_SKIP_LEAD, s], y[Y.Y_TDOT_LEAD, s], ap[A.AP_TAU_TDOT_SLOW_S, s]
    k_fast, k_slow, k_q = ap[A.AP_K_ALPHA_TDOT, s], ap[A.AP_K_ALPHA_TDOT_SLOW, s], ap[A.AP_K_ALPHA_Q, s]
    qbar_limit, k_qbar = ap[A.AP_QBAR_LIMIT_PSF, s], ap[A.AP_K_QBAR, s]
    nz_limit, k_nz = ap[A.AP_NZ_LIMIT_G, s], ap[A.AP_K_NZ, s]
    k_hdot, hdot_scale = ap[A.AP_K_ALPHA_HDOT, s], sv[SV_HDOT_SCALE, s]
    if mode == Y.CONTROL_FIXED:
        return fixed_alpha, 0.0
    tdot_ref = ts * glide_rate
    # the skip path's lead (scheduled in V: the first pull-out only): the slow filter's rate of
    # change, estimated from a short filter of the same signal, undoes part of its 15 s lag, so
    # alpha comes off the ceiling as the pull-out nears, not after the climb has begun
    excess = tdot_s + lead_s * (tdot_lead - tdot_s) / tau_slow - tdot_ref
    # two paths from the one sensor: the band-passed rate carries alpha-dot (eq. 53) and damps the
    # short period; the slowly filtered rate follows the sink rate and damps the skip. The
    # command's bias (tdot_command_bias: the guidance's or the pilot's) goes through the slow
    # path's gain with a schedule of its own (guidance_alpha_scale), so it raises the command by
    # what it lowers alpha
    alpha_cmd = alpha_ref + k_fast * (tdot_f - tdot_s) + k_slow * slow_scale * excess - guidance_alpha - k_q * q
    # the pull-out's rate term (scheduled in V): the sink rate itself, without the skip path's
    # 15 s lag, so alpha comes down as the fall is arrested, not after the climb has begun
    alpha_cmd -= k_hdot * hdot_scale * climb_fps
    # authority limiters: more lift (higher alpha) when the dynamic pressure runs over its limit,
    # less when the load factor does; the load limit wins, being applied last
    if qbar > qbar_limit:
        alpha_cmd += k_qbar * (qbar - qbar_limit)
    if nz_g > nz_limit:
        alpha_cmd -= k_nz * (nz_g - nz_limit)
    # f3 judges the heating against the unbiased reference, so a wild guidance cannot talk the
    # bank authority up
    return clamp(alpha_cmd, alpha_min, alpha_max), tdot_s - tdot_ref


@inline_kernel
def bank_command(y, w, inp, ap, sv, tdot_cmd_excess, climb_fps, s):
    """mu_c (rad): f3 keeps the guidance's (or pilot's) bank inside a heating-dependent authority,
    and banks the lift out of the vertical while the heating runs below the reference at high
    speed (the skip bank); ``climb_fps`` from ``climb_rate_fps``."""
    mode = int(inp[Y.I_CONTROL_MODE, s])  # arrays read before the first branch, as in pitch_command
    fixed_bank, bank_trim = inp[Y.I_FIXED_BANK, s], inp[Y.I_BANK_TRIM, s]
    cr_error = guidance_error(w[Y.W_CR_ERR_FT, s], inp, Y.I_FROZEN_CR_FT, s)
    mu_max, k_mu, mu_min_limit, k_cr = ap[A.AP_MU_MAX, s], ap[A.AP_K_MU_TDOT, s], ap[A.AP_MU_MIN_LIMIT, s], ap[A.AP_K_CR, s]
    k_skip, skip_scale, mu_now = ap[A.AP_K_MU_SKIP, s], sv[SV_SKIP_BANK, s], y[Y.Y_MU_CMD, s]
    cr_scale = sv[SV_CR_GAIN_SCALE, s]
    side_ft, k_skip_hdot = ap[A.AP_SKIP_SIDE_FT, s], ap[A.AP_K_MU_SKIP_HDOT, s]
    sink_fps = ap[A.AP_SKIP_SINK_FPS, s]
    dr_error = guidance_error(w[Y.W_DR_ERR_FT, s], inp, Y.I_FROZEN_DR_FT, s)
    k_range, range_scale, deadband_ft = ap[A.AP_K_MU_RANGE, s], sv[SV_RANGE_BANK_SCALE, s], sv[SV_RANGE_BANK_DEADBAND_FT, s]
    range_integral, reserve_ft = y[Y.Y_RANGE_BANK_I, s], sv[SV_PROFILE_RESERVE_FT, s]
    range_bank_max, range_ff = sv[SV_RANGE_BANK_MAX, s], sv[SV_RANGE_BANK_FF, s]
    guidance_ok = int(inp[Y.I_GUIDANCE_FAIL, s]) == Y.GUIDANCE_OK
    heating_past_peak = y[Y.Y_TDOT_LEAD, s] < w[Y.W_TS_R, s] * sv[SV_GLIDE_RATE, s]
    if mode == Y.CONTROL_FIXED:
        return fixed_bank
    limit = mu_max - k_mu * max(0.0, tdot_cmd_excess)
    limit = max(limit, mu_min_limit)
    if mode == Y.CONTROL_AUTO:
        # the cross-range gain is scheduled with V (schedule cross_range_gain_scale): a bank costs
        # the most range near circular speed, where the range flown per unit of ln V is largest,
        # and over the first pull-out; late in the entry the down-range loop cannot buy the range
        # back. So the gain is small near circular speed, the turn flown at mid speed, and firm at
        # low speed, where the last nm must close (docs/trfcs_design.md, "The cross-range law")
        wanted = k_cr * cr_scale * cr_error
        # the range bank: a vehicle long of the profile (DR_E < 0) banks its lift out of the
        # vertical, sinks into denser air and sheds the surplus energy as drag; the bank is the
        # lever that is left once alpha is near its ceiling, as it is late in the entry. Its
        # integral holds the bank a vehicle of more L/D than the nominal needs to stay on the
        # profile (cos mu = nominal L/D / its L/D) with no standing error. Both loops aim a
        # reserve long of the nominal's profile over mid speed (schedule profile_reserve_nm),
        # spent by the end: a vehicle of less L/D than the nominal cannot hold the profile over
        # the last 8,000 ft/s, where the qbar limiter keeps it from its best L/D, and needs that
        # energy there (docs/trfcs_design.md, "The range bank")
        # at most range_bank_max, and no more than a banked equilibrium glide flies at
        # range_bank_nz_g (range_bank_limit): at low speed the glide pulls 1/cos(mu) g, and a vehicle
        # far long that banked to f3's 60 deg there dived and pulled out at 1.7-2 g; the peak load
        # factor is to stay nearly the same from every entry state (claim 2)
        # the predicted part (range_bank_predicted) carries a vehicle long of the profile, or of
        # more L/D than its tables, from the moment it is known; the error terms trim what it leaves
        # (the predicted part reads the guidance's range words: a failed guidance, frozen or
        # hard-over, gives it none; the error terms see the failed DR_E as before)
        if not guidance_ok:
            range_ff = 0.0
        range_bank = clamp(range_ff - k_range * range_scale * (dr_error + reserve_ft)
                           + clamp(range_integral, -range_bank_max, range_bank_max), 0.0, range_bank_max)
        if range_bank > abs(wanted):
            wanted = range_bank_side(mu_now, cr_error, k_cr, deadband_ft) * range_bank
    else:
        wanted = bank_trim
    # the skip bank: near circular speed the centrifugal relief leaves almost no weight for the
    # lift to carry, so even the alpha floor's lift climbs out of the pull-out (the heating falls
    # below the equilibrium-glide reference). Banking turns part of that lift sideways: the bank's
    # size is at least k_skip s(V) times the heating's deficit, on the side the guidance (or the
    # pilot) asks for, and once banked it keeps that side
    # (optionally also k_skip_hdot per ft/s of climb, counted from a sink of sink_fps: the pull-out's
    # end read without the heating's lag, so the bank, rate-limited, is in place as the climb begins.)
    # Both terms wait for the heating's peak (the short-filtered trajectory rate below its
    # reference): before it the heating's deficit is the thin air's, not a skip, and a bank would
    # deepen the pull-out and raise the peak temperature
    climb_term = k_skip_hdot * max(0.0, climb_fps + sink_fps)
    skip = skip_scale * (k_skip * max(0.0, -tdot_cmd_excess) + climb_term) if heating_past_peak else 0.0
    if skip > abs(wanted):
        side = mu_now if abs(mu_now) > SKIP_BANK_SIDE_RAD else wanted
        # with a cross-range deadband the skip bank spends no cross range the guidance did not ask
        # for: beyond it, the side that closes the error (the guidance's, k_cr > 0); within, its side
        if side_ft > 0.0 and abs(cr_error) > side_ft:
            side = cr_error
        wanted = skip if side >= 0.0 else -skip
    return clamp(wanted, -limit, limit)


@inline_kernel
def range_bank_side(mu_now, cr_error, k_cr, deadband_ft):
    """+1 or -1: the range bank keeps the side it is banked to (a reversal passes wings level and
    costs the bank's effect while it lasts) until the cross-range error it opens passes the
    deadband; from wings level, and then, it takes the side that closes the error."""
    closing = 1.0 if cr_error * k_cr >= 0.0 else -1.0
    if abs(mu_now) <= SKIP_BANK_SIDE_RAD:
        return closing
    side = 1.0 if mu_now > 0.0 else -1.0
    if side != closing and abs(cr_error) > deadband_ft:
        return closing
    return side


@inline_kernel
def range_bank_integral_rate(y, w, inp, ap, sv, s):
    """d/dt of Y_RANGE_BANK_I: k_i s(V) x the distance long of the profile past the reserve
    (-DR_E - reserve), in the automatic mode only; held inside [-feed-forward, range_bank_max] (no windup: it may
    always come back)."""
    x, k_i, scale, mu_max = y[Y.Y_RANGE_BANK_I, s], ap[A.AP_K_MU_RANGE_I, s], sv[SV_RANGE_BANK_SCALE, s], sv[SV_RANGE_BANK_MAX, s]
    reserve_ft, range_ff = sv[SV_PROFILE_RESERVE_FT, s], sv[SV_RANGE_BANK_FF, s]
    if int(inp[Y.I_GUIDANCE_FAIL, s]) != Y.GUIDANCE_OK:
        range_ff = 0.0
    mode = int(inp[Y.I_CONTROL_MODE, s])
    dr_error = guidance_error(w[Y.W_DR_ERR_FT, s], inp, Y.I_FROZEN_DR_FT, s)
    if mode != Y.CONTROL_AUTO:
        return 0.0
    rate = -k_i * scale * (dr_error + reserve_ft)
    # it may take back what the feed-forward gives too much (down to -range_ff), never more
    if (rate > 0.0 and x >= mu_max) or (rate < 0.0 and x <= -range_ff):
        return 0.0
    return rate


@inline_kernel
def lateral_commands(y, mu, mu_c, ap, s):
    """Eqs. 57-58 with the actuators' present positions closing the aileron-rudder cross-feeds."""
    delta_a = ap[A.AP_K1, s] * (mu - mu_c) + ap[A.AP_K2, s] * y[Y.Y_P, s] + ap[A.AP_K3, s] * y[Y.Y_DR, s]
    delta_r = ap[A.AP_K_DTDOT, s] * y[Y.Y_DTDOT_F, s] + ap[A.AP_K4, s] * y[Y.Y_DA, s]
    return delta_a, delta_r
