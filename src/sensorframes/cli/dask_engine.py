"""``--engine dask``: ``orient`` and ``convert`` over a Parquet dataset on ``dask.distributed``.

One task per input file settles that file's conventions from its own sample (its rate, its
``--mag-cal auto`` fit) and runs :func:`sensorframes.cli.run.process_file`, the very function the
local engine runs, so each output file is bit-identical to what the local engine writes for that
input file (``--continuous`` traces restart at the start of each file). The output is a folder holding one
Parquet file per input file, with the same names; it is assembled in a temporary folder beside the
destination and renamed into place only when every task has succeeded.

Without ``scheduler`` a ``LocalCluster`` with worker processes (one thread each) is started for the
run and closed after it; with ``scheduler`` (an address such as ``tcp://10.0.0.5:8786``) the
existing cluster is used, and its workers must be able to import ``sensorframes`` and to read the
input and write the output paths.
"""

from __future__ import annotations

import contextlib
import gc
import glob
import logging
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import DataError, UsageError
from ..readers.log import LogSource
from ..readers.read import BATCH_ROWS, Reader
from . import interrupts
from .folders import only_parquet_files, staging_folder
from .run import process_file
from .summary import Summary
from .vocabulary import flags_spoken
from .write import AtomicOutput


def dataset_files(dataset: str | os.PathLike) -> list[Path]:
    """The Parquet files of a dataset: a folder (its ``*.parquet`` files), a glob, or one file."""
    text = str(dataset)
    path = Path(text)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in (".parquet", ".pq"))
    elif path.is_file():
        files = [path]
    else:
        files = sorted(Path(p) for p in glob.glob(text) if Path(p).is_file())
    if not files:
        raise UsageError(f"{text}: no Parquet files found (give a folder, a glob or a .parquet file)")
    names = [f.name for f in files]
    if len(set(names)) != len(names):
        raise UsageError(f"{text}: several input files share a name; the output folder needs unique names")
    return files


SpecOf = Callable[[LogSource], object]
"""What settles one file: its :class:`~sensorframes.cli.run.TableCommand` from its own sample
(``functools.partial(commands.table_spec, args)``; picklable, as it travels to the workers)."""


def process_one(spec_of: SpecOf, in_path: str, out_path: str, batch_rows: int = BATCH_ROWS) -> Summary:
    """One task: the local engine on one file (settled on its own), written as Parquet to ``out_path``; its
    messages name the command line's flags, as in the process that asked for it."""
    with flags_spoken(), Reader(in_path, batch_rows=batch_rows) as reader:
        sink = AtomicOutput(out_path)
        try:
            source = LogSource(reader, in_path)
            summary = process_file(spec_of(source), source, sink)
            summary.label = Path(in_path).name  # the merged summary names the file of a note
            sink.commit()
        except BaseException:
            sink.abort()
            raise
    return summary


def _check_destination(out: Path, files: Sequence[Path], overwrite: bool) -> None:
    """Refuse an output folder that holds (at any depth) an input, or that holds other files than Parquet.

    ``--overwrite`` replaces the whole folder, so it must not be, or contain, the inputs' folder,
    and must look like an earlier output (Parquet files only): a folder with anything else in it
    (a README, sub-folders) is never deleted.
    """
    if out.suffix.lower() in (".csv", ".gz"):
        raise UsageError(f"{out}: --engine dask writes a Parquet dataset folder, not a single file")
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: exists and is not a folder")
    resolved = out.resolve()
    for f in files:
        where = f.resolve()
        if resolved == where or resolved in where.parents:
            what = "the input folder" if where.parent == resolved else "a folder that holds the input files"
            raise UsageError(f"{out}: output folder is {what} ({f}); choose another")
    if out.exists() and not overwrite:
        raise UsageError(f"{out}: exists; pass --overwrite to replace it")
    if out.is_dir() and (out.is_symlink() or not only_parquet_files(out)):
        others = sorted(p.name for p in out.iterdir() if not (p.is_file() and p.suffix.lower() in (".parquet", ".pq")))
        raise UsageError(f"{out}: holds other things than Parquet files ({', '.join(others[:5]) or 'a link'}); "
                         "--overwrite replaces only an earlier output folder: choose another or empty it yourself")
    if not out.parent.is_dir():
        raise UsageError(f"{out}: folder {str(out.parent)!r} does not exist")


