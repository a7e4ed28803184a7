"""sim_core.vecmath's arithmetic exp, log and sincos against numpy's (libm-accurate) ones.

Bounds in ulp of the reference: a Taylor series truncated where the next term is below 1e-16
relative, evaluated by Horner's rule in double, is within about 2 ulp; a wrong coefficient or a
wrong quadrant is off by far more (1e-3 and up). The ranges are those the flight kernels pass
(densities 1e-20..1 slug/ft^3, speeds, latitudes) and beyond.
"""

import numpy as np
import pytest

from sim_core.jit import kernel
from sim_core.vecmath import vasin, vatan2, vexp, vlog, vsincos


@kernel
def _exp_all(x, out):
    for i in range(x.shape[0]):
        out[i] = vexp(x[i])


@kernel
def _log_all(x, out):
    for i in range(x.shape[0]):
        out[i] = vlog(x[i])


@kernel
def _sincos_all(x, sin_out, cos_out):
    for i in range(x.shape[0]):
        sin_out[i], cos_out[i] = vsincos(x[i])


def _ulp_error(got, ref):
    return np.max(np.abs(got - ref) / np.spacing(np.abs(ref)))


def test_exp_within_2_ulp_over_the_whole_double_range():
    x = np.concatenate([np.linspace(-708.0, 709.0, 400_001), np.linspace(-1e-3, 1e-3, 1001)])
    out = np.empty_like(x)
    _exp_all(x, out)
    assert _ulp_error(out, np.exp(x)) <= 2.0


def test_exp_clamps_instead_of_overflowing():
    out = np.empty(2)
    _exp_all(np.array([-1e4, 1e4]), out)
    assert np.all(np.isfinite(out)) and out[0] > 0.0


def test_log_within_2_ulp_from_1e_300_to_1e_300():
    x = np.geomspace(1e-300, 1e300, 400_001)
    x = x[np.abs(np.log(x)) > 1e-3]  # near 1 the ulp of ln x shrinks to nothing: judged apart
    out = np.empty_like(x)
    _log_all(x, out)
    assert _ulp_error(out, np.log(x)) <= 2.0


def test_log_near_one_is_accurate_to_the_ulp_of_one():
    x = np.linspace(0.999, 1.001, 20_001)
    out = np.empty_like(x)
    _log_all(x, out)
    assert np.max(np.abs(out - np.log(x))) <= 2.0 * np.spacing(1.0)


@pytest.mark.parametrize("span", [np.pi / 2, 10.0, 1000.0])
def test_sincos_within_2_ulp_of_one_in_every_quadrant(span):
    x = np.linspace(-span, span, 400_001)
    s, c = np.empty_like(x), np.empty_like(x)
    _sincos_all(x, s, c)
    # absolute, on the scale of the function's range: near a zero the relative error of any
    # argument reduction grows without meaning
    assert np.max(np.abs(s - np.sin(x))) <= 2.0 * np.spacing(1.0)
    assert np.max(np.abs(c - np.cos(x))) <= 2.0 * np.spacing(1.0)
    away = np.abs(np.sin(x)) > 0.1
    assert _ulp_error(s[away], np.sin(x)[away]) <= 2.0


@kernel
def _atan2_all(y, x, out):
    for i in range(x.shape[0]):
        out[i] = vatan2(y[i], x[i])


@kernel
def _asin_all(x, out):
    for i in range(x.shape[0]):
        out[i] = vasin(x[i])


def test_atan2_within_2_ulp_in_every_quadrant_and_over_16_decades():
    """The analog attitude's alpha and mu (sim_core.analog.attitude): any ratio y/x, any signs."""
    rng = np.random.default_rng(7)
    n = 200_000
    y = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8, n)
    x = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8, n)
    out = np.empty(n)
    _atan2_all(y, x, out)
    assert _ulp_error(out, np.arctan2(y, x)) <= 2.0


def test_atan2_on_the_axes_and_nan():
    y = np.array([0.0, 0.0, 1.0, -1.0, 0.0, 1.0, np.nan, 1.0])
    x = np.array([1.0, -1.0, 0.0, 0.0, 0.0, np.inf, 1.0, np.nan])
    out = np.empty(y.shape[0])
    _atan2_all(y, x, out)
    assert np.array_equal(out[:6], np.arctan2(y[:6], x[:6]))
    assert np.isnan(out[6]) and np.isnan(out[7])  # a fault stays visible downstream


def test_asin_within_2_ulp_on_the_whole_domain():
    """beta (sim_core.analog.attitude), from the clamped sideslip sine."""
    rng = np.random.default_rng(8)
    x = np.concatenate([np.linspace(-1.0, 1.0, 200_001), rng.uniform(-1e-6, 1e-6, 10_000)])
    x = x[x != 0.0]
    out = np.empty_like(x)
    _asin_all(x, out)
    assert _ulp_error(out, np.arcsin(x)) <= 2.0
