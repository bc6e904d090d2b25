"""The project's speed targets, judged on the rows of one benchmark run.

A target is a ratio (or a rate) measured at a size N; at a smaller N the fixed costs of a call
dominate and the ratio says nothing about the target, so such a target is marked "N too small"
(``--quick`` runs N = 1e3) rather than "met" or "NOT met". Issue 5 set the batch targets, issue 21
the copy bound (at most 3x one ``np.copy`` of the input), issues 8-12 the real-log ones
(:func:`benchmarks.timing.logs.evaluate`).
"""

from __future__ import annotations

import math

TARGET_N = 1_000_000
STATUS = ("met", "NOT met", "not available", "N too small")


def target(name, value, threshold, higher_is_better, unit="x", where="", n=None, min_n=TARGET_N) -> dict:
    """One judged target: ``value`` against ``threshold``, measured at ``n`` (judged only if ``n >= min_n``)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return {"target": name, "status": "not available", "measured": None, "threshold": threshold, "where": where}
    if n is not None and min_n is not None and n < min_n:
        status = "N too small"
    else:
        ok = value >= threshold if higher_is_better else value <= threshold
        status = "met" if ok else "NOT met"
    return {"target": name, "status": status, "measured": value, "threshold": threshold, "unit": unit,
            "where": where}


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def _pick(rows, op, n=None, dtype="float64", frame=None):
    cands = [r for r in rows if r["operation"] == op and (dtype is None or r["dtype"] == dtype)
             and (frame is None or r["frame"] == frame)]
    if not cands:
        return []
    size = n if n is not None and any(r["N"] == n for r in cands) else max(r["N"] for r in cands)
    return [r for r in cands if r["N"] == size]


def _label(op, r, rest):
    return f"{op}{' ' + r['frame'] if r['frame'] else ''} {rest}"


def evaluate(rows) -> list[dict]:
    """The batch, one-sample, memory and command-line targets."""
    out = []
    specs = [("angles(R)", 8.0), ("matrix(roll, pitch, yaw)", 10.0), ("angles_from_quaternion(q)", 1.5),
             ("quaternion_from_matrix(R)", 4.0)]
    for op, thr in specs:
        picked = _pick(rows, op, TARGET_N)
        if not picked:
            out.append(target(f"{op} >= {thr:g}x faster than SciPy", None, thr, True))
        for r in picked:
            out.append(target(_label(op, r, f">= {thr:g}x faster than SciPy"), ratio(r.get("scipy_s"), r["ours_s"]),
                              thr, True, where=f"N={r['N']}", n=r["N"]))
    for r in _pick(rows, "angles(R)", TARGET_N):
        out.append(target(f"angles(R) {r['frame']} <= 3x one np.copy of R", ratio(r["ours_s"], r["copy_s"]), 3.0,
                          False, where=f"N={r['N']}", n=r["N"]))
    for r in _pick(rows, "ecompass(accel, mag)", TARGET_N) or [{"N": None, "ours_s": None}]:
        out.append(target("ecompass >= 20x faster than the imufusion loop", ratio(r.get("imufusion_s"), r["ours_s"]),
                          20.0, True, where=f"N={r['N']}", n=r["N"]))
    for op in ("angles(R)", "ecompass(accel, mag)"):
        r64, r32 = _pick(rows, op, TARGET_N, "float64"), _pick(rows, op, TARGET_N, "float32")
        if not r64 or not r32:
            out.append(target(f"{op} float32 >= 1.3x faster than float64", None, 1.3, True))
        for a, b in zip(r64, r32):
            out.append(target(_label(op, a, "float32 >= 1.3x faster than float64"), ratio(a["ours_s"], b["ours_s"]),
                              1.3, True, where=f"N={a['N']}", n=a["N"]))
    singles = [r for r in rows if r["operation"] == "angles(R) one 3x3"]
    for r in singles or [{"frame": "", "ours_s": None}]:
        out.append(target(f"one sample angles(R) {r['frame']} >= 4x faster than SciPy",
                          ratio(r.get("scipy_s"), r["ours_s"]), 4.0, True))
    mem = [r for r in rows if "peak_over_output" in r]
    if not mem:
        out.append(target("peak extra memory <= 4x output", None, 4.0, False))
    for r in mem:
        out.append(target(_label(f"peak extra memory {r['operation']}", r, "<= 4x output"), r["peak_over_output"],
                          4.0, False, where=f"N={r['N']}", n=r["N"]))
    for kind, thr in (("csv", 300_000), ("parquet", 2_000_000)):
        r = [x for x in rows if x["operation"] == f"cli orient {kind}"]
        n, where = (r[0]["N"], f"N={r[0]['N']}") if r else (None, "")
        out.append(target(f"cli orient from {kind.upper()} >= {thr:,} rows/s", r[0]["rows_per_s"] if r else None,
                          thr, True, unit="rows/s", where=where, n=n))
        out.append(target(f"cli orient from {kind.upper()} peak RSS < 300 MB",
                          r[0]["peak_rss_bytes"] / 1e6 if r else None, 300.0, False, unit="MB", where=where, n=n))
    return out


def format_targets(targets, quick: bool = False) -> str:
    head = "targets (ratios from this run; x = peer time / ours, /copy = ours / np.copy):"
    if quick:
        head += "\n  --quick: N = 1e3 is too small to judge a target; run without --quick for N = 1e6"
    lines = ["", head]
    for t in targets:
        m = t["measured"]
        rate = t.get("unit") in ("rows/s", "samples/s")
        val = "-" if m is None else f"{m:,.0f} {t['unit']}" if rate else f"{m:.2f} {t['unit']}"
        where = f" ({t['where']})" if t.get("where") else ""
        lines.append(f"  [{t['status']:>13}] {t['target']}: measured {val}{where}")
    return "\n".join(lines)
