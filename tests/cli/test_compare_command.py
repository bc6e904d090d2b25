"""``sensorframes compare`` and ``Recording.compare``: logs written in each layout's exact format with a
known device estimate (the truth of tests/layoutmaker.py turned by a known error), compared with our
orientation.

Expected values: SciPy's ``Rotation`` on the two quaternion series, ours as ``orient`` writes it and
the device's as the test wrote it (its own order, direction and earth frame undone here with
explicit matrices), the figures then computed with plain NumPy (a brute-force worst window).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from layoutmaker import G0, NED_FROM_ENU, T0_NS, motion, quaternion_wxyz, readings, ulog_bytes
from logtools import run_cli

import sensorframes as sf

pytest.importorskip("vqf")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation

N_LONG = 1750  # 35 s at 50 Hz: worst windows of 10 s inside the log
NED_FROM_NWU = np.diag([1.0, -1.0, -1.0])


def _device_error(t: np.ndarray) -> np.ndarray:
    """The estimate's own error, earth side: a heading offset of 7 deg plus a wobble, and a tilt burst of
    up to 4 deg about north between 20 and 26 s (matrices acting on earth vectors)."""
    heading = np.radians(7.0 + 2.0 * np.sin(0.4 * t))
    tilt = np.radians(4.0) * np.exp(-(((t - 23.0) / 2.0) ** 2))
    return (Rotation.from_rotvec(np.stack([tilt, 0 * t, 0 * t], -1))
            * Rotation.from_rotvec(np.stack([0 * t, 0 * t, heading], -1))).as_matrix()


def _f(v) -> str:
    return repr(float(v))


def _wrap(a):
    return (a + 180.0) % 360.0 - 180.0


def expected_figures(ours: Rotation, device: Rotation, seconds: np.ndarray) -> dict:
    """The figures from two sensor->NED rotations of the same (NED-named) sensor axes, row for row."""
    down_o, down_d = ours.inv().apply([0.0, 0, 1]), device.inv().apply([0.0, 0, 1])
    tilt = np.degrees(np.arccos(np.clip(np.sum(down_o * down_d, axis=1), -1, 1)))
    err = _wrap(device.as_euler("ZYX", degrees=True)[:, 0] - ours.as_euler("ZYX", degrees=True)[:, 0])
    offset = np.degrees(np.angle(np.mean(np.exp(1j * np.radians(err)))))
    after = _wrap(err - offset)
    t = seconds - seconds[0]

    def worst(e):
        best = (-1.0, 0.0)
        for i in range(len(t)):
            if t[i] > t[-1] - 10.0:
                break
            inside = (t >= t[i]) & (t < t[i] + 10.0)
            best = max(best, (float(np.sqrt(np.mean(e[inside] ** 2))), float(t[i])))
        return best

    return {"rows_compared": len(t), "tilt_rmse_deg": np.sqrt(np.mean(tilt**2)), "tilt_median_deg": np.median(tilt),
            "tilt_p95_deg": np.percentile(tilt, 95), "heading_rmse_deg": np.sqrt(np.mean(err**2)),
            "heading_offset_deg": offset, "heading_rmse_after_offset_deg": np.sqrt(np.mean(after**2)),
            "worst_tilt": worst(tilt), "worst_heading": worst(after)}


def check(found: dict, ours_q: np.ndarray, device: Rotation, seconds: np.ndarray) -> dict:
    """``found`` (compare's JSON) against the independent figures, to 0.01 deg; returns those."""
    ok = np.isfinite(ours_q).all(axis=1)
    ours = Rotation.from_quat(ours_q[ok][:, [1, 2, 3, 0]])  # the project's q0..q3: sensor->earth, scalar first
    want = expected_figures(ours, device[np.flatnonzero(ok)], seconds[ok])
    assert found["rows_compared"] == want["rows_compared"]
    for key in ("tilt_rmse_deg", "tilt_median_deg", "tilt_p95_deg", "heading_rmse_deg", "heading_offset_deg",
                "heading_rmse_after_offset_deg"):
        assert found[key] == pytest.approx(want[key], abs=0.01), key
    for key, which in (("worst_tilt", "tilt"), ("worst_heading", "heading_after_offset")):
        window = found["worst_window"][which]
        assert window["rmse_deg"] == pytest.approx(want[key][0], abs=0.01), key
        assert window["start_s"] == pytest.approx(want[key][1], abs=0.021), key  # ties at a window edge: 1 row
    return want


def _compare_json(path, capsys, *flags) -> dict:
    code, out, err = run_cli(["compare", path, "--json", *flags], capsys)
    assert code == 0, err
    return json.loads(out)


# -- PX4 ULog: vehicle_attitude, body FRD -> NED, scalar first ------------------------------------


def _px4_log(path, n: int = N_LONG) -> tuple[Rotation, np.ndarray]:
    truth = motion(n)
    r = readings(truth, "NED")
    c_dev = _device_error(truth["t"]) @ r["C"]  # the estimate: the truth turned by its own error
    q = quaternion_wxyz(c_dev)
    t_us = 20_000_000 + np.round(truth["t"] * 1e6).astype(np.int64)
    sc = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2"),
          ("float[3]", "magnetometer_ga")]
    att = [("uint64_t", "timestamp"), ("float[4]", "q")]
    topics = [("sensor_combined", 0, sc, [(t, *g, *a, *(m / 100.0)) for t, g, a, m in
                                          zip(t_us, r["gyro"], r["accel"], r["mag"])]),
              ("vehicle_attitude", 0, att, [(t, *qq) for t, qq in zip(t_us, q)])]
    path.write_bytes(ulog_bytes(topics))
    # the file holds float32: the estimate as PX4 wrote it
    q32 = q.astype(np.float32).astype(np.float64)
    return Rotation.from_quat(q32[:, [1, 2, 3, 0]]), truth["t"]


