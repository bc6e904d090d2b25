"""Fewer points for the page, keeping what the eye reads: extremes and gaps. NumPy only.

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


def even_index(n: int, count: int) -> np.ndarray:
    """At most ``count`` evenly spaced row indices of ``n`` rows, first and last included."""
    return sample_index(n, count)
