"""One place that shows the data flow of the HYDAC 2400 emulation, tick by tick:

    at every digital frame (T1):  digital state -> 18 trajectory words (D-A) -> analog;
                                  analog alpha, beta, mu (A-D) -> digital; digital RK4 one frame
    every 2 SM8:                  alpha, delta_E (A-D) -> function generator -> coefficients (D-A)
    every PWM period:             attitude errors -> jet duty cycles (DOS reaction-jet logic)
    every analog step:            analog section integrated (second-order Adams-Bashforth)

In the `1965` fidelity the transfers are sampled and held at those rates, with the function
generator's computing delay of one sample and A-D/D-A quantisation; in `ideal` every transfer
happens at every analog step, unquantised. Time is an integer tick count (sim_core.dos.timing).
"""

import math

import numpy as np

from sim_core import variables as C
from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog.dynamics import (ATT_SIN_GAMMA, jet_torque, analog_attitude, analog_controls_de,
                                     analog_derivatives, analog_rates_jets, elevator_trim_searched)
from sim_core.analog.trfcs import (N_SV, bank_command, climb_rate_fps, ld_ratio_rate, pitch_command, range_bank_integral_rate,
                                   schedule_values)
from sim_core.digital import state as S
from sim_core.digital.frame import fill_digital_channels, signed_range_to_go_ft
from sim_core.digital.translational import rk4_step, translational_derivatives
from sim_core.dos.function_generator import fg1, fg2
from sim_core.dos.modes import END_BUFFER_FULL, END_GROUND, END_NONFINITE, END_RUNNING, END_TF, END_VELOCITY
from sim_core.dos.reaction_jets import jets_for_commands, pwm_command, pwm_duty
from sim_core.dos.timing import TICKS_PER_S
from sim_core.dos.transfers import quantize
from sim_core.jit import exact_kernel, inline_kernel, kernel
from sim_core.units import DEG_PER_RAD, FT_PER_NM
from sim_core.vehicle import FG1_CL_BETA, FG1_CL_DA, FG1_CN_BETA, FG1_CN_DA, FG2_CD, FG2_CL, FG2_CM, FG2_CY_BETA

# machine configuration vector
MC_ANALOG_TICKS = 0
MC_FRAME_TICKS = 1
MC_FG_TICKS = 2
MC_TELEMETRY_TICKS = 3
MC_BITS = 4  # converter word length, sign included; 0 = ideal
MC_HOWE = 5  # 1: feed alpha + 1.5 alpha_dot T to the converters
MC_PWM_TICKS = 6
MC_MIN_PULSE_TICKS = 7
MC_STOP_ALTITUDE_FT = 8
MC_STOP_VELOCITY_FPS = 9
MC_PIPELINE = 10  # 1: the function generator's outputs appear one sample after its inputs
N_MC = 11

# DOS registers
D_DUTY_PITCH = 0
D_DUTY_ROLL = 1
D_DUTY_YAW = 2
D_JETS = 3
D_LAST_ALPHA_DOT = 4
D_LAST_BETA_DOT = 5
D_LAST_MU_DOT = 6
D_NEXT_FRAME_TICK = 7  # the schedule is kept as "next due" ticks, so a new DLT (TS) takes
D_NEXT_TELEMETRY_TICK = 8  # effect at the next frame without disturbing the current one
N_D = 9

# converter full scales (the HYDAC's machine units): A-D of the attitude, D-A of the words
FS_ANGLE = math.pi
FS_COEFF = 8.0
WORD_FULL_SCALE = (32768.0, 1024.0, 32.0, math.pi / 2, math.pi, 0.125, 0.125, 0.01, 0.01, 0.01,
                   8192.0, 128.0, 2.0**25, 2.0**23, math.pi, 2.0**14, 4.0, 2.0**25)


