"""``sensorframes.orient.sampling``: the rotation per gyroscope sample, from the readings themselves.

Expected values: a constant rate's rotation per sample is rate / sample rate (degrees), by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from sensorframes.orient.sampling import MAX_ROTATION_PER_SAMPLE_DEG, gyro_sampling


def test_a_constant_turn_at_2_hz_is_too_sparse_and_at_100_hz_is_not():
    gyro = np.tile([0.0, 0.0, 96.0], (50, 1))  # deg/s: 48 degrees between rows at 2 Hz
    sparse = gyro_sampling(gyro, "deg/s", 2.0)
    assert sparse.rotation_median_deg == pytest.approx(48.0) and sparse.rotation_p90_deg == pytest.approx(48.0)
    assert sparse.too_sparse and "2 Hz" in sparse.describe() and "48.0 degrees per sample" in sparse.describe()
    dense = gyro_sampling(gyro, "deg/s", 100.0)
    assert dense.rotation_p90_deg == pytest.approx(0.96) and not dense.too_sparse


def test_units_are_converted_and_the_bound_is_the_90th_percentile():
    rows = np.zeros((100, 3))
    rows[:, 0] = np.deg2rad(np.arange(100) * 0.4)  # 0 .. 39.6 deg/s, in rad/s
    s = gyro_sampling(rows, "rad/s", 1.0)
    assert s.rotation_median_deg == pytest.approx(np.median(np.arange(100) * 0.4))
    assert s.rotation_p90_deg == pytest.approx(np.percentile(np.arange(100) * 0.4, 90))
    assert s.too_sparse is (s.rotation_p90_deg > MAX_ROTATION_PER_SAMPLE_DEG)
    assert gyro_sampling(rows, "rad/s", 10.0).too_sparse is False  # 3.6 deg per sample at the 90th percentile


def test_non_finite_readings_are_left_out():
    gyro = np.array([[0.0, 0.0, 10.0], [np.nan, 0.0, 0.0], [0.0, 0.0, 10.0]])
    s = gyro_sampling(gyro, "deg/s", 1.0)
    assert s.readings == 2 and s.rotation_median_deg == pytest.approx(10.0)
    empty = gyro_sampling(np.full((3, 3), np.nan), "deg/s", 1.0)
    assert empty.readings == 0 and not empty.too_sparse


@pytest.mark.parametrize("rate", [0.0, -1.0, np.nan, np.inf])
def test_a_bad_rate_is_refused_by_name(rate):
    with pytest.raises(ValueError, match="rate_hz"):
        gyro_sampling(np.zeros((3, 3)), "deg/s", rate)


def test_a_bad_shape_is_refused_by_name():
    with pytest.raises(ValueError, match=r"gyro must have shape \(n, 3\), got \(3,\)"):
        gyro_sampling(np.zeros(3), "deg/s", 1.0)
