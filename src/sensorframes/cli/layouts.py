"""Log layouts: which columns hold which sensor, in which units and convention, by header.

A layout is a small declarative entry (:class:`Layout`): how its column names look, the sensor
axes and accelerometer sign it implies (None: the output frame's own, a labelling, not a guess)
and its units. :func:`recognise` finds the first layout whose columns are all in a header.
Flags on the command line override whatever a layout implies.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

STANDARD_GRAVITY = 9.80665
"""m/s^2 per g, to turn accelerometer readings in m/s^2 into g."""
ACCEL_UNITS = {"g": 1.0, "m/s^2": 1.0 / STANDARD_GRAVITY}
"""Accelerometer units: the factor to g."""
MAG_UNITS = {"uT": 1.0, "nT": 1e-3, "mG": 0.1, "G": 100.0}
"""Magnetometer units: the factor to uT."""
TIME_NAMES = ("Time (s)", "time", "t", "timestamp", "time_s")
"""Time column names, in order of preference (matched exactly first, then case-insensitively)."""
UNIT_SPELLINGS = {"g": "g", "m/s^2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2", "uT": "uT", "µT": "uT",
                  "μT": "uT", "nT": "nT", "mG": "mG", "G": "G", "deg/s": "deg/s", "°/s": "deg/s", "rad/s": "rad/s"}
"""Unit spellings found in headers, and the unit each one means."""


class AmbiguousColumns(ValueError):
    """Two columns of a header name the same sensor axis (``ax`` and ``AX``, or the same name twice)."""

    def __init__(self, first: str, second: str):
        self.names = (first, second)
        super().__init__(f"columns {first!r} and {second!r} both name the same sensor axis")


@dataclasses.dataclass(frozen=True)
class Layout:
    """One log layout.

    ``pattern`` is a regular expression with the groups ``sensor`` (accelerometer, gyroscope or
    magnetometer as spelled in ``sensors``), ``axis`` (x, y, z, case as spelled) and optionally
    ``unit``; a column name matching it in full is that sensor's axis. ``axes`` and
    ``accel_sign`` are the convention the layout implies (None: the output frame's own), ``units``
    the default units by sensor.
    """

    name: str
    pattern: str
    sensors: dict[str, str]
    axes: str | None
    accel_sign: str | None
    units: dict[str, str]
    description: str

    def columns(self, names: Sequence[str]) -> dict[str, tuple[tuple[str, str, str], tuple[str, str, str]]]:
        """``{sensor: ((x, y, z column names), (x, y, z units))}`` for each sensor complete in ``names``."""
        regex = re.compile(self.pattern)
        found: dict[tuple[str, str], tuple[str, str]] = {}
        for n in names:
            m = regex.fullmatch(n)
            if m and m.group("sensor") in self.sensors:
                sensor = self.sensors[m.group("sensor")]
                unit = m.groupdict().get("unit") or self.units.get(sensor, "")
                key = (sensor, m.group("axis").lower())
                if key in found:  # e.g. 'ax' and 'AX': which one is meant is not for us to guess
                    raise AmbiguousColumns(found[key][0], n)
                found[key] = (n, unit)
        out = {}
        for sensor in dict.fromkeys(self.sensors.values()):
            if all((sensor, a) in found for a in "xyz"):
                cols = tuple(found[(sensor, a)][0] for a in "xyz")
                units = tuple(UNIT_SPELLINGS.get(found[(sensor, a)][1], found[(sensor, a)][1]) for a in "xyz")
                out[sensor] = (cols, units)
        return out


LAYOUTS: tuple[Layout, ...] = (
    Layout("x-io", r"(?P<sensor>Accelerometer|Gyroscope|Magnetometer) (?P<axis>[XYZ]) \((?P<unit>.+)\)",
           {"Accelerometer": "accel", "Gyroscope": "gyro", "Magnetometer": "mag"}, axes="NWU",
           accel_sign="acceleration", units={},
           description="x-io Technologies: 'Time (s)', 'Accelerometer X (g)', ..., 'Gyroscope X (deg/s)', ..., "
                       "'Magnetometer X (uT)'; NWU axes, acceleration-positive"),
    Layout("plain", r"(?i:(?P<sensor>[agm])(?P<axis>[xyz]))", {"a": "accel", "A": "accel", "g": "gyro", "G": "gyro",
                                                                  "m": "mag", "M": "mag"},
           axes=None, accel_sign=None, units={"accel": "g", "mag": "uT"},
           description="ax,ay,az,mx,my,mz (optional gx,gy,gz, time/t): the output frame's axes and accelerometer "
                       "sign unless --axes/--accel-sign say otherwise; g, uT; gyroscope units need --gyro-units"),
)
"""The layouts recognised, in order of preference."""


def recognise(names: Sequence[str]) -> tuple[Layout, dict] | None:
    """The first layout with a complete accelerometer and magnetometer in ``names``, and its columns."""
    for layout in LAYOUTS:
        cols = layout.columns(names)
        if "accel" in cols and "mag" in cols:
            return layout, cols
    return None


def time_column(names: Sequence[str]) -> str | None:
    """The time column of a header: a :data:`TIME_NAMES` name, exactly, else case-insensitively."""
    exact = next((n for n in TIME_NAMES if n in names), None)
    if exact:
        return exact
    lower = {n.lower(): n for n in names}
    return next((lower[n.lower()] for n in TIME_NAMES if n.lower() in lower), None)
