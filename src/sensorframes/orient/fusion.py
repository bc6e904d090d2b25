"""Gyro-aided orientation: the VQF filter (and x-io Fusion's AHRS) run in each frame's own conventions.

The engines are other people's filters, called as they are; this module only translates conventions,
exactly, in both directions:

* **VQF** (D. Laidig and T. Seel, "VQF: Highly Accurate IMU Orientation Estimation with Bias Estimation
  and Magnetic Disturbance Rejection", Information Fusion 2023; package ``vqf``, MIT) takes the gyroscope
  in rad/s, the accelerometer as specific force in m/s² (acceleration-positive: a still sensor reads
  +9.81 on its axis pointing up) and the magnetometer in any unit. Its quaternion, scalar first, rotates
  sensor coordinates into earth coordinates of an East-North-Up earth frame (checked numerically: a still
  sensor whose x, y, z point east, north, up gives the identity; turned so that x points north it gives
  +90 degrees about z).
* **x-io Fusion** (``imufusion.Ahrs``, MIT) takes deg/s, g (acceleration-positive) and any magnetometer
  unit; with ``CONVENTION_NWU`` its quaternion rotates sensor coordinates into a North-West-Up earth frame
  (checked the same way). In imufusion 1.3.3 its ``CONVENTION_ENU`` output is not an ENU orientation (a still
  sensor with its axes east, north, up reads -90 degrees of yaw), so only the NWU convention is used.

Translation. The readings of any right-handed frame are relabelled, by a signed permutation (exact in
floating point), into the sensor axes that coincide with the engine's earth axes when the frame's sensor is
at its identity orientation (flat, pointing north). The engine then sees the same numbers whatever frame
the readings came in, so the same physical motion gives the same physical orientation in every frame, to
the last bit. With ``C`` the matrix taking vectors in the frame's axes to the engine's axes and ``q`` the
engine's quaternion, the frame's global->sensor matrix is ``R = C.T @ A(q).T @ C`` (``A(q)`` the engine's
sensor->earth rotation), whose quaternion in the project's convention is ``(q0, C.T @ (q1, q2, q3))``:
again a signed permutation, exact, then q0 >= 0.

Heading. With a magnetometer the yaw is relative to **magnetic** north (the horizontal part of the
measured field); no declination is applied. Without one (6-axis fusion) yaw is unobservable: the engines
start from the identity, so its zero is about the sensor's heading at the first sample, and it drifts
with the gyroscope bias.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np

from .. import _arrays
from ..units import ACCELERATION, ANGULAR_RATE, REQUIRED, units_choice
from . import fusion_params as _fusion_params

GyroUnits = Literal["deg/s", "rad/s"]
AccelUnits = Literal["g", "m/s^2"]
FusedMethod = Literal["vqf", "imufusion"]
"""The engines :func:`fuse` runs (the ``fuse_method`` of :data:`sensorframes.orient.engines.ENGINES`)."""

_GYRO_RAD = {u: ANGULAR_RATE.factor(u, "rad/s") for u in ANGULAR_RATE.units}  # input unit -> rad/s
_ACCEL_MS2 = {u: ACCELERATION.factor(u, "m/s^2") for u in ACCELERATION.units}  # input unit -> m/s²
# each engine: (earth rows in North, East, Down terms, its gyroscope unit in rad/s, its accelerometer unit in m/s²)
# (factors chosen so that the usual cases, e.g. g -> m/s² for VQF, are one exact multiplication)
_ENGINES = {
    "vqf": (np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]), 1.0, 1.0),  # ENU, rad/s, m/s²
    "imufusion": (np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]]), _GYRO_RAD["deg/s"], _ACCEL_MS2["g"]),  # NWU deg/s g
}
_EXTRA = 'pip install "sensorframes[fusion]"'


@dataclasses.dataclass(frozen=True)
class FusionResult:
    """Output of :func:`fuse` and :meth:`FusionStream.update`, one row per input sample.

    Attributes:
        quaternion: ``(N, 4)`` float64, scalar first, q0 >= 0, global->sensor in the frame's own earth
            axes: what ``frame.quaternion(roll, pitch, yaw)`` means, so ``frame.angles_from_quaternion``
            reads its Euler angles.
        gyro_bias: ``(N, 3)`` the engine's gyroscope bias estimate after each sample, in the frame's sensor
            axes and the input gyroscope units (subtract it from a reading to correct it); ``None`` for
            ``imufusion`` (its AHRS has no bias estimate).
        gyro_bias_sigma: ``(N,)`` the engine's standard deviation of that estimate after each sample, in the
            input gyroscope units (VQF ``biasSigma``: the uncertainty in the worst direction, an upper bound from
            the largest eigenvalue of the bias covariance); ``None`` for ``imufusion``.
        mag_disturbance: ``(N,)`` bool, the engine's magnetic disturbance flag (VQF ``magDistDetected``;
            imufusion ``magnetometer_ignored``); ``None`` without magnetometer.
        rest: ``(N,)`` bool, VQF's rest detection; ``None`` for ``imufusion``.
        method: ``"vqf"``, ``"vqf-offline"`` or ``"imufusion"``.
        uses_magnetometer: True for 9-axis fusion (yaw from magnetic north), False for 6-axis (yaw arbitrary).
    """

    quaternion: np.ndarray
    gyro_bias: np.ndarray | None
    mag_disturbance: np.ndarray | None
    rest: np.ndarray | None
    method: str
    uses_magnetometer: bool
    gyro_bias_sigma: np.ndarray | None = None


def _choice(value: Any, allowed, name: str) -> str:
    return units_choice(value, allowed, name)  # the one units check (sensorframes.units), also for ``method``


def _rate(rate_hz: Any) -> float:
    return _arrays.real_number(rate_hz, "rate_hz", low=0.0, low_open=True, unit="Hz (samples per second)")


class _Convention:
    """The exact relabelling between one frame and one engine (signed permutations and unit factors)."""

    def __init__(self, frame: Any, method: str, gyro_units: str, accel_units: str) -> None:
        try:
            earth, sign, name = np.asarray(frame.earth, dtype=float), frame.accelerometer, frame.name
        except AttributeError:
            raise TypeError(f"frame must be a sensorframes.Frame, got {type(frame).__name__}") from None
        if earth.shape != (3, 3) or not np.array_equal(np.abs(earth) @ np.abs(earth).T, np.eye(3)):
            raise ValueError(f"frame {name!r}: earth must be a 3x3 signed permutation, got {earth.tolist()}")
        if np.linalg.det(earth) < 0:
            raise ValueError(f"frame {name!r} has left-handed axes {getattr(frame, 'axes', '?')!r}; gyroscopes "
                             "and the fusion engines need right-handed sensor axes")
        if sign not in ("gravity", "acceleration"):
            raise ValueError(f"frame {name!r}: accelerometer must be 'gravity' or 'acceleration', got {sign!r}")
        engine_earth, gyro_unit, accel_unit = _ENGINES[method]
        C = engine_earth @ earth.T  # v_engine = C @ v_frame
        self.index = np.argmax(np.abs(C), axis=1)  # engine axis r reads frame axis index[r] ...
        self.sign = C[np.arange(3), self.index]  # ... times sign[r]
        back = np.argmax(np.abs(C.T), axis=1)  # frame axis c is engine axis back[c] times C[back[c], c]
        self.q_index = np.concatenate([[0], 1 + back])
        self.q_sign = np.concatenate([[1.0], C[back, np.arange(3)]])
        self.gyro_factor = _GYRO_RAD[gyro_units] / gyro_unit
        # engines want specific force (acceleration-positive): a gravity-positive frame is negated
        self.accel_factor = _ACCEL_MS2[accel_units] / accel_unit * (-1.0 if sign == "gravity" else 1.0)

    def readings(self, gyro, accel, mag):
        """Readings in the engine's axes and units, C-contiguous float64 (the engines need contiguous rows)."""
        return (_gather(gyro, self.index, self.sign * self.gyro_factor),
                _gather(accel, self.index, self.sign * self.accel_factor),
                None if mag is None else _gather(mag, self.index, self.sign))

    def quaternion(self, q: np.ndarray) -> np.ndarray:
        """Engine sensor->earth quaternions as the frame's global->sensor quaternions, q0 >= 0."""
        q = np.asarray(q, dtype=np.float64)
        flip = np.where(q[:, 0] < 0, -1.0, 1.0)
        return _gather(q, self.q_index, self.q_sign, flip)

    def bias(self, b: np.ndarray) -> np.ndarray:
        """Engine gyroscope bias (engine axes and unit) in the frame's axes and the input unit."""
        back = np.argsort(self.index)  # frame axis c is engine axis back[c]
        return _gather(b, back, self.sign[back] / self.gyro_factor)


