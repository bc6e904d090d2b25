"""SensorLog (iOS) exports whose sensors run on their own clocks, aligned onto the accelerometer's.

SensorLog writes one row per accelerometer update with every sensor's latest reading beside it and,
per sensor, the time that reading was taken: ``accelerometerTimestamp_sinceReboot(s)``,
``gyroTimestamp_sinceReboot(s)``, ``magnetometerTimestamp_sinceReboot(s)``,
``motionTimestamp_sinceReboot(s)`` (seconds since the phone booted; with or without the ``(s)``).
Read as they are, the gyroscope and magnetometer are late or early by up to a sample period (tens of
ms). :func:`aligned` reads such a file whole (a phone recording is small), puts each sensor's
readings at their own times and interpolates them linearly onto the accelerometer's clock (NaN
outside their own span; repeated readings, one per row until the sensor updates, are taken once, at
their first time); the device's quaternion (``motionQuaternion*``) takes the nearest sample (q and -q
are one orientation: its components are not interpolated). Every other column passes through as
read. NumPy and pyarrow.
"""

from __future__ import annotations

import numpy as np

from ...errors import UsageError
from ..clock import onto
from ..layouts import PHONE_AXES, Layout, by_name, header_facts
from . import Format

CLOCKS = {"gyro": "gyrotimestamp_sincereboot", "mag": "magnetometertimestamp_sincereboot",
          "quat": "motiontimestamp_sincereboot"}
"""Each sensor's clock column (lower case, without its optional ``(s)``)."""
NAMES = {"gyro": "gyroscope", "mag": "magnetometer", "quat": "motion (quaternion)"}


def _clock(names, stem: str) -> str | None:
    return by_name(names, (stem + "(s)", stem))


def _readings(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A sensor's readings at their own times: each time once (its first row), in increasing order."""
    ok = np.isfinite(t) & np.isfinite(values).all(axis=1)
    times, first = np.unique(t[ok], return_index=True)
    return times, values[ok][first]


def aligned(reader):
    """``(pyarrow.Table, notes, meta, None)`` of a SensorLog CSV whose gyroscope, magnetometer or motion
    readings have their own clock columns, aligned onto the accelerometer's; None for any other file
    (read as it is). The table keeps the header's column order; the layout is then told by its header."""
    import pyarrow as pa

    names = list(reader.names)
    if len(set(names)) != len(names):
        return None
    try:
        facts = header_facts(names, reader.label, require=("accel",))
    except UsageError:
        return None
    if facts.name != "sensorlog" or facts.time is None or facts.time not in names:
        return None
    clocks = {s: c for s in CLOCKS if facts.columns.get(s) and (c := _clock(names, CLOCKS[s]))}
    if not clocks:
        return None
    numeric = list(dict.fromkeys([facts.time, *clocks.values(), *(c for s in clocks for c in facts.columns[s])]))
    passthrough = [n for n in names if n not in numeric]
    parts: dict[str, list] = {n: [] for n in names}
    for chunk in reader.chunks(numeric, passthrough):
        for n in names:
            parts[n].append(chunk.columns[n])
    columns = {n: np.concatenate(parts[n]) for n in numeric}
    t_acc = columns[facts.time]
    notes = []
    for sensor, clock in clocks.items():
        cols = facts.columns[sensor]
        t, v = _readings(columns[clock], np.stack([columns[c] for c in cols], axis=-1))
        moved = np.stack(onto(t_acc, t, v, nearest=sensor == "quat"), axis=-1)
        for k, c in enumerate(cols):
            columns[c] = moved[:, k]
        lag = np.nanmedian(columns[clock] - t_acc) * 1e3 if len(t_acc) else float("nan")
        how = "nearest sample" if sensor == "quat" else "linearly interpolated, NaN outside its span"
        notes.append(f"SensorLog: the {NAMES[sensor]} on its own clock {clock!r} (median {lag:+.1f} ms from the "
                     f"accelerometer's), {len(t)} readings put onto {facts.time!r} ({how})")
    table = {}
    for n in names:
        if n in columns:
            table[n] = pa.array(columns[n], pa.float64())
        else:
            table[n] = pa.concat_arrays([a for p in parts[n] for a in getattr(p, "chunks", [p])])
    return pa.table(table), notes, {}, None


LAYOUT = Layout("sensorlog", r"(?P<sensor>accelerometerAcceleration|gyroRotation|magnetometer)(?P<axis>[XYZ])"
                             r"(?:\((?P<unit>[^)]*)\))?",
                {"accelerometeracceleration": "accel", "gyrorotation": "gyro", "magnetometer": "mag"}, axes="ENU",
                accel_sign="gravity", units={"accel": "g", "gyro": "rad/s", "mag": "uT"},
                description="SensorLog (iOS): 'accelerometerAccelerationX(G)' or 'accelerometerAccelerationX' (g), "
                            "'gyroRotationX(rad/s)' (rad/s), 'magnetometerX(µT)' (µT), 'motionQuaternionW(R)' (the "
                            "device's orientation), each sensor's own 'accelerometerTimestamp_sinceReboot(s)', "
                            "'gyroTimestamp_sinceReboot(s)'... clock; Core Motion axes (" + PHONE_AXES + "); "
                            "gravity-positive (flat, screen up, z reads -1 g), like Windows")
"""SensorLog's columns; Core Motion reports acceleration in g, gravity-positive (Apple's CMAcceleration)."""
FORMAT = Format("sensorlog", "a SensorLog CSV export", refine=aligned, layout=LAYOUT, order=30)
"""A CSV variant: recognised once its header is read (:func:`aligned`), no magic of its own."""
