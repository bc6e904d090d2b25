"""Android ``SensorManager`` conventions, with the same numbers, vectorised.

Android's matrices are **device->world** (``v_world = R @ v_device``, world axes East, North, Up),
row-major 3x3, and its angles are in radians: the transpose of this project's global->sensor
:data:`sensorframes.ANDROID` matrices (NOTES, "Conventions elsewhere"). :func:`to_frame` and
:func:`from_frame` convert between the two. Android readings are acceleration-positive (a phone
flat on a table reads z = +9.81 m/s²) and in µT, which is what the absolute thresholds of
:func:`get_rotation_matrix` assume.

:func:`get_orientation` is Android's modern ``getOrientation`` (azimuth about -z, pitch in
[-π/2, π/2], roll in [-π, π]); it is not the legacy ``Sensor.TYPE_ORIENTATION`` convention of the
note (section 3.5), which :func:`legacy_orientation` gives in degrees.

Everything takes and returns arrays of any leading shape, float32 kept, else float64. Where
Android would return ``false`` the outputs are NaN.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _arrays
from ..frames import ANDROID

FREE_FALL_GRAVITY = 9.81
"""Android's nominal gravity (m/s²) in ``getRotationMatrix``; free fall is ``|gravity| < 0.1 * 9.81``."""

MIN_FIELD_CROSS = 0.1
"""Android's threshold on ``|geomagnetic x gravity|`` (µT·m/s²) below which it returns false."""

_AXES = {"x": (0, 1.0), "-x": (0, -1.0), "y": (1, 1.0), "-y": (1, -1.0), "z": (2, 1.0), "-z": (2, -1.0)}


