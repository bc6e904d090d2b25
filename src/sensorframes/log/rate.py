"""The sample rate of a log, read once from its first time stamps, for every interface.

NumPy only.
"""

from __future__ import annotations

import numpy as np

from ..timebase import StepStatistics, as_numbers, step_statistics
from ..units import TIME

SAMPLE_ROWS = 200_000
"""The first rows of a log that its conventions and its sample rate are told from (the command line
reads them once, before the run; a :class:`Recording` uses the same rows, so both agree)."""


def fixed_rate(time, unit: str | None, column: str) -> tuple[float, StepStatistics]:
    """(sample rate in Hz, the step statistics) of the first :data:`SAMPLE_ROWS` time stamps.

    Raises ValueError (saying why) when the stamps have no fixed rate: too few, not increasing,
    irregular (:attr:`~sensorframes.timebase.StepStatistics.fixed_rate`), or of unknown unit.
    """
    if unit is None:
        raise ValueError(f"the unit of the time column {column!r} is not known")
    stats = step_statistics(np.asarray(time)[:SAMPLE_ROWS])
    if stats.steps < 2 or not np.isfinite(stats.median):
        raise ValueError(f"time column {column!r}: too few or non-finite time stamps to tell the sample rate")
    if stats.non_increasing:
        t = as_numbers(np.asarray(time)[:SAMPLE_ROWS])
        rows = np.flatnonzero(np.isfinite(t)) if t.dtype.kind == "f" else np.arange(t.size)  # as the statistics
        k = int(np.flatnonzero(~(t[rows[1:]] > t[rows[:-1]]))[0])  # the first step that does not increase
        before, after = t[rows[k]], t[rows[k + 1]]
        how = "goes backwards" if after < before else "does not increase"
        raise ValueError(f"time column {column!r} is not strictly increasing (it {how} at data row "
                         f"{rows[k + 1] + 1}, {after} after {before}); the sample rate cannot be read from it")
    if not stats.fixed_rate:
        raise ValueError(f"time column {column!r} is irregular: {100 * stats.irregular_share:.1f}% of the steps "
                         f"differ from the median step {TIME.readable(stats.median, unit)} by more than 50%; the "
                         "filter needs a fixed rate")
    return stats.rate_hz(unit), stats
