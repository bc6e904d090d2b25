"""Independent evidence that a magnetometer calibration helps, measured on a log's own data (NumPy only).

A hard/soft-iron fit makes ``|m|`` rounder by construction, so a rounder ``|m|`` says little: on a log
that covers a small part of the sphere of directions a fit can be determined and still wrong (on the
x-io recording a sphere fit moves the mean dip from 69.3 to 73.0 degrees, away from the WMM's 66.4, and
doubles the disagreement with the gyroscope).
:func:`score_calibration` compares the raw and the calibrated readings with what the other sensors and
the field model say, each figure before (``raw``) and after (``calibrated``):

======================  =========  ===========================================================================
figure                  unit       what it measures (raw readings, then calibrated)
======================  =========  ===========================================================================
``DIP_SCATTER``         deg        scatter of the dip (the angle between the field and the plane perpendicular
                                   to the accelerometer's axis) over the rows where the accelerometer is at rest
``FIELD_SCATTER``       ratio      scatter of ``|m|`` over its median, all finite rows: the fit's own criterion,
                                   reported, never enough alone when an independent figure is available
``DIP_MODEL``           deg        RMS distance of the dip from the field model's inclination (its magnitude):
                                   the median's distance and the scatter in quadrature, rest rows
``FIELD_MODEL``         ratio      RMS distance of ``|m| / intensity`` from 1, the field model's total
                                   intensity, the same way, all finite rows
``GYRO_AGREEMENT``      deg        RMS over short windows in which the gyroscope turns the sensor by at least
                                   10 degrees of the angle between the field's direction at the window's start
                                   and its direction at the end carried back by the gyroscope's rotation (a
                                   field fixed in the world keeps its direction in that gyro-propagated frame)
``GYRO_WORST_PART``     deg        the same windows, cut into parts of :data:`PART_S` seconds of the log (by
                                   each window's start row): the part where the calibration fares worst
                                   against the raw readings, its raw and calibrated robust RMS (parts with at
                                   least :data:`MIN_PART_WINDOWS` windows)
======================  =========  ===========================================================================

Robust statistics. A scatter is ``1.4826 * median(|x - median(x)|)`` (the standard deviation of Gaussian
data) and an RMS distance from ``r`` is ``hypot(median(x) - r, scatter)``, so that a magnetic disturbance
in a minority of the rows (the x-io recording's magnet at 100-116 s; iron passed on a table), which no
whole-log calibration removes, does not dominate the figure. Measured with
``python -m benchmarks.accuracy.calibration_coverage`` (504 simulated logs, half with a 6 s disturbance of
8-20 uT): with plain standard deviations and RMS, ``model="auto"`` kept 5 calibrations that made a good
sensor's heading worse (by 0.2-1.5 degrees), with the robust figures 1 (by 0.23), and none with
:data:`sensorframes.calibration.magnetometer.MIN_COVERAGE`. The model figures are RMS distances rather than the mean's
distance alone because a hard iron can leave the raw mean dip near the model's by chance: comparing means
left 67 of the distorted sensors uncalibrated, the RMS distance 47 (then 40 with the robust figures).

Why a worst part. A hard iron that changes within the log (BROAD's attached-magnet trial 34: the magnet
on the board during the first 55 s of the movement, gone for the last 35 s) gives a whole-log fit that
helps the log as a whole (gyroscope agreement 19.9 -> 9.6 degrees) and spoils the part without the
magnet (3.9 -> 23.6 degrees in its worst 10 s); the robust whole-log figure cannot see a third of the
log going wrong. It also catches a fit that is right for most of a log's orientations only: on BROAD's
translation trial 18 the sphere fit is rejected by its worst part alone (4.1 -> 6.7 degrees); kept, it
made the orientation worse (0.81 -> 2.12 degrees). On the 504 simulated logs of ``python -m
benchmarks.accuracy.calibration_coverage`` the figure leaves the outcome as it was without it (mean heading error
after ``"auto"`` 2.83 degrees, none worse than raw, 15 distorted sensors left raw).

Rest rows: finite accelerometer and magnetometer, ``| |a| - g | < 0.05 g`` and a change from each
neighbouring row below ``0.02 g`` (no linear acceleration to tilt the gravity direction). The dip's
sign convention (down or up) is that of the raw readings' median, so neither the accelerometer's sign
convention nor the hemisphere needs to be known; the model's inclination is compared by its magnitude.

Verdict. A figure is ``WORSE`` when ``calibrated > raw + tolerance``, ``BETTER`` when
``calibrated < raw - tolerance``, else ``SAME``; ``UNAVAILABLE`` without its inputs or with too few rows
or windows. ``tolerance = max(floor, rel * raw)`` (:data:`TOLERANCE`). The calibration **helps** when no
figure is worse and an independent figure (all but ``FIELD_SCATTER``) is better; when no independent
figure is available, when ``FIELD_SCATTER`` is better (the only evidence there is, see
:attr:`CalibrationEvidence.independent`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import Any

import numpy as np

from .. import _arrays
from ..units import ACCELERATION, ANGULAR_RATE, units_choice
from .evidence_math import (
    MIN_PART_WINDOWS,
    MIN_WINDOW_ROTATION,
    PART_S,
    REST_CHANGE,
    REST_NORM,
    dips,
    finite_rows,
    gyro_windows,
    norms,
    rest_rows,
    robust_rms,
    robust_std,
    unit_rows,
    window_angles,
    worst_part,
)
from .field_units import MAG_UNITS_UT, unit

__all__ = [
    "MIN_PART_WINDOWS",
    "MIN_SUPPORT",
    "MIN_WINDOW_ROTATION",
    "PART_S",
    "REST_CHANGE",
    "REST_NORM",
    "TOLERANCE",
    "CalibrationEvidence",
    "EvidenceFigure",
    "EvidenceKind",
    "LogEvidence",
    "Verdict",
    "rest_rows",
    "robust_rms",
    "robust_std",
    "score_calibration",
]

_GYRO_RAD = {u: ANGULAR_RATE.factor(u, "rad/s") for u in ANGULAR_RATE.units}  # input unit -> rad/s
_ACCEL_G = {u: ACCELERATION.factor("g", u) for u in ACCELERATION.units}  # one g in the accelerometer's units


class EvidenceKind(enum.Enum):
    """The evidence figures, in the order :attr:`CalibrationEvidence.figures` holds them."""

    DIP_SCATTER = "dip_scatter"
    FIELD_SCATTER = "field_scatter"
    DIP_MODEL = "dip_model"
    FIELD_MODEL = "field_model"
    GYRO_AGREEMENT = "gyro_agreement"
    GYRO_WORST_PART = "gyro_worst_part"

    @property
    def independent(self) -> bool:
        """False for ``FIELD_SCATTER`` (what the fit minimises), True for the others."""
        return self is not EvidenceKind.FIELD_SCATTER

    @property
    def unit(self) -> str:
        """``"deg"`` or ``"ratio"`` (dimensionless)."""
        return "ratio" if self in (EvidenceKind.FIELD_SCATTER, EvidenceKind.FIELD_MODEL) else "deg"


class Verdict(enum.Enum):
    """A figure's verdict: the calibrated value against the raw one, beyond the tolerance."""

    BETTER = "better"
    SAME = "same"
    WORSE = "worse"
    UNAVAILABLE = "unavailable"


