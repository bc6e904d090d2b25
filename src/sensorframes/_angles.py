"""Angle rules written once: wrapping, the frames' ranges, the other Euler solution, the compass.

Every frame keeps yaw in [0, 360); the range-restricted angle (``frame.restricted``) in [-90, 90)
and the other of roll/pitch in [-180, 180) (NOTES table). The two Euler solutions of one
orientation are (outer, middle, yaw) and (outer + 180, 180 - middle, yaw + 180) (Eq 2.5.1, 3.5.1,
4.5.1, in the frame's outer/middle terms). The compass heading is ρ = ψ where ``frame.compass``
is +1 and ρ = 360 - ψ (mod 360) where it is -1 (Eq 2.6.4, 3.6.4, 4.6.8).

The helpers come in three kinds: array functions (any values), in-place functions for the block
kernels (values already within one turn of the range), and scalar functions for single samples.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .frames import Frame


# -- wrapping ----------------------------------------------------------------------------------
def wrap180(x) -> np.ndarray:
    """Angles in degrees (any values) into [-180, 180)."""
    x = np.mod(x + 180.0, 360.0) - 180.0
    return np.where(x >= 180.0, x - 360.0, x)  # rounding can land exactly on +180


def wrap360(x) -> np.ndarray:
    """Angles in degrees (any values) into [0, 360)."""
    x = np.mod(x, 360.0)
    return np.where(x >= 360.0, x - 360.0, x) + 0.0  # tiny negatives round up to 360; -0.0 becomes 0.0


def wrap360_in_place(v: np.ndarray, tb: np.ndarray, w: np.ndarray) -> None:
    """Degrees in [-360, 360) into [0, 360), exactly (values already in range do not move).

    ``tb`` (bool) and ``w`` (the dtype of ``v``) are scratch of the shape of ``v``.
    """
    np.less(v, 0.0, out=tb)
    np.multiply(tb, 360.0, out=w)
    v += w  # also turns -0.0 into 0.0
    np.greater_equal(v, 360.0, out=tb)  # a tiny negative + 360 rounds to 360
    if tb.any():
        v[tb] -= 360.0


def wrap180_in_place(v: np.ndarray, tb: np.ndarray) -> None:
    """Degrees in [-180, 180] into [-180, 180): only +180 moves. ``tb`` is bool scratch."""
    np.greater_equal(v, 180.0, out=tb)
    if tb.any():
        v[tb] -= 360.0


def wrap180_one(v: float) -> float:
    """A degree value in [-180, 180] into [-180, 180): only +180 moves."""
    return v - 360.0 if v >= 180.0 else v


def wrap360_one(v: float) -> float:
    """A degree value in [-360, 360) into [0, 360) (-0.0 becomes 0.0)."""
    if v < 0.0:
        v += 360.0
    if v >= 360.0:
        v -= 360.0
    return v + 0.0


# -- the other solution, the ranges ---------------------------------------------------------------
def other_solution(outer, middle, yaw):
    """The other Euler solution of the same orientation, unwrapped: (outer + 180, 180 - middle, yaw + 180)."""
    return outer + 180.0, 180.0 - middle, yaw + 180.0


def other_solution_below_90(outer, middle, yaw):
    """For a restricted outer angle that rounding carried to >= 90: the other solution, in range.

    ``outer`` in [90, 180), ``middle`` in [-180, 180) and ``yaw`` in [0, 360) become
    ``outer - 180`` in [-90, 0), ``180 - middle`` in [-180, 180) and ``yaw + 180`` in [0, 360)
    (one wrap each, so the values stay exact). Works on floats and on arrays.
    """
    middle = 180.0 - middle
    yaw = yaw + 180.0
    if isinstance(middle, float):
        return outer - 180.0, wrap180_one(middle), (yaw - 360.0 if yaw >= 360.0 else yaw)
    return outer - 180.0, np.where(middle >= 180.0, middle - 360.0, middle), np.where(yaw >= 360.0, yaw - 360.0, yaw)


def ranges_in_place(frame: Frame, outer: np.ndarray, middle: np.ndarray, yaw: np.ndarray, tb, w) -> None:
    """The range rule in place, for the natural solution of an extraction (degrees).

    On entry ``outer`` and ``middle`` are in [-180, 180] (in [-90, 90] for a restricted outer
    angle) and ``yaw`` in [-180, 180]; on exit yaw is in [0, 360), the restricted angle in
    [-90, 90) and the other in [-180, 180). Degree conversion can round a restricted value just
    under 90 up to 90: the other solution is taken there. ``tb`` (bool) and ``w`` are scratch.
    """
    wrap360_in_place(yaw, tb, w)
    if frame.restricts_outer:
        wrap180_in_place(middle, tb)
        np.greater_equal(outer, 90.0, out=tb)
        if tb.any():
            outer[tb], middle[tb], yaw[tb] = other_solution_below_90(outer[tb], middle[tb], yaw[tb])
    else:
        wrap180_in_place(outer, tb)


def ranges_one(frame: Frame, outer: float, middle: float, yaw: float) -> tuple[float, float, float]:
    """:func:`ranges_in_place` for one sample of Python floats."""
    yaw = wrap360_one(yaw)
    if frame.restricts_outer:
        middle = wrap180_one(middle)
        if outer >= 90.0:
            outer, middle, yaw = other_solution_below_90(outer, middle, yaw)
    else:
        outer = wrap180_one(outer)
    return outer, middle, yaw


# -- compass -----------------------------------------------------------------------------------------
def compass(frame: Frame, yaw, continuous: bool = False):
    """Compass heading ρ (degrees) from yaw ψ in [0, 360) (floats or arrays).

    ρ = ψ (``frame.compass`` +1) or ρ = -ψ mod 360 = 360 - ψ, with 0 for ψ = 0 (-1). With
    ``continuous`` (unwrapped traces) ρ = ±ψ without wrapping.
    """
    if frame.compass > 0:
        return yaw
    if continuous:
        return -yaw
    rho = 360.0 - yaw
    if isinstance(rho, float):
        return rho - 360.0 if rho >= 360.0 else rho
    return np.where(rho >= 360.0, rho - 360.0, rho)
