"""Apache Parquet files: streamed batch by batch by the reader (bounded memory).

Parquet's file format specification: a file begins and ends with the 4 bytes ``PAR1``.
"""

from __future__ import annotations

from . import Format

FORMAT = Format("parquet", "a Parquet file", magic=b"PAR1", stream="parquet", extensions=(".parquet", ".pq"),
                order=10)
