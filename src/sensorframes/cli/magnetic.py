"""The magnetometer around ``orient`` and ``calibrate``: hard/soft-iron calibration fitted from a log
(or loaded from a saved file) and judged on the log's own evidence, and true north from a declination.

A calibration is fitted on the raw magnetometer columns, in the log's own axes and units, and
applied to them before anything else (:meth:`sensorframes.MagCalibration.apply`). It is fitted and
scored by the library's rule (:func:`sensorframes.calibrate_magnetometer` with ``model="auto"``,
:func:`sensorframes.score_calibration`; docs/calibration.md) on one pass over the log: its
magnetometer, with the accelerometer and gyroscope turned into the magnetometer's axes, the sample
rate and the field model where the log says it was recorded. ``--mag-cal auto`` falls back to the raw
readings with a note when no model is kept; ``calibrate`` refuses; ``--mag-cal FILE`` warns.

The declination (east positive, degrees) is given (``--declination``), or comes from the field model
covering ``--date`` (WMM2025, IGRF-14 before 2025: :func:`sensorframes.geomag.field_at`) at
``--location`` or at the log's latitude/longitude columns; ``true_heading = (compass + declination) mod 360``.
"""

from __future__ import annotations

import dataclasses
import datetime
import json

import numpy as np

import sensorframes as sf

from ..calibration.evidence import PART_S, Verdict
from ..calibration.magnetometer import MIN_COVERAGE, RefusalCause
from ..errors import DataError, UsageError
from ..log import settle
from ..log.recording import fixed_rate
from ..readers.read import Reader

SEGMENT_ROWS = 10_000
"""The pass behind a calibration keeps whole segments of this many consecutive rows (the gyroscope's
evidence needs consecutive samples), an even stride of segments over the whole log."""
EVIDENCE_ROWS = 200_000
"""At most this many rows (whole segments) are kept for a fit and its evidence; the stride of segments
doubles (and the kept rows halve) whenever the buffer fills."""


@dataclasses.dataclass(frozen=True)
class EvidenceRows:
    """The rows a calibration is fitted and scored on, all in the magnetometer's own raw axes.

    ``mag`` (n, 3) raw, in the log's units; ``accel`` (n, 3) in ``accel_units`` and ``gyro`` (n, 3) in
    ``gyro_units`` (right-hand rule), None when not used. Kept segments that do not follow each other
    are separated by a row of NaN, so that no rest run or gyroscope window spans a gap. ``read`` the
    rows the pass read.
    """

    mag: np.ndarray
    accel: np.ndarray | None
    accel_units: str
    gyro: np.ndarray | None
    gyro_units: str
    read: int

    @property
    def kept(self) -> int:
        return int(np.isfinite(self.mag).all(axis=1).sum())


def _segments(reader: Reader, names: tuple[str, ...], on_error: str) -> tuple[np.ndarray, int]:
    """(the kept rows of ``names``, NaN rows between kept segments that do not follow each other, rows read)."""
    kept: dict[int, list[np.ndarray]] = {}
    size, stride, seen = 0, 1, 0
    for chunk in reader.chunks(names, on_error=on_error):
        block = np.stack([np.asarray(chunk.columns[c], dtype=np.float64) for c in names], axis=-1)
        segment = (seen + np.arange(len(block))) // SEGMENT_ROWS
        seen += len(block)
        for s in np.unique(segment[segment % stride == 0]).tolist():
            part = block[segment == s]
            kept.setdefault(s, []).append(part)
            size += len(part)
        while size > EVIDENCE_ROWS:
            stride *= 2
            kept = {s: parts for s, parts in kept.items() if s % stride == 0}
            size = sum(len(p) for parts in kept.values() for p in parts)
    pieces, last = [], None
    gap = np.full((1, len(names)), np.nan)
    for s in sorted(kept):
        if last is not None and s != last + 1:
            pieces.append(gap)
        pieces.extend(kept[s])
        last = s
    return (np.concatenate(pieces) if pieces else np.empty((0, len(names)))), seen


