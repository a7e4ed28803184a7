"""Elementary functions in plain arithmetic, so that a loop calling them can become SIMD code.

LLVM vectorizes a loop only if every operation in it has a vector form. sqrt and division do;
libm's sin, cos, atan2, asin, exp, log and pow do not (numba would need Intel's SVML, which this llvmlite
build lacks). These versions are written with multiplies, adds, floor and bit moves, each
within about 2 ulp of libm over the ranges the flight kernels use (tests/test_vecmath.py
measures it). They are for the loops over many runs (sim_core.digital.fan, sim_core.hybrid_fan) and for
the analog step those loops share with the one-run machine (sim_core.analog.attitude: vatan2,
vasin, vsincos), which must do the same arithmetic as the fan; the other scalar kernels keep libm.
Their polynomials are Horner steps through ``fma`` (one rounding, the hardware's fused
multiply-add): the analog step is compiled without fastmath's "contract" so that the fan and the
one-run machine round alike, and the written-out fusions give its speed back (benchmarks/README.md).
"""

import math

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from sim_core.jit import inline_kernel


@intrinsic
def _f64_as_i64(typingctx, x):
    """The bits of a float64 as an int64 (an LLVM bitcast: no conversion, no memory)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))
    return types.int64(types.float64), codegen


@intrinsic
def _i64_as_f64(typingctx, i):
    """The float64 whose bits are the int64 given."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))
    return types.float64(types.int64), codegen


@intrinsic
def fma(typingctx, a, b, c):
    """a * b + c rounded once (llvm.fma: the hardware's fused multiply-add), the same bits in a
    scalar loop and a SIMD lane whatever the fastmath flags: where LLVM's own fusing ("contract")
    depends on the shape of the code around it."""
    if not all(isinstance(x, types.Float) for x in (a, b, c)):
        return None

    def codegen(context, builder, signature, args):
        args = [context.cast(builder, v, t, types.float64) for v, t in zip(args, signature.args)]
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d, d]), "llvm.fma.f64")
        return builder.call(fn, args)
    return types.float64(a, b, c), codegen


_LN2_HI = 6.93147180369123816490e-01  # ln 2 split so that k * _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.90821492927058770002e-10
_LOG2_E = 1.4426950408889634
_SQRT2 = 1.4142135623730951


@inline_kernel
def vexp(y):
    """e^y for y in [-708, 709] (clamped there: no overflow to inf, no denormals)."""
    y = min(max(y, -708.0), 709.0)
    k = math.floor(y * _LOG2_E + 0.5)
    r = (y - k * _LN2_HI) - k * _LN2_LO  # |r| <= ln(2)/2
    # Taylor to r^13: the first term left out is below 2e-17 relative
    p = 1.0 + r * (1.0 + r * (1.0 / 2.0 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (
        1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0 + r * (1.0 / 362880.0 + r * (
            1.0 / 3628800.0 + r * (1.0 / 39916800.0 + r * (1.0 / 479001600.0 + r * (1.0 / 6227020800.0)))))))))))))
    return p * _i64_as_f64((int(k) + 1023) << 52)


@inline_kernel
def vlog(x):
    """ln x for a positive normal x (what a density or a speed is); no check for 0, inf, NaN."""
    bits = _f64_as_i64(x)
    e = ((bits >> 52) & 0x7FF) - 1023
    m = _i64_as_f64((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)  # x = m 2^e, m in [1, 2)
    if m > _SQRT2:  # m in [sqrt(1/2), sqrt(2)): |z| below 0.172
        m *= 0.5
        e += 1
    z = (m - 1.0) / (m + 1.0)
    z2 = z * z
    # ln m = 2 atanh z, its series to z^25 (the next term is below 3e-21)
    s = 1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (1.0 / 9.0 + z2 * (1.0 / 11.0 + z2 * (
        1.0 / 13.0 + z2 * (1.0 / 15.0 + z2 * (1.0 / 17.0 + z2 * (1.0 / 19.0 + z2 * (1.0 / 21.0 + z2 * (
            1.0 / 23.0 + z2 * (1.0 / 25.0))))))))))))
    return 2.0 * z * s + e * _LN2_HI + e * _LN2_LO


_PIO2_1 = 1.57079632673412561417e+00  # pi/2 in three parts (fdlibm's): k * part exact for |k| < 2^20
_PIO2_2 = 6.07710050650619224932e-11
_PIO2_3 = 2.02226624879595063154e-21
_TWO_OVER_PI = 0.6366197723675814



