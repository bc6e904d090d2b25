"""x-IMU3 exports: the folder the x-IMU3 GUI's data logger (or its file converter) writes for a device.

One CSV per message type, as the x-IMU3 API writes them (x-IMU3-Software, ``x-IMU3-API/Rust/src/
data_messages/*_message.rs``, ``get_csv_headings``):

- ``Inertial.csv``: ``Timestamp (us)`` (the device's clock, microseconds), ``Gyroscope X (deg/s)``..,
  ``Accelerometer X (g)``..: the table's clock.
- ``Magnetometer.csv``: ``Timestamp (us)``, then x, y, z in "a.u." (arbitrary units, the API's word):
  their unit is not stated, so it is left to the data or ``mag_units``; linearly interpolated onto
  the inertial clock (:func:`..clock.onto`, NaN outside its span).
- ``Quaternion.csv``: ``Timestamp (us),W,X,Y,Z``: the device's AHRS estimate, nearest sample. Its
  earth frame is the device's "AHRS axes convention" setting (NWU, ENU or NED), which the export
  does not record: it is told by the quaternion's own evidence (gravity in its frame against the
  accelerometer, as for any quaternion columns), never assumed.

The sensor axes and sign are x-io's, stated once in the ``x-io`` layout (:mod:`..layouts`): the
axes printed on the device, NWU at the identity of the default convention; acceleration-positive
(flat, z up, the accelerometer reads +1 g).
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

FILES = ("Inertial.csv", "Magnetometer.csv", "Quaternion.csv")
MAX_FILE_BYTES = 1 << 30
"""The largest export file read (1 GiB): each is read into memory whole."""
XIO = next(layout for layout in LAYOUTS if layout.name == "x-io")
ACCEL = tuple(f"Accelerometer {a} (g)" for a in "XYZ")
GYRO = tuple(f"Gyroscope {a} (deg/s)" for a in "XYZ")
MAG = tuple(f"Magnetometer {a} (a.u.)" for a in "XYZ")
QUAT = ("Quaternion W", "Quaternion X", "Quaternion Y", "Quaternion Z")


def _exports(folder: Path) -> list[Path]:
    """The device folders (``Inertial.csv`` in the folder itself or one level down)."""
    here = [folder] if (folder / "Inertial.csv").is_file() else []
    return here or sorted(p.parent for p in folder.glob("*/Inertial.csv"))


def _csv(path: Path, width: int, label: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(header, int64 timestamps, float64 values) of one export CSV, its first column the timestamp."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    if path.stat().st_size > MAX_FILE_BYTES:
        raise DataError(f"{path.name} holds {path.stat().st_size:,} bytes; at most {MAX_FILE_BYTES:,} are read", label)
    data = path.read_bytes()
    header = data.split(b"\n", 1)[0].decode("utf-8", errors="replace").strip().split(",")
    if len(header) < width or header[0] != "Timestamp (us)":
        raise DataError(f"{path.name}: not an x-IMU3 export (header {','.join(header)[:80]!r}, expected "
                        f"'Timestamp (us)' and {width - 1} values)", label)
    types = {header[0]: pa.int64(), **{h: pa.float64() for h in header[1:width]}}
    try:
        table = pacsv.read_csv(io.BytesIO(data), convert_options=pacsv.ConvertOptions(
            include_columns=header[:width], column_types=types))
    except (pa.ArrowInvalid, KeyError) as exc:
        raise DataError(f"{path.name}: cannot be read: {exc}", label) from None
    t = table.column(0).to_numpy(zero_copy_only=False)
    values = np.stack([table.column(k).to_numpy(zero_copy_only=False) for k in range(1, width)], -1)
    if len(t) == 0:
        raise DataError(f"{path.name}: no data rows", label)
    return header, t, values


def read_ximu3(path: str | os.PathLike, raw=None):
    """An x-IMU3 export folder as ``(pyarrow.Table, notes, meta, facts)``: ``Timestamp (us)`` (int64),
    ``Gyroscope X (deg/s)``.., ``Accelerometer X (g)``.., ``Magnetometer X (a.u.)``.. and
    ``Quaternion W``..``Z`` when those files exist."""
    import pyarrow as pa

    label = str(path)
    found = _exports(Path(path))
    if len(found) != 1:
        raise DataError(f"{len(found)} x-IMU3 device exports in this folder ({', '.join(p.name for p in found)}): "
                        "read each device's folder on its own", label)
    folder = found[0]
    _, t, inertial = _csv(folder / "Inertial.csv", 7, label)
    cols: dict[str, object] = {"Timestamp (us)": pa.array(t, pa.int64())}
    cols.update(zip(GYRO + ACCEL, inertial.T))
    notes = [f"x-IMU3 export {folder.name!r}: Inertial.csv as the clock ({len(t)} rows, Timestamp in us)"]
    if (folder / "Magnetometer.csv").is_file():
        _, tm, mag = _csv(folder / "Magnetometer.csv", 4, label)
        cols.update(zip(MAG, onto(t, tm, mag)))
        notes.append(f"Magnetometer.csv ({len(tm)} rows, a.u.: its unit is not stated) linearly interpolated "
                     "onto it (NaN outside its span)")
    else:
        notes.append("no magnetometer: no Magnetometer.csv")
    if (folder / "Quaternion.csv").is_file():
        _, tq, q = _csv(folder / "Quaternion.csv", 5, label)
        cols.update(zip(QUAT, onto(t, tq, q, nearest=True)))
        notes.append("Quaternion.csv (the device's AHRS estimate; its earth frame, a device setting, is told by "
                     "its evidence): nearest sample")
    columns = {"accel": ACCEL, "gyro": GYRO}
    if MAG[0] in cols:
        columns["mag"] = MAG
    if QUAT[0] in cols:
        columns["quat"] = QUAT
    facts = LayoutFacts("x-imu3", columns, {"accel": "g", "gyro": "deg/s"}, axes=XIO.axes,
                        accel_sign=XIO.accel_sign, mag_axes=XIO.mag_axes, time="Timestamp (us)", time_unit="us")
    return pa.table(cols), notes, {}, facts


FORMAT = Format("x-imu3", "an x-IMU3 export folder", folder=lambda path: bool(_exports(path)), read=read_ximu3,
                order=40)
