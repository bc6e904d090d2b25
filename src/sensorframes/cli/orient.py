"""``orient``: the arguments as given conventions, the log settled once, and the table command it runs.

Arguments -> :class:`~sensorframes.log.conventions.Given` (:func:`given_of`) -> one sample of the
log, read once (:meth:`~sensorframes.readers.log.LogSource.sample`) -> settled once
(:func:`~sensorframes.log.conventions.settle_conventions`) -> an :class:`OrientSpec`, whose
:meth:`~OrientSpec.chunk` is :func:`sensorframes.orient.block.orient_block`, the very function
:meth:`sensorframes.Recording.orient` runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import DataError, UsageError
from ..frames import ANDROID, DIRECTION_NAMES, Frame
from ..frames import frame as frame_named
from ..log import settle
from ..log.conventions import Given, LogConventions, check_arrangement, check_axes, settle_conventions
from ..log.recording import fixed_rate
from ..orient.block import (
    ACCELERATION_COLUMNS,
    HEADING_COLUMNS,
    ORIENT_COLUMNS,
    VQF_STATE_COLUMNS,
    Method,
    OrientSettings,
    OrientState,
    orient_block,
)
from ..readers.cells import delimiter_hint
from ..readers.log import LogSource, sensor_columns
from ..units import ANGULAR_RATE, TIME, convert
from . import magnetic
from .timecheck import TimeWatch

METHODS = tuple(m.value for m in Method)
"""``--method`` choices."""
MAX_RATE_HZ = 1e6
"""The highest ``--rate`` accepted (an IMU samples at a few kHz at most)."""


def split_names(cols: str | None, n: int, flag: str) -> tuple[str, ...] | None:
    """``"a,b,c"`` as ``n`` column names; a :class:`UsageError` naming ``flag`` otherwise."""
    if cols is None:
        return None
    names = tuple(c.strip() for c in cols.split(","))
    if len(names) != n:
        raise UsageError(f"{flag} takes {n} comma-separated column names, got {len(names)}: {cols!r}")
    return names


def given_of(args) -> Given:
    """What the flags of ``orient`` (or ``inspect``, ``calibrate``) state about the log."""
    def arg(name):
        return getattr(args, name, None)

    try:
        axes = check_axes(arg("axes")) if arg("axes") else None
    except ValueError as exc:  # a bad --axes is bad usage (exit 2), not bad data
        raise UsageError(f"--axes: {exc}") from None
    try:
        arrangement = check_arrangement(arg("mag_axes")) if arg("mag_axes") else None
    except ValueError as exc:
        raise UsageError(f"--mag-axes: {exc}") from None
    location = magnetic.parse_location(arg("location")) if arg("location") else None
    date = magnetic.parse_date(arg("date")) if arg("date") else None
    return Given(accel=split_names(arg("accel"), 3, "--accel"), gyro=split_names(arg("gyro"), 3, "--gyro"),
                 mag=split_names(arg("mag"), 3, "--mag"), time=arg("time"), axes=axes,
                 accel_sign=arg("accel_sign"), accel_units=arg("accel_units"), gyro_units=arg("gyro_units"),
                 mag_units=arg("mag_units"), mag_axes=arrangement, time_units=arg("time_units"),
                 location=location, date=date)


@dataclasses.dataclass(frozen=True)
class OrientSpec:
    """``orient`` as a table command: the log's settled conventions, how it is oriented, what was decided.

    ``mag_cal_auto``: the calibration is fitted by :meth:`prepare` on a pass over the log (or the raw
    magnetometer kept, with a note, when the evidence refuses every model); ``mag_cal_file``: the path of
    ``--mag-cal FILE``, whose calibration :meth:`prepare` scores on the log (a warning when it does not help);
    ``evidence_rate``: the sample rate (Hz) the gyroscope's evidence uses, None when not known.
    ``time_step``: the median step (the time column's unit) the sample rate was read from; the pass
    then checks every step of the log against it (:meth:`time_watch`).
    """

    conventions: LogConventions
    settings: OrientSettings
    notes: tuple[settle.Note, ...] = ()
    mag_cal_auto: bool = False
    time_step: float | None = None
    mag_cal_file: str | None = None
    evidence_rate: float | None = None

    def time_watch(self, label: str) -> TimeWatch | None:
        """What checks the whole log's time steps during the pass, when the rate was read from them."""
        if self.time_step is None or self.time_column is None:
            return None
        unit = self.conventions.time_unit.value if self.conventions.time_unit else None
        return TimeWatch(self.time_column, self.time_step, self.settings.rate_hz, label, unit=unit)

    @property
    def time_column(self) -> str | None:
        return self.conventions.time

    @property
    def outputs(self) -> tuple[str, ...]:
        """The input columns written back as they are: time and gyroscope."""
        gyro = self.conventions.gyro.columns if self.conventions.gyro else ()
        return ((self.time_column,) if self.time_column else ()) + tuple(gyro)

    @property
    def computed(self) -> tuple[str, ...]:
        s = self.settings
        return (ORIENT_COLUMNS + HEADING_COLUMNS + (ACCELERATION_COLUMNS if s.linear_acceleration else ())
                + (VQF_STATE_COLUMNS if s.vqf_state else ()))

    @property
    def numeric(self) -> tuple[str, ...]:
        c = self.conventions
        fused = c.gyro.columns if c.gyro and self.settings.method.fused else ()
        position = self.settings.position_columns or ()
        mag = c.mag.columns if c.mag else ()
        return tuple(dict.fromkeys((*c.accel.columns, *mag, *fused, *position)))

    @property
    def passthrough(self) -> tuple[str, ...]:
        gyro = self.conventions.gyro.columns if self.conventions.gyro and not self.settings.method.fused else ()
        return ((self.time_column,) if self.time_column else ()) + tuple(gyro)

    @property
    def stateful(self) -> bool:
        return self.settings.stateful

    @property
    def whole_file(self) -> bool:
        return self.settings.method is Method.VQF_OFFLINE

    def describe(self) -> str:
        return f"{self.conventions.describe()} -> frame {self.settings.frame}"

    def chunk(self, columns: dict, state: OrientState | None):
        return orient_block(self.conventions, self.settings, columns, state, self.outputs)

    def prepare(self, source: LogSource) -> tuple[OrientSpec, list[settle.Note]]:
        """What must be known before the first chunk, on a pass over the log: ``--mag-cal auto`` fitted and
        kept on the evidence (or not), ``--mag-cal FILE`` scored; their typed notes."""
        if self.mag_cal_auto:
            cal, notes = magnetic.auto(source.reader, self.conventions, self.evidence_rate)
        elif self.mag_cal_file is not None:
            cal = self.settings.mag_cal
            notes = magnetic.score(source.reader, self.conventions, cal, self.evidence_rate, self.mag_cal_file)
        else:
            return self, []
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, mag_cal=cal),
                                   mag_cal_auto=False, mag_cal_file=None), notes

    def summary_lines(self, state: OrientState | None) -> list[str]:
        state = state or OrientState()
        s = self.settings
        if s.method is Method.ECOMPASS:
            if self.conventions.mag is None:
                return ["method:          tilt (accelerometer only: no magnetometer, no gyroscope): roll, pitch and "
                        "tilt; yaw, compass and the quaternion are NaN (the heading is unobservable)"]
            return ["method:          ecompass (accelerometer + magnetometer per sample; no gyroscope)"
                    + (f", low-pass filtered (lpf {s.lpf:g})" if s.lpf else "")]
        if self.conventions.mag is None:
            lines = [f"method:          {s.method.value} (VQF gyro-aided fusion, 6-axis: no magnetometer; tilt from "
                     "gravity, yaw and compass relative to the heading at the first sample, drifting with the "
                     "gyroscope's bias)"]
        else:
            lines = [f"method:          {s.method.value} (VQF gyro-aided fusion, 9-axis; yaw from magnetic north)"]
        lines += filter_lines(state, self.conventions.gyro.units.value, s.frame)
        if s.linear_acceleration:
            lines.append(acceleration_line(frame_named(s.frame), self.conventions.mag is not None))
        lines += disturbance_lines(state, s.rate_hz)
        if state.skipped:
            lines.append(f"not fused:       {state.skipped} rows with a non-finite reading (valid=false)")
        return lines


