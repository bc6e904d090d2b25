"""x-IMU3 export folders, written here as the x-IMU3 API writes them (its get_csv_headings and
to_csv_row: 'Timestamp (us)', six decimals) and read back."""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.formats.ximu3 import read_ximu3
from sensorframes.readers.read import Reader

Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

FIELD_NWU = np.array([0.4, -0.02, -0.9])  # a.u.: north, a little east (-west), down
ROLL = 10.0


def motion(t: np.ndarray) -> dict:
    """Sensor -> NWU earth: a 10 deg roll, turning at 0.2 rad/s about the vertical."""
    r = Rotation.from_euler("ZYX", np.stack([np.degrees(0.2 * t), 0 * t, ROLL + 0 * t], -1), degrees=True)
    return {"rot": r, "accel": r.inv().apply([0.0, 0.0, 1.0]),  # g, acceleration-positive: flat, z up, +1 g
            "gyro": np.degrees(r.inv().apply([0.0, 0.0, 0.2])), "mag": r.inv().apply(FIELD_NWU),
            "quat": r.as_quat()[:, [3, 0, 1, 2]]}


def write_export(folder, n: int = 400, rate: float = 100.0, quaternion: bool = True) -> dict:
    folder.mkdir(parents=True)
    t = np.arange(n) / rate
    m = motion(t)
    us = (1_000_000 + np.round(t * 1e6)).astype(int)
    rows = ["Timestamp (us),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
            "Accelerometer Y (g),Accelerometer Z (g)"]
    rows += [f"{us[k]}," + ",".join(f"{v:.6f}" for v in (*m["gyro"][k], *m["accel"][k])) for k in range(n)]
    (folder / "Inertial.csv").write_text("\n".join(rows) + "\n")
    mags = ["Timestamp (us),X (a.u.),Y (a.u.),Z (a.u.)"]
    mags += [f"{us[k] + 500}," + ",".join(f"{v:.6f}" for v in m["mag"][k]) for k in range(0, n, 5)]
    (folder / "Magnetometer.csv").write_text("\n".join(mags) + "\n")
    if quaternion:
        qs = ["Timestamp (us),W,X,Y,Z"] + [f"{us[k]}," + ",".join(f"{v:.6f}" for v in m["quat"][k]) for k in range(n)]
        (folder / "Quaternion.csv").write_text("\n".join(qs) + "\n")
    return {"t": t, "us": us, **m}


def test_an_export_is_read_in_the_api_units_on_the_inertial_clock(tmp_path):
    known = write_export(tmp_path / "session" / "x-IMU3 0123ABCD")
    table, notes, _, facts = read_ximu3(tmp_path / "session")  # the session folder: one device in it
    assert table.column("Timestamp (us)").to_pylist() == known["us"].tolist()
    assert table.column("Accelerometer Z (g)").to_pylist() == [float(f"{v:.6f}") for v in known["accel"][:, 2]]
    mag = table.column("Magnetometer Y (a.u.)").to_numpy()
    assert np.isnan(mag[0])  # before the first magnetometer sample (500 us later)
    np.testing.assert_allclose(mag[5::5][:-1], known["mag"][5::5, 1][:-1], atol=2e-4)  # 500 us off: tiny change
    assert (facts.name, facts.axes, facts.accel_sign, facts.units) == \
        ("x-imu3", "NWU", "acceleration", {"accel": "g", "gyro": "deg/s"})  # the magnetometer's a.u.: not a unit
    assert facts.columns["quat"] == ("Quaternion W", "Quaternion X", "Quaternion Y", "Quaternion Z")
    assert "0123ABCD" in notes[0]


def test_read_with_no_flags_the_magnetometer_unit_told_by_the_data(tmp_path):
    known = write_export(tmp_path / "dev")
    with Reader(tmp_path / "dev") as r:
        assert r.source == "x-imu3"
    rec = sf.read_log(tmp_path / "dev")
    q = rec.orient(frame="ned", method="ecompass").quaternion
    ok = np.isfinite(q).all(axis=1)  # NaN outside the magnetometer's span
    assert ok.sum() > 390
    got = Rotation.from_quat(q[ok][:, [1, 2, 3, 0]])
    nwu_to_ned, sensor = np.diag([1.0, -1.0, -1.0]), np.diag([1.0, -1.0, -1.0])  # NWU -> NED; x-io -> FRD axes
    want = Rotation.from_matrix(nwu_to_ned @ known["rot"].as_matrix() @ sensor)
    down = (got.inv().apply([0, 0, 1]) * want[ok].inv().apply([0, 0, 1])).sum(1)
    assert np.degrees(np.arccos(np.clip(down, -1, 1))).max() < 0.01


def test_two_devices_or_a_foreign_file_are_refused_by_name(tmp_path):
    write_export(tmp_path / "s" / "a")
    write_export(tmp_path / "s" / "b", quaternion=False)
    with pytest.raises(DataError, match="2 x-IMU3 device exports") as err:
        read_ximu3(tmp_path / "s")
    assert str(tmp_path / "s") in str(err.value)
    (tmp_path / "s" / "b" / "Inertial.csv").write_text("time,ax\n1,2\n")
    with pytest.raises(DataError, match="not an x-IMU3 export"):
        read_ximu3(tmp_path / "s" / "b")