@inline_kernel
def vsincos(x):
    """(sin x, cos x) for |x| below 1e5 rad (Cody-Waite reduction to |r| <= pi/4)."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    r2 = r * r
    # Taylor to r^17 and r^18: the first terms left out are below 1e-17 at |r| = pi/4
    p = 1.0 / 355687428096000.0
    p = fma(p, r2, -1.0 / 1307674368000.0)
    p = fma(p, r2, 1.0 / 6227020800.0)
    p = fma(p, r2, -1.0 / 39916800.0)
    p = fma(p, r2, 1.0 / 362880.0)
    p = fma(p, r2, -1.0 / 5040.0)
    p = fma(p, r2, 1.0 / 120.0)
    p = fma(p, r2, -1.0 / 6.0)
    p = fma(p, r2, 1.0)
    s = r * p
    p = -1.0 / 6402373705728000.0
    p = fma(p, r2, 1.0 / 20922789888000.0)
    p = fma(p, r2, -1.0 / 87178291200.0)
    p = fma(p, r2, 1.0 / 479001600.0)
    p = fma(p, r2, -1.0 / 3628800.0)
    p = fma(p, r2, 1.0 / 40320.0)
    p = fma(p, r2, -1.0 / 720.0)
    p = fma(p, r2, 1.0 / 24.0)
    p = fma(p, r2, -0.5)
    p = fma(p, r2, 1.0)
    c = p
    # the quadrant k mod 4, kept in floating point: integer selects stopped LLVM vectorizing
    q = k - 4.0 * math.floor(k * 0.25)
    odd = q == 1.0 or q == 3.0
    sin_x = c if odd else s
    cos_x = s if odd else c
    if q >= 2.0:
        sin_x = -sin_x
    if q == 1.0 or q == 2.0:
        cos_x = -cos_x
    return sin_x, cos_x


# Cephes' atan on [0, 0.66] (a rational function, 1e-16 relative) and its two reductions
_ATAN_P = (-8.750608600031904122785e-01, -1.615753718733365076637e+01, -7.500855792314704667340e+01,
           -1.228866684490136173410e+02, -6.485021904942025371773e+01)
_ATAN_Q = (2.485846490142306297962e+01, 1.650270098316988542046e+02, 4.328810604912902668951e+02,
           4.853903996359136964868e+02, 1.945506571482613964425e+02)
_PIO4 = 0.7853981633974483
_PIO2 = 1.5707963267948966
_PI = 3.141592653589793
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - _PIO2


@inline_kernel
def vatan2(y, x):
    """atan2(y, x) in (-pi, pi], NaN in NaN out; the sign of a zero is not kept (atan2(-0, -1)
    is pi, not -pi), as jit's "nsz" allows anyway. Every branch is a select."""
    ax, ay = abs(x), abs(y)
    big = ax if ax > ay else ay
    small = ay if ax > ay else ax
    t = small / big if big > 0.0 else 0.0  # in [0, 1]
    # Cephes' reduction for t above 0.66: atan t = pi/4 + atan((t - 1) / (t + 1))
    reduce = t > 0.66
    z = (t - 1.0) / (t + 1.0) if reduce else t
    z2 = z * z
    p = fma(fma(fma(fma(_ATAN_P[0], z2, _ATAN_P[1]), z2, _ATAN_P[2]), z2, _ATAN_P[3]), z2, _ATAN_P[4])
    q = fma(fma(fma(fma(z2 + _ATAN_Q[0], z2, _ATAN_Q[1]), z2, _ATAN_Q[2]), z2, _ATAN_Q[3]), z2, _ATAN_Q[4])
    a = z + z * (z2 * p / q)
    a = (_PIO4 + (a + 0.5 * _MOREBITS)) if reduce else a  # atan t in [0, pi/4]
    a = ((_PIO2 - a) + _MOREBITS) if ay > ax else a
    a = (_PI - a) if x < 0.0 else a
    a = -a if y < 0.0 else a
    return a if (x == x and y == y) else x + y


@inline_kernel
def vasin(x):
    """asin x for x in [-1, 1] (the caller clamps), as vatan2(x, sqrt((1 - x)(1 + x)))."""
    return vatan2(x, math.sqrt((1.0 - x) * (1.0 + x)))
