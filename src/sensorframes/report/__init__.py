"""A log's report: one self-contained, interactive HTML page (``pip install 'sensorframes[report]'``).

Fill a :class:`ReportData` (plain values: the orientation columns, the magnetometer, the findings and
the summary) and call :func:`render` or :func:`write`; or feed an orientation run chunk by chunk to a
:class:`ReportBuilder`; or give :func:`page` a :class:`~sensorframes.Recording`. A :class:`Report`
(what :func:`page` returns) holds a page, saves it and shows it in Jupyter. This package is never
imported by ``import sensorframes`` (nor by any module of the core); plotly is imported only when a page is rendered.
"""

from ..log.settle import Note
from .build import ReportBuilder
from .data import SOURCES, Decimation, Finding, ReportData
from .html import Report, render, write
from .page import page

__all__ = [
    "SOURCES", "Decimation", "Finding", "Note", "Report", "ReportBuilder", "ReportData", "page", "render", "write",
]
