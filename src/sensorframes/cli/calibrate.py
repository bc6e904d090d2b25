"""``calibrate``: fit the magnetometer's hard and soft iron from a log, keep it only when the log's own
evidence says it helps, and save it for ``orient --mag-cal``.

The log is read with the same layout recognition and flags as ``orient``, on one pass
(:func:`~sensorframes.cli.magnetic.read_rows`: whole segments of consecutive rows, an even stride over
the log). The fit and its evidence are the library's (:func:`sensorframes.calibrate_magnetometer`; the
dip's scatter at rest, ``|m|``'s scatter, the distance from the field model where the log says where it
was recorded, the agreement with the gyroscope where there is one: docs/calibration.md). A fit the
evidence refuses is an error (exit 1) naming each failed figure; nothing is written. The calibration
is in the log's own magnetometer axes and units.
"""

from __future__ import annotations

import dataclasses
import json
import sys

import sensorframes as sf

from ..calibration.exports import export_text
from ..errors import DataError, UsageError
from ..log.conventions import settle_conventions
from ..log.settle import Unsettled
from ..readers.log import LogSource, sensor_columns
from ..readers.read import Reader
from . import interrupts, magnetic
from .orient import given_of
from .write import check_output, is_stdout, write_whole


def _settled(source: LogSource, facts, given, label: str):
    """(the conventions, whether the accelerometer and gyroscope may be used as evidence): as ``orient``
    settles them when the flags and the data tell; else only the magnetometer's (it is calibrated in its
    own raw axes, so any labelling of the axes will do), without the other sensors' evidence."""
    given = dataclasses.replace(given, accel_sign=given.accel_sign or "acceleration")  # the dip's sign is moot
    sample = source.sample(facts, given)
    gyro = bool(sensor_columns(facts, given).get("gyro"))
    try:
        conv = settle_conventions(facts, given, sample, label=label, fused=gyro, mag_units_needed=True,
                                  axes_needed=False, what="calibrate")
        return conv, sample, True
    except Unsettled:
        bare = dataclasses.replace(given, accel_units="g", accel_sign="acceleration", mag_axes="x,y,z")
        return settle_conventions(facts, bare, sample, label=label, fused=False, mag_units_needed=True,
                                  axes_needed=False, what="calibrate"), sample, False


def _fit(rows: magnetic.EvidenceRows, units: str, model, inputs: dict) -> sf.MagCalibration:
    """The library's fit: ``"auto"`` (kept on evidence), or ``--model`` fitted, scored and refused unless it helps."""
    try:
        cal = sf.calibrate_magnetometer(rows.mag, model or "auto", units=units, **inputs)
    except sf.CalibrationRefused as exc:
        raise DataError(f"no magnetometer calibration kept: {magnetic.refusals(exc, full=True)}. Keep the raw "
                        "magnetometer, or record slow figure-eights through every orientation away from iron: "
                        "a calibration the log's own evidence refuses would make the heading worse") from None
    except ValueError as exc:
        raise DataError(f"the magnetometer cannot be calibrated from this log (model {model}): {exc}") from None
    if not cal.evidence.helps:
        raise DataError(f"model {model} is fitted but the evidence says it does not help: "
                        f"{cal.evidence.why}; nothing written")
    return cal


def run_calibrate(args, path, label: str) -> int:
    """Fit, judge, print the report on stderr, write the JSON to ``-o`` (or stdout)."""
    flags = given_of(args)
    given = dataclasses.replace(flags, axes=flags.axes or "NED")  # the calibration is in the raw axes
    with Reader(path, block_bytes=args.block_size, batch_rows=args.batch_rows) as reader:
        source = LogSource(reader, label)
        facts = source.facts(given)
        if not sensor_columns(facts, given).get("mag"):
            raise UsageError(f"{label}: no magnetometer columns recognised; columns found: "
                             f"{', '.join(repr(n) for n in source.names)}; name them with --mag X,Y,Z")
        conv, sample, others = _settled(source, facts, given, label)
        out = None if is_stdout(args.output) else check_output(args.output, [path, label], args.overwrite)
        rows = magnetic.read_rows(reader, conv, accel=others, gyro=others, on_error=args.on_error)
    units = conv.mag.units.value
    model, model_why = magnetic.field_model(conv)
    rate = magnetic.sample_rate(conv, sample)
    cal = _fit(rows, units, args.model, magnetic.evidence_inputs(rows, rate, model))
    export = getattr(args, "export", None)
    text = json.dumps(cal.to_dict(), indent=2) + "\n" if export is None else export_text(cal, export)
    interrupts.check()  # a signal that landed where it could not be raised: nothing is written
    write_whole(out, text.encode(), args.overwrite)
    if not args.quiet:
        err = sys.stderr
        print(f"sensorframes calibrate: {label}", file=err)
        print(f"  magnetometer columns {', '.join(conv.mag.columns)} in {units} ({rows.kept} of {rows.read} rows "
              "fitted and scored)", file=err)
        for line in magnetic.describe(cal, units):
            print(f"  {line}", file=err)
        print(f"  evidence:        helps (raw -> calibrated on this log); {model_why}", file=err)
        if not others:
            print("  (accelerometer and gyroscope not used: their conventions are not settled; give their "
                  "units and --mag-axes for the dip and gyroscope evidence)", file=err)
        for line in magnetic.figure_lines(cal.evidence):
            print(f"  {line}", file=err)
        if out is not None and export is not None:
            print(f"  written:         {out} (the calibration in {export}'s form; see the README)", file=err)
        elif out is not None:
            print(f"  written:         {out} (use: sensorframes orient LOG --mag-cal {out})", file=err)
    return 0
