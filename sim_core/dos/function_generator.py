"""The DOS 350 digital function generator: 32 curves of 16 points, linear interpolation.

One-variable functions hold one curve; two-variable functions hold 7 curves, one per value of
the second variable, and interpolate linearly between the two neighbouring curves (seed 001,
"Function Generation"). Beyond the ends of a curve, or beyond the first or last curve, the
generator holds the end value, as a table-lookup unit with a bounded address does.
"""

import numpy as np

from sim_core.jit import exact_kernel, inline_kernel, kernel

POINTS_PER_CURVE = 16
CURVES_PER_TWO_VARIABLE_FUNCTION = 7
# the vehicle's curves by the names its file gives them: four one-variable functions of alpha,
# four two-variable functions of alpha and a second variable (dE for Cm, Mach for the others)
FG1_KEYS = ("cn_beta_per_rad", "cl_beta_per_rad", "cn_da_per_rad", "cl_da_per_rad")
FG2_KEYS = ("cm", "cl", "cd", "cy_beta_per_rad")
FG2_P_KEYS = ("delta_e_deg", "mach", "mach", "mach")


@kernel
def segment(x, xs):
    """Index i of the segment xs[i]..xs[i+1] holding x, and the fraction along it (clamped)."""
    n = xs.shape[0]
    if x <= xs[0]:
        return 0, 0.0
    if x >= xs[n - 1]:
        return n - 2, 1.0
    # 16 points: a linear scan is as fast as a bisection and has no branches to mispredict.
    i = 0
    while x >= xs[i + 1]:
        i += 1
    return i, (x - xs[i]) / (xs[i + 1] - xs[i])


@kernel
def lerp(y0, y1, f):
    # exact at both stored points and wherever y0 == y1 (a flat curve stays flat to the bit)
    if f == 1.0:
        return y1
    return y0 + f * (y1 - y0)


@kernel
def fg1(x, xs, ys):
    """One-variable function y(x) from one 16-point curve."""
    i, f = segment(x, xs)
    return lerp(ys[i], ys[i + 1], f)


@kernel
def fg2(x, p, xs, ps, curves):
    """Two-variable function y(x, p): curves[k] is y(xs) at p = ps[k]."""
    i, f = segment(x, xs)
    k, g = segment(p, ps)
    y_lo = lerp(curves[k, i], curves[k, i + 1], f)
    y_hi = lerp(curves[k + 1, i], curves[k + 1, i + 1], f)
    return lerp(y_lo, y_hi, g)


@inline_kernel
def _segment_index_fixed(x, xs):
    """segment's index i, counted over a fixed number of points (a curve of at most
    POINTS_PER_CURVE points), every branch a select."""
    last = xs.shape[0] - 1
    i = 0
    for k in range(1, POINTS_PER_CURVE - 1):
        xk = xs[min(k, last)]  # loaded unconditionally: a load under a branch stops LLVM vectorizing
        i += 1 if (k < last) & (x >= xk) else 0
    return i


@inline_kernel
def segment_fixed(x, xs):
    """segment(x, xs) for a curve of at most POINTS_PER_CURVE points, to the bit, without a data-
    dependent loop or branch: the index counted over a fixed number of points, every branch a
    select, so a loop over many runs that looks a curve up still becomes SIMD code
    (sim_core.hybrid_fan). Beyond the last point the index stays, as min() keeps the load in
    bounds."""
    last = xs.shape[0] - 1
    i = _segment_index_fixed(x, xs)
    f = (x - xs[i]) / (xs[i + 1] - xs[i])
    f = 0.0 if x <= xs[0] else f
    f = 1.0 if x >= xs[last] else f
    return i, f


@inline_kernel
def points_of(a):
    """A curve's POINTS_PER_CURVE values as a tuple (a has that many)."""
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13], a[14], a[15])


@inline_kernel
def curves_of(a):
    """A two-variable function's CURVES_PER_TWO_VARIABLE_FUNCTION values of its second variable
    as a tuple (a has that many)."""
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6])


@exact_kernel
def _step_up(x, k, pk, pk1, qk, qk1, i, x0, x1, y0, y1):
    # compares and selects only; an exact kernel, not an inline one: numba inlining it at each of
    # its 76 call sites in the hybrid fan's passes, the segments and trim passes compiled in 72 and
    # 27 s instead of 3.0 and 1.6 s (LLVM inlines the call, and still vectorizes the loop)
    up = x >= pk
    return (k if up else i), (pk if up else x0), (pk1 if up else x1), (qk if up else y0), (qk1 if up else y1)


@inline_kernel
def _segment_end(x, first, last, x0, x1):
    f = (x - x0) / (x1 - x0)
    f = 0.0 if x <= first else f
    return 1.0 if x >= last else f


