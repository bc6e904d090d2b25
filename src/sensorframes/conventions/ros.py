"""ROS's conventions, stated once: the world ENU and the body FLU of REP-103, the messages of REP-145.

The project's frames (:data:`sensorframes.FRAMES`) write an orientation as the global->sensor matrix
``R`` of the frame's own earth and sensor axes (``v_sensor = R @ v_global``). ROS writes it otherwise:

* REP-103 ("Standard Units of Measure and Coordinate Conventions"): the world is ENU (x east, y north,
  z up) and a body is FLU (x forward, y left, z up); SI units (m/s², rad/s, tesla); right-handed rates.
* ``geometry_msgs/Quaternion`` holds ``x, y, z, w`` (scalar last), and ``sensor_msgs/Imu``'s orientation
  is the body's attitude in the world: ``v_world = q v_body q*`` (world<-body).
* REP-145 ("Conventions for IMU Sensor Drivers"): ``linear_acceleration`` is the specific force (an IMU
  at rest reads +9.81 m/s² up, the reaction to gravity), angular velocity in rad/s in the body axes.
* ``sensor_msgs/Imu``'s comments: a covariance of all zeros means "unknown"; element 0 set to -1 means the
  field itself is absent (e.g. no orientation estimate).

The body's forward axis is the sensor axis that points north when the device lies flat pointing north (the
NED frame's sensor x, whatever frame the readings are written in), its left the one pointing west, its up
the one pointing up: the body FLU axes are the sensor axes lettered ``"NWU"`` at the identity. At ROS's
identity the body's forward axis points east (REP-103's yaw 0), so a device pointing north has ROS yaw +90°.

NumPy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _arrays
from .._axes import earth_axes
from ..frames import Frame
from ..frames import frame as frame_named
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix
from ..units import STANDARD_GRAVITY

WORLD_AXES = "ENU"
"""REP-103's world: x east, y north, z up."""
BODY_AXES = "NWU"
"""REP-103's body FLU, as the earth directions of forward, left and up when the device lies flat pointing north."""
QUATERNION_ORDER = "xyzw"
"""``geometry_msgs/Quaternion``'s component order (scalar last)."""


def earth_frame_name(frame: str | Frame) -> str:
    """The name of ``frame``'s earth axes as a transform tree's parent: ``"ned"`` for ned, ``"enu"`` for
    android and win8 (their earth axes are ENU), the lower-case axis letters of a user's row."""
    return frame_named(frame).axes.lower()


def body_matrix(frame: str | Frame) -> np.ndarray:
    """The 3x3 signed permutation ``B`` with ``v_flu = B @ v_sensor``, for a vector in ``frame``'s sensor axes."""
    f = frame_named(frame)
    # sensor axes -> the NED frame's sensor axes (FRD) -> FLU: each a relabelling of the same device axes
    return earth_axes(BODY_AXES) @ f.earth.T


def world_matrix(frame: str | Frame) -> np.ndarray:
    """The 3x3 signed permutation ``W`` with ``v_enu = W @ v_earth``, for a vector in ``frame``'s earth axes."""
    return earth_axes(WORLD_AXES) @ frame_named(frame).earth.T


def world_from_body(frame: str | Frame, R: ArrayLike) -> np.ndarray:
    """REP-103's attitude matrices ``(..., 3, 3)``, world ENU <- body FLU, of global->sensor matrices ``R``
    of ``frame``: ``W @ R.T @ B.T`` (``v_enu = M @ v_flu``)."""
    R = _arrays.as_matrices(R, "R")
    return world_matrix(frame) @ np.swapaxes(R, -1, -2) @ body_matrix(frame).T


def ros_quaternion(frame: str | Frame, q: ArrayLike) -> np.ndarray:
    """``geometry_msgs/Quaternion`` components ``(..., 4)`` as ``x, y, z, w`` (world ENU <- body FLU, w >= 0)
    of the project's quaternions ``q`` (scalar first, global->sensor) of ``frame``; NaN where ``q`` is NaN."""
    q = _arrays.as_vectors(q, "q", 4)
    # the project's quaternion of a body<-world matrix is the active rotation world<-body (NOTES: q and R)
    body_from_world = body_matrix(frame) @ matrix_from_quaternion(q) @ world_matrix(frame).T
    return quaternion_from_matrix(body_from_world)[..., [1, 2, 3, 0]]


def to_body(frame: str | Frame, v: ArrayLike) -> np.ndarray:
    """Vectors ``(..., 3)`` in ``frame``'s sensor axes (a rate, a field, a force) in the body FLU axes."""
    v = _arrays.as_vectors(v, "v", 3)
    return v @ body_matrix(frame).T


def specific_force(frame: str | Frame, accel_g: ArrayLike) -> np.ndarray:
    """REP-145's ``linear_acceleration`` (m/s², ``(..., 3)``, the frame's sensor axes): accelerometer readings
    in g of ``frame``'s sign (:attr:`Frame.accelerometer_sign`) as the specific force, which reads +1 g up at rest."""
    f = frame_named(frame)
    # a still reading is sign * g * down, and the specific force at rest is g * up = -g * down
    return -f.accelerometer_sign * STANDARD_GRAVITY * _arrays.as_vectors(accel_g, "accel_g", 3)


__all__ = ["BODY_AXES", "QUATERNION_ORDER", "WORLD_AXES", "body_matrix", "earth_frame_name", "ros_quaternion",
           "specific_force", "to_body", "world_from_body", "world_matrix"]
