"""The two kernel backends side by side: NumPy (the default and the specification) and Numba (``[fast]``).

``python -m benchmarks.timing.backends`` (also a section of ``python -m benchmarks``). For each operation
it times, in interleaved rounds (numpy, numba, one ``np.copy`` of the input, SciPy, then again),
so that a change of load hits every contender alike, and reports the fastest round of each with
the spread (slowest / fastest), the ratio to SciPy and to the copy, samples per second and the
input's gigabytes per second (bytes of input read / time; the copy reads and writes them).
Benchmarks assert nothing; the targets of issue 33 are printed as met or NOT met.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import sensorframes as sf
from sensorframes.kernels import backends

from ..tools import environment

SEQ = {"ned": "ZYX", "android": "ZYX", "win8": "ZXY"}
TARGETS = {"angles(R)": ("scipy", 25.0, "copy", 2.0), "angles_from_quaternion(q)": ("scipy", 3.0, None, None),
           "ecompass(accel, mag)": ("imufusion loop", 40.0, None, None)}
"""Issue 33's targets at N = 1e6, float64: (peer, at least x faster, bound, at most x its time). The
imufusion loop is timed on :data:`LOOP_SAMPLES` samples and scaled to N."""


def _rotations(n: int, rng) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def interleaved(fns: dict, rounds: int, clock=time.perf_counter) -> dict:
    """Seconds per call of each of ``fns``: ``{name: (fastest, slowest)}`` over ``rounds`` rounds.

    One warm-up call each (it compiles or loads numba's code), then every round calls each once,
    in turn.
    """
    for fn in fns.values():
        fn()
    times: dict = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            t0 = clock()
            fn()
            times[k].append(clock() - t0)
    return {k: (min(v), max(v)) for k, v in times.items()}


def _scipy():
    try:
        from scipy.spatial.transform import Rotation
    except ImportError:
        return None
    return Rotation


LOOP_SAMPLES = 20_000
"""Samples the per-sample imufusion loop is timed on; its time is scaled to N (it is linear)."""


def _imufusion_loop(accel: np.ndarray, mag: np.ndarray, n: int):
    try:
        import imufusion
    except ImportError:
        return None
    k = min(n, LOOP_SAMPLES)
    a, m = accel[:k].astype(np.float64), mag[:k].astype(np.float64)
    return lambda: [imufusion.compass(a[i], m[i]) for i in range(k)], n / k


def _use(name: str, call):
    def run():
        backends.set_backend(name)
        try:
            return call()
        finally:
            backends.set_backend(None)
    return run


def measure(n: int, dtype, rounds: int, rng) -> list[dict]:
    """Rows of the table: matrix -> angles for each frame, quaternion -> angles (NED)."""
    Rotation = _scipy()
    numba_ok = backends.available()
    q64 = _rotations(n, rng)
    R = sf.matrix_from_quaternion(q64).astype(dtype)
    RT = np.ascontiguousarray(np.swapaxes(R.astype(np.float64), -1, -2))
    qs = np.ascontiguousarray(q64[:, [1, 2, 3, 0]])
    q = q64.astype(dtype)
    cases = [("angles(R)", name, R, (lambda f, x: f.angles(x)),
              (lambda s, RT=RT: Rotation.from_matrix(RT).as_euler(s, degrees=True))) for name in SEQ]
    cases.append(("angles_from_quaternion(q)", "ned", q, (lambda f, x: f.angles_from_quaternion(x)),
                  (lambda s, qs=qs: Rotation.from_quat(qs).as_euler(s, degrees=True))))
    accel = rng.normal(size=(n, 3)).astype(dtype)
    mag = (rng.normal(size=(n, 3)) * 50.0).astype(dtype)
    cases.append(("ecompass(accel, mag)", "ned", (accel, mag), (lambda f, x: f.ecompass(*x)), None))
    loop = _imufusion_loop(accel, mag, n)
    rows = []
    for op, name, x, ours, theirs in cases:
        f = sf.frame(name)
        fns = {"numpy": _use("numpy", lambda f=f, x=x, ours=ours: ours(f, x))}
        if numba_ok:
            fns["numba"] = _use("numba", lambda f=f, x=x, ours=ours: ours(f, x))
        fns["copy"] = lambda x=x: [np.copy(v) for v in x] if isinstance(x, tuple) else np.copy(x)
        scale = {}
        if theirs is not None and Rotation is not None:
            fns["scipy"] = lambda s=SEQ[name], theirs=theirs: theirs(s)
        elif theirs is None and loop is not None:
            fns["imufusion loop"], scale["imufusion loop"] = loop
        t = interleaved(fns, rounds)
        nbytes = sum(v.nbytes for v in x) if isinstance(x, tuple) else x.nbytes
        rows.append({"op": op, "frame": name, "n": n, "dtype": np.dtype(dtype).name, "input_bytes": nbytes,
                     "seconds": {k: v[0] * scale.get(k, 1.0) for k, v in t.items()},
                     "spread": {k: v[1] / v[0] for k, v in t.items()}})
    return rows


def format_row(r: dict) -> str:
    s, spread = r["seconds"], r["spread"]
    peer = next((k for k in ("scipy", "imufusion loop") if k in s), None)
    cells = [f"{r['op']:<26} {r['frame']:<8} {r['dtype']:<8}"]
    for k in ("numpy", "numba", "copy", peer or "scipy"):
        cells.append(f"{k} {s[k] * 1e3:8.2f} ms (x{spread[k]:.2f})" if k in s else f"{k} {'-':>8}")
    for k in ("numpy", "numba"):
        if k in s:
            rate = r["n"] / s[k]
            extra = f" {s[peer] / s[k]:5.1f}x {peer}" if peer else ""
            cells.append(f"{k}: {rate / 1e6:6.1f} M rows/s, {r['input_bytes'] / s[k] / 1e9:5.2f} GB/s, "
                         f"{s[k] / s['copy']:5.2f}x copy{extra}")
    cells.append(f"copy {2 * r['input_bytes'] / s['copy'] / 1e9:5.2f} GB/s read+write")
    return " | ".join(cells)


def targets(rows: list[dict]) -> list[str]:
    out = []
    for r in rows:
        goal = TARGETS.get(r["op"])
        if goal is None or r["dtype"] != "float64":
            continue
        s = r["seconds"]
        label = f"{r['op']} {r['frame']} numba"
        if r["n"] < 1_000_000 or "numba" not in s:
            out.append(f"{label}: " + ("N too small" if "numba" in s else "not available"))
            continue
        peer, at_least, bound, at_most = goal
        if peer in s:
            x = s[peer] / s["numba"]
            out.append(f"{label} >= {at_least:g}x {peer}: {'met' if x >= at_least else 'NOT met'} ({x:.1f}x)")
        if bound:
            x = s["numba"] / s[bound]
            out.append(f"{label} <= {at_most:g}x one copy: {'met' if x <= at_most else 'NOT met'} ({x:.2f}x)")
    return out


def run(n: int, dtypes, rounds: int, rng) -> list[dict]:
    numba_line = (f"numba {sys.modules['numba'].__version__}" if backends.available()
                  else "numba not installed: pip install \"sensorframes[fast]\"")
    print("", *environment.describe(environment.machine()), f"# kernel backends side by side ({numba_line}); "
          f"fastest of {rounds} interleaved rounds, (xS) = slowest / fastest", sep="\n", flush=True)
    rows = []
    for dtype in dtypes:
        for r in measure(n, dtype, rounds, rng):
            print(format_row(r), flush=True)
            rows.append(r)
    for line in targets(rows):
        print("#", line, flush=True)
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.timing.backends", description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=lambda s: int(float(s)), default=1_000_000)
    p.add_argument("--dtypes", default="float64,float32")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    rows = run(args.n, [np.dtype(d).type for d in args.dtypes.split(",")], max(1, args.rounds),
               np.random.default_rng(args.seed))
    if args.json:
        args.json.write_text(json.dumps({"machine": environment.machine(), "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
