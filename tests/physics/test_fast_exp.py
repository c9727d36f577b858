"""fields.fast_exp, the branch-free exp of the grid field's viscosity, against libm's exp and the
exact value (long double): within EXACT_ULP of exp(x) and LIBM_ULP of libm over a dense sample,
the special values and the overflow / underflow ends (subnormal results within one subnormal step)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.physics.fields import fast_exp
from viscogym.physics.jit import kernel

EXACT_ULP = 0.95
"""Largest error of fast_exp from the exact exp(x), in units of the last place (measured 0.91)."""
LIBM_ULP = 1
"""Largest difference of fast_exp from libm's exp, in units of the last place."""
DENSE = 300_001
"""Points of the evenly spaced sample of [-50, 50] (and as many random ones)."""
SMALLEST_NORMAL = np.finfo(np.float64).smallest_normal
SUBNORMAL_STEP = np.finfo(np.float64).smallest_subnormal


@kernel
def _fast(x, out):
    for i in range(x.shape[0]):
        out[i] = fast_exp(x[i])


@kernel
def _libm(x, out):
    for i in range(x.shape[0]):
        out[i] = math.exp(x[i])


def both(x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    a, b = np.empty_like(x), np.empty_like(x)
    _fast(x, a)
    _libm(x, b)
    return a, b


def ulps_apart(a, b):
    """|a - b| in units of the last place, for positive finite float64 a, b (their bit patterns)."""
    return np.abs(a.view(np.int64) - b.view(np.int64))


def sample(lo, hi, n=DENSE):
    return np.concatenate([np.linspace(lo, hi, n), np.random.default_rng(11).uniform(lo, hi, n)])


@pytest.mark.parametrize("lo, hi", [(-50.0, 50.0), (-0.35, 0.35), (-708.0, 709.7)])
def test_within_one_ulp_of_libm(lo, hi):
    x = sample(lo, hi)
    a, b = both(x)
    assert ulps_apart(a, b).max() <= LIBM_ULP


@pytest.mark.skipif(np.finfo(np.longdouble).nmant < 63, reason="needs an 80-bit long double for the exact value")
@pytest.mark.parametrize("lo, hi", [(-50.0, 50.0), (-708.0, 709.7)])
def test_within_exact_ulp_bound(lo, hi):
    x = sample(lo, hi)
    a, _ = both(x)
    exact = np.exp(x.astype(np.longdouble))
    ulp = np.spacing(exact.astype(np.float64)).astype(np.longdouble)
    err = np.abs((a.astype(np.longdouble) - exact) / ulp)
    assert float(err.max()) <= EXACT_ULP


def test_special_values():
    x = np.array([0.0, -0.0, np.inf, -np.inf, 1e300, -1e300, 710.0, -746.0, 1e-300, -1e-300, 1.0])
    a, b = both(x)
    assert list(a[:8]) == [1.0, 1.0, np.inf, 0.0, np.inf, 0.0, np.inf, 0.0]
    assert a[8] == 1.0 and a[9] == 1.0
    assert ulps_apart(a[10:], b[10:]).max() <= LIBM_ULP
    nan = np.array([np.nan, -np.nan])
    assert np.isnan(both(nan)[0]).all()   # NaN propagates (the kernels detect divergence from it)


def test_overflow_and_underflow_ends():
    x = sample(709.0, 709.78, 100_001)   # the largest finite results, exp(709.78) < DBL_MAX
    a, b = both(x)
    assert np.isfinite(a).all() and ulps_apart(a, b).max() <= LIBM_ULP
    x = sample(-745.2, -708.4, 100_001)  # subnormal results: one rounding, at most one step from libm
    a, b = both(x)
    assert (b < SMALLEST_NORMAL).any()
    assert np.abs(a - b).max() <= SUBNORMAL_STEP
    a, b = both(np.array([709.79, 800.0, -745.2, -800.0]))
    assert list(a) == list(b) == [np.inf, np.inf, 0.0, 0.0]
