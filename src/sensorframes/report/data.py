"""What a report shows, as plain values: :class:`ReportData` and its :class:`Finding` rows.

NumPy only. The renderer (:mod:`sensorframes.report.html`) reads nothing else, so whatever builds a
report (the command line, a recording, a test) fills one :class:`ReportData` and hands it over.
Every array is checked and stored as a read-only NumPy array of the stated dtype and shape; ``n`` is
the number of rows of the log.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from ..frames import FRAMES
from ..log.settle import Note, Origin, Settled

SOURCES = tuple(o.value for o in Origin)
"""Where a :class:`Finding` comes from (:class:`sensorframes.log.settle.Origin`): a command-line flag or
argument, the recognised layout, the file's own metadata, the numbers of the log, or a documented rule."""
ANGLE_NAMES = ("roll", "pitch", "yaw", "compass", "tilt", "inclination")
"""The orientation columns of ``sensorframes orient``, in degrees, each an (n,) field of ReportData."""
QUATERNION_NAMES = ("q0", "q1", "q2", "q3")
"""The quaternion columns of ``sensorframes orient``: scalar first, global->sensor."""


HEADING_FROM = ("magnetic north", "the first sample", "nothing")
"""What a page's heading can be measured from (:attr:`ReportData.heading_from`)."""

@dataclasses.dataclass(frozen=True)
class Finding:
    """One fact about the log: what it is, its value, where it comes from and how sure it is.

    Attributes
    ----------
    item : what the fact is about, e.g. ``"accelerometer sign"``, ``"magnetometer units"``, ``"heading"``.
    value : the fact, e.g. ``"acceleration-positive"``, ``"uT"``, ``"magnetic north"``.
    source : a :class:`sensorframes.log.settle.Origin` (its value, one of :data:`SOURCES`, is accepted too).
    confidence : in [0, 1] (inspection's margin score, not a probability), or None where it does not
        apply (a flag, a layout's documented convention).
    evidence : a sentence telling why, e.g. ``"median cos(a, m) -0.935; WMM2025 inclination 66.4 deg"``.
    """

    item: str
    value: str
    source: Origin
    confidence: float | None = None
    evidence: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.source, Origin):
            if self.source not in SOURCES:
                raise ValueError(f"finding source must be one of {', '.join(SOURCES)}, got {self.source!r}")
            object.__setattr__(self, "source", Origin(self.source))
        if self.confidence is not None:
            c = float(self.confidence)
            if not 0.0 <= c <= 1.0:
                raise ValueError(f"finding confidence must be in [0, 1] or None, got {self.confidence!r}")
            object.__setattr__(self, "confidence", c)

    @classmethod
    def from_settled(cls, item: str, fact: Settled) -> Finding:
        """The finding of a settled fact (``sensorframes.log.settle.Settled``): its value (an enum's value),
        origin, confidence and why."""
        value = getattr(fact.value, "value", fact.value)
        return cls(item, str(value), fact.origin, fact.confidence, fact.why)


@dataclasses.dataclass(frozen=True)
class Decimation:
    """How the rows of a :class:`ReportData` were chosen from a longer log as it was read
    (:class:`sensorframes.report.decimate.RowKeeper`).

    Attributes
    ----------
    rows : the log's rows (every one was read).
    invalid : the log's invalid rows (``valid`` False), counted on every row.
    run : rows per run; each run kept its first row, its first invalid row and the rows of each
        tracked series' smallest and largest value.
    """

    rows: int
    invalid: int
    run: int

    def __post_init__(self) -> None:
        if not (self.rows >= 1 and 0 <= self.invalid <= self.rows and self.run >= 1):
            raise ValueError(f"decimation needs rows >= 1, 0 <= invalid <= rows and run >= 1, got {self}")


def _column(value, name: str, n: int, dtype, width: int | None = None) -> np.ndarray:
    arr = np.array(value, dtype=dtype, copy=True)
    shape = (n,) if width is None else (n, width)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.flags.writeable = False
    return arr


def _optional(value, name: str, n: int, dtype, width: int | None = None) -> np.ndarray | None:
    return None if value is None else _column(value, name, n, dtype, width)


