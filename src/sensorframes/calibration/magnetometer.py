"""Magnetometer hard- and soft-iron calibration (NumPy only).

Model
-----
A magnetometer in a fixed local field of strength B reads ``m = inv(W) @ u + offset`` where u is the
field in sensor axes (|u| = B), ``offset`` is the hard-iron offset V and W is the symmetric positive
definite soft-iron correction. Calibration estimates (V, W, B) from readings taken in many orientations,
and corrects them with ``calibrated = W @ (m - V)``, so that ``|calibrated| == B``.

Normalisation: ``det(W) == 1`` (as in NXP's sensor fusion library). W and B are otherwise only defined
together (scaling W by s and B by s fits equally well); with det(W) = 1, B is the geometric mean of the
ellipsoid's semi-axes, in the input units, and the calibrated vectors are in the input units too.
With the symmetric constraint W is unique (not only up to a rotation).

Three models, as in NXP's library: 4 parameters (V and B; W = I), 7 (V, B and a diagonal W: an
axis-aligned ellipsoid), 10 (V, B and a full symmetric W). The fit is an algebraic quadric fit (rotation
invariant normalisation of the coefficients) refined by Levenberg-Marquardt (damped Gauss-Newton) on the
residual ``|W (m - V)| - B`` (det W = 1: a length in calibrated units) with Huber weights re-estimated at
every iteration (IRLS), so that magnetic disturbances do not drag it. Readings whose orientations do not
determine the model are refused (see :func:`calibrate_magnetometer`), never fitted with a guess.

Kept only on evidence
---------------------
``calibrate_magnetometer(mag, model="auto", accel=..., gyro=..., rate_hz=..., field_model=...)`` tries the
10-, 7- and 4-parameter models in turn and keeps the first that is determined, covers at least
:data:`MIN_COVERAGE` of the directions for its model, and that independent evidence on the same log says
helps (:func:`sensorframes.calibration.evidence.score_calibration`: the dip's scatter, ``|m|``'s scatter,
the distance from the field model, the agreement with the gyroscope). The calibration carries that
evidence (:attr:`MagCalibration.evidence`); when no model is kept, :class:`CalibrationRefused` says why
for each.

How the coverage was set
------------------------
Measured with ``python -m benchmarks.accuracy.calibration_coverage`` (504 simulated 60 s logs at 100 Hz: tilts within
+-5..90 degrees at every heading or over 90/180 degrees of heading, the x-io pattern of separate roll, pitch
and heading sweeps, a tumble; sensors good or with 10-40 uT of hard iron and up to 12% of soft iron; half with
a 6 s disturbance of 8-20 uT; docs/calibration.md). Where the fit is determined, an undisturbed log is
recovered within 1 degree of heading by model 10 at every coverage from 20% (worst 0.52 degrees) and by model
4 from 5% (83-100% of the fits; the rest within 1.3); with the disturbance, model 10 is within 1 degree in 48%
of the fits at 30-40% coverage and 84% at 50-70%. With the evidence, "auto" ended worse than the raw readings
(by more than 0.15 degrees) in 1 of the 504 logs without a coverage floor, and in none with 20% for models 7
and 10; higher floors refused useful calibrations (50%: the share within 1 degree fell from 62% to 52%), and
any floor for model 4 more (10%: 58 more distorted sensors left raw), hence :data:`MIN_COVERAGE`. With the
magnetometer alone the same rule ended worse than raw in 3 of the 504 logs: pass ``accel`` and ``gyro``.

Units
-----
A calibration is in the units of the readings it was fitted on (:attr:`MagCalibration.units`). Readings
in other units are converted, never applied as they are: ``apply(mag, units="nT")`` or
``to_units("nT")`` (uT, nT, mG and G are known).

Exports to other libraries' conventions
---------------------------------------
======================  ==================================  ===========================================
method                  convention                          returned values
======================  ==================================  ===========================================
``as_fusion()``         x-io Fusion: ``c = S @ (u - h)``    ``(S, h) = (soft_iron, offset)``
``as_magcal()``         MATLAB magcal, row vectors:         ``(A, b) = (soft_iron.T, offset)``
                        ``C = (D - b) @ A``
``as_nxp()``            NXP: ``c = invW @ (m - V)``          ``(V, invW) = (offset, soft_iron)``;
                        (NXP's own fW is ``inv(invW)``)
======================  ==================================  ===========================================
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .. import _arrays
from .evidence import CalibrationEvidence, LogEvidence
from .field_units import MAG_UNITS_UT, factor, unit
from .file_checks import MAX_SOFT_IRON_CONDITION, CalibrationFieldError, checked_fields
from .fit import (
    COVERAGE_AZIMUTH_SECTORS,
    COVERAGE_TILT_BANDS,
    MAX_STANDARD_ERROR,
    MIN_NORMAL_CONDITION,
    MIN_SAMPLES_PER_PARAMETER,
    RECORD_HINT,
    check_options,
    clean,
    field_directions_coverage,
    fit,
)

__all__ = [
    "AUTO_MODELS",
    "COVERAGE_AZIMUTH_SECTORS",
    "COVERAGE_TILT_BANDS",
    "MAX_SOFT_IRON_CONDITION",
    "MAX_STANDARD_ERROR",
    "MIN_COVERAGE",
    "MIN_NORMAL_CONDITION",
    "MIN_SAMPLES_PER_PARAMETER",
    "UNIT_SCALES_UT",
    "CalibrationFieldError",
    "CalibrationRefused",
    "MagCalibration",
    "ModelRefusal",
    "RefusalCause",
    "calibrate_magnetometer",
    "field_directions_coverage",
]

UNIT_SCALES_UT = MAG_UNITS_UT  # one input unit in microtesla (its home is _magunits, to be sensorframes.units)
AUTO_MODELS = (10, 7, 4)  # the order model="auto" tries
MIN_COVERAGE = {10: 0.2, 7: 0.2, 4: 0.0}  # share of direction cells model="auto" needs (see calibrate_magnetometer)


def _readonly(a: np.ndarray) -> np.ndarray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class MagCalibration:
    """A magnetometer calibration: ``calibrated = soft_iron @ (m - offset)``, ``|calibrated| ~= field``.

    Every instance is checked when it is made (by a fit, by :meth:`from_dict` from a hand-edited file, or
    directly): a field out of its range raises :class:`CalibrationFieldError` naming it.

    Attributes
    ----------
    offset : numpy.ndarray, (3,)
        Hard-iron offset V, in :attr:`units`; finite.
    soft_iron : numpy.ndarray, (3, 3)
        Symmetric positive definite correction W (condition number <= 10), dimensionless; det(W) = 1 for a
        fit; identity for model 4, diagonal for model 7.
    field : float
        Fitted field strength B, in :attr:`units`; finite, > 0.
    fit_error : float
        Percent, NXP's definition on the final model: ``100 * sqrt(mean((|c|^2 - B^2)^2)) / (2 B^2)`` over the
        non-outlier samples (for small errors about ``100 * RMS(|c| - B) / B``).
    coverage : float
        Share (0..1) of the 288 equal-area cells of unit field directions (12 bands of the calibrated
        direction's z component times 24 azimuth sectors) visited by a non-outlier sample.
    model : int
        4, 7 or 10 (number of parameters).
    samples : int
        Finite samples used (after dropping non-finite rows).
    dropped : int
        Rows dropped because they were not finite.
    outliers : int
        Samples whose residual exceeded 5 robust sigmas (disturbances), down-weighted by the fit.
    units : str
        Units of the readings it was fitted on, and of ``offset`` and ``field``: "uT", "nT", "mG" or "G".
    evidence : CalibrationEvidence or None
        What independent evidence on the fitted log said of it (see
        :func:`sensorframes.calibration.evidence.score_calibration`); None when not scored.
    """

    offset: np.ndarray
    soft_iron: np.ndarray
    field: float
    fit_error: float
    coverage: float
    model: int
    samples: int
    dropped: int = 0
    outliers: int = 0
    units: str = "uT"
    evidence: CalibrationEvidence | None = None

    def __post_init__(self) -> None:
        names = [f.name for f in dataclasses.fields(self) if f.name != "evidence"]
        for name, value in checked_fields(*(getattr(self, n) for n in names)).items():
            object.__setattr__(self, name, _readonly(value) if isinstance(value, np.ndarray) else value)
        if self.evidence is not None and not isinstance(self.evidence, CalibrationEvidence):
            raise CalibrationFieldError("evidence", f"must be a CalibrationEvidence or None, got "
                                        f"{type(self.evidence).__name__}")

    def apply(self, mag: Any, units: str | None = None) -> np.ndarray:
        """Calibrated readings ``W @ (m - V)`` for readings of any shape (..., 3); a new array.

        Parameters
        ----------
        mag : array_like, shape (..., 3)
            Raw readings of the calibrated sensor, in its own axes.
        units : {"uT", "nT", "mG", "G"}, optional
            Units of ``mag``, default :attr:`units`. Other units are converted (see :meth:`to_units`), never
            applied as they are; the result is in ``units``.

        Returns
        -------
        numpy.ndarray, shape (..., 3)
            ``soft_iron @ (m - offset)``, float64, same axes, in ``units``; ``|result| ~= field``. Each row
            is computed on its own (no matrix product whose rounding depends on how many rows there are),
            so splitting the readings into blocks gives the same bits.

        Raises
        ------
        ValueError
            ``mag`` is not of shape (..., 3); unknown ``units``.
        """
        if units is not None and unit(units) != self.units:
            return self.to_units(units).apply(mag)
        m = _arrays.as_real(mag, "mag", np.dtype(np.float64))  # masked or complex: TypeError
        if m.shape[-1:] != (3,):
            raise ValueError(f"magnetometer readings must have shape (..., 3), got {m.shape}")
        d = m - self.offset
        w = self.soft_iron
        out = np.empty(d.shape)
        for i in range(3):
            out[..., i] = w[i, 0] * d[..., 0] + w[i, 1] * d[..., 1] + w[i, 2] * d[..., 2]
        return out

    def to_units(self, units: str) -> MagCalibration:
        """The same calibration for readings in ``units``: offset and field converted, soft iron unchanged.

        Parameters
        ----------
        units : {"uT", "nT", "mG", "G"}

        Returns
        -------
        MagCalibration
            ``self`` when ``units`` are already :attr:`units`; else a copy with ``offset`` and ``field``
            multiplied by the factor from :attr:`units` to ``units`` (uT -> nT: 1000) and ``units`` set.

        Raises
        ------
        ValueError
            Unknown ``units``.
        """
        k = factor(self.units, unit(units))
        if k == 1.0 and units == self.units:
            return self
        return dataclasses.replace(self, offset=self.offset * k, field=self.field * k, units=units)

    def as_fusion(self) -> tuple[np.ndarray, np.ndarray]:
        """(S, h) for x-io Fusion's ``calibrated = S @ (uncalibrated - h)``.

        Returns
        -------
        S : numpy.ndarray, shape (3, 3)
            Soft-iron matrix, :attr:`soft_iron` (W, det 1).
        h : numpy.ndarray, shape (3,)
            Hard-iron offset, :attr:`offset` (V), in :attr:`units`.
        """
        return self.soft_iron.copy(), self.offset.copy()

    def as_magcal(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) for MATLAB magcal's row-vector ``C = (D - b) @ A`` (A = W.T, equal to W as W is symmetric).

        Returns
        -------
        A : numpy.ndarray, shape (3, 3)
            ``soft_iron.T``, for readings as rows ``D`` (N, 3).
        b : numpy.ndarray, shape (3,)
            Hard-iron offset, :attr:`offset`, in :attr:`units`.
        """
        return self.soft_iron.T.copy(), self.offset.copy()

    def as_nxp(self) -> tuple[np.ndarray, np.ndarray]:
        """(V, invW) for NXP's ``calibrated = invW @ (m - V)``.

        Returns
        -------
        V : numpy.ndarray, shape (3,)
            Hard-iron offset, :attr:`offset`, in :attr:`units`.
        invW : numpy.ndarray, shape (3, 3)
            :attr:`soft_iron` (NXP's own fW is ``inv(invW)``).
        """
        return self.offset.copy(), self.soft_iron.copy()

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict (plain lists, floats, ints, str).

        Returns
        -------
        dict
            One key per attribute: ``offset`` (3 floats, in :attr:`units`), ``soft_iron`` (3 rows of
            3, dimensionless), ``field`` (in :attr:`units`), ``fit_error`` (percent), ``coverage``
            (0..1), ``model``, ``samples``, ``dropped``, ``outliers``, ``units``, and ``evidence``
            (:meth:`CalibrationEvidence.to_dict`, or None).
        """
        return {
            "offset": self.offset.tolist(),
            "soft_iron": self.soft_iron.tolist(),
            "field": self.field,
            "fit_error": self.fit_error,
            "coverage": self.coverage,
            "model": self.model,
            "samples": self.samples,
            "dropped": self.dropped,
            "outliers": self.outliers,
            "units": self.units,
            "evidence": None if self.evidence is None else self.evidence.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MagCalibration:
        """Inverse of :meth:`to_dict`, checking every field (a calibration file may have been edited by hand).

        Parameters
        ----------
        d : dict
            As :meth:`to_dict` writes it; keys that are not attributes are ignored, and missing
            ``dropped``, ``outliers``, ``units``, ``evidence`` take their defaults (0, 0, ``"uT"``, None).

        Returns
        -------
        MagCalibration

        Raises
        ------
        CalibrationFieldError
            (a ``ValueError``) naming the field: a required key (``offset``, ``soft_iron``, ``field``,
            ``fit_error``, ``coverage``, ``model``, ``samples``) missing; ``soft_iron`` not 3x3, not
            symmetric, not positive definite (a reflection, a rotation, a singular matrix) or of condition
            number > 10; a non-finite ``offset``; a ``field`` that is not a finite number > 0; unknown
            ``units``; counts that are not whole numbers >= 0; ``coverage`` outside [0, 1]; a malformed
            ``evidence``. ``d`` not a dict: ValueError.
        """
        if not isinstance(d, dict):
            raise ValueError(f"a calibration must be a JSON object (a dict), got {type(d).__name__}")
        required = [f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING]
        missing = [k for k in required if k not in d]
        if missing:
            also = f" (and {', '.join(missing[1:])})" if missing[1:] else ""
            raise CalibrationFieldError(missing[0], "missing" + also)
        kwargs = {k: d[k] for k in (f.name for f in dataclasses.fields(cls)) if k in d}
        if kwargs.get("evidence") is not None:
            try:
                kwargs["evidence"] = CalibrationEvidence.from_dict(kwargs["evidence"])
            except ValueError as exc:
                raise CalibrationFieldError("evidence", str(exc)) from None
        return cls(**kwargs)


class RefusalCause(enum.Enum):
    """Why ``model="auto"`` did not keep a model."""

    NOT_DETERMINED = "not_determined"  # the fit refused: too few samples or directions, not an ellipsoid, ...
    COVERAGE = "coverage"  # determined, but covering less of the directions than the model needs
    EVIDENCE = "evidence"  # determined and covered, but the independent evidence says it does not help


@dataclass(frozen=True)
class ModelRefusal:
    """One model ``model="auto"`` tried and did not keep.

    Attributes
    ----------
    model : int
        4, 7 or 10.
    cause : RefusalCause
    message : str
        A sentence saying why (the fit's own message, or the coverage or evidence that failed).
    calibration : MagCalibration or None
        The fitted calibration (with its evidence) when the fit succeeded, None when it was not determined.
    """

    model: int
    cause: RefusalCause
    message: str
    calibration: MagCalibration | None = None


class CalibrationRefused(ValueError):
    """No calibration kept: :attr:`refusals` holds one :class:`ModelRefusal` per model tried, in order."""

    def __init__(self, refusals: tuple[ModelRefusal, ...]) -> None:
        self.refusals = tuple(refusals)
        lines = "\n  ".join(f"model {r.model} ({r.cause.value}): {r.message}" for r in self.refusals)
        super().__init__(f"no magnetometer calibration kept (use the raw readings as they are):\n  {lines}")


def _auto(fit_one, score) -> MagCalibration:
    """``model="auto"``: the first of :data:`AUTO_MODELS` determined, covered and helping, or CalibrationRefused."""
    refusals = []
    for model in AUTO_MODELS:
        try:
            cal = fit_one(model)
        except ValueError as exc:
            refusals.append(ModelRefusal(model, RefusalCause.NOT_DETERMINED, str(exc)))
            continue
        cal = dataclasses.replace(cal, evidence=score(cal))
        if cal.coverage < MIN_COVERAGE[model]:
            refusals.append(ModelRefusal(model, RefusalCause.COVERAGE, (
                f"covers {cal.coverage:.0%} of the directions, the {model}-parameter model needs "
                f"{MIN_COVERAGE[model]:.0%}; {RECORD_HINT}"), cal))
            continue
        if not cal.evidence.helps:
            refusals.append(ModelRefusal(model, RefusalCause.EVIDENCE,
                                         f"the evidence says it does not help: {cal.evidence.why}", cal))
            continue
        return cal
    raise CalibrationRefused(tuple(refusals))


def calibrate_magnetometer(
    mag: Any,
    model: int | Literal["auto"] = "auto",
    *,
    accel: Any = None,
    gyro: Any = None,
    rate_hz: float | None = None,
    gyro_units: str = "deg/s",
    accel_units: str = "g",
    field_model: tuple[float, float] | None = None,
    units: str = "uT",
    max_iterations: int = 100,
    robust: bool = True,
    field_range: tuple[float, float] = (10.0, 100.0),
    min_coverage: float = 0.0,
    window_s: float = 1.0,
) -> MagCalibration:
    """Fit hard iron, soft iron and field strength to magnetometer readings taken in many orientations.

    Parameters
    ----------
    mag : array_like, (N, 3)
        Raw magnetometer readings in sensor axes (any axis convention: the calibration is per sensor).
        Non-finite rows are dropped and counted; at least ``10 * model`` finite rows are needed.
    model : {"auto", 4, 7, 10}
        4: hard iron and field (sphere fit); 7: plus diagonal soft iron (axis-aligned ellipsoid);
        10: plus full symmetric soft iron (general ellipsoid). ``"auto"`` (default): 10, 7, then 4, keeping
        the first that is determined, covers at least ``MIN_COVERAGE[model]`` of the directions and that
        the evidence says helps (see Notes); raises :class:`CalibrationRefused` when none is kept. An
        explicit model is fitted and scored, never refused on its evidence: read ``result.evidence.helps``.
    accel, gyro : array_like, (N, 3), optional
        Accelerometer (``accel_units``, either sign convention) and gyroscope (``gyro_units``, right-hand
        rule) of the same rows, in the magnetometer's axes: the independent evidence (the dip; the field's
        direction in the gyro-propagated frame). Rows must be consecutive samples for ``gyro``.
    rate_hz : float, optional
        Sample rate in Hz (> 0), needed with ``gyro``.
    gyro_units : {"deg/s", "rad/s"}
    accel_units : {"g", "m/s^2"}
    field_model : (float, float), optional
        The field model at the log's place and date: inclination (degrees, positive down) and total
        intensity (microtesla), e.g. from WMM; the mean dip and ``|m|`` are then compared with them.
    units : {"uT", "nT", "mG", "G"}
        Units of ``mag``; results are in the same units. Used for the field-strength check and the model.
    max_iterations : int
        Levenberg-Marquardt/IRLS iterations before giving up (ValueError).
    robust : bool
        Huber-weighted refinement (True) so that disturbed samples are down-weighted; False: plain least squares.
    field_range : (float, float)
        Plausible field strength in uT (default 10..100: the geomagnetic field is 22..67 uT at the surface).
    min_coverage : float
        Refuse if the share of direction cells visited (see :func:`field_directions_coverage`) is lower.
    window_s : float
        Length in seconds of the gyroscope evidence's windows.

    Returns
    -------
    MagCalibration
        With :attr:`~MagCalibration.evidence`: the figures raw vs calibrated on this log and the verdict.

    Raises
    ------
    CalibrationRefused
        ``"auto"`` kept no model; ``.refusals`` says why for each (a ``ValueError``).
    ValueError
        An explicit model that the readings do not determine: too few finite samples; orientations that do not
        determine it (a ring or a small patch of directions); a fit that is not an ellipsoid; soft iron with
        condition number > 10; a field outside ``field_range``; coverage below ``min_coverage``; no
        convergence. Bad arguments for any model (shapes, units, model; ``max_iterations`` < 1, ``min_coverage``
        outside [0, 1] or NaN, ``field_range`` not 0 < low < high: named; their wrong kind a TypeError).

    Notes
    -----
    The coverage each model needs (:data:`MIN_COVERAGE`) and the rule were set by measurement: see the
    module's docstring, "How the coverage was set".

    With more than 100,000 samples the fit uses a subset of about 100,000 of them, chosen by a hash of each
    row's values (so independent of sample order) and sorted; fit error, outliers and coverage use every
    sample. The fit itself is independent of the order of the samples, bit for bit.
    """
    if model != "auto" and (isinstance(model, bool) or model not in (4, 7, 10)):
        raise ValueError(f"model must be 4, 7 or 10 (or 'auto'), got {model!r}")
    units = unit(units)
    max_iterations, min_coverage, field_range = check_options(max_iterations, min_coverage, field_range, robust)
    raw = _arrays.as_real(mag, "mag", np.dtype(np.float64))  # masked or complex: TypeError
    if raw.ndim != 2 or raw.shape[1] != 3:
        raise ValueError(f"magnetometer readings must have shape (N, 3), got {raw.shape}")

    def fit_one(k: int) -> MagCalibration:
        m, dropped = clean(raw, k)
        offset, w, b, fit_error, coverage, outliers = fit(m, k, max_iterations, robust, units, field_range,
                                                          min_coverage)
        return MagCalibration(offset, w, b, fit_error, coverage, k, m.shape[0], dropped, outliers, units)

    log = LogEvidence(raw, accel=accel, gyro=gyro, rate_hz=rate_hz, gyro_units=gyro_units, accel_units=accel_units,
                      field_model=field_model, units=units, window_s=window_s)  # inputs checked before any fit
    if model == "auto":
        return _auto(fit_one, log.score)
    cal = fit_one(model)
    return dataclasses.replace(cal, evidence=log.score(cal))