def _gather(arr: np.ndarray, index: np.ndarray, factor: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """``arr[:, index] * factor`` (times ``rows[:, None]``) into a new C-contiguous array, column by column.

    Column by column because a fancy-indexed gather of all columns at once is several times slower here.
    """
    out = np.empty((arr.shape[0], len(index)))
    for col, (src, f) in enumerate(zip(index, factor)):
        np.multiply(arr[:, src], f if rows is None else rows * f, out=out[:, col])
    return out


def _readings(value: Any, name: str, rows: int | None, offset: int) -> np.ndarray:
    arr = _arrays.checked_array(value, name)  # masked, complex, bool, strings: TypeError
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} has {arr.shape[0]} rows but gyro has {rows}")
    arr = arr.astype(np.float64, copy=False)
    if not np.isfinite(arr).all():  # the row-wise search only when there is something to name
        bad = ~np.isfinite(arr).all(axis=1)
        first = int(np.argmax(bad))
        raise ValueError(f"{name} row {offset + first} is not finite ({arr[first].tolist()}; {int(bad.sum())} such "
                         "rows): the fusion engines cannot take NaN or inf, drop or fill those rows first")
    return arr


def _inputs(gyro, accel, mag, offset: int = 0):
    gyro = _readings(gyro, "gyro", None, offset)
    accel = _readings(accel, "accel", len(gyro), offset)
    mag = None if mag is None else _readings(mag, "mag", len(gyro), offset)
    return gyro, accel, mag


