"""The one table of physical units: each quantity, its units, their factor to SI, the spellings accepted.

Every conversion, choice list and unit inference in the project reads this module; nothing else
writes a unit factor. A :class:`Quantity` names a base unit and the units a log may use, each
with its factor to the base (``value_base = value * factor``; the base is chosen so that the factors
between units are exact or correctly rounded: nT for the field, ns for time), and :func:`convert`
turns readings from one unit of a quantity into another. :func:`parse_unit` reads the spellings
headers use (``"m/s²"``, ``"µT"``, ``"°/s"``, ``"(G)"`` ...) as the canonical name of a unit of a
given quantity.

Standard gravity, ``STANDARD_GRAVITY``, is written here once (the CGPM's 1901 value, exact by
definition): 1 g = 9.80665 m/s².
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

STANDARD_GRAVITY = 9.80665
"""m/s² in one standard gravity (g), exact by definition (3rd CGPM, 1901)."""


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A physical quantity: its base unit and the units a log may use, each with its factor to the base.

    ``factors[unit]`` is one ``unit`` in the base unit (``value_base = value * factors[unit]``);
    ``spellings`` maps what headers write (compared as written, then in lower case) to a unit name.
    """

    name: str
    base: str
    factors: Mapping[str, float]
    spellings: Mapping[str, str]

    @property
    def units(self) -> tuple[str, ...]:
        """The canonical unit names, in the order choice lists show them."""
        return tuple(self.factors)

    def factor(self, src: str, dst: str) -> float:
        """The factor turning readings in ``src`` into ``dst`` (``value_dst = value_src * factor``)."""
        for unit in (src, dst):
            if unit not in self.factors:
                raise ValueError(f"{self.name}: unit {unit!r} not known; one of {', '.join(self.units)}")
        return self.factors[src] / self.factors[dst]

    def readable(self, value: float, unit: str) -> str:
        """``value`` (in ``unit``) written in the largest of this quantity's units in which it is at least 1,
        with that unit: ``TIME.readable(2e7, "ns")`` is ``"20 ms"`` (the smallest unit for smaller values)."""
        value = float(value)
        order = sorted(self.factors, key=self.factors.__getitem__, reverse=True)
        shown = next((u for u in order if abs(value * self.factor(unit, u)) >= 1.0), order[-1])
        return f"{value * self.factor(unit, shown):.6g} {shown}"


ACCELERATION = Quantity(
    "acceleration", "m/s^2", {"g": STANDARD_GRAVITY, "m/s^2": 1.0},
    {"g": "g", "G": "g", "gravity": "g", "m/s^2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2", "m/s2": "m/s^2",
     "m s^-2": "m/s^2", "ms^-2": "m/s^2"})
"""Accelerometer readings: standard gravities (``g``; SensorLog writes ``G``) or m/s²."""
ANGULAR_RATE = Quantity(
    "angular rate", "rad/s", {"deg/s": math.pi / 180.0, "rad/s": 1.0},
    {"deg/s": "deg/s", "°/s": "deg/s", "dps": "deg/s", "degree/s": "deg/s", "rad/s": "rad/s", "rad s^-1": "rad/s"})
"""Gyroscope readings: degrees or radians per second."""
MAGNETIC_FIELD = Quantity(
    "magnetic field", "nT", {"uT": 1e3, "nT": 1.0, "mG": 100.0, "G": 1e5},
    {"uT": "uT", "µT": "uT", "μT": "uT", "microtesla": "uT", "nT": "nT", "mG": "mG", "mGa": "mG", "G": "G",
     "Ga": "G", "gauss": "G"})
"""Magnetometer readings: microtesla, nanotesla, milligauss or gauss (1 G = 1e-4 T = 1e5 nT)."""
TIME = Quantity(
    "time", "ns", {"s": 1e9, "ms": 1e6, "us": 1e3, "ns": 1.0},
    {"s": "s", "sec": "s", "ms": "ms", "us": "us", "µs": "us", "μs": "us", "ns": "ns"})
"""Time stamps: seconds, milliseconds, microseconds or nanoseconds."""

QUANTITIES: dict[str, Quantity] = {"accel": ACCELERATION, "gyro": ANGULAR_RATE, "mag": MAGNETIC_FIELD, "time": TIME}
"""The quantity each sensor of a log measures, by the project's sensor keys."""


def parse_unit(spelling: str, quantity: Quantity) -> str | None:
    """The canonical name of the unit ``spelling`` means for ``quantity``; None when it is no unit of it.

    Spellings are compared as written first (``"G"`` is gauss for a magnetometer but standard
    gravities for an accelerometer), then in lower case; surrounding brackets are ignored.
    """
    text = spelling.strip().strip("()[]").strip()
    if text in quantity.spellings:
        return quantity.spellings[text]
    lower = {k.lower(): v for k, v in quantity.spellings.items()}
    return lower.get(text.lower())


def convert(values, src: str, dst: str, quantity: Quantity) -> np.ndarray:
    """``values`` in unit ``src`` of ``quantity`` expressed in ``dst`` (float64, or float32 kept).

    Returns the input array itself when the units are the same (no copy).
    """
    arr = np.asarray(values)
    if src == dst:
        quantity.factor(src, dst)  # still refuses an unknown unit
        return arr
    return arr * quantity.factor(src, dst)


class _Required:
    """The default of a units parameter that has none: a call without it is refused naming its choices."""

    def __repr__(self) -> str:
        return "<required>"


REQUIRED: Any = _Required()
"""The default of every units parameter that has none (``gyro_units`` and ``accel_units`` of ``fuse``,
``FusionStream``, ``Frame.fuse`` and ``linear_acceleration``): a silent default read m/s² as g (a phone
at rest gave 86 m/s² of linear acceleration) and radians as degrees."""

UNIT_WORDS = {"gyro_units": "the gyroscope's units", "accel_units": "the accelerometer's units",
              "mag_units": "the magnetometer's units"}
"""What each units parameter names, for the refusal of a missing one."""


def units_choice(value: Any, choices, name: str) -> str:
    """The one check of a units parameter: ``value`` if it is one of ``choices``; ``TypeError`` naming
    ``name`` and the choices when it was not given (:data:`REQUIRED`), ``ValueError`` when it is not one."""
    choices = tuple(choices)
    if value is REQUIRED:
        raise TypeError(f"{name} is required ({UNIT_WORDS.get(name, 'the units')}): pass {name}= one of "
                        f"{', '.join(repr(c) for c in choices)}; there is no default")
    if not (isinstance(value, str) and value in choices):
        text = repr(value)
        raise ValueError(f"{name} must be one of {', '.join(repr(c) for c in choices)}, got "
                         f"{text if len(text) <= 80 else text[:77] + '...'}")
    return str(value)