def read_rows(reader: Reader, conv, *, accel: bool = True, gyro: bool = True,
              on_error: str = "skip") -> EvidenceRows:
    """One pass over the log (``conv`` its :class:`~sensorframes.log.conventions.LogConventions`): its
    magnetometer, and its accelerometer and gyroscope (when asked for and their units are settled) turned
    into the magnetometer's raw axes (the inverse of its arrangement, a signed permutation)."""
    mag_cols = tuple(conv.mag.columns)
    use_gyro = gyro and conv.gyro is not None and conv.gyro.units is not None
    accel_cols = tuple(conv.accel.columns) if accel and conv.accel is not None else ()
    gyro_cols = tuple(conv.gyro.columns) if use_gyro else ()
    names = tuple(dict.fromkeys(mag_cols + accel_cols + gyro_cols))
    table, read = _segments(reader, names, on_error)
    where = {n: i for i, n in enumerate(names)}

    def stack(cols):
        return table[:, [where[c] for c in cols]] if cols else None

    a, g = stack(accel_cols), stack(gyro_cols)
    return EvidenceRows(stack(mag_cols), None if a is None else conv.to_magnetometer_axes(a),
                        conv.accel.units.value if a is not None else "g",
                        None if g is None else conv.to_magnetometer_axes(g),
                        conv.gyro.units.value if g is not None else "deg/s", read)


def sample_rate(conv, sample) -> float | None:
    """The sample rate (Hz) of the log's first rows, for the gyroscope's evidence; None when it cannot be read."""
    if sample is None or conv.time is None or conv.time_unit is None or conv.time not in sample.columns:
        return None
    try:
        return fixed_rate(sample.columns[conv.time], conv.time_unit.value, conv.time)[0]
    except (ValueError, TypeError):
        return None


def field_model(conv) -> tuple[tuple[float, float] | None, str]:
    """(the field model's (inclination deg, intensity uT) where and when the log was recorded, or None;
    a sentence saying which model, or why there is none)."""
    if conv.position is None:
        return None, "no field model (the log does not say where it was recorded: --location LAT,LON)"
    lat, lon = conv.position.value[:2]
    date = conv.date.value if conv.date is not None else None
    found = conv.field_model()
    if found is None:
        return None, "no field model (none is installed or covers the date)"
    inclination, intensity, name = found
    when = f"on {date}" if date is not None else "today (the log has no date)"
    return (inclination, intensity), (f"{name} at ({lat:.4g}, {lon:.4g}) {when}: inclination {inclination:.1f} "
                                      f"deg, {intensity:.1f} uT")


def evidence_inputs(rows: EvidenceRows, rate_hz: float | None, model) -> dict:
    """The keywords of :func:`sensorframes.calibrate_magnetometer` and :func:`sensorframes.score_calibration`
    for these rows (the gyroscope only with a sample rate)."""
    gyro = rows.gyro if rate_hz else None
    return {"accel": rows.accel, "accel_units": rows.accel_units, "gyro": gyro, "gyro_units": rows.gyro_units,
            "rate_hz": rate_hz if gyro is not None else None, "field_model": model}


def figure_lines(evidence) -> list[str]:
    """One line per evidence figure: raw -> calibrated, unit, verdict, tolerance, support."""
    support = {"dip_scatter": "rest rows", "dip_model": "rest rows", "gyro_agreement": "windows",
               "gyro_worst_part": f"windows in its worst {PART_S:g} s"}
    lines = []
    for f in evidence.figures:
        name = f"{f.kind.value}:"
        if f.verdict is Verdict.UNAVAILABLE:
            lines.append(f"  {name:<16} unavailable ({_missing(f.kind.value)})")
            continue
        lines.append(f"  {name:<16} {f.raw:.4g} -> {f.calibrated:.4g} {f.kind.unit} ({f.verdict.value}; tolerance "
                     f"{f.tolerance:.3g}, {f.support} {support.get(f.kind.value, 'rows')})")
    dip, fld = evidence.dip_mean, evidence.field_mean
    if np.isfinite(dip[0]):
        lines.append(f"  mean dip:        {dip[0]:.2f} -> {dip[1]:.2f} deg at rest")
    lines.append(f"  mean |m|:        {fld[0]:.2f} -> {fld[1]:.2f} uT")
    return lines


