"""Loopback senders for the live tests: a Sensor Logger export replayed as the app's HTTP push, a PX4
log as MAVLink datagrams.

The export's CSV files are read with the ``csv`` module (not the package's readers); every sample
becomes a push entry ``{name, time, values}``, all sensors interleaved in time order, several per
message; some neighbouring messages are swapped (out of order). Messages are posted with
``http.client`` (a timeout on every socket), faster than real time.
"""

from __future__ import annotations

import csv
import datetime
import http.client
import json
import socket
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "layouts"
EXPORT = DATA / "sensor_logger"
FILES = {"TotalAcceleration.csv": ("totalacceleration", ("x", "y", "z")),
         "Accelerometer.csv": ("accelerometer", ("x", "y", "z")), "Gravity.csv": ("gravity", ("x", "y", "z")),
         "Gyroscope.csv": ("gyroscope", ("x", "y", "z")), "Magnetometer.csv": ("magnetometer", ("x", "y", "z")),
         "Orientation.csv": ("orientation", ("qw", "qx", "qy", "qz", "roll", "pitch", "yaw")),
         "Location.csv": ("location", ("latitude", "longitude", "altitude"))}


def entries(folder: Path = EXPORT) -> list[dict]:
    """Every sample of the export as a push entry, in time order (the location first)."""
    out = []
    for name, (sensor, fields) in FILES.items():
        path = folder / name
        if not path.exists():
            continue
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                values = {k: float(row[k]) for k in fields if row.get(k) not in (None, "")}
                out.append({"name": sensor, "time": int(row["time"]), "values": values})
    return sorted(out, key=lambda e: (e["name"] != "location", e["time"]))


def messages(folder: Path = EXPORT, per_message: int = 7, swap_every: int = 5, session: str = "s1") -> list[dict]:
    """The push messages of an export: ``per_message`` entries each (sensors interleaved), and every
    ``swap_every``-th message sent after the one that follows it."""
    e = entries(folder)
    msgs = [{"messageId": k, "sessionId": session, "deviceId": "test", "payload": e[i:i + per_message]}
            for k, i in enumerate(range(0, len(e), per_message))]
    for k in range(1, len(msgs) - 1, swap_every):
        msgs[k], msgs[k + 1] = msgs[k + 1], msgs[k]
    return msgs


def post(host: str, port: int, body: bytes, timeout: float = 5.0, conn=None) -> int:
    """POST ``body`` to ``http://host:port/``; the status code."""
    own = conn is None
    conn = conn or http.client.HTTPConnection(host, port, timeout=timeout)
    try:
        conn.request("POST", "/", body=body, headers={"Content-Type": "application/json"})
        response = conn.getresponse()
        response.read()
        return response.status
    finally:
        if own:
            conn.close()


def replay(host: str, port: int, msgs: list[dict], timeout: float = 5.0) -> list[int]:
    """Post every message on one kept-alive connection; their status codes (fewer when the listener
    stopped and closed the connection on the way, as a run with --max-rows does)."""
    conn = http.client.HTTPConnection(host, port, timeout=timeout)
    codes = []
    try:
        for m in msgs:
            codes.append(post(host, port, json.dumps(m).encode(), conn=conn))
    except (ConnectionError, http.client.HTTPException):
        pass
    finally:
        conn.close()
    return codes


def raw(host: str, port: int, data: bytes, timeout: float = 5.0) -> bytes:
    """Send ``data`` as it is (a half-sent request, a lie about the length), close the sending side;
    what the server answered (b"" when it closed without a word)."""
    with socket.create_connection((host, port), timeout=timeout) as s:
        s.sendall(data)
        s.shutdown(socket.SHUT_WR)
        got = b""
        for _ in range(64):  # bounded: at most 64 reads of the answer
            try:
                part = s.recv(65536)
            except (ConnectionResetError, TimeoutError):
                break
            if not part:
                break
            got += part
        return got


def highres_imu(rec) -> list[bytes]:
    """A PX4 recording (``sensorframes.read_log`` of a ULog) as MAVLink datagrams packed by pymavlink:
    SYSTEM_TIME (its date), GPS_RAW_INT (its place), then every row as one HIGHRES_IMU (m/s^2, rad/s,
    gauss; body FRD)."""
    from pymavlink.dialects.v20 import common as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    c = rec.columns
    lat, lon, _ = rec.conventions.position.value
    day = rec.conventions.date.value
    unix_us = int(datetime.datetime(day.year, day.month, day.day, 12, tzinfo=datetime.timezone.utc).timestamp() * 1e6)
    t0 = int(c["timestamp"][0])
    out = [mavlink.MAVLink_system_time_message(unix_us, t0 // 1000).pack(mav),
           mavlink.MAVLink_gps_raw_int_message(t0, 3, round(lat * 1e7), round(lon * 1e7), 400000, 100, 100, 0, 0,
                                               9).pack(mav)]
    for k, t in enumerate(np.asarray(c["timestamp"])):
        acc = [float(c[f"accelerometer_m_s2[{j}]"][k]) for j in range(3)]
        gyr = [float(c[f"gyro_rad[{j}]"][k]) for j in range(3)]
        mag = [float(c[f"magnetometer_ga[{j}]"][k]) for j in range(3)]
        msg = mavlink.MAVLink_highres_imu_message(int(t), *acc, *gyr, *mag, 1013.0, 0.0, 0.0, 20.0, 0x1FF, 0)
        out.append(msg.pack(mav))
    return out
