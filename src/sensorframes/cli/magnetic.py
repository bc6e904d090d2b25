"""The magnetometer around ``orient`` and ``calibrate``: hard/soft-iron calibration fitted from a log
(or loaded from a saved file) and judged on the log's own evidence, and true north from a declination.

A calibration is fitted on the raw magnetometer columns, in the log's own axes and units, and
applied to them before anything else (:meth:`sensorframes.MagCalibration.apply`). It is fitted and
scored by the library's rule (:func:`sensorframes.calibrate_magnetometer` with ``model="auto"``,
:func:`sensorframes.score_calibration`; docs/calibration.md) on one pass over the log: its
magnetometer, with the accelerometer and gyroscope turned into the magnetometer's axes, the sample
rate and the field model where the log says it was recorded. ``--mag-cal auto`` falls back to the raw
readings with a note when no model is kept; ``calibrate`` refuses; ``--mag-cal FILE`` warns.

The declination (east positive, degrees) is given (``--declination``), or comes from the field model
covering ``--date`` (WMM2025, IGRF-14 before 2025: :func:`sensorframes.geomag.field_at`) at
``--location`` or at the log's latitude/longitude columns; ``true_heading = (compass + declination) mod 360``.
"""

from __future__ import annotations

import datetime
import json

import numpy as np

import sensorframes as sf

from ..calibration.on_log import (  # noqa: F401 - the command line's names for the shared pass
    EVIDENCE_ROWS,
    SEGMENT_ROWS,
    EvidenceRows,
    evidence_inputs,
    evidence_rows,
    field_model,
    figure_lines,
    fit_auto,
    refusals,
    score_on,
)
from ..errors import DataError, UsageError
from ..log import settle
from ..log.given import date_of, location_of
from ..orient.plan import quiet_rate
from ..readers.read import Reader


def sample_rate(conv, sample) -> float | None:
    """The sample rate (Hz) of the log's first rows, for the gyroscope's evidence; None when it cannot be read
    (:func:`sensorframes.orient.plan.quiet_rate`)."""
    if sample is None or conv.time is None or conv.time not in sample.columns:
        return None
    return quiet_rate(conv, sample.columns[conv.time])


def describe(cal: sf.MagCalibration, units: str) -> list[str]:
    """The lines ``calibrate`` and ``orient --mag-cal`` print about a calibration."""
    w = np.asarray(cal.soft_iron)
    rows = "; ".join(" ".join(f"{v:.4f}" for v in r) for r in w)
    return [f"model:           {cal.model} ({cal.samples} samples fitted)",
            f"hard iron:       ({', '.join(f'{v:.3f}' for v in cal.offset)}) {units}",
            f"soft iron W:     [{rows}] (calibrated = W (m - hard iron))",
            f"field:           {cal.field:.3f} {units}",
            f"fit error:       {cal.fit_error:.2f}%",
            f"coverage:        {100 * cal.coverage:.0f}% of directions"]


MAX_CALIBRATION_BYTES = 1 << 20
"""The largest calibration file read (a saved one is a few kB): ``/dev/zero`` is not read until memory runs out."""
MAX_CALIBRATION_DEPTH = 32
"""The deepest nesting of a calibration file's JSON (a saved one: 4)."""


def _depth(text: str) -> int:
    """The deepest nesting of brackets in a JSON text, strings skipped (counted before it is parsed: a deep
    one would exhaust Python's stack in the parser)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            escaped, in_string = (False, True) if escaped else (ch == "\\", ch != '"')
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def load(path: str) -> sf.MagCalibration:
    """A calibration saved by ``sensorframes calibrate -o FILE`` (UTF-8, with or without a byte-order mark:
    a file saved by Notepad), of at most :data:`MAX_CALIBRATION_BYTES` and nested at most
    :data:`MAX_CALIBRATION_DEPTH` deep."""
    what = "not a calibration file (from `sensorframes calibrate -o FILE`)"
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CALIBRATION_BYTES + 1)
        if len(data) > MAX_CALIBRATION_BYTES:
            raise DataError(f"{what}: larger than {MAX_CALIBRATION_BYTES:,} bytes (a saved one is a few kB)", path)
        text = data.decode("utf-8-sig")
        if _depth(text) > MAX_CALIBRATION_DEPTH:
            raise DataError(f"{what}: nested more than {MAX_CALIBRATION_DEPTH} deep", path)
        return sf.MagCalibration.from_dict(json.loads(text))
    except FileNotFoundError:
        raise UsageError(f"--mag-cal {path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise DataError(f"{what}: {exc}", path) from None


def parse_location(text: str) -> tuple[float, float, float]:
    """``--location LAT,LON[,ALT_KM]`` as floats (:func:`sensorframes.log.given.location_of`)."""
    try:
        return location_of(text)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def parse_date(text: str) -> datetime.date:
    """``--date YYYY-MM-DD`` (:func:`sensorframes.log.given.date_of`)."""
    try:
        return date_of(text)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def read_rows(reader: Reader, conv, *, accel: bool = True, gyro: bool = True,
              on_error: str = "skip") -> EvidenceRows:
    """:func:`sensorframes.calibration.on_log.evidence_rows` on one pass over the log ``reader`` reads."""
    return evidence_rows(lambda names: (c.columns for c in reader.chunks(names, on_error=on_error)), conv,
                         accel=accel, gyro=gyro)


def auto(reader: Reader, conv, rate_hz: float | None) -> tuple[sf.MagCalibration | None, list[settle.Note]]:
    """``--mag-cal auto``: a pass over the log, then :func:`~sensorframes.calibration.on_log.fit_auto`."""
    return fit_auto(read_rows(reader, conv), conv, rate_hz)


def score(reader: Reader, conv, cal: sf.MagCalibration, rate_hz: float | None, path: str) -> list[settle.Note]:
    """``--mag-cal FILE``: :func:`~sensorframes.calibration.on_log.score_on` on a pass over the log."""
    return score_on(read_rows(reader, conv), conv, cal, rate_hz, path)