def filter_lines(state: OrientState, gyro_units: str, frame: str) -> list[str]:
    """VQF's gyroscope bias estimate at the last sample (deg/s, with its standard deviation) and its rest detection."""
    lines = []
    if state.bias is not None:
        b = ", ".join(f"{v:.4f}" for v in convert(state.bias, gyro_units, "deg/s", ANGULAR_RATE))
        sigma = "" if state.bias_sigma is None else \
            f" +- {float(convert(state.bias_sigma, gyro_units, 'deg/s', ANGULAR_RATE)):.4f}"
        lines.append(f"gyro bias:       ({b}){sigma} deg/s, VQF's estimate at the last sample (frame {frame} axes; "
                     "+- its standard deviation, worst direction)")
    if state.fused and state.bias is not None:
        lines.append(f"at rest:         {100 * state.rest / state.fused:.1f}% of the {state.fused} fused samples "
                     "(VQF's rest detection)")
    return lines


def acceleration_line(frame: Frame, mag: bool) -> str:
    """What ``earth_ax, earth_ay, earth_az`` are: the frame's earth axes, named from :attr:`Frame.axes`."""
    axes = ", ".join(DIRECTION_NAMES[letter] for letter in frame.axes.upper())
    heading = "" if mag else " (6-axis: north is the heading at the first sample, drifting)"
    return (f"acceleration:    gravity removed, m/s^2, kinematic sign; lin_a* in the frame's sensor axes, earth_a* "
            f"{axes}{heading}")


