"""Benchmark rows of the real-log features: fusion, the low-pass filter, magnetometer calibration,
declination and log inspection, each beside its target.

Method as in :mod:`benchmarks.timing.suite`: the same inputs to this project and to the engine called
directly, one warm-up, then the fastest of ``repeats`` runs. Inputs are simulated here (a smooth
random motion with a 48 uT field at 65 degrees of dip), so the timings do not depend on a file.
"""

from __future__ import annotations

import importlib.util
import math
import warnings

import numpy as np

import sensorframes as sf

from .suite import best_time

G = 9.80665


def motion(n: int, rng, rate: float = 100.0) -> dict:
    """Readings of a smooth random motion in NED (gravity-positive, g, deg/s, uT)."""
    t = np.arange(n) / rate
    roll = 40 * np.sin(2 * np.pi * 0.11 * t) + rng.normal(0, 0.05, n)
    pitch = 30 * np.sin(2 * np.pi * 0.07 * t + 1)
    yaw = np.mod(20 * t, 360)
    R = sf.NED.matrix(roll, pitch, yaw)
    field = 48.0 * np.array([math.cos(math.radians(65)), 0.0, math.sin(math.radians(65))])
    accel = R @ np.array([0.0, 0.0, 1.0]) + rng.normal(0, 0.01, (n, 3))
    mag = R @ field + rng.normal(0, 0.3, (n, 3))
    # body rate from consecutive orientations: R_{k+1} = exp(-[w dt]x) R_k (global->sensor)
    dR = np.einsum("nij,nkj->nik", R[1:], R[:-1])
    w = np.stack([dR[:, 1, 2] - dR[:, 2, 1], dR[:, 2, 0] - dR[:, 0, 2], dR[:, 0, 1] - dR[:, 1, 0]], -1) * 0.5 * rate
    gyro = np.degrees(np.vstack([w, w[-1:]])) + rng.normal(0, 0.05, (n, 3))
    return {"gyro": gyro, "accel": accel, "mag": mag, "rate": rate, "t": t}


def _row(op: str, n: int, ours: float, peer: float | None = None, peer_name: str = "", note: str = "") -> dict:
    row = {"operation": op, "frame": "ned", "N": n, "dtype": "float64", "ours_s": ours, "note": note}
    if peer is not None:
        row["peer_s"], row["peer"] = peer, peer_name
    return row


