"""Inference of a sensor log's units and conventions from its numbers: the core of ``sensorframes inspect``.

Every answer comes with its evidence and a confidence; what the data cannot settle is None (with the
reason in the evidence), never a guess. ``confidence`` is a margin score in [0, 1], not a
probability: 1 when the evidence is far from every decision boundary, 0 when it sits on one or is
missing. Facts at or above 0.8 (``STRONG``) become given values (`Inspection.answers`); facts
that rest on an assumption (the magnetic hemisphere, the magnetometer's axes) stay below it.

NumPy only. Large logs are sampled (at most 50,000 rows per statistic; the time column is read whole),
so a million rows take about half a second.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .. import _arrays
from .common import STRONG, Finding, inverse_remap, jsonable, remap_axes, remap_matrix, remap_string
from .gyroscope import GyroFinding, infer_gyroscope
from .orientation import OrientationFinding, infer_orientation
from .sensors import AccelFinding, MagFinding, infer_accelerometer, infer_magnetometer
from .timing import TIME_UNITS, TimeFinding, infer_time, seconds_since_first

__all__ = [
    "STRONG",
    "AccelFinding",
    "Finding",
    "GyroFinding",
    "Inspection",
    "MagFinding",
    "OrientationFinding",
    "TimeFinding",
    "infer_accelerometer",
    "infer_gyroscope",
    "infer_magnetometer",
    "infer_orientation",
    "infer_time",
    "inspect_arrays",
    "inverse_remap",
    "remap_axes",
    "remap_matrix",
    "remap_string",
]

ASSUMED_CAP = 0.6  # confidence of a fact that also rests on an assumption (never a flag)


@dataclasses.dataclass
class Inspection:
    """Everything `inspect_arrays` found; each part None when its columns were not given."""

    rows: int
    rate_hz: float | None
    time: TimeFinding | None = None
    accelerometer: AccelFinding | None = None
    gyroscope: GyroFinding | None = None
    magnetometer: MagFinding | None = None
    orientation: OrientationFinding | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict: ``{rows, rate_hz, time, accelerometer, gyroscope, magnetometer, orientation}``.

        Returns
        -------
        dict
            ``rows`` (int), ``rate_hz`` (Hz, or None), and per part the finding's ``to_dict()``
            (its answers, ``confidence`` in [0, 1] and ``evidence``) or None where its columns were
            not given; plain Python values only (NumPy scalars and arrays converted).
        """
        out: dict[str, Any] = {"rows": self.rows, "rate_hz": jsonable(self.rate_hz)}
        for name in ("time", "accelerometer", "gyroscope", "magnetometer", "orientation"):
            part = getattr(self, name)
            out[name] = None if part is None else part.to_dict()
        return out

    def answers(self, threshold: float = STRONG) -> list[tuple[str, str]]:
        """The facts found with confidence >= ``threshold``, as (parameter, value) pairs: the keywords of
        :func:`sensorframes.read_log` (and the command line's flags of the same names) that state them.

        E.g. ``[("accel_units", "g"), ("accel_sign", "acceleration"), ("gyro_units", "deg/s"),
        ("mag_units", "uT"), ("mag_axes", "x,y,z"), ("time_units", "s")]``.

        Parameters
        ----------
        threshold : float
            Confidence in [0, 1] a fact needs to be given; default ``STRONG`` (0.8). Facts
            resting on an assumption (hemisphere, magnetometer axes) are capped below it.

        Returns
        -------
        list of (str, str)
            In this order ``accel_units``, ``accel_sign``, ``gyro_units``, ``mag_units``, ``mag_axes``,
            ``time_units``, each only where its answer is known and confident enough; empty when
            nothing is.
        """
        out: list[tuple[str, str]] = []
        a, g, m, t = self.accelerometer, self.gyroscope, self.magnetometer, self.time
        for finding, answer, confidence, parameter in ((a, "units", "units_confidence", "accel_units"),
                                                       (a, "sign", "sign_confidence", "accel_sign"),
                                                       (g, "units", "confidence", "gyro_units"),
                                                       (m, "units", "units_confidence", "mag_units"),
                                                       (m, "remap", "remap_confidence", "mag_axes"),
                                                       (t, "unit", "confidence", "time_units")):
            if finding is not None and getattr(finding, answer) and getattr(finding, confidence) >= threshold:
                out.append((parameter, getattr(finding, answer)))
        return out


def _rows(**columns) -> int:
    lengths = {name: len(np.asarray(v)) for name, v in columns.items() if v is not None}
    if not lengths:
        raise ValueError("nothing to inspect: give at least one of time, accel, gyro, mag, quat")
    if len(set(lengths.values())) > 1:
        raise ValueError(f"columns differ in length: {lengths}")
    return next(iter(lengths.values()))


def _time_from_gyro(time, finding: TimeFinding, gyro, accel) -> None:
    """Settle an ambiguous time unit by the one candidate under which the gyro reads rad/s or deg/s."""
    fits = {}
    for unit in finding.evidence.get("candidates", {}):
        g = infer_gyroscope(gyro, accel, seconds_since_first(time, unit))
        if g.units is not None:
            fits[unit] = g.units
    finding.evidence["gyroscope_check"] = fits
    if len(fits) == 1:
        unit = next(iter(fits))
        finding.unit = unit
        finding.rate_hz = finding.evidence["candidates"][unit]["rate_hz"]
        finding.confidence = ASSUMED_CAP
        finding.evidence["reason"] = (f"{unit}: the only candidate under which the gyroscope reads rad/s or deg/s "
                                      "(assumes it is one of the two)")


