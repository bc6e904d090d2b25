"""``orient -o out.mcap``, ``orient -o BAG --format ros2bag`` and ``calibrate --export`` (issue 32), read back
with the peers' own readers and compared with ``orient``'s CSV of the same log.

The MCAP is read with the ``mcap`` package's reader, each message decoded with ``json.loads`` and checked
against the schema stored in the file (``jsonschema``). The bag is read with ``rosbags``' storage reader for
the raw bytes, which are decoded here by hand from the CDR layout of ``sensor_msgs/msg/Imu`` (not with the
serializer that wrote them). The REP-103 conversion is written here from the REP's words: the bundled sample
is an x-io log, whose sensor axes the x-io layout documents as NWU, i.e. forward, left, up when the device
lies flat pointing north: REP-103's body FLU itself; its accelerometer is acceleration-positive (reads +1 g
up at rest): REP-145's specific force itself.
"""

from __future__ import annotations

import json
import os
import re
import struct

import maglog
import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli
from scipy.spatial.transform import Rotation

from sensorframes.calibration.magnetometer import MagCalibration
from sensorframes.cli import commands

mcap_reader = pytest.importorskip("mcap.reader", reason="the mcap extra (pip install 'sensorframes[mcap]')")
jsonschema = pytest.importorskip("jsonschema", reason="jsonschema validates the MCAP's messages (test extra)")
rosbag2 = pytest.importorskip("rosbags.rosbag2", reason="the rosbags extra (pip install 'sensorframes[ros2bag]')")
pytest.importorskip("vqf", reason="orient's default method (the fusion extra)")

SAMPLE = commands.sample_path()
G = 9.80665
RAW = {"accel": ("Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)"),
       "gyro": ("Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)"),
       "mag": ("Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)")}
# REP-103's world ENU from each frame's earth axes: ned's (north, east, down); android's and win8's are ENU
WORLD = {"ned": np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]]), "android": np.eye(3), "win8": np.eye(3)}
# REP-103's body FLU from each frame's sensor axes: ned's are forward, right, down; android's and win8's
# right, forward, up (NOTES: "sensor axes when flat, pointing north")
BODY = {"ned": np.diag([1, -1, -1]), "android": np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]),
        "win8": np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]])}


def csv_table(path) -> dict[str, np.ndarray]:
    t = pacsv.read_csv(str(path))
    return {n: t.column(n).to_numpy() for n in t.column_names}


def stack(c, names) -> np.ndarray:
    return np.stack([np.asarray(c[n], dtype=float) for n in names], axis=-1)


def orient_csv(tmp_path, capsys, frame: str) -> dict[str, np.ndarray]:
    out = tmp_path / f"{frame}.csv"
    code, _, err = run_cli(["orient", SAMPLE, "--frame", frame, "-q", "-o", out], capsys)
    assert code == 0, err
    return csv_table(out)


def stamp_ns(seconds: np.ndarray) -> np.ndarray:
    return np.rint(seconds * 1e9).astype(np.int64)


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_mcap_rotations_are_the_csv_quaternions(tmp_path, capsys, frame):
    ref = orient_csv(tmp_path, capsys, frame)
    out = tmp_path / "out.mcap"
    code, _, err = run_cli(["orient", SAMPLE, "--frame", frame, "-o", out], capsys)
    assert code == 0, err
    assert "/orientation foxglove.FrameTransform" in err
    got: dict[str, list] = {"/orientation": [], "/imu": []}
    times: dict[str, list] = {"/orientation": [], "/imu": []}
    validators: dict[int, object] = {}  # one compiled validator per schema the file stores (not one per message)
    with open(out, "rb") as fh:
        reader = mcap_reader.make_reader(fh)
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
            msg = json.loads(message.data)
            if schema.id not in validators:
                stored = json.loads(schema.data)
                jsonschema.validators.validator_for(stored).check_schema(stored)
                validators[schema.id] = jsonschema.validators.validator_for(stored)(stored)
            validators[schema.id].validate(msg)
            got[channel.topic].append(msg)
            times[channel.topic].append(message.log_time)
            assert message.publish_time == message.log_time
            assert msg["timestamp"]["sec"] * 10**9 + msg["timestamp"]["nsec"] == message.log_time
        summary = reader.get_summary()
    n = len(ref["q0"])
    assert ref["valid"].all() and len(got["/orientation"]) == n and len(got["/imu"]) == n
    assert summary.statistics.message_count == 2 * n
    expected_t = stamp_ns(ref["Time (s)"])
    for topic in got:
        t = np.array(times[topic])
        assert np.all(np.diff(t) > 0) and np.array_equal(t, expected_t)
    tf = got["/orientation"]
    parent = {"ned": "ned", "android": "enu", "win8": "enu"}[frame]
    assert {m["parent_frame_id"] for m in tf} == {parent} and {m["child_frame_id"] for m in tf} == {"sensor"}
    xyzw = np.array([[m["rotation"][k] for k in "xyzw"] for m in tf])
    np.testing.assert_allclose(xyzw, stack(ref, ("q1", "q2", "q3", "q0")), rtol=0, atol=1e-9)
    assert all(m["translation"] == {"x": 0.0, "y": 0.0, "z": 0.0} for m in tf)


