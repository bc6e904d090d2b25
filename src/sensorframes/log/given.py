"""The facts a user can state about a log, declared once, and their one validation for both interfaces.

:data:`GIVEN_FACTS` is the declaration: each fact's parameter (a field of
:class:`~sensorframes.log.conventions.Given`), what it means, the form it takes (``metavar``) and its
choices. The command line makes its flags and their help from it; :func:`sensorframes.read_log`
its keywords' documentation. :func:`given_facts` checks what was given, the same way whichever
interface gave it (text as a flag gives it, or Python values), and refuses by name
(:func:`~sensorframes.log.settle.spell`) what is impossible. NumPy only.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from ..geomag import ALT_RANGE_KM
from ..units import ACCELERATION, ANGULAR_RATE, MAGNETIC_FIELD, TIME
from .conventions import SIGNS, Given, check_arrangement, check_axes
from .settle import spell


@dataclasses.dataclass(frozen=True)
class GivenFact:
    """One fact a user can state: ``name`` its parameter, ``meaning`` (with ``{parameter}`` fields that
    :meth:`describe` fills with the interface's spelling of that parameter), ``metavar`` the form it
    takes as text, ``choices`` its closed set of values (None: open), ``python`` its Python types."""

    name: str
    meaning: str
    metavar: str | None = None
    choices: tuple[str, ...] | None = None
    python: str = "str"

    def describe(self, speller=spell) -> str:
        """``meaning`` with every parameter it mentions spelled by ``speller``."""
        return self.meaning.format_map({f.name: speller(f.name) for f in GIVEN_FACTS})


GIVEN_FACTS: tuple[GivenFact, ...] = (
    GivenFact("accel", "accelerometer column names", "X,Y,Z", python='three str, or "X,Y,Z"'),
    GivenFact("gyro", "gyroscope column names (passed through)", "X,Y,Z", python='three str, or "X,Y,Z"'),
    GivenFact("mag", "magnetometer column names", "X,Y,Z", python='three str, or "X,Y,Z"'),
    GivenFact("time", "time column name (passed through)", "NAME"),
    GivenFact("axes", "input sensor axes as three letters: the device's x, y, z as earth directions at rest, e.g. "
                      "ENU (a phone), NWU (x-io), NED; needed when the layout does not state them"),
    GivenFact("accel_sign", "input accelerometer sign: gravity-positive or acceleration-positive (specific force)",
              choices=SIGNS),
    GivenFact("accel_units", "accelerometer units", choices=ACCELERATION.units),
    GivenFact("gyro_units", "gyroscope units (the x-io layout: deg/s)", choices=ANGULAR_RATE.units),
    GivenFact("mag_units", "magnetometer units", choices=MAGNETIC_FIELD.units),
    GivenFact("mag_axes", "magnetometer axes in the accelerometer's: a signed permutation such as y,x,-z (mx', my', "
                          "mz' = my, mx, -mz); x,y,z when aligned", "X,Y,Z"),
    GivenFact("time_units", "unit of the time column", choices=TIME.units),
    GivenFact("location", "where the log was recorded: the field model's declination there (WMM2025; IGRF-14 before "
                          "2025) on {date} gives true_heading",
              "LAT,LON[,ALT_KM]", python='(lat, lon[, alt_km]) in degrees and km, or "LAT,LON[,ALT_KM]"'),
    GivenFact("date", "when the log was recorded (with {location} or latitude/longitude columns)", "YYYY-MM-DD",
              python='datetime.date or "YYYY-MM-DD"'),
)
"""The facts a user can state about a log, in :class:`~sensorframes.log.conventions.Given`'s order."""

FACTS = {f.name: f for f in GIVEN_FACTS}
""":data:`GIVEN_FACTS` by parameter."""


def column_names(value: str | Sequence[str] | None, n: int, parameter: str) -> tuple[str, ...] | None:
    """``"a,b,c"`` or a sequence of names as ``n`` column names; ValueError naming ``parameter`` otherwise."""
    if value is None:
        return None
    names = tuple(c.strip() for c in value.split(",")) if isinstance(value, str) else tuple(value)
    if len(names) != n or not all(isinstance(c, str) for c in names):
        raise ValueError(f"{spell(parameter)} takes {n} comma-separated column names, got {len(names)}: {value!r}")
    return names


def location_of(value: str | Sequence[float]) -> tuple[float, float, float]:
    """A place as (latitude deg in [-90, 90], longitude deg in [-180, 360], altitude km above the WGS-84
    ellipsoid in :data:`~sensorframes.geomag.ALT_RANGE_KM`, 0 when not given), from ``"LAT,LON[,ALT_KM]"``
    or a sequence of two or three real numbers; ValueError naming ``location`` otherwise."""
    where = spell("location")
    parts: list[float] = []
    if isinstance(value, str):
        try:
            parts = [float(v) for v in value.split(",")]
        except ValueError:
            parts = []
    elif isinstance(value, Sequence) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                             for v in value):
        parts = [float(v) for v in value]
    if len(parts) not in (2, 3) or not all(math.isfinite(v) for v in parts):
        raise ValueError(f"{where} takes LAT,LON[,ALT_KM] in degrees (and km), got {value!r}")
    if not (-90 <= parts[0] <= 90 and -180 <= parts[1] <= 360):
        raise ValueError(f"{where} {value!r}: latitude must be in [-90, 90], longitude in [-180, 360]")
    low, high = ALT_RANGE_KM
    if len(parts) == 3 and not low <= parts[2] <= high:
        raise ValueError(f"{where} {value!r}: the altitude must be in [{low:g}, {high:g}] km above the WGS-84 "
                         "ellipsoid (the range WMM2025 is specified for)")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0


