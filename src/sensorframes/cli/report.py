"""``report``: a log turned into orientation exactly as ``orient`` does, shown as one HTML page.

The log is settled once like ``orient`` (:func:`.orient.orient_spec`, the same flags), every chunk
goes through the same ``OrientSpec.chunk`` (``vqf-offline``: the whole log as one chunk, as ``orient``
runs it) and into a :class:`sensorframes.report.ReportBuilder`, the builder
:func:`sensorframes.report.page` uses too, which keeps a bounded number of rows as the chunks
stream (a log of any length; the page says when it was decimated). The page is rendered by
:func:`sensorframes.report.render` (plotly embedded: it opens offline) and written like every other output.
"""

from __future__ import annotations

import dataclasses

from ..log.settle import Note
from ..readers.log import LogSource
from ..report import ReportBuilder, ReportData, render
from ..report.build import heading_finding
from .orient import OrientSpec
from .run import computed, spec_chunks
from .write import write_whole


def report_data(spec: OrientSpec, source: LogSource, label: str) -> ReportData:
    """Every chunk of the log oriented by ``spec``, fed to a :class:`ReportBuilder` (with VQF's
    magnetic disturbance flag when VQF fuses a magnetometer, and its rest detection beside the device's
    own estimate), the estimate's columns read too."""
    if spec.settings.method.engine.state and (spec.conventions.mag is not None or spec.conventions.quat is not None):
        spec = dataclasses.replace(spec, settings=dataclasses.replace(spec.settings, vqf_state=True))
    spec, prepared = spec.prepare(source)
    chunks = spec_chunks(spec, source.reader, extra=spec.conventions.quat or ())  # the device's estimate too
    s = spec.settings
    builder = ReportBuilder(spec.conventions, s.frame, s.method.value, s.mag_cal, declination=s.declination)
    box: dict = {}
    for chunk, out, _table, _ in computed(spec, chunks, 1, None, box):
        builder.add(chunk.columns, out)
    notes = spec.notes + tuple(prepared)  # the calibration's typed notes (--mag-cal) after the settled ones
    summary = tuple(n.message for n in notes if not n.is_warning) + tuple(spec.summary_lines(box.get("state")))
    heading = heading_finding(spec.conventions, s.method.value, s.declination, s.position_columns, s.date)
    return builder.data(log=label, summary=summary, notes=tuple(n for n in notes if n.is_warning),
                        findings=(heading,))


def run_report(spec: OrientSpec, source: LogSource, label: str, output,
               overwrite: bool) -> tuple[str, tuple[Note, ...]]:
    """Write the page of ``source`` to ``output`` (None: stdout), through the one whole-file writer
    (:func:`.write.write_whole`: a device or FIFO written into, no file that appeared meanwhile replaced
    without ``overwrite``); returns the name written and the warnings found while the log was read
    (``--mag-cal FILE`` failing its evidence), beyond the settled ones (``spec.notes``)."""
    data = report_data(spec, source, label)
    written = write_whole(output, render(data).encode("utf-8"), overwrite)
    return written, tuple(n for n in data.notes if n not in spec.notes)
