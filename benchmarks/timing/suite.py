"""The benchmark: every operation of issue 5 on the same data, side by side, with its targets.

Method. For each operation, size N and dtype, the same input arrays go to this project, to each
peer and to one ``np.copy`` of the operation's inputs (the memory bound), one after the other: each
runs once as a warm-up, then ``--repeats`` (>= 5) times, and the fastest repeat is reported, the
one least disturbed by other work on the machine (calls faster than ~20 ms are looped and averaged
inside each repeat; a warm-up of a second or more counts as the first repeat). Each contender's
repeats run back to back, the steady state of a program that calls it in a loop: on the 2-core
virtual machine of the README's AVX2 column, ``ecompass`` of 1e6 samples (72 MB of fresh output)
took a median 64 ms back to back, 82-91 ms right after a peer's Python loop and 190 ms after an
idle second. Per-sample peers (``imufusion.compass``, ``ahrs``' ``ecompass``) are Python loops
whose cost is strictly linear in N: they are timed on the first ``--loop-cap`` samples and scaled
to N (the table says so). Peak extra memory of a batch call is measured with ``tracemalloc`` (NumPy
reports its allocations to it) in a separate, untimed call, and given as a multiple of the output
size. N = 1e7 (``--full``) times this project and the copy only, in 2 rounds, to show that the time
stays linear in N; the peers are timed up to 1e6, and in float64 only (SciPy and the per-sample
loops compute in float64 whatever they are given). ``--full`` also runs the command line on 2e6-row
files (:mod:`benchmarks.timing.cli`).

SciPy equivalents (global->sensor matrix ``R`` of this project is SciPy's active ``R.T``):
NED ``from_euler("ZYX", [yaw, pitch, roll])``, Android ``"ZYX"`` with ``[-yaw, -roll, -pitch]``,
Windows 8 ``"ZXY"`` with ``[yaw, pitch, roll]``; quaternions are scalar-last in SciPy. The
mapping is checked numerically before timing.

Every table is printed under the processor, NumPy's SIMD extensions and the libm in use
(:mod:`benchmarks.tools.environment`): NumPy's float64 ``arctan2`` and ``sin`` are vectorised only with
AVX-512.
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import math
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import sensorframes as sf

from ..tools import environment
from .targets import TARGET_N, evaluate, format_targets, target

SEQ = {"ned": "ZYX", "android": "ZYX", "win8": "ZXY"}
FRAMES = ("ned", "android", "win8")
DEFAULT_SIZES = (1_000, 100_000, 1_000_000)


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

CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}
clock = CLOCKS["wall"]
"""What the contenders are timed with (``--clock``): wall time, or this thread's CPU time, which leaves
out the time other processes hold the CPU (on a shared machine; the batch calls are single-threaded)."""


LONG_CALL = 1.0
"""Seconds from which a warm-up call counts as the first repeat: such a call has nothing left to
warm (its own first touch of memory dominates every repeat alike), and on a machine that other
work shares each extra call of it costs seconds (``--full``: N = 1e7, SciPy at 1e6)."""


def _warm_up(fn, min_time: float) -> tuple[int, float]:
    """(calls per repeat, seconds of the warm-up call)."""
    t0 = clock()
    fn()
    one = clock() - t0
    return (1 if one >= min_time else max(1, int(min_time / max(one, 1e-7)))), one


def side_by_side(fns: dict, repeats: int, min_time: float = 0.02) -> dict:
    """Seconds per call of each of ``fns`` (name -> callable), one after the other: the fastest repeat.

    Each callable runs once as a warm-up, then ``repeats`` times back to back (looped ``number``
    times in each repeat if one call is shorter than ``min_time``); a warm-up of ``LONG_CALL`` or
    more counts as the first repeat.
    """
    out = {}
    for k, fn in fns.items():
        number, one = _warm_up(fn, min_time)
        samples = [one] if one >= LONG_CALL else []
        while len(samples) < repeats:
            t0 = clock()
            for _ in range(number):
                fn()
            samples.append((clock() - t0) / number)
        out[k] = min(samples)
    return out


def best_time(fn, repeats: int, min_time: float = 0.02) -> float:
    """Seconds per call of ``fn``, the fastest of ``repeats`` repeats after one warm-up call."""
    return side_by_side({"fn": fn}, repeats, min_time)["fn"]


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


def orientations(n: int, rng) -> np.ndarray:
    """Uniformly random unit quaternions (n, 4), float64, q0 >= 0."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    return q


