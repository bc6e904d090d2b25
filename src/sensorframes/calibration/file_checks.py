"""The checks every :class:`sensorframes.MagCalibration` passes, built by a fit or read from a (hand-edited) file.

Each refusal is a :class:`CalibrationFieldError` (a ``ValueError``) naming the field, so a caller can say
which line of a calibration file to fix.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .field_units import MAG_UNITS_UT

__all__ = ["DETERMINANT_TOLERANCE", "MAX_SOFT_IRON_CONDITION", "SYMMETRY_TOLERANCE", "CalibrationFieldError",
           "checked_fields"]

MAX_SOFT_IRON_CONDITION = 10.0  # eigenvalue ratio of W beyond which soft iron is implausible
SYMMETRY_TOLERANCE = 1e-6  # |W - W.T| beyond this times max |W|: not symmetric
DETERMINANT_TOLERANCE = 0.05
"""|det W - 1| beyond this: not a soft iron of the fit's normalisation (det W = 1, the field's size is in
``field``); a hand-rounded W stays within it, W = 2 I (det 8: every reading doubled) does not."""


class CalibrationFieldError(ValueError):
    """A calibration field that is missing or out of its range; :attr:`field` names it (e.g. ``"soft_iron"``)."""

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"calibration field {field!r}: {problem}")
        self.field = field


def _array(value: Any, field: str, size: int) -> np.ndarray:
    if isinstance(value, (str, bytes)) or np.ma.isMaskedArray(value):
        raise CalibrationFieldError(field, f"must be {size} numbers, got {value!r}")
    try:
        cells = np.asarray(value, dtype=object).reshape(-1)
    except ValueError:  # ragged
        cells = np.asarray([], dtype=object)
    if any(isinstance(v, (str, bytes)) for v in cells):  # "12" is text, as a "field" of "50" is refused
        raise CalibrationFieldError(field, f"must be {size} numbers, not text, got {value!r}")
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise CalibrationFieldError(field, f"must be {size} numbers, got {value!r}") from None
    if arr.size != size:
        raise CalibrationFieldError(field, f"must be {size} numbers, got shape {arr.shape}")
    if any(isinstance(v, (bool, np.bool_)) for v in np.asarray(value, dtype=object).reshape(-1)):
        raise CalibrationFieldError(field, f"must be {size} numbers, not true/false, got {value!r}")
    if not np.isfinite(arr).all():
        raise CalibrationFieldError(field, f"must be finite, got {arr.reshape(-1).tolist()}")
    return arr


def _soft_iron(value: Any) -> np.ndarray:
    w = _array(value, "soft_iron", 9).reshape(3, 3)
    scale = float(np.abs(w).max())
    if float(np.abs(w - w.T).max()) > SYMMETRY_TOLERANCE * scale:
        raise CalibrationFieldError("soft_iron", f"must be symmetric (a soft-iron correction is), got {w.tolist()}")
    evals = np.linalg.eigvalsh(w)
    if not evals[0] > 0:
        what = "singular" if evals[0] == 0 else "not positive definite (a reflection or a rotation)"
        raise CalibrationFieldError("soft_iron", f"is {what}: eigenvalues {evals.tolist()}; a soft-iron correction "
                                    "is symmetric positive definite")
    if evals[-1] / evals[0] > MAX_SOFT_IRON_CONDITION:
        raise CalibrationFieldError("soft_iron", f"condition number {evals[-1] / evals[0]:.3g} > "
                                    f"{MAX_SOFT_IRON_CONDITION:g}: not a plausible soft iron (near singular)")
    det = float(np.prod(evals))
    if abs(det - 1.0) > DETERMINANT_TOLERANCE:
        raise CalibrationFieldError("soft_iron", f"determinant {det:.4g}: a soft iron has determinant 1 (within "
                                    f"{DETERMINANT_TOLERANCE:g}; the field's size is in 'field'), or it scales "
                                    "every reading")
    return w


def _number(value: Any, field: str, low: float, high: float, low_open: bool = False) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise CalibrationFieldError(field, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < low or v > high or (low_open and v == low):
        span = f"{'(' if low_open else '['}{low:g}, {high:g}]"
        raise CalibrationFieldError(field, f"must be finite and in {span}, got {value!r}")
    return v


def _count(value: Any, field: str, allowed: tuple[int, ...] | None = None) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float, np.floating)):
        raise CalibrationFieldError(field, f"must be a whole number, got {value!r}")
    if not (math.isfinite(float(value)) and float(value) == int(value)) or int(value) < 0:
        raise CalibrationFieldError(field, f"must be a whole number >= 0, got {value!r}")
    if allowed is not None and int(value) not in allowed:
        raise CalibrationFieldError(field, f"must be one of {', '.join(map(str, allowed))}, got {value!r}")
    return int(value)


def checked_fields(offset: Any, soft_iron: Any, field: Any, fit_error: Any, coverage: Any, model: Any,
                   samples: Any, dropped: Any, outliers: Any, units: Any) -> dict[str, Any]:
    """The fields of a calibration, converted and checked: a dict of the same names, or CalibrationFieldError.

    ``offset`` 3 finite numbers (not text); ``soft_iron`` 3x3, finite, symmetric (to 1e-6 of its largest
    element), positive definite, of condition number <= 10 and determinant 1 (within
    :data:`DETERMINANT_TOLERANCE`); ``field`` finite and > 0; ``fit_error`` (percent)
    finite and >= 0; ``coverage`` in [0, 1]; ``model`` 4, 7 or 10; ``samples``, ``dropped``, ``outliers``
    whole numbers >= 0; ``units`` one of uT, nT, mG, G.
    """
    if not isinstance(units, str) or units not in MAG_UNITS_UT:
        raise CalibrationFieldError("units", f"must be one of {', '.join(MAG_UNITS_UT)}, got {units!r}")
    return {
        "offset": _array(offset, "offset", 3).reshape(3),
        "soft_iron": _soft_iron(soft_iron),
        "field": _number(field, "field", 0.0, math.inf, low_open=True),
        "fit_error": _number(fit_error, "fit_error", 0.0, math.inf),
        "coverage": _number(coverage, "coverage", 0.0, 1.0),
        "model": _count(model, "model", (4, 7, 10)),
        "samples": _count(samples, "samples"),
        "dropped": _count(dropped, "dropped"),
        "outliers": _count(outliers, "outliers"),
        "units": units,
    }
