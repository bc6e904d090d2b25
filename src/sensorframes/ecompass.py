"""eCompass: orientation from accelerometer and magnetometer readings, for any frame of the table.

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
The inclination's atan is the vectorised one of :mod:`sensorframes.kernels.fastmath` (no scalar libm
call): within 3.1e-14 degrees of the value in extended precision over 1e6 random readings, where
libm's ``arctan2`` on the same float64 steps is within 2.4e-14 (``python -m benchmarks.accuracy.fastmath``).
Every function is vectorised over any leading shape and keeps float32 as float32. The batch
kernel works block by block (``_fastmath.BLOCK`` samples: a block's inputs, its 9 output rows and
about 30 scratch rows stay in the CPU cache).

Degenerate samples give NaN in every output of that sample (never a silent identity matrix, which
is what the C reference returns): a NaN or infinite element, a zero or free-fall accelerometer
reading (``|a| < free_fall * g``), a zero field, or a field (anti)parallel to gravity (horizontal
part ``< min_horizontal * |m|``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays
from .kernels import backends as _backends
from .kernels import fastmath as _fastmath

if TYPE_CHECKING:
    from .frames import Frame

FREE_FALL = 0.1
"""Default free-fall threshold: a reading with ``|a| < FREE_FALL * g`` is treated as free fall."""

MIN_HORIZONTAL = 1e-3
"""Default: a field whose horizontal part is below ``MIN_HORIZONTAL * |m|`` (within about 0.06
degrees of the vertical) gives no heading."""

def _gravity(g: float) -> float:
    return _arrays.real_number(g, "g", low=0.0, low_open=True)


def _fraction(value: float, name: str) -> float:
    return _arrays.real_number(value, name, low=0.0, high=1.0, high_open=True)


def _down(frame: Frame, a: np.ndarray) -> np.ndarray:
    """Unit DOWN direction in sensor coordinates (unnormalised sign fixed by the frame)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return a * (frame.accelerometer_sign / _arrays.norm(a))[..., None]


def _accel_bad(a: np.ndarray, g: float, free_fall: float) -> np.ndarray:
    na = _arrays.norm(a)
    return ~np.isfinite(na) | ~(na > 0) | (na < free_fall * g)


def _basis_columns(frame: Frame) -> list[tuple[int, float]]:
    """For N, E and D in turn, ``(c, sign)``: column c of R is ``sign`` times that vector.

    Read from the frame's table row: ``frame.earth`` row c is the (N, E, D) direction of global
    axis c, one signed unit element per row (NED: columns N, E, D; ENU: E, N, -D).
    """
    columns = []
    for k in range(3):
        c = int(np.flatnonzero(frame.earth[:, k])[0])
        columns.append((c, float(frame.earth[c, k])))
    return columns


