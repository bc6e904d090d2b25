"""A :class:`~sensorframes.report.data.ReportData` from an orientation run, chunk by chunk: the one
builder behind ``sensorframes report`` and :func:`sensorframes.report.page`.

Each chunk gives its raw columns (the log's, as read) and its orientation columns (what
:func:`sensorframes.orient.block.orient_block` returned for it). :class:`ReportBuilder` turns them into
the page's rows: the angles, the quaternion, seconds since the log's first time stamp, the
magnetometer in uT in the output frame's sensor axes (raw, and calibrated when a calibration is
given); a :class:`~sensorframes.report.decimate.RowKeeper` keeps them bounded as they stream.
:func:`findings_of` and :func:`heading_finding` say what the log's conventions are and where each
came from. NumPy only (the field model's package when a place and date are known).
"""

from __future__ import annotations

import datetime
from collections.abc import Mapping

import numpy as np

from ..frames import frame as frame_named
from ..inspection.common import norms
from ..log.conventions import LogConventions
from ..log.fieldcheck import model_field
from ..log.settle import Origin, warning
from ..orient.block import ANGLE_COLUMNS, HEADING_COLUMNS, mag_reading
from ..timebase import as_numbers
from ..units import TIME
from . import versus
from .data import ANGLE_NAMES, QUATERNION_NAMES, Decimation, Finding, ReportData
from .decimate import KEEP_RUNS, WHOLE_ROWS, RowKeeper

DISTURBED = "mag_dist_detected"
"""VQF's magnetic disturbance flag among ``orient --vqf-state``'s columns, drawn as ``disturbed``."""

TRACKED = (*ANGLE_NAMES, "true_heading", "mag_raw_norm", "mag_calibrated_norm", "disturbed", *versus.SERIES)
"""The series whose extremes every run of a decimated log keeps (the lines the page draws over time)."""


def findings_of(conv: LogConventions) -> tuple[Finding, ...]:
    """The report's findings: every settled convention of the log, with where it came from."""
    facts = [("sensor axes", conv.axes), ("accelerometer units", conv.accel.units),
             ("accelerometer sign", conv.accel.sign)]
    if conv.gyro is not None:
        facts.append(("gyroscope units", conv.gyro.units))
    if conv.mag is not None:
        facts += [("magnetometer units", conv.mag.units), ("magnetometer axes", conv.mag.arrangement)]
    if conv.time_unit is not None:
        facts.append(("time units", conv.time_unit))
    for item, fact in (("hemisphere", conv.hemisphere), ("date", conv.date)):
        if fact is not None:
            facts.append((item, fact))
    return tuple(Finding.from_settled(item, fact) for item, fact in facts if fact is not None)


def heading_finding(conv: LogConventions, method: str, declination: float | None = None,
                    position_columns: tuple[str, str] | None = None,
                    date: datetime.date | None = None) -> Finding:
    """What the heading is measured from: magnetic north (the magnetometer), true north too when a
    declination (degrees east) or GPS columns with a date are given, or nothing without a magnetometer."""
    if conv.mag is None:
        if method == "ecompass":
            return Finding("heading", "none: no magnetometer (tilt only)", Origin.RULE, None,
                           "without a magnetometer nor a gyroscope the heading is unobservable")
        return Finding("heading", "relative to the first sample (6-axis fusion)", Origin.RULE, None,
                       "no magnetometer: the gyroscope's yaw drifts with its bias")
    if declination is not None:
        source = conv.position.origin if conv.position is not None else Origin.FLAG
        return Finding("heading", f"magnetic north; true north with declination {declination:+.2f} deg", source,
                       None, "true_heading = compass + declination")
    if position_columns is not None and date is not None:
        source = conv.date.origin if conv.date is not None else Origin.FLAG
        return Finding("heading", "magnetic north; true north from the field model per row", source, None,
                       f"declination at the GPS columns {','.join(position_columns)} on {date.isoformat()}")
    return Finding("heading", "magnetic north", Origin.RULE, None,
                   "the horizontal field's direction; no declination (no place and date) for true north")


def _model_field(conv: LogConventions) -> tuple[float | None, float | None]:
    """(total intensity uT, inclination deg) of the field model at the log's one place and date, or Nones."""
    if conv.position is None or conv.date is None:
        return None, None
    lat, lon, alt = conv.position.value
    found = model_field(lat, lon, conv.date.value, alt_km=alt)  # None: a date or place no model covers
    return (None, None) if found is None else (found[1], found[0])


