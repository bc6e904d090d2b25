"""One reader for every table the command line reads: CSV, CSV.gz and Parquet, in chunks.

Memory stays bounded whatever the file length: a CSV file (plain or gzip) is read in large byte
blocks cut at line ends and each block is parsed by ``pyarrow.csv`` with explicit column types; a
Parquet file is read batch by batch. Numeric columns are parsed as numbers and nothing else (no
evaluation, no pickle). When ``pyarrow`` rejects a block, only that block is scanned again with the
standard library ``csv`` module to find the exact line and column of each bad row (reported as a
:class:`~sensorframes.cli.errors.DataError`, or skipped and recorded with ``on_error="skip"``).

Line numbers are 1-based file lines (the header is line 1); for Parquet they are 1-based row
numbers. Column numbers are 1-based.
"""

from __future__ import annotations

import csv
import dataclasses
import gzip
import io
import os
import re
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

from ..errors import DataError, RowError, UsageError
from .write import file_format

BLOCK_BYTES = 2 << 20
"""Default CSV block size in bytes (about 20k rows of a typical 10-column log)."""
BATCH_ROWS = 32_768
"""Default Parquet batch size in rows."""

_FLAG = re.compile(r"[ \t]*(?:true|false|1|0)[ \t]*", re.IGNORECASE)
_NUMBER = re.compile(
    r"[ \t]*[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)[ \t]*", re.IGNORECASE
)



@dataclasses.dataclass
class Chunk:
    """Consecutive rows of the input: float64 arrays (or Arrow arrays for pass-through) by column."""

    columns: dict[str, object]
    first_line: int
    rows: int


def sniff_format(path: str | os.PathLike) -> str:
    """The input's format: by extension (.parquet/.pq, .gz, .csv/.txt), checked against the first
    bytes (gzip magic, Parquet ``PAR1``); by those bytes alone for any other name, else ``"csv"``.

    A file whose content contradicts its extension is bad data (:class:`DataError`), never read as
    something else.
    """
    with open(path, "rb") as fh:
        head = fh.read(4)
    found = "csv.gz" if head[:2] == b"\x1f\x8b" else "parquet" if head == b"PAR1" else "csv"
    try:
        named = file_format(path)
    except UsageError:
        return found
    if named != found and head:
        expected = {"parquet": "a Parquet file", "csv.gz": "a gzip file", "csv": "a text CSV file"}[named]
        raise DataError(f"not {expected} (its first bytes say {found}); the name and the content disagree",
                        str(path))
    return named


# ---------------------------------------------------------------------------------------------
# readers