# (floor, relative): the tolerance of each figure is max(floor, relative * raw), in the figure's unit
TOLERANCE: dict[EvidenceKind, tuple[float, float]] = {
    EvidenceKind.DIP_SCATTER: (0.1, 0.05),
    EvidenceKind.FIELD_SCATTER: (0.001, 0.05),
    EvidenceKind.DIP_MODEL: (1.0, 0.25),  # the local field differs from the model's by a degree or more indoors
    EvidenceKind.FIELD_MODEL: (0.05, 0.25),  # and by several percent; a fit keeps the sensor's gain (det W = 1)
    EvidenceKind.GYRO_AGREEMENT: (0.2, 0.05),
    EvidenceKind.GYRO_WORST_PART: (1.0, 0.25),  # 10-20 windows: noisier than the whole log's figure
}
# the fewest rest rows (dip figures), finite rows (field figures) or windows (gyroscope) a figure needs
MIN_SUPPORT: dict[EvidenceKind, int] = {
    EvidenceKind.DIP_SCATTER: 50,
    EvidenceKind.FIELD_SCATTER: 10,
    EvidenceKind.DIP_MODEL: 50,
    EvidenceKind.FIELD_MODEL: 10,
    EvidenceKind.GYRO_AGREEMENT: 10,
    EvidenceKind.GYRO_WORST_PART: MIN_PART_WINDOWS,
}