def _number(value, name: str) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite or None, got {value!r}")
    return v


@dataclasses.dataclass(frozen=True)
class ReportData:
    """Everything one report page shows, as plain values.

    Attributes
    ----------
    log : str
        The log's name as the page heads it (a file name, "bundled sample", ...).
    layout : str
        The layout the log was read as (``"x-io"``, ``"columns"``, ...).
    frame : str
        The output frame, a key of ``sensorframes.FRAMES`` (``"ned"``, ``"android"``, ``"win8"``): the
        earth axes of the quaternion, the sensor axes of the magnetometer arrays.
    method : str
        How the orientation was computed (``"ecompass"``, ``"vqf"``, ...), as ``orient --method`` names it.
    time : (n,) float64 or None
        Seconds since the first sample (the first value 0), increasing; None when the log has no time
        (the page then counts samples).
    roll, pitch, yaw, compass, tilt, inclination : (n,) float64
        Degrees, as ``sensorframes orient`` writes them in ``frame``: Euler angles in the frame's
        ranges, the compass heading in [0, 360) from magnetic north, tilt in [0, 180], the
        geomagnetic inclination (dip, positive below the horizon; NaN without a magnetometer).
    quaternion : (n, 4) float64
        ``q0, q1, q2, q3``, scalar first, global->sensor (``v_sensor = R @ v_global`` with
        ``R = sensorframes.matrix_from_quaternion(q)``) in ``frame``'s earth axes.
    valid : (n,) bool
        False for the rows ``orient`` flags invalid (drawn as gaps; their angles are not read).
    true_heading, declination : (n,) float64 or None
        Degrees: the heading from true north in [0, 360), and the declination added (east positive).
    mag_raw, mag_calibrated : (n, 3) float64 or None
        The magnetometer in uT in ``frame``'s sensor axes, as read and after the calibration.
    field_intensity : float or None
        The field model's total intensity F at the log's place and date, in uT.
    field_inclination : float or None
        The field model's inclination at the log's place, degrees (positive down).
    disturbed : (n,) bool or None
        VQF's magnetic disturbance flag.
    findings : tuple of Finding
        What was read and inferred (accelerometer, magnetometer, heading, time, ...), in page order.
    summary : tuple of str
        The run's summary lines (``orient``'s own), shown as they are.
    notes : tuple of sensorframes.log.settle.Note
        Sentences to show beside the findings (what a run decided or doubts; info or warning).
    row : (n,) int64 or None
        Each row's number in the log (0 for the first), increasing; None when the rows are the log's
        every row in order.
    decimation : Decimation or None
        How these rows were chosen from a longer log (None: they are all of it).
    device_compass, device_tilt : (n,) float64 or None
        The device's own estimate in the log (PX4's vehicle_attitude, Sensor Logger's Orientation.csv, ...):
        its compass heading and tilt in degrees, in ``frame``.
    tilt_error, heading_error : (n,) float64 or None
        Degrees, ours against the device's: the angle between the two verticals, and the device's heading
        minus ours in (-180, 180] (:func:`sensorframes.orient.compare.tilt_and_heading_errors`).
    comparison : sensorframes.orient.compare.Comparison or None
        The figures of the comparison, over every row of the log.
    heading_from : str
        What the heading is measured from, as the page says it: ``"magnetic north"`` (a magnetometer),
        ``"the first sample"`` (6-axis fusion: no magnetometer) or ``"nothing"`` (tilt only: no heading).
    """

    log: str
    layout: str
    frame: str
    method: str
    time: np.ndarray | None
    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    compass: np.ndarray
    tilt: np.ndarray
    inclination: np.ndarray
    quaternion: np.ndarray
    valid: np.ndarray
    true_heading: np.ndarray | None = None
    declination: np.ndarray | None = None
    mag_raw: np.ndarray | None = None
    mag_calibrated: np.ndarray | None = None
    field_intensity: float | None = None
    field_inclination: float | None = None
    disturbed: np.ndarray | None = None
    findings: tuple[Finding, ...] = ()
    summary: tuple[str, ...] = ()
    notes: tuple[Note, ...] = ()
    row: np.ndarray | None = None
    decimation: Decimation | None = None
    heading_from: str = "magnetic north"
    device_compass: np.ndarray | None = None
    device_tilt: np.ndarray | None = None
    tilt_error: np.ndarray | None = None
    heading_error: np.ndarray | None = None
    comparison: object = None

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {', '.join(FRAMES)}, got {self.frame!r}")
        n = np.shape(self.roll)[0] if np.ndim(self.roll) == 1 else -1
        if n < 1:
            raise ValueError(f"roll must be a 1-D array of at least one row, got shape {np.shape(self.roll)}")
        put = object.__setattr__
        for name in ANGLE_NAMES:
            put(self, name, _column(getattr(self, name), name, n, np.float64))
        put(self, "quaternion", _column(self.quaternion, "quaternion", n, np.float64, 4))
        put(self, "valid", _column(self.valid, "valid", n, bool))
        put(self, "time", _optional(self.time, "time", n, np.float64))
        if self.time is not None and np.any(np.diff(self.time[np.isfinite(self.time)]) < 0):
            raise ValueError("time must not decrease (seconds since the first sample)")
        for name in ("true_heading", "declination", "device_compass", "device_tilt", "tilt_error", "heading_error"):
            put(self, name, _optional(getattr(self, name), name, n, np.float64))
        for name in ("mag_raw", "mag_calibrated"):
            put(self, name, _optional(getattr(self, name), name, n, np.float64, 3))
        put(self, "disturbed", _optional(self.disturbed, "disturbed", n, bool))
        put(self, "field_intensity", _number(self.field_intensity, "field_intensity"))
        put(self, "field_inclination", _number(self.field_inclination, "field_inclination"))
        for name, kind in (("findings", Finding), ("notes", Note)):
            items = tuple(getattr(self, name))
            if not all(isinstance(i, kind) for i in items):
                raise TypeError(f"{name} must hold {kind.__name__} values")
            put(self, name, items)
        put(self, "summary", tuple(str(s) for s in self.summary))
        put(self, "row", _optional(self.row, "row", n, np.int64))
        if self.row is not None and np.any(np.diff(self.row) <= 0):
            raise ValueError("row must increase (the rows' numbers in the log)")
        if self.decimation is not None and not isinstance(self.decimation, Decimation):
            raise TypeError("decimation must be a Decimation or None")
        if self.heading_from not in HEADING_FROM:
            raise ValueError(f"heading_from must be one of {', '.join(HEADING_FROM)}, got {self.heading_from!r}")

    @property
    def log_rows(self) -> int:
        """The log's rows (more than :attr:`rows` when the rows were decimated as the log was read)."""
        return self.decimation.rows if self.decimation is not None else self.rows

    @property
    def log_invalid(self) -> int:
        """The log's invalid rows, counted on every row."""
        return self.decimation.invalid if self.decimation is not None else int(np.count_nonzero(~self.valid))

    @property
    def rows(self) -> int:
        """n, the number of rows."""
        return int(self.roll.shape[0])

    @classmethod
    def from_columns(cls, columns: Mapping[str, Sequence | np.ndarray], *, log: str, layout: str, frame: str,
                     method: str, time: Sequence | np.ndarray | None = None, **extra) -> ReportData:
        """A ReportData from ``orient``'s output columns by name.

        ``columns`` holds ``roll, pitch, yaw, compass, tilt, inclination, q0, q1, q2, q3, valid`` and
        optionally ``true_heading``, ``declination`` (the names ``sensorframes orient`` writes);
        ``time`` is seconds since the first sample; ``extra`` are the other fields by name.
        """
        missing = [c for c in ANGLE_NAMES + QUATERNION_NAMES + ("valid",) if c not in columns]
        if missing:
            raise ValueError(f"orientation columns missing: {', '.join(missing)}")
        angles = {c: columns[c] for c in ANGLE_NAMES}
        optional = {c: columns[c] for c in ("true_heading", "declination") if c in columns}
        q = np.stack([np.asarray(columns[c], dtype=np.float64) for c in QUATERNION_NAMES], axis=-1)
        return cls(log=log, layout=layout, frame=frame, method=method, time=time, quaternion=q,
                   valid=columns["valid"], **angles, **optional, **extra)
