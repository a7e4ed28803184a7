"""The DOS 350 digital function generator: 32 curves of 16 points, linear interpolation.

One-variable functions hold one curve; two-variable functions hold 7 curves, one per value of
the second variable, and interpolate linearly between the two neighbouring curves (seed 001,
"Function Generation"). Beyond the ends of a curve, or beyond the first or last curve, the
generator holds the end value, as a table-lookup unit with a bounded address does.
"""

import numpy as np

from sim_core.jit import inline_kernel, kernel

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
