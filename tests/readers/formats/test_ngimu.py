"""NGIMU session folders (issue 28, item 5): tests/data/layouts/ngimu, written by tests/layoutmaker.py
from the known motion (x-io's headers, g, deg/s, uT; the quaternion sensor -> NWU, scalar first),
recognised as NGIMU, its quaternion the device's own estimate; an incomplete one refused as NGIMU."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from layoutmaker import G0, LAYOUTS, motion, readings
from logtools import run_cli

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers.formats.ngimu import read_ngimu
from sensorframes.readers.read import Reader

FOLDER = LAYOUTS / "ngimu"


def test_a_session_is_read_in_x_io_units_with_its_quaternion():
    table, notes, _, facts = read_ngimu(FOLDER)
    truth = readings(motion())
    np.testing.assert_allclose(table.column("Accelerometer Z (g)").to_numpy(), truth["accel"][::2, 2] / G0, atol=1e-6)
    np.testing.assert_allclose(table.column("Gyroscope Y (deg/s)").to_numpy(), np.degrees(truth["gyro"][::2, 1]),
                               atol=1e-6)
    assert (facts.name, facts.axes, facts.accel_sign, facts.units) == \
        ("ngimu", "NWU", "acceleration", {"accel": "g", "gyro": "deg/s", "mag": "uT"})
    assert facts.columns["quat"] == ("Quaternion W", "Quaternion X", "Quaternion Y", "Quaternion Z")
    q = table.column("Quaternion W").to_numpy()
    rows = np.loadtxt(FOLDER / "quaternion.csv", delimiter=",", skiprows=1)
    # stamped 10 ms after each sensor row (a quarter of a period): the nearest sample is that row's
    np.testing.assert_array_equal(q, rows[:, 1])
    with Reader(FOLDER) as r:
        assert r.source == "ngimu"
    assert any("NGIMU session" in n for n in notes)


def test_its_quaternion_is_the_devices_estimate_in_x_ios_convention(capsys):
    pytest.importorskip("vqf")
    code, out, err = run_cli(["compare", FOLDER, "--method", "ecompass", "--json"], capsys)
    assert code == 0, err
    found = json.loads(out)
    assert found["reference"] == "quaternion.csv"
    assert (found["convention"]["order"], found["convention"]["direction"], found["convention"]["earth"]) == \
        ("wxyz", "sensor->earth", "NWU")
    # the file's quaternion is the truth and so is the eCompass on its readings: they agree to file precision,
    # which a misread order, direction or earth frame could not give
    assert found["tilt_rmse_deg"] < 0.01 and found["heading_rmse_deg"] < 0.01


def test_an_incomplete_session_is_refused_as_ngimu(tmp_path, capsys):
    folder = tmp_path / "session"
    shutil.copytree(FOLDER, folder)
    (folder / "sensors.csv").unlink()
    with pytest.raises(DataError, match="NGIMU session 'session': no sensors.csv"):
        read_ngimu(folder)
    code, _, err = run_cli(["orient", folder, "-o", tmp_path / "o.csv"], capsys)
    assert code != 0 and "NGIMU" in err and "Sensor Logger" not in err
    shutil.copy(FOLDER / "sensors.csv", folder / "sensors.csv")
    text = (folder / "sensors.csv").read_text().replace("Magnetometer Z (uT)", "Magnetometer Z (a.u.)")
    (folder / "sensors.csv").write_text(text)
    with pytest.raises(DataError, match="sensors.csv lacks the columns 'Magnetometer Z \\(uT\\)'"):
        sf.read_log(folder)