@inline_kernel
def fg_coefficients(alpha, de, mach, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y):
    """The function generator's eight coefficients at (alpha, delta_E, Mach), in Y.F_* order."""
    a = alpha * DEG_PER_RAD
    return (fg2(a, de * DEG_PER_RAD, fg2_x[FG2_CM], fg2_p[FG2_CM], fg2_y[FG2_CM]),
            fg2(a, mach, fg2_x[FG2_CL], fg2_p[FG2_CL], fg2_y[FG2_CL]),
            fg2(a, mach, fg2_x[FG2_CD], fg2_p[FG2_CD], fg2_y[FG2_CD]),
            fg2(a, mach, fg2_x[FG2_CY_BETA], fg2_p[FG2_CY_BETA], fg2_y[FG2_CY_BETA]),
            fg1(a, fg1_x[FG1_CN_BETA], fg1_y[FG1_CN_BETA]),
            fg1(a, fg1_x[FG1_CL_BETA], fg1_y[FG1_CL_BETA]),
            fg1(a, fg1_x[FG1_CN_DA], fg1_y[FG1_CN_DA]),
            fg1(a, fg1_x[FG1_CL_DA], fg1_y[FG1_CL_DA]))


@inline_kernel
def function_generator_at(alpha, de, mach, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, dest, s):
    """fg_coefficients into column s of dest ([Y.N_FG, run])."""
    cm, cl, cd, cy_beta, cn_beta, cl_beta, cn_da, cl_da = fg_coefficients(alpha, de, mach, fg1_x, fg1_y, fg2_x,
                                                                           fg2_p, fg2_y)
    dest[Y.F_CM, s] = cm
    dest[Y.F_CL, s] = cl
    dest[Y.F_CD, s] = cd
    dest[Y.F_CY_BETA, s] = cy_beta
    dest[Y.F_CN_BETA, s] = cn_beta
    dest[Y.F_CL_BETA, s] = cl_beta
    dest[Y.F_CN_DA, s] = cn_da
    dest[Y.F_CL_DA, s] = cl_da


@kernel
def function_generator(alpha, de, mach, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, dest):
    function_generator_at(alpha, de, mach, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, dest.reshape((Y.N_FG, 1)), 0)


@inline_kernel
def trajectory_words_at(x, p, aux, row, w, bits, s):
    """The digital's 18 words to the analog for the frame starting now (D-A converted: the seed's 16, the
    measured L/D and the signed range to go the range bank reads), into
    column s of w ([Y.N_WORDS, run]); x, p, aux, row: that run's digital vectors."""
    r = x[S.X_R_FT]
    lat = x[S.X_LAT_RAD]
    vn, ve = x[S.X_VN_FPS], x[S.X_VE_FPS]
    v = aux[S.A_V_FPS]
    gamma = aux[S.A_GAMMA_RAD]
    w[Y.W_V_FPS, s] = v
    w[Y.W_QBAR_PSF, s] = aux[S.A_QBAR_PSF]
    w[Y.W_MACH, s] = aux[S.A_MACH]
    w[Y.W_GAMMA, s] = gamma
    w[Y.W_SIGMA, s] = aux[S.A_SIGMA_RAD]
    w[Y.W_GAMMADOT_GRAV, s] = aux[S.A_GAMMADOT_GRAV]
    w[Y.W_SIGMADOT_GRAV, s] = aux[S.A_SIGMADOT_GRAV]
    w[Y.W_WN_N, s] = ve / r
    w[Y.W_WN_E, s] = -vn / r
    w[Y.W_WN_D, s] = -ve * math.tan(lat) / r
    w[Y.W_TS_R, s] = aux[S.A_TS_R]
    w[Y.W_TSDOT_R_S, s] = aux[S.A_TSDOT_R_S]
    w[Y.W_DR_ERR_FT, s] = row[C.CH_DR_ERR_NM] * FT_PER_NM
    w[Y.W_CR_ERR_FT, s] = row[C.CH_CR_ERR_NM] * FT_PER_NM
    w[Y.W_HEADING_ERR, s] = math.radians(row[C.CH_HEADING_ERR_DEG])
    w[Y.W_MASS_SLUG, s] = p[S.P_MASS_SLUG]
    # what an accelerometer package reads as L/D (the digital's forces are the vehicle's own:
    # dispersed tables and air); no drag, no ratio
    c_d = aux[S.A_CD]
    w[Y.W_LD_MEAS, s] = aux[S.A_CL] / c_d if c_d > 0.0 else 0.0
    theta = row[C.CH_RTG_NM] * FT_PER_NM / p[S.P_RE_FT]
    w[Y.W_RTG_FT, s] = signed_range_to_go_ft(theta, math.radians(row[C.CH_HEADING_ERR_DEG]), v, gamma, p[S.P_RE_FT])
    if bits > 0:
        for i in range(Y.N_WORDS):
            w[i, s] = quantize(w[i, s], WORD_FULL_SCALE[i], bits)


