"""Multi-file logs merged on time into one table: Sensor Logger exports (a folder or a zip).

Sensor Logger (Android and iOS) writes one CSV per sensor, each with ``time`` (integer nanoseconds
since the epoch), ``seconds_elapsed`` and ``x``, ``y``, ``z`` (in any column order); units m/s^2,
rad/s, uT; ``Orientation.csv`` holds ``qx, qy, qz, qw``. Per Sensor Logger's unit reference,
``TotalAcceleration.csv`` includes gravity (Android), ``Accelerometer.csv`` excludes it, and iOS
writes ``Accelerometer.csv`` and ``Gravity.csv`` only; the accelerometer used here is
TotalAcceleration, else Accelerometer + Gravity (gravity interpolated onto the accelerometer's
clock), never the gravity-free acceleration alone.

The merged table runs on the accelerometer's clock (its exact ``time``); the gyroscope and the
magnetometer are interpolated linearly onto it (NaN outside their own time span: those rows are
kept and come out ``valid=false``), the orientation quaternion takes the nearest sample (its
components are not interpolated: q and -q are the same orientation). Everything is read into
memory: a phone recording is small.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import io
import os
import zipfile
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

import numpy as np

from ...errors import DataError, UsageError
from ...log.conventions import LayoutFacts
from ...log.settle import Told, spell
from ..clock import onto
from ..fixes import usable_fixes
from ..layouts import PHONE_AXES, Layout
from . import Format

FILES = ("TotalAcceleration.csv", "Accelerometer.csv", "Gravity.csv", "Gyroscope.csv", "Magnetometer.csv",
         "Orientation.csv", "Location.csv", "Metadata.csv")
"""The Sensor Logger files read."""
MAX_MEMBER_BYTES = 1 << 30
"""The largest Sensor Logger file read (1 GiB, some 10 million rows): a small zip can declare far more."""
OPTIONAL = ("Gyroscope.csv", "Magnetometer.csv", "Orientation.csv", "Location.csv")
"""The files an export may hold with no data rows (that sensor was off): a note; the accelerometer is needed."""
STREAM_BLOCK_BYTES = 1 << 20
"""Bytes of a file parsed at a time."""
SENSORS = {"Gyroscope.csv": ("Gyroscope", "rad/s"), "Magnetometer.csv": ("Magnetometer", "uT")}


def _too_large(name: str, size: int, label: str) -> DataError:
    return DataError(f"{name} holds {size:,} bytes; a Sensor Logger file is read into memory whole and may hold at "
                     f"most {MAX_MEMBER_BYTES:,} (split the recording, or convert it to Parquet)", label)


def _export_of(name: str) -> str:
    """The folder (inside a folder or a zip) a Sensor Logger file belongs to: its export."""
    return os.path.dirname(name.replace("\\", "/")) or "."


def _one_export(found: dict[str, list[str]], label: str) -> None:
    """Refuse a folder or zip holding more than one export (two phones' files would be merged together)."""
    exports = sorted({_export_of(n) for names in found.values() for n in names})
    if len(exports) > 1:
        shown = ", ".join(repr(e) for e in exports[:5]) + (" ..." if len(exports) > 5 else "")
        raise UsageError(f"{label}: holds {len(exports)} Sensor Logger exports ({shown}); their sensors would be "
                         "merged across recordings. Give one export's folder as INPUT (unpack a zip first)")


@dataclasses.dataclass(frozen=True)
class _Member:
    """One file of an export, opened each time it is read: a zip member is decompressed as it is parsed,
    never held whole in memory (a 1.4 MB zip may unpack to hundreds of MB)."""

    open: Callable[[], IO[bytes]]
    name: str

    def head(self, size: int = 1 << 16) -> bytes:
        with self.open() as fh:
            return fh.read(size)

    def read(self) -> bytes:
        with self.open() as fh:
            return fh.read(MAX_MEMBER_BYTES)


@contextlib.contextmanager
def _members(path: Path, raw=None) -> Iterator[dict[str, _Member]]:
    """The Sensor Logger files of a folder or a zip (found at any depth, in one export only), by file name,
    each of at most :data:`MAX_MEMBER_BYTES` (a zip's sizes are checked before it is decompressed); a zip
    stays open while they are read, and a damaged member is bad data."""
    label = str(path)
    if path.is_dir():
        found = {}
        for name in FILES:
            hits = sorted(path.rglob(name)) or sorted(path.rglob(name.lower()))
            if hits:
                found[name] = [str(h.relative_to(path)) for h in hits]
        _one_export(found, label)
        out = {}
        for name, hits in found.items():
            size = (path / hits[0]).stat().st_size
            if size > MAX_MEMBER_BYTES:
                raise _too_large(name, size, label)
            out[name] = _Member(functools.partial(open, path / hits[0], "rb"), name)
        yield out
        return
    try:
        with zipfile.ZipFile(raw if raw is not None else path) as zf:
            lower = {f.lower(): f for f in FILES}
            infos: dict[str, list] = {}
            for info in zf.infolist():
                base = lower.get(os.path.basename(info.filename).lower())
                if base is not None and not info.is_dir():
                    infos.setdefault(base, []).append(info)
            _one_export({k: [i.filename for i in v] for k, v in infos.items()}, label)
            out = {}
            for base, (info, *_) in infos.items():
                if info.file_size > MAX_MEMBER_BYTES:  # zipfile reads no more than the size it declares
                    raise _too_large(info.filename, info.file_size, label)
                out[base] = _Member(functools.partial(zf.open, info), base)
            yield out
    # a damaged member fails in zlib, an unknown compression or encryption in NotImplementedError/RuntimeError
    except (zipfile.BadZipFile, OSError, EOFError, zlib.error, NotImplementedError, RuntimeError,
            ValueError) as exc:
        raise DataError(f"not a readable zip file (truncated or damaged?): {exc}", label) from None


def _has_rows(member: _Member) -> bool:
    """Whether a file holds a line after its header (a sensor switched off leaves the header only)."""
    return sum(1 for line in member.head().splitlines()[:2] if line.strip()) > 1


def _table(member: _Member, name: str, label: str, columns: tuple[str, ...],
           optional: bool = False) -> dict[str, np.ndarray] | None:
    """The ``columns`` of one file, parsed as it is read; an optional file with no data rows (a header only:
    the sensor was off) is None, the caller's note."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    if optional and not _has_rows(member):
        return None
    types = {c: pa.int64() if c == "time" else pa.float64() for c in columns}
    try:
        with member.open() as fh:  # streamed block by block: the peak is the columns, not the text
            t = pacsv.open_csv(fh, read_options=pacsv.ReadOptions(block_size=STREAM_BLOCK_BYTES),
                               convert_options=pacsv.ConvertOptions(include_columns=list(columns),
                                                                    column_types=types, null_values=[""])).read_all()
    except (pa.ArrowInvalid, KeyError) as exc:
        raise DataError(f"{name}: cannot read the columns {', '.join(columns)}: {exc}", label) from None
    if t.column("time").null_count:
        raise DataError(f"{name}: empty cells in 'time'", label)
    parsed = {c: t.column(c) for c in columns}
    del t
    out = {}
    for c in columns:  # each column's Arrow chunks let go as soon as it is a NumPy array: no second copy
        out[c] = parsed.pop(c).to_numpy(zero_copy_only=False)
    if len(out["time"]) == 0:
        if optional:
            return None
        raise DataError(f"{name}: no data rows", label)
    if np.any(np.diff(out["time"]) < 0):
        raise DataError(f"{name}: 'time' goes backwards; cannot merge on it", label)
    return out


def _onto(t: np.ndarray, src: dict[str, np.ndarray], cols: tuple[str, ...], nearest: bool = False) -> list:
    """``src`` columns at the times ``t`` (ns) on the shared clock (:func:`..clock.onto`): linear, NaN
    outside the source's span, or the nearest sample."""
    return onto(t, src["time"], [src[c] for c in cols], nearest)


def _accelerometer(files: dict[str, _Member], label: str) -> tuple[dict[str, np.ndarray], str]:
    xyz = ("time", "seconds_elapsed", "x", "y", "z")
    if "TotalAcceleration.csv" in files:
        return _table(files["TotalAcceleration.csv"], "TotalAcceleration.csv", label, xyz), "TotalAcceleration.csv"
    if "Accelerometer.csv" in files and "Gravity.csv" in files:
        acc = _table(files["Accelerometer.csv"], "Accelerometer.csv", label, xyz)
        grav = _table(files["Gravity.csv"], "Gravity.csv", label, xyz)
        g = _onto(acc["time"], grav, ("x", "y", "z"))
        for c, v in zip("xyz", g):
            acc[c] = acc[c] + v  # acceleration without gravity + gravity = what an accelerometer reads
        return acc, "Accelerometer.csv + Gravity.csv (summed)"
    if "Accelerometer.csv" in files:
        raise DataError("Sensor Logger's Accelerometer.csv excludes gravity; the orientation needs "
                        "TotalAcceleration.csv (Android) or Gravity.csv (iOS) as well", label)
    raise UsageError(f"{label}: a folder or zip, but not a Sensor Logger export (no TotalAcceleration.csv or "
                     f"Accelerometer.csv); folders of Parquet files need {spell('engine')} dask")


def read_sensor_logger(path: str | os.PathLike, raw=None):
    """A Sensor Logger export merged into one table: ``(pyarrow.Table, notes, meta, facts)``.

    ``raw``: the zip file already open (read from it, not opened again); ``facts`` the
    :class:`~sensorframes.log.conventions.LayoutFacts` of the export (its columns, units, axes).

    Columns: ``time`` (int64 ns since the epoch, exact), ``seconds_elapsed``, ``TotalAcceleration
    x (m/s^2)``..., ``Gyroscope x (rad/s)``..., ``Magnetometer x (uT)``... and ``qx, qy, qz, qw``
    when those files exist. ``meta["location"]`` is the median (lat, lon) of ``Location.csv``.
    """

    path = Path(path)
    with _members(path, raw) as files:
        return _merged(files, str(path))


def _merged(files: dict[str, _Member], label: str):
    """:func:`read_sensor_logger` of the export's files."""
    import pyarrow as pa

    acc, source = _accelerometer(files, label)
    t = acc["time"]
    cols: dict[str, object] = {"time": pa.array(t, pa.int64()), "seconds_elapsed": acc["seconds_elapsed"]}
    for c in "xyz":
        cols[f"TotalAcceleration {c} (m/s^2)"] = acc[c]
    notes = [f"Sensor Logger export merged on the clock of {source} ({len(t)} rows)"]
    for name in list(files):  # a sensor switched off leaves a header only: a note, not a refusal
        if name in OPTIONAL and not _has_rows(files[name]):
            del files[name]
            notes.append(f"{name} holds no data rows (a header only): not used")
    for name, (sensor, unit) in SENSORS.items():
        if name in files:
            src = _table(files[name], name, label, ("time", "x", "y", "z"))
            for c, v in zip("xyz", _onto(t, src, ("x", "y", "z"))):
                cols[f"{sensor} {c} ({unit})"] = v
            notes.append(f"{name} ({len(src['time'])} rows) linearly interpolated onto it (NaN outside its span)")
    if "Orientation.csv" in files:
        src = _table(files["Orientation.csv"], "Orientation.csv", label, ("time", "qx", "qy", "qz", "qw"))
        for c, v in zip(("qx", "qy", "qz", "qw"), _onto(t, src, ("qx", "qy", "qz", "qw"), nearest=True)):
            cols[c] = v
        notes.append("Orientation.csv: nearest sample")
    meta: dict[str, object] = {"files": sorted(files)}
    said: dict[str, str] = {}
    if "Location.csv" in files:
        _location(files["Location.csv"], label, meta, said, notes)
    sign, said_sign = _platform_sign(files["Metadata.csv"].read() if "Metadata.csv" in files else None)
    if sign is not None:
        said["accel_sign"] = said_sign
    evidence = {}
    if "Orientation.csv" in files:
        up = _sign_from_orientation(files, acc, label)
        if up is not None:
            evidence["accel_sign"] = up
    facts = dataclasses.replace(_facts(cols, meta), accel_sign=sign, from_metadata=said, evidence=evidence)
    return pa.table(cols), notes, meta, facts


def _location(data: _Member, label: str, meta: dict, said: dict, notes: list) -> None:
    """The median of Location.csv's fixes into ``meta["location"]``; (0, 0) (no fix yet) is skipped, and
    an impossible position (|latitude| > 90, |longitude| > 180) is named in a note, never taken for one."""
    loc = _table(data, "Location.csv", label, ("time", "latitude", "longitude"))
    lat, lon = loc["latitude"], loc["longitude"]
    ok, fix_notes = usable_fixes(lat, lon, "Location.csv")
    notes.extend(fix_notes)
    if ok.any():
        meta["location"] = (float(np.median(lat[ok])), float(np.median(lon[ok])))
        said["location"] = f"Sensor Logger's Location.csv (median of {int(ok.sum())} fixes)"


def _platform_sign(metadata: bytes | None) -> tuple[str | None, str]:
    """The accelerometer sign Sensor Logger's ``Metadata.csv`` implies, and why.

    Sensor Logger's documentation (awesome-sensor-logger, COORDINATES.md and CROSSPLATFORM.md): its
    acceleration and gravity follow the applied force on Android (flat, screen up: gravity +z) and the
    inertial force on iOS (-z), unless "Standardise Units & Frames" (app 1.29 on, off by default)
    converts iOS to Android's convention. So Android, or iOS standardised, is acceleration-positive;
    iOS otherwise gravity-positive. None when the file or its platform is missing.
    """
    if not metadata:
        return None, ""
    try:
        rows = list(csv.reader(io.StringIO(metadata.decode("utf-8-sig", errors="replace"))))
    except csv.Error:
        return None, ""
    if len(rows) < 2:
        return None, ""
    row = {k.strip().lower(): v.strip() for k, v in zip(rows[0], rows[1])}
    platform = row.get("platform", "").lower()
    standard = next((v for k, v in row.items() if k.startswith(("standardis", "standardiz"))), None)
    if platform == "android":
        return "acceleration", "Metadata.csv: platform android (Sensor Logger reports the applied force)"
    if platform != "ios":
        return None, ""
    if standard is not None and standard.lower() in ("true", "1", "yes", "on"):
        return "acceleration", "Metadata.csv: platform ios, standardised to Android's convention"
    state = "not standardised" if standard is not None else "no standardisation column (an app before 1.29)"
    return "gravity", f"Metadata.csv: platform ios, {state} (Sensor Logger reports the inertial force)"


def _sign_from_orientation(files: dict[str, _Member], acc: dict[str, np.ndarray], label: str) -> Told | None:
    """The accelerometer sign told by the export's own orientation.

    Orientation.csv's quaternion (device -> a z-up earth frame, Sensor Logger's COORDINATES.md) gives
    the earth's "up" in device axes; an acceleration-positive accelerometer (or Gravity.csv, in the
    same convention) points along it, a gravity-positive one against it. The whole vector is
    compared, so a phone held upright (its z horizontal) is told as well as a flat one. "Up" is the
    third row of the quaternion's matrix if it rotates device to earth, its third column if the other
    way: the one the readings lie along (median |cos| at least :data:`ALONG`) is used, so the sign
    does not rest on the quaternion's direction. Rows where the reading is within 60 deg of the
    horizontal plane through "up" are not counted.
    """
    q = _table(files["Orientation.csv"], "Orientation.csv", label, ("time", "qx", "qy", "qz", "qw"))
    with_gravity = "Gravity.csv" in files
    src = _table(files["Gravity.csv"], "Gravity.csv", label, ("time", "x", "y", "z")) if with_gravity else acc
    qx, qy, qz, qw = (np.asarray(v, dtype=float) for v in _onto(src["time"], q, ("qx", "qy", "qz", "qw"), nearest=True))
    norm = qx * qx + qy * qy + qz * qz + qw * qw
    rzz = (qw * qw - qx * qx - qy * qy + qz * qz) / norm
    row = np.stack([2 * (qx * qz - qw * qy) / norm, 2 * (qy * qz + qw * qx) / norm, rzz], -1)  # device -> earth
    column = np.stack([2 * (qx * qz + qw * qy) / norm, 2 * (qy * qz - qw * qx) / norm, rzz], -1)  # earth -> device
    v = np.stack([src["x"], src["y"], src["z"]], -1)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    best = None
    for up in (row, column):
        cos = np.sum(up * v, axis=1)
        fine = np.isfinite(cos)
        along = float(np.median(np.abs(cos[fine]))) if fine.any() else 0.0
        if best is None or along > best[0]:
            best = (along, cos)
    along, cos = best
    ok = np.isfinite(cos) & (np.abs(cos) > 0.5)
    if along < ALONG or ok.sum() < 3:
        return None
    agree = np.sign(cos[ok])
    positive = float(np.median(agree)) > 0
    share = float(np.mean(agree == (1.0 if positive else -1.0)))
    which = "Gravity.csv" if with_gravity else "the accelerometer"
    return Told("acceleration" if positive else "gravity", 0.95 * float(np.clip(2 * share - 1, 0, 1)),
                f"Orientation.csv's vertical against {which}: {which} points "
                f"{'up' if positive else 'down'} ({100 * share:.0f}% of {int(ok.sum())} samples)")


ALONG = 0.8
"""How closely (median |cos|) the readings must lie along the quaternion's "up" for its sign to count."""


def _facts(cols: dict, meta: dict) -> LayoutFacts:
    columns = {"accel": tuple(f"TotalAcceleration {c} (m/s^2)" for c in "xyz")}
    units = {"accel": "m/s^2"}
    for name, (sensor, unit) in SENSORS.items():
        key = {"Gyroscope.csv": "gyro", "Magnetometer.csv": "mag"}[name]
        if f"{sensor} x ({unit})" in cols:
            columns[key] = tuple(f"{sensor} {c} ({unit})" for c in "xyz")
            units[key] = unit
    if "qw" in cols:
        columns["quat"] = ("qx", "qy", "qz", "qw")
    return LayoutFacts(LAYOUT.name, columns, units, axes=LAYOUT.axes, accel_sign=LAYOUT.accel_sign,
                       mag_axes=LAYOUT.mag_axes, time="time", time_unit="ns", location=meta.get("location"))


LAYOUT = Layout("sensor-logger",
                r"(?P<sensor>TotalAcceleration|Gyroscope|Magnetometer) (?P<axis>[xyz]) \((?P<unit>.+)\)",
                {"totalacceleration": "accel", "gyroscope": "gyro", "magnetometer": "mag"}, axes="ENU",
                accel_sign=None, units={},
                description="Sensor Logger (folder or zip of TotalAcceleration.csv or Accelerometer.csv + "
                            "Gravity.csv, Gyroscope.csv, Magnetometer.csv, Orientation.csv; merged by the reader): "
                            f"m/s^2, rad/s, uT, time in ns since the epoch; {PHONE_AXES}; sign differs by platform "
                            "(Android acceleration-positive, iOS gravity-positive unless 'Standardise Units & "
                            "Frames')")
"""The merged table's columns: the phone's axes (ENU when flat, screen up, top edge north); the sign
is the platform's (:func:`_platform_sign`), so the layout states none."""
FORMAT = Format("sensor-logger", "a Sensor Logger export (folder or zip)", magic=b"PK\x03\x04",
                folder=lambda path: True, read=read_sensor_logger, layout=LAYOUT, order=80)
"""PKWARE's APPNOTE (the .ZIP file format): a zip begins with a local file header, signature
0x04034b50 (little-endian: ``PK\x03\x04``). Any folder no other format claims (``order``: last) is
read as a Sensor Logger export, which refuses one that is not."""