def test_mcap_imu_readings_in_si_units_in_the_sensor_frame(tmp_path, capsys):
    out = tmp_path / "out.mcap"
    code, _, err = run_cli(["orient", SAMPLE, "--frame", "ned", "-o", out], capsys)
    assert code == 0, err
    with open(out, "rb") as fh:
        imu = [json.loads(m.data) for _, _, m in mcap_reader.make_reader(fh).iter_messages(topics=["/imu"])]
    raw = csv_table(SAMPLE)
    nwu_to_ned = np.diag([1, -1, -1])  # x-io's NWU sensor axes -> the ned frame's (north, east, down)
    accel = np.array([[m["linear_acceleration"][k] for k in "xyz"] for m in imu])
    gyro = np.array([[m["angular_velocity"][k] for k in "xyz"] for m in imu])
    mag = np.array([[m["magnetic_field"][k] for k in "xyz"] for m in imu])
    # acceleration-positive: the raw reading in g is the specific force
    np.testing.assert_allclose(accel, stack(raw, RAW["accel"]) @ nwu_to_ned.T * G, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gyro, np.radians(stack(raw, RAW["gyro"])) @ nwu_to_ned.T, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mag, stack(raw, RAW["mag"]) @ nwu_to_ned.T * 1e-6, rtol=1e-12, atol=1e-18)


class Cdr:
    """A little-endian CDR reader (XCDR1, as ROS 2 writes it), written from the OMG CDR rules: each primitive
    aligned to its size counted from the end of the 4-byte encapsulation header."""

    def __init__(self, data: bytes):
        assert data[:2] == b"\x00\x01"  # CDR_LE
        self.data, self.pos = data[4:], 0

    def _take(self, fmt: str, size: int):
        self.pos += (-self.pos) % size
        value = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += struct.calcsize("<" + fmt)
        return value

    def header(self) -> tuple[int, str]:
        sec, nanosec = self._take("iI", 4)
        (length,) = self._take("I", 4)
        name = self.data[self.pos:self.pos + length - 1].decode()
        self.pos += length
        return sec * 10**9 + nanosec, name

    def doubles(self, n: int) -> np.ndarray:
        return np.array(self._take(f"{n}d", 8))


def read_bag(path) -> dict[str, list]:
    found: dict[str, list] = {}
    with rosbag2.Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        for conn, t, raw in reader.messages():
            cdr = Cdr(bytes(raw))
            stamp, frame_id = cdr.header()
            assert stamp == t and frame_id == "imu_link"
            if conn.msgtype == "sensor_msgs/msg/Imu":
                fields = [cdr.doubles(4), cdr.doubles(9), cdr.doubles(3), cdr.doubles(9), cdr.doubles(3),
                          cdr.doubles(9)]
            else:
                fields = [cdr.doubles(3), cdr.doubles(9)]
            assert cdr.pos == len(cdr.data)
            found.setdefault(conn.topic, []).append((t, *fields))
    assert types == {"/imu/data": "sensor_msgs/msg/Imu", "/imu/mag": "sensor_msgs/msg/MagneticField"}
    assert counts == {topic: len(v) for topic, v in found.items()}
    return found