def compass_words(frame: Frame) -> tuple[str, str]:
    """Which heading the ``compass`` column of ``frame`` is (section 1.5's ρ), in its sources' words, and
    when it is not the top edge's bearing ("" when it always is).

    In a frame whose outer Euler rotation is about the sensor axis that points north at the identity (ned: x,
    win8: y), the compass is that axis's bearing: the top edge's (the axis a device points with). Otherwise
    (android: the outer rotation is about x, which points east) it is the frame's yaw, which is that bearing
    only when the device lies flat: for android, the legacy ``Sensor.TYPE_ORIENTATION`` azimuth.
    """
    north_axis = int(np.argmax(frame.earth[:, 0]))
    letter = "xyz"[north_axis]
    if frame.outer_axis == north_axis:
        return f"the top edge's bearing (sensor {letter} axis, north at the identity)", ""
    if frame == ANDROID:
        return ("Android's legacy azimuth (Sensor.TYPE_ORIENTATION values[0], the note's yaw, section 3.5)",
                "not the top edge's bearing (SensorManager.getOrientation's azimuth) when tilted")
    return "the frame's yaw", f"not the top edge's bearing (sensor {letter} axis) when tilted"


def disturbance_lines(state: OrientState, rate_hz: float | None) -> list[str]:
    """What VQF's magnetic disturbance flag says: it is set until VQF accepts a reference field (a
    steady field while the device turns), so only the samples after that first acceptance tell."""
    if not state.fused or state.first_clear is None and not state.disturbed:
        return []
    if state.first_clear is None:
        return ["magnetic field:  VQF never accepted a reference field in this log (it needs the field steady "
                "while the device turns): its heading came from the gyroscope and the unconfirmed field "
                "throughout, and its disturbance flag says nothing here"]
    after = state.fused - state.first_clear
    share = 100 * state.disturbed_after / after if after else 0.0
    when = f" ({state.first_clear / rate_hz:.1f} s in)" if rate_hz else ""
    return [f"magnetic field:  VQF accepted a reference field at sample {state.first_clear}{when}; disturbance "
            f"flagged in {share:.1f}% of the {after} samples after it (heading from the gyroscope there)"]


def _method(args, gyro: tuple | None) -> Method:
    if args.method is None:
        return Method.VQF if gyro else Method.ECOMPASS
    method = Method(args.method)
    if method.fused and not gyro:
        raise UsageError(f"--method {method.value} needs gyroscope columns; name them with --gyro X,Y,Z "
                         "(or use --method ecompass)")
    return method


def _check_numbers(args, method: Method) -> None:
    if args.lpf is not None:
        if method.fused:
            raise UsageError("--lpf smooths the eCompass output; it does not apply to --method vqf*")
        if not 0.0 < args.lpf <= 1.0:
            raise UsageError(f"--lpf takes a coefficient in (0, 1], got {args.lpf:g}")
    if args.rate is not None and not (np.isfinite(args.rate) and 0 < args.rate <= MAX_RATE_HZ):
        raise UsageError(f"--rate takes a sample rate in Hz, above 0 and at most {MAX_RATE_HZ:g}, got {args.rate:g}")
    if args.declination is not None and not (np.isfinite(args.declination) and -180 <= args.declination <= 180):
        raise UsageError(f"--declination takes degrees east of true north in [-180, 180], got {args.declination:g}")


