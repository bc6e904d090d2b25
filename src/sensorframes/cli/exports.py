"""``orient -o out.mcap`` and ``orient -o BAG --format ros2bag``: the orientation in the formats other tools open.

The output is chosen here, once: ``--format NAME`` (a writer of :data:`sensorframes.writers.WRITERS`),
else OUTPUT's suffix (``.mcap``); anything else is the table outputs' (CSV, CSV.gz, Parquet). For such
an output, :func:`wrap` turns ``orient``'s :class:`~.orient.OrientSpec` into an :class:`ExportSpec`,
whose chunks carry the readings in SI units beside the orientation (:func:`sensorframes.writers.imu_rows`),
and :func:`sink` gives the :class:`ExportSink` that writes them with the writer, in place of a table
sink. The output contract is the table outputs': an existing OUTPUT needs ``--overwrite``; the output is
written beside its destination under a temporary name (a file, or a staging folder for a bag) and renamed
into place only when complete, deleted on an error or an interrupt; it is never an input, a FIFO or a
device.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import writers
from ..errors import UsageError
from . import interrupts
from .streams import is_stream_target
from .write import AtomicFile, check_output, created_meanwhile, is_stdout, remove_stale, temp_prefix

PREFIX = "sensorframes.export."
"""Prefix of the columns an :class:`ExportSpec` chunk adds for its sink (never a log's or a table's name)."""


def chosen(args) -> type | None:
    """The writer ``orient``'s arguments ask for, or None for a table output."""
    name = getattr(args, "format", None)
    if name is not None:
        return writers.writer_named(name)
    output = getattr(args, "output", None)
    if args.command != "orient" or output is None:
        return None
    return writers.writer_for_suffix(output)


def preload(args) -> None:
    """Import the writer's package before the signal handlers are armed (the run then imports nothing)."""
    writer = chosen(args) if getattr(args, "command", None) == "orient" else None
    if writer is None:
        return
    with contextlib.suppress(ImportError):  # the run says which extra to install
        if writer.name == "mcap":
            import mcap.writer  # noqa: F401
        else:
            import rosbags.rosbag2  # noqa: F401
            import rosbags.typesys  # noqa: F401


def _require(writer: type) -> None:
    try:
        preload_module = "mcap.writer" if writer.name == "mcap" else "rosbags.rosbag2"
        __import__(preload_module)
    except ImportError:
        raise UsageError(f"--format {writer.name} needs the {writer.package!r} package: pip install "
                         f"'sensorframes[{writer.extra}]'") from None


@dataclasses.dataclass(frozen=True)
class ExportSpec:
    """``orient``'s :class:`~.orient.OrientSpec` whose chunks also carry the readings in SI units
    (columns named :data:`PREFIX` ``+ time_ns, ax.., gx.., mx..``) for an :class:`ExportSink`."""

    inner: object
    writer: type

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def prepare(self, source):
        inner, notes = self.inner.prepare(source)
        return dataclasses.replace(self, inner=inner), notes

    def chunk(self, columns: dict, state):
        out, state = self.inner.chunk(columns, state)
        rows = writers.imu_rows(self.inner.conventions, self.inner.settings, columns, out)
        extra = {PREFIX + "time_ns": rows.time_ns}
        for key, v in (("a", rows.accel), ("g", rows.gyro), ("m", rows.mag)):
            if v is not None:
                extra.update((f"{PREFIX}{key}{axis}", v[:, i]) for i, axis in enumerate("xyz"))
        return {**out, **extra}, state

    def summary_lines(self, state) -> list[str]:
        return [*self.inner.summary_lines(state), f"output:          {self.writer.layout(self.inner.settings.frame)}"]


def wrap(args, spec):
    """``spec`` as an :class:`ExportSpec` when the arguments ask for a writer; ``spec`` otherwise."""
    writer = chosen(args)
    if writer is None:
        return spec
    if args.command != "orient":
        raise UsageError(f"--format {writer.name} is an output of orient")
    if getattr(args, "engine", "local") == "dask":
        raise UsageError(f"--format {writer.name} writes one output of one log: use the local engine "
                         "(without --engine dask)")
    conv = spec.conventions
    if conv.time is None:
        raise UsageError(f"{writer.name} output needs each row's time and the log has no time column; give "
                         "--time NAME (and --time-units)")
    if conv.time_unit is None:
        raise UsageError(f"{writer.name} output needs each row's time, and the unit of the time column "
                         f"{conv.time!r} is not known; give --time-units s|ms|us|ns")
    _require(writer)
    return ExportSpec(spec, writer)


