"""Magnetometer units for the calibration, read from the one table (:data:`sensorframes.units.MAGNETIC_FIELD`)."""

from __future__ import annotations

from ..units import MAGNETIC_FIELD

__all__ = ["MAG_UNITS_UT", "factor", "unit"]

MAG_UNITS_UT: dict[str, float] = {u: MAGNETIC_FIELD.factor(u, "uT") for u in MAGNETIC_FIELD.units}
"""One unit in microtesla, by unit."""


def unit(value: object, name: str = "units") -> str:
    """``value`` if it is a known magnetometer unit, else ``ValueError`` naming ``name`` and the choices."""
    if not isinstance(value, str) or value not in MAG_UNITS_UT:
        raise ValueError(f"{name} must be one of {', '.join(repr(u) for u in MAG_UNITS_UT)}, got {value!r}")
    return value


def factor(src: str, dst: str) -> float:
    """The number a reading in ``src`` is multiplied by to be in ``dst`` (exact 1.0 when they are equal)."""
    return 1.0 if unit(src) == unit(dst) else MAGNETIC_FIELD.factor(src, dst)
