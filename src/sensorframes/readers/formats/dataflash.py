"""ArduPilot DataFlash logs (``.bin``) read with pymavlink's DataFlash reader into one table.

What the log's messages mean, from ArduPilot's "Onboard Message Log Messages" documentation and its
``LogStructure.h`` (each log carries its own ``FMT`` definitions, so field names are read, not
assumed):

- ``IMU`` (one message per instance, field ``I``, in logs from 2020 on; ``IMU``, ``IMU2``, ``IMU3``
  before): ``GyrX/Y/Z`` rad/s, ``AccX/Y/Z`` m/s^2 (specific force: level, ``AccZ`` reads about -9.8),
  body axes FRD (x forward, y right, z down: NED when level, nose north); ``TimeUS`` microseconds
  since boot (``TimeMS`` milliseconds in logs before 2015). The first instance is the table's
  clock; the others are named in the notes.
- ``MAG`` (instance field ``I``, or ``MAG``, ``MAG2``): ``MagX/Y/Z`` milligauss, body FRD, offsets
  applied; linearly interpolated onto the IMU's clock (:func:`..clock.onto`, NaN outside its span).
- ``GPS``: ``Status`` (3: 3D fix or better), ``Lat``/``Lng`` degrees (the ``L`` field type, 1e-7
  degrees, scaled by pymavlink); ``GWk``/``GMS`` (``Week``/``TimeMS`` in old logs): GPS week and
  milliseconds of the week, less 18 leap seconds (their count since 2017), the UTC date.
- The autopilot's own estimate: ``ATT`` ``Roll``/``Pitch``/``Yaw`` in degrees (aerospace Z-Y-X Euler
  angles of the body FRD against NED), else ``AHR2``'s, else the EKF quaternion ``XKQ`` (EKF3) or
  ``NKQ`` (EKF2), ``Q1..Q4`` scalar first, core 0. Written as ``ATT.q0..ATT.q3``, scalar first,
  rotating body FRD vectors into NED (PX4's ``vehicle_attitude`` direction), nearest sample.

Bytes pymavlink skips (a damaged stretch) are counted in the notes, with the first offset.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import re
import struct
from pathlib import Path

import numpy as np

from ...errors import DataError
from ...euler import quaternion_from_angles
from ...frames import NED
from ..clock import onto
from ..fixes import usable_fixes
from ..layouts import Layout
from . import Format

GPS_LEAP_SECONDS = 18
"""GPS time minus UTC since 2017-01-01 (the date is off by one only within 18 s of midnight before)."""
ATTITUDE = ("ATT", "AHR2", "XKQ", "NKQ", "XKQ1", "NKQ1")
"""The device's estimate, in order of preference."""
QUAT = tuple(f"ATT.q{k}" for k in range(4))
_SKIPPED = re.compile(r"Skipped (\d+) bad bytes in log at offset (\d+)")
_BAD_HEADER = re.compile(r"bad header 0x[0-9a-f]+ 0x[0-9a-f]+ at (\d+)")


def _messages(path: Path, label: str) -> tuple[dict[str, list], list[str]]:
    """Every message of the types read, by type name (an instance keyed ``IMU[1]``), and pymavlink's words."""
    try:
        from pymavlink import DFReader
    except ImportError:
        raise ImportError('reading ArduPilot DataFlash logs needs pymavlink: pip install "sensorframes[mavlink]"') \
            from None
    wanted = {"IMU", "IMU2", "IMU3", "MAG", "MAG2", "MAG3", "GPS", *ATTITUDE}
    said = io.StringIO()
    found: dict[str, list] = {}
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said), _python_indexer():
            log = DFReader.DFReader_binary(str(path), zero_time_base=True)
            try:
                while (m := log.recv_match(type=list(wanted))) is not None:
                    name = m.get_type()
                    inst = getattr(m, "I", None) if "I" in m.fmt.colhash else None
                    if name.startswith(("XKQ", "NKQ")) and "C" in m.fmt.colhash and m.C != 0:
                        continue  # core 0: the primary EKF core
                    found.setdefault(name if inst in (None, 0) else f"{name}[{inst}]", []).append(m)
            finally:
                log.close()
    except (ValueError, OSError, IndexError, KeyError, struct.error) as exc:  # pymavlink's on damaged files
        raise DataError(f"not a readable DataFlash log (truncated or damaged?): {exc}", label) from None
    return found, said.getvalue().splitlines()