def run(spec_of: SpecOf, files: Sequence[Path], output: str | os.PathLike, *, overwrite: bool = False,
        scheduler: str | None = None, n_workers: int = 2, batch_rows: int = BATCH_ROWS,
        quiet: bool = False) -> Summary:
    """Process ``files`` on Dask into the folder ``output``; the merged :class:`~sensorframes.cli.summary.Summary`.

    A task's failure is reported once, as a :class:`DataError`; the workers' own logs (with their
    tracebacks) are silenced on a cluster started here, and kept at ``ERROR`` unless ``quiet``.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise UsageError("--engine dask needs dask and distributed: pip install 'sensorframes[dask]'") from None
    out = Path(output)
    _check_destination(out, files, overwrite)
    cluster = client = None
    with _quiet_logs(quiet), staging_folder(out, overwrite) as staging:
        try:
            # an interrupt while the cluster starts would leave it half made (and Dask's exit hook
            # would print its traceback): the signal is raised once both exist, and closes them
            with interrupts.deferred():
                if scheduler:
                    client = _connect(Client, scheduler)
                else:
                    with warnings.catch_warnings():  # e.g. "Port 8787 is already in use": not the user's concern
                        warnings.simplefilter("ignore")
                        cluster = LocalCluster(n_workers=max(n_workers, 1), threads_per_worker=1, processes=True,
                                               dashboard_address=None, silence_logs=logging.CRITICAL)
                    client = Client(cluster)
            results = _gather(client, spec_of, files, staging, batch_rows)
        finally:
            with interrupts.deferred():  # closing must finish too
                if client is not None:
                    client.close()
                if cluster is not None:
                    cluster.close()
    summary = Summary(files=0)
    for r in results:
        summary.merge(r)
    return summary


def _connect(client_class, scheduler: str):
    """A client of the scheduler at ``scheduler``; a malformed address is bad usage, an unreachable one an error."""
    try:
        return client_class(scheduler)
    except (ValueError, TypeError) as exc:
        raise UsageError(f"--scheduler {scheduler!r}: not a scheduler address ({exc}); give e.g. "
                         "tcp://HOST:8786") from None
    except OSError as exc:
        raise DataError(f"--scheduler {scheduler!r}: cannot connect: {exc}") from None


@contextlib.contextmanager
def _quiet_logs(quiet: bool):
    """The client side's ``distributed`` loggers at CRITICAL while ``quiet``, and always asyncio's
    ("Task exception was never retrieved" after an interrupt); restored afterwards."""
    names = ["asyncio"] + (["distributed", "distributed.worker", "distributed.scheduler", "distributed.nanny",
                            "distributed.client"] if quiet else [])
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        gc.collect()  # the client's abandoned tasks report themselves when collected: while still quiet
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _gather(client, spec_of: SpecOf, files: Sequence[Path], staging: Path, batch_rows: int) -> list[Summary]:
    """Submit one task per file and wait for all; a task's failure is a :class:`DataError`.

    Every task is waited for, failed or not, before the failure is raised: the staging folder is
    removed next, and a task still writing into it would race that removal."""
    from dask.distributed import wait

    futures = [client.submit(process_one, spec_of, str(f), str(staging / f.name), batch_rows,
                             pure=False, key=f"sensorframes-{n}-{os.getpid()}-{id(staging)}")
               for n, f in enumerate(files)]
    try:
        wait(futures)
        return client.gather(futures)
    except (DataError, UsageError):
        raise
    except Exception as exc:
        raise DataError(f"a Dask task failed: {type(exc).__name__}: {exc}") from None
    finally:
        client.cancel(futures)
