"""Angles on a plot's axis: unwrapping, wrapping into one turn, and lines broken where they wrap. NumPy only.

A heading is drawn on one turn of the axis centred on its mean direction (:func:`heading_axis`); where
it crosses an end of that turn the line is cut (:func:`wrap_breaks`), so no line runs across the plot.
The report's plotly figures and the command line's matplotlib plots share these.
"""

from __future__ import annotations

import numpy as np

CARDINAL = {0: "N", 90: "E", 180: "S", 270: "W"}
MIN_HEADING_SPAN = 40.0
"""Degrees: the heading axis shows at least this much, so that a steady heading's noise is not magnified."""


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


def heading_axis(headings: list[np.ndarray], cardinal: bool = True) -> dict:
    """A wrap-aware heading axis for the given heading columns (degrees in [0, 360), NaN gaps).

    The axis spans one turn centred on the headings' circular mean rounded to N, E, S or W (``centre``),
    ``lo = centre - 180`` to ``hi = centre + 180``, so a line breaks only where the heading crosses
    the direction opposite that, at least 135 degrees from the mean; its ticks are labelled modulo
    360 (with N, E, S, W when ``cardinal``: a heading from north; plain degrees for a heading relative to
    the first sample, which has no north). The range shown is the headings' extent (at least :data:`MIN_HEADING_SPAN`).

    Returns
    -------
    ``{"lo", "hi", "range", "tickvals", "ticktext"}``.
    """
    mean = circular_mean(np.concatenate(headings))
    centre = 0.0 if mean is None else 90.0 * (round(mean / 90.0) % 4)
    lo, hi = centre - 180.0, centre + 180.0
    values = np.concatenate([wrapped(h, lo) for h in headings])
    values = values[np.isfinite(values)]
    a, b = (float(values.min()), float(values.max())) if values.size else (lo, hi)
    mid, half = 0.5 * (a + b), max(0.5 * (b - a) * 1.1, 0.5 * MIN_HEADING_SPAN)
    a, b = max(lo - 5.0, mid - half), min(hi + 5.0, mid + half)
    step = 10.0 if b - a <= 60 else 30.0 if b - a <= 150 else 45.0
    ticks = np.arange(np.ceil(a / step) * step, b + 1e-9, step)
    text = [f"{CARDINAL[int(v % 360)]} {v % 360:g}" if cardinal and v % 90 == 0 else f"{v % 360:g}" for v in ticks]
    return {"lo": lo, "hi": hi, "range": [a, b], "tickvals": ticks.tolist(), "ticktext": text}
