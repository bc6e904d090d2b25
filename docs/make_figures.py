"""Draws the README's figures of the x-io recording and prints every number the README quotes from them.

    python docs/make_figures.py [RECORDING.csv [FIGURES_DIR]]

RECORDING.csv: the x-io recording (the README's numbers are those of the full 13,514-row file, published
with x-io Fusion); without it, the committed excerpt (tests/data/xio_sensor_data_excerpt.csv, every 20th
row), so a plain clone runs it. FIGURES_DIR: where the two PNGs go (default docs/figures).

It runs what a user runs: ``sensorframes orient`` with each method and ``sensorframes calibrate``
in-process, then draws with matplotlib (``pip install ".[cli]"``):

- ``xio_ecompass_vs_vqf.png``: compass heading and tilt of the per-sample eCompass and of VQF (online and
  offline); printed: the differences overall, in the fast spin at 65-72 s and in the magnetic disturbance
  at 100-116 s, and the median heading step.
- ``xio_mag_calibration.png``: |m| as logged and, when ``calibrate`` keeps a model, calibrated; when it
  refuses (as on the full recording), the refused fit drawn as refused, with the evidence that refused it.

The recording does not say where it was made; the field model's evidence uses x-io's home, Bristol
(51.45, -2.59, as the README's ``inspect`` example), on 2026-03-01, and says so.
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
from matplotlib.figure import Figure

import sensorframes as sf
from sensorframes import cli

ROOT = Path(__file__).resolve().parents[1]
EXCERPT = ROOT / "tests" / "data" / "xio_sensor_data_excerpt.csv"
PLACE, DATE = (51.45, -2.59), "2026-03-01"  # assumed (printed): the recording does not say
SPIN, DISTURBANCE = (65.0, 72.0), (100.0, 116.0)  # s: the windows the README describes
METHODS = ("ecompass", "vqf", "vqf-offline")


def table(path: Path) -> dict:
    t = pacsv.read_csv(str(path))
    return {n: t.column(n).to_numpy() for n in t.column_names}


def wrapped_diff(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def circular_median(deg: np.ndarray) -> float:
    """The median of headings (deg) taken on the turn centred on their circular mean, in [0, 360)."""
    centre = np.degrees(np.arctan2(np.sin(np.radians(deg)).mean(), np.cos(np.radians(deg)).mean()))
    return float((centre + np.median(wrapped_diff(deg, centre))) % 360.0)


def orient_runs(src: Path, tmp: Path) -> dict:
    runs = {}
    for method in METHODS:
        out = tmp / f"{method}.csv"
        code = cli.main(["orient", str(src), "-o", str(out), "-q", "--method", method])
        if code != 0:
            raise SystemExit(f"sensorframes orient --method {method} exited {code} on {src}")
        runs[method] = table(out)
    return runs


def print_fusion_numbers(runs: dict, t: np.ndarray) -> None:
    e = runs["ecompass"]
    for method in ("vqf", "vqf-offline"):
        dh = wrapped_diff(runs[method]["compass"], e["compass"])
        dt = runs[method]["tilt"] - e["tilt"]
        print(f"{method} - ecompass: heading RMS {np.sqrt(np.mean(dh ** 2)):.1f} deg (max {np.abs(dh).max():.1f}), "
              f"tilt RMS {np.sqrt(np.mean(dt ** 2)):.1f} deg (max {np.abs(dt).max():.1f})")
    for method, r in runs.items():
        step = np.abs(wrapped_diff(r["compass"][1:], r["compass"][:-1]))
        print(f"{method}: median heading step {np.median(step):.3f} deg/sample, "
              f"99th percentile {np.percentile(step, 99):.2f}")
    spin = (t >= SPIN[0]) & (t <= SPIN[1])
    if spin.any():
        print(f"spin at {SPIN[0]:g}-{SPIN[1]:g} s: max tilt ecompass {e['tilt'][spin].max():.1f} deg, "
              + ", ".join(f"{m} {runs[m]['tilt'][spin].max():.1f}" for m in ("vqf", "vqf-offline")))


def print_disturbance(src: Path, runs: dict, t: np.ndarray) -> None:
    """The field's turn in the disturbance window against the gyroscope's, and the headings there."""
    rec = sf.read_log(src)
    w = (t >= DISTURBANCE[0]) & (t <= DISTURBANCE[1])
    if w.sum() < 2:
        return
    u = rec.mag[w] / np.linalg.norm(rec.mag[w], axis=1, keepdims=True)
    field_turn = np.degrees(np.arccos(np.clip((u @ u.T).min(), -1.0, 1.0)))  # the widest angle between two
    gyro_deg = np.linalg.norm(rec.gyro[w][:-1].T @ np.diff(t[w]))  # deg/s x s, the x-io gyroscope's unit
    print(f"disturbance at {DISTURBANCE[0]:g}-{DISTURBANCE[1]:g} s: the measured field turns by up to "
          f"{field_turn:.1f} deg while the gyroscope integrates to {gyro_deg:.1f} deg; median heading ecompass "
          f"{circular_median(runs['ecompass']['compass'][w]):.0f} deg, vqf "
          f"{circular_median(runs['vqf']['compass'][w]):.1f} (range "
          f"{np.ptp(runs['vqf']['compass'][w]):.1f})")


def draw_fusion(runs: dict, t: np.ndarray, src: Path, out_dir: Path) -> Path:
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
    path = out_dir / "xio_ecompass_vs_vqf.png"
    fig.savefig(path, dpi=80)
    return path


def calibration(src: Path, tmp: Path):
    """(exit code of ``sensorframes calibrate``, the calibration it keeps or the fit it refuses or None,
    whether it was kept); the command's own message goes to stderr as a user sees it."""
    place = ["--location", f"{PLACE[0]},{PLACE[1]}", "--date", DATE]
    with contextlib.redirect_stderr(io.StringIO()) as said:
        code = cli.main(["calibrate", str(src), "-o", str(tmp / "cal.json"), "-q", *place])
    rec = sf.read_log(src, location=PLACE, date=DATE)
    try:
        return code, said.getvalue().strip(), rec.calibrate_magnetometer(), True
    except sf.CalibrationRefused as refused:  # the same rule as the command: the last fit it refused
        fitted = [r for r in refused.refusals if r.calibration is not None]
        return code, said.getvalue().strip(), (fitted[-1].calibration if fitted else None), False


