"""The analog section's equations (seed 001 Appendix A.II): Euler's equations with the
aerodynamic and jet torques (eqs. 42-47), attitude kinematics (48-49), the aerodynamic angles
and their rates (50-52), the short-period heat-sensor equations (53-55), the TRFCS (56-59)
and the control-surface actuators.

The machine evaluates them in parts, each no more often than it has to:

- ``analog_attitude``: the direction cosines and the aerodynamic angles at the state y (the
  function generator samples alpha from it; the rates use it);
- ``analog_rates``: dy/dt of all but the control surfaces, and the angles, rates and sensor signals;
- ``trfcs.pitch_command`` and ``trfcs.bank_command``: the TRFCS's alpha_cmd and mu_c (eqs. 56, 59);
- ``analog_controls``: the surface commands and actuators.

``analog_derivatives`` is that sequence plus the Euler angles (``analog_outputs``), which only
telemetry reads; ``machine_kernel.run_machine`` repeats the sequence without them at every step.

Performance (the loop runs 1,000-1,300 times per simulated second): ``analog_attitude``,
``analog_rates``, ``analog_controls`` and the trfcs laws are ``inline_kernel``s, inlined into
the machine's loop at numba's IR level. As calls they passed every array as its seven fields,
with an error-status check, and LLVM did not inline them: inlining made the loop 24 % faster,
and the trfcs laws another ~8 % (benchmarks/bench_hybrid.py). Inlining the small helpers too
(the function generator's lookups, clamps) made it slower and tripled the compile time. Numba
reference-counts every array a kernel receives unless its refcount pruning can pair the
operations up, which fails when an array's last use lies inside a branch or before an early
return; so these kernels read their arrays unconditionally, before any branch.
"""

import math

import numpy as np

from sim_core.analog import params as A
from sim_core.analog import state as Y
from sim_core.analog.attitude import aero_angles_trig_of, dcm_elements, euler_from_dcm
from sim_core.analog.trfcs import (N_SV, bank_command, clamp, climb_rate_fps, lateral_commands, ld_ratio_rate, pitch_command,
                                   range_bank_integral_rate, schedule_values)
from sim_core.dos.function_generator import fg1, fg1_fixed
from sim_core.jit import inline_kernel, kernel
from sim_core.vecmath import vsincos


@inline_kernel
def _actuator_rate(position, command, lo, hi, rate_max, tau):
    target = clamp(command, lo, hi)
    return clamp((target - position) / tau, -rate_max, rate_max)


@inline_kernel
def jet_torque(jets_mask, jet_moments, jet_flow):
    """Moments (ft lbf) and propellant flow (slug/s) of the jets that are on (jets_mask: the bit
    mask, as an int or a float)."""
    mx = my = mz = 0.0
    flow = 0.0
    # the mask's bits read in floating point (exact for a mask below 2^53), the sums as selects:
    # no branch and no float-to-int conversion in the analog step, which is SIMD code in
    # sim_core.hybrid_fan; a jet that is off adds nothing, as the branch did
    m = float(jets_mask)
    for k in range(6):
        half = math.floor(m * 0.5)
        on = m != 2.0 * half
        m = half
        m0, m1, m2, fk = jet_moments[k, 0], jet_moments[k, 1], jet_moments[k, 2], jet_flow[k]
        mx = mx + m0 if on else mx
        my = my + m1 if on else my
        mz = mz + m2 if on else mz
        flow = flow + fk if on else flow
    return mx, my, mz, flow


ATT_SIN_GAMMA = 11  # analog_attitude's tuple: sin(gamma), which the laws' climb rate reads too


