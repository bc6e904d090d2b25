"""The magnetometer checked against the Earth's field where a log says it was recorded.

A magnetometer that reads the Earth's field shows, at rest, the field model's dip (inclination: the
angle of the field below the horizontal, degrees, positive down) and, when its units are known, its
strength. The measured dip is the median over the still rows (the quieter half of the accelerometer's
steps) of ``asin(-up . m / |m|)``, with ``up`` the accelerometer's direction (acceleration-positive:
along the reading; gravity-positive: against it) and ``m`` the magnetometer in the accelerometer's
axes; the strength the median ``|m|`` in uT. A gross mismatch (dip off by more than
:data:`DIP_TOLERANCE_DEG`, or a strength outside :data:`STRENGTH_RATIO` of the model's) means the
heading rests on a disturbed, uncalibrated or wrongly arranged magnetometer: a warning, never a
refusal. NumPy only (the field model is imported when called).
"""

from __future__ import annotations

import dataclasses
import datetime

import numpy as np

from ..inspection.common import sample_index, still_rows

DIP_TOLERANCE_DEG = 15.0
"""Measured dip further than this from the model's (deg) is a gross mismatch: a hard-iron offset of a
quarter of the field, or a disturbance, moves it by about that much."""
STRENGTH_RATIO = (0.6, 1.6)
"""Measured |B| outside these fractions of the model's is a gross mismatch."""


@dataclasses.dataclass(frozen=True)
class FieldCheck:
    """Measured against modelled: dip (deg), strength (uT, None when the units are unknown), the rows
    measured, the model's name, and whether they disagree grossly (``suspect``) and why."""

    dip: float
    strength: float | None
    rows: int
    model_dip: float
    model_strength: float
    model: str
    suspect: bool
    why: str

    def describe(self) -> str:
        strength = f" and |B| {self.strength:.1f} uT" if self.strength is not None else ""
        return (f"measured dip {self.dip:.1f} deg{strength} (median of {self.rows} still rows) against "
                f"{self.model_dip:.1f} deg and {self.model_strength:.1f} uT of {self.model}")


def measured(accel: np.ndarray, mag: np.ndarray, sign: str) -> tuple[float, float, int]:
    """(median dip in deg, median |m| in mag's units, rows used) over the still rows; ``mag`` in the
    accelerometer's axes, ``sign`` ``"acceleration"`` or ``"gravity"``."""
    a, m = np.asarray(accel, dtype=float), np.asarray(mag, dtype=float)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(m).all(axis=1)
    a, m = a[ok], m[ok]
    if len(a) < 3:
        return float("nan"), float("nan"), 0
    idx = still_rows(a, sample_index(len(a)))
    up = a[idx] / np.linalg.norm(a[idx], axis=1, keepdims=True) * (1.0 if sign == "acceleration" else -1.0)
    norm = np.linalg.norm(m[idx], axis=1)
    cos = np.einsum("ij,ij->i", up, m[idx]) / norm
    dip = np.degrees(np.arcsin(np.clip(-cos, -1.0, 1.0)))
    good = np.isfinite(dip)
    if not good.any():
        return float("nan"), float("nan"), 0
    return float(np.median(dip[good])), float(np.median(norm[good])), int(good.sum())


def model_field(lat: float, lon: float, date: datetime.date | None, *,
                alt_km: float = 0.0) -> tuple[float, float, str] | None:
    """(inclination in deg, positive down; total intensity in uT; the model's name) at (lat, lon) and
    ``alt_km`` (the ground by default) on ``date`` (today when None: the field moves a few tenths of a
    degree a year); None when no model covers the date or none is installed."""
    from .. import geomag

    try:
        fld, model = geomag.field_at(lat, lon, alt_km, date or datetime.date.today(), declination_warnings=False)
    except (ImportError, ValueError):
        return None
    if not (np.isfinite(fld.inclination) and np.isfinite(fld.total)):  # no figure is better than a NaN one
        return None
    return float(fld.inclination), float(fld.total) / 1e3, model


def check(accel: np.ndarray, mag: np.ndarray, sign: str, to_ut: float | None, lat: float, lon: float,
          date: datetime.date | None) -> FieldCheck | None:
    """The magnetometer's dip and strength against the field model at (lat, lon) on ``date`` (today
    when None: the field moves a few tenths of a degree a year, far below a gross mismatch).

    ``to_ut`` turns the magnetometer's units into uT (None: the units are unknown, only the dip is
    compared). None when nothing can be measured or no model covers the date (or is installed).
    """
    dip, strength, rows = measured(accel, mag, sign)
    if rows == 0:
        return None
    found = model_field(lat, lon, date)
    if found is None:
        return None
    model_dip, model_strength, model = found
    ut = strength * to_ut if to_ut is not None else None
    reasons = []
    if abs(dip - model_dip) > DIP_TOLERANCE_DEG:
        reasons.append(f"the dip is {abs(dip - model_dip):.0f} deg off")
    if ut is not None and not STRENGTH_RATIO[0] <= ut / model_strength <= STRENGTH_RATIO[1]:
        reasons.append(f"|B| is {ut / model_strength:.2f} times the model's")
    return FieldCheck(dip, ut, rows, model_dip, model_strength, model, bool(reasons), "; ".join(reasons))
