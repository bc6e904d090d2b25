"""A recording: a log's raw readings and what they mean, one value for Python and the command line.

:func:`sensorframes.read_log` reads any layout the command line reads into a :class:`Recording`:
the raw columns (time exact: int64 when the log writes integers), and the
:class:`~sensorframes.log.conventions.LogConventions` settled once (flags > layout or metadata >
strong data evidence > a refusal naming the flag), each fact with where it came from.
:meth:`Recording.readings` gives the readings in a frame's axes, sign and units;
:meth:`Recording.orient` the orientation table, the same columns and values as ``sensorframes
orient``. NumPy only (pandas for :meth:`OrientationTable.to_pandas`, VQF for fusion, imported when
called).
"""

from __future__ import annotations

import dataclasses
import datetime
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..calibration.magnetometer import MagCalibration, calibrate_magnetometer
from ..frames import frame as frame_named
from ..orient.block import OFFLINE_MAX_ROWS, Method, OrientSettings, OrientState, Readings, orient_block, readings
from ..timebase import StepStatistics, as_numbers, seconds_since_first, step_statistics
from ..units import TIME
from .conventions import LogConventions
from .settle import Note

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


@dataclasses.dataclass(frozen=True)
class OrientationTable:
    """An orientation table: column name -> (n,) NumPy array, in output order (see
    :data:`sensorframes.orient.block.ORIENT_COLUMNS`); ``frame`` and ``method`` say what it is."""

    columns: Mapping[str, np.ndarray]
    frame: str
    method: Method
    notes: tuple[Note, ...] = ()
    settings: OrientSettings | None = None  # what it was oriented with (its true north: declination, GPS columns)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        """``np.asarray(table)``: the (n, columns) float64 array of every column, in :attr:`columns`' order
        (``list(table.columns)`` names them); TypeError when a column is not numeric."""
        if copy is False:
            raise ValueError("an OrientationTable's array is always a new array (copy=False cannot be kept)")
        bad = [k for k, v in self.columns.items() if np.asarray(v).dtype.kind not in "biuf"]
        if bad:
            raise TypeError(f"np.asarray(OrientationTable): columns {bad} are not numeric; take them by name")
        out = np.column_stack([np.asarray(v, dtype=np.float64) for v in self.columns.values()]) if self.columns \
            else np.empty((0, 0))
        return out if dtype is None else out.astype(dtype)

    @property
    def quaternion(self) -> np.ndarray:
        """(n, 4) global->sensor quaternions, scalar first, q0 >= 0."""
        return np.stack([self.columns[f"q{k}"] for k in range(4)], axis=-1)

    def to_pandas(self):
        """The table as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.columns.items()})


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """A log's raw columns (by name, as the log holds them) and their settled conventions."""

    conventions: LogConventions
    columns: Mapping[str, np.ndarray]
    label: str = ""
    notes: tuple[Note, ...] = ()

    def _sensor(self, convention) -> np.ndarray | None:
        if convention is None:
            return None
        return np.stack([np.asarray(self.columns[c], dtype=np.float64) for c in convention.columns], axis=-1)

    @property
    def accel(self) -> np.ndarray:
        """(n, 3) accelerometer readings as logged (the log's axes, sign and units)."""
        return self._sensor(self.conventions.accel)

    @property
    def gyro(self) -> np.ndarray | None:
        """(n, 3) gyroscope readings as logged, or None."""
        return self._sensor(self.conventions.gyro)

    @property
    def mag(self) -> np.ndarray | None:
        """(n, 3) magnetometer readings as logged, or None."""
        return self._sensor(self.conventions.mag)

    @property
    def time(self) -> np.ndarray | None:
        """The time column as logged (int64 when exact), or None."""
        return None if self.conventions.time is None else self.columns[self.conventions.time]

    @property
    def seconds(self) -> np.ndarray:
        """Time in float64 seconds since the first sample (ValueError when the unit is not known)."""
        unit = self.conventions.time_unit
        if self.time is None or unit is None:
            raise ValueError("the recording's time unit is not known: give time_units= to read_log")
        return seconds_since_first(self.time, unit.value)

    @property
    def rate_hz(self) -> float:
        """The sample rate (Hz) from the time column's median step (ValueError, saying why, when it has
        none: see :func:`fixed_rate`)."""
        if self.time is None:
            raise ValueError("the recording has no time column: give rate_hz=")
        unit = self.conventions.time_unit.value if self.conventions.time_unit else None
        return fixed_rate(self.time, unit, self.conventions.time)[0]

    def __len__(self) -> int:
        return len(self.columns[self.conventions.accel.columns[0]])

    def __repr__(self) -> str:
        """A short summary: the log, its layout, rows and rate, and each sensor with how it was settled."""
        conv = self.conventions
        try:
            rate = f"{self.rate_hz:.6g} Hz"
        except ValueError:
            rate = "no fixed rate"
        name = os.path.basename(self.label) or "of arrays"
        lines = [f"<Recording {name!r}: {conv.layout} layout, {len(self):,} rows, {rate}"]
        if conv.axes is not None:
            lines.append(f"  axes           {conv.axes.value} ({how_settled(conv.axes)})")
        lines.append(f"  accelerometer  {sensor_line(conv.accel)}")
        for name, sensor in (("gyroscope", conv.gyro), ("magnetometer", conv.mag)):
            lines.append(f"  {name:<13}  {'none' if sensor is None else sensor_line(sensor)}")
        if conv.time is not None:
            unit = (f"{conv.time_unit.value} ({how_settled(conv.time_unit)})" if conv.time_unit is not None
                    else "unit not known")
            lines.append(f"  time           {conv.time!r} in {unit}")
        return "\n".join(lines) + ">"

    def readings(self, frame: str = "ned", *, mag_cal=None) -> Readings:
        """The readings in ``frame``'s sensor axes and accelerometer sign: accelerometer in g,
        magnetometer in uT (``"unknown"`` when the log does not say: only its direction is
        meaningful; calibrated first by ``mag_cal``), gyroscope in its own units."""
        return readings(self.conventions, self.columns, frame_named(frame), mag_cal=mag_cal)

    def calibrate_magnetometer(self, model: int | str = "auto", *, rate_hz: float | None = None,
                               **fit: Any) -> MagCalibration:
        """A magnetometer calibration fitted on this log and judged by the log's own evidence.

        :func:`sensorframes.calibrate_magnetometer` on the raw magnetometer, with what the recording
        knows: the accelerometer and gyroscope turned into the magnetometer's raw axes (the inverse of
        its arrangement) with their units, the sample rate (``rate_hz``, else the time column's median
        step; without either the gyroscope's figures are unavailable), and the field model where and
        when the log was recorded (WMM2025 or IGRF-14; today's field without a date), as ``orient
        --mag-cal auto`` does. The result is in the magnetometer's units: pass it as ``mag_cal=`` to
        :meth:`orient` or ``sensorframes.report.page``.

        Parameters
        ----------
        model : {"auto", 4, 7, 10}
        rate_hz : float, optional
            Sample rate in Hz (> 0).
        **fit
            The other keywords of :func:`sensorframes.calibrate_magnetometer` (``max_iterations``,
            ``robust``, ``field_range``, ``min_coverage``, ``window_s``).

        Raises
        ------
        CalibrationRefused
            ``model="auto"`` and no model is kept (``.refusals`` say why for each).
        ValueError
            No magnetometer, or its units are not known (give ``mag_units=`` to read_log).
        """
        conv = self.conventions
        if conv.mag is None:
            raise ValueError("the recording has no magnetometer")
        if conv.mag.units.value == "unknown":
            raise ValueError("the magnetometer's units are not known: give mag_units= to read_log")
        gyro = self.gyro if conv.gyro is not None and conv.gyro.units is not None else None
        if gyro is not None and rate_hz is None and self.time is not None:
            try:
                rate_hz = self.rate_hz
            except ValueError:  # a time unit not known, or steps too irregular: no gyroscope figures
                rate_hz = None
        found = conv.field_model()
        return calibrate_magnetometer(
            self.mag, model, accel=conv.to_magnetometer_axes(self.accel), accel_units=conv.accel.units.value,
            gyro=None if gyro is None or rate_hz is None else conv.to_magnetometer_axes(gyro),
            gyro_units=conv.gyro.units.value if gyro is not None else "deg/s", rate_hz=rate_hz,
            field_model=None if found is None else found[:2], units=conv.mag.units.value, **fit)

    def method_of(self, method: str | None) -> Method:
        """``method`` as a :class:`~sensorframes.orient.block.Method`; None: VQF with a gyroscope, else the eCompass."""
        if method is not None:
            return Method(method)
        return Method.VQF if self.conventions.gyro is not None else Method.ECOMPASS

    def orient(self, *, frame: str = "ned", method: str | None = None, continuous: bool = False,
               rate_hz: float | None = None, lpf: float | None = None, mag_cal=None,
               declination: float | None = None, date: datetime.date | None = None,
               linear_acceleration: bool = False, vqf_state: bool = False) -> OrientationTable:
        """The orientation table, the same columns and values as ``sensorframes orient``.

        Parameters
        ----------
        frame : a name of :data:`sensorframes.FRAMES` (the output system).
        method : "vqf" (the default with a gyroscope), "vqf-offline" or "ecompass" (the default without).
        continuous : continuous angle traces (no wrap-around jumps).
        rate_hz : sample rate in Hz; default from the time column (fusion and ``lpf`` need it).
        lpf : eCompass low-pass coefficient in (0, 1].
        mag_cal : a :class:`~sensorframes.MagCalibration` of the raw magnetometer.
        declination : degrees east of true north, adding ``declination`` and ``true_heading``. Without it,
            the field model's declination at the log's one known place on its date (or ``date``), as the
            command line does, or per row from the log's GPS columns.
        linear_acceleration : add ``lin_ax, lin_ay, lin_az`` (the frame's sensor axes) and ``earth_ax, earth_ay,
            earth_az`` (its earth axes), gravity removed, m/s², kinematic sign
            (:data:`~sensorframes.orient.block.ACCELERATION_COLUMNS`); fused methods only.
        vqf_state : add VQF's gyroscope bias estimate and its sigma (deg/s), rest and magnetic disturbance
            detection (:data:`~sensorframes.orient.block.VQF_STATE_COLUMNS`); fused methods only.
        """
        settings = self.orient_settings(frame=frame, method=method, continuous=continuous, rate_hz=rate_hz, lpf=lpf,
                                        mag_cal=mag_cal, declination=declination, date=date,
                                        linear_acceleration=linear_acceleration, vqf_state=vqf_state)
        conv, chosen = self.conventions, settings.method
        passthrough = ((conv.time,) if conv.time else ()) + (conv.gyro.columns if conv.gyro else ())
        out, _ = orient_block(conv, settings, self.columns, OrientState(), passthrough)
        return OrientationTable({k: np.asarray(v) for k, v in out.items()}, settings.frame, chosen, settings=settings)

    def orient_settings(self, *, frame: str = "ned", method: str | None = None, continuous: bool = False,
                        rate_hz: float | None = None, lpf: float | None = None, mag_cal=None,
                        declination: float | None = None, date: datetime.date | None = None,
                        linear_acceleration: bool = False, vqf_state: bool = False) -> OrientSettings:
        """How :meth:`orient` orients this recording (its keywords): the method, the rate (Hz, from the
        time column unless given), the declination (deg); a live stream's first rows settle its batches so."""
        conv = self.conventions
        chosen = self.method_of(method)
        if chosen.fused and conv.gyro is None:
            raise ValueError(f"method {chosen.value!r} needs a gyroscope; this recording has none")
        if chosen is Method.VQF_OFFLINE and len(self) > OFFLINE_MAX_ROWS:
            raise ValueError(f"method 'vqf-offline' takes at most {OFFLINE_MAX_ROWS:,} rows; use 'vqf'")
        if (chosen.fused or lpf) and rate_hz is None:
            rate_hz = self.rate_hz
        when = date if date is not None else (conv.date.value if conv.date else None)
        if (declination is None and conv.mag is not None and conv.position is not None and not conv.position_columns
                and when is not None):
            declination = place_declination(conv.position.value, when)
        return OrientSettings(frame=frame_named(frame).name, method=chosen, continuous=continuous,
                              rate_hz=rate_hz, lpf=lpf, mag_cal=mag_cal, declination=declination,
                              position_columns=conv.position_columns if declination is None else None,
                              date=when, linear_acceleration=linear_acceleration, vqf_state=vqf_state)


