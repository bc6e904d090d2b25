"""``inspect``: a log's units and conventions told from its data, and what ``orient`` takes from it.

The log's columns are found by its layout (:mod:`.layouts`) or by flags; at most
:data:`SAMPLE_ROWS` rows from the start are read (bounded time and memory) and handed to
:func:`sensorframes.inspect_arrays`. The magnetic hemisphere, which the accelerometer sign rests
on, comes from ``--location``, from the log's GPS columns or from a Sensor Logger ``Location.csv``
(through the WMM inclination when the geomag extra is installed, else the latitude's sign where
|latitude| >= 30 deg); otherwise north is assumed and said.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import warnings
from collections.abc import Sequence

import numpy as np

import sensorframes as sf

from ..errors import DataError, UsageError
from ..readers.layouts import AmbiguousColumns, quaternion_columns, recognise, time_column, time_unit
from ..readers.read import Reader
from . import magnetic
from .orient import split_names

SAMPLE_ROWS = 200_000
"""Rows read from the start of a log for inspection."""
LATITUDE_NAMES = ("latitude", "lat", "locationlatitude(wgs84)", "latitude (°)", "gps_lat")
LONGITUDE_NAMES = ("longitude", "lon", "lng", "locationlongitude(wgs84)", "longitude (°)", "gps_lon")
STRONG = sf.inspection.STRONG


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


def _by_name(names: Sequence[str], wanted: Sequence[str]) -> str | None:
    lower = {n.lower(): n for n in names}
    return next((lower[w] for w in wanted if w in lower), None)


def find_columns(names: Sequence[str], *, accel=None, gyro=None, mag=None, quat=None, time=None,
                 label: str = "input") -> LogColumns:
    """The sensor columns of a header: the recognised layout's, overridden by flags (``"A,B,C"``)."""
    try:
        hit = recognise(names, require=("accel",))
    except AmbiguousColumns as exc:
        raise UsageError(f"{label}: {exc}; name the columns with --accel X,Y,Z --mag X,Y,Z") from None
    layout, cols = hit if hit is not None else (None, {})
    a = split_names(accel, 3, "--accel") or (cols["accel"][0] if "accel" in cols else None)
    if a is None:
        raise UsageError(f"{label}: no accelerometer columns recognised; columns found: "
                         f"{', '.join(repr(n) for n in names)}; name them with --accel X,Y,Z (and --gyro, --mag)")
    out = LogColumns(layout.name if layout is not None and accel is None else "columns", tuple(a))
    if layout is not None and accel is None and mag is None:
        out.mag_axes = layout.mag_axes  # the layout's documented convention (None: not implied)
    out.gyro = split_names(gyro, 3, "--gyro") or (cols["gyro"][0] if "gyro" in cols else None)
    out.mag = split_names(mag, 3, "--mag") or (cols["mag"][0] if "mag" in cols else None)
    out.quat = split_names(quat, 4, "--quat") or quaternion_columns(names)
    out.time = time if time is not None else time_column(names)
    for sensor, flag in (("accel", accel), ("gyro", gyro), ("mag", mag)):
        if flag is None and sensor in cols and all(cols[sensor][1]) and len(set(cols[sensor][1])) == 1:
            out.header_units[sensor] = cols[sensor][1][0]
    lat, lon = _by_name(names, LATITUDE_NAMES), _by_name(names, LONGITUDE_NAMES)
    out.location = (lat, lon) if lat and lon else None
    named = (*out.accel, *(out.gyro or ()), *(out.mag or ()), *(out.quat or ()), *((out.time,) if out.time else ()))
    for name in named:
        if name not in names:
            raise UsageError(f"{label}: no column {name!r}; columns found: {', '.join(repr(n) for n in names)}")
    return out


def _time_values(chunks: list) -> np.ndarray | None:
    """The time column of the sample as int64 (exact) or float64; None when it is text."""
    import pyarrow as pa

    parts = []
    for arr in chunks:
        typ = arr.type if hasattr(arr, "type") else None
        if typ is not None and not (pa.types.is_integer(typ) or pa.types.is_floating(typ)):
            return None
        parts.append(np.asarray(arr.to_numpy(zero_copy_only=False) if typ is not None else arr))
    values = np.concatenate(parts)
    return values.astype(np.int64) if np.issubdtype(values.dtype, np.integer) else values.astype(np.float64)


