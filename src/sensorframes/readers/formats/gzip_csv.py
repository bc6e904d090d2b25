"""Gzip-compressed CSV text: decompressed while it is streamed in blocks by the reader.

RFC 1952 (GZIP file format): a member begins with ID1 = 0x1f, ID2 = 0x8b.
"""

from __future__ import annotations

from . import Format

FORMAT = Format("csv.gz", "a gzip file", magic=b"\x1f\x8b", stream="csv", extensions=(".gz",), order=10)
