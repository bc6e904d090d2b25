"""Windows sensor API conventions (``OrientationSensor``, ``Inclinometer``), vectorised.

Windows 8 reports orientation **sensor->world**: its ``SensorQuaternion`` and
``SensorRotationMatrix`` are the conjugate and the transpose of this project's global->sensor
:data:`sensorframes.WIN8` quaternion and matrix (the note, end of section 4.6; NOTES,
"Conventions elsewhere"). Its ``Inclinometer`` gives pitch, roll and yaw in degrees in the
Microsoft ranges quoted in section 4.5: -180 <= pitch < 180, -90 <= roll < 90, 0 <= yaw < 360,
where yaw turns the opposite way to the compass heading (ρ = 360 - ψ, Eq 4.6.8).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _arrays
from ..frames import WIN8
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix


def orientation_sensor(R: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(quaternion_wxyz, matrix)`` as Windows' ``OrientationSensor`` reports them for WIN8 matrices R.

    ``R`` is ``(..., 3, 3)`` global->sensor (:data:`sensorframes.WIN8`, ENU world). Returns, as
    the note states for the Microsoft specification (end of section 4.6), the conjugate of the
    project's quaternion, ``(W, X, Y, Z)`` with W >= 0, and the transpose ``R.T``, the
    sensor->world matrix (column n is sensor axis n in East, North, Up coordinates). The two are
    related by the note's quaternion-to-matrix formula (:func:`sensorframes.matrix_from_quaternion`
    of the Windows quaternion is the Windows matrix). Read as a Hamilton rotation ``q v q*`` of a
    vector, the Windows quaternion maps world coordinates to sensor coordinates (its usual active
    matrix is R); ``q* v q`` maps sensor to world.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices of :data:`sensorframes.WIN8` (``v_sensor = R @ v_global``, ENU world).

    Returns
    -------
    quaternion_wxyz : numpy.ndarray, shape (..., 4)
        Windows ``SensorQuaternion`` (W, X, Y, Z), scalar first, W >= 0: ``conj(q)`` of the
        project's quaternion of R; NaN where R is not a rotation (as
        :func:`sensorframes.quaternion_from_matrix`).
    matrix : numpy.ndarray, shape (..., 3, 3)
        Windows ``SensorRotationMatrix``, sensor->world: ``R.T``.
    """
    R = _arrays.as_matrices(R, "R")
    q = quaternion_from_matrix(R)
    q[..., 1:] *= -1
    return q, np.swapaxes(R, -1, -2).copy()


def from_orientation_sensor(quaternion_wxyz: ArrayLike) -> np.ndarray:
    """WIN8 global->sensor matrices from Windows ``SensorQuaternion`` values ``(..., 4)`` (W, X, Y, Z).

    The inverse of :func:`orientation_sensor`'s quaternion.

    Parameters
    ----------
    quaternion_wxyz : array_like, shape (..., 4)
        Windows quaternions, scalar first (sensor->world, the conjugate of the project's); any
        sign, any non-zero norm.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Global->sensor matrices of :data:`sensorframes.WIN8` (``v_sensor = R @ v_global``); NaN
        for a zero or non-finite quaternion.
    """
    q = _arrays.as_vectors(quaternion_wxyz, "quaternion_wxyz", 4).copy()
    q[..., 1:] *= -1
    return matrix_from_quaternion(q)


def inclinometer(R: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(pitch, roll, yaw)`` in degrees as Windows' ``Inclinometer`` reports them, from WIN8 matrices.

    The note's Windows 8 Euler angles (Eq 4.2.5, extraction section 4.6) in the Microsoft ranges:
    pitch about x in [-180, 180) (positive with the top raised), roll about y in [-90, 90),
    yaw about z in [0, 360), with compass heading 360 - yaw.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices of :data:`sensorframes.WIN8` (``v_sensor = R @ v_global``).

    Returns
    -------
    pitch, roll, yaw : numpy.ndarray, shape (...)
        Degrees, in this order (Windows' order, not roll-first): pitch in [-180, 180), roll in
        [-90, 90), yaw in [0, 360) (compass heading = 360 - yaw, mod 360). NaN where R has a NaN
        or infinite element.
    """
    a = WIN8.angles(R)
    return a.pitch, a.roll, a.yaw