def read_sample(reader: Reader, cols: LogColumns, limit: int = SAMPLE_ROWS) -> tuple[dict, int, bool, list]:
    """(arrays by column, rows read, whole log read, malformed rows skipped) from the first ``limit`` rows.

    Malformed rows are left out of the sample (the command reading the whole log reports them)."""
    numeric = list(dict.fromkeys([*cols.accel, *(cols.gyro or ()), *(cols.mag or ()), *(cols.quat or ()),
                                  *(cols.location or ())]))
    passthrough = [cols.time] if cols.time and cols.time not in numeric else []
    parts: dict[str, list] = {n: [] for n in numeric + passthrough}
    rows, complete, skipped = 0, True, []
    try:
        for chunk in reader.chunks(numeric, passthrough, on_error="skip", on_skip=skipped.append):
            take = min(chunk.rows, limit - rows)
            for n in parts:
                parts[n].append(chunk.columns[n][:take])
            rows += take
            if rows >= limit:
                complete = False
                break
    except DataError:
        if skipped:  # every row was malformed: the first one is the news, not "no data rows"
            raise skipped[0].as_error() from None
        raise
    out = {n: np.concatenate(v) for n, v in parts.items() if n in numeric}
    if passthrough:
        out[cols.time] = _time_values(parts[cols.time])
    return out, rows, complete, skipped


def hemisphere_of(location: tuple[float, float] | None, source: str) -> tuple[str | None, str]:
    """("north"|"south"|None, how it was told) for a (lat, lon) in degrees."""
    if location is None:
        return None, "not given: northern magnetic hemisphere assumed (give --location LAT,LON)"
    lat, lon = location
    try:
        # the inclination's sign at a place moves by years only within a few degrees of the magnetic equator
        incl = float(sf.geomag.field(lat, lon, 0.0, _dt.date.today()).inclination)
        if abs(incl) >= 5:
            return ("north" if incl > 0 else "south"), \
                f"{source} ({lat:.4g}, {lon:.4g}): WMM inclination {incl:.1f} deg"
        return None, f"{source} ({lat:.4g}, {lon:.4g}) is on the magnetic equator (inclination {incl:.1f} deg)"
    except ImportError:
        if abs(lat) >= 30:
            return ("north" if lat > 0 else "south"), f"{source} latitude {lat:.4g} (far from the magnetic equator)"
        return None, f"{source} latitude {lat:.4g} is near the magnetic equator and the geomag extra is not " \
                     'installed (pip install "sensorframes[geomag]"): northern hemisphere assumed'


def parse_location(text: str | None) -> tuple[float, float] | None:
    """``--location`` as (lat, lon) for the hemisphere (:func:`.magnetic.parse_location` reads it)."""
    return None if text is None else magnetic.parse_location(text)[:2]


def _sample_location(data: dict, cols: LogColumns) -> tuple[float, float] | None:
    if cols.location is None:
        return None
    lat, lon = (np.nanmedian(data[c]) if np.isfinite(data[c]).any() else np.nan for c in cols.location)
    return (float(lat), float(lon)) if np.isfinite(lat) and np.isfinite(lon) else None


def _sign_with_axes(a, accel: np.ndarray, mag: np.ndarray, mag_axes: str, hemisphere: str | None) -> None:
    """Redo the accelerometer sign with the magnetometer in the accelerometer's axes as documented."""
    found = sf.inspection.infer_accelerometer(accel, mag @ sf.inspection.remap_matrix(mag_axes).T,
                                              hemisphere=hemisphere)
    a.sign, a.sign_confidence = found.sign, found.sign_confidence
    a.evidence["sign"] = dict(found.evidence.get("sign", {}), mag_axes_documented=mag_axes)
    known = [c for v, c in ((a.units, a.units_confidence), (a.sign, a.sign_confidence)) if v is not None]
    a.confidence = min(known) if known else 0.0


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


def inspect_reader(reader: Reader, cols: LogColumns, location: tuple[float, float] | None = None,
                   limit: int = SAMPLE_ROWS) -> Findings:
    """Read the sample of an open log and inspect it."""
    data, rows, complete, skipped = read_sample(reader, cols, limit)
    source = "--location"
    if location is None and (found := _sample_location(data, cols)) is not None:
        location, source = found, "GPS columns " + ",".join(cols.location)
    if location is None and "location" in reader.meta:
        location, source = reader.meta["location"], "Location.csv"
    hemisphere, how = hemisphere_of(location, source)

    def stack(names):
        return None if not names else np.stack([data[n] for n in names], axis=-1)

    time = data.get(cols.time) if cols.time else None
    notes = tuple(reader.notes)
    if time is not None and len(time) < 3:
        notes += (f"time column {cols.time!r}: fewer than 3 rows, not inspected",)
        time = None
    try:
        with warnings.catch_warnings():  # empty-slice means of samples with nothing finite: reported as undetermined
            warnings.simplefilter("ignore", RuntimeWarning)
            insp = sf.inspect_arrays(time, stack(cols.accel), stack(cols.gyro), stack(cols.mag), stack(cols.quat),
                                     hemisphere=hemisphere, time_unit=time_unit(cols.time))
    except ValueError as exc:  # e.g. a time column that is not 1-D numbers
        raise DataError(f"cannot inspect the data: {exc}", reader.label) from None
    if cols.mag_axes is not None and insp.accelerometer is not None and insp.magnetometer is not None \
            and insp.magnetometer.remap_confidence < STRONG:
        _sign_with_axes(insp.accelerometer, stack(cols.accel), stack(cols.mag), cols.mag_axes, hemisphere)
        notes += (f"magnetometer axes {cols.mag_axes} as the {cols.layout} layout documents them",)
    if skipped:
        notes += (f"{len(skipped)} malformed rows left out of the sample, the first: {skipped[0].as_error()}",)
    if cols.time and time is None:
        notes += (f"time column {cols.time!r} holds text: its unit and rate are not inspected",)
    total = rows if complete else reader.size if reader.format in ("parquet", "table") else None
    return Findings(insp, cols, rows, complete, hemisphere, how, notes, data, total)