def run_logs(n: int, repeats: int, rng) -> list[dict]:
    """The rows: ``fuse`` vs VQF directly, ``lpf_orientation``, calibration, declination, inspection."""
    rows = []
    m = motion(n, rng)
    if importlib.util.find_spec("vqf"):
        import vqf

        # VQF's own inputs: ENU-aligned sensor axes (x = E = y_ned, y = N = x_ned, z = U = -z_ned)
        relabel = lambda v: np.ascontiguousarray(np.stack([v[:, 1], v[:, 0], -v[:, 2]], -1))  # noqa: E731
        gyr, acc, mag = relabel(np.radians(m["gyro"])), relabel(-m["accel"] * G), relabel(m["mag"])
        direct = best_time(lambda: vqf.VQF(1 / m["rate"]).updateBatch(gyr, acc, mag), repeats)
        units = {"gyro_units": "deg/s", "accel_units": "g"}  # motion()'s units
        ours = best_time(lambda: sf.NED.fuse(m["gyro"], m["accel"], m["mag"], rate_hz=m["rate"], **units), repeats)
        rows.append(_row("fuse vqf", n, ours, direct, "vqf.VQF.updateBatch"))
        direct = best_time(lambda: vqf.offlineVQF(gyr, acc, mag, 1 / m["rate"]), repeats)
        ours = best_time(lambda: sf.NED.fuse(m["gyro"], m["accel"], m["mag"], rate_hz=m["rate"], **units,
                                                offline=True), repeats)
        rows.append(_row("fuse vqf offline", n, ours, direct, "vqf.offlineVQF"))
    R, _ = sf.NED.ecompass(m["accel"], m["mag"])
    q = sf.quaternion_from_matrix(R)
    k = min(n, 200_000)
    lpf = best_time(lambda: sf.lpf_orientation(q[:k], 0.2, 0.01), repeats)
    rows.append(_row("lpf_orientation one stream", k, lpf, note=f"{k / lpf:,.0f} samples/s"))
    u = rng.normal(size=(n, 3))  # every direction: a calibration needs the whole sphere
    u *= 48.0 / np.linalg.norm(u, axis=1, keepdims=True)
    soft = np.array([[1.1, 0.05, 0.0], [0.05, 0.95, 0.02], [0.0, 0.02, 1.0]])
    raw = u @ soft.T + np.array([6.0, -4.0, 9.0]) + rng.normal(0, 0.2, (n, 3))
    rows.append(_row("calibrate_magnetometer model 10", n,
                     best_time(lambda: sf.calibrate_magnetometer(raw, model=10), max(3, repeats // 2))))
    if importlib.util.find_spec("wmm"):
        lat, lon = rng.uniform(-60, 60, n), rng.uniform(-180, 180, n)
        with warnings.catch_warnings():  # a few points lie in WMM's caution zone: that is not the benchmark
            warnings.simplefilter("ignore", sf.geomag.GeomagWarning)
            rows.append(_row("declination WMM2025", n, best_time(lambda: sf.declination(lat, lon, 0.0, 2026.5),
                                                                      max(3, repeats // 2))))
    t = (1_700_000_000 * 10**9 + (m["t"] * 1e9).astype(np.int64)).astype(np.int64)
    rows.append(_row("inspect_arrays", n, best_time(
        lambda: sf.inspect_arrays(t, -m["accel"] * G, np.radians(m["gyro"]), m["mag"]), max(3, repeats // 2))))
    return rows


def _find(rows, op):
    return next((r for r in rows if r["operation"] == op), None)


def evaluate(rows, target) -> list[dict]:
    """The targets of the real-log issues (``target`` is :func:`benchmarks.timing.targets.target`)."""
    out = []
    for op in ("fuse vqf", "fuse vqf offline"):
        r = _find(rows, op)
        out.append(target(f"{op} <= 1.3x VQF called directly", r and r["ours_s"] / r["peer_s"], 1.3, False,
                          where=f"N={r['N']}" if r else "", n=r and r["N"]))
    r = _find(rows, "lpf_orientation one stream")
    out.append(target("lpf_orientation >= 200,000 samples/s on one stream", r and r["N"] / r["ours_s"], 200_000,
                      True, unit="samples/s", where=f"N={r['N']}" if r else "", n=r and r["N"], min_n=200_000))
    r = _find(rows, "calibrate_magnetometer model 10")
    out.append(target("calibrate_magnetometer of 1e6 samples < 2 s", r and r["ours_s"] * 1e6 / r["N"], 2.0, False,
                      unit="s", where=f"N={r['N']}, scaled to 1e6" if r else "", n=r and r["N"]))
    r = _find(rows, "inspect_arrays")
    out.append(target("inspect_arrays of 1e6 rows < 5 s", r and r["ours_s"] * 1e6 / r["N"], 5.0, False, unit="s",
                      where=f"N={r['N']}, scaled to 1e6" if r else "", n=r and r["N"]))
    for kind, thr in (("csv", 250_000), ("parquet", 500_000)):
        r = _find(rows, f"cli orient {kind} vqf")
        out.append(target(f"cli orient --method vqf from {kind.upper()} >= {thr:,} rows/s",
                          r and r["rows_per_s"], thr, True, unit="rows/s", where=f"N={r['N']}" if r else "",
                          n=r and r["N"]))
    return out


def format_row(r) -> str:
    peer = f"  {r['peer']} {r['peer_s'] * 1e3:.1f} ms, x{r['ours_s'] / r['peer_s']:.2f}" if "peer_s" in r else ""
    return f"{r['operation']:<36}{r['N']:>9} {r['ours_s'] * 1e3:>10.1f} ms{peer}  {r.get('note', '')}"
