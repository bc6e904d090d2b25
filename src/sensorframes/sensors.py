"""Orientation from accelerometer and magnetometer readings, for any frame of the table.

What the reference implementation's ``f3DOFTilt*``, ``f3DOFMagnetometerMatrix*`` and
``feCompass*`` do (NOTES, "What the reference implementation does beyond the note"), written once
for every frame: the functions read only the frame's table row (``axes`` and ``accelerometer``).

The construction (global->sensor matrices, ``v_sensor = R @ v_global``; the columns of R are the
frame's global axes seen from the sensor):

* the earth's DOWN direction in sensor coordinates is ``D = +a/|a|`` for a gravity-positive
  accelerometer (a still axis pointing down reads +1 g) and ``D = -a/|a|`` for an
  acceleration-positive one;
* NORTH is the normalised horizontal part of the field, ``N = (m - (m.D) D) / |m - (m.D) D|``;
* EAST is ``E = D x N``;
* column c of R is the frame's global axis c written in (N, E, D): for NED the columns are
  ``[N, E, D]``, for the ENU frames ``[E, N, -D]`` (``frames.earth_axes``).

Readings may be in any consistent units; only the free-fall test compares ``|a|`` with ``g``.
Every function is vectorised over any leading shape and keeps float32 as float32.

Degenerate samples give NaN in every output of that sample (never a silent identity matrix, which
is what the C reference returns): a NaN or infinite element, a zero or free-fall accelerometer
reading (``|a| < free_fall * g``), a zero field, or a field (anti)parallel to gravity (horizontal
part ``< min_horizontal * |m|``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _arrays

if TYPE_CHECKING:
    from .frames import Frame

FREE_FALL = 0.1
"""Default free-fall threshold: a reading with ``|a| < FREE_FALL * g`` is treated as free fall."""

MIN_HORIZONTAL = 1e-3
"""Default: a field whose horizontal part is below ``MIN_HORIZONTAL * |m|`` (within about 0.06
degrees of the vertical) gives no heading."""

_RAD = 180.0 / np.pi


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def _down(frame: Frame, a: np.ndarray) -> np.ndarray:
    """Unit DOWN direction in sensor coordinates (unnormalised sign fixed by the frame)."""
    sign = 1.0 if frame.accelerometer == "gravity" else -1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        return a * (sign / _norm(a))[..., None]


def _accel_bad(a: np.ndarray, g: float, free_fall: float) -> np.ndarray:
    na = _norm(a)
    return ~np.isfinite(na) | ~(na > 0) | (na < free_fall * g)


def _matrix_from_basis(frame: Frame, north: np.ndarray, east: np.ndarray, down: np.ndarray) -> np.ndarray:
    """R whose column c is the frame's global axis c, from N, E, D in sensor coordinates."""
    basis = np.stack([north, east, down], axis=-1)  # columns N, E, D
    return np.einsum("...ik,ck->...ic", basis, frame.earth)


def ecompass(
    frame: Frame,
    accel,
    mag,
    *,
    g: float = 1.0,
    free_fall: float = FREE_FALL,
    min_horizontal: float = MIN_HORIZONTAL,
) -> tuple[np.ndarray, np.ndarray]:
    """Tilt-compensated 6-DOF eCompass: ``(R, inclination)`` from accelerometer and magnetometer.

    The reference's ``feCompassNED/Android/Win8``. ``accel`` and ``mag`` are sensor readings
    ``(..., 3)`` in the frame's axes, with the frame's accelerometer sign (``frame.accelerometer``;
    use ``frame.with_accelerometer`` for data of the other sign), and broadcast against each other.

    Returns the global->sensor orientation matrix ``(..., 3, 3)`` of ``frame`` (its angles are
    ``frame.angles(R)``, sections 2.6, 3.6, 4.6) and the geomagnetic inclination δ in degrees,
    ``atan2(m.D, |m_horizontal|)`` in [-90, 90], positive when the field points below the horizon.

    Degenerate samples give NaN in both outputs: any NaN or infinite element, ``|a| == 0`` or
    ``|a| < free_fall * g`` (free fall; ``g`` is one gravity in the units of ``accel``, e.g.
    9.80665 for m/s²), ``|m| == 0``, or a horizontal field part below ``min_horizontal * |m|``
    (field parallel or antiparallel to gravity, no heading).
    """
    dtype = _arrays.result_dtype(accel, mag)
    a = _arrays.as_vectors(accel, "accel", 3).astype(np.float64, copy=False)
    m = _arrays.as_vectors(mag, "mag", 3).astype(np.float64, copy=False)
    shape = _arrays.broadcast_shape(accel=a.shape[:-1], mag=m.shape[:-1])
    a = np.broadcast_to(a, shape + (3,))
    m = np.broadcast_to(m, shape + (3,))
    down = _down(frame, a)
    m_down = np.einsum("...i,...i->...", m, down)
    horizontal = m - m_down[..., None] * down
    nh = _norm(horizontal)
    nm = _norm(m)
    with np.errstate(divide="ignore", invalid="ignore"):
        north = horizontal / nh[..., None]
    east = np.cross(down, north)
    R = _matrix_from_basis(frame, north, east, down)
    inclination = np.arctan2(m_down, nh) * _RAD
    bad = _accel_bad(a, g, free_fall) | ~np.isfinite(nm) | ~(nh > min_horizontal * nm)
    if bad.any():
        R[bad] = np.nan
        inclination = np.where(bad, np.nan, inclination)
    return R.astype(dtype, copy=False), np.asarray(inclination, dtype=dtype)