@contextlib.contextmanager
def _python_indexer():
    """pymavlink's Python indexer while a log is opened: its compiled one prints each bad byte to the C
    stdout, past Python's redirection (a damaged log would flood the terminal); the Python one prints
    through ``sys.stderr``, which the reader collects into its notes."""
    before = os.environ.get("PYMAVLINK_FAST_INDEX")
    os.environ["PYMAVLINK_FAST_INDEX"] = "0"
    try:
        yield
    finally:
        if before is None:
            del os.environ["PYMAVLINK_FAST_INDEX"]
        else:
            os.environ["PYMAVLINK_FAST_INDEX"] = before


def _column(msgs: list, field: str) -> np.ndarray:
    return np.array([getattr(m, field) for m in msgs], dtype=np.float64)


def _clock(msgs: list, label: str) -> tuple[np.ndarray, str]:
    """The messages' own stamps (int64) and their unit."""
    cols = msgs[0].fmt.colhash
    if "TimeUS" in cols:
        return np.array([m.TimeUS for m in msgs], dtype=np.int64), "us"
    if "TimeMS" in cols:
        return np.array([m.TimeMS for m in msgs], dtype=np.int64), "ms"
    raise DataError(f"{msgs[0].get_type()} messages have neither TimeUS nor TimeMS", label)


def _on_unit(ts: np.ndarray, have: str, want: str) -> np.ndarray:
    """Stamps in ``have`` ("us" or "ms") in the clock's unit ``want`` (one log uses one: a safeguard)."""
    return ts * 1000 if (have, want) == ("ms", "us") else ts / 1000 if (have, want) == ("us", "ms") else ts


def _gps(msgs: list | None) -> tuple[tuple[float, float] | None, datetime.date | None, str, tuple[str, ...]]:
    if not msgs:
        return None, None, "", ()
    cols = msgs[0].fmt.colhash
    lat, lon, status = _column(msgs, "Lat"), _column(msgs, "Lng"), _column(msgs, "Status")
    usable, said = usable_fixes(lat, lon, "the DataFlash log's GPS")
    ok = (status >= 3) & usable
    where = (float(np.median(lat[ok])), float(np.median(lon[ok]))) if ok.any() else None
    week, ms = ("GWk", "GMS") if "GWk" in cols else ("Week", "TimeMS") if "Week" in cols else (None, None)
    date = None
    if week and ok.any():
        k = int(np.flatnonzero(ok)[0])
        gps = datetime.datetime(1980, 1, 6) + datetime.timedelta(weeks=int(getattr(msgs[k], week)),
                                                                 milliseconds=int(getattr(msgs[k], ms)))
        date = (gps - datetime.timedelta(seconds=GPS_LEAP_SECONDS)).date()
    return where, date, f"the DataFlash log's GPS ({int(ok.sum())} fixes with a 3D fix)", said


def _attitude(found: dict, t: np.ndarray, unit: str) -> tuple[list[np.ndarray] | None, str]:
    """The device's quaternion (body FRD -> NED, scalar first) on the clock ``t``, and its source."""
    name = next((n for n in ATTITUDE if found.get(n)), None)
    if name is None:
        return None, ""
    msgs = found[name]
    ts, att_unit = _clock(msgs, "")
    ts = _on_unit(ts, att_unit, unit)
    if "Roll" in msgs[0].fmt.colhash:
        q = quaternion_from_angles(NED, _column(msgs, "Roll"), _column(msgs, "Pitch"), _column(msgs, "Yaw"))
        # the NED frame's quaternion of the angles (q0 >= 0); as a Hamilton rotation it turns body vectors into NED
        how = f"{name} Roll/Pitch/Yaw (degrees, Z-Y-X)"
    else:
        q = np.stack([_column(msgs, f"Q{k}") for k in range(1, 5)], axis=-1)
        how = f"{name} Q1..Q4 (core 0)"
    return onto(t, ts, q, nearest=True), f"{how} as ATT.q0..q3 (the autopilot's estimate, body FRD -> NED): " \
                                        "nearest sample"


