"""The same physical orientation and the same readings, written in another coordinate system.

A system is a :class:`~sensorframes.Frame` or an earth-aligned axis name of three letters from
N, S, E, W, U, D (``"NED"``, ``"ENU"``, ``"NWU"``, ...; see :func:`sensorframes.earth_axes`): the
earth directions of the sensor x, y, z axes when the device is at the identity orientation, which
are also the directions of that system's global axes. Going from ``src`` to ``dst`` relabels both
the sensor axes and the global axes with the fixed matrix::

    C[r, c] = (earth direction of dst axis r) . (earth direction of src axis c)

so that a vector becomes ``v_dst = C @ v_src`` and a global->sensor matrix becomes
``R_dst = C @ R_src @ C.T`` (NOTES: ``R_enu = P @ R_ned @ P.T``). Euler angles are then read in
the destination frame's own convention (``frame.angles``), e.g. NED (roll 0, pitch 10, yaw 30) is
Android (roll 0, pitch -10, yaw 30) and Windows 8 (roll 0, pitch 10, yaw 330, compass 30).

A string is always an axis name here (so ``"NED"`` names axes, without an accelerometer sign);
pass the frame object (``sensorframes.NED``) for a frame. A longer string such as ``"android"``
is looked up with :func:`sensorframes.frame`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays
from .frames import FRAMES, AccelerometerSign, Frame, earth_axes, frame
from .quaternion import quat_normalize

System = Frame | str
Kind = Literal["accelerometer", "magnetometer", "gyroscope"]
_KINDS = ("accelerometer", "magnetometer", "gyroscope")


def _resolve(system: System, name: str) -> tuple[np.ndarray, AccelerometerSign | None]:
    """(earth rows, accelerometer sign or None) of a frame or an axis name."""
    if isinstance(system, Frame):
        return system.earth, system.accelerometer
    if isinstance(system, str) and len(system) == 3:
        try:
            return earth_axes(system), None
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    if isinstance(system, str):
        f = frame(system)
        return f.earth, f.accelerometer
    raise TypeError(f"{name} must be a Frame or an axis name such as 'NED', got {type(system).__name__}")


def _missing_sign(label: str, given: str) -> str:
    """What to pass instead when an axis name brings no accelerometer sign (a frame name is read as axes)."""
    text = (f"{label} is required for accelerometer readings in axes given by letters ({label[:3]}={given!r} "
            f"is read as the axis letters {given.upper()}, which carry no accelerometer sign): pass "
            f"{label}='gravity' or {label}='acceleration'")
    if given.lower() in FRAMES:
        name = given.lower()
        text += f", or the frame itself, sf.{name.upper()} or sf.frame({name!r}), which brings its own sign"
    return text + "; there is no default"


def conversion_matrix(src: System, dst: System) -> np.ndarray:
    """The 3x3 matrix C with ``v_dst = C @ v_src`` (``C[r, c]`` = dst axis r . src axis c).

    Parameters
    ----------
    src, dst : Frame or str
        A Frame (brings its accelerometer sign); three axis letters such as ``"NWU"``, the earth
        directions of sensor x, y, z at identity (always axes, no sign: ``"ned"`` too); or a
        longer frame name such as ``"android"``.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        A signed permutation (rotation, det +1); ``R_dst = C @ R_src @ C.T`` for orientations.
    """
    e_src, _ = _resolve(src, "src")
    e_dst, _ = _resolve(dst, "dst")
    return e_dst @ e_src.T


def convert_vector(
    v: ArrayLike,
    src: System,
    dst: System,
    kind: Kind,
    src_sign: AccelerometerSign | None = None,
    dst_sign: AccelerometerSign | None = None,
) -> np.ndarray:
    """Readings ``(..., 3)`` of one sensor in ``src`` axes, re-expressed in ``dst`` axes.

    ``kind="magnetometer"`` and ``kind="gyroscope"`` transform as ``C @ v``. A gyroscope reads
    the angular velocity by the right-hand rule about each of its axes in every one of these
    systems (Android's real gyroscope does too): the note's "anticlockwise" Android convention is
    about the sign of its Euler angles only, not about gyroscope readings.

    ``kind="accelerometer"`` also multiplies by the ratio of the accelerometer signs
    (``"gravity"`` or ``"acceleration"``, section 1.2): a Frame brings its own sign, which
    ``src_sign``/``dst_sign`` override; an axis name has none, so the sign must be given —
    there is no guess, a missing one raises ``ValueError``. For example x-io (NWU,
    acceleration-positive) ``(ax, ay, az)`` is ``(-ax, ay, az)`` in the note's NED.

    Parameters
    ----------
    v : array_like, shape (..., 3)
        Readings along the ``src`` sensor axes, any units (kept: g stays g, uT stays uT).
    src, dst : Frame or str
        As for :func:`conversion_matrix`.
    kind : {"accelerometer", "magnetometer", "gyroscope"}
    src_sign, dst_sign : {"gravity", "acceleration"}, optional
        Accelerometer only: ``"gravity"`` (a still axis pointing down reads +1 g) or
        ``"acceleration"`` (pointing up reads +1 g); override a Frame's own sign, required for
        axis letters.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The same readings along the ``dst`` axes (``C @ v``, negated for an accelerometer whose
        sign changes); float32 stays float32.

    Raises
    ------
    ValueError
        Unknown ``kind`` or axis letters; an accelerometer sign missing (never guessed) or invalid;
        ``src_sign``/``dst_sign`` given for another kind.
    TypeError
        ``src`` or ``dst`` is neither a Frame nor a string.
    """
    if kind not in _KINDS:
        raise ValueError(f"kind must be one of {', '.join(_KINDS)}, got {kind!r}")
    e_src, s_src = _resolve(src, "src")
    e_dst, s_dst = _resolve(dst, "dst")
    v = _arrays.as_vectors(v, "v", 3)
    C = e_dst @ e_src.T
    if kind == "accelerometer":
        s_src = src_sign or s_src
        s_dst = dst_sign or s_dst
        for label, sign, given in (("src_sign", s_src, src), ("dst_sign", s_dst, dst)):
            if sign is None:
                raise ValueError(_missing_sign(label, given))
            if sign not in ("gravity", "acceleration"):
                raise ValueError(f"{label} must be 'gravity' or 'acceleration', got {sign!r}")
        if s_src != s_dst:
            C = -C
    elif src_sign is not None or dst_sign is not None:
        raise ValueError(f"src_sign/dst_sign apply to accelerometer readings only, not {kind}")
    # C is a signed permutation (each axis is one earth direction): a gather and a sign flip
    source = np.argmax(np.abs(C), axis=1)
    return v[..., source] * C[np.arange(3), source].astype(v.dtype)


def convert_matrix(R: ArrayLike, src: System, dst: System) -> np.ndarray:
    """Global->sensor matrices ``(..., 3, 3)`` of ``src`` as matrices of ``dst``: ``C @ R @ C.T``.

    The same physical orientation with both sensor and global axes relabelled (NOTES:
    ``R_enu = P @ R_ned @ P.T``); read its angles with ``dst.angles``, e.g. NED (roll 0, pitch 10,
    yaw 30) is Android (0, -10, 30) and Windows 8 (0, 10, 330, compass 30).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices (``v_sensor = R @ v_global``) in ``src`` axes.
    src, dst : Frame or str
        A Frame (brings its accelerometer sign); three axis letters such as ``"NWU"``, the earth
        directions of sensor x, y, z at identity (always axes, no sign: ``"ned"`` too); or a
        longer frame name such as ``"android"``.
        Accelerometer signs play no part here.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Global->sensor matrices in ``dst`` axes, ``C @ R @ C.T`` (C of :func:`conversion_matrix`).
    """
    R = _arrays.as_matrices(R, "R")
    C = conversion_matrix(src, dst).astype(R.dtype)
    return np.einsum("ab,...bc,dc->...ad", C, R, C)


def convert_quaternion(q: ArrayLike, src: System, dst: System) -> np.ndarray:
    """Scalar-first quaternions ``(..., 4)`` of ``src`` as quaternions of ``dst`` (q0 >= 0).

    The quaternion of :func:`convert_matrix` of the quaternion's matrix, without forming it: with C the
    signed permutation of :func:`conversion_matrix` (a rotation, det +1), ``C R Cᵀ`` is the rotation by
    the same angle about the relabelled axis, whose quaternion is ``(q0, C @ (q1, q2, q3))``; so the
    result is the normalised input relabelled, exactly.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Global->sensor quaternions (q0, q1, q2, q3), scalar first, in ``src`` axes; any sign,
        any non-zero norm.
    src, dst : Frame or str
        As for :func:`conversion_matrix`.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Unit quaternions, scalar first, q0 >= 0, of the same orientation in ``dst`` axes; NaN for
        a zero or non-finite quaternion.
    """
    q = quat_normalize(q)  # unit, q0 >= 0; NaN for a zero or non-finite quaternion
    C = conversion_matrix(src, dst)
    source = np.argmax(np.abs(C), axis=1)  # dst axis r is src axis source[r] times its sign
    out = np.empty_like(q)
    out[..., 0] = q[..., 0]
    out[..., 1:] = q[..., 1 + source] * C[np.arange(3), source].astype(q.dtype)
    return out
