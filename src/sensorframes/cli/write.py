"""The one atomic writer: every file the command line writes appears whole or not at all.

A file is written to a temporary file beside its destination (same folder, so the final rename is
atomic) named ``.NAME.sensorframes-PID-XXXXXXXX.part`` (PID: the writing process; X: random), and
renamed over NAME only when complete. Without ``overwrite`` the rename never replaces a file that
appeared at NAME during the run (a hard link, which fails if NAME exists). Each new temporary first
removes the stale temporaries of the same NAME left by processes that are no longer alive (a run
killed with SIGKILL). Table outputs (:class:`AtomicOutput`), error reports (:class:`ErrorReport`),
PNG figures (:func:`write_atomically`) and the Dask engine's staging folder (:func:`staging_folder`)
all go through :class:`AtomicFile`.

Output to a stream (stdout, or an OUTPUT that is a device or a FIFO such as ``/dev/null``) is
spooled: the whole table goes to a temporary spool first and is copied to the stream only when
complete, with every write checked (a short or failed write is an ``OSError`` naming the stream).
An OUTPUT of ``-`` (:data:`STDOUT`) is stdout for every command that writes one file (``orient``,
``convert``, ``calibrate``, ``report``); a whole-file output (``calibrate``'s JSON, ``report``'s page)
goes through :func:`write_whole`, the same rules as a table's.
"""

from __future__ import annotations

import contextlib
import csv
import gzip
import hashlib
import io
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import UsageError
from ..readers.formats import file_format
from . import interrupts
from .streams import copy_to_stream, is_special, is_stream_target, new_spool, open_stream, write_to_stream

TEMP_TAG = "sensorframes"
"""Part of every temporary name, so that a later run can tell its own leftovers from other files."""
GZIP_LEVEL = 1
"""gzip compression level of ``.csv.gz`` outputs."""
NAME_KEPT = 120
"""Characters of a long output name kept in its temporary's name (the rest is a hash), so that the
temporary of a valid name is a valid name too (a file name has at most 255 bytes)."""


def remove_quietly(path: str | os.PathLike | None) -> None:
    """Delete a temporary file if there is one; a failure to delete must not hide the real error."""
    if path is not None:
        with contextlib.suppress(OSError):
            os.unlink(path)


def _stem(path: Path) -> str:
    """``path``'s name as its temporaries show it: a long name cut to :data:`NAME_KEPT` characters and a hash."""
    name = path.name
    if len(name.encode("utf-8", "surrogateescape")) <= NAME_KEPT:
        return name
    digest = hashlib.sha256(name.encode("utf-8", "surrogateescape")).hexdigest()[:16]
    return f"{name[:NAME_KEPT // 2]}~{digest}"