@kernel
def trajectory_words(x, p, aux, t_s, row, w, bits):
    """trajectory_words_at for a one-run word vector w."""
    trajectory_words_at(x, p, aux, row, w.reshape((Y.N_WORDS, 1)), bits, 0)


@inline_kernel
def fill_analog_channels_at(row, y, out, s):
    row[C.CH_ALPHA_DEG] = out[Y.O_ALPHA, s] * DEG_PER_RAD
    row[C.CH_BETA_DEG] = out[Y.O_BETA, s] * DEG_PER_RAD
    row[C.CH_BANK_DEG] = out[Y.O_MU, s] * DEG_PER_RAD
    row[C.CH_P_DPS] = y[Y.Y_P, s] * DEG_PER_RAD
    row[C.CH_Q_DPS] = y[Y.Y_Q, s] * DEG_PER_RAD
    row[C.CH_R_DPS] = y[Y.Y_R, s] * DEG_PER_RAD
    row[C.CH_THETA_DEG] = out[Y.O_THETA, s] * DEG_PER_RAD
    row[C.CH_PHI_DEG] = out[Y.O_PHI, s] * DEG_PER_RAD
    row[C.CH_PSI_DEG] = out[Y.O_PSI, s] * DEG_PER_RAD
    row[C.CH_ALPHA_DOT_DPS] = out[Y.O_ALPHA_DOT, s] * DEG_PER_RAD
    row[C.CH_BETA_DOT_DPS] = out[Y.O_BETA_DOT, s] * DEG_PER_RAD
    row[C.CH_DELTA_E_DEG] = y[Y.Y_DE, s] * DEG_PER_RAD
    row[C.CH_DELTA_A_DEG] = y[Y.Y_DA, s] * DEG_PER_RAD
    row[C.CH_DELTA_R_DEG] = y[Y.Y_DR, s] * DEG_PER_RAD
    row[C.CH_TDOT_R_S] = out[Y.O_TDOT_R_S, s]
    row[C.CH_DTDOT_R_S] = out[Y.O_DTDOT_R_S, s]
    row[C.CH_JETS] = out[Y.O_JETS, s]
    row[C.CH_PROPELLANT_SLUG] = y[Y.Y_PROPELLANT, s]
    row[C.CH_NZ_G] = out[Y.O_NZ_G, s]


@kernel
def fill_analog_channels(row, y, out):
    fill_analog_channels_at(row, y.reshape((Y.N_Y, 1)), out.reshape((Y.N_OUT, 1)), 0)


@kernel
def _attitude_now(y, c):
    """(alpha, beta, mu) at y (c receives the attitude)."""
    att = analog_attitude(y.reshape((Y.N_Y, 1)), c.reshape((3, 3, 1)), 0)
    return att[0], att[1], att[2]


