"""One reader for every table the command line reads: CSV, CSV.gz and Parquet, in chunks.

Memory stays bounded: a CSV file (plain or gzip) is read in byte blocks cut at line ends, each parsed
by ``pyarrow.csv`` with explicit column types (numbers and nothing else: no evaluation, no pickle); a
Parquet file batch by batch. A block ``pyarrow`` rejects is scanned with the ``csv`` module for the
exact line and column of each bad row (a :class:`~sensorframes.errors.DataError`, or skipped with
``on_error="skip"``). Lines are 1-based file lines (the header is line 1; Parquet: rows); columns
1-based. CSV: the delimiter is sniffed unless given; an empty numeric cell is NaN (the row is kept,
``valid=false``); a line longer than :data:`MAX_LINE_BYTES` is bad data at its line; LF, CRLF and
CR-only line ends alike. Pass-through columns keep their values exactly (int64, float64 or text, as
the first block holds them). Which format a file is, and who reads it, the format registry says
(:mod:`.formats`): the formats that are not streamed (Sensor Logger folders and zips, PX4 ULogs, a
SensorLog CSV with per-sensor clocks, ...) are merged in memory and served in batches like Parquet.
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
from . import formats
from .cells import as_passthrough, delimiter_of, joined_columns, passthrough_type
from .lineends import line_ends

BLOCK_BYTES = 2 << 20
"""Default CSV block size in bytes (about 20k rows of a typical 10-column log)."""
BATCH_ROWS = 32_768
"""Default Parquet batch size in rows."""
MAX_LINE_BYTES = 1 << 20
"""The longest CSV line read (1 MiB); a longer one is bad data at its line."""
SCAN_LINES = 256
"""A rejected block is cut in halves until its pieces holding bad rows have at most this many lines,
which are then scanned row by row in Python (the rest is parsed by Arrow)."""

_FLAG = re.compile(r"[ \t]*(?:true|false|1|0)[ \t]*", re.IGNORECASE)
_NUMBER = re.compile(
    r"[ \t]*(?:[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity))?[ \t]*", re.IGNORECASE
)  # an empty cell is a missing value
_INTEGER = re.compile(r"[ \t]*[+-]?\d+[ \t]*")


@dataclasses.dataclass
class Chunk:
    """Consecutive rows of the input: float64 arrays (or Arrow arrays for pass-through) by column."""

    columns: dict[str, object]
    first_line: int
    rows: int


# ---------------------------------------------------------------------------------------------
# readers


class Reader:
    """Streams a CSV, gzip CSV, Parquet file (or a merged multi-file log) in chunks of selected columns.

    ``names`` is the header. :meth:`chunks` yields :class:`Chunk` objects holding the ``numeric``
    columns as float64 NumPy arrays (empty cells and Parquet nulls become NaN) and the
    ``passthrough`` columns as Arrow arrays, their values exact (see the module notes). With
    ``on_error="skip"`` malformed rows are dropped and handed to ``on_skip``; otherwise the first
    one raises :class:`DataError`. ``position``/``size`` give progress in bytes (CSV) or rows.
    ``delimiter`` (CSV) overrides the sniffed one. ``notes`` says how a multi-file log was merged,
    ``meta`` what it says besides (``location``: median latitude, longitude in degrees).
    ``format`` is how the rows are served (``"csv"``, ``"csv.gz"``, ``"parquet"`` or ``"table"``:
    in memory), ``source`` the registered format the input is (:func:`.formats.registered`).
    """

    def __init__(self, path: str | os.PathLike, block_bytes: int = BLOCK_BYTES, batch_rows: int = BATCH_ROWS,
                 delimiter: str | None = None):
        self.path = Path(path)
        self.label = str(path)
        self.block_bytes = max(int(block_bytes), 64)
        self.batch_rows = max(int(batch_rows), 1)
        self.delimiter = delimiter
        self.notes: tuple[str, ...] = ()
        self.meta: dict[str, object] = {}
        if not self.path.exists():
            raise UsageError(f"{self.label}: no such file")
        self.position = 0
        self.rows_read = 0
        self._flags: tuple[str, ...] = ()
        self._pass_types: dict[str, object] = {}
        self.facts = None  # what a format that knows itself says (merged logs), else None: the header tells
        self._raw = None
        self._data_start = None
        self.source: str | None = None
        if self.path.is_dir():
            fmt = formats.for_folder(self.path)
            self.format, self.source = "table", fmt.name
            self._open_table(*fmt.read(self.path, None))
            return
        # opened once: every pass over the file (the sample, the run, a calibration) rewinds this handle
        self._raw = open(self.path, "rb")  # noqa: SIM115 (closed by close())
        try:
            head = self._raw.read(formats.head_bytes())
            self._raw.seek(0)
            fmt = formats.by_name(formats.sniff_format(self.path, head))
            self.format, self.source = fmt.name if fmt.stream else "table", fmt.name
            if fmt.stream is None:
                self._open_table(*fmt.read(self.path, self._raw))
            elif fmt.stream == "parquet":
                self._open_parquet()
            else:
                self._open_csv()
                self._refine()
        except BaseException:
            self.close()
            raise

    def _refine(self) -> None:
        """A CSV variant a format recognises by its header (a SensorLog export with per-sensor clocks):
        read whole, aligned in memory, served as a table."""
        for fmt in formats.refinements():
            merged = fmt.refine(self)
            if merged is not None:
                self.format, self.source = "table", fmt.name
                self._open_table(*merged)
                return

    # -- in-memory tables (merged logs) ------------------------------------------------------
    def _open_table(self, table, notes: Sequence[str], meta: dict, facts=None) -> None:
        self._table = table
        self.facts = facts
        self.notes = tuple(notes)
        self.meta = dict(meta)
        self.names = list(table.column_names)
        self.size = table.num_rows
        if self.size == 0:
            raise DataError("no data rows", self.label)

    # -- Parquet ---------------------------------------------------------------------------
    def _open_parquet(self) -> None:
        import pyarrow.parquet as pq

        try:
            # no pre-buffering, buffered column reads: memory stays near one batch, not one row group
            self._pq = pq.ParquetFile(self._raw, pre_buffer=False, buffer_size=1 << 20)
        except Exception as exc:  # pyarrow raises ArrowInvalid / OSError for damaged files
            raise DataError(f"not a readable Parquet file (truncated or damaged?): {exc}", self.label) from None
        self.names = list(self._pq.schema_arrow.names)
        self.size = self._pq.metadata.num_rows
        if self.size == 0:
            raise DataError("no data rows", self.label)

    def _check_arrow_types(self, schema, numeric, passthrough) -> None:
        import pyarrow as pa

        for name in numeric:
            t = schema.field(name).type
            if not (pa.types.is_floating(t) or pa.types.is_integer(t) or pa.types.is_decimal(t)
                    or (name in self._flags and pa.types.is_boolean(t))):
                raise DataError(f"holds {t}, not numbers", self.label, None, self.names.index(name) + 1, name)
        for name in passthrough:
            t = schema.field(name).type
            if pa.types.is_nested(t) or pa.types.is_binary(t) or pa.types.is_large_binary(t) \
                    or pa.types.is_fixed_size_binary(t) or pa.types.is_dictionary(t):
                raise DataError(f"holds {t}: a column passed through must hold numbers, text, booleans or times "
                                "(a CSV output cannot hold it)", self.label, None, self.names.index(name) + 1, name)

    def _arrow_chunks(self, batches, numeric, passthrough):
        import pyarrow as pa
        import pyarrow.compute as pc

        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        start = 1
        for batch in batches:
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

    def _parquet_chunks(self, numeric, passthrough, on_error, on_skip):
        self._check_arrow_types(self._pq.schema_arrow, numeric, passthrough)
        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        batches = self._pq.iter_batches(batch_size=self.batch_rows, columns=wanted, use_threads=True)
        gen = self._arrow_chunks(batches, numeric, passthrough)
        try:
            yield from gen
        except (OSError, ValueError, EOFError) as exc:  # ArrowInvalid is a ValueError
            start = self.rows_read + 1
            raise DataError(f"cannot read Parquet data near row {start} (truncated or damaged?): {exc}",
                            self.label, start) from None

    def _table_chunks(self, numeric, passthrough, on_error, on_skip):
        self._check_arrow_types(self._table.schema, numeric, passthrough)
        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        yield from self._arrow_chunks(self._table.select(wanted).to_batches(max_chunksize=self.batch_rows),
                                      numeric, passthrough)

    # -- CSV -------------------------------------------------------------------------------
    def _open_csv(self) -> None:
        self.size = os.fstat(self._raw.fileno()).st_size
        self._stream = gzip.GzipFile(fileobj=self._raw, mode="rb") if self.format == "csv.gz" else self._raw
        try:
            self._stream = line_ends(self._stream, self.label, MAX_LINE_BYTES)
            self._parse_header(self._read_header_line())
        except BaseException:
            self.close()
            raise
        self._line = 2
        self._data_start = self._stream.tell()

    def _parse_header(self, head: bytes) -> None:
        if not head.strip():
            raise DataError("empty file: no header line", self.label, 1)
        if formats.by_name("csv.gz").matches(head):
            raise DataError("a gzip file inside the gzip file (compressed twice?); decompress it once", self.label, 1)
        if len(head) > MAX_LINE_BYTES:
            raise DataError(f"header line longer than {MAX_LINE_BYTES} bytes: no line end (LF, CRLF or CR) in its "
                            f"first {MAX_LINE_BYTES} bytes, which begin {head[:40]!r}", self.label, 1)
        line = head[:-1] if head.endswith(b"\n") else head
        line = line[:-1] if line.endswith(b"\r") else line
        if b"\r" in line:
            raise DataError("carriage return inside the header line of a file with LF line ends: a stray \\r; "
                            "remove it (LF, CRLF and CR-only line ends are all read)", self.label, 1)
        if b"\0" in line:
            raise DataError("NUL byte in the header line: not a text CSV file", self.label, 1)
        try:
            text = line.decode("utf-8-sig")
        except UnicodeDecodeError:
            text = line.decode("latin-1")
        self.delimiter = delimiter_of(text, self.delimiter)
        try:
            self.names = [n.strip() for n in next(csv.reader([text], delimiter=self.delimiter, strict=True))]
        except csv.Error as exc:
            raise DataError(f"malformed header line: {exc}", self.label, 1) from None

    def _read_header_line(self) -> bytes:
        try:
            return self._stream.readline(MAX_LINE_BYTES + 1)
        except (OSError, EOFError, zlib.error) as exc:
            raise DataError(f"cannot decompress (truncated or damaged gzip?): {exc}", self.label, 1) from None

    def _blocks(self) -> Iterator[tuple[bytes, int]]:
        """(block, line number of its first line): blocks of whole lines, each line at most
        :data:`MAX_LINE_BYTES` (a longer one is a :class:`DataError` at its line)."""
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
            buf = rest + data  # rest is at most one partial line (bounded), so this stays linear
            cut = buf.rfind(b"\n")
            if cut < 0:
                rest = buf
            else:
                block, rest = buf[: cut + 1], buf[cut + 1 :]
                first = self._line
                self._line += block.count(b"\n")
                yield block, first
            if len(rest) > MAX_LINE_BYTES:
                raise DataError(f"line longer than {MAX_LINE_BYTES} bytes (no line end within it)",
                                self.label, self._line)

    def _csv_options(self, wanted, text_cols):
        import pyarrow as pa
        import pyarrow.csv as pacsv

        # unique placeholder names for the columns not read, so duplicates elsewhere do not matter
        index = {name: self.names.index(name) for name in wanted}
        names = [n if n in index and self.names.index(n) == i else f"\0{i}" for i, n in enumerate(self.names)]
        types = {}
        for n in wanted:
            types[n] = (pa.bool_() if n in self._flags else
                        self._pass_types.get(n, pa.string()) if n in text_cols else pa.float64())
        return (pacsv.ReadOptions(column_names=names, use_threads=True, block_size=1 << 22),
                pacsv.ParseOptions(newlines_in_values=False, delimiter=self.delimiter),
                pacsv.ConvertOptions(include_columns=wanted, column_types=types, null_values=[""],
                                     strings_can_be_null=False, quoted_strings_can_be_null=False))

    def _csv_chunks(self, numeric, passthrough, on_error, on_skip):

        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        text_cols = [p for p in dict.fromkeys(passthrough) if p not in numeric]
        index = {name: self.names.index(name) for name in wanted}
        options = self._csv_options(wanted, text_cols)
        for block, first in self._blocks():
            parsed = self._parse(block, first, wanted, index, text_cols, options)
            if parsed is None:
                continue
            cols, errors = parsed
            if errors and on_error != "skip":
                raise errors[0].as_error() from None
            untyped = [p for p in text_cols if p not in self._pass_types]
            cols = self._type_passthrough(cols, text_cols)
            if untyped:  # the first block fixed the pass-through types: parse them directly from now on
                options = self._csv_options(wanted, text_cols)
            n = len(cols[wanted[0]]) if wanted else 0
            self.rows_read += n
            if n:  # the good rows first: a consumer with enough of them need not hear of the bad ones after
                yield Chunk(cols, first, n)
            for err in errors:
                on_skip(err)

    def _parse(self, block: bytes, first: int, wanted, index, text_cols, options):
        """(columns, bad rows) of a block: parsed by Arrow, else cut and scanned (:meth:`_split_block`);
        None for a block of blank lines."""
        import pyarrow as pa
        import pyarrow.csv as pacsv

        try:
            table = pacsv.read_csv(io.BytesIO(block), read_options=options[0], parse_options=options[1],
                                   convert_options=options[2])
            return self._table_columns(table, wanted, text_cols), []
        except pa.ArrowInvalid:
            if not block.strip(b"\r\n"):
                return None
            return self._split_block(block, first, wanted, index, text_cols, options)

    def _split_block(self, block: bytes, first: int, wanted, index, text_cols, options):
        """A block Arrow rejected, halved at line ends until the pieces with bad rows have at most
        :data:`SCAN_LINES` lines, scanned row by row (:meth:`_scan_block`); Arrow parses the rest."""
        lines = block.count(b"\n") + (not block.endswith(b"\n"))
        if lines <= SCAN_LINES:
            return self._scan_block(block, first, wanted, index, text_cols)
        cut = block.find(b"\n", len(block) // 2)
        if cut < 0 or cut == len(block) - 1:
            cut = block.rfind(b"\n", 0, len(block) - 1)
        if cut < 0:
            return self._scan_block(block, first, wanted, index, text_cols)
        parts, errors = [], []
        for piece, start in ((block[: cut + 1], first), (block[cut + 1 :], first + block.count(b"\n", 0, cut + 1))):
            parsed = self._parse(piece, start, wanted, index, text_cols, options)
            if parsed is not None:
                parts.append(parsed[0])
                errors += parsed[1]
        return joined_columns(parts, wanted), errors

    def _table_columns(self, table, wanted, text_cols) -> dict[str, object]:
        import pyarrow.compute as pc

        cols: dict[str, object] = {}
        for n in wanted:
            col = table.column(n)
            if n in text_cols:
                cols[n] = col
            elif n in self._flags:
                cols[n] = np.asarray(pc.fill_null(col, False).to_numpy(), dtype=bool)
            else:
                cols[n] = pc.fill_null(col, float("nan")).to_numpy()
        return cols

    def _type_passthrough(self, cols: dict[str, object], text_cols) -> dict[str, object]:
        import pyarrow as pa

        for name in text_cols:
            col = cols[name]
            if name not in self._pass_types:
                self._pass_types[name] = passthrough_type(col)
            if col.type == pa.string() and self._pass_types[name] != pa.string():
                cols[name] = as_passthrough(col, self._pass_types[name])
        return cols

    def _cell_error(self, name: str, cell: str, text_cols) -> str | None:
        """Why ``cell`` cannot be read in column ``name`` (None when it can)."""
        import pyarrow as pa

        if name in self._flags:
            return None if _FLAG.fullmatch(cell) or not cell.strip() else f"not true/false: {cell[:40]!r}"
        if name in text_cols:
            typ = self._pass_types.get(name, pa.string())
            if typ == pa.int64() and cell.strip() and not _INTEGER.fullmatch(cell):
                return f"not an integer like the rows before: {cell[:40]!r}"
            if typ == pa.int64() and cell.strip() and not -(2**63) <= int(cell) < 2**63:
                return f"integer beyond the 64-bit range of the rows before: {cell[:40]!r}"
            if typ == pa.float64() and not _NUMBER.fullmatch(cell):
                return f"not a number like the rows before: {cell[:40]!r}"
            return None
        return None if _NUMBER.fullmatch(cell) else f"not a number: {cell[:40]!r}"

    def _scan_block(self, block: bytes, first: int, wanted: Sequence[str], index: dict[str, int], text_cols=()):
        """Parse one block row by row with the ``csv`` module: good values and the bad rows."""
        import pyarrow as pa

        width = len(self.names)
        values: dict[str, list] = {n: [] for n in wanted}
        errors: list[RowError] = []
        for k, raw in enumerate(block.split(b"\n")):
            line = raw[:-1] if raw.endswith(b"\r") else raw
            if not line:
                continue
            lineno = first + k
            text = line.decode("utf-8", errors="replace")
            try:
                fields = next(csv.reader([text], delimiter=self.delimiter, strict=True))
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
            bad = next(((name, why) for name in wanted
                        if (why := self._cell_error(name, fields[index[name]], text_cols))), None)
            if bad is not None:
                errors.append(RowError(self.label, lineno, index[bad[0]] + 1, bad[0], bad[1], text[:200]))
                continue
            for name in wanted:
                cell = fields[index[name]]
                if name in text_cols:
                    values[name].append(cell)
                elif name in self._flags:
                    values[name].append(cell.strip().lower() in ("true", "1"))
                else:
                    values[name].append(float(cell) if cell.strip() else float("nan"))
        out: dict[str, object] = {}
        for n, v in values.items():
            if n in text_cols:
                arr = pa.array(v, pa.string())
                out[n] = as_passthrough(arr, self._pass_types[n]) if n in self._pass_types else arr
            else:
                out[n] = np.asarray(v, dtype=bool if n in self._flags else np.float64)
        return out, errors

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
            if self.names.count(name) > 1:
                where = ", ".join(str(k + 1) for k, n in enumerate(self.names) if n == name)
                raise DataError(f"columns {where} are all named {name!r}: which one is meant cannot be told; "
                                "rename them", self.label)
        on_skip = on_skip or (lambda err: None)
        self._rewind()
        gen = {"parquet": self._parquet_chunks, "table": self._table_chunks}.get(self.format, self._csv_chunks)
        yield from gen(numeric, passthrough, on_error, on_skip)
        if self.rows_read == 0:
            raise DataError("no data rows" + (" (header only)" if self.format != "parquet" else ""), self.label)

    def _rewind(self) -> None:
        """Every pass starts at the first data row, on the handle opened once."""
        self.position = 0
        self.rows_read = 0
        if self._data_start is not None:
            try:
                self._stream.seek(self._data_start)
            except (OSError, EOFError, zlib.error) as exc:
                raise DataError(f"cannot decompress (truncated or damaged gzip?): {exc}", self.label, 1) from None
            self._line = 2

    def close(self) -> None:
        stream = getattr(self, "_stream", None)
        if stream is not None and stream is not self._raw:
            stream.close()
        if self._raw is not None:
            self._raw.close()

    def __enter__(self) -> Reader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
