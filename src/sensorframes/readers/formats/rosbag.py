"""ROS bags read with the pure-Python ``rosbags`` package: ROS 1 ``.bag`` files and ROS 2 bag folders
(``metadata.yaml`` beside ``.db3`` or ``.mcap`` storage).

What the messages mean, from their definitions and the ROS conventions:

- ``sensor_msgs/Imu``: ``angular_velocity`` rad/s, ``linear_acceleration`` m/s^2, in the frame of
  ``header.frame_id``, a body frame of REP-103 ("Standard Units of Measure and Coordinate
  Conventions": x forward, y left, z up, FLU, so NWU when level with the nose north); the
  accelerometer reads the specific force (REP-145, "Conventions for IMU Sensor Drivers": at rest, z up
  reads +9.81 m/s^2, acceleration-positive). ``orientation`` (x, y, z, w) is the device's estimate
  unless ``orientation_covariance[0]`` is -1 (the message's "no orientation" signal) or it is all zeros.
- ``sensor_msgs/MagneticField``: ``magnetic_field`` in tesla (written here in uT), linearly
  interpolated onto the IMU's clock (:func:`..clock.onto`).
- ``header.stamp`` (seconds and nanoseconds) is the time: int64 ns (the Unix epoch, for a live
  recording), so its date is the recording's.

Several IMU topics: the one with the most messages is read and named, the others listed; the
magnetometer topic with the IMU's ``frame_id`` is preferred, else the one with the most messages.
A plain ``.mcap`` file (no ``metadata.yaml``) is recognised but refused: ``rosbags`` reads ROS 2
storage through the bag's metadata.
"""

from __future__ import annotations

import datetime
import os
import tempfile
from pathlib import Path

import numpy as np

from ...errors import DataError
from ..clock import onto
from ..layouts import Layout
from . import Format

IMU_TYPE = "sensor_msgs/msg/Imu"
MAG_TYPE = "sensor_msgs/msg/MagneticField"
ROS1_MAGIC = b"#ROSBAG V2.0\n"
"""ROS 1 bag format 2.0 (the ROS wiki, "Bags/Format/2.0"): a file begins with this line."""
MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The MCAP specification: a file begins (and ends) with these 8 bytes."""
QUAT = ("orientation.x", "orientation.y", "orientation.z", "orientation.w")


def _read(path: Path, label: str) -> tuple[dict[str, list], dict[str, str], dict[str, str]]:
    """The Imu and MagneticField messages by topic, each topic's type and frame_id."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ImportError('reading ROS bags needs rosbags: pip install "sensorframes[ros]"') from None
    topics: dict[str, list] = {}
    kinds: dict[str, str] = {}
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            wanted = [c for c in reader.connections if c.msgtype in (IMU_TYPE, MAG_TYPE)]
            for conn, _, raw in reader.messages(connections=wanted):
                topics.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
                kinds[conn.topic] = conn.msgtype
    except Exception as exc:  # rosbags raises its reader, serde and OS errors on damaged bags
        raise DataError(f"not a readable ROS bag (truncated or damaged?): {type(exc).__name__}: {exc}", label) \
            from None
    frames = {t: msgs[0].header.frame_id for t, msgs in topics.items()}
    return topics, kinds, frames


def _stamps(msgs: list) -> np.ndarray:
    return np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs], dtype=np.int64)


def _vectors(msgs: list, field: str) -> np.ndarray:
    return np.array([[getattr(m, field).x, getattr(m, field).y, getattr(m, field).z] for m in msgs], dtype=float)


def _orientation(msgs: list) -> tuple[np.ndarray | None, str]:
    q = np.array([[m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w] for m in msgs], dtype=float)
    absent = np.array([m.orientation_covariance[0] == -1 for m in msgs]) | ~np.any(q != 0, axis=1)
    if absent.all():
        return None, "Imu.orientation absent (orientation_covariance[0] = -1, or all zeros): no device estimate"
    q[absent] = np.nan
    note = "Imu.orientation (x, y, z, w) as the device's estimate"
    return q, note + (f" ({int(absent.sum())} messages without one: NaN)" if absent.any() else "")


