"""A log's orientation table, block by block: the same columns and values for the command line's
``orient`` and for :meth:`sensorframes.Recording.orient`.

A block is a mapping of column name -> the log's raw values (a chunk of the file, or the whole
recording). :func:`readings` puts the accelerometer, gyroscope and magnetometer of a block into a
frame's sensor axes, accelerometer sign and units (the magnetometer calibrated first, in the log's
own axes and units); :func:`orient_block` turns them into orientation with the eCompass (Eq 5.x of
the note, optionally low-pass filtered) or VQF, the angles of the frame (roll, pitch, yaw, compass,
tilt, deg), the eCompass inclination (deg), the global->sensor quaternion (scalar first, q0 >= 0)
and, with a declination, ``true_heading``; on request, for fused methods, the linear and earth-frame
acceleration (:data:`ACCELERATION_COLUMNS`) and what VQF knows besides the orientation
(:data:`VQF_STATE_COLUMNS`). What runs from one block to the next lives in an
:class:`OrientState`, so blocked runs equal whole ones. NumPy only (VQF and the geomagnetic model
are imported by the functions that call them).
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Mapping

import numpy as np

from ..acceleration import linear_acceleration
from ..conversion import convert_vector
from ..euler import Angles
from ..frames import Frame
from ..log.conventions import LogConventions
from ..log.settle import spell
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix
from ..units import ACCELERATION, ANGULAR_RATE, MAGNETIC_FIELD, convert
from .engines import Method

ANGLE_COLUMNS = Angles._fields
"""The frame's angles (:meth:`sensorframes.Frame.angles`), in degrees, in output order."""
ORIENT_COLUMNS = (*ANGLE_COLUMNS, "inclination", "q0", "q1", "q2", "q3", "valid")
"""The columns an orientation table computes, after the pass-through time and gyroscope columns."""
HEADING_COLUMNS = ("declination", "true_heading")
"""Added when a declination is known: degrees east of true north, and the true-north heading."""
ACCELERATION_COLUMNS = ("lin_ax", "lin_ay", "lin_az", "earth_ax", "earth_ay", "earth_az")
"""Added with ``linear_acceleration``: the accelerometer with gravity removed
(:func:`sensorframes.linear_acceleration`), m/s², kinematic sign, zero at rest; ``lin_*`` in the frame's
sensor axes, ``earth_*`` in its earth axes (:attr:`sensorframes.Frame.axes`: north, east, down for ``ned``;
east, north, up for ``android`` and ``win8``)."""
BIAS_COLUMNS = ("gyro_bias_x", "gyro_bias_y", "gyro_bias_z", "gyro_bias_sigma")
"""Added with ``vqf_state``: VQF's gyroscope bias estimate after each sample (deg/s, the frame's sensor axes;
subtract it from a reading in those axes to correct it) and its standard deviation (deg/s, VQF's ``biasSigma``,
the worst direction)."""
VQF_STATE_COLUMNS = (*BIAS_COLUMNS, "rest_detected", "mag_dist_detected")
"""Added with ``vqf_state``: :data:`BIAS_COLUMNS`, VQF's rest detection (``restDetected``) and, with a
magnetometer, its magnetic disturbance detection (``magDistDetected``); False on rows not fused."""
OFFLINE_MAX_ROWS = 2_000_000
"""``vqf-offline`` holds the whole log in memory; above this many rows it is refused (use ``vqf``)."""


