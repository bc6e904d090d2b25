"""Log layouts: which columns hold which sensor, in which units and convention, by header.

A layout is a small declarative entry (:class:`Layout`): how its column names look, the sensor
axes and accelerometer sign it implies (None: the output frame's own, a labelling, not a guess)
and its units. :func:`recognise` finds the first layout whose columns are all in a header.
Flags on the command line override whatever a layout implies.
"""

from __future__ import annotations

import dataclasses
import datetime
import re
from collections.abc import Mapping, Sequence

from ..errors import UsageError
from ..log.conventions import LayoutFacts
from ..log.settle import spell
from ..units import QUANTITIES, parse_unit

TIME_NAMES = ("Time (s)", "time", "t", "timestamp", "time_s", "time_ms", "time_us", "time_ns", "timestamp_us",
              "accelerometerTimestamp_sinceReboot(s)", "accelerometerTimestamp_sinceReboot", "seconds_elapsed",
              "Time since start in ms")
"""Time column names, in order of preference (matched exactly first, then case-insensitively)."""
LATITUDE_NAMES = ("latitude", "lat", "gps_lat", "locationlatitude(wgs84)", "latitude (°)", "location latitude :")
LONGITUDE_NAMES = ("longitude", "lon", "lng", "long", "gps_lon", "locationlongitude(wgs84)", "longitude (°)",
                   "location longitude :")
"""Position column names (compared in lower case), the one table ``inspect`` and ``orient`` read."""


class AmbiguousColumns(ValueError):
    """Two columns of a header name the same sensor axis (``ax`` and ``AX``, or the same name twice)."""

    def __init__(self, first: str, second: str):
        self.names = (first, second)
        super().__init__(f"columns {first!r} and {second!r} both name the same sensor axis")


@dataclasses.dataclass(frozen=True)
class Layout:
    """One log layout.

    ``pattern`` is a regular expression with the groups ``sensor`` (a key of ``sensors``, compared
    in lower case), ``axis`` (x, y, z in any case, or 0, 1, 2) and optionally ``unit``; a column name
    matching it in full is that sensor's axis, its unit read per axis from the name. ``axes``,
    ``accel_sign`` and ``mag_axes`` are the convention the layout implies (None: not implied, told
    by flags or by the data), ``units`` the default units by sensor (absent: not implied).
    """

    name: str
    pattern: str
    sensors: dict[str, str]
    axes: str | None
    accel_sign: str | None
    units: dict[str, str]
    description: str
    mag_axes: str | None = "x,y,z"

    def columns(self, names: Sequence[str]) -> dict[str, tuple[tuple[str, str, str], tuple[str, str, str]]]:
        """``{sensor: ((x, y, z column names), (x, y, z units))}`` for each sensor complete in ``names``."""
        regex = re.compile(self.pattern)
        found: dict[tuple[str, str], tuple[str, str]] = {}
        for n in names:
            m = regex.fullmatch(n)
            if m and m.group("sensor").lower() in self.sensors:
                sensor = self.sensors[m.group("sensor").lower()]
                unit = m.groupdict().get("unit") or self.units.get(sensor, "")
                axis = m.group("axis").lower()
                key = (sensor, "xyz"["012".index(axis)] if axis in "012" else axis)
                if key in found:  # e.g. 'ax' and 'AX': which one is meant is not for us to guess
                    raise AmbiguousColumns(found[key][0], n)
                found[key] = (n, unit)
        out = {}
        for sensor in dict.fromkeys(self.sensors.values()):
            if all((sensor, a) in found for a in "xyz"):
                cols = tuple(found[(sensor, a)][0] for a in "xyz")
                units = tuple(unit_name(found[(sensor, a)][1], sensor) for a in "xyz")
                out[sensor] = (cols, units)
        return out


    def facts(self, names: Sequence[str], *, time: str, time_unit: str, quat: Sequence[str] | None = None,
              units: Mapping[str, str] | None = None, location: tuple[float, float] | None = None,
              date: datetime.date | None = None, said: str | Mapping[str, str] = "") -> LayoutFacts:
        """What a format's reader knows of the table it built in this layout: the sensors complete in
        ``names`` with the layout's units (``units`` adds or overrides), the quaternion columns
        ``quat`` when present, the time column and unit; ``location`` and ``date`` from the log's own
        metadata, ``said`` where (one place for both, or by fact)."""
        columns = {sensor: found[0] for sensor, found in self.columns(names).items()}
        stated = {**self.units, **(units or {})}
        if quat and quat[0] in names:
            columns["quat"] = tuple(quat)
        where = said if not isinstance(said, str) else \
            {k: said for k, v in (("location", location), ("date", date)) if v is not None}
        return LayoutFacts(self.name, columns, {s: stated[s] for s in columns if s in stated}, axes=self.axes,
                           accel_sign=self.accel_sign, mag_axes=self.mag_axes, time=time, time_unit=time_unit,
                           location=location, date=date, from_metadata=dict(where))


