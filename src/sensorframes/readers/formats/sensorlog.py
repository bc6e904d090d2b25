"""SensorLog (iOS) exports whose sensors run on their own clocks, aligned onto the accelerometer's.

SensorLog writes one row per accelerometer update with every sensor's latest reading beside it and,
per sensor, the time that reading was taken: ``accelerometerTimestamp_sinceReboot(s)``,
``gyroTimestamp_sinceReboot(s)``, ``magnetometerTimestamp_sinceReboot(s)``,
``motionTimestamp_sinceReboot(s)`` (seconds since the phone booted; with or without the ``(s)``).
Read as they are, the gyroscope and magnetometer are late or early by up to a sample period (tens of
ms). The magnetometer is the raw ``magnetometerX(µT)``... columns, or, in an export without them,
the calibrated ``motionMagneticFieldX(µT)``... (on the motion clock): see :class:`SensorLogLayout`.
:func:`aligned` reads such a file whole (a phone recording is small), puts each sensor's
readings at their own times and interpolates them linearly onto the accelerometer's clock (NaN
outside their own span; repeated readings, one per row until the sensor updates, are taken once, at
their first time); the device's quaternion (``motionQuaternion*``) takes the nearest sample (q and -q
are one orientation: its components are not interpolated). Every other column passes through as
read. NumPy and pyarrow.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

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


def clock_of(sensor: str, columns: Sequence[str]) -> str:
    """The clock column stem of a sensor's columns: the calibrated field is Core Motion's device-motion
    output, timed by the motion clock, not the magnetometer's."""
    if sensor == "mag" and columns[0].lower().startswith(CALIBRATED.lower()):
        return CLOCKS["quat"]
    return CLOCKS[sensor]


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
    clocks = {s: c for s in CLOCKS if facts.columns.get(s) and (c := _clock(names, clock_of(s, facts.columns[s])))}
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
        what = "calibrated magnetic field (motionMagneticField)" if clock_of(sensor, cols) != CLOCKS[sensor] \
            else NAMES[sensor]
        notes.append(f"SensorLog: the {what} on its own clock {clock!r} (median {lag:+.1f} ms from the "
                     f"accelerometer's), {len(t)} readings put onto {facts.time!r} ({how})")
    table = {}
    for n in names:
        if n in columns:
            table[n] = pa.array(columns[n], pa.float64())
        else:
            table[n] = pa.concat_arrays([a for p in parts[n] for a in getattr(p, "chunks", [p])])
    return pa.table(table), notes, {}, None


CALIBRATED = "motionMagneticField"
"""The column stem of Core Motion's calibrated magnetic field (CMDeviceMotion.magneticField, µT)."""


@dataclasses.dataclass(frozen=True)
class SensorLogLayout(Layout):
    """SensorLog's layout, with its two magnetometers: the raw ``magnetometerX(µT)``... (Core Motion's
    CMMagnetometerData) when present, else the calibrated ``motionMagneticFieldX(µT)``... (CMDeviceMotion's
    magneticField). Both are in the device's axes (Apple's Core Motion documentation), so neither needs
    the magnetometer axes told.

    Why raw first when both are there: Apple's Core Motion documentation says the raw reading includes the
    device's own bias and the calibrated one has it removed by Core Motion's estimate, which changes during
    a recording (SensorLog writes its ``motionMagneticFieldCalibrationAccuracy`` beside it, uncalibrated at
    the start); the raw field has a fixed bias that this project's ``calibrate`` fits and removes for the
    whole log, and an export with both columns keeps reading the magnetometer it read before.
    """

    def columns(self, names: Sequence[str]) -> dict[str, tuple[tuple[str, str, str], tuple[str, str, str]]]:
        out = super().columns(names)
        if "mag" not in out:
            calibrated = Layout(self.name, rf"(?P<sensor>{CALIBRATED})(?P<axis>[XYZ])(?:\((?P<unit>[^)]*)\))?",
                                {CALIBRATED.lower(): "mag"}, self.axes, self.accel_sign, self.units, self.description)
            out.update(calibrated.columns(names))
        return out


LAYOUT = SensorLogLayout("sensorlog", r"(?P<sensor>accelerometerAcceleration|gyroRotation|magnetometer)(?P<axis>[XYZ])"
                             r"(?:\((?P<unit>[^)]*)\))?",
                {"accelerometeracceleration": "accel", "gyrorotation": "gyro", "magnetometer": "mag"}, axes="ENU",
                accel_sign="gravity", units={"accel": "g", "gyro": "rad/s", "mag": "uT"},
                description="SensorLog (iOS): 'accelerometerAccelerationX(G)' or 'accelerometerAccelerationX' (g), "
                            "'gyroRotationX(rad/s)' (rad/s), 'magnetometerX(µT)' (µT; else the calibrated "
                            "'motionMagneticFieldX(µT)' on the motion clock), 'motionQuaternionW(R)' (the "
                            "device's orientation), each sensor's own 'accelerometerTimestamp_sinceReboot(s)', "
                            "'gyroTimestamp_sinceReboot(s)'... clock; Core Motion axes (" + PHONE_AXES + "); "
                            "gravity-positive (flat, screen up, z reads -1 g), like Windows")
"""SensorLog's columns; Core Motion reports acceleration in g, gravity-positive (Apple's CMAcceleration)."""
FORMAT = Format("sensorlog", "a SensorLog CSV export", refine=aligned, layout=LAYOUT, order=30)
"""A CSV variant: recognised once its header is read (:func:`aligned`), no magic of its own."""
