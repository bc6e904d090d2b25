"""``calibrate``: fit the magnetometer's hard and soft iron from a log and save it for ``orient --mag-cal``.

The log is read with the same layout recognition and flags as ``orient``; only the magnetometer
columns are used (a subsample of at most :data:`~sensorframes.cli.magnetic.FIT_SAMPLES` rows, an
even stride over the whole log). The calibration is in the log's own magnetometer axes and units.
"""

from __future__ import annotations

import dataclasses
import json
import sys

from ..errors import UsageError
from ..log_conventions import settle_conventions
from ..readers.log import LogSource, sensor_columns
from ..readers.read import Reader
from . import interrupts, magnetic
from .orient import given_of
from .write import check_output, write_atomically


def run_calibrate(args, path, label: str) -> int:
    """Fit, print the report on stderr, write the JSON to ``-o`` (or stdout)."""
    # only the magnetometer's columns and units matter: the calibration is in its own raw axes
    flags = given_of(args)
    # the calibration is in the magnetometer's raw axes: any labelling of the axes will do
    given = dataclasses.replace(flags, accel_units="g", accel_sign="acceleration", mag_axes="x,y,z",
                                axes=flags.axes or "NED")
    with Reader(path, block_bytes=args.block_size, batch_rows=args.batch_rows) as reader:
        source = LogSource(reader, label)
        facts = source.facts(given)
        if not sensor_columns(facts, given).get("mag"):
            raise UsageError(f"{label}: no magnetometer columns recognised; columns found: "
                             f"{', '.join(repr(n) for n in source.names)}; name them with --mag X,Y,Z")
        conv = settle_conventions(facts, given, source.sample(facts, given), label=label, fused=False,
                                  mag_units_needed=True, axes_needed=False, what="calibrate")
        out = check_output(args.output, [path, label], args.overwrite) if args.output else None
        mag, rows = magnetic.read_mag(reader, conv.mag.columns, on_error=args.on_error)
    units = conv.mag.units.value
    models = (args.model,) if args.model else magnetic.MODELS
    cal, refused = magnetic.fit(mag, units, models)
    text = json.dumps(cal.to_dict(), indent=2) + "\n"
    interrupts.check()  # a signal that landed where it could not be raised: nothing is written
    if out is not None:
        write_atomically(out, lambda fh: fh.write(text.encode()))
    else:
        sys.stdout.write(text)
    if not args.quiet:
        err = sys.stderr
        print(f"sensorframes calibrate: {label}", file=err)
        print(f"  magnetometer columns {', '.join(conv.mag.columns)} in {units} ({len(mag)} of {rows} rows fitted)",
              file=err)
        for line in magnetic.describe(cal, units):
            print(f"  {line}", file=err)
        before, after = magnetic.spread(mag), magnetic.spread(cal.apply(mag))
        print(f"  |m| spread:      {100 * before:.2f}% before, {100 * after:.2f}% after (std / mean)", file=err)
        for r in refused:
            print(f"  not determined:  {r.splitlines()[0]}", file=err)
        if out is not None:
            print(f"  written:         {out} (use: sensorframes orient LOG --mag-cal {out})", file=err)
    return 0
