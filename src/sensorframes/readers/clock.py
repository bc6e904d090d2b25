"""One clock for a multi-stream log: every sensor's readings put onto one reference clock.

A format whose sensors run on their own clocks (a ULog's topics, a Sensor Logger export's files,
SensorLog's per-sensor stamps, an autopilot's messages) chooses one stream's stamps as the table's
clock and moves every other stream onto it with :func:`onto`:

- a sensor's axes are interpolated linearly between its two readings around each stamp, NaN outside
  its own span (before its first reading, after its last: those rows are kept and come out
  ``valid=false`` rather than extrapolated);
- a quaternion takes the nearest reading (``nearest=True``; its components are not interpolated:
  q and -q are one orientation, and a blend of the two is none), the earlier one on a tie.

Integer stamps (microseconds since boot, nanoseconds since the epoch) are differenced from the
clock's first stamp in int64 before they become float64, so epoch nanoseconds keep their exactness
(offsets within 2**53 ns, 104 days); float stamps are used as they are. NumPy only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def onto(t: np.ndarray, stamps: np.ndarray, values: np.ndarray | Sequence[np.ndarray],
         nearest: bool = False) -> list[np.ndarray]:
    """The columns ``values`` (each as long as ``stamps``) at the clock's stamps ``t``, as float64.

    ``t`` and ``stamps`` are in one unit (any); ``stamps`` need not be sorted (a stable sort keeps
    the file order of equal stamps). Linear interpolation with NaN outside ``stamps``' span, or the
    nearest reading with ``nearest``; every value NaN when ``stamps`` is empty.
    """
    t = np.asarray(t)
    stamps = np.asarray(stamps)
    columns = [np.asarray(v, dtype=np.float64) for v in (values.T if isinstance(values, np.ndarray)
                                                          and values.ndim == 2 else values)]
    if len(stamps) == 0:
        return [np.full(len(t), np.nan) for _ in columns]
    order = np.argsort(stamps, kind="stable")
    ts = stamps[order]
    columns = [v[order] for v in columns]
    if nearest:
        k = np.searchsorted(ts, t)
        lo, hi = np.clip(k - 1, 0, len(ts) - 1), np.clip(k, 0, len(ts) - 1)
        pick = np.where(np.abs(t - ts[lo]) <= np.abs(ts[hi] - t), lo, hi)
        return [v[pick] for v in columns]
    if np.issubdtype(t.dtype, np.integer) and np.issubdtype(ts.dtype, np.integer) and len(t):
        t0 = np.int64(t[0])  # int64 offsets first: exact, where epoch nanoseconds in float64 are not
        tq, ts = (t.astype(np.int64) - t0).astype(np.float64), (ts.astype(np.int64) - t0).astype(np.float64)
    else:
        tq = t
    inside = (tq >= ts[0]) & (tq <= ts[-1])
    return [np.where(inside, np.interp(tq, ts, v), np.nan) for v in columns]


__all__ = ["onto"]
