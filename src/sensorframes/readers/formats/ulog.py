"""PX4 ULog flight logs (``.ulg``) read with ``pyulog`` into one table, with what the log says of itself.

Topics (the message definitions of PX4's ``msg/``):

- ``sensor_combined``: the table's clock (``timestamp``, microseconds since boot), ``gyro_rad[0..2]``
  (rad/s), ``accelerometer_m_s2[0..2]`` (specific force, m/s^2), FRD body axes (x forward, y right,
  z down); older logs also carry ``magnetometer_ga[0..2]`` (gauss) there.
- ``vehicle_magnetometer`` (``magnetometer_ga[0..2]``, gauss, body FRD): the magnetometer when the log
  has it, its primary instance (multi-instance 0, the one PX4 publishes first), linearly interpolated
  onto the clock (NaN outside its span); else ``sensor_combined``'s own magnetometer.
- ``vehicle_gps_position`` (PX4's selected receiver), else ``sensor_gps`` instance 0: ``lat``/``lon``
  (1e-7 degrees) or ``latitude_deg``/``longitude_deg``; the median of the fixes (fix type 3D or better
  where the log says; (0, 0) and impossible positions, which a note names, left out) is the log's location
  (:attr:`LayoutFacts.location`, metadata); the first ``time_utc_usec`` of those same messages that is a
  plausible clock (:data:`UTC_RANGE_US`) its UTC date.
- ``vehicle_attitude`` (``q[0..3]``, scalar first, rotating body FRD into NED: the autopilot's own
  estimate): the nearest sample onto the clock, the columns ``q[0]``..``q[3]`` (its quaternion columns).

``accelerometer_timestamp_relative`` (the accelerometer's few-ms offset from the gyroscope's sample)
is not applied.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os

import numpy as np

from ...errors import DataError
from ..clock import onto
from ..fixes import usable_fixes
from ..layouts import Layout
from . import Format

TOPICS = ("sensor_combined", "vehicle_magnetometer", "vehicle_gps_position", "sensor_gps", "vehicle_attitude")
MAG = tuple(f"magnetometer_ga[{k}]" for k in range(3))
QUAT = tuple(f"q[{k}]" for k in range(4))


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
    """The primary (lowest) instance of a topic that has data, or None."""
    found = [d for d in ulog.data_list if d.name == name and len(d.data.get("timestamp", ()))]
    return min(found, key=lambda d: d.multi_id) if found else None


def _onto(t: np.ndarray, src, fields, nearest: bool = False) -> list[np.ndarray]:
    """``src``'s fields at the times ``t`` (us) on the shared clock (:func:`..clock.onto`)."""
    return onto(t, np.asarray(src.data["timestamp"]).astype(np.int64), [src.data[f] for f in fields], nearest)


UTC_RANGE_US = (315_964_800_000_000 + 86_400_000_000, 4_102_444_800_000_000)
"""The GPS clocks read as dates (us since the epoch): after 1980-01-07 (a receiver without a fix counts from
the GPS epoch, 1980-01-06) and before 2100: 2^64 - 1 and other unset values are not dates."""


