"""Block kernels of :mod:`sensorframes.euler`, each behind a short per-sample reference.

The kernels compute the formulas of the :mod:`sensorframes.euler` module docstring for blocks of
samples (``_arrays.BLOCK`` for angles -> matrix, ``_fastmath.BLOCK`` for matrix -> angles) with
every operation in place (masked ufuncs are slow, so signs are applied by multiplication and rare
cases go through ``any()`` checks). Each has a plain :mod:`math` version of the same formula for
one sample, :func:`matrix_one` and :func:`angles_one`; ``angles_one`` is also the fast path for a
single float64 matrix, and the tests compare the kernels with both.

Matrix -> angles takes its ``atan2`` from :mod:`sensorframes.kernels.fastmath` (NumPy's vectorised
arithmetic, not the platform's scalar libm, which is what NumPy's ``arctan2`` is without
AVX-512): each angle is within 3 ulp of the same kernel with libm's ``atan2``
(:func:`libm_atan2_into`; ``python -m benchmarks.accuracy.fastmath`` measures it), or within 2 ulp of 360
degrees where the range rule moved it by 180 or 360.

The functions read the frame's table row only through ``outer_axis``, ``middle_axis``,
``parity``, ``rotation``, ``restricts_outer`` and ``compass``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import _angles, _arrays
from ..quaternion import quat_normalize
from . import fastmath as _fastmath
from .quaternion import OFF_DIAGONAL, SAFE_SQUARED

if TYPE_CHECKING:
    from ..frames import Frame

_TINY = {"d": 1e-140, "f": 1e-17}
"""Below this the squares of the z column may underflow: hypot there."""


# -- angles -> matrix --------------------------------------------------------------------------
def matrix_one(frame: Frame, a: float, b: float, c: float) -> list[list[float]]:
    """Reference: ``R = P_i(a) P_j(b) P_z(c)`` for one sample, (a, b, c) in radians (s * angles).

    ``P_n(t)`` is the frame rotation "clockwise looking along +n" (Eq 2.2.1-2.2.3); ``(i, j)``
    the outer and middle axes, ``e`` the parity of the permutation (i, j, z).
    """
    i, j, k, e = frame.outer_axis, frame.middle_axis, 2, frame.parity
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    R = [[0.0] * 3 for _ in range(3)]
    R[i][i], R[i][j], R[i][k] = cb * cc, e * cb * sc, -e * sb
    R[j][i], R[j][j], R[j][k] = sa * sb * cc - e * ca * sc, ca * cc + e * sa * sb * sc, e * sa * cb
    R[k][i], R[k][j], R[k][k] = e * ca * sb * cc + sa * sc, ca * sb * sc - e * sa * cc, ca * cb
    return R


def matrix_block(frame: Frame, R: np.ndarray, t: np.ndarray) -> None:
    """Kernel of :func:`matrix_one`: ``R = P_i(a) P_j(b) P_z(c)`` for a block.

    ``t[:3]`` holds (a, b, c) in radians, ``t[3:]`` is scratch.

    The elements are computed into contiguous rows of ``t`` and written into ``R`` by one
    transposing copy (strided writes element by element cost twice as much).
    """
    i, j, k, e = frame.outer_axis, frame.middle_axis, 2, frame.parity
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
    # R[k,i] = sa sc + e ca sb cc;  R[k,j] = ca sb sc - e sa cc   (each: x y + sign z q)
    for target, (x, y), (z, q), sign in (((j, i), (u, cc), (ca, sc), -e), ((j, j), (ca, cc), (u, sc), e),
                                         ((k, i), (sa, sc), (v, cc), e), ((k, j), (v, sc), (sa, cc), -e)):
        out = S[3 * target[0] + target[1]]
        np.multiply(x, y, out=out)
        np.multiply(z, q, out=w)
        (np.add if sign > 0 else np.subtract)(out, w, out=out)
    np.copyto(R.reshape(-1, 9), S.T)
    if bad is not None and bad.any():
        R[bad] = np.nan


# -- matrix -> angles --------------------------------------------------------------------------
def angles_one(frame: Frame, R: np.ndarray) -> tuple[float, float, float, float, float]:
    """Reference: (roll, pitch, yaw, compass, tilt) in degrees of one float64 3x3 matrix, with :mod:`math`.

    The extraction of the :mod:`sensorframes.euler` module docstring: the outer angle from the z
    column (reflected into x > 0 for a restricted outer angle), then middle and yaw from
    ``P_i(a)^T R``; :func:`natural_block` is the same for a block. NaN for a non-finite matrix.
    """
    r = R.tolist()
    if not all(math.isfinite(v) for v in r[0] + r[1] + r[2]):
        return (math.nan,) * 5
    i, j, k, e = frame.outer_axis, frame.middle_axis, 2, frame.parity
    x = r[k][k] + 0.0
    y = r[j][k] * e + 0.0
    flip = frame.restricts_outer and (x < 0.0 or (x == 0.0 and y > 0.0))
    if flip:
        x, y = -x, -y
    a = math.atan2(y, x)
    h = math.hypot(x, y)
    ca, sa = (1.0, 0.0) if h == 0.0 else (x / h, y / h)
    b = math.atan2(-e * r[i][k], -h if flip else h)
    esa = e * sa
    c = math.atan2(-e * (ca * r[j][i] - esa * r[k][i]), ca * r[j][j] - esa * r[k][j])
    tilt = math.atan2(math.hypot(r[0][2], r[1][2]), r[2][2]) * _arrays.RAD
    s = frame.rotation * _arrays.RAD
    outer, middle, yaw = _angles.ranges_one(frame, a * s, b * s, c * s)
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    return roll, pitch, yaw, _angles.compass(frame, yaw), tilt


def libm_atan2_into(y, x, out, f, k, scale) -> None:
    """``out = scale * np.arctan2(y, x)``: the platform's libm, the reference for :func:`natural_block`."""
    np.arctan2(y, x, out=out)
    out *= scale


