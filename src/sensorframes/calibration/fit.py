"""Ellipsoid fitting internals of :mod:`sensorframes.calibration.magnetometer` (NumPy only).

Readings are first normalised (centred, unit RMS spread). An algebraic quadric fit (sphere: linear least
squares; ellipsoid: the smallest eigenvector of the design matrix's normal matrix, with a rotation-invariant
coefficient norm) gives a start, refined by Levenberg-Marquardt on the residual |W (x - V)| - B (det W = 1),
with Huber weights re-estimated at every iteration (IRLS).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _arrays
from .field_units import MAG_UNITS_UT
from .file_checks import MAX_SOFT_IRON_CONDITION

__all__ = [
    "COVERAGE_AZIMUTH_SECTORS",
    "COVERAGE_TILT_BANDS",
    "MAX_REFINE",
    "MAX_STANDARD_ERROR",
    "MIN_NORMAL_CONDITION",
    "MIN_SAMPLES_PER_PARAMETER",
    "OUTLIER_SIGMAS",
    "RECORD_HINT",
    "canonical_subset",
    "check_determined",
    "check_options",
    "check_physical",
    "clean",
    "field_directions_coverage",
    "fit",
    "initial_parameters",
    "not_determined",
    "refine",
    "unpack",
]

RECORD_HINT = (
    "record the magnetometer while turning the sensor slowly through all orientations "
    "(slow figure-eights, rolling and pitching through every heading), away from iron and magnets"
)

def check_options(max_iterations: Any, min_coverage: Any, field_range: Any, robust: Any) -> tuple[int, float, tuple]:
    """``calibrate_magnetometer``'s options checked by name before any fit (``max_iterations=0`` was answered
    with "the orientations do not determine ..."; ``min_coverage=-1`` or NaN was accepted): ``max_iterations``
    a whole number >= 1, ``min_coverage`` in [0, 1], ``field_range`` two finite numbers 0 < low < high (uT),
    ``robust`` a bool. ``TypeError`` for the wrong kind, ``ValueError`` outside the range."""
    if isinstance(max_iterations, (bool, np.bool_)) or not isinstance(max_iterations, (int, np.integer)):
        raise TypeError(f"max_iterations must be a whole number >= 1, got {_arrays.short(max_iterations)}")
    if max_iterations < 1:
        raise ValueError(f"max_iterations must be a whole number >= 1 (iterations of the fit), got {max_iterations}")
    coverage = _arrays.real_number(min_coverage, "min_coverage", low=0.0, high=1.0,
                                   unit="(the share of direction cells visited)")
    if isinstance(field_range, (str, bytes)) or np.ndim(field_range) != 1 or np.size(field_range) != 2:
        raise TypeError(f"field_range must be two numbers (low, high) in uT, got {_arrays.short(field_range)}")
    low = _arrays.real_number(field_range[0], "field_range[0]", low=0.0, low_open=True, unit="uT")
    high = _arrays.real_number(field_range[1], "field_range[1]", low=low, low_open=True, unit="uT")
    if not isinstance(robust, (bool, np.bool_)):
        raise TypeError(f"robust must be True or False, got {_arrays.short(robust)}")
    return int(max_iterations), coverage, (low, high)


_HUBER_K = 1.345  # Huber tuning constant (95% efficiency for Gaussian noise)
_SQRT2 = np.sqrt(2.0)
# Determinability: the normal matrix (scaled to unit diagonal) must have reciprocal condition >= 1e-3, and
# every parameter a standard error <= MAX_STANDARD_ERROR[model] (normalised units: the samples' RMS spread
# is 1). Synthetic caps: a full sphere gives ~0.4 (model 10), a hemisphere ~3e-3, a 60-degree cap (25% of
# directions) ~5e-5. The sphere (model 4) may have 3%: with 1% it refused 26 distorted sensors of the
# coverage benchmark that 3% calibrates with no log ending worse than raw (docs/calibration.md).
MIN_NORMAL_CONDITION = 1e-6
MAX_STANDARD_ERROR = {10: 0.01, 7: 0.01, 4: 0.03}
MIN_SAMPLES_PER_PARAMETER = 10  # at least 10 * model finite samples
COVERAGE_TILT_BANDS = 12  # equal-area bands in cos(tilt) (the z component of the unit field direction)
COVERAGE_AZIMUTH_SECTORS = 24  # 15-degree azimuth sectors: 288 equal-area cells
OUTLIER_SIGMAS = 5.0  # |residual| beyond this many robust sigmas: counted as a disturbance
MAX_REFINE = 100_000  # the fit uses a hash-chosen subset of about this many samples


def _design(x: np.ndarray, model: int) -> np.ndarray:
    """Columns of the algebraic quadric x'Ax + g'x + h = 0; cross terms scaled by sqrt(2) so that the
    coefficient norm is the Frobenius norm of A (a rotation-invariant normalisation)."""
    one = np.ones((x.shape[0], 1))
    if model == 7:
        quad = x * x
    else:
        xy, xz, yz = (x[:, [0]] * x[:, [1]], x[:, [0]] * x[:, [2]], x[:, [1]] * x[:, [2]])
        quad = np.hstack([x * x, _SQRT2 * xy, _SQRT2 * xz, _SQRT2 * yz])
    return np.hstack([quad, x, one])


def _quadric_matrix(q: np.ndarray, model: int) -> np.ndarray:
    if model == 7:
        return np.diag(q[:3])
    a = np.diag(q[:3])
    a[0, 1] = a[1, 0] = q[3] / _SQRT2
    a[0, 2] = a[2, 0] = q[4] / _SQRT2
    a[1, 2] = a[2, 1] = q[5] / _SQRT2
    return a


def _sphere_fit(x: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Linear least squares |x|^2 = 2 x.c + k: centre c, radius^2 = k + |c|^2."""
    a = np.hstack([2.0 * x, np.ones((x.shape[0], 1))])
    y = (x * x).sum(axis=1)
    if weights is not None:
        sw = np.sqrt(weights)
        a, y = a * sw[:, None], y * sw
    sol, _, rank, _ = np.linalg.lstsq(a, y, rcond=None)
    if rank < 4:
        raise ValueError(f"the samples do not determine a sphere (they lie on a line or a plane); {RECORD_HINT}")
    centre = sol[:3]
    r2 = sol[3] + centre @ centre
    if not r2 > 0:
        raise ValueError(f"the sphere fit failed (negative radius squared); {RECORD_HINT}")
    return centre, np.eye(3) / r2


