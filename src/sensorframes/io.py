"""Chunked readers and writers for sensor logs and orientation tables (CSV, CSV.gz, Parquet).

Memory stays bounded whatever the file length: a CSV file (plain or gzip) is read in large byte
blocks cut at line ends and each block is parsed by ``pyarrow.csv`` with explicit float64 column
types; a Parquet file is read batch by batch. Every value is parsed as a number and nothing else
(no evaluation, no pickle). When ``pyarrow`` rejects a block, only that block is scanned again with
the standard library ``csv`` module to find the exact line and column of each bad row (reported as
a :class:`DataError`, or skipped and recorded with ``on_error="skip"``).

Outputs are written to a temporary file in the destination folder and renamed over the
destination only when complete (:class:`AtomicOutput`), so a failed or interrupted run never leaves
a partial file behind.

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
import tempfile
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

BLOCK_BYTES = 2 << 20
"""Default CSV block size in bytes (about 20k rows of a typical 10-column log)."""
BATCH_ROWS = 32_768
"""Default Parquet batch size in rows."""

_NUMBER = re.compile(
    r"[ \t]*[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)[ \t]*", re.IGNORECASE
)


def _mkstemp_beside(path: Path) -> str:
    """A new empty temporary file in ``path``'s folder, with the permissions a new file would get."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    os.close(fd)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    return tmp


class UsageError(Exception):
    """The command cannot run as given (bad option, unknown layout, refused output): exit code 2."""


class DataError(Exception):
    """The input data is bad (malformed row, truncated or empty file): exit code 1.

    ``path``, ``line`` (1-based file line, or row for Parquet) and ``column`` (1-based) locate it.
    """

    def __init__(self, message: str, path: str | os.PathLike | None = None, line: int | None = None,
                 column: int | None = None, column_name: str | None = None):
        self.message, self.path, self.line = message, path, line
        self.column, self.column_name = column, column_name
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = "" if self.path is None else str(self.path)
        if self.line is not None:
            where += f":{self.line}"
        if self.column is not None:
            where += f": column {self.column}"
            if self.column_name is not None:
                where += f" ({self.column_name!r})"
        return f"{where}: {self.message}" if where else self.message


@dataclasses.dataclass(frozen=True)
class RowError:
    """One malformed row: where it is, what is wrong, and (a prefix of) its text."""

    path: str
    line: int
    column: int | None
    column_name: str | None
    message: str
    text: str

    def as_error(self) -> DataError:
        return DataError(self.message, self.path, self.line, self.column, self.column_name)


@dataclasses.dataclass
class Chunk:
    """Consecutive rows of the input: float64 arrays (or Arrow arrays for pass-through) by column."""

    columns: dict[str, object]
    first_line: int
    rows: int


def file_format(path: str | os.PathLike) -> str:
    """``"parquet"``, ``"csv.gz"`` or ``"csv"`` from a file name's extension (case-insensitive)."""
    name = str(path).lower()
    if name.endswith((".parquet", ".pq")):
        return "parquet"
    if name.endswith(".gz"):
        return "csv.gz"
    if name.endswith((".csv", ".txt")):
        return "csv"
    raise UsageError(f"{path}: unknown output format; use a name ending in .csv, .csv.gz or .parquet")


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
            if not (pa.types.is_floating(t) or pa.types.is_integer(t) or pa.types.is_decimal(t)):
                raise DataError(f"holds {t}, not numbers", self.label, None, self.names.index(name) + 1, name)
        wanted = list(dict.fromkeys(list(numeric) + list(passthrough)))
        start = 1
        try:
            for batch in self._pq.iter_batches(batch_size=self.batch_rows, columns=wanted, use_threads=True):
                cols: dict[str, object] = {}
                for name in wanted:
                    arr = batch.column(name)
                    if name in numeric:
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
            include_columns=wanted, column_types={n: pa.float64() for n in wanted},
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
                if not _NUMBER.fullmatch(cell):
                    bad = name
                    break
            if bad is not None:
                cell = fields[index[bad]]
                msg = "empty field, expected a number" if not cell.strip() else f"not a number: {cell[:40]!r}"
                errors.append(RowError(self.label, lineno, index[bad] + 1, bad, msg, text[:200]))
                continue
            for name in wanted:
                values[name].append(float(fields[index[name]]))
        return {n: np.asarray(v, dtype=np.float64) for n, v in values.items()}, errors

    # -- common ----------------------------------------------------------------------------
    def chunks(self, numeric: Sequence[str], passthrough: Sequence[str] = (), on_error: str = "fail",
               on_skip: Callable[[RowError], None] | None = None) -> Iterator[Chunk]:
        """Yield the rows in chunks; raise :class:`DataError` if the file holds no data rows."""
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


# ---------------------------------------------------------------------------------------------
# writers


