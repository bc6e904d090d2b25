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

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._magfit import (
    MAX_STANDARD_ERROR,
    MIN_NORMAL_CONDITION,
    RECORD_HINT,
    check_determined,
    initial_parameters,
    not_determined,
    refine,
    unpack,
)

__all__ = [
    "COVERAGE_AZIMUTH_SECTORS",
    "COVERAGE_TILT_BANDS",
    "MAX_SOFT_IRON_CONDITION",
    "MAX_STANDARD_ERROR",
    "MIN_NORMAL_CONDITION",
    "MIN_SAMPLES_PER_PARAMETER",
    "UNIT_SCALES_UT",
    "MagCalibration",
    "calibrate_magnetometer",
    "field_directions_coverage",
]

UNIT_SCALES_UT = {"uT": 1.0, "nT": 1e-3, "mG": 0.1, "G": 100.0}  # one input unit in microtesla
MIN_SAMPLES_PER_PARAMETER = 10  # at least 10 * model finite samples
MAX_SOFT_IRON_CONDITION = 10.0  # eigenvalue ratio of W beyond which soft iron is implausible
COVERAGE_TILT_BANDS = 12  # equal-area bands in cos(tilt) (the z component of the unit field direction)
COVERAGE_AZIMUTH_SECTORS = 24  # 15-degree azimuth sectors: 288 equal-area cells
OUTLIER_SIGMAS = 5.0  # |residual| beyond this many robust sigmas: counted as a disturbance
_MAX_REFINE = 100_000  # the fit uses a hash-chosen subset of about this many samples