def sensors(R: np.ndarray, rng, dtype) -> tuple[np.ndarray, np.ndarray]:
    """NED accelerometer (g) and magnetometer (uT) readings at orientations ``R``: 50 uT at 60 degrees of dip."""
    b_ned = 50.0 * np.array([math.cos(math.radians(60)), 0.0, math.sin(math.radians(60))])
    accel = R @ sf.NED.accelerometer_flat
    accel += rng.normal(scale=0.01, size=accel.shape)
    mag = R @ b_ned
    mag += rng.normal(scale=0.5, size=mag.shape)
    return accel.astype(dtype, copy=False), mag.astype(dtype, copy=False)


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


def run_batch(sizes, dtypes, repeats: int, loop_cap: int, rng, with_memory: bool) -> list[dict]:
    rows = []
    for n in sizes:
        for dtype in dtypes:
            if n > TARGET_N and np.dtype(dtype) != np.float64:
                continue  # N = 1e7 once (float64), to show the growth stays linear
            memory = with_memory and np.dtype(dtype) == np.float64 and n == max(sizes)
            # N = 1e7 only shows that the time grows linearly: 2 rounds are enough there
            rows += Case(n, dtype, repeats if n <= TARGET_N else min(repeats, 2), loop_cap, rng, memory).run()
            gc.collect()
    return rows