@inline_kernel
def _jet_mask(propellant, duty_pitch, duty_roll, duty_yaw, phase, period, min_pulse, stuck, failed):
    """The jets on at this point of the PWM period (scalars only: this runs every analog step)."""
    if propellant <= 0.0:
        return 0
    mask = 0
    if duty_pitch != 0.0 or duty_roll != 0.0 or duty_yaw != 0.0:
        mask = jets_for_commands(pwm_command(duty_pitch, phase, period, min_pulse),
                                 pwm_command(duty_roll, phase, period, min_pulse),
                                 pwm_command(duty_yaw, phase, period, min_pulse))
    if stuck > 0:
        mask |= 1 << (stuck - 1)
    if failed > 0:
        mask &= ~(1 << (failed - 1))
    return mask


@kernel
def jet_duties(y, w, out, ap, dos, s):
    """Attitude errors about the stability axes, resolved to body roll and yaw, as duty cycles
    (at the start of each PWM period)."""
    qbar = w[Y.W_QBAR_PSF, s]
    alpha = out[Y.O_ALPHA, s]
    tau = ap[A.AP_JET_RATE_TAU_S, s]
    p, q, r = y[Y.Y_P, s], y[Y.Y_Q, s], y[Y.Y_R, s]
    alpha_cmd, mu_cmd, mu, beta = out[Y.O_ALPHA_CMD, s], out[Y.O_MU_CMD, s], out[Y.O_MU, s], out[Y.O_BETA, s]
    dz, full = ap[A.AP_JET_DEADZONE, s], ap[A.AP_JET_FULL, s]
    qbar_max, pitch_qbar_max = ap[A.AP_JET_QBAR_MAX_PSF, s], ap[A.AP_JET_PITCH_QBAR_MAX_PSF, s]
    if qbar >= qbar_max:
        dos[D_DUTY_PITCH, s] = 0.0
        dos[D_DUTY_ROLL, s] = 0.0
        dos[D_DUTY_YAW, s] = 0.0
        return
    ca, sa = math.cos(alpha), math.sin(alpha)
    e_pitch = (alpha_cmd - alpha) - tau * q
    e_bank = (mu_cmd - mu) - tau * (p * ca + r * sa)
    e_slip = beta - tau * (r * ca - p * sa)
    e_roll = e_bank * ca - e_slip * sa
    e_yaw = e_bank * sa + e_slip * ca
    # pitch jets hand over to the elevator earlier than the roll and yaw jets (as on the orbiter)
    pitch_on = qbar < pitch_qbar_max
    dos[D_DUTY_PITCH, s] = pwm_duty(e_pitch, dz, full) if pitch_on else 0.0
    dos[D_DUTY_ROLL, s] = pwm_duty(e_roll, dz, full)
    dos[D_DUTY_YAW, s] = pwm_duty(e_yaw, dz, full)


@kernel
def frame_words(s, t_s, x, u, p, dwork, daux, atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y,
                profile_v_fps, profile_rtg_ft, profile_crtg_ft, row, y, w, inp, ap, sched, sv, bits):
    """The start of a digital frame for run s: its digital channels into row, the trajectory words
    (D-A), the pitch law's schedules at their V, and gamma, sigma handed to the analog."""
    translational_derivatives(x, u, p, atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y, dwork[5], daux)
    fill_digital_channels(row, x, u, p, t_s, daux, profile_v_fps, profile_rtg_ft, profile_crtg_ft)
    trajectory_words_at(x, p, daux, row, w, bits, s)
    schedule_values(y, w, inp, ap, sched, sv, s)
    y[Y.Y_GAMMA, s] = w[Y.W_GAMMA, s]
    y[Y.Y_SIGMA, s] = w[Y.W_SIGMA, s]


@kernel
def telemetry_row(s, started, alpha, y, w, f, f_pending, inp, ap, sched, trim_alpha_deg, trim_de_deg, dos,
                  jet_moments, jet_flow, c, dy_now, out, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, row, mode_code):
    """The analog channels of run s's telemetry row at this very instant (not at the start of
    the last step); on the very first row, the function generator loaded at IC first."""
    if started == 0:
        function_generator_at(alpha, y[Y.Y_DE, s], w[Y.W_MACH, s], fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, f, s)
        for i in range(Y.N_FG):
            f_pending[i, s] = f[i, s]
    analog_derivatives(y, w, f, inp, ap, sched, trim_alpha_deg, trim_de_deg, int(dos[D_JETS, s]),
                       jet_moments, jet_flow, c, dy_now, out, s)
    fill_analog_channels_at(row, y, out, s)
    row[C.CH_MODE] = mode_code


