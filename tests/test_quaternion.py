"""Quaternions, matrices and rotation vectors against SciPy (independent implementation) and identities."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_rotations, unit_quaternions
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import sensorframes as sf


def scipy_of(q):
    """SciPy's rotation for our quaternion: scalar last, active = transpose of our global->sensor matrix."""
    q = np.asarray(q, dtype=float)
    return Rotation.from_quat(q[..., [1, 2, 3, 0]])


def test_matrix_from_quaternion_is_transpose_of_scipy():
    q = np.random.default_rng(0).normal(size=(500, 4))
    R = sf.matrix_from_quaternion(q)  # normalises first
    np.testing.assert_allclose(R, scipy_of(q / np.linalg.norm(q, axis=1, keepdims=True)).as_matrix().transpose(0, 2, 1),
                               atol=1e-15)


def test_quaternion_from_matrix_matches_scipy_up_to_sign():
    R = random_rotations(2000, seed=1)
    q = sf.quaternion_from_matrix(R)
    ref = Rotation.from_matrix(R.transpose(0, 2, 1)).as_quat()[:, [3, 0, 1, 2]]
    ref *= np.where(ref[:, :1] < 0, -1, 1)
    assert (q[:, 0] >= 0).all()
    np.testing.assert_allclose(q, ref, atol=1e-14)


def test_quaternion_from_matrix_across_blocks_with_bad_samples():
    """Over more than one block (16384 samples) and a partial one: SciPy's quaternion up to sign,
    NaN exactly at the samples that are not rotations (scaled, zero, reflected, non-finite), placed
    at the blocks' edges."""
    n = 2 * 16384 + 5
    R = random_rotations(n, seed=7)
    bad = np.array([0, 16383, 16384, 16385, n - 1])
    R[bad[0]] *= 1.5
    R[bad[1]] = 0.0
    R[bad[2]] = -R[bad[2]]
    R[bad[3], 1, 2] = np.nan
    R[bad[4], 0, 0] = np.inf
    for dtype, tol in ((np.float64, 1e-14), (np.float32, 2e-6)):
        q = sf.quaternion_from_matrix(R.astype(dtype))
        assert q.dtype == dtype
        good = np.ones(n, dtype=bool)
        good[bad] = False
        assert np.isnan(q[bad]).all() and np.isfinite(q[good]).all()
        ref = Rotation.from_matrix(R[good].transpose(0, 2, 1)).as_quat()[:, [3, 0, 1, 2]]
        ref *= np.where(ref[:, :1] < 0, -1, 1)
        np.testing.assert_allclose(q[good], ref, atol=tol)


def test_quaternion_from_matrix_each_shepperd_branch():
    """Rotations of ~180 degrees about x, y, z and of 0 exercise the four branches."""
    for q in ([1.0, 0, 0, 0], [0.01, 1.0, 0, 0], [0.01, 0, 1.0, 0], [0.01, 0, 0, 1.0], [0.0, 0.6, 0.0, 0.8]):
        q = np.array(q) / np.linalg.norm(q)
        np.testing.assert_allclose(sf.quaternion_from_matrix(sf.matrix_from_quaternion(q)), q, atol=1e-15)


def test_product_order():
    """With global->sensor matrices, R(a b) = R(b) R(a): a first, then b relative to it."""
    a, b = sf.quat_normalize(np.random.default_rng(1).normal(size=(2, 100, 4)))
    np.testing.assert_allclose(sf.matrix_from_quaternion(sf.quat_multiply(a, b)),
                               sf.matrix_from_quaternion(b) @ sf.matrix_from_quaternion(a), atol=1e-14)
    conj_a = a * [1, -1, -1, -1]
    np.testing.assert_allclose(sf.quat_conj_multiply(a, b), sf.quat_multiply(conj_a, b), atol=1e-15)
    # Hamilton's rules i j = k, j k = i, k i = j
    i, j, k = np.eye(4)[1:]
    np.testing.assert_array_equal(sf.quat_multiply(i, j), k)
    np.testing.assert_array_equal(sf.quat_multiply(j, k), i)
    np.testing.assert_array_equal(sf.quat_multiply(k, i), j)


