"""The ULog reader as a reader: its table against pyulog's own decoding, its facts against PX4's msg/."""

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from sensorframes.readers.formats.ulog import read_ulog

pyulog = pytest.importorskip("pyulog")
LAYOUTS = Path(__file__).resolve().parents[2] / "data" / "layouts"


def topic(log, name, multi_id=0):
    return next(d for d in log.data_list if d.name == name and d.multi_id == multi_id).data


def test_the_table_is_sensor_combined_with_the_magnetometer_on_its_clock():
    path = LAYOUTS / "px4_new.ulg"
    table, notes, _, facts = read_ulog(path)
    log = pyulog.ULog(str(path))
    sc, mag = topic(log, "sensor_combined"), topic(log, "vehicle_magnetometer", 0)
    assert table.column("timestamp").to_pylist() == [int(v) for v in sc["timestamp"]]
    for k in range(3):
        assert table.column(f"gyro_rad[{k}]").to_pylist() == [float(v) for v in sc[f"gyro_rad[{k}]"]]
    # the magnetometer at each clock stamp, interpolated in exact arithmetic between its two readings
    ts, v = [int(s) for s in mag["timestamp"]], [Fraction(float(x)) for x in mag["magnetometer_ga[0]"]]
    got = table.column("magnetometer_ga[0]").to_pylist()
    for row in (0, 57, 200, 399):
        t = int(sc["timestamp"][row])
        if not ts[0] <= t <= ts[-1]:
            assert np.isnan(got[row])
            continue
        j = max(i for i in range(len(ts)) if ts[i] <= t)
        j = min(j, len(ts) - 2)
        want = v[j] + (v[j + 1] - v[j]) * Fraction(t - ts[j], ts[j + 1] - ts[j])
        assert got[row] == pytest.approx(float(want), rel=1e-12, abs=1e-15)
    assert any("vehicle_magnetometer instance 0 of 2" in n for n in notes)
    # PX4's msg/: FRD body axes, specific force (level: z reads -g, acceleration-positive), rad/s, gauss, us
    assert (facts.name, facts.axes, facts.accel_sign, facts.time, facts.time_unit) == \
        ("px4", "NED", "acceleration", "timestamp", "us")
    assert facts.units == {"accel": "m/s^2", "gyro": "rad/s", "mag": "G"}
    assert facts.location is not None and facts.from_metadata["location"].startswith("the ULog's sensor_gps")


def test_the_autopilot_attitude_takes_the_nearest_sample():
    path = LAYOUTS / "px4_old.ulg"
    table, _, _, facts = read_ulog(path)
    log = pyulog.ULog(str(path))
    sc, att = topic(log, "sensor_combined"), topic(log, "vehicle_attitude")
    ts = [int(s) for s in att["timestamp"]]
    got = table.column("q[0]").to_pylist()
    for row in (0, 1, 123, 399):
        t = int(sc["timestamp"][row])
        best = min(range(len(ts)), key=lambda i: (abs(ts[i] - t), ts[i]))  # the earlier one on a tie
        assert got[row] == float(att["q[0]"][best])
    assert facts.columns["quat"] == ("q[0]", "q[1]", "q[2]", "q[3]")


def test_a_cut_ulog_is_read_up_to_the_cut_with_a_note(tmp_path):
    data = (LAYOUTS / "px4_new.ulg").read_bytes()
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(data[: int(len(data) * 0.8)])
    table, notes, _, _ = read_ulog(cut)
    assert 0 < table.num_rows < 400
    assert any("cut short" in n or "damaged" in n for n in notes)
