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

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from . import _arrays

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
    The angles broadcast against each other; the result has shape ``(..., 3, 3)``.
    """
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    a, b, c = _internal_angles(frame, roll, pitch, yaw, dtype)
    a, b, c = np.broadcast_arrays(a, b, c)
    with np.errstate(invalid="ignore"):
        ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    R = np.empty(a.shape + (3, 3), dtype=dtype)
    R[..., i, i] = cb * cc
    R[..., i, j] = e * cb * sc
    R[..., i, k] = -e * sb
    sa_sb = sa * sb
    ca_sb = ca * sb
    R[..., j, i] = sa_sb * cc - e * ca * sc
    R[..., j, j] = ca * cc + e * sa_sb * sc
    R[..., j, k] = e * cb * sa
    R[..., k, i] = e * ca_sb * cc + sa * sc
    R[..., k, j] = ca_sb * sc - e * sa * cc
    R[..., k, k] = ca * cb
    return _nan_where_not_finite(R, a, b, c)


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


def _natural_angles(frame: Frame, R: np.ndarray):
    """(outer, middle, yaw, tilt) in degrees in the frame's ranges, before compass and continuity."""
    i, j, k, e = frame._i, frame._j, 2, frame._parity
    # z column: R[j,k] = e sin(a) cos(b), R[k,k] = cos(a) cos(b)
    y = R[..., j, k] * e + 0.0  # +0.0 avoids atan2(±0, -0) = ±180 at gimbal lock
    x = R[..., k, k] + 0.0
    if frame._restrict_outer:
        # outer angle in [-90, 90): reflect the column into x > 0 (or x == 0, y < 0)
        flip = (x < 0) | ((x == 0) & (y > 0))
        x = np.where(flip, -x, x)
        y = np.where(flip, -y, y)
    a = np.arctan2(y, x)
    h = np.hypot(x, y)
    # cos a, sin a without trigonometry; (1, 0) where the column leaves a free (gimbal lock)
    free = h == 0
    hs = np.where(free, 1.0, h)
    ca = np.where(free, 1.0, x / hs)
    sa = y / hs
    # middle angle from M = P_i(a)^T R: M[i,k] = -e sin(b), M[k,k] = cos(b) = (±)h
    mkk = np.where(flip, -h, h) if frame._restrict_outer else h
    b = np.arctan2(-e * R[..., i, k], mkk)
    # yaw from row j of M: M[j,:] = cos(a) R[j,:] - e sin(a) R[k,:] = (-e sin c, cos c, 0)
    esa = e * sa
    mji = ca * R[..., j, i] - esa * R[..., k, i]
    mjj = ca * R[..., j, j] - esa * R[..., k, j]
    c = np.arctan2(-e * mji, mjj)
    tilt = np.arctan2(np.hypot(R[..., 0, 2], R[..., 1, 2]), R[..., 2, 2])

    s = frame.rotation
    outer = np.multiply(a, s * _RAD)
    middle = np.multiply(b, s * _RAD)
    yaw = _wrap360(np.multiply(c, s * _RAD))
    if frame._restrict_outer:
        middle = _wrap180(middle)
        # degree conversion can round a value just under 90 up to 90: take the other solution
        top = outer >= 90.0
        if top.any():
            outer = np.where(top, outer - 180.0, outer)
            middle = np.where(top, _wrap180(180.0 - middle), middle)
            yaw = np.where(top, _wrap360(yaw + 180.0), yaw)
    else:
        outer = _wrap180(outer)
    return outer, middle, yaw, np.multiply(tilt, _RAD)


def _compass(frame: Frame, yaw: np.ndarray) -> np.ndarray:
    """Compass heading ρ from yaw ψ: ρ = ψ (Eq 2.6.4, 3.6.4) or ρ = -ψ mod 360 (Eq 4.6.8)."""
    return yaw if frame.compass > 0 else _wrap360(-yaw)


def _as_angles(frame: Frame, outer, middle, yaw, tilt, dtype, bad) -> Angles:
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    out = [np.asarray(v, dtype=dtype) for v in (roll, pitch, yaw, _compass(frame, yaw), tilt)]
    if bad is not None:
        for v in out:
            v[bad] = np.nan
    return Angles(*out)


def angles_from_matrix(frame: Frame, R, continuous: bool = False, previous=None) -> Angles:
    """Roll, pitch, yaw, compass and tilt (degrees) from global->sensor matrices ``(..., 3, 3)``.

    Sections 2.6, 3.6 and 4.6: the result is the Euler solution in the frame's ranges (NOTES
    table). ``frame.matrix(*angles[:3])`` gives ``R`` back to rounding, also at and near gimbal
    lock, where the outer angle (NED and Windows 8 roll, Android pitch) is 0 at exact lock and yaw
    carries the free rotation. Works on slightly non-orthonormal input (no ``asin``): the angles
    stay finite and in range. A sample with a NaN or infinite element gives NaN in all five outputs.

    With ``continuous=True`` axis 0 is time: each sample takes whichever of its two Euler solutions
    (:func:`alternate`) is nearer the previous sample, and 360-degree jumps are unwrapped, so the
    traces have no jumps (the ranges then no longer apply, and compass follows yaw the same way).
    ``previous`` is the last (roll, pitch, yaw) of an earlier chunk of the same series, so that a
    long series processed in chunks gives the same traces as in one piece.
    """
    R = _arrays.as_matrices(R, "R")
    dtype = R.dtype
    bad = ~_arrays.finite_rows(R, 2)
    bad = bad if bad.any() else None
    with np.errstate(invalid="ignore", divide="ignore"):
        outer, middle, yaw, tilt = _natural_angles(frame, R.astype(np.float64, copy=False))
        if continuous:
            outer, middle, yaw = _continuous(frame, outer, middle, yaw, previous, bad)
    if continuous:
        compass = yaw if frame.compass > 0 else -yaw
        roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
        out = [np.asarray(v, dtype=dtype) for v in (roll, pitch, yaw, compass, tilt)]
        if bad is not None:
            for v in out:
                v[bad] = np.nan
        return Angles(*out)
    return _as_angles(frame, outer, middle, yaw, tilt, dtype, bad)


def angles_from_quaternion(frame: Frame, q, continuous: bool = False, previous=None) -> Angles:
    """:func:`angles_from_matrix` of the quaternions ``(..., 4)`` (scalar first, normalised first)."""
    from .quaternion import matrix_from_quaternion

    return angles_from_matrix(frame, matrix_from_quaternion(q), continuous=continuous, previous=previous)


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
    branch = np.concatenate([np.zeros_like(flips[:1]), np.cumsum(flips, axis=0) % 2 == 1])
    chosen = np.where(branch, alt, nat)
    # unwrap by whole turns counted in integers, so that chunked and whole series agree bit for bit
    turns = np.rint((chosen[:, :-1] - chosen[:, 1:]) / 360.0)
    turns = np.concatenate([np.zeros_like(turns[:, :1]), np.cumsum(turns, axis=1)], axis=1)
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