@inline_kernel
def end_of_run(row, started, stop_altitude_ft, stop_velocity_fps):
    """Why a run ends at this telemetry row (END_RUNNING: it goes on)."""
    if not math.isfinite(row[C.CH_H_FT]) or not math.isfinite(row[C.CH_ALPHA_DEG]):
        return END_NONFINITE
    if started != 0 and row[C.CH_H_FT] <= stop_altitude_ft:
        return END_GROUND
    if started != 0 and row[C.CH_V_FPS] <= stop_velocity_fps:
        return END_VELOCITY
    return END_RUNNING


@kernel
def frame_transfers(s, alpha, beta, mu, howe, bits, frame_s, dos, x, u, p, atm_h0_ft, atm_dh_ft, atm_columns,
                    fg2_x, fg2_p, fg2_y, dwork, daux):
    """A-D: run s's attitude to the digital, extrapolated over the frame's delay when
    compensated; then the digital's RK4 step over the frame."""
    if howe:
        alpha += 1.5 * dos[D_LAST_ALPHA_DOT, s] * frame_s
        beta += 1.5 * dos[D_LAST_BETA_DOT, s] * frame_s
        mu += 1.5 * dos[D_LAST_MU_DOT, s] * frame_s
    if bits > 0:
        alpha = quantize(alpha, FS_ANGLE, bits)
        beta = quantize(beta, FS_ANGLE, bits)
        mu = quantize(mu, FS_ANGLE, bits)
    u[S.U_ALPHA_RAD] = alpha
    u[S.U_BETA_RAD] = beta
    u[S.U_MU_RAD] = mu
    rk4_step(x, u, p, frame_s, atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y, dwork, daux)


@kernel
def fg_sample(s, alpha, y, w, f, f_pending, dos, howe, bits, pipeline, fg_s, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y):
    """A function-generator sample of run s: alpha (compensated) and delta_E in (A-D), the
    coefficients out (D-A), one sample late when pipelined."""
    de = y[Y.Y_DE, s]
    if howe:
        alpha += 1.5 * dos[D_LAST_ALPHA_DOT, s] * fg_s
    if bits > 0:
        alpha = quantize(alpha, FS_ANGLE, bits)
        de = quantize(de, FS_ANGLE, bits)
    if pipeline:
        for i in range(Y.N_FG):
            f[i, s] = f_pending[i, s]
        function_generator_at(alpha, de, w[Y.W_MACH, s], fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, f_pending, s)
    else:
        function_generator_at(alpha, de, w[Y.W_MACH, s], fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, f, s)
    if bits > 0:
        for i in range(Y.N_FG):
            f[i, s] = quantize(f[i, s], FS_COEFF, bits)


N_JET_MASKS = 64  # the six jets' on/off masks


@inline_kernel
def jet_torque_table(jet_moments, jet_flow):
    """jet_torque of every jet mask, [mask, (mx, my, mz, flow)], made once a call: a step then
    reads the jets' torque at its mask (jet_torque_of) instead of summing six jets, in the
    one-run machine and the hybrid fan alike (sums only: the same bits wherever it is made)."""
    table = np.empty((N_JET_MASKS, 4))
    for mask in range(N_JET_MASKS):
        table[mask, 0], table[mask, 1], table[mask, 2], table[mask, 3] = jet_torque(float(mask), jet_moments,
                                                                                     jet_flow)
    return table


@inline_kernel
def jet_torque_of(jets_mask, jet_table):
    """(mx, my, mz, flow) of the jets on in jets_mask (dos[D_JETS], a float) from jet_torque_table."""
    mask = int(jets_mask)
    return jet_table[mask, 0], jet_table[mask, 1], jet_table[mask, 2], jet_table[mask, 3]


