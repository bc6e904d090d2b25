"""The vectorised atan2 of _fastmath against libm (``np.arctan2``) and against the exact value.

The bounds are the ones the module docstring states (measured on 1e7 pairs by ``python -m
benchmarks.accuracy.fastmath``); here a few hundred thousand pairs of every kind, the grid of special
values and the identities atan2 must keep exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensorframes.kernels import fastmath as _fastmath

DTYPES = [np.float64, np.float32]
SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 1e-310, -1e-300, 1e-30, 1.0, -1.0, 3.0, -1e30, 1e300, -1.7e308,
           np.inf, -np.inf, np.nan]


def ulps(got, ref):
    """|got - ref| in units of the spacing of ref in got's dtype; 0 where they are equal or both NaN."""
    r = ref.astype(got.dtype)
    spacing = np.spacing(np.abs(r)).astype(np.longdouble)
    diff = np.abs(got.astype(np.longdouble) - ref.astype(np.longdouble))
    same = (got == r) | (np.isnan(got) & np.isnan(r))
    return np.where(same, 0.0, diff / np.where(spacing > 0, spacing, 1.0)).astype(np.float64)


def random_pairs(n, dtype, seed):
    """Pairs of every magnitude and sign, near the octant boundary |y| = |x|, and near the axes."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n) * np.exp(rng.uniform(-40, 40, n))
    kinds = [rng.normal(size=n) * np.exp(rng.uniform(-40, 40, n)),
             x * rng.choice([-1, 1], n) * (1 + 1e-7 * rng.normal(size=n)),
             x * rng.uniform(-1, 1, n), x * 1e-12 * rng.normal(size=n)]
    y = np.concatenate(kinds)
    x = np.tile(x, 4)
    swap = rng.random(4 * n) < 0.5
    y, x = np.where(swap, x, y), np.where(swap, y, x)
    return y.astype(dtype), x.astype(dtype)


@pytest.mark.parametrize("dtype, bound", [(np.float64, 2.0), (np.float32, 3.0)], ids=["float64", "float32"])
def test_within_2_ulp_of_libm_3_in_float32(dtype, bound):
    """float32: libm's own atan2f is up to 1.5 ulp from the exact value, ours 2.5 the other way."""
    y, x = random_pairs(50_000, dtype, seed=1)
    got = _fastmath.atan2(y, x)
    assert got.dtype == dtype
    assert ulps(got, np.arctan2(y, x)).max() <= bound
    in_degrees = _fastmath.atan2(y, x, degrees=True)
    assert ulps(in_degrees, np.degrees(np.arctan2(y.astype(np.float64), x.astype(np.float64)))).max() <= 3.0


@pytest.mark.skipif(np.finfo(np.longdouble).nmant <= 52, reason="no extended precision to compute the exact value")
@pytest.mark.parametrize("dtype", DTYPES, ids=["float64", "float32"])
def test_within_2_5_ulp_of_the_exact_value(dtype):
    y, x = random_pairs(50_000, dtype, seed=2)
    exact = np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble))
    assert ulps(_fastmath.atan2(y, x), exact).max() <= 2.5


@pytest.mark.parametrize("dtype", DTYPES, ids=["float64", "float32"])
def test_special_values_are_libms_bit_for_bit(dtype):
    with np.errstate(over="ignore"):
        grid = np.array(SPECIAL).astype(dtype)
    y, x = (v.ravel() for v in np.meshgrid(grid, grid))
    got, want = _fastmath.atan2(y, x), np.arctan2(y, x)
    special = (y == 0) | (x == 0) | ~np.isfinite(y) | ~np.isfinite(x)
    assert np.array_equal(got[special], want[special], equal_nan=True)
    assert np.array_equal(np.signbit(got[special]), np.signbit(want[special]))  # ±0 and ±pi kept apart
    assert ulps(got[~special], want[~special]).max() <= 2.0


def test_exact_identities():
    y, x = random_pairs(20_000, np.float64, seed=3)
    a = _fastmath.atan2(y, x)
    # odd in y, exactly (the sign is applied to the magnitude, never through a subtraction)
    np.testing.assert_array_equal(_fastmath.atan2(-y, x), -a)
    # the octant symmetry and the half-turn, to rounding
    first = (x > 0) & (y > 0)
    np.testing.assert_allclose(a[first] + _fastmath.atan2(x[first], y[first]), np.pi / 2, rtol=0, atol=4e-16)
    np.testing.assert_allclose(np.abs(_fastmath.atan2(y, -x)), np.pi - np.abs(a), rtol=0, atol=5e-16)
    # a scale does not change the angle
    np.testing.assert_array_equal(_fastmath.atan2(4 * y, 4 * x), a)


def test_a_few_values_by_hand():
    # independent of libm: atan2 of (1, sqrt 3) is 30 degrees, of (-1, -1) -135, of (1e-10, -1) 180 - 1e-10 rad
    got = _fastmath.atan2(np.array([1.0, -1.0, 1e-10, 2.0]), np.array([math.sqrt(3.0), -1.0, -1.0, 0.0]), degrees=True)
    np.testing.assert_allclose(got, [30.0, -135.0, 180.0 - 1e-10 * 180.0 / math.pi, 90.0], rtol=0, atol=3e-14)


def test_scratch_rows_and_shapes():
    # atan2 broadcasts like np.arctan2 and works for empty and block-crossing inputs
    assert _fastmath.atan2(np.ones((2, 1)), np.ones(3)).shape == (2, 3)
    assert _fastmath.atan2(np.empty(0), np.empty(0)).shape == (0,)
    y, x = random_pairs(10_000, np.float64, seed=4)  # 40,000 pairs: three blocks
    np.testing.assert_array_equal(_fastmath.atan2(y, x)[::7], _fastmath.atan2(y[::7], x[::7]))
