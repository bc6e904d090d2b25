"""``inspect``: a log's units and conventions told from its data, on the same path as ``orient``.

The log's columns come from its format or layout (:meth:`~sensorframes.readers.log.LogSource.facts`)
or from flags; one sample of its first rows (:meth:`~sensorframes.readers.log.LogSource.sample`) is
handed to :func:`sensorframes.inspect_arrays`. The magnetic hemisphere, which the accelerometer sign
rests on, comes from ``--location``, the log's own location (GPS columns, a Sensor Logger
``Location.csv``) as :func:`sensorframes.log.conventions.place_of` finds it; otherwise north is
assumed and said (``orient`` never assumes it).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

import sensorframes as sf

from ..errors import DataError, UsageError
from ..inspection import inspect as inspection
from ..log.conventions import Given, date_of, field_notes, hemisphere_of, place_of, settle_conventions
from ..log.settle import Origin, Settled, Unsettled
from ..readers.cells import delimiter_hint
from ..readers.log import LogSource, sensor_columns
from .orient import given_of, split_names

STRONG = inspection.STRONG


@dataclasses.dataclass
class LogColumns:
    """Where a log's sensors are: column names per sensor (None when absent) and the header's units."""

    layout: str
    accel: tuple[str, ...]
    gyro: tuple[str, ...] | None = None
    mag: tuple[str, ...] | None = None
    quat: tuple[str, ...] | None = None
    time: str | None = None
    header_units: dict[str, str] = dataclasses.field(default_factory=dict)
    location: tuple[str, str] | None = None
    mag_axes: str | None = None


@dataclasses.dataclass
class Findings:
    """An inspection with its context: columns, sample size, hemisphere and how it was told."""

    inspection: object
    columns: LogColumns
    rows: int
    complete: bool
    hemisphere: str | None
    hemisphere_source: str
    notes: tuple[str, ...]
    data: dict
    rows_total: int | None = None
    settled: object = None  # the LogConventions orient settles from the same sample (None: not all settled)
    unsettled: tuple = ()  # what orient would ask for (settle.Missing), when not all settled


def given_of_inspect(args) -> Given:
    """What ``inspect``'s flags state: the columns and the place (the core's one validation)."""
    return given_of(args)


def find_columns(source: LogSource, given: Given, quat: str | None = None):
    """(the :class:`LogColumns` of a log: its layout's, overridden by flags, the layout facts)."""
    facts = source.facts(given, require=("accel",))
    cols = sensor_columns(facts, given)
    if "accel" not in cols:
        raise UsageError(f"{source.label}: no accelerometer columns recognised; columns found: "
                         f"{', '.join(repr(n) for n in source.names)}{delimiter_hint(source.names)}; name them "
                         "with --accel X,Y,Z "
                         "(and --gyro, --mag)")
    named = given.accel is not None
    q = split_names(quat, 4, "--quat") or cols.get("quat")
    if q is not None:
        for name in q:
            if name not in source.names:
                raise UsageError(f"{source.label}: no column {name!r}; columns found: "
                                 f"{', '.join(repr(n) for n in source.names)}")
        facts = dataclasses.replace(facts, columns={**facts.columns, "quat": tuple(q)})
    out = LogColumns("columns" if named else facts.name, cols["accel"], cols.get("gyro"), cols.get("mag"),
                     tuple(q) if q else None, given.time if given.time is not None else facts.time,
                     location=facts.position)
    if not named and given.mag is None:
        out.mag_axes = facts.mag_axes  # the layout's documented convention (None: not implied)
    out.header_units = {s: u for s, u in facts.units.items() if getattr(given, s, None) is None}
    return out, facts


def _sign_with_axes(a, accel: np.ndarray, mag: np.ndarray, mag_axes: str, hemisphere: str | None) -> None:
    """Redo the accelerometer sign with the magnetometer in the accelerometer's axes as documented."""
    found = inspection.infer_accelerometer(accel, inspection.remap_axes(mag, mag_axes),
                                              hemisphere=hemisphere)
    a.sign, a.sign_confidence = found.sign, found.sign_confidence
    a.evidence["sign"] = dict(found.evidence.get("sign", {}), mag_axes_documented=mag_axes)
    known = [c for v, c in ((a.units, a.units_confidence), (a.sign, a.sign_confidence)) if v is not None]
    a.confidence = min(known) if known else 0.0


def _field_check(insp, cols: LogColumns, facts, sample, place) -> tuple[str, ...]:
    """The magnetometer against the field model where the log says it was recorded (a warning line
    when they disagree grossly)."""
    a, m = insp.accelerometer, insp.magnetometer
    if place is None or a is None or m is None or not cols.mag:
        return ()
    sign = facts.accel_sign or (a.sign if a.sign_confidence >= STRONG else None)
    arrangement = cols.mag_axes or (m.remap if m.remap and m.remap_confidence >= STRONG else None)
    units = cols.header_units.get("mag") or m.units or "unknown"
    if sign is None or arrangement is None:
        return ()
    unit = insp.time.unit if insp.time is not None else None
    date = date_of(Given(), facts, sample, Settled(unit, Origin.DATA) if unit else None, insp)
    notes = field_notes(sample, {"accel": cols.accel, "mag": cols.mag}, sign, arrangement, units, place, date)
    return tuple(("warning: " if n.is_warning else "") + n.message for n in notes)


def inspect_source(source: LogSource, cols: LogColumns, facts, given: Given, limit: int) -> Findings:
    """Read the sample of an open log once and inspect it."""
    sample = source.sample(dataclasses.replace(facts, columns={**facts.columns, **{
        k: v for k, v in (("accel", cols.accel), ("gyro", cols.gyro), ("mag", cols.mag), ("quat", cols.quat))
        if v}}), given, limit)
    place, _ = place_of(given, facts, sample)
    if place is None:
        hemisphere, how = None, "not given: northern magnetic hemisphere assumed (give --location LAT,LON)"
    else:
        hemisphere, how = hemisphere_of(place.value[:2], place.why)
    data = dict(sample.columns)
    time = data.get(cols.time) if cols.time else None
    notes = tuple(n.message for n in facts.notes)
    if time is not None and time.dtype == object:
        notes += (f"time column {cols.time!r} holds text: its unit and rate are not inspected",)
        time = None
    elif time is not None and len(time) < 3:
        notes += (f"time column {cols.time!r}: fewer than 3 rows, not inspected",)
        time = None
    try:
        with warnings.catch_warnings():  # empty-slice means of samples with nothing finite: reported as undetermined
            warnings.simplefilter("ignore", RuntimeWarning)
            insp = sf.inspect_arrays(time, sample.stack(cols.accel), sample.stack(cols.gyro), sample.stack(cols.mag),
                                     sample.stack(cols.quat), hemisphere=hemisphere, time_unit=facts.time_unit)
    except ValueError as exc:  # e.g. a time column that is not 1-D numbers
        raise DataError(f"cannot inspect the data: {exc}", source.label) from None
    if cols.mag_axes is not None and insp.accelerometer is not None and insp.magnetometer is not None \
            and insp.magnetometer.remap_confidence < STRONG:
        _sign_with_axes(insp.accelerometer, sample.stack(cols.accel), sample.stack(cols.mag), cols.mag_axes,
                        hemisphere)
        notes += (f"magnetometer axes {cols.mag_axes} as the {cols.layout} layout documents them",)
    notes += _field_check(insp, cols, facts, sample, place)
    if source.skipped:
        notes += (f"{source.skipped_count} malformed rows left out of the sample, the first: "
                  f"{source.skipped[0].as_error()}",)
    reader = source.reader
    total = sample.rows if sample.complete else reader.size if reader.format in ("parquet", "table") else None
    settled, unsettled = settled_for_orient(facts, given, sample, source.label, fused=cols.gyro is not None)
    return Findings(insp, cols, sample.rows, sample.complete, hemisphere, how, notes, data, total, settled, unsettled)


def settled_for_orient(facts, given: Given, sample, label: str, *, fused: bool):
    """(the conventions ``orient`` settles from this sample, with the same flags: one settle feeds both;
    or None and what it would ask for)."""
    try:
        return settle_conventions(facts, given, sample, label=label, fused=fused), ()
    except Unsettled as exc:
        return None, exc.missing
