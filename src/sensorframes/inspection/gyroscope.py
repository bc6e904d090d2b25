"""Gyroscope units from how fast still-world directions turn in the sensor frame. NumPy only.

A direction v fixed in the world (gravity, the geomagnetic field) seen from a sensor turning at the
body rate w (rad/s, sensor axes) changes as dv/dt = -w x v. Fitting the finite-difference dv/dt of
unit(a) (and unit(m)) to -(k g) x v with g the raw gyro readings gives k ~ 1 for rad/s and
k ~ pi/180 for deg/s. A full 3x3 fit dv/dt = -(M g) x v also shows swapped or reversed gyro axes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _arrays
from .common import Finding, clip01, direction_spread_deg, nearest_signed_permutation, remap_string, unit, vectors

GYRO_SCALES = {"rad/s": 1.0, "deg/s": np.pi / 180.0}  # rad/s per unit
MAX_CENTRES = 50_000
SMOOTH_S = 0.05  # box smoothing (s) of accelerometer noise before differencing
MIN_SPREAD_DEG = 2.0  # direction spread below which the log is "still"
BLOCK_S = 1.0  # length (s) of the stretches fitted one by one
BLOCK_R2 = 0.5  # fraction of a stretch's dv/dt the rotation must explain for it to count


@dataclasses.dataclass
class GyroFinding(Finding):
    """Gyroscope units ("rad/s", "deg/s" or None) and the fitted scale k (rad/s per gyro unit)."""

    units: str | None = None
    scale: float | None = None


def _smooth(x: np.ndarray, w: int) -> np.ndarray:
    """Centred moving average of width w (odd) along rows; edges keep the raw values; a window
    holding a non-finite row is NaN (instead of a NaN spreading through the running sum)."""
    if w <= 1:
        return x
    bad = ~np.isfinite(x).all(axis=1)
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), np.where(bad[:, None], 0.0, x)]), axis=0)
    cb = np.concatenate([[0], np.cumsum(bad)])
    out = x.copy()
    h = w // 2
    inner = (c[w:] - c[:-w]) / w
    inner[(cb[w:] - cb[:-w]) > 0] = np.nan
    out[h:len(x) - h] = inner
    return out


def _pairs(v: np.ndarray, g: np.ndarray, t: np.ndarray, h: int, centres: np.ndarray):
    """(y, x, g_c, v_c, ok): dv/dt by centred difference over +-h rows, -g x v, the gyro and v at the centres."""
    v0, v1 = unit(v[centres - h]), unit(v[centres + h])
    dt = t[centres + h] - t[centres - h]
    y = (v1 - v0) / dt[:, None]
    vc = unit(v[centres])
    gc = g[centres]
    x = -np.cross(gc, vc)
    ok = np.isfinite(y).all(axis=1) & np.isfinite(x).all(axis=1) & (dt > 0)
    # unusable rows stay (zeroed, contributing nothing) so that the blocks keep their length
    return tuple(np.where(ok[:, None], z, 0.0) for z in (y, x, gc, vc)) + (ok,)


def _scalar_fit(y: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Least-squares k of y ~ k x, and the fraction of y's energy it explains (R^2)."""
    xx = float(np.sum(x * x))
    if xx <= 0:
        return float("nan"), 0.0
    k = float(np.sum(x * y) / xx)
    return k, 1.0 - float(np.sum((y - k * x) ** 2) / max(float(np.sum(y * y)), 1e-300))