def _sum_rows(t: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out = t[0] + t[1] + t[2]`` in place (two adds beat ``np.add.reduce`` over axis 0)."""
    np.add(t[0], t[1], out=out)
    out += t[2]
    return out


def _ecompass_block(
    columns, sign: float, a, m, R, inclination, W, M, t, threshold: float, min_horizontal: float
) -> None:
    """:func:`ecompass` for one block of k samples, every operation in place.

    ``a``, ``m`` (k, 3) readings; ``R`` (k, 3, 3) and ``inclination`` (k,) are written. Scratch of
    the block's dtype: ``W`` (15, k) holds the matrix elements, element (r, c) in row 3r + c, so
    that the 9 rows go into R with one transposing copy (strided writes element by element cost
    about three times as much); rows 9-14 repeat rows 0-5, so ``W[c::3]`` is column c as the five
    rows (x, y, z, x, y), and a cross product is three whole-array operations on shifted views:
    ``u x v = u[1:4] v[2:5] - u[2:5] v[1:4]``. ``M`` (5, k) is the field in the same layout, ``t``
    (10, k) is scratch.

    With ``D = sign a/|a|`` the horizontal part of the field has the size of ``D x m`` and the
    direction of ``(D x m) x D``, so ``E = D x N = (D x m)/|D x m|`` and ``N = E x D``; no
    horizontal vector is formed. The vectors are computed already multiplied by their column
    signs (D' = sD D, ...), which turns ``E x D`` into ``±(E' x D')``. The inclination
    ``atan2(m.D, |D x m|)`` has a non-negative second argument and ``|m|`` at hand, so it is the
    half angle ``2 atan((m.D) / (|m| + |D x m|))``, whose argument is in [-1, 1]: the atan of
    :func:`sensorframes.kernels.fastmath.atan_core`, no libm call.
    """
    (cn, sn), (ce, se), (cd, sd) = columns
    north, east, down = W[cn::3], W[ce::3], W[cd::3]
    norm_a, c2, norm_c, m_down, w, field = t[:6]
    prod = t[6:9]
    np.copyto(M[:3], m.T)
    np.copyto(M[3:], M[:2])
    # D' = sD D = sD sign a / |a|
    np.copyto(down[:3], a.T)
    np.multiply(down[:3], down[:3], out=prod)
    np.sqrt(_sum_rows(prod, norm_a), out=norm_a)
    np.divide(sd * sign, norm_a, out=w)
    for row in down[:3]:
        row *= w
    np.copyto(down[3:], down[:2])
    # D' x m = sD (D x m), whose norm is that of the horizontal field
    np.multiply(down[1:4], M[2:5], out=east[:3])
    np.multiply(down[2:5], M[1:4], out=prod)
    east[:3] -= prod
    np.multiply(east[:3], east[:3], out=prod)
    np.sqrt(_sum_rows(prod, c2), out=norm_c)
    # m.D' = sD (m.D); |m|² = (m.D)² + |D x m|²
    np.multiply(M[:3], down[:3], out=prod)
    _sum_rows(prod, m_down)
    np.multiply(m_down, m_down, out=field)
    field += c2
    # inclination = atan2(m.D, |D x m|) = 2 atan((m.D) / (|m| + |D x m|)), atan odd: sD goes into the scale
    np.sqrt(field, out=w)
    w += norm_c
    np.divide(m_down, w, out=w)
    _fastmath.atan_core(w, prod[0], inclination, prod[1], 2.0 * sd * _arrays.RAD)
    np.clip(inclination, -90.0, 90.0, out=inclination)
    # E' = sE E = sE sD (D' x m) / |D' x m|
    np.divide(se * sd, norm_c, out=w)
    for row in east[:3]:
        row *= w
    np.copyto(east[3:], east[:2])
    # N' = sN (E x D) = sN sE sD (E' x D')
    u, v = (east, down) if sn * se * sd > 0 else (down, east)
    np.multiply(u[1:4], v[2:5], out=north[:3])
    np.multiply(u[2:5], v[1:4], out=prod)
    north[:3] -= prod
    np.copyto(R.reshape(-1, 9), W[:9].T)
    # degenerate samples: the horizontal part must exceed min_horizontal |m|, compared as squares
    # with |m|² = (m.D)² + |D x m|², and |a| >= free_fall g. Every non-finite input, a zero
    # accelerometer reading (D = 0/0) and a zero field fail one of the two, as NaN compares false:
    # an infinite field makes w -inf or NaN, a NaN or infinite accelerometer element makes D x m
    # NaN. Two reductions check a whole block (NaN propagates through min); the masks are built
    # only for a block that fails them.
    np.multiply(field, min_horizontal * min_horizontal, out=w)
    np.subtract(c2, w, out=w)
    if not (w.min() > 0.0 and norm_a.min() >= threshold):
        bad = ~((w > 0.0) & (norm_a >= threshold))
        R[bad] = np.nan
        inclination[bad] = np.nan


def ecompass(
    frame: Frame,
    accel: ArrayLike,
    mag: ArrayLike,
    *,
    g: float = 1.0,
    free_fall: float = FREE_FALL,
    min_horizontal: float = MIN_HORIZONTAL,
) -> tuple[np.ndarray, np.ndarray]:
    """Tilt-compensated 6-DOF eCompass: ``(R, inclination)`` from accelerometer and magnetometer.

    The reference's ``feCompassNED/Android/Win8``. Degenerate samples give NaN in both outputs: any
    NaN or infinite element, ``|a| == 0`` or ``|a| < free_fall * g`` (free fall), ``|m| == 0``, or
    a horizontal field part below ``min_horizontal * |m|`` (field parallel or antiparallel to
    gravity, no heading). Computed block by block, in place (:func:`_ecompass_block`), in the
    dtype of the result: float32 readings are computed in float32 (headings within about 1e-4
    degrees of float64).

    Parameters
    ----------
    frame : Frame
        The coordinate system of the readings and of the result.
    accel, mag : array_like, shape (..., 3)
        Accelerometer and magnetometer readings in the frame's sensor axes, the accelerometer with
        the frame's sign (``frame.accelerometer``; use ``frame.with_accelerometer`` for data of the
        other sign); any consistent units (e.g. g and uT); they broadcast against each other.
    g : float
        One gravity in the units of ``accel``, finite and > 0, e.g. 1.0 (default) for g,
        ``sensorframes.units.STANDARD_GRAVITY`` for m/s².
    free_fall : float
        ``|a| < free_fall * g`` is free fall; in [0, 1) (default :data:`FREE_FALL`, 0.1).
    min_horizontal : float
        A horizontal field part below ``min_horizontal * |m|`` gives no heading; in [0, 1)
        (default :data:`MIN_HORIZONTAL`, 1e-3: within about 0.06 degrees of the vertical).

    Returns
    -------
    R : numpy.ndarray, shape (..., 3, 3)
        Global->sensor orientation matrix (``v_sensor = R @ v_global``) of ``frame``, relative to
        magnetic north; its angles are ``frame.angles(R)`` (sections 2.6, 3.6, 4.6).
    inclination : numpy.ndarray, shape (...)
        Geomagnetic inclination δ in degrees, ``atan2(m.D, |m_horizontal|)`` in [-90, 90], positive
        when the field points below the horizon.

    Raises
    ------
    TypeError, ValueError
        ``g``, ``free_fall`` or ``min_horizontal`` not a number or outside its range (named).
    """
    threshold = _fraction(free_fall, "free_fall") * _gravity(g)
    min_horizontal = _fraction(min_horizontal, "min_horizontal")
    dtype = _arrays.result_dtype(accel, mag)
    a = _arrays.as_vectors(accel, "accel", 3, dtype)
    m = _arrays.as_vectors(mag, "mag", 3, dtype)
    shape = _arrays.broadcast_shape(accel=a.shape[:-1], mag=m.shape[:-1])
    # a broadcast reading (e.g. one accelerometer vector for many fields) stays a stride-0 view
    a = np.broadcast_to(a, shape + (3,)).reshape(-1, 3)
    m = np.broadcast_to(m, shape + (3,)).reshape(-1, 3)
    n = a.shape[0]
    R = np.empty((n, 3, 3), dtype=dtype)
    inclination = np.empty(n, dtype=dtype)
    size = min(n, _fastmath.BLOCK)
    W = np.empty((15, size), dtype=dtype)
    M = np.empty((5, size), dtype=dtype)
    t = np.empty((9, size), dtype=dtype)
    columns = _basis_columns(frame)
    sign = frame.accelerometer_sign
    if _backends.backend_for(n, auto=dtype == np.float64) == "numba":  # the same steps, compiled per sample
        _backends.ecompass(columns, sign, a, m, R, inclination, threshold, min_horizontal)
        return R.reshape(shape + (3, 3)), inclination.reshape(shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        for lo in range(0, n, _fastmath.BLOCK):
            hi = min(n, lo + _fastmath.BLOCK)
            k = hi - lo
            Wk, Mk, tk = (W, M, t) if k == size else (W[:, :k], M[:, :k], t[:, :k])
            _ecompass_block(
                columns, sign, a[lo:hi], m[lo:hi], R[lo:hi], inclination[lo:hi], Wk, Mk, tk, threshold, min_horizontal
            )
    return R.reshape(shape + (3, 3)), inclination.reshape(shape)


def tilt_matrix(frame: Frame, accel: ArrayLike, *, g: float = 1.0, free_fall: float = FREE_FALL) -> np.ndarray:
    """Accelerometer-only orientation matrix ``R`` ``(..., 3, 3)``, not an angle (the reference's ``f3DOFTilt*``).

    The accelerometer fixes the vertical only, so R's z column (the frame's global z axis seen from
    the sensor) comes from it and the undetermined yaw is set to 0 in the frame's own convention.
    The tilt angle from the vertical is ``frame.angles(R).tilt`` (degrees).

    Parameters
    ----------
    frame : Frame
        The coordinate system of the reading and of the result.
    accel : array_like, shape (..., 3)
        Accelerometer readings in the frame's sensor axes, with the frame's accelerometer sign, in
        any units.
    g, free_fall : float
        As in :func:`ecompass`: one gravity in the units of ``accel`` (finite, > 0; default 1.0)
        and the free-fall fraction (in [0, 1); default 0.1).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Global->sensor ``R`` (``v_sensor = R @ v_global``): ``frame.angles(tilt_matrix(a))`` has
        yaw 0 and roll and pitch in the frame's ranges (the Windows 8 result uses its restricted
        roll branch, -90 <= roll < 90). A NaN, infinite, zero or free-fall reading gives NaN.

    Raises
    ------
    TypeError, ValueError
        ``g`` or ``free_fall`` not a number or outside its range (named).
    """
    g, free_fall = _gravity(g), _fraction(free_fall, "free_fall")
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
        ycol = ycol / _arrays.norm(ycol)[..., None]
    xcol = np.cross(ycol, zcol)
    provisional = np.stack([xcol, ycol, zcol], axis=-1)
    bad = _accel_bad(a, g, free_fall)
    provisional[bad] = np.nan
    angles = frame.angles(provisional)
    R = frame.matrix(angles.roll, angles.pitch, np.zeros_like(angles.roll))
    return R.astype(dtype, copy=False)


def mag_compass(frame: Frame, mag: ArrayLike, *, min_horizontal: float = MIN_HORIZONTAL) -> np.ndarray:
    """Level (flat) magnetometer eCompass ``(..., 3, 3)`` (the reference's ``f3DOFMagnetometerMatrix*``).

    The device is assumed to lie flat (sensor z vertical, as at the identity orientation):
    :func:`ecompass` with the accelerometer reading of a flat device.

    Parameters
    ----------
    frame : Frame
        The coordinate system of the reading and of the result.
    mag : array_like, shape (..., 3)
        Magnetometer readings in the frame's sensor axes, any units.
    min_horizontal : float
        As in :func:`ecompass`, in [0, 1) (default :data:`MIN_HORIZONTAL`, 1e-3).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Global->sensor ``R`` (``v_sensor = R @ v_global``), a pure yaw rotation about z that points
        the frame's global north axis along the field's component in the sensor x-y plane. A field
        with no horizontal part (below ``min_horizontal * |m|``), a zero field or a NaN/infinite
        element gives NaN.
    """
    m = _arrays.as_vectors(mag, "mag", 3)
    flat = frame.accelerometer_flat.astype(m.dtype)
    R, _ = ecompass(frame, flat, m, min_horizontal=min_horizontal)
    return R


def gravity_reading(frame: Frame, R: ArrayLike, *, g: float = 1.0) -> np.ndarray:
    """What a still accelerometer reads ``(..., 3)`` at global->sensor orientation ``R`` ``(..., 3, 3)``.

    Parameters
    ----------
    frame : Frame
        The coordinate system (its flat accelerometer reading).
    R : array_like, shape (..., 3, 3)
        Global->sensor matrices (``v_sensor = R @ v_global``) of ``frame``.
    g : float
        Sets the units: one gravity, finite and > 0: 1.0 (default) for g,
        ``sensorframes.units.STANDARD_GRAVITY`` for m/s².

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``g * R @ d`` where ``d`` is the flat reading of the frame (section 1.2 table: NED and
        Android z = +1 g, Windows 8 z = -1 g; gravity-positive frames read +g on an axis pointing
        down, acceleration-positive frames -g). A matrix with a NaN or infinite element gives NaN in
        all three components.

    Raises
    ------
    TypeError, ValueError
        ``g`` is not a number (``"1"``, ``True``) or not finite and > 0.
    """
    g = _gravity(g)
    R = _arrays.as_matrices(R, "R")
    flat = frame.accelerometer_flat.astype(R.dtype) * R.dtype.type(g)
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.einsum("...ij,j->...i", R, flat)
    out[~(_arrays.finite_rows(R, 2) & _arrays.finite_rows(out, 1))] = np.nan  # NaN in all three
    return out