def _import(module: str):
    try:
        return __import__(module)
    except ImportError as exc:
        raise ImportError(f"method={module!r} needs the {module} package: {_EXTRA}") from exc


class _VQF:
    """VQF's online filter, one state carried across ``run`` calls."""

    def __init__(self, rate_hz: float, params: dict) -> None:
        self._filter = _import("vqf").VQF(1.0 / rate_hz, **params)

    def run(self, gyr, acc, mag):
        out = self._filter.updateBatch(gyr, acc, mag)
        return (out["quat6D" if mag is None else "quat9D"], out["bias"], out.get("magDistDetected"),
                out["restDetected"], out["biasSigma"])


class _Imufusion:
    """x-io Fusion's AHRS in the NWU convention, one sample at a time (the package has no batch call)."""

    def __init__(self, rate_hz: float, params: dict) -> None:
        imufusion = _import("imufusion")
        settings = imufusion.AhrsSettings(sample_rate=rate_hz, convention=imufusion.CONVENTION_NWU, **params)
        self._ahrs = imufusion.Ahrs()
        self._ahrs.set_settings(settings)

    def run(self, gyr, acc, mag):
        ahrs, n = self._ahrs, len(gyr)
        q = np.empty((n, 4))
        ignored = None if mag is None else np.empty(n, dtype=bool)
        for k in range(n):
            if mag is None:
                ahrs.update_no_magnetometer(gyr[k], acc[k])
            else:
                ahrs.update(gyr[k], acc[k], mag[k])
                ignored[k] = ahrs.get_internal_states().magnetometer_ignored
            q[k] = ahrs.get_quaternion()  # float32 inside the engine
        return q, None, ignored, None, None


