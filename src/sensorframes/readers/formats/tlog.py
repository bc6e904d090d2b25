"""MAVLink telemetry logs (``.tlog``, as ground stations write them) read with pymavlink into one table.

A tlog is the telemetry stream as received: each MAVLink packet after an 8-byte big-endian time of
its reception (microseconds since the Unix epoch, the ground station's clock). What the messages
mean, from MAVLink's message definitions (``common.xml``):

- ``HIGHRES_IMU`` (preferred; instance ``id``): ``xacc..zacc`` m/s^2, ``xgyro..zgyro`` rad/s,
  ``xmag..zmag`` gauss (used when ``fields_updated`` says the magnetometer was updated), body FRD;
  ``time_usec`` microseconds (since boot, or the Unix epoch: MAVLink lets the magnitude tell).
- ``SCALED_IMU``, ``SCALED_IMU2``, ``SCALED_IMU3``: ``xacc`` milli-g, ``xgyro`` mrad/s, ``xmag``
  milligauss, ``time_boot_ms``; converted here to m/s^2 (1 mG = 9.80665e-3 m/s^2) and rad/s, the
  magnetometer kept in mG (all-zero fields: no magnetometer).
- ``RAW_IMU`` is "the true raw values without any scaling": its units cannot be settled, so a log
  with no other IMU message is refused.
- The device's estimate: ``ATTITUDE_QUATERNION`` (``q1..q4``, w first, body FRD -> NED), else
  ``ATTITUDE`` (``roll``, ``pitch``, ``yaw`` radians, Z-Y-X), nearest sample onto the IMU's clock
  (by the device's own ``time_boot_ms`` when the IMU's clock is since boot, else by reception time).
- ``GPS_RAW_INT`` (``fix_type`` >= 3; ``lat``/``lon`` 1e-7 degrees) gives the place; the first
  reception time, the UTC date.

One vehicle is read: the system that sent the most IMU messages (the others are named). Frames
pymavlink cannot decode (bad checksum, cut) are skipped and counted. Telemetry streams are often a
few Hz: the rate is in the notes, and the evidence checks judge what it allows.
"""

from __future__ import annotations

import collections
import contextlib
import datetime
import io
import os
from pathlib import Path

import numpy as np

from ...errors import DataError
from ...euler import quaternion_from_angles
from ...frames import NED
from ..clock import onto
from ..layouts import Layout
from . import Format

IMUS = ("HIGHRES_IMU", "SCALED_IMU", "SCALED_IMU2", "SCALED_IMU3")
"""The IMU messages read, in order of preference."""
MILLI_G = 9.80665e-3
"""m/s^2 per milli-g (standard gravity, as MAVLink's mG)."""
EPOCH_US = 10**15
"""A ``time_usec`` above this (2001 on) is since the Unix epoch, not since boot (MAVLink's rule)."""
MAG_UPDATED = 0b111 << 6
"""``HIGHRES_IMU.fields_updated`` bits 6-8: xmag, ymag, zmag."""
COLUMNS = ("time_us", "imu.xacc", "imu.yacc", "imu.zacc", "imu.xgyro", "imu.ygyro", "imu.zgyro")
MAG = ("imu.xmag", "imu.ymag", "imu.zmag")
QUAT = ("att.q1", "att.q2", "att.q3", "att.q4")
WANTED = {*IMUS, "RAW_IMU", "ATTITUDE", "ATTITUDE_QUATERNION", "GPS_RAW_INT"}


def _messages(path: Path, label: str) -> tuple[dict, int, int]:
    """The messages read, by (system, type), each with its reception time; frames skipped; total frames."""
    try:
        from pymavlink import mavutil
    except ImportError:
        raise ImportError('reading MAVLink telemetry logs needs pymavlink: pip install "sensorframes[mavlink]"') \
            from None
    found: dict[tuple[int, str], list] = collections.defaultdict(list)
    bad = total = 0
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            log = mavutil.mavlogfile(str(path), robust_parsing=True)
            try:
                while (m := log.recv_msg()) is not None:
                    total += 1
                    kind = m.get_type()
                    if kind == "BAD_DATA":
                        bad += 1
                    elif kind in WANTED:
                        found[(m.get_srcSystem(), kind)].append(m)
            finally:
                log.close()
    except (OSError, ValueError, RuntimeError) as exc:
        raise DataError(f"not a readable MAVLink telemetry log (truncated or damaged?): {exc}", label) from None
    return found, bad, total