def natural_block(frame: Frame, E: np.ndarray, out: np.ndarray, YX, f, k, tb, atan2_into=_fastmath.atan2_into) -> None:
    """(outer, middle, yaw, tilt) in degrees in the frame's ranges, into the rows of ``out`` (4, n).

    ``E[row, col]`` is element (row, col) of the block's n matrices (a positive multiple of them
    gives the same angles). The steps of the module docstring of :mod:`sensorframes.euler`, with
    the four ``atan2`` of a sample computed together: their arguments go into the rows of ``YX``
    (2, 4, n), then one call of ``atan2_into`` (:func:`sensorframes.kernels.fastmath.atan2_into`, or
    :func:`libm_atan2_into` for the reference) turns them into degrees. ``f`` (float) and ``k``
    (int8) are that call's scratch, ``(5, 4, n)`` and ``(4, 4, n)``; ``tb`` is boolean (n,). The
    rows of ``out`` serve as scratch until the ``atan2`` writes them.
    """
    tiny = _column_arguments(frame, E, YX, out, tb)
    _yaw_arguments(frame, E, YX, out[2])
    Y, X = YX
    if frame.rotation < 0:  # s (outer, middle, yaw) = atan2(s y, x) for the odd atan2
        np.negative(Y[0], out=Y[0])
    atan2_into(Y, X, out, f, k, _arrays.RAD)
    # the fast atan2 gives NaN for (0, 0), where libm's value is wanted: outer, middle and tilt can
    # meet it only where h < _TINY, yaw also in a degenerate finite matrix
    if tiny:
        _fastmath.fix_nan(Y, X, out, _arrays.RAD)
    else:
        _fastmath.fix_nan(Y[2], X[2], out[2], _arrays.RAD)
    _angles.ranges_in_place(frame, out[0], out[1], out[2], tb, f[0, 0])


def natural_angles(frame: Frame, E: np.ndarray, atan2_into=_fastmath.atan2_into) -> np.ndarray:
    """:func:`natural_block` of one block ``E`` (3, 3, n) with its own scratch: (outer, middle, yaw, tilt), (4, n).

    For comparing ``atan2_into`` implementations on the same arguments (the tests,
    ``python -m benchmarks.accuracy.fastmath``); floating-point warnings are silenced as in :func:`angles_batch`.
    """
    n, dtype = E.shape[-1], E.dtype
    out = np.empty((4, n), dtype)
    scratch = (np.empty((2, 4, n), dtype), np.empty((_fastmath.FLOAT_SCRATCH, 4, n), dtype),
               np.empty((_fastmath.INT_SCRATCH, 4, n), np.int8), np.empty(n, bool))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        natural_block(frame, E, out, *scratch, atan2_into=atan2_into)
    return out