def _matrix_fit(y: np.ndarray, g: np.ndarray, v: np.ndarray) -> np.ndarray | None:
    """M of dv/dt = -(M g) x v = [v]x M g, by normal equations; None when ill-conditioned."""
    vx = np.zeros((len(v), 3, 3))
    vx[:, 0, 1], vx[:, 0, 2], vx[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    vx[:, 1, 0], vx[:, 2, 0], vx[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    jac = np.einsum("nrp,nq->nrpq", vx, g).reshape(len(v), 3, 9)
    ata = np.einsum("nri,nrj->ij", jac, jac)
    atb = np.einsum("nri,nr->i", jac, y)
    eig = np.linalg.eigvalsh(ata)
    if eig[0] <= 1e-6 * eig[-1]:
        return None  # e.g. turning about one axis only
    return np.linalg.solve(ata, atb).reshape(3, 3)


def _units_from_scale(k: float) -> tuple[str | None, float, dict]:
    ev: dict = {"scale_rad_per_unit": k}
    if not np.isfinite(k) or k == 0:
        ev["reason"] = "no scale fitted: the gyroscope's rates do not follow how gravity and the field turn"
        return None, 0.0, ev
    dist = {name: abs(np.log10(abs(k) / s)) for name, s in GYRO_SCALES.items()}
    ev["log10_distance"] = dist
    name = min(dist, key=dist.get)
    if dist[name] > 0.3:  # more than a factor 2 from either: some other unit or a broken log
        ev["reason"] = f"scale {k:.4g} rad/s per unit is neither 1 (rad/s) nor pi/180 (deg/s)"
        return None, 0.0, ev
    if k < 0:
        ev["note"] = "the gyroscope turns the wrong way round (left-handed or sign-reversed axes)"
    return name, clip01(1.0 - dist[name] / 0.3), ev


def _time_base(dt_or_t, n: int) -> np.ndarray:
    t = _arrays.as_real(dt_or_t, "dt_or_t", np.dtype(np.float64))
    if t.ndim == 0:
        if not t > 0:
            raise ValueError(f"dt must be a positive number of seconds, got {float(t)}")
        return np.arange(n) * float(t)
    if t.shape != (n,):
        raise ValueError(f"time must have one value (s) per row ({n}), got shape {t.shape}")
    return t


def infer_gyroscope(gyro, accel, dt_or_t, mag=None) -> GyroFinding:
    """Gyroscope units from the rate at which gravity (and the field) turn in the sensor frame.

    Parameters
    ----------
    gyro : (n, 3) body angular rates, sensor axes (the accelerometer's), unknown units.
    accel : (n, 3) accelerometer readings, any units or sign.
    dt_or_t : the sample step (s) or an (n,) time column in seconds.
    mag : optional (n, 3) magnetometer in the accelerometer's axes; adds the field direction, which
        also turns when the sensor spins about the vertical (offsets spoil it: calibrate first).

    Returns
    -------
    GyroFinding: units "rad/s" when the fitted scale k is within a factor 2 of 1, "deg/s" within a
    factor 2 of pi/180, else None; None with "no motion" when neither direction turns by more than
    2 deg, or when in no 1-s stretch the rotation explains half of dv/dt (stretches dominated by
    linear acceleration or vibration are left out of the fit). ``evidence["axes"]`` is the signed
    axes map of the full 3x3 fit when the motion makes it observable ("x,y,z" when consistent).
    """
    g = vectors(gyro, "gyro")
    a = vectors(accel, "accel")
    if len(a) != len(g):
        raise ValueError(f"gyro and accel must have the same rows, got {len(g)} and {len(a)}")
    t = _time_base(dt_or_t, len(g))
    steps = np.diff(t)
    if not np.any(steps > 0):
        raise ValueError("the time column does not increase")
    w = max(1, int(round(SMOOTH_S / float(np.median(steps[steps > 0])))) | 1)
    h = max(1, w // 2 + 1)
    centres, block = _block_centres(len(g), h + w, int(np.ceil(BLOCK_S / float(np.median(steps[steps > 0])))))
    if centres is None:
        return GyroFinding(0.0, {"reason": "too few rows to difference"})
    worlds = {"gravity": a} if mag is None else {"gravity": a, "field": vectors(mag, "mag")}
    worlds = {name: _smooth(vec, w) for name, vec in worlds.items()}
    found, p = _fit(g, worlds, t, w, h, centres, block)
    if p is None or np.array_equal(p, np.eye(3)):
        return found
    # the gyro axes are not the accelerometer's: fit again with them remapped, and say so
    again, _ = _fit(g @ p.T, worlds, t, w, h, centres, block)
    axes = remap_string(p) + (" (left-handed)" if round(np.linalg.det(p)) < 0 else "")
    if again.units is None or (found.units is not None and again.evidence["r2"] <= found.evidence.get("r2", 0.0)):
        found.evidence["axes_note"] = f"the 3x3 fit suggests {axes}, but remapping so explains no more of the motion"
        return found
    again.evidence["axes"] = axes
    again.evidence["axes_note"] = (f"the gyroscope axes differ from the accelerometer's: (x', y', z') = ({axes}) "
                                   "of the gyro columns match; remap them before use")
    again.evidence["before_remap"] = found.evidence
    again.confidence = min(again.confidence, 0.6)  # units right, but the columns cannot be used as they are
    return again


def _fit(g: np.ndarray, worlds: dict, t: np.ndarray, w: int, h: int, centres: np.ndarray,
         block: int) -> tuple[GyroFinding, np.ndarray | None]:
    """Scalar fit over the explained blocks, and the signed axes map of the 3x3 fit (None if unobservable)."""
    gs = _smooth(g, w)
    ev: dict = {"smoothing_rows": w, "difference_rows": h, "block_rows": block}
    kept, every = [], []
    for name, vec in worlds.items():
        y, x, gc, vc, ok = _pairs(vec, gs, t, h, centres)
        good = _good_blocks(y, x, block)
        ev[name] = {"direction_spread_deg": direction_spread_deg(vc[ok]), "blocks": int(len(good)),
                    "blocks_explained": int(good.sum())}
        rows = np.repeat(good, block)[: len(y)] & ok
        kept.append((y[rows], x[rows], gc[rows], vc[rows]))
        every.append((y, gc, vc))
    y, x, gc, vc = (np.concatenate(z) for z in zip(*kept))
    if len(y) == 0:
        moved = max(ev[name]["direction_spread_deg"] for name in worlds)
        if moved < MIN_SPREAD_DEG:
            ev["reason"] = "no motion: neither gravity nor the field turns in the sensor frame"
            return GyroFinding(0.0, ev), None
        ev["reason"] = ("no stretch of the log where the gyro explains how gravity/the field turn "
                        "(axes, sign or time column wrong?)")
        m = _matrix_fit(*(np.concatenate(z) for z in zip(*every)))
        return GyroFinding(0.0, ev), None if m is None else nearest_signed_permutation(m)[0]
    k, r2 = _scalar_fit(y, x)
    ev["r2"] = r2
    units, conf, ev["units"] = _units_from_scale(k)
    m = _matrix_fit(y, gc, vc)
    p = None if m is None else nearest_signed_permutation(m)[0]
    if p is not None:
        ev["axes"] = remap_string(p) + (" (left-handed)" if round(np.linalg.det(p)) < 0 else "")
    n_blocks = sum(ev[name]["blocks_explained"] for name in worlds)
    conf = clip01(conf * min(1.0, r2 / 0.6) * min(1.0, n_blocks / 5))
    return GyroFinding(conf, ev, units=units, scale=k if units else None), p


def _block_centres(n: int, margin: int, block: int) -> tuple[np.ndarray | None, int]:
    """Centre rows in runs of ``block`` consecutive rows, evenly spread, at most MAX_CENTRES in all."""
    block = max(block, 10)  # short blocks correlate by chance
    usable = n - 2 * margin
    if usable < block:
        return None, block
    n_blocks = max(1, min(usable // block, MAX_CENTRES // block))
    starts = np.linspace(margin, n - margin - block, n_blocks).astype(np.int64)
    return (starts[:, None] + np.arange(block)[None, :]).ravel(), block


def _good_blocks(y: np.ndarray, x: np.ndarray, block: int) -> np.ndarray:
    """Per block of rows: does the rotation (at its own best scale) explain most of dv/dt?

    Blocks where linear acceleration, vibration or a disturbed field dominate are left out; in a
    still block the correlation is noise (R^2 ~ 1/rows), so this also tests for motion.
    """
    nb = len(y) // block
    if nb == 0:
        return np.zeros(0, dtype=bool)
    yb = y[: nb * block].reshape(nb, block, 3)
    xb = x[: nb * block].reshape(nb, block, 3)
    sxy = np.einsum("bri,bri->b", xb, yb)
    sxx = np.einsum("bri,bri->b", xb, xb)
    syy = np.einsum("bri,bri->b", yb, yb)
    with np.errstate(invalid="ignore", divide="ignore"):
        r2 = sxy**2 / (sxx * syy)
    return np.nan_to_num(r2) >= BLOCK_R2