@inline_kernel
def step_jets(s, phase, pwm_period, min_pulse, y, inp, dos):
    """The jets on at this point of the PWM period, for run s's analog step (into dos)."""
    dos[D_JETS, s] = _jet_mask(y[Y.Y_PROPELLANT, s], dos[D_DUTY_PITCH, s], dos[D_DUTY_ROLL, s], dos[D_DUTY_YAW, s],
                               phase, pwm_period, min_pulse, int(inp[Y.I_JET_STUCK_ON, s]),
                               int(inp[Y.I_JET_FAILED_OFF, s]))


@inline_kernel
def step_laws(s, att, jets, torque, y, dy, w, f, inp, ap, sv, c, out):
    """The analog's rates of run s at the attitude att (analog_attitude) with the jets on (the
    mask ``jets``) and their torque (jet_torque's tuple), then the TRFCS's commands: returns
    (alpha_cmd, mu wanted)."""
    # analog_derivatives without the Euler angles (which only telemetry reads)
    nz_g = analog_rates_jets(y, w, f, inp, ap, jets, torque, c, att, dy, out, s)
    climb_fps = climb_rate_fps(w, att[ATT_SIN_GAMMA], s)  # once a step: both laws read one value
    alpha_cmd, excess = pitch_command(y, w, inp, ap, sv, nz_g, climb_fps, s)
    dy[Y.Y_RANGE_BANK_I, s] = range_bank_integral_rate(y, w, inp, ap, sv, s)
    return alpha_cmd, bank_command(y, w, inp, ap, sv, excess, climb_fps, s)


@inline_kernel
def step_controls(s, mu, alpha_cmd, mu_wanted, de_cmd, y, dy, w, f, inp, ap, out, dos):
    """The control surfaces of run s for the TRFCS's commands and the trim table's de_cmd; the
    attitude's rates kept for Howe's compensation; the L/D estimate's rate (here, not in the laws
    pass: one more load and store there and LLVM no longer vectorises that pass, whose memory
    dependences are near its analysis's limit)."""
    analog_controls_de(y, inp, ap, de_cmd, mu, alpha_cmd, mu_wanted, dy, out, s)
    dy[Y.Y_LD_RATIO, s] = ld_ratio_rate(y, w, f, ap, s)
    dos[D_LAST_ALPHA_DOT, s] = out[Y.O_ALPHA_DOT, s]
    dos[D_LAST_BETA_DOT, s] = out[Y.O_BETA_DOT, s]
    dos[D_LAST_MU_DOT, s] = out[Y.O_MU_DOT, s]


@inline_kernel
def step_rates(s, att, y, dy, w, f, inp, ap, sv, trim_alpha_deg, trim_de_deg, jet_table, c, out, dos):
    """dy/dt of run s at the attitude att with the jets of step_jets: the analog's rates, the
    TRFCS, the actuators (step_laws, then step_controls). The one-run machine's scalar forms of
    the fan's select lookups, the same bits: the trim by search; the jets' torque from the table
    the fan reads too (jet_torque_table)."""
    jets = dos[D_JETS, s]
    alpha_cmd, mu_wanted = step_laws(s, att, jets, jet_torque_of(jets, jet_table), y, dy, w, f, inp, ap, sv, c, out)
    step_controls(s, att[2], alpha_cmd, mu_wanted, elevator_trim_searched(alpha_cmd, trim_alpha_deg, trim_de_deg), y,
                  dy, w, f, inp, ap, out, dos)


@inline_kernel
def ab2_update(i, s, first, h, y, dy, dy_prev):
    """The second-order Adams-Bashforth step of state i of run s (Euler on the first step,
    ``first``: the history is empty)."""
    d = dy[i, s]
    previous = d if first else dy_prev[i, s]
    y[i, s] += h * (1.5 * d - 0.5 * previous)
    dy_prev[i, s] = d