@inline_kernel
def analog_attitude(y, c, s):
    """c (body -> NED) from the quaternion, and (alpha, beta, mu, u, v, w, cos alpha, sin alpha,
    cos beta, sin beta, cos gamma, sin gamma, cos sigma, sin sigma, cos mu, sin mu) at y,
    (u, v, w) being the body components of the unit relative velocity."""
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = dcm_elements(y[Y.Y_Q0, s], y[Y.Y_Q1, s], y[Y.Y_Q2, s],
                                                               y[Y.Y_Q3, s])
    gamma, sigma = y[Y.Y_GAMMA, s], y[Y.Y_SIGMA, s]
    c[0, 0, s], c[0, 1, s], c[0, 2, s] = c00, c01, c02
    c[1, 0, s], c[1, 1, s], c[1, 2, s] = c10, c11, c12
    c[2, 0, s], c[2, 1, s], c[2, 2, s] = c20, c21, c22
    sg, cg = vsincos(gamma)  # not libm's: see aero_angles_trig_of
    ss, cs = vsincos(sigma)
    # attitude.velocity_direction_ned
    alpha, beta, mu, u_b, v_b, w_b, ca, sa, cb, sb, cm, sm = aero_angles_trig_of(
        c00, c01, c02, c10, c11, c12, c20, c21, c22, cg * ss, cg * cs, -sg)
    return alpha, beta, mu, u_b, v_b, w_b, ca, sa, cb, sb, cg, sg, cs, ss, cm, sm


@inline_kernel
def analog_rates(y, w, f, inp, ap, jets_mask, jet_moments, jet_flow, c, att, dy, out, s):
    """dy/dt of the analog state but the control surfaces', with the trajectory words ``w`` and
    the function-generator outputs ``f`` held, at the attitude ``att`` (analog_attitude(y, c),
    which also filled c); ``out`` receives the angles, rates and sensor signals. Returns the
    normal load factor, the TRFCS's input besides y and w."""
    return analog_rates_jets(y, w, f, inp, ap, jets_mask, jet_torque(jets_mask, jet_moments, jet_flow), c, att, dy,
                             out, s)