def _result(conv: _Convention, raw, method: str, uses_mag: bool) -> FusionResult:
    q, bias, disturbance, rest, sigma = raw
    return FusionResult(
        quaternion=conv.quaternion(q),
        gyro_bias=None if bias is None else conv.bias(np.asarray(bias)),
        mag_disturbance=None if disturbance is None else np.asarray(disturbance, dtype=bool),
        rest=None if rest is None else np.asarray(rest, dtype=bool),
        method=method,
        uses_magnetometer=uses_mag,
        gyro_bias_sigma=None if sigma is None else np.asarray(sigma, dtype=np.float64) / conv.gyro_factor,
    )


class FusionStream:
    """Online fusion over consecutive chunks of one recording, the filter state carried between them.

    Chunks give the same result as one :func:`fuse` call on the whole recording, bit for bit.

    Parameters
    ----------
    frame : sensorframes.Frame
        The frame the readings are in (its sensor axes and accelerometer sign) and the quaternions are
        returned in (global->sensor in its earth axes). Any right-handed row works, e.g. an NWU frame.
    rate_hz : float, required
        Sample rate in Hz (finite, > 0); every sample is one period after the last.
    gyro_units : {"deg/s", "rad/s"}, required
        The gyroscope's units; no default (a call without them is a ``TypeError`` naming the choices).
    accel_units : {"g", "m/s^2"}, required
        The accelerometer's units (``sensorframes.units.ACCELERATION``); no default. The sign convention is
        ``frame.accelerometer``.
    method : {"vqf", "imufusion"}
        The engine, default ``"vqf"``.
    use_mag : bool
        True: 9-axis fusion, every chunk must bring ``mag`` (yaw from magnetic north). False: 6-axis, no
        chunk may bring it (yaw starts arbitrary and drifts).
    params : dict, optional
        Engine parameters: keyword arguments of ``vqf.VQF`` (e.g. ``tauAcc``, ``magDistRejectionEnabled``)
        or fields of ``imufusion.AhrsSettings`` (e.g. ``gain``); the sample rate and convention are set here.
        Each is checked first against its range (``sensorframes.orient.fusion_params``: ``tauAcc`` > 0,
        ``gain`` finite >= 0, ...); an unknown name is refused listing the known ones.
    """

    def __init__(self, frame, *, rate_hz: float, gyro_units: GyroUnits = REQUIRED, accel_units: AccelUnits = REQUIRED,
                 method: FusedMethod = "vqf", use_mag: bool = True, params: dict | None = None) -> None:
        method = _choice(method, tuple(_ENGINES), "method")
        rate = _rate(rate_hz)
        self._conv = _Convention(frame, method, _choice(gyro_units, tuple(_GYRO_RAD), "gyro_units"),
                                 _choice(accel_units, tuple(_ACCEL_MS2), "accel_units"))
        self._engine = (_VQF if method == "vqf" else _Imufusion)(rate, _fusion_params.check(method, params, rate))
        self.method, self.use_mag, self.samples = method, bool(use_mag), 0

    def update(self, gyro, accel, mag=None) -> FusionResult:
        """Fuse the next chunk.

        Parameters
        ----------
        gyro, accel, mag : array_like, shape (N, 3)
            Readings in the frame's sensor axes and the stream's units; ``mag`` in any unit, required when
            ``use_mag`` and refused otherwise. N may be 0. Every value must be finite: a NaN or infinite row
            raises ``ValueError`` naming its row (counted from the start of the stream); nothing is guessed.

        Returns
        -------
        FusionResult
            One row per sample of this chunk.
        """
        if self.use_mag and mag is None:
            raise ValueError("this stream fuses a magnetometer (use_mag=True): mag is required")
        if not self.use_mag and mag is not None:
            raise ValueError("this stream is 6-axis (use_mag=False): mag must be None")
        gyro, accel, mag = _inputs(gyro, accel, mag, self.samples)
        result = _result(self._conv, self._engine.run(*self._conv.readings(gyro, accel, mag)), self.method,
                         self.use_mag)
        self.samples += len(gyro)
        return result