def _mag_in_accel_axes(mag, found: MagFinding | None) -> tuple[np.ndarray | None, bool]:
    """Magnetometer rows in the accelerometer's axes (less the hard-iron offset when the remap used it),
    and whether those axes were established."""
    if mag is None:
        return None, False
    m = np.asarray(mag, dtype=float)
    if found is not None and found.evidence["remap"].get("offset_subtracted"):
        m = m - np.asarray(found.evidence["sphere_fit"]["offset"])  # the hard-iron offset would bend the dip
    if found is not None and found.remap and found.remap_confidence >= STRONG:
        return remap_axes(m, found.remap), True
    return m, False


def inspect_arrays(time=None, accel=None, gyro=None, mag=None, quat=None, *, hemisphere: str | None = None,
                   time_unit: str | None = None, rate_hz: float | None = None) -> Inspection:
    """Units and conventions of a log's numeric columns, each with evidence and a confidence.

    Parameters
    ----------
    time : optional (n,) time column (any unit; int64 kept exact; datetime64/timedelta64 read as ns).
    accel, gyro, mag : optional (n, 3) sensor columns x, y, z in file order, any units.
    quat : optional (n, 4) quaternion columns in file order.
    hemisphere : "north"/"south" magnetic hemisphere of the log (from its location), or None to
        assume north (reported; the accelerometer sign then stays below ``STRONG``).
    time_unit : optional hint for the time column's unit: "s", "ms", "us" or "ns".
    rate_hz : sample rate in Hz (finite, > 0) to use when there is no time column (needed for the
        gyroscope).

    Raises
    ------
    TypeError
        A column that is masked, complex or not numeric; ``rate_hz`` that is not a number.
    ValueError
        Columns of different lengths or shapes; ``hemisphere`` or ``time_unit`` not one of its
        choices; ``rate_hz`` not finite and > 0.

    Returns
    -------
    Inspection. The magnetometer is read first: when its axes remap is established the field is put
    in the accelerometer's axes before the dip gives the accelerometer sign; otherwise identical
    axes are assumed and the sign's confidence is capped (``evidence["sign"]["mag_axes_assumed"]``).
    """
    _check_inputs(dict(time=time, accel=accel, gyro=gyro, mag=mag, quat=quat), hemisphere, time_unit, rate_hz)
    rows = _rows(time=time, accel=accel, gyro=gyro, mag=mag, quat=quat)
    t_found = infer_time(time, unit_hint=time_unit) if time is not None else None
    if t_found is not None and t_found.unit is None and gyro is not None and accel is not None:
        _time_from_gyro(time, t_found, gyro, accel)
    m_found = infer_magnetometer(mag, accel) if mag is not None else None
    m_acc, axes_known = _mag_in_accel_axes(mag, m_found)
    a_found = infer_accelerometer(accel, m_acc, hemisphere=hemisphere) if accel is not None else None
    if a_found is not None and a_found.sign is not None and not axes_known:
        a_found.evidence["sign"]["mag_axes_assumed"] = True  # same axes as the accelerometer: unproven
        a_found.sign_confidence = min(a_found.sign_confidence, ASSUMED_CAP)
    g_found = None
    if gyro is not None:
        g_found = _gyro(gyro, accel, time, t_found, rate_hz, m_acc if axes_known else None)
    o_found = None
    if quat is not None and accel is not None:
        sign = a_found.sign if a_found else None
        o_found = infer_orientation(quat, accel, m_acc if axes_known else None, accel_sign=sign,
                                    sign_confidence=a_found.sign_confidence if a_found else 0.0)
    rate = t_found.rate_hz if t_found is not None and t_found.rate_hz else rate_hz
    return Inspection(rows, rate, t_found, a_found, g_found, m_found, o_found)


def _check_inputs(columns: dict, hemisphere, time_unit, rate_hz) -> None:
    """Every input of :func:`inspect_arrays` before any is read: columns of real numbers (not masked or
    complex; the time may be datetime64 or timedelta64), options refused naming their choices or range."""
    for name, column in columns.items():
        if column is not None:
            _arrays.checked_array(column, name, kinds="iufmM" if name == "time" else "iuf")
    if hemisphere is not None:
        _arrays.one_of(hemisphere, ("north", "south"), "hemisphere")
    if time_unit is not None:
        _arrays.one_of(time_unit, TIME_UNITS, "time_unit")
    if rate_hz is not None:
        _arrays.real_number(rate_hz, "rate_hz", low=0.0, low_open=True, unit="Hz")


def _gyro(gyro, accel, time, t_found, rate_hz, mag) -> GyroFinding:
    if accel is None:
        return GyroFinding(0.0, {"reason": "no accelerometer: nothing to compare the rates with"})
    if t_found is not None and t_found.unit is not None:
        dt_or_t = seconds_since_first(time, t_found.unit)
    elif rate_hz:
        dt_or_t = 1.0 / float(rate_hz)
    else:
        return GyroFinding(0.0, {"reason": "the time unit is undetermined and no rate was given"})
    found = infer_gyroscope(gyro, accel, dt_or_t, mag)
    if t_found is not None and t_found.confidence < STRONG:
        found.confidence = min(found.confidence, t_found.confidence)  # no better than the time base
    return found