def get_rotation_matrix(gravity: ArrayLike, geomagnetic: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``SensorManager.getRotationMatrix``: ``(R, I)``, device->world and inclination matrices ``(..., 3, 3)``.

    Rows of R are East (``H = E x A`` normalised), North (``A x H``) and Up (``A`` normalised) in
    device coordinates. ``I`` rotates the field into the gravity-north plane:
    ``I = [[1, 0, 0], [0, c, s], [0, -s, c]]`` with ``c = E.M/|E|``, ``s = E.A/|E|``. Both are
    NaN where Android returns false: ``|gravity|² < 0.01 * 9.81²`` (free fall), ``|E x A| < 0.1``
    (weak field or field parallel to gravity), or non-finite input.

    Parameters
    ----------
    gravity : array_like, shape (..., 3)
        Accelerometer or gravity reading ``A`` in m/s², acceleration-positive (flat: z = +9.81),
        Android device axes.
    geomagnetic : array_like, shape (..., 3)
        Magnetometer reading ``E`` in µT, the same axes; broadcasts against ``gravity``.

    Returns
    -------
    R : numpy.ndarray, shape (..., 3, 3)
        Device->world (``v_world = R @ v_device``, world East, North, Up): the transpose of the
        :data:`sensorframes.ANDROID` global->sensor matrix (:func:`to_frame`).
    I : numpy.ndarray, shape (..., 3, 3)
        Android's inclination matrix (:func:`get_inclination`).
    """
    dtype = _arrays.result_dtype(gravity, geomagnetic)
    A = _arrays.as_vectors(gravity, "gravity", 3).astype(np.float64, copy=False)
    E = _arrays.as_vectors(geomagnetic, "geomagnetic", 3).astype(np.float64, copy=False)
    shape = _arrays.broadcast_shape(gravity=A.shape[:-1], geomagnetic=E.shape[:-1])
    A, E = np.broadcast_to(A, shape + (3,)), np.broadcast_to(E, shape + (3,))
    # inf or huge input (products overflow): NaN, marked bad below, without RuntimeWarnings
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        H = np.cross(E, A)
        nh, na, ne = _arrays.norm(H), _arrays.norm(A), _arrays.norm(E)
        bad = ~(na * na >= 0.01 * FREE_FALL_GRAVITY**2) | ~(nh >= MIN_FIELD_CROSS) | ~np.isfinite(ne)
        bad |= ~np.isfinite(nh) | ~np.isfinite(na)
        H = H / nh[..., None]
        A = A / na[..., None]
        M = np.cross(A, H)
        c = np.einsum("...i,...i->...", E, M) / ne
        s = np.einsum("...i,...i->...", E, A) / ne
    R = np.stack([H, M, A], axis=-2)
    inc = np.zeros(shape + (3, 3))
    inc[..., 0, 0] = 1.0
    inc[..., 1, 1] = c
    inc[..., 1, 2] = s
    inc[..., 2, 1] = -s
    inc[..., 2, 2] = c
    bad |= ~(_arrays.finite_rows(R, 2) & _arrays.finite_rows(inc, 2))
    R[bad] = np.nan
    inc[bad] = np.nan
    return R.astype(dtype, copy=False), inc.astype(dtype, copy=False)


def get_inclination(I: ArrayLike) -> np.ndarray:  # noqa: E741 (Android's name)
    """``SensorManager.getInclination``: ``atan2(I[1, 2], I[1, 1])`` in radians.

    Parameters
    ----------
    I : array_like, shape (..., 3, 3)
        Inclination matrices, as :func:`get_rotation_matrix` returns.

    Returns
    -------
    numpy.ndarray, shape (...)
        Radians, in (-π, π] (in [-π/2, π/2] for Android's own ``I``). Android's sign: negative when
        the field points below the horizon (northern hemisphere), the opposite of the inclination δ
        of :meth:`Frame.ecompass`. NaN where ``I`` has a non-finite element.
    """
    m = _arrays.as_matrices(I, "I")
    return np.where(_arrays.finite_rows(m, 2), np.arctan2(m[..., 1, 2], m[..., 1, 1]), np.nan).astype(m.dtype)


def get_orientation(R: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``SensorManager.getOrientation``: ``(azimuth, pitch, roll)`` in radians from device->world R.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Android device->world matrices (``v_world = R @ v_device``, East, North, Up), as
        :func:`get_rotation_matrix` returns; use :func:`from_frame` on a global->sensor matrix.

    Returns
    -------
    azimuth, pitch, roll : numpy.ndarray, shape (...)
        Radians. ``azimuth = atan2(R[0, 1], R[1, 1])`` in (-π, π] (the heading of the device y axis,
        positive towards east), ``pitch = asin(-R[2, 1])`` in [-π/2, π/2] (negative with the top
        raised), ``roll = atan2(-R[2, 0], R[2, 2])`` in (-π, π]. NaN in all three where R has a
        non-finite element.
    """
    R = _arrays.as_matrices(R, "R")
    bad = ~_arrays.finite_rows(R, 2)  # a non-finite element: NaN in all three angles
    with np.errstate(invalid="ignore"):
        azimuth = np.arctan2(R[..., 0, 1], R[..., 1, 1])
        pitch = np.arcsin(np.clip(-R[..., 2, 1], -1.0, 1.0))
        roll = np.arctan2(-R[..., 2, 0], R[..., 2, 2])
    return tuple(np.where(bad, np.nan, v).astype(R.dtype) for v in (azimuth, pitch, roll))


def get_angle_change(R: ArrayLike, prevR: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``SensorManager.getAngleChange``: ``(azimuth, pitch, roll)`` change in radians from ``prevR`` to ``R``.

    Android forms the rotation difference ``D = prevR.T @ R`` (the current device axes in the
    previous device frame) and reads it with the formulas of :func:`get_orientation`. So
    ``get_angle_change(R, R)`` is zero and ``get_angle_change(R, I)`` is ``get_orientation(R)``.

    Parameters
    ----------
    R, prevR : array_like, shape (..., 3, 3)
        Current and previous Android device->world matrices (as :func:`get_rotation_matrix`
        returns); they broadcast.

    Returns
    -------
    azimuth, pitch, roll : numpy.ndarray, shape (...)
        Radians (Android's indexes 0, 1, 2 of ``angleChange``): ``azimuth = atan2(D[0, 1], D[1, 1])``
        in (-π, π], ``pitch = asin(-D[2, 1])`` in [-π/2, π/2], ``roll = atan2(-D[2, 0], D[2, 2])`` in
        (-π, π]. Float32 stays float32; NaN in, NaN out.
    """
    dtype = _arrays.result_dtype(R, prevR)
    R = _arrays.as_matrices(R, "R", dtype)
    prevR = _arrays.as_matrices(prevR, "prevR", dtype)
    _arrays.broadcast_shape(R=R.shape[:-2], prevR=prevR.shape[:-2])
    # D[i, j] = sum_k prevR[k, i] R[k, j]: prevR transposed times R (Android computes 5 of the 9)
    D = np.einsum("...ki,...kj->...ij", prevR, R)
    return get_orientation(D)


def quaternion_from_vector(rv: ArrayLike) -> np.ndarray:
    """``SensorManager.getQuaternionFromVector``: ``(w, x, y, z)`` from a rotation-vector event.

    Parameters
    ----------
    rv : array_like, shape (..., 3), (..., 4) or (..., 5)
        Rotation-vector sensor event values (x, y, z[, w[, accuracy]]); without w,
        ``w = sqrt(1 - x² - y² - z²)``, or 0 where that is negative.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Scalar first, not normalised, w as given (no sign change): Android's device->world rotation
        (its matrix is :func:`rotation_matrix_from_vector`, by the usual active formula). It is the
        :data:`sensorframes.ANDROID` global->sensor quaternion of the same orientation (q0 >= 0 not
        enforced), read by the NOTES rule. NaN in all four where a component is non-finite.

    Raises
    ------
    ValueError
        ``rv`` has a last axis other than 3, 4 or 5.
    """
    rv = _arrays.as_real(rv, "rv")
    if rv.ndim < 1 or rv.shape[-1] not in (3, 4, 5):
        raise ValueError(f"rv must have shape (..., 3), (..., 4) or (..., 5), got shape {rv.shape}")
    v = rv[..., :3]
    if rv.shape[-1] >= 4:
        w = rv[..., 3]
    else:
        with np.errstate(over="ignore", invalid="ignore"):
            w2 = 1.0 - np.einsum("...i,...i->...", v, v)
        w = np.sqrt(np.where(w2 > 0, w2, 0.0))
    q = np.concatenate([w[..., None], v], axis=-1).astype(rv.dtype, copy=False)
    q[~_arrays.finite_rows(q, 1)] = np.nan  # a non-finite component: NaN in all four
    return q


def rotation_matrix_from_vector(rv: ArrayLike) -> np.ndarray:
    """``SensorManager.getRotationMatrixFromVector``: device->world matrix ``(..., 3, 3)``.

    Parameters
    ----------
    rv : array_like, shape (..., 3), (..., 4) or (..., 5)
        Rotation-vector event values, as for :func:`quaternion_from_vector`.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Device->world (``v_world = R @ v_device``, East, North, Up): the rotation matrix of the
        quaternion of :func:`quaternion_from_vector`, computed as Android does, without normalising
        it. NaN for a non-finite input or an overflowing element.
    """
    w, x, y, z = np.moveaxis(quaternion_from_vector(rv), -1, 0)  # NaN rows stay NaN in every element
    R = np.empty(w.shape + (3, 3), dtype=w.dtype)
    with np.errstate(over="ignore", invalid="ignore"):  # huge components: NaN below
        _fill_matrix(R, w, x, y, z)
    R[~_arrays.finite_rows(R, 2)] = np.nan
    return R


def _fill_matrix(R: np.ndarray, w, x, y, z) -> None:
    """Android's rotation matrix of the (unnormalised) quaternion (w, x, y, z), element by element."""
    R[..., 0, 0] = 1 - 2 * y * y - 2 * z * z
    R[..., 0, 1] = 2 * x * y - 2 * z * w
    R[..., 0, 2] = 2 * x * z + 2 * y * w
    R[..., 1, 0] = 2 * x * y + 2 * z * w
    R[..., 1, 1] = 1 - 2 * x * x - 2 * z * z
    R[..., 1, 2] = 2 * y * z - 2 * x * w
    R[..., 2, 0] = 2 * x * z - 2 * y * w
    R[..., 2, 1] = 2 * y * z + 2 * x * w
    R[..., 2, 2] = 1 - 2 * x * x - 2 * y * y


def remap_coordinate_system(R: ArrayLike, x: str, y: str) -> np.ndarray:
    """``SensorManager.remapCoordinateSystem(inR, X, Y)``: device->world R in new device axes.

    E.g. ``("x", "z")`` for a camera looking along the device's -z, ``("y", "-x")`` for a display in
    ``Surface.ROTATION_90``. The result is ``R @ S`` where column n of S is new axis n in old device
    coordinates.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Android device->world matrices.
    x, y : {"x", "-x", "y", "-y", "z", "-z"}
        Android's ``AXIS_X`` ... ``AXIS_MINUS_Z``: the axis onto which the device's x and y axes are
        mapped; the new z completes a right-handed set.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Device->world matrices in the new device axes; NaN where R has a non-finite element.

    Raises
    ------
    ValueError
        An unknown axis, or x and y on the same axis (where Android returns false).
    """
    R = _arrays.as_matrices(R, "R")
    if x not in _AXES or y not in _AXES:
        raise ValueError(f"axes must be one of {', '.join(_AXES)}, got x={x!r}, y={y!r}")
    (ix, sx), (iy, sy) = _AXES[x], _AXES[y]
    if ix == iy:
        raise ValueError(f"x and y must be different axes, got x={x!r}, y={y!r}")
    # old device axis 0 -> new axis ix (sign sx), old axis 1 -> new axis iy (sign sy)
    T = np.zeros((3, 3))  # rows: old axes in new coordinates
    T[0, ix] = sx
    T[1, iy] = sy
    T[2] = np.cross(T[0], T[1])  # right-handed: det T = +1, as Android's sign rule for Z
    # outR[:, new] = sum over old of inR[:, old] T[old, new]; T is the S of the docstring
    out = np.einsum("...ij,jk->...ik", R, T.astype(R.dtype))
    out[~_arrays.finite_rows(R, 2)] = np.nan  # a non-finite element: NaN in the whole matrix
    return out


def to_frame(R: ArrayLike) -> np.ndarray:
    """Android device->world matrices -> :data:`sensorframes.ANDROID` global->sensor matrices (transpose).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Android ``SensorManager`` matrices (``v_world = R @ v_device``, East, North, Up).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R.T``: global->sensor (``v_sensor = R @ v_global``) matrices of :data:`sensorframes.ANDROID`.
    """
    return np.swapaxes(_arrays.as_matrices(R, "R"), -1, -2)


def from_frame(R: ArrayLike) -> np.ndarray:
    """:data:`sensorframes.ANDROID` global->sensor matrices -> Android device->world matrices (transpose).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Global->sensor (``v_sensor = R @ v_global``) matrices of :data:`sensorframes.ANDROID`.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R.T``: Android ``SensorManager`` device->world matrices (``v_world = R @ v_device``).
    """
    return np.swapaxes(_arrays.as_matrices(R, "R"), -1, -2)


def legacy_orientation(R_frame: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Legacy ``Sensor.TYPE_ORIENTATION`` ``(azimuth, pitch, roll)`` in degrees (section 3.5).

    Parameters
    ----------
    R_frame : array_like, shape (..., 3, 3)
        :data:`sensorframes.ANDROID` global->sensor matrices (``v_sensor = R @ v_global``); use
        :func:`to_frame` on an Android ``SensorManager`` matrix.

    Returns
    -------
    azimuth, pitch, roll : numpy.ndarray, shape (...)
        Degrees, the note's Android Euler angles (Eq 3.2.5): azimuth = compass ρ = ψ in [0, 360),
        pitch θ about x in [-180, 180) positive when the z axis moves toward the y axis, roll φ about
        y in [-90, 90] positive when the x axis moves toward the z axis. NaN where R has a non-finite
        element.
    """
    a = ANDROID.angles(R_frame)
    return a.compass, a.pitch, a.roll
