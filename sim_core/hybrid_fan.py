"""Many full hybrid runs (digital + analog + DOS) flown in lockstep: the engine of the hybrid
sweeps, Monte Carlo and optimization studies, which want one results row per run, not a
telemetry row per frame.

All runs of a fan share the machine's schedule (analog step, DLT, function-generator and PWM
periods, converter bits, Howe's compensation: the machine configuration vector), the end tick,
the vehicle's tables and the TRFCS's schedule; they differ in everything per run: the initial
state, the target and guidance profile, the dispersions, the control mode and its inputs, the
control-law parameters (the ``ap`` vector), and failures set at the start.

The arithmetic is the one-run machine's, not a copy: the analog section's arrays are
[quantity, run] and every pass calls sim_core.machine_kernel's per-run functions (frame_words,
telemetry_row, frame_transfers, fg_sample, jet_duties and analog_step's parts) and the analog's
(analog_attitude and, through them, the TRFCS laws) on column s, as run_machine does on column 0.
A change of the laws or a new entry in ``ap`` or ``y`` therefore reaches the fan with no code
here. Each run's arithmetic reads only its own column, so a run gives the same row to the bit
whatever else flies in its fan, and in whatever order; a run that ends (a stop, or a non-finite
state) leaves the fan and the last flying run takes its column, so every pass stays one dense
loop.

Per analog step, machine_kernel.analog_step's parts as passes over the runs, in its order: the
attitude; when due, the function generator's sample (fg_sample's arithmetic in three passes: the
A-D'd inputs and their segments along the curves, SIMD; the coefficients at those segments,
a scalar pass of loads and lerps, no search; the D-A and the pipeline, SIMD; or fg_sample per
run in the scalar pass for a vehicle whose curves do not share their breakpoints); a scalar
pass (the jets' duty cycles when due, the jets on at this step and their torque: bit logic), the
analog rates and the TRFCS laws, the trim table, the control surfaces, the Adams-Bashforth
update; all but the scalar ones are SIMD loops (tests/test_hybrid_fan.py checks the
instructions). The step is compiled without fastmath's licences in both places (sim_core.jit.exact_kernel), so a run's
arithmetic is IEEE's operation for operation, the same bits in a SIMD lane as in the one-run
machine's scalar loop. Per digital frame a scalar pass per run (frame_words, telemetry,
frame_transfers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from numba import types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from sim_core import variables as C
from sim_core.analog import params as A_
from sim_core.analog import state as Y
from sim_core.analog.dynamics import analog_attitude
from sim_core.analog.trfcs import N_SV
from sim_core.dos.function_generator import (CURVES_PER_TWO_VARIABLE_FUNCTION, POINTS_PER_CURVE, curves_of,
                                             fg1_points, points_of, segment_curves, segment_points)
from sim_core.dos.modes import END_NONFINITE, END_RUNNING, END_TF, MODE_END, MODE_HOLD, MODE_OP
from sim_core.dos.timing import TICKS_PER_S
from sim_core.dos.transfers import quantize_lsb
from sim_core.geometry import great_circle_basis
from sim_core.jit import exact_kernel, exact_pass_kernel, inline_kernel, kernel
from sim_core.machine_kernel import (D_JETS, D_LAST_ALPHA_DOT, D_NEXT_FRAME_TICK, D_NEXT_TELEMETRY_TICK, FS_ANGLE,
                                     FS_COEFF, MC_TELEMETRY_TICKS, N_D,
                                     N_JET_MASKS, ab2_update, end_of_run, fg_sample, frame_transfers, frame_words,
                                     jet_duties, jet_torque_of, jet_torque_table, machine_constants, step_controls,
                                     step_end, step_jets, step_laws, telemetry_row)
from sim_core.units import DEG_PER_RAD
from sim_core.vecmath import fma
from sim_core.vehicle import FG1_CL_BETA, FG1_CL_DA, FG1_CN_BETA, FG1_CN_DA, FG2_CD, FG2_CL, FG2_CM, FG2_CY_BETA

# The analog section's per-run arrays are row blocks of one flat array of LANES columns, each
# viewed as [quantity, LANES] inside a pass with the width a compile-time constant: rows a fixed
# distance apart in one array, which LLVM needs to vectorize a loop over the runs without a
# run-time overlap check per pair of rows (an attitude pass of its own did compile to SIMD code
# so; see benchmarks/README.md). A fan flies up to LANES runs; more fly as several fans.
LANES = 64
# A fan of more than WIDE runs has its SIMD passes compute all LANES columns: LLVM compiles a
# loop of a constant LANES columns to code about 3x faster than the same loop over a run-time
# count of 64 (measured: benchmarks/README.md), which pays for the columns no run flies. A
# narrower fan's passes compute its runs rounded up to a multiple of 8. A column no run flies
# holds a copy of a run (_fly_group fills them; a run that ends leaves its copy behind): each
# column's arithmetic reads only that column, so the runs' own are untouched.
WIDE = LANES // 2
N_ATT = 16  # analog_attitude's tuple, computed once a step for the passes after it
# what the step's passes hand on: the jets' torque and flow, the TRFCS's commands, the trim
L_MX, L_MY, L_MZ, L_FLOW, L_ALPHA_CMD, L_MU_WANTED, L_DE_CMD = range(7)
N_LAW = 7
# the function generator's sample handed from pass to pass: the A-D'd alpha's segment along the
# curves' alpha breakpoints, delta_E's along Cm's curves, Mach's along the others' (index as a
# float, fraction), then the eight new coefficients
G_IA, G_FA, G_ID, G_FD, G_IM, G_FM = range(6)
G_NEW = 6
N_FGS = G_NEW + Y.N_FG
_BLOCKS = (("y", Y.N_Y), ("dy", Y.N_Y), ("dy_prev", Y.N_Y), ("w", Y.N_WORDS), ("f", Y.N_FG),
           ("f_pending", Y.N_FG), ("inp", Y.N_INPUTS), ("ap", A_.N_AP), ("sv", N_SV), ("dos", N_D), ("c", 9),
           ("out", Y.N_OUT), ("dy_now", Y.N_Y), ("ada", 3), ("att", N_ATT),
           ("law", N_LAW), ("fgs", N_FGS))
_ROW0 = {}
_r = 0
for _name, _size in _BLOCKS:
    _ROW0[_name] = _r
    _r += _size
N_ROWS = _r
O_Y, O_DY, O_DYP, O_W, O_F, O_FP, O_INP, O_AP, O_SV, O_DOS, O_C, O_OUT, O_DYNOW, O_ADA, O_ATT, O_LAW, O_FGS = (
    _ROW0[name] for name, _ in _BLOCKS)
N_FLAT = N_ROWS * LANES


@intrinsic
def _view(typingctx, A, start, shape):
    """A[start:] viewed as a C array of shape ``shape`` (a tuple of ints), made in the IR with
    that shape and its strides as constants where the shape is. (numba's reshape asks
    a C helper for the strides, which LLVM then cannot see: the accesses of a pass through such
    views are ones whose distances it cannot work out, so it needs run-time overlap checks, too
    many of them for the analog laws' pass.)"""
    if not (isinstance(A, types.Array) and A.ndim == 1 and A.dtype == types.float64 and A.layout == "C"
            and isinstance(shape, types.UniTuple)):
        return None
    ndim = shape.count
    ret = types.Array(types.float64, ndim, "C")

    def codegen(context, builder, sig, args):
        intp = context.get_value_type(types.intp)
        ary = make_array(sig.args[0])(context, builder, args[0])
        start = context.cast(builder, args[1], sig.args[1], types.intp)
        dims = [context.cast(builder, builder.extract_value(args[2], k), shape.dtype, types.intp)
                for k in range(ndim)]
        strides = [intp(8)]
        for k in range(ndim - 1, 0, -1):
            strides.insert(0, builder.mul(strides[0], dims[k]))
        view = make_array(ret)(context, builder)
        populate_array(view, data=builder.gep(ary.data, [start]), shape=dims, strides=strides, itemsize=intp(8),
                       meminfo=ary.meminfo, parent=ary.parent)
        return impl_ret_borrowed(context, builder, ret, view._getvalue())

    return ret(A, start, shape), codegen


@inline_kernel
def _lanes(n):
    """The columns a SIMD pass computes for n runs: n rounded up to the vector width's multiple."""
    return (n + 7) // 8 * 8


@inline_kernel
def _block(A, row0, rows):
    return _view(A, row0 * LANES, (rows, LANES))


@inline_kernel
def _views(A):
    """The blocks of the flat array A as [quantity, LANES] views (c as [3, 3, LANES])."""
    return (_block(A, O_Y, Y.N_Y), _block(A, O_DY, Y.N_Y), _block(A, O_DYP, Y.N_Y), _block(A, O_W, Y.N_WORDS),
            _block(A, O_F, Y.N_FG), _block(A, O_FP, Y.N_FG), _block(A, O_INP, Y.N_INPUTS), _block(A, O_AP, A_.N_AP),
            _block(A, O_SV, N_SV), _block(A, O_DOS, N_D), _view(A, O_C * LANES, (3, 3, LANES)),
            _block(A, O_OUT, Y.N_OUT), _block(A, O_DYNOW, Y.N_Y), _block(A, O_ADA, 3), _block(A, O_ATT, N_ATT),
            _block(A, O_LAW, N_LAW))


@inline_kernel
def _attitude_columns(m, A):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    for s in range(m):
        (att[0, s], att[1, s], att[2, s], att[3, s], att[4, s], att[5, s], att[6, s], att[7, s], att[8, s],
         att[9, s], att[10, s], att[11, s], att[12, s], att[13, s], att[14, s], att[15, s]) = analog_attitude(y, c, s)


@exact_pass_kernel
def _attitude_pass(n, A):
    """SIMD pass: each run's attitude at this step (analog_attitude) into the att block."""
    if n > WIDE:
        _attitude_columns(LANES, A)
    else:
        _attitude_columns(_lanes(n), A)


@exact_pass_kernel
def _dos_pass(n, A, fg_due, pwm_due, phase, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
              fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, jet_table):
    """Scalar pass (libm, the jets' bit logic): the function generator's sample when due and not
    passes of its own (_step), the jets' duty cycles at the start of a PWM period, the jets on at
    this step and their torque (looked up by mask in jet_table: a SIMD pass summing the six jets cost more than
    the rest of the step's laws)."""
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    for s in range(n):
        if fg_due:
            fg_sample(s, att[0, s], y, w, f, f_pending, dos, howe, bits, pipeline, fg_s, fg1_x, fg1_y, fg2_x, fg2_p,
                      fg2_y)
        if pwm_due:
            jet_duties(y, w, out, ap, dos, s)
        step_jets(s, phase, pwm_period, min_pulse, y, inp, dos)
        law[L_MX, s], law[L_MY, s], law[L_MZ, s], law[L_FLOW, s] = jet_torque_of(dos[D_JETS, s], jet_table)


def shared_breakpoints(fg1_x, fg2_x, fg2_p):
    """True if the function generator's eight curves share their alpha breakpoints and CL, CD and
    CY_beta their Mach curves (the vehicles' tables do): its sample is then the fan's SIMD passes
    (_fg_segments_pass, _fg_lookup_pass, _fg_out_pass), each segment searched once a run; else
    fg_sample per run, in the scalar pass. The same bits either way."""
    if fg1_x.shape != (4, POINTS_PER_CURVE) or fg2_x.shape != (4, POINTS_PER_CURVE) or fg2_p.shape != (
            4, CURVES_PER_TWO_VARIABLE_FUNCTION):
        return False
    return bool(np.all(fg1_x == fg1_x[0]) and np.all(fg2_x == fg1_x[0])
                and np.all(fg2_p[FG2_CL:] == fg2_p[FG2_CL]))


@exact_pass_kernel
def _fg_segments_pass(n, A, howe, quantized, lsb, half_codes, fg_s, xs_alpha, ps_de, ps_mach):
    """SIMD pass, fg_sample's inputs: alpha (Howe's compensation: the fused multiply-add that
    fg_sample's flags make of it) and delta_E through the A-D converters, and their segments and
    Mach's along the curves (segment_points, segment_curves: segment's bits; the curves' points
    as tuples, points_of and curves_of)."""
    if n > WIDE:
        _fg_segments_columns(LANES, A, howe, quantized, lsb, half_codes, fg_s, xs_alpha, ps_de, ps_mach)
    else:
        _fg_segments_columns(_lanes(n), A, howe, quantized, lsb, half_codes, fg_s, xs_alpha, ps_de, ps_mach)


@inline_kernel
def _fg_segments_columns(m, A, howe, quantized, lsb, half_codes, fg_s, xs_alpha, ps_de, ps_mach):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    g = _block(A, O_FGS, N_FGS)
    for s in range(m):
        alpha = att[0, s]
        de = y[Y.Y_DE, s]
        if howe:
            alpha = fma(1.5 * dos[D_LAST_ALPHA_DOT, s], fg_s, alpha)
        if quantized:
            alpha = quantize_lsb(alpha, lsb, half_codes)
            de = quantize_lsb(de, lsb, half_codes)
        g[G_IA, s], g[G_FA, s] = segment_points(alpha * DEG_PER_RAD, xs_alpha)
        g[G_ID, s], g[G_FD, s] = segment_curves(de * DEG_PER_RAD, ps_de)
        g[G_IM, s], g[G_FM, s] = segment_curves(w[Y.W_MACH, s], ps_mach)


@inline_kernel
def _lerp_fused(y0, y1, f):
    """function_generator.lerp as fg_sample runs it (compiled with fastmath's "contract": the
    multiply and the add fused)."""
    return y1 if f == 1.0 else fma(f, y1 - y0, y0)


@inline_kernel
def _fg2_at(i, f, k, g, curves):
    return _lerp_fused(_lerp_fused(curves[k, i], curves[k, i + 1], f),
                       _lerp_fused(curves[k + 1, i], curves[k + 1, i + 1], f), g)


@exact_pass_kernel
def _fg_lookup_pass(n, A, fg1_y, fg2_y):
    """Scalar pass: the eight coefficients at the segments (loads at the segments' indexes: a
    few per curve, no search, no branch), fg1's and fg2's lerps as fg_sample computes them."""
    g = _block(A, O_FGS, N_FGS)
    for s in range(n):
        i, fa = int(g[G_IA, s]), g[G_FA, s]
        kd, fd = int(g[G_ID, s]), g[G_FD, s]
        km, fm = int(g[G_IM, s]), g[G_FM, s]
        g[G_NEW + Y.F_CM, s] = _fg2_at(i, fa, kd, fd, fg2_y[FG2_CM])
        g[G_NEW + Y.F_CL, s] = _fg2_at(i, fa, km, fm, fg2_y[FG2_CL])
        g[G_NEW + Y.F_CD, s] = _fg2_at(i, fa, km, fm, fg2_y[FG2_CD])
        g[G_NEW + Y.F_CY_BETA, s] = _fg2_at(i, fa, km, fm, fg2_y[FG2_CY_BETA])
        g[G_NEW + Y.F_CN_BETA, s] = _lerp_fused(fg1_y[FG1_CN_BETA, i], fg1_y[FG1_CN_BETA, i + 1], fa)
        g[G_NEW + Y.F_CL_BETA, s] = _lerp_fused(fg1_y[FG1_CL_BETA, i], fg1_y[FG1_CL_BETA, i + 1], fa)
        g[G_NEW + Y.F_CN_DA, s] = _lerp_fused(fg1_y[FG1_CN_DA, i], fg1_y[FG1_CN_DA, i + 1], fa)
        g[G_NEW + Y.F_CL_DA, s] = _lerp_fused(fg1_y[FG1_CL_DA, i], fg1_y[FG1_CL_DA, i + 1], fa)


@exact_pass_kernel
def _fg_out_pass(n, A, pipeline, quantized, lsb, half_codes):
    """SIMD pass: the new coefficients out, one sample late when pipelined, through the D-A
    converters (fg_sample's order)."""
    if n > WIDE:
        _fg_out_columns(LANES, A, pipeline, quantized, lsb, half_codes)
    else:
        _fg_out_columns(_lanes(n), A, pipeline, quantized, lsb, half_codes)


@inline_kernel
def _fg_out_columns(m, A, pipeline, quantized, lsb, half_codes):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    g = _block(A, O_FGS, N_FGS)
    for i in range(Y.N_FG):
        for s in range(m):
            new = g[G_NEW + i, s]
            if pipeline:
                f[i, s] = f_pending[i, s]
                f_pending[i, s] = new
            else:
                f[i, s] = new
            if quantized:
                f[i, s] = quantize_lsb(f[i, s], lsb, half_codes)


@exact_pass_kernel
def _laws_pass(n, A):
    """SIMD pass: each run's analog rates and the TRFCS's commands (machine_kernel.step_laws).
    Its loads are all rows of A, a fixed distance from its stores: no run-time overlap check
    (the table reads have passes of their own)."""
    if n > WIDE:
        _laws_columns(LANES, A)
    else:
        _laws_columns(_lanes(n), A)


@inline_kernel
def _laws_columns(m, A):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    for s in range(m):
        a = (att[0, s], att[1, s], att[2, s], att[3, s], att[4, s], att[5, s], att[6, s], att[7, s], att[8, s],
             att[9, s], att[10, s], att[11, s], att[12, s], att[13, s], att[14, s], att[15, s])
        torque = (law[L_MX, s], law[L_MY, s], law[L_MZ, s], law[L_FLOW, s])
        law[L_ALPHA_CMD, s], law[L_MU_WANTED, s] = step_laws(s, a, dos[D_JETS, s], torque, y, dy, w, f, inp, ap, sv,
                                                             c, out)


@exact_pass_kernel
def _trim_pass(n, A, trim_alpha_deg, trim_de_deg):
    """SIMD pass: the elevator's trim for each run's alpha_cmd. The table is an array of its own:
    loads at fixed addresses of A, against the pass's stores at rows of A, are dependences LLVM
    cannot measure; from another array, a run-time overlap check of each."""
    if n > WIDE:
        _trim_columns(LANES, A, trim_alpha_deg, trim_de_deg)
    else:
        _trim_columns(_lanes(n), A, trim_alpha_deg, trim_de_deg)


@inline_kernel
def _trim_columns(m, A, trim_alpha_deg, trim_de_deg):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    ta, td = points_of(trim_alpha_deg), points_of(trim_de_deg)
    for s in range(m):
        # dynamics.elevator_trim with the table's points as tuples (fg1_points: fg1_fixed's bits)
        law[L_DE_CMD, s] = math.radians(fg1_points(math.degrees(law[L_ALPHA_CMD, s]), ta, td))


@exact_pass_kernel
def _controls_pass(n, A):
    """SIMD pass: each run's control surfaces (machine_kernel.step_controls)."""
    if n > WIDE:
        _controls_columns(LANES, A)
    else:
        _controls_columns(_lanes(n), A)


@inline_kernel
def _controls_columns(m, A):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    for s in range(m):
        step_controls(s, att[2, s], law[L_ALPHA_CMD, s], law[L_MU_WANTED, s], law[L_DE_CMD, s], y, dy, w, f, inp, ap,
                      out, dos)


@exact_pass_kernel
def _update_pass(n, A, first, h):
    """SIMD passes: the Adams-Bashforth step of every state of every run, then the quaternion's
    norm and the propellant's floor."""
    if n > WIDE:
        _update_columns(LANES, A, first, h)
    else:
        _update_columns(_lanes(n), A, first, h)


@inline_kernel
def _update_columns(m, A, first, h):
    y, dy, dy_prev, w, f, f_pending, inp, ap, sv, dos, c, out, dy_now, ada, att, law = _views(A)
    for i in range(Y.N_Y):
        for s in range(m):
            ab2_update(i, s, first, h, y, dy, dy_prev)
    for s in range(m):
        step_end(s, y)


@exact_kernel
def _step(n, A, fg_due, pwm_due, first, h, phase, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
          fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, trim_alpha_deg, trim_de_deg, jet_table, fg_shared):
    """One analog step of every run: run_machine's loop body (machine_kernel.analog_step's parts,
    in its order) as passes over the runs. The function generator's sample (fg_sample per run)
    as passes of its own when the curves share their breakpoints (``fg_shared``): each run's
    sample reads and writes only its own column, so it may come before the jets' pass."""
    _attitude_pass(n, A)
    if fg_due and fg_shared:
        half_codes = 2.0 ** (bits - 1) if bits > 0 else 1.0
        lsb_angle = FS_ANGLE / half_codes
        _fg_segments_pass(n, A, howe, bits > 0, lsb_angle, half_codes, fg_s, points_of(fg1_x[0]),
                          curves_of(fg2_p[FG2_CM]), curves_of(fg2_p[FG2_CL]))
        _fg_lookup_pass(n, A, fg1_y, fg2_y)
        _fg_out_pass(n, A, pipeline, bits > 0, FS_COEFF / half_codes, half_codes)
    _dos_pass(n, A, fg_due and not fg_shared, pwm_due, phase, pwm_period, min_pulse, howe, bits, pipeline, fg_s,
              fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, jet_table)
    _laws_pass(n, A)
    _trim_pass(n, A, trim_alpha_deg, trim_de_deg)
    _controls_pass(n, A)
    _update_pass(n, A, first, h)


# rows of the per-run trackers (T, [tracker, run]): peaks as batch.peaks_of takes them from the
# telemetry rows (the first largest finite value, and its time), the rise after the first
# pull-out, the propellant at the start, the unwrapped downrange of the last row
PEAK_NAMES = ("Ts_R", "T_R", "nz_g", "qbar_psf", "qdot_btu_ft2s")
PEAK_CHANNELS = (C.CH_TS_R, C.CH_T_R, C.CH_NZ_G, C.CH_QBAR_PSF, C.CH_QDOT_BTU_FT2S)
N_PEAKS = 5
T_PEAK_VALUE = 0  # .. +4: the peak's value as the batch reports it
T_PEAK_CMP = 5  # .. +9: the value compared (-inf while no finite one was seen)
T_PEAK_T_S = 10  # .. +14
T_H_PREV2 = 15  # the altitudes of the last two rows, for the first minimum
T_H_PREV = 16
T_H_MIN = 17  # the first pull-out's altitude (NaN until found)
T_H_MAX = 18  # the highest altitude since
T_PROPELLANT0 = 19
T_DOWNRANGE = 20
T_ROWS = 21  # telemetry rows so far
N_TRACK = 22


@kernel
def _track(s, row, T, p0, d0, started):
    """The peaks, the rise after the first pull-out, the downrange: from run s's new telemetry row."""
    t_s = row[C.CH_T_S]
    first = T[T_ROWS, s] == 0.0
    for i in range(N_PEAKS):
        v = row[PEAK_CHANNELS[i]]
        finite = math.isfinite(v)
        if first:
            T[T_PEAK_VALUE + i, s] = v
            T[T_PEAK_T_S + i, s] = t_s
            T[T_PEAK_CMP + i, s] = v if finite else -np.inf
        elif finite and v > T[T_PEAK_CMP + i, s]:
            T[T_PEAK_VALUE + i, s] = v
            T[T_PEAK_T_S + i, s] = t_s
            T[T_PEAK_CMP + i, s] = v
    h = row[C.CH_H_FT]
    k = T[T_ROWS, s]
    if math.isnan(T[T_H_MIN, s]):
        # the first row i >= 1 with h[i] <= h[i - 1] and h[i] < h[i + 1], i + 1 being this row
        if k >= 2.0 and T[T_H_PREV, s] <= T[T_H_PREV2, s] and T[T_H_PREV, s] < h:
            T[T_H_MIN, s] = T[T_H_PREV, s]
            T[T_H_MAX, s] = T[T_H_PREV, s]
    if not math.isnan(T[T_H_MIN, s]) and h > T[T_H_MAX, s]:
        T[T_H_MAX, s] = h
    T[T_H_PREV2, s] = T[T_H_PREV, s]
    T[T_H_PREV, s] = h
    if first:
        T[T_PROPELLANT0, s] = row[C.CH_PROPELLANT_SLUG]
    # downrange along the start's great circle, unwrapped row to row (the batch's np.unwrap)
    lat, lon = math.radians(row[C.CH_LAT_DEG]), math.radians(row[C.CH_LON_DEG])
    c = math.cos(lat)
    px, py, pz = c * math.cos(lon), c * math.sin(lon), math.sin(lat)
    a = math.atan2(px * d0[0, s] + py * d0[1, s] + pz * d0[2, s], px * p0[0, s] + py * p0[1, s] + pz * p0[2, s])
    if not first:
        a += 2.0 * math.pi * math.floor((T[T_DOWNRANGE, s] - a) / (2.0 * math.pi) + 0.5)
    T[T_DOWNRANGE, s] = a
    T[T_ROWS, s] = k + 1.0


@kernel
def _move_run(src, dst, A, X, U, P, DWORK, DAUX, ROWS, LAST, PROF, T, p0, d0, run, tel_slot):
    """Column (or row) src to dst in every per-run array."""
    for i in range(N_ROWS):
        A[i * LANES + dst] = A[i * LANES + src]
    for i in range(X.shape[1]):
        X[dst, i] = X[src, i]
    for i in range(U.shape[1]):
        U[dst, i] = U[src, i]
    for i in range(P.shape[1]):
        P[dst, i] = P[src, i]
    for k in range(DWORK.shape[1]):
        for i in range(DWORK.shape[2]):
            DWORK[dst, k, i] = DWORK[src, k, i]
    for i in range(DAUX.shape[1]):
        DAUX[dst, i] = DAUX[src, i]
    for i in range(ROWS.shape[1]):
        ROWS[dst, i] = ROWS[src, i]
        LAST[dst, i] = LAST[src, i]
    for k in range(PROF.shape[1]):
        for i in range(PROF.shape[2]):
            PROF[dst, k, i] = PROF[src, k, i]
    for i in range(T.shape[0]):
        T[i, dst] = T[i, src]
    for i in range(3):
        p0[i, dst] = p0[i, src]
        d0[i, dst] = d0[i, src]
    run[dst] = run[src]
    tel_slot[dst] = tel_slot[src]


@inline_kernel
def _record_end(s, reason, tick, LAST, T, run, end_reason, end_tick_out, end_row, end_track):
    """Run s's end, by its original index: reason, tick, last row (mode END, or HOLD for a
    non-finite state, as the executive leaves it) and trackers."""
    r = run[s]
    end_reason[r] = reason
    end_tick_out[r] = tick
    for i in range(LAST.shape[1]):
        end_row[r, i] = LAST[s, i]
    end_row[r, C.CH_MODE] = MODE_HOLD if reason == END_NONFINITE else MODE_END
    for i in range(T.shape[0]):
        end_track[r, i] = T[i, s]


@exact_kernel
def fly_fan_kernel(tick, end_tick, mc, A, X, U, P, DWORK, DAUX, ROWS, LAST, PROF, T, p0, d0, run,
                   atm_h0_ft, atm_dh_ft, atm_columns, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y,
                   sched, trim_alpha_deg, trim_de_deg, jet_moments, jet_flow,
                   end_reason, end_tick_out, end_row, end_track, tel_every, tel_slot, tel_rows, tel_count,
                   fg_shared):
    """Fly the N <= LANES runs from ``tick`` (every run at IC, none started) to ``end_tick`` or
    their stops. The analog arrays are the row blocks of the flat A (_BLOCKS; run s in column s:
    columns move as runs end; the step's tables after them); the digital ones [run, quantity];
    PROF [run, 3, points]: each run's guidance profiles.
    Writes, by the run's original index ``run[s]``: end_reason, end_tick_out, end_row (its last
    telemetry row, mode END, or HOLD for a non-finite state, as the executive leaves it) and
    end_track (T's column at the end). Runs with tel_slot[s] >= 0 record every tel_every-th
    telemetry row into tel_rows[slot] (tel_count[slot] of them). Returns the runs still flying
    (0: all ended)."""
    Yf, DY, DYP, W, F, FP, INP, AP, SV, DOS, Cf, OUT, DYNOW, ADA, ATT, LAW = _views(A)
    n = X.shape[0]
    (analog_ticks, frame_ticks, fg_ticks, telemetry_ticks, pwm_ticks, bits, howe, pipeline, h, pwm_period, min_pulse,
     stop_h, stop_v) = machine_constants(mc)
    # the schedule is the same in every run (no events): kept once, as the machine keeps it in dos
    next_frame = DOS[D_NEXT_FRAME_TICK, 0]
    next_telemetry = DOS[D_NEXT_TELEMETRY_TICK, 0]
    done = np.zeros(n, dtype=np.int64)
    jet_table = jet_torque_table(jet_moments, jet_flow)
    for s in range(n):
        end_reason[run[s]] = END_RUNNING
    started = 0
    fg_phase = tick % fg_ticks
    pwm_phase = tick % pwm_ticks
    while tick < end_tick and n > 0:
        if tick >= next_frame:
            telemetry_due = tick >= next_telemetry
            next_frame = tick + frame_ticks
            if telemetry_due:
                next_telemetry = tick + telemetry_ticks
            t_s = tick / TICKS_PER_S
            for s in range(n):
                row = ROWS[s]
                frame_words(s, t_s, X[s], U[s], P[s], DWORK[s], DAUX[s], atm_h0_ft, atm_dh_ft, atm_columns, fg2_x,
                            fg2_p, fg2_y, PROF[s, 0], PROF[s, 1], PROF[s, 2], row, Yf, W, INP, AP, sched, SV, bits)
                att = analog_attitude(Yf, Cf, s)
                ADA[0, s], ADA[1, s], ADA[2, s] = att[0], att[1], att[2]
                done[s] = 0
                if telemetry_due:
                    telemetry_row(s, started, att[0], Yf, W, F, FP, INP, AP, sched, trim_alpha_deg, trim_de_deg,
                                  DOS, jet_moments, jet_flow, Cf, DYNOW, OUT, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, row,
                                  float(MODE_OP))
                    _track(s, row, T, p0, d0, started)
                    for i in range(row.shape[0]):
                        LAST[s, i] = row[i]
                    slot = tel_slot[s]
                    if slot >= 0 and int(T[T_ROWS, s] - 1.0) % tel_every == 0 and tel_count[slot] < tel_rows.shape[1]:
                        for i in range(row.shape[0]):
                            tel_rows[slot, tel_count[slot], i] = row[i]
                        tel_count[slot] += 1
                    reason = end_of_run(row, started, stop_h, stop_v)
                    if reason != END_RUNNING:
                        done[s] = reason
            # the runs that ended leave; the last flying run takes each one's place
            s = n - 1
            while s >= 0:
                if done[s] != 0:
                    _record_end(s, done[s], tick, LAST, T, run, end_reason, end_tick_out, end_row, end_track)
                    n -= 1
                    if s != n:
                        _move_run(n, s, A, X, U, P, DWORK, DAUX, ROWS, LAST, PROF, T, p0, d0, run, tel_slot)
                        done[s] = done[n]
                s -= 1
            if n == 0:
                break
            frame_s = frame_ticks / TICKS_PER_S
            for s in range(n):
                frame_transfers(s, ADA[0, s], ADA[1, s], ADA[2, s], howe, bits, frame_s, DOS, X[s], U[s], P[s],
                                atm_h0_ft, atm_dh_ft, atm_columns, fg2_x, fg2_p, fg2_y, DWORK[s], DAUX[s])

        phase = pwm_phase
        _step(n, A, fg_phase < analog_ticks, phase < analog_ticks, started == 0, h, phase, pwm_period, min_pulse,
              howe, bits, pipeline, fg_ticks / TICKS_PER_S, fg1_x, fg1_y, fg2_x, fg2_p, fg2_y, trim_alpha_deg,
              trim_de_deg, jet_table, fg_shared)
        started = 1
        tick += analog_ticks
        fg_phase += analog_ticks
        while fg_phase >= fg_ticks:
            fg_phase -= fg_ticks
        pwm_phase += analog_ticks
        while pwm_phase >= pwm_ticks:
            pwm_phase -= pwm_ticks
    # the runs still flying at T > TF
    for s in range(n):
        _record_end(s, END_TF, tick, LAST, T, run, end_reason, end_tick_out, end_row, end_track)
    return 0


# ------------------------------------------------------------------------------------------------
# From scenarios to results rows
# ------------------------------------------------------------------------------------------------

# instructor inputs an event at t = 0 may set before the fan takes the run over (they only set
# the machine's vectors); anything else (buttons, HOLD, later events) needs the executive
START_EVENT_KINDS = ("failure", "input", "control")


def hybrid_fan_key(scenario):
    """Runs with equal keys may fly in one fly_hybrid_fan call (it splits them further by the
    machine's exact tables); None for a run it cannot fly: not hybrid, or scripted events."""
    if scenario.model != "hybrid" or scenario.events:
        return None
    return ("hybrid", scenario.analog_ticks, scenario.frame_ticks, scenario.end_tick)


@dataclass
class PreparedRun:
    """A hybrid run at the start of OP: its machine (sim_core.machine.HybridMachine) and the
    scenario it came from."""

    scenario: object
    machine: object


def prepare_run(scenario) -> PreparedRun:
    """The run as run_batch starts it: IC, TYTI, OP, then its events at t = 0 (failures, inputs,
    control mode: START_EVENT_KINDS). ValueError for a run the fan cannot fly."""
    from sim_core.batch import apply_event
    from sim_core.executive import Executive

    if scenario.model != "hybrid":
        raise ValueError(f"{scenario.name}: the hybrid fan flies model = 'hybrid' runs (got {scenario.model!r})")
    for event in scenario.events:
        if event["t_s"] > 0.0 or event["kind"] not in START_EVENT_KINDS:
            raise ValueError(f"{scenario.name}: the hybrid fan takes only {', '.join(START_EVENT_KINDS)} "
                             f"events at t = 0 (event {event['index']}: {event['kind']} at {event['t_s']:g} s)")
    ex = Executive(scenario)
    ex.press("TYTI")
    ex.press("OP")
    for event in scenario.events:
        apply_event(ex, event)
    # the inputs queued for the boundary at t = 0 reach the machine there, as in run_batch; one
    # that must wait for a later boundary (a second value of one input) needs the executive
    ex.service_boundary()
    if ex._queue:
        raise ValueError(f"{scenario.name}: an input waits for a later frame boundary (two values of one input "
                         f"at t = 0): fly it in run_batch")
    return PreparedRun(scenario, ex.machine.m)


@dataclass
class HybridFanEnd:
    """One run's end as the batch runner would report it. ``row``: its last telemetry row (mode
    END, HOLD if non-finite); ``peaks``: {name: {"value", "t_s"}} over its telemetry rows, as
    sim_core.batch.peaks_of; ``downrange_sample_rad``: the downrange angle of the last row,
    unwrapped along the track; ``telemetry``: every K-th row, for the runs that asked."""

    row: np.ndarray
    end_reason: int
    end_time_s: float
    peaks: dict
    rise_after_first_pullout_ft: float
    propellant_used_slug: float
    downrange_sample_rad: float
    telemetry: np.ndarray | None = None

    @property
    def final_range_errors_nm(self) -> dict:
        return {name: float(self.row[C.CHANNEL_NAMES.index(name)])
                for name in ("rtg_nm", "crtg_nm", "dr_err_nm", "cr_err_nm")}


def _shared(m):
    """What the runs of one kernel call share, as (key bytes, arrays)."""
    st, veh = m.setup, m.vehicle
    arrays = (m.mc, np.array([st.atm_h0_ft, st.atm_dh_ft]), st.atm_columns, veh.fg1_x, veh.fg1_y, veh.fg2_x,
              veh.fg2_p, veh.fg2_y, m.sched, m.trim_alpha_deg, m.trim_de_deg, m.jet_moments, m.jet_flow,
              np.array([m.tick, m.started, st.profile_v_fps.shape[0], m.dos[D_NEXT_FRAME_TICK],
                        m.dos[D_NEXT_TELEMETRY_TICK]], dtype=float))
    return b"".join(np.ascontiguousarray(a).tobytes() + str(a.shape).encode() for a in arrays)


def _fly_group(runs, telemetry_every, telemetry_runs, end_tick):
    n = len(runs)
    if n > LANES:
        raise ValueError(f"a hybrid fan flies at most {LANES} runs (got {n})")
    ms = [r.machine for r in runs]
    m0 = ms[0]
    A = np.zeros(N_FLAT)
    if m0.ap.shape[0] != A_.N_AP:
        raise ValueError("hybrid fan: the machine's parameter vector is not of the fan's layout")
    if m0.trim_alpha_deg.shape != (POINTS_PER_CURVE,) or m0.trim_de_deg.shape != (POINTS_PER_CURVE,):
        raise ValueError(f"hybrid fan: the trim table has {POINTS_PER_CURVE} points (one per alpha breakpoint of "
                         f"Cm): fly this machine in run_batch")
    flat = A[:N_ROWS * LANES].reshape((N_ROWS, LANES))
    for name, attr in (("y", "y"), ("dy", "dy"), ("dy_prev", "dy_prev"), ("w", "w"), ("f", "f"),
                       ("f_pending", "f_pending"), ("inp", "inp"), ("ap", "ap"), ("dos", "dos"), ("out", "out")):
        row0 = _ROW0[name]
        for j, m in enumerate(ms):
            v = getattr(m, attr)
            flat[row0:row0 + v.shape[0], j] = v
    for j, m in enumerate(ms):
        flat[O_C:O_C + 9, j] = m.c.reshape(9)
    flat[:, n:] = flat[:, :1]  # the columns no run flies: copies of the first run's
    st0 = m0.setup
    X = np.ascontiguousarray(np.stack([m.setup.state for m in ms]))
    U = np.ascontiguousarray(np.stack([m.setup.inputs for m in ms]))
    P = np.ascontiguousarray(np.stack([m.setup.params for m in ms]))
    DWORK = np.ascontiguousarray(np.stack([m.dwork for m in ms]))
    DAUX = np.ascontiguousarray(np.stack([m.daux for m in ms]))
    ROWS = np.zeros((n, C.N_CHANNELS))
    LAST = np.zeros((n, C.N_CHANNELS))
    PROF = np.ascontiguousarray(np.stack([np.stack([m.setup.profile_v_fps, m.setup.profile_rtg_ft,
                                                    m.setup.profile_crtg_ft]) for m in ms]))
    T = np.zeros((N_TRACK, n))
    T[T_H_MIN] = np.nan
    p0, d0 = np.zeros((3, n)), np.zeros((3, n))
    for j, r in enumerate(runs):
        ic = r.scenario.initial
        p0[:, j], d0[:, j] = great_circle_basis(ic.latitude_deg, ic.longitude_deg, ic.heading_deg)
    run = np.arange(n)
    tel_slot = np.full(n, -1, dtype=np.int64)
    for k, j in enumerate(telemetry_runs):
        tel_slot[j] = k
    every = max(1, int(telemetry_every))
    max_rows = (end_tick // max(1, int(m0.mc[MC_TELEMETRY_TICKS]))) // every + 2 if telemetry_runs else 0
    tel_rows = np.zeros((len(telemetry_runs), max_rows, C.N_CHANNELS))
    tel_count = np.zeros(len(telemetry_runs), dtype=np.int64)
    end_reason = np.zeros(n, dtype=np.int64)
    end_ticks = np.zeros(n, dtype=np.int64)
    end_row = np.zeros((n, C.N_CHANNELS))
    end_track = np.zeros((n, N_TRACK))
    veh = m0.vehicle
    fly_fan_kernel(int(m0.tick), int(end_tick), m0.mc, A, X, U, P, DWORK, DAUX, ROWS, LAST, PROF,
                   T, p0, d0, run, st0.atm_h0_ft, st0.atm_dh_ft, st0.atm_columns, veh.fg1_x, veh.fg1_y, veh.fg2_x,
                   veh.fg2_p, veh.fg2_y, m0.sched, m0.trim_alpha_deg, m0.trim_de_deg, m0.jet_moments, m0.jet_flow,
                   end_reason, end_ticks, end_row, end_track, every, tel_slot, tel_rows, tel_count,
                   shared_breakpoints(veh.fg1_x, veh.fg2_x, veh.fg2_p))
    ends = []
    slots = {j: k for k, j in enumerate(telemetry_runs)}
    for j in range(n):
        tr = end_track[j]
        peaks = {name: {"value": float(tr[T_PEAK_VALUE + i]), "t_s": float(tr[T_PEAK_T_S + i])}
                 for i, name in enumerate(PEAK_NAMES)}
        rise = float(tr[T_H_MAX] - tr[T_H_MIN])
        tel = tel_rows[slots[j], :tel_count[slots[j]]].copy() if j in slots else None
        ends.append(HybridFanEnd(end_row[j].copy(), int(end_reason[j]), float(end_row[j, C.CH_T_S]), peaks, rise,
                                 float(tr[T_PROPELLANT0] - end_row[j, C.CH_PROPELLANT_SLUG]),
                                 float(tr[T_DOWNRANGE]), tel))
    return ends


def fly_hybrid_fan(runs, telemetry_every=0, telemetry_runs=()) -> list[HybridFanEnd]:
    """Fly hybrid runs in lockstep; one HybridFanEnd per run, in order.

    ``runs``: Scenarios (model = "hybrid", no events but failures, inputs and control at t = 0)
    or PreparedRuns (prepare_run(scenario), whose machine the caller may have changed before
    the flight: its inputs ``inp``, its control-law parameters ``ap``, its state). Runs that
    share the machine's schedule and tables (mc, atmosphere, vehicle, TRFCS schedule, profile
    length) fly in one fan; others in fans of their own. ``telemetry_every`` = K > 0 with
    ``telemetry_runs`` (indexes into runs) keeps every K-th telemetry row of those runs.

    Each run's end equals run_batch's for the same scenario to the bit on this build (its last
    row, end reason, peaks with their times: tests/test_hybrid_fan.py), whatever flies beside it."""
    prepared = [r if isinstance(r, PreparedRun) else prepare_run(r) for r in runs]
    wanted = set(int(j) for j in telemetry_runs) if telemetry_every else set()
    groups = {}
    for j, r in enumerate(prepared):
        groups.setdefault((_shared(r.machine), r.scenario.end_tick), []).append(j)
    ends = [None] * len(prepared)
    chunks = [members[k:k + LANES] for members in groups.values() for k in range(0, len(members), LANES)]
    for members in chunks:
        group = [prepared[j] for j in members]
        tel = [k for k, j in enumerate(members) if j in wanted]
        end_tick = group[0].scenario.end_tick + 1  # the frame at T = TF is flown, as in run_batch
        for j, end in zip(members, _fly_group(group, telemetry_every, tel, end_tick)):
            ends[j] = end
    return ends