@dataclasses.dataclass(frozen=True)
class OrientSettings:
    """How a log is oriented (the conventions of its readings are in :class:`LogConventions`).

    ``frame`` a name in :data:`sensorframes.FRAMES`; ``rate_hz`` the sample rate (Hz) the filters
    need; ``lpf`` the eCompass low-pass coefficient in (0, 1]; ``mag_cal`` a
    :class:`~sensorframes.MagCalibration` applied to the raw magnetometer; ``declination`` a fixed
    declination (deg, east positive), or ``position_columns`` + ``date`` for one per row (WMM);
    ``linear_acceleration`` adds :data:`ACCELERATION_COLUMNS`, ``vqf_state`` :data:`VQF_STATE_COLUMNS`, both
    for fused methods only (the eCompass takes its vertical from the accelerometer itself, so removing
    gravity along it would remove the acceleration too).
    """

    frame: str = "ned"
    method: Method = Method.ECOMPASS
    continuous: bool = False
    rate_hz: float | None = None
    lpf: float | None = None
    mag_cal: object = None
    declination: float | None = None
    position_columns: tuple[str, str] | None = None
    date: datetime.date | None = None
    linear_acceleration: bool = False
    vqf_state: bool = False

    def __post_init__(self) -> None:
        if self.vqf_state and self.method.fused and not self.method.engine.state:
            raise ValueError(f"VQF's state ({spell('vqf_state')}) needs method vqf or vqf-offline: "
                             f"{self.method.value} has no gyroscope bias estimate or rest detection")
        for name, words in (("linear_acceleration", "the linear acceleration"), ("vqf_state", "VQF's state")):
            if getattr(self, name) and not self.method.fused:
                fused = [m.value for m in Method if m.fused]
                raise ValueError(f"{words} ({spell(name)}) needs gyro-aided fusion "
                                 f"(method {', '.join(fused[:-1])} or {fused[-1]}), not {self.method.value}: the "
                                 "eCompass has no "
                                 "filter state and takes its vertical from the accelerometer itself")

    @property
    def stateful(self) -> bool:
        """True when each block needs the state the one before left (blocks then run in order)."""
        return self.continuous or self.method.fused or bool(self.lpf)

    @property
    def needs_rate(self) -> bool:
        return self.method.fused or bool(self.lpf)

    @property
    def true_heading(self) -> bool:
        return self.declination is not None or (self.position_columns is not None and self.date is not None)


@dataclasses.dataclass(frozen=True)
class Readings:
    """A log's readings in a frame's sensor axes and accelerometer sign, with their units.

    ``accel`` (n, 3) in ``accel_units``; ``gyro`` (n, 3) in ``gyro_units`` or None; ``mag`` (n, 3)
    in ``mag_units`` ("unknown": only the direction is meaningful) or None.
    """

    frame: str
    accel: np.ndarray
    accel_units: str
    gyro: np.ndarray | None
    gyro_units: str | None
    mag: np.ndarray | None
    mag_units: str | None


def _stack(block: Mapping[str, object], names) -> np.ndarray:
    return np.stack([np.asarray(block[c], dtype=np.float64) for c in names], axis=-1)


def _axes(conv: LogConventions) -> str:
    if conv.axes is None:
        raise ValueError(f"the sensor axes of this log are not known: give {spell('axes')}")
    return conv.axes.value


def mag_reading(conv: LogConventions, block: Mapping[str, object], frame: Frame, *,
                mag_cal=None) -> tuple[np.ndarray | None, str | None]:
    """(the magnetometer of ``block`` in ``frame``'s axes, in uT (calibrated first by ``mag_cal``, in the
    log's own axes and units), its units: ``"uT"``, or ``"unknown"`` when the log does not say); (None,
    None) without a magnetometer."""
    from ..inspection.inspect import remap_axes

    if conv.mag is None:
        return None, None
    mag = _stack(block, conv.mag.columns)
    if mag_cal is not None:
        mag = mag_cal.apply(mag)
    units = conv.mag.units.value
    if units != "unknown":  # unknown units: the direction is all the eCompass and VQF read
        mag, units = convert(mag, units, "uT", MAGNETIC_FIELD), "uT"
    if conv.mag.arrangement.value != "x,y,z":
        mag = remap_axes(mag, conv.mag.arrangement.value)
    return convert_vector(mag, _axes(conv), frame, "magnetometer"), units


def readings(conv: LogConventions, block: Mapping[str, object], frame: Frame, *, mag_cal=None,
             gyro: bool = True) -> Readings:
    """The readings of ``block`` in ``frame``'s axes and sign: accelerometer in g, magnetometer in uT
    (:func:`mag_reading`), gyroscope in its own units."""
    axes = _axes(conv)
    accel = convert(_stack(block, conv.accel.columns), conv.accel.units.value, "g", ACCELERATION)
    a = convert_vector(accel, axes, frame, "accelerometer", src_sign=conv.accel.sign.value)
    m, m_units = mag_reading(conv, block, frame, mag_cal=mag_cal)
    g = g_units = None
    if gyro and conv.gyro is not None and conv.gyro.units is not None:
        g = convert_vector(_stack(block, conv.gyro.columns), axes, frame, "gyroscope")
        g_units = conv.gyro.units.value
    return Readings(frame.name, a, "g", g, g_units, m, m_units)