def draw_calibration(src: Path, t: np.ndarray, tmp: Path, out_dir: Path) -> Path:
    code, said, cal, kept = calibration(src, tmp)
    raw = sf.read_log(src).mag
    before = np.linalg.norm(raw, axis=1)
    print(f"sensorframes calibrate (--location {PLACE[0]},{PLACE[1]} --date {DATE}, assumed): exit {code}"
          + (f": {said}" if said else ""))
    print(f"  kept model {cal.model}:" if kept else
          (f"  the {cal.model}-parameter fit it refused:" if cal is not None else "  no model determined"))
    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(t, before, color="0.55", lw=0.8, label="|m| as logged")
    if cal is not None:
        after = np.linalg.norm(cal.apply(raw), axis=1)
        print(f"  offset {np.round(cal.offset, 2).tolist()} uT, field {cal.field:.2f} uT, covers {cal.coverage:.0%} "
              f"of the directions, |m| std/mean {before.std() / before.mean():.3f} -> {after.std() / after.mean():.3f}")
        for f in cal.evidence.figures if cal.evidence is not None else ():
            if np.isfinite(f.raw):
                print(f"  {f.kind.value}: {f.raw:.4g} -> {f.calibrated:.4g}")
        label = f"|m| calibrated (model {cal.model}, kept)" if kept else \
            f"|m| with the model-{cal.model} fit calibrate REFUSES (its evidence gets worse)"
        ax.plot(t, after, color="tab:green" if kept else "tab:red", lw=0.9, ls="-" if kept else "--", label=label)
    ax.axvspan(*DISTURBANCE, color="0.9", zorder=0, label=f"disturbance {DISTURBANCE[0]:g}-{DISTURBANCE[1]:g} s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|m| (uT)")
    ax.legend(loc="upper right", fontsize=8)
    verdict = "kept" if kept else ("refused: exit 1" if code else f"exit {code}")
    fig.suptitle(f"x-io recording ({src.name}): |m| and `sensorframes calibrate` ({verdict})", fontsize=11)
    path = out_dir / "xio_mag_calibration.png"
    fig.savefig(path, dpi=80)
    return path


def main(argv: list[str]) -> int:
    if len(argv) > 2:
        print(__doc__, file=sys.stderr)
        return 2
    src = Path(argv[0]) if argv else EXCERPT
    out_dir = Path(argv[1]) if len(argv) > 1 else ROOT / "docs" / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        runs = orient_runs(src, Path(tmp))
        t = runs["ecompass"]["Time (s)"]
        rate = 1.0 / np.median(np.diff(t))
        print(f"input: {src.name}, {len(t):,} rows at {rate:.1f} Hz")
        print_fusion_numbers(runs, t)
        print_disturbance(src, runs, t)
        cal_fig = draw_calibration(src, t, Path(tmp), out_dir)
    print(f"written: {draw_fusion(runs, t, src, out_dir)}, {cal_fig}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
