"""What ``sensorframes inspect`` prints: one JSON object (``--json``) or a short human report.

JSON keys: ``file``, ``layout``, ``rows`` (rows inspected: the first 200,000 at most), ``complete``
(the whole log was read), ``rows_total`` (null when unknown: a CSV read in part),
``rate_hz``, ``time: {column, unit, base, rate_hz, jitter, gaps, confidence, evidence}``,
``accelerometer: {columns, units, sign, confidence, units_confidence, sign_confidence, header_units,
evidence}``, ``gyroscope: {columns, units, confidence, ...} | null``, ``magnetometer: {columns, units,
remap, confidence, ...} | null``, ``orientation: {columns, order, direction, earth, vertical,
confidence, ...} | null``, ``hemisphere: {value, source}``, ``flags`` (the ``orient`` flags of the
facts found with confidence >= 0.8), ``notes``, ``settled`` (what ``orient`` settles from the same
sample and flags, one settle for both: per fact ``{value, origin, why, confidence}``; null when
something is missing) and ``unsettled`` (then each ``{what, why, flag, choices}``). A fact the data
cannot tell is ``null``, with its reason in ``evidence``.
"""

from __future__ import annotations

import json
import math

from .inspect import STRONG, Findings
from .vocabulary import flag


def _part(finding, columns, header_unit: str | None = None) -> dict | None:
    if finding is None:
        return None
    out = {"columns": list(columns) if columns else None}
    out.update(finding.to_dict())
    if header_unit is not None:
        out["header_units"] = header_unit
    return out


def flags_of(f: Findings) -> list[str]:
    """The ``orient`` flags that encode what was found (confidence >= STRONG), column flags first
    when the layout is not recognised."""
    out: list[str] = []
    c = f.columns
    if c.layout == "columns":
        out += ["--accel", ",".join(c.accel)]
        if c.mag:
            out += ["--mag", ",".join(c.mag)]
        if c.gyro:
            out += ["--gyro", ",".join(c.gyro)]
        if c.time:
            out += ["--time", c.time]
    return out + [word for parameter, value in f.inspection.answers() for word in (flag(parameter), value)]


def to_json(f: Findings, label: str) -> str:
    """The report as one JSON object (see the module notes for its keys)."""
    insp, c = f.inspection, f.columns
    d = insp.to_dict()
    time = d["time"]
    if time is not None:
        time = {"column": c.time, **time}
    elif c.time:
        time = {"column": c.time, "unit": None, "confidence": 0.0,
                "evidence": {"reason": "the time column holds text (not inspected)"}}
    out = {
        "file": label, "layout": c.layout, "rows": f.rows, "complete": f.complete, "rows_total": f.rows_total,
        "rate_hz": d["rate_hz"],
        "time": time,
        "accelerometer": _part(insp.accelerometer, c.accel, c.header_units.get("accel")),
        "gyroscope": _part(insp.gyroscope, c.gyro, c.header_units.get("gyro")),
        "magnetometer": _part(insp.magnetometer, c.mag, c.header_units.get("mag")),
        "orientation": _part(insp.orientation, c.quat),
        "hemisphere": {"value": f.hemisphere, "source": f.hemisphere_source},
        "flags": flags_of(f), "notes": list(f.notes),
        "settled": settled_json(f),
        "unsettled": [{"what": m.what, "why": m.why, "flag": flag(m.parameter), "choices": m.choices}
                      for m in f.unsettled],
    }
    return json.dumps(out, indent=2, allow_nan=False, ensure_ascii=False)


def settled_facts(conv) -> list[tuple[str, object]]:
    """(name, Settled fact) of what ``orient`` uses, in the order the report prints them."""
    pairs = [("axes", conv.axes), ("accelerometer units", conv.accel.units),
             ("accelerometer sign", conv.accel.sign)]
    if conv.gyro is not None:
        pairs.append(("gyroscope units", conv.gyro.units))
    if conv.mag is not None:
        pairs += [("magnetometer units", conv.mag.units), ("magnetometer axes", conv.mag.arrangement)]
    pairs += [("time unit", conv.time_unit), ("place", conv.position), ("date", conv.date),
              ("hemisphere", conv.hemisphere)]
    return [(name, fact) for name, fact in pairs if fact is not None]


def settled_json(f: Findings) -> dict | None:
    """What ``orient`` settles from the same sample and flags: each fact's value, origin, why, confidence."""
    if f.settled is None:
        return None
    return {name.replace(" ", "_"): {"value": fact.value if isinstance(fact.value, (str, int, float)) else
                                     (list(fact.value) if isinstance(fact.value, tuple) else str(fact.value)),
                                     "origin": fact.origin.value, "why": fact.why, "confidence": fact.confidence}
            for name, fact in settled_facts(f.settled)}


def settled_lines(f: Findings) -> list[str]:
    """The text report's account of what ``orient`` uses (one settle feeds both commands)."""
    if f.settled is None:
        return ["orient needs:  " + "; ".join(f"{m.what}: give {flag(m.parameter)} {m.choices}".rstrip()
                                            for m in f.unsettled)]
    lines = ["orient uses:"]
    for name, fact in settled_facts(f.settled):
        value = ", ".join(f"{v:.6g}" for v in fact.value) if isinstance(fact.value, tuple) else fact.value
        value = f"{value}-positive" if name == "accelerometer sign" else value
        conf = f", confidence {fact.confidence:.2f}" if fact.confidence is not None else ""
        lines.append(f"  {name + ':':<21}{value} ({fact.origin.value}{conf})")
    return lines


def _conf(x: float) -> str:
    return f"[{x:.2f}{'' if x >= STRONG else ', weak'}]"