def _imu(found: dict, label: str) -> tuple[int, str, list, list[str]]:
    """(system, message type, messages of its first instance, what else the log has)."""
    counts = collections.Counter()
    for (system, kind), msgs in found.items():
        if kind in IMUS:
            counts[system] += len(msgs)
    if not counts:
        if any(kind == "RAW_IMU" for _, kind in found):
            raise DataError("only RAW_IMU messages, which MAVLink defines as raw values without any scaling: their "
                            "units cannot be settled; log SCALED_IMU or HIGHRES_IMU", label)
        raise DataError("no IMU messages (HIGHRES_IMU, SCALED_IMU*) in this telemetry log", label)
    system = counts.most_common(1)[0][0]
    kind = next(k for k in IMUS if found.get((system, k)))
    msgs = found[(system, kind)]
    if kind == "HIGHRES_IMU":
        first = min(getattr(m, "id", 0) for m in msgs)
        msgs = [m for m in msgs if getattr(m, "id", 0) == first]
    others = [f"system {s}" for s in counts if s != system]
    others += [k for k in IMUS if k != kind and found.get((system, k))]
    return system, kind, msgs, others


def _column(msgs: list, field: str) -> np.ndarray:
    return np.array([getattr(m, field) for m in msgs], dtype=np.float64)


def _table_columns(kind: str, msgs: list) -> tuple[dict[str, np.ndarray], str, bool]:
    """The IMU columns in SI units (mag in its own unit), the magnetometer's unit, whether it is there."""
    highres = kind == "HIGHRES_IMU"
    t = np.array([m.time_usec if highres else m.time_boot_ms * 1000 for m in msgs], dtype=np.int64)
    cols = {"time_us": t}
    acc, gyro = (1.0, 1.0) if highres else (MILLI_G, 1e-3)
    for axis in "xyz":
        cols[f"imu.{axis}acc"] = _column(msgs, f"{axis}acc") * acc
    for axis in "xyz":
        cols[f"imu.{axis}gyro"] = _column(msgs, f"{axis}gyro") * gyro
    mag = np.stack([_column(msgs, f"{axis}mag") for axis in "xyz"], -1)
    if highres:
        has_mag = any(m.fields_updated & MAG_UPDATED for m in msgs)
    else:
        has_mag = bool(np.any(mag != 0))
    if has_mag:
        cols.update(zip(MAG, mag.T))
    return cols, "G" if highres else "mG", has_mag


def _attitude(found: dict, system: int, t: np.ndarray, imu_msgs: list) -> tuple[list | None, str]:
    kind = next((k for k in ("ATTITUDE_QUATERNION", "ATTITUDE") if found.get((system, k))), None)
    if kind is None:
        return None, ""
    msgs = found[(system, kind)]
    if kind == "ATTITUDE_QUATERNION":
        q = np.stack([_column(msgs, f"q{k}") for k in range(1, 5)], -1)
    else:  # the NED frame's quaternion of the angles: as a Hamilton rotation, body vectors into NED
        q = quaternion_from_angles(NED, *(np.degrees(_column(msgs, f)) for f in ("roll", "pitch", "yaw")))
    if t[0] < EPOCH_US:
        stamps, how = np.array([m.time_boot_ms for m in msgs], dtype=np.int64) * 1000, "time_boot_ms"
    else:  # the IMU on the epoch, the attitude since boot: matched through the times of reception
        lag = np.median(t - np.array([m._timestamp * 1e6 for m in imu_msgs]))
        stamps, how = np.array([m._timestamp * 1e6 for m in msgs]) + lag, "reception time"
    return onto(t, stamps, q, nearest=True), f"{kind} ({len(msgs)} messages) as att.q1..q4 (the autopilot's " \
                                            f"estimate, body FRD -> NED): nearest sample by {how}"


