"""The Sensor Logger (folder/zip) and SensorLog (per-sensor clocks) readers as readers: their tables
against the files read with the csv module, their facts against the apps' documentation."""

import csv
import zipfile
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from sensorframes.readers.formats.sensorlogger import read_sensor_logger
from sensorframes.readers.read import Reader

LAYOUTS = Path(__file__).resolve().parents[2] / "data" / "layouts"


def rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def linear(ts: list[int], vs: list[str], t: int):
    """The reading at ``t`` interpolated exactly between the two around it (None outside the span)."""
    if not ts[0] <= t <= ts[-1]:
        return None
    j = min(max(i for i in range(len(ts)) if ts[i] <= t), len(ts) - 2)
    a, b = Fraction(vs[j]), Fraction(vs[j + 1])
    return float(a + (b - a) * Fraction(t - ts[j], ts[j + 1] - ts[j]))


@pytest.mark.parametrize("zipped", [False, True])
def test_sensor_logger_merges_on_the_accelerometer_clock(tmp_path, zipped):
    folder = LAYOUTS / "sensor_logger"
    path = folder
    if zipped:
        path = tmp_path / "export.zip"
        with zipfile.ZipFile(path, "w") as zf:
            for p in folder.iterdir():
                zf.write(p, f"2023-11-14_22-13-40/{p.name}")
    table, _, meta, facts = read_sensor_logger(path)
    acc, gyro = rows(folder / "TotalAcceleration.csv"), rows(folder / "Gyroscope.csv")
    assert table.column("time").to_pylist() == [int(r["time"]) for r in acc]
    assert table.column("TotalAcceleration x (m/s^2)").to_pylist() == [float(r["x"]) for r in acc]
    ts, got = [int(r["time"]) for r in gyro], table.column("Gyroscope y (rad/s)").to_pylist()
    for k in (0, 1, len(acc) // 2, len(acc) - 1):
        want = linear(ts, [r["y"] for r in gyro], int(acc[k]["time"]))
        assert np.isnan(got[k]) if want is None else got[k] == pytest.approx(want, rel=1e-12, abs=1e-15)
    loc = rows(folder / "Location.csv")
    assert meta["location"] == (float(np.median([float(r["latitude"]) for r in loc])),
                                float(np.median([float(r["longitude"]) for r in loc])))
    # Sensor Logger's documentation: the phone's axes (ENU flat, screen up, top edge north), the sign by platform
    assert (facts.name, facts.axes, facts.accel_sign, facts.time_unit) == ("sensor-logger", "ENU", None, "ns")
    assert facts.units == {"accel": "m/s^2", "gyro": "rad/s", "mag": "uT"}


def test_sensor_logger_ios_sums_gravity_and_reads_the_platform():
    folder = LAYOUTS / "sensor_logger_ios"
    table, _, _, facts = read_sensor_logger(folder)
    acc, grav = rows(folder / "Accelerometer.csv"), rows(folder / "Gravity.csv")
    assert [int(r["time"]) for r in acc] == [int(r["time"]) for r in grav]  # one clock: the sum is row by row
    want = [float(a["z"]) + float(g["z"]) for a, g in zip(acc, grav)]
    assert table.column("TotalAcceleration z (m/s^2)").to_pylist() == pytest.approx(want, rel=1e-15)
    # Metadata.csv: ios, not standardised -> Sensor Logger reports the inertial force (gravity-positive)
    assert facts.accel_sign == "gravity"
    assert facts.columns["quat"] == ("qx", "qy", "qz", "qw")


def test_sensorlog_puts_each_sensor_on_the_accelerometer_clock():
    path = LAYOUTS / "sensorlog_cr.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        data = list(csv.DictReader(fh))
    acc_t = [float(r["accelerometerTimestamp_sinceReboot"]) for r in data]
    gyro = {}
    for r in data:  # a reading repeats until the sensor updates: each counts once, at its first time
        gyro.setdefault(float(r["gyroTimestamp_sinceReboot"]), r["gyroRotationX"])
    ts = sorted(gyro)
    with Reader(path) as reader:
        assert reader.source == "sensorlog"
        (chunk,) = reader.chunks(["gyroRotationX"])
    got = chunk.columns["gyroRotationX"]
    for k in (0, 3, len(data) // 2, len(data) - 1):
        t = acc_t[k]
        if not ts[0] <= t <= ts[-1]:
            assert np.isnan(got[k])
            continue
        j = min(max(i for i in range(len(ts)) if ts[i] <= t), len(ts) - 2)
        a, b = float(gyro[ts[j]]), float(gyro[ts[j + 1]])
        assert got[k] == pytest.approx(a + (b - a) * (t - ts[j]) / (ts[j + 1] - ts[j]), rel=1e-9, abs=1e-12)
    assert any("gyroscope on its own clock" in n for n in reader.notes)
