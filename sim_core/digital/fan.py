"""Many digital-only entries flown side by side, end points and peaks only: the engine of the
3-DOF sweeps (a footprint's fan of banks, a grid, a Monte Carlo).

A sweep wants one results row per run, not a telemetry row per frame, and its runs differ only
in their numbers, so they are flown together: each RK4 stage is one pass over all the runs still
flying, in structure-of-arrays form ([quantity, run]), which LLVM turns into SIMD code. The
equations are those of sim_core.digital.translational.state_derivatives, term for term, with
these differences, each below 1e-15 relative per evaluation:

* sin and cos of latitude and the radiative term's powers use sim_core.vecmath (libm does not
  vectorize here), the stagnation temperature's fourth root two square roots;
* sin and cos of the flight-path angle and heading are read off the velocity components
  (rdot / V, ...) instead of going through atan2;
* the aerodynamic coefficients: fg2's interpolation in alpha is done once per frame (alpha is
  held over a frame), the one in Mach as a sum of tent functions (no search, so it
  vectorizes); the atmosphere is looked up in a scalar pass between the vector passes
  (lookups do not vectorize).

Frame logic follows sim_core.digital.flight.fly_digital: every frame's state is checked and its
peaks counted after the step, the initial state's peaks too; alpha held or flown to a program
alpha(V) set at the start of each frame. tests/digital/test_fan.py holds the two to each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_core.digital import state as S
from sim_core.digital.atmosphere import ATM_US1962, COL_A_FPS, COL_SQRT_RHO, atmosphere_at
from sim_core.digital.flight import ALPHA_HELD
from sim_core.digital.heating import STEFAN_BOLTZMANN_BTU
from sim_core.dos.function_generator import CURVES_PER_TWO_VARIABLE_FUNCTION as N_MACH_CURVES, fg1, lerp, segment
from sim_core.dos.modes import END_GROUND, END_NONFINITE, END_RUNNING, END_TF, END_VELOCITY
from sim_core.dos.timing import TICKS_PER_S
from sim_core.jit import inline_kernel, kernel
from sim_core.units import DEG_PER_RAD, G0_FPS2
from sim_core.vecmath import vexp, vlog, vsincos
from sim_core.vehicle import FG2_CD, FG2_CL, FG2_CY_BETA

# rows of the per-run work array of one derivative evaluation
W_H_FT, W_V_FPS, W_SIN_LAT, W_COS_LAT, W_VER_FPS, W_VH_FPS, W_RHO_SLUG_FT3, W_MACH, W_CL, W_CD, W_CY = range(11)
N_WORK = 11
# rows of what the frame's evaluation reports for the peaks: an array apart from W, since a pass
# that reads and writes rows of one array is one LLVM cannot prove free of overlaps
R_QBAR_PSF, R_QDOT_BTU_FT2S, R_LIFT_FPS2, R_DRAG_FPS2 = range(4)
N_REPORT = 4

# the three coefficient functions, in the order of the per-run curve array
_COEFFICIENTS = (FG2_CL, FG2_CD, FG2_CY_BETA)

# rows of the peaks arrays, and what each is in the batch summary's "peaks"
PEAK_TS_R, PEAK_NZ_G, PEAK_QBAR_PSF, PEAK_QDOT_BTU_FT2S = range(4)
PEAK_NAMES = ("Ts_R", "nz_g", "qbar_psf", "qdot_btu_ft2s")
N_PEAKS = 4

# every this many frames the downrange angle is sampled, to count whole turns (a frame moves
# under 0.5 deg, so 16 frames are far inside the half turn that unwrapping allows)
DOWNRANGE_SAMPLE_FRAMES = 16


@kernel
def _kinematics(n, X, P, W):
    """Vector pass 1: altitude, relative speed and the latitude's sine and cosine."""
    for s in range(n):
        r = X[S.X_R_FT, s]
        sin_lat, cos_lat = vsincos(X[S.X_LAT_RAD, s])
        re = P[S.P_RE_FT, s]
        e2 = P[S.P_E2, s]
        ver = X[S.X_VE_FPS, s] - r * P[S.P_OMEGA_RAD_S, s] * cos_lat
        vn = X[S.X_VN_FPS, s]
        rdot = X[S.X_RDOT_FPS, s]
        vh = math.sqrt(ver * ver + vn * vn)
        W[W_H_FT, s] = r - re + re * e2 * sin_lat * sin_lat / (2.0 * (1.0 - e2))
        W[W_V_FPS, s] = math.sqrt(vh * vh + rdot * rdot)
        W[W_SIN_LAT, s] = sin_lat
        W[W_COS_LAT, s] = cos_lat
        W[W_VER_FPS, s] = ver
        W[W_VH_FPS, s] = vh


