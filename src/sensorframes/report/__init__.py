"""A log's report: one self-contained, interactive HTML page (``pip install 'sensorframes[report]'``).

Fill a :class:`ReportData` (plain values: the orientation columns, the magnetometer, the findings and
the summary) and call :func:`render` or :func:`write`; or feed an orientation run chunk by chunk to a
:class:`ReportBuilder`. A :class:`Report` (what :meth:`sensorframes.Recording.report` returns) holds
a page, saves it and shows it in Jupyter. This package is never imported by ``import sensorframes``;
plotly is imported only when a page is rendered.
"""

from ..log.settle import Note
from .build import ReportBuilder
from .data import SOURCES, Decimation, Finding, ReportData
from .html import Report, render, write

__all__ = ["SOURCES", "Decimation", "Finding", "Note", "Report", "ReportBuilder", "ReportData", "render", "write"]
