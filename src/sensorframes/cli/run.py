"""The pipeline of one file: read in chunks, compute each chunk, write it, count it.

The same :func:`process_file` serves the local engine and every Dask task, so their outputs are
identical. Chunks are computed on a small pool of threads (NumPy and Arrow release the GIL), at
most ``threads + 1`` chunks in flight, in input order.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import Protocol

import numpy as np

from ..errors import DataError
from ..orient.block import OFFLINE_MAX_ROWS
from ..readers.log import LogSource
from ..readers.read import Chunk
from .summary import Summary
from .write import AtomicOutput, ErrorReport


class TableCommand(Protocol):
    """What the pipeline needs of a table command (``orient``'s :class:`~.orient.OrientSpec`,
    ``convert``'s :class:`~.convert.ConvertSpec`): its columns, a preparing pass, one chunk's
    output, its summary."""

    numeric: tuple[str, ...]  # columns read as float64
    passthrough: tuple[str, ...]  # columns read as they are (Arrow)
    outputs: tuple[str, ...]  # input columns written back
    computed: tuple[str, ...]  # the columns it computes
    stateful: bool  # chunks run in order, each given the state the one before left
    whole_file: bool  # one chunk holding every row
    time_column: str | None
    notes: tuple

    def describe(self) -> str: ...
    def prepare(self, source: LogSource) -> tuple[TableCommand, list]: ...  # and its typed notes (settle.Note)
    def chunk(self, columns: dict, state): ...
    def summary_lines(self, state) -> list[str]: ...
    def time_watch(self, label: str): ...  # checks the time steps during the pass (None: not needed)



def to_table(out: dict[str, object]):
    """A chunk's output columns as a ``pyarrow.Table``."""
    import pyarrow as pa

    return pa.table(dict(out))


def computed(spec: TableCommand, chunks: Iterator[Chunk], threads: int, encode: Callable | None = None,
              box: dict | None = None):
    """(chunk, output columns, table, encoded) in input order, computed on up to ``threads`` threads.

    NumPy and Arrow release the GIL in their loops, so chunks overlap with reading and writing.
    At most ``threads + 1`` chunks are in flight, so memory stays bounded. A spec that carries
    state from chunk to chunk (``spec.stateful``: continuous traces, a filter) runs in order on one
    thread, and ``box["state"]`` holds the last state.
    """
    if threads <= 1 or spec.stateful:
        state = None
        for chunk in chunks:
            out, state = spec.chunk(chunk.columns, state)
            if box is not None:
                box["state"] = state
            yield chunk, out, to_table(out), None
        return
    def work(columns):
        out, _ = spec.chunk(columns, None)
        table = to_table(out)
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


def spec_chunks(spec, reader, extra: tuple[str, ...] = (), **options) -> Iterator[Chunk]:
    """The chunks ``spec`` reads from ``reader`` (``extra``: more numeric columns; ``options``: those of
    ``reader.chunks``); one chunk of the whole log for a whole-file method (``--method vqf-offline``, at
    most ``OFFLINE_MAX_ROWS``)."""
    numeric = tuple(dict.fromkeys((*spec.numeric, *extra))) if extra else spec.numeric
    chunks = reader.chunks(numeric, spec.passthrough, **options)
    return iter([whole(chunks, OFFLINE_MAX_ROWS, "--method vqf-offline")]) if spec.whole_file else chunks


def process_file(spec: TableCommand, source: LogSource, sink: AtomicOutput, *, on_error: str = "fail",
                 report: ErrorReport | None = None, progress: Callable[[int], None] | None = None,
                 limit_rows: int | None = None, threads: int = 1,
                 check: Callable[[], None] | None = None) -> Summary:
    """Run a table command over every chunk of ``source`` into ``sink``.

    The same function serves the local engine and every Dask task; the output does not depend on
    ``threads`` or on the chunk sizes. ``limit_rows`` stops writing after that many rows (the
    statistics still cover the whole file). ``check`` is called after every chunk (the command line
    raises there when interrupted). The caller commits or aborts ``sink``.
    """
    summary = Summary(files=1)
    spec, prepared = spec.prepare(source)
    summary.notes = list(prepared)  # typed notes first (settle.Note: warnings printed apart), then lines
    report = report or ErrorReport(None)
    reader = source.reader
    written = 0
    last_pos = 0
    chunks = spec_chunks(spec, reader, on_error=on_error, on_skip=report.add)
    box: dict = {}
    watch = spec.time_watch(source.label)
    for chunk, out, table, encoded in computed(spec, chunks, threads, sink.encoder(), box):
        if watch is not None:
            watch.feed(chunk)
        summary.update(out, spec.time_column)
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
    summary.notes += spec.summary_lines(box.get("state")) + (watch.finish() if watch is not None else [])
    return summary


def whole(chunks: Iterator[Chunk], limit: int, why: str) -> Chunk:
    """Every chunk as one (for a method that needs the whole file), refusing more than ``limit`` rows."""
    parts: list[Chunk] = []
    rows = 0
    for chunk in chunks:
        rows += chunk.rows
        if rows > limit:
            raise DataError(f"{why} holds the whole file in memory and takes at most {limit:,} rows; this one has "
                            "more: use --method vqf (streaming) or split the log")
        parts.append(chunk)
    if not parts:
        return Chunk({}, 1, 0)
    columns = {}
    for name, first in parts[0].columns.items():
        if isinstance(first, np.ndarray):
            columns[name] = np.concatenate([p.columns[name] for p in parts])
        else:  # Arrow pass-through columns
            import pyarrow as pa

            columns[name] = pa.concat_arrays([a for p in parts for a in _arrow_chunks(p.columns[name])])
    return Chunk(columns, parts[0].first_line, rows)


def _arrow_chunks(arr) -> list:
    return list(arr.chunks) if hasattr(arr, "chunks") else [arr]
