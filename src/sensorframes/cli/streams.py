"""Outputs that are written to as they are, never renamed over: stdout, devices, FIFOs.

A stream target (stdout, ``/dev/null`` or any other device node, a FIFO, ``/dev/fd/N``) cannot be
replaced by a finished file: it is written to. Whatever goes there is spooled first (memory up to
:data:`SPOOL_MEMORY`, then a temporary file) and copied only when complete, every write checked
(a short or failed write is an ``OSError`` naming the stream). An interrupt in the middle of the
copy records how much reached the stream (:func:`sensorframes.cli.interrupts.partial_output`), so
that the message does not say "no output written" when part of it was.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from . import interrupts

SPOOL_MEMORY = 8 << 20
"""Bytes of a stream output kept in memory before its spool moves to a temporary file."""
COPY_BYTES = 1 << 20
"""Bytes per write when a spool is copied to its stream."""


def is_stream_target(path: str | os.PathLike) -> bool:
    """Whether ``path`` is written to as it is: a device such as /dev/null, a FIFO, a socket, or an open
    descriptor (``/dev/stdout``, ``/dev/fd/N``), whatever it points at: never renamed over."""
    name = str(path)
    if name in ("/dev/stdout", "/dev/stderr") or name.startswith(("/dev/fd/", "/proc/self/fd/")):
        return True
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def is_special(path: str | os.PathLike) -> bool:
    """Whether ``path`` itself (not a link's target) is a device, FIFO or socket: never to be renamed over."""
    try:
        mode = os.lstat(path).st_mode
    except (OSError, ValueError):
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode) or stat.S_ISLNK(mode))


def write_fully(stream, data, name: str, progress: list[int] | None = None) -> None:
    """Write all of ``data`` to ``stream``, or raise ``OSError`` naming ``name`` (never a silent short write).

    ``progress[0]`` grows by every byte the stream accepted, as soon as it did (a write that takes part of
    a block and is then interrupted is counted: the message says what reached the stream).
    """
    view = memoryview(data).cast("B")
    while len(view):
        try:
            n = stream.write(view)
        except OSError as exc:
            raise OSError(exc.errno, f"{exc.strerror or exc}; the output is incomplete", name) from None
        if n is None:  # a buffered stream that took everything
            n = len(view)
        if progress is not None:
            progress[0] += n
        if n <= 0:
            raise OSError(errno.EIO, "short write (0 bytes accepted); the output is incomplete", name)
        view = view[n:]


def _unbuffered(stream):
    """The file under a buffered binary stream (stdout's), its buffer flushed, so that every byte counted
    has reached the file; ``stream`` itself when it has none (or is non-blocking: its raw writes may take
    nothing)."""
    raw = getattr(stream, "raw", None)
    if not isinstance(stream, io.BufferedWriter) or not isinstance(raw, io.FileIO):
        return stream
    try:
        if not os.get_blocking(raw.fileno()):
            return stream
    except (OSError, ValueError):
        return stream
    stream.flush()
    return raw


def copy_to_stream(spool, stream, name: str) -> None:
    """Copy a spool (from its start) to ``stream`` with checked writes, then flush it.

    Interrupted after some bytes went out, it records how many (the message says so) and re-raises.
    """
    total = spool.seek(0, os.SEEK_END)
    spool.seek(0)
    copied = [0]
    try:
        target = _unbuffered(stream)
        while True:
            block = spool.read(COPY_BYTES)
            if not block:
                break
            write_fully(target, block, name, copied)
        try:
            stream.flush()
        except OSError as exc:
            raise OSError(exc.errno, f"{exc.strerror or exc}; the output is incomplete", name) from None
    except BaseException:
        if copied[0]:
            interrupts.partial_output(f"{name} received {copied[0]:,} of {total:,} bytes before it; that output is "
                                      "incomplete")
        raise


def new_spool():
    """A spool: in memory up to :data:`SPOOL_MEMORY` bytes, then a temporary file (deleted when closed)."""
    return tempfile.SpooledTemporaryFile(max_size=SPOOL_MEMORY, mode="w+b")


def open_stream(path: str | os.PathLike):
    """A device or FIFO opened for writing; append mode, so that ``/dev/stdout`` behind ``>>`` keeps
    what the file held (a device or FIFO does not care)."""
    return open(path, "ab")  # noqa: SIM115 (the caller closes it)


def write_to_stream(path: str | os.PathLike, write: Callable[[object], None]) -> Path:
    """Call ``write(binary file)`` on a spool, then copy it whole to the stream ``path``."""
    with new_spool() as spool:
        write(spool)
        with open_stream(path) as stream:
            copy_to_stream(spool, stream, str(path))
    return Path(path)


def close_quietly(stream) -> None:
    """Close a stream opened for an output; a failure to close must not hide the real error."""
    with contextlib.suppress(OSError):
        stream.close()
