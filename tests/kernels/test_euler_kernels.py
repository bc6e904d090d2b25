"""The block kernels of euler.py against their per-sample references (plain ``math``, one sample).

``matrix_one`` and ``angles_one`` are short transcriptions of the formulas; the kernels compute the
same formulas in place over blocks of samples, with tricks (tan half-angle sines, reflections,
in-place wrapping). Batches longer than one block, with gimbal-lock and non-finite rows, must give
the reference's numbers sample by sample.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import random_rotations

import sensorframes as sf
from sensorframes._arrays import BLOCK
from sensorframes.kernels import euler as kernels
from sensorframes.kernels import fastmath as _fastmath

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8, sf.Frame("nwu", axes="NWU", accelerometer="acceleration")]
IDS = [f.name for f in FRAMES]


def _angle_diff(a, b):
    """Smallest difference of two angles in degrees (360 apart is 0)."""
    d = np.mod(np.asarray(a) - np.asarray(b) + 180.0, 360.0) - 180.0
    return np.abs(np.where(np.isnan(a) & np.isnan(b), 0.0, d))


def _locked_and_edge_rows(frame, n):
    """Matrices at gimbal lock (middle angle ±90) and with the outer angle just below ±90 or ±180."""
    rng = np.random.default_rng(7)
    yaw = rng.uniform(0, 360, n)
    outer = rng.choice([0.0, 30.0, -150.0, 89.99999999, -89.99999999, 179.9999999], n)
    middle = rng.choice([90.0, -90.0, 89.9999999, 0.0], n)
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    return frame.matrix(roll, pitch, yaw)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_matrix_block_equals_matrix_one(frame):
    rng = np.random.default_rng(1)
    n = BLOCK + 77
    roll, pitch, yaw = rng.uniform(-400, 400, (3, n))
    roll[5], pitch[9], yaw[BLOCK + 3] = np.nan, np.inf, -np.inf
    got = frame.matrix(roll, pitch, yaw)
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    s = frame.rotation * math.pi / 180.0
    for k in range(n):
        if not all(math.isfinite(v) for v in (roll[k], pitch[k], yaw[k])):
            assert np.isnan(got[k]).all()
            continue
        want = kernels.matrix_one(frame, outer[k] * s, middle[k] * s, yaw[k] * s)
        np.testing.assert_allclose(got[k], want, rtol=0, atol=2e-15)


@pytest.fixture
def small_blocks(monkeypatch):
    """Matrix -> angles in blocks of ``BLOCK`` samples (not 16384), so that a short batch crosses blocks."""
    monkeypatch.setattr(_fastmath, "BLOCK", BLOCK)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_natural_block_equals_angles_one(frame, small_blocks):
    R = np.concatenate([random_rotations(BLOCK + 40, seed=3), _locked_and_edge_rows(frame, 300)])
    R[17, 1, 2] = np.nan
    got = frame.angles(R)  # two or more matrices: the block kernel
    assert np.isnan(np.stack(got)[:, 17]).all()
    for k in range(R.shape[0]):
        want = kernels.angles_one(frame, R[k])
        for name, g, w in zip(got._fields, got, want):
            assert _angle_diff(g[k], w) <= 1e-9, (k, name, g[k], w)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_quaternion_elements_equal_angles_one_of_the_matrix(frame, small_blocks):
    rng = np.random.default_rng(4)
    q = rng.normal(size=(BLOCK + 10, 4)) * rng.choice([1.0, 1e-200, 1e200], (BLOCK + 10, 1))
    q[3] = 0.0
    got = frame.angles_from_quaternion(q)
    assert np.isnan(np.stack(got)[:, 3]).all()
    R = sf.matrix_from_quaternion(q)
    for k in range(0, q.shape[0], 7):
        if k == 3:
            continue
        want = kernels.angles_one(frame, R[k])
        for name, g, w in zip(got._fields, got, want):
            assert _angle_diff(g[k], w) <= 1e-9, (k, name, g[k], w)


def test_angles_one_is_the_ranges_and_compass_rule():
    # Windows 8 (restricted outer roll, compass 360 - yaw): a pure yaw of 30 is compass 330
    assert kernels.angles_one(sf.WIN8, sf.WIN8.matrix(0.0, 0.0, 30.0)) == pytest.approx((0.0, 0.0, 30.0, 330.0, 0.0))
    assert all(math.isnan(v) for v in kernels.angles_one(sf.NED, np.full((3, 3), np.nan)))


def _degenerate_rows(huge: bool = True):
    """Finite matrices where an atan2 meets (0, 0): exact gimbal lock with integer entries, a zero
    column, zero rows, the zero matrix, multiples so small their squares underflow and (``huge``)
    so large their products overflow (where the contract allows NaN)."""
    lock = np.array([[[0.0, 0, -1], [0, 1, 0], [1, 0, 0]], [[0.0, 0, 1], [1, 0, 0], [0, 1, 0]],
                     [[0.0, 1, 0], [0, 0, -1], [-1, 0, 0]], [[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]])
    zero_column = np.array([[[1.0, 0, 0], [0, 1, 0], [0, 0, 0]], [[1.0, 0, -0.0], [0, 1, -0.0], [0, 0, -0.0]]])
    zero_rows = np.array([[[1.0, 1, 1], [0, 0, 0.5], [0, 0, 0.5]], [[0.0] * 3] * 3])
    scales = [1e-160, 1e-200, 1e-300, 5e-324] + ([1e200, 1e300] if huge else [])
    tiny = random_rotations(len(scales), seed=9) * np.array(scales)[:, None, None]
    return np.concatenate([lock, zero_column, zero_rows, sf.NED.matrix([0.0, 90.0], [90.0, -90.0], 0.0), tiny])


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
@pytest.mark.parametrize("dtype", [np.float64, np.float32], ids=["float64", "float32"])
def test_natural_block_is_within_3_ulp_of_the_libm_kernel(frame, dtype):
    """The same kernel with np.arctan2 (libm) instead of the vectorised atan2: the difference is the
    atan2 alone, at most 3 ulp of the angle in degrees (the libm kernel rounds twice, atan2 then x RAD),
    or 2 ulp of 360 where the range rule moved the angle by 180 or 360 (rounding at that size)."""
    R = np.concatenate([random_rotations(BLOCK, seed=5), _locked_and_edge_rows(frame, 500), _degenerate_rows()])
    with np.errstate(over="ignore", under="ignore"):
        E = R.astype(dtype).transpose(1, 2, 0)
    fast, libm = (kernels.natural_angles(frame, E, atan2_into)
                  for atan2_into in (_fastmath.atan2_into, kernels.libm_atan2_into))
    assert np.array_equal(np.isnan(fast), np.isnan(libm))  # NaN only where products of huge values overflow
    assert np.isfinite(fast[:, :-2]).all()
    same = (fast == libm) | np.isnan(libm)
    allowed = np.maximum(3 * np.spacing(np.abs(libm)), 2 * np.spacing(dtype(360.0)))
    assert (same | (np.abs(fast - libm) <= allowed)).all(), np.abs(fast - libm)[~same].max()


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_natural_block_agrees_with_angles_one_to_a_few_ulp(frame):
    """The block kernel against the per-sample ``math`` reference: within 4 ulp of 360 degrees (2e-13),
    also at exact gimbal lock and on the degenerate matrices, where the kernel hands (0, 0) to libm."""
    R = np.concatenate([random_rotations(3000, seed=6), _locked_and_edge_rows(frame, 300), _degenerate_rows(False)])
    got = frame.angles(R)
    for k in range(R.shape[0]):
        want = kernels.angles_one(frame, R[k])
        for name, g, w in zip(got._fields, got, want):
            assert _angle_diff(g[k], w) <= 2e-13, (k, name, g[k], w)