def test_px4_vehicle_attitude(tmp_path, capsys):
    path = tmp_path / "flight.ulg"
    device, t = _px4_log(path)
    found = _compare_json(path, capsys)
    assert found["reference"] == "vehicle_attitude"
    rec = sf.read_log(path)
    table = rec.orient()
    want = check(found, table.quaternion, device, t)
    assert 15.0 < want["worst_tilt"][1] < 23.0  # the burst is found where it is
    assert found["convention"]["order"] == "wxyz" and found["convention"]["direction"] == "sensor->earth"
    assert found["heading_offset_cause"] == "declination"
    assert json.loads(rec.compare().to_json()) == found  # Python gives the same numbers


# -- SensorLog: motionQuaternionW..Z, device -> x-north-z-up (NWU) ----------------------------------


def test_sensorlog_motion_quaternion(tmp_path, capsys):
    truth = motion(N_LONG)
    r = readings(truth)  # phone: device axes ENU
    nwu = NED_FROM_NWU.T @ NED_FROM_ENU  # ENU -> NWU earth vectors
    c_dev = nwu @ NED_FROM_ENU.T @ _device_error(truth["t"]) @ NED_FROM_ENU @ r["C"]
    q = quaternion_wxyz(c_dev)
    head = ["loggingTime(txt)", "accelerometerTimestamp_sinceReboot(s)", "accelerometerAccelerationX(G)",
            "accelerometerAccelerationY(G)", "accelerometerAccelerationZ(G)", "gyroRotationX(rad/s)",
            "gyroRotationY(rad/s)", "gyroRotationZ(rad/s)", "magnetometerX(µT)", "magnetometerY(µT)",
            "magnetometerZ(µT)", "motionQuaternionW(R)", "motionQuaternionX(R)", "motionQuaternionY(R)",
            "motionQuaternionZ(R)"]
    lines = [",".join(head)]
    for k in range(N_LONG):
        lines.append(",".join(["2024-06-01T12:00:00.000+00:00", _f(1000.0 + truth["t"][k]),
                               *map(_f, -r["accel"][k] / G0), *map(_f, r["gyro"][k]), *map(_f, r["mag"][k]),
                               *map(_f, q[k])]))
    path = tmp_path / "sensorlog.csv"
    path.write_text("\n".join(lines) + "\n")
    found = _compare_json(path, capsys)
    assert found["reference"] == "motionQuaternion"
    # both into NED-named sensor axes (x = the phone's y, y = its x, z = -z) and NED earth
    device = (Rotation.from_matrix(NED_FROM_NWU) * Rotation.from_quat(q[:, [1, 2, 3, 0]])
              * Rotation.from_matrix(NED_FROM_ENU).inv())
    check(found, sf.read_log(path).orient().quaternion, device, truth["t"])
    assert found["convention"]["earth"] == "NWU"


# -- Sensor Logger (Android): Orientation.csv qx, qy, qz, qw, device -> ENU ---------------------------


def test_sensor_logger_orientation_csv(tmp_path, capsys):
    truth = motion(N_LONG)
    r = readings(truth)
    c_dev = NED_FROM_ENU.T @ _device_error(truth["t"]) @ NED_FROM_ENU @ r["C"]
    q = quaternion_wxyz(c_dev)
    ns = T0_NS + np.round(truth["t"] * 1e9).astype(np.int64)
    folder = tmp_path / "phone"
    folder.mkdir()
    for name, v in (("TotalAcceleration.csv", r["accel"]), ("Gyroscope.csv", r["gyro"]),
                    ("Magnetometer.csv", r["mag"])):
        rows = [f"{ns[k]},{truth['t'][k]},{v[k, 2]},{v[k, 1]},{v[k, 0]}" for k in range(N_LONG)]
        (folder / name).write_text("time,seconds_elapsed,z,y,x\n" + "\n".join(rows) + "\n")
    rows = [f"{ns[k]},{truth['t'][k]},{q[k, 3]},{q[k, 2]},{q[k, 1]},{q[k, 0]},0,0,0" for k in range(N_LONG)]
    head = "time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n"
    (folder / "Orientation.csv").write_text(head + "\n".join(rows) + "\n")
    (folder / "Metadata.csv").write_text("platform,appVersion\nandroid,1.35.0\n")
    found = _compare_json(folder, capsys)
    assert found["reference"] == "Orientation.csv"
    device = (Rotation.from_matrix(NED_FROM_ENU) * Rotation.from_quat(q[:, [1, 2, 3, 0]])
              * Rotation.from_matrix(NED_FROM_ENU).inv())
    check(found, sf.read_log(folder).orient().quaternion, device, truth["t"])
    assert found["convention"]["order"] == "xyzw" and found["convention"]["earth"] == "ENU"


