"""``report``: a log turned into orientation exactly as ``orient`` does, shown as one HTML page.

The log is settled once like ``orient`` (:func:`.orient.orient_spec`, the same flags), every chunk
goes through the same ``OrientSpec.chunk``, and the columns, the settled conventions (each with its
origin and confidence) and the summary become a :class:`sensorframes.report.ReportData`, rendered
by :func:`sensorframes.report.write` (plotly embedded: the page opens offline).
"""

from __future__ import annotations

import numpy as np

from ..log_conventions import LogConventions
from ..readers.log import LogSource
from ..report import Finding, ReportData, write
from ..timebase import seconds_since_first
from .orient import OrientSpec
from .run import computed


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


def _seconds(conv: LogConventions, values) -> np.ndarray | None:
    if values is None or conv.time_unit is None:
        return None
    t = np.asarray(values.to_numpy(zero_copy_only=False) if hasattr(values, "to_numpy") else values)
    if t.dtype.kind not in "iuf":
        return None
    return seconds_since_first(t, conv.time_unit.value)


def report_data(spec: OrientSpec, source: LogSource, label: str) -> ReportData:
    """Every chunk of the log oriented by ``spec``, gathered into a :class:`ReportData`."""
    spec, prepared = spec.prepare(source)
    chunks = source.reader.chunks(spec.numeric, spec.passthrough)
    parts: dict[str, list] = {}
    box: dict = {}
    for _chunk, out, _table, _ in computed(spec, chunks, 1, None, box):
        for name, values in out.items():
            parts.setdefault(name, []).append(values)
    time_name = spec.time_column
    columns = {}
    for name, values in parts.items():
        if name == time_name:
            import pyarrow as pa

            columns[name] = pa.chunked_array(values) if hasattr(values[0], "type") else np.concatenate(values)
        else:
            columns[name] = np.concatenate([np.asarray(v) for v in values])
    conv = spec.conventions
    notes = spec.notes + tuple(prepared)
    summary = tuple(n.message for n in notes if not n.is_warning) + tuple(spec.summary_lines(box.get("state")))
    return ReportData.from_columns(
        columns, log=label, layout=conv.layout, frame=spec.settings.frame, method=spec.settings.method.value,
        time=_seconds(conv, columns.get(time_name)), findings=findings_of(conv), summary=summary,
        notes=tuple(n for n in notes if n.is_warning))


def run_report(spec: OrientSpec, source: LogSource, label: str, output) -> str:
    """Write the page of ``source`` to ``output``; returns its path."""
    return str(write(report_data(spec, source, label), output))
