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
infinite element, gives NaN in that sample's outputs. A matrix that is not a rotation (farther than
``ROTATION_TOL`` = 1e-2 from one: a zero, singular, scaled, reflected or arbitrary matrix) has no
quaternion and gives NaN; :func:`sensorframes.orthonormalize` repairs one first, when that is meant.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays
from ._arrays import ROTATION_TOL
from ._quaternion_kernels import OFF_DIAGONAL, SAFE_SQUARED


def _nan_where(out: np.ndarray, bad: np.ndarray, trailing: int) -> np.ndarray:
    if bad.any():
        out[bad] = np.nan
    return out


def quat_normalize(q: ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` with q0 >= 0 (the same rotations). Zero or non-finite -> NaN.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternions (q0, q1, q2, q3) of any finite non-zero magnitude, from subnormal to
        near the float maximum.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``±q / |q|`` with the sign making q0 >= 0; NaN in all four for a zero quaternion or a NaN or
        infinite element. float32 stays float32.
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


def quat_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product ``a b`` of scalar-first quaternions ``(..., 4)`` (broadcasting).

    Parameters
    ----------
    a, b : array_like, shape (..., 4)
        Scalar-first quaternions, any norm (not normalised); they broadcast.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``a b``, scalar first, sign as computed (q0 may be negative); NaN in all four where ``a`` or
        ``b`` has a non-finite element.
    """
    dtype = _arrays.result_dtype(a, b)
    return _multiply(_arrays.as_vectors(a, "a", 4, dtype), _arrays.as_vectors(b, "b", 4, dtype), False)


def quat_conj_multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """``conj(a) b``: the rotation from orientation ``a`` to orientation ``b`` (reference ``qconjgAxB``).

    Parameters
    ----------
    a, b : array_like, shape (..., 4)
        As for :func:`quat_multiply`.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``conj(a) b``, scalar first, sign as computed (q0 may be negative); NaN in all four where
        ``a`` or ``b`` has a non-finite element.
    """
    dtype = _arrays.result_dtype(a, b)
    return _multiply(_arrays.as_vectors(a, "a", 4, dtype), _arrays.as_vectors(b, "b", 4, dtype), True)


def _matrix_block(q: np.ndarray, R: np.ndarray) -> None:
    """Global->sensor matrices of a block of quaternions ``q`` (m, 4) into ``R`` (m, 3, 3).

    The formula of the module docstring divided by |q|² (no square root); rows whose |q|² is
    outside the range where the squares are exact are normalised first with :func:`quat_normalize`
    (NaN for zero or non-finite rows).
    """
    lo, hi = SAFE_SQUARED[q.dtype.char]
    q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    q00, q11, q22, q33 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
    n2 = q00 + q11
    n2 += q22
    n2 += q33
    odd = ~((n2 > lo) & (n2 < hi))
    if odd.any():
        q = q.copy()
        q[odd] = quat_normalize(q[odd])
        q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        q00, q11, q22, q33 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
        n2 = q00 + q11
        n2 += q22
        n2 += q33
    s = np.divide(1.0, n2, out=n2)
    s2 = 2.0 * s
    a = q00 - q11
    b = q22 - q33
    np.subtract(q00 + q11, q22 + q33, out=R[:, 0, 0])
    np.add(a, b, out=R[:, 1, 1])  # q00 - q11 + q22 - q33
    np.subtract(a, b, out=R[:, 2, 2])  # q00 - q11 - q22 + q33
    R[:, 0, 0] *= s
    R[:, 1, 1] *= s
    R[:, 2, 2] *= s
    for (m, n), (u, v, w, sign) in OFF_DIAGONAL.items():
        t = q[:, u] * q[:, v]
        t2 = q[:, w[0]] * q[:, w[1]]
        if sign > 0:
            t += t2
        else:
            t -= t2
        np.multiply(t, s2, out=R[:, m, n])


def matrix_from_quaternion(q: ArrayLike) -> np.ndarray:
    """Global->sensor matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` of any non-zero norm.

    Computed block by block (no full-length temporaries).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternions (q0, q1, q2, q3), any sign and non-zero norm.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R`` with ``v_sensor = R @ v_global``: the matrix of the module docstring (NOTES rule) for
        ``q / |q|``, the transpose of the usual active rotation matrix. A zero or non-finite
        quaternion gives a NaN matrix.
    """
    q = _arrays.as_vectors(q, "q", 4)
    lead = q.shape[:-1]
    flat = q.reshape(-1, 4)
    n = flat.shape[0]
    R = np.empty((n, 3, 3), dtype=q.dtype)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        for lo in range(0, n, _arrays.BLOCK):
            _matrix_block(flat[lo : lo + _arrays.BLOCK], R[lo : lo + _arrays.BLOCK])
    return R.reshape(lead + (3, 3))


def _normalize_block(q: np.ndarray) -> np.ndarray:
    """:func:`quat_normalize` of a block (m, 4), in place, with one pass of fast in-place ufuncs.

    Rows whose squared norm is outside the range where the squares are exact (including zero and
    non-finite rows) go through :func:`quat_normalize`.
    """
    lo, hi = SAFE_SQUARED[q.dtype.char]
    q0 = q[:, 0]
    n2 = q0 * q0
    for c in (1, 2, 3):
        n2 += q[:, c] * q[:, c]
    ok = n2 > lo
    ok &= n2 < hi
    odd = None if ok.all() else ~ok
    rows = q[odd] if odd is not None else None
    np.sqrt(n2, out=n2)
    np.divide(1.0, n2, out=n2)
    np.copysign(n2, q0 + 0.0, out=n2)  # q0 >= 0 (+0.0: -0.0 keeps the sign +)
    q *= n2[:, None]
    if odd is not None:
        q[odd] = quat_normalize(rows)
    return q


def _shepperd_block(R: np.ndarray) -> np.ndarray:
    """Unnormalised quaternions (m, 4) of a block of matrices (m, 3, 3) (Shepperd's method)."""
    r00, r01, r02 = R[:, 0, 0], R[:, 0, 1], R[:, 0, 2]
    r10, r11, r12 = R[:, 1, 0], R[:, 1, 1], R[:, 1, 2]
    r20, r21, r22 = R[:, 2, 0], R[:, 2, 1], R[:, 2, 2]
    p, m = 1 + r00, 1 - r00
    t0, t1, t2, t3 = p + r11, p - r11, m + r11, m - r11  # 4 q0², 4 q1², 4 q2², 4 q3²
    t0 += r22
    t1 -= r22
    t2 -= r22
    t3 += r22
    d1, d2, d3 = r12 - r21, r20 - r02, r01 - r10  # 4 q0 q1, 4 q0 q2, 4 q0 q3
    s1, s2, s3 = r01 + r10, r20 + r02, r12 + r21  # 4 q1 q2, 4 q1 q3, 4 q2 q3
    # the row of the largest diagonal term (first of equal ones), by a two-round tournament
    c01 = t1 > t0
    c23 = t3 > t2
    c = np.where(c23, t3, t2) > np.where(c01, t1, t0)
    rows = ((t0, d1, d2, d3), (d1, t1, s1, s2), (d2, s1, t2, s3), (d3, s2, s3, t3))
    q = np.empty((R.shape[0], 4), dtype=R.dtype)
    for n in range(4):
        q[:, n] = np.where(c, np.where(c23, rows[3][n], rows[2][n]), np.where(c01, rows[1][n], rows[0][n]))
    return q


def quaternion_from_matrix(R: ArrayLike) -> np.ndarray:
    """Unit quaternions ``(..., 4)``, q0 >= 0, of global->sensor matrices ``(..., 3, 3)``.

    Shepperd's method: of the four products 4 q_c q_n that the matrix gives linearly, take the row
    with the largest diagonal term 4 q_c², which is never small, and normalise it. Computed block by
    block (no full-length temporaries).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor rotation matrices (``v_sensor = R @ v_global``).

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar first, q0 >= 0; for a rotation R, ``matrix_from_quaternion(q)`` is
        R to rounding. A matrix within :data:`ROTATION_TOL` (1e-2) of a rotation (``max|R Rᵀ - I|
        <= 1e-2`` and ``det R > 0``: float32 rounding, drift) gives the quaternion of a nearby
        rotation; any other matrix (zero, singular, scaled, a reflection, arbitrary numbers) gives
        NaN, as does a matrix with a NaN or infinite element. ``sf.orthonormalize(R)`` first gives
        the quaternion of the nearest rotation instead.
    """
    R = _arrays.as_matrices(R, "R")
    lead = R.shape[:-2]
    flat = R.reshape(-1, 3, 3)
    n = flat.shape[0]
    q = np.empty((n, 4), dtype=R.dtype)
    with np.errstate(invalid="ignore", over="ignore"):
        for lo in range(0, n, _arrays.BLOCK):
            # every row of the tournament holds each element of R (as t, d or s): a non-finite
            # element makes the chosen row non-finite, which the normalisation turns into NaN
            q[lo : lo + _arrays.BLOCK] = _normalize_block(_shepperd_block(flat[lo : lo + _arrays.BLOCK]))
    q[~_arrays.near_rotation(flat, ROTATION_TOL)] = np.nan  # not a rotation: no quaternion
    return q.reshape(lead + (4,))


def rotvec_from_quaternion(q: ArrayLike) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` in degrees, angle in [0, 180], of quaternions ``(..., 4)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternions, any sign and non-zero norm (normalised first).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Angle (degrees, in [0, 180]) times unit axis, in the quaternion's sense: SciPy's
        ``as_rotvec`` (in degrees) of the active rotation ``R.T``. Zero for the identity; NaN for a
        zero or non-finite quaternion.
    """
    q = quat_normalize(q)
    v = q[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    angle = 2.0 * np.arctan2(s, q[..., 0])
    zero = s == 0
    scale = np.where(zero, 2.0, angle / np.where(zero, 1.0, s)) * _arrays.RAD
    return v * scale[..., None].astype(q.dtype)


def rotvec_from_matrix(R: ArrayLike) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` in degrees of global->sensor matrices ``(..., 3, 3)``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        As for :func:`quaternion_from_matrix`.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``rotvec_from_quaternion(quaternion_from_matrix(R))``: angle in [0, 180] degrees times unit
        axis; NaN where R has a NaN or infinite element or is not a rotation (as for
        :func:`quaternion_from_matrix`).
    """
    return rotvec_from_quaternion(quaternion_from_matrix(R))


def quaternion_from_rotvec(v: ArrayLike, scale: float = 1.0) -> np.ndarray:
    """Unit quaternions ``(..., 4)``, q0 >= 0, of rotation vectors ``(..., 3)`` in degrees.

    Parameters
    ----------
    v : array_like, shape (..., 3)
        Rotation vectors: angle in degrees times unit axis, any length (rotations beyond 180 degrees
        are right).
    scale : float or array_like, optional
        Multiplies the vector first (the reference's ``fscaling``, e.g. a time step in s turning an
        angular rate in deg/s into a rotation): a real number, or an array of the vectors' leading
        shape (one time step per sample); default 1.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar first, of the rotation ``scale * v``, with the sign of the whole
        quaternion chosen so that q0 >= 0 (the same rotation); NaN where ``v`` has a non-finite
        element.

    Raises
    ------
    TypeError
        ``scale`` is not a real number or array (a string, a bool).
    """
    v = _arrays.as_vectors(v, "v", 3)
    scale = _arrays.as_real(scale, "scale", v.dtype)  # a number (or array), never a string
    with np.errstate(over="ignore", invalid="ignore"):
        v = v * (scale[..., None] * v.dtype.type(_arrays.DEG))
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