@pytest.mark.parametrize("frame", ["ned", "win8"])
def test_ros2bag_is_rep103_enu_flu_of_the_csv(tmp_path, capsys, frame):
    ref = orient_csv(tmp_path, capsys, frame)
    bag = tmp_path / "bag"
    code, _, err = run_cli(["orient", SAMPLE, "--frame", frame, "-o", bag, "--format", "ros2bag"], capsys)
    assert code == 0, err
    assert (bag / "metadata.yaml").is_file() and not [p for p in os.listdir(tmp_path) if p.endswith(".part")]
    found = read_bag(bag)
    n = len(ref["q0"])
    imu, mag = found["/imu/data"], found["/imu/mag"]
    assert len(imu) == n and len(mag) == n
    t = np.array([m[0] for m in imu])
    assert np.all(np.diff(t) > 0) and np.array_equal(t, stamp_ns(ref["Time (s)"]))
    # orientation: v_world = q v_body q*; the CSV's q gives v_earth = q v_sensor q* (the statement)
    sensor_to_earth = Rotation.from_quat(stack(ref, ("q1", "q2", "q3", "q0"))).as_matrix()
    expected = WORLD[frame] @ sensor_to_earth @ BODY[frame].T
    got = Rotation.from_quat(np.array([m[1] for m in imu])).as_matrix()
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    raw = csv_table(SAMPLE)  # x-io's NWU axes are the body FLU: the raw columns, in SI units
    np.testing.assert_allclose([m[3] for m in imu], np.radians(stack(ref, RAW["gyro"])), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose([m[5] for m in imu], stack(raw, RAW["accel"]) * G, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose([m[1] for m in mag], stack(raw, RAW["mag"]) * 1e-6, rtol=1e-12, atol=1e-18)
    for m in imu:  # unknown covariances: all zeros (sensor_msgs/Imu)
        assert not m[2].any() and not m[4].any() and not m[6].any()


def test_ros2bag_marks_an_absent_orientation_with_minus_one(tmp_path, capsys):
    log = tmp_path / "flat.csv"  # accelerometer only: the eCompass has no heading, so no orientation
    t = np.arange(20) * 0.01
    np.savetxt(log, np.column_stack([t, np.zeros(20), np.zeros(20), np.ones(20)]), delimiter=",",
               header="time,ax,ay,az", comments="", fmt="%.6f")
    bag = tmp_path / "bag"
    code, _, err = run_cli(["orient", log, "--axes", "NED", "--accel-sign", "gravity", "--accel-units", "g",
                            "--time-units", "s", "-o", bag, "--format", "ros2bag"], capsys)
    assert code == 0, err
    with rosbag2.Reader(bag) as reader:
        assert [c.topic for c in reader.connections] == ["/imu/data"]
        msgs = [Cdr(bytes(raw)) for _, _, raw in reader.messages()]
    assert len(msgs) == 20
    for cdr in msgs:
        cdr.header()
        q, q_cov, w, w_cov, a, _ = (cdr.doubles(k) for k in (4, 9, 3, 9, 3, 9))
        assert np.isnan(q).all() and q_cov[0] == -1 and not q_cov[1:].any()
        assert np.isnan(w).all() and w_cov[0] == -1  # no gyroscope
        np.testing.assert_allclose(a, [0, 0, G], atol=1e-12)  # gravity-positive NED z=+1 g: FLU up +9.81


def test_output_contract(tmp_path, capsys):
    out = tmp_path / "out.mcap"
    out.write_text("keep")
    code, _, err = run_cli(["orient", SAMPLE, "-o", out], capsys)
    assert code == 2 and "--overwrite" in err and out.read_text() == "keep"
    bag = tmp_path / "notabag"
    bag.mkdir()
    code, _, err = run_cli(["orient", SAMPLE, "-o", bag, "--format", "ros2bag", "--overwrite"], capsys)
    assert code == 2 and "metadata.yaml" in err and bag.is_dir()
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)
    code, _, err = run_cli(["orient", SAMPLE, "-o", fifo], capsys)
    assert code == 2 and "FIFO" in err
    code, _, err = run_cli(["orient", SAMPLE, "-o", SAMPLE, "--format", "mcap", "--overwrite"], capsys)
    assert code == 2 and "input" in err
    for stdout in ([], ["-o", "-"]):
        code, _, err = run_cli(["orient", SAMPLE, "--format", "mcap", *stdout], capsys)
        assert code == 2 and "-o OUTPUT" in err


@pytest.mark.parametrize("fmt", ["mcap", "ros2bag"])
def test_nothing_is_left_when_the_run_fails_midway(tmp_path, capsys, monkeypatch, fmt):
    from sensorframes import writers

    cls = writers.WRITERS[fmt]
    calls = []

    def failing(self, rows):
        calls.append(len(rows))
        raise KeyboardInterrupt  # as an interrupt landing during a write

    monkeypatch.setattr(cls, "write", failing)
    out = tmp_path / ("out.mcap" if fmt == "mcap" else "bag")
    code, _, _ = run_cli(["orient", SAMPLE, "-o", out, "--format", fmt], capsys)
    assert code == 130 and calls
    assert os.listdir(tmp_path) == []
    if fmt == "ros2bag":  # an existing bag with --overwrite is kept as it was
        out.mkdir()
        (out / "metadata.yaml").write_text("old")
        code, _, _ = run_cli(["orient", SAMPLE, "-o", out, "--format", fmt, "--overwrite"], capsys)
        assert code == 130 and os.listdir(tmp_path) == ["bag"] and (out / "metadata.yaml").read_text() == "old"


def numbers(text: str) -> np.ndarray:
    return np.array([float(x) for x in re.findall(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?", text)])


def test_calibrate_exports_reproduce_the_calibrated_readings(tmp_path, capsys):
    sim = maglog.simulate(seconds=40.0, seed=1)
    raw_mag = maglog.distort(sim["mag"])
    log = maglog.write_log(tmp_path / "bad.csv", sim, raw_mag)
    flags = [*maglog.CAL_FLAGS, "--location", "48.1,11.6", "--date", "2026-06-01"]
    code, _, err = run_cli(["calibrate", log, "-o", tmp_path / "cal.json", *flags], capsys)
    assert code == 0, err
    cal = MagCalibration.from_dict(json.loads((tmp_path / "cal.json").read_text()))
    raw = np.loadtxt(log, delimiter=",", skiprows=1)[:, 7:10]  # the log's own uT readings, as written
    ours = cal.apply(raw)
    texts = {}
    for peer in ("matlab", "fusion", "magneto"):
        out = tmp_path / f"cal.{peer}"
        code, _, err = run_cli(["calibrate", log, "-o", out, "--export", peer, *flags], capsys)
        assert code == 0, err
        texts[peer] = out.read_text()
    A = numbers(re.search(r"^A = \[(.*)\];", texts["matlab"], re.M).group(1)).reshape(3, 3)
    b = numbers(re.search(r"^b = \[(.*)\];", texts["matlab"], re.M).group(1))
    np.testing.assert_allclose((raw - b) @ A, ours, rtol=0, atol=1e-9)  # magcal: C = (D - b) * A, uT
    fusion = texts["fusion"].replace("f,", ",").replace("f}", "}")
    S = numbers(re.search(r"softIronMatrix = \{(.*)\};", fusion).group(1)).reshape(3, 3)
    h = numbers(re.search(r"hardIronOffset = \{(.*)\};", fusion).group(1))
    np.testing.assert_allclose([S @ (m - h) for m in raw], ours, rtol=0, atol=1e-9)
    lines = texts["magneto"].splitlines()
    bias = numbers(lines[lines.index("Combined bias (b):") + 1])
    a_inv = np.array([numbers(line) for line in lines[-3:]])
    np.testing.assert_allclose((a_inv @ (raw - bias).T).T, ours, rtol=0, atol=1e-9)
