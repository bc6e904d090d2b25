"""Quaternions, orientation matrices and rotation vectors, independent of any frame.

Conventions (NOTES, "Conventions fixed for the project"):

* a quaternion is ``(q0, q1, q2, q3)``, scalar first, shape ``(..., 4)``; canonical sign q0 >= 0;
* its orientation matrix is global->sensor, ``v_sensor = R @ v_global``::

      R = [[2q0²+2q1²-1, 2(q1q2+q0q3), 2(q1q3-q0q2)],
           [2(q1q2-q0q3), 2q0²+2q2²-1, 2(q2q3+q0q1)],
           [2(q1q3+q0q2), 2(q2q3-q0q1), 2q0²+2q3²-1]]

  i.e. the transpose of the usual active rotation matrix of ``q`` (SciPy's
  ``Rotation.from_quat(q[..., [1, 2, 3, 0]]).as_matrix()`` is ``R.T``);
* a rotation vector is angle (degrees, in [0, 180]) times unit axis, in the quaternion's sense:
  the same vector, in degrees, as SciPy's ``as_rotvec`` of the active rotation ``R.T``.

Functions that need a unit quaternion normalise their input; a zero quaternion, or any NaN or
infinite element, gives NaN in that sample's outputs.
"""

from __future__ import annotations

import numpy as np

from . import _arrays

_RAD = 180.0 / np.pi
_DEG = np.pi / 180.0


def _nan_where(out: np.ndarray, bad: np.ndarray, trailing: int) -> np.ndarray:
    if bad.any():
        out[bad] = np.nan
    return out


