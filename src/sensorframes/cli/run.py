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

import numpy as np

from ..errors import DataError
from ..readers.layouts import TIME_NAMES
from ..readers.read import Chunk, Reader
from .convert import ConvertSpec, convert_chunk
from .methods import OFFLINE_MAX_ROWS, OrientState
from .orient import OrientSpec, orient_chunk, prepare
from .summary import Summary
from .write import AtomicOutput, ErrorReport

COMMANDS = {"orient": orient_chunk, "convert": convert_chunk}
"""The chunk function of each table command."""


def to_table(out: dict[str, object]):
    """A chunk's output columns as a ``pyarrow.Table``."""
    import pyarrow as pa

    return pa.table(dict(out))


def computed(fn, spec, chunks: Iterator[Chunk], threads: int, encode: Callable | None = None,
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
            out, state = fn(spec, chunk.columns, state)
            if box is not None:
                box["state"] = state
            yield chunk, out, to_table(out), None
        return
    def work(columns):
        out, _ = fn(spec, columns, None)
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
    fn = COMMANDS[kind]
    summary = Summary(files=1)
    if kind == "orient":
        spec, summary.notes = prepare(spec, reader)
    report = report or ErrorReport(None)
    written = 0
    last_pos = 0
    time = getattr(spec, "time", None) or next((p for p in getattr(spec, "passthrough", ()) if p in TIME_NAMES),
                                               None)
    chunks = reader.chunks(spec.numeric, spec.passthrough, on_error=on_error, on_skip=report.add)
    if getattr(spec, "whole_file", False):
        chunks = iter([whole(chunks, OFFLINE_MAX_ROWS, f"--method {getattr(spec, 'method', '')}")])
    box: dict = {}
    for _chunk, out, table, encoded in computed(fn, spec, chunks, threads, sink.encoder(), box):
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
    if kind == "orient":
        summary.notes += (box.get("state") or OrientState()).summary_lines(spec)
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
