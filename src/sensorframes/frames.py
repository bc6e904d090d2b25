"""The coordinate systems as data: one table row per system, one implementation for all.

A :class:`Frame` row holds every convention that distinguishes the note's three systems (the
NOTES table, sections 1.2-1.5): the earth directions of the sensor axes when the device lies flat
pointing north, the accelerometer sign, the sign of a positive rotation, the Euler sequence,
which angle is the outer rotation, which angle is range-restricted and the compass rule. The
functions in ``euler``, ``ecompass``, ``conversion`` and ``conventions`` read these fields and
the public properties derived from them (``outer_axis``, ``middle_axis``, ``parity``,
``restricts_outer``, ``accelerometer_sign``, ``earth``); adding a fourth system is one more row
in :data:`FRAMES`, e.g. ``FRAMES["nwu"] = Frame("nwu", axes="NWU", accelerometer="acceleration")``.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np

from . import ecompass as _ecompass
from . import euler, fusion

AccelerometerSign = Literal["gravity", "acceleration"]
_DIRECTIONS = {"N": (0, 1), "S": (0, -1), "E": (1, 1), "W": (1, -1), "D": (2, 1), "U": (2, -1)}


def earth_axes(axes: str) -> np.ndarray:
    """3x3 matrix whose row n is the earth direction of axis n in (North, East, Down) terms.

    ``axes`` is three letters from N, S, E, W, U, D naming one horizontal pair each and one
    vertical, e.g. ``"NED"``, ``"ENU"``, ``"NWU"`` (case-insensitive). The set must be right-handed
    (x cross y = z, as N x E = D): a left-handed set such as ``"ESU"`` (E x S points down) is no
    rotation of any frame's axes, so it raises ``ValueError`` listing the right-handed sets one
    letter or one swap away (the determinant of the result is always +1).
    """
    if not isinstance(axes, str) or len(axes) != 3 or any(c not in _DIRECTIONS for c in axes.upper()):
        raise ValueError(f"axes must be three letters from N, S, E, W, U, D, got {axes!r}")
    rows = _rows(axes.upper())
    if sorted(np.flatnonzero(rows.any(axis=0))) != [0, 1, 2] or np.count_nonzero(rows) != 3:
        raise ValueError(f"axes {axes!r} must name each of north/south, east/west and up/down once")
    if np.linalg.det(rows) < 0:
        raise ValueError(f"axes {axes!r} are left-handed (x cross y = -z), so no rotation relates them to a "
                         f"frame; right-handed sets: {', '.join(_right_handed_neighbours(axes.upper()))} "
                         "(one axis reversed, or two axes swapped)")
    return rows


_OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E", "U": "D", "D": "U"}


def _rows(letters: str) -> np.ndarray:
    rows = np.zeros((3, 3))
    for n, letter in enumerate(letters):
        col, sign = _DIRECTIONS[letter]
        rows[n, col] = sign
    return rows


def _right_handed_neighbours(letters: str) -> list[str]:
    """The axis sets one change from a left-handed ``letters``: each axis reversed, then each pair swapped."""
    flipped = [letters[:n] + _OPPOSITE[letters[n]] + letters[n + 1:] for n in range(3)]
    swapped = []
    for a, b in ((0, 1), (0, 2), (1, 2)):
        s = list(letters)
        s[a], s[b] = s[b], s[a]
        swapped.append("".join(s))
    return flipped + swapped  # each changes the sign of the determinant once: all right-handed


@dataclasses.dataclass(frozen=True)
class Frame:
    """One coordinate system: its conventions as data, and the operations that read them.

    Attributes (the NOTES table):
        name: ``"ned"``, ``"android"``, ``"win8"``.
        axes: earth directions of the sensor x, y, z axes when flat pointing north (``"NED"``, ``"ENU"``).
        accelerometer: ``"gravity"`` (a still axis pointing down reads +1 g) or ``"acceleration"``
            (pointing up reads +1 g).
        rotation: +1 where a positive rotation is clockwise looking along +axis, -1 where it is
            anticlockwise (Android).
        sequence: axes of the outer and middle Euler rotations; yaw about z is always the last,
            ``R = R_outer R_middle R_z`` (global->sensor).
        outer: which angle, ``"roll"`` or ``"pitch"``, is the outer rotation; the other is the middle.
        restricted: the angle kept within ±90 degrees to pick one of the two Euler solutions.
        compass: +1 where compass heading ρ = ψ, -1 where ρ = 360 - ψ.
        title: a label for plots and reports, e.g. ``"Aerospace (NED)"``; default ``"<name> (<axes>)"``.
        section: the note's section describing the system (2, 3, 4), None for a user's row.

    Every field after ``axes`` has the default of the NED row (gravity-positive, clockwise, x then
    y, roll outer, pitch restricted, ρ = ψ). ``title`` and ``section`` are labels: two rows with the
    same conventions compare equal whatever their labels.
    """

    name: str
    axes: str
    accelerometer: AccelerometerSign = "gravity"
    rotation: int = +1
    sequence: str = "xy"
    outer: Literal["roll", "pitch"] = "roll"
    restricted: Literal["roll", "pitch"] = "pitch"
    compass: int = +1
    title: str = dataclasses.field(default="", compare=False)
    section: int | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self) -> None:
        earth_axes(self.axes)
        if not self.title:
            object.__setattr__(self, "title", f"{self.name} ({self.axes.upper()})")
        for label, value in (("rotation", self.rotation), ("compass", self.compass)):
            if value not in (1, -1):
                raise ValueError(f"{label} must be +1 or -1, got {value!r}")
        for label, value in (("outer", self.outer), ("restricted", self.restricted)):
            if value not in ("roll", "pitch"):
                raise ValueError(f"{label} must be 'roll' or 'pitch', got {value!r}")
        if self.accelerometer not in ("gravity", "acceleration"):
            raise ValueError(f"accelerometer must be 'gravity' or 'acceleration', got {self.accelerometer!r}")
        if len(self.sequence) != 2 or set(self.sequence) != {"x", "y"}:
            raise ValueError(f"sequence must be 'xy' or 'yx' (yaw about z last), got {self.sequence!r}")

    # -- derived constants the implementation reads ------------------------------------------
    @property
    def outer_axis(self) -> int:
        """Index (0 = x, 1 = y) of the axis of the outer Euler rotation, ``sequence[0]``."""
        return "xyz".index(self.sequence[0])

    @property
    def middle_axis(self) -> int:
        """Index (0 = x, 1 = y) of the axis of the middle Euler rotation, ``sequence[1]``."""
        return "xyz".index(self.sequence[1])

    @property
    def parity(self) -> int:
        """+1 for the sequence x, y, z (an even permutation), -1 for y, x, z."""
        return 1 if self.sequence == "xy" else -1

    @property
    def middle(self) -> str:
        """The angle of the middle rotation: the one of roll and pitch that is not :attr:`outer`."""
        return "pitch" if self.outer == "roll" else "roll"

    @property
    def restricts_outer(self) -> bool:
        """True where the outer angle is the one kept within ±90 degrees."""
        return self.restricted == self.outer

    @property
    def accelerometer_sign(self) -> float:
        """+1.0 for a gravity-positive accelerometer, -1.0 for an acceleration-positive one.

        A still reading is ``accelerometer_sign * g * down`` (down in sensor coordinates).
        """
        return 1.0 if self.accelerometer == "gravity" else -1.0

    @property
    def earth(self) -> np.ndarray:
        """Row n: the (North, East, Down) direction of sensor axis n at the identity orientation."""
        return earth_axes(self.axes)

    @property
    def accelerometer_flat(self) -> np.ndarray:
        """What a still accelerometer reads at the identity orientation, in g (section 1.2 table)."""
        return self.earth[:, 2] * self.accelerometer_sign

    def with_accelerometer(self, sign: AccelerometerSign) -> Frame:
        """The same frame with accelerometer readings ``"gravity"``- or ``"acceleration"``-positive."""
        return dataclasses.replace(self, accelerometer=sign)

    def __repr__(self) -> str:
        return f"Frame({self.name!r}, axes={self.axes!r}, accelerometer={self.accelerometer!r})"

    # -- Euler angles (euler.py) ---------------------------------------------------------------
    def matrix(self, roll, pitch, yaw) -> np.ndarray:
        """Global->sensor matrix ``(..., 3, 3)`` from Euler angles in degrees (Eq 2.2.5, 3.2.5, 4.2.5)."""
        return euler.matrix_from_angles(self, roll, pitch, yaw)

    def quaternion(self, roll, pitch, yaw) -> np.ndarray:
        """Scalar-first quaternion ``(..., 4)``, q0 >= 0, from Euler angles in degrees (Eq 2.3.6-9 ...)."""
        return euler.quaternion_from_angles(self, roll, pitch, yaw)

    def angles(self, R, continuous: bool = False, previous=None) -> euler.Angles:
        """:class:`Angles` (degrees) of global->sensor matrices; see :func:`euler.angles_from_matrix`."""
        return euler.angles_from_matrix(self, R, continuous=continuous, previous=previous)

    def angles_from_quaternion(self, q, continuous: bool = False, previous=None) -> euler.Angles:
        """:class:`Angles` (degrees) of scalar-first quaternions ``(..., 4)``."""
        return euler.angles_from_quaternion(self, q, continuous=continuous, previous=previous)

    def alternate(self, angles) -> euler.Angles:
        """The other Euler solution of the same orientation (Eq 2.5.1, 3.5.1, 4.5.1)."""
        return euler.alternate(self, angles)

    # -- orientation from sensors (ecompass.py) --------------------------------------------------
    def ecompass(self, accel, mag, **options) -> tuple[np.ndarray, np.ndarray]:
        """Tilt-compensated eCompass ``(R, inclination_deg)``; see :func:`ecompass.ecompass`."""
        return _ecompass.ecompass(self, accel, mag, **options)

    def tilt(self, accel, **options) -> np.ndarray:
        """Accelerometer-only orientation matrix ``(..., 3, 3)`` (global->sensor, yaw 0), not an angle.

        See :func:`ecompass.tilt`; the tilt angle from the vertical is ``self.angles(R).tilt`` (degrees).
        """
        return _ecompass.tilt(self, accel, **options)

    def mag_compass(self, mag, **options) -> np.ndarray:
        """Level magnetometer compass (device flat); see :func:`ecompass.mag_compass`."""
        return _ecompass.mag_compass(self, mag, **options)

    def gravity_reading(self, R, g: float = 1.0) -> np.ndarray:
        """What a still accelerometer reads at orientation R; see :func:`ecompass.gravity_reading`."""
        return _ecompass.gravity_reading(self, R, g)

    # -- gyro-aided fusion (fusion.py) -----------------------------------------------------------
    def fuse(self, gyro, accel, mag=None, **options) -> fusion.FusionResult:
        """Gyro-aided orientation (VQF or imufusion) in this frame's conventions; see :func:`fusion.fuse`.

        Readings ``(N, 3)`` are in this frame's sensor axes and accelerometer sign; the result's
        quaternions are global->sensor, scalar first, q0 >= 0, as :meth:`quaternion` means.
        """
        return fusion.fuse(self, gyro, accel, mag, **options)


NED = Frame("ned", axes="NED", accelerometer="gravity", rotation=+1, sequence="xy",
            outer="roll", restricted="pitch", compass=+1, title="Aerospace (NED)", section=2)
ANDROID = Frame("android", axes="ENU", accelerometer="acceleration", rotation=-1, sequence="xy",
                outer="pitch", restricted="roll", compass=+1, title="Android (ENU)", section=3)
WIN8 = Frame("win8", axes="ENU", accelerometer="gravity", rotation=+1, sequence="yx",
             outer="roll", restricted="roll", compass=-1, title="Windows 8 (ENU)", section=4)

FRAMES: dict[str, Frame] = {f.name: f for f in (NED, ANDROID, WIN8)}


def frame(name: str | Frame) -> Frame:
    """The frame called ``name`` (``"ned"``, ``"android"``, ``"win8"``; case-insensitive)."""
    if isinstance(name, Frame):
        return name
    try:
        return FRAMES[str(name).lower()]
    except KeyError:
        pass
    frames = ", ".join(f"{n!r} (sf.{n.upper()})" for n in FRAMES)
    try:
        earth_axes(str(name))
    except ValueError:
        raise ValueError(f"unknown frame {name!r}; the frames are {frames}") from None
    users = [f.name for f in FRAMES.values() if f.axes.upper() == str(name).upper()]
    raise ValueError(
        f"unknown frame {name!r}: {str(name).upper()!r} is axis letters (the earth directions of x, y, z), "
        f"not a frame; the frames are {frames}"
        + (f" ({' and '.join(users)} use {str(name).upper()} axes)" if users else "")
        + "; pass axis letters directly to convert_vector/convert_matrix, with src_sign/dst_sign for an "
        "accelerometer") from None