# -- plain columns: the inverse direction and the other scalar order, told by the data ---------------


def _columns_log(path, names: list[str], quat_of) -> tuple[Rotation, np.ndarray]:
    """A vehicle log (NED axes, acceleration-positive m/s^2, rad/s, uT) with the estimate in ``names``."""
    truth = motion(N_LONG)
    r = readings(truth, "NED")
    c_dev = _device_error(truth["t"]) @ r["C"]  # FRD -> NED
    q = quaternion_wxyz(c_dev)
    cols = quat_of(q)
    lines = [",".join(["time", "accel_x", "accel_y", "accel_z", "gyro_x", "gyro_y", "gyro_z", "mag_x", "mag_y",
                       "mag_z", *names])]
    for k in range(N_LONG):
        lines.append(",".join(map(_f, [truth["t"][k], *r["accel"][k], *r["gyro"][k], *r["mag"][k], *cols[k]])))
    path.write_text("\n".join(lines) + "\n")
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]), truth["t"]


FLAGS = ["--axes", "NED", "--accel-sign", "acceleration", "--accel-units", "m/s^2", "--gyro-units", "rad/s",
         "--mag-units", "uT", "--mag-axes", "x,y,z", "--time-units", "s"]


@pytest.mark.parametrize("names, quat_of, order, direction", [
    # earth->sensor (the conjugate), scalar last, in columns whose names do not say which is the scalar
    (["q0", "q1", "q2", "q3"], lambda q: np.column_stack([-q[:, 1:], q[:, :1]]), "xyzw", "earth->sensor"),
    # sensor->earth, scalar last, named
    (["qx", "qy", "qz", "qw"], lambda q: np.column_stack([q[:, 1:], q[:, :1]]), "xyzw", "sensor->earth"),
    # earth->sensor, scalar first
    (["qw", "qx", "qy", "qz"], lambda q: q * [1, -1, -1, -1], "wxyz", "earth->sensor"),
])
def test_quaternion_columns_in_any_order_and_direction(tmp_path, capsys, names, quat_of, order, direction):
    path = tmp_path / "vehicle.csv"
    device, t = _columns_log(path, names, quat_of)
    found = _compare_json(path, capsys, *FLAGS)
    assert (found["convention"]["order"], found["convention"]["direction"]) == (order, direction)
    assert found["convention"]["earth"] == "NED"
    rec = sf.read_log(path, axes="NED", accel_sign="acceleration", accel_units="m/s^2", gyro_units="rad/s",
                      mag_units="uT", mag_axes="x,y,z", time_units="s")
    check(found, rec.orient().quaternion, device, t)


def test_the_estimate_stated_when_the_data_cannot_tell(tmp_path, capsys):
    path = tmp_path / "still.csv"
    # a still log: every hypothesis of order and direction predicts gravity alike
    rows = ["time,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z,mag_x,mag_y,mag_z,q0,q1,q2,q3"]
    rows += [f"{k / 50},0,0,-9.81,0,0,0,20,0,40,1,0,0,0" for k in range(500)]
    path.write_text("\n".join(rows) + "\n")
    code, _, err = run_cli(["compare", path, *FLAGS], capsys)
    assert code == 2 and "--quat-order" in err and "--quat-direction" in err
    found = _compare_json(path, capsys, *FLAGS, "--quat-order", "wxyz", "--quat-direction", "sensor->earth",
                          "--quat-earth", "NED")
    assert found["rows_compared"] == 500 and found["tilt_rmse_deg"] < 0.5


def test_a_log_without_an_estimate_is_refused_in_one_line(capsys):
    from layoutmaker import LAYOUTS

    code, out, err = run_cli(["compare", LAYOUTS / "androsensor.csv"], capsys)
    assert code == 1 and out == ""
    assert len(err.strip().splitlines()) == 1 and "no orientation estimate" in err
    with pytest.raises(ValueError, match="no orientation estimate"):
        sf.read_log(LAYOUTS / "androsensor.csv").compare()
