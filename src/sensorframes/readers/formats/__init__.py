"""The format registry: what a file (or folder) is, and which module reads it.

Every module of this package is one input format and declares it as ``FORMAT``, a :class:`Format`:
its name, how to recognise it (its first bytes, ``magic``, or a ``probe`` of its name and first
bytes, or a ``folder`` test), how to open it (``read``: the whole log as one table, on the shared
clock of :mod:`..clock`; or ``stream``: read in chunks by :class:`~sensorframes.readers.read.Reader`
itself) and its layout facts (``layout``: its columns, axes, sign and units, the one statement of
them). The registry finds the modules itself (:func:`registered`), so adding a format is adding
one module here (and its tests); the reader's dispatch, the command line's binary check and its
preloads all read the registry. A format's magic bytes are written in its module and nowhere else.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import importlib
import os
import pkgutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ...errors import DataError, UsageError

if TYPE_CHECKING:
    from ..layouts import Layout

HEAD_BYTES = 16
"""The fewest first bytes read to recognise a file (more when a registered magic is longer)."""


@dataclasses.dataclass(frozen=True)
class Format:
    """One input format.

    ``name``: its key (``"ulog"``); ``noun``: how a message names it (``"a ULog file"``);
    ``magic``: the bytes a file of it begins with (b"": none; a tuple: any of them);
    ``probe(path, head)``: whether a file without magic is one, from its name and first bytes; ``folder(path)``:
    whether it reads this folder; ``refine(reader)``: for a variant of CSV, the opened CSV reader's
    log as ``(table, notes, meta, facts)`` or None (not this variant); ``read(path, raw)``: the log
    as ``(pyarrow.Table, notes, meta, facts)`` (``raw`` the file already open, or None for a
    folder); ``stream``: ``"csv"`` or ``"parquet"`` for a format the reader streams in chunks;
    ``extensions``: the lower-case name endings an output of a streamed format takes; ``layout``:
    the :class:`~sensorframes.readers.layouts.Layout` of its columns (recognised in any table that
    has them); ``order``: the preference among probes and folder tests (lower first);
    ``preload``: modules its reader imports lazily, imported before a command arms its signal
    handlers (each optional: a missing one is the reader's to refuse).
    """

    name: str
    noun: str
    magic: bytes | tuple[bytes, ...] = b""
    probe: Callable[[Path, bytes], bool] | None = None
    folder: Callable[[Path], bool] | None = None
    refine: Callable[[object], tuple | None] | None = None
    read: Callable[[Path, object], tuple] | None = None
    stream: str | None = None
    extensions: tuple[str, ...] = ()
    layout: Layout | None = None
    order: int = 50
    preload: tuple[str, ...] = ()

    @property
    def magics(self) -> tuple[bytes, ...]:
        """Every first bytes a file of this format may begin with (none: recognised otherwise)."""
        return tuple(m for m in ((self.magic,) if isinstance(self.magic, bytes) else self.magic) if m)

    def matches(self, head: bytes) -> bool:
        """Whether ``head`` (a file's first bytes) begins with one of this format's magics."""
        return any(head.startswith(m) for m in self.magics)


@functools.cache
def registered() -> tuple[Format, ...]:
    """Every format of this package's modules, in their ``order`` (then by name). A module without a
    ``FORMAT``, two formats of one name or one magic the start of another's is a programming error
    (:class:`TypeError`), found the first time the registry is read."""
    found = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        fmt = getattr(module, "FORMAT", None)
        if not isinstance(fmt, Format):
            raise TypeError(f"{module.__name__} is in the format registry's package but declares no FORMAT")
        found.append(fmt)
    names = [f.name for f in found]
    if len(set(names)) != len(names):
        raise TypeError(f"two formats share a name: {sorted(names)}")
    magics = [(f, m) for f in found for m in f.magics]
    for a, ma in magics:
        for b, mb in magics:
            if (a, ma) != (b, mb) and mb.startswith(ma):
                raise TypeError(f"a magic of {a.name} begins a magic of {b.name}: a file cannot be told")
    return tuple(sorted(found, key=lambda f: (f.order, f.name)))


def by_name(name: str) -> Format:
    """The registered format ``name``; an unknown one is refused naming the known ones."""
    for fmt in registered():
        if fmt.name == name:
            return fmt
    raise ValueError(f"format {name!r} not known; known: {', '.join(f.name for f in registered())}")


def binary_magic() -> tuple[bytes, ...]:
    """The first bytes of every binary format read: a file beginning with none of them is text."""
    return tuple(m for f in registered() for m in f.magics)


def is_binary(head: bytes) -> bool:
    """Whether a stream's first bytes are those of a binary format read (its magic, or its probe of
    the bytes alone, e.g. a telemetry log's first frame): else it must be text."""
    nameless = Path("")
    return any(f.matches(head) or (f.probe is not None and f.probe(nameless, head)) for f in registered())


def head_bytes() -> int:
    """How many first bytes :func:`recognise` needs (the longest magic, at least :data:`HEAD_BYTES`)."""
    return max([HEAD_BYTES, *(len(m) for f in registered() for m in f.magics)])


def for_folder(path: Path) -> Format:
    """The format that reads the folder ``path``: the first whose ``folder`` test accepts it."""
    hit = next((f for f in registered() if f.folder is not None and f.folder(path)), None)
    if hit is None:
        raise UsageError(f"{path}: a folder, but of no format read ({folder_formats()})")
    return hit


def folder_formats() -> str:
    return ", ".join(f.noun for f in registered() if f.folder is not None)


def recognise(path: Path, head: bytes) -> Format:
    """The format of a file from its first bytes: its magic, else a format's probe, else CSV text
    (the one streamed ``"csv"`` format without magic)."""
    hit = next((f for f in registered() if f.matches(head)), None)
    hit = hit or next((f for f in registered() if f.probe is not None and f.probe(path, head)), None)
    return hit or next(f for f in registered() if f.stream == "csv" and not f.magic)


def refinements() -> tuple[Format, ...]:
    """The CSV variants a reader tries on a CSV file once its header is read, in order."""
    return tuple(f for f in registered() if f.refine is not None)


def layouts() -> tuple[Layout, ...]:
    """The layouts the formats declare, in the registry's order."""
    return tuple(f.layout for f in registered() if f.layout is not None)


def preload(inputs: Sequence[str | os.PathLike] = ()) -> None:
    """Import every format module, and the modules the readers of ``inputs`` import lazily (those
    installed): only an input's own format's, as they can be slow (pymavlink: most of a second).
    An input that cannot be opened is left to the run to refuse."""
    found = registered()
    for name in inputs:
        path = Path(name)
        try:
            if path.is_dir():
                fmt = for_folder(path)
            elif path.is_file():  # never a FIFO or a device: reading one here would take the run's data
                with open(path, "rb") as fh:
                    fmt = recognise(path, fh.read(head_bytes()))
            else:
                continue
        except (OSError, UsageError, DataError):
            continue
        for module in fmt.preload if fmt in found else ():
            with contextlib.suppress(ImportError):
                importlib.import_module(module)


def sniff_format(path: str | os.PathLike, head: bytes | None = None) -> str:
    """The input's format name: by extension (.parquet/.pq, .gz, .csv/.txt), checked against the
    first bytes (:func:`recognise`); by those bytes alone for any other name (e.g. ``"ulog"``,
    ``"sensor-logger"`` for a zip), else ``"csv"``.

    A file whose content contradicts its extension is bad data (:class:`DataError`), never read as
    something else. ``head``: the file's first :func:`head_bytes` bytes when the caller has read them.
    """
    if head is None:
        with open(path, "rb") as fh:
            head = fh.read(head_bytes())
    found = recognise(Path(path), head).name
    try:
        named = file_format(path)
    except UsageError:
        return found
    if named != found and head:
        raise DataError(f"not {by_name(named).noun} (its first bytes say {found}); the name and the content "
                        "disagree", str(path))
    return named


def file_format(path: str | os.PathLike) -> str:
    """``"parquet"``, ``"csv.gz"`` or ``"csv"`` from a file name's extension (case-insensitive): the
    streamed formats' ``extensions``."""
    name = str(path).lower()
    for fmt in registered():
        if fmt.stream and name.endswith(fmt.extensions):
            return fmt.name
    raise UsageError(f"{path}: unknown output format; use a name ending in .csv, .csv.gz or .parquet")


__all__ = ["Format", "binary_magic", "by_name", "file_format", "for_folder", "head_bytes", "is_binary", "layouts",
           "preload", "recognise", "refinements", "registered", "sniff_format"]
