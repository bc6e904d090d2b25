"""ArduPilot DataFlash logs, written byte for byte by an encoder of the format here (from ArduPilot's
AP_Logger LogStructure.h: 0xA3 0x95 type, FMT messages defining every other) and read back."""

from __future__ import annotations

import datetime
import struct
import sys
from fractions import Fraction

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.read import Reader

pytest.importorskip("pymavlink")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

from sensorframes.readers.formats.dataflash import read_dataflash  # noqa: E402

STRUCT = {"Q": "Q", "q": "q", "B": "B", "b": "b", "f": "f", "d": "d", "I": "I", "i": "i", "L": "i", "h": "h",
          "H": "H", "c": "h", "C": "H", "e": "i", "E": "I", "n": "4s", "N": "16s", "Z": "64s", "M": "B"}
"""LogStructure.h's format characters as struct codes (L: int32 1e-7 degrees; c/C/e/E: 0.01 units)."""
G = 9.80665
FIELD_NED = np.array([200.0, 10.0, 450.0])  # mG: north, a little east, down (a northern field)


class DataFlash:
    """An encoder: ``define`` writes a FMT message, ``write`` a message of a defined type."""

    def __init__(self):
        self.out = bytearray()
        self.types: dict[str, tuple[int, str]] = {}
        self.define(0x80, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")

    def define(self, mtype: int, name: str, fmt: str, columns: str) -> None:
        length = 3 + struct.calcsize("<" + "".join(STRUCT[c] for c in fmt))
        self.out += b"\xa3\x95\x80" + struct.pack("<BB4s16s64s", mtype, length, name.encode(), fmt.encode(),
                                                  columns.encode())
        self.types[name] = (mtype, fmt)

    def write(self, name: str, *values) -> None:
        mtype, fmt = self.types[name]
        self.out += bytes([0xA3, 0x95, mtype]) + struct.pack("<" + "".join(STRUCT[c] for c in fmt), *values)


def motion(t: np.ndarray, roll_deg: float = 10.0, yaw_rate: float = 0.2):
    """A vehicle at a fixed roll turning at ``yaw_rate`` (rad/s) about the vertical: body FRD readings."""
    yaw = np.degrees(yaw_rate * t)
    r = Rotation.from_euler("ZYX", np.stack([yaw, np.zeros_like(t), np.full_like(t, roll_deg)], -1), degrees=True)
    accel = r.inv().apply([0.0, 0.0, -G])  # specific force at rest: minus gravity (NED z down)
    mag = r.inv().apply(FIELD_NED)
    phi = np.radians(roll_deg)
    gyro = np.tile([0.0, np.sin(phi) * yaw_rate, np.cos(phi) * yaw_rate], (len(t), 1))  # body rates, pitch 0
    return accel, gyro, mag, yaw


def new_log(seconds: float = 8.0, rate: int = 50) -> tuple[bytes, dict]:
    log = DataFlash()
    log.define(10, "IMU", "QBffffff", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    log.define(11, "MAG", "QBfff", "TimeUS,I,MagX,MagY,MagZ")
    log.define(12, "ATT", "QccccCC", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw")
    log.define(13, "GPS", "QBBIHLL", "TimeUS,I,Status,GMS,GWk,Lat,Lng")
    t_imu = np.arange(int(seconds * rate)) / rate
    accel, gyro, _, _ = motion(t_imu)
    t_mag = np.arange(0.003, seconds, 0.1)
    _, _, mag, _ = motion(t_mag)
    t_att = np.arange(0.0, seconds, 0.1)
    _, _, _, yaw = motion(t_att)
    events = [(s, 0, k) for k, s in enumerate(t_imu)] + [(s, 1, k) for k, s in enumerate(t_mag)] + \
        [(s, 2, k) for k, s in enumerate(t_att)] + [(s, 3, k) for k, s in enumerate(np.arange(0.0, seconds, 1.0))]
    for s, kind, k in sorted(events):
        us = int(round(s * 1e6)) + 1_000_000
        if kind == 0:
            log.write("IMU", us, 0, *gyro[k], *accel[k])
            log.write("IMU", us + 50, 1, *(gyro[k] + 0.01), *accel[k])  # a second IMU, slightly off
        elif kind == 1:
            log.write("MAG", us, 0, *mag[k])
        elif kind == 2:
            log.write("ATT", us, 0, 1000, 0, 0, 0, int(round(yaw[k] % 360 * 100)))
        else:
            fix = 3 if k >= 2 else 1  # the first two without a fix, at 0, 0
            lat, lon = (int(51.4545e7) + k, int(-2.5879e7) - k) if fix == 3 else (0, 0)
            log.write("GPS", us, 0, fix, 60_000 * max(k - 2, 0), 2048, lat, lon)  # first fix: week start
    truth = {"t": t_imu, "accel": accel, "gyro": gyro, "t_mag": t_mag, "mag": mag, "t_att": t_att, "yaw": yaw}
    return bytes(log.out), truth


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    data, truth = new_log()
    path = tmp_path_factory.mktemp("df") / "00000042.BIN"
    path.write_bytes(data)
    return path, truth


def test_the_imu_is_the_clock_in_its_documented_units(flight):
    path, truth = flight
    table, notes, _, facts = read_dataflash(path)
    assert table.column("TimeUS").to_pylist() == [int(round(s * 1e6)) + 1_000_000 for s in truth["t"]]
    f32 = truth["accel"].astype(np.float32).astype(np.float64)  # logged as float32 ('f')
    for k, axis in enumerate("XYZ"):
        assert table.column(f"IMU.Acc{axis}").to_numpy().tolist() == f32[:, k].tolist()
    assert "IMU[1]" in notes[0]  # the other instance is named
    # LogStructure.h: FRD body, m/s^2 (specific force), rad/s, milligauss, microseconds
    assert (facts.name, facts.axes, facts.accel_sign, facts.time, facts.time_unit) == \
        ("ardupilot", "NED", "acceleration", "TimeUS", "us")
    assert facts.units == {"accel": "m/s^2", "gyro": "rad/s", "mag": "mG"}


def test_the_compass_is_interpolated_onto_the_imu_clock(flight):
    path, truth = flight
    table, _, _, _ = read_dataflash(path)
    ts = [int(round(s * 1e6)) + 1_000_000 for s in truth["t_mag"]]
    v = [Fraction(float(np.float32(x))) for x in truth["mag"][:, 1]]
    got = table.column("MAG.MagY").to_numpy()
    t = table.column("TimeUS").to_pylist()
    assert np.isnan(got[0])  # before the first compass reading (at 3 ms)
    for row in (1, 100, 250):
        j = max(i for i in range(len(ts)) if ts[i] <= t[row])
        want = v[j] + (v[j + 1] - v[j]) * Fraction(t[row] - ts[j], ts[j + 1] - ts[j])
        assert got[row] == pytest.approx(float(want), rel=1e-12)


def test_place_date_and_the_autopilot_attitude(flight):
    path, truth = flight
    table, _, _, facts = read_dataflash(path)
    assert facts.location == pytest.approx((51.4545 + 4.5e-7, -2.5879 - 4.5e-7), abs=1e-9)  # median of fixes 2..7
    # GPS week 2048 began 2019-04-07 00:00 GPS time = 2019-04-06 23:59:42 UTC (the second week rollover)
    assert facts.date == datetime.date(2019, 4, 6)
    q = np.stack([table.column(f"ATT.q{k}").to_numpy() for k in range(4)], -1)
    t = (np.asarray(table.column("TimeUS").to_pylist()) - 1_000_000) / 1e6
    k = np.clip(np.round(t / 0.1).astype(int), 0, len(truth["yaw"]) - 1)  # the nearest ATT sample
    want = Rotation.from_euler("ZYX", np.stack([np.round(truth["yaw"][k] % 360, 2), 0 * t, 10 + 0 * t], -1),
                               degrees=True).as_quat()[:, [3, 0, 1, 2]]  # body -> NED, scalar first
    np.testing.assert_allclose(np.abs(np.sum(q * want, axis=1)), 1.0, atol=1e-12)
    assert facts.columns["quat"] == ("ATT.q0", "ATT.q1", "ATT.q2", "ATT.q3")


def test_read_with_no_flags_and_oriented_like_the_autopilot(flight):
    path, truth = flight
    with Reader(path) as r:
        assert r.source == "dataflash"
    rec = sf.read_log(path)
    q = rec.orient(method="ecompass").quaternion
    ok = np.isfinite(q).all(axis=1)  # where the compass has readings on both sides (NaN outside its span)
    span = (truth["t"] >= truth["t_mag"][0] - 1e-9) & (truth["t"] <= truth["t_mag"][-1] + 1e-9)
    assert ok.tolist() == span.tolist()
    r_est = Rotation.from_quat(q[ok][:, [1, 2, 3, 0]])  # the NED frame's quaternion: as a rotation, sensor -> NED
    yaw = np.degrees(0.2 * truth["t"][ok])
    r_true = Rotation.from_euler("ZYX", np.stack([yaw, 0 * yaw, 10 + 0 * yaw], -1), degrees=True)
    up_est, up_true = r_est.inv().apply([0, 0, 1]), r_true.inv().apply([0, 0, 1])  # NED's down, in body axes
    tilt = np.degrees(np.arccos(np.clip((up_est * up_true).sum(1), -1, 1)))
    assert tilt.max() < 0.01
    # the quaternion's north is the field's: it lies atan2(east, north) of the field east of true north
    heading = r_true.as_euler("ZYX", degrees=True)[:, 0] - r_est.as_euler("ZYX", degrees=True)[:, 0]
    np.testing.assert_allclose((heading + 180) % 360 - 180, np.degrees(np.arctan2(FIELD_NED[1], FIELD_NED[0])),
                               atol=0.01)


def test_an_old_log_with_timems_and_numbered_imus(tmp_path):
    log = DataFlash()
    log.define(10, "IMU", "Iffffff", "TimeMS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    log.define(11, "IMU2", "Iffffff", "TimeMS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ")
    for k in range(50):
        log.write("IMU", 1000 + 20 * k, 0.0, 0.0, 0.1, 0.0, 0.0, -G)
        log.write("IMU2", 1000 + 20 * k, 0.0, 0.0, 0.1, 0.0, 0.0, -G)
    path = tmp_path / "2014.bin"
    path.write_bytes(bytes(log.out))
    table, notes, _, facts = read_dataflash(path)
    assert table.column("TimeMS").to_pylist() == [1000 + 20 * k for k in range(50)]
    assert (facts.time, facts.time_unit) == ("TimeMS", "ms")
    assert "also in the log: IMU2" in notes[0] and "no magnetometer" in notes[1]


def test_damaged_logs_are_read_around_the_damage_or_refused_by_name(flight, tmp_path):
    path, _ = flight
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 40] = b"\x00" * 40
    hurt = tmp_path / "hurt.bin"
    hurt.write_bytes(bytes(data))
    table, notes, _, _ = read_dataflash(hurt)
    assert 0 < table.num_rows < 800
    assert any("skipped, the first at offset" in n for n in notes), notes
    cut = tmp_path / "cut.bin"
    cut.write_bytes(bytes(data[: len(data) // 3 + 7]))
    assert 0 < read_dataflash(cut)[0].num_rows < 400
    empty = tmp_path / "empty.bin"
    empty.write_bytes(bytes(DataFlash().out))
    with pytest.raises(DataError, match="no IMU messages") as err:
        read_dataflash(empty)
    assert str(empty) in str(err.value)


def test_without_pymavlink_the_error_names_the_extra(flight, monkeypatch):
    path, _ = flight
    monkeypatch.setitem(sys.modules, "pymavlink", None)
    with pytest.raises(ImportError, match=r"sensorframes\[mavlink\]"):
        read_dataflash(path)