# segment_select and fg1_fixed for the curves as tuples (points_of, curves_of), written out point by
# point: every point a constant of the loop over the runs, held in a register (an array's points
# are loads that the loop's stores might change; a tuple indexed in a loop is a switch)
@inline_kernel
def segment_points(x, p):
    """segment(x, xs) to the bit for p = points_of(xs): (i as a float, f)."""
    i, x0, x1, y0, y1 = 0.0, p[0], p[1], 0.0, 0.0
    i, x0, x1, y0, y1 = _step_up(x, 1.0, p[1], p[2], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 2.0, p[2], p[3], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 3.0, p[3], p[4], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 4.0, p[4], p[5], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 5.0, p[5], p[6], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 6.0, p[6], p[7], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 7.0, p[7], p[8], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 8.0, p[8], p[9], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 9.0, p[9], p[10], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 10.0, p[10], p[11], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 11.0, p[11], p[12], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 12.0, p[12], p[13], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 13.0, p[13], p[14], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 14.0, p[14], p[15], 0.0, 0.0, i, x0, x1, y0, y1)
    return i, _segment_end(x, p[0], p[15], x0, x1)


@inline_kernel
def segment_curves(x, p):
    """segment(x, ps) to the bit for p = curves_of(ps): (i as a float, f)."""
    i, x0, x1, y0, y1 = 0.0, p[0], p[1], 0.0, 0.0
    i, x0, x1, y0, y1 = _step_up(x, 1.0, p[1], p[2], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 2.0, p[2], p[3], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 3.0, p[3], p[4], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 4.0, p[4], p[5], 0.0, 0.0, i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 5.0, p[5], p[6], 0.0, 0.0, i, x0, x1, y0, y1)
    return i, _segment_end(x, p[0], p[6], x0, x1)


@inline_kernel
def fg1_points(x, p, q):
    """fg1(x, xs, ys) to the bit (fg1_fixed's arithmetic) for p, q = points_of(xs), points_of(ys)."""
    i, x0, x1, y0, y1 = 0.0, p[0], p[1], q[0], q[1]
    i, x0, x1, y0, y1 = _step_up(x, 1.0, p[1], p[2], q[1], q[2], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 2.0, p[2], p[3], q[2], q[3], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 3.0, p[3], p[4], q[3], q[4], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 4.0, p[4], p[5], q[4], q[5], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 5.0, p[5], p[6], q[5], q[6], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 6.0, p[6], p[7], q[6], q[7], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 7.0, p[7], p[8], q[7], q[8], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 8.0, p[8], p[9], q[8], q[9], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 9.0, p[9], p[10], q[9], q[10], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 10.0, p[10], p[11], q[10], q[11], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 11.0, p[11], p[12], q[11], q[12], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 12.0, p[12], p[13], q[12], q[13], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 13.0, p[13], p[14], q[13], q[14], i, x0, x1, y0, y1)
    i, x0, x1, y0, y1 = _step_up(x, 14.0, p[14], p[15], q[14], q[15], i, x0, x1, y0, y1)
    f = _segment_end(x, p[0], p[15], x0, x1)
    y = y0 + f * (y1 - y0)
    return y1 if f == 1.0 else y


@inline_kernel
def fg1_fixed(x, xs, ys):
    """fg1 through segment_fixed's index: the same value to the bit, for a curve of up to 16
    points. The segment's ends are picked from the points by selects, not loaded at the computed
    index: a load at a computed index is one whose bounds LLVM cannot check against the stores
    of a loop over many runs, which it then does not vectorize."""
    last = xs.shape[0] - 1
    i = _segment_index_fixed(x, xs)
    x0 = x1 = y0 = y1 = 0.0
    for k in range(POINTS_PER_CURVE - 1):
        j = min(k, last - 1)
        here = k == i
        x0 = xs[j] if here else x0
        x1 = xs[j + 1] if here else x1
        y0 = ys[j] if here else y0
        y1 = ys[j + 1] if here else y1
    f = (x - x0) / (x1 - x0)
    f = 0.0 if x <= xs[0] else f
    f = 1.0 if x >= xs[last] else f
    y = y0 + f * (y1 - y0)
    return y1 if f == 1.0 else y


@inline_kernel
def segment_select(x, xs):
    """segment(x, xs) to the bit, the index as a float: (i, f) for a curve of at most
    POINTS_PER_CURVE points with every branch a select and no load at a computed index (the
    segment's ends picked by selects, as fg1_fixed's), so that a loop over many runs computing it
    is SIMD code (the hybrid fan's function-generator pass). The points are increasing, so the
    last k with x >= xs[k] is the segment."""
    last = xs.shape[0] - 1
    i = 0.0
    x0 = xs[0]
    x1 = xs[1]
    for k in range(1, POINTS_PER_CURVE - 1):
        j = min(k, last - 1)
        up = (k < last) & (x >= xs[min(k, last)])
        i = float(k) if up else i
        x0 = xs[j] if up else x0
        x1 = xs[j + 1] if up else x1
    f = (x - x0) / (x1 - x0)
    f = 0.0 if x <= xs[0] else f
    f = 1.0 if x >= xs[last] else f
    return i, f


def check_curve_breakpoints(name, xs):
    """Raise ValueError unless xs is a strictly increasing curve of the generator's length."""
    xs = np.asarray(xs, dtype=np.float64)
    if xs.ndim != 1 or xs.shape[0] < 2 or xs.shape[0] > POINTS_PER_CURVE:
        raise ValueError(f"{name}: a curve has 2 to {POINTS_PER_CURVE} points, got shape {xs.shape}")
    if not np.all(np.isfinite(xs)) or np.any(np.diff(xs) <= 0.0):
        raise ValueError(f"{name}: breakpoints must be finite and strictly increasing")
    return xs