def _column_arguments(frame: Frame, E, YX, out, tb) -> bool:
    """The atan2 arguments of the outer and middle angles and of tilt, from the z column.

    Rows 0, 1, 3 of ``YX`` get ``(y, x)``, ``(-e s M[i,k], h)`` and ``(hypot(R[0,2], R[1,2]), R[2,2])``;
    row 0 keeps ``(y, x) = h (sin a, cos a)``, reflected into x > 0 for a restricted outer angle,
    and normalised where ``h`` is below ~1e-150 (the squares underflow; 0 at exact gimbal lock, where
    ``(1, 0)`` is taken, as in :func:`angles_one`). Returns whether any ``h`` was that small.
    ``out`` rows 1-3 are scratch.
    """
    i, j, kz, e = frame.outer_axis, frame.middle_axis, 2, frame.parity
    Y, X = YX
    x, y = X[0], Y[0]
    # z column: R[j,k] = e sin(a) cos(b), R[k,k] = cos(a) cos(b); +0.0 (0 - v for e = -1) turns -0
    # into +0, which avoids atan2(±0, -0) = ±180 at gimbal lock. R[k,k] = R[2,2] is read once (a
    # strided read costs several contiguous ones), as tilt's second argument
    np.copyto(X[3], E[2, 2])
    np.add(X[3], 0.0, out=x)
    if e > 0:
        np.add(E[j, kz], 0.0, out=y)
    else:
        np.subtract(0.0, E[j, kz], out=y)
    sg, yy, ww = out[3], out[1], out[2]
    if frame.restricts_outer:
        # outer angle in [-90, 90): reflect the column into x > 0 (or x == 0, y < 0)
        np.copysign(1.0, x, out=sg)  # x is never -0 here
        np.equal(x, 0.0, out=tb)
        if tb.any():
            sg[tb & (y > 0.0)] = -1.0
        x *= sg
        y *= sg
    h = X[1]
    np.multiply(x, x, out=h)
    np.multiply(y, y, out=yy)
    h += yy
    np.sqrt(h, out=h)  # h = hypot(x, y) = |cos b|
    # middle angle from M = P_i(a)^T R: M[i,k] = -e sin(b), M[k,k] = cos(b) = (±)h
    np.multiply(E[i, kz], -e * frame.rotation, out=Y[1])
    # tilt (Eq 2.6.7, 3.6.7, 4.6.9) = atan2(hypot(R[0,2], R[1,2]), R[2,2]); {R[i,k], R[j,k]} = {±M[i,k], ±y}
    np.multiply(Y[1], Y[1], out=ww)
    np.add(yy, ww, out=Y[3])
    np.sqrt(Y[3], out=Y[3])
    np.less(h, _TINY[h.dtype.char], out=tb)
    tiny = bool(tb.any())
    if tiny:  # the squares underflow (or h == 0): hypot there, and (x, y) normalised
        h[tb] = np.hypot(x[tb], y[tb])
        Y[3][tb] = np.hypot(Y[1][tb], y[tb])
        zero = tb & (h == 0.0)
        x[tb] /= np.where(zero[tb], 1.0, h[tb])
        y[tb] /= np.where(zero[tb], 1.0, h[tb])
        x[zero] = 1.0
    if frame.restricts_outer:
        h *= sg
    return tiny


def _yaw_arguments(frame: Frame, E, YX, w) -> None:
    """Row 2 of ``YX``: yaw's atan2 arguments, from row j of ``M = P_i(a)^T R`` times h.

    ``h M[j,:] = x R[j,:] - e y R[k,:] = h (-e sin c, cos c, 0)`` with the unnormalised
    ``(x, y) = h (cos a, sin a)`` of row 0 (a positive scale does not change an angle); the
    rotation sign s goes into the first argument. ``w`` is scratch.
    """
    i, j, kz, e, s = frame.outer_axis, frame.middle_axis, 2, frame.parity, frame.rotation
    Y, X = YX
    x, y = X[0], Y[0]
    np.multiply(y, E[kz, i], out=Y[2])
    np.multiply(x, E[j, i], out=w)
    if e > 0:
        if s > 0:
            np.subtract(Y[2], w, out=Y[2])
        else:
            np.subtract(w, Y[2], out=Y[2])
    else:
        Y[2] += w
        if s < 0:
            np.negative(Y[2], out=Y[2])
    np.multiply(x, E[j, j], out=X[2])
    np.multiply(y, E[kz, j], out=w)
    if e > 0:
        X[2] -= w
    else:
        X[2] += w


