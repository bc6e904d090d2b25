"""Fewer points for the page, keeping what the eye reads: extremes and gaps. NumPy only.

A time series of n rows is cut into at most ``buckets`` runs of ``ceil(n / buckets)`` consecutive rows;
each run keeps its smallest and its largest value and, where it holds one, its first NaN (an invalid
row, so a gap stays a gap). A line through the kept rows has the envelope of the full series.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..inspection.common import sample_index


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


KEEP_RUNS = 4096
"""The most runs :class:`RowKeeper` cuts a log longer than :data:`WHOLE_ROWS` into while it is read."""
WHOLE_ROWS = 20_000
"""A log of up to this many rows is kept and drawn whole: decimated only above it."""
MAX_PARTS = 64
"""Chunks :class:`RowKeeper` holds apart before it picks again from them (a run cut by a chunk's end is
picked from twice until then)."""


def first_per_group(hit: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Positions of the first True of ``hit`` in each run of equal ``group`` values (``group`` sorted)."""
    where = np.flatnonzero(hit)
    if where.size == 0:
        return where
    g = group[where]
    return where[np.r_[True, g[1:] != g[:-1]]]


def run_picks(index: np.ndarray, series: Sequence[np.ndarray], gap: np.ndarray, run: int) -> np.ndarray:
    """The rows to keep of rows ``index`` (global row numbers, increasing) cut into runs of ``run`` rows.

    Each run (``index // run``) keeps its first row, its first ``gap`` row (an invalid row) and, for each
    (m,) float array of ``series``, the rows of its smallest and largest value (NaN ignored). Returns a
    (m,) bool mask, at most ``2 + 2 * len(series)`` rows per run. Picking again from kept rows with a
    longer run keeps what picking from every row would: the extremes of a run are among the extremes of
    its parts.
    """
    group = np.asarray(index, dtype=np.int64) // int(run)
    m = group.shape[0]
    keep = np.zeros(m, dtype=bool)
    if m == 0:
        return keep
    new = np.r_[True, group[1:] != group[:-1]]
    starts = np.flatnonzero(new)
    member = np.cumsum(new) - 1
    keep[starts] = True
    keep[first_per_group(np.asarray(gap, dtype=bool), group)] = True
    for y in series:
        y = np.asarray(y, dtype=np.float64)
        for fill, reduce in ((np.inf, np.minimum), (-np.inf, np.maximum)):
            v = np.where(np.isnan(y), fill, y)
            keep[first_per_group(v == reduce.reduceat(v, starts)[member], group)] = True
    return keep


class RowKeeper:
    """Rows of a log read chunk by chunk, kept bounded: at most ``runs`` runs of equal length.

    The run length starts at one row (everything kept) and, once more than ``whole`` rows were seen,
    doubles whenever they would make more than ``runs`` runs; each run then keeps what :func:`run_picks`
    keeps (its first row, first invalid row and the extremes of each ``tracked`` series). So memory holds at most about
    ``runs * (2 + 2 * len(tracked))`` rows plus one chunk, whatever the log's length, and a line drawn
    through the kept rows has the envelope and the gaps of the whole log.

    Parameters
    ----------
    tracked : names of the (n,) float columns whose extremes each run keeps.
    gap : the name of the (n,) bool column that is False on an invalid row.
    runs : the most runs (at least 1).
    whole : the rows kept whole (every row) before the log is cut into runs.
    """

    def __init__(self, tracked: Sequence[str], gap: str = "valid", runs: int = KEEP_RUNS,
                 whole: int = 0) -> None:
        if runs < 1:
            raise ValueError(f"runs must be at least 1, got {runs}")
        self.tracked, self.gap, self.runs, self.whole = tuple(tracked), gap, int(runs), int(whole)
        self.run = 1
        self.seen = 0
        self._picked_at = 1  # the run length every kept row was picked with
        self._index: list[np.ndarray] = []
        self._parts: dict[str, list[np.ndarray]] = {}

    def _pick(self, index: np.ndarray, rows: Mapping[str, np.ndarray]) -> np.ndarray:
        series = [rows[name] for name in self.tracked if name in rows]
        return run_picks(index, series, ~np.asarray(rows[self.gap], dtype=bool), self.run)

    def add(self, rows: Mapping[str, np.ndarray]) -> None:
        """The next rows of the log: name -> array whose first axis is the rows (every name, every time)."""
        n = len(rows[self.gap])
        index = np.arange(self.seen, self.seen + n, dtype=np.int64)
        self.seen += n
        while self.seen > self.whole and -(-self.seen // self.run) > self.runs:
            self.run *= 2
        keep = self._pick(index, rows)
        self._index.append(index[keep])
        for name, values in rows.items():
            self._parts.setdefault(name, []).append(np.asarray(values)[keep])
        if self.run != self._picked_at or len(self._index) > MAX_PARTS:
            self._compact()

    def _compact(self) -> None:
        kept = self.kept()
        keep = self._pick(kept["index"], kept)
        self._index = [kept.pop("index")[keep]]
        self._parts = {name: [values[keep]] for name, values in kept.items()}
        self._picked_at = self.run

    def kept(self) -> dict[str, np.ndarray]:
        """The kept rows: every column by name, and ``"index"``, their row numbers in the log (increasing)."""
        out = {name: np.concatenate(parts) for name, parts in self._parts.items()}
        out["index"] = np.concatenate(self._index) if self._index else np.zeros(0, dtype=np.int64)
        return out
