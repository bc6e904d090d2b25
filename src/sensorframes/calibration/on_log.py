"""A magnetometer calibration fitted or scored on a log's own evidence, the same for every interface.

One pass over a log keeps whole segments of consecutive rows (:data:`SEGMENT_ROWS`; the gyroscope's
evidence needs consecutive samples), an even stride of segments over the whole log, at most
:data:`EVIDENCE_ROWS` of them: memory stays bounded whatever the log's length, and a log that fits
(any log of at most :data:`EVIDENCE_ROWS` rows) is fitted on every row. The magnetometer stays in
its own raw axes and units; the accelerometer and gyroscope are turned into those axes. On these
rows :func:`fit_auto` is ``mag_cal="auto"`` (the command line's ``orient`` and
:meth:`sensorframes.Recording.orient`), :func:`score_on` scores a given calibration, with the field
model where the log says it was recorded. NumPy only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping

import numpy as np

from ..log import settle
from ..log.settle import spell
from .evidence import PART_S, Verdict, score_calibration
from .magnetometer import MIN_COVERAGE, CalibrationRefused, MagCalibration, RefusalCause, calibrate_magnetometer

Blocks = Callable[[tuple[str, ...]], Iterable[Mapping[str, np.ndarray]]]
"""How a pass reads a log: the column names -> its blocks (column name -> values), in order."""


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


def segments(blocks: Iterable[Mapping[str, np.ndarray]], names: tuple[str, ...]) -> tuple[np.ndarray, int]:
    """(the kept rows of ``names``, NaN rows between kept segments that do not follow each other, rows read)."""
    kept: dict[int, list[np.ndarray]] = {}
    size, stride, seen = 0, 1, 0
    for columns in blocks:
        block = np.stack([np.asarray(columns[c], dtype=np.float64) for c in names], axis=-1)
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


def evidence_rows(read: Blocks, conv, *, accel: bool = True, gyro: bool = True) -> EvidenceRows:
    """One pass over the log (``conv`` its :class:`~sensorframes.log.conventions.LogConventions`): its
    magnetometer, and its accelerometer and gyroscope (when asked for and their units are settled) turned
    into the magnetometer's raw axes (the inverse of its arrangement, a signed permutation)."""
    mag_cols = tuple(conv.mag.columns)
    use_gyro = gyro and conv.gyro is not None and conv.gyro.units is not None
    accel_cols = tuple(conv.accel.columns) if accel and conv.accel is not None else ()
    gyro_cols = tuple(conv.gyro.columns) if use_gyro else ()
    names = tuple(dict.fromkeys(mag_cols + accel_cols + gyro_cols))
    table, seen = segments(read(names), names)
    where = {n: i for i, n in enumerate(names)}

    def stack(cols):
        return table[:, [where[c] for c in cols]] if cols else None

    a, g = stack(accel_cols), stack(gyro_cols)
    return EvidenceRows(stack(mag_cols), None if a is None else conv.to_magnetometer_axes(a),
                        conv.accel.units.value if a is not None else "g",
                        None if g is None else conv.to_magnetometer_axes(g),
                        conv.gyro.units.value if g is not None else "deg/s", seen)


def field_model(conv) -> tuple[tuple[float, float] | None, str]:
    """(the field model's (inclination deg, intensity uT) where and when the log was recorded, or None;
    a sentence saying which model, or why there is none)."""
    if conv.position is None:
        return None, f"no field model (the log does not say where it was recorded: {spell('location')} LAT,LON)"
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
            "field_model": "no field model: the log does not say where it was recorded "
                           f"({spell('location')}, {spell('date')})",
            "gyro_agreement": "no gyroscope, no sample rate, or too few turning windows",
            "gyro_worst_part": f"no gyroscope, no sample rate, or no {PART_S:g} s with enough turning windows",
            "field_scatter": "too few finite rows"}[kind]


def fit_auto(rows: EvidenceRows, conv, rate_hz: float | None) -> tuple[MagCalibration | None, list[settle.Note]]:
    """``mag_cal="auto"`` on a log's :class:`EvidenceRows`: :func:`sensorframes.calibrate_magnetometer` with
    ``model="auto"`` and the log's evidence. (the calibration kept, or None; its typed notes). A calibration
    the evidence refuses is never an error: the raw magnetometer is used and a note says why."""
    model, model_why = field_model(conv)
    units = conv.mag.units.value
    try:
        cal = calibrate_magnetometer(rows.mag, "auto", units=units, **evidence_inputs(rows, rate_hz, model))
    except CalibrationRefused as exc:
        return None, [settle.info(f"magnetometer:    raw ({spell('mag_cal')} auto kept no calibration, on "
                                  f"{rows.kept} of {rows.read} rows: {refusals(exc)})", "mag_cal")]
    lines = [f"magnetometer:    calibrated ({spell('mag_cal')} auto: model {cal.model} kept on the evidence, fitted on "
             f"{rows.kept} of {rows.read} rows; field {cal.field:.2f} {units}, fit error {cal.fit_error:.2f}%, "
             f"coverage {100 * cal.coverage:.0f}%; {model_why})"]
    return cal, [settle.info(line, "mag_cal") for line in lines + figure_lines(cal.evidence)]


def refusals(refused: CalibrationRefused, full: bool = False) -> str:
    """Why each model was not kept, in one line: not determined (the fit's reason; ``full``: with its advice),
    not covered, or each failed figure's numbers."""
    return "; ".join(f"model {r.model} {_refusal(r, full)}" for r in refused.refusals)


def _refusal(r, full: bool) -> str:
    if r.cause is RefusalCause.EVIDENCE:
        return f"does not help: {r.calibration.evidence.why}"
    if r.cause is RefusalCause.COVERAGE:
        return f"covers {r.calibration.coverage:.0%} of the directions (needs {MIN_COVERAGE[r.model]:.0%})"
    return f"not determined: {r.message if full else r.message.split(': ')[0]}"


def score_on(rows: EvidenceRows, conv, cal: MagCalibration, rate_hz: float | None,
             path: str) -> list[settle.Note]:
    """A given calibration (read from ``path``) scored on a log's :class:`EvidenceRows`; a warning when it
    does not help (it is still applied: the user asked for it)."""
    model, _ = field_model(conv)
    evidence = score_calibration(cal, rows.mag, units=conv.mag.units.value,
                                    **evidence_inputs(rows, rate_hz, model))
    notes = [settle.info(line, "mag_cal") for line in figure_lines(evidence)]
    if not evidence.helps:
        notes.insert(0, settle.warning(f"the calibration {path} does not help on this log (applied as asked): "
                                       f"{evidence.why}", "mag_cal"))
    return notes
