"""Real logs in without flags (issue 18): every layout's exact format, written from one known motion.

The files under ``tests/data/layouts/`` (px4_old.ulg, px4_new.ulg, androsensor.csv, sensorlog_cr.csv,
sensor_logger_ios/) are written by ``tests/layoutmaker.py`` from a known truth: the device's own
orientation, its readings and the Earth's field in Zurich on 2024-06-01. The expected values are
that truth (the device's own orientation, rotated from true to magnetic north by the field's own
declination), or VQF called directly on the readings as the file holds them.
"""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from layoutmaker import (
    FIELD_NED_UT,
    G0,
    GYRO_LEAD_S,
    LAYOUTS,
    NED_FROM_ENU,
    RATE,
    T0_NS,
    WRITERS,
    motion,
    px4_new,
    readings,
    upright_pose,
)
from logtools import run_cli

import sensorframes as sf
from sensorframes.readers.read import Reader

pytest.importorskip("pyulog")


def run(args, capsys):
    return run_cli(args, capsys)


def table(path):
    t = pq.read_table(path) if str(path).endswith(".parquet") else pacsv.read_csv(path)
    return {n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}


def quats(t) -> np.ndarray:
    return np.stack([t[f"q{k}"] for k in range(4)], -1)


def to_magnetic(earth: str) -> np.ndarray:
    """The rotation taking true-north earth axes to magnetic-north ones (the field's own declination)."""
    theta = np.arctan2(FIELD_NED_UT[1], FIELD_NED_UT[0])
    m = np.array([[np.cos(theta), -np.sin(theta), 0], [np.sin(theta), np.cos(theta), 0], [0, 0, 1]])
    return m if earth == "ENU" else NED_FROM_ENU @ m @ NED_FROM_ENU.T


def angle_error_deg(R_out: np.ndarray, C: np.ndarray, earth: str) -> np.ndarray:
    """Angle (deg) of R_out @ M @ C: zero when the output's global->sensor R is the truth's, in magnetic axes."""
    E = R_out @ to_magnetic(earth) @ C
    return np.degrees(np.arccos(np.clip((np.trace(E, axis1=1, axis2=2) - 1) / 2, -1, 1)))


def test_the_committed_files_are_what_the_writers_write(tmp_path):
    pytest.importorskip("scipy")
    for name, write in WRITERS.items():
        write(tmp_path / name)
        made, kept = tmp_path / name, LAYOUTS / name
        files = sorted(p.name for p in made.iterdir()) if made.is_dir() else [None]
        for f in files:
            a, b = (made / f, kept / f) if f else (made, kept)
            assert a.read_bytes() == b.read_bytes(), f"{b} differs from what tests/layoutmaker.py writes"


LAYOUT_CASES = [("px4_old.ulg", "NED", "ned"), ("px4_new.ulg", "NED", "ned"), ("androsensor.csv", "ENU", "android"),
                ("sensorlog_cr.csv", "ENU", "android")]