@kernel
def _atmosphere(n, P, W, atm_h0_ft, atm_dh_ft, atm_columns):
    """Scalar pass: density and Mach number (a table lookup, which LLVM does not vectorize).
    Inside the 1962 table, us1962_lookup's interpolation written out (the same arithmetic,
    without the dispatch and the beta_e column); anywhere else, atmosphere_at itself."""
    h_top_ft = atm_h0_ft + (atm_columns.shape[0] - 1) * atm_dh_ft
    for s in range(n):
        h = W[W_H_FT, s]
        if P[S.P_ATM_MODEL, s] == ATM_US1962 and atm_h0_ft < h < h_top_ft:
            x = (h - atm_h0_ft) / atm_dh_ft
            i = int(x)
            f = x - i
            root = atm_columns[i, COL_SQRT_RHO] + f * (atm_columns[i + 1, COL_SQRT_RHO] - atm_columns[i, COL_SQRT_RHO])
            rho = root * root
            sound = atm_columns[i, COL_A_FPS] + f * (atm_columns[i + 1, COL_A_FPS] - atm_columns[i, COL_A_FPS])
        else:
            rho, beta_e, sound = atmosphere_at(int(P[S.P_ATM_MODEL, s]), h, atm_h0_ft, atm_dh_ft, atm_columns,
                                               P[S.P_RHO0_SLUG_FT3, s], P[S.P_SCALE_HEIGHT_FT, s])
        W[W_RHO_SLUG_FT3, s] = rho * P[S.P_DENSITY_SCALE, s]
        W[W_MACH, s] = W[W_V_FPS, s] / sound


@inline_kernel
def _across_mach(mach, ps, curves, c, s):
    """fg2's second interpolation, between the curves at this run's alpha, written as a sum of
    tent functions of Mach so that it has no search (and vectorizes): the same line between
    the two neighbouring curves, the end curves held beyond the ends, to within an ulp."""
    lo, hi = ps[0], ps[N_MACH_CURVES - 1]
    m = lo if mach < lo else (hi if mach > hi else mach)
    y = 0.0
    for k in range(N_MACH_CURVES):
        w = 1.0
        if k > 0:
            rising = (m - ps[k - 1]) / (ps[k] - ps[k - 1])
            w = rising if rising < w else w
        if k < N_MACH_CURVES - 1:
            falling = (ps[k + 1] - m) / (ps[k + 1] - ps[k])
            w = falling if falling < w else w
        y += (w if w > 0.0 else 0.0) * curves[c, k, s]
    return y


@kernel
def _coefficients(n, P, U, W, curves, fg2_p):
    """Vector pass: C_L, C_D and C_Y at each run's Mach number."""
    ps_l, ps_d, ps_y = fg2_p[FG2_CL], fg2_p[FG2_CD], fg2_p[FG2_CY_BETA]
    for s in range(n):
        mach = W[W_MACH, s]
        aero = P[S.P_AERO_ON, s] != 0.0
        c_l = P[S.P_CL_SCALE, s] * _across_mach(mach, ps_l, curves, 0, s)
        c_d = P[S.P_CD_SCALE, s] * _across_mach(mach, ps_d, curves, 1, s)
        c_y = U[S.U_BETA_RAD, s] * _across_mach(mach, ps_y, curves, 2, s)
        W[W_CL, s] = c_l if aero else 0.0
        W[W_CD, s] = c_d if aero else 0.0
        W[W_CY, s] = c_y if aero else 0.0


