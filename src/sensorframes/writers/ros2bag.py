"""ROS 2 bags: ``sensor_msgs/msg/Imu`` and ``sensor_msgs/msg/MagneticField`` as REP-103 and REP-145 write them.

Written with the ``rosbags`` package (the ``rosbags`` extra; message definitions of ROS 2 Humble, bag
format version 8, sqlite3 storage), a bag folder with ``metadata.yaml`` that ``ros2 bag info`` reads:

* ``/imu/data``, ``sensor_msgs/msg/Imu``, one per row, frame ``imu_link``: ``orientation`` world ENU <- body
  FLU as ``x, y, z, w`` (:func:`sensorframes.conventions.ros.ros_quaternion`), ``angular_velocity`` rad/s
  and ``linear_acceleration`` m/s² as the specific force (+9.81 up at rest), both in the body FLU axes
  (:func:`sensorframes.conventions.ros.to_body`).
* ``/imu/mag``, ``sensor_msgs/msg/MagneticField`` in tesla, body FLU, when the log has a magnetometer in
  known units.

Covariances are unknown: all zeros, as ``sensor_msgs/Imu`` documents. A field the row does not have (no
valid orientation; no gyroscope) is NaN with element 0 of its covariance -1, the message's own mark of an
absent estimate. Each message's bag time and header stamp are the row's time in nanoseconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..conventions.ros import ros_quaternion, to_body
from .rows import ImuRows

IMU_TOPIC = "/imu/data"
MAG_TOPIC = "/imu/mag"
BODY_FRAME = "imu_link"
"""``header.frame_id`` of every message: the body FLU frame."""
BAG_VERSION = 8
"""rosbag2's metadata version written (read by ROS 2 Iron and later)."""

_UNKNOWN = np.zeros(9)
_ABSENT = np.array([-1.0] + [0.0] * 8)


class Ros2BagWriter:
    """Writes :class:`ImuRows` blocks into a new bag folder ``path`` (which must not exist yet)."""

    name = "ros2bag"
    suffixes = ()
    folder = True
    package = "rosbags"
    extra = "ros2bag"

    def __init__(self, path: str | Path, frame: str):
        from rosbags.rosbag2 import Writer  # the rosbags extra
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        self.frame = frame
        self._ts = get_typestore(Stores.ROS2_HUMBLE)
        self._types = self._ts.types
        self._writer = Writer(self.path, version=BAG_VERSION)
        self._writer.open()
        self._imu = self._writer.add_connection(IMU_TOPIC, "sensor_msgs/msg/Imu", typestore=self._ts)
        self._mag = None
        self.messages = {IMU_TOPIC: 0, MAG_TOPIC: 0}

    def _vector(self, v: list) -> object:
        return self._types["geometry_msgs/msg/Vector3"](x=v[0], y=v[1], z=v[2])

    def _header(self, t: int) -> object:
        sec, nanosec = divmod(int(t), 1_000_000_000)
        stamp = self._types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
        return self._types["std_msgs/msg/Header"](stamp=stamp, frame_id=BODY_FRAME)

    def write(self, rows: ImuRows) -> None:
        """Append one block: an IMU message per row (and a magnetic field message per row with one)."""
        if len(rows) and int(rows.time_ns.min()) < 0:
            raise ValueError("a row's time is before zero; a ROS time stamp is unsigned")
        n = len(rows)
        q = ros_quaternion(self.frame, rows.quaternion)
        nan3 = np.full((n, 3), np.nan)
        accel = to_body(self.frame, rows.accel)
        gyro = nan3 if rows.gyro is None else to_body(self.frame, rows.gyro)
        mag = None if rows.mag is None else to_body(self.frame, rows.mag)
        if mag is not None and self._mag is None:
            self._mag = self._writer.add_connection(MAG_TOPIC, "sensor_msgs/msg/MagneticField", typestore=self._ts)
        imu_type = self._types["sensor_msgs/msg/Imu"]
        field_type = self._types["sensor_msgs/msg/MagneticField"]
        quaternion = self._types["geometry_msgs/msg/Quaternion"]
        has_q = np.isfinite(q).all(axis=1).tolist()
        has_gyro = np.isfinite(gyro).all(axis=1).tolist()
        q, gyro, accel = q.tolist(), gyro.tolist(), accel.tolist()  # Python floats, row by row
        mag = None if mag is None else mag.tolist()
        for k, t in enumerate(rows.time_ns.tolist()):
            header = self._header(t)
            x, y, z, w = q[k]
            msg = imu_type(header=header, orientation=quaternion(x=x, y=y, z=z, w=w),
                           orientation_covariance=_UNKNOWN if has_q[k] else _ABSENT,
                           angular_velocity=self._vector(gyro[k]),
                           angular_velocity_covariance=_UNKNOWN if has_gyro[k] else _ABSENT,
                           linear_acceleration=self._vector(accel[k]), linear_acceleration_covariance=_UNKNOWN)
            self._writer.write(self._imu, t, self._ts.serialize_cdr(msg, imu_type.__msgtype__))
            self.messages[IMU_TOPIC] += 1
            if mag is not None:
                field = field_type(header=header, magnetic_field=self._vector(mag[k]),
                                   magnetic_field_covariance=_UNKNOWN)
                self._writer.write(self._mag, t, self._ts.serialize_cdr(field, field_type.__msgtype__))
                self.messages[MAG_TOPIC] += 1

    def close(self) -> None:
        """Write ``metadata.yaml`` and close the bag."""
        self._writer.close()

    def discard(self) -> None:
        """Close the bag without caring whether it is complete (the caller deletes the folder)."""
        try:
            self._writer.close()
        except Exception:  # noqa: BLE001 - the folder is deleted anyway; the first error is the one that counts
            pass

    @staticmethod
    def layout(frame: str) -> str:
        """One line naming the topics, their types and frames."""
        return (f"ROS 2 bag: {IMU_TOPIC} sensor_msgs/msg/Imu (world ENU <- body FLU {BODY_FRAME}, REP-103/145, "
                f"SI units), {MAG_TOPIC} sensor_msgs/msg/MagneticField (tesla) with a magnetometer")


__all__ = ["BAG_VERSION", "BODY_FRAME", "IMU_TOPIC", "MAG_TOPIC", "Ros2BagWriter"]