@inline_kernel
def analog_rates_jets(y, w, f, inp, ap, jets_mask, torque, c, att, dy, out, s):
    """analog_rates with the jets' torque and flow given (jet_torque's tuple): the hybrid fan
    sums the jets in a pass of its own, apart from the step's other table reads."""
    p_rate, q_rate, r_rate = y[Y.Y_P, s], y[Y.Y_Q, s], y[Y.Y_R, s]
    q0, q1, q2, q3 = y[Y.Y_Q0, s], y[Y.Y_Q1, s], y[Y.Y_Q2, s], y[Y.Y_Q3, s]
    da, dr = y[Y.Y_DA, s], y[Y.Y_DR, s]
    tdot_f_state, dtdot_f_state, tdot_s_state = y[Y.Y_TDOT_F, s], y[Y.Y_DTDOT_F, s], y[Y.Y_TDOT_S, s]
    tdot_lead_state = y[Y.Y_TDOT_LEAD, s]
    propellant = y[Y.Y_PROPELLANT, s]
    alpha, beta, mu, u_b, v_b, w_b, ca, sa, cb, sb, cg, sg, cs, ss, cm, sm = att

    qbar = w[Y.W_QBAR_PSF, s]
    v = w[Y.W_V_FPS, s]
    mass = w[Y.W_MASS_SLUG, s]
    gamma_dot = w[Y.W_GAMMADOT_GRAV, s]
    sigma_dot = w[Y.W_SIGMADOT_GRAV, s]
    wn_n, wn_e, wn_d = w[Y.W_WN_N, s], w[Y.W_WN_E, s], w[Y.W_WN_D, s]
    ts, tsdot = w[Y.W_TS_R, s], w[Y.W_TSDOT_R_S, s]
    f_cm, f_cl, f_cd, f_cy_beta = f[Y.F_CM, s], f[Y.F_CL, s], f[Y.F_CD, s], f[Y.F_CY_BETA, s]
    f_cn_beta, f_cl_beta, f_cn_da, f_cl_da = f[Y.F_CN_BETA, s], f[Y.F_CL_BETA, s], f[Y.F_CN_DA, s], f[Y.F_CL_DA, s]
    sensor_failed = inp[Y.I_SENSOR_FAIL, s] != 0.0
    sensor_bias = inp[Y.I_TDOT_SENSOR_BIAS_R_S, s]
    s_ft2, b, cbar = ap[A.AP_S_FT2, s], ap[A.AP_B_FT, s], ap[A.AP_C_FT, s]
    ixx, iyy, izz = ap[A.AP_IXX, s], ap[A.AP_IYY, s], ap[A.AP_IZZ, s]
    c00, c01, c02 = c[0, 0, s], c[0, 1, s], c[0, 2, s]
    c10, c11, c12 = c[1, 0, s], c[1, 1, s], c[1, 2, s]
    c20, c21, c22 = c[2, 0, s], c[2, 1, s], c[2, 2, s]
    mx, my, mz, flow = torque

    # eqs. 45-47: no aerodynamic damping derivatives, as in the seed; the TRFCS supplies damping
    qsb = qbar * s_ft2 * b
    roll_moment = qsb * (f_cl_beta * beta + ap[A.AP_CL_DR, s] * dr + f_cl_da * da)
    pitch_moment = qbar * s_ft2 * cbar * f_cm
    yaw_moment = qsb * (f_cn_beta * beta + ap[A.AP_CN_DR, s] * dr + f_cn_da * da)
    p_dot = -((izz - iyy) / ixx) * q_rate * r_rate + (roll_moment + mx) / ixx  # eq. 42
    q_dot = ((izz - ixx) / iyy) * r_rate * p_rate + (pitch_moment + my) / iyy  # eq. 43
    r_dot = -((iyy - ixx) / izz) * p_rate * q_rate + (yaw_moment + mz) / izz  # eq. 44

    # body rate relative to the local frame, which turns at w_n (Earth rate + transport rate)
    pr = p_rate - (c00 * wn_n + c10 * wn_e + c20 * wn_d)
    qr = q_rate - (c01 * wn_n + c11 * wn_e + c21 * wn_d)
    rr = r_rate - (c02 * wn_n + c12 * wn_e + c22 * wn_d)

    # flight path and heading between digital frames: the digital's non-aerodynamic rates held,
    # the aerodynamic turn from the analog's own lift and side force
    lift_acc = 0.0
    side_acc = 0.0
    if mass > 0.0:
        lift_acc = qbar * s_ft2 * f_cl / mass
        side_acc = qbar * s_ft2 * f_cy_beta * beta / mass
    if v > 1.0:
        gamma_dot += (lift_acc * cm - side_acc * sm) / v
        sigma_dot -= (lift_acc * sm + side_acc * cm) / (v * max(1e-6, cg))

    # alpha-dot and beta-dot from the same kinematics (the closed forms are eqs. 50-51)
    dvn = -sg * ss * gamma_dot + cg * cs * sigma_dot
    dve = -sg * cs * gamma_dot - cg * ss * sigma_dot
    dvd = -cg * gamma_dot
    # d(v_body)/dt = -w_bn x v_body + C^T dv_ned/dt
    du = -(qr * w_b - rr * v_b) + c00 * dvn + c10 * dve + c20 * dvd
    dv = -(rr * u_b - pr * w_b) + c01 * dvn + c11 * dve + c21 * dvd
    dw = -(pr * v_b - qr * u_b) + c02 * dvn + c12 * dve + c22 * dvd
    uw2 = u_b * u_b + w_b * w_b
    alpha_dot = (u_b * dw - w_b * du) / uw2 if uw2 > 1e-12 else 0.0
    beta_dot = dv / cb if cb > 1e-6 else 0.0
    mu_dot = p_rate * ca + q_rate * beta + r_rate * sa  # eq. 52

    # eqs. 53-55: the heat sensors
    tdot = tsdot * (1.0 - 0.1875 * alpha * alpha) - 0.375 * alpha * alpha_dot * ts + sensor_bias
    if sensor_failed:
        tdot = 0.0  # a failed nose sensor reads a steady temperature
    dtdot = 0.021 * (ts * beta_dot + tsdot * beta)
    # the phugoid path wants the trajectory's heating rate, not the sensor's response to the
    # vehicle's own pitching: undo eq. 53's alpha terms with the analog's alpha and alpha-dot
    # (the seed computes alpha-dot "for use in the heat sensor equations")
    tdot_traj = (tdot + 0.375 * alpha * alpha_dot * ts) / (1.0 - 0.1875 * alpha * alpha)
    if sensor_failed:
        tdot_traj = 0.0

    # the TRFCS's load-factor input
    nz_g = 0.0
    if mass > 0.0:
        nz_g = qbar * s_ft2 * (f_cl * ca + f_cd * sa) / (mass * ap[A.AP_G0_FPS2, s])

    dy[Y.Y_P, s] = p_dot
    dy[Y.Y_Q, s] = q_dot
    dy[Y.Y_R, s] = r_dot
    dy[Y.Y_Q0, s] = 0.5 * (-q1 * pr - q2 * qr - q3 * rr)
    dy[Y.Y_Q1, s] = 0.5 * (q0 * pr + q2 * rr - q3 * qr)
    dy[Y.Y_Q2, s] = 0.5 * (q0 * qr + q3 * pr - q1 * rr)
    dy[Y.Y_Q3, s] = 0.5 * (q0 * rr + q1 * qr - q2 * pr)
    dy[Y.Y_GAMMA, s] = gamma_dot
    dy[Y.Y_SIGMA, s] = sigma_dot
    dy[Y.Y_TDOT_F, s] = (tdot - tdot_f_state) / ap[A.AP_TAU_TDOT_S, s]
    dy[Y.Y_DTDOT_F, s] = (dtdot - dtdot_f_state) / ap[A.AP_TAU_DTDOT_S, s]
    dy[Y.Y_PROPELLANT, s] = -flow if propellant > 0.0 else 0.0
    dy[Y.Y_TDOT_S, s] = (tdot_traj - tdot_s_state) / ap[A.AP_TAU_TDOT_SLOW_S, s]
    dy[Y.Y_TDOT_LEAD, s] = (tdot_traj - tdot_lead_state) / ap[A.AP_TAU_TDOT_LEAD_S, s]

    out[Y.O_ALPHA, s] = alpha
    out[Y.O_BETA, s] = beta
    out[Y.O_MU, s] = mu
    out[Y.O_ALPHA_DOT, s] = alpha_dot
    out[Y.O_BETA_DOT, s] = beta_dot
    out[Y.O_MU_DOT, s] = mu_dot
    out[Y.O_TDOT_R_S, s] = tdot
    out[Y.O_DTDOT_R_S, s] = dtdot
    out[Y.O_JETS, s] = jets_mask
    out[Y.O_NZ_G, s] = nz_g
    return nz_g


