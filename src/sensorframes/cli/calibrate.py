"""``calibrate``: fit the magnetometer's hard and soft iron from a log and save it for ``orient --mag-cal``.

The log is read with the same layout recognition and flags as ``orient``; only the magnetometer
columns are used (a subsample of at most :data:`~sensorframes.cli.magnetic.FIT_SAMPLES` rows, an
even stride over the whole log). The calibration is in the log's own magnetometer axes and units.
"""

from __future__ import annotations

import json
import sys

from ..readers.read import Reader
from . import magnetic
from .write import check_output, write_atomically


def run_calibrate(args, layout) -> int:
    """Fit, print the report on stderr, write the JSON to ``-o`` (or stdout)."""
    with Reader(args.input, block_bytes=args.block_size, batch_rows=args.batch_rows) as reader:
        spec = layout(args, reader.names, str(args.input))
        out = check_output(args.output, [args.input], args.overwrite) if args.output else None
        mag, rows = magnetic.read_mag(reader, spec.mag, on_error=args.on_error)
    models = (args.model,) if args.model else magnetic.MODELS
    cal, refused = magnetic.fit(mag, spec.mag_units, models)
    text = json.dumps(cal.to_dict(), indent=2) + "\n"
    if out is not None:
        write_atomically(out, lambda fh: fh.write(text.encode()))
    else:
        sys.stdout.write(text)
    if not args.quiet:
        err = sys.stderr
        print(f"sensorframes calibrate: {args.input}", file=err)
        print(f"  magnetometer columns {', '.join(spec.mag)} in {spec.mag_units} ({len(mag)} of {rows} rows fitted)",
              file=err)
        for line in magnetic.describe(cal, spec.mag_units):
            print(f"  {line}", file=err)
        before, after = magnetic.spread(mag), magnetic.spread(cal.apply(mag))
        print(f"  |m| spread:      {100 * before:.2f}% before, {100 * after:.2f}% after (std / mean)", file=err)
        for r in refused:
            print(f"  not determined:  {r.splitlines()[0]}", file=err)
        if out is not None:
            print(f"  written:         {out} (use: sensorframes orient LOG --mag-cal {out})", file=err)
    return 0
