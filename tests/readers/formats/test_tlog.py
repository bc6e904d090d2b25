"""MAVLink telemetry logs (.tlog) written by pymavlink's own encoder (reception time + MAVLink 2 frame)
and read back: scalings, the vehicle chosen, the attitude, damaged frames."""

from __future__ import annotations

import datetime
import io
import struct
import sys

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.read import Reader

mavlink = pytest.importorskip("pymavlink.dialects.v20.common")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

from sensorframes.readers.formats.tlog import read_tlog  # noqa: E402

G = 9.80665
FIELD_NED = np.array([200.0, 10.0, 450.0])  # mG
START_US = 1_700_000_000_000_000  # 2023-11-14 22:13:20 UTC, the ground station's clock
ROLL = 10.0


def truth(t: np.ndarray):
    """Level but for a 10 deg roll, turning at 0.2 rad/s: body FRD specific force, rates, field; yaw deg."""
    yaw = np.degrees(0.2 * t)
    r = Rotation.from_euler("ZYX", np.stack([yaw, 0 * t, ROLL + 0 * t], -1), degrees=True)
    phi = np.radians(ROLL)
    gyro = np.tile([0.0, np.sin(phi) * 0.2, np.cos(phi) * 0.2], (len(t), 1))
    return r.inv().apply([0.0, 0.0, -G]), gyro, r.inv().apply(FIELD_NED), yaw


class Tlog:
    def __init__(self):
        self.out = bytearray()
        self.links = {}

    def send(self, system: int, reception_us: int, kind: str, *fields) -> bytes:
        link = self.links.setdefault(system, mavlink.MAVLink(None, srcSystem=system, srcComponent=1))
        frame = getattr(link, f"{kind}_encode")(*fields).pack(link)
        self.out += struct.pack(">Q", reception_us) + frame
        return frame


def scaled_log(seconds: float = 30.0, rate: float = 4.0) -> tuple[Tlog, dict]:
    log = Tlog()
    t = np.arange(int(seconds * rate)) / rate
    acc, gyro, mag, yaw = truth(t)
    ints = {"acc": np.round(acc / G * 1000).astype(int), "gyro": np.round(gyro * 1000).astype(int),
            "mag": np.round(mag).astype(int)}
    for k, s in enumerate(t):
        boot_ms = 5000 + int(round(s * 1000))
        rx = START_US + int(s * 1e6) + 30_000  # received 30 ms later
        log.send(1, rx, "scaled_imu", boot_ms, *ints["acc"][k], *ints["gyro"][k], *ints["mag"][k])
        log.send(1, rx + 100, "attitude", boot_ms, np.radians(ROLL), 0.0, np.radians(yaw[k]), 0.0, 0.0, 0.0)
        if k % 4 == 0:
            log.send(1, rx + 200, "gps_raw_int", 0, 3 if k else 0, 514545000 + k, -25879000, 0, 0, 0, 0, 0, 5)
        if k < 3:  # another vehicle, briefly
            log.send(2, rx + 300, "scaled_imu", boot_ms, 0, 0, -1000, 0, 0, 0, 0, 0, 0)
    return log, {"t": t, "ints": ints, "yaw": yaw}


def test_scaled_imu_in_its_documented_units_on_the_device_clock(tmp_path):
    log, known = scaled_log()
    path = tmp_path / "flight.tlog"
    path.write_bytes(bytes(log.out))
    table, notes, _, facts = read_tlog(path)
    assert table.column("time_us").to_pylist() == [(5000 + int(round(s * 1000))) * 1000 for s in known["t"]]
    # common.xml: SCALED_IMU xacc in mG (milli standard gravities), xgyro in mrad/s, xmag in mgauss
    assert table.column("imu.zacc").to_pylist() == [v * 9.80665e-3 for v in known["ints"]["acc"][:, 2]]
    assert table.column("imu.ygyro").to_pylist() == [v / 1000 for v in known["ints"]["gyro"][:, 1]]
    assert table.column("imu.xmag").to_pylist() == [float(v) for v in known["ints"]["mag"][:, 0]]
    assert "system 1" in notes[0] and "system 2" in notes[0] and "about 4 Hz" in notes[0]
    assert (facts.name, facts.axes, facts.accel_sign, facts.time_unit) == ("mavlink", "NED", "acceleration", "us")
    assert facts.units == {"accel": "m/s^2", "gyro": "rad/s", "mag": "mG"}
    assert facts.date == datetime.date(2023, 11, 14)
    assert facts.location == pytest.approx((51.4545 + 60e-7, -2.5879), abs=1e-9)  # fixes k = 4, 8..116: median 60


