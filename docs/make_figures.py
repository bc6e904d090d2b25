"""Draws the README's figures of the x-io recording: eCompass vs VQF heading and tilt, and |m| before and
after magnetometer calibration; prints the numbers the README quotes.

    python docs/make_figures.py [RECORDING.csv]

Default input: the full x-io recording beside the repository (``../shared/data/xio_sensor_data.csv``)
when present, else the committed excerpt (every 20th row). Runs ``sensorframes orient`` and
``sensorframes calibrate`` in-process, then draws with matplotlib (``pip install ".[cli]"``).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
from matplotlib.figure import Figure

from sensorframes import cli

ROOT = Path(__file__).resolve().parents[1]
FULL = ROOT.parent / "shared" / "data" / "xio_sensor_data.csv"
EXCERPT = ROOT / "tests" / "data" / "xio_sensor_data_excerpt.csv"
MAG = [f"Magnetometer {a} (uT)" for a in "XYZ"]


def table(path: Path) -> dict:
    t = pacsv.read_csv(str(path))
    return {n: t.column(n).to_numpy() for n in t.column_names}


def wrapped_diff(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def main(argv: list[str]) -> int:
    src = Path(argv[0]) if argv else (FULL if FULL.exists() else EXCERPT)
    out_dir = ROOT / "docs" / "figures"
    with tempfile.TemporaryDirectory() as tmp:
        runs = {}
        for method in ("ecompass", "vqf", "vqf-offline"):
            out = Path(tmp) / f"{method}.csv"
            assert cli.main(["orient", str(src), "-o", str(out), "-q", "--method", method]) == 0
            runs[method] = table(out)
        cal_path = Path(tmp) / "cal.json"
        assert cli.main(["calibrate", str(src), "-o", str(cal_path), "-q"]) == 0
        cal = json.loads(cal_path.read_text())
    t = runs["ecompass"]["Time (s)"]
    print(f"input: {src.name}, {len(t)} rows")
    for method in ("vqf", "vqf-offline"):
        dh = wrapped_diff(runs[method]["compass"], runs["ecompass"]["compass"])
        dt = runs[method]["tilt"] - runs["ecompass"]["tilt"]
        print(f"{method} - ecompass: heading RMS {np.sqrt(np.mean(dh ** 2)):.1f} deg (max {np.abs(dh).max():.1f}), "
              f"tilt RMS {np.sqrt(np.mean(dt ** 2)):.1f} deg (max {np.abs(dt).max():.1f})")
    for method, r in runs.items():
        step = np.abs(wrapped_diff(r["compass"][1:], r["compass"][:-1]))
        print(f"{method}: median heading step {np.median(step):.3f} deg/sample, "
              f"99th percentile {np.percentile(step, 99):.2f}")
    fig = Figure(figsize=(9.0, 5.6), layout="constrained")
    ax_h, ax_t = fig.subplots(2, 1, sharex=True)
    for method, style in (("ecompass", dict(color="0.55", lw=0.8)), ("vqf", dict(color="tab:blue", lw=1.0)),
                          ("vqf-offline", dict(color="tab:orange", lw=1.0, ls="--"))):
        ax_h.plot(t, runs[method]["compass"], ".", ms=1.2 if method == "ecompass" else 0.8, label=method,
                  color=style["color"])
        ax_t.plot(t, runs[method]["tilt"], label=method, **style)
    ax_h.set_ylabel("compass heading (deg, magnetic)")
    ax_h.set_ylim(-5, 365)
    ax_t.set_ylabel("tilt (deg)")
    ax_t.set_xlabel("time (s)")
    ax_h.legend(loc="upper right", fontsize=8, markerscale=8)
    fig.suptitle(f"x-io recording ({src.name}): per-sample eCompass vs VQF gyro-aided fusion, NED", fontsize=11)
    fig.savefig(out_dir / "xio_ecompass_vs_vqf.png", dpi=80)

    raw = np.stack([table(src)[n] for n in MAG], -1)
    fixed = (raw - np.array(cal["offset"])) @ np.array(cal["soft_iron"]).T
    before, after = np.linalg.norm(raw, axis=1), np.linalg.norm(fixed, axis=1)
    print(f"calibration model {cal['model']}: offset {np.round(cal['offset'], 2).tolist()} uT, field "
          f"{cal['field']:.2f} uT, fit error {cal['fit_error']:.2f}%, |m| std/mean {before.std() / before.mean():.3f} "
          f"-> {after.std() / after.mean():.3f}, |m| range {before.min():.1f}-{before.max():.1f} -> "
          f"{after.min():.1f}-{after.max():.1f} uT")
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(t, before, color="0.55", lw=0.8, label="|m| raw")
    ax.plot(t, after, color="tab:green", lw=0.9, label=f"|m| calibrated (model {cal['model']})")
    ax.axhline(cal["field"], color="tab:green", ls=":", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|m| (uT)")
    ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("x-io recording: magnetometer magnitude before and after `sensorframes calibrate`", fontsize=11)
    fig.savefig(out_dir / "xio_mag_calibration.png", dpi=80)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
