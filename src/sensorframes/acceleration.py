"""Linear and earth-frame acceleration: the accelerometer with gravity removed, from an orientation (NumPy only).

An accelerometer reads specific force. With ``R`` the global->sensor matrix, ``d`` the frame's down
direction in its earth axes, ``g`` one standard gravity (``sensorframes.units.STANDARD_GRAVITY``) and
``a`` the sensor's kinematic acceleration (earth axes), a reading is ``s * R @ (g d - a)`` where ``s``
is the frame's :attr:`~sensorframes.Frame.
accelerometer_sign` (+1 gravity-positive: a still axis pointing down reads +1 g; -1 acceleration-positive).
So, with :meth:`~sensorframes.Frame.gravity_reading` (``s g R d``, what a still accelerometer reads),

    linear = R @ a = -s * (reading - gravity_reading(R)),        earth = a = R.T @ linear,

both in m/s² and with the kinematic sign whatever the frame's accelerometer convention: zero at rest, and
a device accelerating north shows +north in ``earth`` (the frame's earth axes: N, E, D for ``ned``; E, N, U
for ``android`` and ``win8``). ``|linear| == |earth|`` row by row (R is a rotation).

Anchor: x-io Fusion's ``FusionAhrsGetLinearAcceleration`` / ``FusionAhrsGetEarthAcceleration`` (imufusion
``Ahrs.get_linear_acceleration`` / ``get_earth_acceleration``, acceleration-positive, in g, NWU axes) give
the same numbers divided by g for the same orientation (``tests/test_acceleration.py``).
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays, frames
from .quaternion import matrix_from_quaternion
from .units import ACCELERATION, REQUIRED, STANDARD_GRAVITY, units_choice

__all__ = ["LinearAcceleration", "linear_acceleration"]

_ACCEL_MS2 = {u: ACCELERATION.factor(u, "m/s^2") for u in ACCELERATION.units}  # input unit -> m/s^2


class LinearAcceleration(NamedTuple):
    """Acceleration with gravity removed, kinematic sign, in m/s².

    Attributes
    ----------
    linear : numpy.ndarray, shape (..., 3)
        In the frame's sensor axes.
    earth : numpy.ndarray, shape (..., 3)
        In the frame's earth axes (``frame.axes``: NED for ``ned``, ENU for ``android`` and ``win8``).
    """

    linear: np.ndarray
    earth: np.ndarray


def linear_acceleration(frame: frames.Frame | str, quaternion: ArrayLike, accel: ArrayLike, *,
                        accel_units: Literal["g", "m/s^2"] = REQUIRED) -> LinearAcceleration:
    """Linear (sensor axes) and earth-frame acceleration, gravity removed, from orientations and readings.

    Parameters
    ----------
    frame : Frame or str
        The frame of the quaternions and readings (a :class:`~sensorframes.Frame` or a name of
        :data:`~sensorframes.FRAMES`); its ``accelerometer`` sign convention is that of ``accel``.
    quaternion : array_like, shape (..., 4)
        Global->sensor orientations in the frame's earth axes, scalar first, any sign and non-zero norm
        (e.g. ``frame.fuse(...).quaternion``).
    accel : array_like, shape (..., 3)
        Accelerometer in the frame's sensor axes and sign convention, in ``accel_units``; broadcasts
        against ``quaternion``'s leading shape.
    accel_units : {"g", "m/s^2"}, required
        The accelerometer's units; there is no default (a g default read a phone's m/s² at rest as
        86 m/s² of acceleration). 1 g = ``sensorframes.units.STANDARD_GRAVITY`` m/s².

    Returns
    -------
    LinearAcceleration
        ``(linear, earth)``, each ``(..., 3)`` float64 in m/s², kinematic sign (a device accelerating north
        shows +north in ``earth``; the frame's accelerometer sign does not change it), zero at rest. NaN in
        every element of a row (``linear`` and ``earth``) whose quaternion is zero or not finite or whose
        reading has an element that is not finite (never an infinity, never a finite value beside a NaN).

    Raises
    ------
    ValueError
        Shapes that are not (..., 4) and (..., 3) or do not broadcast; unknown ``accel_units`` or frame.
    TypeError
        Non-numeric input; ``accel_units`` not given.
    """
    fr = frames.frame(frame)
    units = units_choice(accel_units, tuple(_ACCEL_MS2), "accel_units")
    q = _arrays.as_vectors(quaternion, "quaternion", 4, np.dtype(np.float64))
    a = _arrays.as_vectors(accel, "accel", 3, np.dtype(np.float64))
    R = matrix_from_quaternion(q)
    with np.errstate(invalid="ignore", over="ignore"):
        linear = -fr.accelerometer_sign * (a * _ACCEL_MS2[units] - fr.gravity_reading(R, g=STANDARD_GRAVITY))
        earth = np.einsum("...ji,...j->...i", R, linear)
        # a row with any non-finite input (or an overflow) is NaN whole: an infinite reading gave -inf and zeros
        bad = ~(np.isfinite(linear).all(-1) & np.isfinite(earth).all(-1) & np.isfinite(a).all(-1)
                & np.isfinite(q).all(-1))
    if bad.any():
        linear = np.where(bad[..., None], np.nan, linear)
        earth = np.where(bad[..., None], np.nan, earth)
    return LinearAcceleration(linear, earth)
