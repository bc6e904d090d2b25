"""``listen``: a live source's orientation as it streams, in the columns ``orient`` writes.

SOURCE (:func:`sensorframes.readers.listen.open_source`) -> its first rows, once the sample rate
can be read (:meth:`~sensorframes.readers.live.LiveStream.window`) -> settled as a file is
(:func:`.orient.orient_spec`, orient's own flags) -> every batch oriented by the spec's chunk (the
very :func:`~sensorframes.orient.block.orient_block` of ``orient``, one state carried across) and
written as CSV rows: the header once, each batch whole and flushed.

It runs until ``--duration`` seconds have passed, ``--max-rows`` rows are written, or SIGINT or
SIGTERM comes; each ends it the same way: the rows received so far are written (the streams'
remainders NaN where they ended), the file is complete and the exit code 0. A signal is only
recorded while the run goes on (:func:`.interrupts.deferred`), so no write is cut in the middle.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import io
import signal
import sys
import time
from pathlib import Path

from ..errors import UsageError
from ..log import settle
from . import interrupts
from .orient import orient_spec
from .summary import Summary

PROG = "sensorframes listen"

_EPILOG = """\
examples:
  sensorframes listen sensor-logger://0.0.0.0:8000 -o phone.csv
      # in Sensor Logger (gear icon on the Logger page): HTTP Push to http://THIS-COMPUTER'S-IP:8000/
  sensorframes listen sensor-logger://127.0.0.1:8000 --duration 60 --max-rows 6000
  sensorframes listen mavlink://udp:127.0.0.1:14550 -o drone.csv     # needs the mavlink extra