@dataclasses.dataclass(frozen=True)
class EvidenceFigure:
    """One evidence figure before and after the calibration.

    Attributes
    ----------
    kind : EvidenceKind
    raw, calibrated : float
        The figure on the raw and on the calibrated readings, in ``kind.unit`` (degrees or a ratio); NaN
        when unavailable.
    tolerance : float
        How much the calibrated value must differ from the raw one to count (same unit, >= 0).
    support : int
        Rest rows (dip figures), finite rows (field figures) or windows (gyroscope) it was computed on.
    """

    kind: EvidenceKind
    raw: float
    calibrated: float
    tolerance: float
    support: int

    @property
    def verdict(self) -> Verdict:
        """``BETTER``, ``SAME``, ``WORSE`` or ``UNAVAILABLE`` (see the module's docstring)."""
        if self.support < MIN_SUPPORT[self.kind] or not (math.isfinite(self.raw) and math.isfinite(self.calibrated)):
            return Verdict.UNAVAILABLE
        if self.calibrated > self.raw + self.tolerance:
            return Verdict.WORSE
        if self.calibrated < self.raw - self.tolerance:
            return Verdict.BETTER
        return Verdict.SAME

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable: ``kind`` and ``verdict`` as their string values, NaN as None."""
        return {"kind": self.kind.value, "raw": _json_float(self.raw), "calibrated": _json_float(self.calibrated),
                "tolerance": self.tolerance, "support": self.support, "unit": self.kind.unit,
                "verdict": self.verdict.value}


@dataclasses.dataclass(frozen=True)
class CalibrationEvidence:
    """What independent evidence on one log says of one calibration (see :func:`score_calibration`).

    Attributes
    ----------
    figures : tuple of EvidenceFigure
        One per :class:`EvidenceKind`, in its order (unavailable ones included, with NaN values).
    dip_mean : tuple of float
        (raw, calibrated) mean dip magnitude over the rest rows, degrees in [0, 90]; NaN without rest rows.
    field_mean : tuple of float
        (raw, calibrated) mean ``|m|`` over the finite rows, in microtesla.
    field_model : tuple of float or None
        The field model given: (inclination in degrees, positive down; total intensity in microtesla).
    """

    figures: tuple[EvidenceFigure, ...]
    dip_mean: tuple[float, float]
    field_mean: tuple[float, float]
    field_model: tuple[float, float] | None = None

    def figure(self, kind: EvidenceKind) -> EvidenceFigure:
        """The figure of ``kind``."""
        return next(f for f in self.figures if f.kind is kind)

    @property
    def independent(self) -> bool:
        """True when at least one independent figure (all but ``FIELD_SCATTER``) was available."""
        return any(f.kind.independent and f.verdict is not Verdict.UNAVAILABLE for f in self.figures)

    @property
    def helps(self) -> bool:
        """No figure worse, and an independent figure better (``FIELD_SCATTER`` when none is available)."""
        return not self.reasons

    @property
    def reasons(self) -> tuple[EvidenceFigure, ...]:
        """Why the calibration does not help (empty when it helps): the figures that got worse; when none
        did, the available figures that should have improved and did not (the independent ones, or
        ``FIELD_SCATTER`` when there is no independent figure)."""
        worse = tuple(f for f in self.figures if f.verdict is Verdict.WORSE)
        if worse:
            return worse
        judged = tuple(f for f in self.figures if f.verdict is not Verdict.UNAVAILABLE
                       and f.kind.independent == self.independent)
        return () if any(f.verdict is Verdict.BETTER for f in judged) else judged

    @property
    def why(self) -> str:
        """:attr:`reasons` in words, each figure with its numbers (``"gyro_agreement 4.5 -> 10.7 deg
        (worse)"``), joined by ``"; "``; empty when the calibration helps."""
        return "; ".join(f"{f.kind.value} {f.raw:.4g} -> {f.calibrated:.4g} {f.kind.unit} ({f.verdict.value})"
                         for f in self.reasons)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict: the figures, the means, the model, and the verdict (``helps``, ``reasons``
        as figure kinds, ``independent``), the last three for readers only (:meth:`from_dict` recomputes them)."""
        return {"figures": [f.to_dict() for f in self.figures],
                "dip_mean": [_json_float(v) for v in self.dip_mean],
                "field_mean": [_json_float(v) for v in self.field_mean],
                "field_model": None if self.field_model is None else list(self.field_model),
                "helps": self.helps, "independent": self.independent,
                "reasons": [f.kind.value for f in self.reasons]}

    @classmethod
    def from_dict(cls, d: Any) -> CalibrationEvidence:
        """Inverse of :meth:`to_dict`; ``ValueError`` (naming the key) for anything malformed."""
        try:
            figures = tuple(EvidenceFigure(EvidenceKind(f["kind"]), _float(f["raw"]), _float(f["calibrated"]),
                                           float(f["tolerance"]), int(f["support"])) for f in d["figures"])
            kinds = list(EvidenceKind)
            if [f.kind for f in figures] != kinds[:len(figures)] or len(figures) < len(kinds) - 1:
                raise ValueError(f"figures must be one per kind in the order {[k.value for k in kinds]}")
            # a file written before GYRO_WORST_PART existed: that figure was not measured
            figures += tuple(_figure(k, float("nan"), float("nan"), 0) for k in kinds[len(figures):])
            dip = tuple(_float(v) for v in d["dip_mean"])
            field = tuple(_float(v) for v in d["field_mean"])
            model = d.get("field_model")
            model = None if model is None else (float(model[0]), float(model[1]))
            if len(dip) != 2 or len(field) != 2:
                raise ValueError("dip_mean and field_mean must hold (raw, calibrated)")
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"evidence: not as CalibrationEvidence.to_dict writes it ({exc})") from None
        return cls(figures, dip, field, model)


def _json_float(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


def _float(v: Any) -> float:
    return float("nan") if v is None else float(v)


def _tolerance(kind: EvidenceKind, raw: float) -> float:
    floor, rel = TOLERANCE[kind]
    return max(floor, rel * raw) if math.isfinite(raw) else floor


def _figure(kind: EvidenceKind, raw: float, cal: float, support: int) -> EvidenceFigure:
    if support < MIN_SUPPORT[kind]:
        raw = cal = float("nan")
    return EvidenceFigure(kind, float(raw), float(cal), _tolerance(kind, raw), int(support))


def _vectors(value: Any, name: str, rows: int) -> np.ndarray:
    arr = _arrays.as_real(value, name, np.dtype(np.float64))
    if arr.shape != (rows, 3):
        raise ValueError(f"{name} must have shape ({rows}, 3) like mag, got shape {arr.shape}")
    return arr


def _field_model(field_model: Any) -> tuple[float, float] | None:
    if field_model is None:
        return None
    try:
        inclination, intensity = (float(v) for v in field_model)
    except (TypeError, ValueError):
        raise ValueError("field_model must be (inclination in degrees, total intensity in uT), "
                         f"got {field_model!r}") from None
    if not (math.isfinite(inclination) and -90.0 <= inclination <= 90.0):
        raise ValueError(f"field_model inclination must be in [-90, 90] degrees, got {inclination!r}")
    if not (math.isfinite(intensity) and intensity > 0):
        raise ValueError(f"field_model intensity must be a positive number of uT, got {intensity!r}")
    return inclination, intensity


def _rate(rate_hz: Any) -> float:
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        rate = float("nan")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate_hz must be a finite number > 0 (samples per second), got {rate_hz!r}")
    return rate


def _choice(value: Any, table: dict, name: str) -> Any:
    return table[units_choice(value, table, name)]  # the one units check (sensorframes.units)


def score_calibration(calibration: Any, mag: Any, *, accel: Any = None, gyro: Any = None,
                      rate_hz: float | None = None, gyro_units: str = "deg/s", accel_units: str = "g",
                      field_model: tuple[float, float] | None = None, units: str | None = None,
                      window_s: float = 1.0) -> CalibrationEvidence:
    """Score a magnetometer calibration against independent evidence on a log's data, raw vs calibrated.

    Parameters
    ----------
    calibration : MagCalibration
        The calibration to judge (anything with ``apply(mag, units=...)`` and ``units``).
    mag : array_like, shape (N, 3)
        Raw magnetometer readings, consecutive rows of the log, in the sensor's axes and ``units``.
    accel : array_like, shape (N, 3), optional
        Accelerometer, same rows and sensor axes, either sign convention, in ``accel_units``: gives the
        dip figures (``DIP_SCATTER``, ``DIP_MODEL``).
    gyro : array_like, shape (N, 3), optional
        Gyroscope, same rows and sensor axes (right-hand rule), in ``gyro_units``; with ``rate_hz`` gives
        ``GYRO_AGREEMENT``. Rows must be consecutive samples (not a strided subsample).
    rate_hz : float, optional
        Sample rate in Hz (> 0), needed with ``gyro``.
    gyro_units : {"deg/s", "rad/s"}
    accel_units : {"g", "m/s^2"}
    field_model : (float, float), optional
        The field model at the log's place and date: inclination in degrees (positive down, [-90, 90]) and
        total intensity in microtesla (e.g. from WMM: ``sensorframes.geomag.field``); gives ``DIP_MODEL``
        (with ``accel``) and ``FIELD_MODEL``.
    units : {"uT", "nT", "mG", "G"}, optional
        Units of ``mag``; default the calibration's own units (converted if they differ).
    window_s : float
        Length of the gyroscope windows in seconds (default 1.0; 0.5-2 s are sensible).

    Returns
    -------
    CalibrationEvidence
        The six figures (raw vs calibrated, with tolerance and support), the mean dip and ``|m|``, and the
        verdict (:attr:`~CalibrationEvidence.helps`, :attr:`~CalibrationEvidence.reasons`).

    Raises
    ------
    ValueError
        Shapes that do not match ``mag``; unknown units; ``gyro`` without a valid ``rate_hz``; a field model
        out of range.
    """
    log = LogEvidence(mag, accel=accel, gyro=gyro, rate_hz=rate_hz, gyro_units=gyro_units, accel_units=accel_units,
                      field_model=field_model, units=calibration.units if units is None else units,
                      window_s=window_s)
    return log.score(calibration)


class LogEvidence:
    """One log's evidence, prepared once (rest rows, gyroscope windows) to score several calibrations.

    Parameters are those of :func:`score_calibration`, ``units`` (of ``mag``) required: default "uT".
    ``LogEvidence(mag, ...).score(cal)`` is ``score_calibration(cal, mag, ...)``. Raises ``ValueError`` on
    bad inputs when made, before any calibration is scored.
    """

    def __init__(self, mag: Any, *, accel: Any = None, gyro: Any = None, rate_hz: float | None = None,
                 gyro_units: str = "deg/s", accel_units: str = "g", field_model: tuple[float, float] | None = None,
                 units: str = "uT", window_s: float = 1.0) -> None:
        self.units = unit(units)
        self.raw = _arrays.as_real(mag, "mag", np.dtype(np.float64))
        if self.raw.ndim != 2 or self.raw.shape[1] != 3:
            raise ValueError(f"mag must have shape (N, 3), got shape {self.raw.shape}")
        self.model = _field_model(field_model)
        self.accel = self.rest = None
        if accel is not None:
            a = _vectors(accel, "accel", self.raw.shape[0])
            self.rest = rest_rows(a, _choice(accel_units, _ACCEL_G, "accel_units"))
            self.accel = a[self.rest]
        self.windows = None
        if gyro is not None:
            if rate_hz is None:
                raise ValueError("gyro needs rate_hz (the sample rate, Hz) for the gyroscope evidence")
            rate = _rate(rate_hz)
            w = _vectors(gyro, "gyro", self.raw.shape[0]) * _choice(gyro_units, _GYRO_RAD, "gyro_units")
            if isinstance(window_s, bool) or not isinstance(window_s, (int, float)) or not (
                    math.isfinite(window_s) and window_s > 0):
                raise ValueError(f"window_s must be a finite number of seconds > 0, got {window_s!r}")
            self.windows = gyro_windows(w, rate, float(window_s))
            self.part_rows = max(1, int(round(PART_S * rate)))

    def score(self, calibration: Any) -> CalibrationEvidence:
        """The evidence on this log for ``calibration`` (a MagCalibration): see :func:`score_calibration`."""
        raw, model, scale_ut = self.raw, self.model, MAG_UNITS_UT[self.units]
        cal = np.asarray(calibration.apply(raw, units=self.units), dtype=np.float64)
        ok = finite_rows(raw) & finite_rows(cal)  # the rows every figure uses
        lengths = (norms(raw), norms(cal))

        def directions(rows: np.ndarray) -> list[np.ndarray]:  # unit raw and calibrated fields at rows
            return [unit_rows(m[rows], n[rows]) for m, n in zip((raw, cal), lengths)]

        support = int(ok.sum())
        means = [float(n[ok].mean()) if support else float("nan") for n in lengths]
        scatter = [robust_std(n[ok]) / float(np.median(n[ok])) if support else float("nan") for n in lengths]
        figures = [_figure(EvidenceKind.FIELD_SCATTER, *scatter, support)]
        if model is not None:
            distance = [robust_rms(n[ok] * (scale_ut / model[1]), 1.0) for n in lengths]
            figures.append(_figure(EvidenceKind.FIELD_MODEL, *distance, support))
        dip_mean = (float("nan"), float("nan"))
        if self.rest is not None:
            keep = ok[self.rest]  # of the rest rows, those with a finite field
            n_rest = int(keep.sum())
            rows = np.flatnonzero(self.rest)[keep]
            angles = dips(self.accel[keep], *directions(rows)) if n_rest else (np.empty(0), np.empty(0))
            if n_rest:
                dip_mean = (float(angles[0].mean()), float(angles[1].mean()))
            figures.append(_figure(EvidenceKind.DIP_SCATTER, *(robust_std(d) for d in angles), n_rest))
            if model is not None:
                distance = (robust_rms(d, abs(model[0])) for d in angles)
                figures.append(_figure(EvidenceKind.DIP_MODEL, *distance, n_rest))
        if self.windows is not None:
            start, end, active = self.windows
            good = ok[start] & ok[end]
            pairs = zip(directions(start[good]), directions(end[good]))
            angles = [window_angles(first, last, active[good]) for first, last in pairs]
            figures.append(_figure(EvidenceKind.GYRO_AGREEMENT, *(robust_rms(a) for a in angles), int(good.sum())))
            worst = worst_part(*angles, start[good] // self.part_rows,
                               lambda raw: _tolerance(EvidenceKind.GYRO_WORST_PART, raw))
            figures.append(_figure(EvidenceKind.GYRO_WORST_PART, *worst))
        have = {f.kind: f for f in figures}
        ordered = tuple(have.get(k) or _figure(k, float("nan"), float("nan"), 0) for k in EvidenceKind)
        return CalibrationEvidence(ordered, dip_mean, (means[0] * scale_ut, means[1] * scale_ut), model)
