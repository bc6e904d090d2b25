"""The benchmark: every operation of issue 5 on the same data, side by side, with its targets.

Method. For each operation, size N and dtype, the same input arrays go to this project and to
each peer. Every timed call runs once as a warm-up, then ``--repeats`` (>= 5) times; the median
is reported (calls faster than ~20 ms are looped and averaged inside each repeat). The memory
bound is the time of one ``np.copy`` of the operation's input arrays, timed the same way.
Per-sample peers (``imufusion.compass``, ``ahrs``' ``ecompass``) are Python loops whose cost is
strictly linear in N: they are timed on the first ``--loop-cap`` samples and scaled to N (the
table says so). Peak extra memory of a batch call is measured with ``tracemalloc`` (NumPy reports
its allocations to it) in a separate, untimed call, and given as a multiple of the output size.

SciPy equivalents (global->sensor matrix ``R`` of this project is SciPy's active ``R.T``):
NED ``from_euler("ZYX", [yaw, pitch, roll])``, Android ``"ZYX"`` with ``[-yaw, -roll, -pitch]``,
Windows 8 ``"ZXY"`` with ``[yaw, pitch, roll]``; quaternions are scalar-last in SciPy. The
mapping is checked numerically before timing.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

import sensorframes as sf

SEQ = {"ned": "ZYX", "android": "ZYX", "win8": "ZXY"}
FRAMES = ("ned", "android", "win8")
DEFAULT_SIZES = (1_000, 100_000, 1_000_000)
TARGET_N = 1_000_000
STATUS = ("met", "NOT met", "not available")
CSV_HEADER = (
    "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
    "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),"
    "Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)"
)


# ---------------------------------------------------------------------------------------------
# SciPy mapping: angles (roll, pitch, yaw) <-> SciPy's Euler triple


def scipy_triple(name: str, roll, pitch, yaw) -> np.ndarray:
    """SciPy ``from_euler(SEQ[name], ...)`` angles (N, 3), degrees, of this project's angles."""
    if name == "android":
        return np.stack([-yaw, -roll, -pitch], axis=-1)
    return np.stack([yaw, pitch, roll], axis=-1)


def from_scipy_triple(name: str, e: np.ndarray):
    """(roll, pitch, yaw) from SciPy's ``as_euler(SEQ[name])`` output."""
    if name == "android":
        return -e[..., 1], -e[..., 2], -e[..., 0]
    return e[..., 2], e[..., 1], e[..., 0]


def _scipy():
    try:
        from scipy.spatial.transform import Rotation
    except ImportError:  # pragma: no cover - scipy is a bench extra
        return None
    return Rotation


def check_scipy_mapping(Rotation, rng) -> dict:
    """Max |difference| between this project's and SciPy's matrices and angles, per frame."""
    out = {}
    roll, pitch, yaw = rng.uniform(-80, 80, 200), rng.uniform(-80, 80, 200), rng.uniform(0, 360, 200)
    for name in FRAMES:
        f = sf.frame(name)
        R = f.matrix(roll, pitch, yaw)
        RT = Rotation.from_euler(SEQ[name], scipy_triple(name, roll, pitch, yaw), degrees=True).as_matrix()
        m_err = float(np.abs(np.swapaxes(RT, -1, -2) - R).max())
        back = from_scipy_triple(name, Rotation.from_matrix(np.swapaxes(R, -1, -2)).as_euler(SEQ[name], degrees=True))
        a_err = float(np.abs(f.matrix(*back) - R).max())
        out[name] = {"matrix_max_abs_diff": m_err, "angles_reconstruction_max_abs_diff": a_err}
        if m_err > 1e-12 or a_err > 1e-12:
            raise RuntimeError(f"SciPy mapping for {name} does not agree: {out[name]}")
    return out


# ---------------------------------------------------------------------------------------------
# timing


def median_time(fn, repeats: int, min_time: float = 0.02) -> float:
    """Median seconds per call of ``fn`` over ``repeats`` repeats, after one warm-up call."""
    t0 = time.perf_counter()
    fn()  # warm-up
    one = time.perf_counter() - t0
    number = 1 if one >= min_time else max(1, int(min_time / max(one, 1e-7)))
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number)
    return statistics.median(samples)


def _nbytes(result) -> int:
    if isinstance(result, np.ndarray):
        return result.nbytes
    if isinstance(result, (tuple, list)):
        return sum(_nbytes(r) for r in result)
    return 0


