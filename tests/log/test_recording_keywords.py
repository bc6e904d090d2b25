"""Tests of :meth:`sensorframes.Recording.orient`'s keywords (issue 34, items 4, 10, 12, 26): checked by the
plan the command line uses, refused by name, and the log's warnings issued as Python warnings.

Expected values: a calibration's offset converted by hand (1 G = 100 uT), the field model called directly,
the command line's own refusals.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.orient.block import HEADING_COLUMNS

SAMPLE = commands.sample_path()
DATA = Path(__file__).resolve().parents[1] / "data"
PX4 = DATA / "layouts" / "px4_new.ulg"  # its magnetometer in gauss
SENSOR_LOGGER = DATA / "layouts" / "sensor_logger"  # says where it was recorded, on 2023-11-14


def _calibration(offset, units: str) -> sf.MagCalibration:
    soft = np.array([[1.02, 0.01, 0.0], [0.01, 0.98, 0.02], [0.0, 0.02, 1.01]])
    field = 0.5 if units == "G" else 50.0
    return sf.MagCalibration(np.asarray(offset, dtype=float), soft, field, 1.0, 1.0, 10, 100, 0, 0, units)


def test_a_calibration_in_other_units_is_converted_into_the_log_s():
    # 34.4: a uT calibration applied to a gauss log as it is moves the field by a hundred times its offset
    rec = sf.read_log(PX4)
    assert rec.conventions.mag.units.value == "G"
    in_gauss = _calibration([0.05, -0.02, 0.03], "G")
    in_ut = _calibration([5.0, -2.0, 3.0], "uT")  # the same offsets by hand: 1 G = 100 uT
    a = rec.orient(method="ecompass", mag_cal=in_gauss)
    b = rec.orient(method="ecompass", mag_cal=in_ut)
    np.testing.assert_allclose(b.quaternion, a.quaternion, rtol=0, atol=1e-9)
    assert b.settings.mag_cal.units == "G"
    raw = rec.orient(method="ecompass")
    assert np.nanmax(np.abs(a["compass"] - raw["compass"])) > 0.1  # the calibration does apply


def test_readings_convert_a_calibration_too():
    rec = sf.read_log(PX4)
    in_gauss = _calibration([0.05, -0.02, 0.03], "G")
    in_ut = _calibration([5.0, -2.0, 3.0], "uT")
    np.testing.assert_allclose(rec.readings(mag_cal=in_ut).mag, rec.readings(mag_cal=in_gauss).mag, rtol=1e-12)
    with pytest.raises(ValueError, match="mag_cal="):
        rec.readings(mag_cal={})


def test_a_date_as_text_keeps_true_heading():
    # 34.10: date="2026-06-01" dropped true_heading, although read_log takes that form
    rec = sf.read_log(SENSOR_LOGGER)
    lat, lon, alt = rec.conventions.position.value
    table = rec.orient(method="ecompass", date="2026-06-01")
    assert set(HEADING_COLUMNS) <= set(table.columns)
    expected = float(sf.geomag.declination(lat, lon, alt, datetime.date(2026, 6, 1)))  # WMM2025 directly
    np.testing.assert_allclose(table["declination"], expected, rtol=0, atol=1e-9)
    assert table.settings.declination == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("date", ["1800-01-01", datetime.date(2031, 1, 1)])
def test_a_date_no_model_covers_is_refused_naming_declination(date):
    # 34.10: an out-of-range date was dropped with no note
    with pytest.raises(ValueError, match="declination= DEG"):
        sf.read_log(SENSOR_LOGGER).orient(method="ecompass", date=date)


def test_a_date_that_is_not_a_day_is_refused_by_name():
    with pytest.raises(ValueError, match="date= takes YYYY-MM-DD"):
        sf.read_log(SENSOR_LOGGER).orient(method="ecompass", date="June")


@pytest.mark.parametrize("declination", [math.nan, math.inf, -math.inf, 400.0, -181.0, "5"])
def test_an_impossible_declination_is_refused_as_the_command_line_refuses_it(capsys, declination):
    # 34.12: declination=nan gave an all-NaN true_heading
    with pytest.raises(ValueError, match="declination="):
        sf.read_log(SAMPLE).orient(declination=declination)
    if isinstance(declination, float):
        code, _, err = run_cli(["orient", SAMPLE, f"--declination={declination}"], capsys)
        assert code == 2 and "--declination takes degrees east of true north in [-180, 180]" in err


@pytest.mark.parametrize("lpf", [0.0, -0.5, 1.5, math.nan])
def test_an_impossible_lpf_is_refused_by_name(lpf):
    with pytest.raises(ValueError, match=r"lpf= takes a coefficient in \(0, 1\]"):
        sf.read_log(SAMPLE).orient(method="ecompass", lpf=lpf)


def test_lpf_with_fusion_and_an_impossible_rate_are_refused_by_name():
    with pytest.raises(ValueError, match="lpf= smooths the eCompass output"):
        sf.read_log(SAMPLE).orient(method="vqf", lpf=0.5)
    for rate in (0.0, -1.0, math.inf, 2e6):
        with pytest.raises(ValueError, match="rate_hz= takes a sample rate in Hz"):
            sf.read_log(SAMPLE).orient(rate_hz=rate)


@pytest.mark.parametrize("cal", [{}, {"offset": [0, 0, 0]}, "cal.json", 3])
def test_a_mag_cal_that_is_not_a_calibration_is_refused_by_name(cal):
    # 34.26: mag_cal={} raised AttributeError
    with pytest.raises(ValueError, match='mag_cal= takes a MagCalibration .* or "auto"'):
        sf.read_log(SAMPLE).orient(mag_cal=cal)


def test_an_unknown_frame_lists_the_frames():
    with pytest.raises(ValueError, match="frame=: 'enu' not known; give frame= ned|android|win8"):
        sf.read_log(SAMPLE).orient(frame="enu")


def test_a_keyword_the_data_contradict_is_a_python_warning_too():
    # 34.26: the conflict was only in rec.conventions.notes
    with pytest.warns(UserWarning, match="accel_units= m/s\\^2, but the data suggest g") as caught:
        rec = sf.read_log(SAMPLE, accel_units="m/s^2")
    notes = [n.message for n in rec.conventions.notes if n.is_warning]
    assert [str(w.message) for w in caught if issubclass(w.category, UserWarning)] == notes


def test_a_log_its_keywords_agree_with_warns_of_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = sf.read_log(SAMPLE)
        rec.orient(method="ecompass")
    assert not any(n.is_warning for n in rec.conventions.notes)


def test_the_table_says_what_the_plan_decided():
    rec = sf.read_log(SAMPLE)
    planned = rec.plan(method="vqf")
    assert planned.rate is not None and not planned.rate.given and planned.rate.column == rec.conventions.time
    np.testing.assert_allclose(planned.rate.hz, rec.rate_hz, rtol=0, atol=0)
    assert dataclasses.replace(planned.settings) == rec.orient(method="vqf").settings
