"""Time column inference for `sensorframes.inspection.inspect`: unit, base, rate, jitter, gaps. NumPy only."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..timebase import GAP_FACTOR, as_numbers, seconds_since_first, step_statistics
from ..units import TIME
from .common import Finding, clip01

TIME_UNITS = {u: TIME.factor(u, "s") for u in TIME.units}  # seconds per unit
EPOCH_RANGE_S = (978_307_200.0, 4_102_444_800.0)  # 2001-01-01 .. 2100-01-01 UTC, Unix seconds
RATE_RANGE_HZ = (1.0, 10_000.0)  # sample rates an IMU log plausibly has


@dataclasses.dataclass
class TimeFinding(Finding):
    """What a time column says about itself.

    Attributes
    ----------
    unit : "s", "ms", "us", "ns" or None (undetermined: see ``evidence["candidates"]``).
    base : "epoch" (Unix time, dates 2001-2100), "since start" (starts near 0), "offset" (neither,
        e.g. time since boot) or None.
    rate_hz : median sample rate (Hz), None while the unit is undetermined.
    jitter : std / median of the sample steps, gaps left out (unit-free).
    gaps : {"count": steps longer than 2x the median step, "largest_s": the longest (s) or None}.
    monotonic : True when every step is positive.
    """

    unit: str | None = None
    base: str | None = None
    rate_hz: float | None = None
    jitter: float | None = None
    gaps: dict | None = None
    monotonic: bool | None = None


def _steps(t: np.ndarray) -> tuple[np.ndarray, float | int]:
    """Sample steps in the column's own unit (exact int64 differences for integer columns), and t[0]."""
    if np.issubdtype(t.dtype, np.integer):
        ti = t.astype(np.int64)
        return np.diff(ti).astype(np.float64), int(ti[0])  # small differences: exact as float64
    tf = t.astype(np.float64)
    tf = tf[np.isfinite(tf)]
    return np.diff(tf), float(tf[0]) if len(tf) else np.nan


def _epoch_unit(t0: float) -> str | None:
    for unit, scale in TIME_UNITS.items():
        if EPOCH_RANGE_S[0] <= t0 * scale <= EPOCH_RANGE_S[1]:
            return unit
    return None


def _plausible_units(step: float) -> dict[str, float]:
    """Units under which a median step gives a plausible IMU rate, with that rate (Hz)."""
    out = {}
    for unit, scale in TIME_UNITS.items():
        rate = 1.0 / (step * scale)
        if RATE_RANGE_HZ[0] <= rate <= RATE_RANGE_HZ[1]:
            out[unit] = rate
    return out


def _rate_margin(rate: float) -> float:
    """1 well inside the plausible rate range, falling to 0 at its ends (log scale, half a decade)."""
    lo, hi = np.log10(RATE_RANGE_HZ)
    r = np.log10(rate)
    return clip01(min(r - lo, hi - r) / 0.5)


def _decide_unit(t0: float | int, step: float, span: float,
                 hint: str | None) -> tuple[str | None, str | None, float, dict]:
    ev: dict = {"first_value": t0, "median_step": step}
    plausible = _plausible_units(step)
    ev["candidates"] = {u: {"rate_hz": r} for u, r in plausible.items()}
    epoch = _epoch_unit(abs(t0))
    if epoch is not None and epoch in plausible:
        ev["reason"] = f"first value is a 2001-2100 Unix time in {epoch} and its step gives a plausible rate"
        conf = 0.95 if hint in (None, epoch) else 0.5
        if hint not in (None, epoch):
            ev["hint_conflict"] = f"hint {hint!r} contradicts the epoch magnitude"
        return epoch, "epoch", conf, ev
    if epoch is not None:
        ev["epoch_rejected"] = f"looks like Unix time in {epoch} but the steps give an implausible rate"
    base = "since start" if abs(t0) <= max(10 * step, 0.01 * span) else "offset"
    if hint is not None:
        if hint not in TIME_UNITS:
            raise ValueError(f"time unit hint must be one of {', '.join(TIME_UNITS)}, got {hint!r}")
        if hint in plausible:
            ev["reason"] = f"hint {hint!r} accepted: it gives a plausible rate"
            return hint, base, 0.9, ev
        ev["hint_conflict"] = f"hint {hint!r} gives an implausible rate {1 / (step * TIME_UNITS[hint]):.4g} Hz"
        return None, base, 0.0, ev
    if len(plausible) == 1:
        unit, rate = next(iter(plausible.items()))
        ev["reason"] = f"only {unit} gives a rate within {RATE_RANGE_HZ[0]:g}-{RATE_RANGE_HZ[1]:g} Hz"
        return unit, base, 0.6 + 0.35 * _rate_margin(rate), ev
    if plausible:
        ev["reason"] = f"ambiguous: the step is a plausible rate in each of {', '.join(plausible)}; give a unit hint"
    else:
        ev["reason"] = "no unit gives a plausible IMU rate"
    return None, base, 0.0, ev


def infer_time(t, *, unit_hint: str | None = None) -> TimeFinding:
    """Unit, base, rate, jitter and gaps of a time column, from its values alone.

    Parameters
    ----------
    t : (n,) array of timestamps in file order. Integer columns (e.g. int64 nanoseconds) are
        differenced exactly in int64; NumPy datetime64/timedelta64 columns are read as int64 ns.
    unit_hint : optional unit the caller believes ("s", "ms", "us", "ns"); it settles an ambiguous
        step and is reported as conflicting when the magnitudes contradict it.

    Returns
    -------
    TimeFinding. The unit comes from the magnitude of the first value when that is a Unix time of a
    2001-2100 date in exactly one unit (and the steps agree), otherwise from the median step, as the
    unit in which it is a rate of 1-10000 Hz; steps plausible in two units (e.g. 0.2 = 5 Hz in s or
    5 kHz in ms) leave the unit None.
    """
    t = as_numbers(t)
    if t.ndim != 1 or len(t) < 3:
        raise ValueError(f"time must be a 1-D column of at least 3 values, got shape {t.shape}")
    steps, t0 = _steps(t)
    pos = steps[steps > 0]
    monotonic = bool(np.all(steps > 0))
    if len(pos) < 2:
        return TimeFinding(0.0, {"reason": "fewer than 2 increasing steps"}, monotonic=monotonic)
    step = float(np.median(pos))
    span = float(np.sum(steps))
    unit, base, conf, ev = _decide_unit(t0, step, span, unit_hint)
    if not monotonic:
        ev["non_increasing_steps"] = int(np.sum(steps <= 0))
        conf *= 0.8
    gap = pos > GAP_FACTOR * step
    jitter = step_statistics(t).jitter  # the one estimator (sensorframes.timebase)
    scale = TIME_UNITS.get(unit) if unit else None
    gaps = {"count": int(gap.sum()), "largest_s": float(pos.max() * scale) if scale and gap.any() else None}
    if not scale and gap.any():
        gaps["largest_steps"] = float(pos.max() / step)
    if t.dtype.kind == "f" and abs(t0) > 0:
        ev["float_resolution"] = float(np.spacing(abs(t0)))  # e.g. 256 for float64 epoch ns
    rate = 1.0 / (step * scale) if scale else None
    return TimeFinding(clip01(conf), ev, unit=unit, base=base, rate_hz=rate, jitter=jitter, gaps=gaps,
                       monotonic=monotonic)


__all__ = ["TimeFinding", "infer_time", "seconds_since_first"]
