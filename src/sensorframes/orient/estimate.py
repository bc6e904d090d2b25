"""The device's own orientation estimate in a log: which one it is, how its quaternion is written, and
the same rotations as the project's quaternion.

A quaternion's *order* (scalar first, ``wxyz``, or last, ``xyzw``), its *direction* in the field's
words of docs/quaternions.md (``sensor->earth``: ``v_earth = q * v_sensor * conj(q)``, or
``earth->sensor``) and its *earth frame* (axis letters such as ``NED``; its north: true, magnetic or
an arbitrary start) are read, for each layout, from what its format documents
(:data:`DOCUMENTED`), then from what the column names say (``qw``, ``motionQuaternionW``: the
scalar), then from the data (:func:`sensorframes.inspection.orientation.infer_orientation`: the
quaternion that predicts the measured gravity, and with a magnetometer the field's heading); what
none settles is refused naming the keyword that does (:class:`EstimateUnsettled`). NumPy only.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from ..conversion import conversion_matrix
from ..inspection.common import remap_axes
from ..inspection.orientation import infer_orientation
from ..log.conventions import LogConventions
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix
from .compare import HeadingOffset

ORDERS = ("wxyz", "xyzw")
DIRECTIONS = ("sensor->earth", "earth->sensor")
MIN_CONFIDENCE = 0.8
"""The confidence the data must give an order or a direction taken from them."""


@dataclasses.dataclass(frozen=True)
class Documented:
    """What a format documents about its orientation estimate (None: not documented).

    ``north``: ``"true"``, ``"magnetic"`` or None; ``source`` where it says so."""

    reference: str
    order: str | None
    direction: str
    vertical: str
    earth: str | None
    north: str | None
    source: str


DOCUMENTED = {
    "px4": Documented("vehicle_attitude", "wxyz", "sensor->earth", "z-down", "NED", "true",
                      "PX4 msg/VehicleAttitude.msg: the rotation from the FRD body frame to the NED earth frame, "
                      "Hamilton, scalar first; EKF2 refers its heading to true north (the declination from its "
                      "GPS position or EKF2_MAG_DECL)"),
    "sensor-logger": Documented("Orientation.csv", "xyzw", "sensor->earth", "z-up", None, None,
                                "Sensor Logger's Orientation.csv: qx, qy, qz, qw of the device's rotation into a "
                                "z-up earth frame (Android's rotation vector, iOS Core Motion's attitude)"),
    "sensorlog": Documented("motionQuaternion", None, "sensor->earth", "z-up", None, None,
                            "SensorLog's motionQuaternion: Core Motion's CMAttitude.quaternion, the device's "
                            "attitude in a z-up reference frame (docs/quaternions.md: sensor->earth by our reading)"),
    "ngimu": Documented("quaternion.csv", "wxyz", "sensor->earth", "z-up", "NWU", "magnetic",
                        "x-io's NGIMU user manual: quaternion.csv's W, X, Y, Z (scalar first) describe the "
                        "orientation of the sensor frame relative to the NWU earth frame, its north the magnetic "
                        "one of the AHRS's magnetometer"),
}
"""The estimates whose conventions their format documents, by layout name (the reader's)."""
_UP_DEFAULT = {"z-up": "ENU", "z-down": "NED"}


class EstimateUnsettled(ValueError):
    """The estimate's convention cannot be read; ``keywords`` name what settles it (``quat_order``...)."""

    def __init__(self, message: str, keywords: tuple[str, ...]):
        super().__init__(message)
        self.keywords = keywords


@dataclasses.dataclass(frozen=True)
class EstimateConvention:
    """How a log's own orientation estimate is written.

    ``reference`` its name; ``columns`` its four columns in file order; ``order`` of those columns
    (``wxyz``, ``xyzw``); ``direction`` (docs/quaternions.md's words); ``earth`` the earth frame's
    axis letters (``earth_known`` False: only its vertical is known, and ``earth`` is a stand-in of
    that vertical, so its headings have an unknown constant offset); ``north`` what the heading is
    referred to: ``"true"``, ``"magnetic"``, ``"magnetic or true"`` (told from the magnetometer:
    north within 45 deg of magnetic north) or ``"not known"``; ``why`` where each fact came from.
    """

    reference: str
    columns: tuple[str, ...]
    order: str
    direction: str
    earth: str
    earth_known: bool
    north: str
    why: str

    def to_dict(self) -> dict[str, str]:
        return {"columns": ", ".join(self.columns), "order": self.order, "direction": self.direction,
                "earth": self.earth if self.earth_known else f"{self.earth} (only its vertical is known)",
                "north": self.north, "why": self.why}


def _order_from_names(columns: tuple[str, ...]) -> str | None:
    """``wxyz`` or ``xyzw`` when the names end in w, x, y, z (``qw``, ``motionQuaternionW(R)``) in
    one of those orders; None when the names do not say (``q0..q3``: the data tell)."""
    letters = "".join(m.group(1).lower() if (m := re.search(r"([wxyzWXYZ])(?:\([^)]*\))?$", c)) else "?"
                      for c in columns)
    return letters if letters in ORDERS else None


def _remapped_mag(conv: LogConventions, mag: np.ndarray | None) -> np.ndarray | None:
    if mag is None or conv.mag is None:
        return None
    return mag if conv.mag.arrangement.value == "x,y,z" else remap_axes(mag, conv.mag.arrangement.value)


def estimate_convention(conv: LogConventions, quat: np.ndarray, accel: np.ndarray, mag: np.ndarray | None = None,
                        *, quat_order: str | None = None, quat_direction: str | None = None,
                        quat_earth: str | None = None) -> EstimateConvention:
    """The convention of ``conv.quat``'s columns ``quat`` (n, 4, file order), given ``accel`` and ``mag``
    as logged (the log's axes, sign and units; the magnetometer in its raw axes).

    ``quat_order``, ``quat_direction`` and ``quat_earth`` (axis letters, e.g. ``"ENU"``) state the facts
    (then nothing is told about them); otherwise the format's documentation, the column names and
    the data (at confidence >= :data:`MIN_CONFIDENCE`) tell them. Raises :class:`EstimateUnsettled`
    (naming those keywords) when the order or direction is told by none; ValueError without an
    estimate, or for a value not of ORDERS / DIRECTIONS.
    """
    if conv.quat is None:
        raise ValueError("the log has no orientation estimate of its own")
    for name, value, allowed in (("quat_order", quat_order, ORDERS), ("quat_direction", quat_direction, DIRECTIONS)):
        if value is not None and value not in allowed:
            raise ValueError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")
    doc = DOCUMENTED.get(conv.layout)
    why: list[str] = [doc.source] if doc else []
    order = quat_order or (doc.order if doc else None) or _order_from_names(conv.quat)
    if order and not quat_order and not (doc and doc.order):
        why.append(f"order {order} from the column names")
    direction = quat_direction or (doc.direction if doc else None)
    sign = conv.accel.sign.value if conv.accel.sign is not None else None
    m = _remapped_mag(conv, mag)
    found = infer_orientation(quat, accel, m, accel_sign=sign)
    if order is None and found.order and found.confidence >= MIN_CONFIDENCE:
        order = found.order
        why.append(f"order {order} told by the data ({found.confidence:.2f})")
    if direction is None and found.direction and found.confidence >= MIN_CONFIDENCE:
        direction = found.direction
        why.append(f"direction {direction} told by the data: it predicts the measured gravity ({found.confidence:.2f})")
    missing = tuple(k for k, v in (("quat_order", order), ("quat_direction", direction)) if v is None)
    if missing:
        reason = found.evidence.get("reason", "the data do not tell it clearly")
        raise EstimateUnsettled(f"the convention of the orientation columns {', '.join(conv.quat)} is not "
                                f"documented by the layout and not told by the data ({reason}); give "
                                f"{' and '.join(k + '=' for k in missing)}", missing)
    vertical = doc.vertical if doc else found.vertical
    if found.confidence >= MIN_CONFIDENCE and found.order and (found.order, found.direction) != (order, direction):
        why.append(f"the data suggest {found.order}, {found.direction} instead ({found.confidence:.2f})")
    earth, known, north = _earth(doc, found, vertical, quat_earth, why)
    return EstimateConvention(doc.reference if doc else "quaternion columns", tuple(conv.quat), order, direction,
                              earth, known, north, "; ".join(why))


def _earth(doc: Documented | None, found, vertical: str | None, quat_earth: str | None,
           why: list[str]) -> tuple[str, bool, str]:
    """(earth letters, whether known, north) of the estimate."""
    if quat_earth is not None:
        why.append(f"earth frame {quat_earth.upper()} as given")
        return quat_earth.upper(), True, "magnetic or true"
    if doc and doc.earth:
        return doc.earth, True, doc.north or "not known"
    if found.earth and (vertical is None or found.vertical == vertical):
        why.append(f"earth frame {found.earth} told by the magnetometer (its north within 45 deg of magnetic "
                   f"north, offset {found.heading_offset_deg:+.1f} deg)")
        return found.earth, True, "magnetic or true"
    if vertical is None:
        raise EstimateUnsettled("the vertical of the orientation estimate's earth frame (z up or down) is not known: "
                                "the accelerometer's sign does not settle it; give quat_earth=", ("quat_earth",))
    why.append(f"earth frame: only its vertical ({vertical}) is known; {_UP_DEFAULT[vertical]} stands in, so the "
               "device's headings carry an unknown constant offset")
    return _UP_DEFAULT[vertical], False, "not known"


def device_quaternions(quat: np.ndarray, est: EstimateConvention, sensor_axes: str) -> np.ndarray:
    """The estimate's rows as the project's global->sensor quaternions (scalar first, q0 >= 0) in NED
    axes, for a sensor whose axes are ``sensor_axes`` (the log's); NaN where a row is not finite."""
    q = np.asarray(quat, dtype=np.float64)
    q = q if est.order == "wxyz" else q[:, [3, 0, 1, 2]]
    if est.direction == "earth->sensor":
        q = q * np.array([1.0, -1.0, -1.0, -1.0])
    r = matrix_from_quaternion(q)  # a sensor->earth quaternion: the project's R, earth -> log sensor axes
    c_s = conversion_matrix(sensor_axes, "NED")
    c_e = conversion_matrix(est.earth, "NED")
    return quaternion_from_matrix(np.einsum("ab,nbc,dc->nad", c_s, r, c_e))


def heading_offset(est: EstimateConvention, *, ours_north: str, declination: float | None = None) -> HeadingOffset:
    """What the heading offset between our orientation and the estimate ``est`` is.

    ``ours_north``: ``"magnetic"`` (our heading follows the magnetometer) or ``"arbitrary"`` (6-axis:
    no magnetometer, the heading starts anywhere); ``declination`` (deg, east positive) where the log
    was recorded, when known.
    """
    d = "" if declination is None else f" ({declination:+.2f} deg here, east positive)"
    if ours_north == "arbitrary":
        return HeadingOffset("arbitrary start", "our heading is 6-axis (no magnetometer): it starts at an arbitrary "
                             "value, so the offset is where it started against the device's; only the heading error "
                             "after the offset means anything")
    if not est.earth_known:
        return HeadingOffset("not known", "the north of the device's earth frame is not known, so the offset "
                             "holds it as well as any disagreement; only the heading error after the offset means "
                             "anything")
    if est.north == "true":
        return HeadingOffset("declination", f"the device refers its heading to true north and we to magnetic north: "
                             f"the offset is the declination{d}, plus any disagreement", declination)
    if est.north == "magnetic":
        return HeadingOffset("same north", "both headings refer to magnetic north: the offset is their disagreement",
                             0.0)
    return HeadingOffset("not known", f"the device's north (magnetic or true) is not documented: the offset is 0 if it "
                         f"refers to magnetic north, the declination{d} if to true north, plus any disagreement",
                         declination)
