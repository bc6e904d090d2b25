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
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..calibration.magnetometer import MagCalibration, calibrate_magnetometer
from ..calibration.on_log import evidence_inputs, evidence_rows, field_model, fit_auto
from ..frames import frame as frame_named
from ..orient.block import OrientSettings, OrientState, Readings, orient_block, readings
from ..orient.engines import Method
from ..orient.plan import (
    Asked,
    North,
    NorthKind,
    Plan,
    check_asked,
    in_log_units,
    method_of,
    plan_orientation,
    quiet_rate,
)
from ..timebase import seconds_since_first
from .conventions import LogConventions
from .rate import SAMPLE_ROWS, fixed_rate  # noqa: F401 - their home before log.rate
from .settle import Note, info, spell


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

    def readings(self, frame: str = "ned", *, mag_cal: MagCalibration | str | None = None) -> Readings:
        """The readings in ``frame``'s sensor axes and accelerometer sign: accelerometer in g,
        magnetometer in uT (``"unknown"`` when the log does not say: only its direction is
        meaningful; calibrated first by ``mag_cal``, a :class:`~sensorframes.MagCalibration` converted
        into the log's units, or ``"auto"`` as :meth:`orient` fits it), gyroscope in its own units."""
        return readings(self.conventions, self.columns, frame_named(frame), mag_cal=self._calibration(mag_cal))

    def _calibration(self, mag_cal) -> MagCalibration | None:
        """``mag_cal`` checked as :meth:`orient` checks it, in the log's units (``"auto"``: fitted)."""
        check_asked(Asked(mag_cal=mag_cal), Method.ECOMPASS, magnetometer=self.conventions.mag is not None,
                    label=self.label or "input")
        if isinstance(mag_cal, str):
            return self._fit_auto(self.conventions, quiet_rate(self.conventions, self.time))[0]
        return in_log_units(self.conventions, mag_cal)

    def _fit_auto(self, conv: LogConventions, rate_hz: float | None) -> tuple[MagCalibration | None, tuple[Note, ...]]:
        """``mag_cal="auto"``: the calibration the log's evidence keeps (or None), and its notes (``conv``: the
        conventions with the day the orientation was asked for, which the field model is taken on)."""
        self._check_magnetometer()
        cal, notes = fit_auto(self._evidence_rows(), conv, rate_hz)
        return cal, tuple(notes)

    def calibrate_magnetometer(self, model: int | str = "auto", *, rate_hz: float | None = None,
                               **fit: Any) -> MagCalibration:
        """A magnetometer calibration fitted on this log and judged by the log's own evidence.

        :func:`sensorframes.calibrate_magnetometer` on the raw magnetometer, with what the recording
        knows, on the rows ``mag_cal="auto"`` and the command line use
        (:func:`sensorframes.calibration.on_log.evidence_rows`: every row of a log of at most 200,000,
        else an even stride of whole 10,000-row segments): the accelerometer and gyroscope turned into
        the magnetometer's raw axes (the inverse of its arrangement) with their units, the sample rate
        (``rate_hz``, else the time column's median step; without either the gyroscope's figures are
        unavailable), and the field model where and when the log was recorded (WMM2025 or IGRF-14;
        today's field without a date). The result is in the magnetometer's units: pass it as
        ``mag_cal=`` to :meth:`orient` or ``sensorframes.report.page``.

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
        self._check_magnetometer()
        rows = self._evidence_rows()
        if rows.gyro is not None and rate_hz is None:
            rate_hz = quiet_rate(conv, self.time)  # a time unit not known, or irregular steps: no gyroscope figures
        found = field_model(conv)[0]
        return calibrate_magnetometer(rows.mag, model, units=conv.mag.units.value,
                                      **evidence_inputs(rows, rate_hz, found), **fit)

    def _check_magnetometer(self) -> None:
        if self.conventions.mag is None:
            raise ValueError("the recording has no magnetometer")
        if self.conventions.mag.units.value == "unknown":
            raise ValueError(f"the magnetometer's units are not known: give {spell('mag_units')} to read_log")

    def _evidence_rows(self):
        return evidence_rows(lambda names: [self.columns], self.conventions)

    def method_of(self, method: str | None) -> Method:
        """``method`` as a :class:`~sensorframes.orient.engines.Method`; None: VQF with a gyroscope, else the
        eCompass (:func:`sensorframes.orient.plan.method_of`)."""
        return method_of(method, self.conventions.gyro is not None)

    def plan(self, **asked: Any) -> Plan:
        """The :class:`~sensorframes.orient.plan.Plan` of :meth:`orient` with these keywords (what it
        decides, as values: the settings, the sample rate's source, how true north is found)."""
        gyro = self.gyro
        return plan_orientation(self.conventions, Asked(**asked), stamps=self.time, label=self.label or "input",
                                rows=len(self), gyro=None if gyro is None else gyro[:SAMPLE_ROWS])

    def orient(self, *, frame: str = "ned", method: str | None = None, continuous: bool = False,
               rate_hz: float | None = None, lpf: float | None = None, mag_cal: MagCalibration | str | None = None,
               declination: float | None = None, date: datetime.date | str | None = None,
               linear_acceleration: bool = False, vqf_state: bool = False) -> OrientationTable:
        """The orientation table, the same columns and values as ``sensorframes orient``.

        Parameters
        ----------
        frame : a name of :data:`sensorframes.FRAMES` (the output system).
        method : "vqf" (the default with a gyroscope), "vqf-offline", "imufusion" or "ecompass" (the
            default without): :data:`sensorframes.orient.engines.ENGINES`.
        continuous : continuous angle traces (no wrap-around jumps).
        rate_hz : sample rate in Hz, in (0, 1e6]; default from the time column (fusion and ``lpf`` need it).
        lpf : eCompass low-pass coefficient in (0, 1].
        mag_cal : a :class:`~sensorframes.MagCalibration` of the raw magnetometer (converted into the log's
            units when it is in others), or ``"auto"``: fitted on this log and kept when its own evidence says
            it helps (else the raw magnetometer, with a note), as the command line's ``orient`` does.
        declination : degrees east of true north in [-180, 180], adding ``declination`` and ``true_heading``.
            Without it, the field model's declination at the place given to :func:`sensorframes.read_log`
            (which wins over the log's own), else at the log's one known place, on its date (or ``date``),
            or per row from the log's GPS columns, as the command line does.
        date : the day of the recording (``datetime.date`` or ``"YYYY-MM-DD"``), instead of the log's.
        linear_acceleration : add ``lin_ax, lin_ay, lin_az`` (the frame's sensor axes) and ``earth_ax, earth_ay,
            earth_az`` (its earth axes), gravity removed, m/s², kinematic sign
            (:data:`~sensorframes.orient.block.ACCELERATION_COLUMNS`); fused methods only.
        vqf_state : add VQF's gyroscope bias estimate and its sigma (deg/s), rest and magnetic disturbance
            detection (:data:`~sensorframes.orient.block.VQF_STATE_COLUMNS`); VQF only.

        The table's ``notes`` say what was decided; its warnings are issued as Python warnings too.
        """
        planned, settings, notes = self._planned(frame=frame, method=method, continuous=continuous, rate_hz=rate_hz,
                                                 lpf=lpf, mag_cal=mag_cal, declination=declination, date=date,
                                                 linear_acceleration=linear_acceleration, vqf_state=vqf_state)
        issue(notes)
        conv = planned.conventions
        passthrough = ((conv.time,) if conv.time else ()) + (conv.gyro.columns if conv.gyro else ())
        out, _ = orient_block(conv, settings, self.columns, OrientState(), passthrough)
        return OrientationTable({k: np.asarray(v) for k, v in out.items()}, settings.frame, settings.method,
                                notes=notes, settings=settings)

    def orient_settings(self, *, frame: str = "ned", method: str | None = None, continuous: bool = False,
                        rate_hz: float | None = None, lpf: float | None = None,
                        mag_cal: MagCalibration | str | None = None, declination: float | None = None,
                        date: datetime.date | str | None = None, linear_acceleration: bool = False,
                        vqf_state: bool = False) -> OrientSettings:
        """How :meth:`orient` orients this recording (its keywords, the same plan): the method, the rate (Hz,
        from the time column unless given), the declination (deg), the calibration (``"auto"``: fitted); a
        live stream's first rows settle its batches so."""
        return self._planned(frame=frame, method=method, continuous=continuous, rate_hz=rate_hz, lpf=lpf,
                             mag_cal=mag_cal, declination=declination, date=date,
                             linear_acceleration=linear_acceleration, vqf_state=vqf_state)[1]

    def _planned(self, **asked: Any) -> tuple[Plan, OrientSettings, tuple[Note, ...]]:
        """(the plan, its settings with the calibration ``"auto"`` kept, what was decided as notes)."""
        planned = self.plan(**asked)
        settings, notes = planned.settings, ()
        if planned.mag_cal_auto:
            cal, notes = self._fit_auto(planned.conventions, planned.evidence_rate)
            settings = dataclasses.replace(settings, mag_cal=cal)
        return planned, settings, planned.notes + north_notes(planned.north) + notes

    def compare(self, *, quat_order: str | None = None, quat_direction: str | None = None,
                quat_earth: str | None = None, **orient: Any):
        """Our orientation (:meth:`orient`, with ``orient``'s keywords) against the device's own estimate in the
        log, the same figures as ``sensorframes compare``: a :class:`~sensorframes.orient.compare.Comparison`
        (tilt and heading errors in degrees, per stretch; ``.to_json()``). With fusion, VQF's rest detection
        splits the log into still and moving stretches. ``quat_order`` ("wxyz", "xyzw"), ``quat_direction``
        ("sensor->earth", "earth->sensor") and ``quat_earth`` (axis letters) state the estimate's convention
        where neither its layout nor its data tell it. Raises ValueError without an estimate."""
        from .comparison import compare_with_estimate, no_estimate

        if self.conventions.quat is None:
            raise no_estimate(self.label or "the recording")
        table = self.orient(**{"vqf_state": self.method_of(orient.get("method")).engine.state, **orient})
        try:
            seconds = self.seconds
        except ValueError:  # no time unit: the rows at the sample rate the orientation used
            rate = table.settings.rate_hz if table.settings is not None else None
            seconds = np.arange(len(self)) / rate if rate else np.arange(len(self), dtype=float)
        declination = table.settings.declination if table.settings is not None else None
        return compare_with_estimate(self.conventions, self.columns, table.quaternion, table.frame, seconds,
                                     table.columns.get("rest_detected"), declination=declination,
                                     label=self.label or "the recording", quat_order=quat_order,
                                     quat_direction=quat_direction, quat_earth=quat_earth)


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

def north_notes(north: North) -> tuple[Note, ...]:
    """Why ``true_heading`` is not computed, in Python's words (nothing when it is, or cannot be)."""
    give = f"give {spell('date')} (or {spell('declination')})"
    why = {NorthKind.PLACE_WITHOUT_DATE: f"a place without a date (the field changes from year to year); {give}",
           NorthKind.COLUMNS_WITHOUT_DATE: f"the log has {', '.join(north.columns or ())} but no date; {give}",
           NorthKind.LOG_PLACE_WITHOUT_DATE: f"the log says where it was recorded but not when; {give}",
           NorthKind.NO_MODEL: north.reason}.get(north.kind)
    return () if why is None else (info(f"true_heading not computed: {why}", "date"),)


def issue(notes) -> None:
    """The warnings among ``notes`` as Python warnings (``UserWarning``), for a caller who reads no notes."""
    for note in notes:
        if note.is_warning:
            warnings.warn(note.message, UserWarning, stacklevel=3)
