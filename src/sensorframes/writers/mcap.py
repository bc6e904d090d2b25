"""MCAP for Foxglove: the orientation as ``foxglove.FrameTransform`` messages, the readings beside it.

Written with the maintained ``mcap`` package (the ``mcap`` extra), JSON-encoded messages with JSON
schemas (MCAP's ``jsonschema`` schema encoding, which Foxglove reads without any plug-in):

* ``/orientation``: ``foxglove.FrameTransform``, one per row with a valid orientation: parent frame the
  output frame's earth axes (``ned``; ``enu`` for android and win8), child frame ``sensor``, translation
  zero, rotation the row's quaternion as ``x, y, z, w`` with ``v_parent = q v_child q*`` (the project's
  quaternion itself: its numbers are not changed). Foxglove's 3D panel shows the ``sensor`` frame's axes
  turning in the earth frame, which is the root of the only transform tree, with no setting.
* ``/imu``: ``sensorframes.Imu`` (schema below), one per row: the readings in the ``sensor`` frame's axes,
  in SI units: ``linear_acceleration`` the specific force (m/s², +9.81 up at rest), ``angular_velocity``
  rad/s, ``magnetic_field`` tesla; a sensor the log does not have is left out; a missing reading is null.

Every message's log and publish time is the row's time in nanoseconds (since the Unix epoch when the log's
stamps are), and the message's ``timestamp`` is the same instant as seconds and nanoseconds. Foxglove's
FrameTransform fields follow its published schema (``foxglove/schemas``, ``FrameTransform``); the JSON
schemas below are written here from its field list.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..conventions.ros import earth_frame_name
from .rows import ImuRows

SENSOR_FRAME = "sensor"
"""The child frame of every transform, and the frame of the readings."""
ORIENTATION_TOPIC = "/orientation"
IMU_TOPIC = "/imu"

_TIME = {"type": "object", "title": "time", "properties": {
    "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}


def _xyz(description: str, w: bool = False) -> dict:
    names = ("x", "y", "z", "w") if w else ("x", "y", "z")
    return {"type": "object", "description": description,
            "properties": {n: {"type": ["number", "null"] if not w else "number"} for n in names}}


FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "description": "A transform between two reference frames in 3D space",
    "type": "object",
    "properties": {
        "timestamp": {**_TIME, "description": "Timestamp of transform"},
        "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
        "child_frame_id": {"type": "string", "description": "Name of the child frame"},
        "translation": _xyz("Translation component of the transform"),
        "rotation": _xyz("Rotation component of the transform", w=True),
    },
}
"""Foxglove's ``FrameTransform`` as a JSON schema."""

IMU_SCHEMA = {
    "title": "sensorframes.Imu",
    "description": "An inertial measurement in the child frame's axes, SI units",
    "type": "object",
    "properties": {
        "timestamp": {**_TIME, "description": "Time of the reading"},
        "frame_id": {"type": "string", "description": "Frame of the vectors"},
        "linear_acceleration": _xyz("Specific force, m/s^2 (reads +9.81 up at rest)"),
        "angular_velocity": _xyz("Angular velocity, rad/s, right-handed about each axis"),
        "magnetic_field": _xyz("Magnetic field, tesla"),
    },
}
"""The readings' message, in the shape of ``sensor_msgs/Imu`` plus its magnetic field."""


def _stamp(t: int) -> str:
    sec, nsec = divmod(t, 1_000_000_000)
    return f'{{"sec":{sec},"nsec":{nsec}}}'


def _number(x: float) -> str:
    # repr is json's own spelling of a finite float (shortest round trip); JSON has no NaN: null
    return repr(x) if math.isfinite(x) else "null"


def _vector(v: list) -> str:
    return f'{{"x":{_number(v[0])},"y":{_number(v[1])},"z":{_number(v[2])}}}'


class McapWriter:
    """Writes :class:`ImuRows` blocks into one MCAP file at ``path`` (created; the caller makes it atomic).

    Times must not be negative (MCAP's log time is unsigned); a ValueError says so.
    """

    name = "mcap"
    suffixes = (".mcap",)
    folder = False
    package = "mcap"
    extra = "mcap"

    def __init__(self, path: str | Path, frame: str):
        from mcap.writer import CompressionType, Writer  # the mcap extra

        self.path = Path(path)
        self.parent = earth_frame_name(frame)
        self._fh = open(self.path, "wb")
        self._writer = Writer(self._fh, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="sensorframes")
        tf = self._writer.register_schema("foxglove.FrameTransform", "jsonschema",
                                          json.dumps(FRAME_TRANSFORM_SCHEMA).encode())
        imu = self._writer.register_schema("sensorframes.Imu", "jsonschema", json.dumps(IMU_SCHEMA).encode())
        self._tf = self._writer.register_channel(ORIENTATION_TOPIC, "json", tf)
        self._imu = self._writer.register_channel(IMU_TOPIC, "json", imu)
        self.messages = {ORIENTATION_TOPIC: 0, IMU_TOPIC: 0}

    def write(self, rows: ImuRows) -> None:
        """Append one block: a transform per valid row, an IMU message per row."""
        if len(rows) and int(rows.time_ns.min()) < 0:
            raise ValueError("a row's time is before zero; MCAP's log time is unsigned nanoseconds")
        valid = np.isfinite(rows.quaternion).all(axis=1).tolist()
        quaternions = rows.quaternion.tolist()  # Python floats: the messages are built as text, row by row
        sensors = [(key, v.tolist()) for key, v in (("linear_acceleration", rows.accel),
                                                      ("angular_velocity", rows.gyro), ("magnetic_field", rows.mag))
                   if v is not None]
        frames = f'"parent_frame_id":{json.dumps(self.parent)},"child_frame_id":{json.dumps(SENSOR_FRAME)}'
        for k, t in enumerate(rows.time_ns.tolist()):
            stamp = _stamp(t)
            if valid[k]:
                w, x, y, z = quaternions[k]
                self._add(self._tf, ORIENTATION_TOPIC, t,
                          f'{{"timestamp":{stamp},{frames},"translation":{{"x":0.0,"y":0.0,"z":0.0}},'
                          f'"rotation":{{"x":{x!r},"y":{y!r},"z":{z!r},"w":{w!r}}}}}')
            fields = "".join(f',"{key}":{_vector(v[k])}' for key, v in sensors)
            self._add(self._imu, IMU_TOPIC, t, f'{{"timestamp":{stamp},"frame_id":{json.dumps(SENSOR_FRAME)}{fields}}}')

    def _add(self, channel: int, topic: str, t: int, text: str) -> None:
        self._writer.add_message(channel, log_time=t, data=text.encode(), publish_time=t,
                                 sequence=self.messages[topic])
        self.messages[topic] += 1

    def close(self) -> None:
        """Write the summary and close the file."""
        try:
            self._writer.finish()
        finally:
            self._fh.close()

    def discard(self) -> None:
        """Close the file without finishing it (the caller deletes it)."""
        self._fh.close()

    @staticmethod
    def layout(frame: str) -> str:
        """One line naming the channels, their schemas and frames."""
        return (f"MCAP: {ORIENTATION_TOPIC} foxglove.FrameTransform {earth_frame_name(frame)} -> {SENSOR_FRAME} "
                f"(JSON), {IMU_TOPIC} sensorframes.Imu in {SENSOR_FRAME}'s axes, SI units (JSON)")


__all__ = ["FRAME_TRANSFORM_SCHEMA", "IMU_SCHEMA", "IMU_TOPIC", "ORIENTATION_TOPIC", "SENSOR_FRAME", "McapWriter"]