def quat_normalize(q) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` with q0 >= 0 (the same rotations). Zero or non-finite -> NaN.

    Works for any finite non-zero magnitude, from subnormal to near the float maximum.
    """
    q = _arrays.as_vectors(q, "q", 4)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        norm = np.asarray(np.sqrt(np.einsum("...i,...i->...", q, q)))
        sign = np.where(q[..., 0] < 0, -1.0, 1.0).astype(q.dtype)
        out = q * (sign / norm)[..., None]
        odd = ~((norm > 1e-150) & (norm < 1e150))  # squares may have over- or underflowed
        if odd.any():
            scaled = q[odd] / np.max(np.abs(q[odd]), axis=-1, keepdims=True)
            out[odd] = scaled * (sign[odd] / np.sqrt(np.einsum("...i,...i->...", scaled, scaled)))[..., None]
    bad = ~(_arrays.finite_rows(q, 1) & (np.abs(q).max(axis=-1, initial=0) > 0))
    return _nan_where(out, bad, 1)


def _multiply(a: np.ndarray, b: np.ndarray, conj_a: bool) -> np.ndarray:
    a0, a1, a2, a3 = (a[..., n] for n in range(4))
    if conj_a:
        a1, a2, a3 = -a1, -a2, -a3
    b0, b1, b2, b3 = (b[..., n] for n in range(4))
    shape = _arrays.broadcast_shape(a=a.shape[:-1], b=b.shape[:-1])
    out = np.empty(shape + (4,), dtype=np.result_type(a, b))
    with np.errstate(invalid="ignore", over="ignore"):
        out[..., 0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
        out[..., 1] = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
        out[..., 2] = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
        out[..., 3] = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    bad = ~(_arrays.finite_rows(a, 1) & _arrays.finite_rows(b, 1))
    return _nan_where(out, bad, 1)


def quat_multiply(a, b) -> np.ndarray:
    """Hamilton product ``a b`` of scalar-first quaternions ``(..., 4)`` (broadcasting)."""
    dtype = _arrays.result_dtype(a, b)
    return _multiply(_arrays.as_vectors(a, "a", 4, dtype), _arrays.as_vectors(b, "b", 4, dtype), False)


def quat_conj_multiply(a, b) -> np.ndarray:
    """``conj(a) b``: the rotation from orientation ``a`` to orientation ``b`` (reference ``qconjgAxB``)."""
    dtype = _arrays.result_dtype(a, b)
    return _multiply(_arrays.as_vectors(a, "a", 4, dtype), _arrays.as_vectors(b, "b", 4, dtype), True)


def matrix_from_quaternion(q) -> np.ndarray:
    """Global->sensor matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` (normalised first)."""
    q = quat_normalize(q)
    q0, q1, q2, q3 = (q[..., n] for n in range(4))
    R = np.empty(q.shape[:-1] + (3, 3), dtype=q.dtype)
    q00, q11, q22, q33 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
    q01, q02, q03 = q0 * q1, q0 * q2, q0 * q3
    q12, q13, q23 = q1 * q2, q1 * q3, q2 * q3
    R[..., 0, 0] = q00 + q11 - q22 - q33
    R[..., 1, 1] = q00 - q11 + q22 - q33
    R[..., 2, 2] = q00 - q11 - q22 + q33
    R[..., 0, 1] = 2 * (q12 + q03)
    R[..., 1, 0] = 2 * (q12 - q03)
    R[..., 0, 2] = 2 * (q13 - q02)
    R[..., 2, 0] = 2 * (q13 + q02)
    R[..., 1, 2] = 2 * (q23 + q01)
    R[..., 2, 1] = 2 * (q23 - q01)
    return R


def quaternion_from_matrix(R) -> np.ndarray:
    """Unit quaternions ``(..., 4)``, q0 >= 0, of global->sensor matrices ``(..., 3, 3)``.

    Shepperd's method: of the four products 4 q_c q_n that the matrix gives linearly, take the row
    with the largest diagonal term 4 q_c², which is never small, and normalise it. A matrix that is
    not quite orthonormal gives the quaternion of a nearby rotation.
    """
    R = _arrays.as_matrices(R, "R")
    r = [[R[..., m, n] for n in range(3)] for m in range(3)]
    d1, d2, d3 = r[1][2] - r[2][1], r[2][0] - r[0][2], r[0][1] - r[1][0]  # 4 q0 q1, 4 q0 q2, 4 q0 q3
    s3, s2, s1 = r[1][2] + r[2][1], r[2][0] + r[0][2], r[0][1] + r[1][0]  # 4 q2 q3, 4 q1 q3, 4 q1 q2
    t = np.stack(
        [
            1 + r[0][0] + r[1][1] + r[2][2],
            1 + r[0][0] - r[1][1] - r[2][2],
            1 - r[0][0] + r[1][1] - r[2][2],
            1 - r[0][0] - r[1][1] + r[2][2],
        ],
        axis=-1,
    )  # 4 q0², 4 q1², 4 q2², 4 q3²
    choice = np.argmax(np.nan_to_num(t, nan=0.0, posinf=0.0, neginf=0.0), axis=-1)
    t0, t1, t2, t3 = (t[..., n] for n in range(4))
    rows = (
        (t0, d1, d2, d3),
        (d1, t1, s1, s2),
        (d2, s1, t2, s3),
        (d3, s2, s3, t3),
    )
    q = np.empty(R.shape[:-2] + (4,), dtype=R.dtype)
    for n in range(4):
        q[..., n] = np.choose(choice, [rows[c][n] for c in range(4)])
    bad = ~_arrays.finite_rows(R, 2)
    q = quat_normalize(q)
    return _nan_where(q, bad, 1)


def rotvec_from_quaternion(q) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` in degrees, angle in [0, 180], of quaternions ``(..., 4)``."""
    q = quat_normalize(q)
    v = q[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    angle = 2.0 * np.arctan2(s, q[..., 0])
    zero = s == 0
    scale = np.where(zero, 2.0, angle / np.where(zero, 1.0, s)) * _RAD
    return v * scale[..., None].astype(q.dtype)


def rotvec_from_matrix(R) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` in degrees of global->sensor matrices ``(..., 3, 3)``."""
    return rotvec_from_quaternion(quaternion_from_matrix(R))


def quaternion_from_rotvec(v, scale: float = 1.0) -> np.ndarray:
    """Unit quaternions ``(..., 4)``, q0 >= 0, of rotation vectors ``(..., 3)`` in degrees.

    ``scale`` multiplies the vector first (the reference's ``fscaling``, e.g. a time step turning an
    angular rate in deg/s into a rotation). Rotations beyond 180 degrees are right: the result is
    the same rotation, with the sign of the whole quaternion chosen so that q0 >= 0.
    """
    v = _arrays.as_vectors(v, "v", 3)
    with np.errstate(over="ignore", invalid="ignore"):
        v = v * (np.asarray(scale, dtype=v.dtype) * v.dtype.type(_DEG))
        theta = np.sqrt(np.einsum("...i,...i->...", v, v))
        half = 0.5 * theta
        zero = theta == 0
        k = np.where(zero, 0.5, np.sin(half) / np.where(zero, 1.0, theta))
        q = np.empty(v.shape[:-1] + (4,), dtype=v.dtype)
        q[..., 0] = np.cos(half)
        q[..., 1:] = v * k[..., None]
    np.negative(q, out=q, where=q[..., :1] < 0)
    bad = ~_arrays.finite_rows(v, 1)
    return _nan_where(q, bad, 1)