def date_of(value: str | datetime.date) -> datetime.date:
    """A day from a ``datetime.date`` (a ``datetime`` gives its date) or ``"YYYY-MM-DD"``; ValueError
    naming ``date`` otherwise."""
    if isinstance(value, datetime.datetime):
        return value.date()
    if isinstance(value, datetime.date):
        return value
    try:
        return datetime.date.fromisoformat(value)
    except (TypeError, ValueError):
        raise ValueError(f"{spell('date')} takes YYYY-MM-DD, got {value!r}") from None


def _checked(parameter: str, check, value: str) -> str:
    try:
        return check(value)
    except (TypeError, ValueError, AttributeError) as exc:
        raise ValueError(f"{spell(parameter)}: {exc}") from None


def given_facts(values: Mapping[str, Any]) -> Given:
    """What the user stated (parameter -> value; None or absent: not stated) as a checked
    :class:`~sensorframes.log.conventions.Given`, whichever interface stated it.

    Raises ValueError naming the parameter (and its choices) for a value that cannot be meant: a
    wrong number of column names, axes that are not a right-handed set, an arrangement that is not a
    signed permutation, an impossible place, a date that is not a day, a unit or sign not known.
    """
    unknown = sorted(set(values) - set(FACTS))
    if unknown:
        raise TypeError(f"not facts about a log: {', '.join(unknown)} (known: {', '.join(FACTS)})")
    v = {name: values.get(name) for name in FACTS}
    for name, fact in FACTS.items():
        if fact.choices is not None and v[name] is not None and v[name] not in fact.choices:
            raise ValueError(f"{spell(name)}: {v[name]!r} not known; give {spell(name)} {'|'.join(fact.choices)}")
    return Given(accel=column_names(v["accel"], 3, "accel"), gyro=column_names(v["gyro"], 3, "gyro"),
                 mag=column_names(v["mag"], 3, "mag"), time=v["time"],
                 axes=None if not v["axes"] else _checked("axes", check_axes, v["axes"]),
                 accel_sign=v["accel_sign"], accel_units=v["accel_units"], gyro_units=v["gyro_units"],
                 mag_units=v["mag_units"],
                 mag_axes=None if not v["mag_axes"] else _checked("mag_axes", check_arrangement, v["mag_axes"]),
                 time_units=v["time_units"],
                 location=None if v["location"] is None else location_of(v["location"]),
                 date=None if v["date"] is None else date_of(v["date"]))


def keywords_doc() -> str:
    """The numpydoc ``Parameters`` entries of the given facts, as Python's keywords."""
    lines = []
    for fact in GIVEN_FACTS:
        kind = fact.python if fact.choices is None else "{" + ", ".join(repr(c) for c in fact.choices) + "}"
        meaning = fact.describe(lambda name: name + "=")
        lines += [f"{fact.name} : {kind}, optional", *textwrap.wrap(meaning[0].upper() + meaning[1:] + ".", 96,
                                                                    initial_indent="    ", subsequent_indent="    ")]
    return "\n".join(lines)
