"""The magnetometer around ``orient`` and ``calibrate``: hard/soft-iron calibration fitted from a log
(or loaded from a saved file), and true north from a declination.

A calibration is fitted on the raw magnetometer columns, in the log's own axes and units, and
applied to them before anything else (:meth:`sensorframes.MagCalibration.apply`). The declination
(east positive, degrees) is given (``--declination``), or comes from the field model covering
``--date`` (WMM2025, IGRF-14 before 2025: :func:`sensorframes.geomag.field_at`) at ``--location``
or at the log's latitude/longitude columns; ``true_heading = (compass + declination) mod 360``.
"""

from __future__ import annotations

import datetime
import json

import numpy as np

import sensorframes as sf

from ..errors import DataError, UsageError
from ..readers.read import Reader

FIT_SAMPLES = 200_000
"""At most this many magnetometer rows are kept for a fit (every k-th row; k doubles as the log grows)."""
MODELS = (10, 7, 4)
"""``--mag-cal auto`` tries these models in turn, and says which one the data could determine."""


def read_mag(reader: Reader, columns: tuple[str, ...], on_error: str = "fail") -> tuple[np.ndarray, int]:
    """(a subsample of at most :data:`FIT_SAMPLES` rows of the magnetometer columns, the rows read).

    Bounded memory whatever the log's length: every ``k``-th row is kept, ``k`` doubling (and the
    kept rows halving) whenever the buffer fills, so the result is an even stride over the whole log.
    """
    kept: list[np.ndarray] = []
    size, stride, seen = 0, 1, 0
    for chunk in reader.chunks(columns, on_error=on_error):
        block = np.stack([np.asarray(chunk.columns[c], dtype=np.float64) for c in columns], axis=-1)
        first = (-seen) % stride  # the next row whose index is a multiple of the stride
        part = block[first::stride]
        seen += len(block)
        kept.append(part)
        size += len(part)
        while size > FIT_SAMPLES:
            stride *= 2
            merged = np.concatenate(kept)
            kept, size = [merged[::2]], len(merged[::2])
    return (np.concatenate(kept) if kept else np.empty((0, 3))), seen


def fit(mag: np.ndarray, units: str, models=MODELS) -> tuple[sf.MagCalibration, list[str]]:
    """The first model of ``models`` the readings determine, and why each larger one was refused."""
    refused = []
    for model in models:
        try:
            return sf.calibrate_magnetometer(mag, model=model, units=units), refused
        except ValueError as exc:
            refused.append(f"model {model}: {exc}")
    raise DataError("the magnetometer cannot be calibrated from this log: " + "; ".join(refused))


def spread(mag: np.ndarray) -> float:
    """Relative spread of the field magnitude, std(|m|) / mean(|m|), over finite rows."""
    n = np.linalg.norm(mag[np.isfinite(mag).all(axis=1)], axis=1)
    return float(n.std() / n.mean()) if n.size else float("nan")


def describe(cal: sf.MagCalibration, units: str) -> list[str]:
    """The lines ``calibrate`` and ``orient --mag-cal`` print about a calibration."""
    w = np.asarray(cal.soft_iron)
    rows = "; ".join(" ".join(f"{v:.4f}" for v in r) for r in w)
    return [f"model:           {cal.model} ({cal.samples} samples fitted)",
            f"hard iron:       ({', '.join(f'{v:.3f}' for v in cal.offset)}) {units}",
            f"soft iron W:     [{rows}] (calibrated = W (m - hard iron))",
            f"field:           {cal.field:.3f} {units}",
            f"fit error:       {cal.fit_error:.2f}%",
            f"coverage:        {100 * cal.coverage:.0f}% of directions"]


def load(path: str) -> sf.MagCalibration:
    """A calibration saved by ``sensorframes calibrate -o FILE``."""
    try:
        with open(path, encoding="utf-8") as fh:
            return sf.MagCalibration.from_dict(json.load(fh))
    except FileNotFoundError:
        raise UsageError(f"--mag-cal {path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataError(f"not a calibration file (from `sensorframes calibrate -o FILE`): {exc}", path) from None


def auto(reader: Reader, mag) -> tuple[sf.MagCalibration, list[str]]:
    """``--mag-cal auto``: a pass over the log's magnetometer columns (``mag``, a
    :class:`~sensorframes.log_conventions.SensorConvention`), then a fit."""
    mag_rows, rows = read_mag(reader, mag.columns, on_error="skip")
    units = mag.units.value
    cal, refused = fit(mag_rows, units)
    notes = [f"magnetometer:    calibrated (--mag-cal auto: fitted on {len(mag_rows)} of {rows} rows, model "
             f"{cal.model}, field {cal.field:.2f} {units}, fit error {cal.fit_error:.2f}%, "
             f"|m| spread {100 * spread(mag_rows):.1f}% -> {100 * spread(cal.apply(mag_rows)):.1f}%)"]
    notes += [f"  not determined: {r.splitlines()[0][:140]}" for r in refused]
    return cal, notes


def parse_location(text: str) -> tuple[float, float, float]:
    """``--location LAT,LON[,ALT_KM]`` as floats."""
    try:
        parts = [float(v) for v in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3) or not all(np.isfinite(parts)):
        raise UsageError(f"--location takes LAT,LON[,ALT_KM] in degrees (and km), got {text!r}")
    if not (-90 <= parts[0] <= 90 and -180 <= parts[1] <= 360):
        raise UsageError(f"--location {text!r}: latitude must be in [-90, 90], longitude in [-180, 360]")
    low, high = sf.geomag.ALT_RANGE_KM
    if len(parts) == 3 and not low <= parts[2] <= high:
        raise UsageError(f"--location {text!r}: the altitude must be in [{low:g}, {high:g}] km above the WGS-84 "
                         "ellipsoid (the range WMM2025 is specified for)")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0


def parse_date(text: str) -> datetime.date:
    try:
        return datetime.date.fromisoformat(text)
    except ValueError:
        raise UsageError(f"--date takes YYYY-MM-DD, got {text!r}") from None


def model_declination(lat, lon, alt_km, date) -> tuple[np.ndarray, str]:
    """(the declination in deg, east positive, NaN where the position is missing or unreliable; the name
    of the model: WMM2025 for 2025-2030, IGRF-14 from 1900). A date no model covers, or a model not
    installed, is refused naming ``--declination``."""
    try:
        return sf.geomag.declination_or_nan(lat, lon, alt_km, date), sf.geomag.model_for(date)
    except ImportError as exc:
        raise UsageError(f"{exc}; or give --declination DEG") from None
    except ValueError as exc:
        raise UsageError(f"no field model gives the declination: {exc}; give --declination DEG") from None
