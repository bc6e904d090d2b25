"""The MCAP writer on synthetic rows, read back with the mcap package's reader and json.loads."""

import json

import numpy as np
import pytest

from sensorframes.writers import ImuRows, McapWriter

mcap_reader = pytest.importorskip("mcap.reader", reason="the mcap extra (pip install 'sensorframes[mcap]')")


def rows(n=5, mag=False):
    rng = np.random.default_rng(3)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[2] = np.nan  # a row without a valid orientation
    accel = rng.normal(size=(n, 3))
    accel[3, 1] = np.nan  # a missing reading
    t = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    return ImuRows("android", t, q, accel, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)) * 1e-5 if mag else None)


def read(path):
    with open(path, "rb") as fh:
        return [(c.topic, m.log_time, json.loads(m.data)) for _, c, m in mcap_reader.make_reader(fh).iter_messages()]


def test_invalid_rows_have_no_transform_and_missing_readings_are_null(tmp_path):
    r = rows()
    w = McapWriter(tmp_path / "a.mcap", "android")
    w.write(r)
    w.close()
    got = read(tmp_path / "a.mcap")
    tf = [m for topic, _, m in got if topic == "/orientation"]
    imu = [(t, m) for topic, t, m in got if topic == "/imu"]
    assert len(tf) == 4 and len(imu) == 5
    assert {m["parent_frame_id"] for m in tf} == {"enu"}  # android's earth axes
    assert [t for t, _ in imu] == r.time_ns.tolist()
    assert imu[0][1]["timestamp"] == {"sec": 1_700_000_000, "nsec": 0}
    assert imu[1][1]["timestamp"] == {"sec": 1_700_000_000, "nsec": 10_000_000}
    assert imu[3][1]["linear_acceleration"]["y"] is None
    assert "magnetic_field" not in imu[0][1]  # no magnetometer: the field is left out
    np.testing.assert_array_equal([[m["rotation"][k] for k in "wxyz"] for m in tf], r.quaternion[[0, 1, 3, 4]])


def test_a_time_before_zero_is_refused(tmp_path):
    r = rows()
    w = McapWriter(tmp_path / "b.mcap", "ned")
    with pytest.raises(ValueError, match="before zero"):
        w.write(ImuRows("ned", r.time_ns - 1_800_000_000_000_000_000, r.quaternion, r.accel))
    w.discard()
