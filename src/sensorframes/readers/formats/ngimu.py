"""NGIMU session folders: the CSV files x-io's NGIMU writes (or its GUI converts from the SD card).

One CSV per message, named by it, each with its own ``Time (s)`` column (the device's clock, seconds):

- ``sensors.csv``: ``Time (s)``, ``Gyroscope X (deg/s)``.., ``Accelerometer X (g)``..,
  ``Magnetometer X (uT)``.. (and ``Barometer (hPa)``, passed over): the table's clock.
- ``quaternion.csv``: ``Time (s),W,X,Y,Z``: the device's AHRS estimate, put onto the sensors' clock
  by nearest sample (q and -q are one orientation: its components are not interpolated), as
  ``Quaternion W``..``Z``. x-io documents it as the rotation of the sensor frame into the earth
  frame, the earth frame NWU, north the magnetic one (:data:`...orient.estimate.DOCUMENTED`).

The sensor axes and sign are x-io's, stated once in the ``x-io`` layout (:mod:`..layouts`): NWU at
the identity, acceleration-positive (flat, z up, the accelerometer reads +1 g). The other files of a
session (``euler.csv``, ``earth.csv``, ``battery.csv``...) are not read. A folder with either of the
two files is this format's, so an incomplete one is refused as an NGIMU session, naming what is
missing.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from ...errors import DataError
from ...log.conventions import LayoutFacts
from ..clock import onto
from ..layouts import LAYOUTS
from . import Format

FILES = ("sensors.csv", "quaternion.csv")
MAX_FILE_BYTES = 1 << 30
"""The largest session file read (1 GiB): each is read into memory whole."""
XIO = next(layout for layout in LAYOUTS if layout.name == "x-io")
TIME = "Time (s)"
GYRO = tuple(f"Gyroscope {a} (deg/s)" for a in "XYZ")
ACCEL = tuple(f"Accelerometer {a} (g)" for a in "XYZ")
MAG = tuple(f"Magnetometer {a} (uT)" for a in "XYZ")
QUAT_FILE = ("W", "X", "Y", "Z")
QUAT = tuple(f"Quaternion {c}" for c in QUAT_FILE)


def _sessions(folder: Path) -> list[Path]:
    """The session folders (with ``sensors.csv`` or ``quaternion.csv``): the folder itself, else one level down."""
    if any((folder / f).is_file() for f in FILES):
        return [folder]
    return sorted({p.parent for f in FILES for p in folder.glob(f"*/{f}")})


def _csv(path: Path, wanted: tuple[str, ...], label: str) -> tuple[np.ndarray, np.ndarray]:
    """(times in s, float64 values of the ``wanted`` columns) of one session file; missing columns refused."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    if path.stat().st_size > MAX_FILE_BYTES:
        raise DataError(f"{path.name} holds {path.stat().st_size:,} bytes; at most {MAX_FILE_BYTES:,} are read", label)
    data = path.read_bytes()
    header = [h.strip() for h in data.split(b"\n", 1)[0].decode("utf-8", errors="replace").strip().split(",")]
    missing = [c for c in (TIME, *wanted) if c not in header]
    if missing:
        raise DataError(f"NGIMU session: {path.name} lacks the columns {', '.join(repr(c) for c in missing)} (its "
                        f"header: {','.join(header)[:120]!r})", label)
    try:
        table = pacsv.read_csv(io.BytesIO(data), convert_options=pacsv.ConvertOptions(
            include_columns=[TIME, *wanted], column_types={c: pa.float64() for c in (TIME, *wanted)}))
    except (pa.ArrowInvalid, KeyError) as exc:
        raise DataError(f"NGIMU session: {path.name} cannot be read: {exc}", label) from None
    if table.num_rows == 0:
        raise DataError(f"NGIMU session: {path.name} has no data rows", label)
    t = table.column(TIME).to_numpy(zero_copy_only=False)
    return t, np.stack([table.column(c).to_numpy(zero_copy_only=False) for c in wanted], -1)


def read_ngimu(path: str | os.PathLike, raw=None):
    """An NGIMU session folder as ``(pyarrow.Table, notes, meta, facts)``: ``Time (s)``,
    ``Gyroscope X (deg/s)``.., ``Accelerometer X (g)``.., ``Magnetometer X (uT)``.. from
    ``sensors.csv``, and ``Quaternion W``..``Z`` from ``quaternion.csv`` when it is there.
    A session without ``sensors.csv``, or two sessions in one folder, is refused (:class:`DataError`)."""
    import pyarrow as pa

    label = str(path)
    found = _sessions(Path(path))
    if len(found) != 1:
        raise DataError(f"{len(found)} NGIMU sessions in this folder ({', '.join(p.name for p in found)}): read "
                        "each session's folder on its own", label)
    folder = found[0]
    if not (folder / "sensors.csv").is_file():
        raise DataError(f"NGIMU session {folder.name!r}: no sensors.csv (the gyroscope, accelerometer and "
                        "magnetometer); a quaternion alone cannot be read as a log", label)
    t, sensors = _csv(folder / "sensors.csv", GYRO + ACCEL + MAG, label)
    cols: dict[str, object] = {TIME: pa.array(t, pa.float64())}
    cols.update(zip(GYRO + ACCEL + MAG, sensors.T))
    notes = [f"NGIMU session {folder.name!r}: sensors.csv as the clock ({len(t)} rows, Time in s)"]
    columns = {"accel": ACCEL, "gyro": GYRO, "mag": MAG}
    if (folder / "quaternion.csv").is_file():
        tq, q = _csv(folder / "quaternion.csv", QUAT_FILE, label)
        cols.update(zip(QUAT, onto(t, tq, q, nearest=True)))
        columns["quat"] = QUAT
        notes.append(f"quaternion.csv ({len(tq)} rows; the device's AHRS estimate, sensor->earth, NWU): nearest "
                     "sample")
    else:
        notes.append("no orientation estimate of the device's own: no quaternion.csv")
    facts = LayoutFacts("ngimu", columns, {"accel": "g", "gyro": "deg/s", "mag": "uT"}, axes=XIO.axes,
                        accel_sign=XIO.accel_sign, mag_axes=XIO.mag_axes, time=TIME, time_unit="s")
    return pa.table(cols), notes, {}, facts


FORMAT = Format("ngimu", "an NGIMU session folder", folder=lambda path: bool(_sessions(path)), read=read_ngimu,
                order=45)
"""Tried after x-IMU3 exports (their file names differ) and before Sensor Logger, which takes any folder."""