def _gps(ulog) -> tuple[tuple[float, float] | None, datetime.date | None, str, list[str]]:
    """(median latitude, longitude in degrees, the UTC date, where, notes) from the log's GPS topic: position
    and date from the same messages, those with a fix (fix type 3D or better where the log says), a
    plausible position and (for the date) a plausible clock."""
    gps = _topic(ulog, "vehicle_gps_position") or _topic(ulog, "sensor_gps")
    if gps is None:
        return None, None, "", []
    d = gps.data
    if "lat" in d and "lon" in d:
        lat, lon = np.asarray(d["lat"], dtype=float) * 1e-7, np.asarray(d["lon"], dtype=float) * 1e-7
    elif "latitude_deg" in d and "longitude_deg" in d:
        lat, lon = np.asarray(d["latitude_deg"], dtype=float), np.asarray(d["longitude_deg"], dtype=float)
    else:
        return None, None, "", []
    ok, said = usable_fixes(lat, lon, gps.name)
    if "fix_type" in d:
        ok &= np.asarray(d["fix_type"]) >= 3
    notes = list(said)
    where = (float(np.median(lat[ok])), float(np.median(lon[ok]))) if ok.any() else None
    date = None
    utc = np.asarray(d.get("time_utc_usec", np.zeros(len(lat))), dtype=np.uint64)
    dated = ok & (utc > UTC_RANGE_US[0]) & (utc < UTC_RANGE_US[1])
    if dated.any():
        first = int(utc[int(np.argmax(dated))])
        date = datetime.datetime.fromtimestamp(first // 1_000_000, tz=datetime.timezone.utc).date()
    return where, date, f"the ULog's {gps.name} ({int(ok.sum())} fixes)", notes


def _complete(src, fields: tuple[str, ...], what: str, notes: list[str]) -> bool:
    """Whether the topic ``src`` has every one of ``fields``; a note naming the first missing one if not."""
    missing = [f for f in fields if f not in src.data]
    if missing and len(missing) < len(fields):
        notes.append(f"{what} has no field {missing[0]} (only {len(fields) - len(missing)} of {len(fields)}): "
                     "not used")
    return not missing


def read_ulog(path: str | os.PathLike, raw=None):
    """A ULog file as ``(pyarrow.Table, notes, meta, facts)``: ``timestamp`` (int64 us),
    ``gyro_rad[0..2]``, ``accelerometer_m_s2[0..2]``, ``magnetometer_ga[0..2]`` (when the log has a
    magnetometer), ``q[0..3]`` (when it has ``vehicle_attitude``); parsed once, from ``raw`` (the file
    already open) when given; ``facts`` its :class:`~sensorframes.log.conventions.LayoutFacts` (FRD
    body axes, m/s^2, rad/s, gauss, us; location and date from the GPS topic)."""
    try:
        from pyulog import ULog
    except ImportError:
        raise ImportError('reading PX4 ULog files needs pyulog: pip install "sensorframes[ulog]"') from None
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
    if sc is None:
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
    if mag is not None and _complete(mag, MAG, "vehicle_magnetometer", notes):
        cols.update(zip(MAG, _onto(t, mag, MAG)))
        n = sum(1 for d in ulog.data_list if d.name == "vehicle_magnetometer")
        notes.append(f"vehicle_magnetometer instance {mag.multi_id} of {n} ({len(mag.data['timestamp'])} rows) "
                     "linearly interpolated onto it (NaN outside its span)")
    elif _complete(sc, MAG, "sensor_combined", notes):
        cols.update((f, np.asarray(sc.data[f], dtype=np.float64)) for f in MAG)
        notes.append("magnetometer from sensor_combined.magnetometer_ga (no vehicle_magnetometer topic)")
    else:
        notes.append("no magnetometer: neither vehicle_magnetometer nor sensor_combined.magnetometer_ga")
    att = _topic(ulog, "vehicle_attitude")
    if att is not None and _complete(att, QUAT, "vehicle_attitude", notes):
        cols.update(zip(QUAT, _onto(t, att, QUAT, nearest=True)))
        notes.append("vehicle_attitude q[0..3] (the autopilot's estimate, body FRD -> NED): nearest sample")
    location, date, where, said = _gps(ulog)
    notes += said
    facts = LAYOUT.facts(list(cols), time="timestamp", time_unit="us", quat=QUAT, location=location, date=date,
                         said=where)
    return pa.table(cols), notes, {}, facts


LAYOUT = Layout("px4", r"(?P<sensor>accelerometer_m_s2|gyro_rad|magnetometer_ga)\[(?P<axis>[012])\]",
                {"accelerometer_m_s2": "accel", "gyro_rad": "gyro", "magnetometer_ga": "mag"}, axes="NED",
                accel_sign="acceleration", units={"accel": "m/s^2", "gyro": "rad/s", "mag": "G"},
                description="PX4 ULog (sensor_combined + vehicle_magnetometer, merged by the reader): FRD body "
                            "axes (NED when level, nose north), specific force in m/s^2 (level: z reads -9.8), "
                            "rad/s, gauss, 'timestamp' in us since boot")
"""PX4's columns (here and in any table converted from a ULog), in the conventions of its ``msg/``."""
FORMAT = Format("ulog", "a PX4 ULog file", magic=b"ULog", read=read_ulog, layout=LAYOUT, order=20,
                preload=("pyulog",))
"""ULog's file format documentation (PX4 dev guide, "ULog File Format"): the header begins with the
bytes ``ULog`` (then 0x01 0x12 0x35, a version byte and the start time)."""
