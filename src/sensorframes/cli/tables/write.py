"""The one atomic writer: every file the command line writes appears whole or not at all.

A file is written to a temporary file beside its destination (same folder, so the final rename is
atomic) named ``.NAME.sensorframes-PID.part``, and renamed over NAME only when complete. Table
outputs (:class:`AtomicOutput`), error reports (:class:`ErrorReport`), PNG figures
(:func:`write_atomically`) and the Dask engine's staging folder (:func:`staging_folder`) all go
through :class:`AtomicFile`.
"""

from __future__ import annotations

import contextlib
import csv
import gzip
import io
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from ..errors import UsageError

TEMP_TAG = "sensorframes"
"""Part of every temporary name, so that a later run can tell its own leftovers from other files."""
GZIP_LEVEL = 1
"""gzip compression level of ``.csv.gz`` outputs."""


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


def remove_quietly(path: str | os.PathLike | None) -> None:
    """Delete a temporary file if there is one; a failure to delete must not hide the real error."""
    if path is not None:
        with contextlib.suppress(OSError):
            os.unlink(path)


class AtomicFile:
    """A temporary file beside ``path``, renamed over it by :meth:`commit`, deleted by :meth:`abort`.

    The temporary file gets the permissions a new file would get (not ``mkstemp``'s 0600).
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        try:
            fd, self.tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.{TEMP_TAG}-{os.getpid()}-",
                                            suffix=".part")
        except OSError as exc:
            raise UsageError(f"{self.path}: cannot write in folder {str(self.path.parent)!r}: {exc.strerror}") from None
        os.close(fd)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(self.tmp, 0o666 & ~mask)

    def commit(self) -> None:
        if self.tmp is not None:
            os.replace(self.tmp, self.path)
            self.tmp = None

    def abort(self) -> None:
        remove_quietly(self.tmp)
        self.tmp = None


def write_atomically(path: str | os.PathLike, write: Callable[[object], None]) -> Path:
    """Call ``write(binary file)`` on a temporary file beside ``path``, then rename it over ``path``."""
    target = AtomicFile(path)
    try:
        with open(target.tmp, "wb") as fh:
            write(fh)
        target.commit()
    except BaseException:
        target.abort()
        raise
    return Path(path)


@contextlib.contextmanager
def staging_folder(out: Path) -> Iterator[Path]:
    """A temporary folder beside ``out`` to fill; renamed over ``out`` (replacing it) on success."""
    try:
        staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.{TEMP_TAG}-{os.getpid()}-",
                                        suffix=".part"))
    except OSError as exc:
        raise UsageError(f"{out}: cannot write in folder {str(out.parent)!r}: {exc.strerror}") from None
    try:
        yield staging
        if out.exists():
            shutil.rmtree(out)
        os.replace(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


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


def encode_csv_gzip_member(table) -> bytes:
    """:func:`encode_csv_rows` compressed as one gzip member."""
    return gzip.compress(encode_csv_rows(table), compresslevel=GZIP_LEVEL, mtime=0)


class AtomicOutput:
    """A table sink (CSV, CSV.gz or Parquet by extension, or CSV on a binary stream).

    The data goes to an :class:`AtomicFile` beside ``path``; :meth:`commit` renames it over
    ``path``; :meth:`abort` (also called when leaving a ``with`` block on an exception) deletes it.
    """

    def __init__(self, path: str | os.PathLike | None, stream=None, fmt: str | None = None):
        self.path = None if path is None else Path(path)
        self.format = fmt or ("csv" if path is None else file_format(path))
        self._stream = stream
        self._file: AtomicFile | None = None
        self._writer = None
        self._sink = None
        self.rows = 0

    def _open(self, table) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        if self.path is not None:
            self._file = AtomicFile(self.path)
            if self.format == "parquet":
                self._writer = pq.ParquetWriter(self._file.tmp, table.schema, compression="snappy",
                                                use_dictionary=False)
                return
            self._sink = pa.OSFile(self._file.tmp, "wb")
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
        if self._file is not None:
            self._file.commit()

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
        with contextlib.suppress(Exception):
            self._close()
        if self._file is not None:
            self._file.abort()

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()


class ErrorReport:
    """Skipped rows, written as CSV (file, line, column, column_name, message, text) to an :class:`AtomicFile`.

    :meth:`commit` moves it to ``path`` (only when rows were skipped); the first few are kept in
    ``examples`` for the summary.
    """

    def __init__(self, path: str | os.PathLike | None):
        self.path = None if path is None else Path(path)
        self.count = 0
        self.examples: list = []
        self._fh = None
        self._file: AtomicFile | None = None

    def add(self, err) -> None:
        """Record one :class:`~sensorframes.cli.errors.RowError`."""
        self.count += 1
        if len(self.examples) < 5:
            self.examples.append(err)
        if self.path is None:
            return
        if self._fh is None:
            self._file = AtomicFile(self.path)
            self._fh = open(self._file.tmp, "w", newline="", encoding="utf-8")
            self._csv = csv.writer(self._fh, lineterminator="\n")
            self._csv.writerow(["file", "line", "column", "column_name", "message", "text"])
        self._csv.writerow([err.path, err.line, err.column or "", err.column_name or "", err.message, err.text])

    def commit(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
            self._file.commit()

    def abort(self) -> None:
        if self._fh is not None:
            with contextlib.suppress(OSError):
                self._fh.close()
            self._fh = None
        if self._file is not None:
            self._file.abort()