def _algebraic_fit(x: np.ndarray, model: int, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Centre V and matrix M with (x - V)' M (x - V) = 1 from the smallest eigenvector of D'D."""
    if model == 4:
        return _sphere_fit(x, weights)
    d = _design(x, model)
    if weights is not None:
        d = d * np.sqrt(weights)[:, None]
    evals, evecs = np.linalg.eigh(d.T @ d)
    # A second near-zero eigenvalue: a family of quadrics fits equally well (e.g. a ring of directions).
    if evals[1] <= 1e-10 * evals[-1]:
        raise ValueError(f"the samples do not determine an ellipsoid (degenerate fit); {RECORD_HINT}")
    p = evecs[:, 0]
    nq = {7: 3, 10: 6}[model]
    a, g, h = _quadric_matrix(p[:nq], model), p[nq : nq + 3], p[nq + 3]
    try:
        centre = -0.5 * np.linalg.solve(a, g)
    except np.linalg.LinAlgError:
        raise ValueError(f"the fitted surface is not an ellipsoid (singular quadric); {RECORD_HINT}") from None
    k = centre @ a @ centre - h
    m = a / k
    if not np.all(np.linalg.eigvalsh(m) > 0):
        raise ValueError(
            "the fitted surface is not an ellipsoid (the quadric is not positive definite): the readings "
            f"are too disturbed or cover too few orientations; {RECORD_HINT}"
        )
    return centre, m


def _sym_sqrt(m: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(m)
    return (v * np.sqrt(w)) @ v.T


def _pack(centre: np.ndarray, wp: np.ndarray, model: int) -> np.ndarray:
    if model == 4:
        return np.concatenate([centre, [np.cbrt(np.linalg.det(wp))]])
    if model == 7:
        return np.concatenate([centre, np.diag(wp)])
    return np.concatenate([centre, np.diag(wp), [wp[0, 1], wp[0, 2], wp[1, 2]]])


def unpack(theta: np.ndarray, model: int) -> tuple[np.ndarray, np.ndarray]:
    centre = theta[:3]
    if model == 4:
        return centre, np.eye(3) * theta[3]
    if model == 7:
        return centre, np.diag(theta[3:6])
    wp = np.diag(theta[3:6])
    wp[0, 1] = wp[1, 0] = theta[6]
    wp[0, 2] = wp[2, 0] = theta[7]
    wp[1, 2] = wp[2, 1] = theta[8]
    return centre, wp


def _residual_jacobian(x: np.ndarray, theta: np.ndarray, model: int) -> tuple[np.ndarray, np.ndarray]:
    """r = B (|W'(x - V)| - 1) with B = det(W')^(-1/3), and dr/dtheta for the packed parameters.

    With W = B W' (det W = 1) this is |W (x - V)| - B: a distance in calibrated units. (The relative
    residual |W'(x - V)| - 1 alone would favour ever larger ellipsoids on partial coverage.)
    """
    centre, wp = unpack(theta, model)
    det = np.linalg.det(wp)
    if not det > 0:
        return np.full(x.shape[0], np.nan), np.full((x.shape[0], theta.size), np.nan)
    b = det ** (-1.0 / 3.0)
    inv = np.linalg.inv(wp)
    y = x - centre
    z = y @ wp  # W' symmetric: rows are W' y
    n = np.linalg.norm(z, axis=1)
    e = z / n[:, None]
    cols = [-(e @ wp)]
    if model == 4:
        cols.append((e * y).sum(axis=1, keepdims=True))
        dlogdet = [3.0 / wp[0, 0]]
    else:
        cols.append(e * y)
        dlogdet = list(np.diag(inv))
    if model == 10:
        pairs = ((0, 1), (0, 2), (1, 2))
        cols.append(np.stack([e[:, j] * y[:, k] + e[:, k] * y[:, j] for j, k in pairs], axis=1))
        dlogdet += [2.0 * inv[j, k] for j, k in pairs]
    rel = n - 1.0
    jac = b * np.hstack(cols)
    jac[:, 3:] -= (b / 3.0) * rel[:, None] * np.asarray(dlogdet)[None, :]
    return b * rel, jac


def _robust_weights(r: np.ndarray, robust: bool) -> tuple[np.ndarray, float]:
    sigma = max(1.4826 * float(np.median(np.abs(r))), 1e-12)
    if not robust:
        return np.ones_like(r), sigma
    c = _HUBER_K * sigma
    a = np.abs(r)
    return np.where(a <= c, 1.0, c / np.maximum(a, c)), sigma


def not_determined(model: int, why: str) -> ValueError:
    return ValueError(
        f"the orientations do not determine the {model}-parameter calibration ({why}): too little of the "
        f"sphere of directions was covered (e.g. rotation about one axis only, or a small patch of tilts); "
        f"use a smaller model (4 or 7) or {RECORD_HINT}"
    )


def refine(x: np.ndarray, theta: np.ndarray, model: int, max_iterations: int, robust: bool) -> tuple:
    """Levenberg-Marquardt with iteratively reweighted (Huber) least squares on r = |W'(x - V)| - 1."""
    r, jac = _residual_jacobian(x, theta, model)
    lam = 1e-3
    for _ in range(max_iterations):
        w, sigma = _robust_weights(r, robust)
        jw = jac * w[:, None]
        hess, grad = jw.T @ jac, jw.T @ r
        cost = float(w @ (r * r))
        while True:  # damping grows until the weighted cost does not grow
            step = np.linalg.solve(hess + lam * np.diag(np.diag(hess)), -grad)
            r_new, jac_new = _residual_jacobian(x, theta + step, model)
            if np.all(np.isfinite(r_new)) and float(w @ (r_new * r_new)) <= cost * (1 + 1e-12):
                lam = max(lam * 0.1, 1e-15)
                break
            lam *= 10.0
            if lam > 1e10:
                raise not_determined(model, "the refinement found no descent direction")
        theta, r, jac = theta + step, r_new, jac_new
        centre, wp = unpack(theta, model)
        # the data have unit RMS spread: a centre 10 spreads away means an ellipsoid fitted to a small cap
        ev = np.linalg.eigvalsh(wp)
        if np.linalg.norm(centre) > 10.0 or ev[0] < 1e-2 or ev[-1] / ev[0] > 100.0:
            raise not_determined(model, "the fit runs away towards a degenerate ellipsoid")
        if np.max(np.abs(step)) < 1e-12:
            w, sigma = _robust_weights(r, robust)
            jw = jac * w[:, None]
            return theta, jw.T @ jac, sigma, w
    raise not_determined(
        model, f"no convergence in {max_iterations} iterations; strong disturbances can also cause this"
    )


def check_determined(hess: np.ndarray, sigma: float, weights: np.ndarray, model: int) -> None:
    """Refuse when the normal matrix is ill-conditioned: some parameter is not determined by the data."""
    d = 1.0 / np.sqrt(np.diag(hess))
    evals = np.linalg.eigvalsh(hess * d[:, None] * d[None, :])
    if evals[0] <= MIN_NORMAL_CONDITION * evals[-1]:
        raise not_determined(
            model,
            f"ill-conditioned normal equations: reciprocal condition {evals[0] / evals[-1]:.1e} "
            f"< {MIN_NORMAL_CONDITION:g}",
        )
    # standard errors of the parameters (normalised units: the data's RMS spread is 1)
    cov = np.linalg.inv(hess) * sigma**2 * weights.sum() / max(weights.size - hess.shape[0], 1)
    se = float(np.sqrt(np.max(np.diag(cov))))
    if se > MAX_STANDARD_ERROR[model]:
        raise not_determined(
            model,
            f"a parameter's standard error is {se:.1%} of the readings' spread (at most "
            f"{MAX_STANDARD_ERROR[model]:.0%}), from too few samples, too few orientations, or readings the "
            "model does not fit (disturbances; a larger model?)",
        )


def _trim_weights(x: np.ndarray, centre: np.ndarray, m: np.ndarray) -> np.ndarray:
    r = np.linalg.norm((x - centre) @ _sym_sqrt(m), axis=1) - 1.0
    sigma = max(1.4826 * float(np.median(np.abs(r))), 1e-12)
    return (np.abs(r) <= 3.0 * sigma).astype(np.float64)


def initial_parameters(x: np.ndarray, model: int, robust: bool) -> np.ndarray:
    """Starting point: a sphere fit, then the model's algebraic fit; with ``robust``, each refitted on the
    samples within 3 robust sigmas of the previous fit, so that disturbances do not set the starting point."""
    weights = None
    for stage in (4, model) if model != 4 else (4,):
        centre, m = _algebraic_fit(x, stage, weights)
        for _ in range(3 if robust else 0):
            weights = _trim_weights(x, centre, m)
            centre, m = _algebraic_fit(x, stage, weights)
    return _pack(centre, _sym_sqrt(m), model)


def canonical_subset(m: np.ndarray, max_rows: int) -> np.ndarray:
    """At most about ``max_rows`` samples, chosen and ordered independently of the input order.

    Rows are chosen by a hash of their bits (not their position) and sorted lexicographically, so that the
    fit is the same, bit for bit, for any permutation of the samples.
    """
    k = -(-m.shape[0] // max_rows)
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


def check_physical(w: np.ndarray, b: float, scale: float, field_range: tuple[float, float], units: str) -> None:
    """Refuse a fit that is no ellipsoid, an implausible soft iron, or a field outside ``field_range`` (uT)."""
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
    v = _arrays.as_real(vectors, "vectors", np.dtype(np.float64)).reshape(-1, 3)
    n = np.linalg.norm(v, axis=1)
    v = v[n > 0] / n[n > 0, None]
    band = np.minimum(((v[:, 2] + 1.0) * 0.5 * COVERAGE_TILT_BANDS).astype(np.int64), COVERAGE_TILT_BANDS - 1)
    az = np.arctan2(v[:, 1], v[:, 0]) % (2 * np.pi)
    sector = np.minimum((az / (2 * np.pi) * COVERAGE_AZIMUTH_SECTORS).astype(np.int64), COVERAGE_AZIMUTH_SECTORS - 1)
    ncells = COVERAGE_TILT_BANDS * COVERAGE_AZIMUTH_SECTORS
    visited = np.bincount(band * COVERAGE_AZIMUTH_SECTORS + sector, minlength=ncells) > 0
    return int(visited.sum()) / ncells


def clean(mag: Any, model: int) -> tuple[np.ndarray, int]:
    m = _arrays.as_real(mag, "mag", np.dtype(np.float64))  # masked or complex: TypeError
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


def fit(m: np.ndarray, model: int, max_iterations: int, robust: bool, units: str,
        field_range: tuple[float, float], min_coverage: float) -> tuple:
    """One model fitted on the finite readings ``m`` (see ``calibrate_magnetometer``): (offset, soft iron,
    field, fit error in percent, coverage, outliers)."""
    # normalise: centred, unit RMS radius, so the algebraic fit is well conditioned at any units
    sub = canonical_subset(m, MAX_REFINE)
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
    check_physical(w, b, MAG_UNITS_UT[units], field_range, units)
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
    return offset, w, b, fit_error, coverage, int(outlier.sum())
