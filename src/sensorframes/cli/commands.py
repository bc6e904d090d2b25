"""Running the commands: a table command (``orient``, ``convert``) on the local engine or on Dask,
``figures`` and ``plot``; and the one-screen summary each run prints on stderr."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from ..errors import DataError, UsageError
from ..log import settle
from ..orient.block import HEADING_COLUMNS, ORIENT_COLUMNS
from ..readers.formats import is_binary
from ..readers.log import LogSource
from ..readers.read import MAX_LINE_BYTES, Reader
from . import exports, interrupts
from .convert import convert_layout, settled_source_convention
from .orient import orient_spec
from .run import process_file
from .streams import copy_to_stream, is_stream_target, open_stream
from .summary import Summary
from .write import (
    AtomicOutput,
    ErrorReport,
    check_output,
    file_format,
    is_stdout,
    publish,
    remove_quietly,
    remove_stale,
    stdout_stream,
    temp_prefix,
)

PROG = "sensorframes"
SAMPLE = "xio_sample.csv"
DEMO_ROWS = 5


def sample_path() -> Path:
    """The bundled sample: the first 3000 rows of the x-io recording (licence notice beside it)."""
    return Path(__file__).resolve().parents[1] / "data" / SAMPLE


def _orient(args, source: LogSource):
    named = [args.time] if args.time else []
    named += [c.strip() for c in args.gyro.split(",")] if args.gyro else []
    _refuse_clashes(named, ORIENT_COLUMNS + HEADING_COLUMNS, source.label)  # bad usage before the data
    return exports.wrap(args, orient_spec(args, source))  # an MCAP or ROS 2 bag output: its readings too


def _convert(args, source: LogSource):
    def layout(src_convention: str):
        return convert_layout(source.names, src_repr=args.from_repr, columns=args.columns,
                              src_convention=src_convention, src_order=args.order, dst_repr=args.to_repr,
                              dst_convention=args.to_frame, dst_order=args.to_order, keep=args.keep,
                              continuous=args.continuous, label=source.label)

    if args.from_frame is not None:
        return layout(args.from_frame)
    provisional = layout("ned")  # bad usage (columns, --keep, orders) is refused before the data are read
    _refuse_clashes(provisional.outputs, provisional.computed, source.label)
    # the input's convention, settled from the file's own Euler columns, or refused naming --from-frame
    src_convention, note = settled_source_convention(source, src_repr=args.from_repr, columns=args.columns,
                                                     src_order=args.order)
    spec = layout(src_convention)
    notes = (note,)
    return dataclasses.replace(spec, notes=notes)


TABLE_COMMANDS = {"orient": _orient, "convert": _convert, "report": _orient}
"""How each table command is built from its arguments and its log (:class:`~.run.TableCommand`)."""


def table_spec(args, source: LogSource):
    """The :class:`~.run.TableCommand` of ``args.command`` on ``source``; a pass-through column that
    would be replaced by a computed one (``--time roll``, ``--keep yaw``) is a usage error."""
    spec = TABLE_COMMANDS[args.command](args, source)
    _refuse_clashes(spec.outputs, spec.computed, source.label)
    return spec


def _refuse_clashes(passthrough: Sequence[str], computed: Sequence[str], label: str) -> None:
    """A pass-through column whose name (ignoring case) is a computed one would be silently replaced."""
    ours = {c.lower(): c for c in computed}
    clash = [p for p in passthrough if p.lower() in ours]
    if clash:
        raise UsageError(f"{label}: column(s) {', '.join(repr(c) for c in clash)} would pass through under the "
                         f"name of a computed column ({', '.join(ours[c.lower()] for c in clash)}); rename them "
                         "in the input or do not pass them through")
    lowered = [p.lower() for p in passthrough]
    twice = sorted({p for p in passthrough if lowered.count(p.lower()) > 1})
    if twice:
        raise UsageError(f"{label}: column(s) {', '.join(repr(c) for c in twice)} would pass through twice "
                         "(e.g. as time and as gyroscope)")


def _progress_bar(total: int, unit: str, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit=unit, unit_scale=True, file=sys.stderr, leave=False)


def _report_path(args) -> Path | None:
    if args.error_report:
        return Path(args.error_report)
    if not is_stdout(args.output) and args.on_error == "skip":
        return Path(str(args.output) + ".errors.csv")
    return None


STDIN = "-"
"""The INPUT name that means standard input."""


@contextlib.contextmanager
def input_file(name: str) -> Iterator[tuple[Path, str]]:
    """(a regular file to read, its name for messages) for INPUT.

    ``-`` (stdin), a FIFO or a device (``/dev/stdin``) is first copied to a temporary spool file in
    the temporary folder (deleted afterwards; one left by a killed run is removed by the next),
    because the reader looks at a file's first bytes, then reads it, and may read a block twice to
    locate a bad row: a pipe can be read only once.
    """
    if name != STDIN and not is_stream_target(name):
        yield Path(name), name
        return
    label = "<stdin>" if name == STDIN else name
    spool = Path(tempfile.gettempdir()) / "stdin"  # named like every temporary: .stdin.sensorframes-PID-X.part
    remove_stale(spool)
    with interrupts.deferred():
        fd, tmp = tempfile.mkstemp(dir=spool.parent, prefix=temp_prefix(spool), suffix=".part")
    try:
        with os.fdopen(fd, "wb") as dst:
            if name == STDIN:
                if sys.stdin is None:
                    raise UsageError("stdin is closed; give INPUT as a file name")
                _spool(sys.stdin.buffer, dst, label)
            else:
                with open(name, "rb") as src:
                    _spool(src, dst, label)
        yield Path(tmp), label
    finally:
        remove_quietly(tmp)


def _spool(src, dst, label: str) -> None:
    """Copy a stream to its spool, its header looked at first: a text log whose first line holds a NUL
    byte or no line end within :data:`~sensorframes.readers.read.MAX_LINE_BYTES` is refused before
    anything more is read (an endless stream of zeros is not spooled to the disk). The binary formats
    read are told by their first bytes (:func:`~sensorframes.readers.formats.is_binary`): anything
    else must be CSV text."""
    head = b""
    while len(head) <= MAX_LINE_BYTES and b"\n" not in head:
        data = src.read(1 << 16)
        if not data:
            break
        head += data
        if is_binary(head):
            break
    if not is_binary(head):
        line = head.split(b"\n", 1)[0]
        if b"\0" in line:
            raise DataError("NUL byte in the header line: not a text CSV file (nothing more was read)", label, 1)
        if b"\n" not in head and len(head) > MAX_LINE_BYTES:
            raise DataError(f"no line end in the first {MAX_LINE_BYTES:,} bytes: not a CSV log (nothing more was "
                            "read)", label, 1)
    dst.write(head)
    shutil.copyfileobj(src, dst, 1 << 20)


def open_reader(path: Path, label: str, **kw) -> Reader:
    """:class:`Reader` of ``path``, its messages naming ``label`` (stdin is read from a spool file)."""
    try:
        reader = Reader(path, **kw)
    except csv.Error as exc:  # a header the csv module cannot split (e.g. a bare carriage return)
        raise DataError(f"malformed CSV header: {exc}", label, 1) from None
    except DataError as exc:
        if str(path) == label:
            raise
        raise DataError(exc.message, label, exc.line, exc.column, exc.column_name) from None
    except UsageError as exc:
        if str(path) == label:
            raise
        raise UsageError(str(exc).replace(str(path), label)) from None
    reader.label = label
    return reader


def _sink(args, inputs: Sequence[Path]) -> AtomicOutput:
    """OUTPUT (atomic), a device or FIFO given as OUTPUT, or stdout (no ``-o``, or ``-o -``; both spooled
    and copied at the end)."""
    export = exports.sink(args, inputs)  # an MCAP or ROS 2 bag output, else None
    if export is not None:
        return export
    if is_stdout(args.output):
        return AtomicOutput(None, stream=stdout_stream())
    out = check_output(args.output, inputs, args.overwrite)
    if not is_stream_target(out):
        return AtomicOutput(out, overwrite=args.overwrite)
    try:
        fmt = file_format(out)
    except UsageError:
        fmt = "csv"
    return AtomicOutput(None, stream=open_stream(out), fmt=fmt, stream_name=str(out), close_stream=True)


def _report(args, inputs: Sequence[Path]) -> ErrorReport:
    report_path = _report_path(args)
    if report_path is None or args.on_error != "skip":
        return ErrorReport(None)
    if not is_stdout(args.output) and Path(report_path).resolve() == Path(args.output).resolve():
        raise UsageError(f"{report_path}: the error report cannot be OUTPUT itself; choose another name")
    check_output(report_path, inputs, args.overwrite)
    return ErrorReport(report_path, overwrite=args.overwrite)


def run_local(args, check_stop: Callable[[], None]) -> int:
    demo = args.command == "orient" and args.input is None
    name = str(sample_path()) if demo else str(args.input)
    with input_file(name) as (inp, label):
        return _run_local(args, check_stop, inp, label, demo)


def _run_local(args, check_stop: Callable[[], None], inp: Path, label: str, demo: bool) -> int:
    inputs = [inp] + ([Path(label)] if label not in (str(inp), "<stdin>") else [])
    report = _report(args, inputs)
    sink = _sink(args, inputs)
    started = time.perf_counter()
    try:
        with open_reader(inp, label, block_bytes=args.block_size, batch_rows=args.batch_rows,
                         delimiter=getattr(args, "delimiter", None)) as reader:
            source = LogSource(reader, label)
            spec = table_spec(args, source)
            _print_warnings(args, spec)
            bar = _progress_bar(reader.size, "B" if reader.format != "parquet" else "row", args.quiet)
            try:
                summary = _process(args, spec, source, sink, report, bar, demo, check_stop)
                _print_warnings(args, spec, summary.notes)
                # finish both (where a full disk shows) before either appears
                sink.finish()
                report.finish()
                check_stop()  # a signal that landed in a finalizer since the last chunk: nothing appears
                report.publish()
                sink.publish()
            finally:
                if bar is not None:
                    bar.close()
    except BaseException:
        sink.abort()
        report.abort()
        raise
    elapsed = time.perf_counter() - started
    if not args.quiet:
        with contextlib.suppress(OSError):  # the output is complete: an unwritable stderr does not undo it
            _print_summary(args, label, spec, summary, elapsed, report, demo)
    return 0


def _process(args, spec, source: LogSource, sink: AtomicOutput, report: ErrorReport, bar, demo: bool,
             check_stop: Callable[[], None]) -> Summary:
    """:func:`process_file`; when every data row was malformed, the error report is kept and named."""
    reader = source.reader
    try:
        return process_file(spec, source, sink, on_error=args.on_error, report=report,
                            progress=bar.update if bar else None,
                            limit_rows=DEMO_ROWS if demo and args.output is None else None,
                            threads=args.threads, check=check_stop)
    except DataError:
        if not (report.count and reader.rows_read == 0):
            raise
    where = f"; they are listed in {report.path}" if report.path is not None else ""
    if report.path is not None:
        report.commit()
    first = report.examples[0].as_error() if report.examples else None
    raise DataError(f"every data row is malformed ({report.count} skipped, none left to write){where}; "
                    f"the first: {first}", reader.label)


def _print_summary(args, inp, spec, summary: Summary, elapsed: float, report, demo: bool) -> None:
    err = sys.stderr
    name = "bundled sample (x-io recording excerpt, MIT licence)" if demo else str(inp)
    print(f"{PROG} {args.command}: {name}", file=err)
    print(f"  {spec.describe()}", file=err)
    for note in spec.notes:
        if not note.is_warning:
            print(f"  {note.message}", file=err)
    for line in summary.notes + summary.lines():
        if isinstance(line, settle.Note):  # a prepared note: its warnings were printed when the run ended
            if line.is_warning:
                continue
            line = line.message
        print(f"  {line}", file=err)
    rate = summary.rows / elapsed if elapsed > 0 else float("inf")
    print(f"  elapsed:         {elapsed:.2f} s ({rate:,.0f} rows/s)", file=err)
    if report.count:
        for ex in report.examples:
            print(f"  skipped {ex.as_error()}", file=err)
        if report.path is not None:
            print(f"  skipped rows listed in {report.path}", file=err)
    if not is_stdout(args.output):
        print(f"  written:         {args.output}", file=err)
    elif demo and args.output is None:
        print(f"  (stdout shows the first {DEMO_ROWS} rows; -o FILE writes all of them, INPUT reads your log)",
              file=err)


def run_dask(args) -> int:
    from . import dask_engine  # imports dask only when asked for

    if args.input is None:
        raise UsageError("--engine dask needs INPUT: a folder or a glob of Parquet files")
    if is_stdout(args.output):
        raise UsageError("--engine dask needs -o OUTPUT_FOLDER")
    if args.on_error == "skip":
        raise UsageError("--on-error skip is for the local engine (Parquet input has no malformed rows)")
    files = dask_engine.dataset_files(args.input)
    with Reader(files[0], batch_rows=args.batch_rows) as first:  # what cannot be settled is refused before Dask starts
        spec = table_spec(args, LogSource(first, str(files[0])))
        _print_warnings(args, spec)
    started = time.perf_counter()
    summary = dask_engine.run(functools.partial(table_spec, args), files, args.output, overwrite=args.overwrite,
                              scheduler=args.scheduler, n_workers=args.workers, batch_rows=args.batch_rows,
                              quiet=args.quiet)
    _print_warnings(args, spec, summary.notes)
    elapsed = time.perf_counter() - started
    if not args.quiet:
        with contextlib.suppress(OSError):
            _print_summary(args, args.input, spec, summary, elapsed, ErrorReport(None), False)
    return 0


def run_calibrate(args) -> int:
    from .calibrate import run_calibrate as calibrate

    demo = args.input is None
    with input_file(str(sample_path()) if demo else args.input) as (inp, label):
        return calibrate(args, inp, "bundled sample" if demo else label)


def run_listen(args) -> int:
    from .listen import run_listen as listen  # the live sources load only when asked for

    return listen(args)


def _print_warnings(args, spec, notes=None) -> None:
    """Flags or layouts the data contradict (issue 12): printed at once, even with -q. ``notes``: those of a
    finished run's summary (a calibration the evidence does not support), else ``spec``'s."""
    for note in spec.notes if notes is None else notes:
        if isinstance(note, settle.Note) and note.is_warning:
            print(f"{PROG} {args.command}: warning: {note.message}", file=sys.stderr)


def run_report(args) -> int:
    from .report import run_report as report  # imports plotly only when asked for

    demo = args.input is None
    name = str(sample_path()) if demo else str(args.input)
    out = None if is_stdout(args.output) else check_output(args.output, [Path(name)], args.overwrite)
    with input_file(name) as (inp, label), open_reader(inp, label, block_bytes=args.block_size,
                                                       batch_rows=args.batch_rows,
                                                       delimiter=getattr(args, "delimiter", None)) as reader:
        source = LogSource(reader, "bundled sample" if demo else label)
        spec = table_spec(args, source)
        _print_warnings(args, spec)
        written, warnings = report(spec, source, source.label, out, args.overwrite)
    _print_warnings(args, spec, warnings)
    if not args.quiet:
        print(written, file=sys.stderr if out is None else sys.stdout)  # stdout holds the page itself
    return 0


def run_inspect(args) -> int:
    from .inspect import find_columns, given_of_inspect, inspect_source
    from .inspect_report import to_json, to_text

    name, shown = (str(sample_path()), "bundled sample") if args.input is None else (args.input, None)
    with input_file(name) as (inp, label), open_reader(inp, shown or label, delimiter=args.delimiter) as reader:
        source = LogSource(reader, shown or label)
        given = given_of_inspect(args)
        cols, facts = find_columns(source, given, quat=args.quat)
        found = inspect_source(source, cols, facts, given, limit=max(args.rows, 10))
    print(to_json(found, source.label) if args.json else to_text(found, source.label))
    return 0


def run_figures(args) -> int:
    """Draw the figures in a staging folder inside DIR, then publish them: all or none appear (a full disk
    leaves nothing), none replaces a file without ``--overwrite``, none is written through a link."""
    from . import plots  # imports matplotlib only when asked for
    from .folders import staged

    out = Path(args.output)
    if os.path.lexists(out) and not out.is_dir():
        raise UsageError(f"{out}: exists and is not a folder")
    made = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        with staged(out) as staging:
            drawn, table = plots.draw_figures(staging, continuous=True)
            targets = [out / p.name for p in drawn]
            taken = [t.name for t in targets if os.path.lexists(t)]
            if taken and not args.overwrite:
                raise UsageError(f"{out}: holds {', '.join(taken[:3])}{' ...' if len(taken) > 3 else ''} already; "
                                 "pass --overwrite to replace them, or give another folder")
            with interrupts.deferred():  # all of them appear, or the run stops before the first
                for p, t in zip(drawn, targets):
                    publish(p, t, args.overwrite)
    except BaseException:
        if made:
            with contextlib.suppress(OSError):
                out.rmdir()  # only when empty: nothing of anyone else's
        raise
    for t in targets:
        print(t)
    print(table)
    return 0


def run_plot(args) -> int:
    """``plot``: drawn whole in a staging folder beside OUTPUT, then renamed into place (a link at
    OUTPUT is replaced, never written through), or copied to a device or FIFO."""
    from . import plots  # imports matplotlib only when asked for
    from .folders import staged

    src = Path(args.file)
    if not src.is_file():
        raise UsageError(f"{src}: no such file")
    out = Path(args.output) if args.output else plots.default_png(src)
    if out.suffix.lower() != ".png":
        raise UsageError(f"{out}: the plot is a PNG image; give an output name ending in .png")
    check_output(out, [src], args.overwrite)
    try:
        with staged(Path(tempfile.gettempdir()) if is_stream_target(out) else out.parent) as staging:
            drawn = plots.plot_orientation(src, staging / "plot.png")
            if is_stream_target(out):
                with open(drawn, "rb") as image, open_stream(out) as stream:
                    copy_to_stream(image, stream, str(out))
            else:
                publish(drawn, out, args.overwrite)
    except csv.Error as exc:  # a header the csv module cannot split (e.g. a bare carriage return)
        raise DataError(f"malformed CSV header: {exc}", str(src), 1) from None
    print(out)
    return 0