def _readonly(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class MagCalibration:
    """A magnetometer calibration: ``calibrated = soft_iron @ (m - offset)``, ``|calibrated| ~= field``.

    Attributes
    ----------
    offset : numpy.ndarray, (3,)
        Hard-iron offset V, input units.
    soft_iron : numpy.ndarray, (3, 3)
        Symmetric positive definite correction W, det(W) = 1; identity for model 4, diagonal for model 7.
    field : float
        Fitted field strength B, input units.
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
        Units of the input ("uT", "nT", "mG" or "G").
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

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _readonly(self.offset).reshape(3))
        object.__setattr__(self, "soft_iron", _readonly(self.soft_iron).reshape(3, 3))
        object.__setattr__(self, "field", float(self.field))
        object.__setattr__(self, "fit_error", float(self.fit_error))
        object.__setattr__(self, "coverage", float(self.coverage))
        for name in ("model", "samples", "dropped", "outliers"):
            object.__setattr__(self, name, int(getattr(self, name)))

    def apply(self, mag: Any) -> np.ndarray:
        """Calibrated readings ``W @ (m - V)`` for readings of any shape (..., 3), input units; a new array.

        Parameters
        ----------
        mag : array_like, shape (..., 3)
            Raw readings of the calibrated sensor, in its own axes and in :attr:`units`.

        Returns
        -------
        numpy.ndarray, shape (..., 3)
            ``soft_iron @ (m - offset)``, float64, same axes and units; ``|result| ~= field``.

        Raises
        ------
        ValueError
            ``mag`` is not of shape (..., 3).
        """
        m = np.asarray(mag, dtype=np.float64)
        if m.shape[-1:] != (3,):
            raise ValueError(f"magnetometer readings must have shape (..., 3), got {m.shape}")
        d = m - self.offset
        w = self.soft_iron
        out = np.empty(d.shape, dtype=np.float64)
        for i in range(3):  # elementwise, in a fixed order: a BLAS product's rounding depends on the block
            out[..., i] = (w[i, 0] * d[..., 0] + w[i, 1] * d[..., 1]) + w[i, 2] * d[..., 2]
        return out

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
            (0..1), ``model``, ``samples``, ``dropped``, ``outliers``, ``units``.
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
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> MagCalibration:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            As :meth:`to_dict` writes it; keys that are not attributes are ignored, and missing
            ``dropped``, ``outliers``, ``units`` take their defaults (0, 0, ``"uT"``).

        Returns
        -------
        MagCalibration

        Raises
        ------
        TypeError
            A required key (``offset``, ``soft_iron``, ``field``, ``fit_error``, ``coverage``,
            ``model``, ``samples``) is missing.
        """
        return cls(**{k: d[k] for k in cls.__dataclass_fields__ if k in d})


def field_directions_coverage(vectors: Any) -> float:
    """Share (0..1) of the 288 equal-area direction cells visited by the directions of ``vectors`` (N, 3).

    Cells: 12 bands of equal width in the unit vector's z component (equal area on the sphere) times
    24 azimuth sectors of 15 degrees.

    Parameters
    ----------
    vectors : array_like, (N, 3)
        Field vectors in any axes and units (only their directions count); zero rows are skipped.

    Returns
    -------
    float
        Visited cells / 288, in [0, 1].
    """
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    n = np.linalg.norm(v, axis=1)
    v = v[n > 0] / n[n > 0, None]
    band = np.minimum(((v[:, 2] + 1.0) * 0.5 * COVERAGE_TILT_BANDS).astype(np.int64), COVERAGE_TILT_BANDS - 1)
    az = np.arctan2(v[:, 1], v[:, 0]) % (2 * np.pi)
    sector = np.minimum((az / (2 * np.pi) * COVERAGE_AZIMUTH_SECTORS).astype(np.int64), COVERAGE_AZIMUTH_SECTORS - 1)
    ncells = COVERAGE_TILT_BANDS * COVERAGE_AZIMUTH_SECTORS
    visited = np.bincount(band * COVERAGE_AZIMUTH_SECTORS + sector, minlength=ncells) > 0
    return int(visited.sum()) / ncells


def _clean(mag: Any, model: int) -> tuple[np.ndarray, int]:
    m = np.asarray(mag, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] != 3:
        raise ValueError(f"magnetometer readings must have shape (N, 3), got {m.shape}")
    finite = np.all(np.isfinite(m), axis=1)
    m = m[finite]
    need = MIN_SAMPLES_PER_PARAMETER * model
    if m.shape[0] < need:
        raise ValueError(
            f"too few samples for the {model}-parameter calibration: {m.shape[0]} finite "
            f"({int((~finite).sum())} non-finite rows dropped), need at least {need}; {RECORD_HINT}"
        )
    return m, int((~finite).sum())


def _canonical_subset(m: np.ndarray) -> np.ndarray:
    """At most about _MAX_REFINE samples, chosen and ordered independently of the input order.

    Rows are chosen by a hash of their bits (not their position) and sorted lexicographically, so that the
    fit is the same, bit for bit, for any permutation of the samples.
    """
    k = -(-m.shape[0] // _MAX_REFINE)
    if k > 1:
        bits = np.ascontiguousarray(m).view(np.uint64)
        h = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
        h ^= bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
        h ^= bits[:, 2] * np.uint64(0x165667B19E3779F9)
        h ^= h >> np.uint64(31)
        h *= np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(29)
        m = m[h % np.uint64(k) == 0]
    return m[np.lexsort((m[:, 2], m[:, 1], m[:, 0]))]


def _check_physical(w: np.ndarray, b: float, scale: float, field_range: tuple[float, float], units: str) -> None:
    evals = np.linalg.eigvalsh(w)
    if not np.all(evals > 0):
        raise ValueError(f"the fitted soft iron is not positive definite (not an ellipsoid); {RECORD_HINT}")
    if evals[-1] / evals[0] > MAX_SOFT_IRON_CONDITION:
        raise ValueError(
            f"implausible soft iron: condition number {evals[-1] / evals[0]:.1f} > {MAX_SOFT_IRON_CONDITION:g} "
            f"(the readings are not an ellipsoid of a sensor near soft iron); check the data, or {RECORD_HINT}"
        )
    b_ut = b * scale
    if not field_range[0] <= b_ut <= field_range[1]:
        raise ValueError(
            f"fitted field strength {b:.6g} {units} = {b_ut:.4g} uT is outside the plausible geomagnetic range "
            f"{field_range[0]:g}..{field_range[1]:g} uT: wrong units (pass units=...) or a disturbed recording"
        )


def calibrate_magnetometer(
    mag: Any,
    model: int = 10,
    *,
    max_iterations: int = 100,
    robust: bool = True,
    units: str = "uT",
    field_range: tuple[float, float] = (10.0, 100.0),
    min_coverage: float = 0.0,
) -> MagCalibration:
    """Fit hard iron, soft iron and field strength to magnetometer readings taken in many orientations.

    Parameters
    ----------
    mag : array_like, (N, 3)
        Raw magnetometer readings in sensor axes (any axis convention: the calibration is per sensor).
        Non-finite rows are dropped and counted; at least ``10 * model`` finite rows are needed.
    model : {4, 7, 10}
        4: hard iron and field (sphere fit); 7: plus diagonal soft iron (axis-aligned ellipsoid);
        10: plus full symmetric soft iron (general ellipsoid).
    max_iterations : int
        Levenberg-Marquardt/IRLS iterations before giving up (ValueError).
    robust : bool
        Huber-weighted refinement (True) so that disturbed samples are down-weighted; False: plain least squares.
    units : {"uT", "nT", "mG", "G"}
        Units of ``mag``; results are in the same units. Used only for the field-strength check.
    field_range : (float, float)
        Plausible field strength in uT (default 10..100: the geomagnetic field is 22..67 uT at the surface).
    min_coverage : float
        Refuse if the share of direction cells visited (see :func:`field_directions_coverage`) is lower.

    Returns
    -------
    MagCalibration

    Raises
    ------
    ValueError
        Too few finite samples; orientations that do not determine the model (a ring or a small patch of
        directions); a fit that is not an ellipsoid; soft iron with condition number > 10; a field outside
        ``field_range``; coverage below ``min_coverage``; no convergence.

    Notes
    -----
    With more than 100,000 samples the fit uses a subset of about 100,000 of them, chosen by a hash of each
    row's values (so independent of sample order) and sorted; fit error, outliers and coverage use every
    sample. The fit itself is independent of the order of the samples, bit for bit.
    """
    if model not in (4, 7, 10):
        raise ValueError(f"model must be 4, 7 or 10, got {model!r}")
    if units not in UNIT_SCALES_UT:
        raise ValueError(f"units must be one of {sorted(UNIT_SCALES_UT)}, got {units!r}")
    m, dropped = _clean(mag, model)
    # normalise: centred, unit RMS radius, so the algebraic fit is well conditioned at any units
    sub = _canonical_subset(m)
    c0 = sub.mean(axis=0)
    s = float(np.sqrt(np.mean(np.sum((sub - c0) ** 2, axis=1))))
    if not s > 0:
        raise ValueError(f"all readings are identical: the sensor was not turned; {RECORD_HINT}")
    sub = (sub - c0) / s
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(np.cov(sub.T)), 0.0))
    if spread[0] < 0.05 * spread[-1]:
        raise not_determined(
            model,
            f"the readings lie close to a plane (thickness {spread[0] / spread[-1]:.1%} "
            "of their extent): a ring of directions, as from rotation about one axis only",
        )
    theta = initial_parameters(sub, model, robust)
    theta, hess, sigma, weights = refine(sub, theta, model, max_iterations, robust)
    check_determined(hess, sigma, weights, model)
    centre, wp = unpack(theta, model)
    offset = c0 + s * centre
    w_raw = wp / s  # |w_raw (m - offset)| = 1 on the ellipsoid
    b = float(np.linalg.det(w_raw)) ** (-1.0 / 3.0) if np.linalg.det(w_raw) > 0 else float("nan")
    w = np.eye(3) if model == 4 else b * w_raw  # model 4: exactly the identity (no rounding)
    _check_physical(w, b, UNIT_SCALES_UT[units], field_range, units)
    cal = (m - offset) @ w.T
    n = np.linalg.norm(cal, axis=1)
    outlier = np.abs(n - b) > OUTLIER_SIGMAS * sigma * s  # sigma is in normalised units
    inl = n[~outlier]
    fit_error = 100.0 * np.sqrt(np.mean((inl * inl - b * b) ** 2)) / (2.0 * b * b)
    coverage = field_directions_coverage(cal[~outlier])
    if coverage < min_coverage:
        raise ValueError(
            f"coverage {coverage:.0%} of directions is below min_coverage {min_coverage:.0%}; {RECORD_HINT}"
        )
    return MagCalibration(offset, w, b, fit_error, coverage, model, m.shape[0], dropped, int(outlier.sum()), units)
