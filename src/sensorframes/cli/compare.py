"""``compare``: a log oriented exactly as ``orient`` does, against the device's own estimate in it.

The log is settled once like ``orient`` (:func:`.orient.orient_spec`, the same flags), every chunk
goes through the same ``OrientSpec.chunk`` (VQF's rest detection on, for the still and moving
stretches), the estimate's columns are read beside them, and
:func:`sensorframes.log.comparison.compare_with_estimate` (the step ``Recording.compare`` runs too)
gives the figures: a few lines of text, or one JSON object with ``--json``.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from ..errors import DataError, UsageError
from ..log.comparison import NoEstimate, compare_with_estimate, no_estimate
from ..orient.block import OFFLINE_MAX_ROWS
from ..orient.compare import Comparison, ErrorFigures
from ..orient.estimate import EstimateUnsettled
from ..readers.log import LogSource, arrow_numbers
from ..timebase import seconds_since_first
from .commands import input_file, open_reader
from .orient import orient_spec
from .run import computed, whole

FLAGS = {"quat_order": "--quat-order", "quat_direction": "--quat-direction", "quat_earth": "--quat-earth"}
"""The flag of each keyword that states the estimate's convention."""


def _columns(spec, source: LogSource) -> tuple[dict, dict]:
    """(the raw columns the comparison reads, our orientation table's columns), every chunk of the log."""
    quat = spec.conventions.quat
    numeric = tuple(dict.fromkeys((*spec.numeric, *spec.conventions.accel.columns,
                                   *(spec.conventions.mag.columns if spec.conventions.mag else ()), *quat)))
    chunks = source.reader.chunks(numeric, spec.passthrough)
    if spec.whole_file:
        chunks = iter([whole(chunks, OFFLINE_MAX_ROWS, "--method vqf-offline")])
    raw: dict[str, list] = {}
    out: dict[str, list] = {}
    for chunk, table, _, _ in computed(spec, chunks, 1, None, {}):
        for name in numeric:
            raw.setdefault(name, []).append(np.asarray(chunk.columns[name], dtype=np.float64))
        for name, values in table.items():
            out.setdefault(name, []).append(values)
    rows = {k: np.concatenate(v) for k, v in raw.items()}
    table = {k: (arrow_numbers(v) if k == spec.time_column else np.concatenate([np.asarray(p) for p in v]))
             for k, v in out.items()}
    return rows, table


def comparison_of(args, source: LogSource) -> Comparison:
    """The comparison of ``source`` as the flags ``args`` say (``orient``'s, and ``--quat-*``)."""
    spec = orient_spec(args, source)
    if spec.conventions.quat is None:
        raise DataError(str(no_estimate(source.label)))
    if spec.settings.method.fused:
        spec = dataclasses.replace(spec, settings=dataclasses.replace(spec.settings, vqf_state=True))
    spec, _ = spec.prepare(source)
    raw, table = _columns(spec, source)
    n = len(table["q0"])
    unit = spec.conventions.time_unit.value if spec.conventions.time_unit else None
    time = table.get(spec.time_column) if spec.time_column else None
    if time is not None and unit is not None:
        seconds = seconds_since_first(time, unit)
    else:
        seconds = np.arange(n) / spec.settings.rate_hz if spec.settings.rate_hz else np.arange(n, dtype=float)
    ours = np.stack([table[f"q{k}"] for k in range(4)], axis=-1).astype(np.float64)
    try:
        return compare_with_estimate(spec.conventions, raw, ours, spec.settings.frame, seconds,
                                     table.get("rest_detected"), declination=spec.settings.declination,
                                     label=source.label, quat_order=args.quat_order,
                                     quat_direction=args.quat_direction, quat_earth=args.quat_earth)
    except EstimateUnsettled as exc:
        text = str(exc)
        for keyword in exc.keywords:
            text = text.replace(keyword + "=", FLAGS[keyword])
        raise UsageError(f"{source.label}: {text}") from None
    except NoEstimate as exc:
        raise DataError(str(exc)) from None


def _fmt(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def _line(name: str, f: ErrorFigures) -> str:
    if f.rows == 0:
        return f"{name:<8} no rows"
    return (f"{name:<8} {f.rows:>8} rows  tilt rmse {_fmt(f.tilt_rmse_deg)}, median {_fmt(f.tilt_median_deg)}, "
            f"p95 {_fmt(f.tilt_p95_deg)} deg; heading rmse {_fmt(f.heading_rmse_deg)} raw, "
            f"{_fmt(f.heading_rmse_after_offset_deg)} after the offset "
            f"(median {_fmt(f.heading_median_after_offset_deg)}, "
            f"p95 {_fmt(f.heading_p95_after_offset_deg)}) deg")


def to_text(c: Comparison, label: str) -> str:
    """The comparison as a few lines."""
    conv = c.convention
    lines = [f"{label}: ours against the device's {c.reference} ({conv.get('order')}, {conv.get('direction')}, "
             f"earth {conv.get('earth')}), {c.rows_compared} rows compared",
             _line("whole", c.whole)]
    lines += [_line(name, f) for name, f in c.stretches.items()]
    lines.append(f"heading offset: {_fmt(c.heading_offset_deg)} deg ({c.offset.cause}): {c.offset.message}")
    for what, w in (("tilt", c.worst_tilt), ("heading after the offset", c.worst_heading)):
        if w is not None:
            lines.append(f"worst {w.seconds:.3g} s of {what}: from {w.start_s:.2f} s, rmse {w.rmse_deg:.2f} deg")
    lines.append(f"convention: {conv.get('why')}")
    lines += [f"note: {n}" for n in c.notes]
    return "\n".join(lines)


def run_compare(args) -> int:
    with input_file(args.input) as (inp, label), open_reader(inp, label, block_bytes=args.block_size,
                                                           batch_rows=args.batch_rows,
                                                           delimiter=getattr(args, "delimiter", None)) as reader:
        source = LogSource(reader, label)
        result = comparison_of(args, source)
    print(result.to_json() if args.json else to_text(result, source.label), file=sys.stdout)
    return 0
