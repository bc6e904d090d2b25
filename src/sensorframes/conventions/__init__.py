"""Orientation conventions as data: the note's frames and the APIs that users bring.

A :class:`Convention` says how another API writes the orientation of one of the frames in
:data:`sensorframes.FRAMES`: whether its matrix is the transpose of the frame's global->sensor
matrix (a device->world or sensor->world matrix), whether its quaternion is the conjugate of the
project's, the default quaternion order (scalar first ``"wxyz"`` or last ``"xyzw"``) and whether
it has Euler angles (only the frames themselves do). :func:`conventions` is built live from
``FRAMES`` (one plain entry per row, so a row added at run time appears) plus:

* ``"android-sm"``: Android ``SensorManager`` (:mod:`sensorframes.android`): the device->world
  matrix of ``getRotationMatrix`` (``R.T`` of the android frame) and the quaternion of
  ``getQuaternionFromVector``, whose active matrix is that device->world matrix, so its numbers
  are the project's android quaternion;
* ``"windows"``: Windows ``OrientationSensor`` (:mod:`sensorframes.windows`): sensor->world matrix
  ``R.T`` and quaternion ``conj(q)`` of the win8 frame;
* ``"scipy"``: SciPy ``Rotation`` of the NED orientation, ``Rotation.from_matrix(R.T)``
  (:mod:`sensorframes.conventions.scipy`): matrix ``R.T`` and the project's NED quaternion
  numbers, scalar last by default.

:func:`to_matrix` and :func:`from_matrix` go between a convention's numbers and the global->sensor
matrix of its frame; :func:`sensorframes.convert_matrix` then moves between frames.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np

from .. import _arrays
from ..euler import Angles
from ..frames import FRAMES, Frame
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix

Representation = Literal["quaternion", "matrix", "euler"]
REPRESENTATIONS = ("quaternion", "matrix", "euler")
ORDERS = ("wxyz", "xyzw")


@dataclasses.dataclass(frozen=True)
class Convention:
    """How one API writes the orientation of the frame ``frame_name``.

    Attributes:
        name: the registry key, e.g. ``"ned"``, ``"android-sm"``.
        frame_name: the row of :data:`sensorframes.FRAMES` whose orientation the numbers describe.
        transposed: its matrix is ``R.T`` (device/sensor->world) of the frame's global->sensor ``R``.
        conjugated: its quaternion is ``conj(q)`` of the project's ``q`` (W >= 0 kept).
        default_order: quaternion component order, ``"wxyz"`` (scalar first) or ``"xyzw"``.
        euler: True where it has Euler angles (the frame's own roll, pitch, yaw in degrees).
        description: one line for help texts.
    """

    name: str
    frame_name: str
    transposed: bool = False
    conjugated: bool = False
    default_order: Literal["wxyz", "xyzw"] = "wxyz"
    euler: bool = True
    description: str = ""

    @property
    def frame(self) -> Frame:
        """The frame row, looked up in :data:`sensorframes.FRAMES` now."""
        try:
            return FRAMES[self.frame_name]
        except KeyError:
            raise ValueError(f"convention {self.name!r}: no frame {self.frame_name!r} in FRAMES") from None


_APIS = (
    Convention("android-sm", "android", transposed=True, euler=False,
               description="Android SensorManager: device->world matrix R.T, rotation-vector quaternion (= android q)"),
    Convention("windows", "win8", transposed=True, conjugated=True, euler=False,
               description="Windows OrientationSensor: sensor->world matrix R.T and quaternion conj(q) of win8"),
    Convention("scipy", "ned", transposed=True, default_order="xyzw", euler=False,
               description="SciPy Rotation.from_matrix(R.T) of NED: matrix R.T, the NED quaternion scalar last"),
)


def conventions() -> dict[str, Convention]:
    """Every convention by name: one per row of :data:`sensorframes.FRAMES` (read now), then the APIs."""
    out = {
        f.name: Convention(f.name, f.name, description=f"{f.title}: global->sensor R, quaternion q0 >= 0, Euler angles")
        for f in FRAMES.values()
    }
    out.update((c.name, c) for c in _APIS)
    return out


def convention(name: str | Convention) -> Convention:
    """The convention called ``name`` (case-insensitive); ``ValueError`` listing the names otherwise."""
    if isinstance(name, Convention):
        return name
    table = conventions()
    try:
        return table[str(name).lower()]
    except KeyError:
        raise ValueError(f"unknown convention {name!r}; expected one of {', '.join(table)}") from None


def _checked(conv, representation: str, order: str | None) -> tuple[Convention, str]:
    conv = convention(conv)
    if representation not in REPRESENTATIONS:
        raise ValueError(f"representation must be one of {', '.join(REPRESENTATIONS)}, got {representation!r}")
    if representation == "euler" and not conv.euler:
        raise ValueError(f"convention {conv.name!r} has no Euler angles (only the frames do: "
                         f"{', '.join(FRAMES)})")
    order = conv.default_order if order is None else order
    if order not in ORDERS:
        raise ValueError(f"quaternion order must be one of {', '.join(ORDERS)}, got {order!r}")
    return conv, order


def to_matrix(conv: str | Convention, values, representation: Representation, order: str | None = None) -> np.ndarray:
    """Global->sensor matrices ``(..., 3, 3)`` of the convention's frame from its numbers.

    Parameters
    ----------
    conv : a :class:`Convention` or its name.
    values : ``(..., 4)`` quaternions in ``order`` (default ``conv.default_order``), ``(..., 9)``
        row-major or ``(..., 3, 3)`` matrices, or ``(..., 3)`` Euler angles (roll, pitch, yaw in
        degrees, the frame's own convention).
    representation : ``"quaternion"``, ``"matrix"`` or ``"euler"``.

    Returns
    -------
    R : global->sensor matrices (``v_sensor = R @ v_global``) of ``conv.frame``.
    """
    conv, order = _checked(conv, representation, order)
    if representation == "quaternion":
        q = _arrays.as_vectors(values, "values", 4)
        if order == "xyzw":
            q = q[..., [3, 0, 1, 2]]
        if conv.conjugated:
            q = q * np.array([1, -1, -1, -1], dtype=q.dtype)
        return matrix_from_quaternion(q)
    if representation == "matrix":
        v = _arrays.as_real(values, "values")
        if v.ndim >= 1 and v.shape[-1] == 9:
            v = v.reshape(v.shape[:-1] + (3, 3))
        R = _arrays.as_matrices(v, "values")
        return np.swapaxes(R, -1, -2) if conv.transposed else R
    a = _arrays.as_vectors(values, "values", 3)
    return conv.frame.matrix(a[..., 0], a[..., 1], a[..., 2])


def from_matrix(conv: str | Convention, R, representation: Representation, order: str | None = None,
                continuous: bool = False, previous=None) -> np.ndarray | Angles:
    """The convention's numbers for global->sensor matrices ``R (..., 3, 3)`` of its frame.

    The inverse of :func:`to_matrix`: quaternions ``(..., 4)`` in ``order`` (default
    ``conv.default_order``; the project's q0 >= 0, or W >= 0 for a conjugated convention),
    matrices ``(..., 3, 3)`` (transposed where the convention is), or for ``"euler"`` the frame's
    :class:`~sensorframes.Angles` (``continuous`` and ``previous`` as in ``Frame.angles``). A matrix that
    is not a rotation has no quaternion (NaN, as :func:`sensorframes.quaternion_from_matrix`).
    """
    conv, order = _checked(conv, representation, order)
    R = _arrays.as_matrices(R, "R")
    if representation == "euler":
        return conv.frame.angles(R, continuous=continuous, previous=previous)
    if representation == "matrix":
        return np.swapaxes(R, -1, -2) if conv.transposed else R
    q = quaternion_from_matrix(R)
    if conv.conjugated:
        q[..., 1:] *= -1
    return q[..., [1, 2, 3, 0]] if order == "xyzw" else q


AGREEMENT_ATOL = 1e-3
"""Largest element difference of two matrices that still agree: about 0.06 degrees, above the
rounding of angles written with six significant digits, far below any two frames' disagreement."""


def agreeing_conventions(values, representation: Representation, angles, order: str | None = None,
                         share: float = 0.99) -> tuple[str, ...]:
    """The conventions with Euler angles in which ``values`` and ``angles`` are the same orientations.

    A table that holds an orientation twice (a quaternion or matrix beside its own roll, pitch and
    yaw, as ``sensorframes orient`` writes them) says its convention: in the right frame the Euler
    angles' matrix (``frame.matrix``, the note's equations) equals the quaternion's or matrix's, row by
    row; in another frame's Euler sequence it does not. A convention agrees when at least ``share``
    of the rows where both are finite agree to :data:`AGREEMENT_ATOL`; no finite row, no agreement.

    Parameters
    ----------
    values : ``(n, 4)`` quaternions (``order``) or ``(n, 9)`` / ``(n, 3, 3)`` matrices.
    representation : ``"quaternion"`` or ``"matrix"``.
    angles : ``(n, 3)`` roll, pitch, yaw in degrees.
    """
    if representation == "euler":
        raise ValueError("representation must be 'quaternion' or 'matrix': Euler angles alone do not say their frame")
    a = _arrays.as_vectors(angles, "angles", 3)
    out = []
    for name, conv in conventions().items():
        if not conv.euler:
            continue
        with np.errstate(invalid="ignore"):
            R = to_matrix(conv, values, representation, order)
            E = to_matrix(conv, a, "euler")
        finite = np.isfinite(R).all(axis=(-2, -1)) & np.isfinite(E).all(axis=(-2, -1))
        if not finite.any():
            continue
        close = np.abs(R[finite] - E[finite]).max(axis=(-2, -1)) <= AGREEMENT_ATOL
        if close.mean() >= share:
            out.append(name)
    return tuple(out)


__all__ = ["AGREEMENT_ATOL", "ORDERS", "REPRESENTATIONS", "Convention", "agreeing_conventions", "convention",
           "conventions", "from_matrix", "to_matrix"]