def _missing(kind: str) -> str:
    return {"dip_scatter": "too few rows at rest, or no accelerometer",
            "dip_model": "no field model, or too few rows at rest",
            "field_model": "no field model: the log does not say where it was recorded (--location, --date)",
            "gyro_agreement": "no gyroscope, no sample rate, or too few turning windows",
            "gyro_worst_part": f"no gyroscope, no sample rate, or no {PART_S:g} s with enough turning windows",
            "field_scatter": "too few finite rows"}[kind]


def describe(cal: sf.MagCalibration, units: str) -> list[str]:
    """The lines ``calibrate`` and ``orient --mag-cal`` print about a calibration."""
    w = np.asarray(cal.soft_iron)
    rows = "; ".join(" ".join(f"{v:.4f}" for v in r) for r in w)
    return [f"model:           {cal.model} ({cal.samples} samples fitted)",
            f"hard iron:       ({', '.join(f'{v:.3f}' for v in cal.offset)}) {units}",
            f"soft iron W:     [{rows}] (calibrated = W (m - hard iron))",
            f"field:           {cal.field:.3f} {units}",
            f"fit error:       {cal.fit_error:.2f}%",
            f"coverage:        {100 * cal.coverage:.0f}% of directions"]


MAX_CALIBRATION_BYTES = 1 << 20
"""The largest calibration file read (a saved one is a few kB): ``/dev/zero`` is not read until memory runs out."""
MAX_CALIBRATION_DEPTH = 32
"""The deepest nesting of a calibration file's JSON (a saved one: 4)."""