@kernel
def _forces(n, X, P, T, W, D, R):
    """Vector pass 2: gravity, the aerodynamic forces, heating, and dx/dt into D."""
    for s in range(n):
        r = X[S.X_R_FT, s]
        rdot = X[S.X_RDOT_FPS, s]
        vn = X[S.X_VN_FPS, s]
        ve = X[S.X_VE_FPS, s]
        sin_lat = W[W_SIN_LAT, s]
        cos_lat = W[W_COS_LAT, s]
        tan_lat = sin_lat / cos_lat
        gm = P[S.P_GM_FT3_S2, s]
        j = P[S.P_J, s]
        re = P[S.P_RE_FT, s]
        ratio = re / r
        r2 = r * r
        g_r = -gm / r2 * (1.0 + 3.0 * j * (ratio * ratio) * (1.0 / 3.0 - sin_lat * sin_lat))
        g_n = -2.0 * gm * j * re * re * sin_lat * cos_lat / (r2 * r2)

        v = W[W_V_FPS, s]
        vh = W[W_VH_FPS, s]
        ver = W[W_VER_FPS, s]
        rho = W[W_RHO_SLUG_FT3, s]
        qbar = 0.5 * rho * v * v
        qs_m = qbar * P[S.P_S_FT2, s] / P[S.P_MASS_SLUG, s]
        lift = qs_m * W[W_CL, s]
        drag = qs_m * W[W_CD, s]
        side = qs_m * W[W_CY, s]
        sin_g = rdot / v if v > 0.0 else 0.0
        cos_g = vh / v if v > 0.0 else 1.0
        sin_s = vn / vh if vh > 0.0 else 0.0
        cos_s = ver / vh if vh > 0.0 else 1.0
        cos_mu = T[0, s]
        sin_mu = T[1, s]
        vertical = lift * cos_mu - side * sin_mu
        lateral = lift * sin_mu + side * cos_mu
        along_back = vertical * sin_g + drag * cos_g
        f_r = vertical * cos_g - drag * sin_g
        f_n = -lateral * cos_s - along_back * sin_s
        f_e = lateral * sin_s - along_back * cos_s

        # eqs. 27-28 as sim_core.digital.heating.stagnation_heating, the powers through logs
        # (computed for every run, then dropped where rho or V is 0: a branch would stop LLVM
        # vectorizing the loop)
        heated = rho > 0.0 and v > 0.0
        rho_h = rho if heated else 1.0
        v4 = v * 1e-4 if heated else 1.0
        nose = P[S.P_NOSE_RADIUS_FT, s]
        q_cs = P[S.P_CONV_HEAT_K, s] * math.sqrt(rho_h / nose) * v4 * v4 * v4
        q_rs = P[S.P_RAD_HEAT_K, s] * nose * vexp(1.57 * vlog(rho_h) + P[S.P_RAD_HEAT_EXP, s] * vlog(v4))
        q_dot = q_cs + q_rs if heated else 0.0

        D[S.X_R_FT, s] = rdot
        D[S.X_RDOT_FPS, s] = f_r + g_r + (ve * ve + vn * vn) / r
        D[S.X_VN_FPS, s] = f_n + g_n - ve * ve * tan_lat / r - vn * rdot / r
        D[S.X_VE_FPS, s] = f_e + ve * vn * tan_lat / r - ve * rdot / r
        D[S.X_LAT_RAD, s] = vn / r
        D[S.X_XI_RAD, s] = ve / (r * cos_lat)
        D[S.X_QTS_BTU_FT2, s] = q_dot
        R[R_QBAR_PSF, s] = qbar
        R[R_QDOT_BTU_FT2S, s] = q_dot
        R[R_LIFT_FPS2, s] = lift
        R[R_DRAG_FPS2, s] = drag


@kernel
def _derivatives(n, X, P, U, T, W, D, R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p):
    _kinematics(n, X, P, W)
    _atmosphere(n, P, W, atm_h0_ft, atm_dh_ft, atm_columns)
    _coefficients(n, P, U, W, curves, fg2_p)
    _forces(n, X, P, T, W, D, R)


