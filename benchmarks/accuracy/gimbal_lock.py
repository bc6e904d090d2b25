"""``python -m benchmarks.accuracy.gimbal_lock``: worst reconstruction error at and near gimbal lock, per frame.

For each frame, 1e6 orientations at gimbal lock (the middle rotation at ±90 degrees) or within
1e-9 degrees of it, with random free angles, are turned into matrices, into angles and back. The
error is the largest element of ``|frame.matrix(*frame.angles(R)[:3]) - R|``; the same is done
through SciPy's ``as_euler``/``from_euler`` with the equivalent sequence, and for float32 input.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

import sensorframes as sf
from sensorframes.conventions.scipy import euler_sequence


def near_lock(frame: sf.Frame, n: int, rng: np.random.Generator) -> np.ndarray:
    lock = rng.choice([-90.0, 90.0], n) + rng.choice([0.0, 1.0], n) * rng.uniform(-1e-9, 1e-9, n)
    free, yaw = rng.uniform(-180, 180, n), rng.uniform(0, 360, n)
    roll, pitch = (free, lock) if frame.outer == "roll" else (lock, free)
    return frame.matrix(roll, pitch, yaw)


def scipy_round_trip(frame: sf.Frame, R: np.ndarray) -> float:
    from scipy.spatial.transform import Rotation

    seq = euler_sequence(frame)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SciPy warns that gimbal lock was detected
        e = Rotation.from_matrix(np.swapaxes(R, -1, -2)).as_euler(seq, degrees=True)
    back = np.swapaxes(Rotation.from_euler(seq, e, degrees=True).as_matrix(), -1, -2)
    return float(np.abs(back - R).max())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=float, default=1e6, help="orientations per frame (default 1e6)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"{'frame':8s} {'float64':>10s} {'float32':>10s} {'SciPy f64':>10s}   (max |R' - R|, N = {int(args.n):,})")
    for frame in (sf.NED, sf.ANDROID, sf.WIN8):
        R = near_lock(frame, int(args.n), rng)
        ours = float(np.abs(frame.matrix(*frame.angles(R)[:3]) - R).max())
        R32 = R.astype(np.float32)
        ours32 = float(np.abs(frame.matrix(*frame.angles(R32)[:3]).astype(np.float64) - R32).max())
        print(f"{frame.name:8s} {ours:10.2e} {ours32:10.2e} {scipy_round_trip(frame, R):10.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