def check_output(output: str | os.PathLike, inputs: Sequence[str | os.PathLike], overwrite: bool) -> Path:
    """Refuse OUTPUT equal to an INPUT, or existing without ``overwrite``; check its folder exists."""
    out = Path(output)
    for inp in inputs:
        same = out.exists() and Path(inp).exists() and os.path.samefile(out, inp)
        if same or out.resolve() == Path(inp).resolve():
            raise UsageError(f"{output}: output is the input file; choose another name")
    if out.exists() and not overwrite:
        raise UsageError(f"{output}: exists; pass --overwrite to replace it")
    if out.is_dir():
        raise UsageError(f"{output}: is a folder")
    parent = out.parent
    if not parent.is_dir():
        raise UsageError(f"{output}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{output}: folder {str(parent)!r} is not writable")
    return out


def encode_csv_rows(table) -> bytes:
    """The rows of a ``pyarrow.Table`` as CSV bytes (no header; floats in shortest round-trip form)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    buf = pa.BufferOutputStream()
    pacsv.write_csv(table, buf, write_options=pacsv.WriteOptions(include_header=False, batch_size=8192))
    return buf.getvalue().to_pybytes()


GZIP_LEVEL = 1
"""gzip compression level of ``.csv.gz`` outputs."""


def encode_csv_gzip_member(table) -> bytes:
    """:func:`encode_csv_rows` compressed as one gzip member."""
    return gzip.compress(encode_csv_rows(table), compresslevel=GZIP_LEVEL, mtime=0)


def _remove_quietly(path) -> None:
    """Delete a temporary file if there is one; a failure to delete must not hide the real error."""
    if path is not None:
        try:
            os.unlink(path)
        except OSError:
            pass


class AtomicOutput:
    """A table sink (CSV, CSV.gz or Parquet by extension, or CSV on a binary stream).

    The data goes to a temporary file beside ``path``; :meth:`commit` renames it over ``path``;
    :meth:`abort` (also called when leaving a ``with`` block on an exception) deletes it.
    """

    def __init__(self, path: str | os.PathLike | None, stream=None, fmt: str | None = None):
        self.path = None if path is None else Path(path)
        self.format = fmt or ("csv" if path is None else file_format(path))
        self._stream = stream
        self._tmp: str | None = None
        self._writer = None
        self._sink = None
        self._schema = None
        self.rows = 0

    def _open(self, table) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        self._schema = table.schema
        if self.path is not None:
            try:
                self._tmp = _mkstemp_beside(self.path)
            except OSError as exc:
                raise UsageError(f"{self.path}: cannot write in folder {str(self.path.parent)!r}: "
                                 f"{exc.strerror}") from None
            if self.format == "parquet":
                self._writer = pq.ParquetWriter(self._tmp, table.schema, compression="snappy", use_dictionary=False)
                return
            self._sink = pa.OSFile(self._tmp, "wb")
        else:
            self._sink = self._stream
        header = io.StringIO()
        csv.writer(header, lineterminator="\n").writerow(table.schema.names)
        data = header.getvalue().encode()
        self._sink.write(gzip.compress(data, compresslevel=GZIP_LEVEL, mtime=0) if self.format == "csv.gz" else data)
        self._writer = "csv"

    def encoder(self) -> Callable | None:
        """A thread-safe function turning a table into the bytes :meth:`write` appends, or None (Parquet).

        CSV: the rows as text; CSV.gz: those rows as one gzip member (a gzip file may hold many
        members one after the other; every reader decompresses them as one stream).
        """
        if self.format == "parquet":
            return None
        return encode_csv_rows if self.format == "csv" else encode_csv_gzip_member

    def write(self, table, encoded: bytes | None = None) -> None:
        """Append a ``pyarrow.Table`` (every call must have the same columns).

        ``encoded``: the table already encoded by :meth:`encoder`'s function (CSV rows, no header).
        """
        if self._writer is None:
            self._open(table)
        if self.format == "parquet":
            self._writer.write_table(table)
        else:
            self._sink.write(self.encoder()(table) if encoded is None else encoded)
        self.rows += table.num_rows

    def commit(self) -> None:
        """Finish the file and move it into place."""
        self._close()
        if self._tmp is not None:
            os.replace(self._tmp, self.path)
            self._tmp = None

    def _close(self) -> None:
        if self._writer is not None:
            if self._writer != "csv":
                self._writer.close()
            self._writer = None
        if self._sink is not None and self._sink is not self._stream:
            self._sink.close()
        if self._sink is self._stream and self._stream is not None:
            self._stream.flush()
        self._sink = None

    def abort(self) -> None:
        """Delete the temporary file; ``path`` is left as it was."""
        try:
            self._close()
        except Exception:
            pass
        _remove_quietly(self._tmp)
        self._tmp = None

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()


class ErrorReport:
    """Skipped rows, written as CSV (file, line, column, column_name, message, text) to a temp file.

    :meth:`commit` moves it to ``path`` (only when rows were skipped); the first few are kept in
    ``examples`` for the summary.
    """

    def __init__(self, path: str | os.PathLike | None):
        self.path = None if path is None else Path(path)
        self.count = 0
        self.examples: list[RowError] = []
        self._fh = None
        self._tmp = None

    def add(self, err: RowError) -> None:
        self.count += 1
        if len(self.examples) < 5:
            self.examples.append(err)
        if self.path is None:
            return
        if self._fh is None:
            try:
                self._tmp = _mkstemp_beside(self.path)
            except OSError as exc:
                raise UsageError(f"{self.path}: cannot write the error report: {exc.strerror}") from None
            self._fh = open(self._tmp, "w", newline="", encoding="utf-8")
            self._csv = csv.writer(self._fh, lineterminator="\n")
            self._csv.writerow(["file", "line", "column", "column_name", "message", "text"])
        self._csv.writerow([err.path, err.line, err.column or "", err.column_name or "", err.message, err.text])

    def commit(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
            os.replace(self._tmp, self.path)
            self._tmp = None

    def abort(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        _remove_quietly(self._tmp)
        self._tmp = None


# ---------------------------------------------------------------------------------------------
# layouts: which columns hold what, in which convention

STANDARD_GRAVITY = 9.80665
"""m/s^2 per g, to turn accelerometer readings in m/s^2 into g."""
ACCEL_UNITS = {"g": 1.0, "m/s^2": 1.0 / STANDARD_GRAVITY}
MAG_UNITS = {"uT": 1.0, "nT": 1e-3, "mG": 0.1, "G": 100.0}
TIME_NAMES = ("Time (s)", "time", "t", "timestamp", "time_s")
_XIO = re.compile(r"(Accelerometer|Gyroscope|Magnetometer) ([XYZ]) \((.+)\)")
_XIO_ACCEL_UNITS = {"g": "g", "m/s^2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2"}


@dataclasses.dataclass(frozen=True)
class OrientSpec:
    """What ``orient`` reads and how: columns, the input's convention, the output frame.

    ``axes`` (e.g. ``"NWU"``) and ``accel_sign`` (``"gravity"`` or ``"acceleration"``) describe the
    input readings; ``frame`` (``"ned"``, ``"android"``, ``"win8"``) is the output system.
    """

    accel: tuple[str, str, str]
    mag: tuple[str, str, str]
    gyro: tuple[str, ...] = ()
    time: str | None = None
    axes: str = "NED"
    accel_sign: str = "gravity"
    accel_units: str = "g"
    mag_units: str = "uT"
    frame: str = "ned"
    continuous: bool = False
    layout: str = "columns"

    @property
    def numeric(self) -> tuple[str, ...]:
        return tuple(self.accel) + tuple(self.mag)

    @property
    def passthrough(self) -> tuple[str, ...]:
        return ((self.time,) if self.time else ()) + tuple(self.gyro)

    def describe(self) -> str:
        return (f"{self.layout} layout, axes {self.axes}, accelerometer {self.accel_sign}-positive in "
                f"{self.accel_units}, magnetometer in {self.mag_units} -> frame {self.frame}")


def _split(cols: str | Sequence[str] | None, n: int, flag: str) -> tuple[str, ...] | None:
    if cols is None:
        return None
    names = tuple(c.strip() for c in cols.split(",")) if isinstance(cols, str) else tuple(cols)
    if len(names) != n:
        raise UsageError(f"{flag} takes {n} comma-separated column names, got {len(names)}: {cols!r}")
    return names


def orient_layout(names: Sequence[str], *, frame: str = "ned", axes: str | None = None,
                  accel_sign: str | None = None, accel_units: str | None = None, mag_units: str | None = None,
                  accel: str | Sequence[str] | None = None, mag: str | Sequence[str] | None = None,
                  gyro: str | Sequence[str] | None = None, time: str | None = None,
                  continuous: bool = False, label: str = "input") -> OrientSpec:
    """Recognise the input's layout from its header; flags given override what is recognised.

    Known layouts: the x-io one (``Time (s)``, ``Gyroscope X (deg/s)``, ..., ``Accelerometer X (g)``,
    ..., ``Magnetometer X (uT)``: NWU axes, acceleration-positive, g, uT) and a plain one
    (``ax,ay,az,mx,my,mz``, optional ``gx,gy,gz`` and a ``time``/``t`` column) whose convention is
    the output frame's own (its axes and accelerometer sign) unless ``axes``/``accel_sign`` say
    otherwise. Any other header needs ``accel`` and ``mag`` (three names each), and raises a
    :class:`UsageError` listing the columns found otherwise.
    """
    from .frames import earth_axes
    from .frames import frame as get_frame

    out = get_frame(frame)
    names = list(names)
    lower = {n.lower(): n for n in names}
    found: dict[str, object] = {}
    xio = {}
    for n in names:
        m = _XIO.fullmatch(n)
        if m:
            xio[(m.group(1), m.group(2))] = (n, m.group(3))
    if all((s, a) in xio for s in ("Accelerometer", "Magnetometer") for a in "XYZ"):
        unit = xio[("Accelerometer", "X")][1]
        found = dict(layout="x-io", axes="NWU", accel_sign="acceleration",
                     accel_units=_XIO_ACCEL_UNITS.get(unit, unit), mag_units=xio[("Magnetometer", "X")][1],
                     accel=tuple(xio[("Accelerometer", a)][0] for a in "XYZ"),
                     mag=tuple(xio[("Magnetometer", a)][0] for a in "XYZ"),
                     gyro=tuple(xio[("Gyroscope", a)][0] for a in "XYZ")
                     if all(("Gyroscope", a) in xio for a in "XYZ") else ())
    elif all(k in lower for k in ("ax", "ay", "az", "mx", "my", "mz")):
        found = dict(layout="plain", axes=out.axes, accel_sign=out.accelerometer, accel_units="g",
                     mag_units="uT", accel=tuple(lower[k] for k in ("ax", "ay", "az")),
                     mag=tuple(lower[k] for k in ("mx", "my", "mz")),
                     gyro=tuple(lower[k] for k in ("gx", "gy", "gz")) if all(k in lower for k in ("gx", "gy", "gz"))
                     else ())
    accel_cols = _split(accel, 3, "--accel") or found.get("accel")
    mag_cols = _split(mag, 3, "--mag") or found.get("mag")
    if accel_cols is None or mag_cols is None:
        raise UsageError(
            f"{label}: unknown column layout; columns found: {', '.join(repr(n) for n in names)}.\n"
            "  Name the columns with --accel X,Y,Z --mag X,Y,Z (optionally --gyro X,Y,Z, --time NAME) and give\n"
            "  their convention with --axes (e.g. NWU) --accel-sign gravity|acceleration --accel-units g|m/s^2\n"
            "  --mag-units uT, or rename them to ax,ay,az,mx,my,mz (plain layout).")
    gyro_cols = _split(gyro, 3, "--gyro") if gyro is not None else found.get("gyro", ())
    if time is None:
        time = next((n for n in TIME_NAMES if n in names), None) or next(
            (lower[n.lower()] for n in TIME_NAMES if n.lower() in lower), None)
    for name in (*accel_cols, *mag_cols, *gyro_cols, *((time,) if time else ())):
        if name not in names:
            raise UsageError(f"{label}: no column {name!r}; columns found: {', '.join(repr(n) for n in names)}")
    spec_axes = (axes or found.get("axes") or out.axes).upper()
    earth_axes(spec_axes)
    sign = accel_sign or found.get("accel_sign") or out.accelerometer
    if sign not in ("gravity", "acceleration"):
        raise UsageError(f"--accel-sign must be gravity or acceleration, got {sign!r}")
    a_units = accel_units or found.get("accel_units") or "g"
    m_units = mag_units or found.get("mag_units") or "uT"
    if a_units not in ACCEL_UNITS:
        raise UsageError(f"accelerometer units {a_units!r} not known; give --accel-units "
                         f"{'|'.join(ACCEL_UNITS)}")
    if m_units not in MAG_UNITS:
        raise UsageError(f"magnetometer units {m_units!r} not known; give --mag-units {'|'.join(MAG_UNITS)}")
    layout = found.get("layout", "columns") if accel is None and mag is None else "columns"
    return OrientSpec(accel=tuple(accel_cols), mag=tuple(mag_cols), gyro=tuple(gyro_cols), time=time,
                      axes=spec_axes, accel_sign=sign, accel_units=a_units, mag_units=m_units,
                      frame=out.name, continuous=continuous, layout=layout)


ORIENT_COLUMNS = ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "q0", "q1", "q2", "q3", "valid")


def orient_chunk(spec: OrientSpec, columns: dict[str, object], previous=None):
    """Orientation of one chunk: (output columns dict, ``previous`` for the next chunk).

    Readings are converted from the input convention into ``spec.frame`` with
    :func:`sensorframes.convert_vector`, then :meth:`Frame.ecompass` gives the global->sensor
    matrix R and the inclination δ (deg), :meth:`Frame.angles` roll, pitch, yaw, compass and tilt
    (deg) and :func:`sensorframes.quaternion_from_matrix` the quaternion. ``valid`` is False on
    degenerate samples (all outputs NaN there). ``previous`` carries the last valid
    (roll, pitch, yaw) for ``continuous`` traces across chunks.
    """
    import sensorframes as sf

    out_frame = sf.frame(spec.frame)
    accel = np.stack([columns[c] for c in spec.accel], axis=-1)
    mag = np.stack([columns[c] for c in spec.mag], axis=-1)
    if spec.accel_units != "g":
        accel = accel * ACCEL_UNITS[spec.accel_units]
    if spec.mag_units != "uT":
        mag = mag * MAG_UNITS[spec.mag_units]
    a = sf.convert_vector(accel, spec.axes, out_frame, "accelerometer", src_sign=spec.accel_sign)
    m = sf.convert_vector(mag, spec.axes, out_frame, "magnetometer")
    R, inclination = out_frame.ecompass(a, m)
    ang = out_frame.angles(R, continuous=spec.continuous, previous=previous)
    q = sf.quaternion_from_matrix(R)
    valid = np.isfinite(inclination)  # ecompass makes every output of a degenerate sample NaN
    out: dict[str, object] = {}
    if spec.time:
        out[spec.time] = columns[spec.time]
    for g in spec.gyro:
        out[g] = columns[g]
    for name, v in zip(("roll", "pitch", "yaw", "compass", "tilt"), ang):
        out[name] = v
    out["inclination"] = np.asarray(inclination, dtype=np.float64)
    for k in range(4):
        out[f"q{k}"] = q[:, k]
    out["valid"] = valid
    if spec.continuous and valid.any():
        last = np.flatnonzero(valid)[-1]
        previous = (ang.roll[last], ang.pitch[last], ang.yaw[last])
    return out, previous


# -- convert ------------------------------------------------------------------------------------

CONVENTIONS = ("ned", "android", "win8", "android-sm", "windows", "scipy")
"""Orientation conventions ``convert`` reads and writes.

