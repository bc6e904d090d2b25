"""``inspect`` reports what ``orient`` will use (issue 28.8): one settle feeds both commands.

Expected values: each layout's conventions as its app documents them (the README's layout table: axes,
units, the accelerometer's sign), and the line ``orient`` prints for the same log.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from logtools import run_cli

LAYOUTS = Path(__file__).resolve().parents[1] / "data" / "layouts"

DOCUMENTED = {
    "px4_new.ulg": dict(axes="NED", accelerometer_units="m/s^2", accelerometer_sign="acceleration",
                        gyroscope_units="rad/s", magnetometer_units="G", time_unit="us"),
    "sensor_logger": dict(axes="ENU", accelerometer_units="m/s^2", accelerometer_sign="acceleration",
                          gyroscope_units="rad/s", magnetometer_units="uT", time_unit="ns"),
    "sensorlog.csv": dict(axes="ENU", accelerometer_units="g", accelerometer_sign="gravity",
                          gyroscope_units="rad/s", magnetometer_units="uT", time_unit="s"),
    "androsensor.csv": dict(axes="ENU", accelerometer_units="m/s^2", accelerometer_sign="acceleration",
                            gyroscope_units="rad/s", magnetometer_units="uT", time_unit="ms"),
}


@pytest.mark.parametrize("name", sorted(DOCUMENTED))
def test_inspect_and_orient_report_the_same_settled_conventions(tmp_path, capsys, name):
    code, out, err = run_cli(["inspect", LAYOUTS / name, "--json"], capsys)
    assert code == 0, err
    settled = json.loads(out)["settled"]
    assert {k: settled[k]["value"] for k in DOCUMENTED[name]} == DOCUMENTED[name]
    assert all(settled[k]["origin"] in ("layout", "metadata", "data", "flag", "rule") for k in settled)
    code, _, err = run_cli(["orient", LAYOUTS / name, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    facts = DOCUMENTED[name]
    described = (f"axes {facts['axes']}, accelerometer {facts['accelerometer_sign']}-positive in "
                 f"{facts['accelerometer_units']}, magnetometer in {facts['magnetometer_units']}, gyroscope in "
                 f"{facts['gyroscope_units']}")
    assert described in err


def test_the_text_report_says_what_orient_uses_and_where_it_came_from(capsys):
    code, out, err = run_cli(["inspect", "--location", "51.45,-2.59"], capsys)
    assert code == 0, err
    lines = out.splitlines()
    k = lines.index("  orient uses:")
    used = {line.split(":")[0].strip(): line.split(":", 1)[1].strip() for line in lines[k + 1:k + 12]
            if line.startswith("    ")}
    assert used["magnetometer axes"] == "x,y,z (layout)"  # the data alone leave it undetermined
    assert used["accelerometer sign"] == "acceleration-positive (layout)"
    assert used["place"] == "51.45, -2.59, 0 (flag)"


def test_what_orient_would_ask_for_is_listed(capsys):
    code, out, err = run_cli(["inspect", LAYOUTS / "phyphox.csv", "--json"], capsys)
    assert code == 0, err
    report = json.loads(out)
    assert report["settled"] is None
    assert [m["flag"] for m in report["unsettled"]] == ["--accel-sign"]
