"""A log's time base: time stamps in seconds, and the one estimator of sample rate, jitter and gaps.

Every rate the project reports (``inspect``, ``orient``'s fusion and low-pass filter, the
``Recording``) comes from :func:`step_statistics`, so they agree. Time stamps in a unit of
:data:`sensorframes.units.TIME` become float64 seconds since the first stamp with
:func:`seconds_since_first`, integer columns differenced exactly in int64 first (nanoseconds since
the epoch do not fit a float64's 53 bits).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._arrays import checked_array
from .units import TIME

GAP_FACTOR = 2.0
"""A step longer than this many median steps is a gap (left out of the jitter)."""
IRREGULAR_TOLERANCE = 0.5
"""A step further than this fraction from the median step is irregular."""
IRREGULAR_SHARE = 0.01
"""More irregular steps than this share (or any step <= 0) and the time base has no fixed rate."""


def as_numbers(t) -> np.ndarray:
    """A time column as numbers: datetime64/timedelta64 become int64 nanoseconds, the rest as given."""
    t = checked_array(t, "time", kinds="iufmM")  # masked, complex, bool, strings: TypeError
    if t.dtype.kind in "mM":
        return t.astype(f"{t.dtype.kind}8[ns]").view(np.int64)
    return t


def seconds_since_first(t, unit: str) -> np.ndarray:
    """Time stamps in ``unit`` ("s", "ms", "us", "ns") as float64 seconds since the first finite stamp.

    Integer columns are differenced in int64 before the conversion (exact for epoch nanoseconds).
    """
    t = as_numbers(t)
    factor = TIME.factor(unit, "s")
    if t.size == 0:
        return np.zeros(0)
    if np.issubdtype(t.dtype, np.integer):
        rel = (t.astype(np.int64) - np.int64(t[0])).astype(np.float64)
    else:
        tf = t.astype(np.float64)
        finite = tf[np.isfinite(tf)]
        rel = tf - (finite[0] if len(finite) else 0.0)
    return rel * factor


@dataclasses.dataclass(frozen=True)
class StepStatistics:
    """The steps of a time column, in its own unit.

    Attributes
    ----------
    steps : number of steps (rows - 1).
    median : median of the positive steps (the nominal sample period), NaN without two of them.
    jitter : std / median of the steps that are not gaps (unit-free).
    gaps : steps longer than :data:`GAP_FACTOR` median steps; ``largest`` the longest step.
    irregular : steps further than :data:`IRREGULAR_TOLERANCE` from the median (gaps included).
    non_increasing : steps <= 0 (time going backwards or standing still).
    """

    steps: int
    median: float
    jitter: float
    gaps: int
    largest: float
    irregular: int
    non_increasing: int

    @property
    def irregular_share(self) -> float:
        return self.irregular / self.steps if self.steps else 0.0

    @property
    def fixed_rate(self) -> bool:
        """True when the stamps have a fixed rate a filter can assume: increasing, at most
        :data:`IRREGULAR_SHARE` irregular steps."""
        return (self.steps >= 2 and np.isfinite(self.median) and self.non_increasing == 0
                and self.irregular_share <= IRREGULAR_SHARE)

    def rate_hz(self, unit: str) -> float:
        """The sample rate (Hz) of stamps in ``unit``: one over the median step."""
        return 1.0 / (self.median * TIME.factor(unit, "s"))


def step_statistics(t) -> StepStatistics:
    """Median step, jitter, gaps and irregular steps of a time column (its own unit; NaN stamps skipped).

    Integer columns are differenced exactly in int64.
    """
    t = as_numbers(t)
    if np.issubdtype(t.dtype, np.integer):
        steps = np.diff(t.astype(np.int64)).astype(np.float64)
    else:
        tf = t.astype(np.float64)
        steps = np.diff(tf[np.isfinite(tf)])
    positive = steps[steps > 0]
    if positive.size < 2:
        return StepStatistics(int(steps.size), float("nan"), float("nan"), 0, float("nan"), int(steps.size),
                              int(np.count_nonzero(steps <= 0)))
    median = float(np.median(positive))
    gap = steps > GAP_FACTOR * median
    regular = steps[(steps > 0) & ~gap]
    return StepStatistics(
        steps=int(steps.size), median=median,
        jitter=float(np.std(regular) / median) if regular.size else float("nan"),
        gaps=int(np.count_nonzero(gap)), largest=float(steps.max()),
        irregular=int(np.count_nonzero(np.abs(steps / median - 1.0) > IRREGULAR_TOLERANCE)),
        non_increasing=int(np.count_nonzero(steps <= 0)))