@dataclasses.dataclass
class OrientState:
    """What one log's run carries from block to block, and the facts its summary reports."""

    previous: tuple | None = None  # last valid (roll, pitch, yaw) of a continuous trace
    stream: object | None = None  # the fusion filter (sensorframes.FusionStream)
    lpf_last: np.ndarray | None = None  # last low-pass filtered quaternion
    bias: np.ndarray | None = None  # last gyroscope bias estimate (output frame axes, gyro units)
    bias_sigma: float | None = None  # its standard deviation (gyro units, VQF's worst direction)
    rest: int = 0  # samples VQF detected at rest
    disturbed: int = 0  # samples VQF flagged as magnetically disturbed
    fused: int = 0
    skipped: int = 0  # rows with a non-finite reading, not fed to the filter
    first_clear: int | None = None  # the first fused sample VQF did not flag: it had accepted a reference field
    disturbed_after: int = 0  # samples flagged from first_clear on


def _ecompass_quaternions(settings: OrientSettings, R: np.ndarray, state: OrientState) -> np.ndarray:
    """The eCompass quaternions of ``R``, low-pass filtered across blocks when ``settings.lpf`` is set."""
    from ..filters import lpf_orientation

    q = quaternion_from_matrix(R)
    if not settings.lpf or len(q) == 0:
        return q
    filtered, _ = lpf_orientation(q, settings.lpf, 1.0 / settings.rate_hz, initial=state.lpf_last)
    good = np.isfinite(filtered[:, 0])
    if good.any():
        state.lpf_last = filtered[np.flatnonzero(good)[-1]]
    return filtered


def _fused_quaternions(settings: OrientSettings, frame: Frame, r: Readings,
                       state: OrientState) -> tuple[np.ndarray, np.ndarray, object]:
    """(quaternions, rows fused, the engine's result on those rows or None) of VQF for one block; rows with a
    non-finite reading are not fed."""
    from .fusion import FusionStream

    gyro, accel, mag = r.gyro, r.accel, r.mag
    ok = np.isfinite(gyro).all(axis=1) & np.isfinite(accel).all(axis=1)
    if mag is not None:
        ok &= np.isfinite(mag).all(axis=1)
    q = np.full((len(gyro), 4), np.nan)
    result = None
    engine = settings.method.engine
    if engine.offline:
        if ok.any():
            result = frame.fuse(gyro[ok], accel[ok], None if mag is None else mag[ok], rate_hz=settings.rate_hz,
                                gyro_units=r.gyro_units, accel_units=r.accel_units, offline=True)
    else:
        if state.stream is None:
            state.stream = FusionStream(frame, rate_hz=settings.rate_hz, gyro_units=r.gyro_units,
                                        accel_units=r.accel_units, use_mag=mag is not None,
                                        method=engine.fuse_method)
        result = state.stream.update(gyro[ok], accel[ok], None if mag is None else mag[ok])
    if result is not None:
        q[ok] = result.quaternion
        _count(state, result)
    state.skipped += int(np.count_nonzero(~ok))
    return q, ok, result


def _count(state: OrientState, result) -> None:
    n = len(result.quaternion)
    if n:
        if result.mag_disturbance is not None:
            flags = np.asarray(result.mag_disturbance, dtype=bool)
            state.disturbed += int(np.count_nonzero(flags))
            if state.first_clear is None and not flags.all():
                state.first_clear = state.fused + int(np.argmin(flags))
            if state.first_clear is not None:
                state.disturbed_after += int(np.count_nonzero(flags[max(state.first_clear - state.fused, 0):]))
        state.fused += n
        if result.gyro_bias is not None:
            state.bias = np.asarray(result.gyro_bias[-1], dtype=float)
        if result.gyro_bias_sigma is not None:
            state.bias_sigma = float(result.gyro_bias_sigma[-1])
        if result.rest is not None:
            state.rest += int(np.count_nonzero(result.rest))


def _vqf_state_columns(result, ok: np.ndarray, gyro_units: str, mag: bool) -> dict[str, np.ndarray]:
    """:data:`VQF_STATE_COLUMNS` of one block from the engine's ``result`` on the rows ``ok`` (bias in deg/s;
    NaN and False on the rows not fused; no ``mag_dist_detected`` without a magnetometer)."""
    n = len(ok)
    bias = np.full((n, 4), np.nan)
    flags = {"rest_detected": np.zeros(n, dtype=bool)}
    if mag:
        flags["mag_dist_detected"] = np.zeros(n, dtype=bool)
    if result is not None:
        bias[ok, :3] = result.gyro_bias
        bias[ok, 3] = result.gyro_bias_sigma
        flags["rest_detected"][ok] = result.rest
        if mag:
            flags["mag_dist_detected"][ok] = result.mag_disturbance
    bias = convert(bias, gyro_units, "deg/s", ANGULAR_RATE)
    return {**dict(zip(BIAS_COLUMNS, bias.T)), **flags}