def angles_batch(frame: Frame, lead: tuple[int, ...], dtype: np.dtype, elements):
    """Natural angles and tilt, block by block: ``(outer, middle, yaw, compass, tilt)`` of shape ``lead``.

    ``elements(lo, hi)`` gives block ``[lo:hi]`` as ``(E, Rb)``: ``E`` (3, 3, m) indexable as
    ``E[row, col]`` (a positive multiple of the matrices is enough: the angles do not change), and
    ``Rb``, the block's matrices to test for non-finite elements, or None when non-finite samples
    already reach the outputs as NaN. Non-finite samples give NaN in all five outputs.
    """
    n = int(np.prod(lead, dtype=np.int64))
    outs = np.empty((5, n), dtype=dtype)  # outer, middle, yaw, tilt, compass
    size = min(n, _fastmath.BLOCK)
    YX = np.empty((2, 4, size), dtype=dtype)
    f = np.empty((_fastmath.FLOAT_SCRATCH, 4, size), dtype=dtype)
    k = np.empty((_fastmath.INT_SCRATCH, 4, size), dtype=np.int8)
    tb = np.empty(size, dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        for lo in range(0, n, _fastmath.BLOCK):
            hi = min(n, lo + _fastmath.BLOCK)
            m = hi - lo
            E, Rb = elements(lo, hi)
            if m == size:
                natural_block(frame, E, outs[:4, lo:hi], YX, f, k, tb)
            else:
                natural_block(frame, E, outs[:4, lo:hi], YX[:, :, :m], f[:, :, :m], k[:, :, :m], tb[:m])
            compass_in_place(frame, outs[2, lo:hi], outs[4, lo:hi], tb[:m])
            # one cheap reduction (a NaN or infinite element makes the sum NaN or infinite, and so
            # may an overflow), exact per sample only if it fails; not a BLAS dot product, whose
            # threads fight over busy cores
            if Rb is not None and not math.isfinite(Rb.sum()):
                bad = ~np.isfinite(Rb).all(axis=(1, 2))
                outs[:, lo:hi][:, bad] = np.nan
    outer, middle, yaw, tilt, compass = (v.reshape(lead) for v in outs)
    return outer, middle, yaw, compass, tilt


def compass_in_place(frame: Frame, yaw: np.ndarray, out: np.ndarray, tb: np.ndarray) -> None:
    """``out`` = compass heading of yaw in [0, 360): the rule of :func:`sensorframes._angles.compass`."""
    if frame.compass > 0:
        np.copyto(out, yaw)
        return
    np.subtract(360.0, yaw, out=out)
    np.greater_equal(out, 360.0, out=tb)
    if tb.any():
        out[tb] -= 360.0


def matrix_elements(R: np.ndarray):
    """``elements`` for :func:`angles_batch` reading matrices ``R`` (..., 3, 3) in place."""
    flat = R.reshape(-1, 3, 3)

    def elements(lo: int, hi: int):
        Rb = flat[lo:hi]
        return Rb.transpose(1, 2, 0), Rb

    return elements


def quaternion_elements(frame: Frame, q: np.ndarray):
    """``elements`` for :func:`angles_batch` from quaternions ``q`` (..., 4), block by block.

    Each block gets ``|q|² R / 2`` (the module docstring of :mod:`sensorframes.quaternion`), only
    the seven elements the angles read, with no normalisation: the angles are the same for any
    positive multiple of R, and halving (the off-diagonal elements are ``q_u q_v ± q_w0 q_w1``, the
    diagonal ones halved) is exact. Rows whose |q|² is outside the range where the squares are exact
    (zero, tiny, huge, non-finite) are normalised first, which makes zero and non-finite rows NaN;
    NaN then reaches every output.
    """
    flat = q.reshape(-1, 4)
    small, big = SAFE_SQUARED[q.dtype.char]
    size = min(flat.shape[0], _fastmath.BLOCK)
    E = np.empty((3, 3, size), dtype=q.dtype)
    s = np.empty((10, size), dtype=q.dtype)
    i, j, k = frame.outer_axis, frame.middle_axis, 2
    needed = [(j, k), (i, k), (j, i), (k, i), (k, j)]

    def elements(lo: int, hi: int):
        m = hi - lo
        qb = flat[lo:hi]
        Eb, sb = (E, s) if m == size else (E[:, :, :m], s[:, :m])
        Q, sq = sb[0:4], sb[4:8]
        u, v = sb[8], sb[9]
        np.copyto(Q, qb.T)
        np.multiply(Q, Q, out=sq)
        np.add(sq[0], sq[1], out=u)
        u += sq[2]
        u += sq[3]
        if not (u.min() > small and u.max() < big):  # NaN fails both
            odd = ~((u > small) & (u < big))
            Q[:, odd] = quat_normalize(qb[odd]).T
            np.multiply(Q, Q, out=sq)
        # diagonal: R00 = q00+q11-q22-q33, R11 = q00-q11+q22-q33, R22 = q00-q11-q22+q33
        if j == 1:
            np.subtract(sq[0], sq[1], out=u)
            np.subtract(sq[2], sq[3], out=v)
            np.add(u, v, out=Eb[1, 1])
        else:
            np.add(sq[0], sq[1], out=u)
            np.add(sq[2], sq[3], out=v)
            np.subtract(u, v, out=Eb[0, 0])
            np.subtract(sq[0], sq[1], out=u)
            np.subtract(sq[2], sq[3], out=v)
        np.subtract(u, v, out=Eb[2, 2])
        Eb[2, 2] *= 0.5
        Eb[j, j] *= 0.5
        for r, c in needed:
            a, b, (w0, w1), sign = OFF_DIAGONAL[(r, c)]
            np.multiply(Q[a], Q[b], out=Eb[r, c])
            np.multiply(Q[w0], Q[w1], out=u)
            (np.add if sign > 0 else np.subtract)(Eb[r, c], u, out=Eb[r, c])
        return Eb, None

    return elements