@inline_kernel
def step_end(s, y):
    """After the step: the quaternion back to unit length, the propellant not below zero."""
    q0, q1, q2, q3 = y[Y.Y_Q0, s], y[Y.Y_Q1, s], y[Y.Y_Q2, s], y[Y.Y_Q3, s]
    inv_norm = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    y[Y.Y_Q0, s] = q0 * inv_norm
    y[Y.Y_Q1, s] = q1 * inv_norm
    y[Y.Y_Q2, s] = q2 * inv_norm
    y[Y.Y_Q3, s] = q3 * inv_norm
    propellant = y[Y.Y_PROPELLANT, s]
    y[Y.Y_PROPELLANT, s] = 0.0 if propellant < 0.0 else propellant


@inline_kernel
def analog_step(s, att, first, h, phase, pwm_period, min_pulse, y, dy, dy_prev, w, f, inp, ap, sv,
                trim_alpha_deg, trim_de_deg, jet_table, c, out, dos):
    """One analog step of run s at the attitude att (analog_attitude): the jets on at this point
    of the PWM period, the analog's rates, the TRFCS, the actuators, and the second-order
    Adams-Bashforth step. The parts are the hybrid fan's passes over its runs (sim_core.hybrid_fan),
    in this order; compiled without fastmath (jit.exact_kernel), they give the same bits there."""
    step_jets(s, phase, pwm_period, min_pulse, y, inp, dos)
    step_rates(s, att, y, dy, w, f, inp, ap, sv, trim_alpha_deg, trim_de_deg, jet_table, c, out, dos)
    for i in range(Y.N_Y):
        ab2_update(i, s, first, h, y, dy, dy_prev)
    step_end(s, y)


@inline_kernel
def machine_constants(mc):
    """The machine configuration vector unpacked: (analog_ticks, frame_ticks, fg_ticks,
    telemetry_ticks, pwm_ticks, bits, howe, pipeline, h, pwm_period, min_pulse, stop_altitude_ft,
    stop_velocity_fps), as run_machine and the hybrid fan read it."""
    analog_ticks = int(mc[MC_ANALOG_TICKS])
    return (analog_ticks, int(mc[MC_FRAME_TICKS]), int(mc[MC_FG_TICKS]), int(mc[MC_TELEMETRY_TICKS]),
            int(mc[MC_PWM_TICKS]), int(mc[MC_BITS]), mc[MC_HOWE] != 0.0, mc[MC_PIPELINE] != 0.0,
            analog_ticks / TICKS_PER_S, mc[MC_PWM_TICKS], mc[MC_MIN_PULSE_TICKS], mc[MC_STOP_ALTITUDE_FT],
            mc[MC_STOP_VELOCITY_FPS])


