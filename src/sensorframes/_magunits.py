"""Magnetometer units, in microtesla: the table the calibration reads (NumPy free).

TEMPORARY HOME. The project's one table of units is to be ``sensorframes.units``; until it exists this
mirrors ``cli/layouts.py``'s ``MAG_UNITS`` (to uT: uT 1, nT 1e-3, mG 0.1, G 100). When merging, point
:data:`MAG_UNITS_UT` at ``sensorframes.units`` and delete the literal below; nothing else changes.
"""

from __future__ import annotations

__all__ = ["MAG_UNITS_UT", "factor", "unit"]

MAG_UNITS_UT: dict[str, float] = {"uT": 1.0, "nT": 1e-3, "mG": 0.1, "G": 100.0}  # one unit in microtesla


def unit(value: object, name: str = "units") -> str:
    """``value`` if it is a known magnetometer unit, else ``ValueError`` naming ``name`` and the choices."""
    if not isinstance(value, str) or value not in MAG_UNITS_UT:
        raise ValueError(f"{name} must be one of {', '.join(repr(u) for u in MAG_UNITS_UT)}, got {value!r}")
    return value


def factor(src: str, dst: str) -> float:
    """The number a reading in ``src`` is multiplied by to be in ``dst`` (exact 1.0 when they are equal).

    One division of the table's factors, rounded once: nT -> uT is 1e-3, uT -> nT is 1000.0.
    """
    return 1.0 if unit(src) == unit(dst) else MAG_UNITS_UT[src] / MAG_UNITS_UT[dst]
