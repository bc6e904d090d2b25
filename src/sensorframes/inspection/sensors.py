"""Accelerometer and magnetometer inference for `sensorframes.inspection.inspect`. NumPy only."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..units import ACCELERATION, MAGNETIC_FIELD, STANDARD_GRAVITY
from .common import (
    PROPER_PERMUTATIONS,
    Finding,
    clip01,
    direction_spread_deg,
    norms,
    remap_string,
    sample_index,
    still_rows,
    unit,
    vectors,
)

ACCEL_SCALES = {u: ACCELERATION.factor("g", u) for u in ACCELERATION.units}  # reading of 1 g in each unit
ACCEL_TOLERANCE = 0.2  # relative: |a| at rest within 20 % of 1 g in the unit
MAG_SCALES = {u: MAGNETIC_FIELD.factor("uT", u) for u in MAGNETIC_FIELD.units}  # reading of 1 uT in each unit
EARTH_FIELD_UT = (20.0, 70.0)  # the geomagnetic field strength anywhere on the surface
LOOSE_FIELD_UT = (10.0, 100.0)  # the same with room for offsets and local disturbance
MIN_DIP_COS = 0.1  # |cos(angle between a and m)| below this (dip under ~6 deg) settles no sign
MIN_TILT_SPREAD_DEG = 10.0  # gravity-direction spread needed to tell magnetometer axes apart


@dataclasses.dataclass
class AccelFinding(Finding):
    """Accelerometer units ("g", "m/s^2" or None) and sign ("acceleration", "gravity" or None).

    ``confidence`` is the smaller of ``units_confidence`` and ``sign_confidence`` over the answers
    that are not None (0 when neither is settled).
    """

    units: str | None = None
    sign: str | None = None
    units_confidence: float = 0.0
    sign_confidence: float = 0.0


@dataclasses.dataclass
class MagFinding(Finding):
    """Magnetometer units ("uT", "nT", "mG", "G" or None) and axes remap ("x,y,z", "y,x,-z"... or None).

    The remap P maps the magnetometer axes onto the accelerometer axes: the text "y,x,-z" means
    (mx', my', mz') = (my, mx, -mz). ``confidence`` is the smaller of ``units_confidence`` and
    ``remap_confidence`` over the answers that are not None.
    """

    units: str | None = None
    remap: str | None = None
    units_confidence: float = 0.0
    remap_confidence: float = 0.0


def _overall(*pairs: tuple[object, float]) -> float:
    known = [c for answer, c in pairs if answer is not None]
    return float(min(known)) if known else 0.0


def _accel_units(norm_at_rest: float) -> tuple[str | None, float, dict]:
    ev: dict = {"norm_at_rest": norm_at_rest}
    for name, scale in ACCEL_SCALES.items():
        dev = abs(norm_at_rest / scale - 1.0)
        if dev <= ACCEL_TOLERANCE:
            ev["relative_deviation_from_1g"] = dev
            return name, clip01(1.0 - (dev / ACCEL_TOLERANCE) ** 2), ev
    ev["reason"] = (f"|a| at rest {norm_at_rest:.4g} is neither ~1 (g) nor ~{STANDARD_GRAVITY:g} (m/s^2)"
                    + ("; ~1000 suggests milli-g" if 800 < norm_at_rest < 1200 else ""))
    return None, 0.0, ev


def _dip_sign(a: np.ndarray, m: np.ndarray, hemisphere: str | None) -> tuple[str | None, float, dict]:
    """Accelerometer sign from the angle between gravity and the field (mag in accelerometer axes)."""
    if hemisphere not in (None, "north", "south"):
        raise ValueError(f"hemisphere must be 'north', 'south' or None, got {hemisphere!r}")
    cos = np.einsum("ij,ij->i", unit(a), unit(m))
    cos = cos[np.isfinite(cos)]
    if len(cos) == 0:
        return None, 0.0, {"reason": "no finite accelerometer/magnetometer pairs"}
    c = float(np.median(cos))
    ev: dict = {"median_cos_accel_mag": c, "assumed_hemisphere": hemisphere is None,
                "hemisphere": hemisphere or "north",
                "inclination_deg_if_acceleration": float(np.degrees(np.arcsin(np.clip(-c, -1, 1))))}
    if abs(c) < MIN_DIP_COS:
        ev["reason"] = "the field is nearly horizontal (magnetic equator): its dip settles no sign"
        return None, 0.0, ev
    # north: the field points below the horizon, so it is against "up" (a.m < 0) for a specific-force sensor
    north_acceleration = c < 0
    sign = "acceleration" if north_acceleration == ((hemisphere or "north") == "north") else "gravity"
    consistency = float(np.mean(np.sign(cos) == np.sign(c)))
    conf = clip01((abs(c) - MIN_DIP_COS) / 0.3) * clip01(2 * consistency - 1)
    if hemisphere is None:
        ev["reason"] = "hemisphere not given: northern assumed; the sign flips in the southern magnetic hemisphere"
        conf = min(conf, 0.6)  # an assumption, not a measurement: never a flag
    return sign, conf, ev


def infer_accelerometer(accel, mag=None, *, hemisphere: str | None = None) -> AccelFinding:
    """Accelerometer units from |a| at rest and sign from the magnetic dip.

    Parameters
    ----------
    accel : (n, 3) accelerometer readings, any units.
    mag : optional (n, 3) magnetometer readings in the accelerometer's axes (remapped first if they
        differ), any units; without it the sign is None.
    hemisphere : "north" or "south" (magnetic; from the log's location), or None to assume north,
        which ``evidence["assumed_hemisphere"]`` then reports (and the sign confidence stays below 0.8).

    Returns
    -------
    AccelFinding. Units: the median |a| over the quietest half of the samples is ~1 ("g") or
    ~``STANDARD_GRAVITY`` ("m/s^2") within 20 %, else None. Sign: an acceleration-positive sensor reads +1 g
    along the earth's up, so in the northern magnetic hemisphere (field below the horizon) a.m < 0;
    gravity-positive gives a.m > 0; reversed in the south; a nearly horizontal field gives None.
    """
    a = vectors(accel, "accel")
    idx = still_rows(a, sample_index(len(a)))
    if len(idx) == 0:
        return AccelFinding(0.0, {"reason": "no finite accelerometer rows"})
    units, u_conf, ev = _accel_units(float(np.median(norms(a[idx]))))
    ev["still_samples"] = len(idx)
    sign, s_conf = None, 0.0
    if mag is None:
        ev["sign"] = {"reason": "no magnetometer: the sign of gravity cannot be told from the accelerometer alone"}
    else:
        m = vectors(mag, "mag")
        if len(m) != len(a):
            raise ValueError(f"accel and mag must have the same rows, got {len(a)} and {len(m)}")
        sign, s_conf, ev["sign"] = _dip_sign(a[idx], m[idx], hemisphere)
    return AccelFinding(_overall((units, u_conf), (sign, s_conf)), ev, units=units, sign=sign,
                        units_confidence=u_conf, sign_confidence=s_conf)


def _sphere_fit(m: np.ndarray) -> tuple[np.ndarray, float, float] | None:
    """Hard-iron centre c and radius r of |m - c| = r (linear least squares); None if ill-posed."""
    m = m[np.isfinite(m).all(axis=1)]
    if len(m) < 10 or direction_spread_deg(unit(m - m.mean(axis=0))) < 30.0:
        return None  # too few or too little rotation: the centre is not observable
    design = np.column_stack([2 * m, np.ones(len(m))])
    sol, *_ = np.linalg.lstsq(design, np.einsum("ij,ij->i", m, m), rcond=None)
    c = sol[:3]
    r2 = sol[3] + c @ c
    if r2 <= 0:
        return None
    r = float(np.sqrt(r2))
    rel_rms = float(np.sqrt(np.mean((norms(m - c) - r) ** 2)) / r)
    return (c, r, rel_rms) if rel_rms < 0.05 else None


def _mag_units(strength: float) -> tuple[str | None, float, dict]:
    ev: dict = {"field_strength": strength}
    for name, scale in MAG_SCALES.items():
        ut = strength / scale
        if EARTH_FIELD_UT[0] <= ut <= EARTH_FIELD_UT[1]:
            return name, 0.95, ev
        if LOOSE_FIELD_UT[0] <= ut <= LOOSE_FIELD_UT[1]:
            ev["note"] = f"{ut:.3g} {name}-equivalent is outside the 20-70 uT of the Earth's field"
            return name, 0.6, ev
    ev["reason"] = f"|m| {strength:.4g} is not 20-70 uT in any of {', '.join(MAG_SCALES)}"
    return None, 0.0, ev


def _remap(a: np.ndarray, m: np.ndarray) -> tuple[str | None, float, dict]:
    """Proper signed permutation of the magnetometer axes that keeps the dip constant."""
    au, mu = unit(a), unit(m)
    ok = np.isfinite(au).all(axis=1) & np.isfinite(mu).all(axis=1)
    au, mu = au[ok], mu[ok]
    tilt = direction_spread_deg(au)
    ev: dict = {"gravity_direction_spread_deg": tilt}
    if tilt < MIN_TILT_SPREAD_DEG or len(au) < 10:
        ev["reason"] = f"too little orientation change (gravity direction spread {tilt:.1f} deg)"
        return None, 0.0, ev
    spreads = []
    for p in PROPER_PERMUTATIONS:
        dip = np.degrees(np.arcsin(np.clip(np.einsum("ij,ij->i", au, mu @ p.T), -1, 1)))
        spreads.append(float(np.std(dip)))
    order = np.argsort(spreads, kind="stable")
    best, second = order[0], order[1]
    ratio = spreads[second] / max(spreads[best], 1e-3)
    ev.update(best_dip_spread_deg=spreads[best], second=remap_string(PROPER_PERMUTATIONS[second]),
              second_dip_spread_deg=spreads[second], spread_ratio=ratio,
              identity_dip_spread_deg=spreads[0])  # PROPER_PERMUTATIONS starts with the identity
    if ratio < 2.0:
        ev["reason"] = "no axes arrangement keeps the dip clearly more constant than the next"
        return None, 0.0, ev
    return remap_string(PROPER_PERMUTATIONS[best]), clip01((ratio - 1.5) / 3.0), ev


def infer_magnetometer(mag, accel=None) -> MagFinding:
    """Magnetometer units from the field strength and axes remap from the constancy of the dip.

    Parameters
    ----------
    mag : (n, 3) magnetometer readings, any units, possibly with a hard-iron offset.
    accel : optional (n, 3) accelerometer readings (any units or sign); without it the remap is None.

    Returns
    -------
    MagFinding. Units: the field strength (the radius of a sphere fit when the log rotates enough to
    fit it, else the median |m|) is 20-70 uT in exactly one of uT, nT, mG, G (10-100 uT with lower
    confidence). Remap: of the 24 proper signed permutations P, the one for which the angle between
    a and P m varies least over the quiet samples, if its spread is at least half the next best's;
    needs a gravity-direction spread of at least 10 deg.
    """
    m = vectors(mag, "mag")
    idx = sample_index(len(m))
    fit = _sphere_fit(m[idx])
    offset = np.zeros(3)
    ev: dict = {}
    if fit is not None:
        offset, strength, rel_rms = fit
        ev["sphere_fit"] = {"offset": offset, "radius": strength, "relative_rms": rel_rms}
    else:
        strength = float(np.median(norms(m[idx][np.isfinite(m[idx]).all(axis=1)])))
        ev["sphere_fit"] = None
    units, u_conf, ev["units"] = _mag_units(strength)
    remap, r_conf = None, 0.0
    if accel is None:
        ev["remap"] = {"reason": "no accelerometer: the axes cannot be compared with gravity"}
    else:
        a = vectors(accel, "accel")
        if len(a) != len(m):
            raise ValueError(f"accel and mag must have the same rows, got {len(a)} and {len(m)}")
        quiet = still_rows(a, idx)
        remap, r_conf, ev["remap"] = _remap(a[quiet], m[quiet])
        if fit is not None:
            # a hard-iron offset spoils the dip; a calibrated log's sphere fit only adds noise: keep the better
            alt = _remap(a[quiet], m[quiet] - offset)
            if alt[2].get("best_dip_spread_deg", np.inf) < ev["remap"].get("best_dip_spread_deg", np.inf):
                remap, r_conf, ev["remap"] = alt
                ev["remap"]["offset_subtracted"] = True
    return MagFinding(_overall((units, u_conf), (remap, r_conf)), ev, units=units, remap=remap,
                      units_confidence=u_conf, remap_confidence=r_conf)
