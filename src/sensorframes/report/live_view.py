"""``listen --view``: a live page of the orientation as it streams, served on this computer.

One HTML page (``assets/live.html``: its script and style inline, nothing loaded from the network)
and one stream of server-sent events (``/events``, the browser's ``EventSource``): after each batch
:meth:`LiveView.publish` sends the last row (heading, tilt, roll and pitch in degrees, and the
device's axes on the screen for the 3D drawing) and the rows since the last event, at most
:data:`POINTS_PER_S` per second of data, for the scrolling plot. Standard library only
(``http.server`` in a thread); it binds the host given (127.0.0.1 unless told otherwise).
"""

from __future__ import annotations

import http.server
import json
import queue
import socketserver
import threading
import time
from pathlib import Path

import numpy as np

from ..errors import UsageError
from ..quaternion import matrix_from_quaternion

PAGE = Path(__file__).resolve().parent / "assets" / "live.html"
POINTS_PER_S = 20
"""Plot points sent per second of data (the page keeps the last minute)."""
MAX_BACKLOG = 256
"""Events waiting for a slow page; past that the oldest are dropped (the next one carries the state)."""
ENU = {"E": (1, 0, 0), "W": (-1, 0, 0), "N": (0, 1, 0), "S": (0, -1, 0), "U": (0, 0, 1), "D": (0, 0, -1)}
ELEVATION = np.radians(30.0)
SCREEN = np.array([[1.0, 0, 0], [0, -np.sin(ELEVATION), -np.cos(ELEVATION)],
                   [0, -np.cos(ELEVATION), np.sin(ELEVATION)]])
"""East, north, up -> the page's x (right), y (down), z (toward the viewer): seen from the south, looking north
and 30 deg down (so that a device lying flat shows its face)."""


def screen_axes(q: np.ndarray, earth_axes: str) -> list[float]:
    """The device's x, y, z axes in the page's coordinates (columns of a 3x3, row-major), for the
    global->sensor quaternion ``q`` (scalar first) of a frame whose earth axes are ``earth_axes``
    (``"NED"``, ``"ENU"``)."""
    a = np.array([ENU[c] for c in earth_axes.upper()], dtype=float)  # row i: earth axis i in E, N, U
    r = matrix_from_quaternion(np.asarray(q, dtype=float))
    return [round(float(v), 5) for v in (SCREEN @ a.T @ r.T).ravel()]


class _Handler(http.server.BaseHTTPRequestHandler):
    timeout = 5.0

    def log_message(self, format, *args) -> None:  # noqa: A002 - the base class's name
        pass

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        view: _Server = self.server  # type: ignore[assignment]
        if self.path.split("?")[0] == "/events":
            return self._events(view)
        if self.path.split("?")[0] not in ("/", "/index.html"):
            self.send_error(404)
            return None
        body = view.page
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)
        return None

    def _events(self, view: _Server) -> None:
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.close_connection = True
        mine = view.subscribe()
        try:
            while True:
                try:
                    event = mine.get(timeout=0.25)
                except queue.Empty:
                    if view.closing.is_set():  # every event sent: the stream ends
                        break
                    self.wfile.write(b": keep-alive\n\n")  # a page gone away shows here
                    self.wfile.flush()
                    continue
                self.wfile.write(b"data: " + event + b"\n\n")
                self.wfile.flush()
        except OSError:
            pass  # the page was closed
        finally:
            view.unsubscribe(mine)


class _Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    block_on_close = False

    def __init__(self, address, page: bytes):
        self.page = page
        self.closing = threading.Event()
        self.clients: list[queue.Queue] = []
        self.last: bytes | None = None
        self.lock = threading.Lock()
        super().__init__(address, _Handler)

    def subscribe(self) -> queue.Queue:
        q: queue.Queue = queue.Queue(MAX_BACKLOG)
        with self.lock:
            if self.last is not None:
                q.put_nowait(self.last)
            self.clients.append(q)
        return q

    def unsubscribe(self, q: queue.Queue) -> None:
        with self.lock:
            if q in self.clients:
                self.clients.remove(q)

    def send(self, event: bytes, state: bytes) -> None:
        with self.lock:
            self.last = state
            for q in self.clients:
                try:
                    if q.full():
                        q.get_nowait()  # the oldest goes: the page draws the newest
                    q.put_nowait(event)
                except (queue.Empty, queue.Full):  # its reader took or left one meanwhile: the next event tells
                    pass

    def handle_error(self, request, client_address) -> None:
        pass  # a page closed mid-event: nothing to say


class LiveView:
    """The page's server (see the module notes): :meth:`start`, :meth:`publish` each batch, :meth:`close`.

    ``host``, ``port``: where it listens (port 0: a free one, :attr:`url` then names it); ``frame``'s
    earth axes place the 3D device; ``time_unit`` (``"ns"``, ``"us"``) turns the time column into seconds."""

    def __init__(self, host: str, port: int, *, frame_axes: str, time_unit: str, label: str = ""):
        self.host, self.port = host, port
        self.axes, self.scale = frame_axes, {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[time_unit]
        self.label = label
        self.server: _Server | None = None
        self.t0: int | None = None
        self.next_t = -np.inf  # the next plot point's time (s)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def start(self) -> None:
        page = PAGE.read_bytes().replace(b"{{LABEL}}", self.label.replace("<", "&lt;").encode())
        try:
            self.server = _Server((self.host, self.port), page)
        except OSError as exc:
            raise UsageError(f"--view {self.host}:{self.port}: cannot listen there: {exc.strerror or exc}") from None
        self.port = self.server.server_address[1]
        threading.Thread(target=self.server.serve_forever, kwargs={"poll_interval": 0.1},
                         name="sensorframes-view", daemon=True).start()

    def publish(self, out: dict, time_column: str) -> None:
        """One batch of ``orient``'s columns: its last valid row, and plot points since the last event."""
        if self.server is None:
            return
        t = np.asarray(out[time_column])
        valid = np.asarray(out["valid"], dtype=bool)
        if not valid.any():
            return
        if self.t0 is None:
            self.t0 = int(t[np.flatnonzero(valid)[0]])
        secs = (t - self.t0).astype(np.float64) * self.scale
        names = ("compass", "tilt", "roll", "pitch")
        points = []
        for k in np.flatnonzero(valid):
            if secs[k] >= self.next_t:
                points.append([round(float(secs[k]), 3)] + [_num(out[n][k]) for n in names])
                self.next_t = secs[k] + 1.0 / POINTS_PER_S
        k = int(np.flatnonzero(valid)[-1])
        state = {"t": round(float(secs[k]), 3), **{n: _num(out[n][k]) for n in names}}
        q = np.array([out[f"q{j}"][k] for j in range(4)], dtype=float)
        if np.isfinite(q).all():
            state["axes"] = screen_axes(q, self.axes)
        self.server.send(json.dumps({**state, "points": points}).encode(), json.dumps({**state, "points": []}).encode())

    def close(self, drain_s: float = 1.0) -> None:
        """Stop serving, once the pages were sent what they have not yet seen (at most ``drain_s`` seconds)."""
        if self.server is not None:
            self.server.closing.set()
            deadline = time.monotonic() + drain_s
            while time.monotonic() < deadline and any(not q.empty() for q in list(self.server.clients)):
                time.sleep(0.02)
            self.server.shutdown()
            self.server.server_close()
            self.server = None


def _num(v) -> float | None:
    v = float(v)
    return round(v, 3) if np.isfinite(v) else None
