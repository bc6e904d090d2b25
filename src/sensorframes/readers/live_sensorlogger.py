"""Sensor Logger's HTTP push, live: a small HTTP server the app posts its readings to.

The app (the gear icon on its Logger page: HTTP Push, to ``http://HOST:PORT/``; its documentation,
awesome-sensor-logger's PUSHING.md) POSTs JSON messages, once every batch period,
``{"messageId": int, "sessionId": str, "deviceId": str, "payload": [{"name": str, "time": int,
"values": {...}}, ...]}``: ``time`` in ns since the Unix epoch, ``values`` ``{x, y, z}`` for the
vector sensors and ``{qw, qx, qy, qz, roll, pitch, yaw}`` for ``orientation``; several sensors and
samples per message, messages possibly out of order (``messageId`` orders them).

The sensor names are those of the app's export files, in lower case, and mean what the files do
(:mod:`.merge` states them): ``totalacceleration`` includes gravity, the live ``accelerometer``
excludes it, so ``gravity`` is summed onto it (interpolated onto its stamps) and the accelerometer
alone is refused. The push is the app's standardised convention (Android's: the applied force,
acceleration-positive), so no flag is needed; the table it makes has the columns and facts of a
Sensor Logger export read from files (its layout, :data:`.layouts.LAYOUTS`' ``sensor-logger``): ENU
device axes, m/s^2, rad/s, uT, ``time`` in ns since the epoch.

Every request is answered: 200 (exactly; the app counts any other code as a failure) for a message
taken, 4xx for a malformed, oversized or unlengthed one, and the server goes on; nothing is printed
(the counts are in :attr:`PushServer.counts`). Standard library only (``http.server`` in a thread).
"""

from __future__ import annotations

import dataclasses
import http.server
import json
import math
import queue
import socketserver
import threading

from ..errors import DataError, UsageError
from ..log.conventions import LayoutFacts
from .layouts import header_facts
from .live import Packet, StreamPlan

SCHEME = "sensor-logger"
MAX_BODY_BYTES = 8 << 20
"""The largest message body read (8 MiB; a second of six sensors at 500 Hz is some 0.5 MiB): larger ones get 413."""
MAX_QUEUED = 4096
"""Messages waiting for the consumer; past that a message gets 503 (the app retries or reports it)."""
REQUEST_TIMEOUT_S = 5.0
"""Each connection's socket timeout: a request sent in part is given up after this long (408 or closed)."""

VECTOR = ("x", "y", "z")
STREAMS = {"totalacceleration": ("accel", VECTOR), "accelerometer": ("linear", VECTOR), "gravity": ("gravity", VECTOR),
           "gyroscope": ("gyro", VECTOR), "magnetometer": ("mag", VECTOR),
           "orientation": ("quat", ("qx", "qy", "qz", "qw")), "location": ("location", ("latitude", "longitude"))}
"""Push sensor name -> (stream key, the value names read, in order). Other sensors are counted and ignored."""
COLUMNS = {"accel": tuple(f"TotalAcceleration {c} (m/s^2)" for c in VECTOR),
           "gyro": tuple(f"Gyroscope {c} (rad/s)" for c in VECTOR),
           "mag": tuple(f"Magnetometer {c} (uT)" for c in VECTOR), "quat": ("qx", "qy", "qz", "qw")}
"""Each stream's columns in the table: the names the export's reader (:mod:`.merge`) gives them."""
SIGN_WHY = ("Sensor Logger's HTTP push: the app's standardised units and frames (Android's convention, the applied "
            "force)")


