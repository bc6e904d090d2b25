"""One block of an orientation result with its readings, in SI units, as every writer reads it.

:func:`imu_rows` builds it from a log's block (its raw columns), its settled conventions, how it was
oriented and the orientation table of that block (:func:`sensorframes.orient.block.orient_block`):
the rows' times in integer nanoseconds, the table's quaternions, and the readings in the output frame's
sensor axes: the accelerometer as the specific force (m/s², reading +9.81 up at rest), the gyroscope in
rad/s, the magnetometer (calibrated as the orientation used it) in tesla. NumPy only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from ..conventions.ros import specific_force
from ..frames import frame as frame_named
from ..log.conventions import LogConventions
from ..orient.block import OrientSettings, readings
from ..units import ANGULAR_RATE, MAGNETIC_FIELD, TIME, convert

QUATERNION_COLUMNS = ("q0", "q1", "q2", "q3")
"""The orientation table's global->sensor quaternion, scalar first (``v_earth = q v_sensor q*``)."""


@dataclasses.dataclass(frozen=True)
class ImuRows:
    """``n`` rows of an orientation result with their readings.

    ``frame``: the output frame's name (:data:`sensorframes.FRAMES`); ``time_ns`` (n,) int64, nanoseconds in
    the log's time base (since the Unix epoch when the log's stamps are); ``quaternion`` (n, 4) the
    project's quaternion (scalar first, ``v_earth = q v_sensor q*`` in the frame's earth and sensor axes),
    NaN on rows without a valid orientation; ``accel`` (n, 3) specific force in m/s², ``gyro`` (n, 3) rad/s,
    ``mag`` (n, 3) tesla, all in the frame's sensor axes, None when the log has no such sensor (or, for the
    magnetometer, when its units are not known).
    """

    frame: str
    time_ns: np.ndarray
    quaternion: np.ndarray
    accel: np.ndarray | None = None
    gyro: np.ndarray | None = None
    mag: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.time_ns)


def time_ns(values, unit: str) -> np.ndarray:
    """Time stamps in ``unit`` (``"s"``, ``"ms"``, ``"us"``, ``"ns"``) as int64 nanoseconds: integer stamps
    exactly, floating ones rounded to the nearest nanosecond. ValueError on a missing or non-finite stamp."""
    t = np.asarray(values)
    factor = TIME.factor(unit, "ns")
    if t.dtype.kind in "iu":
        return t.astype(np.int64) * np.int64(round(factor))
    t = np.asarray(t, dtype=np.float64)
    if not np.isfinite(t).all():
        raise ValueError("a row has no finite time stamp; every message needs one")
    return np.rint(t * factor).astype(np.int64)


def imu_rows(conv: LogConventions, settings: OrientSettings, block: Mapping[str, object],
             table: Mapping[str, object]) -> ImuRows:
    """The :class:`ImuRows` of one block: ``block`` the log's raw columns, ``table`` its orientation table.

    ValueError naming ``time`` / ``time_unit`` when the log has no time column or its unit is not known."""
    if conv.time is None or conv.time_unit is None:
        raise ValueError("each message needs the row's time: the log's time column (time) and its unit "
                         "(time_unit) must be known")
    frame = frame_named(settings.frame)
    r = readings(conv, block, frame, mag_cal=settings.mag_cal, gyro=True)
    accel = specific_force(frame, r.accel)  # readings() gives g in the frame's sign
    gyro = None if r.gyro is None else convert(r.gyro, r.gyro_units, "rad/s", ANGULAR_RATE)
    mag = None
    if r.mag is not None and r.mag_units != "unknown":
        mag = convert(r.mag, r.mag_units, "nT", MAGNETIC_FIELD) * 1e-9
    q = np.stack([np.asarray(table[c], dtype=np.float64) for c in QUATERNION_COLUMNS], axis=-1)
    return ImuRows(frame.name, time_ns(block[conv.time], conv.time_unit.value), q, accel, gyro, mag)


__all__ = ["QUATERNION_COLUMNS", "ImuRows", "imu_rows", "time_ns"]