def peak_memory_ratio(fn) -> tuple[int, float]:
    """(peak bytes allocated during one call, that peak / bytes of the call's output)."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        result = fn()
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    size = _nbytes(result)
    return peak, (peak / size if size else float("nan"))


def copy_fn(*arrays):
    return lambda: [np.copy(a) for a in arrays]


# ---------------------------------------------------------------------------------------------
# data


def make_data(n: int, dtype, rng) -> dict:
    """Random orientations (uniform), as quaternions, matrices and per-frame angles, plus sensors."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    R = sf.matrix_from_quaternion(q)
    data = {"q": q.astype(dtype), "R": R.astype(dtype), "RT": np.ascontiguousarray(np.swapaxes(R, -1, -2))}
    data["q_scipy"] = np.ascontiguousarray(q[:, [1, 2, 3, 0]])
    angles = {}
    for name in FRAMES:
        a = sf.frame(name).angles(R)
        angles[name] = tuple(np.ascontiguousarray(v.astype(dtype)) for v in a[:3])
    data["angles"] = angles
    data["scipy_angles"] = {name: scipy_triple(name, *(v.astype(np.float64) for v in angles[name])) for name in FRAMES}
    # sensors for ecompass: field 50 uT, 60 degrees inclination, in each frame's global axes
    b_ned = 50.0 * np.array([math.cos(math.radians(60)), 0.0, math.sin(math.radians(60))])
    sensors = {}
    for name in FRAMES:
        f = sf.frame(name)
        g_flat = f.accelerometer_flat
        m_global = f.earth @ b_ned
        accel = R @ g_flat + rng.normal(scale=0.01, size=(n, 3))
        mag = R @ m_global + rng.normal(scale=0.5, size=(n, 3))
        sensors[name] = (accel.astype(dtype), mag.astype(dtype))
    data["sensors"] = sensors
    return data


# ---------------------------------------------------------------------------------------------
# the operations


def _ecompass_fn(name: str):
    f = sf.frame(name)
    fn = getattr(f, "ecompass", None)
    if fn is None and hasattr(sf, "ecompass"):
        return lambda a, m: sf.ecompass(f, a, m)
    return fn


def available() -> dict:
    return {
        "scipy": _scipy() is not None,
        "imufusion": importlib.util.find_spec("imufusion") is not None,
        "ahrs": importlib.util.find_spec("ahrs") is not None,
        "ecompass": _ecompass_fn("ned") is not None,
        "cli": importlib.util.find_spec("sensorframes.cli") is not None,
    }