@inline_kernel
def _alpha_curves(s, U, T, curves, fg2_x, fg2_y):
    """The coefficient curves of run s at its alpha (fg2's first interpolation, done once per
    frame since alpha is held over it), and cos/sin alpha for the load factor."""
    alpha = U[S.U_ALPHA_RAD, s]
    alpha_deg = alpha * DEG_PER_RAD  # as state_derivatives has it
    for c in range(3):
        fn = _COEFFICIENTS[c]
        i, f = segment(alpha_deg, fg2_x[fn])
        for k in range(fg2_y.shape[1]):
            curves[c, k, s] = lerp(fg2_y[fn, k, i], fg2_y[fn, k, i + 1], f)
    T[2, s] = math.cos(alpha)
    T[3, s] = math.sin(alpha)


@inline_kernel
def _move_run(src, dst, X, U, P, T, W, curves, K1, peaks, peak_ticks, down, p0, d0, run):
    """Column src to column dst, in every per-run array the rest of the frame reads."""
    for i in range(X.shape[0]):
        X[i, dst] = X[i, src]
        K1[i, dst] = K1[i, src]
    for i in range(U.shape[0]):
        U[i, dst] = U[i, src]
    for i in range(P.shape[0]):
        P[i, dst] = P[i, src]
    for i in range(T.shape[0]):
        T[i, dst] = T[i, src]
    for i in range(W.shape[0]):
        W[i, dst] = W[i, src]  # the alpha program reads the frame's speed
    for c in range(curves.shape[0]):
        for k in range(curves.shape[1]):
            curves[c, k, dst] = curves[c, k, src]
    for i in range(peaks.shape[0]):
        peaks[i, dst] = peaks[i, src]
        peak_ticks[i, dst] = peak_ticks[i, src]
    for i in range(3):
        p0[i, dst] = p0[i, src]
        d0[i, dst] = d0[i, src]
    down[dst] = down[src]
    run[dst] = run[src]


@inline_kernel
def _sample_downrange(n, X, P, t_s, down, p0, d0):
    """Downrange angle along each run's initial great circle, unwrapped against the last sample."""
    for s in range(n):
        lat = X[S.X_LAT_RAD, s]
        lon = X[S.X_XI_RAD, s] - P[S.P_OMEGA_RAD_S, s] * t_s
        c = math.cos(lat)
        px, py, pz = c * math.cos(lon), c * math.sin(lon), math.sin(lat)
        a = math.atan2(px * d0[0, s] + py * d0[1, s] + pz * d0[2, s], px * p0[0, s] + py * p0[1, s] + pz * p0[2, s])
        down[s] = a + 2.0 * math.pi * math.floor((down[s] - a) / (2.0 * math.pi) + 0.5)