@inline_kernel
def elevator_trim(alpha_cmd, trim_alpha_deg, trim_de_deg):
    """delta_E = f1(alpha_cmd): the trim table (rad), its segment picked by selects (the hybrid
    fan's SIMD trim pass)."""
    return math.radians(fg1_fixed(math.degrees(alpha_cmd), trim_alpha_deg, trim_de_deg))


@inline_kernel
def elevator_trim_searched(alpha_cmd, trim_alpha_deg, trim_de_deg):
    """elevator_trim's bits through fg1's search (cheaper in a scalar loop: the one-run machine;
    tests/test_hybrid_fan.py checks fg1 against fg1_fixed, and the flights against the fan)."""
    return math.radians(fg1(math.degrees(alpha_cmd), trim_alpha_deg, trim_de_deg))


@inline_kernel
def analog_controls(y, inp, ap, trim_alpha_deg, trim_de_deg, mu, alpha_cmd, mu_wanted, dy, out, s):
    """The control surfaces: delta_E = f1(alpha_cmd) (the trim table), the bank command's rate
    limiter, eqs. 57-58 for delta_a and delta_r, and the rate-limited actuators, for the TRFCS's
    alpha_cmd and mu_c (eqs. 56, 59)."""
    analog_controls_de(y, inp, ap, elevator_trim(alpha_cmd, trim_alpha_deg, trim_de_deg), mu, alpha_cmd, mu_wanted,
                       dy, out, s)