def _loop_time(loop, n: int, cap: int, repeats: int) -> tuple[float, int]:
    m = min(n, cap)
    t = median_time(lambda: loop(m), max(3, repeats // 2 + 1))
    return t * n / m, m


def run_batch(sizes, dtypes, repeats: int, loop_cap: int, rng, with_memory: bool) -> list[dict]:
    rows = []
    for n in sizes:
        for dtype in dtypes:
            if n > TARGET_N and np.dtype(dtype) != np.float64:
                continue  # N = 1e7 once (float64), to show the growth stays linear
            memory = with_memory and np.dtype(dtype) == np.float64 and n == max(sizes)
            rows += _run_case(n, dtype, repeats, loop_cap, rng, memory)
    return rows


def _run_case(n: int, dtype, repeats: int, loop_cap: int, rng, memory: bool) -> list[dict]:
    Rotation = _scipy()
    avail = available()
    rows = []
    dname = np.dtype(dtype).name
    d = make_data(n, dtype, rng)

    def add(op, ours, ours_mem=None, peers=None, copy_of=(), note="", frame=""):
        row = {"operation": op, "frame": frame, "N": n, "dtype": dname, "note": note}
        row["ours_s"] = median_time(ours, repeats) if ours is not None else None
        for peer, fn in (peers or {}).items():
            if fn is None:
                row[peer + "_s"] = None
            elif isinstance(fn, tuple):  # per-sample loop: (loop, ...)
                row[peer + "_s"], m = _loop_time(fn[0], n, fn[1], repeats)
                if m < n:
                    row["note"] = (row["note"] + f" {peer} loop timed on {m} samples, scaled").strip()
            else:
                row[peer + "_s"] = median_time(fn, repeats)
        row["copy_s"] = median_time(copy_fn(*copy_of), repeats) if copy_of else None
        if memory and ours is not None:
            row["peak_bytes"], row["peak_over_output"] = peak_memory_ratio(ours_mem or ours)
        rows.append(row)
        print(_format_row(row), flush=True)

    R, q = d["R"], d["q"]
    for name in FRAMES:
        f = sf.frame(name)
        seq = SEQ[name]
        RT = d["RT"]
        add("angles(R)", lambda f=f: f.angles(R), frame=name, copy_of=(R,),
            peers={"scipy": (lambda RT=RT, seq=seq: Rotation.from_matrix(RT).as_euler(seq, degrees=True))
                   if Rotation else None})
    for name in FRAMES:
        f = sf.frame(name)
        seq = SEQ[name]
        roll, pitch, yaw = d["angles"][name]
        trip = d["scipy_angles"][name]
        add("matrix(roll, pitch, yaw)", lambda f=f, r=roll, p=pitch, y=yaw: f.matrix(r, p, y), frame=name,
            copy_of=(roll, pitch, yaw),
            peers={"scipy": (lambda seq=seq, trip=trip: Rotation.from_euler(seq, trip, degrees=True).as_matrix())
                   if Rotation else None})
    for name in FRAMES:
        f = sf.frame(name)
        seq = SEQ[name]
        qs = d["q_scipy"]
        add("angles_from_quaternion(q)", lambda f=f: f.angles_from_quaternion(q), frame=name, copy_of=(q,),
            peers={"scipy": (lambda qs=qs, seq=seq: Rotation.from_quat(qs).as_euler(seq, degrees=True))
                   if Rotation else None})
    RT = d["RT"]
    add("quaternion_from_matrix(R)", lambda: sf.quaternion_from_matrix(R), copy_of=(R,),
        peers={"scipy": (lambda: Rotation.from_matrix(RT).as_quat()) if Rotation else None})
    # ecompass (NED data; the peers are per-sample loops)
    accel, mag = d["sensors"]["ned"]
    ours = _ecompass_fn("ned")
    peers = {}
    if avail["imufusion"]:
        import imufusion

        a64, m64 = accel.astype(np.float64), mag.astype(np.float64)
        peers["imufusion"] = (lambda m, a=a64, g=m64: [imufusion.compass(a[k], g[k]) for k in range(m)], loop_cap)
    else:
        peers["imufusion"] = None
    if avail["ahrs"]:
        from ahrs.common.orientation import ecompass as ahrs_ecompass

        a64, m64 = accel.astype(np.float64), mag.astype(np.float64)
        peers["ahrs"] = (lambda m, a=a64, g=m64: [ahrs_ecompass(a[k], g[k], frame="NED") for k in range(m)],
                         max(1, loop_cap // 10))
    else:
        peers["ahrs"] = None
    add("ecompass(accel, mag)", (lambda: ours(accel, mag)) if ours else None, frame="ned",
        copy_of=(accel, mag), peers=peers, note="" if ours else "ecompass not available")
    return rows


def run_single(repeats: int, rng) -> list[dict]:
    """One sample at a time: angles of a single 3x3 matrix vs SciPy on a single rotation."""
    Rotation = _scipy()
    rows = []
    q = rng.normal(size=4)
    R = sf.matrix_from_quaternion(q / np.linalg.norm(q))
    RT = np.ascontiguousarray(R.T)
    for name in FRAMES:
        f = sf.frame(name)
        seq = SEQ[name]
        row = {"operation": "angles(R) one 3x3", "frame": name, "N": 1, "dtype": "float64", "note": ""}
        row["ours_s"] = median_time(lambda f=f: f.angles(R), repeats, min_time=0.05)
        row["scipy_s"] = (median_time(lambda seq=seq: Rotation.from_matrix(RT).as_euler(seq, degrees=True), repeats,
                                      min_time=0.05) if Rotation else None)
        row["copy_s"] = median_time(copy_fn(R), repeats, min_time=0.05)
        rows.append(row)
        print(_format_row(row), flush=True)
    return rows


# ---------------------------------------------------------------------------------------------
# the command line


def write_inputs(folder: Path, n: int, rng) -> tuple[Path, Path | None]:
    """An x-io-layout CSV of ``n`` rows and the same table as Parquet (if pyarrow is there)."""
    csv_path, pq_path = folder / f"bench_{n}.csv", folder / f"bench_{n}.parquet"
    names = CSV_HEADER.split(",")
    chunk = 500_000
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq
    except ImportError:
        pa = None
    writer = None
    with open(csv_path, "w", encoding="ascii") as fh:
        fh.write(CSV_HEADER + "\n")
        for start in range(0, n, chunk):
            m = min(chunk, n - start)
            t = (start + np.arange(m)) * 0.01
            R = sf.matrix_from_quaternion(rng.normal(size=(m, 4)))
            accel = -(R @ np.array([0.0, 0.0, -1.0])) + rng.normal(scale=0.01, size=(m, 3))  # NWU, accel-positive
            mag = R @ np.array([20.0, 0.0, -40.0]) + rng.normal(scale=0.5, size=(m, 3))
            gyro = rng.normal(scale=5.0, size=(m, 3))
            cols = np.column_stack([t, gyro, accel, mag])
            if pa is not None:
                table = pa.table({nm: cols[:, c] for c, nm in enumerate(names)})
                buf = pa.BufferOutputStream()
                pacsv.write_csv(table, buf, pacsv.WriteOptions(include_header=False))
                fh.write(buf.getvalue().to_pybytes().decode("ascii"))
                if writer is None:
                    writer = pq.ParquetWriter(pq_path, table.schema)
                writer.write_table(table)
            else:
                np.savetxt(fh, cols, delimiter=",", fmt="%.7g")
    if writer is not None:
        writer.close()
    return csv_path, (pq_path if pa is not None else None)


def run_cli_once(path: Path, out: Path, extra: list[str]) -> dict:
    """Wall time and peak resident memory of one ``sensorframes orient`` subprocess.

    The peak RSS comes from GNU ``time -f %M`` where it exists: Linux starts a forked child's
    ``ru_maxrss`` at its parent's resident size, so ``wait4`` from this (large) process would
    report this process's memory, not the command's. Without GNU time, ``wait4`` is used.
    """
    cmd = [sys.executable, "-m", "sensorframes.cli", "orient", str(path), "-o", str(out), "--overwrite", "-q", *extra]
    gnu_time = Path("/usr/bin/time")
    if gnu_time.exists():
        cmd = [str(gnu_time), "-f", "MAXRSS_KB=%M", *cmd]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err_bytes = proc.stderr.read() if proc.stderr else b""
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = err_bytes.decode(errors="replace")
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {err[-2000:]}")
    rss = usage.ru_maxrss * 1024
    for line in err.splitlines():
        if line.startswith("MAXRSS_KB="):
            rss = int(line.split("=", 1)[1]) * 1024
    return {"wall_s": wall, "peak_rss_bytes": rss}


def run_cli(n: int, repeats: int, rng, extra: list[str], methods=("ecompass", "vqf")) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="sensorframes-bench-") as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        csv_path, pq_path = write_inputs(folder, n, rng)
        print(f"# generated {n} rows as CSV and Parquet in {time.perf_counter() - t0:.1f} s", flush=True)
        for method in methods:
            for kind, path in (("csv", csv_path), ("parquet", pq_path)):
                if path is None:
                    continue
                out = folder / ("out.parquet" if kind == "parquet" else "out.csv")
                runs = [run_cli_once(path, out, [*extra, "--method", method]) for _ in range(repeats)]
                wall = statistics.median(r["wall_s"] for r in runs)
                rss = max(r["peak_rss_bytes"] for r in runs)
                op = f"cli orient {kind}" + ("" if method == "ecompass" else f" {method}")
                row = {"operation": op, "frame": "", "N": n, "dtype": "", "ours_s": wall,
                       "rows_per_s": n / wall, "peak_rss_bytes": rss, "file_bytes": path.stat().st_size,
                       "note": f"--method {method}, median of {repeats} subprocess runs, output {out.suffix[1:]}"}
                rows.append(row)
                print(_format_row(row), flush=True)
    return rows


# ---------------------------------------------------------------------------------------------
# targets


def _pick(rows, op, n=None, dtype="float64", frame=None):
    cands = [r for r in rows if r["operation"] == op and (dtype is None or r["dtype"] == dtype)
             and (frame is None or r["frame"] == frame)]
    if not cands:
        return []
    size = n if n is not None and any(r["N"] == n for r in cands) else max(r["N"] for r in cands)
    return [r for r in cands if r["N"] == size]


def _target(name, value, threshold, higher_is_better, unit="x", where=""):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return {"target": name, "status": "not available", "measured": None, "threshold": threshold, "where": where}
    ok = value >= threshold if higher_is_better else value <= threshold
    return {"target": name, "status": "met" if ok else "NOT met", "measured": value, "threshold": threshold,
            "unit": unit, "where": where}


def _ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def evaluate_targets(rows) -> list[dict]:
    out = []
    specs = [("angles(R)", 8.0), ("matrix(roll, pitch, yaw)", 10.0), ("angles_from_quaternion(q)", 1.5),
             ("quaternion_from_matrix(R)", 4.0)]
    for op, thr in specs:
        picked = _pick(rows, op, TARGET_N)
        if not picked:
            out.append(_target(f"{op} >= {thr}x faster than SciPy", None, thr, True))
        for r in picked:
            label = f"{op}{' ' + r['frame'] if r['frame'] else ''} >= {thr:g}x faster than SciPy"
            out.append(_target(label, _ratio(r.get("scipy_s"), r["ours_s"]), thr, True, where=f"N={r['N']}"))
    for r in _pick(rows, "angles(R)", TARGET_N):
        out.append(_target(f"angles(R) {r['frame']} <= 2.5x one np.copy of R", _ratio(r["ours_s"], r["copy_s"]), 2.5,
                           False, where=f"N={r['N']}"))
    picked = _pick(rows, "ecompass(accel, mag)", TARGET_N)
    for r in picked or [{"N": None, "ours_s": None}]:
        out.append(_target("ecompass >= 20x faster than the imufusion loop", _ratio(r.get("imufusion_s"), r["ours_s"]),
                           20.0, True, where=f"N={r['N']}"))
    for op in ("angles(R)", "ecompass(accel, mag)"):
        r64, r32 = _pick(rows, op, TARGET_N, "float64"), _pick(rows, op, TARGET_N, "float32")
        if not r64 or not r32:
            out.append(_target(f"{op} float32 >= 1.3x faster than float64", None, 1.3, True))
        for a, b in zip(r64, r32):
            label = f"{op}{' ' + a['frame'] if a['frame'] else ''} float32 >= 1.3x faster than float64"
            out.append(_target(label, _ratio(a["ours_s"], b["ours_s"]), 1.3, True, where=f"N={a['N']}"))
    singles = [r for r in rows if r["operation"] == "angles(R) one 3x3"]
    for r in singles or [{"frame": "", "ours_s": None}]:
        out.append(_target(f"one sample angles(R) {r['frame']} >= 4x faster than SciPy",
                           _ratio(r.get("scipy_s"), r["ours_s"]), 4.0, True))
    mem = [r for r in rows if "peak_over_output" in r]
    if not mem:
        out.append(_target("peak extra memory <= 4x output", None, 4.0, False))
    for r in mem:
        label = f"peak extra memory {r['operation']}{' ' + r['frame'] if r['frame'] else ''} <= 4x output"
        out.append(_target(label, r["peak_over_output"], 4.0, False, where=f"N={r['N']}"))
    for kind, thr in (("csv", 300_000), ("parquet", 2_000_000)):
        r = [x for x in rows if x["operation"] == f"cli orient {kind}"]
        out.append(_target(f"cli orient from {kind.upper()} >= {thr:,} rows/s", r[0]["rows_per_s"] if r else None,
                           thr, True, unit="rows/s", where=f"N={r[0]['N']}" if r else ""))
        out.append(_target(f"cli orient from {kind.upper()} peak RSS < 300 MB",
                           r[0]["peak_rss_bytes"] / 1e6 if r else None, 300.0, False, unit="MB",
                           where=f"N={r[0]['N']}" if r else ""))
    return out


# ---------------------------------------------------------------------------------------------
# output


def _ms(s):
    return "-" if s is None else f"{s * 1e3:.3f}" if s < 0.01 else f"{s * 1e3:.1f}"


def _x(a, b):
    r = _ratio(a, b)
    return "-" if r is None else f"{r:.2f}"


HEAD = (f"{'operation':<28}{'frame':<8}{'N':>9} {'dtype':<8}{'ours ms':>10}{'scipy ms':>10}{'x':>7}"
        f"{'imuf ms':>10}{'x':>7}{'ahrs ms':>10}{'x':>7}{'copy ms':>9}{'/copy':>7}{'peak/out':>9}  note")


def _format_row(r) -> str:
    if r["operation"].startswith("cli"):
        return (f"{r['operation']:<28}{'':<8}{r['N']:>9} {'':<8}{_ms(r['ours_s']):>10}  "
                f"{r['rows_per_s']:,.0f} rows/s, peak RSS {r['peak_rss_bytes'] / 1e6:.0f} MB  {r['note']}")
    peak = r.get("peak_over_output")
    return (f"{r['operation']:<28}{r['frame']:<8}{r['N']:>9} {r['dtype']:<8}{_ms(r['ours_s']):>10}"
            f"{_ms(r.get('scipy_s')):>10}{_x(r.get('scipy_s'), r['ours_s']):>7}"
            f"{_ms(r.get('imufusion_s')):>10}{_x(r.get('imufusion_s'), r['ours_s']):>7}"
            f"{_ms(r.get('ahrs_s')):>10}{_x(r.get('ahrs_s'), r['ours_s']):>7}"
            f"{_ms(r.get('copy_s')):>9}{_x(r['ours_s'], r.get('copy_s')):>7}"
            f"{'-' if peak is None else f'{peak:.2f}':>9}  {r['note']}")


def format_targets(targets) -> str:
    lines = ["", "targets (ratios from this run; x = peer time / ours, /copy = ours / np.copy):"]
    for t in targets:
        m = t["measured"]
        rate = t.get("unit") in ("rows/s", "samples/s")
        val = "-" if m is None else f"{m:,.0f} {t['unit']}" if rate else f"{m:.2f} {t['unit']}"
        where = f" ({t['where']})" if t.get("where") else ""
        lines.append(f"  [{t['status']:>13}] {t['target']}: measured {val}{where}")
    return "\n".join(lines)


def machine() -> dict:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        model = platform.processor()
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    import scipy  # noqa: F401 - version only

    return {"cpu": model, "nproc": os.cpu_count(), "python": platform.python_version(), "numpy": np.__version__,
            "sensorframes": sf.__version__, "platform": platform.platform(), "loadavg": load}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="N = 1e3 only, no command-line run (smoke test)")
    p.add_argument("--full", action="store_true", help="also N = 1e7 and the command line on 5e6-row files")
    p.add_argument("--sizes", type=lambda s: [int(float(x)) for x in s.split(",")], default=None,
                   help="comma-separated sizes, e.g. 1e3,1e5,1e6")
    p.add_argument("--dtypes", default="float64,float32")
    p.add_argument("--repeats", type=int, default=5, help="repeats per measurement (median; >= 5 recommended)")
    p.add_argument("--loop-cap", type=int, default=100_000, help="samples timed for the imufusion loop (ahrs: a tenth)")
    p.add_argument("--cli", action="store_true", help="run the command-line benchmark")
    p.add_argument("--cli-rows", type=lambda s: int(float(s)), default=5_000_000)
    p.add_argument("--cli-args", default="", help="extra arguments for 'sensorframes orient'")
    p.add_argument("--json", type=Path, default=None, help="write the results as JSON to this path")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)

    sizes = args.sizes or ([1_000] if args.quick else list(DEFAULT_SIZES) + ([10_000_000] if args.full else []))
    dtypes = [np.dtype(d).type for d in args.dtypes.split(",")]
    rng = np.random.default_rng(args.seed)
    info = machine()
    avail = available()
    print(f"# {info['cpu']}, {info['nproc']} CPUs, load {info['loadavg']}, Python {info['python']}, "
          f"NumPy {info['numpy']}; available: " + ", ".join(k for k, v in avail.items() if v), flush=True)
    Rotation = _scipy()
    mapping = check_scipy_mapping(Rotation, rng) if Rotation else {}
    print(HEAD, flush=True)
    rows = run_batch(sizes, dtypes, max(1, args.repeats), args.loop_cap, rng, with_memory=True)
    rows += run_single(max(1, args.repeats), rng)
    from . import logs

    log_rows = logs.run_logs(1_000 if args.quick else TARGET_N, max(1, args.repeats), rng)
    for r in log_rows:
        print(logs.format_row(r), flush=True)
    rows += log_rows
    if (args.cli or args.full) and not args.quick:
        if avail["cli"]:
            rows += run_cli(args.cli_rows, max(1, min(args.repeats, 3)), rng, args.cli_args.split())
        else:
            print("# command line not available (sensorframes.cli missing)", flush=True)
    targets = evaluate_targets(rows) + logs.evaluate(rows, _target)
    print(format_targets(targets), flush=True)
    info["loadavg_end"] = os.getloadavg()
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "available": avail, "scipy_mapping_check": mapping,
                                         "argv": sys.argv[1:] if argv is None else list(argv), "rows": rows,
                                         "targets": targets}, indent=1))
    return 0
