"""Fewer points for the page, keeping what the eye reads: extremes, gaps and angle wraps. NumPy only.

A time series of n rows is cut into at most ``buckets`` runs of ``ceil(n / buckets)`` consecutive rows;
each run keeps its smallest and its largest value and, where it holds one, its first NaN (an invalid
row, so a gap stays a gap). A line through the kept rows has the envelope of the full series.
"""

from __future__ import annotations

import numpy as np

from .._inspection_common import sample_index


def bucket_size(n: int, buckets: int) -> int:
    """Rows per run when ``n`` rows are cut into at most ``buckets`` runs (1: nothing is dropped)."""
    if buckets < 1:
        raise ValueError(f"buckets must be at least 1, got {buckets}")
    return max(1, -(-int(n) // int(buckets)))


def envelope_index(y: np.ndarray, buckets: int) -> np.ndarray:
    """Sorted row indices of ``y`` (n,) keeping each run's minimum, maximum and first NaN.

    Parameters
    ----------
    y : (n,) float array; NaN marks a gap (an invalid row).
    buckets : the most runs; with ``n <= buckets`` every row is kept.

    Returns
    -------
    (m,) int64 indices, increasing, m <= 3 * buckets (at most 3 per run, fewer where they coincide).
    """
    y = np.asarray(y, dtype=np.float64)
    n = y.shape[0]
    k = bucket_size(n, buckets)
    if k == 1:
        return np.arange(n, dtype=np.int64)
    runs = -(-n // k)
    padded = np.full(runs * k, np.nan)
    padded[:n] = y
    block = padded.reshape(runs, k)
    gap = np.isnan(block)
    lo = np.where(gap, np.inf, block).argmin(axis=1)
    hi = np.where(gap, -np.inf, block).argmax(axis=1)
    gap[-1, n - (runs - 1) * k:] = False  # the padding is no gap
    has_gap = gap.any(axis=1)
    first_gap = gap.argmax(axis=1)[has_gap]
    base = np.arange(runs) * k
    idx = np.concatenate([base + lo, base + hi, base[has_gap] + first_gap])
    return np.unique(idx[idx < n]).astype(np.int64)


def unwrapped(y: np.ndarray, period: float = 360.0) -> np.ndarray:
    """``y`` with the jumps of more than half a ``period`` between finite neighbours removed (NaN kept)."""
    y = np.asarray(y, dtype=np.float64)
    out = y.copy()
    ok = np.isfinite(y)
    if ok.sum() > 1:
        out[ok] = np.unwrap(y[ok], period=period)
    return out


def wrapped(y: np.ndarray, lo: float, period: float = 360.0) -> np.ndarray:
    """``y`` taken modulo ``period`` into ``[lo, lo + period)`` (NaN kept): e.g. 350 on [-180, 180) is -10."""
    return np.mod(np.asarray(y, dtype=np.float64) - lo, period) + lo


def circular_mean(y: np.ndarray) -> float | None:
    """The circular mean of angles ``y`` in degrees, in [0, 360) (None without a finite value)."""
    r = np.deg2rad(np.asarray(y, dtype=np.float64))
    r = r[np.isfinite(r)]
    if r.size == 0:
        return None
    mean = float(np.rad2deg(np.arctan2(np.sin(r).mean(), np.cos(r).mean())) % 360.0)
    return 0.0 if mean >= 360.0 else mean  # -1e-15 % 360 rounds to 360


def wrap_breaks(x: np.ndarray, y: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """A line of an angle on the axis ``[lo, hi]`` (one period), broken where the angle wraps.

    Between two consecutive finite points more than half a period apart, the angle crossed ``hi``
    (or ``lo``) on the short way round: the line is drawn on to the edge it left by, a gap (NaN)
    follows, and it resumes at the opposite edge, at the time the crossing is interpolated at.

    Parameters
    ----------
    x, y : (m,) float arrays, y in [lo, hi] or NaN.
    lo, hi : the axis' ends, ``hi - lo`` one period (e.g. 0 and 360 for a heading, -180 and 180).

    Returns
    -------
    (x, y) with three points inserted at each wrap: (t, edge), (t, NaN), (t, other edge).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    period = hi - lo
    with np.errstate(invalid="ignore"):
        d = np.diff(y)
        up = d < -period / 2  # e.g. 350 -> 10: crossed hi going up
        down = d > period / 2  # e.g. 10 -> 350: crossed lo going down
    cut = np.flatnonzero(up | down)
    if cut.size == 0:
        return x, y
    y0, y1, x0, x1 = y[cut], y[cut + 1], x[cut], x[cut + 1]
    going_up = up[cut]
    leave = np.where(going_up, hi, lo)
    enter = np.where(going_up, lo, hi)
    span = np.where(going_up, y1 + period - y0, y0 + period - y1)  # the short way round, > 0
    frac = np.where(going_up, hi - y0, y0 - lo) / span
    xc = x0 + frac * (x1 - x0)
    xs = np.insert(x, np.repeat(cut + 1, 3), np.stack([xc, xc, xc], axis=1).ravel())
    ys = np.insert(y, np.repeat(cut + 1, 3), np.stack([leave, np.full(cut.size, np.nan), enter], axis=1).ravel())
    return xs, ys


def even_index(n: int, count: int) -> np.ndarray:
    """At most ``count`` evenly spaced row indices of ``n`` rows, first and last included."""
    return sample_index(n, count)
