"""The ``sensorframes`` command: sensor logs in, orientation out.

Subcommands: ``orient`` (a log's orientation: VQF fusion with a gyroscope, the eCompass without),
``inspect`` (a log's units and conventions told from its data), ``calibrate`` (the magnetometer's
hard and soft iron, kept only on the log's own evidence), ``report`` (one HTML page of a log),
``compare`` (the log's orientation against the device's own estimate in it),
``convert`` (re-express orientation columns in another frame, convention or representation),
``figures`` (the note's sweep figures), ``plot`` (time series of an ``orient`` output) and ``listen``
(a live stream's orientation as it comes: Sensor Logger's HTTP push, MAVLink over UDP).

Exit codes: 0 success, 1 bad data (malformed row, truncated or empty file) or a failed write, 2 bad
usage (unknown option or layout, missing input, refused output), 130 interrupted (SIGINT), 143
terminated (SIGTERM; ``listen`` is stopped by either, with 0 and its output complete), 141 stdout
closed by its reader (broken pipe), 3 an optional package the run
needs is not installed (the message names the extra; a package for something not asked for, such as
the field model of a true north the log's own place would give, is a note instead). Errors go to stderr as one line
naming the file, line and column. Outputs are written to a temporary file beside the destination
and renamed only when complete; stdout output is spooled and copied when complete.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import warnings
from collections.abc import Sequence

from ..errors import DataError, UsageError
from ..readers import formats
from . import commands, exports, interrupts, vocabulary
from .compare import run_compare
from .messages import one_line
from .parser import build_parser

PROG = commands.PROG


Terminated = interrupts.Terminated


# ---------------------------------------------------------------------------------------------
# running


_STOP = interrupts.STATE  # the signal state (tests look at it here)
_on_signal = interrupts.on_signal
_check_stop = interrupts.check


def _preload(args) -> None:
    """Import what the command needs before the signal handlers are armed (they only record until then).

    An interrupt raised inside a lazy ``import`` (e.g. ``pyarrow.parquet`` opening the output while
    a worker thread imports ``pyarrow.csv``) can leave the import lock held and the process deaf to
    signals; with everything imported first, the run imports nothing.
    """
    import pyarrow

    command, engine = args.command, getattr(args, "engine", None)
    pyarrow.enable_signal_handlers(False)  # Arrow's temporary SIGINT handler can swallow the signal
    # the first Arrow scalar (``pc.fill_null`` in every CSV block) imports pandas through pyarrow's
    # pandas shim when pandas is installed (0.3-1 s): here, not where an interrupt may land in it
    pyarrow.scalar(0.0)
    given = getattr(args, "input", None)  # every format module, and what the input's reader imports lazily
    formats.preload([given] if isinstance(given, str) and given != "-" else given if isinstance(given, list) else [])
    if command in ("orient", "convert", "calibrate", "inspect", "compare"):
        import pyarrow.compute  # noqa: F401
        import pyarrow.csv  # noqa: F401
        import pyarrow.parquet  # noqa: F401

        from . import calibrate, inspect, inspect_report  # noqa: F401  (imported lazily by the commands)

        "".encode("utf-8-sig")  # the header's codec, looked up (imported) on first use

        wanted = []  # the engines this run may call (each costs 50-100 ms to import)
        if command in ("orient", "compare") and getattr(args, "method", None) != "ecompass":
            wanted.append("vqf")
        if command == "orient" and (getattr(args, "location", None) or getattr(args, "date", None)):
            wanted.append("wmm")
        for engine_module in wanted:
            with contextlib.suppress(ImportError):
                __import__(engine_module)

        exports.preload(args)  # the output writer's package (mcap, rosbags)
        if engine == "dask":
            from . import dask_engine  # noqa: F401

            with contextlib.suppress(ImportError):  # the run says which extra to install
                import dask.distributed  # noqa: F401
        with contextlib.suppress(ImportError):
            import tqdm  # noqa: F401
    elif command in ("figures", "plot"):
        with contextlib.suppress(ImportError):  # plots.py says which extra to install
            import matplotlib.figure  # noqa: F401
            import matplotlib.ticker  # noqa: F401
        with contextlib.suppress(ImportError):  # what saving a PNG imports on first use
            import matplotlib.backends.backend_agg  # noqa: F401
            import PIL.Image

            PIL.Image.preinit()
        from . import folders  # noqa: F401
        if command == "plot":
            import pyarrow.compute  # noqa: F401
            import pyarrow.csv  # noqa: F401
            import pyarrow.parquet  # noqa: F401
        from . import plots  # noqa: F401


def _install_signal_handlers() -> dict:
    """Our handlers for SIGTERM and (unless the caller ignores it) SIGINT, not armed yet; the previous ones."""
    interrupts.reset()
    previous = {}
    with contextlib.suppress(ValueError):  # not in the main thread: leave signals alone
        previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, _on_signal)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
    return previous


def _guard_standard_streams() -> None:
    """Keep file descriptors 0-2 taken (by /dev/null when closed, as in ``cmd >&-``).

    Otherwise the next file opened gets descriptor 1 and anything written to "stdout" would land
    in it. ``sys.stdout`` stays ``None`` then, which the table commands refuse; a closed stderr
    becomes /dev/null, so that messages never fall back to stdout.
    """
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            with contextlib.suppress(OSError):
                null = os.open(os.devnull, os.O_RDWR)
                if null != fd:
                    os.dup2(null, fd)
                    os.close(null)
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w")  # noqa: SIM115


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sensorframes`` command; returns the exit code."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before our handlers are installed (parsing, importing)
        _say(f"{PROG}: interrupted; no output written")
        return 130


def exit_now(code: int | str | None) -> None:
    """End the process with ``code`` once stdout and stderr are flushed, without the interpreter's teardown.

    The run has closed and published everything by then; what is left is the interpreter's own
    teardown, where Arrow's thread pool can race the exit under load ("terminate called without
    an active exception", exit 134: the pool's static destructor meets a worker thread still
    joinable). ``os._exit`` runs no static destructor and no ``atexit`` handler, so that race cannot
    happen, whatever Arrow's threads are doing; nothing of ours needs the teardown (every output is
    closed, renamed or copied before this). ``code`` is read as ``SystemExit`` reads it: None is 0,
    a message is printed and is 1.
    """
    if not isinstance(code, int):
        if code is not None:
            _say(str(code))
        code = 0 if code is None else 1
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except BrokenPipeError:
            code = code or 141
        except (OSError, ValueError):
            code = code or 1
    os._exit(code)


def run_process(before=None) -> None:
    """Run the command as the whole process (the console script, ``python -m``) and end it by :func:`exit_now`.

    ``before`` runs first (the console script's handing over of its early signal handlers). A
    SIGINT between the handlers (after :func:`main` restored the caller's, before the exit) is one
    line: the output was complete if the run had returned 0. A ``SystemExit`` ends here too.
    """
    code = None
    try:
        if before is not None:
            before()
        code = main()
    except KeyboardInterrupt:
        if code is None:
            _say(f"{PROG}: interrupted; no output written")
        elif code == 0:
            _say(f"{PROG}: interrupted as the run ended; its output was complete")
        code = 130 if code in (None, 0) else code
    except SystemExit as exc:
        code = exc.code
    exit_now(code)


def _warning_printer(prog: str):
    """A :func:`warnings.showwarning`: a Python warning as one line of ours (never ``file.py:NN: UserWarning``)."""
    def show(message, category, filename, lineno, file=None, line=None) -> None:
        _say(f"{prog}: warning: {message}")

    return show


def _main(argv: Sequence[str] | None) -> int:
    _guard_standard_streams()
    previous = _install_signal_handlers()  # recording only, until the imports are done
    hook = sys.unraisablehook
    sys.unraisablehook = interrupts.unraisable(hook)  # a signal inside a finalizer: recorded, raised later
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # argparse: 2 on bad usage, 0 after --help
            return int(exc.code or 0)
        if args.command is None:
            parser.print_help(sys.stderr)
            return 2
        prog = f"{PROG} {args.command}"
        try:
            _preload(args)
        except ImportError:
            pass  # the command itself names the extra to install
        _STOP["armed"] = True
        with warnings.catch_warnings():
            warnings.simplefilter("default")  # each warning once, as one line
            warnings.simplefilter("ignore", ResourceWarning)  # as Python's default (a file an interrupted import left)
            warnings.showwarning = _warning_printer(prog)
            return _dispatch(args, prog)
    finally:
        _STOP["armed"] = False
        sys.unraisablehook = hook
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _run_table(args) -> int:
    return commands.run_dask(args) if args.engine == "dask" else commands.run_local(args, _check_stop)


RUNNERS = {"orient": _run_table, "convert": _run_table, "calibrate": commands.run_calibrate,
           "report": commands.run_report, "compare": run_compare, "listen": commands.run_listen,
           "figures": commands.run_figures, "inspect": commands.run_inspect, "plot": commands.run_plot}
"""The run function of each command."""


def _dispatch(args, prog: str) -> int:
    """Run the command; every failure is one line on stderr and an exit code."""
    try:
        _check_stop()  # a signal that came while importing
        with vocabulary.flags_spoken():  # the core's messages name this interface's flags
            code = RUNNERS[args.command](args)
    except BaseException as exc:  # noqa: BLE001 - every way out is one line and an exit code
        return _report_failure(exc, prog)
    stopped = _STOP["signal"]
    if stopped is not None:  # it landed where it could not be raised (a finalizer) after the last check
        what = "interrupted" if stopped == signal.SIGINT else "terminated"
        _say(f"{prog}: {what} as the run ended; its output was complete")
        return 130 if stopped == signal.SIGINT else 143
    return code


def _report_failure(exc: BaseException, prog: str) -> int:
    """The message and exit code of a failed run (after an interrupt, any exception is the interrupt)."""
    if isinstance(exc, (SystemExit, GeneratorExit)):
        raise exc
    stopped = _STOP["signal"]
    written = _STOP["partial"] or "no output written"
    if isinstance(exc, KeyboardInterrupt) or (stopped == signal.SIGINT and not isinstance(exc, Terminated)):
        _say(f"{prog}: interrupted; {written}")
        return 130
    if isinstance(exc, Terminated) or stopped == signal.SIGTERM:
        _say(f"{prog}: terminated; {written}")
        return 143
    for kind, code in ((UsageError, 2), (DataError, 1), (ImportError, 3)):  # the message says it all
        if isinstance(exc, kind):
            _say(f"{prog}: error: {exc}")
            return code
    if isinstance(exc, BrokenPipeError):
        with contextlib.suppress(OSError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return 141
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if exc.filename else ""
        _say(f"{prog}: error: {where}{exc.strerror or exc}")
        return 1
    if isinstance(exc, MemoryError):
        _say(f"{prog}: error: out of memory (try a smaller --block-size or --batch-rows)")
        return 1
    if not isinstance(exc, Exception):
        raise exc
    _say(f"{prog}: internal error: {type(exc).__name__}: {exc} (please report it, with the command)")
    return 1


def _say(line: str) -> None:
    with contextlib.suppress(Exception):
        print(one_line(line), file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
