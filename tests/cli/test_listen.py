"""``sensorframes listen`` (issue 31) as a process: a Sensor Logger export replayed as its HTTP push on
loopback, against ``sensorframes orient`` of the same folder; bad requests on the way; stopped by a
signal, ``--duration`` or ``--max-rows`` with exit 0 and a complete file.

Expected values: ``orient``'s output of the export's files (read back with the ``csv`` module), the
export's own time stamps, and the CSV grammar (every line as many fields as the header).
"""

from __future__ import annotations

import csv
import io
import json
import re
import signal
import subprocess
import sys
import time

import livesender
import numpy as np
import pytest
from logtools import run_cli

pytest.importorskip("vqf")
pytest.importorskip("pyarrow")

LIMIT_S = 60  # every process and wait is bounded by this


def start(*args):
    """``sensorframes listen sensor-logger://127.0.0.1:0 ARGS`` in a process; (the process, its port)."""
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "listen", "sensor-logger://127.0.0.1:0",
                             "--duration", str(LIMIT_S), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    line = proc.stderr.readline()  # the listening line (the process ends by --duration at the latest)
    found = re.search(r"127\.0\.0\.1:(\d+)", line)
    if not found:
        proc.kill()
        pytest.fail(f"no listening line: {line!r} {proc.communicate()}")
    return proc, int(found.group(1))