def temp_prefix(path: Path) -> str:
    """The start of every temporary name of ``path`` written by this process."""
    return f".{_stem(path)}.{TEMP_TAG}-{os.getpid()}-"


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (on this machine); unknown counts as alive."""
    if pid == os.getpid() or os.name == "nt":  # on Windows os.kill(pid, 0) would terminate it: never ask
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. PermissionError: it exists, owned by someone else
        return True
    return True


def remove_stale(path: str | os.PathLike) -> list[Path]:
    """Delete the temporaries of ``path`` (files or staging folders) whose writing process is gone.

    Only names ``.NAME.sensorframes-PID-XXXX.part`` of this very NAME are considered, and only when
    no process PID exists; returns what was removed.
    """
    path = Path(path)
    start = f".{_stem(path)}.{TEMP_TAG}-"
    removed = []
    try:
        entries = list(os.scandir(path.parent))
    except OSError:
        return removed
    for entry in entries:
        if not (entry.name.startswith(start) and entry.name.endswith(".part")):
            continue
        pid, sep, _ = entry.name[len(start):].partition("-")
        if not (sep and pid.isdigit()) or pid_alive(int(pid)):
            continue
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def created_meanwhile(path: Path) -> UsageError:
    return UsageError(f"{path}: appeared while the run was writing; left as it is (pass --overwrite to replace it)")


def publish(tmp: str | os.PathLike, path: Path, overwrite: bool) -> None:
    """Rename ``tmp`` to ``path``; without ``overwrite`` never replace a file that exists by then.

    A device, FIFO or socket at ``path`` is never renamed over (it is written to: :mod:`.streams`).
    """
    if is_special(path):
        raise UsageError(f"{path}: is a device or FIFO now; it is written to, never replaced: left as it is")
    if overwrite:
        os.replace(tmp, path)
        return
    try:
        os.link(tmp, path)  # fails if path exists: no window between a check and the rename
    except FileExistsError:
        raise created_meanwhile(path) from None
    except OSError:  # a file system without hard links
        if os.path.lexists(path):
            raise created_meanwhile(path) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)



def discard(file, spool) -> None:
    """Abort a temporary file and close a spool, whichever there is (cleanup never raises for the spool)."""
    if file is not None:
        file.abort()
    if spool is not None:
        with contextlib.suppress(Exception):
            spool.close()

class AtomicFile:
    """A temporary file beside ``path``, renamed over it by :meth:`commit`, deleted by :meth:`abort`.

    The temporary file gets the permissions a new file would get (not ``mkstemp``'s 0600). A
    symbolic link at ``path`` is kept: its target is written. Without ``overwrite``, :meth:`commit`
    refuses (:class:`UsageError`) to replace a file that appeared at ``path`` meanwhile.
    """

    def __init__(self, path: str | os.PathLike, overwrite: bool = True):
        self.path = Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)
        self.overwrite = overwrite
        self.tmp = None
        remove_stale(self.path)
        with interrupts.deferred():  # an interrupt here would leave a temporary nobody knows of
            try:
                fd, self.tmp = tempfile.mkstemp(dir=self.path.parent, prefix=temp_prefix(self.path), suffix=".part")
            except OSError as exc:
                raise UsageError(f"{self.path}: cannot write in folder {str(self.path.parent)!r}: "
                                 f"{exc.strerror}") from None
            os.close(fd)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(self.tmp, 0o666 & ~mask)

    def commit(self) -> None:
        if self.tmp is not None:
            publish(self.tmp, self.path, self.overwrite)
            self.tmp = None

    def abort(self) -> None:
        remove_quietly(self.tmp)
        self.tmp = None


def write_atomically(path: str | os.PathLike, write: Callable[[object], None], overwrite: bool = True) -> Path:
    """Call ``write(binary file)`` on a temporary file beside ``path``, then rename it over ``path``.

    A device or FIFO at ``path`` (:func:`~.streams.is_stream_target`) is written to instead, once
    the whole content is spooled."""
    if is_stream_target(path):
        return write_to_stream(path, write)
    target = AtomicFile(path, overwrite)
    try:
        with open(target.tmp, "wb") as fh:
            write(fh)
        target.commit()
    except BaseException:
        target.abort()
        raise
    return Path(path)


STDOUT = "-"
"""The OUTPUT name that means standard output."""


def is_stdout(output: str | os.PathLike | None) -> bool:
    """Whether ``-o`` names standard output: absent, or :data:`STDOUT`."""
    return output is None or str(output) == STDOUT


def stdout_stream():
    """The binary stdout, its text layer flushed first; ``UsageError`` when stdout is closed."""
    if sys.stdout is None:
        raise UsageError("stdout is closed; give -o OUTPUT")
    sys.stdout.flush()
    return sys.stdout.buffer


def write_whole(output: Path | None, data: bytes, overwrite: bool) -> str:
    """The one writer of a command's whole-file output (``calibrate``'s JSON, ``report``'s page); returns
    the name written.

    ``None`` (``-o -`` or no ``-o``): stdout, every write checked. A device or FIFO: written into, never
    replaced. Anything else: a temporary file beside OUTPUT renamed over it (:func:`write_atomically`),
    which without ``overwrite`` never replaces a file that appeared at OUTPUT during the run. ``output``
    must have been checked by :func:`check_output` first.
    """
    if output is None:
        with new_spool() as spool:
            spool.write(data)
            copy_to_stream(spool, stdout_stream(), "<stdout>")
        return "<stdout>"
    write_atomically(output, lambda fh: fh.write(data), overwrite=overwrite)
    return str(output)


def check_output(output: str | os.PathLike, inputs: Sequence[str | os.PathLike], overwrite: bool) -> Path:
    """Refuse OUTPUT equal to an INPUT or inside an INPUT folder, or existing without ``overwrite``;
    check its folder exists.

    A device or FIFO (e.g. ``/dev/null``, :func:`~.streams.is_stream_target`) is accepted as it is:
    it is written to, never renamed over. An input folder (a Sensor Logger export) holds every file
    under it: an output there would be one of its inputs, now or on the next run.
    """
    out = Path(output)
    for inp in inputs:
        same = out.exists() and Path(inp).exists() and os.path.samefile(out, inp)
        if same or out.resolve() == Path(inp).resolve():
            raise UsageError(f"{output}: output is the input file; choose another name")
        if Path(inp).is_dir() and Path(inp).resolve() in out.resolve().parents:
            raise UsageError(f"{output}: output is inside the input folder {str(inp)!r}, whose files are the "
                             "input; choose a name outside it")
    if is_stream_target(out):
        return out
    if out.is_dir():
        raise UsageError(f"{output}: is a folder")
    if os.path.lexists(out) and not overwrite:
        raise UsageError(f"{output}: exists; pass --overwrite to replace it")
    parent = Path(os.path.realpath(out)).parent
    if not parent.is_dir():
        if out.is_symlink():
            raise UsageError(f"{output}: is a symbolic link to {os.readlink(out)!r}, whose folder "
                             f"{str(parent)!r} does not exist")
        raise UsageError(f"{output}: folder {str(out.parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{output}: folder {str(out.parent)!r} is not writable")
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

    The data goes to an :class:`AtomicFile` beside ``path`` (or, for a ``stream``, to a spool);
    :meth:`commit` renames it over ``path`` (or copies the spool to the stream, every write
    checked); :meth:`abort` (also called when leaving a ``with`` block on an exception) deletes it.
    ``stream_name`` names the stream in errors; ``close_stream`` closes it at the end (a device
    opened for this output, not stdout).
    """

    def __init__(self, path: str | os.PathLike | None, stream=None, fmt: str | None = None,
                 overwrite: bool = True, stream_name: str = "<stdout>", close_stream: bool = False):
        self.path = None if path is None else Path(path)
        self.format = fmt or ("csv" if path is None else file_format(path))
        self.overwrite = overwrite
        self.stream_name = stream_name
        self._stream = stream
        self._close_stream = close_stream
        self._spool = None
        self._file: AtomicFile | None = None
        self._writer = None
        self._sink = None
        self.rows = 0

    def _open(self, table) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        if self.path is not None:
            self._file = AtomicFile(self.path, self.overwrite)
            where = self._file.tmp
            if self.format != "parquet":
                self._sink = pa.OSFile(self._file.tmp, "wb")
        else:
            self._spool = new_spool()
            where = pa.PythonFile(self._spool, mode="w")
            self._sink = self._spool
        if self.format == "parquet":
            self._writer = pq.ParquetWriter(where, table.schema, compression="snappy", use_dictionary=False)
            return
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
        """Finish the file and move it into place (:meth:`finish`, then :meth:`publish`)."""
        self.finish()
        self.publish()

    def finish(self) -> None:
        """Write the file to its end (where a full disk shows); nothing is visible at ``path`` yet."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            if writer != "csv":
                writer.close()
        if self._sink is not None and self._sink is not self._spool:
            sink, self._sink = self._sink, None
            sink.close()

    def publish(self) -> None:
        """Rename the finished file over ``path``, or copy the spool to the stream."""
        if self._file is not None:
            self._file.commit()
        elif self._spool is not None:
            spool, self._spool, self._sink = self._spool, None, None
            try:
                copy_to_stream(spool, self._stream, self.stream_name)
            finally:
                spool.close()
        self._release()

    def _release(self) -> None:
        if self._close_stream and self._stream is not None:
            stream, self._stream = self._stream, None
            with contextlib.suppress(OSError):
                stream.close()

    def abort(self) -> None:
        """Delete the temporary file (or the spool); ``path`` is left as it was."""
        try:
            with contextlib.suppress(Exception):
                self.finish()
        finally:
            discard(self._file, self._spool)
            self._spool = None
            self._release()

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()


class ErrorReport:
    """Skipped rows, written as CSV (file, line, column, column_name, message, text) to an :class:`AtomicFile`.

    :meth:`commit` moves it to ``path`` (only when rows were skipped); the first few are kept in
    ``examples`` for the summary. A device or FIFO as ``path`` is written to (through a spool, when
    complete), never replaced.
    """

    def __init__(self, path: str | os.PathLike | None, overwrite: bool = True):
        self.path = None if path is None else Path(path)
        self.overwrite = overwrite
        self.count = 0
        self.examples: list = []
        self._fh = None
        self._file: AtomicFile | None = None
        self._spool = None

    def add(self, err) -> None:
        """Record one :class:`~sensorframes.errors.RowError`."""
        self.count += 1
        if len(self.examples) < 5:
            self.examples.append(err)
        if self.path is None:
            return
        if self._fh is None:
            if is_stream_target(self.path):
                self._spool = new_spool()
                self._fh = io.TextIOWrapper(self._spool, encoding="utf-8", newline="")
            else:
                self._file = AtomicFile(self.path, self.overwrite)
                self._fh = open(self._file.tmp, "w", newline="", encoding="utf-8")
            self._csv = csv.writer(self._fh, lineterminator="\n")
            self._csv.writerow(["file", "line", "column", "column_name", "message", "text"])
        self._csv.writerow([err.path, err.line, err.column or "", err.column_name or "", err.message, err.text])

    def finish(self) -> None:
        """Close the report file (where a full disk shows)."""
        if self._fh is not None:
            fh, self._fh = self._fh, None
            if self._spool is not None:
                fh.flush()
                fh.detach()  # the spool stays open until it is copied
            else:
                fh.close()

    def publish(self) -> None:
        if self._file is not None:
            self._file.commit()
        elif self._spool is not None:
            spool, self._spool = self._spool, None
            try:
                with open_stream(self.path) as stream:
                    copy_to_stream(spool, stream, str(self.path))
            finally:
                spool.close()

    def commit(self) -> None:
        self.finish()
        self.publish()

    def abort(self) -> None:
        """Delete the temporary report, even when closing it fails (a full disk)."""
        fh, self._fh = self._fh, None
        try:
            if fh is not None:
                with contextlib.suppress(Exception):
                    fh.close()
        finally:
            discard(self._file, self._spool)
            self._spool = None