The host is the address listened on: 127.0.0.1 takes only this computer's own senders; a phone on the
network needs 0.0.0.0 (every interface) or this computer's address on it. Port 0: any free port (the
one chosen is printed). Rows go to OUTPUT (CSV) or stdout, in exactly the columns `orient` writes for
the same data read from a file; the first rows wait until the sample rate is known. --duration,
--max-rows, SIGINT (Ctrl-C) and SIGTERM stop it cleanly: exit 0, the file complete, and the summary
says what was received, dropped and reordered.
"""


def add_parser(sub, orient_options, orient_outputs) -> None:
    """The ``listen`` sub-command: ``orient_options`` and ``orient_outputs`` (orient's flags), its own."""
    p = sub.add_parser("listen", help="orientation of a live stream (Sensor Logger's HTTP push, MAVLink over UDP)",
                       description="Listen to a phone or a drone as it streams and write its orientation, row by "
                       "row, as orient writes it for a file.", epilog=_EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    orient_options(p)
    for action in p._actions:  # orient's INPUT is listen's SOURCE, and needed
        if action.dest == "input":
            action.metavar, action.nargs, action.required = "SOURCE", None, True
            action.help = ("sensor-logger://HOST:PORT (an HTTP server for Sensor Logger's push) or "
                           "mavlink://udp:HOST:PORT")
    orient_outputs(p)
    p.add_argument("-o", "--output", help="output CSV file, written as rows come; CSV on stdout if absent")
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    p.add_argument("--continuous", action="store_true", help="continuous angle traces (no wrap-around jumps)")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (wall clock)")
    p.add_argument("--max-rows", type=int, metavar="N", help="stop after exactly N rows")
    p.add_argument("--view", metavar="HOST:PORT", help="also serve a live page there (heading, tilt, roll, pitch, "
                   "the 3D device, the last 30 s), e.g. 127.0.0.1:8050; it loads nothing from the network")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary (the listening line is still printed)")


def _check(args) -> None:
    if args.duration is not None and not (args.duration > 0 and args.duration < float("inf")):
        raise UsageError(f"--duration takes seconds above 0, got {args.duration:g}")
    if args.max_rows is not None and args.max_rows < 1:
        raise UsageError(f"--max-rows takes a count of at least 1, got {args.max_rows}")
    if args.mag_cal == "auto":
        raise UsageError("--mag-cal auto fits on the whole log first; a live stream has no end to fit on: "
                         "calibrate a recording (sensorframes calibrate) and give --mag-cal FILE")
    if args.output is not None and not str(args.output).lower().endswith(".csv"):
        raise UsageError(f"{args.output}: listen writes CSV as the rows come; give an output name ending in .csv "
                         "(or none, for stdout)")


class _Out:
    """Where the rows go: OUTPUT (opened when the first rows come) or stdout; the header once, each batch whole."""

    def __init__(self, args):
        self.path = None
        if args.output is not None:
            from .write import check_output

            self.path = check_output(args.output, [], args.overwrite)
        elif sys.stdout is None:
            raise UsageError("stdout is closed; give -o OUTPUT")
        self.overwrite = args.overwrite
        self.stream = None
        self.rows = 0

    def write(self, table) -> None:
        from .write import encode_csv_rows

        data = encode_csv_rows(table)
        if self.stream is None:
            if self.path is not None:
                self.stream = open(self.path, "wb" if self.overwrite else "xb")  # noqa: SIM115 - closed in close()
            else:
                self.stream = sys.stdout.buffer
            head = io.StringIO()
            csv.writer(head, lineterminator="\n").writerow(table.schema.names)
            data = head.getvalue().encode() + data
        self.stream.write(data)
        self.stream.flush()
        self.rows += table.num_rows

    def close(self) -> None:
        if self.stream is not None and self.path is not None:
            self.stream.close()


def run_listen(args) -> int:
    """Run ``listen`` (see the module notes); 0 however it was stopped."""
    from ..readers.listen import open_source
    from ..readers.live import LiveStream

    _check(args)
    out = _Out(args)
    source = open_source(args.input)
    view = _view(args, source)
    started = time.monotonic()
    end = None if args.duration is None else started + args.duration

    def stopped() -> bool:
        return interrupts.STATE["signal"] is not None or (end is not None and time.monotonic() >= end) or (
            args.max_rows is not None and out.rows >= args.max_rows)

    with interrupts.deferred():  # a signal only stops the loop: no write is cut
        try:
            source.start()
            where = f" (in Sensor Logger, HTTP push to {source.url})" if hasattr(source, "url") else ""
            _say(f"{PROG}: listening on {source.label}{where}")
            if view is not None:
                view.label = source.label  # its port, now that it is bound
                view.start()
                _say(f"{PROG}: live page at {view.url}")
            stream = LiveStream(source)
            window = stream.window(stopped)
            spec = summary = None
            if window is not None:
                spec = dataclasses.replace(orient_spec(args, window), mag_cal_file=None)  # nothing to score it on
                _warn(spec.notes)
                summary = _stream(args, spec, stream, out, stopped, view)
        finally:
            out.close()
            source.close()
            if view is not None:
                view.close()
            signum = interrupts.taken()  # stopped cleanly: the run ends with 0
    if not args.quiet:
        with contextlib.suppress(OSError):
            _summary(args, source, spec, summary, stream, signum, time.monotonic() - started)
    return 0


def _view(args, source):
    """The live page of ``--view HOST:PORT`` (not started), or None."""
    if args.view is None:
        return None
    from ..frames import frame
    from ..report.live_view import LiveView

    host, _, port = args.view.rpartition(":")
    if not host or not port.isdigit() or int(port) > 65535:
        raise UsageError(f"--view takes HOST:PORT (e.g. 127.0.0.1:8050), got {args.view!r}")
    return LiveView(host.strip("[]"), int(port), frame_axes=frame(args.frame).axes, time_unit=source.time_unit,
                    label=source.label)


def _stream(args, spec, stream, out: _Out, stopped, view=None) -> Summary:
    from .run import to_table

    summary = Summary(files=1)
    state = None
    for batch in stream.batches(stopped):
        if args.max_rows is not None:  # the rows beyond N are not even fused: the summary is of the N
            batch = {k: v[: max(args.max_rows - out.rows, 0)] for k, v in batch.items()}
            if not len(batch[spec.time_column]):
                continue
        result, state = spec.chunk(batch, state)
        table = to_table(result)
        if table.num_rows:
            summary.update(result, spec.time_column)
            out.write(table)
            if view is not None:
                view.publish(result, spec.time_column)
    summary.notes = spec.summary_lines(state)
    return summary


def _warn(notes) -> None:
    for note in notes:
        if isinstance(note, settle.Note) and note.is_warning:
            _say(f"{PROG}: warning: {note.message}")


def _summary(args, source, spec, summary: Summary | None, stream, signum, elapsed: float) -> None:
    c = stream.counts()
    why = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}.get(signum)
    if why is None:
        why = "--max-rows" if args.max_rows is not None and summary and summary.rows >= args.max_rows else (
            "--duration" if args.duration is not None else "the stream's end")
    _say(f"{PROG}: {source.label}, stopped by {why}")
    if spec is not None:
        _say(f"  {spec.describe()}")
        for note in spec.notes:
            if not note.is_warning:
                _say(f"  {note.message}")
        for line in summary.notes + summary.lines():
            _say(f"  {line.message if isinstance(line, settle.Note) else line}")
    else:
        _say("  no rows: the stream stopped before its sample rate could be read")
    refused = sum(c.get(k, 0) for k in ("refused", "truncated", "timed_out", "overflow", "errors"))
    _say(f"  received:        {c.get('received', c['messages'])} messages, {c['samples']} samples")
    _say(f"  dropped:         {refused} messages refused or cut off, {c['duplicates']} duplicates, "
         f"{c['other_session']} of another session; {c['late']} samples too late, {c['bad']} malformed, "
         f"{c['ignored']} of sensors not read")
    _say(f"  reordered:       {c['reordered']} messages came before one numbered earlier")
    _say(f"  elapsed:         {elapsed:.2f} s")
    if args.output and summary is not None and summary.rows:
        _say(f"  written:         {Path(args.output)}")


def _say(line: str) -> None:
    with contextlib.suppress(Exception):
        print(line, file=sys.stderr, flush=True)