def finish(proc, sig=None):
    """Stop the process (``sig``, or let it end); (exit code, stdout, stderr)."""
    try:
        if sig is not None:
            proc.send_signal(sig)
        out, err = proc.communicate(timeout=LIMIT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, out, err


def table(text: str) -> tuple[list[str], dict[str, np.ndarray]]:
    """A CSV text as (header, float columns); every line checked whole (as many fields as the header)."""
    assert text.endswith("\n")
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    assert all(len(r) == len(header) for r in body), "a line cut short"
    def value(text: str, name: str):
        if name in ("time", "time_usec"):
            return int(text)  # exact
        return text == "true" if text in ("true", "false") else float(text)

    cols = {h: np.array([value(r[k], h) for r in body]) for k, h in enumerate(header)}
    return header, cols


def wait_for_rows(path, n: int) -> None:
    deadline = time.monotonic() + LIMIT_S
    while time.monotonic() < deadline:
        if path.exists() and path.read_text().count("\n") > n:
            return
        time.sleep(0.05)
    pytest.fail(f"{path} never held {n} rows")


def test_listen_writes_what_orient_writes_for_the_files(tmp_path, capsys):
    out = tmp_path / "live.csv"
    proc, port = start("-o", out)
    msgs = livesender.messages(per_message=9, swap_every=3)
    half = len(msgs) // 2
    codes = livesender.replay("127.0.0.1", port, msgs[:half])
    # on the way: a bad message, an oversized body, a half-sent request; none stops the server
    assert livesender.post("127.0.0.1", port, b'{"messageId": 1, "payload": {}}') == 400
    assert livesender.raw("127.0.0.1", port, b"POST / HTTP/1.1\r\nContent-Length: 999999999\r\n\r\n").startswith(
        b"HTTP/1.1 413")
    livesender.raw("127.0.0.1", port, b"POST / HTTP/1.1\r\nContent-Length: 500\r\n\r\n{\"messageId\"")
    codes += livesender.replay("127.0.0.1", port, msgs[half:])
    assert set(codes) == {200}
    wait_for_rows(out, 149)
    code, _, err = finish(proc, signal.SIGINT)
    assert code == 0, err
    assert "Traceback" not in err and "stopped by SIGINT" in err
    assert re.search(rf"received: +{len(msgs)} messages", err)
    assert re.search(r"dropped: +3 messages refused or cut off", err)
    assert re.search(r"reordered: +\d+ messages", err) and "reordered:       0" not in err

    ref_path = tmp_path / "files.csv"
    assert run_cli(["orient", livesender.EXPORT, "-o", ref_path], capsys)[0] == 0
    ref_header, ref = table(ref_path.read_text())
    header, live = table(out.read_text())
    assert header == ref_header
    assert np.array_equal(live["time"], ref["time"])
    later = live["time"] >= live["time"][0] + 1_000_000_000
    assert later.sum() > 100
    assert np.nanmax(np.abs(live["tilt"] - ref["tilt"])[later]) < 0.1
    assert np.nanmax(np.abs((live["compass"] - ref["compass"] + 180) % 360 - 180)[later]) < 0.1


@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_mid_stream_leaves_a_complete_file(tmp_path, sig, name):
    out = tmp_path / "live.csv"
    proc, port = start("-o", out)
    msgs = livesender.messages()
    livesender.replay("127.0.0.1", port, msgs[: len(msgs) // 2])
    wait_for_rows(out, 20)
    code, _, err = finish(proc, sig)
    assert code == 0, err
    assert f"stopped by {name}" in err and "Traceback" not in err
    header, cols = table(out.read_text())
    assert header[0] == "time" and header[-1] == "valid"
    assert 20 <= len(cols["time"]) < 150
    assert np.all(np.diff(cols["time"]) > 0)


def test_max_rows_writes_exactly_n_rows_to_stdout():
    proc, port = start("--max-rows", 42, "-q")
    livesender.replay("127.0.0.1", port, livesender.messages())
    code, out, err = finish(proc)  # it ends by itself
    assert code == 0, err
    header, cols = table(out)
    assert len(cols["time"]) == 42
    expected = [int(r["time"]) for r in csv.DictReader(open(livesender.EXPORT / "TotalAcceleration.csv"))][:42]
    assert [int(t) for t in cols["time"]] == expected


def test_duration_with_nothing_sent_exits_cleanly(tmp_path):
    out = tmp_path / "never.csv"
    proc = subprocess.run([sys.executable, "-m", "sensorframes.cli", "listen", "sensor-logger://127.0.0.1:0",
                           "--duration", "0.3", "-o", str(out)], capture_output=True, text=True, timeout=LIMIT_S)
    assert proc.returncode == 0, proc.stderr
    assert "no rows" in proc.stderr and not out.exists()


@pytest.mark.parametrize("args, words", [(["--max-rows", "0"], "--max-rows"), (["--mag-cal", "auto"], "--mag-cal"),
                                         (["-o", "x.parquet"], ".csv"), (["--duration", "-1"], "--duration")])
def test_bad_usage_is_refused(args, words, capsys):
    code, _, err = run_cli(["listen", "sensor-logger://127.0.0.1:0", *args], capsys)
    assert code == 2 and words in err


def test_json_of_a_message_round_trips():
    """The sender's messages are the app's format (what the server is tested against)."""
    m = livesender.messages()[0]
    assert set(m) == {"messageId", "sessionId", "deviceId", "payload"}
    assert json.loads(json.dumps(m))["payload"][0]["name"] == "location"


def test_mavlink_max_rows(tmp_path):
    pytest.importorskip("pymavlink")
    import socket

    import sensorframes as sf

    ulog = livesender.DATA / "px4_new.ulg"
    datagrams = livesender.highres_imu(sf.read_log(ulog))
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "listen", "mavlink://udp:127.0.0.1:0",
                             "--max-rows", "120", "--duration", str(LIMIT_S)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    port = int(re.search(r"127\.0\.0\.1:(\d+)", proc.stderr.readline()).group(1))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for k, d in enumerate(datagrams):
            s.sendto(d, ("127.0.0.1", port))
            if k % 50 == 0:
                time.sleep(0.005)  # a breath now and then: loopback UDP drops nothing then
    code, out, err = finish(proc)
    assert code == 0, err
    header, cols = table(out)
    assert header[0] == "time_usec" and "true_heading" in header
    assert len(cols["time_usec"]) == 120


def test_mavlink_without_pymavlink_exits_3_naming_the_extra(capsys, monkeypatch):
    for name in ("pymavlink", "pymavlink.dialects", "pymavlink.dialects.v20", "pymavlink.dialects.v20.common"):
        monkeypatch.setitem(sys.modules, name, None)  # as on a machine without it
    code, _, err = run_cli(["listen", "mavlink://udp:127.0.0.1:0", "--duration", "0.2"], capsys)
    assert code == 3, err
    assert 'pip install "sensorframes[mavlink]"' in err
