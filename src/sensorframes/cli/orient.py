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
from ..log.conventions import Given, LogConventions, settle_conventions
from ..log.given import GIVEN_FACTS, given_facts
from ..orient import plan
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
from ..orient.plan import Asked, North, NorthKind, Rate
from ..readers.cells import delimiter_hint
from ..readers.log import LogSource, sensor_columns
from ..units import ANGULAR_RATE, TIME, convert
from . import magnetic
from .timecheck import TimeWatch

MAX_RATE_HZ = plan.MAX_RATE_HZ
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
    """What the flags of ``orient`` (or ``inspect``, ``calibrate``) state about the log, checked by the
    core's one validation (:func:`sensorframes.log.given.given_facts`); a bad value is bad usage (exit 2)."""
    values = {f.name: getattr(args, f.name, None) or None for f in GIVEN_FACTS}
    try:
        return given_facts(values)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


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
        return self.settings.method.engine.offline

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
            lines = [f"method:          {s.method.value} ({s.method.engine.words}, 6-axis: no magnetometer; tilt from "
                     "gravity, yaw and compass relative to the heading at the first sample, drifting with the "
                     "gyroscope's bias)"]
        else:
            lines = [f"method:          {s.method.value} ({s.method.engine.words}, 9-axis; yaw from magnetic north)"]
        lines += filter_lines(state, self.conventions.gyro.units.value, s.frame)
        if s.linear_acceleration:
            lines.append(acceleration_line(frame_named(s.frame), self.conventions.mag is not None))
        if s.method.engine.disturbance_flag:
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


def rate_line(rate: Rate) -> str:
    """Where the sample rate came from, for the summary."""
    if rate.given:
        return f"{rate.hz:g} Hz (--rate)"
    stats = rate.steps
    return (f"{rate.hz:.3f} Hz from {rate.column!r} (median step {TIME.readable(stats.median, rate.unit)}, jitter "
            f"{100 * stats.jitter:.1f}%, {stats.irregular} irregular steps in the first {stats.steps})")


def north_lines(north: North, frame: str) -> list[str]:
    """How true north is found (:func:`sensorframes.orient.plan.north_of`), for the summary."""
    if north.kind is NorthKind.NO_MAGNETOMETER:
        return ["compass:         no north (no magnetometer): true_heading is not computed"]
    what, caveat = compass_words(frame_named(frame))
    lines = [f"compass:         magnetic north (the horizontal field's direction); {what}"
             + (f", {caveat}" if caveat else "")]
    kind = north.kind
    if kind is NorthKind.GIVEN:
        lines.append(f"true_heading:    compass + {north.declination:g} deg (--declination): true north")
    elif kind is NorthKind.PLACE_WITHOUT_DATE:
        lines.append("true_heading:    not computed: --location without --date (the field changes from year "
                     "to year); give --date YYYY-MM-DD")
    elif kind is NorthKind.NO_MODEL:
        lines.append(f"true_heading:    not computed: {north.reason}")
    elif kind is NorthKind.MODEL:
        lat, lon, alt = north.place
        lines.append(f"true_heading:    compass + {north.declination:.2f} deg ({north.model} at {lat:.6g}, {lon:.6g}, "
                     f"{alt:g} km from {north.place_from}, on {north.date} from {north.date_from}): true north")
    elif kind is NorthKind.PER_ROW:
        lat, lon = north.columns
        lines.append(f"true_heading:    compass + {north.model} declination at the log's {lat!r}, {lon!r} on "
                     f"{north.date} (from {north.date_from}): true north")
    elif kind is NorthKind.COLUMNS_WITHOUT_DATE:
        lines.append(f"true_heading:    not computed: the log has {', '.join(north.columns)} but no date; "
                     "give --date YYYY-MM-DD")
    elif kind is NorthKind.LOG_PLACE_WITHOUT_DATE:
        lines.append("true_heading:    not computed: the log says where it was recorded but not when; give "
                     "--date YYYY-MM-DD (or --declination DEG) for true north")
    return lines


def asked_of(args, mag_cal=None) -> Asked:
    """What ``orient``'s (or ``report``'s) flags ask of the orientation (``mag_cal``: the calibration read
    from ``--mag-cal FILE``, or ``"auto"``)."""
    return Asked(frame=args.frame, method=args.method, continuous=args.continuous, rate_hz=args.rate, lpf=args.lpf,
                 mag_cal=mag_cal, mag_cal_source=args.mag_cal if mag_cal not in (None, "auto") else None,
                 declination=args.declination, linear_acceleration=getattr(args, "linear_acceleration", False),
                 vqf_state=getattr(args, "vqf_state", False))


def _usage(call, *a, **kw):
    """``call``, its refusal of a value given being bad usage (exit 2)."""
    try:
        return call(*a, **kw)
    except DataError:  # the data cannot tell what is needed (the sample rate): bad data, exit 1
        raise
    except ValueError as exc:
        raise UsageError(str(exc)) from None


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
    """Settle ``orient``'s log once and plan it (:func:`sensorframes.orient.plan.plan_orientation`) into its
    :class:`OrientSpec` (see the module notes)."""
    given = given_of(args)
    facts = source.facts(given, require=("accel",))
    cols = sensor_columns(facts, given)
    if "accel" not in cols:
        raise UsageError(unknown_layout(source))
    method = _usage(plan.method_of, args.method, bool(cols.get("gyro")))
    # a calibration file not read yet is checked as any calibration is (a log without magnetometer refuses it)
    _usage(plan.check_asked, asked_of(args, "auto" if args.mag_cal is not None else None), method,
           magnetometer="mag" in cols, label=source.label)
    if args.date is not None and given.date is None:  # an empty --date is refused, not ignored
        magnetic.parse_date(args.date)
    mag_cal = magnetic.load(args.mag_cal) if args.mag_cal not in (None, "auto") else args.mag_cal
    try:
        sample = source.sample(facts, given)
    except DataError:  # no row could be read: the flags alone settle it, the pass reports the rows
        sample = None
    conv = settle_conventions(facts, given, sample, label=source.label, fused=method.fused,
                              mag_units_needed=args.mag_cal is not None)
    stamps = sample.columns[conv.time] if sample is not None and conv.time is not None else None
    gyro = sample.stack(conv.gyro.columns) if sample is not None and conv.gyro is not None else None
    try:
        planned = _usage(plan.plan_orientation, conv, asked_of(args, mag_cal),
                         stamps=None if sample is None else stamps, label=source.label, gyro=gyro)
    except plan.RateUnknown:
        if source.skipped:  # a malformed row left out of the sample breaks its steps: the row is the news
            raise source.skipped[0].as_error() from None
        raise
    lines: list[str] = []
    cal = planned.mag_cal_given
    if cal is not None:
        lines.append(f"magnetometer:    calibrated (--mag-cal FILE: model {cal.model}, field "
                     f"{cal.field:.2f} {cal.units}, fit error {cal.fit_error:.2f}%)")
    if planned.rate is not None:
        lines.append(f"sample rate:     {rate_line(planned.rate)}")
    north = north_lines(planned.north, planned.settings.frame)
    notes = conv.notes + planned.notes + tuple(settle.info(line) for line in lines + north)
    step = planned.rate.steps.median if planned.rate is not None and planned.rate.steps is not None else None
    return OrientSpec(planned.conventions, planned.settings, notes, mag_cal_auto=planned.mag_cal_auto,
                      time_step=step, mag_cal_file=args.mag_cal if cal is not None else None,
                      evidence_rate=planned.evidence_rate)