def _rate(args, conv: LogConventions, sample, method: Method, label: str) -> tuple[float | None, str | None,
                                                                              float | None]:
    """(the sample rate the filters need, its summary line, the median time step it was read from):
    ``--rate``, else from the sample's time stamps (in the time column's unit, never assumed)."""
    if not (method.fused or args.lpf):
        return None, None, None
    if args.rate is not None:
        return float(args.rate), f"{args.rate:g} Hz (--rate)", None
    what = f"--method {method.value}{' --lpf' if args.lpf else ''}"
    if conv.time is None:
        raise UsageError(f"{what} needs the sample rate and the log has no time column; give --rate HZ "
                         "(or --time NAME)")
    if sample is None:
        raise DataError(f"no row of the time column {conv.time!r} could be read to tell the sample rate; give "
                        "--rate HZ", label)
    t = sample.columns[conv.time]
    if t.dtype == object:
        raise DataError(f"the time column {conv.time!r} holds text, not numbers; give --rate HZ", label)
    if conv.time_unit is None:  # never assumed: a column of sample counts read as seconds is 1 Hz
        raise DataError(f"{what} needs the sample rate, and the unit of the time column {conv.time!r} is not known "
                        "(neither its name nor its steps tell it: see `sensorframes inspect`); give --time-units "
                        f"{'|'.join(TIME.units)} or --rate HZ", label)
    unit = conv.time_unit.value
    try:
        rate, stats = fixed_rate(t, unit, conv.time)
    except ValueError as exc:
        raise DataError(f"{exc}: give --rate HZ (or resample the log)", label) from None
    return rate, (f"{rate:.3f} Hz from {conv.time!r} (median step {TIME.readable(stats.median, unit)}, jitter "
                  f"{100 * stats.jitter:.1f}%, {stats.irregular} irregular steps in the first {stats.steps})"), \
        stats.median


def _north(args, conv: LogConventions) -> tuple[dict, list[str]]:
    """The declination settings (fixed, or per row from GPS columns with a date) and their summary lines."""
    if conv.mag is None:
        if args.declination is not None or (conv.position is not None and conv.position.origin is settle.Origin.FLAG
                                            and conv.date is not None and conv.date.origin is settle.Origin.FLAG):
            raise UsageError("true_heading needs a magnetometer (magnetic north); this log has none")
        return {}, ["compass:         no north (no magnetometer): true_heading is not computed"]
    what, caveat = compass_words(frame_named(args.frame))
    lines = [f"compass:         magnetic north (the horizontal field's direction); {what}"
             + (f", {caveat}" if caveat else "")]
    if args.declination is not None:
        lines.append(f"true_heading:    compass + {args.declination:g} deg (--declination): true north")
        return {"declination": float(args.declination)}, lines
    date = conv.date.value if conv.date else None
    flag_place = conv.position is not None and conv.position.origin is settle.Origin.FLAG
    if flag_place or (conv.position is not None and date is not None and not conv.position_columns):
        if date is None:
            lines.append("true_heading:    not computed: --location without --date (the field changes from year "
                         "to year); give --date YYYY-MM-DD")
            return {}, lines
        lat, lon, alt = conv.position.value
        asked = settle.Origin.FLAG in (conv.position.origin, conv.date.origin)
        try:
            d, model = magnetic.model_declination(lat, lon, alt, date)
        except (UsageError, ImportError) as exc:  # the log's own place: not asked for, so a note
            if asked:
                raise
            lines.append(f"true_heading:    not computed: {exc}")
            return {}, lines
        d = float(d)
        if not np.isfinite(d):
            raise UsageError(f"({lat:g}, {lon:g}): the declination is undefined there (too close to a magnetic "
                             f"pole: {model}'s blackout zone); give --declination DEG")
        where = "--location" if conv.position.origin is settle.Origin.FLAG else conv.position.why
        lines.append(f"true_heading:    compass + {d:.2f} deg ({model} at {lat:.6g}, {lon:.6g}, {alt:g} km from "
                     f"{where}, on {date} from {_said(conv.date)}): true north")
        return {"declination": d}, lines
    if conv.position_columns and date is not None:
        lat, lon = conv.position_columns
        try:
            model = magnetic.model_declination(0.0, 0.0, 0.0, date)[1]
        except (UsageError, ImportError) as exc:  # the log's own GPS columns: not asked for, so a note
            if settle.Origin.FLAG is conv.date.origin:
                raise
            lines.append(f"true_heading:    not computed: {exc}")
            return {}, lines
        lines.append(f"true_heading:    compass + {model} declination at the log's {lat!r}, {lon!r} on {date} "
                     f"(from {_said(conv.date)}): true north")
        return {"position_columns": conv.position_columns, "date": date}, lines
    if conv.position_columns:
        lines.append(f"true_heading:    not computed: the log has {', '.join(conv.position_columns)} but no date; "
                     "give --date YYYY-MM-DD")
    elif conv.position is not None and date is None:
        lines.append("true_heading:    not computed: the log says where it was recorded but not when; give "
                     "--date YYYY-MM-DD (or --declination DEG) for true north")
    return {}, lines


