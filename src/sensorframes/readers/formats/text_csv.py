"""CSV text (``,``, ``;`` or tab), streamed in blocks by the reader: any file no other format
recognises (it has no magic: the reader's header checks refuse what is not text)."""

from __future__ import annotations

from . import Format

FORMAT = Format("csv", "a text CSV file", stream="csv", extensions=(".csv", ".txt"), order=90)