def _rows(table, frame: str) -> writers.ImuRows:
    names = set(table.column_names)

    def vectors(key: str) -> np.ndarray | None:
        cols = [f"{PREFIX}{key}{axis}" for axis in "xyz"]
        if cols[0] not in names:
            return None
        return np.stack([table.column(c).to_numpy(zero_copy_only=False) for c in cols], axis=-1).astype(float)

    q = np.stack([table.column(c).to_numpy(zero_copy_only=False) for c in writers.rows.QUATERNION_COLUMNS],
                 axis=-1).astype(float)
    t = table.column(PREFIX + "time_ns").to_numpy(zero_copy_only=False).astype(np.int64)
    return writers.ImuRows(frame, t, q, vectors("a"), vectors("g"), vectors("m"))


class ExportSink:
    """A sink of the table pipeline (:class:`~.write.AtomicOutput`'s methods) writing with ``writer``.

    The output is made under a temporary name beside ``path`` (a file; for a folder writer, a staging
    folder holding the new folder) and renamed over ``path`` by :meth:`publish`; :meth:`abort` deletes it.
    """

    def __init__(self, path: Path, writer: type, frame: str, overwrite: bool):
        self.path = path
        self.writer_type = writer
        self.frame = frame
        self.overwrite = overwrite
        self.rows = 0
        self._writer = None
        self._file: AtomicFile | None = None
        self._staging: str | None = None
        self._closed = False

    def encoder(self):
        return None

    def _open(self) -> None:
        if self.writer_type.folder:
            remove_stale(self.path)
            with interrupts.deferred():  # an interrupt here would leave a staging folder nobody knows of
                self._staging = tempfile.mkdtemp(dir=self.path.parent, prefix=temp_prefix(self.path),
                                                 suffix=".part")
            self._writer = self.writer_type(Path(self._staging) / self.path.name, self.frame)
        else:
            self._file = AtomicFile(self.path, self.overwrite)
            self._writer = self.writer_type(self._file.tmp, self.frame)

    def write(self, table, encoded=None) -> None:
        if self._writer is None:
            self._open()
        self._writer.write(_rows(table, self.frame))
        self.rows += table.num_rows

    def finish(self) -> None:
        if self._writer is None:
            self._open()  # a log of no rows still gives a valid, empty output
        if not self._closed:
            self._writer.close()
            self._closed = True

    def publish(self) -> None:
        if self._file is not None:
            self._file.commit()
            return
        new = Path(self._staging) / self.path.name
        if os.path.lexists(self.path):
            if not self.overwrite:
                raise created_meanwhile(self.path)
            os.replace(self.path, Path(self._staging) / ".replaced")  # the old bag goes with the staging folder
        os.replace(new, self.path)
        self._remove_staging()

    def _remove_staging(self) -> None:
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None

    def abort(self) -> None:
        if self._writer is not None and not self._closed:
            with contextlib.suppress(Exception):
                self._writer.discard()
        if self._file is not None:
            self._file.abort()
        self._remove_staging()


def _check_folder(out: Path, inputs: Sequence[str | os.PathLike], overwrite: bool) -> None:
    """A bag folder OUTPUT: not an input nor inside one, new or (with ``--overwrite``) an existing bag."""
    for inp in inputs:
        if out.resolve() == Path(inp).resolve() or Path(inp).resolve() in out.resolve().parents:
            raise UsageError(f"{out}: output is the input, or inside the input folder {str(inp)!r}; choose "
                             "another name")
        if out.resolve() in Path(inp).resolve().parents:
            raise UsageError(f"{out}: the input {str(inp)!r} is inside this folder, which the output replaces")
    if os.path.lexists(out):
        if not overwrite:
            raise UsageError(f"{out}: exists; pass --overwrite to replace it")
        if not (out.is_dir() and not out.is_symlink() and (out / "metadata.yaml").is_file()):
            raise UsageError(f"{out}: exists and is not a ROS 2 bag folder (no metadata.yaml); it is never "
                             "replaced: choose another name")
    parent = out.resolve().parent
    if not parent.is_dir():
        raise UsageError(f"{out}: folder {str(out.parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{out}: folder {str(out.parent)!r} is not writable")


def sink(args, inputs: Sequence[str | os.PathLike]) -> ExportSink | None:
    """The :class:`ExportSink` the arguments ask for, after the output checks; None for a table output."""
    writer = chosen(args)
    if writer is None:
        return None
    if is_stdout(args.output):
        raise UsageError(f"--format {writer.name} needs -o OUTPUT (it is never written to stdout)")
    out = Path(args.output)
    if is_stream_target(out):
        raise UsageError(f"{out}: is a device or FIFO; {writer.name} output is written to a file and renamed "
                         "into place: choose a file name")
    if writer.folder:
        _check_folder(out, inputs, args.overwrite)
    else:
        check_output(out, inputs, args.overwrite)
    return ExportSink(out, writer, args.frame, args.overwrite)


__all__ = ["PREFIX", "ExportSink", "ExportSpec", "chosen", "preload", "sink", "wrap"]
