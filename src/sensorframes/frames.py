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
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from . import ecompass as _ecompass
from . import euler
from ._axes import earth_axes
from .orient import fusion
from .orient.fusion import REQUIRED, AccelUnits, FusedMethod, GyroUnits

AccelerometerSign = Literal["gravity", "acceleration"]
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
        """The same frame with accelerometer readings ``"gravity"``- or ``"acceleration"``-positive.

        Parameters
        ----------
        sign : {"gravity", "acceleration"}
            ``"gravity"``: a still axis pointing down reads +1 g; ``"acceleration"`` (specific force,
            as PX4, ROS, x-io): a still axis pointing up reads +1 g.

        Returns
        -------
        Frame
            A copy with only ``accelerometer`` changed (axes, angles and title unchanged), for
            :meth:`ecompass`, :meth:`tilt_matrix`, :meth:`gravity_reading` and :meth:`fuse` on such data.

        Raises
        ------
        ValueError
            ``sign`` is neither ``"gravity"`` nor ``"acceleration"``.
        """
        return dataclasses.replace(self, accelerometer=sign)

    def __repr__(self) -> str:
        return f"Frame({self.name!r}, axes={self.axes!r}, accelerometer={self.accelerometer!r})"

    # -- Euler angles (euler.py) ---------------------------------------------------------------
    def matrix(self, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> np.ndarray:
        """Global->sensor matrix ``(..., 3, 3)`` from Euler angles in degrees (Eq 2.2.5, 3.2.5, 4.2.5).

        Parameters
        ----------
        roll, pitch, yaw : array_like
            Euler angles in degrees in this frame's convention (axes, sense and order of the NOTES
            table); any real values (no range is enforced); they broadcast against each other.

        Returns
        -------
        numpy.ndarray, shape (..., 3, 3)
            ``R`` with ``v_sensor = R @ v_global`` (global axes: this frame's ``axes``). float32 in
            gives float32, else float64; a NaN or infinite angle gives a NaN matrix.
        """
        return euler.matrix_from_angles(self, roll, pitch, yaw)

    def quaternion(self, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> np.ndarray:
        """Scalar-first quaternion ``(..., 4)``, q0 >= 0, from Euler angles in degrees (Eq 2.3.6-9 ...).

        Eq 2.3.6-9 (NED), 3.3.6-9 (Android), 4.3.6-9 (Windows 8), up to the overall sign.

        Parameters
        ----------
        roll, pitch, yaw : array_like
            Euler angles in degrees, as for :meth:`matrix`; they broadcast against each other.

        Returns
        -------
        numpy.ndarray, shape (..., 4)
            Unit quaternion (q0, q1, q2, q3), scalar first, q0 >= 0, of the same global->sensor
            orientation: ``sf.matrix_from_quaternion(q)`` is ``self.matrix(roll, pitch, yaw)``.
            NaN where an angle is NaN or infinite.
        """
        return euler.quaternion_from_angles(self, roll, pitch, yaw)

    def angles(self, R: ArrayLike, *, continuous: bool = False,
               previous: Sequence[ArrayLike] | None = None) -> euler.Angles:
        """:class:`Angles` (degrees) of global->sensor matrices; see :func:`euler.angles_from_matrix`.

        Sections 2.6, 3.6, 4.6; exact at gimbal lock too (the outer angle is then 0, yaw carries the
        free rotation); slightly non-orthonormal input still gives finite angles in range.

        Parameters
        ----------
        R : array_like, shape (..., 3, 3)
            Global->sensor matrices (``v_sensor = R @ v_global``) of this frame.
        continuous : bool, keyword-only
            False: each sample's Euler solution in this frame's ranges. True: axis 0 is time; each
            sample takes whichever of its two solutions (:meth:`alternate`) is nearer the previous
            sample and 360-degree jumps are unwrapped, so traces have no jumps (ranges then do not
            apply; compass follows yaw).
        previous : sequence of array_like, optional, keyword-only
            With ``continuous``: the last (roll, pitch, yaw) (or :class:`Angles`) of an earlier chunk
            of the same series, so that chunks give the same traces as one piece.

        Returns
        -------
        Angles
            ``(roll, pitch, yaw, compass, tilt)`` in degrees, each of shape ``(...)``. Ranges (NOTES
            table): NED roll [-180, 180), pitch [-90, 90]; Android roll [-90, 90], pitch [-180, 180);
            Windows 8 roll [-90, 90), pitch [-180, 180); yaw [0, 360); compass ρ in [0, 360) (ψ, or
            360 - ψ for Windows 8); tilt χ from the vertical in [0, 180]. A sample with a NaN or
            infinite element gives NaN in all five. float32 is computed in float32.

        Raises
        ------
        ValueError
            ``R`` is not of shape (..., 3, 3).
        """
        return euler.angles_from_matrix(self, R, continuous=continuous, previous=previous)

    def angles_from_quaternion(self, q: ArrayLike, *, continuous: bool = False,
                               previous: Sequence[ArrayLike] | None = None) -> euler.Angles:
        """:class:`Angles` (degrees) of scalar-first quaternions ``(..., 4)``.

        Parameters
        ----------
        q : array_like, shape (..., 4)
            Global->sensor quaternions (q0, q1, q2, q3) of this frame, scalar first, any sign and
            any non-zero norm (normalised first).
        continuous : bool, keyword-only
            As for :meth:`angles`: False, each sample in the frame's ranges; True, axis 0 is time and
            the traces are continuous.
        previous : sequence of array_like, optional, keyword-only
            As for :meth:`angles`: the last (roll, pitch, yaw) of an earlier chunk.

        Returns
        -------
        Angles
            As :meth:`angles` of the quaternions' matrices (degrees, this frame's ranges).
        """
        return euler.angles_from_quaternion(self, q, continuous=continuous, previous=previous)

    def alternate(self, angles: Sequence[ArrayLike]) -> euler.Angles:
        """The other Euler solution of the same orientation (Eq 2.5.1, 3.5.1, 4.5.1).

        Parameters
        ----------
        angles : Angles or sequence of array_like
            (roll, pitch, yaw[, compass, tilt]) in degrees.

        Returns
        -------
        Angles
            Outer + 180, 180 - middle, yaw + 180 in the frame's own terms: NED and Windows 8
            (roll + 180, 180 - pitch, yaw + 180), Android (180 - roll, pitch + 180, yaw + 180). Roll
            and pitch in [-180, 180), yaw and compass in [0, 360), degrees; tilt unchanged.
        """
        return euler.alternate(self, angles)

    # -- orientation from sensors (ecompass.py) --------------------------------------------------
    def ecompass(self, accel: ArrayLike, mag: ArrayLike, *, g: float = 1.0, free_fall: float = _ecompass.FREE_FALL,
                 min_horizontal: float = _ecompass.MIN_HORIZONTAL) -> tuple[np.ndarray, np.ndarray]:
        """Tilt-compensated eCompass ``(R, inclination_deg)``; see :func:`ecompass.ecompass`.

        The reference's ``feCompassNED/Android/Win8`` (6-DOF), for any frame of the table. Both
        outputs are NaN for a degenerate sample: a NaN or infinite element, ``|a| == 0`` or free
        fall, ``|m| == 0``, or a field (anti)parallel to gravity. float32 is computed in float32.

        Parameters
        ----------
        accel, mag : array_like, shape (..., 3)
            Accelerometer and magnetometer readings in this frame's sensor axes, with this frame's
            accelerometer sign (use :meth:`with_accelerometer` for the other); any consistent units
            (e.g. g and uT); they broadcast against each other.
        g : float, keyword-only
            One gravity in the units of ``accel``, finite and > 0: 1.0 (default) for g,
            ``units.STANDARD_GRAVITY`` for m/s².
        free_fall : float, keyword-only
            ``|a| < free_fall * g`` is free fall; in [0, 1), default 0.1.
        min_horizontal : float, keyword-only
            A horizontal field part below ``min_horizontal * |m|`` gives no heading; in [0, 1),
            default 1e-3 (a field within about 0.06 degrees of the vertical).

        Returns
        -------
        R : numpy.ndarray, shape (..., 3, 3)
            Global->sensor orientation (``v_sensor = R @ v_global``) relative to magnetic north;
            its angles are ``self.angles(R)``.
        inclination : numpy.ndarray, shape (...)
            Geomagnetic inclination δ in degrees, [-90, 90], positive when the field points below
            the horizon.

        Raises
        ------
        TypeError, ValueError
            A parameter that is not a number or is outside its range (named); bad shapes or dtypes.
        """
        return _ecompass.ecompass(self, accel, mag, g=g, free_fall=free_fall, min_horizontal=min_horizontal)

    def tilt_matrix(self, accel: ArrayLike, *, g: float = 1.0, free_fall: float = _ecompass.FREE_FALL) -> np.ndarray:
        """Accelerometer-only orientation matrix ``(..., 3, 3)`` (global->sensor, yaw 0), not an angle.

        See :func:`ecompass.tilt_matrix` (the reference's ``f3DOFTilt*``); the tilt angle from the
        vertical is ``self.angles(R).tilt`` (degrees).

        Parameters
        ----------
        accel : array_like, shape (..., 3)
            Accelerometer readings in this frame's sensor axes and accelerometer sign, any units.
        g : float, keyword-only
            One gravity in the units of ``accel``, finite and > 0 (default 1.0), as for :meth:`ecompass`.
        free_fall : float, keyword-only
            ``|a| < free_fall * g`` is free fall; in [0, 1), default 0.1.

        Returns
        -------
        numpy.ndarray, shape (..., 3, 3)
            Global->sensor ``R`` whose z column is the vertical from the accelerometer; the
            undetermined yaw is 0 in this frame's convention, roll and pitch are in its ranges
            (Windows 8: restricted roll, -90 <= roll < 90). NaN for a NaN, infinite, zero or
            free-fall reading.
        """
        return _ecompass.tilt_matrix(self, accel, g=g, free_fall=free_fall)

    def mag_compass(self, mag: ArrayLike, *, min_horizontal: float = _ecompass.MIN_HORIZONTAL) -> np.ndarray:
        """Level magnetometer compass (device flat); see :func:`ecompass.mag_compass`.

        The reference's ``f3DOFMagnetometerMatrix*``: :meth:`ecompass` with the accelerometer
        reading of a flat device (sensor z vertical, as at the identity orientation).

        Parameters
        ----------
        mag : array_like, shape (..., 3)
            Magnetometer readings in this frame's sensor axes, any units.
        min_horizontal : float, keyword-only
            A field part in the sensor x-y plane below ``min_horizontal * |m|`` gives no heading;
            in [0, 1), default 1e-3.

        Returns
        -------
        numpy.ndarray, shape (..., 3, 3)
            Global->sensor ``R``, a pure yaw rotation about z pointing the frame's north axis along
            the field's component in the sensor x-y plane. NaN for a field with no horizontal part
            (below ``min_horizontal * |m|``), a zero field or a NaN/infinite element.
        """
        return _ecompass.mag_compass(self, mag, min_horizontal=min_horizontal)

    def gravity_reading(self, R: ArrayLike, *, g: float = 1.0) -> np.ndarray:
        """What a still accelerometer reads at orientation R; see :func:`ecompass.gravity_reading`.

        Parameters
        ----------
        R : array_like, shape (..., 3, 3)
            Global->sensor matrices (``v_sensor = R @ v_global``) of this frame.
        g : float, keyword-only
            One gravity in the output units, finite and > 0: 1.0 (default) for g,
            ``units.STANDARD_GRAVITY`` for m/s².

        Returns
        -------
        numpy.ndarray, shape (..., 3)
            ``g * R @ d``, ``d`` the flat reading of the frame (section 1.2 table: NED and Android
            z = +1 g, Windows 8 z = -1 g): +g on an axis pointing down for a gravity-positive
            accelerometer, -g for an acceleration-positive one.
        """
        return _ecompass.gravity_reading(self, R, g=g)

    # -- gyro-aided fusion (fusion.py) -----------------------------------------------------------
    def fuse(self, gyro: ArrayLike, accel: ArrayLike, mag: ArrayLike | None = None, *, rate_hz: float,
             gyro_units: GyroUnits = REQUIRED, accel_units: AccelUnits = REQUIRED, method: FusedMethod = "vqf",
             offline: bool = False, params: dict[str, Any] | None = None) -> fusion.FusionResult:
        """Gyro-aided orientation (VQF or imufusion) in this frame's conventions; see :func:`fusion.fuse`.

        Parameters
        ----------
        gyro, accel : array_like, shape (N, 3)
            Angular rate (right-hand rule about each sensor axis) and accelerometer, in this frame's
            sensor axes and accelerometer sign; every value finite.
        mag : array_like, shape (N, 3), optional
            Magnetometer, any unit; without it the fusion is 6-axis (yaw arbitrary and drifting).
        rate_hz : float, keyword-only, required
            Sample rate in Hz, finite and > 0 (samples equally spaced).
        gyro_units : {"deg/s", "rad/s"}, keyword-only, required
            The gyroscope's units; there is no default.
        accel_units : {"g", "m/s^2"}, keyword-only, required
            The accelerometer's units (``sensorframes.units.ACCELERATION``); there is no default.
        method : {"vqf", "imufusion"}, keyword-only
            The engine (default VQF).
        offline : bool, keyword-only
            VQF only: the acausal ``vqf.offlineVQF`` over the whole recording.
        params : dict, optional, keyword-only
            Engine parameters, checked first (names and ranges): see :func:`fusion.fuse`.

        Returns
        -------
        FusionResult
            ``quaternion`` (N, 4): global->sensor in this frame's earth axes, scalar first, q0 >= 0,
            as :meth:`quaternion` means; plus the engine's gyroscope bias and rest/disturbance flags.

        Raises
        ------
        TypeError
            ``gyro_units`` or ``accel_units`` not given (the message names the choices); a reading or
            parameter that is not a real number.
        ValueError
            Bad shapes, units, method, rate or engine parameter, or a non-finite reading (the first
            bad row is named).
        ImportError
            The engine is not installed: ``pip install "sensorframes[fusion]"``.
        """
        return fusion.fuse(self, gyro, accel, mag, rate_hz=rate_hz, gyro_units=gyro_units, accel_units=accel_units,
                           method=method, offline=offline, params=params)


DIRECTION_NAMES = {"N": "north", "S": "south", "E": "east", "W": "west", "U": "up", "D": "down"}
"""The earth direction each axis letter of :attr:`Frame.axes` names."""

NED = Frame("ned", axes="NED", accelerometer="gravity", rotation=+1, sequence="xy",
            outer="roll", restricted="pitch", compass=+1, title="Aerospace (NED)", section=2)
ANDROID = Frame("android", axes="ENU", accelerometer="acceleration", rotation=-1, sequence="xy",
                outer="pitch", restricted="roll", compass=+1, title="Android (ENU)", section=3)
WIN8 = Frame("win8", axes="ENU", accelerometer="gravity", rotation=+1, sequence="yx",
             outer="roll", restricted="roll", compass=-1, title="Windows 8 (ENU)", section=4)

FRAMES: dict[str, Frame] = {f.name: f for f in (NED, ANDROID, WIN8)}


def frame(name: str | Frame) -> Frame:
    """The frame called ``name`` (``"ned"``, ``"android"``, ``"win8"``; case-insensitive).

    Parameters
    ----------
    name : str or Frame
        A key of :data:`FRAMES` (a row added at run time too), any case; a Frame is returned as is.

    Returns
    -------
    Frame

    Raises
    ------
    ValueError
        Unknown name, listing the frames; axis letters such as ``"ENU"`` are refused with a hint
        (they name axes, not a frame: pass them to ``convert_vector``/``convert_matrix``).
    """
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