def _num(x, fmt: str = ".4g") -> str:
    return "?" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def reason_of(evidence) -> str:
    """Why a finding is undetermined: its ``reason``, else the first nested one, else what evidence it has."""
    if not isinstance(evidence, dict) or not evidence:
        return "no evidence could be read (too few rows, or nothing finite)"
    if evidence.get("reason"):
        return str(evidence["reason"])
    nested = [reason_of(v) for v in evidence.values() if isinstance(v, dict) and v.get("reason")]
    if nested:
        return nested[0]
    shown = [f"{k} {_num(v) if isinstance(v, (int, float)) else v}" for k, v in evidence.items()
             if isinstance(v, (int, float, str)) and not isinstance(v, bool)][:3]
    return "the evidence settles nothing (" + "; ".join(shown) + ")" if shown else "the evidence settles nothing"


def _time_line(f: Findings) -> str:
    t, c = f.inspection.time, f.columns
    if c.time is None:
        return "none found (give --time NAME)"
    if t is None:
        return f"{c.time!r}: text, not inspected"
    if t.unit is None:
        return f"{c.time!r}: unit undetermined ({reason_of(t.evidence)}) {_conf(t.confidence)}"
    gaps = t.gaps or {}
    gap_text = f"{gaps['count']} gaps (longest {_num(gaps.get('largest_s'))} s)" if gaps.get("count") else "no gaps"
    return (f"{c.time!r}: {t.unit}, {t.base}; {_num(t.rate_hz)} Hz, jitter {_num((t.jitter or 0) * 100, '.2g')} %, "
            f"{gap_text} {_conf(t.confidence)}")


def _accel_line(f: Findings) -> list[str]:
    a = f.inspection.accelerometer
    ev = a.evidence
    units = (f"{a.units} (|a| at rest {_num(ev.get('norm_at_rest'))})" if a.units
             else f"undetermined ({reason_of(ev)})")
    s_ev = ev.get("sign", {})
    if a.sign:
        sign = (f"{a.sign}-positive (median cos(a, m) {_num(s_ev.get('median_cos_accel_mag'), '.3f')}; "
                f"hemisphere {f.hemisphere_source}"
                + ("; magnetometer axes assumed aligned" if s_ev.get("mag_axes_assumed") else "") + ")")
    else:
        sign = f"undetermined ({reason_of(s_ev)})"
    return [f"{', '.join(f.columns.accel)}", f"  units {units} {_conf(a.units_confidence)}",
            f"  sign  {sign} {_conf(a.sign_confidence)}"]


def _mag_line(f: Findings) -> list[str]:
    m = f.inspection.magnetometer
    if m is None:
        return ["none (the accelerometer sign and the heading cannot be told)"]
    u_ev, r_ev = m.evidence.get("units", {}), m.evidence.get("remap", {})
    units = (f"{m.units} (field {_num(u_ev.get('field_strength'))} in file units)" if m.units
             else f"undetermined ({reason_of(u_ev)})")
    if m.remap:
        axes = f"{m.remap} (dip spread {_num(r_ev.get('best_dip_spread_deg'), '.2f')} deg, next " \
               f"{r_ev.get('second')} {_num(r_ev.get('second_dip_spread_deg'), '.2f')} deg)"
    else:
        axes = f"undetermined ({reason_of(r_ev)})"
    return [", ".join(f.columns.mag), f"  units {units} {_conf(m.units_confidence)}",
            f"  axes  {axes} {_conf(m.remap_confidence)}"]


def _other_lines(f: Findings) -> list[str]:
    insp, c = f.inspection, f.columns
    out = []
    g = insp.gyroscope
    if g is None:
        out.append("gyroscope:     none")
    else:
        what = g.units or f"undetermined ({reason_of(g.evidence)})"
        out.append(f"gyroscope:     {', '.join(c.gyro)}: {what} {_conf(g.confidence)}")
    o = insp.orientation
    if c.quat is None:
        out.append("orientation:   none (give --quat A,B,C,D to inspect quaternion columns)")
    elif o is None:
        out.append(f"orientation:   {', '.join(c.quat)}: not inspected (needs the accelerometer)")
    elif o.order is None:
        out.append(f"orientation:   {', '.join(c.quat)}: undetermined ({reason_of(o.evidence)})")
    else:
        out.append(f"orientation:   {', '.join(c.quat)}: {o.order}, {o.direction}, earth {o.earth or o.vertical} "
                   f"{_conf(o.confidence)}")
    return out


def to_text(f: Findings, label: str) -> str:
    """The human report: each finding with its evidence and confidence, then the ``orient`` flags."""
    lines = [f"sensorframes inspect: {label}", f"  layout:        {f.columns.layout}",
             f"  rows:          {f.rows}" + ("" if f.complete else f" (the first {f.rows} of "
                                                 f"{f.rows_total if f.rows_total else 'more'})"),
             f"  time:          {_time_line(f)}"]
    acc = _accel_line(f)
    lines.append(f"  accelerometer: {acc[0]}")
    lines += [f"                 {x}" for x in acc[1:]]
    mag = _mag_line(f)
    lines.append(f"  magnetometer:  {mag[0]}")
    lines += [f"                 {x}" for x in mag[1:]]
    lines += [f"  {x}" for x in _other_lines(f)]
    lines += [f"  note: {n}" for n in f.notes]
    lines += [f"  {x}" for x in settled_lines(f)]
    flags = flags_of(f)
    lines.append("  orient flags:  " + (" ".join(_quote(x) for x in flags) if flags else "(none settled)"))
    lines.append("  (confidence in [0, 1]; 'weak' facts are not turned into flags: give them yourself)")
    return "\n".join(lines)


def _quote(x: str) -> str:
    return f"'{x}'" if any(ch in x for ch in " ^()&;|*?") else x
