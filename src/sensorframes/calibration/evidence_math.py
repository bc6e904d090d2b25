"""The arithmetic behind :mod:`sensorframes.calibration.evidence` (NumPy only): rest rows, dips, robust
statistics, and the field's direction in the gyro-propagated frame."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..quaternion import matrix_from_quaternion, quat_multiply

__all__ = [
    "MIN_WINDOW_ROTATION",
    "REST_CHANGE",
    "REST_NORM",
    "dips",
    "finite_rows",
    "gyro_windows",
    "norms",
    "rest_rows",
    "robust_rms",
    "robust_std",
    "unit_rows",
    "window_angles",
    "worst_part",
    "window_rotations",
]

REST_NORM = 0.05  # | |a| - g | below this many g: candidate rest row
REST_CHANGE = 0.02  # |a_k - a_(k-1)| and |a_(k+1) - a_k| below this many g
MIN_WINDOW_ROTATION = 10.0  # degrees the gyroscope must turn the sensor in a window for it to count
PART_S = 10.0  # seconds of the log in one part of the worst-part gyroscope figure
MIN_PART_WINDOWS = 10  # gyroscope windows a part needs to count


def finite_rows(v: np.ndarray) -> np.ndarray:
    """Rows (N,) whose three elements are finite, column by column (faster than a reduction along axis 1)."""
    return np.isfinite(v[:, 0]) & np.isfinite(v[:, 1]) & np.isfinite(v[:, 2])


def norms(v: np.ndarray) -> np.ndarray:
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


def robust_std(x: np.ndarray) -> float:
    """1.4826 times the median absolute deviation: the standard deviation of Gaussian data, not dominated
    by a minority of disturbed rows (NaN for no rows)."""
    if not x.size:
        return float("nan")
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def robust_rms(x: np.ndarray, about: float = 0.0) -> float:
    """``sqrt((median(x) - about)**2 + robust_std(x)**2)``: an RMS distance from ``about`` that a minority of
    disturbed rows does not dominate (NaN for no rows)."""
    if not x.size:
        return float("nan")
    return float(np.hypot(np.median(x) - about, robust_std(x)))


def rest_rows(accel: np.ndarray, g: float = 1.0) -> np.ndarray:
    """Rows (N,) bool where the accelerometer is at rest: ``| |a| - g | < REST_NORM g`` and a change from
    each neighbouring row below ``REST_CHANGE g``; ``g`` is one gravity in the accelerometer's units."""
    with np.errstate(invalid="ignore"):
        step = norms(np.diff(accel, axis=0))
        small = np.where(np.isfinite(step), step, np.inf) < REST_CHANGE * g
        calm = np.concatenate([[False], small]) & np.concatenate([small, [False]])
        return finite_rows(accel) & (np.abs(norms(accel) - g) < REST_NORM * g) & calm