def read_rosbag(path: str | os.PathLike, raw=None):
    """A ROS bag as ``(pyarrow.Table, notes, meta, facts)``: ``stamp_ns`` (int64 ns, header stamps),
    ``angular_velocity.x..z`` (rad/s), ``linear_acceleration.x..z`` (m/s^2), ``magnetic_field.x..z``
    (uT, when the bag has a MagneticField topic), ``orientation.x..w`` (when the IMU reports one)."""
    import pyarrow as pa

    label = str(path)
    path = Path(path)
    if not path.is_dir():
        with open(path, "rb") as fh:
            head = fh.read(len(MCAP_MAGIC))
        if head.startswith(MCAP_MAGIC):
            raise DataError("a plain MCAP file: rosbags reads ROS 2 storage through its bag folder; put it in a "
                            "folder with its metadata.yaml (ros2 bag reindex writes one) and read the folder", label)
    if not path.is_dir() and path.suffix != ".bag":  # rosbags tells a ROS 1 bag by its name: give it one
        with tempfile.TemporaryDirectory() as tmp:
            named = Path(tmp) / "input.bag"
            named.symlink_to(path.resolve())
            topics, kinds, frames = _read(named, label)
    else:
        topics, kinds, frames = _read(path, label)
    imus = sorted((t for t in topics if kinds[t] == IMU_TYPE), key=lambda t: (-len(topics[t]), t))
    if not imus:
        raise DataError("no sensor_msgs/Imu messages in this bag", label)
    imu = imus[0]
    msgs = sorted(topics[imu], key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))
    t = _stamps(msgs)
    cols: dict[str, object] = {"stamp_ns": pa.array(t, pa.int64())}
    for field in ("angular_velocity", "linear_acceleration"):
        cols.update(zip((f"{field}.{a}" for a in "xyz"), _vectors(msgs, field).T))
    notes = [f"ROS bag: {imu} (sensor_msgs/Imu, frame {frames[imu]!r}, {len(t)} messages) as the clock, its "
             "header stamps in ns" + (f"; other IMU topics: {', '.join(imus[1:])}" if imus[1:] else "")]
    mags = sorted((x for x in topics if kinds[x] == MAG_TYPE),
                  key=lambda x: (frames[x] != frames[imu], -len(topics[x]), x))
    if mags:
        field = topics[mags[0]]
        cols.update(zip((f"magnetic_field.{a}" for a in "xyz"), onto(t, _stamps(field), _vectors(field,
                                                                                              "magnetic_field") * 1e6)))
        notes.append(f"{mags[0]} (sensor_msgs/MagneticField, frame {frames[mags[0]]!r}, {len(field)} messages) in "
                     "uT, linearly interpolated onto it (NaN outside its span)")
    else:
        notes.append("no magnetometer: no sensor_msgs/MagneticField topic")
    q, how = _orientation(msgs)
    if q is not None:
        cols.update(zip(QUAT, q.T))
    notes.append(how)
    facts = LAYOUT.facts(list(cols), time="stamp_ns", time_unit="ns", quat=QUAT, date=_date(t),
                         said="the bag's first header stamp (UTC)")
    return pa.table(cols), notes, {}, facts


def _date(t: np.ndarray) -> datetime.date | None:
    """The UTC day of the first stamp, when it is a wall-clock one (after 2001-09), not simulated time from 0."""
    if t[0] <= 10**18:
        return None
    return datetime.datetime.fromtimestamp(int(t[0]) // 1_000_000_000, tz=datetime.timezone.utc).date()


LAYOUT = Layout("ros", r"(?P<sensor>linear_acceleration|angular_velocity|magnetic_field)\.(?P<axis>[xyz])",
                {"linear_acceleration": "accel", "angular_velocity": "gyro", "magnetic_field": "mag"},
                axes="NWU", accel_sign="acceleration", units={"accel": "m/s^2", "gyro": "rad/s", "mag": "uT"},
                description="ROS bag (sensor_msgs/Imu, MagneticField, merged by the reader): REP-103 body axes FLU "
                            "(NWU when level, nose north), REP-145 specific force (level: z reads +9.81 m/s^2), rad/s, "
                            "tesla written in uT, header stamps in ns")
"""The table's columns, in the conventions of REP-103 and REP-145."""
FORMAT = Format("rosbag", "a ROS bag (ROS 1 .bag, or a ROS 2 bag folder)", magic=(ROS1_MAGIC, MCAP_MAGIC),
                folder=lambda path: (path / "metadata.yaml").is_file(), read=read_rosbag, layout=LAYOUT, order=30,
                preload=("rosbags.highlevel", "rosbags.typesys"))