class Reader:
    """Streams a CSV, gzip CSV or Parquet file in chunks of selected columns.

    ``names`` is the header. :meth:`chunks` yields :class:`Chunk` objects holding the ``numeric``
    columns as float64 NumPy arrays (Parquet nulls become NaN) and the ``passthrough`` columns as
    Arrow arrays (Parquet) or float64 arrays (CSV). With ``on_error="skip"`` malformed rows are
    dropped and handed to ``on_skip``; otherwise the first one raises :class:`DataError`.
    ``position``/``size`` give progress in bytes (CSV) or rows (Parquet).
    """

    def __init__(self, path: str | os.PathLike, block_bytes: int = BLOCK_BYTES, batch_rows: int = BATCH_ROWS):
        self.path = Path(path)
        self.label = str(path)
        self.block_bytes = max(int(block_bytes), 64)
        self.batch_rows = max(int(batch_rows), 1)
        if not self.path.exists():
            raise UsageError(f"{self.label}: no such file")
        if self.path.is_dir():
            raise UsageError(f"{self.label}: is a folder, not a file (folders need --engine dask)")
        self.format = sniff_format(self.path)
        self.position = 0
        self.rows_read = 0
        self._flags: tuple[str, ...] = ()
        if self.format == "parquet":
            self._open_parquet()
        else:
            self._open_csv()

    # -- Parquet ---------------------------------------------------------------------------
    def _open_parquet(self) -> None:
        import pyarrow.parquet as pq

        try:
            # no pre-buffering, buffered column reads: memory stays near one batch, not one row group
            self._pq = pq.ParquetFile(self.path, pre_buffer=False, buffer_size=1 << 20)
        except Exception as exc:  # pyarrow raises ArrowInvalid / OSError for damaged files
            raise DataError(f"not a readable Parquet file (truncated or damaged?): {exc}", self.label) from None
        self.names = list(self._pq.schema_arrow.names)
        self.size = self._pq.metadata.num_rows
        if self.size == 0:
            raise DataError("no data rows", self.label)

    def _parquet_chunks(self, numeric, passthrough, on_error, on_skip):
        import pyarrow as pa
        import pyarrow.compute as pc

        schema = self._pq.schema_arrow
        for name in numeric:
            t = schema.field(name).type
            if not (pa.types.is_floating(t) or pa.types.is_integer(t) or pa.types.is_decimal(t)
                    or (name in self._flags and pa.types.is_boolean(t))):
                raise DataError(f"holds {t}, not numbers", self.label, None, self.names.index(name) + 1, name)
        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        start = 1
        try:
            for batch in self._pq.iter_batches(batch_size=self.batch_rows, columns=wanted, use_threads=True):
                cols: dict[str, object] = {}
                for name in wanted:
                    arr = batch.column(name)
                    if name in self._flags:
                        if not pa.types.is_boolean(arr.type):
                            arr = pc.not_equal(pc.cast(arr, pa.float64()), 0.0)
                        cols[name] = np.asarray(pc.fill_null(arr, False).to_numpy(zero_copy_only=False), dtype=bool)
                    elif name in numeric:
                        if arr.type != pa.float64():
                            arr = pc.cast(arr, pa.float64())
                        if arr.null_count:
                            arr = pc.fill_null(arr, float("nan"))
                        cols[name] = arr.to_numpy(zero_copy_only=False)
                    else:
                        cols[name] = arr
                n = batch.num_rows
                self.position += n
                self.rows_read += n
                yield Chunk(cols, start, n)
                start += n
        except (OSError, ValueError, EOFError) as exc:  # ArrowInvalid is a ValueError
            raise DataError(f"cannot read Parquet data near row {start} (truncated or damaged?): {exc}",
                            self.label, start) from None

    # -- CSV -------------------------------------------------------------------------------
    def _open_csv(self) -> None:
        self._raw = open(self.path, "rb")
        self.size = os.fstat(self._raw.fileno()).st_size
        self._stream = gzip.GzipFile(fileobj=self._raw, mode="rb") if self.format == "csv.gz" else self._raw
        try:
            head = self._read_header_line()
        except BaseException:
            self.close()
            raise
        if not head.strip():
            self.close()
            raise DataError("empty file: no header line", self.label, 1)
        try:
            text = head.decode("utf-8-sig")
        except UnicodeDecodeError:
            text = head.decode("latin-1")
        self.names = [n.strip() for n in next(csv.reader([text.rstrip("\r\n")]))]
        self._line = 2

    def _read_header_line(self) -> bytes:
        try:
            return self._stream.readline(1 << 20)
        except (OSError, EOFError, zlib.error) as exc:
            raise DataError(f"cannot decompress (truncated or damaged gzip?): {exc}", self.label, 1) from None

    def _blocks(self) -> Iterator[tuple[bytes, int]]:
        """(block, line number of its first line): blocks of whole lines."""
        rest = b""
        while True:
            try:
                data = self._stream.read(self.block_bytes)
            except (OSError, EOFError, zlib.error) as exc:
                raise DataError(f"cannot decompress after line {self._line - 1} (truncated or damaged gzip?): "
                                f"{exc}", self.label, self._line) from None
            self.position = self._raw.tell()
            if not data:
                if rest:
                    yield rest, self._line
                return
            buf = rest + data
            cut = buf.rfind(b"\n")
            if cut < 0:
                rest = buf
                continue
            block, rest = buf[: cut + 1], buf[cut + 1 :]
            first = self._line
            self._line += block.count(b"\n")
            yield block, first

    def _csv_chunks(self, numeric, passthrough, on_error, on_skip):
        import pyarrow as pa
        import pyarrow.csv as pacsv

        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        index = {name: self.names.index(name) for name in wanted}
        # unique placeholder names for the columns not read, so duplicates elsewhere do not matter
        names = [n if n in index and self.names.index(n) == i else f"\0{i}" for i, n in enumerate(self.names)]
        read_options = pacsv.ReadOptions(column_names=names, use_threads=True, block_size=1 << 22)
        parse_options = pacsv.ParseOptions(newlines_in_values=False)
        convert_options = pacsv.ConvertOptions(
            include_columns=wanted, column_types={n: pa.bool_() if n in self._flags else pa.float64() for n in wanted},
            null_values=[], strings_can_be_null=False, quoted_strings_can_be_null=False,
        )
        for block, first in self._blocks():
            try:
                table = pacsv.read_csv(io.BytesIO(block), read_options=read_options,
                                       parse_options=parse_options, convert_options=convert_options)
                cols = {n: table.column(n).to_numpy() for n in wanted}
            except pa.ArrowInvalid as exc:
                if not block.strip(b"\r\n"):
                    continue
                cols, errors = self._scan_block(block, first, wanted, index)
                if not errors:
                    last = first + block.count(b"\n") - 1
                    raise DataError(f"cannot parse lines {first}-{last}: {exc}", self.label, first) from None
                if on_error != "skip":
                    raise errors[0].as_error() from None
                for err in errors:
                    on_skip(err)
            n = len(cols[wanted[0]]) if wanted else 0
            self.rows_read += n
            if n:
                yield Chunk(cols, first, n)

    def _scan_block(self, block: bytes, first: int, wanted: Sequence[str], index: dict[str, int]):
        """Parse one block row by row with the ``csv`` module: good values and the bad rows."""
        width = len(self.names)
        values: dict[str, list[float]] = {n: [] for n in wanted}
        errors: list[RowError] = []
        for k, raw in enumerate(block.split(b"\n")):
            line = raw[:-1] if raw.endswith(b"\r") else raw
            if not line:
                continue
            lineno = first + k
            text = line.decode("utf-8", errors="replace")
            try:
                fields = next(csv.reader([text], strict=True))
            except csv.Error as exc:
                errors.append(RowError(self.label, lineno, None, None, f"malformed CSV row: {exc}", text[:200]))
                continue
            if len(fields) != width:
                if len(fields) < width:
                    col = len(fields) + 1
                    msg = f"missing field: expected {width} fields, found {len(fields)}"
                    errors.append(RowError(self.label, lineno, col, self.names[col - 1], msg, text[:200]))
                else:
                    msg = f"extra field: expected {width} fields, found {len(fields)}"
                    errors.append(RowError(self.label, lineno, width + 1, None, msg, text[:200]))
                continue
            bad = None
            for name in wanted:
                cell = fields[index[name]]
                if not (_FLAG if name in self._flags else _NUMBER).fullmatch(cell):
                    bad = name
                    break
            if bad is not None:
                cell = fields[index[bad]]
                msg = "empty field, expected a number" if not cell.strip() else f"not a number: {cell[:40]!r}"
                errors.append(RowError(self.label, lineno, index[bad] + 1, bad, msg, text[:200]))
                continue
            for name in wanted:
                cell = fields[index[name]]
                values[name].append(cell.strip().lower() in ("true", "1") if name in self._flags else float(cell))
        return {n: np.asarray(v, dtype=bool if n in self._flags else np.float64) for n, v in values.items()}, errors

    # -- common ----------------------------------------------------------------------------
    def chunks(self, numeric: Sequence[str], passthrough: Sequence[str] = (), on_error: str = "fail",
               on_skip: Callable[[RowError], None] | None = None, flags: Sequence[str] = ()) -> Iterator[Chunk]:
        """Yield the rows in chunks; raise :class:`DataError` if the file holds no data rows.

        ``flags`` are boolean columns (``true``/``false``, ``1``/``0`` in CSV), read as NumPy bool
        arrays (a Parquet null is False).
        """
        self._flags = tuple(flags)
        numeric = tuple(numeric) + self._flags
        for name in list(numeric) + list(passthrough):
            if name not in self.names:
                raise UsageError(f"{self.label}: no column {name!r}; columns found: {', '.join(self.names)}")
        on_skip = on_skip or (lambda err: None)
        gen = (self._parquet_chunks if self.format == "parquet" else self._csv_chunks)
        yield from gen(numeric, passthrough, on_error, on_skip)
        if self.rows_read == 0:
            raise DataError("no data rows" + (" (header only)" if self.format != "parquet" else ""), self.label)

    def close(self) -> None:
        if self.format != "parquet":
            if self._stream is not self._raw:
                self._stream.close()
            self._raw.close()

    def __enter__(self) -> Reader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
