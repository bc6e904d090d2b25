"""Running the commands: a table command (``orient``, ``convert``) on the local engine or on Dask,
``figures`` and ``plot``; and the one-screen summary each run prints on stderr."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .convert import convert_layout
from .errors import UsageError
from .orient import orient_layout
from .run import process_file
from .summary import Summary
from .tables.read import Reader
from .tables.write import AtomicOutput, ErrorReport, check_output

PROG = "sensorframes"
SAMPLE = "xio_sample.csv"
DEMO_ROWS = 5


def sample_path() -> Path:
    """The bundled sample: the first 3000 rows of the x-io recording (licence notice beside it)."""
    return Path(__file__).resolve().parents[1] / "data" / SAMPLE


def table_spec(args, names: Sequence[str], label: str, path=None, notes: Sequence[str] = ()):
    if args.command == "orient":
        evidence = None
        if path is not None:  # the data settle what neither the flags nor the layout say (issue 12)
            from .inspect import orient_evidence, parse_location

            evidence = orient_evidence(path, location=parse_location(getattr(args, "location", None)),
                                       delimiter=getattr(args, "delimiter", None))
        return orient_layout(names, frame=args.frame, axes=args.axes, accel_sign=args.accel_sign,
                                  accel_units=args.accel_units, mag_units=args.mag_units, accel=args.accel,
                                  mag=args.mag, gyro=args.gyro, time=args.time, continuous=args.continuous,
                                  label=label, mag_axes=getattr(args, "mag_axes", None),
                                  time_units=getattr(args, "time_units", None), evidence=evidence, notes=notes,
                                  method=args.method, gyro_units=args.gyro_units, rate_hz=args.rate,
                                  lpf=args.lpf, mag_cal=args.mag_cal, declination=args.declination,
                                  location=args.location, date=args.date)
    return convert_layout(names, src_repr=args.from_repr, columns=args.columns, src_convention=args.from_frame,
                               src_order=args.order, dst_repr=args.to_repr, dst_convention=args.to_frame,
                               dst_order=args.to_order, keep=args.keep, continuous=args.continuous, label=label)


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
    if args.output and args.on_error == "skip":
        return Path(str(args.output) + ".errors.csv")
    return None


def run_local(args, check_stop: Callable[[], None]) -> int:
    demo = args.command == "orient" and args.input is None
    inp = sample_path() if demo else Path(args.input)
    if str(inp) == "-":
        raise UsageError("reading stdin is not supported; give a file name")
    if args.output is not None:
        out = check_output(args.output, [inp], args.overwrite)
        sink = AtomicOutput(out)
    else:
        sink = AtomicOutput(None, stream=sys.stdout.buffer)
    report_path = _report_path(args)
    if report_path is not None and args.on_error == "skip":
        check_output(report_path, [inp], args.overwrite)
    report = ErrorReport(report_path if args.on_error == "skip" else None)
    started = time.perf_counter()
    with Reader(inp, block_bytes=args.block_size, batch_rows=args.batch_rows,
                delimiter=getattr(args, "delimiter", None)) as reader:
        spec = table_spec(args, reader.names, str(inp), inp, reader.notes)
        _print_warnings(args, spec)
        bar = _progress_bar(reader.size, "B" if reader.format != "parquet" else "row", args.quiet)
        try:
            summary = process_file(args.command, spec, reader, sink, on_error=args.on_error, report=report,
                                        progress=bar.update if bar else None,
                                        limit_rows=DEMO_ROWS if demo and args.output is None else None,
                                        threads=args.threads, check=check_stop)
            sink.commit()
            report.commit()
        except BaseException:
            sink.abort()
            report.abort()
            raise
        finally:
            if bar is not None:
                bar.close()
    elapsed = time.perf_counter() - started
    if not args.quiet:
        _print_summary(args, inp, spec, summary, elapsed, report, demo)
    return 0


def _print_summary(args, inp, spec, summary: Summary, elapsed: float, report, demo: bool) -> None:
    err = sys.stderr
    name = "bundled sample (x-io recording excerpt, MIT licence)" if demo else str(inp)
    print(f"{PROG} {args.command}: {name}", file=err)
    print(f"  {spec.describe()}", file=err)
    for note in getattr(spec, "notes", ()):
        if not note.startswith("warning: "):
            print(f"  {note}", file=err)
    for line in summary.notes + summary.lines():
        print(f"  {line}", file=err)
    rate = summary.rows / elapsed if elapsed > 0 else float("inf")
    print(f"  elapsed:         {elapsed:.2f} s ({rate:,.0f} rows/s)", file=err)
    if report.count:
        for ex in report.examples:
            print(f"  skipped {ex.as_error()}", file=err)
        if report.path is not None:
            print(f"  skipped rows listed in {report.path}", file=err)
    if args.output:
        print(f"  written:         {args.output}", file=err)
    elif demo:
        print(f"  (stdout shows the first {DEMO_ROWS} rows; -o FILE writes all of them, INPUT reads your log)",
              file=err)


def run_dask(args) -> int:
    from . import dask_engine  # imports dask only when asked for

    if args.input is None:
        raise UsageError("--engine dask needs INPUT: a folder or a glob of Parquet files")
    if args.output is None:
        raise UsageError("--engine dask needs -o OUTPUT_FOLDER")
    if args.on_error == "skip":
        raise UsageError("--on-error skip is for the local engine (Parquet input has no malformed rows)")
    files = dask_engine.dataset_files(args.input)
    with Reader(files[0], batch_rows=args.batch_rows) as first:
        spec = table_spec(args, first.names, str(files[0]), files[0])
        _print_warnings(args, spec)
    started = time.perf_counter()
    summary = dask_engine.run(args.command, spec, files, args.output, overwrite=args.overwrite,
                              scheduler=args.scheduler, n_workers=args.workers, batch_rows=args.batch_rows)
    elapsed = time.perf_counter() - started
    if not args.quiet:
        _print_summary(args, args.input, spec, summary, elapsed, ErrorReport(None), False)
    return 0


def run_calibrate(args) -> int:
    from .calibrate import run_calibrate as calibrate
    from .inspect import orient_evidence

    def layout(args, names, label):
        # only the magnetometer's columns and units matter here: the calibration is in its own raw axes
        return orient_layout(names, axes=args.axes, accel=args.accel, mag=args.mag, mag_units=args.mag_units,
                             accel_units="g", accel_sign="acceleration", mag_axes="x,y,z", label=label,
                             method="ecompass", evidence=orient_evidence(args.input))

    return calibrate(args, layout)


def _print_warnings(args, spec) -> None:
    """Flags or layouts the data contradict (issue 12): printed at once, even with -q."""
    for note in getattr(spec, "notes", ()):
        if note.startswith("warning: "):
            print(f"{PROG} {args.command}: {note}", file=sys.stderr)


def run_inspect(args) -> int:
    from .inspect import find_columns, inspect_reader, parse_location
    from .inspect_report import to_json, to_text

    location = parse_location(args.location)
    path, label = (sample_path(), "bundled sample") if args.input is None else (args.input, args.input)
    with Reader(path, delimiter=args.delimiter) as reader:
        cols = find_columns(reader.names, accel=args.accel, gyro=args.gyro, mag=args.mag, quat=args.quat,
                            time=args.time, label=label)
        found = inspect_reader(reader, cols, location, limit=max(args.rows, 10))
    print(to_json(found, label) if args.json else to_text(found, label))
    return 0


def run_figures(args) -> int:
    from . import plots  # imports matplotlib only when asked for

    paths, table = plots.draw_figures(args.output, continuous=True)
    for p in paths:
        print(p)
    print(table)
    return 0


def run_plot(args) -> int:
    from . import plots  # imports matplotlib only when asked for

    src = Path(args.file)
    if not src.is_file():
        raise UsageError(f"{src}: no such file")
    print(plots.plot_orientation(src, Path(args.output) if args.output else None))
    return 0