``ned``, ``android``, ``win8``: the note's global->sensor matrix R, its scalar-first quaternion
(q0 >= 0) and its Euler angles in that frame. ``android-sm``: Android ``SensorManager``: the
device->world matrix of ``getRotationMatrix`` (``R.T`` of the Android frame) and the rotation-vector
quaternion of ``getQuaternionFromVector``, whose (active) matrix is that device->world matrix, so
its numbers are the project's Android quaternion (:mod:`sensorframes.android`). ``windows``:
Windows ``OrientationSensor``: sensor->world matrix ``R.T`` and quaternion ``conj(q)`` of the
Windows 8 frame (:mod:`sensorframes.windows`). ``scipy``: SciPy ``Rotation`` of the NED orientation,
``Rotation.from_matrix(R.T)``: matrix ``R.T`` and, scalar last, the project's NED quaternion
(:func:`sensorframes.scipy_interop.to_scipy`). Euler angles exist only for the three frames.
"""
_BASE = {"ned": "ned", "android": "android", "win8": "win8", "android-sm": "android", "windows": "win8",
         "scipy": "ned"}
_TRANSPOSED = ("android-sm", "windows", "scipy")
REPRESENTATIONS = ("quaternion", "matrix", "euler")
MATRIX_COLUMNS = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))


@dataclasses.dataclass(frozen=True)
class ConvertSpec:
    """What ``convert`` reads (``src_*``) and writes (``dst_*``); ``order`` is ``wxyz`` or ``xyzw``."""

    src_repr: str
    src_columns: tuple[str, ...]
    src_convention: str = "ned"
    src_order: str = "wxyz"
    dst_repr: str = "euler"
    dst_convention: str = "ned"
    dst_order: str = "wxyz"
    passthrough: tuple[str, ...] = ()
    continuous: bool = False

    @property
    def numeric(self) -> tuple[str, ...]:
        return self.src_columns

    def describe(self) -> str:
        src = self.src_repr + (f" ({self.src_order})" if self.src_repr == "quaternion" else "")
        dst = self.dst_repr + (f" ({self.dst_order})" if self.dst_repr == "quaternion" else "")
        return f"{src} in {self.src_convention} -> {dst} in {self.dst_convention}"

    def output_names(self) -> tuple[str, ...]:
        if self.dst_repr == "euler":
            body = ("roll", "pitch", "yaw", "compass", "tilt")
        elif self.dst_repr == "matrix":
            body = MATRIX_COLUMNS
        else:
            body = ("q0", "q1", "q2", "q3") if self.dst_order == "wxyz" else ("qx", "qy", "qz", "qw")
        return tuple(self.passthrough) + body


def convert_layout(names: Sequence[str], *, src_repr: str | None = None, columns: str | None = None,
                   src_convention: str = "ned", src_order: str | None = None, dst_repr: str = "euler",
                   dst_convention: str | None = None, dst_order: str = "wxyz", keep: str | None = None,
                   continuous: bool = False, label: str = "input") -> ConvertSpec:
    """Find the orientation columns of ``convert``'s input.

    Without ``columns``: a quaternion ``q0,q1,q2,q3`` (wxyz) or ``qw,qx,qy,qz`` (any column order,
    matched by name), else a matrix ``r11..r33`` (row-major), else Euler ``roll,pitch,yaw`` (deg).
    ``src_repr`` picks one when several are present. The time column passes through, and so do the
    ``keep`` columns.
    """
    names = list(names)
    lower = {n.lower(): n for n in names}
    for conv in (src_convention, dst_convention or src_convention):
        if conv not in CONVENTIONS:
            raise UsageError(f"unknown convention {conv!r}; expected one of {', '.join(CONVENTIONS)}")
    dst_convention = dst_convention or src_convention
    for rep in (src_repr, dst_repr):
        if rep is not None and rep not in REPRESENTATIONS:
            raise UsageError(f"unknown representation {rep!r}; expected one of {', '.join(REPRESENTATIONS)}")
    candidates: dict[str, tuple[tuple[str, ...], str]] = {}
    if all(f"q{k}" in lower for k in range(4)):
        candidates["quaternion"] = (tuple(lower[f"q{k}"] for k in range(4)), "wxyz")
    elif all(f"q{c}" in lower for c in "wxyz"):
        candidates["quaternion"] = (tuple(lower[f"q{c}"] for c in "wxyz"), "wxyz")
    if all(c in lower for c in MATRIX_COLUMNS):
        candidates["matrix"] = (tuple(lower[c] for c in MATRIX_COLUMNS), "wxyz")
    if all(c in lower for c in ("roll", "pitch", "yaw")):
        candidates["euler"] = (tuple(lower[c] for c in ("roll", "pitch", "yaw")), "wxyz")
    if columns is not None:
        cols = tuple(c.strip() for c in columns.split(","))
        rep = src_repr or {4: "quaternion", 9: "matrix", 3: "euler"}.get(len(cols))
        need = {"quaternion": 4, "matrix": 9, "euler": 3}
        if rep is None or len(cols) != need[rep]:
            raise UsageError(f"--columns needs 4 (quaternion), 9 (matrix) or 3 (Euler) names, got {len(cols)}")
        order = src_order or "wxyz"
    else:
        rep = src_repr or next((r for r in REPRESENTATIONS if r in candidates), None)
        if rep is None or rep not in candidates:
            raise UsageError(
                f"{label}: no orientation columns found; columns found: {', '.join(repr(n) for n in names)}.\n"
                "  Expected q0,q1,q2,q3 or qw,qx,qy,qz (quaternion), r11..r33 (matrix) or roll,pitch,yaw;\n"
                "  or name them with --columns A,B,C[,D...] and --from-repr quaternion|matrix|euler"
                " [--order wxyz|xyzw].")
        cols, order = candidates[rep]
        if src_order is not None and rep == "quaternion" and src_order != order:
            order = src_order
    if rep == "euler" and src_convention not in ("ned", "android", "win8"):
        raise UsageError(f"Euler angles are only read in the frames ned, android, win8, not {src_convention!r}")
    if dst_repr == "euler" and dst_convention not in ("ned", "android", "win8"):
        raise UsageError(f"Euler angles are only written in the frames ned, android, win8, not {dst_convention!r}")
    for c in cols:
        if c not in names:
            raise UsageError(f"{label}: no column {c!r}; columns found: {', '.join(repr(n) for n in names)}")
    passthrough = []
    time = next((n for n in TIME_NAMES if n in names), None)
    if time:
        passthrough.append(time)
    for k in (keep.split(",") if keep else []):
        k = k.strip()
        if k not in names:
            raise UsageError(f"{label}: no column {k!r} to keep; columns found: {', '.join(names)}")
        if k not in passthrough and k not in cols:
            passthrough.append(k)
    if order not in ("wxyz", "xyzw") or dst_order not in ("wxyz", "xyzw"):
        raise UsageError("quaternion order must be wxyz or xyzw")
    return ConvertSpec(src_repr=rep, src_columns=tuple(cols), src_convention=src_convention, src_order=order,
                       dst_repr=dst_repr, dst_convention=dst_convention, dst_order=dst_order,
                       passthrough=tuple(passthrough), continuous=continuous)


def convert_chunk(spec: ConvertSpec, columns: dict[str, object], previous=None):
    """Re-express the orientation columns of one chunk: (output columns dict, ``previous``)."""
    import sensorframes as sf

    src = np.stack([columns[c] for c in spec.src_columns], axis=-1)
    base_src, base_dst = _BASE[spec.src_convention], _BASE[spec.dst_convention]
    if spec.src_repr == "quaternion":
        q = src if spec.src_order == "wxyz" else src[:, [3, 0, 1, 2]]
        if spec.src_convention == "windows":
            from .conventions.windows import from_orientation_sensor

            R = from_orientation_sensor(q)
        else:
            R = sf.matrix_from_quaternion(q)
    elif spec.src_repr == "matrix":
        R = src.reshape(-1, 3, 3)
        if spec.src_convention in _TRANSPOSED:
            R = np.swapaxes(R, -1, -2)
    else:
        R = sf.frame(base_src).matrix(src[:, 0], src[:, 1], src[:, 2])
    if base_src != base_dst:
        R = sf.convert_matrix(R, sf.frame(base_src), sf.frame(base_dst))
    out: dict[str, object] = {c: columns[c] for c in spec.passthrough}
    names = spec.output_names()[len(spec.passthrough):]
    if spec.dst_repr == "euler":
        ang = sf.frame(base_dst).angles(R, continuous=spec.continuous, previous=previous)
        for name, v in zip(names, ang):
            out[name] = v
        ok = np.isfinite(ang.roll)
        if spec.continuous and ok.any():
            last = np.flatnonzero(ok)[-1]
            previous = (ang.roll[last], ang.pitch[last], ang.yaw[last])
        return out, previous
    if spec.dst_repr == "matrix":
        if spec.dst_convention in _TRANSPOSED:
            R = np.swapaxes(R, -1, -2)
        flat = np.ascontiguousarray(R).reshape(-1, 9)
        for k, name in enumerate(names):
            out[name] = flat[:, k]
    else:
        if spec.dst_convention == "windows":
            from .conventions.windows import orientation_sensor

            q = orientation_sensor(R)[0]
        else:
            q = sf.quaternion_from_matrix(R)
        if spec.dst_order == "xyzw":
            q = q[:, [1, 2, 3, 0]]
        for k, name in enumerate(names):
            out[name] = q[:, k]
    return out, previous


# ---------------------------------------------------------------------------------------------
# a whole file


@dataclasses.dataclass
class Summary:
    """Running statistics of a run (mergeable, for many files): rows, invalid rows, heading, inclination."""

    rows: int = 0
    invalid: int = 0
    skipped: int = 0
    files: int = 0
    heading_cos: float = 0.0
    heading_sin: float = 0.0
    heading_n: int = 0
    incl_n: int = 0
    incl_sum: float = 0.0
    incl_sq: float = 0.0
    incl_min: float = float("inf")
    incl_max: float = float("-inf")
    tilt_max: float = float("-inf")
    time_first: float | None = None
    time_last: float | None = None

    def update(self, out: dict[str, object], time: str | None = None) -> None:
        n = len(next(iter(out.values()))) if out else 0
        self.rows += n
        if "valid" in out:
            ok = np.asarray(out["valid"], dtype=bool)
        else:
            body = [np.asarray(v) for k, v in out.items() if k in ("roll", "q0", "qw", "r11")]
            ok = np.isfinite(body[0]) if body else np.ones(n, dtype=bool)
        self.invalid += int(n - np.count_nonzero(ok))
        if "compass" in out:
            c = np.radians(np.asarray(out["compass"])[ok])
            self.heading_cos += float(np.cos(c).sum())
            self.heading_sin += float(np.sin(c).sum())
            self.heading_n += int(c.size)
        if "inclination" in out:
            d = np.asarray(out["inclination"])[ok]
            if d.size:
                self.incl_n += int(d.size)
                self.incl_sum += float(d.sum())
                self.incl_sq += float((d * d).sum())
                self.incl_min = min(self.incl_min, float(d.min()))
                self.incl_max = max(self.incl_max, float(d.max()))
        if "tilt" in out:
            t = np.asarray(out["tilt"])[ok]
            if t.size:
                self.tilt_max = max(self.tilt_max, float(t.max()))
        if time and time in out and n:
            tv = out[time]
            try:
                first, last = float(tv[0].as_py() if hasattr(tv[0], "as_py") else tv[0]), None
                last = float(tv[-1].as_py() if hasattr(tv[-1], "as_py") else tv[-1])
            except (TypeError, ValueError):
                first = last = None
            if first is not None:
                if self.time_first is None:
                    self.time_first = first
                self.time_last = last

    def merge(self, other: Summary) -> Summary:
        for f in ("rows", "invalid", "skipped", "files", "heading_cos", "heading_sin", "heading_n", "incl_n",
                  "incl_sum", "incl_sq"):
            setattr(self, f, getattr(self, f) + getattr(other, f))
        self.incl_min = min(self.incl_min, other.incl_min)
        self.incl_max = max(self.incl_max, other.incl_max)
        self.tilt_max = max(self.tilt_max, other.tilt_max)
        if self.time_first is None:
            self.time_first = other.time_first
        if other.time_last is not None:
            self.time_last = other.time_last
        return self

    def lines(self) -> list[str]:
        """The one-screen summary."""
        pct = 100.0 * self.invalid / self.rows if self.rows else 0.0
        out = [f"rows:            {self.rows}" + (f" in {self.files} files" if self.files > 1 else "")]
        out.append(f"invalid rows:    {self.invalid} ({pct:.2f}%, degenerate or non-finite; kept, valid=false)")
        if self.skipped:
            out.append(f"skipped rows:    {self.skipped} (malformed, --on-error skip)")
        if self.time_first is not None and self.time_last is not None:
            out.append(f"time:            {self.time_first:g} .. {self.time_last:g}")
        if self.heading_n:
            r = min(np.hypot(self.heading_cos, self.heading_sin) / self.heading_n, 1.0)
            mean = np.degrees(np.arctan2(self.heading_sin, self.heading_cos)) % 360.0
            spread = np.degrees(np.sqrt(-2.0 * np.log(r))) if r > 0 else float("inf")
            out.append(f"compass heading: circular mean {mean:.1f} deg, circular std {spread:.1f} deg")
        if self.incl_n:
            m = self.incl_sum / self.incl_n
            sd = np.sqrt(max(self.incl_sq / self.incl_n - m * m, 0.0))
            out.append(f"inclination:     mean {m:.2f} deg, std {sd:.2f}, min {self.incl_min:.2f}, "
                       f"max {self.incl_max:.2f}")
        if self.tilt_max > float("-inf"):
            out.append(f"tilt:            max {self.tilt_max:.1f} deg")
        return out


def _to_table(out: dict[str, object]):
    import pyarrow as pa

    return pa.table({k: v for k, v in out.items()})


def _computed(fn, spec, chunks: Iterator[Chunk], threads: int, encode: Callable | None = None):
    """(chunk, output columns, table, encoded) in input order, computed on up to ``threads`` threads.

    NumPy and Arrow release the GIL in their loops, so chunks overlap with reading and writing.
    At most ``threads + 1`` chunks are in flight, so memory stays bounded. ``--continuous`` carries
    state from chunk to chunk and runs in order on one thread.
    """
    if threads <= 1 or getattr(spec, "continuous", False):
        previous = None
        for chunk in chunks:
            out, previous = fn(spec, chunk.columns, previous)
            yield chunk, out, _to_table(out), None
        return
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    def work(columns):
        out, _ = fn(spec, columns, None)
        table = _to_table(out)
        return out, table, encode(table) if encode is not None else None

    with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="sensorframes") as pool:
        pending: deque = deque()
        try:
            for chunk in chunks:
                pending.append((chunk, pool.submit(work, chunk.columns)))
                if len(pending) > threads:
                    done, fut = pending.popleft()
                    yield (done, *fut.result())
            while pending:
                done, fut = pending.popleft()
                yield (done, *fut.result())
        finally:
            for _, fut in pending:
                fut.cancel()


def default_threads() -> int:
    """Compute threads for the local engine: the CPUs available, at most 4."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(n, 4))