def test_the_attitude_and_an_orientation_read_with_no_flags(tmp_path):
    log, known = scaled_log()
    path = tmp_path / "flight.tlog"
    path.write_bytes(bytes(log.out))
    table, _, _, _ = read_tlog(path)
    q = np.stack([table.column(f"att.q{k}").to_numpy() for k in range(1, 5)], -1)
    want = Rotation.from_euler("ZYX", np.stack([known["yaw"], 0 * known["yaw"], ROLL + 0 * known["yaw"]], -1),
                               degrees=True).as_quat()[:, [3, 0, 1, 2]]
    np.testing.assert_allclose(np.abs(np.sum(q * want, axis=1)), 1.0, atol=1e-6)  # float32 angles on the wire
    with Reader(path) as r:
        assert r.source == "tlog"
    est = sf.read_log(path).orient(method="ecompass").quaternion
    r_est = Rotation.from_quat(est[:, [1, 2, 3, 0]])
    r_true = Rotation.from_quat(want[:, [1, 2, 3, 0]])
    down_est, down_true = r_est.inv().apply([0, 0, 1]), r_true.inv().apply([0, 0, 1])
    tilt = np.degrees(np.arccos(np.clip((down_est * down_true).sum(1), -1, 1)))
    assert tilt.max() < 0.2  # the readings are rounded to 1 mG on the wire


def test_highres_imu_is_preferred_and_its_magnetometer_read_when_updated(tmp_path):
    log = Tlog()
    for k in range(20):
        rx = START_US + 20_000 * k
        log.send(1, rx, "highres_imu", START_US + 20_000 * k, 0.1, 0.2, -9.7, 0.01, 0.02, 0.03, 0.2, 0.01, 0.45,
                 0, 0, 0, 20, 0b111111111, 0)
        log.send(1, rx + 5, "scaled_imu", k * 20, 0, 0, -1000, 0, 0, 0, 0, 0, 0)
        log.send(1, rx + 9, "attitude_quaternion", k * 20, 1.0, 0.0, 0.0, 0.0, 0, 0, 0)
    path = tmp_path / "hi.tlog"
    path.write_bytes(bytes(log.out))
    table, notes, _, facts = read_tlog(path)
    assert table.column("imu.zacc").to_pylist() == [float(np.float32(-9.7))] * 20  # m/s^2 as sent
    assert table.column("imu.zmag").to_pylist() == [float(np.float32(0.45))] * 20
    assert facts.units["mag"] == "G" and "SCALED_IMU" in notes[0]
    # the IMU on the epoch, the attitude since boot: matched by reception time
    assert table.column("att.q1").to_pylist() == [1.0] * 20 and "reception time" in notes[-1]


def test_damaged_frames_are_counted_and_raw_imu_alone_is_refused(tmp_path):
    log, _ = scaled_log(seconds=5)
    data = bytearray(log.out)
    data[400] ^= 0xFF  # inside a frame: its checksum fails
    hurt = tmp_path / "hurt.tlog"
    hurt.write_bytes(bytes(data))
    table, notes, _, _ = read_tlog(hurt)
    assert table.num_rows >= 18
    assert any("could not be decoded" in n for n in notes), notes
    raw = Tlog()
    for k in range(5):
        raw.send(1, START_US + k, "raw_imu", k, 0, 0, -1000, 0, 0, 0, 0, 0, 0, 0, 0)
    path = tmp_path / "raw.tlog"
    path.write_bytes(bytes(raw.out))
    with pytest.raises(DataError, match="RAW_IMU.*without any scaling") as err:
        read_tlog(path)
    assert str(path) in str(err.value)
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(bytes(log.out[: len(log.out) // 2 + 5]))
    assert read_tlog(cut)[0].num_rows >= 9


def test_a_tlog_on_stdin_is_told_by_its_first_frame(tmp_path, monkeypatch, capsys):
    """No name and no magic: the reception time and the MAVLink start byte say it is binary."""
    log, _ = scaled_log(seconds=5)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(bytes(log.out))))
    code, _, err = run_cli(["orient", "-", "--method", "ecompass", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert "mavlink layout" in err
