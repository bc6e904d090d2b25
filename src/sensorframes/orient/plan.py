"""One plan for orienting a log: what the user asked, checked and decided once for every interface.

``sensorframes orient`` and ``report`` (their flags) and :meth:`sensorframes.Recording.orient` and
``report`` (their keywords) state what they want as an :class:`Asked`; :func:`plan_orientation`
takes it with the log's settled :class:`~sensorframes.log.conventions.LogConventions` and its first
time stamps and returns a :class:`Plan`: the :class:`~sensorframes.orient.block.OrientSettings`,
and, as typed values rather than sentences, where the sample rate came from (:class:`Rate`) and how
true north is found (:class:`North`). Each interface renders those in its own words. The decisions
are all here: the default method, which need a gyroscope, the numbers' ranges, the sample rate
(given, else the time column's median step), the calibration (``"auto"`` fitted on the log's
evidence by the caller, one given converted into the log's units), true north (a given
declination; else the field model at a given place, which wins over the log's own; else at the
log's one place; else per row from its GPS columns) and the extra outputs. A gyroscope sampled too
sparsely to integrate (:mod:`sensorframes.orient.sampling`) is not fused by default: the eCompass
orients per sample instead, with a note; a fused method asked for anyway runs with a warning naming
the rate; without a magnetometer to fall back on, the default is refused naming ``method``.

What cannot be meant is refused by name (:func:`~sensorframes.log.settle.spell`): ValueError for a
value given, :class:`RateUnknown` (a :class:`~sensorframes.errors.DataError` and a ValueError) for time
stamps that cannot tell the sample rate.
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import math
import numbers

import numpy as np

from ..calibration.magnetometer import MagCalibration
from ..errors import DataError
from ..frames import FRAMES
from ..frames import frame as frame_named
from ..log.conventions import LogConventions
from ..log.given import date_of
from ..log.rate import SAMPLE_ROWS, fixed_rate
from ..log.settle import Note, Origin, Settled, info, spell, warning
from ..timebase import StepStatistics
from ..units import TIME
from .block import OFFLINE_MAX_ROWS, OrientSettings
from .engines import METHODS, Method
from .sampling import GyroSampling, gyro_sampling


class RateUnknown(DataError, ValueError):
    """The log's time stamps cannot tell the sample rate the filters need: bad data to the command line
    (exit 1), a ValueError to Python, as :meth:`sensorframes.Recording.rate_hz` raises."""


MAX_RATE_HZ = 1e6
"""The highest sample rate accepted (an IMU samples at a few kHz at most)."""


@dataclasses.dataclass(frozen=True)
class Asked:
    """What the user asked of an orientation (None: not asked, decided by the plan).

    ``frame`` a name of :data:`sensorframes.FRAMES`; ``method`` a :class:`Method` or its name;
    ``rate_hz`` the sample rate (Hz, in (0, :data:`MAX_RATE_HZ`]); ``lpf`` the eCompass low-pass
    coefficient in (0, 1]; ``mag_cal`` ``"auto"`` or a :class:`~sensorframes.MagCalibration` of the raw
    magnetometer (``mag_cal_source``: where it was read from, for the notes); ``declination`` degrees east
    of true north in [-180, 180]; ``date`` the day of the recording when it overrides the log's.
    """

    frame: str = "ned"
    method: Method | str | None = None
    continuous: bool = False
    rate_hz: float | None = None
    lpf: float | None = None
    mag_cal: MagCalibration | str | None = None
    mag_cal_source: str | None = None
    declination: float | None = None
    date: datetime.date | str | None = None
    linear_acceleration: bool = False
    vqf_state: bool = False


@dataclasses.dataclass(frozen=True)
class Rate:
    """The sample rate (Hz) the filters use: ``given``, else read from ``column`` (in ``unit``) whose
    first steps have the statistics ``steps``."""

    hz: float
    given: bool
    column: str | None = None
    unit: str | None = None
    steps: StepStatistics | None = None


class NorthKind(enum.Enum):
    """How (or why not) true north is found."""

    NO_MAGNETOMETER = "no magnetometer: no north"
    GIVEN = "the declination given"
    MODEL = "the field model at one place on one day"
    PER_ROW = "the field model at each row's GPS position"
    PLACE_WITHOUT_DATE = "a place given, no date"
    COLUMNS_WITHOUT_DATE = "GPS columns, no date"
    LOG_PLACE_WITHOUT_DATE = "the log's place, no date"
    NO_MODEL = "no field model covers the place and day"
    UNKNOWN = "nothing says where"


@dataclasses.dataclass(frozen=True)
class North:
    """True north: ``kind``, the ``declination`` (deg, east positive) of a fixed one, the ``model`` that
    gave it, the ``place`` (lat, lon deg, alt km) and ``date`` it was taken at and who said each
    (``place_from``, ``date_from``: a parameter's spelling or the log's own source), the GPS ``columns``
    of a per-row one, or the ``reason`` no model gave one."""

    kind: NorthKind
    declination: float | None = None
    model: str | None = None
    place: tuple[float, float, float] | None = None
    place_from: str = ""
    date: datetime.date | None = None
    date_from: str = ""
    columns: tuple[str, str] | None = None
    reason: str = ""


@dataclasses.dataclass(frozen=True)
class Plan:
    """What :func:`plan_orientation` decided: the ``conventions`` (with a date the user gave), the
    ``settings`` to orient with, the :class:`Rate` (None when nothing needs one), the :class:`North`,
    ``mag_cal_auto`` (the caller fits the calibration on the log's evidence and puts it in the settings),
    the calibration given (in the log's units) and the sample rate its evidence uses (``evidence_rate``,
    Hz; None when not known)."""

    conventions: LogConventions
    settings: OrientSettings
    rate: Rate | None
    north: North
    mag_cal_auto: bool = False
    mag_cal_given: MagCalibration | None = None
    evidence_rate: float | None = None
    gyro_sampling: GyroSampling | None = None
    notes: tuple[Note, ...] = ()


def method_of(method: Method | str | None, gyroscope: bool) -> Method:
    """The method asked (by name or :class:`Method`), else VQF with a gyroscope and the eCompass without;
    ValueError listing the methods for an unknown one, or for a fused one without gyroscope."""
    if method is None:
        return Method.VQF if gyroscope else Method.ECOMPASS
    try:
        chosen = Method(method)
    except ValueError:
        raise ValueError(f"{spell('method')}: {method!r} not known; give {spell('method')} "
                         f"{'|'.join(METHODS)}") from None
    if chosen.fused and not gyroscope:
        raise ValueError(f"{spell('method')} {chosen.value} needs gyroscope columns; name them with "
                         f"{spell('gyro')} X,Y,Z (or use {spell('method')} ecompass)")
    return chosen


def _real(value, parameter: str) -> float:
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ValueError(f"{spell(parameter)} takes a number, got {value!r}")
    return float(value)


def check_asked(asked: Asked, method: Method, *, magnetometer: bool, label: str = "input") -> None:
    """The numbers, frame and calibration asked, refused by name when they cannot be meant (before the
    log is read further): ``lpf`` with fusion or outside (0, 1], a rate outside (0, 1e6] Hz, a
    declination outside [-180, 180], a frame not known, a calibration without magnetometer or of
    another type than ``"auto"`` or a :class:`~sensorframes.MagCalibration`."""
    if asked.lpf is not None:
        lpf = _real(asked.lpf, "lpf")
        if method.fused:
            raise ValueError(f"{spell('lpf')} smooths the eCompass output; it does not apply to "
                             f"{spell('method')} vqf*")
        if not 0.0 < lpf <= 1.0:
            raise ValueError(f"{spell('lpf')} takes a coefficient in (0, 1], got {lpf:g}")
    if asked.rate_hz is not None:
        rate = _real(asked.rate_hz, "rate_hz")
        if not (math.isfinite(rate) and 0 < rate <= MAX_RATE_HZ):
            raise ValueError(f"{spell('rate_hz')} takes a sample rate in Hz, above 0 and at most {MAX_RATE_HZ:g}, "
                             f"got {rate:g}")
    if asked.declination is not None:
        d = _real(asked.declination, "declination")
        if not (math.isfinite(d) and -180 <= d <= 180):
            raise ValueError(f"{spell('declination')} takes degrees east of true north in [-180, 180], got {d:g}")
    if not isinstance(asked.frame, str) or asked.frame.lower() not in FRAMES:
        raise ValueError(f"{spell('frame')}: {asked.frame!r} not known; give {spell('frame')} {'|'.join(FRAMES)}")
    cal = asked.mag_cal
    if cal is not None and not (isinstance(cal, MagCalibration) or (isinstance(cal, str) and cal == "auto")):
        raise ValueError(f"{spell('mag_cal')} takes a MagCalibration (from calibrate_magnetometer or "
                         f"MagCalibration.from_dict) or \"auto\", got {cal!r}")
    if cal is not None and not magnetometer:
        raise ValueError(f"{label}: {spell('mag_cal')} calibrates a magnetometer and this log has none")


def rate_of(conv: LogConventions, asked: Asked, method: Method, stamps, label: str) -> Rate | None:
    """The sample rate the filters need (fusion, ``lpf``): the one given, else read from the first
    :data:`~sensorframes.log.recording.SAMPLE_ROWS` time stamps (``stamps``: None when none could be
    read) in the time column's unit, never assumed; None when nothing needs one."""
    if not (method.fused or asked.lpf):
        return None
    if asked.rate_hz is not None:
        return Rate(float(asked.rate_hz), True)
    what = f"{spell('method')} {method.value}{' ' + spell('lpf') if asked.lpf else ''}"
    give = f"give {spell('rate_hz')} HZ"
    if conv.time is None:
        raise ValueError(f"{what} needs the sample rate and the log has no time column; {give} "
                         f"(or {spell('time')} NAME)")
    if stamps is None:
        raise RateUnknown(f"no row of the time column {conv.time!r} could be read to tell the sample rate; {give}",
                        label)
    t = np.asarray(stamps)[:SAMPLE_ROWS]
    if t.dtype == object:
        raise RateUnknown(f"the time column {conv.time!r} holds text, not numbers; {give}", label)
    if conv.time_unit is None:  # never assumed: a column of sample counts read as seconds is 1 Hz
        raise RateUnknown(f"{what} needs the sample rate, and the unit of the time column {conv.time!r} is not known "
                        "(neither its name nor its steps tell it: see `sensorframes inspect`); give "
                        f"{spell('time_units')} {'|'.join(TIME.units)} or {spell('rate_hz')} HZ", label)
    unit = conv.time_unit.value
    try:
        hz, stats = fixed_rate(t, unit, conv.time)
    except ValueError as exc:
        raise RateUnknown(f"{exc}: {give} (or resample the log)", label) from None
    return Rate(hz, False, conv.time, unit, stats)


def quiet_rate(conv: LogConventions, stamps) -> float | None:
    """The sample rate (Hz) of the first time stamps, for a calibration's gyroscope evidence; None when it
    cannot be read (no time column or unit, text, irregular steps)."""
    if stamps is None or conv.time is None or conv.time_unit is None:
        return None
    try:
        return fixed_rate(np.asarray(stamps)[:SAMPLE_ROWS], conv.time_unit.value, conv.time)[0]
    except (ValueError, TypeError):
        return None


def model_declination(lat, lon, alt_km, date: datetime.date) -> tuple[np.ndarray, str]:
    """(the declination in deg, east positive, NaN where the position is missing or unreliable; the name
    of the model: WMM2025 for 2025-2030, IGRF-14 from 1900). A date no model covers, or a model not
    installed, is a ValueError naming ``declination`` (an ImportError naming the extra, for a model not
    installed)."""
    from .. import geomag

    try:
        return geomag.declination_or_nan(lat, lon, alt_km, date), geomag.model_for(date)
    except ImportError as exc:
        raise ImportError(f"{exc}; or give {spell('declination')} DEG") from None
    except ValueError as exc:
        raise ValueError(f"no field model gives the declination: {exc}; give {spell('declination')} DEG") from None


def said(fact: Settled) -> str:
    """Who said a fact: the parameter that gave it (spelled as the interface names it), or the log's source."""
    return fact.why


def north_of(conv: LogConventions, declination: float | None) -> North:
    """How true north is found (see the module notes); ValueError for a north asked that cannot be found."""
    place, date = conv.position, (conv.date.value if conv.date else None)
    if conv.mag is None:
        if declination is not None or (place is not None and place.origin is Origin.FLAG
                                       and conv.date is not None and conv.date.origin is Origin.FLAG):
            raise ValueError("true_heading needs a magnetometer (magnetic north); this log has none")
        return North(NorthKind.NO_MAGNETOMETER)
    if declination is not None:
        return North(NorthKind.GIVEN, float(declination))
    given_place = place is not None and place.origin is Origin.FLAG
    if given_place or (place is not None and date is not None and not conv.position_columns):
        if date is None:
            return North(NorthKind.PLACE_WITHOUT_DATE, place=place.value, place_from=said(place))
        lat, lon, alt = place.value
        try:
            d, model = model_declination(lat, lon, alt, date)
        except (ValueError, ImportError) as exc:  # the log's own place: not asked for, so a note
            if Origin.FLAG in (place.origin, conv.date.origin):
                raise
            return North(NorthKind.NO_MODEL, reason=str(exc))
        d = float(d)
        if not np.isfinite(d):
            raise ValueError(f"({lat:g}, {lon:g}): the declination is undefined there (too close to a magnetic "
                             f"pole: {model}'s blackout zone); give {spell('declination')} DEG")
        return North(NorthKind.MODEL, d, model, place.value, said(place), date, said(conv.date))
    if conv.position_columns and date is not None:
        try:
            model = model_declination(0.0, 0.0, 0.0, date)[1]
        except (ValueError, ImportError) as exc:  # the log's own GPS columns: not asked for, so a note
            if conv.date.origin is Origin.FLAG:
                raise
            return North(NorthKind.NO_MODEL, reason=str(exc))
        return North(NorthKind.PER_ROW, model=model, date=date, date_from=said(conv.date),
                     columns=conv.position_columns)
    if conv.position_columns:
        return North(NorthKind.COLUMNS_WITHOUT_DATE, columns=conv.position_columns)
    if place is not None and date is None:
        return North(NorthKind.LOG_PLACE_WITHOUT_DATE, place=place.value, place_from=said(place))
    return North(NorthKind.UNKNOWN)


def in_log_units(conv: LogConventions, cal: MagCalibration | None) -> MagCalibration | None:
    """A calibration in the units of the log's magnetometer: one saved in others is converted, never applied
    as it is (a uT calibration on gauss readings turns the compass around); ValueError naming ``mag_units``
    when the log's units are not known."""
    if cal is None:
        return None
    if conv.mag is None or conv.mag.units is None or conv.mag.units.value == "unknown":
        raise ValueError(f"{spell('mag_cal')}: the magnetometer's units are not known, so a calibration "
                         f"cannot be applied; give {spell('mag_units')}")
    return cal.to_units(conv.mag.units.value)


def plan_orientation(conv: LogConventions, asked: Asked, *, stamps=None, label: str = "input",
                     rows: int | None = None, gyro=None) -> Plan:
    """The :class:`Plan` of orienting a log whose conventions are ``conv`` as ``asked`` (see the module
    notes). ``stamps``: the log's first time stamps (None: none could be read); ``rows``: its length when
    known (``vqf-offline`` holds the whole log: at most :data:`~sensorframes.orient.block.OFFLINE_MAX_ROWS`);
    ``gyro``: the first gyroscope readings (``(n, 3)`` in its settled units), whose rotation per sample says
    whether fusion can integrate them."""
    method = method_of(asked.method, conv.gyro is not None)
    check_asked(asked, method, magnetometer=conv.mag is not None, label=label)
    if method.engine.offline and rows is not None and rows > OFFLINE_MAX_ROWS:
        raise ValueError(f"{spell('method')} {method.value} takes at most {OFFLINE_MAX_ROWS:,} rows; use "
                         f"{spell('method')} vqf")
    if asked.date is not None:  # the day given now, as a given fact of the log
        conv = dataclasses.replace(conv, date=Settled(date_of(asked.date), Origin.FLAG, spell("date")))
    rate = rate_of(conv, asked, method, stamps, label)
    sampling, notes = None, ()
    if method.fused and rate is not None and gyro is not None and conv.gyro is not None and conv.gyro.units:
        sampling = gyro_sampling(gyro, conv.gyro.units.value, rate.hz)
        method, notes = sparse_gyro_method(sampling, asked, method, magnetometer=conv.mag is not None, label=label)
        rate = rate_of(conv, asked, method, stamps, label) if not method.fused else rate
    cal = in_log_units(conv, asked.mag_cal if isinstance(asked.mag_cal, MagCalibration) else None)
    north = north_of(conv, None if asked.declination is None else float(asked.declination))
    fixed = north.declination if north.kind in (NorthKind.GIVEN, NorthKind.MODEL) else None
    per_row = north.kind is NorthKind.PER_ROW
    settings = OrientSettings(frame=frame_named(asked.frame).name, method=method, continuous=asked.continuous,
                              rate_hz=None if rate is None else rate.hz, lpf=asked.lpf, mag_cal=cal,
                              declination=fixed, position_columns=north.columns if per_row else None,
                              date=north.date if per_row else None,
                              linear_acceleration=asked.linear_acceleration, vqf_state=asked.vqf_state)
    evidence = None
    if asked.mag_cal is not None:
        evidence = rate.hz if rate is not None else quiet_rate(conv, stamps)
    return Plan(conv, settings, rate, north, mag_cal_auto=asked.mag_cal == "auto", mag_cal_given=cal,
                evidence_rate=evidence, gyro_sampling=sampling, notes=notes)


def sparse_gyro_method(sampling: GyroSampling, asked: Asked, method: Method, *, magnetometer: bool,
                       label: str) -> tuple[Method, tuple[Note, ...]]:
    """The method for a gyroscope of this sampling: ``method`` when it can be integrated; else the eCompass
    when neither the method nor a fused output (``linear_acceleration``, ``vqf_state``) was asked for (a
    note), ``method`` with a warning when one was; ValueError naming ``method`` when nothing was asked
    and no magnetometer can stand in."""
    if not sampling.too_sparse:
        return method, ()
    if asked.method is not None or asked.linear_acceleration or asked.vqf_state:  # fusion asked for, or its outputs
        return method, (warning(f"{sampling.describe()}: {method.value} integrates it anyway, and its "
                                "orientation is not to be trusted (give a log sampled faster, or "
                                f"{spell('method')} ecompass)", "method"),)
    if not magnetometer:
        raise ValueError(f"{label}: {sampling.describe()}, too sparse to integrate, and without a magnetometer "
                         f"no eCompass can stand in; give {spell('method')} {method.value} to fuse it anyway")
    return Method.ECOMPASS, (info(f"method ecompass, not fused: {sampling.describe()}, too sparse to integrate "
                                  f"(give {spell('method')} {method.value} to fuse it anyway)", "method"),)
