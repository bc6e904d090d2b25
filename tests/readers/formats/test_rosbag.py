"""ROS bags written by rosbags' own writers (ROS 1 .bag; ROS 2 folders with sqlite3 and MCAP storage)
and read back: REP-103 FLU axes, REP-145 sign, header stamps, the device's orientation."""

from __future__ import annotations

import datetime
import sys

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.read import Reader

pytest.importorskip("rosbags")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from rosbags.rosbag2 import Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from sensorframes.readers.formats.rosbag import read_rosbag  # noqa: E402

G = 9.81
FIELD_ENU = np.array([1e-6, 20e-6, -45e-6])  # tesla: a little east, north, down (a northern field)
START = 1_700_000_000  # s since the epoch: 2023-11-14 UTC
ROLL = 10.0
IMU = "sensor_msgs/msg/Imu"
MAG = "sensor_msgs/msg/MagneticField"


def motion(t: np.ndarray) -> dict:
    """Body FLU -> ENU: a 10 deg roll, turning at 0.2 rad/s about the vertical (yaw from east, CCW)."""
    r = Rotation.from_euler("ZYX", np.stack([np.degrees(0.2 * t), 0 * t, ROLL + 0 * t], -1), degrees=True)
    return {"rot": r, "accel": r.inv().apply([0.0, 0.0, G]),  # REP-145: at rest, z up reads +g
            "gyro": r.inv().apply([0.0, 0.0, 0.2]), "mag": r.inv().apply(FIELD_ENU), "quat": r.as_quat()}


def messages(store, n: int = 300, rate: float = 50.0, covariance: float = 0.0):
    T = store.types
    t = np.arange(n) / rate
    m = motion(t)
    out = []
    for k, s in enumerate(t):
        ns = START * 1_000_000_000 + int(round(s * 1e9))
        stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        seq = {"seq": k} if "seq" in T["std_msgs/msg/Header"].__dataclass_fields__ else {}  # ROS 1 headers count
        header = T["std_msgs/msg/Header"](stamp=stamp, frame_id="imu_link", **seq)
        vec = T["geometry_msgs/msg/Vector3"]
        cov = np.zeros(9)
        imu = T[IMU](header=header, orientation=T["geometry_msgs/msg/Quaternion"](*m["quat"][k]),
                     orientation_covariance=np.full(9, covariance), angular_velocity=vec(*m["gyro"][k]),
                     angular_velocity_covariance=cov, linear_acceleration=vec(*m["accel"][k]),
                     linear_acceleration_covariance=cov)
        field = T[MAG](header=header, magnetic_field=vec(*m["mag"][k]), magnetic_field_covariance=cov)
        out.append((ns, imu, field))
    return out, t, m


def ros1_bag(path, extra_imu: bool = True, covariance: float = 0.0):
    store = get_typestore(Stores.ROS1_NOETIC)
    msgs, t, m = messages(store, covariance=covariance)
    with Writer1(path) as w:
        imu = w.add_connection("/imu/data", IMU, typestore=store)
        mag = w.add_connection("/imu/mag", MAG, typestore=store)
        other = w.add_connection("/camera/imu", IMU, typestore=store) if extra_imu else None
        for k, (ns, a, b) in enumerate(msgs):
            w.write(imu, ns, store.serialize_ros1(a, IMU))
            if k % 5 == 2:  # the magnetometer at 10 Hz, 40 ms after the IMU's sample
                w.write(mag, ns, store.serialize_ros1(b, MAG))
            if other is not None and k % 10 == 0:
                w.write(other, ns, store.serialize_ros1(a, IMU))
    return t, m