@kernel
def fly_fan(X, U, P, p0, d0, frame_ticks, end_tick, stop_altitude_ft, stop_velocity_fps,
            atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y, alpha_v_fps, alpha_deg,
            end_reason, end_ticks, peaks, peak_ticks, down, start_tick):
    """Fly every run (column) of X (N_STATE, N), U (N_INPUTS, N), P (N_PARAMS, N) from
    ``start_tick`` (0: the initial state; later: a state flown to then, as the predictor's) to its
    end; p0, d0 (3, N): the unit start point and start direction of each run's great
    circle (Earth-fixed) for the downrange count.

    Writes each run's end state into X and U (the inputs of its last frame), its end reason and
    tick, its peaks (N_PEAKS, N; -inf where no finite value) and their ticks, and its unwrapped
    downrange angle at the last sample (rad; the caller unwraps its end point against it).
    Bank and beta are held; alpha is held unless alpha_v_fps holds a program (fly_digital).
    """
    n_runs = X.shape[1]
    n = n_runs
    # the runs still flying sit in columns 0..n-1 of these; a finished run's column is filled by
    # the last flying run, so every pass stays one dense loop
    Xs = X.copy()
    Us = U.copy()
    Ps = P.copy()
    p0s = p0.copy()
    d0s = d0.copy()
    run = np.arange(n_runs)
    T = np.zeros((4, n_runs))  # cos mu, sin mu, cos alpha, sin alpha
    curves = np.zeros((3, fg2_y.shape[1], n_runs))
    W = np.zeros((N_WORK, n_runs))
    R = np.zeros((N_REPORT, n_runs))
    K = np.zeros((4, S.N_STATE, n_runs))
    XT = np.zeros((S.N_STATE, n_runs))
    pk = np.full((N_PEAKS, n_runs), -np.inf)
    pk_ticks = np.zeros((N_PEAKS, n_runs), dtype=np.int64)
    dn = np.zeros(n_runs)
    done = np.zeros(n_runs, dtype=np.int64)
    program = alpha_v_fps.shape[0] >= 2
    for s in range(n):
        T[0, s] = math.cos(Us[S.U_MU_RAD, s])
        T[1, s] = math.sin(Us[S.U_MU_RAD, s])
        _alpha_curves(s, Us, T, curves, fg2_x, fg2_y)
    dt_s = frame_ticks / TICKS_PER_S
    half = 0.5 * dt_s
    sixth = dt_s / 6.0
    tick = start_tick
    frame = 0
    while n > 0:
        K1 = K[0]
        # the frame's state: its peaks, its stop conditions (fly_digital's order)
        _derivatives(n, Xs, Ps, Us, T, W, K1, R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p)
        for s in range(n):
            lift = R[R_LIFT_FPS2, s]
            drag = R[R_DRAG_FPS2, s]
            q_dot = R[R_QDOT_BTU_FT2S, s]
            ts = 0.0
            if q_dot > 0.0:
                ts = math.sqrt(math.sqrt(q_dot / (Ps[S.P_EMISSIVITY, s] * STEFAN_BOLTZMANN_BTU)))
            values = (ts, (lift * T[2, s] + drag * T[3, s]) / G0_FPS2, R[R_QBAR_PSF, s], q_dot)
            for i in range(N_PEAKS):
                v = values[i]
                if v > pk[i, s] and v < np.inf:
                    pk[i, s] = v
                    pk_ticks[i, s] = tick
            reason = END_RUNNING
            if frame > 0:
                finite = True
                for i in range(S.N_STATE):
                    if not math.isfinite(Xs[i, s]):
                        finite = False
                if not finite:
                    reason = END_NONFINITE
                elif W[W_H_FT, s] <= stop_altitude_ft:
                    reason = END_GROUND
                elif W[W_V_FPS, s] <= stop_velocity_fps:
                    reason = END_VELOCITY
            if reason == END_RUNNING and tick + frame_ticks > end_tick:
                reason = END_TF
            done[s] = reason
        s = n - 1
        while s >= 0:
            if done[s] != END_RUNNING:
                r = run[s]
                for i in range(S.N_STATE):
                    X[i, r] = Xs[i, s]
                for i in range(U.shape[0]):
                    U[i, r] = Us[i, s]
                for i in range(N_PEAKS):
                    peaks[i, r] = pk[i, s]
                    peak_ticks[i, r] = pk_ticks[i, s]
                end_reason[r] = done[s]
                end_ticks[r] = tick
                down[r] = dn[s]
                n -= 1
                if s != n:
                    _move_run(n, s, Xs, Us, Ps, T, W, curves, K1, pk, pk_ticks, dn, p0s, d0s, run)
                    done[s] = done[n]
            s -= 1
        if n == 0:
            break
        if program:
            for s in range(n):
                Us[S.U_ALPHA_RAD, s] = math.radians(fg1(W[W_V_FPS, s], alpha_v_fps, alpha_deg))
                _alpha_curves(s, Us, T, curves, fg2_x, fg2_y)
            _derivatives(n, Xs, Ps, Us, T, W, K1, R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p)
        # RK4 (sim_core.digital.translational.rk4_step), inputs held over the frame
        for i in range(S.N_STATE):
            for s in range(n):
                XT[i, s] = Xs[i, s] + half * K1[i, s]
        _derivatives(n, XT, Ps, Us, T, W, K[1], R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p)
        for i in range(S.N_STATE):
            for s in range(n):
                XT[i, s] = Xs[i, s] + half * K[1, i, s]
        _derivatives(n, XT, Ps, Us, T, W, K[2], R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p)
        for i in range(S.N_STATE):
            for s in range(n):
                XT[i, s] = Xs[i, s] + dt_s * K[2, i, s]
        _derivatives(n, XT, Ps, Us, T, W, K[3], R, curves, atm_h0_ft, atm_dh_ft, atm_columns, fg2_p)
        for i in range(S.N_STATE):
            for s in range(n):
                Xs[i, s] += sixth * (K1[i, s] + 2.0 * K[1, i, s] + 2.0 * K[2, i, s] + K[3, i, s])
        tick += frame_ticks
        frame += 1
        if frame % DOWNRANGE_SAMPLE_FRAMES == 0:
            _sample_downrange(n, Xs, Ps, tick / TICKS_PER_S, dn, p0s, d0s)
    return n_runs


