"""``python -m benchmarks.accuracy.mag_calibration_broad DATA_MAT [TRIAL ...]``: does ``orient --mag-cal auto`` ever
make the orientation worse? Measured on the BROAD benchmark (Laidig et al., Data 6(7), 2021; CC-BY 4.0:
IMU recordings with optical ground truth, ``imu_acc`` m/s^2, ``imu_gyr`` rad/s, ``imu_mag`` uT,
``opt_quat`` sensor-to-ENU, ``movement`` the rows its error is taken over).

``DATA_MAT`` is a folder of the benchmark's ``.mat`` files (or a bare git directory of the benchmark
whose ``HEAD:data_mat/`` holds them). For each trial the log is written as a CSV (time, accelerometer,
gyroscope, magnetometer; sensor axes ENU at identity) and oriented by the command line in-process,
``--method vqf`` (online) and ``vqf-offline``, three ways: the raw magnetometer, ``--mag-cal auto``, and
``--mag-cal auto`` on the magnetometer with a known distortion added (:data:`HARD_IRON` uT,
:data:`SOFT_IRON`), next to the distorted magnetometer raw. The error of a row is the angle of the
rotation between the estimate and the optical reference (the benchmark's total error, written here
from its definition), RMS over the movement rows, in degrees. Printed: one row per trial and method,
the exit codes, and whether auto kept a calibration (and which model). Cost: about 30 s a trial
(2 cores of an AMD EPYC, shared with other work); ``--location LAT,LON`` adds the field model's evidence.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from sensorframes.cli.main import main
from sensorframes.quaternion import matrix_from_quaternion

from ..tools.environment import machine

HARD_IRON = np.array([15.0, -10.0, 8.0])  # uT
SOFT_IRON = np.array([[1.12, 0.05, -0.03], [0.05, 0.92, 0.04], [-0.03, 0.04, 1.02]])  # reading = S field + V
FLAGS = ["--axes", "ENU", "--accel-sign", "acceleration", "--accel-units", "m/s^2", "--gyro-units", "rad/s",
         "--mag-units", "uT", "--mag-axes", "x,y,z", "--time-units", "s"]
# device axes ENU at identity, read in the NED frame: s' = M s and v_ned = M v_enu
M = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def read_bytes(source: Path, name: str) -> bytes | None:
    """A file of the benchmark's ``data_mat/`` (a folder, or a bare git directory's ``HEAD``); None if absent."""
    path = source / name
    if path.exists():
        return path.read_bytes()
    shown = subprocess.run(["git", "-C", str(source), "show", f"HEAD:data_mat/{name}"], capture_output=True)
    return shown.stdout if shown.returncode == 0 else None


def trials(source: Path) -> list[str]:
    """Every trial ``trials.json`` names whose ``.mat`` file is present (a snapshot may lack the largest)."""
    import json

    listed = json.loads(read_bytes(source, "trials.json") or b'{"trials": {}}')["trials"]
    present = [t for t in sorted(listed) if (source / f"{t}.mat").exists() or subprocess.run(
        ["git", "-C", str(source), "cat-file", "-e", f"HEAD:data_mat/{t}.mat"], capture_output=True).returncode == 0]
    absent = sorted(set(listed) - set(present))
    if absent:
        print(f"absent from {source.name}: {', '.join(absent)}", file=sys.stderr)
    return present


def load(source: Path, trial: str) -> dict:
    import scipy.io as spio

    blob = read_bytes(source, f"{trial}.mat")
    if blob is None:
        raise SystemExit(f"{trial}.mat is not in {source}")
    return spio.loadmat(io.BytesIO(blob), squeeze_me=True)


def write_csv(path: Path, d: dict, mag: np.ndarray) -> None:
    t = np.arange(len(d["imu_acc"])) / float(d["sampling_rate"])
    cols = np.column_stack([t, d["imu_acc"], d["imu_gyr"], mag])
    np.savetxt(path, cols, delimiter=",", header="time,ax,ay,az,gx,gy,gz,mx,my,mz", comments="", fmt="%.9g")


def orient(log: Path, out: Path, method: str, auto: bool, extra: tuple = ()) -> tuple[int, str]:
    err = io.StringIO()
    args = ["orient", str(log), "-o", str(out), "--overwrite", "--method", method, *FLAGS, *extra]
    with contextlib.redirect_stderr(err):
        code = main(args + (["--mag-cal", "auto"] if auto else []))
    return code, err.getvalue()


def error_deg(out: Path, d: dict) -> float:
    """RMS over the movement rows of the angle between the estimated and the optical orientation."""
    import pyarrow.csv as pacsv

    t = pacsv.read_csv(str(out))
    q = np.column_stack([t.column(c).to_numpy() for c in ("q0", "q1", "q2", "q3")])
    r_ned = matrix_from_quaternion(q)  # global (NED) -> sensor (NED-style axes)
    c_imu = M.T @ np.swapaxes(r_ned, -1, -2) @ M  # sensor (device axes) -> ENU
    o = d["opt_quat"] / np.linalg.norm(d["opt_quat"], axis=1, keepdims=True)
    w, x, y, z = o.T  # sensor -> ENU, v_enu = o v o*
    c_opt = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                      np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                      np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    rel = c_imu @ np.swapaxes(c_opt, -1, -2)
    cos = np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1) / 2, -1, 1)
    keep = np.asarray(d["movement"]).astype(bool) & np.isfinite(cos)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(cos[keep]) ** 2))))


def outcome(text: str) -> str:
    if "kept no calibration" in text:
        return "raw"
    for model in (10, 7, 4):
        if f"model {model} kept on the evidence" in text:
            return f"model {model}"
    return "?"


def trial_rows(source: Path, trial: str, work: Path, extra: tuple = ()) -> list[tuple]:
    d = load(source, trial)
    good, bad = work / "good.csv", work / "bad.csv"
    write_csv(good, d, d["imu_mag"])
    write_csv(bad, d, d["imu_mag"] @ SOFT_IRON.T + HARD_IRON)
    rows = []
    for method in ("vqf", "vqf-offline"):
        figures, codes, kept = [], [], []
        for log, auto in ((good, False), (good, True), (bad, False), (bad, True)):
            out = work / "out.csv"
            code, text = orient(log, out, method, auto, extra)
            codes.append(code)
            figures.append(error_deg(out, d) if code == 0 else float("nan"))
            if auto:
                kept.append(outcome(text))
        rows.append((trial, method, *figures, codes, kept))
    return rows


def main_(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("data", type=Path, help="folder of BROAD .mat files, or a bare git directory of the benchmark")
    p.add_argument("trials", nargs="*", help="trial names (default: every trial whose file is present)")
    p.add_argument("--location", metavar="LAT,LON", help="where the recordings were made, for the field model's "
                   "evidence (orient --location; the date is then today's)")
    a = p.parse_args(argv)
    extra = ("--location", a.location) if a.location else ()
    print("; ".join(f"{k}: {v}" for k, v in machine().items() if k in ("cpu", "nproc", "python", "numpy")))
    print(f"{'trial':44} {'method':11} {'raw':>6} {'auto':>6} {'d.raw':>6} {'d.auto':>6}  exit  "
          "auto kept (good, distorted)")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for trial in a.trials or trials(a.data):
            for trial_, method, raw, auto, draw, dauto, codes, kept in trial_rows(a.data, trial, Path(tmp), extra):
                worst = max(worst, auto - raw)
                print(f"{trial_:44} {method:11} {raw:6.2f} {auto:6.2f} {draw:6.2f} {dauto:6.2f}  "
                      f"{','.join(map(str, codes))}  {kept[0]}, {kept[1]}", flush=True)
    print(f"largest auto - raw (undistorted): {worst:+.3f} deg")


if __name__ == "__main__":
    main_()
