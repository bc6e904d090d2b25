"""Euler angles <-> orientation matrices and quaternions, for any frame of the table.

Every frame writes its orientation matrix (global->sensor, ``v_sensor = R @ v_global``) as a
product of three elementary rotations, outermost first and yaw (about z) last::

    R = P_i(a) P_j(b) P_z(c)

where ``P_n(t)`` is the frame rotation ("clockwise looking along +n") of the note's Eq 2.2.1-2.2.3,
``(i, j)`` are the frame's outer and middle axes and ``(a, b, c) = s * (outer, middle, yaw)`` with
``s = -1`` for a frame whose positive rotations are anticlockwise (Android, Eq 3.2.1-3.2.3). With
the parity ``e`` of the axis permutation ``(i, j, z)`` (+1 for x,y,z; -1 for y,x,z) the note's three
matrices Eq 2.2.5, 3.2.5 and 4.2.5 are one formula, and so are its quaternions Eq 2.3.6-9, 3.3.6-9
and 4.3.6-9. The frame table (``frames.py``) supplies ``i``, ``j``, ``s``, ``e``, which angle is
the outer one and which angle is range-restricted; nothing here names a particular system.

Extraction (sections 2.6, 3.6, 4.6) is done in two steps so that it stays exact at gimbal lock:
the outer angle comes from the matrix's z column, then the middle and yaw angles from the rotation
left once the outer rotation is undone (``P_i(a)^T R = P_j(b) P_z(c)``). At exact gimbal lock the
outer angle is 0 and yaw carries the whole free rotation.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from . import _arrays
from .quaternion import _OFF_DIAGONAL  # R[m, n] = 2 (q_a q_b ± q_w0 q_w1) / |q|²

if TYPE_CHECKING:
    from .frames import Frame

_DEG = np.pi / 180.0
_RAD = 180.0 / np.pi


class Angles(NamedTuple):
    """Euler angles, compass heading and tilt, in degrees, arrays of the input's leading shape.

    ``roll``, ``pitch``, ``yaw`` are in the frame's ranges (NOTES table) unless computed with
    ``continuous=True``; ``compass`` is the heading ρ in [0, 360) (ψ or 360-ψ by frame); ``tilt`` is
    the angle χ between the sensor z axis and the vertical, in [0, 180] (Eq 2.6.7, 3.6.7, 4.6.9).
    """

    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    compass: np.ndarray
    tilt: np.ndarray


# ---------------------------------------------------------------------------------------------
# angles -> matrix, quaternion


def _internal_angles(frame: Frame, roll, pitch, yaw, dtype):
    """(a, b, c) in radians: s * (outer, middle, yaw)."""
    roll = _arrays.as_real(roll, "roll", dtype)
    pitch = _arrays.as_real(pitch, "pitch", dtype)
    yaw = _arrays.as_real(yaw, "yaw", dtype)
    _arrays.broadcast_shape(roll=roll.shape, pitch=pitch.shape, yaw=yaw.shape)
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    scale = dtype.type(frame.rotation * _DEG)
    return outer * scale, middle * scale, yaw * scale


def matrix_from_angles(frame: Frame, roll, pitch, yaw) -> np.ndarray:
    """Global->sensor orientation matrix of ``frame`` from Euler angles in degrees.

    Eq 2.2.5 (NED), 3.2.5 (Android, with the NOTES erratum for element zy), 4.2.5 (Windows 8).
    The angles broadcast against each other; the result has shape ``(..., 3, 3)``. A sample with
    a NaN or infinite angle gives a NaN matrix. Computed block by block, in place.
    """
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    roll = _arrays.as_real(roll, "roll", dtype)
    pitch = _arrays.as_real(pitch, "pitch", dtype)
    yaw = _arrays.as_real(yaw, "yaw", dtype)
    shape = _arrays.broadcast_shape(roll=roll.shape, pitch=pitch.shape, yaw=yaw.shape)
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    flat = [np.broadcast_to(v, shape).reshape(-1) for v in (outer, middle, yaw)]
    n = flat[0].shape[0]
    R = np.empty((n, 3, 3), dtype=dtype)
    size = min(n, _BLOCK)
    t = np.empty((20, size), dtype=dtype)
    scale = dtype.type(frame.rotation * _DEG)
    with np.errstate(invalid="ignore"):
        for lo in range(0, n, _BLOCK):
            hi = min(n, lo + _BLOCK)
            tm = t if hi - lo == size else t[:, : hi - lo]
            for v, a in zip(flat, tm[:3]):
                np.multiply(v[lo:hi], scale, out=a)
            _matrix_block(frame, R[lo:hi], tm)
    return R.reshape(shape + (3, 3))


def _matrix_block(frame: Frame, R: np.ndarray, t: np.ndarray) -> None:
    """``R = P_i(a) P_j(b) P_z(c)`` for a block: ``t[:3]`` holds (a, b, c) in radians, ``t[3:]`` scratch.

    The elements are computed into contiguous rows of ``t`` and written into ``R`` by one
    transposing copy (strided writes element by element cost twice as much).
    """
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    a, b, c, ca, sa, cb, sb, cc, sc, u, v = t[:11]
    S = t[11:20]
    trig = t[3:9]
    if a.dtype == np.float64:
        # NumPy's float64 sin and cos are scalar loops (~9 ns each), its tan is vectorised (~2 ns):
        # with t = tan(x/2), cos x = (1 - t²)/(1 + t²) and sin x = 2t/(1 + t²), within 1 ulp of
        # np.cos and np.sin (t stays finite: x/2 is never exactly ±π/2 in floating point)
        for x, cx, sx in ((a, ca, sa), (b, cb, sb), (c, cc, sc)):
            np.multiply(x, 0.5, out=sx)
            np.tan(sx, out=sx)  # t
            np.multiply(sx, sx, out=u)  # t²
            np.add(u, 1.0, out=v)
            np.divide(1.0, v, out=v)  # 1/(1 + t²)
            np.subtract(1.0, u, out=cx)
            cx *= v
            sx *= v
            sx *= 2.0
    else:  # float32 sin and cos are vectorised
        np.cos(a, out=ca)
        np.sin(a, out=sa)
        np.cos(b, out=cb)
        np.sin(b, out=sb)
        np.cos(c, out=cc)
        np.sin(c, out=sc)
    bad = None
    if not np.isfinite(trig.sum()):  # sin and cos are finite exactly for finite angles
        bad = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))
    w = a  # the angles are free from here
    np.multiply(cb, cc, out=S[3 * i + i])
    np.multiply(cb, sc, out=S[3 * i + j])
    np.multiply(sb, -e, out=S[3 * i + k])
    np.multiply(cb, sa, out=S[3 * j + k])
    if e < 0:
        np.negative(S[3 * i + j], out=S[3 * i + j])
        np.negative(S[3 * j + k], out=S[3 * j + k])
    np.multiply(ca, cb, out=S[3 * k + k])
    np.multiply(sa, sb, out=u)  # sa sb
    np.multiply(ca, sb, out=v)  # ca sb
    # R[j,i] = sa sb cc - e ca sc;  R[j,j] = ca cc + e sa sb sc
    # R[k,i] = e ca sb cc + sa sc;  R[k,j] = ca sb sc - e sa cc
    np.multiply(u, cc, out=S[3 * j + i])
    np.multiply(ca, sc, out=w)
    (np.subtract if e > 0 else np.add)(S[3 * j + i], w, out=S[3 * j + i])
    np.multiply(ca, cc, out=S[3 * j + j])
    np.multiply(u, sc, out=w)
    (np.add if e > 0 else np.subtract)(S[3 * j + j], w, out=S[3 * j + j])
    np.multiply(sa, sc, out=S[3 * k + i])
    np.multiply(v, cc, out=w)
    (np.add if e > 0 else np.subtract)(S[3 * k + i], w, out=S[3 * k + i])
    np.multiply(v, sc, out=S[3 * k + j])
    np.multiply(sa, cc, out=w)
    (np.subtract if e > 0 else np.add)(S[3 * k + j], w, out=S[3 * k + j])
    np.copyto(R.reshape(-1, 9), S.T)
    if bad is not None and bad.any():
        R[bad] = np.nan


def _nan_where_not_finite(out: np.ndarray, a, b, c) -> np.ndarray:
    """NaN in every element of a sample whose angles are not all finite."""
    bad = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))
    if bad.any():
        out[bad] = np.nan
    return out


def quaternion_from_angles(frame: Frame, roll, pitch, yaw) -> np.ndarray:
    """Scalar-first orientation quaternion of ``frame`` from Euler angles in degrees, q0 >= 0.

    ``q = q_z(c) q_j(b) q_i(a)``: Eq 2.3.6-9 (NED), 3.3.6-9 (Android), 4.3.6-9 (Windows 8), up to
    the overall sign, which is chosen so that q0 >= 0 (the same orientation). Its matrix
    (:func:`sensorframes.matrix_from_quaternion`) is :func:`matrix_from_angles`.
    """
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    a, b, c = _internal_angles(frame, roll, pitch, yaw, dtype)
    a, b, c = np.broadcast_arrays(a * 0.5, b * 0.5, c * 0.5)
    with np.errstate(invalid="ignore"):
        ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    q = np.empty(a.shape + (4,), dtype=dtype)
    cc_cb, sc_sb, cc_sb, sc_cb = cc * cb, sc * sb, cc * sb, sc * cb
    q[..., 0] = cc_cb * ca + e * sc_sb * sa
    q[..., 1 + i] = cc_cb * sa - e * sc_sb * ca
    q[..., 1 + j] = cc_sb * ca + e * sc_cb * sa
    q[..., 1 + k] = sc_cb * ca - e * cc_sb * sa
    np.negative(q, out=q, where=q[..., :1] < 0)
    return _nan_where_not_finite(q, a, b, c)


# ---------------------------------------------------------------------------------------------
# matrix -> angles


def _wrap180(x: np.ndarray) -> np.ndarray:
    """Angles in degrees into [-180, 180)."""
    x = np.mod(x + 180.0, 360.0) - 180.0
    return np.where(x >= 180.0, x - 360.0, x)  # rounding can land exactly on +180


def _wrap360(x: np.ndarray) -> np.ndarray:
    """Angles in degrees into [0, 360)."""
    x = np.mod(x, 360.0)
    return np.where(x >= 360.0, x - 360.0, x) + 0.0  # tiny negatives round up to 360; -0.0 becomes 0.0


def _compass(frame: Frame, yaw: np.ndarray) -> np.ndarray:
    """Compass heading ρ from yaw ψ: ρ = ψ (Eq 2.6.4, 3.6.4) or ρ = -ψ mod 360 (Eq 4.6.8)."""
    return yaw if frame.compass > 0 else _wrap360(-yaw)


def _in_ranges(frame: Frame, outer, middle, yaw, dtype):
    """One Euler solution (degrees) moved into the frame's ranges, after rounding to ``dtype``.

    Wrapping comes after the cast because float32 rounding can carry 179.99999 to 180.
    """
    outer, middle, yaw = (np.asarray(v, dtype=dtype) for v in (outer, middle, yaw))
    yaw = _wrap360(yaw)
    if frame._restrict_outer:
        middle = _wrap180(middle)
        # rounding can carry a value just under 90 up to 90: take the other solution there
        top = outer >= 90.0
        if top.any():
            outer = np.where(top, outer - 180.0, outer)
            middle = np.where(top, _wrap180(180.0 - middle), middle)
            yaw = np.where(top, _wrap360(yaw + 180.0), yaw)
    else:
        outer = _wrap180(outer)
    return outer, middle, yaw


def _as_angles(frame: Frame, outer, middle, yaw, tilt, dtype, bad) -> Angles:
    outer, middle, yaw = _in_ranges(frame, outer, middle, yaw, dtype)
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    out = [np.asarray(v, dtype=dtype) for v in (roll, pitch, yaw, _compass(frame, yaw), tilt)]
    if bad is not None:
        for v in out:
            v[bad] = np.nan
    return Angles(*out)


# Block size of the batch kernels: one block of input and its temporaries (a few hundred kB) stays
# in the CPU cache, so each sample's matrix is read from memory once, and the temporaries cost a
# few blocks instead of a few full-length arrays. The Python loop is over blocks, not samples.
_BLOCK = 4096


def _natural_block(frame: Frame, E: np.ndarray, outer, middle, yaw, tilt, t: np.ndarray, tb: np.ndarray) -> None:
    """(outer, middle, yaw, tilt) in degrees in the frame's ranges for a block of matrices.

    ``E[row, col]`` is element (row, col) of the block's matrices, an array of length n.

    The same steps as the module docstring describes, written into the 1-d arrays ``outer``,
    ``middle``, ``yaw``, ``tilt`` (length n) with every operation in place; ``t`` is scratch
    (5, n) of the block's dtype, ``tb`` boolean scratch (n,). Masked (``where=``) ufuncs are slow,
    so signs are applied by multiplication and rare cases go through ``any()`` checks.
    """
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    x, y, h, w, sg = t
    # z column: R[j,k] = e sin(a) cos(b), R[k,k] = cos(a) cos(b); +0.0 (0 - v for e = -1) turns -0
    # into +0, which avoids atan2(±0, -0) = ±180 at gimbal lock
    np.add(E[k, k], 0.0, out=x)
    if e > 0:
        np.add(E[j, k], 0.0, out=y)
    else:
        np.subtract(0.0, E[j, k], out=y)
    restrict = frame._restrict_outer
    if restrict:
        # outer angle in [-90, 90): reflect the column into x > 0 (or x == 0, y < 0)
        np.copysign(1.0, x, out=sg)  # x is never -0 here
        np.equal(x, 0.0, out=tb)
        if tb.any():
            sg[tb & (y > 0.0)] = -1.0
        x *= sg
        y *= sg
    np.arctan2(y, x, out=outer)
    # h = hypot(x, y); the squares underflow only for a column within ~1e-150 of zero: hypot there
    np.multiply(x, x, out=h)
    np.multiply(y, y, out=w)
    h += w
    np.sqrt(h, out=h)
    np.less(h, _TINY[h.dtype.char], out=tb)
    tiny = tb.any()
    if tiny:
        h[tb] = np.hypot(x[tb], y[tb])
    # cos a, sin a without trigonometry; (1, 0) where the column leaves a free (gimbal lock)
    np.divide(x, h, out=x)
    np.divide(y, h, out=y)
    if tiny:  # h == 0 only among the tiny ones
        np.equal(h, 0.0, out=tb)
        x[tb] = 1.0
        y[tb] = 0.0
    ca, esa = x, y
    if e < 0:
        np.negative(esa, out=esa)
    # middle angle from M = P_i(a)^T R: M[i,k] = -e sin(b), M[k,k] = cos(b) = (±)h
    if restrict:
        h *= sg
    np.multiply(E[i, k], -e, out=w)
    np.arctan2(w, h, out=middle)
    # yaw from row j of M: M[j,:] = cos(a) R[j,:] - e sin(a) R[k,:] = (-e sin c, cos c, 0)
    np.multiply(ca, E[j, i], out=h)
    np.multiply(esa, E[k, i], out=w)
    if e > 0:
        np.subtract(w, h, out=h)  # -mji
    else:
        np.subtract(h, w, out=h)  # mji
    np.multiply(esa, E[k, j], out=w)
    np.multiply(ca, E[j, j], out=x)
    np.subtract(x, w, out=x)  # mjj
    np.arctan2(h, x, out=yaw)
    # tilt (Eq 2.6.7, 3.6.7, 4.6.9) = atan2(hypot(R[0,2], R[1,2]), R[2,2])
    np.multiply(E[0, 2], E[0, 2], out=x)
    np.multiply(E[1, 2], E[1, 2], out=w)
    x += w
    np.sqrt(x, out=x)
    np.arctan2(x, E[2, 2], out=tilt)

    srad = outer.dtype.type(frame.rotation * _RAD)
    outer *= srad
    middle *= srad
    yaw *= srad
    tilt *= outer.dtype.type(_RAD)
    _wrap360_in_place(yaw, tb, w)
    if restrict:
        _wrap180_in_place(middle, tb)
        # degree conversion can round a value just under 90 up to 90: take the other solution
        np.greater_equal(outer, 90.0, out=tb)
        if tb.any():
            outer[tb] -= 180.0
            middle[tb] = _wrap180(180.0 - middle[tb])
            yaw[tb] = _wrap360(yaw[tb] + 180.0)
    else:
        _wrap180_in_place(outer, tb)


_TINY = {"d": 1e-140, "f": 1e-17}


def _wrap360_in_place(v: np.ndarray, tb: np.ndarray, w: np.ndarray) -> None:
    """Degrees in [-360, 360) into [0, 360), exactly (values already in range do not move)."""
    np.less(v, 0.0, out=tb)
    np.multiply(tb, 360.0, out=w)
    v += w  # also turns -0.0 into 0.0
    np.greater_equal(v, 360.0, out=tb)  # a tiny negative + 360 rounds to 360
    if tb.any():
        v[tb] -= 360.0


def _wrap180_in_place(v: np.ndarray, tb: np.ndarray) -> None:
    """Degrees in [-180, 180] into [-180, 180): only +180 moves."""
    np.greater_equal(v, 180.0, out=tb)
    if tb.any():
        v[tb] -= 360.0


def _angles_batch(frame: Frame, lead: tuple[int, ...], dtype: np.dtype, elements):
    """Natural angles and tilt, block by block: ``(outer, middle, yaw, compass, tilt)`` of shape ``lead``.

    ``elements(lo, hi)`` gives block ``[lo:hi]`` as ``(E, Rb)``: ``E`` (3, 3, m) indexable as
    ``E[row, col]`` (a positive multiple of the matrices is enough: the angles do not change), and
    ``Rb``, the block's matrices to test for non-finite elements, or None when non-finite samples
    already reach the outputs as NaN. Non-finite samples give NaN in all five outputs.
    """
    n = int(np.prod(lead, dtype=np.int64))
    outs = np.empty((5, n), dtype=dtype)
    outer, middle, yaw, compass, tilt = outs
    size = min(n, _BLOCK)
    t = np.empty((5, size), dtype=dtype)
    tb = np.empty(size, dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        for lo in range(0, n, _BLOCK):
            hi = min(n, lo + _BLOCK)
            m = hi - lo
            E, Rb = elements(lo, hi)
            tm, bm = (t, tb) if m == size else (t[:, :m], tb[:m])
            _natural_block(frame, E, outer[lo:hi], middle[lo:hi], yaw[lo:hi], tilt[lo:hi], tm, bm)
            if frame.compass > 0:
                np.copyto(compass[lo:hi], yaw[lo:hi])
            else:  # -yaw mod 360 = 360 - yaw for yaw in (0, 360), and 0 for yaw = 0 (or when it rounds to 360)
                np.subtract(360.0, yaw[lo:hi], out=compass[lo:hi])
                np.greater_equal(compass[lo:hi], 360.0, out=bm)
                if bm.any():
                    compass[lo:hi][bm] -= 360.0
            # two cheap reductions (NaN propagates through max), exact per sample only if they fail;
            # not a BLAS dot product, whose threads fight over busy cores
            if Rb is not None and not (math.isfinite(Rb.max()) and math.isfinite(Rb.min())):
                bad = ~np.isfinite(Rb).all(axis=(1, 2))
                outs[:, lo:hi][:, bad] = np.nan
    return tuple(v.reshape(lead) for v in outs)


def _matrix_elements(R: np.ndarray):
    """``elements`` for :func:`_angles_batch` reading matrices ``R`` (..., 3, 3) in place."""
    flat = R.reshape(-1, 3, 3)

    def elements(lo: int, hi: int):
        Rb = flat[lo:hi]
        return Rb.transpose(1, 2, 0), Rb

    return elements


def _quaternion_elements(frame: Frame, q: np.ndarray):
    """``elements`` for :func:`_angles_batch` from quaternions ``q`` (..., 4), block by block.

    Each block gets ``|q|² R`` (the module docstring of :mod:`sensorframes.quaternion`), only the
    seven elements the angles read, with no normalisation: the angles are the same for any
    positive multiple of R. Rows whose |q|² is outside the range where the squares are exact
    (zero, tiny, huge, non-finite) are normalised first, which makes zero and non-finite rows NaN;
    NaN then reaches every output.
    """
    from .quaternion import _SAFE_SQUARED, quat_normalize

    flat = q.reshape(-1, 4)
    small, big = _SAFE_SQUARED[q.dtype.char]
    size = min(flat.shape[0], _BLOCK)
    E = np.empty((3, 3, size), dtype=q.dtype)
    s = np.empty((14, size), dtype=q.dtype)
    i, j, k = frame._i, frame._j, 2
    needed = [(j, k), (i, k), (j, i), (k, i), (k, j)]

    def elements(lo: int, hi: int):
        m = hi - lo
        qb = flat[lo:hi]
        Eb, sb = (E, s) if m == size else (E[:, :, :m], s[:, :m])
        Q, sq, D = sb[0:4], sb[4:8], sb[8:12]
        u, v = sb[12], sb[13]
        np.copyto(Q, qb.T)
        np.multiply(Q, Q, out=sq)
        np.add(sq[0], sq[1], out=u)
        u += sq[2]
        u += sq[3]
        ok = (u > small) & (u < big)
        if not ok.all():
            odd = ~ok
            Q[:, odd] = quat_normalize(qb[odd]).T
            np.multiply(Q, Q, out=sq)
        np.multiply(Q, 2.0, out=D)
        # diagonal: R00 = q00+q11-q22-q33, R11 = q00-q11+q22-q33, R22 = q00-q11-q22+q33
        np.subtract(sq[0], sq[1], out=u)
        np.subtract(sq[2], sq[3], out=v)
        np.subtract(u, v, out=Eb[2, 2])
        if j == 1:
            np.add(u, v, out=Eb[1, 1])
        else:
            np.add(sq[0], sq[1], out=u)
            np.add(sq[2], sq[3], out=v)
            np.subtract(u, v, out=Eb[0, 0])
        for r, c in needed:
            a, b, (w0, w1), sign = _OFF_DIAGONAL[(r, c)]
            np.multiply(Q[a], D[b], out=Eb[r, c])
            np.multiply(Q[w0], D[w1], out=u)
            (np.add if sign > 0 else np.subtract)(Eb[r, c], u, out=Eb[r, c])
        return Eb, None

    return elements




def _wrap360_one(v: float) -> float:
    if v < 0.0:
        v += 360.0
    if v >= 360.0:
        v -= 360.0
    return v + 0.0


def _angles_one(frame: Frame, R: np.ndarray) -> Angles:
    """:func:`angles_from_matrix` of one float64 3x3 matrix with :mod:`math` (no array overhead)."""
    r = R.tolist()
    if not all(math.isfinite(v) for v in r[0] + r[1] + r[2]):
        nan = np.array(np.nan)
        return Angles(nan, nan.copy(), nan.copy(), nan.copy(), nan.copy())
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    x = r[k][k] + 0.0
    y = r[j][k] * e + 0.0
    flip = frame._restrict_outer and (x < 0.0 or (x == 0.0 and y > 0.0))
    if flip:
        x, y = -x, -y
    a = math.atan2(y, x)
    h = math.hypot(x, y)
    ca, sa = (1.0, 0.0) if h == 0.0 else (x / h, y / h)
    b = math.atan2(-e * r[i][k], -h if flip else h)
    esa = e * sa
    c = math.atan2(-e * (ca * r[j][i] - esa * r[k][i]), ca * r[j][j] - esa * r[k][j])
    tilt = math.atan2(math.hypot(r[0][2], r[1][2]), r[2][2]) * _RAD
    s = frame.rotation * _RAD
    outer, middle, yaw = a * s, b * s, _wrap360_one(c * s)
    if frame._restrict_outer:
        middle = middle - 360.0 if middle >= 180.0 else middle
        if outer >= 90.0:
            outer -= 180.0
            middle = 180.0 - middle
            middle = middle - 360.0 if middle >= 180.0 else middle
            yaw = yaw + 180.0
            yaw = yaw - 360.0 if yaw >= 360.0 else yaw
    elif outer >= 180.0:
        outer -= 360.0
    compass = yaw if frame.compass > 0 else _wrap360_one(-yaw)
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    return Angles(np.array(roll), np.array(pitch), np.array(yaw), np.array(compass), np.array(tilt))


def _finish(frame: Frame, outs, dtype, continuous: bool, previous) -> Angles:
    outer, middle, yaw, compass, tilt = outs
    if continuous:
        bad = np.isnan(tilt)  # tilt is NaN exactly for the non-finite samples
        bad = bad if bad.any() else None
        with np.errstate(invalid="ignore"):
            outer, middle, yaw = _continuous(frame, *(v.astype(np.float64) for v in (outer, middle, yaw)),
                                             previous, bad)
        compass = yaw if frame.compass > 0 else -yaw
        outer, middle, yaw, compass = (np.asarray(v, dtype=dtype) for v in (outer, middle, yaw, compass))
        if bad is not None:
            for v in (outer, middle, yaw, compass):
                v[bad] = np.nan
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    return Angles(roll, pitch, yaw, compass, tilt)


def angles_from_matrix(frame: Frame, R, continuous: bool = False, previous=None) -> Angles:
    """Roll, pitch, yaw, compass and tilt (degrees) from global->sensor matrices ``(..., 3, 3)``.

    Sections 2.6, 3.6 and 4.6: the result is the Euler solution in the frame's ranges (NOTES
    table). ``frame.matrix(*angles[:3])`` gives ``R`` back to rounding, also at and near gimbal
    lock, where the outer angle (NED and Windows 8 roll, Android pitch) is 0 at exact lock and yaw
    carries the free rotation. Works on slightly non-orthonormal input (no ``asin``): the angles
    stay finite and in range. A sample with a NaN or infinite element gives NaN in all five outputs.
    float32 input is computed in float32 (angles to ~1e-5 degree-consistent rounding), everything
    else in float64.

    With ``continuous=True`` axis 0 is time: each sample takes whichever of its two Euler solutions
    (:func:`alternate`) is nearer the previous sample, and 360-degree jumps are unwrapped, so the
    traces have no jumps (the ranges then no longer apply, and compass follows yaw the same way).
    ``previous`` is the last (roll, pitch, yaw) of an earlier chunk of the same series, so that a
    long series processed in chunks gives the same traces as in one piece.
    """
    R = _arrays.as_matrices(R, "R")
    if R.ndim == 2 and R.dtype == np.float64 and not continuous:
        return _angles_one(frame, R)
    return _finish(frame, _angles_batch(frame, R.shape[:-2], R.dtype, _matrix_elements(R)), R.dtype, continuous,
                   previous)


def angles_from_quaternion(frame: Frame, q, continuous: bool = False, previous=None) -> Angles:
    """:func:`angles_from_matrix` of the quaternions ``(..., 4)`` (scalar first, normalised first).

    The matrix elements the angles need are built block by block and never held in full.
    """
    from .quaternion import matrix_from_quaternion

    q = _arrays.as_vectors(q, "q", 4)
    if q.ndim == 1:
        return angles_from_matrix(frame, matrix_from_quaternion(q), continuous=continuous, previous=previous)
    outs = _angles_batch(frame, q.shape[:-1], q.dtype, _quaternion_elements(frame, q))
    return _finish(frame, outs, q.dtype, continuous, previous)


def alternate(frame: Frame, angles) -> Angles:
    """The other Euler solution of the same orientation (Eq 2.5.1, 3.5.1, 4.5.1).

    In the frame's own terms: outer + 180, 180 - middle, yaw + 180, i.e. NED and Windows 8
    (roll + 180, 180 - pitch, yaw + 180), Android (180 - roll, pitch + 180, yaw + 180). Roll and
    pitch are returned in [-180, 180), yaw and compass in [0, 360); tilt is unchanged. ``angles``
    is an :class:`Angles` or any (roll, pitch, yaw[, ...]) sequence, in degrees.
    """
    roll, pitch, yaw = (np.asarray(v) for v in tuple(angles)[:3])
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    roll, pitch, yaw = (_arrays.as_real(v, n, dtype) for v, n in zip((roll, pitch, yaw), ("roll", "pitch", "yaw")))
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    outer2 = _wrap180(outer + 180.0)
    middle2 = _wrap180(180.0 - middle)
    yaw2 = _wrap360(yaw + 180.0)
    if len(tuple(angles)) >= 5:
        tilt = np.asarray(tuple(angles)[4], dtype=dtype)
    else:
        tilt = np.degrees(np.arccos(np.clip(matrix_from_angles(frame, roll, pitch, yaw)[..., 2, 2], -1, 1)))
    return _as_angles(frame, outer2, middle2, yaw2, tilt, dtype, None)


def _continuous(frame: Frame, outer, middle, yaw, previous, bad):
    """Pick, sample by sample, the Euler solution nearest the previous one, then unwrap (axis 0).

    Whether sample t takes the same branch as sample t-1 depends only on the two natural
    solutions (the distance between "same" and "other" pairs is symmetric), so the branch of each
    sample is a cumulative parity of flips: no loop over samples.
    """
    nat = np.stack(np.broadcast_arrays(outer, middle, yaw))  # (3, N, ...)
    if nat.ndim == 1:
        nat = nat[:, None]
    start = 0
    if previous is not None:
        p_roll, p_pitch, p_yaw = (np.asarray(v, dtype=np.float64) for v in tuple(previous)[:3])
        p_outer, p_middle = (p_roll, p_pitch) if frame.outer == "roll" else (p_pitch, p_roll)
        prev = np.stack(np.broadcast_arrays(p_outer, p_middle, p_yaw, nat[0, 0]))[:3, None]
        nat = np.concatenate([prev, nat], axis=1)
        if bad is not None:
            bad = np.concatenate([np.zeros_like(bad[:1]), bad])
        start = 1
    if bad is not None:
        nat = _fill_gaps(nat, bad)
    alt = np.stack([nat[0] + 180.0, 180.0 - nat[1], nat[2] + 180.0])
    same = (_wrap180(nat[:, 1:] - nat[:, :-1]) ** 2).sum(axis=0)
    other = (_wrap180(alt[:, 1:] - nat[:, :-1]) ** 2).sum(axis=0)
    flips = other < same
    branch = np.concatenate([np.zeros((1,) + flips.shape[1:], bool), np.cumsum(flips, axis=0) % 2 == 1])
    chosen = np.where(branch, alt, nat)
    # unwrap by whole turns counted in integers, so that chunked and whole series agree bit for bit
    turns = np.rint((chosen[:, :-1] - chosen[:, 1:]) / 360.0)
    turns = np.concatenate([np.zeros((3, 1) + turns.shape[2:]), np.cumsum(turns, axis=1)], axis=1)
    traces = (chosen + 360.0 * turns)[:, start:]
    if outer.ndim == 0:
        traces = traces[:, 0]
    return traces[0], traces[1], traces[2]


def _fill_gaps(v: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Replace samples flagged ``bad`` (axis 1 of ``v``) by the nearest earlier good one.

    Leading bad samples take the first good one, so that NaNs never enter the unwrapping. The
    caller writes NaN back into those samples afterwards.
    """
    n = bad.shape[0]
    steps = np.arange(n).reshape((n,) + (1,) * (bad.ndim - 1))
    idx = np.where(bad, -1, steps)
    np.maximum.accumulate(idx, axis=0, out=idx)
    first_good = np.argmax(~bad, axis=0)
    idx = np.where(idx < 0, first_good, idx)
    filled = np.take_along_axis(v, np.broadcast_to(idx, v.shape[1:])[None].repeat(3, axis=0), axis=1)
    return np.nan_to_num(filled, nan=0.0)
