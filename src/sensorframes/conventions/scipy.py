"""SciPy ``Rotation`` interoperability (SciPy is an optional extra, imported only when used).

SciPy's ``Rotation`` is an active rotation with scalar-last quaternions. This project's matrices
are global->sensor (``v_sensor = R @ v_global``), so the same orientation is
``Rotation.from_matrix(R.T)`` (NOTES, "Conventions elsewhere"), whose ``apply`` maps vectors in
sensor coordinates to global coordinates. :func:`euler_sequence` tells how a frame's
(roll, pitch, yaw) map to ``from_euler``/``as_euler``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .. import _arrays
from ..frames import Frame

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation


def to_scipy(R: ArrayLike) -> Rotation:
    """``scipy.spatial.transform.Rotation`` of global->sensor matrices ``(..., 3, 3)``.

    (SciPy 1.17 takes any leading shape; older SciPy accepts ``(3, 3)`` or ``(N, 3, 3)`` only.)

    ``Rotation.from_matrix(R.T)``: its ``apply`` maps sensor coordinates to global coordinates.
    Works for any frame (the matrix is the frame's own). SciPy must be installed
    (``pip install sensorframes[scipy]``).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices (``v_sensor = R @ v_global``) of any frame.

    Returns
    -------
    scipy.spatial.transform.Rotation
        The same orientation as an active rotation (sensor->global); ``as_quat()`` is scalar last
        (x, y, z, w), the project's quaternion numbers reordered, up to sign.

    Raises
    ------
    ImportError
        SciPy is not installed.
    ValueError
        ``R`` is not of shape (..., 3, 3).
    """
    from scipy.spatial.transform import Rotation

    R = _arrays.as_matrices(R, "R")
    return Rotation.from_matrix(np.swapaxes(R, -1, -2))


def from_scipy(rotation: Rotation) -> np.ndarray:
    """Global->sensor matrices ``(..., 3, 3)`` of a SciPy ``Rotation``: ``rotation.as_matrix()`` transposed.

    The inverse of :func:`to_scipy`.

    Parameters
    ----------
    rotation : scipy.spatial.transform.Rotation
        An active rotation mapping sensor coordinates to global coordinates (single or stacked).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Global->sensor matrices (``v_sensor = R @ v_global``), float64, in whichever frame's axes
        the rotation was written.
    """
    return np.swapaxes(rotation.as_matrix(), -1, -2)


class EulerSequence(NamedTuple):
    """How a frame's (roll, pitch, yaw) map to SciPy Euler angles.

    ``Rotation.from_euler(seq, [s * angle[name] for name, s in zip(order, signs)], degrees=True)``
    is ``to_scipy(frame.matrix(roll, pitch, yaw))``, and ``as_euler(seq, degrees=True)`` gives
    those values back (in SciPy's ranges, not the frame's).
    """

    seq: str
    order: tuple[str, str, str]
    signs: tuple[int, int, int]


def euler_sequence(frame: Frame) -> EulerSequence:
    """The SciPy intrinsic Euler sequence equivalent to ``frame``'s angles (read from the table).

    ``R = P_outer P_middle P_z`` (global->sensor) is ``R.T = Rz Rmiddle Router`` as active
    rotations: intrinsic ``"Z" + middle + outer`` with (yaw, middle, outer) multiplied by the
    frame's rotation sign. NED: ``"ZYX"`` (yaw, pitch, roll); Android: ``"ZYX"`` with
    (-yaw, -roll, -pitch); Windows 8: ``"ZXY"`` (yaw, pitch, roll).

    Parameters
    ----------
    frame : Frame
        Any row of :data:`sensorframes.FRAMES` (read: ``sequence``, ``outer``, ``rotation``).

    Returns
    -------
    EulerSequence
        ``seq`` (intrinsic, upper case, for ``degrees=True`` use), ``order`` (the frame's angle
        names in SciPy's order) and ``signs`` (+1 or -1 per angle).
    """
    middle = "roll" if frame.outer == "pitch" else "pitch"
    seq = "Z" + frame.sequence[1].upper() + frame.sequence[0].upper()
    s = int(frame.rotation)
    return EulerSequence(seq, ("yaw", middle, frame.outer), (s, s, s))


def angles_to_scipy(frame: Frame, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> Rotation:
    """SciPy ``Rotation`` from a frame's Euler angles in degrees, via :func:`euler_sequence`.

    Parameters
    ----------
    frame : Frame
        The frame whose convention the angles are in.
    roll, pitch, yaw : array_like
        Euler angles in degrees (any real values, reduced exactly modulo 360 first); they broadcast
        against each other.

    Returns
    -------
    scipy.spatial.transform.Rotation
        Equal to ``to_scipy(frame.matrix(roll, pitch, yaw))`` (sensor->global active rotation).

    Raises
    ------
    ImportError
        SciPy is not installed.
    TypeError
        An angle array that is masked, complex or not numeric.
    """
    from scipy.spatial.transform import Rotation

    es = euler_sequence(frame)
    # real arrays (masked, complex, strings refused), reduced exactly modulo 360 in degrees before
    # SciPy turns them into radians, as Frame.matrix does
    values = {name: _arrays.reduce_degrees(_arrays.as_real(v, name, np.dtype(np.float64)))
              for name, v in (("roll", roll), ("pitch", pitch), ("yaw", yaw))}
    angles = np.stack(np.broadcast_arrays(*(s * values[n] for n, s in zip(es.order, es.signs))), axis=-1)
    return Rotation.from_euler(es.seq, angles, degrees=True)