def _gps(found: dict, system: int, first_reception: float) -> tuple:
    date = datetime.datetime.fromtimestamp(first_reception, tz=datetime.timezone.utc).date()
    msgs = found.get((system, "GPS_RAW_INT"), [])
    lat, lon = _column(msgs, "lat") * 1e-7, _column(msgs, "lon") * 1e-7
    ok = (_column(msgs, "fix_type") >= 3) & ~((lat == 0) & (lon == 0)) & (np.abs(lat) <= 90) if msgs else []
    where = (float(np.median(lat[ok])), float(np.median(lon[ok]))) if np.any(ok) else None
    return where, f"the tlog's GPS_RAW_INT ({int(np.sum(ok))} 3D fixes)", date


def read_tlog(path: str | os.PathLike, raw=None):
    """A telemetry log as ``(pyarrow.Table, notes, meta, facts)``: ``time_us`` (int64 us, the device's
    clock), ``imu.xacc..zacc`` (m/s^2), ``imu.xgyro..zgyro`` (rad/s), ``imu.xmag..zmag`` (G or mG, when
    sent), ``att.q1..q4`` (when the autopilot sent its attitude); ``raw`` is not used."""
    import pyarrow as pa

    label = str(path)
    found, bad, total = _messages(Path(path), label)
    system, kind, msgs, others = _imu(found, label)
    cols, mag_unit, has_mag = _table_columns(kind, msgs)
    order = np.argsort(cols["time_us"], kind="stable")  # telemetry arrives in order; a resent frame need not
    cols = {k: v[order] for k, v in cols.items()}
    msgs = [msgs[i] for i in order]
    t = cols["time_us"]
    span = (t[-1] - t[0]) / 1e6 if len(t) > 1 else 0.0
    rate = (len(t) - 1) / span if span > 0 else float("nan")
    notes = [f"MAVLink telemetry: {kind} of system {system} as the clock ({len(t)} rows, about {rate:.3g} Hz)"
             + (f"; also in the log: {', '.join(others)}" if others else "")]
    if kind != "HIGHRES_IMU":
        notes.append(f"{kind}: milli-g and mrad/s converted to m/s^2 and rad/s, as MAVLink defines them")
    if not has_mag:
        notes.append(f"no magnetometer: {kind}'s magnetometer fields were never updated")
    if bad:
        notes.append(f"{bad:,} of {total:,} frames could not be decoded (bad checksum or cut): skipped")
    q, how = _attitude(found, system, t, msgs)
    table = {"time_us": pa.array(t, pa.int64()), **{k: v for k, v in cols.items() if k != "time_us"}}
    if q is not None:
        table.update(zip(QUAT, q))
        notes.append(how)
    where, where_said, date = _gps(found, system, min(m._timestamp for m in msgs))
    said = {"date": "the tlog's first reception time (the ground station's clock, UTC)"}
    if where is not None:
        said["location"] = where_said
    facts = LAYOUT.facts(list(table), time="time_us", time_unit="us", quat=QUAT, units={"mag": mag_unit},
                         location=where, date=date, said=said)
    return pa.table(table), notes, {}, facts


def _probe(path: Path, head: bytes) -> bool:
    """A tlog by its name, or by its first frame: a plausible reception time, then a MAVLink 1 (0xFE)
    or 2 (0xFD) start byte."""
    if path.name.lower().endswith(".tlog"):
        return True
    if len(head) < 9 or head[8] not in (0xFE, 0xFD):
        return False
    seconds = int.from_bytes(head[:8], "big") / 1e6
    return 946_684_800 <= seconds <= 4_102_444_800  # 2000 to 2100


LAYOUT = Layout("mavlink", r"imu\.(?P<axis>[xyz])(?P<sensor>acc|gyro|mag)",
                {"acc": "accel", "gyro": "gyro", "mag": "mag"}, axes="NED", accel_sign="acceleration",
                units={"accel": "m/s^2", "gyro": "rad/s"},
                description="MAVLink telemetry log (HIGHRES_IMU or SCALED_IMU, ATTITUDE, GPS_RAW_INT): FRD body axes "
                            "(NED when level, nose north), specific force in m/s^2, rad/s, magnetometer in G or mG "
                            "(stated by the reader), 'time_us' the device's clock")
"""The table's columns, in MAVLink's conventions (common.xml: body FRD, the aeronautical frame)."""
FORMAT = Format("tlog", "a MAVLink telemetry log", probe=_probe, read=read_tlog, layout=LAYOUT, order=40,
                preload=("pymavlink.mavutil",))
