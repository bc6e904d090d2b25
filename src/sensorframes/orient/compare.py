"""How far our orientation is from the device's own estimate: tilt and heading errors, and their figures.

Both series are global->sensor rotations of the same sensor axes in the same earth axes (the
project's quaternion, scalar first: ``sf.matrix_from_quaternion(q)`` is ``R`` with
``v_sensor = R @ v_earth``, in NED axes), row for row on one clock. Per row:

- the **tilt error** is the angle between the two verticals: between ``R_ours @ down`` and
  ``R_device @ down`` (the earth's down seen in sensor axes), 0 to 180 degrees;
- the **heading error** is ``heading_device - heading_ours`` wrapped to (-180, 180] degrees, each
  heading the yaw of the Z-Y-X (yaw, pitch, roll) angles of the rotation in NED axes,
  ``atan2(R[0, 1], R[0, 0])``: the heading of the sensor's x axis, clockwise from north (undefined
  when that axis points straight up or down);
- the **heading offset** is the circular mean of the heading errors, and the error **after the
  offset** the heading error minus it, wrapped again. The offset is what a reference of north
  puts between the two (the declination when one side is true north and the other magnetic; an
  arbitrary start for a 6-axis heading): :class:`HeadingOffset` says which.

Figures: RMSE (root mean square), median and 95th percentile (of the absolute heading errors),
over the whole log and over each stretch (``still`` rows and the rest, ``moving``), and the worst
window of :data:`WINDOW_S` seconds (the largest RMS) with the time it starts. NumPy only.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Literal

import numpy as np

from ..quaternion import matrix_from_quaternion

WINDOW_S = 10.0
"""Length (s) of the window whose RMS error is reported as the worst."""
OffsetCause = Literal["declination", "arbitrary start", "same north", "not known"]


@dataclasses.dataclass(frozen=True)
class HeadingOffset:
    """What the constant heading offset between the two estimates is.

    ``cause``: ``"declination"`` (one side true north, the other magnetic: ``expected_deg`` the
    declination there, None when not known), ``"arbitrary start"`` (a 6-axis heading, ours or the
    device's, starts anywhere: the offset is where it started), ``"same north"`` (both magnetic or
    both true: expected 0, the offset is a disagreement), ``"not known"`` (the device's north is
    not known). ``message`` says it in a sentence.
    """

    cause: OffsetCause
    message: str
    expected_deg: float | None = None


@dataclasses.dataclass(frozen=True)
class ErrorFigures:
    """The figures of one part of a log (degrees; None where the part has no row).

    ``tilt_*`` of the tilt error; ``heading_rmse_deg`` of the raw heading error;
    ``heading_*_after_offset_deg`` of the heading error minus the log's offset (median and p95
    of its absolute value).
    """

    rows: int
    tilt_rmse_deg: float | None
    tilt_median_deg: float | None
    tilt_p95_deg: float | None
    heading_rmse_deg: float | None
    heading_rmse_after_offset_deg: float | None
    heading_median_after_offset_deg: float | None
    heading_p95_after_offset_deg: float | None

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class WorstWindow:
    """The :data:`WINDOW_S` s window with the largest RMS of one error: its start (s, on the clock of the
    ``seconds`` given: since the log's first sample), its length (shorter when the log is) and its RMS (deg)."""

    start_s: float
    seconds: float
    rmse_deg: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Our orientation against the device's estimate (see the module notes for each figure).

    ``reference`` names the estimate (``vehicle_attitude``, ``Orientation.csv``, ...);
    ``rows_compared`` the rows where both are finite; ``whole`` the whole log's figures,
    ``stretches`` those of the ``moving`` and ``still`` rows (absent when not told);
    ``heading_offset_deg`` the offset (None without a finite heading); ``offset`` what it is;
    ``worst_tilt`` and ``worst_heading`` the worst windows of the tilt error and of the heading
    error after the offset; ``convention`` how the estimate was read (its order, direction, earth
    frame), ``notes`` anything else worth saying. ``seconds``, ``tilt_deg`` and
    ``heading_deg`` are the per-row series (the compared rows; heading raw), for figures.
    """

    reference: str
    rows_compared: int
    whole: ErrorFigures
    heading_offset_deg: float | None
    offset: HeadingOffset
    worst_tilt: WorstWindow | None
    worst_heading: WorstWindow | None
    stretches: dict[str, ErrorFigures]
    convention: dict[str, str]
    notes: tuple[str, ...]
    seconds: np.ndarray = dataclasses.field(repr=False)
    tilt_deg: np.ndarray = dataclasses.field(repr=False)
    heading_deg: np.ndarray = dataclasses.field(repr=False)

    def as_dict(self) -> dict:
        """The figures as plain Python values: the keys of :meth:`to_json`."""
        w = self.whole
        return {
            "reference": self.reference,
            "rows_compared": self.rows_compared,
            "tilt_rmse_deg": w.tilt_rmse_deg,
            "tilt_median_deg": w.tilt_median_deg,
            "tilt_p95_deg": w.tilt_p95_deg,
            "heading_rmse_deg": w.heading_rmse_deg,
            "heading_offset_deg": self.heading_offset_deg,
            "heading_rmse_after_offset_deg": w.heading_rmse_after_offset_deg,
            "worst_window": {"seconds": WINDOW_S,
                             "tilt": None if self.worst_tilt is None else self.worst_tilt.to_dict(),
                             "heading_after_offset": None if self.worst_heading is None
                             else self.worst_heading.to_dict()},
            "heading_median_after_offset_deg": w.heading_median_after_offset_deg,
            "heading_p95_after_offset_deg": w.heading_p95_after_offset_deg,
            "heading_offset_cause": self.offset.cause,
            "heading_offset_explained": self.offset.message,
            "stretches": {k: v.to_dict() for k, v in self.stretches.items()},
            "convention": dict(self.convention),
            "notes": list(self.notes),
        }

    def to_json(self, **kw) -> str:
        """One JSON object: ``reference``, ``rows_compared``, ``tilt_rmse_deg``, ``tilt_median_deg``,
        ``tilt_p95_deg``, ``heading_rmse_deg``, ``heading_offset_deg``, ``heading_rmse_after_offset_deg``,
        ``worst_window`` (``tilt`` and ``heading_after_offset``: ``start_s``, ``seconds``, ``rmse_deg``),
        then the heading's median and p95 after the offset, what the offset is, per ``stretches``
        the same figures, the ``convention`` read and the ``notes``; null where not computed."""
        return json.dumps(self.as_dict(), **kw)


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    """Angles in degrees wrapped to (-180, 180]."""
    w = np.mod(a + 180.0, 360.0) - 180.0
    return np.where(w == -180.0, 180.0, w)


def tilt_and_heading_errors(ours: np.ndarray, device: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tilt error in [0, 180], heading error device - ours in (-180, 180]) in degrees, per row, of two
    (n, 4) global->sensor quaternion series (scalar first, NED axes, any sign and norm); NaN where
    either is not finite."""
    r_o, r_d = matrix_from_quaternion(ours), matrix_from_quaternion(device)
    down_o, down_d = r_o[:, :, 2], r_d[:, :, 2]  # the earth's down in sensor axes
    cross = np.linalg.norm(np.cross(down_o, down_d), axis=1)
    tilt = np.degrees(np.arctan2(cross, np.einsum("ij,ij->i", down_o, down_d)))
    yaw_o = np.degrees(np.arctan2(r_o[:, 0, 1], r_o[:, 0, 0]))
    yaw_d = np.degrees(np.arctan2(r_d[:, 0, 1], r_d[:, 0, 0]))
    return tilt, _wrap_deg(yaw_d - yaw_o)


def circular_mean_deg(a: np.ndarray) -> float | None:
    """The circular mean (deg, (-180, 180]) of finite angles in degrees; None without one or when
    they cancel out."""
    a = a[np.isfinite(a)]
    if a.size == 0:
        return None
    z = np.mean(np.exp(1j * np.radians(a)))
    if abs(z) < 1e-9:
        return None
    return float(_wrap_deg(np.array([np.degrees(np.angle(z))]))[0])


def _rms(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else None


def _quantile(x: np.ndarray, q: float) -> float | None:
    x = x[np.isfinite(x)]
    return float(np.quantile(x, q)) if x.size else None


def figures(tilt: np.ndarray, heading: np.ndarray, after: np.ndarray) -> ErrorFigures:
    """:class:`ErrorFigures` of per-row tilt, raw heading and after-offset heading errors (deg)."""
    return ErrorFigures(int(tilt.size), _rms(tilt), _quantile(tilt, 0.5), _quantile(tilt, 0.95), _rms(heading),
                        _rms(after), _quantile(np.abs(after), 0.5), _quantile(np.abs(after), 0.95))


def worst_window(seconds: np.ndarray, error: np.ndarray, window_s: float = WINDOW_S) -> WorstWindow | None:
    """The window of ``window_s`` seconds (rows with ``start <= t < start + window_s``, starting at
    a row) with the largest RMS of ``error`` over its finite values; the whole span when the log is
    shorter. None without a finite error."""
    ok = np.isfinite(error) & np.isfinite(seconds)
    t, e = seconds[ok], error[ok]
    if t.size == 0:
        return None
    if t[-1] - t[0] < window_s:
        return WorstWindow(float(t[0]), float(t[-1] - t[0]), float(np.sqrt(np.mean(e * e))))
    sq = np.concatenate([[0.0], np.cumsum(e * e)])
    starts = np.flatnonzero(t <= t[-1] - window_s)  # windows wholly inside the log
    ends = np.searchsorted(t, t[starts] + window_s, side="left")
    rms = np.sqrt((sq[ends] - sq[starts]) / (ends - starts))
    k = int(np.argmax(rms))
    return WorstWindow(float(t[starts[k]]), float(window_s), float(rms[k]))


def compare_orientations(ours: np.ndarray, device: np.ndarray, seconds: np.ndarray, still: np.ndarray | None = None,
                         *, reference: str, offset: HeadingOffset, convention: dict[str, str] | None = None,
                         notes: tuple[str, ...] = ()) -> Comparison:
    """Our orientation against the device's, row for row.

    Parameters
    ----------
    ours, device : (n, 4) global->sensor quaternions, scalar first, in NED axes (the same sensor
        axes); rows not finite in either are left out.
    seconds : (n,) time of each row in seconds (since the log's first sample: the worst windows' starts are
        on this clock).
    still : (n,) bool, True where the sensor is still (e.g. VQF's rest detection); None: no stretches.
    reference : the estimate's name. offset : what its heading offset is. convention, notes : as
        :class:`Comparison`.
    """
    ours, device = np.asarray(ours, dtype=np.float64), np.asarray(device, dtype=np.float64)
    seconds = np.asarray(seconds, dtype=np.float64)
    if ours.shape != device.shape or ours.ndim != 2 or ours.shape[1] != 4 or len(seconds) != len(ours):
        raise ValueError(f"ours, device must be (n, 4) and seconds (n,), got {ours.shape}, {device.shape} and "
                         f"{seconds.shape}")
    ok = np.isfinite(ours).all(axis=1) & np.isfinite(device).all(axis=1) & np.isfinite(seconds)
    ok &= (np.abs(ours).sum(axis=1) > 0) & (np.abs(device).sum(axis=1) > 0)
    tilt, heading = tilt_and_heading_errors(ours[ok], device[ok])
    return comparison_of_errors(seconds[ok], tilt, heading, None if still is None else np.asarray(still)[ok],
                                reference=reference, offset=offset, convention=convention, notes=notes)


def comparison_of_errors(seconds: np.ndarray, tilt: np.ndarray, heading: np.ndarray, still: np.ndarray | None = None,
                         *, reference: str, offset: HeadingOffset, convention: dict[str, str] | None = None,
                         notes: tuple[str, ...] = ()) -> Comparison:
    """The :class:`Comparison` of per-row errors (deg) of :func:`tilt_and_heading_errors` at ``seconds``
    (rows compared only: finite quaternions on both sides); the other parameters as
    :func:`compare_orientations`."""
    t = np.asarray(seconds, dtype=np.float64)
    off = circular_mean_deg(heading)
    after = _wrap_deg(heading - off) if off is not None else np.full_like(heading, np.nan)
    stretches: dict[str, ErrorFigures] = {}
    if still is not None:
        s = np.asarray(still, dtype=bool)
        for name, rows in (("moving", ~s), ("still", s)):
            stretches[name] = figures(tilt[rows], heading[rows], after[rows])
    return Comparison(reference, int(t.size), figures(tilt, heading, after), off, offset,
                      worst_window(t, tilt), worst_window(t, after), stretches, dict(convention or {}),
                      tuple(notes), t, tilt, heading)