def unit_rows(v: np.ndarray, norms: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / norms[:, None]


def dips(accel: np.ndarray, raw: np.ndarray, cal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dip angles (degrees) of the unit raw and calibrated fields against the accelerometer's axis, signed so
    that the raw readings' median is >= 0."""
    a = unit_rows(accel, norms(accel))
    dips = [np.degrees(np.arcsin(np.clip(np.einsum("ij,ij->i", a, m), -1.0, 1.0))) for m in (raw, cal)]
    sign = -1.0 if np.median(dips[0]) < 0 else 1.0
    return dips[0] * sign, dips[1] * sign


def window_rotations(gyro_rad: np.ndarray, dt: float, half: int) -> np.ndarray:
    """Sensor-to-sensor rotations (quaternions, (n_windows, 4)) over windows of ``2 * half`` rows starting
    every ``half`` rows: window j turns the sensor at row ``j * half`` into the sensor at row ``(j + 2) * half``.

    The rotation from row k to row k + 1 is ``exp(omega_(k+1) dt / 2)`` (the rate read at the end of the
    step, as VQF uses it). Each block of ``half`` steps is multiplied out (``half`` vectorised products over
    all blocks at once), and a window is two consecutive blocks.
    """
    blocks = (gyro_rad.shape[0] - 1) // half
    step = gyro_rad[1:1 + blocks * half] * dt
    angle = norms(step)
    q = np.empty((step.shape[0], 4))
    q[:, 0] = np.cos(0.5 * angle)
    q[:, 1:] = step * np.where(angle > 0, np.sin(0.5 * angle) / np.where(angle > 0, angle, 1.0), 0.5)[:, None]
    q = q.reshape(blocks, half, 4)
    block = q[:, 0]
    for k in range(1, half):
        block = quat_multiply(block, q[:, k])
    return quat_multiply(block[:-1], block[1:])


def gyro_windows(gyro_rad: np.ndarray, rate_hz: float, window_s: float) -> tuple[np.ndarray, np.ndarray,
                                                                                np.ndarray]:
    """The windows the gyroscope evidence uses: (start rows, end rows, (n, 3, 3) active rotations taking a
    vector in the end's sensor axes into the start's).

    Windows of ``2 * max(1, round(window_s * rate_hz / 2))`` rows start every half window; one counts when
    every gyroscope reading in it is finite and the gyroscope turns the sensor by at least
    :data:`MIN_WINDOW_ROTATION` degrees within it.
    """
    n = gyro_rad.shape[0]
    half = max(1, int(round(window_s * rate_hz / 2)))
    if n < 2 * half + 1:
        return np.empty(0, np.int64), np.empty(0, np.int64), np.empty((0, 3, 3))
    bad = ~finite_rows(gyro_rad)
    delta = window_rotations(np.where(bad[:, None], 0.0, gyro_rad), 1.0 / rate_hz, half)
    start = np.arange(delta.shape[0]) * half
    end = start + 2 * half
    bad_count = np.concatenate([[0], np.cumsum(bad)])
    turn = 2.0 * np.degrees(np.arccos(np.clip(np.abs(delta[:, 0]), 0.0, 1.0)))
    ok = (bad_count[end + 1] - bad_count[start] == 0) & (turn >= MIN_WINDOW_ROTATION)
    # A(delta) = the transpose of the NOTES (global->sensor) matrix of delta
    return start[ok], end[ok], np.swapaxes(matrix_from_quaternion(delta[ok]), -1, -2)


def window_angles(first: np.ndarray, last: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Degrees between the unit field at each window's start (``first``, (n, 3)) and the one at its end
    (``last``) carried back into the start's sensor axes by the gyroscope's rotation ``active`` (n, 3, 3):
    zero for a field fixed in the world."""
    back = np.einsum("nij,nj->ni", active, last)
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", first, back), -1.0, 1.0)))


def worst_part(raw: np.ndarray, cal: np.ndarray, part: np.ndarray,
               tolerance: Callable[[float], float]) -> tuple[float, float, int]:
    """The part of the log where the calibration fares worst against the raw readings.

    ``raw`` and ``cal`` are the window angles (degrees, :func:`window_angles`) of the raw and calibrated
    fields, ``part`` each window's part (an integer, e.g. its start row // the rows in :data:`PART_S`).
    Of the parts with at least :data:`MIN_PART_WINDOWS` windows, the one where
    ``robust_rms(cal) - robust_rms(raw) - tolerance(robust_rms(raw))`` is largest: returns its two robust
    RMS values and its number of windows, or (NaN, NaN, 0) when no part has enough windows.
    """
    best = (float("nan"), float("nan"), 0)
    margin = -np.inf
    labels, counts = np.unique(part, return_counts=True)
    for label in labels[counts >= MIN_PART_WINDOWS]:
        rows = part == label
        before, after = robust_rms(raw[rows]), robust_rms(cal[rows])
        beyond = after - before - tolerance(before)
        if beyond > margin:
            margin, best = beyond, (before, after, int(rows.sum()))
    return best
