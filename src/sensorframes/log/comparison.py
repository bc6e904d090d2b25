"""A log's orientation against the device's own estimate in it: the one step :meth:`sensorframes.Recording.compare`
and ``sensorframes compare`` share, after each has oriented the log its own way (the same plan).

The estimate's columns (``LogConventions.quat``, put on the log's clock by its reader) are read in
their convention (:func:`sensorframes.orient.estimate.estimate_convention`), turned into the
project's NED quaternions, and compared row for row with ours
(:func:`sensorframes.orient.compare.compare_orientations`). NumPy only.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..conversion import convert_matrix
from ..frames import frame as frame_named
from ..orient.compare import Comparison, compare_orientations
from ..orient.estimate import device_quaternions, estimate_convention, heading_offset
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix
from .conventions import LogConventions

ESTIMATES = ("PX4's vehicle_attitude, Sensor Logger's Orientation.csv, SensorLog's motionQuaternion, "
             "quaternion columns q0..q3, qw..qz or quat_w..quat_z")
"""The device estimates the readers read, in words."""


class NoEstimate(ValueError):
    """The log holds no orientation estimate of the device's own."""


def no_estimate(label: str) -> NoEstimate:
    """The refusal of a log without an estimate, in one line."""
    return NoEstimate(f"{label}: no orientation estimate of the device's own in this log (looked for {ESTIMATES}): "
                      "nothing to compare with")


def _stack(columns: Mapping[str, object], names) -> np.ndarray:
    return np.stack([np.asarray(columns[c], dtype=np.float64) for c in names], axis=-1)


def compare_with_estimate(conv: LogConventions, columns: Mapping[str, object], ours: np.ndarray, frame: str,
                          seconds: np.ndarray, still: np.ndarray | None = None, *, declination: float | None = None,
                          label: str = "the log", quat_order: str | None = None, quat_direction: str | None = None,
                          quat_earth: str | None = None) -> Comparison:
    """Our orientation ``ours`` ((n, 4) global->sensor quaternions, scalar first, in ``frame``'s axes)
    against the estimate in ``columns`` (the log's raw columns, the same n rows).

    ``seconds`` (n,) the time of each row (s); ``still`` (n,) True where the sensor is still (VQF's rest
    detection), None: no stretches; ``declination`` (deg, east positive) where the log was recorded,
    for the offset's explanation. ``quat_order``, ``quat_direction``, ``quat_earth``: see
    :func:`~sensorframes.orient.estimate.estimate_convention`. Raises :class:`NoEstimate` without one.
    """
    if conv.quat is None:
        raise no_estimate(label)
    if conv.axes is None:
        raise ValueError("the sensor axes of this log are not known: give axes=")
    accel = _stack(columns, conv.accel.columns)
    mag = _stack(columns, conv.mag.columns) if conv.mag is not None else None
    quat = _stack(columns, conv.quat)
    est = estimate_convention(conv, quat, accel, mag, quat_order=quat_order, quat_direction=quat_direction,
                              quat_earth=quat_earth)
    device = device_quaternions(quat, est, conv.axes.value)
    ours_ned = quaternion_from_matrix(convert_matrix(matrix_from_quaternion(ours), frame_named(frame), "NED"))
    offset = heading_offset(est, ours_north="magnetic" if conv.mag is not None else "arbitrary",
                            declination=declination)
    notes = (("stretches: still where VQF detected rest, moving elsewhere",) if still is not None else
             ("no moving/still stretches: they come from VQF's rest detection (a fused method)",))
    return compare_orientations(ours_ned, device, seconds, still, reference=est.reference, offset=offset,
                                convention=est.to_dict(), notes=notes)
