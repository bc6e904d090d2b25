"""Euler angles <-> orientation matrices and quaternions, for any frame of the table.

Every frame writes its orientation matrix (global->sensor, ``v_sensor = R @ v_global``) as a
product of three elementary rotations, outermost first and yaw (about z) last::

    R = P_i(a) P_j(b) P_z(c)

where ``P_n(t)`` is the frame rotation ("clockwise looking along +n") of the note's Eq 2.2.1-2.2.3,
``(i, j)`` are the frame's outer and middle axes and ``(a, b, c) = s * (outer, middle, yaw)`` with
``s = -1`` for a frame whose positive rotations are anticlockwise (Android, Eq 3.2.1-3.2.3). With
the parity ``e`` of the axis permutation ``(i, j, z)`` (+1 for x,y,z; -1 for y,x,z) the note's three
matrices Eq 2.2.5, 3.2.5 and 4.2.5 are one formula, and so are its quaternions Eq 2.3.6-9, 3.3.6-9
and 4.3.6-9. The frame table (``frames.py``) supplies ``i``, ``j``, ``s``, ``e`` (``outer_axis``,
``middle_axis``, ``rotation``, ``parity``), which angle is the outer one and which angle is
range-restricted; nothing here names a particular system.

Extraction (sections 2.6, 3.6, 4.6) is done in two steps so that it stays exact at gimbal lock:
the outer angle comes from the matrix's z column, then the middle and yaw angles from the rotation
left once the outer rotation is undone (``P_i(a)^T R = P_j(b) P_z(c)``). At exact gimbal lock the
outer angle is 0 and yaw carries the whole free rotation.

The batch work is done by the block kernels of ``_euler_kernels`` (each with a per-sample
``math`` reference there); the range, other-solution and compass rules are those of ``_angles``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import _angles, _arrays
from .kernels import backends as _backends
from .kernels import euler as _kernels
from .quaternion import matrix_from_quaternion

if TYPE_CHECKING:
    from .frames import Frame

class Angles(NamedTuple):
    """Euler angles, compass heading and tilt, in degrees, arrays of the input's leading shape.

    Attributes
    ----------
    roll, pitch, yaw : numpy.ndarray
        Euler angles in the frame's convention and ranges (NOTES table: NED roll [-180, 180), pitch
        [-90, 90]; Android roll [-90, 90], pitch [-180, 180); Windows 8 roll [-90, 90), pitch
        [-180, 180); yaw [0, 360)) unless computed with ``continuous=True``.
    compass : numpy.ndarray
        Heading ρ in [0, 360) (ψ or 360-ψ by frame).
    tilt : numpy.ndarray
        Angle χ between the sensor z axis and the vertical, in [0, 180] (Eq 2.6.7, 3.6.7, 4.6.9).
    """

    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    compass: np.ndarray
    tilt: np.ndarray


# ---------------------------------------------------------------------------------------------
# angles -> matrix, quaternion


def _degrees(roll, pitch, yaw, dtype):
    """The three angles as real arrays of ``dtype``, reduced exactly into (-360, 360) degrees.

    ``np.fmod`` in degrees is exact, so a huge angle (1e20) gives the matrix of its remainder (280)
    instead of the rounding noise of ``1e20 * pi/180``; angles inside the range are unchanged.
    """
    return tuple(_arrays.reduce_degrees(_arrays.as_real(v, n, dtype))
                 for v, n in ((roll, "roll"), (pitch, "pitch"), (yaw, "yaw")))


def _internal_angles(frame: Frame, roll, pitch, yaw, dtype):
    """(a, b, c) in radians: s * (outer, middle, yaw), each reduced in degrees first (:func:`_degrees`)."""
    roll, pitch, yaw = _degrees(roll, pitch, yaw, dtype)
    _arrays.broadcast_shape(roll=roll.shape, pitch=pitch.shape, yaw=yaw.shape)
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    scale = dtype.type(frame.rotation * _arrays.DEG)
    return outer * scale, middle * scale, yaw * scale


def matrix_from_angles(frame: Frame, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> np.ndarray:
    """Global->sensor orientation matrix of ``frame`` from Euler angles in degrees.

    Eq 2.2.5 (NED), 3.2.5 (Android, with the NOTES erratum for element zy), 4.2.5 (Windows 8).
    Computed block by block, in place.

    Parameters
    ----------
    frame : Frame
        The coordinate system (its rotation sense, Euler sequence and outer angle).
    roll, pitch, yaw : array_like
        Degrees, in ``frame``'s convention; any real values (no range is enforced: each is reduced
        exactly modulo 360 in degrees first, so 1e20 gives the matrix of 280); they broadcast
        against each other.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R`` with ``v_sensor = R @ v_global`` (global axes: ``frame.axes``). float32 in gives
        float32, else float64. A sample with a NaN or infinite angle gives a NaN matrix.
    """
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    roll, pitch, yaw = _degrees(roll, pitch, yaw, dtype)
    shape = _arrays.broadcast_shape(roll=roll.shape, pitch=pitch.shape, yaw=yaw.shape)
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    flat = [np.broadcast_to(v, shape).reshape(-1) for v in (outer, middle, yaw)]
    n = flat[0].shape[0]
    R = np.empty((n, 3, 3), dtype=dtype)
    size = min(n, _arrays.BLOCK)
    t = np.empty((20, size), dtype=dtype)
    scale = dtype.type(frame.rotation * _arrays.DEG)
    with np.errstate(invalid="ignore"):
        for lo in range(0, n, _arrays.BLOCK):
            hi = min(n, lo + _arrays.BLOCK)
            tm = t if hi - lo == size else t[:, : hi - lo]
            for v, a in zip(flat, tm[:3]):
                np.multiply(v[lo:hi], scale, out=a)
            _kernels.matrix_block(frame, R[lo:hi], tm)
    return R.reshape(shape + (3, 3))


def _nan_where_not_finite(out: np.ndarray, a, b, c) -> np.ndarray:
    """NaN in every element of a sample whose angles are not all finite."""
    bad = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))
    if bad.any():
        out[bad] = np.nan
    return out


def quaternion_from_angles(frame: Frame, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> np.ndarray:
    """Scalar-first orientation quaternion of ``frame`` from Euler angles in degrees, q0 >= 0.

    ``q = q_z(c) q_j(b) q_i(a)``: Eq 2.3.6-9 (NED), 3.3.6-9 (Android), 4.3.6-9 (Windows 8), up to
    the overall sign, which is chosen so that q0 >= 0 (the same orientation).

    Parameters
    ----------
    frame : Frame
        The coordinate system.
    roll, pitch, yaw : array_like
        Degrees, in ``frame``'s convention; they broadcast against each other.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternion (q0, q1, q2, q3), q0 >= 0, of the global->sensor orientation: its matrix
        (:func:`sensorframes.matrix_from_quaternion`) is :func:`matrix_from_angles`. NaN where an
        angle is NaN or infinite.
    """
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    a, b, c = _internal_angles(frame, roll, pitch, yaw, dtype)
    a, b, c = np.broadcast_arrays(a * 0.5, b * 0.5, c * 0.5)
    with np.errstate(invalid="ignore"):
        ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    i, j, k, e = frame.outer_axis, frame.middle_axis, 2, frame.parity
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


def _finish(frame: Frame, outs, dtype, continuous: bool, previous) -> Angles:
    outer, middle, yaw, compass, tilt = outs
    if continuous:
        bad = np.isnan(tilt)  # tilt is NaN exactly for the non-finite samples
        bad = bad if bad.any() else None
        with np.errstate(invalid="ignore"):
            outer, middle, yaw = _continuous(frame, *(v.astype(np.float64) for v in (outer, middle, yaw)),
                                             previous, bad)
        compass = _angles.compass(frame, yaw, continuous=True)
        outer, middle, yaw, compass = (np.asarray(v, dtype=dtype) for v in (outer, middle, yaw, compass))
        if bad is not None:
            for v in (outer, middle, yaw, compass):
                v[bad] = np.nan
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    return Angles(roll, pitch, yaw, compass, tilt)


def angles_from_matrix(
    frame: Frame, R: ArrayLike, continuous: bool = False, previous: Sequence[ArrayLike] | None = None
) -> Angles:
    """Roll, pitch, yaw, compass and tilt (degrees) from global->sensor matrices ``(..., 3, 3)``.

    Sections 2.6, 3.6 and 4.6. ``frame.matrix(*angles[:3])`` gives ``R`` back to rounding, also at
    and near gimbal lock, where the outer angle (NED and Windows 8 roll, Android pitch) is 0 at exact
    lock and yaw carries the free rotation. Works on slightly non-orthonormal input (no ``asin``):
    the angles stay finite and in range.

    Parameters
    ----------
    frame : Frame
        The coordinate system whose convention and ranges the angles are read in.
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices (``v_sensor = R @ v_global``) of ``frame``.
    continuous : bool
        False: the Euler solution in the frame's ranges (NOTES table). True: axis 0 is time; each
        sample takes whichever of its two Euler solutions (:func:`alternate`) is nearer the previous
        sample, and 360-degree jumps are unwrapped, so the traces have no jumps (the ranges then no
        longer apply, and compass follows yaw the same way).
    previous : sequence of array_like, optional
        With ``continuous``: the last (roll, pitch, yaw) of an earlier chunk of the same series, so
        that a long series processed in chunks gives the same traces as in one piece.

    Returns
    -------
    Angles
        ``(roll, pitch, yaw, compass, tilt)`` in degrees, each of shape ``(...)``. A sample with a
        NaN or infinite element gives NaN in all five outputs. float32 input is computed in float32
        (angles to ~1e-5 degree-consistent rounding), everything else in float64.
    """
    R = _arrays.as_matrices(R, "R")
    previous = _previous(previous)
    if R.ndim == 2 and R.dtype == np.float64 and not continuous:
        return Angles(*(np.array(v) for v in _kernels.angles_one(frame, R)))
    outs = _backends.matrix_angles(frame, R)
    return _finish(frame, outs, R.dtype, continuous, previous)


def angles_from_quaternion(
    frame: Frame, q: ArrayLike, continuous: bool = False, previous: Sequence[ArrayLike] | None = None
) -> Angles:
    """:func:`angles_from_matrix` of the quaternions ``(..., 4)`` (scalar first, normalised first).

    The matrix elements the angles need are built block by block and never held in full.

    Parameters
    ----------
    frame : Frame
        The coordinate system whose convention and ranges the angles are read in.
    q : array_like, shape (..., 4)
        Global->sensor quaternions of ``frame``, scalar first, any sign and non-zero norm.
    continuous, previous
        As for :func:`angles_from_matrix`.

    Returns
    -------
    Angles
        As :func:`angles_from_matrix` of ``matrix_from_quaternion(q)``, degrees.
    """
    q = _arrays.as_vectors(q, "q", 4)
    previous = _previous(previous)
    if q.ndim == 1:
        return angles_from_matrix(frame, matrix_from_quaternion(q), continuous=continuous, previous=previous)
    outs = _backends.quaternion_angles(frame, q)
    return _finish(frame, outs, q.dtype, continuous, previous)


def alternate(frame: Frame, angles: Sequence[ArrayLike]) -> Angles:
    """The other Euler solution of the same orientation (Eq 2.5.1, 3.5.1, 4.5.1).

    In the frame's own terms: outer + 180, 180 - middle, yaw + 180, i.e. NED and Windows 8
    (roll + 180, 180 - pitch, yaw + 180), Android (180 - roll, pitch + 180, yaw + 180).

    Parameters
    ----------
    frame : Frame
        The coordinate system.
    angles : Angles or sequence of array_like
        (roll, pitch, yaw[, compass, tilt]) in degrees; they broadcast.

    Returns
    -------
    Angles
        Roll and pitch in [-180, 180), yaw and compass in [0, 360), degrees (the other solution is
        outside the frame's ranges where the given one is inside them); tilt is unchanged (computed
        from the angles when not given). A non-finite angle gives NaN in every output of that sample.
    """
    roll, pitch, yaw = tuple(angles)[:3]
    dtype = _arrays.result_dtype(roll, pitch, yaw)
    roll, pitch, yaw = np.broadcast_arrays(*_degrees(roll, pitch, yaw, dtype))
    outer, middle = (roll, pitch) if frame.outer == "roll" else (pitch, roll)
    with np.errstate(invalid="ignore"):  # inf input: NaN below, no warning
        outer2, middle2, yaw2 = _angles.other_solution(outer, middle, yaw)
        outer2, middle2, yaw2 = _angles.wrap180(outer2), _angles.wrap180(middle2), _angles.wrap360(yaw2)
    if len(tuple(angles)) >= 5:
        tilt = _arrays.as_real(tuple(angles)[4], "tilt", dtype)
    else:
        tilt = np.degrees(np.arccos(np.clip(matrix_from_angles(frame, roll, pitch, yaw)[..., 2, 2], -1, 1)))
    roll2, pitch2 = (outer2, middle2) if frame.outer == "roll" else (middle2, outer2)
    out = [np.array(v, dtype=dtype) for v in (roll2, pitch2, yaw2, _angles.compass(frame, yaw2), tilt)]
    bad = ~(np.isfinite(roll) & np.isfinite(pitch) & np.isfinite(yaw))
    if bad.any():  # a non-finite angle: NaN in every output of that sample
        out = [np.where(bad, np.nan, np.broadcast_to(v, bad.shape)).astype(dtype) for v in out]
    return Angles(*out)


def _previous(previous):
    """``previous`` checked at the entry (real arrays: masked or complex refused, even for an empty chunk)."""
    if previous is None:
        return None
    values = tuple(previous)
    if len(values) < 3:
        raise ValueError(f"previous must hold (roll, pitch, yaw), got {len(values)} values")
    return tuple(_arrays.as_real(v, n, np.dtype(np.float64))
                 for v, n in zip(values[:3], ("previous roll", "previous pitch", "previous yaw")))


def _continuous(frame: Frame, outer, middle, yaw, previous, bad):
    """Pick, sample by sample, the Euler solution nearest the previous one, then unwrap (axis 0).

    Whether sample t takes the same branch as sample t-1 depends only on the two natural
    solutions (the distance between "same" and "other" pairs is symmetric), so the branch of each
    sample is a cumulative parity of flips: no loop over samples.
    """
    nat = np.stack(np.broadcast_arrays(outer, middle, yaw))  # (3, N, ...)
    if nat.ndim == 1:
        nat = nat[:, None]
    if nat.shape[1] == 0:  # an empty chunk: nothing to continue
        return outer, middle, yaw
    start = 0
    if previous is not None:
        p_roll, p_pitch, p_yaw = (_arrays.as_real(v, "previous", np.dtype(np.float64)) for v in tuple(previous)[:3])
        p_outer, p_middle = (p_roll, p_pitch) if frame.outer == "roll" else (p_pitch, p_roll)
        prev = np.stack(np.broadcast_arrays(p_outer, p_middle, p_yaw, nat[0, 0]))[:3, None]
        nat = np.concatenate([prev, nat], axis=1)
        # a previous chunk that ended on an invalid sample: the trace restarts at the next valid one
        chunk_shape = (nat.shape[1] - 1,) + nat.shape[2:]
        chunk_bad = np.zeros(chunk_shape, dtype=bool) if bad is None else np.reshape(bad, chunk_shape)
        bad = np.concatenate([~np.isfinite(prev[:, 0]).all(axis=0)[None], chunk_bad])
        bad = bad if bad.any() else None
        start = 1
    if bad is not None:
        nat = _fill_gaps(nat, bad)
    alt = np.stack(_angles.other_solution(nat[0], nat[1], nat[2]))
    same = (_angles.wrap180(nat[:, 1:] - nat[:, :-1]) ** 2).sum(axis=0)
    other = (_angles.wrap180(alt[:, 1:] - nat[:, :-1]) ** 2).sum(axis=0)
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
