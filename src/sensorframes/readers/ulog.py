"""PX4 ULog flight logs (``.ulg``) read with ``pyulog`` into one table.

The topics used are ``sensor_combined`` (``timestamp`` in microseconds since boot,
``gyro_rad[0..2]`` in rad/s, ``accelerometer_m_s2[0..2]`` specific force in m/s^2, FRD body axes:
x forward, y right, z down) and ``vehicle_magnetometer`` (``magnetometer_ga[0..2]`` in gauss, same
body axes), its first instance. The table runs on ``sensor_combined``'s clock; the magnetometer is
interpolated linearly onto it (NaN outside its time span). ``accelerometer_timestamp_relative``
(the accelerometer's few-ms offset from the gyroscope's sample) is not applied.
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np

from ..errors import DataError, UsageError
from ..log_conventions import LayoutFacts

TOPICS = ("sensor_combined", "vehicle_magnetometer")


class _Watched:
    """A binary file that notes a read cut short by the end of the file (a truncated ULog: pyulog stops
    there without a word)."""

    def __init__(self, fh):
        self._fh = fh
        self.cut = False

    def read(self, n: int = -1) -> bytes:
        data = self._fh.read(n)
        if n is not None and 0 < len(data) < n:
            self.cut = True
        return data

    def __getattr__(self, name: str):
        return getattr(self._fh, name)


def _topic(ulog, name: str):
    found = [d for d in ulog.data_list if d.name == name]
    return min(found, key=lambda d: d.multi_id) if found else None


def read_ulog(path: str | os.PathLike, raw=None):
    """A ULog file as ``(pyarrow.Table, notes, meta, facts)``: ``timestamp`` (int64 us),
    ``gyro_rad[0..2]``, ``accelerometer_m_s2[0..2]``, ``magnetometer_ga[0..2]``; parsed once, from
    ``raw`` (the file already open) when given; ``facts`` its
    :class:`~sensorframes.log_conventions.LayoutFacts` (FRD body axes, m/s^2, rad/s, gauss, us)."""
    try:
        from pyulog import ULog
    except ImportError:
        raise UsageError('reading PX4 ULog files needs pyulog: pip install "sensorframes[ulog]"') from None
    import pyarrow as pa

    label = str(path)
    said = io.StringIO()
    try:
        with open(path, "rb") if raw is None else contextlib.nullcontext(raw) as fh:
            watched = _Watched(fh)
            with contextlib.redirect_stdout(said):  # pyulog prints its warnings: never onto our stdout
                ulog = ULog(watched, list(TOPICS))
    except Exception as exc:  # pyulog raises plain exceptions of several kinds on damaged files
        raise DataError(f"not a readable ULog file (truncated or damaged?): {exc}", label) from None
    sc = _topic(ulog, "sensor_combined")
    if sc is None or len(sc.data.get("timestamp", ())) == 0:
        raise DataError("no sensor_combined data in this ULog file", label)
    t = np.asarray(sc.data["timestamp"]).astype(np.int64)
    cols: dict[str, object] = {"timestamp": pa.array(t, pa.int64())}
    for field in ("gyro_rad", "accelerometer_m_s2"):
        for k in range(3):
            key = f"{field}[{k}]"
            if key not in sc.data:
                raise DataError(f"sensor_combined has no field {key}", label)
            cols[key] = np.asarray(sc.data[key], dtype=np.float64)
    notes = [f"PX4 ULog: sensor_combined clock ({len(t)} rows, timestamp in us)"]
    if watched.cut or ulog.file_corruption:
        what = "cut short (its last message is incomplete)" if watched.cut else "damaged (pyulog skipped data)"
        notes.append(f"the ULog file is {what}: read up to there")
    notes += [f"pyulog: {line.strip()}" for line in said.getvalue().splitlines()[:3] if line.strip()]
    mag = _topic(ulog, "vehicle_magnetometer")
    if mag is not None and len(mag.data.get("timestamp", ())) and "magnetometer_ga[0]" in mag.data:
        tm = np.asarray(mag.data["timestamp"]).astype(np.int64)
        inside = (t >= tm[0]) & (t <= tm[-1])
        for k in range(3):
            v = np.asarray(mag.data[f"magnetometer_ga[{k}]"], dtype=np.float64)
            cols[f"magnetometer_ga[{k}]"] = np.where(inside, np.interp(t - t[0], tm - t[0], v), np.nan)
        notes.append(f"vehicle_magnetometer ({len(tm)} rows) linearly interpolated onto it (NaN outside its span)")
    else:
        notes.append("no vehicle_magnetometer topic")
    columns = {"accel": tuple(f"accelerometer_m_s2[{k}]" for k in range(3)),
               "gyro": tuple(f"gyro_rad[{k}]" for k in range(3))}
    units = {"accel": "m/s^2", "gyro": "rad/s"}
    if "magnetometer_ga[0]" in cols:
        columns["mag"] = tuple(f"magnetometer_ga[{k}]" for k in range(3))
        units["mag"] = "G"
    facts = LayoutFacts("px4", columns, units, axes="NED", accel_sign="acceleration", mag_axes="x,y,z",
                        time="timestamp", time_unit="us")
    return pa.table(cols), notes, {}, facts
