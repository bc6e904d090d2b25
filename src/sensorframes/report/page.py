"""The report page of a :class:`~sensorframes.Recording`: ``sensorframes.report.page(recording)``.

The report layer renders a recording; the recording knows nothing of the report (the core never
imports this package). The page is built by the command line's own builder (``sensorframes report``):
the same findings, rows and figures, from the recording oriented by
:meth:`~sensorframes.Recording.orient` with the keywords given here.
"""

from __future__ import annotations

import datetime

from ..log.recording import Recording
from .build import ReportBuilder, heading_finding
from .html import Report


def page(recording: Recording, *, frame: str = "ned", method: str | None = None, continuous: bool = False,
         rate_hz: float | None = None, lpf: float | None = None, mag_cal=None,
         declination: float | None = None, date: datetime.date | str | None = None) -> Report:
    """The report page of ``recording``, oriented by ``recording.orient`` with the same keywords.

    Returns a :class:`~sensorframes.report.Report`: ``.html`` the self-contained page (str),
    ``.save(path)`` writes it, and a notebook shows it inline. One chunk, every row (decimated for
    drawing as the command line decimates). A fused method also draws VQF's magnetic disturbance
    flag (VQF only: :data:`sensorframes.orient.engines.ENGINES`). Needs plotly
    (``pip install 'sensorframes[report]'``) when the page is rendered.

    Parameters are those of :meth:`sensorframes.Recording.orient`: ``frame`` (a name of
    :data:`sensorframes.FRAMES`), ``method``, ``continuous``, ``rate_hz`` (Hz), ``lpf`` (in (0, 1]),
    ``mag_cal``, ``declination`` (degrees east of true north) and ``date``.
    """
    conv = recording.conventions
    engine = recording.method_of(method).engine
    table = recording.orient(frame=frame, method=method, continuous=continuous, rate_hz=rate_hz, lpf=lpf,
                             mag_cal=mag_cal, declination=declination, date=date,
                             vqf_state=engine.state and (conv.mag is not None or conv.quat is not None))  # VQF's flags
    s = table.settings
    # the calibration the table applied: one given, in the log's units, or the one "auto" kept
    builder = ReportBuilder(conv, table.frame, table.method.value, s.mag_cal, declination=s.declination)
    builder.add(recording.columns, table.columns)
    heading = heading_finding(conv, table.method.value, s.declination, s.position_columns, s.date)
    notes = tuple(recording.notes) + tuple(table.notes)
    return Report(builder.data(log=recording.label or "recording", findings=(heading,),
                               notes=tuple(n for n in notes if n.is_warning),
                               summary=tuple(n.message for n in notes if not n.is_warning)))
