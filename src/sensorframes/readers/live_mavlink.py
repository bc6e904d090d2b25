"""MAVLink over UDP, live: an autopilot's IMU as it streams (pymavlink decodes; the ``mavlink`` extra).

Messages read (MAVLink's common message set, v1 or v2 framing):

- ``HIGHRES_IMU``: the table's rows, on its ``time_usec`` (us; since boot, or since the Unix epoch when
  the autopilot knows the time): ``xacc, yacc, zacc`` (m/s^2), ``xgyro, ygyro, zgyro`` (rad/s), ``xmag,
  ymag, zmag`` (gauss), all in the body frame. The table has the columns and facts of PX4's layout
  (:data:`.layouts.LAYOUTS`' ``px4``: FRD body axes, NED when level and nose north, specific force,
  acceleration-positive), the time column named ``time_usec``.
- ``GPS_RAW_INT`` with a 3D fix or better (``lat``, ``lon`` in 1e-7 degrees): where the vehicle is (the
  median of the fixes before the first row, as the ULog reader takes its GPS); ``SYSTEM_TIME``'s
  ``time_unix_usec``: the day (UTC). With both, the field model's declination gives ``true_heading``.
- ``ATTITUDE_QUATERNION`` (``q1..q4``, scalar first, body FRD -> NED): the autopilot's own estimate, the
  nearest sample onto the rows (its ``time_boot_ms`` is on the IMU's clock only when ``time_usec`` counts
  from boot: otherwise it is left out, with a note).

The first system heard is the one read (others are counted). ``SCALED_IMU`` and ``RAW_IMU`` are not read.
"""

from __future__ import annotations

import dataclasses
import datetime
import queue
import socket
import threading

from ..errors import DataError, UsageError
from ..log.conventions import LayoutFacts
from .layouts import header_facts
from .live import Packet, StreamPlan

SCHEME = "mavlink"
ACCEL = tuple(f"accelerometer_m_s2[{k}]" for k in range(3))
GYRO = tuple(f"gyro_rad[{k}]" for k in range(3))
MAG = tuple(f"magnetometer_ga[{k}]" for k in range(3))
QUAT = tuple(f"q[{k}]" for k in range(4))
"""The columns: PX4's names (the ULog reader's, :mod:`.ulog`)."""
IMU_FIELDS = ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "xmag", "ymag", "zmag")
EPOCH_US = 10 ** 15
"""A ``time_usec`` above this (2001-09-09) counts from the Unix epoch, not from boot."""
MAX_QUEUED = 65536


def _dialect():
    try:
        from pymavlink.dialects.v20 import common
    except ImportError:
        raise ImportError('reading MAVLink (mavlink://) needs pymavlink: pip install "sensorframes[mavlink]"') from None
    return common


def _parse(dialect, data: bytes) -> list:
    """The messages of one datagram. A datagram holds whole frames, so each gets a parser of its own
    (10 us): a frame cut short is bad data of its datagram alone, never glued onto the next one's."""
    mav = dialect.MAVLink(None)
    mav.robust_parsing = True  # bad bytes become MAVLink_bad_data messages, never an exception
    return mav.parse_buffer(data) or []


