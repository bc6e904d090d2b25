"""The bad-input contract (docs/contract.md), fuzzed with hypothesis.

Short profile in CI; the long one: ``HYPOTHESIS_PROFILE=long pytest tests/test_contract.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_rotations, unit_quaternions
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import sensorframes as sf
from sensorframes import is_rotation, orthonormalize

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8]

special = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 5e-324, -5e-324, 1e-310, 1e-300, 1e300, -1e300, 1.7e308,
                           np.nan, np.inf, -np.inf, 90.0, -90.0, 180.0, -180.0, 360.0])
any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True), special)
float_dtypes = st.sampled_from([np.float64, np.float32])


def _cast(arr_dtype):
    arr, dtype = arr_dtype
    with np.errstate(over="ignore"):
        return arr.astype(dtype)


def arrays_ending_in(*trailing, elements=any_float):
    """float64 or float32 arrays of shape (lead..., *trailing), lead of 0 to 2 axes of 0 to 4."""
    lead = hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=4)
    arrays = lead.flatmap(lambda shape: hnp.arrays(np.float64, shape + trailing, elements=elements))
    return st.tuples(arrays, float_dtypes).map(_cast)


def in_range(f, a):
    lo_hi = {"ned": {"roll": (-180, 180), "pitch": (-90, 90.0001)},
             "android": {"roll": (-90, 90.0001), "pitch": (-180, 180)},
             "win8": {"roll": (-90, 90), "pitch": (-180, 180)}}[f.name]
    ok = np.ones(np.shape(a.roll), dtype=bool)
    for name, (lo, hi) in lo_hi.items():
        v = getattr(a, name)
        ok &= (v >= lo) & (v < hi)
    for v in (a.yaw, a.compass):
        ok &= (v >= 0) & (v < 360)
    ok &= (a.tilt >= 0) & (a.tilt <= 180)
    return ok


@given(arrays_ending_in(3, 3))
def test_angles_never_raise_and_nan_exactly_where_input_is_not_finite(R):
    finite = np.isfinite(R).all(axis=(-2, -1))
    for f in FRAMES:
        a = f.angles(R)
        for v in a:
            assert v.shape == R.shape[:-2]
            assert v.dtype == (np.float32 if R.dtype == np.float32 else np.float64)
            assert np.isnan(v[~finite]).all()
        # finite input: finite output in range, or NaN for values so large their products overflow
        with np.errstate(over="ignore"):
            sane = finite & (np.abs(R.astype(np.float64)).max(axis=(-2, -1), initial=0) < 1e150)
        assert in_range(f, a)[sane].all()
        assert all(np.isfinite(v[sane]).all() for v in a)
        series = R if R.ndim >= 3 else R[None]
        c = f.angles(series, continuous=True)
        assert all(np.isnan(v[~np.isfinite(series).all(axis=(-2, -1))]).all() for v in c)


@given(arrays_ending_in(4))
def test_quaternion_functions(q):
    finite = np.isfinite(q).all(axis=-1)
    nonzero = np.abs(q).max(axis=-1, initial=0) > 0
    valid = finite & nonzero
    R = sf.matrix_from_quaternion(q)
    assert np.isnan(R[~valid]).all()
    assert is_rotation(R[valid], tol=1e-5 if q.dtype == np.float32 else 1e-12).all()
    n = sf.quat_normalize(q)
    assert np.isnan(n[~valid]).all() and (n[valid][..., 0] >= 0).all()
    v = sf.rotvec_from_quaternion(q)
    assert np.isnan(v[~valid]).all()
    assert (np.linalg.norm(v[valid], axis=-1) <= 180 * (1 + 1e-6)).all()
    for f in FRAMES:
        a = f.angles_from_quaternion(q)
        assert np.isnan(a.roll[~valid]).all() and in_range(f, a)[valid].all()
    p = sf.quat_multiply(q, q)
    assert np.isnan(p[~finite]).all()


@given(arrays_ending_in(3))
def test_rotation_vectors(v):
    finite = np.isfinite(v).all(axis=-1)
    q = sf.quaternion_from_rotvec(v)
    assert np.isnan(q[~finite]).all()
    ok = q[finite]
    # huge finite vectors may overflow to NaN, never to a wrong finite quaternion
    fin = np.isfinite(ok).all(axis=-1)
    np.testing.assert_allclose(np.linalg.norm(ok[fin], axis=-1), 1, rtol=1e-5)


angle = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, 90.0, -90.0, 180.0, -180.0, 270.0, 360.0, -0.0]),
                  st.sampled_from([np.nan, np.inf, -np.inf]))


@given(angle, angle, angle)
def test_matrix_and_quaternion_from_angles(roll, pitch, yaw):
    finite = np.isfinite([roll, pitch, yaw]).all()
    for f in FRAMES:
        R, q = f.matrix(roll, pitch, yaw), f.quaternion(roll, pitch, yaw)
        if not finite:
            assert np.isnan(R).all() and np.isnan(q).all()
            continue
        assert is_rotation(R, tol=1e-12)
        a = f.angles(R)
        assert in_range(f, a)
        assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12  # round trip exact for valid input
        np.testing.assert_allclose(sf.matrix_from_quaternion(q), R, atol=1e-12)


def test_slightly_non_orthonormal_matrices_give_finite_angles():
    rng = np.random.default_rng(0)
    R = random_rotations(20000, seed=3)
    R = R + rng.uniform(-1e-3, 1e-3, R.shape)
    # push some right onto the asin domain edge: |R_xz| slightly above 1
    R[:100, 0, 2] = np.sign(R[:100, 0, 2]) * (1 + 1e-3)
    for f in FRAMES:
        for dtype in (np.float64, np.float32):
            a = f.angles(R.astype(dtype))
            assert in_range(f, a).all()
            assert all(np.isfinite(v).all() for v in a)


def test_is_rotation_and_orthonormalize():
    R = random_rotations(500, seed=8)
    assert is_rotation(R).all()
    assert not is_rotation(-R).any()  # reflections
    noisy = R + np.random.default_rng(1).normal(scale=1e-3, size=R.shape)
    assert not is_rotation(noisy).any()
    fixed = orthonormalize(noisy)
    assert is_rotation(fixed, tol=1e-12).all()
    # nearest: closer to the noisy matrix than the original rotation is
    assert (np.linalg.norm(fixed - noisy, axis=(1, 2)) <= np.linalg.norm(R - noisy, axis=(1, 2)) + 1e-15).all()
    np.testing.assert_allclose(orthonormalize(R), R, atol=1e-14)
    # the nearest rotation to a reflection is a proper rotation
    assert is_rotation(orthonormalize(-R), tol=1e-12).all()
    bad = np.stack([np.full((3, 3), np.nan), np.zeros((3, 3)), np.eye(3)])
    out = orthonormalize(bad)
    assert np.isnan(out[:2]).all() and np.array_equal(out[2], np.eye(3))
    assert not is_rotation(bad[:2]).any()


@pytest.mark.parametrize("call", [
    lambda: sf.NED.angles(np.zeros((4, 3))),
    lambda: sf.NED.angles(np.zeros(9)),
    lambda: sf.matrix_from_quaternion(np.zeros((2, 3))),
    lambda: sf.quaternion_from_rotvec(np.zeros((2, 4))),
    lambda: sf.quat_multiply(np.zeros((2, 4)), np.zeros((3, 4))),
    lambda: sf.NED.matrix(np.zeros(2), np.zeros(3), 0.0),
])
def test_wrong_shapes_raise_value_error_naming_the_shape(call):
    with pytest.raises(ValueError, match=r"shape"):
        call()


@pytest.mark.parametrize("value", [np.full((3, 3), "x"), np.eye(3, dtype=complex), np.eye(3, dtype=bool),
                                   np.array([[None] * 3] * 3)])
def test_non_numeric_dtypes_raise_type_error(value):
    with pytest.raises(TypeError):
        sf.NED.angles(value)
    with pytest.raises(TypeError):
        sf.quaternion_from_matrix(value)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_worst_reconstruction_over_fuzzed_valid_matrices(f):
    """Issue 6 item 4: below 1e-12 (float64) and 1e-5 (float32), run to run identical."""
    R = np.concatenate([random_rotations(50000, seed=21)] + [
        f.matrix(*np.random.default_rng(s).choice([-180, -90, 0, 90, 180], (3, 2000)).astype(float)) for s in (1, 2)])
    a = f.angles(R)
    assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12
    a32 = f.angles(R.astype(np.float32))
    assert np.abs(f.matrix(*a32[:3]).astype(np.float64) - R).max() < 1e-5
    again = f.angles(R)
    assert all(np.array_equal(x, y) for x, y in zip(a, again))


@given(unit_quaternions, st.integers(1, 7))
def test_chunk_size_independence(q, parts):
    assume(abs(q[0]) > 1e-3)
    R = sf.matrix_from_quaternion(q) @ sf.NED.matrix(0, np.linspace(-500, 500, 300), 0)
    whole = sf.NED.angles(R, continuous=True)
    prev, got = None, []
    for chunk in np.array_split(R, parts):
        a = sf.NED.angles(chunk, continuous=True, previous=prev)
        got.append(a.pitch)
        prev = (a.roll[-1], a.pitch[-1], a.yaw[-1])
    np.testing.assert_array_equal(np.concatenate(got), whole.pitch)
