"""An ``orient`` output read for drawing, in bounded memory: streamed in chunks, decimated as it is read.

A plot cannot show more than a few thousand points across; a log of millions of rows would cost
gigabytes held whole (416 MB at 1M rows, 1.47 GB at 5M, issue 22). :func:`load_orientation` reads
the file chunk by chunk; a file of at most :data:`WHOLE_ROWS` rows is kept whole. Past that it
keeps, for each run of ``k`` consecutive rows, the rows holding every drawn column's smallest and
largest value and its first gap (NaN), the time's extremes and the run's first row. ``k`` starts
at 1 and doubles whenever more than :data:`DRAWN_RUNS` runs would be kept; what doubling keeps is
exactly what choosing ``2k`` on the whole file would keep (a run's extremes are among its two
halves' extremes), so the result does not depend on the chunking: ``k`` is the smallest power of
two that cuts the file into at most :data:`DRAWN_RUNS` runs. A line through the kept rows has the
envelope of the full series. Headings are compared on their unwrapped value (a turn through north is no extreme).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from ..errors import DataError
from ..inspection.timing import infer_time
from ..readers.layouts import time_column, time_unit
from ..readers.read import Reader
from ..report.decimate import first_per_group, run_picks
from ..units import TIME

PLOT_COLUMNS = ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "true_heading")
"""The columns of an ``orient`` output that :func:`~sensorframes.cli.plots.plot_orientation` draws (degrees)."""
ORIENTATION_COLUMNS = ("roll", "pitch", "yaw", "compass", "inclination")
"""A file with none of these is not an orientation file."""
HEADINGS = ("compass", "true_heading", "yaw")
"""The heading panel's columns, in drawing order (yaw only where it differs from compass, as in Windows 8)."""
PLOT_LIMIT = 1e12
"""Angles (degrees) beyond this magnitude are drawn as gaps: no axis can span them."""
WHOLE_ROWS = 20_000
"""A file of at most this many rows is drawn whole."""
DRAWN_RUNS = 2000
"""The most runs of rows a plot keeps (each at most a few rows): twice a 9-inch figure's 900 pixels at 100 dpi."""
TIME_SAMPLE_ROWS = 200_000
"""The first time stamps the time's unit and base are told from (as a run's sample, :mod:`sensorframes.log.settle`)."""


@dataclasses.dataclass
class OrientationFile:
    """What :func:`load_orientation` read from an ``orient`` output (the kept rows when decimated).

    Attributes
    ----------
    names : every column name of the file, in order.
    time : (m,) float64: seconds since the first time stamp (NaN where the time is not finite), or the
        column's own values less its first where its unit is unknown, or the row index without a
        time column.
    time_column : the time column's name, or None.
    time_unit : "s", "ms", "us" or "ns" (None: unknown or no time column); ``time_unit_from`` says
        how it was known: "column name" (``Time (s)``, ``time_ns``) or "data" (``inspection.timing.infer_time``).
    time_base : "epoch", "since start" or "offset" (e.g. since boot), as ``infer_time`` tells it, or None.
    start_epoch_s : the first time stamp as Unix seconds when the base is the epoch, else None.
    columns : (m,) float arrays (degrees) of the present :data:`PLOT_COLUMNS`, NaN on invalid rows.
    valid : (m,) bool (all true when the file has no ``valid`` column).
    rows : the file's rows (m == rows unless decimated).
    invalid : the file's rows flagged invalid.
    run : rows per run of the decimation (1: every row kept).
    yaw_is_compass : yaw equals compass on every row (NED, Android: one heading line).
    """

    names: list[str]
    time: np.ndarray
    time_column: str | None
    time_unit: str | None
    time_unit_from: str | None
    time_base: str | None
    start_epoch_s: float | None
    columns: dict[str, np.ndarray]
    valid: np.ndarray
    rows: int = 0
    invalid: int = 0
    run: int = 1
    yaw_is_compass: bool = False


def _drawable(v: np.ndarray) -> np.ndarray:
    """Finite and within :data:`PLOT_LIMIT` (an infinite or absurd value is a gap, like an invalid row)."""
    with np.errstate(invalid="ignore"):
        return np.abs(v) <= PLOT_LIMIT


def _envelope(row: np.ndarray, keys: list[np.ndarray], k: int) -> np.ndarray:
    """Sorted positions keeping, per run ``row // k``, its first row and each key's minimum, maximum
    (:func:`~sensorframes.report.decimate.run_picks`, the report's rule) and first NaN (each line's own gaps)."""
    keep = run_picks(row, keys, np.zeros(row.shape, dtype=bool), k)
    group = row // k
    for key in keys:
        keep[first_per_group(np.isnan(key), group)] = True
    return np.flatnonzero(keep)


