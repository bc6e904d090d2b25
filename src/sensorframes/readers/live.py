"""Live sources: a stream of sensor messages as the tables a log's reader makes, batch by batch.

A source (:mod:`.live_sensorlogger`, :mod:`.live_mavlink`) puts :class:`Packet` s in a queue from a
thread of its own: each an ordering number (a message id, or None), and samples ``(stream key, time
stamp, values)``. :class:`LiveStream` turns them into rows:

- **order**: packets are released in the order of their number (:class:`Reorder`): one that comes
  early waits for the missing ones at most ``hold_s`` seconds (or ``max_pending`` packets), a
  duplicate is dropped, a late one is used for what it still can;
- **settling**: the first rows wait only until the sample rate can be read (``settle_rows`` stamps of
  the clock stream spanning ``settle_s`` seconds of the stream's own time) and the sensors present
  are known; the source then states the table (:class:`StreamPlan`) and its
  :class:`~sensorframes.log.conventions.LayoutFacts`, and :meth:`LiveStream.window` is the log
  :func:`~sensorframes.log.conventions.settle_conventions` reads (the same settling as a file's);
- **one clock**: the rows are the clock stream's stamps; every other stream is interpolated onto
  them (NaN outside its span) or takes the nearest sample (a quaternion), as the file readers do
  (:mod:`.merge`); a row is written once every stream has passed its stamp, or lags more than
  ``max_lag_s`` of stream time behind the clock (the row is then NaN there, ``valid=false``).

:func:`.listen.listen` orients the batches (the Python interface), as ``sensorframes listen`` does.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import queue
import time as clock
from collections import deque
from collections.abc import Callable, Iterator

import numpy as np

from ..errors import UsageError
from ..log.conventions import Given, LayoutFacts, Sample
from .clock import onto

SETTLE_ROWS = 16
"""Clock stamps the sample rate is read from (15 steps: the median step of a phone's jittery clock)."""
SETTLE_S = 0.5
"""Stream time (s) the first rows wait at least, so that every sensor streaming has been seen."""
HOLD_S = 0.25
"""How long (s, wall clock) a packet that came early waits for the ones before it."""
MAX_PENDING = 64
"""Packets held for reordering at most; past that the earliest is released."""
MAX_LAG_S = 1.0
"""Stream time (s) a sensor may lag behind the clock before rows are written without it (NaN there)."""
POLL_S = 0.05
"""How often (s) the loop looks at its stop condition while no message comes."""
UNIT_NS = {"ns": 1, "us": 1_000, "ms": 1_000_000}


@dataclasses.dataclass
class Packet:
    """One message of a live source: its ordering number (None: arrival order), its session, its
    samples ``(stream key, time stamp, values)``, and how many entries were ``ignored`` (a sensor not
    read) or ``bad`` (not numbers)."""

    order: int | None
    session: str | None
    samples: list
    ignored: int = 0
    bad: int = 0


@dataclasses.dataclass(frozen=True)
class StreamPlan:
    """The table a source's streams make: the ``clock`` stream's stamps are its rows; ``columns`` names
    each stream's columns; ``added`` is a stream summed onto the clock's values (Sensor Logger's gravity
    onto its gravity-free accelerometer); ``nearest`` streams take the nearest sample; ``time`` the time
    column's name; ``notes`` say how it was made."""

    clock: str
    columns: dict[str, tuple[str, ...]]
    added: str | None = None
    nearest: tuple[str, ...] = ()
    time: str = "time"
    notes: tuple[str, ...] = ()

    @property
    def waited(self) -> tuple[str, ...]:
        """The streams a row waits for."""
        return tuple(k for k in self.columns if k != self.clock) + ((self.added,) if self.added else ())


def resample(t: np.ndarray, stamps: np.ndarray, values: np.ndarray, nearest: bool = False) -> np.ndarray:
    """``values`` (n, k) at the stamps ``t``: linear, NaN outside ``stamps``' span, or the nearest sample
    (the earlier on a tie); integer stamps differenced from ``t[0]`` in int64 first (exact).

    The shared clock's rule (:func:`.clock.onto`), the one a file's readers apply, as an (len(t), k) array."""
    if len(stamps) == 0 or len(t) == 0 or values.shape[1] == 0:
        return np.full((len(t), values.shape[1]), np.nan)
    return np.stack(onto(t, stamps, values, nearest), axis=-1)


class Reorder:
    """Packets released in the order of their number (see the module notes); counts what it did."""

    def __init__(self, hold_s: float = HOLD_S, max_pending: int = MAX_PENDING,
                 now: Callable[[], float] = clock.monotonic):
        self.hold_s, self.max_pending, self.now = hold_s, max_pending, now
        self.heap: list = []
        self.next: int | None = None
        self.highest: int | None = None
        self.recent: deque = deque(maxlen=4096)
        self.known: set[int] = set()
        self.reordered = self.duplicates = self.late = 0
        self._seq = itertools.count()

    def push(self, packet: Packet) -> list[Packet]:
        """Take a packet; the packets now released, in order."""
        n = packet.order
        if n is None:
            return [packet]
        if n in self.known:
            self.duplicates += 1
            return []
        self._remember(n)
        if self.highest is not None and n < self.highest:
            self.reordered += 1
        self.highest = n if self.highest is None else max(self.highest, n)
        if self.next is not None and n < self.next:
            self.late += 1
            return [packet]
        heapq.heappush(self.heap, (n, self.now(), next(self._seq), packet))
        return self.ready()

    def _remember(self, n: int) -> None:
        if len(self.recent) == self.recent.maxlen:
            self.known.discard(self.recent[0])
        self.recent.append(n)
        self.known.add(n)

    def ready(self, flush: bool = False) -> list[Packet]:
        """The packets due: the next expected, those held ``hold_s``, or all of them with ``flush``."""
        out = []
        now = self.now()
        while self.heap:
            n, came, _, packet = self.heap[0]
            due = (flush or (self.next is not None and n <= self.next) or (self.next is None and n == 0)
                   or now - came >= self.hold_s or len(self.heap) > self.max_pending)
            if not due:
                break
            heapq.heappop(self.heap)
            out.append(packet)
            self.next = n + 1 if self.next is None else max(self.next, n + 1)
        return out


class Aligner:
    """Per-stream buffers put onto the clock stream's stamps (see the module notes)."""

    def __init__(self, plan: StreamPlan, max_lag: int):
        self.plan, self.max_lag = plan, max_lag
        self.width = {k: len(names) for k, names in plan.columns.items()}
        if plan.added:
            self.width[plan.added] = self.width[plan.clock]
        # each stream: its samples so far, sorted (arrays), and those added since (lists, sorted when next read)
        self.sorted: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.times: dict[str, list] = {}
        self.values: dict[str, list] = {}
        self.last: int | None = None  # the last stamp written
        self.late = 0
        self.read = {plan.clock, *plan.waited}  # the streams kept

    def add(self, key: str, t: int, values: tuple) -> None:
        if key not in self.read:
            return
        if key == self.plan.clock and self.last is not None and t <= self.last:
            self.late += 1  # its row is written already
            return
        self.times.setdefault(key, []).append(t)
        self.values.setdefault(key, []).append(values)

    def _arrays(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        width = self.width[key]
        t, v = self.sorted.get(key, (np.zeros(0, dtype=np.int64), np.zeros((0, width))))
        if self.times.get(key):
            t = np.concatenate([t, np.asarray(self.times[key], dtype=np.int64)])
            v = np.concatenate([v, np.asarray(self.values[key], dtype=np.float64).reshape(-1, width)])
            self.times[key], self.values[key] = [], []
            if np.any(np.diff(t) < 0):  # a sample came out of order: a stable sort keeps equal stamps in order
                order = np.argsort(t, kind="stable")
                t, v = t[order], v[order]
            self.sorted[key] = (t, v)
        return t, v

    def rows(self, final: bool = False, consume: bool = True) -> dict[str, np.ndarray] | None:
        """The rows due (all of them with ``final``) as columns; None when none is. ``consume=False``
        looks without taking (the settling window)."""
        plan = self.plan
        t, v = self._arrays(plan.clock)
        if len(t) == 0:
            return None
        streams = {k: self._arrays(k) for k in plan.waited}
        n = len(t)
        if not final:
            horizon = None
            for ts, _ in streams.values():
                lag = t[-1] - (ts[-1] if len(ts) else t[0] - self.max_lag - 1)
                if lag <= self.max_lag:
                    horizon = ts[-1] if horizon is None else min(horizon, ts[-1])
            if horizon is not None:
                n = int(np.searchsorted(t, horizon, side="right"))
        if n == 0:
            return None
        rows = t[:n]
        accel = v[:n]
        if plan.added:
            accel = accel + resample(rows, *streams[plan.added])
        out: dict[str, np.ndarray] = {plan.time: rows}
        out.update(zip(plan.columns[plan.clock], accel.T))
        for key, names in plan.columns.items():
            if key != plan.clock:
                out.update(zip(names, resample(rows, *streams[key], nearest=key in plan.nearest).T))
        if consume:
            self._consume(rows[-1], n, streams)
        return out

    def _consume(self, last: int, n: int, streams: dict) -> None:
        self.last = int(last)
        t, v = self.sorted[self.plan.clock]
        self.sorted[self.plan.clock] = (t[n:], v[n:])
        for k, (ts, vs) in streams.items():
            keep = max(int(np.searchsorted(ts, last, side="right")) - 1, 0)  # the sample before the next row too
            self.sorted[k] = (ts[keep:], vs[keep:])


@dataclasses.dataclass
class LiveWindow:
    """The first rows of a stream as the log settling reads (what :class:`~.log.LogSource` offers a file):
    ``facts``, ``sample``, ``label``, ``names``."""

    label: str
    plan: StreamPlan
    layout: LayoutFacts
    columns: dict[str, np.ndarray]
    reader: object = None

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def facts(self, given: Given, require=("accel",)) -> LayoutFacts:
        for name in [*(given.accel or ()), *(given.gyro or ()), *(given.mag or ())]:
            if name not in self.columns:
                raise UsageError(f"{self.label}: no column {name!r}; a live stream's columns are "
                                 f"{', '.join(repr(n) for n in self.names)}")
        return self.layout

    def sample(self, facts: LayoutFacts, given: Given, limit: int | None = None) -> Sample:
        return Sample(self.columns, len(self.columns[self.plan.time]), False)


class LiveStream:
    """A started source's packets as settled rows (see the module notes). ``counts()`` says what was
    received, dropped and reordered."""

    def __init__(self, source, *, settle_rows: int = SETTLE_ROWS, settle_s: float = SETTLE_S,
                 hold_s: float = HOLD_S, max_lag_s: float = MAX_LAG_S):
        self.source = source
        self.settle_rows = settle_rows
        self.unit = UNIT_NS[source.time_unit]
        self.settle_span = int(settle_s * 1e9 / self.unit)
        self.max_lag = int(max_lag_s * 1e9 / self.unit)
        self.reorder = Reorder(hold_s)
        self.early: dict[str, list] = {}  # samples before the plan is known
        self.aligner: Aligner | None = None
        self.session: str | None = None
        self.tally = {"messages": 0, "samples": 0, "ignored": 0, "bad": 0, "other_session": 0, "rows": 0}

    def counts(self) -> dict[str, int]:
        """received, dropped (with why), reordered: the stream's account so far."""
        c = dict(self.tally)
        c.update(self.source.counts)
        c["reordered"] = self.reorder.reordered
        c["duplicates"] = self.reorder.duplicates
        c["late"] = self.reorder.late + (self.aligner.late if self.aligner else 0)
        return c

    def _take(self, packet: Packet) -> None:
        self.tally["messages"] += 1
        self.tally["ignored"] += packet.ignored
        self.tally["bad"] += packet.bad
        if packet.session is not None:
            if self.session is None:
                self.session = packet.session
            elif packet.session != self.session:  # another recording: its clock is not this one's
                self.tally["other_session"] += 1
                return
        for key, t, values in packet.samples:
            self.tally["samples"] += 1
            if self.aligner is not None:
                self.aligner.add(key, t, values)
            else:
                self.early.setdefault(key, []).append((t, values))

    def _pump(self, wait: float) -> None:
        """Take what came within ``wait`` seconds, and release what is due."""
        got = []
        try:
            got.append(self.source.messages.get(timeout=wait) if wait > 0 else self.source.messages.get_nowait())
            while len(got) < 1024:
                got.append(self.source.messages.get_nowait())
        except queue.Empty:
            pass
        for packet in got:
            for p in self.reorder.push(packet):
                self._take(p)
        for p in self.reorder.ready():
            self._take(p)

    def _drain(self) -> None:
        """Everything that came, released now (the stream stops): what is queued, then what is held."""
        for _ in range(self.source.messages.qsize() // 1024 + 1):
            self._pump(0.0)
        for p in self.reorder.ready(flush=True):
            self._take(p)

    def _settled(self, final: bool) -> bool:
        clock_key = next((k for k in self.source.clocks if k in self.early), None)
        stamps = sorted(t for t, _ in self.early.get(clock_key, ())) if clock_key else []
        if final:
            return len(stamps) >= 3
        return len(stamps) >= self.settle_rows and stamps[-1] - stamps[0] >= self.settle_span

    def window(self, stop: Callable[[], bool]) -> LiveWindow | None:
        """Wait for the settling window (None when ``stop`` came first with too few rows); the plan then holds."""
        while True:
            stopping = stop()
            if stopping:
                self._drain()
            if self._settled(stopping):
                break
            if stopping:
                return None
            self._pump(POLL_S)
        plan = self.source.plan(set(self.early))
        location = None
        if "location" in self.early:
            fixes = np.asarray([v for _, v in self.early["location"]], dtype=float)
            ok = ~((fixes[:, 0] == 0) & (fixes[:, 1] == 0))  # (0, 0): a placeholder before the first fix
            if ok.any():
                location = (float(np.median(fixes[ok, 0])), float(np.median(fixes[ok, 1])))
        self.aligner = Aligner(plan, self.max_lag)
        for key, samples in self.early.items():
            for t, values in samples:
                self.aligner.add(key, t, values)
        self.early = {}
        columns = self.aligner.rows(final=True, consume=False)
        return LiveWindow(self.source.label, plan, self.source.facts(plan, location), columns)

    def batches(self, stop: Callable[[], bool]) -> Iterator[dict[str, np.ndarray]]:
        """The rows as column batches, as they become due, until ``stop()``; then the rest (NaN where a
        stream has ended). :meth:`window` first."""
        while True:
            stopping = stop()
            if stopping:
                self._drain()
            rows = self.aligner.rows(final=stopping)
            if rows is not None:
                self.tally["rows"] += len(rows[self.aligner.plan.time])
                yield rows
            if stopping:
                return
            self._pump(POLL_S)


__all__ = ["Aligner", "LiveStream", "LiveWindow", "Packet", "Reorder", "StreamPlan", "resample"]