@pytest.mark.parametrize("name, earth, frame", LAYOUT_CASES)
def test_no_flags_ecompass_is_the_devices_own_orientation(tmp_path, capsys, name, earth, frame):
    code, _, err = run(["orient", LAYOUTS / name, "--method", "ecompass", "--frame", frame, "-o",
                        tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    t = table(tmp_path / "o.parquet")
    truth = readings(motion(), earth)
    err_deg = angle_error_deg(sf.matrix_from_quaternion(quats(t)), truth["C"], earth)
    ok = t["valid"]
    assert ok.mean() > 0.98 and np.nanmax(err_deg[ok]) < 0.05  # file precision (float32, 6 decimals)
    assert "consistent with the Earth's field" in err and "warning" not in err
    # the log says where and when: true north from the model of that date, within 0.1 deg of the truth's
    assert "true_heading:    compass + " in err and "IGRF-14" in err and "2024-06-01" in err
    want = sf.frame(frame).angles(np.swapaxes(truth["C"], 1, 2)).compass
    d = (t["true_heading"] - want + 180) % 360 - 180
    assert np.nanmax(np.abs(d[ok])) < 0.1


def _vqf_direct(gyro, accel_ms2, mag, rate, earth):
    """Global->sensor matrices of VQF called directly. VQF's earth is ENU and it starts at the identity:
    FRD readings are relabelled first into the axes that are ENU when the vehicle is level, nose
    north (the relabelling P is its own inverse), as orient does, so both start alike."""
    vqf = pytest.importorskip("vqf")
    P = np.eye(3) if earth == "ENU" else NED_FROM_ENU
    f = vqf.VQF(1.0 / rate)
    out = f.updateBatch(np.ascontiguousarray(gyro @ P), np.ascontiguousarray(accel_ms2 @ P),
                        None if mag is None else np.ascontiguousarray(mag @ P))
    q = out["quat9D" if mag is not None else "quat6D"]
    # VQF's quaternion rotates sensor coordinates into ENU; the project's matrix of a quaternion is the
    # global->sensor R of the same orientation (README, Conventions), so it is R directly
    R = sf.matrix_from_quaternion(q)
    return R if earth == "ENU" else P @ R @ P


def test_no_flags_fusion_equals_vqf_called_directly_on_the_files_readings(tmp_path, capsys):
    rows = list(csv.reader(open(LAYOUTS / "androsensor.csv", encoding="utf-8"), delimiter=";"))[1:]
    d = np.array([[float(v) for v in r[:9]] for r in rows])
    code, _, err = run(["orient", LAYOUTS / "androsensor.csv", "--frame", "android", "-o", tmp_path / "a.csv"], capsys)
    assert code == 0 and "vqf (VQF gyro-aided fusion, 9-axis" in err, err
    R = sf.matrix_from_quaternion(quats(table(tmp_path / "a.csv")))
    np.testing.assert_allclose(R, _vqf_direct(d[:, 3:6], d[:, 0:3], d[:, 6:9], RATE, "ENU"), atol=1e-9)
    # a ULog: float32 readings in FRD; VQF sees the same numbers
    with Reader(LAYOUTS / "px4_old.ulg") as r:
        cols = {k: np.concatenate([c.columns[k] for c in r.chunks([n for n in r.names if "[" in n])])
                for n in [None] for k in [x for x in r.names if "[" in x]}
    code, _, err = run(["orient", LAYOUTS / "px4_old.ulg", "-o", tmp_path / "p.csv"], capsys)
    assert code == 0, err
    stack = {k: np.stack([cols[f"{k}[{i}]"] for i in range(3)], -1) for k in ("gyro_rad", "accelerometer_m_s2",
                                                                             "magnetometer_ga")}
    # the file's gauss as they are: VQF reads the field's direction only (on this file its quaternions with
    # the field x100 agree within the 1e-9 below), so this equality cannot see the unit;
    # tests/orient/test_magnetometer_units.py checks the |B| in uT that readings() and the engine get
    want = _vqf_direct(stack["gyro_rad"], stack["accelerometer_m_s2"], stack["magnetometer_ga"], RATE, "NED")
    np.testing.assert_allclose(sf.matrix_from_quaternion(quats(table(tmp_path / "p.csv"))), want, atol=1e-9)


def test_iphone_sensor_logger_without_magnetometer_is_6_axis(tmp_path, capsys):
    folder = LAYOUTS / "sensor_logger_ios"
    code, _, err = run(["orient", folder, "--frame", "android", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert "accelerometer gravity-positive in m/s^2, no magnetometer" in err  # Metadata.csv: ios, not standardised
    assert "6-axis: no magnetometer" in err and "relative to the heading at the first sample" in err
    t = table(tmp_path / "o.csv")
    acc = np.stack([np.loadtxt(folder / f, delimiter=",", skiprows=1)[:, [4, 3, 2]]
                    for f in ("Accelerometer.csv", "Gravity.csv")]).sum(axis=0)
    gyro = np.loadtxt(folder / "Gyroscope.csv", delimiter=",", skiprows=1)[:, [4, 3, 2]]
    np.testing.assert_allclose(sf.matrix_from_quaternion(quats(t)), _vqf_direct(gyro, -acc, None, RATE, "ENU"),
                               atol=1e-9)
    # tilt against the device's own orientation, once VQF has converged (its start is flat)
    truth = readings(motion())
    tilt = np.degrees(np.arccos(np.clip(truth["C"][:, 2, 2], -1, 1)))
    assert np.max(np.abs(t["tilt"][-100:] - tilt[-100:])) < 1.0
    rec = sf.read_log(folder)
    assert rec.conventions.date.value.isoformat() == "2024-06-01"  # from the first epoch stamp
    assert rec.conventions.accel.sign.origin is sf.Origin.METADATA


def test_sensor_logger_sign_from_metadata_else_orientation_else_refused(tmp_path, capsys):
    folder = tmp_path / "rec"
    shutil.copytree(LAYOUTS / "sensor_logger_ios", folder)
    (folder / "Metadata.csv").unlink()  # the export's own orientation tells the sign instead
    code, _, err = run(["orient", folder, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0 and "accelerometer sign told from the data: gravity (Orientation.csv's vertical" in err, err
    (folder / "Orientation.csv").unlink()  # nothing says it: refused, naming the flag
    code, _, err = run(["orient", folder, "-o", tmp_path / "n.csv"], capsys)
    assert code == 1 and "--accel-sign" in err
    (folder / "Metadata.csv").write_text("version,device name,platform,standardisation\n3,Pixel,android,false\n")
    code, _, err = run(["orient", folder, "-o", tmp_path / "m.csv"], capsys)
    assert code == 0 and "acceleration-positive" in err  # the metadata wins over nothing


def test_sensorlog_cr_line_ends_unit_less_names_and_per_sensor_clocks(tmp_path):
    truth = readings(motion())
    with Reader(LAYOUTS / "sensorlog_cr.csv") as r:
        names = ["gyroRotationX", "gyroRotationY", "gyroRotationZ", "accelerometerAccelerationZ"]
        got = {n: np.concatenate([c.columns[n] for c in r.chunks(names)]) for n in names}
        assert any("+30.0 ms" in n for n in r.notes)
    gyro = np.stack([got[n] for n in names[:3]], -1)
    inside = np.isfinite(gyro).all(axis=1)
    assert inside.sum() >= len(gyro) - 2  # the last rows are past the gyroscope's own span: NaN, not made up
    # aligned, the gyroscope reads the truth at the accelerometer's times (a smooth rate: interpolation error only)
    assert np.max(np.abs(gyro[inside] - truth["gyro"][inside])) < 2e-3
    raw = np.stack([np.interp(motion()["t"] + GYRO_LEAD_S, motion()["t"], truth["gyro"][:, j]) for j in range(3)], -1)
    assert np.max(np.abs(raw - truth["gyro"])) > 5 * np.max(np.abs(gyro[inside] - truth["gyro"][inside]))
    np.testing.assert_allclose(got["accelerometerAccelerationZ"], -truth["accel"][:, 2] / G0, rtol=1e-12)


def _phone_csv(path, truth, with_gyro=True, with_mag=True):
    """The issue's phone CSV: timestamp (ns), accel_x.. (m/s^2, Android axes and sign), gyro_, mag_ (uT)."""
    head = ["timestamp", "accel_x", "accel_y", "accel_z"] + (["gyro_x", "gyro_y", "gyro_z"] if with_gyro else []) \
        + (["mag_x", "mag_y", "mag_z"] if with_mag else [])
    ns = T0_NS + np.round(motion()["t"] * 1e9).astype(np.int64)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for k in range(len(ns)):
            row = [ns[k], *truth["accel"][k]] + (list(truth["gyro"][k]) if with_gyro else []) + \
                (list(truth["mag"][k]) if with_mag else [])
            w.writerow([repr(float(v)) if isinstance(v, float) else v for v in row])
    return path


def test_axes_are_never_assumed_and_every_missing_flag_is_named_at_once(tmp_path, capsys):
    truth = readings(motion())
    src = _phone_csv(tmp_path / "phone.csv", truth)
    code, _, err = run(["orient", src, "--method", "ecompass", "-o", tmp_path / "o.csv"], capsys)
    # one refusal names both: the device's axes (never assumed) and the sign (the place is unknown)
    assert code == 1 and "--axes" in err and "a phone is ENU" in err and "--accel-sign" in err
    code, _, err = run(["orient", src, "--method", "ecompass", "--axes", "ENU", "--accel-sign", "acceleration",
                        "--frame", "android", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    t = table(tmp_path / "o.csv")
    assert np.max(angle_error_deg(sf.matrix_from_quaternion(quats(t)), truth["C"], "ENU")) < 1e-4


def test_accelerometer_alone_gives_roll_pitch_tilt_and_no_heading(tmp_path, capsys):
    truth = readings(motion())
    src = _phone_csv(tmp_path / "acc.csv", truth, with_gyro=False, with_mag=False)
    code, _, err = run(["orient", src, "--axes", "ENU", "--accel-sign", "acceleration", "--frame", "android",
                        "-o", tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    assert "tilt (accelerometer only" in err and "no magnetometer" in err
    t = table(tmp_path / "o.parquet")
    want = sf.ANDROID.angles(np.swapaxes(truth["C"], 1, 2))
    np.testing.assert_allclose(t["tilt"], want.tilt, atol=1e-9)
    np.testing.assert_allclose(t["pitch"], want.pitch, atol=1e-9)  # Android's pitch: about x, from gravity
    assert np.isnan(t["yaw"]).all() and np.isnan(t["compass"]).all() and np.isnan(t["q0"]).all()
    assert t["valid"].all() and "mean nan" not in err and "max nan" not in err


def test_a_magnetometer_that_disagrees_with_the_earths_field_is_warned_about(tmp_path, capsys):
    dip = np.radians(-8.0)  # the case: -8 deg measured where the model says about 63
    field = np.array([np.cos(dip), 0.0, np.sin(dip)]) * np.linalg.norm(FIELD_NED_UT)
    px4_new(tmp_path / "bad.ulg", field)
    code, _, err = run(["orient", tmp_path / "bad.ulg", "--method", "ecompass", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0 and "warning: magnetometer: measured dip -8.0 deg" in err and "the dip is 71 deg off" in err
    code, out, _ = run(["inspect", tmp_path / "bad.ulg"], capsys)
    assert code == 0 and "warning: magnetometer: measured dip -8.0 deg" in out


def test_unknown_layouts_are_refused_with_the_users_own_columns(tmp_path, capsys):
    src = tmp_path / "odd.csv"
    src.write_text("when,f1,f2,f3\n0,1,2,3\n")
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv"], capsys)
    assert code == 2 and "columns found: 'when', 'f1', 'f2', 'f3'" in err and "--axes" in err
    assert "TotalAcceleration" not in err


def test_inspect_says_why_a_fact_is_undetermined(tmp_path, capsys):
    still = tmp_path / "still.csv"
    still.write_text("t,ax,ay,az,gx,gy,gz\n" + "".join(f"{k / 100},0.01,-0.02,0.999,0,0,0\n" for k in range(300)))
    code, out, _ = run(["inspect", still], capsys)
    assert code == 0
    line = next(x for x in out.splitlines() if "gyroscope:" in x)
    assert "undetermined (" in line and "undetermined ()" not in line


def test_sensorlog_calibrated_field_is_the_magnetometer_without_flags(tmp_path, capsys):
    """A SensorLog export with Core Motion's calibrated field (motionMagneticField*) and no raw
    magnetometer columns: read as the magnetometer on its motion clock, in the device's axes (no
    magnetometer axes asked for), its heading the truth's."""
    code, _, err = run(["orient", LAYOUTS / "sensorlog_motion.csv", "--frame", "android", "-o",
                        tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    assert "calibrated magnetic field (motionMagneticField)" in err and "-10.0 ms" in err
    assert "consistent with the Earth's field" in err and "warning" not in err and "no magnetometer" not in err
    t = table(tmp_path / "o.parquet")
    truth = readings(motion())
    C = truth["C"][::2]  # the file holds every other sample
    ok = t["valid"]
    assert ok.sum() >= len(ok) - 1  # the last row is past the motion clock's span: NaN, not made up
    err_deg = angle_error_deg(sf.matrix_from_quaternion(quats(t)), C, "ENU")
    # the field interpolated across a 10 ms clock offset at 25 Hz: a small interpolation error only
    assert np.nanmedian(err_deg[ok]) < 0.05 and np.nanmax(err_deg[ok]) < 0.5
    want = sf.frame("android").angles(np.swapaxes(C, 1, 2)).compass
    d = (t["true_heading"] - want + 180) % 360 - 180  # the truth's heading is from true north
    assert np.nanmax(np.abs(d[ok])) < 0.5


def test_sensor_logger_upright_without_metadata_takes_the_sign_from_gravity_and_orientation(tmp_path, capsys):
    """An older iPhone export (no Metadata.csv), still and upright: Gravity.csv against Orientation.csv's
    "up" in device axes tells gravity-positive (iOS), so it is read with no flags; the eCompass on it is
    the pose it was written from."""
    folder = LAYOUTS / "sensor_logger_upright"
    code, _, err = run(["orient", folder, "--method", "ecompass", "--frame", "android", "-o", tmp_path / "o.parquet"],
                       capsys)
    assert code == 0, err
    assert "accelerometer sign told from the data: gravity (Orientation.csv's vertical against Gravity.csv" in err
    assert "warning" not in err
    t = table(tmp_path / "o.parquet")
    C = np.broadcast_to(upright_pose(), (len(t["q0"]), 3, 3))
    err_deg = angle_error_deg(sf.matrix_from_quaternion(quats(t)), C, "ENU")
    # the hand's sway in Accelerometer.csv (0.02 m/s^2: 0.12 deg of tilt, times 1 + tan(dip) ~ 3 in the heading)
    assert np.nanmax(err_deg) < 0.5
    assert np.all(np.abs(t["tilt"] - 90.0) < 0.3)  # upright: the screen's normal is horizontal


def test_sensor_logger_sign_refusal_and_a_contradicted_sign_in_plain_words(tmp_path, capsys):
    folder = tmp_path / "rec"
    shutil.copytree(LAYOUTS / "sensor_logger_upright", folder)
    # a given sign the data contradict strongly: obeyed, its warning first and naming the other value
    code, _, err = run(["orient", folder, "--accel-sign", "acceleration", "-o", tmp_path / "a.csv"], capsys)
    assert code == 0, err
    first = err.splitlines()[0]
    assert "warning" in first and "--accel-sign acceleration, but the data suggest gravity" in first, err
    assert "accelerometer acceleration-positive" in err  # obeyed
    (folder / "Orientation.csv").unlink()  # the dip alone leans to gravity, but weakly: refused, in words
    code, _, err = run(["orient", folder, "-o", tmp_path / "n.csv"], capsys)
    assert code == 1 and "the data favour gravity, but not clearly enough to settle it" in err, err
    assert "--accel-sign gravity|acceleration" in err
