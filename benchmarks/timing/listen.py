"""Throughput of ``listen`` against the file path: rows per second, the same data both ways.

``python -m benchmarks.timing.listen [--seconds S] [--rate HZ]`` makes a synthetic Sensor Logger
recording (a phone turning slowly about its vertical, TotalAcceleration, Gyroscope and Magnetometer
at ``--rate``), writes it as an export folder and as the app's push messages (one per second of
data, every sensor interleaved), then times

- the file path: ``sensorframes orient FOLDER -o out.csv`` (VQF), in this process;
- the live path: ``sensorframes listen sensor-logger://127.0.0.1:0 -o out.csv`` in a process of its
  own, the messages posted from this one as fast as it answers, from the first post to its exit.

The live figure includes the HTTP server, the JSON parsing and the sender sharing the machine; both
write CSV. Nothing here is asserted: the figures are printed.
"""

from __future__ import annotations

import argparse
import csv
import http.client
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

T0 = 1_700_000_000_000_000_000


def recording(seconds: float, rate: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per-sensor (epoch ns stamps, (n, 3) values): flat, screen up, turning at 10 deg/s about z."""
    n = int(seconds * rate)
    rng = np.random.default_rng(1)
    t = T0 + np.round(np.arange(n) * 1e9 / rate).astype(np.int64)
    yaw = np.radians(10.0) * np.arange(n) / rate
    acc = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, 9.81)]) + rng.normal(0, 0.02, (n, 3))
    gyro = np.column_stack([np.zeros(n), np.zeros(n), np.full(n, np.radians(10.0))]) + rng.normal(0, 0.002, (n, 3))
    # the horizontal field turns against the device's turn; dip 66 deg, 48 uT
    h, z = 48 * np.cos(np.radians(66)), -48 * np.sin(np.radians(66))
    mag = np.column_stack([h * np.sin(yaw), h * np.cos(yaw), np.full(n, z)]) + rng.normal(0, 0.3, (n, 3))
    return {"totalacceleration": (t, acc), "gyroscope": (t + 1_000_000, gyro), "magnetometer": (t + 2_000_000, mag)}


FILES = {"totalacceleration": "TotalAcceleration.csv", "gyroscope": "Gyroscope.csv", "magnetometer": "Magnetometer.csv"}


def write_export(rec, folder: Path) -> None:
    (folder / "Metadata.csv").write_text("platform,standardisation\nandroid,true\n")  # the push's convention
    for sensor, (t, v) in rec.items():
        with open(folder / FILES[sensor], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time", "seconds_elapsed", "x", "y", "z"])
            for k in range(len(t)):
                w.writerow([int(t[k]), (t[k] - T0) / 1e9, *(repr(float(x)) for x in v[k])])


def push_messages(rec, rate: float) -> list[bytes]:
    per = int(rate)  # one second of every sensor per message (the app's default batch period)
    n = len(next(iter(rec.values()))[0])
    out = []
    for m, i in enumerate(range(0, n, per)):
        payload = [{"name": s, "time": int(t[k]), "values": dict(zip("xyz", map(float, v[k])))}
                   for k in range(i, min(i + per, n)) for s, (t, v) in rec.items()]
        out.append(json.dumps({"messageId": m, "sessionId": "bench", "deviceId": "bench", "payload": payload}).encode())
    return out


def time_file(folder: Path, out: Path) -> float:
    from sensorframes.cli import main

    started = time.perf_counter()
    assert main(["orient", str(folder), "-o", str(out), "--overwrite", "-q"]) == 0
    return time.perf_counter() - started


def time_live(msgs: list[bytes], out: Path, rows: int) -> float:
    """Seconds from the first post until ``rows`` lines of ``out`` are written."""
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "listen", "sensor-logger://127.0.0.1:0",
                             "-o", str(out), "--overwrite", "--duration", "600", "-q"], stderr=subprocess.PIPE,
                            text=True)
    try:
        port = int(re.search(r"127\.0\.0\.1:(\d+)", proc.stderr.readline()).group(1))
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        started = time.perf_counter()
        for body in msgs:
            conn.request("POST", "/", body=body, headers={"Content-Type": "application/json"})
            conn.getresponse().read()
        conn.close()
        deadline = time.monotonic() + 600  # bounded: until the rows are written, at most 10 minutes
        while time.monotonic() < deadline:
            if out.exists() and out.read_bytes().count(b"\n") >= rows:
                break
            time.sleep(0.01)
        elapsed = time.perf_counter() - started
        proc.send_signal(2)
        proc.communicate(timeout=60)
        return elapsed
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.timing.listen", description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=600.0, help="length of the recording (s of data)")
    ap.add_argument("--rate", type=float, default=100.0, help="sample rate (Hz)")
    args = ap.parse_args(argv)
    rec = recording(args.seconds, args.rate)
    n = len(rec["totalacceleration"][0])
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "export"
        folder.mkdir()
        write_export(rec, folder)
        msgs = push_messages(rec, args.rate)
        file_s = time_file(folder, Path(tmp) / "file.csv")
        # the header and every row but the last, which waits for the other streams to pass it
        live_s = time_live(msgs, Path(tmp) / "live.csv", n)
    print(f"{n:,} rows at {args.rate:g} Hz ({args.seconds:g} s of data), {len(msgs)} push messages")
    print(f"file path  (orient FOLDER):        {file_s:7.2f} s  {n / file_s:12,.0f} rows/s")
    print(f"live path  (listen, HTTP on loopback): {live_s:7.2f} s  {n / live_s:12,.0f} rows/s "
          f"({live_s / file_s:.1f}x the file path's time; {args.seconds / live_s:,.0f}x real time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