def _said(fact) -> str:
    return "--date" if fact.origin is settle.Origin.FLAG else fact.why


def unknown_layout(source: LogSource) -> str:
    """The refusal for a log whose accelerometer is not recognised: the user's own columns (or, for a
    merged folder or zip, its files), and the flags that name them."""
    files = source.reader.meta.get("files")
    found = (f"files found: {', '.join(files)}" if files else
             "columns found: " + ", ".join(repr(n) for n in source.names) + delimiter_hint(source.names))
    return (f"{source.label}: no accelerometer columns recognised; {found}.\n"
            "  Name the columns with --accel X,Y,Z (optionally --mag X,Y,Z, --gyro X,Y,Z, --time NAME) and give\n"
            "  the device's axes with --axes (a phone is ENU, x-io NWU); what the data cannot tell (units,\n"
            "  accelerometer sign) is asked for by name.")


def orient_spec(args, source: LogSource) -> OrientSpec:
    """Settle ``orient``'s log once and build its :class:`OrientSpec` (see the module notes)."""
    given = given_of(args)
    facts = source.facts(given, require=("accel",))
    cols = sensor_columns(facts, given)
    if "accel" not in cols:
        raise UsageError(unknown_layout(source))
    method = _method(args, cols.get("gyro"))
    _check_numbers(args, method)
    if args.date is not None and given.date is None:
        magnetic.parse_date(args.date)
    if args.mag_cal is not None and "mag" not in cols:
        raise UsageError(f"{source.label}: --mag-cal calibrates a magnetometer and this log has none")
    mag_cal = magnetic.load(args.mag_cal) if args.mag_cal not in (None, "auto") else None
    try:
        sample = source.sample(facts, given)
    except DataError:  # no row could be read: the flags alone settle it, the pass reports the rows
        sample = None
    conv = settle_conventions(facts, given, sample, label=source.label, fused=method.fused,
                              mag_units_needed=args.mag_cal is not None)
    rate, rate_line, step = _rate(args, conv, sample, method, source.label)
    if mag_cal is not None:  # in the log's units (a file saved in others is converted, never applied as it is)
        mag_cal = mag_cal.to_units(conv.mag.units.value)
    north, north_lines = _north(args, conv)
    lines: list[str] = []
    if mag_cal is not None:
        lines.append(f"magnetometer:    calibrated (--mag-cal FILE: model {mag_cal.model}, field "
                     f"{mag_cal.field:.2f} {mag_cal.units}, fit error {mag_cal.fit_error:.2f}%)")
    if rate_line:
        lines.append(f"sample rate:     {rate_line}")
    try:
        settings = OrientSettings(frame=args.frame, method=method, continuous=args.continuous, rate_hz=rate,
                                  lpf=args.lpf, mag_cal=mag_cal, vqf_state=getattr(args, "vqf_state", False),
                                  linear_acceleration=getattr(args, "linear_acceleration", False), **north)
    except ValueError as exc:  # --linear-acceleration or --vqf-state without fusion
        raise UsageError(str(exc)) from None
    notes = conv.notes + tuple(settle.info(line) for line in lines + north_lines)
    evidence_rate = (rate or args.rate or magnetic.sample_rate(conv, sample)) if args.mag_cal is not None else None
    return OrientSpec(conv, settings, notes, mag_cal_auto=args.mag_cal == "auto", time_step=step,
                      mag_cal_file=args.mag_cal if mag_cal is not None else None, evidence_rate=evidence_rate)