def unit_name(spelling: str, sensor: str) -> str:
    """The unit a header spelling means for ``sensor`` ("" when the header names none; the spelling
    itself when it is no unit of the sensor's quantity). An accelerometer in 'G' (SensorLog) reads
    standard gravities, a magnetometer in 'G' gauss: :data:`sensorframes.units.QUANTITIES` knows."""
    if not spelling.strip():
        return ""
    return parse_unit(spelling, QUANTITIES[sensor]) or spelling.strip()


PHONE_AXES = "device axes x right, y up the screen, z out of it: ENU when flat, screen up, top edge north"
LAYOUTS: tuple[Layout, ...] = (
    Layout("x-io", r"(?P<sensor>Accelerometer|Gyroscope|Magnetometer) (?P<axis>[XYZ]) \((?P<unit>.+)\)",
           {"accelerometer": "accel", "gyroscope": "gyro", "magnetometer": "mag"}, axes="NWU",
           accel_sign="acceleration", units={},
           description="x-io Technologies: 'Time (s)', 'Accelerometer X (g)', ..., 'Gyroscope X (deg/s)', ..., "
                       "'Magnetometer X (uT)'; NWU axes, acceleration-positive; units read per axis"),
    Layout("phyphox", r"(?i:(?P<sensor>acceleration|linear acceleration|gyroscope|magnetic field) "
                      r"(?P<axis>[xyz]))\s*\((?P<unit>[^)]+)\)",
           {"acceleration": "accel", "gyroscope": "gyro", "magnetic field": "mag"}, axes="ENU",
           accel_sign=None, units={},
           description="phyphox: 'Time (s)', 'Acceleration x (m/s^2)', 'Gyroscope x (rad/s)', 'Magnetic field x "
                       f"(µT)' (capitalisation varies); {PHONE_AXES}; units read from the names; sign told by the data "
                       "or the accel_sign parameter"),
    Layout("androsensor", r"(?P<sensor>ACCELEROMETER|GYROSCOPE|MAGNETIC FIELD) (?P<axis>[XYZ]) \((?P<unit>[^)]+)\)",
           {"accelerometer": "accel", "gyroscope": "gyro", "magnetic field": "mag"}, axes="ENU",
           accel_sign="acceleration", units={},
           description="AndroSensor (Android, ';'-separated): 'ACCELEROMETER X (m/s²)', 'GYROSCOPE X (rad/s)', "
                       "'MAGNETIC FIELD X (μT)', 'Time since start in ms', 'LOCATION Latitude :', "
                       f"'YYYY-MO-DD HH-MI-SS_SSS'; Android sensor axes ({PHONE_AXES}); acceleration-positive "
                       "(Android's SensorManager: flat, screen up, z reads +9.81 m/s^2)"),
    # the formats' own layouts (PX4, Sensor Logger, SensorLog) come here: see all_layouts()
    Layout("named", r"(?i:(?P<sensor>acc|accel|accelerometer|gyr|gyro|gyroscope|mag|magn|magnetometer)"
                    r"_(?P<axis>[xyz]))(?:\s*\((?P<unit>[^)]+)\))?",
           {"acc": "accel", "accel": "accel", "accelerometer": "accel", "gyr": "gyro", "gyro": "gyro",
            "gyroscope": "gyro", "mag": "mag", "magn": "mag", "magnetometer": "mag"},
           axes=None, accel_sign=None, units={}, mag_axes=None,
           description="accel_x,accel_y,accel_z,gyro_x,...,mag_x,... (acc_/gyr_/magn_ too, optional '(unit)'): "
                       "the output frame's axes unless the axes parameter; units, sign and magnetometer axes told by "
                       "the data or by parameters"),
    Layout("plain", r"(?i:(?P<sensor>[agm])(?P<axis>[xyz]))", {"a": "accel", "g": "gyro", "m": "mag"},
           axes=None, accel_sign=None, units={}, mag_axes=None,
           description="ax,ay,az,mx,my,mz (optional gx,gy,gz, time/t): the output frame's axes unless the axes "
                       "parameter; units, sign and magnetometer axes told by the data or by parameters"),
)
"""The layouts of CSV headers that no format module declares, in order of preference; the last two
(``named``, ``plain``) are the generic ones, tried after every format's own."""


def all_layouts() -> tuple[Layout, ...]:
    """Every layout recognised, in order of preference: :data:`LAYOUTS` with the registered formats'
    own layouts (:func:`.formats.layouts`) before the generic two."""
    from .formats import layouts

    return LAYOUTS[:-2] + layouts() + LAYOUTS[-2:]


def recognise(names: Sequence[str], require: Sequence[str] = ("accel", "mag")) -> tuple[Layout, dict] | None:
    """The first layout with every ``require``-d sensor complete in ``names``, and its columns."""
    for layout in all_layouts():
        cols = layout.columns(names)
        if all(r in cols for r in require):
            return layout, cols
    return None


def time_column(names: Sequence[str]) -> str | None:
    """The time column of a header: a :data:`TIME_NAMES` name, exactly, else case-insensitively."""
    exact = next((n for n in TIME_NAMES if n in names), None)
    if exact:
        return exact
    lower = {n.lower(): n for n in names}
    return next((lower[n.lower()] for n in TIME_NAMES if n.lower() in lower), None)


