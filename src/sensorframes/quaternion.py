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
from .kernels.quaternion import OFF_DIAGONAL, SAFE_SQUARED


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


_QBLOCK = 16384
"""Samples per block of :func:`quaternion_from_matrix`: its element rows and scratch (~3 MB) stay in
the last-level cache, and each NumPy call covers enough samples to make its fixed cost negligible."""


def _normalize_rows(Q: np.ndarray, n2: np.ndarray, out: np.ndarray) -> None:
    """``out`` (m, 4) = :func:`quat_normalize` of the quaternions in the rows of ``Q`` (4, m); ``n2`` is scratch.

    Rows whose squared norm is outside the range where the squares are exact (including zero and
    non-finite rows) go through :func:`quat_normalize`.
    """
    lo, hi = SAFE_SQUARED[Q.dtype.char]
    np.multiply(Q[0], Q[0], out=n2)
    for c in (1, 2, 3):
        n2 += Q[c] * Q[c]
    if not (n2.min() > lo and n2.max() < hi):  # NaN fails both
        odd = ~((n2 > lo) & (n2 < hi))
        Q[:, odd] = quat_normalize(Q[:, odd].T).T
        n2[odd] = 1.0
    np.sqrt(n2, out=n2)
    np.divide(1.0, n2, out=n2)
    np.copysign(n2, Q[0] + 0.0, out=n2)  # q0 >= 0 (+0.0: -0.0 keeps the sign +)
    Q *= n2
    np.copyto(out, Q.T)


def _shepperd_rows(e: np.ndarray, s: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Unit quaternions ``out`` (m, 4) of the matrices whose elements are the rows of ``e`` (9, m).

    Shepperd's method: the four rows of ``4 q qᵀ`` are linear in R; the one with the largest diagonal
    term 4 q_c² (the first of equal ones, by a two-round tournament) is normalised. The row is picked
    by one-hot masks (a product by 1 or 0 and a sum of zeros are exact). ``s`` is float scratch
    (20, m), ``b`` boolean scratch (4, m).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = e
    t0, t1, t2, t3, d1, d2, d3, s1, s2, s3, u, v = s[:12]
    Q, masks = s[12:16], s[16:20]
    np.add(r00, 1.0, out=u)  # 1 + r00
    np.add(u, r11, out=t0)  # 4 q0², 4 q1², 4 q2², 4 q3²
    t0 += r22
    np.subtract(u, r11, out=t1)
    t1 -= r22
    np.subtract(1.0, r00, out=u)  # 1 - r00
    np.add(u, r11, out=t2)
    t2 -= r22
    np.subtract(u, r11, out=t3)
    t3 += r22
    for target, (x, y), sign in ((d1, (r12, r21), -1), (d2, (r20, r02), -1), (d3, (r01, r10), -1),
                                 (s1, (r01, r10), 1), (s2, (r20, r02), 1), (s3, (r12, r21), 1)):
        (np.add if sign > 0 else np.subtract)(x, y, out=target)  # 4 q0 q1.. (d), 4 q1 q2.. (s)
    c01, c23, c, bm = b
    np.greater(t1, t0, out=c01)
    np.greater(t3, t2, out=c23)
    np.maximum(t2, t3, out=u)  # a NaN here comes from a non-finite matrix, which gives NaN anyway
    np.maximum(t0, t1, out=v)
    np.greater(u, v, out=c)  # rows 2-3 win
    np.logical_or(c, c01, out=bm)
    np.logical_not(bm, out=bm)  # row 0: not c, not c01
    np.copyto(masks[0], bm)
    np.greater(c01, c, out=bm)  # row 1: c01, not c
    np.copyto(masks[1], bm)
    np.greater(c, c23, out=bm)  # row 2: c, not c23
    np.copyto(masks[2], bm)
    np.logical_and(c, c23, out=bm)
    np.copyto(masks[3], bm)
    rows = ((t0, d1, d2, d3), (d1, t1, s1, s2), (d2, s1, t2, s3), (d3, s2, s3, t3))
    for n in range(4):
        np.multiply(rows[0][n], masks[0], out=Q[n])
        for k in (1, 2, 3):
            np.multiply(rows[k][n], masks[k], out=u)
            Q[n] += u
    _normalize_rows(Q, u, out)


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
    flat = R.reshape(-1, 9)
    n = flat.shape[0]
    q = np.empty((n, 4), dtype=R.dtype)
    ok = np.empty(n, dtype=bool)
    size = min(n, _QBLOCK)
    e = np.empty((9, size), dtype=R.dtype)  # row 3r + c: element (r, c) of each matrix of the block
    s = np.empty((20, size), dtype=R.dtype)
    b = np.empty((4, size), dtype=bool)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for lo in range(0, n, _QBLOCK):
            m = min(n, lo + _QBLOCK) - lo
            eb, sb, bb = (e, s, b) if m == size else (e[:, :m], s[:, :m], b[:, :m])
            np.copyto(eb, flat[lo:lo + m].T)  # one transposing read of the block, for both steps
            # not a rotation (farther than ROTATION_TOL): no quaternion
            _arrays._near_rotation_block(eb, sb[:4], ROTATION_TOL, ok[lo:lo + m])
            # every row of the tournament holds each element of R (as t, d or s): a non-finite
            # element makes the chosen row non-finite, which the normalisation turns into NaN
            _shepperd_rows(eb, sb, bb, q[lo:lo + m])
    q[~ok] = np.nan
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