def _instances(found: dict, base: str, legacy: tuple[str, ...]) -> tuple[str | None, list[str]]:
    """The instance read (the first) and every instance of a sensor in the log."""
    every = sorted(n for n in found if n == base or n.startswith(f"{base}[") or n in legacy)
    return (every[0] if every else None), every


def read_dataflash(path: str | os.PathLike, raw=None):
    """A DataFlash log as ``(pyarrow.Table, notes, meta, facts)``: ``TimeUS`` (int64 us; ``TimeMS`` in
    ms for old logs), ``IMU.GyrX..Z`` (rad/s), ``IMU.AccX..Z`` (m/s^2), ``MAG.MagX..Z`` (mG, when the
    log has a compass), ``ATT.q0..q3`` (when it has an attitude estimate); ``raw`` is not used
    (pymavlink maps the file itself)."""
    import pyarrow as pa

    label = str(path)
    found, said = _messages(Path(path), label)
    imu, imus = _instances(found, "IMU", ("IMU2", "IMU3"))
    if imu is None:
        raise DataError("no IMU messages in this DataFlash log", label)
    msgs = found[imu]
    t, unit = _clock(msgs, label)
    time = "TimeUS" if unit == "us" else "TimeMS"
    cols: dict[str, object] = {time: pa.array(t, pa.int64())}
    for field in ("GyrX", "GyrY", "GyrZ", "AccX", "AccY", "AccZ"):
        cols[f"IMU.{field}"] = _column(msgs, field)
    others = ", ".join(n for n in imus if n != imu)
    notes = [f"ArduPilot DataFlash: the {imu} clock ({len(t)} rows, {time} in {unit})"
             + (f"; also in the log: {others}" if others else "")]
    mag, mags = _instances(found, "MAG", ("MAG2", "MAG3"))
    if mag is not None:
        ts, mag_unit = _clock(found[mag], label)
        ts = _on_unit(ts, mag_unit, unit)
        values = [_column(found[mag], f) for f in ("MagX", "MagY", "MagZ")]
        cols.update(zip(("MAG.MagX", "MAG.MagY", "MAG.MagZ"), onto(t, ts, values)))
        notes.append(f"{mag} ({len(ts)} rows, mG) linearly interpolated onto it (NaN outside its span)"
                     + (f"; also in the log: {', '.join(n for n in mags if n != mag)}" if len(mags) > 1 else ""))
    else:
        notes.append("no magnetometer: no MAG messages")
    q, how = _attitude(found, t, unit)
    if q is not None:
        cols.update(zip(QUAT, q))
        notes.append(how)
    bad = [int(m.group(1)) for line in said if (m := _BAD_HEADER.search(line))]  # one line per bad byte
    bad += [int(m.group(2)) + k for line in said if (m := _SKIPPED.search(line)) for k in range(int(m.group(1)))]
    if bad:
        notes.append(f"the log is damaged: {len(set(bad)):,} bytes that begin no message were skipped, the first "
                     f"at offset {min(bad):,}; read around them")
    location, date, where, said = _gps(found.get("GPS"))
    notes += said
    facts = LAYOUT.facts(list(cols), time=time, time_unit=unit, quat=QUAT, location=location, date=date, said=where)
    return pa.table(cols), notes, {}, facts


LAYOUT = Layout("ardupilot", r"(?P<sensor>IMU\.Acc|IMU\.Gyr|MAG\.Mag)(?P<axis>[XYZ])",
                {"imu.acc": "accel", "imu.gyr": "gyro", "mag.mag": "mag"}, axes="NED",
                accel_sign="acceleration", units={"accel": "m/s^2", "gyro": "rad/s", "mag": "mG"},
                description="ArduPilot DataFlash log (IMU, MAG, GPS, ATT, merged by the reader): FRD body axes "
                            "(NED when level, nose north), specific force in m/s^2 (level: z reads -9.8), rad/s, "
                            "milligauss, 'TimeUS' in us since boot")
"""The table's columns, in ArduPilot's conventions (LogStructure.h: IMU, MAG)."""
FORMAT = Format("dataflash", "an ArduPilot DataFlash log", magic=b"\xa3\x95\x80", read=read_dataflash,
                layout=LAYOUT, order=20, preload=("pymavlink.DFReader",))
"""ArduPilot's DataFlash format (AP_Logger): every message begins with the two bytes 0xA3 0x95 and its
type; a log begins with the FMT message (type 0x80) that defines FMT itself."""