def tilt(frame: Frame, accel, *, g: float = 1.0, free_fall: float = FREE_FALL) -> np.ndarray:
    """Accelerometer-only orientation ``(..., 3, 3)`` (the reference's ``f3DOFTilt*``).

    The accelerometer fixes the vertical only, so R's z column (the frame's global z axis seen
    from the sensor) comes from it and the undetermined yaw is set to 0 in the frame's own
    convention: ``frame.angles(tilt(a))`` has yaw 0 and roll and pitch in the frame's ranges (the
    Windows 8 result uses its restricted roll branch, -90 <= roll < 90). Readings with the
    frame's accelerometer sign, in any units; ``g`` and ``free_fall`` as in :func:`ecompass`.
    A NaN, infinite, zero or free-fall reading gives NaN.
    """
    dtype = _arrays.result_dtype(accel)
    a = _arrays.as_vectors(accel, "accel", 3).astype(np.float64, copy=False)
    down = _down(frame, a)
    zcol = down * frame.earth[2, 2]  # the global z axis is +D (NED) or -D (ENU)
    # any rotation with this z column: its outer and middle Euler angles depend only on that column
    helper = np.zeros_like(zcol)
    smallest = np.argmin(np.abs(np.nan_to_num(zcol)), axis=-1)
    np.put_along_axis(helper, smallest[..., None], 1.0, axis=-1)
    ycol = np.cross(zcol, helper)
    with np.errstate(divide="ignore", invalid="ignore"):
        ycol = ycol / _norm(ycol)[..., None]
    xcol = np.cross(ycol, zcol)
    provisional = np.stack([xcol, ycol, zcol], axis=-1)
    bad = _accel_bad(a, g, free_fall)
    provisional[bad] = np.nan
    angles = frame.angles(provisional)
    R = frame.matrix(angles.roll, angles.pitch, np.zeros_like(angles.roll))
    return R.astype(dtype, copy=False)


def mag_compass(frame: Frame, mag, *, min_horizontal: float = MIN_HORIZONTAL) -> np.ndarray:
    """Level (flat) magnetometer eCompass ``(..., 3, 3)`` (the reference's ``f3DOFMagnetometerMatrix*``).

    The device is assumed to lie flat (sensor z vertical, as at the identity orientation), so the
    result is a pure yaw rotation about z that points the frame's global north axis along the
    field's component in the sensor x-y plane: :func:`ecompass` with the accelerometer reading of
    a flat device. A field with no horizontal part (below ``min_horizontal * |m|``), a zero field
    or a NaN/infinite element gives NaN.
    """
    m = _arrays.as_vectors(mag, "mag", 3)
    flat = frame.accelerometer_flat.astype(m.dtype)
    R, _ = ecompass(frame, flat, m, min_horizontal=min_horizontal)
    return R


def gravity_reading(frame: Frame, R, g: float = 1.0) -> np.ndarray:
    """What a still accelerometer reads ``(..., 3)`` at global->sensor orientation ``R`` ``(..., 3, 3)``.

    ``g * R @ d`` where ``d`` is the flat reading of the frame (section 1.2 table: NED and Android
    z = +1 g, Windows 8 z = -1 g; gravity-positive frames read +g on an axis pointing down,
    acceleration-positive frames -g). ``g`` sets the units (1.0 for g, 9.80665 for m/s²).
    """
    R = _arrays.as_matrices(R, "R")
    flat = frame.accelerometer_flat.astype(R.dtype) * R.dtype.type(g)
    return np.einsum("...ij,j->...i", R, flat)