class Case:
    """The operations at one size and dtype. Each builds its inputs, is timed and drops them again,
    so that the peak memory of the run stays a few copies of the largest input (N = 1e7: ~2 GB)."""

    def __init__(self, n: int, dtype, repeats: int, loop_cap: int, rng, memory: bool):
        self.n, self.dtype, self.repeats, self.loop_cap = n, dtype, repeats, loop_cap
        self.rng, self.memory = rng, memory
        # SciPy and the loops work in float64: timed on the float64 case, up to N = 1e6
        self.peers = n <= TARGET_N and np.dtype(dtype) == np.float64
        self.Rotation = _scipy() if self.peers else None
        self.rows: list[dict] = []

    def add(self, op, ours, peers=None, copy_of=(), note="", frame=""):
        """Time ``ours``, the peers (callables, or ``(loop(m), cap)`` per-sample loops) and the copy in turns."""
        n = self.n
        row = {"operation": op, "frame": frame, "N": n, "dtype": np.dtype(self.dtype).name, "note": note}
        fns, scale = {}, {}
        if ours is not None:
            fns["ours"] = ours
        for peer, fn in (peers or {}).items():
            if isinstance(fn, tuple):  # per-sample loop: timed on m samples, scaled to n
                m = min(n, fn[1])
                fns[peer] = (lambda loop=fn[0], m=m: loop(m))
                scale[peer] = n / m
                if m < n:
                    row["note"] = (row["note"] + f" {peer} loop timed on {m} samples, scaled").strip()
            elif fn is not None:
                fns[peer] = fn
            row[peer + "_s"] = None
        if copy_of:
            fns["copy"] = copy_fn(*copy_of)
        times = side_by_side(fns, self.repeats)
        row["ours_s"] = times.get("ours")
        row["copy_s"] = times.get("copy")
        for peer in peers or {}:
            if peer in times:
                row[peer + "_s"] = times[peer] * scale.get(peer, 1.0)
        if self.memory and ours is not None:
            row["peak_bytes"], row["peak_over_output"] = peak_memory_ratio(ours)
        self.rows.append(row)
        print(_format_row(row), flush=True)

    def scipy(self, fn):
        return fn if self.Rotation is not None else None

    def run(self) -> list[dict]:
        n, dtype, rot = self.n, self.dtype, self.Rotation
        q64 = orientations(n, self.rng)
        R64 = sf.matrix_from_quaternion(q64)
        R = R64.astype(dtype, copy=False)
        RT = np.ascontiguousarray(np.swapaxes(R64, -1, -2)) if rot else None
        for name in FRAMES:
            f, seq = sf.frame(name), SEQ[name]
            self.add("angles(R)", lambda f=f, R=R: f.angles(R), frame=name, copy_of=(R,),
                     peers={"scipy": self.scipy(lambda s=seq, RT=RT: rot.from_matrix(RT).as_euler(s, degrees=True))})
        for name in FRAMES:
            f, seq = sf.frame(name), SEQ[name]
            roll, pitch, yaw = (np.ascontiguousarray(v.astype(dtype)) for v in f.angles(R64)[:3])
            trip = scipy_triple(name, *(v.astype(np.float64) for v in (roll, pitch, yaw))) if rot else None
            self.add("matrix(roll, pitch, yaw)", lambda f=f, r=roll, p=pitch, y=yaw: f.matrix(r, p, y), frame=name,
                     copy_of=(roll, pitch, yaw),
                     peers={"scipy": self.scipy(lambda s=seq, t=trip: rot.from_euler(s, t, degrees=True).as_matrix())})
            del roll, pitch, yaw, trip
        q = q64.astype(dtype, copy=False)
        qs = np.ascontiguousarray(q64[:, [1, 2, 3, 0]]) if rot else None
        for name in FRAMES:
            f, seq = sf.frame(name), SEQ[name]
            self.add("angles_from_quaternion(q)", lambda f=f, q=q: f.angles_from_quaternion(q), frame=name,
                     copy_of=(q,),
                     peers={"scipy": self.scipy(lambda s=seq, qs=qs: rot.from_quat(qs).as_euler(s, degrees=True))})
        del q, qs, q64
        self.add("quaternion_from_matrix(R)", lambda R=R: sf.quaternion_from_matrix(R), copy_of=(R,),
                 peers={"scipy": self.scipy(lambda RT=RT: rot.from_matrix(RT).as_quat())})
        del RT
        accel, mag = sensors(R64, self.rng, dtype)
        del R, R64
        self.add("ecompass(accel, mag)", self._ecompass(accel, mag), frame="ned", copy_of=(accel, mag),
                 peers=self._ecompass_loops(accel, mag), note="" if _ecompass_fn("ned") else "ecompass not available")
        return self.rows

    def _ecompass(self, accel, mag):
        ours = _ecompass_fn("ned")
        return (lambda: ours(accel, mag)) if ours else None

    def _ecompass_loops(self, accel, mag) -> dict:
        if not self.peers:
            return {}
        avail, peers = available(), {"imufusion": None, "ahrs": None}
        m = min(self.n, self.loop_cap)
        a64, m64 = accel[:m].astype(np.float64), mag[:m].astype(np.float64)
        if avail["imufusion"]:
            import imufusion

            peers["imufusion"] = (lambda k, a=a64, g=m64: [imufusion.compass(a[i], g[i]) for i in range(k)],
                                  self.loop_cap)
        if avail["ahrs"]:
            from ahrs.common.orientation import ecompass as ahrs_ecompass

            peers["ahrs"] = (lambda k, a=a64, g=m64: [ahrs_ecompass(a[i], g[i], frame="NED") for i in range(k)],
                             max(1, self.loop_cap // 10))
        return peers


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
        fns = {"ours": lambda f=f: f.angles(R), "copy": copy_fn(R)}
        if Rotation:
            fns["scipy"] = lambda seq=seq: Rotation.from_matrix(RT).as_euler(seq, degrees=True)
        times = side_by_side(fns, repeats, min_time=0.05)
        row["ours_s"], row["copy_s"], row["scipy_s"] = times["ours"], times["copy"], times.get("scipy")
        rows.append(row)
        print(_format_row(row), flush=True)
    return rows


# ---------------------------------------------------------------------------------------------
# output


def _ms(s):
    return "-" if s is None else f"{s * 1e3:.3f}" if s < 0.01 else f"{s * 1e3:.1f}"


def _x(a, b):
    r = None if a is None or b is None or b == 0 else a / b
    return "-" if r is None else f"{r:.2f}"


HEAD = (f"{'operation':<28}{'frame':<8}{'N':>9} {'dtype':<8}{'ours ms':>10}{'scipy ms':>10}{'x':>8}"
        f"{'imuf ms':>10}{'x':>8}{'ahrs ms':>10}{'x':>8}{'copy ms':>9}{'/copy':>8}{'peak/out':>9}  note")


def _format_row(r) -> str:
    peak = r.get("peak_over_output")
    return (f"{r['operation']:<28}{r['frame']:<8}{r['N']:>9} {r['dtype']:<8}{_ms(r['ours_s']):>10}"
            f"{_ms(r.get('scipy_s')):>10}{_x(r.get('scipy_s'), r['ours_s']):>8}"
            f"{_ms(r.get('imufusion_s')):>10}{_x(r.get('imufusion_s'), r['ours_s']):>8}"
            f"{_ms(r.get('ahrs_s')):>10}{_x(r.get('ahrs_s'), r['ours_s']):>8}"
            f"{_ms(r.get('copy_s')):>9}{_x(r['ours_s'], r.get('copy_s')):>8}"
            f"{'-' if peak is None else f'{peak:.2f}':>9}  {r['note']}")


def _header(info: dict, title: str) -> None:
    """A table's title under the lines that say where its figures come from."""
    print("", *environment.describe(info), title, sep="\n", flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="N = 1e3 only, no command-line run (smoke test)")
    p.add_argument("--full", action="store_true", help="also N = 1e7 and the command line on 2e6-row files")
    p.add_argument("--sizes", type=lambda s: [int(float(x)) for x in s.split(",")], default=None,
                   help="comma-separated sizes, e.g. 1e3,1e5,1e6")
    p.add_argument("--dtypes", default="float64,float32")
    p.add_argument("--repeats", type=int, default=5,
                   help="repeats per measurement (the fastest is reported; >= 5 recommended)")
    p.add_argument("--loop-cap", type=int, default=100_000, help="samples timed for the imufusion loop (ahrs: a tenth)")
    p.add_argument("--cli", action="store_true", help="run the command-line benchmark")
    p.add_argument("--cli-rows", type=lambda s: int(float(s)), default=2_000_000)
    p.add_argument("--cli-args", default="", help="extra arguments for 'sensorframes orient'")
    p.add_argument("--json", type=Path, default=None, help="write the results as JSON to this path")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                   help="time with the wall clock (default) or this thread's CPU time (a shared machine)")
    args = p.parse_args(argv)
    global clock
    clock = CLOCKS[args.clock]

    sizes = args.sizes or ([1_000] if args.quick else list(DEFAULT_SIZES) + ([10_000_000] if args.full else []))
    dtypes = [np.dtype(d).type for d in args.dtypes.split(",")]
    rng = np.random.default_rng(args.seed)
    info = environment.machine()
    avail = available()
    t_start = time.perf_counter()
    Rotation = _scipy()
    mapping = check_scipy_mapping(Rotation, rng) if Rotation else {}
    _header(info, f"# timed with the {args.clock} clock; available: " + ", ".join(k for k, v in avail.items() if v)
            + "\n" + HEAD)
    sf.set_backend("numpy")  # this table times the NumPy kernels; the backends section times both
    rows = run_batch(sizes, dtypes, max(1, args.repeats), args.loop_cap, rng, with_memory=True)
    rows += run_single(max(1, args.repeats), rng)
    sf.set_backend(None)
    from . import backends

    backend_rows = backends.run(1_000 if args.quick else TARGET_N, dtypes, max(1, args.repeats), rng)
    from . import logs

    _header(environment.machine(), "# the real-log features (NED, float64)")
    log_rows = logs.run_logs(1_000 if args.quick else TARGET_N, max(1, args.repeats), rng)
    for r in log_rows:
        print(logs.format_row(r), flush=True)
    rows += log_rows
    if (args.cli or args.full) and not args.quick:
        if avail["cli"]:
            from .cli import run_cli

            _header(environment.machine(), "# the command line, one subprocess a run")
            rows += run_cli(args.cli_rows, max(1, min(args.repeats, 2)), rng, args.cli_args.split())
        else:
            print("# command line not available (sensorframes.cli missing)", flush=True)
    targets = evaluate(rows) + logs.evaluate(rows, target)
    info["loadavg_end"] = environment.machine()["loadavg"]
    _header({**info, "loadavg": info["loadavg_end"]}, format_targets(targets, quick=args.quick).lstrip("\n"))
    info["wall_s"] = time.perf_counter() - t_start
    print(f"# whole run: {info['wall_s']:.0f} s", flush=True)
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "clock": args.clock, "available": avail,
                                         "scipy_mapping_check": mapping, "rows": rows, "targets": targets,
                                         "backends": backend_rows,
                                         "argv": sys.argv[1:] if argv is None else list(argv)}, indent=1))
    return 0
