"""The whole log's time steps, checked during the pass against the rate read from its first rows.

The sample rate a filter runs at (``--method vqf``, ``--lpf``) is read from the first
:data:`~sensorframes.log.recording.SAMPLE_ROWS` time stamps (:func:`sensorframes.log.recording.fixed_rate`);
the whole log is checked as it is read, chunk by chunk in input order: time that goes backwards
or stands still is bad data at its line (exit 1), and the steps after those first rows further
than :data:`~sensorframes.timebase.IRREGULAR_TOLERANCE` from the median step are counted (the
first rows' are in the rate's own summary line), the first one named; more than
:data:`~sensorframes.timebase.IRREGULAR_SHARE` of them and the run is refused at its end (no
output: the filter's fixed rate does not hold), fewer and the summary says how many. Line numbers
are the file's (1-based, the header is line 1; rows for Parquet), counted from each chunk's first
line.
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..log.recording import SAMPLE_ROWS
from ..timebase import IRREGULAR_SHARE, IRREGULAR_TOLERANCE, as_numbers
from ..units import TIME


class TimeWatch:
    """Checks a time column chunk by chunk (in input order) against the median step ``step`` (its unit)."""

    def __init__(self, column: str, step: float, rate_hz: float | None, label: str, checked: int = SAMPLE_ROWS,
                 unit: str | None = None):
        self.column, self.step, self.rate_hz, self.label = column, float(step), rate_hz, label
        self.unit = unit  # the time column's (messages show the step in a readable one)
        self.checked = checked  # the first rows, whose steps the rate was read from (and checked) already
        self.last = None
        self.rows = 0
        self.steps = 0
        self.irregular = 0
        self.first_irregular: int | None = None

    def feed(self, chunk) -> None:
        """Check the steps of one chunk (and the one from the chunk before); raise at time going backwards."""
        t = _numbers(chunk.columns.get(self.column))
        if t is None or t.size == 0:
            return
        lines = chunk.first_line + np.arange(t.size)
        if np.issubdtype(t.dtype, np.floating):
            keep = np.isfinite(t)
            t, lines = t[keep], lines[keep]
            if t.size == 0:
                return
        if self.last is None:  # step k ends at stamp k + 1
            steps, where, ends = np.diff(t), lines[1:], np.arange(1, t.size)
        else:  # step k ends at stamp k (the first one starts at the chunk before's last)
            steps = np.diff(np.concatenate([np.asarray([self.last], dtype=t.dtype), t]))
            where, ends = lines, self.rows + np.arange(t.size)
        self.rows += t.size
        self.last = t[-1]
        back = np.flatnonzero(steps <= 0)
        if back.size:
            line = int(where[back[0]])
            raise DataError(f"time column {self.column!r} goes backwards or stands still here (step "
                            f"{steps[back[0]]:g}); the filter runs at the rate read from the first rows and needs "
                            "increasing time stamps (sort or split the log, or give --rate HZ)", self.label, line)
        later = ends >= self.checked  # the steps the first rows' check did not see
        off = np.flatnonzero(later & (np.abs(steps.astype(np.float64) / self.step - 1.0) > IRREGULAR_TOLERANCE))
        self.steps += int(np.count_nonzero(later))
        self.irregular += off.size
        if off.size and self.first_irregular is None:
            self.first_irregular = int(where[off[0]])

    def finish(self) -> list[str]:
        """The summary lines; a :class:`DataError` when the whole log has no fixed rate."""
        if not self.irregular:
            return []
        share = self.irregular / self.steps
        step = TIME.readable(self.step, self.unit) if self.unit else f"{self.step:g}"
        said = (f"time column {self.column!r}: {self.irregular} of the {self.steps} steps after the first "
                f"{self.checked:,} rows differ from the median step {step} by more than "
                f"{100 * IRREGULAR_TOLERANCE:.0f}% (the first at line {self.first_irregular})")
        if share > IRREGULAR_SHARE:
            raise DataError(f"{said}: {100 * share:.1f}% of the log, more than {100 * IRREGULAR_SHARE:g}%; the filter "
                            "needs a fixed rate (give --rate HZ to run it anyway, or resample the log)", self.label,
                            self.first_irregular)
        rate = f" at {self.rate_hz:.3f} Hz" if self.rate_hz else ""
        return [f"irregular time:  {said}; the filter ran{rate} throughout"]


def _numbers(col) -> np.ndarray | None:
    """A time column chunk (Arrow or NumPy) as int64 or float64 NumPy values; None for text."""
    if col is None:
        return None
    typ = getattr(col, "type", None)
    if typ is not None:
        import pyarrow as pa

        if not (pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_timestamp(typ)):
            return None
        values = col.to_numpy(zero_copy_only=False) if hasattr(col, "to_numpy") else np.asarray(col)
    else:
        values = np.asarray(col)
    values = as_numbers(values)
    if np.issubdtype(values.dtype, np.integer):
        return values.astype(np.int64)
    if np.issubdtype(values.dtype, np.floating):
        return values.astype(np.float64)
    return None
