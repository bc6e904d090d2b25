"""Quaternion column conventions for `sensorframes.inspection.inspect`: order, direction, earth frame. NumPy only.

Each hypothesis (component order, direction, earth frame) turns the file's quaternions into
global->sensor matrices R; the right one predicts the accelerometer's direction (R @ up, up to the
accelerometer's sign) and, with a magnetometer, the field's horizontal direction (R @ north, up to a
constant heading offset: declination, or a true-north reference).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _arrays
from ..frames import earth_axes
from ..quaternion import matrix_from_quaternion
from .common import Finding, clip01, direction_spread_deg, norms, sample_index, still_rows, unit, vectors

ORDERS = ("wxyz", "xyzw")
DIRECTIONS = ("sensor->earth", "earth->sensor")
"""Quaternion directions in the field's words: "sensor->earth" is ``v_earth = q * v_sensor * conj(q)``
(VQF's quat9D, PX4's vehicle_attitude, Android's rotation vector, docs/quaternions.md), "earth->sensor"
its conjugate."""
EARTH_FRAMES = {"z-up": ("ENU", "NWU", "WSU", "SEU"), "z-down": ("NED", "ESD", "SWD", "WND")}
MAX_TILT_RMS_DEG = 15.0  # RMS angle between predicted and measured gravity a true hypothesis stays under
MAX_HEADING_RMS_DEG = 20.0  # same for the field's heading after the constant offset


@dataclasses.dataclass
class OrientationFinding(Finding):
    """Conventions of a 4-column quaternion.

    Attributes
    ----------
    order : "wxyz" (scalar first) or "xyzw" (scalar last), None if undetermined.
    direction : in the field's words (docs/quaternions.md): "sensor->earth" when
        ``v_earth = q * v_sensor * conj(q)`` (VQF, PX4 vehicle_attitude, Android's rotation vector, ROS,
        x-io, SciPy ``as_quat`` of a body->world rotation); ``sf.matrix_from_quaternion(q_wxyz)`` is then
        the project's global->sensor R (``v_sensor = R @ v_earth``), and ``q`` is the project's own
        quaternion of R. "earth->sensor": the conjugate (``v_sensor = q * v_earth * conj(q)``).
    vertical : "z-up" or "z-down" (the earth frame's third axis), None when the accelerometer sign is unknown.
    earth : right-handed earth frame, axes named by their earth directions ("ENU", "NED", "NWU", ...),
        None without a magnetometer (only the vertical is settled then).
    heading_offset_deg : bearing of magnetic north east of the quaternion frame's north (the
        declination when the quaternion is referenced to true north).
    """

    order: str | None = None
    direction: str | None = None
    vertical: str | None = None
    earth: str | None = None
    heading_offset_deg: float | None = None


def _wxyz(q: np.ndarray, order: str) -> np.ndarray:
    return q if order == "wxyz" else q[:, [3, 0, 1, 2]]


def _rms_angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    c = np.clip(np.einsum("ij,ij->i", u, v), -1, 1)
    return float(np.degrees(np.sqrt(np.nanmean(np.arccos(c) ** 2))))


def _tilt_fits(q: np.ndarray, a_unit: np.ndarray) -> list[tuple[float, str, str, int]]:
    """(RMS angle deg, order, direction, u) sorted: u = +1 when a points along the frame's +z."""
    fits = []
    for order in ORDERS:
        m = matrix_from_quaternion(_wxyz(q, order))
        for direction in DIRECTIONS:
            z = m[:, :, 2] if direction == "sensor->earth" else m[:, 2, :]  # R @ e_z in sensor axes
            for u in (1, -1):
                fits.append((_rms_angle_deg(u * z, a_unit), order, direction, u))
    return sorted(fits)


def _heading(r: np.ndarray, m: np.ndarray, frame: str) -> tuple[float, float]:
    """(offset, RMS residual) in degrees of the field's horizontal direction against the frame's north."""
    axes = earth_axes(frame)  # row n: NED direction of the frame's axis n, so v_frame = axes @ v_ned
    north_s = r @ (axes @ np.array([1.0, 0.0, 0.0]))
    up_s = r @ (axes @ np.array([0.0, 0.0, -1.0]))
    m_h = m - np.einsum("ij,ij->i", m, up_s)[:, None] * up_s
    # angle from the frame's north to the field, positive from north towards east (clockwise seen from above)
    east_s = np.cross(north_s, up_s)
    psi = np.arctan2(np.einsum("ij,ij->i", m_h, east_s), np.einsum("ij,ij->i", m_h, north_s))
    psi = psi[np.isfinite(psi)]
    mean = np.angle(np.mean(np.exp(1j * psi)))
    resid = np.angle(np.exp(1j * (psi - mean)))
    return float(np.degrees(mean)), float(np.degrees(np.sqrt(np.mean(resid**2))))


def _earth_from_heading(r: np.ndarray, m: np.ndarray, vertical: str) -> tuple[str | None, float, float, dict]:
    """Earth frame of the given vertical whose north is within 45 deg of magnetic north."""
    fits = sorted((abs(off), off, rms, f) for f in EARTH_FRAMES[vertical] for off, rms in [_heading(r, m, f)])
    _, off, rms, frame = fits[0]
    ev = {"heading_offset_deg": off, "heading_rms_deg": rms, "second": fits[1][3],
          "second_heading_offset_deg": fits[1][1],
          "assumption": "|declination + reference offset| < 45 deg: frames differing only in heading are "
                        "told apart by their constant offset alone"}
    if rms > MAX_HEADING_RMS_DEG:
        ev["reason"] = f"the field's heading does not follow the quaternion (RMS {rms:.1f} deg after the offset)"
        return None, 0.0, off, ev
    conf = clip01(1.0 - (abs(off) / 45.0) ** 2) * clip01(1.0 - rms / (2 * MAX_HEADING_RMS_DEG))
    return frame, conf, off, ev


def _hypothesis(fit: tuple[float, str, str, int]) -> dict:
    """Evidence entry of one tilt hypothesis; accel_along: the frame axis the accelerometer reads along."""
    return {"order": fit[1], "direction": fit[2], "accel_along": "+z" if fit[3] > 0 else "-z", "rms_deg": fit[0]}


def infer_orientation(quat, accel, mag=None, *, accel_sign: str | None = None,
                      sign_confidence: float = 1.0) -> OrientationFinding:
    """Order, direction and earth frame of quaternion columns, from the accelerometer (and magnetometer).

    Parameters
    ----------
    quat : (n, 4) quaternion columns in file order, any norm.
    accel : (n, 3) accelerometer, sensor axes, any units.
    mag : optional (n, 3) magnetometer in the accelerometer's axes; settles the heading axes.
    accel_sign : "acceleration" (reads +g along up at rest), "gravity" or None (then the vertical of
        the earth frame, z-up or z-down, is undetermined: the two predict the same readings).
    sign_confidence : confidence of ``accel_sign`` (caps the vertical's and the earth frame's).

    Returns
    -------
    OrientationFinding. Order and direction: of the 8 (order, direction, vertical x sign) hypotheses,
    the one whose R @ up has the smallest RMS angle to the measured gravity direction over the quiet
    samples, if it is under 15 deg and under half the second best's. Earth frame: among the four of
    that vertical, the one whose north, after removing the constant heading offset, tracks the
    field's horizontal direction with the offset nearest 0 (|offset| < 45 deg assumed).
    """
    q = _arrays.as_real(quat, "quat", np.dtype(np.float64))  # masked, complex, strings: TypeError
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"quat must be an (n, 4) array of quaternion columns in file order, got shape {q.shape}")
    a = vectors(accel, "accel")
    if len(a) != len(q):
        raise ValueError(f"quat and accel must have the same rows, got {len(q)} and {len(a)}")
    idx = still_rows(a, sample_index(len(a)))
    q_s, a_u = q[idx], unit(a[idx])
    ok = np.isfinite(q_s).all(axis=1) & (norms(q_s[:, :3]) + np.abs(q_s[:, 3]) > 0) & np.isfinite(a_u).all(axis=1)
    q_s, a_u, idx = q_s[ok], a_u[ok], idx[ok]
    if len(idx) < 10:
        return OrientationFinding(0.0, {"reason": "fewer than 10 usable rows"})
    fits = _tilt_fits(q_s, a_u)
    best, second = fits[0], fits[1]
    ev: dict = {"best": _hypothesis(best), "second": _hypothesis(second),
                "quaternion_norm_median": float(np.median(norms(q_s))),
                "gravity_direction_spread_deg": direction_spread_deg(a_u)}
    ratio = second[0] / max(best[0], 0.5)
    if best[0] > MAX_TILT_RMS_DEG or ratio < 2.0:
        ev["reason"] = ("no hypothesis predicts gravity clearly better than the next "
                        "(too little orientation change, or not a quaternion of this sensor)")
        return OrientationFinding(0.0, ev)
    conf = clip01((ratio - 1.5) / 3.0) * clip01(1.0 - best[0] / (2 * MAX_TILT_RMS_DEG))
    finding = OrientationFinding(conf, ev, order=best[1], direction=best[2])
    if accel_sign not in ("acceleration", "gravity"):
        ev["vertical"] = "undetermined: z-up with an acceleration-positive accelerometer or z-down with a " \
                         "gravity-positive one predict the same readings; give the accelerometer sign"
        return finding
    # u = +1: a along +z; acceleration-positive a points up, so +z is up
    finding.vertical = "z-up" if (best[3] == 1) == (accel_sign == "acceleration") else "z-down"
    v_conf = min(conf, sign_confidence)
    if mag is None:
        ev["earth"] = f"{finding.vertical}, heading undetermined (no magnetometer): one of " \
                      f"{', '.join(EARTH_FRAMES[finding.vertical])}"
        finding.confidence = v_conf
        return finding
    m = vectors(mag, "mag")
    if len(m) != len(q):
        raise ValueError(f"quat and mag must have the same rows, got {len(q)} and {len(m)}")
    r = matrix_from_quaternion(_wxyz(q_s, best[1]))
    r = r if best[2] == "sensor->earth" else r.transpose(0, 2, 1)
    earth, h_conf, off, ev["heading"] = _earth_from_heading(r, m[idx], finding.vertical)
    finding.earth, finding.heading_offset_deg = earth, off if earth else None
    finding.confidence = min(v_conf, h_conf) if earth else v_conf
    return finding