class _Kept:
    """The rows kept so far: their index, every column, the keys they were chosen on."""

    def __init__(self, columns: list[str]):
        self.k = 1
        self.data: dict[str, np.ndarray] = {}
        self.key_names: list[str] = []

    def add(self, chunk: dict[str, np.ndarray], keys: list[str]) -> None:
        self.key_names = keys
        self.data = chunk if not self.data else {c: np.concatenate([self.data[c], chunk[c]]) for c in self.data}
        self._select()
        rows = int(self.data["row"][-1]) + 1 if self.data["row"].size else 0
        while rows > WHOLE_ROWS and -(-rows // self.k) > DRAWN_RUNS:
            self.k *= 2
            self._select()

    def _select(self) -> None:
        if self.k == 1:
            return
        pick = _envelope(self.data["row"], [self.data[c] for c in self.key_names], self.k)
        if pick.size < self.data["row"].size:
            self.data = {c: v[pick] for c, v in self.data.items()}


def _unwrap_on(y: np.ndarray, carry: list) -> np.ndarray:
    """``y`` (degrees) unwrapped (NaN kept), continuing the previous chunk's ``carry`` = [raw, unwrapped] of its
    last finite value (updated)."""
    out = np.array(y, dtype=np.float64)
    ok = np.isfinite(out)
    if not ok.any():
        return out
    v = out[ok]
    if carry:
        out[ok] = np.unwrap(np.concatenate([[carry[0]], v]), period=360.0)[1:] + (carry[1] - carry[0])
    else:
        out[ok] = np.unwrap(v, period=360.0)
    carry[:] = [float(v[-1]), float(out[ok][-1])]
    return out


def _time_base(raw: np.ndarray, sample: np.ndarray, origin, name: str):
    """(time as in :class:`OrientationFile`, unit, how the unit is known, base, start as Unix seconds) of the
    kept stamps ``raw``; unit and base told from ``sample`` (the first stamps), ``origin`` the first finite one."""
    unit, source = time_unit(name), "column name"
    base = None
    if np.isfinite(sample).sum() >= 3:
        found = infer_time(sample[np.isfinite(sample)], unit_hint=unit)
        base = found.base
        if unit is None and found.unit is not None:
            unit, source = found.unit, "data"
    if origin is None:
        return np.full(raw.shape, np.nan), unit, source if unit else None, base, None
    if np.issubdtype(raw.dtype, np.integer) and isinstance(origin, (int, np.integer)):
        rel = (raw.astype(np.int64) - np.int64(origin)).astype(np.float64)  # exact for epoch nanoseconds
    else:
        rel = raw.astype(np.float64) - float(origin)
    rel[~np.isfinite(rel)] = np.nan
    if unit:
        rel = rel * TIME.factor(unit, "s")
    start = float(origin) * TIME.factor(unit, "s") if unit and base == "epoch" else None
    return rel, unit, source if unit else None, base, start


def load_orientation(path: str | os.PathLike) -> OrientationFile:
    """Read the columns :func:`~sensorframes.cli.plots.plot_orientation` draws from an ``orient`` output file.

    ``path`` is ``.csv``, ``.csv.gz`` or ``.parquet``, read in chunks by the command line's one reader;
    at most :data:`DRAWN_RUNS` runs of rows are kept (see the module). The time column is a name of
    :data:`~sensorframes.readers.layouts.TIME_NAMES` (matched case-insensitively) in any unit and
    base: seconds, ms, us or ns, since the epoch, since boot or since the start; its unit from its
    name, else from its first :data:`TIME_SAMPLE_ROWS` values (:func:`sensorframes.inspection.inspect.infer_time`).
    Rows whose ``valid`` flag is false (or 0) and angles that are not finite or beyond :data:`PLOT_LIMIT`
    are NaN. Raises :class:`UsageError` for a missing file and :class:`DataError` naming the file and
    the columns found when no orientation column is present, or for a malformed row.
    """
    path = Path(path)
    with Reader(path) as reader:
        names = list(reader.names)
        lower = {n.lower(): n for n in names}
        if not any(c in lower for c in ORIENTATION_COLUMNS):
            raise DataError(f"not an orientation file: columns found are {', '.join(names) or '(none)'}; "
                            "expected roll, pitch, yaw, compass, tilt, inclination, valid (from `sensorframes orient`)",
                            str(path))
        present = [c for c in PLOT_COLUMNS if c in lower]
        time_col = time_column(names)
        flags = [lower["valid"]] if "valid" in lower else []
        kept = _Kept(present)
        carry: dict[str, list] = {c: [] for c in HEADINGS}
        sample: list[np.ndarray] = []
        sampled = invalid = rows = 0
        origin = None
        same_heading = "yaw" in lower and "compass" in lower
        for chunk in reader.chunks([lower[c] for c in present] + ([time_col] if time_col else []), flags=flags):
            n = len(chunk.columns[lower[present[0]]])
            valid = np.asarray(chunk.columns[flags[0]]).astype(bool) if flags else np.ones(n, dtype=bool)
            part = {"row": np.arange(rows, rows + n, dtype=np.int64), "valid": valid}
            for c in present:
                v = np.asarray(chunk.columns[lower[c]], dtype=np.float64)
                part[c] = np.where(valid & _drawable(v), v, np.nan)
                if c in HEADINGS:
                    part["key " + c] = _unwrap_on(part[c], carry[c])
            if same_heading:
                same_heading = bool(np.allclose(part["yaw"], part["compass"], equal_nan=True))
            keys = ["key " + c if c in HEADINGS else c for c in present]
            if time_col:
                raw = np.asarray(chunk.columns[time_col])
                part["time raw"] = raw
                finite = np.isfinite(raw)
                if origin is None and finite.any():
                    origin = raw[finite][0]
                if sampled < TIME_SAMPLE_ROWS:
                    sample.append(raw[: TIME_SAMPLE_ROWS - sampled].astype(np.float64))
                    sampled += sample[-1].size
                part["key time"] = np.where(finite, raw, np.nan).astype(np.float64)
                keys.append("key time")
            kept.add(part, keys)
            rows += n
            invalid += int(np.count_nonzero(~valid))
    data = kept.data
    columns = {c: data[c] for c in present}
    if time_col:
        time, unit, source, base, start = _time_base(data["time raw"], np.concatenate(sample), origin, time_col)
    else:
        time, unit, source, base, start = data["row"].astype(np.float64), None, None, None, None
    return OrientationFile(names, time, time_col, unit, source, base, start, columns, data["valid"], rows, invalid,
                           kept.k, same_heading)