class ReportBuilder:
    """The page's rows of one orientation run, fed chunk by chunk, kept bounded (:class:`RowKeeper`).

    Parameters
    ----------
    conventions : the log's settled conventions (its columns, units, axes).
    frame : the output frame's name; method : ``orient``'s method name.
    mag_cal : the calibration applied to the raw magnetometer (``mag_calibrated`` rows), or None.
    runs : the most runs the log is cut into (see :data:`~sensorframes.report.decimate.KEEP_RUNS`).
    whole : the rows kept whole before the log is cut (:data:`~sensorframes.report.decimate.WHOLE_ROWS`).
    estimate : the convention of the log's own orientation estimate (None: read from the first chunk);
    declination : degrees east, where the log was recorded (explains the comparison's heading offset).
    """

    def __init__(self, conventions: LogConventions, frame: str, method: str, mag_cal=None,
                 runs: int = KEEP_RUNS, whole: int = WHOLE_ROWS, estimate=None,
                 declination: float | None = None) -> None:
        self.conventions, self.frame, self.method, self.mag_cal = conventions, frame_named(frame), method, mag_cal
        self.keeper = RowKeeper(TRACKED, "valid", runs, whole)
        self.versus = versus.EstimateTrack(conventions, self.frame, estimate, declination)
        self.invalid = 0
        self._t0 = None
        self._times = conventions.time is not None and conventions.time_unit is not None

    def _seconds(self, raw) -> np.ndarray | None:
        """Seconds since the log's first finite stamp (int64 stamps differenced exactly), or None."""
        if not self._times:
            return None
        values = raw.to_numpy(zero_copy_only=False) if hasattr(raw, "to_numpy") else raw
        try:
            t = as_numbers(np.asarray(values))
        except TypeError:  # text: the page counts samples instead
            self._times = False
            return None
        if self._t0 is None:
            finite = t[np.isfinite(t)] if t.dtype.kind == "f" else t
            if finite.size == 0:
                return np.full(t.shape, np.nan)
            self._t0 = finite[0]
        factor = TIME.factor(self.conventions.time_unit.value, "s")
        if t.dtype.kind in "iu":
            return (t.astype(np.int64) - np.int64(self._t0)).astype(np.float64) * factor
        return (t.astype(np.float64) - float(self._t0)) * factor

    def _magnetometer(self, block: Mapping[str, object], rows: dict) -> None:
        conv = self.conventions
        if conv.mag is None or conv.mag.units.value == "unknown":  # directions only: no field in uT to draw
            return
        for name, cal in (("mag_raw", None), ("mag_calibrated", self.mag_cal)):
            if name == "mag_raw" or cal is not None:
                m, _ = mag_reading(conv, block, self.frame, mag_cal=cal)
                rows[name], rows[f"{name}_norm"] = m, norms(m)

    def add(self, block: Mapping[str, object], out: Mapping[str, object]) -> None:
        """One chunk: ``block`` its raw columns by name, ``out`` its orientation columns (``orient``'s)."""
        rows = {name: np.asarray(out[name], dtype=np.float64) for name in ANGLE_COLUMNS + ("inclination",)}
        rows["quaternion"] = np.stack([np.asarray(out[c], dtype=np.float64) for c in QUATERNION_NAMES], axis=-1)
        rows["valid"] = np.asarray(out["valid"], dtype=bool)
        rows.update({c: np.asarray(out[c], dtype=np.float64) for c in HEADING_COLUMNS if c in out})
        t = self._seconds(out[self.conventions.time]) if self._times else None
        if t is not None:
            rows["time"] = t
        self._magnetometer(block, rows)
        still = np.asarray(out["rest_detected"], dtype=bool) if "rest_detected" in out else None
        when = t if t is not None else np.arange(self.keeper.seen, self.keeper.seen + len(rows["valid"]), dtype=float)
        rows.update(self.versus.rows(block, rows["quaternion"], when, still))
        if DISTURBED in out:  # tracked as 0/1: every run that holds a disturbed row keeps one
            rows["disturbed"] = np.asarray(out[DISTURBED], dtype=np.float64)
        self.invalid += int(np.count_nonzero(~rows["valid"]))
        self.keeper.add(rows)

    def data(self, *, log: str, summary=(), notes=(), findings: tuple[Finding, ...] = ()) -> ReportData:
        """The :class:`ReportData` of every chunk added: ``findings`` after the conventions' own."""
        kept = self.keeper.kept()
        if kept["index"].size == 0:
            raise ValueError(f"{log}: no rows to report")
        time = kept.get("time") if self._times else None
        notes = tuple(notes)
        if time is not None and not np.all(np.isfinite(time)):  # orient passes such a stamp through; a page
            bad = int(np.count_nonzero(~np.isfinite(time)))      # cannot place its row in time
            notes += (warning(f"{bad:,} kept row(s) have a time stamp that is missing, NaN or infinite: the plots "
                              "are drawn against the row number"),)
            time = None
        if time is not None and np.any(np.diff(time) < 0):
            notes += (warning("the time column goes backwards: the plots are drawn against the row number"),)
            time = None
        intensity, inclination = _model_field(self.conventions)
        decimated = self.keeper.run > 1
        columns = {name: kept[name] for name in ANGLE_NAMES + HEADING_COLUMNS if name in kept}
        columns.update({f"q{k}": kept["quaternion"][:, k] for k in range(4)}, valid=kept["valid"])
        extra = {name: kept[name] for name in ("mag_raw", "mag_calibrated") if name in kept}
        if "disturbed" in kept:
            extra["disturbed"] = kept["disturbed"] > 0.5
        extra.update({name: kept[name] for name in versus.SERIES if name in kept})
        comparison = self.versus.comparison()
        if comparison is not None:
            findings = tuple(findings) + versus.findings(comparison, self.versus.estimate)
            extra["comparison"] = comparison
        elif self.versus.refused:
            notes += (warning(f"the device's own estimate is not shown: {self.versus.refused}"),)
        lines = (f"rows:            {self.keeper.seen:,}", f"invalid rows:    {self.invalid:,}")
        return ReportData.from_columns(
            columns, log=log, layout=self.conventions.layout, frame=self.frame.name, method=self.method,
            time=time, field_intensity=intensity, field_inclination=inclination,
            findings=findings_of(self.conventions) + tuple(findings), summary=lines + tuple(summary), notes=notes,
            row=kept["index"] if decimated or time is None else None,
            decimation=Decimation(self.keeper.seen, self.invalid, self.keeper.run) if decimated else None,
            heading_from=self._heading_from(), **extra)

    def _heading_from(self) -> str:
        """What the heading is measured from: the magnetometer's north, the first sample (6-axis), or nothing."""
        if self.conventions.mag is not None:
            return "magnetic north"
        return "nothing" if self.method == "ecompass" else "the first sample"