def parse_message(body: bytes) -> Packet:
    """A push message as a :class:`~.live.Packet`; ValueError saying why when it is not one.

    Entries of an unknown sensor, or whose time or values are not numbers, are left out and counted
    (``Packet.ignored``, ``Packet.bad``); a body that is not a JSON object with a ``payload`` list is refused.
    """
    try:
        doc = json.loads(body)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"not JSON: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("payload"), list):
        raise ValueError("not a Sensor Logger push message (a JSON object with a 'payload' list)")
    order = doc.get("messageId")
    if order is not None and (isinstance(order, bool) or not isinstance(order, int)):
        raise ValueError("'messageId' is not an integer")
    samples, ignored, bad = [], 0, 0
    for entry in doc["payload"]:
        name = entry.get("name") if isinstance(entry, dict) else None
        if not isinstance(name, str):
            bad += 1
            continue
        stream = STREAMS.get(name.lower())
        if stream is None:
            ignored += 1
            continue
        sample = _sample(entry, *stream)
        if sample is None:
            bad += 1
        else:
            samples.append(sample)
    session = doc.get("sessionId")
    return Packet(order, str(session) if session is not None else None, samples, ignored=ignored, bad=bad)


def _sample(entry: dict, key: str, names: tuple[str, ...]):
    t, values = entry.get("time"), entry.get("values")
    if isinstance(t, str) and t.isdigit():
        t = int(t)
    if type(t) is not int or not isinstance(values, dict):
        return None
    try:
        v = tuple([float(values[n]) for n in names])
    except (KeyError, TypeError, ValueError):
        return None
    # float() takes True and "1.5" too: only JSON numbers are readings
    if not all(type(values[n]) in (int, float) for n in names) or not all(map(math.isfinite, v)):
        return None
    return key, t, v


