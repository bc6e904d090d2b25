"""A simulated device for the magnetometer calibration's tests: known orientation, a gyroscope that
turns it through every direction, an accelerometer at rest (no linear acceleration) and a magnetometer,
optionally with a known hard- and soft-iron distortion. Written from the physics, not from the code
under test: a world-fixed vector ``v`` reads ``R v`` in the sensor (``R`` global->sensor, NED), and
a sensor turning at ``w`` (its own axes, rad/s) has ``R_(k+1) = exp(-[w_(k+1) dt]x) R_k``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

INCLINATION_DEG = 66.0
FIELD_UT = 50.0
HARD_IRON = np.array([12.0, -8.0, 5.0])  # uT
SOFT_IRON = np.array([[1.10, 0.04, -0.03],
                      [0.04, 0.93, 0.02],
                      [-0.03, 0.02, 1.00]])  # reading = SOFT_IRON @ field + HARD_IRON


def rodrigues(v: np.ndarray) -> np.ndarray:
    """The rotation matrix exp([v]x) of a rotation vector (rad)."""
    angle = np.linalg.norm(v)
    if angle == 0:
        return np.eye(3)
    k = v / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def simulate(seconds: float = 60.0, rate: float = 100.0, seed: int = 0) -> dict[str, np.ndarray]:
    """(time s, accel g acceleration-positive, gyro deg/s, undistorted mag uT, R) of a device turning smoothly."""
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    freqs = rng.uniform(0.05, 0.3, size=(3, 3))
    phases = rng.uniform(0, 2 * np.pi, size=(3, 3))
    w = np.radians(50.0) * np.stack([np.sin(2 * np.pi * freqs[i] * t[:, None] + phases[i]).sum(-1) / 1.5
                                     for i in range(3)], -1)
    inc = np.radians(INCLINATION_DEG)
    field = FIELD_UT * np.array([np.cos(inc), 0.0, np.sin(inc)])  # NED
    up = np.array([0.0, 0.0, -1.0])  # the specific force at rest points up (acceleration-positive)
    r = np.eye(3)
    rs = np.empty((n, 3, 3))
    for k in range(n):
        if k:
            r = rodrigues(-w[k] / rate) @ r
        rs[k] = r
    accel = rs @ up + 0.002 * rng.normal(size=(n, 3))
    mag = rs @ field + 0.2 * rng.normal(size=(n, 3))
    gyro = np.degrees(w) + 0.05 * rng.normal(size=(n, 3))
    return {"t": t, "accel": accel, "gyro": gyro, "mag": mag, "R": rs}


def distort(mag: np.ndarray) -> np.ndarray:
    """The readings of a magnetometer with :data:`HARD_IRON` and :data:`SOFT_IRON`."""
    return mag @ SOFT_IRON.T + HARD_IRON


def write_log(path: Path, sim: dict, mag: np.ndarray | None = None) -> Path:
    """The simulation as a plain CSV (``time``, ``ax..az`` g, ``gx..gz`` deg/s, ``mx..mz`` uT)."""
    mag = sim["mag"] if mag is None else mag
    cols = np.column_stack([sim["t"], sim["accel"], sim["gyro"], mag])
    header = "time,ax,ay,az,gx,gy,gz,mx,my,mz"
    np.savetxt(path, cols, delimiter=",", header=header, comments="", fmt="%.6f")
    return Path(path)


FLAGS = ["--axes", "NED", "--accel-sign", "acceleration", "--accel-units", "g", "--gyro-units", "deg/s",
         "--mag-units", "uT", "--mag-axes", "x,y,z", "--time-units", "s"]
"""The conventions of :func:`write_log`'s columns, stated (orient)."""
CAL_FLAGS = [f for k, f in enumerate(FLAGS) if "--accel-sign" not in FLAGS[k - (k % 2):k + 1]]
"""The same for calibrate (the accelerometer's sign does not matter to the dip's scatter)."""