# ------------------------------------------------------------------------------------------------
# From columns to end points (sim_core/studies/fan_runs.py makes the columns from scenarios)
# ------------------------------------------------------------------------------------------------

@dataclass
class FanEnd:
    """One run's end as the batch runner would report it: the last telemetry row, why it ended,
    its peaks ({name: {"value", "t_s"}}) and the unwrapped downrange angle of its last sample."""

    row: np.ndarray
    end_reason: int
    peaks: dict
    downrange_sample_rad: float


def stack_runs(setups):
    """(X, U, P): the state, inputs and parameters of DigitalSetups as fly_fan's [quantity, run]
    arrays (fresh copies: fly_fan writes the end states into X and U)."""
    return tuple(np.ascontiguousarray(np.stack([getattr(st, name) for st in setups], axis=1))
                 for name in ("state", "inputs", "params"))


def fly_and_report(X, U, P, frame_ticks, end_tick, stop_altitude_ft, stop_velocity_fps, tables, profiles,
                   alpha_program=(ALPHA_HELD, ALPHA_HELD), start_tick=0, p0=None, d0=None):
    """fly_fan on these columns, then each run's last telemetry row (report_frame at its end
    state, with its own guidance profiles: ``profiles[j]``, the 3 profile arrays of run j).
    ``tables``: the atmosphere and the two-variable store (flight_tables()[:6]); p0, d0: the great
    circles of the downrange count (none: no count). Returns a FanEnd per column, in order."""
    from sim_core import variables as C
    from sim_core.digital.flight import report_frame
    from sim_core.dos.modes import MODE_OP

    n = X.shape[1]
    if p0 is None:
        p0, d0 = np.zeros((3, n)), np.zeros((3, n))
    end_reason, end_ticks = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    peaks, peak_ticks = np.zeros((N_PEAKS, n)), np.zeros((N_PEAKS, n), dtype=np.int64)
    down = np.zeros(n)
    fly_fan(X, U, P, p0, d0, int(frame_ticks), int(end_tick), float(stop_altitude_ft), float(stop_velocity_fps),
            *tables, *alpha_program, end_reason, end_ticks, peaks, peak_ticks, down, int(start_tick))
    work, aux = np.zeros(S.N_STATE), np.zeros(S.N_AUX)
    ends = []
    for j in range(n):
        row = np.zeros(C.N_CHANNELS)
        report_frame(row, np.ascontiguousarray(X[:, j]), np.ascontiguousarray(U[:, j]), np.ascontiguousarray(P[:, j]),
                     int(end_ticks[j]), float(MODE_OP), *tables, *profiles[j], work, aux)
        pk = {name: {"value": float(peaks[i, j]) if peaks[i, j] > -np.inf else float("nan"),
                     "t_s": float(peak_ticks[i, j]) / TICKS_PER_S}
              for i, name in enumerate(PEAK_NAMES)}
        ends.append(FanEnd(row, int(end_reason[j]), pk, float(down[j])))
    return ends