def test_normalize():
    q = sf.quat_normalize([[-2.0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1]])
    np.testing.assert_array_equal(q[0], [1, 0, 0, 0])
    assert np.isnan(q[1]).all()
    np.testing.assert_allclose(q[2], [0.5, 0.5, 0.5, 0.5])
    assert sf.quat_normalize(np.array([1, 0, 0, 0], np.float32)).dtype == np.float32


@given(unit_quaternions)
def test_round_trips(q):
    q = q * (1 if q[0] >= 0 else -1)
    R = sf.matrix_from_quaternion(q)
    back_q = sf.quaternion_from_matrix(R)
    if q[0] < 1e-9:  # q and -q are both canonical at exactly 180 degrees
        back_q = back_q * np.sign(back_q @ q)
    np.testing.assert_allclose(back_q, q, atol=1e-14)
    v = sf.rotvec_from_quaternion(q)
    assert np.linalg.norm(v) <= 180 + 1e-9
    from_matrix = sf.rotvec_from_matrix(R)
    if q[0] < 1e-9:  # v and -v are the same 180-degree rotation
        from_matrix = from_matrix * np.sign(from_matrix @ v)
    np.testing.assert_allclose(from_matrix, v, atol=1e-9)
    back = sf.quaternion_from_rotvec(v)
    # at exactly 180 degrees q and -q are both canonical: compare rotations
    np.testing.assert_allclose(sf.matrix_from_quaternion(back), R, atol=1e-12)


def test_rotvec_matches_scipy_in_degrees():
    R = random_rotations(1000, seed=4)
    ref = Rotation.from_matrix(R.transpose(0, 2, 1)).as_rotvec(degrees=True)
    np.testing.assert_allclose(sf.rotvec_from_matrix(R), ref, atol=1e-10)
    v = np.random.default_rng(5).uniform(-400, 400, (1000, 3))
    ref_q = Rotation.from_rotvec(v, degrees=True).as_quat()[:, [3, 0, 1, 2]]
    ref_q *= np.where(ref_q[:, :1] < 0, -1, 1)
    np.testing.assert_allclose(sf.quaternion_from_rotvec(v), ref_q, atol=1e-14)


def test_rotvec_beyond_180_and_scale():
    """270 degrees about z is -90 about z (the reference gets this wrong; NOTES)."""
    q = sf.quaternion_from_rotvec([0, 0, 270.0])
    np.testing.assert_allclose(sf.rotvec_from_quaternion(q), [0, 0, -90.0], atol=1e-12)
    scaled = sf.quaternion_from_rotvec([0, 0, 30.0], scale=3.0)
    np.testing.assert_allclose(scaled, sf.quaternion_from_rotvec([0, 0, 90.0]))
    np.testing.assert_array_equal(sf.quaternion_from_rotvec([0.0, 0, 0]), [1, 0, 0, 0])
    np.testing.assert_array_equal(sf.rotvec_from_quaternion([1.0, 0, 0, 0]), [0, 0, 0])


@given(st.floats(1e-300, 1e-6), st.sampled_from([0, 1, 2]))
def test_tiny_rotations_keep_relative_precision(angle, axis):
    v = np.zeros(3)
    v[axis] = angle
    np.testing.assert_allclose(sf.rotvec_from_quaternion(sf.quaternion_from_rotvec(v)), v, rtol=1e-12)


def test_shapes_and_errors():
    assert sf.quaternion_from_matrix(np.broadcast_to(np.eye(3), (2, 5, 3, 3))).shape == (2, 5, 4)
    assert sf.quat_multiply(np.zeros((3, 1, 4)), np.zeros((7, 4))).shape == (3, 7, 4)
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 4\), got shape \(3,\)"):
        sf.matrix_from_quaternion([1.0, 0, 0])
    with pytest.raises(ValueError, match="leading shapes"):
        sf.quat_multiply(np.zeros((3, 4)), np.zeros((2, 4)))
    with pytest.raises(TypeError):
        sf.quaternion_from_rotvec(np.array(["1", "2", "3"]))