def sensor_line(sensor) -> str:
    """One sensor of a :class:`~sensorframes.log.conventions.LogConventions`: its columns, then each
    settled fact (units, sign, arrangement) and where it came from (the evidence is in ``conventions``)."""
    facts = [f"{what.format(fact.value)} ({how_settled(fact)})" for what, fact in
             (("{}", sensor.units), ("{}-positive", sensor.sign), ("arranged {}", sensor.arrangement))
             if fact is not None]
    return ", ".join(map(repr, sensor.columns)) + "; " + ("; ".join(facts) if facts else "units not settled")


def how_settled(fact) -> str:
    """A settled fact's origin, with its confidence when the data told it."""
    return fact.origin.value + (f" {fact.confidence:.2f}" if fact.confidence is not None else "")

def place_declination(position: tuple[float, float, float], date: datetime.date) -> float | None:
    """The field model's declination (deg, east positive) at ``position`` (latitude and longitude in
    degrees, altitude in km) on ``date``; None where no model covers the date, none is installed or
    the place is in its blackout zone (``true_heading`` is then not computed)."""
    from .. import geomag

    lat, lon, alt_km = position
    try:
        d = float(geomag.declination_or_nan(lat, lon, alt_km, date))
    except (ImportError, ValueError):
        return None
    return d if np.isfinite(d) else None