def process_file(kind: str, spec: OrientSpec | ConvertSpec, reader: Reader, sink: AtomicOutput, *,
                 on_error: str = "fail", report: ErrorReport | None = None,
                 progress: Callable[[int], None] | None = None, limit_rows: int | None = None,
                 threads: int = 1, check: Callable[[], None] | None = None) -> Summary:
    """Run ``orient`` or ``convert`` (``kind``) over every chunk of ``reader`` into ``sink``.

    The same function serves the local engine and every Dask task; the output does not depend on
    ``threads`` or on the chunk sizes. ``limit_rows`` stops writing after that many rows (the
    statistics still cover the whole file). ``check`` is called after every chunk (the command line
    raises there when interrupted). The caller commits or aborts ``sink``.
    """
    fn = orient_chunk if kind == "orient" else convert_chunk
    summary = Summary(files=1)
    report = report or ErrorReport(None)
    written = 0
    last_pos = 0
    time = getattr(spec, "time", None) or next((p for p in getattr(spec, "passthrough", ()) if p in TIME_NAMES),
                                               None)
    chunks = reader.chunks(spec.numeric, spec.passthrough, on_error=on_error, on_skip=report.add)
    for _chunk, out, table, encoded in _computed(fn, spec, chunks, threads, sink.encoder()):
        summary.update(out, time)
        if limit_rows is None:
            sink.write(table, encoded)
        elif written < limit_rows:
            table = table.slice(0, limit_rows - written)
            sink.write(table)
            written += table.num_rows
        if progress is not None:
            progress(reader.position - last_pos)
            last_pos = reader.position
        if check is not None:
            check()
    summary.skipped = report.count
    return summary