def fuse(frame, gyro, accel, mag=None, *, rate_hz: float, gyro_units: GyroUnits = REQUIRED,
         accel_units: AccelUnits = REQUIRED, method: FusedMethod = "vqf", offline: bool = False,
         params: dict | None = None) -> FusionResult:
    """Orientation of a sensor from its gyroscope, accelerometer and (optionally) magnetometer.

    Parameters
    ----------
    frame : sensorframes.Frame
        The frame of the readings and of the result (``frame.fuse(...)``): readings in its sensor axes with
        its accelerometer sign (``frame.accelerometer``); any right-handed row, e.g.
        ``dataclasses.replace(sf.NED, name="nwu", axes="NWU", accelerometer="acceleration")``.
    gyro : array_like, shape (N, 3)
        Angular rate, right-hand rule about each sensor axis, in ``gyro_units``.
    accel : array_like, shape (N, 3)
        Accelerometer in ``accel_units`` (``sensorframes.units.ACCELERATION``).
    mag : array_like, shape (N, 3), optional
        Magnetometer, any unit. Without it the fusion is 6-axis: yaw has an arbitrary zero (where the
        filter started) and drifts; roll, pitch and tilt are still observed.
    rate_hz : float, required
        Sample rate in Hz, finite and > 0; samples are taken as equally spaced.
    gyro_units : {"deg/s", "rad/s"}, required
        The gyroscope's units; there is no default.
    accel_units : {"g", "m/s^2"}, required
        The accelerometer's units; there is no default.
    method : {"vqf", "imufusion"}
        ``"vqf"``: the VQF filter (bias estimation, rest detection, magnetic disturbance rejection).
        ``"imufusion"``: x-io Fusion's AHRS, a per-sample Python loop (slower; float32 inside).
    offline : bool
        VQF only: ``vqf.offlineVQF``, acausal (uses future samples too) over the whole recording.
    params : dict, optional
        Engine parameters, checked first, see :class:`FusionStream` (for offline VQF the same names as
        ``vqf.VQF``).

    Returns
    -------
    FusionResult
        ``quaternion`` (N, 4): global->sensor in the frame's earth axes, scalar first, q0 >= 0, the
        convention of ``frame.quaternion``; yaw relative to magnetic north with ``mag``. Also the engine's
        gyroscope bias (N, 3) in the frame's axes and ``gyro_units``, its rest and disturbance flags.

    Raises
    ------
    TypeError
        ``gyro_units`` or ``accel_units`` not given (the message names the choices); ``rate_hz`` or a
        parameter that is not a number; readings that are masked, complex or not numeric.
    ValueError
        Bad shapes, units, method or rate; an engine parameter unknown or outside its range; a non-finite
        reading (the first bad row is named: the engines cannot take NaN, and no value is invented for it);
        ``offline`` with ``imufusion``.
    ImportError
        The engine is not installed: ``pip install "sensorframes[fusion]"``.
    """
    if not offline:
        stream = FusionStream(frame, rate_hz=rate_hz, gyro_units=gyro_units, accel_units=accel_units,
                              method=method, use_mag=mag is not None, params=params)
        return stream.update(gyro, accel, mag)
    if _choice(method, tuple(_ENGINES), "method") != "vqf":
        raise ValueError(f"offline=True is VQF's offline variant (method='vqf'), not available for {method!r}")
    conv = _Convention(frame, "vqf", _choice(gyro_units, tuple(_GYRO_RAD), "gyro_units"),
                       _choice(accel_units, tuple(_ACCEL_MS2), "accel_units"))
    rate = _rate(rate_hz)
    params = _fusion_params.check("vqf", params, rate)
    gyro, accel, mag = _inputs(gyro, accel, mag)
    offline_vqf = _import("vqf").offlineVQF
    out = offline_vqf(*conv.readings(gyro, accel, mag), 1.0 / rate, params)
    raw = (out["quat6D" if mag is None else "quat9D"], out["bias"], out.get("magDistDetected"), out["restDetected"],
           out["biasSigma"])
    return _result(conv, raw, "vqf-offline", mag is not None)