class _Handler(http.server.BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"  # keep-alive: the app posts every batch period
    timeout = REQUEST_TIMEOUT_S
    server_version = "sensorframes-listen"

    def log_message(self, format, *args) -> None:  # noqa: A002 - the base class's name
        pass  # the counts say what happened; stderr is the command's summary

    def _reply(self, code: int, text: str = "") -> None:
        body = text.encode()
        self.send_response(code)
        self.send_header("Content-Type", "text/plain; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        if code != 200:
            self.send_header("Connection", "close")
            self.close_connection = True
        self.end_headers()
        if body and self.command != "HEAD":
            self.wfile.write(body)

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        self._reply(200, "sensorframes listen: Sensor Logger's HTTP push goes here (POST)\n")

    def do_POST(self) -> None:  # noqa: N802
        server: PushServer = self.server  # type: ignore[assignment]
        if self.headers.get("Transfer-Encoding", "").lower() not in ("", "identity"):
            return self._refuse(411, "a Content-Length is needed (no chunked bodies)")
        try:
            length = int(self.headers.get("Content-Length", ""))
        except ValueError:
            return self._refuse(411, "a Content-Length is needed")
        if length < 0:
            return self._refuse(400, "negative Content-Length")
        if length > MAX_BODY_BYTES:
            server.count("oversized")
            return self._refuse(413, f"a message may hold at most {MAX_BODY_BYTES} bytes")
        try:
            body = self.rfile.read(length)
        except TimeoutError:
            server.count("timed_out")
            self.close_connection = True
            return None
        if len(body) < length:  # the sender closed the connection part way
            server.count("truncated")
            self.close_connection = True
            return None
        try:
            packet = parse_message(body)
        except ValueError as exc:
            return self._refuse(400, str(exc))
        try:
            server.messages.put_nowait(packet)
        except queue.Full:
            server.count("overflow")
            return self._reply(503, "busy: the consumer is behind")
        server.count("received")
        return self._reply(200)

    def _refuse(self, code: int, why: str) -> None:
        self.server.count("refused")  # type: ignore[attr-defined]
        self._reply(code, why + "\n")


class PushServer(socketserver.ThreadingMixIn, http.server.HTTPServer):
    """The HTTP server: each message parsed and put in :attr:`messages` (a bounded queue).

    ``counts``: messages ``received`` (200), ``refused`` (4xx: malformed, ``oversized``, no length),
    ``truncated`` or ``timed_out`` bodies, ``overflow`` (503), ``errors`` (a connection that failed)."""

    daemon_threads = True
    block_on_close = False

    def __init__(self, host: str, port: int):
        self.messages: queue.Queue = queue.Queue(MAX_QUEUED)
        self.counts: dict[str, int] = {}
        self._lock = threading.Lock()
        super().__init__((host, port), _Handler)

    def count(self, what: str) -> None:
        with self._lock:
            self.counts[what] = self.counts.get(what, 0) + 1

    def handle_error(self, request, client_address) -> None:
        self.count("errors")  # a reset connection, a broken pipe: counted, never a traceback


@dataclasses.dataclass
class PushSource:
    """``sensor-logger://HOST:PORT`` as a live source (:mod:`.live`): the server, in a thread of its own."""

    host: str
    port: int
    server: PushServer | None = None
    thread: threading.Thread | None = None
    final_counts: dict = dataclasses.field(default_factory=dict)  # the server's, once it is closed
    clocks = ("accel", "linear")  # the streams whose stamps can be the rows, in order of preference

    @property
    def label(self) -> str:
        return f"{SCHEME}://{self.host}:{self.port}"

    @property
    def url(self) -> str:
        """What to enter in the app: its HTTP push URL."""
        return f"http://{self.host}:{self.port}/"

    @property
    def time_unit(self) -> str:
        return "ns"

    def start(self) -> None:
        try:
            self.server = PushServer(self.host, self.port)
        except OSError as exc:
            raise UsageError(f"{self.label}: cannot listen there: {exc.strerror or exc}") from None
        self.port = self.server.server_address[1]  # port 0: the one the system chose
        self.thread = threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.1},
                                       name="sensorframes-push", daemon=True)
        self.thread.start()

    @property
    def messages(self) -> queue.Queue:
        return self.server.messages

    @property
    def counts(self) -> dict[str, int]:
        return dict(self.server.counts) if self.server else dict(self.final_counts)

    def close(self) -> None:
        if self.server is not None:
            self.server.shutdown()
            self.server.server_close()
            self.final_counts = dict(self.server.counts)
            self.server = None

    def plan(self, seen: set[str]) -> StreamPlan:
        """The table the streams seen make: on TotalAcceleration's clock, else the accelerometer's with
        gravity summed on; the gyroscope and magnetometer interpolated, the orientation the nearest sample."""
        if "accel" in seen:
            clock, added, how = "accel", None, "totalacceleration"
        elif "linear" in seen and "gravity" in seen:
            clock, added, how = "linear", "gravity", "accelerometer + gravity (summed)"
        elif "linear" in seen:
            raise DataError("Sensor Logger's live accelerometer excludes gravity; the orientation needs "
                            "TotalAcceleration or Gravity streamed as well (enable it in the app)", self.label)
        else:
            raise DataError("no accelerometer in the stream (TotalAcceleration, or Accelerometer with Gravity); "
                            f"sensors seen: {', '.join(sorted(seen)) or 'none'}", self.label)
        columns = {clock: COLUMNS["accel"]}
        columns.update({k: COLUMNS[k] for k in ("gyro", "mag", "quat") if k in seen})
        notes = [f"Sensor Logger HTTP push on the clock of {how}"]
        notes += [f"{k} linearly interpolated onto it (NaN outside its span)" for k in ("gyro", "mag") if k in seen]
        notes += ["orientation: nearest sample"] if "quat" in seen else []
        return StreamPlan(clock, columns, added=added, nearest=("quat",) if "quat" in seen else (),
                          time="time", notes=tuple(notes))

    def facts(self, plan: StreamPlan, location: tuple[float, float] | None) -> LayoutFacts:
        """The facts of the table ``plan`` makes: what Sensor Logger's layout states of an export's merged
        columns (:func:`.layouts.header_facts`: ENU device axes, the units in the names, the quaternion
        columns), its ``time`` in ns since the epoch, acceleration-positive (the push's convention)."""
        names = [c for cols in plan.columns.values() for c in cols] + [plan.time]
        said = {"accel_sign": SIGN_WHY}
        if location is not None:
            said["location"] = "Sensor Logger's location stream (median of the fixes before the first row)"
        return dataclasses.replace(header_facts(names, self.label, require=("accel",)), name="sensor-logger push",
                                   time_unit="ns", accel_sign="acceleration", location=location,
                                   from_metadata=said)
