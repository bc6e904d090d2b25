"""MAVLink over UDP (issue 31): a PX4 log's IMU replayed as ``HIGHRES_IMU`` on loopback, against the same
log read from its ULog file.

Expected values: ``sensorframes.read_log`` of the ULog and ``Recording.orient`` (the file path); the
messages are packed by pymavlink itself.
"""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import numpy as np
import pytest
from livesender import highres_imu

import sensorframes as sf

pytest.importorskip("vqf")
pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")

ULOG = Path(__file__).resolve().parents[1] / "data" / "layouts" / "px4_new.ulg"
WAIT_S = 20.0


def test_highres_imu_replay_agrees_with_the_ulog():
    rec = sf.read_log(ULOG)
    ref = rec.orient()
    datagrams = highres_imu(rec)
    box: dict = {}
    ready, done = threading.Event(), threading.Event()

    def send():
        if ready.wait(WAIT_S):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.sendto(b"\xfd\x09garbage that is no MAVLink frame", ("127.0.0.1", box["port"]))
                s.sendto(datagrams[5][:30], ("127.0.0.1", box["port"]))  # a frame cut short: its datagram only
                for k, d in enumerate(datagrams):
                    s.sendto(d, ("127.0.0.1", box["port"]))
                    if k % 50 == 0:
                        done.wait(0.005)  # a breath now and then: UDP on loopback drops nothing then
            done.wait(0.3)
            done.set()

    def on_start(src):
        box["port"] = src.port
        ready.set()

    threading.Thread(target=send, daemon=True).start()
    tables = list(sf.listen("mavlink://udp:127.0.0.1:0", on_start=on_start, stop=done.is_set, duration=WAIT_S))
    live = {k: np.concatenate([t[k] for t in tables]) for k in tables[0].columns}
    assert list(live)[0] == "time_usec"
    assert list(live)[1:] == list(ref.columns)[1:]  # the columns orient writes for the ULog, time renamed
    assert np.allclose(live["declination"], ref["declination"])  # GPS and date as the log's own
    assert np.array_equal(live["time_usec"], ref["timestamp"])  # every row: none lost after the cut frame
    late = live["time_usec"] >= live["time_usec"][0] + 1_000_000
    assert late.sum() > 300
    assert np.nanmax(np.abs(live["tilt"] - ref["tilt"])[late]) < 0.1
    assert np.nanmax(np.abs((live["compass"] - ref["compass"] + 180) % 360 - 180)[late]) < 0.1
