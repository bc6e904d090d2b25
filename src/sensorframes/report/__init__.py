"""A log's report: one self-contained, interactive HTML page (``pip install 'sensorframes[report]'``).

Fill a :class:`ReportData` (plain values: the orientation columns, the magnetometer, the findings and
the summary) and call :func:`render` or :func:`write`. This package is never imported by ``import
sensorframes``; plotly is imported only when a page is rendered.
"""

from ..settle import Note
from .data import SOURCES, Finding, ReportData
from .html import render, write

__all__ = ["SOURCES", "Finding", "Note", "ReportData", "render", "write"]
