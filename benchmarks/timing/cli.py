"""The command-line benchmark: ``sensorframes orient`` on generated x-io-layout files, in subprocesses.

Wall time and peak resident memory of whole runs (start-up, reading, orienting, writing), the
fastest of a few runs per method and format (the least disturbed by other work).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import sensorframes as sf

CSV_HEADER = (
    "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),"
    "Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),"
    "Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)"
)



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
                wall = min(r["wall_s"] for r in runs)
                rss = max(r["peak_rss_bytes"] for r in runs)
                op = f"cli orient {kind}" + ("" if method == "ecompass" else f" {method}")
                row = {"operation": op, "frame": "", "N": n, "dtype": "", "ours_s": wall,
                       "rows_per_s": n / wall, "peak_rss_bytes": rss, "file_bytes": path.stat().st_size,
                       "note": f"--method {method}, fastest of {repeats} subprocess runs, output {out.suffix[1:]}"}
                rows.append(row)
                print(format_row(row), flush=True)
    return rows


def format_row(r) -> str:
    return (f"{r['operation']:<28}{'':<8}{r['N']:>9} {'':<8}{r['ours_s'] * 1e3:>10.1f}  "
            f"{r['rows_per_s']:,.0f} rows/s, peak RSS {r['peak_rss_bytes'] / 1e6:.0f} MB  {r['note']}")