@dataclasses.dataclass
class Evidence:
    """What ``orient`` may take from the data: (value, confidence, why) per convention, or None."""

    accel_units: tuple | None
    mag_units: tuple | None
    mag_axes: tuple | None
    accel_sign: tuple | None
    time_units: str | None
    gyro_units: tuple | None = None


def _sign_why(found, hemisphere_source: str) -> str:
    ev = found.evidence.get("sign", {})
    if found.sign is None:
        return ev.get("reason", "no magnetometer")
    return (f"median cos(a, m) {ev['median_cos_accel_mag']:.2f}; magnetic hemisphere {hemisphere_source}")


def evidence_of(f: Findings, mag_axes: str | None = None) -> Evidence:
    """The :class:`Evidence` of an inspection; ``mag_axes`` (settled by a flag or the layout) puts the
    magnetometer in the accelerometer's axes before the dip gives the sign."""
    insp = f.inspection
    a, m, t = insp.accelerometer, insp.magnetometer, insp.time
    accel_units = mag_units = axes = sign = None
    if a is not None:
        norm = a.evidence.get("norm_at_rest")
        accel_units = (a.units, a.units_confidence, a.evidence.get("reason") or f"|a| at rest {norm:.4g}")
        sign = (a.sign, a.sign_confidence, _sign_why(a, f.hemisphere_source))
    if m is not None:
        strength = m.evidence.get("units", {}).get("field_strength")
        why = m.evidence.get("units", {}).get("reason") or f"|m| {strength:.4g}"
        mag_units = (m.units, m.units_confidence, why)
        rm = m.evidence.get("remap", {})
        axes = (m.remap, m.remap_confidence, rm.get("reason") or
                f"dip spread {rm.get('best_dip_spread_deg', float('nan')):.2f} deg vs "
                f"{rm.get('second_dip_spread_deg', float('nan')):.2f} deg for {rm.get('second')}")
        if mag_axes is not None and a is not None and f.columns.mag:
            raw = np.stack([f.data[c] for c in f.columns.mag], axis=-1)
            acc = np.stack([f.data[c] for c in f.columns.accel], axis=-1)
            found = sf.inspection.infer_accelerometer(acc, raw @ sf.inspection.remap_matrix(mag_axes).T,
                                                      hemisphere=f.hemisphere)
            sign = (found.sign, found.sign_confidence, _sign_why(found, f.hemisphere_source))
    time_units = t.unit if t is not None and t.unit and t.confidence >= STRONG else None
    g = insp.gyroscope
    gyro_units = None
    if g is not None:
        scale = f"{g.scale:.4g} rad/s per unit" if g.scale is not None else "no fit"
        gyro_units = (g.units, g.confidence, g.evidence.get("reason") or f"gravity turns at {scale}")
    return Evidence(accel_units, mag_units, axes, sign, time_units, gyro_units)


def orient_evidence(path, *, location: tuple[float, float] | None = None, delimiter: str | None = None,
                    limit: int = SAMPLE_ROWS):
    """The ``evidence`` callable :func:`~sensorframes.cli.orient.orient_layout` takes, for the log at ``path``."""

    def evidence(accel, mag, gyro, time, mag_axes):
        with Reader(path, delimiter=delimiter) as reader:
            cols = LogColumns("columns", tuple(accel), tuple(gyro) or None, tuple(mag), None, time)
            try:
                found = inspect_reader(reader, cols, location, limit)
            except DataError as exc:  # nothing told: orient then needs every flag, and says why
                why = (None, 0.0, f"the data could not be inspected: {exc.message}")
                return Evidence(why, why, why, why, None)
        return evidence_of(found, mag_axes)

    return evidence