_TIME_UNIT = re.compile(r".*?(?:\((?P<a>s|ms|us|µs|ns)\)|\[(?P<b>s|ms|us|µs|ns)\]|_(?P<c>s|ms|us|ns)"
                        r"| in (?P<d>s|ms|us|ns))", re.IGNORECASE)
DOCUMENTED_TIME_UNITS = {"accelerometertimestamp_sincereboot": "s", "seconds_elapsed": "s"}
"""Time columns whose unit their app documents rather than names (SensorLog, Sensor Logger), in lower case."""


def time_unit(name: str | None) -> str | None:
    """The unit a time column's name states ('Time (s)', 'time_ms', 'timestamp[us]'), else None."""
    m = _TIME_UNIT.fullmatch(name or "")
    if not m:
        return DOCUMENTED_TIME_UNITS.get((name or "").lower())
    unit = (m.group("a") or m.group("b") or m.group("c") or m.group("d")).lower()
    return "us" if unit == "µs" else unit


QUATERNION_NAMES = (("q0", "q1", "q2", "q3"), ("qw", "qx", "qy", "qz"), ("quat_w", "quat_x", "quat_y", "quat_z"),
                    ("motionQuaternionW(R)", "motionQuaternionX(R)", "motionQuaternionY(R)", "motionQuaternionZ(R)"),
                    ("motionQuaternionW", "motionQuaternionX", "motionQuaternionY", "motionQuaternionZ"))
"""Quaternion column names recognised (case-insensitively), each set in w, x, y, z order."""
DATE_NAMES = ("loggingtime(txt)", "loggingtime", "yyyy-mo-dd hh-mi-ss_sss")
"""Text columns of date-times (compared in lower case) whose first value dates a recording."""


def quaternion_columns(names: Sequence[str]) -> tuple[str, str, str, str] | None:
    """The 4 quaternion columns of a header, in file order (the data tells their order), else None."""
    lower = {n.lower(): n for n in names}
    for group in QUATERNION_NAMES:
        if all(g.lower() in lower for g in group):
            cols = [lower[g.lower()] for g in group]
            return tuple(sorted(cols, key=list(names).index))
    return None


def by_name(names: Sequence[str], wanted: Sequence[str]) -> str | None:
    """The first of ``wanted`` (lower case) that is a column of ``names``, compared case-insensitively."""
    lower = {n.lower(): n for n in names}
    return next((lower[w] for w in wanted if w in lower), None)


def position_columns(names: Sequence[str]) -> tuple[str, str] | None:
    """The latitude and longitude columns of a header (:data:`LATITUDE_NAMES`, :data:`LONGITUDE_NAMES`)."""
    lat, lon = by_name(names, LATITUDE_NAMES), by_name(names, LONGITUDE_NAMES)
    return (lat, lon) if lat and lon else None


def _one_unit(units: tuple[str, ...], sensor: str, label: str) -> str | None:
    """The unit all of a sensor's columns name (None: none names one); mixed or unknown units are refused."""
    flag = spell(f"{sensor}_units")
    quantity = QUANTITIES[sensor]
    if not any(units):
        return None
    if not all(units):
        raise UsageError(f"{label}: only some {quantity.name} columns name a unit ({', '.join(units)}); give {flag}")
    if len(set(units)) > 1:
        raise UsageError(f"{label}: the {quantity.name} axes are in different units ({', '.join(units)}); "
                         f"rewrite them in one unit or give {flag}")
    if units[0] not in quantity.units:
        raise UsageError(f"{label}: units {units[0]!r} not known; give {flag} {'|'.join(quantity.units)}")
    return units[0]


def header_facts(names: Sequence[str], label: str = "input", *, named: bool = False,
                 require: Sequence[str] = ("accel", "mag")) -> LayoutFacts:
    """What a header says: the first layout with every ``require``-d sensor (:func:`recognise`), its
    columns, the units its names state, the convention it documents; the time, quaternion and
    position columns. An unrecognised header gives a ``"columns"`` layout with no sensor columns.
    ``named``: the caller names the sensor columns, so an ambiguous layout does not matter."""
    try:
        hit = recognise(names, require)
    except AmbiguousColumns as exc:
        if not named:
            raise UsageError(f"{label}: {exc}; name the columns with {spell('accel')} X,Y,Z "
                             f"{spell('mag')} X,Y,Z") from None
        hit = None
    time = time_column(names)
    common = dict(time=time, time_unit=time_unit(time), position=position_columns(names),
                  date_column=by_name(names, DATE_NAMES))
    quat = quaternion_columns(names)
    if hit is None:
        return LayoutFacts("columns", {"quat": quat} if quat else {}, mag_axes=None, **common)
    layout, cols = hit
    columns = {sensor: found[0] for sensor, found in cols.items()}
    if quat:
        columns["quat"] = quat
    units = {sensor: u for sensor, found in cols.items() if (u := _one_unit(found[1], sensor, label))}
    return LayoutFacts(layout.name, columns, units, axes=layout.axes, accel_sign=layout.accel_sign,
                       mag_axes=layout.mag_axes, **common)