def declination_of(settings: OrientSettings, block: Mapping[str, object], n: int) -> np.ndarray:
    """The declination of each row (deg, east positive): the fixed one, else WMM at the row's GPS
    position on ``settings.date`` (NaN where the position is missing or in the blackout zone)."""
    if settings.declination is not None:
        return np.full(n, float(settings.declination))
    from ..geomag import declination_or_nan

    lat, lon = (np.asarray(block[c], dtype=float) for c in settings.position_columns)
    return declination_or_nan(lat, lon, 0.0, settings.date)


def true_heading(compass, declination) -> np.ndarray:
    """``(compass + declination) mod 360`` in [0, 360), degrees."""
    h = np.mod(np.asarray(compass, dtype=float) + declination, 360.0)
    return np.where(h >= 360.0, h - 360.0, h) + 0.0


def orient_block(conv: LogConventions, settings: OrientSettings, block: Mapping[str, object],
                 state: OrientState | None = None, passthrough=()) -> tuple[dict[str, object], OrientState]:
    """The orientation table of one block, and the state for the next.

    Returns the ``passthrough`` columns as given, then :data:`ORIENT_COLUMNS` (and
    :data:`HEADING_COLUMNS` with a declination, :data:`ACCELERATION_COLUMNS` with ``linear_acceleration``,
    :data:`VQF_STATE_COLUMNS` with ``vqf_state``; ``valid`` stays the last column). ``valid`` is False
    where every output is NaN: a degenerate eCompass sample or, for fusion, a row with a non-finite reading.
    ``inclination`` is always the eCompass's per-sample dip.
    """
    from ..frames import frame as frame_named

    state = state or OrientState()
    out_frame = frame_named(settings.frame)
    r = readings(conv, block, out_frame, mag_cal=settings.mag_cal, gyro=settings.method.fused)
    if r.mag is None:
        R, inclination = None, np.full(len(r.accel), np.nan)
    else:
        R, inclination = out_frame.ecompass(r.accel, r.mag)
    extra: dict[str, object] = {}
    if settings.method.fused:
        q, valid, result = _fused_quaternions(settings, out_frame, r, state)
        R = matrix_from_quaternion(q)
        if settings.linear_acceleration:
            extra.update(zip(ACCELERATION_COLUMNS, np.concatenate(
                linear_acceleration(out_frame, q, r.accel, accel_units=r.accel_units), axis=1).T))
        if settings.vqf_state:
            extra.update(_vqf_state_columns(result, valid, r.gyro_units, r.mag is not None))
    elif R is None:  # the accelerometer alone: the vertical, not the heading
        R = out_frame.tilt_matrix(r.accel)
        q = np.full((len(r.accel), 4), np.nan)
        valid = np.isfinite(R[:, 2, 2])
    else:
        q = _ecompass_quaternions(settings, R, state)
        valid = np.isfinite(inclination)  # ecompass makes every output of a degenerate sample NaN
        if settings.lpf:
            R = matrix_from_quaternion(q)
    ang = out_frame.angles(R, continuous=settings.continuous, previous=state.previous)
    shown = ang
    if r.mag is None and not settings.method.fused:  # yaw 0 is tilt()'s placeholder, not a heading
        shown = ang._replace(yaw=np.full(len(q), np.nan), compass=np.full(len(q), np.nan))
    out: dict[str, object] = {name: block[name] for name in passthrough}
    for name, v in zip(ANGLE_COLUMNS, shown):
        out[name] = v
    out["inclination"] = np.asarray(inclination, dtype=np.float64)
    for k in range(4):
        out[f"q{k}"] = q[:, k]
    if settings.true_heading and conv.mag is not None:  # a 6-axis heading has no north to add it to
        out["declination"] = declination_of(settings, block, len(q))
        out["true_heading"] = true_heading(ang.compass, out["declination"])
    out.update(extra)
    out["valid"] = valid
    if settings.continuous and valid.any():
        k = np.flatnonzero(valid)[-1]
        state.previous = (ang.roll[k], ang.pitch[k], ang.yaw[k])
    return out, state