@inline_kernel
def analog_controls_de(y, inp, ap, de_cmd, mu, alpha_cmd, mu_wanted, dy, out, s):
    """analog_controls with the trim table's delta_E given (the hybrid fan looks it up in a pass
    of its own)."""
    de, da, dr = y[Y.Y_DE, s], y[Y.Y_DA, s], y[Y.Y_DR, s]
    mu_c = y[Y.Y_MU_CMD, s]
    elevator_stuck = inp[Y.I_ELEVATOR_STUCK, s] != 0.0
    # the roll loop follows a rate-limited bank command: rolling fast about the body axis at high
    # alpha throws the pitch axis about through the (Iz - Ix) R P coupling of eq. 43
    mu_c_dot = clamp((mu_wanted - mu_c) / ap[A.AP_MU_CMD_TAU_S, s], -ap[A.AP_MU_RATE_MAX, s], ap[A.AP_MU_RATE_MAX, s])
    da_cmd, dr_cmd = lateral_commands(y, mu, mu_c, ap, s)
    tau = ap[A.AP_ACTUATOR_TAU_S, s]
    de_dot = 0.0
    if not elevator_stuck:
        de_dot = _actuator_rate(de, de_cmd, ap[A.AP_DE_MIN, s], ap[A.AP_DE_MAX, s], ap[A.AP_DE_RATE, s], tau)
    da_dot = _actuator_rate(da, da_cmd, -ap[A.AP_DA_MAX, s], ap[A.AP_DA_MAX, s], ap[A.AP_DA_RATE, s], tau)
    dr_dot = _actuator_rate(dr, dr_cmd, -ap[A.AP_DR_MAX, s], ap[A.AP_DR_MAX, s], ap[A.AP_DR_RATE, s], tau)
    dy[Y.Y_DE, s] = de_dot
    dy[Y.Y_DA, s] = da_dot
    dy[Y.Y_DR, s] = dr_dot
    dy[Y.Y_MU_CMD, s] = mu_c_dot
    out[Y.O_ALPHA_CMD, s] = alpha_cmd
    out[Y.O_MU_CMD, s] = mu_c
    out[Y.O_DE_CMD, s] = de_cmd
    out[Y.O_DA_CMD, s] = da_cmd
    out[Y.O_DR_CMD, s] = dr_cmd


@kernel
def analog_outputs(c, out, s):
    """The outputs only telemetry reads: the Euler angles of the attitude c."""
    theta, phi, psi = euler_from_dcm(c[:, :, s])
    out[Y.O_THETA, s] = theta
    out[Y.O_PHI, s] = phi
    out[Y.O_PSI, s] = psi


@kernel
def analog_derivatives(y, w, f, inp, ap, sched, trim_alpha_deg, trim_de_deg, jets_mask, jet_moments,
                       jet_flow, c, dy, out, s):
    """dy/dt of the analog state with the trajectory words ``w`` and the function-generator
    outputs ``f`` held; ``out`` receives the angles, rates, commands and sensor signals."""
    # sim_core.machine_kernel.run_machine repeats this sequence (without the Euler angles, and
    # with the velocity schedules evaluated once a frame) in its loop, where the parts inline
    att = analog_attitude(y, c, s)
    nz_g = analog_rates(y, w, f, inp, ap, jets_mask, jet_moments, jet_flow, c, att, dy, out, s)
    sv = np.empty((N_SV, y.shape[1]))
    schedule_values(y, w, inp, ap, sched, sv, s)
    climb_fps = climb_rate_fps(w, att[ATT_SIN_GAMMA], s)
    alpha_cmd, excess = pitch_command(y, w, inp, ap, sv, nz_g, climb_fps, s)  # eq. 56
    mu_wanted = bank_command(y, w, inp, ap, sv, excess, climb_fps, s)  # eq. 59
    dy[Y.Y_RANGE_BANK_I, s] = range_bank_integral_rate(y, w, inp, ap, sv, s)
    dy[Y.Y_LD_RATIO, s] = ld_ratio_rate(y, w, f, ap, s)
    analog_controls(y, inp, ap, trim_alpha_deg, trim_de_deg, att[2], alpha_cmd, mu_wanted, dy, out, s)
    analog_outputs(c, out, s)