def test_a_ros1_bag_in_rep103_axes_and_rep145_sign(tmp_path):
    path = tmp_path / "run.bag"
    t, m = ros1_bag(path)
    table, notes, _, facts = read_rosbag(path)
    assert table.column("stamp_ns").to_pylist() == [START * 10**9 + int(round(s * 1e9)) for s in t]
    assert table.column("linear_acceleration.z").to_pylist() == m["accel"][:, 2].tolist()
    assert table.column("angular_velocity.y").to_pylist() == m["gyro"][:, 1].tolist()
    mag = table.column("magnetic_field.x").to_numpy()
    assert np.isnan(mag[:2]).all()  # before its first message
    np.testing.assert_allclose(mag[2::5], m["mag"][2::5, 0] * 1e6, rtol=1e-12)  # tesla -> uT, at its own stamps
    assert "/imu/data" in notes[0] and "other IMU topics: /camera/imu" in notes[0]
    assert (facts.name, facts.axes, facts.accel_sign, facts.time_unit) == ("ros", "NWU", "acceleration", "ns")
    assert facts.units == {"accel": "m/s^2", "gyro": "rad/s", "mag": "uT"}
    assert facts.date == datetime.date(2023, 11, 14)
    q = np.stack([table.column(c).to_numpy() for c in facts.columns["quat"]], -1)
    np.testing.assert_array_equal(q, m["quat"])


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_a_ros2_bag_folder_is_read_with_no_flags(tmp_path, storage):
    store = get_typestore(Stores.ROS2_HUMBLE)
    msgs, t, m = messages(store)
    folder = tmp_path / "bag"
    with Writer2(folder, version=9, storage_plugin=storage) as w:
        imu = w.add_connection("/imu", IMU, typestore=store)
        mag = w.add_connection("/mag", MAG, typestore=store)
        for ns, a, b in msgs:
            w.write(imu, ns, store.serialize_cdr(a, IMU))
            w.write(mag, ns, store.serialize_cdr(b, MAG))
    with Reader(folder) as r:
        assert r.source == "rosbag"
    rec = sf.read_log(folder)
    np.testing.assert_array_equal(rec.accel, m["accel"])
    q = rec.orient(method="ecompass").quaternion  # NED frame: sensor axes FRD; as a rotation, FRD -> NED
    flu_to_frd, enu_to_ned = np.diag([1.0, -1.0, -1.0]), np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    want = Rotation.from_matrix(enu_to_ned @ m["rot"].as_matrix() @ flu_to_frd)
    got = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    down = np.degrees(np.arccos(np.clip((got.inv().apply([0, 0, 1]) * want.inv().apply([0, 0, 1])).sum(1), -1, 1)))
    assert down.max() < 1e-4  # arccos near 1: rounding only
    heading = want.as_euler("ZYX", degrees=True)[:, 0] - got.as_euler("ZYX", degrees=True)[:, 0]
    # the magnetic north lies atan2(east, north) of the field east of the true one
    np.testing.assert_allclose((heading + 180) % 360 - 180, np.degrees(np.arctan2(FIELD_ENU[0], FIELD_ENU[1])),
                               atol=1e-4)


def test_an_absent_orientation_is_not_the_device_estimate(tmp_path):
    path = tmp_path / "nocov.bag"
    ros1_bag(path, extra_imu=False, covariance=-1.0)  # sensor_msgs/Imu: covariance[0] = -1, no orientation
    table, notes, _, facts = read_rosbag(path)
    assert "quat" not in facts.columns and "orientation.w" not in table.column_names
    assert "absent" in notes[-1] and "other IMU topics" not in notes[0]


def test_damaged_and_plain_mcap_files_are_refused_by_name(tmp_path):
    path = tmp_path / "run.bag"
    ros1_bag(path)
    cut = tmp_path / "cut.bag"
    cut.write_bytes(path.read_bytes()[:3000])
    with pytest.raises(DataError, match="not a readable ROS bag") as err:
        read_rosbag(cut)
    assert str(cut) in str(err.value) and "\n" not in str(err.value)
    plain = tmp_path / "x.mcap"
    plain.write_bytes(b"\x89MCAP0\r\n" + bytes(64))
    with pytest.raises(DataError, match="plain MCAP"):
        Reader(plain)


def test_a_ros1_bag_under_another_name(tmp_path):
    """rosbags tells a ROS 1 bag by its name; the reader reads one by its first bytes (e.g. from stdin)."""
    path = tmp_path / "run.bag"
    ros1_bag(path)
    other = tmp_path / "spooled.tmp"
    other.write_bytes(path.read_bytes())
    with Reader(other) as r:
        assert r.source == "rosbag" and r.size == 300


def test_without_rosbags_the_error_names_the_extra(tmp_path, monkeypatch):
    path = tmp_path / "run.bag"
    ros1_bag(path, extra_imu=False)
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(ImportError, match=r"sensorframes\[ros\]"):
        read_rosbag(path)