@exact_kernel
def run_machine(tick, end_tick, mc, x, u, p, dwork, daux, atm_h0_ft, atm_dh_ft, atm_columns,
                fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, profile_v_fps, profile_rtg_ft, profile_crtg_ft,
                y, dy, dy_prev, w, f, f_pending, inp, ap, sched, trim_alpha_deg, trim_de_deg,
                jet_moments, jet_flow, dos, c, out, scratch, rows, first_row, mode_code, started):
    """Operate the machine from ``tick`` to ``end_tick`` (or a stop). Returns (rows written,
    end reason, tick, started). ``started`` = 0 on the very first call: the AB2 history is empty.

    The machine's arithmetic is in the per-run functions above (frame_words, telemetry_row,
    frame_transfers, fg_sample, jet_duties, analog_step), which take the analog section's arrays
    as [quantity, run] and a run's column: here one run, column 0 of 2-D views of the machine's
    vectors; sim_core.hybrid_fan flies many runs through the same functions."""
    (analog_ticks, frame_ticks, fg_ticks, telemetry_ticks, pwm_ticks, bits, howe, pipeline, h, pwm_period, min_pulse,
     stop_h, stop_v) = machine_constants(mc)
    # one run as column 0 of [quantity, run] views (no copies: writes go to the machine's vectors)
    y2, dy2, dy_prev2 = y.reshape((Y.N_Y, 1)), dy.reshape((Y.N_Y, 1)), dy_prev.reshape((Y.N_Y, 1))
    w2, f2, f_pending2 = w.reshape((Y.N_WORDS, 1)), f.reshape((Y.N_FG, 1)), f_pending.reshape((Y.N_FG, 1))
    inp2, ap2, dos2 = inp.reshape((Y.N_INPUTS, 1)), ap.reshape((ap.shape[0], 1)), dos.reshape((N_D, 1))
    c2, out2 = c.reshape((3, 3, 1)), out.reshape((Y.N_OUT, 1))
    dy_now = np.empty((Y.N_Y, 1))  # scratch for the telemetry instant's outputs (allocated once a call)
    sv = np.empty((N_SV, 1))  # the pitch law's velocity schedules: they change only with the words
    jet_table = jet_torque_table(jet_moments, jet_flow)
    schedule_values(y2, w2, inp2, ap2, sched, sv, 0)
    fg_phase = tick % fg_ticks  # tick % fg_ticks and tick % pwm_ticks, kept as counters
    pwm_phase = tick % pwm_ticks
    n = first_row
    reason = END_TF
    while tick < end_tick:
        if tick >= dos[D_NEXT_FRAME_TICK]:
            telemetry_due = tick >= dos[D_NEXT_TELEMETRY_TICK]
            if n >= rows.shape[0] and telemetry_due:
                return n, END_BUFFER_FULL, tick, started
            dos[D_NEXT_FRAME_TICK] = tick + frame_ticks
            row = scratch
            frame_words(0, tick / TICKS_PER_S, x, u, p, dwork, daux, atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p,
                        fg2_y, profile_v_fps, profile_rtg_ft, profile_crtg_ft, row, y2, w2, inp2, ap2, sched, sv, bits)
            att = analog_attitude(y2, c2, 0)
            alpha, beta, mu = att[0], att[1], att[2]
            if telemetry_due:
                dos[D_NEXT_TELEMETRY_TICK] = tick + telemetry_ticks
                telemetry_row(0, started, alpha, y2, w2, f2, f_pending2, inp2, ap2, sched, trim_alpha_deg, trim_de_deg,
                              dos2, jet_moments, jet_flow, c2, dy_now, out2, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, row,
                              mode_code)
                for i in range(row.shape[0]):
                    rows[n, i] = row[i]
                n += 1
                reason = end_of_run(row, started, stop_h, stop_v)
                if reason != END_RUNNING:
                    break
                reason = END_TF
            frame_transfers(0, alpha, beta, mu, howe, bits, frame_ticks / TICKS_PER_S, dos2, x, u, p, atm_h0_ft,
                            atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y, dwork, daux)

        # the attitude at this step: the function generator's sample and the analog's rates
        att = analog_attitude(y2, c2, 0)
        if fg_phase < analog_ticks:  # a sample instant fell in (previous step, this step]
            fg_sample(0, att[0], y2, w2, f2, f_pending2, dos2, howe, bits, pipeline, fg_ticks / TICKS_PER_S,
                      fg1_x, fg1_y, fg2_x, fg2_p, fg2_y)
        phase = pwm_phase
        if phase < analog_ticks:
            jet_duties(y2, w2, out2, ap2, dos2, 0)
        analog_step(0, att, started == 0, h, phase, pwm_period, min_pulse, y2, dy2, dy_prev2, w2, f2, inp2, ap2, sv,
                    trim_alpha_deg, trim_de_deg, jet_table, c2, out2, dos2)
        started = 1
        tick += analog_ticks
        fg_phase += analog_ticks
        while fg_phase >= fg_ticks:
            fg_phase -= fg_ticks
        pwm_phase += analog_ticks
        while pwm_phase >= pwm_ticks:
            pwm_phase -= pwm_ticks
    return n, reason, tick, started