@dataclasses.dataclass
class MavlinkSource:
    """``mavlink://udp:HOST:PORT`` as a live source (:mod:`.live`): a UDP socket read in a thread of its own."""

    host: str
    port: int
    messages: queue.Queue = dataclasses.field(default_factory=lambda: queue.Queue(MAX_QUEUED))
    tally: dict = dataclasses.field(default_factory=dict)
    sock: socket.socket | None = None
    thread: threading.Thread | None = None
    running: threading.Event = dataclasses.field(default_factory=threading.Event)
    epoch: bool = False  # time_usec counts from the Unix epoch
    clocks = ("imu",)  # the stream whose stamps are the rows
    date: datetime.date | None = None  # SYSTEM_TIME's day (UTC)

    @property
    def label(self) -> str:
        return f"{SCHEME}://udp:{self.host}:{self.port}"

    @property
    def time_unit(self) -> str:
        return "us"

    @property
    def counts(self) -> dict[str, int]:
        return dict(self.tally)

    def _count(self, what: str, n: int = 1) -> None:
        self.tally[what] = self.tally.get(what, 0) + n

    def start(self) -> None:
        dialect = _dialect()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((self.host, self.port))
        except OSError as exc:
            self.sock.close()
            raise UsageError(f"{self.label}: cannot listen there: {exc.strerror or exc}") from None
        self.port = self.sock.getsockname()[1]
        self.sock.settimeout(0.1)  # the loop looks at its stop flag this often
        self.running.set()
        self.thread = threading.Thread(target=self._run, args=(dialect,), name="sensorframes-mavlink", daemon=True)
        self.thread.start()

    def _run(self, dialect) -> None:
        while self.running.is_set():
            try:
                data, _ = self.sock.recvfrom(65535)
            except TimeoutError:
                continue
            except OSError:
                break
            try:
                decoded = _parse(dialect, data)
            except Exception:  # noqa: BLE001 - a datagram pymavlink cannot decode is counted, never raised
                self._count("bad")
                continue
            for msg in decoded:
                self._take(msg)

    def _take(self, msg) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self._count("bad")
            return
        self._count("received")
        system = str(msg.get_srcSystem())
        if kind == "HIGHRES_IMU":
            values = tuple(float(getattr(msg, f)) for f in IMU_FIELDS)
            self.epoch = msg.time_usec > EPOCH_US
            packet = Packet(None, system, [("imu", int(msg.time_usec), values)])
        elif kind == "GPS_RAW_INT" and msg.fix_type >= 3:
            packet = Packet(None, system, [("location", int(msg.time_usec), (msg.lat * 1e-7, msg.lon * 1e-7))])
        elif kind == "SYSTEM_TIME" and msg.time_unix_usec > EPOCH_US:
            if self.date is None:
                self.date = datetime.datetime.fromtimestamp(msg.time_unix_usec / 1e6, datetime.timezone.utc).date()
            return
        elif kind == "ATTITUDE_QUATERNION":
            packet = Packet(None, system, [("quat", int(msg.time_boot_ms) * 1000,
                                            (float(msg.q1), float(msg.q2), float(msg.q3), float(msg.q4)))])
        else:
            self._count("ignored")
            return
        try:
            self.messages.put_nowait(packet)
        except queue.Full:
            self._count("overflow")

    def close(self) -> None:
        self.running.clear()
        if self.thread is not None:
            self.thread.join(2.0)
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def plan(self, seen: set[str]) -> StreamPlan:
        """HIGHRES_IMU's rows; the autopilot's quaternion the nearest sample when it is on the same clock."""
        if "imu" not in seen:
            raise DataError("no HIGHRES_IMU message in the stream (the IMU is read from it; SCALED_IMU and RAW_IMU "
                            "are not)", self.label)
        columns = {"imu": ACCEL + GYRO + MAG}
        notes = ["MAVLink HIGHRES_IMU: the rows, on time_usec (us)"]
        if "quat" in seen and not self.epoch:
            columns["quat"] = QUAT
            notes.append("ATTITUDE_QUATERNION (the autopilot's estimate, body FRD -> NED): nearest sample")
        elif "quat" in seen:
            notes.append("ATTITUDE_QUATERNION left out: its time_boot_ms is not on time_usec's epoch clock")
        return StreamPlan("imu", columns, nearest=("quat",), time="time_usec", notes=tuple(notes))

    def facts(self, plan: StreamPlan, location) -> LayoutFacts:
        """PX4's layout, as its header states it (:func:`.layouts.header_facts`), timed by ``time_usec``."""
        names = [c for cols in plan.columns.values() for c in cols]
        facts = header_facts(names, self.label)
        columns = dict(facts.columns)
        if "quat" in plan.columns:
            columns["quat"] = QUAT
        said = {}
        if location is not None:
            said["location"] = "MAVLink GPS_RAW_INT (median of the 3D fixes before the first row)"
        if self.date is not None:
            said["date"] = "MAVLink SYSTEM_TIME (time_unix_usec, UTC)"
        return dataclasses.replace(facts, name="mavlink", columns=columns, time="time_usec", time_unit="us",
                                   location=location, date=self.date, from_metadata=said)