def _depth(text: str) -> int:
    """The deepest nesting of brackets in a JSON text, strings skipped (counted before it is parsed: a deep
    one would exhaust Python's stack in the parser)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            escaped, in_string = (False, True) if escaped else (ch == "\\", ch != '"')
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def load(path: str) -> sf.MagCalibration:
    """A calibration saved by ``sensorframes calibrate -o FILE`` (UTF-8, with or without a byte-order mark:
    a file saved by Notepad), of at most :data:`MAX_CALIBRATION_BYTES` and nested at most
    :data:`MAX_CALIBRATION_DEPTH` deep."""
    what = "not a calibration file (from `sensorframes calibrate -o FILE`)"
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CALIBRATION_BYTES + 1)
        if len(data) > MAX_CALIBRATION_BYTES:
            raise DataError(f"{what}: larger than {MAX_CALIBRATION_BYTES:,} bytes (a saved one is a few kB)", path)
        text = data.decode("utf-8-sig")
        if _depth(text) > MAX_CALIBRATION_DEPTH:
            raise DataError(f"{what}: nested more than {MAX_CALIBRATION_DEPTH} deep", path)
        return sf.MagCalibration.from_dict(json.loads(text))
    except FileNotFoundError:
        raise UsageError(f"--mag-cal {path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise DataError(f"{what}: {exc}", path) from None


def auto(reader: Reader, conv, rate_hz: float | None) -> tuple[sf.MagCalibration | None, list[settle.Note]]:
    """``--mag-cal auto``: a pass over the log, then :func:`sensorframes.calibrate_magnetometer` with
    ``model="auto"`` and the log's evidence. (the calibration kept, or None; its typed notes). A calibration
    the evidence refuses is never an error: the raw magnetometer is used and a note says why."""
    rows = read_rows(reader, conv)
    model, model_why = field_model(conv)
    units = conv.mag.units.value
    try:
        cal = sf.calibrate_magnetometer(rows.mag, "auto", units=units, **evidence_inputs(rows, rate_hz, model))
    except sf.CalibrationRefused as exc:
        return None, [settle.info(f"magnetometer:    raw (--mag-cal auto kept no calibration, on {rows.kept} of "
                                  f"{rows.read} rows: {refusals(exc)})", "--mag-cal")]
    lines = [f"magnetometer:    calibrated (--mag-cal auto: model {cal.model} kept on the evidence, fitted on "
             f"{rows.kept} of {rows.read} rows; field {cal.field:.2f} {units}, fit error {cal.fit_error:.2f}%, "
             f"coverage {100 * cal.coverage:.0f}%; {model_why})"]
    return cal, [settle.info(line, "--mag-cal") for line in lines + figure_lines(cal.evidence)]


def refusals(refused: sf.CalibrationRefused, full: bool = False) -> str:
    """Why each model was not kept, in one line: not determined (the fit's reason; ``full``: with its advice),
    not covered, or each failed figure's numbers."""
    return "; ".join(f"model {r.model} {_refusal(r, full)}" for r in refused.refusals)


def _refusal(r, full: bool) -> str:
    if r.cause is RefusalCause.EVIDENCE:
        return f"does not help: {r.calibration.evidence.why}"
    if r.cause is RefusalCause.COVERAGE:
        return f"covers {r.calibration.coverage:.0%} of the directions (needs {MIN_COVERAGE[r.model]:.0%})"
    return f"not determined: {r.message if full else r.message.split(': ')[0]}"


def score(reader: Reader, conv, cal: sf.MagCalibration, rate_hz: float | None, path: str) -> list[settle.Note]:
    """``--mag-cal FILE``: the calibration scored on this log's evidence; a warning when it does not help
    (it is still applied: the user asked for it)."""
    rows = read_rows(reader, conv)
    model, _ = field_model(conv)
    evidence = sf.score_calibration(cal, rows.mag, units=conv.mag.units.value,
                                    **evidence_inputs(rows, rate_hz, model))
    notes = [settle.info(line, "--mag-cal") for line in figure_lines(evidence)]
    if not evidence.helps:
        notes.insert(0, settle.warning(f"the calibration {path} does not help on this log (applied as asked): "
                                       f"{evidence.why}", "--mag-cal"))
    return notes


def parse_location(text: str) -> tuple[float, float, float]:
    """``--location LAT,LON[,ALT_KM]`` as floats."""
    try:
        parts = [float(v) for v in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3) or not all(np.isfinite(parts)):
        raise UsageError(f"--location takes LAT,LON[,ALT_KM] in degrees (and km), got {text!r}")
    if not (-90 <= parts[0] <= 90 and -180 <= parts[1] <= 360):
        raise UsageError(f"--location {text!r}: latitude must be in [-90, 90], longitude in [-180, 360]")
    low, high = sf.geomag.ALT_RANGE_KM
    if len(parts) == 3 and not low <= parts[2] <= high:
        raise UsageError(f"--location {text!r}: the altitude must be in [{low:g}, {high:g}] km above the WGS-84 "
                         "ellipsoid (the range WMM2025 is specified for)")
    return parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0


def parse_date(text: str) -> datetime.date:
    try:
        return datetime.date.fromisoformat(text)
    except ValueError:
        raise UsageError(f"--date takes YYYY-MM-DD, got {text!r}") from None


def model_declination(lat, lon, alt_km, date) -> tuple[np.ndarray, str]:
    """(the declination in deg, east positive, NaN where the position is missing or unreliable; the name
    of the model: WMM2025 for 2025-2030, IGRF-14 from 1900). A date no model covers, or a model not
    installed, is refused naming ``--declination`` (ImportError naming the extra for a model not installed)."""
    try:
        return sf.geomag.declination_or_nan(lat, lon, alt_km, date), sf.geomag.model_for(date)
    except ImportError as exc:
        raise ImportError(f"{exc}; or give --declination DEG") from None
    except ValueError as exc:
        raise UsageError(f"no field model gives the declination: {exc}; give --declination DEG") from None
