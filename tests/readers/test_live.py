"""Live sources (issue 31): Sensor Logger's HTTP push replayed on loopback against the same export read
from its files, the server's answers to bad requests, the reordering and the one clock.

Expected values: the export read by ``sensorframes.read_log`` and oriented by ``Recording.orient`` (the
file path), HTTP status codes of RFC 9110, and interpolations worked by hand on straight lines.
"""

from __future__ import annotations

import json
import threading

import livesender
import numpy as np
import pytest

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.listen import open_source
from sensorframes.readers.live import Aligner, LiveStream, Packet, Reorder, StreamPlan
from sensorframes.readers.live_sensorlogger import MAX_BODY_BYTES, parse_message

pytest.importorskip("vqf")
pytest.importorskip("pyarrow")

WAIT_S = 20.0  # every wait below is bounded


def angle_error(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


def run_listen(msgs, folder_kwargs=None, **kwargs):
    """Replay ``msgs`` into ``sf.listen`` on a free loopback port; (its tables concatenated, status codes)."""
    box: dict = {}
    ready = threading.Event()
    done = threading.Event()

    def on_start(src):
        box["src"] = src
        ready.set()

    def send():
        if ready.wait(WAIT_S):
            try:
                box["codes"] = livesender.replay(box["src"].host, box["src"].port, msgs)
            finally:
                done.set()

    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    tables = list(sf.listen("sensor-logger://127.0.0.1:0", on_start=on_start, stop=done.is_set, duration=WAIT_S,
                            **kwargs))
    sender.join(WAIT_S)
    cols = {k: np.concatenate([t[k] for t in tables]) for k in tables[0].columns} if tables else {}
    return cols, box.get("codes", []), tables


def agree_after_first_second(live, ref):
    """Tilt and heading of the rows both have, from one second after the first stamp: max errors (deg)."""
    common, li, ri = np.intersect1d(live["time"], ref["time"], return_indices=True)
    late = common >= common[0] + 1_000_000_000
    li, ri = li[late], ri[late]
    tilt = np.nanmax(np.abs(live["tilt"][li] - ref["tilt"][ri]))
    heading = np.nanmax(angle_error(live["yaw"][li], ref["yaw"][ri]))
    return len(li), tilt, heading


def test_push_replay_agrees_with_the_export_read_from_files():
    msgs = livesender.messages(per_message=7, swap_every=4)
    live, codes, tables = run_listen(msgs)
    assert set(codes) == {200}
    ref = sf.read_log(livesender.EXPORT).orient()
    assert list(live) == list(ref.columns)  # the same columns, in the same order
    assert len(live["time"]) == len(ref["time"])
    assert np.array_equal(live["time"], ref["time"])  # the accelerometer's own epoch-ns stamps
    n, tilt, heading = agree_after_first_second(live, ref)
    assert n > 100
    assert tilt < 0.1 and heading < 0.1
    assert np.array_equal(live["valid"], ref["valid"])


def test_accelerometer_with_gravity_and_a_told_sign():
    """An iOS export (gravity-free accelerometer + gravity, not standardised): gravity summed on, sign told."""
    folder = livesender.DATA / "sensor_logger_ios"
    live, codes, _ = run_listen(livesender.messages(folder, per_message=23, swap_every=3), accel_sign="gravity")
    assert set(codes) == {200}
    ref = sf.read_log(folder).orient()
    assert list(live) == list(ref.columns)
    n, tilt, heading = agree_after_first_second(live, ref)
    assert n > 300
    assert tilt < 0.1 and heading < 0.1


def test_max_rows_is_exact():
    live, _, tables = run_listen(livesender.messages(), max_rows=37)
    assert len(live["time"]) == 37
    assert sum(len(t) for t in tables) == 37


def test_the_gravity_free_accelerometer_alone_is_refused():
    src = open_source("sensor-logger://127.0.0.1:0")
    with pytest.raises(DataError, match="excludes gravity"):
        src.plan({"linear", "gyro"})


@pytest.mark.parametrize("url", ["sensor-logger://127.0.0.1", "sensor-logger://host:99999", "phyphox://a:1",
                                 "127.0.0.1:8000", "mavlink://tcp:127.0.0.1:5760"])
def test_bad_source_urls_are_refused_naming_the_form(url):
    with pytest.raises(sf.errors.UsageError, match="HOST:PORT"):
        open_source(url)


# ---------------------------------------------------------------------------------------------
# the server's answers


@pytest.fixture()
def server():
    src = open_source("sensor-logger://127.0.0.1:0")
    src.start()
    yield src
    src.close()


def test_bad_requests_get_4xx_and_the_server_goes_on(server, capsys):
    host, port = server.host, server.port
    assert livesender.post(host, port, b"{not json") == 400
    assert livesender.post(host, port, b'{"payload": 3}') == 400
    assert livesender.post(host, port, b"[1, 2]") == 400
    # an oversized body: refused on its declared length, before it is read
    answer = livesender.raw(host, port, b"POST / HTTP/1.1\r\nHost: x\r\nContent-Length: %d\r\n\r\n{" %
                            (MAX_BODY_BYTES + 1))
    assert answer.startswith(b"HTTP/1.1 413")
    # no length at all
    assert livesender.raw(host, port, b"POST / HTTP/1.1\r\nHost: x\r\n\r\n").startswith(b"HTTP/1.1 411")
    # half-sent: the header promises 1000 bytes, 10 come, then the sender closes
    assert livesender.raw(host, port, b"POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 1000\r\n\r\n0123456789") == b""
    livesender.raw(host, port, b"POST / HTT")  # a request line cut short, then closed
    good = json.dumps(livesender.messages()[0]).encode()
    assert livesender.post(host, port, good) == 200  # still serving
    assert server.messages.qsize() == 1
    counts = server.counts
    assert counts["received"] == 1 and counts["oversized"] == 1 and counts["truncated"] == 1
    out = capsys.readouterr()
    assert "Traceback" not in out.err + out.out


def test_parse_message_leaves_out_what_it_cannot_read():
    p = parse_message(json.dumps({"messageId": 4, "sessionId": "s", "payload": [
        {"name": "Gyroscope", "time": 10, "values": {"x": 1, "y": 2, "z": 3}},
        {"name": "gyroscope", "time": "11", "values": {"x": 1, "y": "a", "z": 3}},
        {"name": "barometer", "time": 12, "values": {"pressure": 1000}},
        {"time": 13}]}).encode())
    assert p.order == 4 and p.session == "s"
    assert p.samples == [("gyro", 10, (1.0, 2.0, 3.0))]
    assert p.bad == 2 and p.ignored == 1
    with pytest.raises(ValueError, match="messageId"):
        parse_message(b'{"messageId": "x", "payload": []}')


# ---------------------------------------------------------------------------------------------
# order and clock


def test_reorder_releases_in_number_order_and_counts():
    now = [0.0]
    r = Reorder(hold_s=1.0, now=lambda: now[0])
    out = []
    for n in (0, 2, 1, 1, 4, 3):
        out += [p.order for p in r.push(Packet(n, None, []))]
    assert out == [0, 1, 2, 3, 4]
    assert r.duplicates == 1 and r.reordered == 2
    out = [p.order for p in r.push(Packet(6, None, []))]  # 5 never comes
    assert out == []
    now[0] = 1.5  # held long enough
    assert [p.order for p in r.ready()] == [6]
    assert [p.order for p in r.push(Packet(5, None, []))] == [5]  # late: used for what it still can
    assert r.late == 1


def test_aligner_interpolates_onto_the_clock_and_waits_for_the_other_streams():
    plan = StreamPlan("accel", {"accel": ("ax",), "gyro": ("gx",)}, time="t")
    a = Aligner(plan, max_lag=1000)
    for t in (0, 10, 20, 30):
        a.add("accel", t, (1.0,))
    for t in (5, 15):  # the gyroscope reads 2*t: a straight line
        a.add("gyro", t, (2.0 * t,))
    rows = a.rows()
    assert list(rows["t"]) == [0, 10]  # 20 waits for the gyroscope to pass it
    assert np.isnan(rows["gx"][0]) and rows["gx"][1] == 20.0  # NaN before its first reading, as a file
    a.add("gyro", 25, (50.0,))
    rows = a.rows()
    assert list(rows["t"]) == [20] and rows["gx"][0] == 40.0
    rows = a.rows(final=True)
    assert list(rows["t"]) == [30] and np.isnan(rows["gx"][0])  # after its last reading
    a.add("accel", 30, (1.0,))
    assert a.late == 1


def test_a_stream_that_stops_does_not_hold_the_rows_back():
    plan = StreamPlan("accel", {"accel": ("ax",), "mag": ("mx",)}, time="t")
    a = Aligner(plan, max_lag=100)
    a.add("mag", 0, (0.0,))
    for t in range(0, 500, 10):
        a.add("accel", t, (1.0,))
    rows = a.rows()
    assert rows["t"][-1] == 490 and np.isnan(rows["mx"][-1])


class QueueSource:
    """A live source without a network: packets put in its queue by hand."""

    label, time_unit, counts, clocks = "test://", "ns", {}, ("accel",)

    def __init__(self, packets):
        import queue

        self.messages = queue.Queue()
        for p in packets:
            self.messages.put(p)

    def plan(self, seen):
        return StreamPlan("accel", {"accel": ("ax", "ay", "az")}, time="time")

    def facts(self, plan, location):
        return None


def test_live_stream_keeps_to_the_first_session():
    packets = [Packet(k, "a" if k != 2 else "b", [("accel", 10 * k, (0.0, 0.0, 9.8))]) for k in range(5)]
    s = LiveStream(QueueSource(packets))
    window = s.window(lambda: True)  # stop at once: what came is all there is
    assert list(window.columns["time"]) == [0, 10, 30, 40]
    assert s.counts()["other_session"] == 1


def test_resample_is_the_shared_clocks_rule():
    """The live aligner puts streams on the clock by the readers' one rule (readers/clock.onto): the same
    numbers bit for bit, for epoch nanoseconds (exact int64 offsets), float seconds and the nearest sample."""
    from sensorframes.readers.clock import onto
    from sensorframes.readers.live import resample

    rng = np.random.default_rng(28)
    ns = 1_717_243_200_000_000_000 + np.cumsum(rng.integers(15_000_000, 25_000_000, 60))
    values = rng.normal(size=(60, 3))
    t = ns[5:50] + 7_000_001
    for clock_t, stamps in ((t, ns), ((t - ns[0]) / 1e9 + 3.1, (ns - ns[0]) / 1e9 + 3.1)):
        for nearest in (False, True):
            got = resample(clock_t, stamps, values, nearest=nearest)
            np.testing.assert_array_equal(got, np.stack(onto(clock_t, stamps, values, nearest), -1))
    # the integer case against np.interp on offsets computed exactly by hand
    want = np.interp((t - ns[0]).astype(float), (ns - ns[0]).astype(float), values[:, 1])
    np.testing.assert_allclose(resample(t, ns, values)[:, 1], want, rtol=0, atol=1e-12)
    assert np.isnan(resample(np.array([ns[0] - 1]), ns, values)).all()  # before the span: NaN, not extrapolated
    assert resample(t, ns[:0], values[:0]).shape == (len(t), 3)
