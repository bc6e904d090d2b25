"""``python -m benchmarks.accuracy.sparse_gyro``: how sparse a gyroscope VQF can still integrate.

A walking-like motion (sway at 1.8 and 0.9 Hz of amplitude ``A`` rad/s, a slow turn) is integrated
exactly at 1 kHz (SciPy ``Rotation``); the gyroscope and the accelerometer (gravity only, so the tilt
error is the integration's) are sampled from it at 2 to 100 Hz and fused by VQF (6D). For each rate
the table gives the rotation per sample (``|omega| / rate``: median and 90th percentile, what
:func:`sensorframes.orient.sampling.gyro_sampling` measures) beside the tilt error against the
truth after the first 10 s (median and 95th percentile). It sets
:data:`sensorframes.orient.sampling.MAX_ROTATION_PER_SAMPLE_DEG`. Needs SciPy and VQF.
"""

from __future__ import annotations

import argparse

import numpy as np

FINE_HZ = 1000.0
RATES = (100, 50, 20, 10, 5, 2)


def motion(t: np.ndarray, amplitude: float) -> np.ndarray:
    """Angular rate (rad/s, body axes) of the simulated walk."""
    return np.stack([amplitude * np.sin(2 * np.pi * 1.8 * t), 0.6 * amplitude * np.sin(2 * np.pi * 0.9 * t + 1.0),
                     0.3 * np.sin(2 * np.pi * 0.05 * t)], axis=-1)


def study(amplitude: float, seconds: float) -> list[tuple[int, float, float, float, float]]:
    from scipy.spatial.transform import Rotation
    from vqf import VQF

    from sensorframes.orient.sampling import gyro_sampling

    t = np.arange(0.0, seconds, 1.0 / FINE_HZ)
    w = motion(t, amplitude)
    steps = Rotation.from_rotvec(w[:-1] / FINE_HZ)
    body_to_world = [Rotation.identity()]
    for step in steps:
        body_to_world.append(body_to_world[-1] * step)
    truth = Rotation.concatenate(body_to_world)
    accel = truth.inv().apply([0.0, 0.0, 9.81])
    rows = []
    for rate in RATES:
        idx = np.arange(0, len(t), int(FINE_HZ // rate))
        gyro, acc = np.ascontiguousarray(w[idx]), np.ascontiguousarray(accel[idx])
        quat = VQF(1.0 / rate).updateBatch(gyro, acc)["quat6D"]  # w, x, y, z; sensor -> earth
        est = Rotation.from_quat(quat[:, [1, 2, 3, 0]])
        up_true, up_est = truth[idx].inv().apply([0, 0, 1]), est.inv().apply([0, 0, 1])
        tilt = np.degrees(np.arccos(np.clip(np.sum(up_true * up_est, axis=1), -1.0, 1.0)))[idx >= 10 * FINE_HZ]
        s = gyro_sampling(gyro, "rad/s", float(rate))
        rows.append((rate, s.rotation_median_deg, s.rotation_p90_deg, float(np.median(tilt)),
                     float(np.percentile(tilt, 95))))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="length of the simulated walk (s)")
    args = parser.parse_args(argv)
    for amplitude in (1.0, 3.0):
        print(f"sway amplitude {amplitude:g} rad/s")
        print("  rate Hz | rotation/sample median, p90 (deg) | tilt error median, p95 (deg)")
        for rate, med, p90, tilt_med, tilt_p95 in study(amplitude, args.seconds):
            print(f"  {rate:7d} | {med:8.1f} {p90:8.1f}                  | {tilt_med:8.2f} {tilt_p95:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
