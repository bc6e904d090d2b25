"""The magnetometer against the field model: the README's warning band, at its printed numbers (issue 35).

README ("Moving devices"): "a gross mismatch (dip off by more than 15 deg, |B| outside 0.6-1.6 of the
model's) is a warning in the summary and in ``inspect``". The model's field is taken from ppigrf called
directly (IGRF-14 in Zurich on 2024-06-01), the readings are that field scaled or tilted by hand.
"""

from __future__ import annotations

import datetime

import numpy as np
import pytest
from logtools import XIO_HEADER, run_cli, write_csv

from sensorframes.cli import commands
from sensorframes.log import fieldcheck

ppigrf = pytest.importorskip("ppigrf")

LAT, LON, DATE = 47.3769, 8.5417, datetime.date(2024, 6, 1)
LOW, HIGH, DIP_DEG = 0.6, 1.6, 15.0  # the README's numbers


def model_ned_ut() -> np.ndarray:
    """IGRF-14 at (LAT, LON), height 0, on DATE: north, east, down in uT (ppigrf: east, north, up in nT)."""
    be, bn, bu = (float(np.ravel(v)[0]) for v in ppigrf.igrf(LON, LAT, 0.0, datetime.datetime(2024, 6, 1)))
    return np.array([bn, be, -bu]) / 1e3


def still(mag_ned: np.ndarray, rows: int = 64):
    """A still, level NED device (acceleration-positive: it reads -1 g on z, up) reading ``mag_ned``."""
    return np.tile([0.0, 0.0, -1.0], (rows, 1)), np.tile(mag_ned, (rows, 1))


@pytest.mark.parametrize("ratio, suspect", [(0.59, True), (0.61, False), (1.0, False), (1.59, False), (1.61, True)])
def test_strength_outside_the_readme_band_is_suspect(ratio, suspect):
    accel, mag = still(model_ned_ut() * ratio)
    found = fieldcheck.check(accel, mag, "acceleration", 1.0, LAT, LON, DATE)
    assert found is not None and found.model == "IGRF-14"
    np.testing.assert_allclose(found.model_strength, np.linalg.norm(model_ned_ut()), rtol=1e-6)
    np.testing.assert_allclose(found.strength, ratio * np.linalg.norm(model_ned_ut()), rtol=1e-9)
    assert found.suspect is suspect
    assert ("times the model's" in found.why) is suspect
    assert abs(found.dip - found.model_dip) < 1e-6  # the direction is the model's: only the strength is off


def test_strength_in_another_unit_is_compared_in_ut():
    accel, mag = still(model_ned_ut() * 1e3)  # nT, 1 uT = 1000 nT
    assert not fieldcheck.check(accel, mag, "acceleration", 1e-3, LAT, LON, DATE).suspect
    assert fieldcheck.check(accel, mag, "acceleration", 1.0, LAT, LON, DATE).suspect  # read as uT: 1000x


def tilted(b: np.ndarray, by_deg: float) -> np.ndarray:
    """``b`` turned about the east axis so that its dip grows by ``by_deg`` (north, east, down)."""
    c, s = np.cos(np.radians(by_deg)), np.sin(np.radians(by_deg))
    return np.array([c * b[0] - s * b[2], b[1], s * b[0] + c * b[2]])


@pytest.mark.parametrize("off, suspect", [(14.0, False), (-14.0, False), (16.0, True), (-16.0, True)])
def test_dip_further_than_the_readme_tolerance_is_suspect(off, suspect):
    b = model_ned_ut()
    b = np.array([np.hypot(b[0], b[1]), 0.0, b[2]])  # the horizontal part along north: the dip stays the model's
    accel, mag = still(tilted(b, off))
    found = fieldcheck.check(accel, mag, "acceleration", 1.0, LAT, LON, DATE)
    np.testing.assert_allclose(found.dip - found.model_dip, off, atol=1e-3)
    assert found.suspect is suspect and ("deg off" in found.why) is suspect


def model_dip_deg() -> float:
    b = model_ned_ut()
    return float(np.degrees(np.arctan2(b[2], np.hypot(b[0], b[1]))))  # positive down


@pytest.mark.parametrize("sign, scale", [("acceleration", 1.0), ("gravity", 1.0), ("acceleration", 9.80665),
                                         ("gravity", 9.80665)])
def test_measured_dip_reads_the_accelerometers_sign_in_any_unit(sign, scale):
    """Level NED device: acceleration-positive reads -1 g on z (up), gravity-positive +1 g (down); g or m/s²."""
    accel, mag = still(model_ned_ut())
    accel = accel * scale * (1.0 if sign == "acceleration" else -1.0)
    dip, strength, rows = fieldcheck.measured(accel, mag, sign)
    assert rows == len(accel)
    np.testing.assert_allclose(dip, model_dip_deg(), atol=1e-9)
    np.testing.assert_allclose(strength, np.linalg.norm(model_ned_ut()), rtol=1e-12)
    wrong = "gravity" if sign == "acceleration" else "acceleration"  # the other sign turns the dip over
    np.testing.assert_allclose(fieldcheck.measured(accel, mag, wrong)[0], -model_dip_deg(), atol=1e-9)


def test_measured_leaves_out_rows_any_sensor_lacks():
    accel, mag = still(model_ned_ut(), rows=40)
    accel[:5] = np.nan  # no accelerometer on 5 rows, no magnetometer on 7 others
    mag[10:17] = [np.inf, 0.0, 0.0]
    mag[20:22, 1] = np.nan
    dip, strength, rows = fieldcheck.measured(accel, mag, "acceleration")
    assert rows == 40 - 5 - 7 - 2
    np.testing.assert_allclose([dip, strength], [model_dip_deg(), np.linalg.norm(model_ned_ut())], rtol=1e-9)


def test_measured_needs_three_rows_and_a_field():
    accel, mag = still(model_ned_ut(), rows=3)
    assert fieldcheck.measured(accel, mag, "acceleration")[2] == 3
    dip, strength, rows = fieldcheck.measured(accel[:2], mag[:2], "acceleration")
    assert np.isnan(dip) and np.isnan(strength) and rows == 0
    dip, strength, rows = fieldcheck.measured(accel, mag * 0.0, "acceleration")  # no field: no direction
    assert np.isnan(dip) and np.isnan(strength) and rows == 0
    assert fieldcheck.check(accel[:2], mag[:2], "acceleration", 1.0, LAT, LON, DATE) is None


# a direction for which up . m / |m| rounds to 1 + 2.2e-16 in float64: the dip must still be +-90, not NaN
ROUNDING_UP = np.array([3.5650758814519294, 8.475882561810497, 3.4088169473273924])


@pytest.mark.parametrize("along, dip", [(-1.0, 90.0), (1.0, -90.0)])
def test_a_vertical_field_is_90_degrees_even_where_the_cosine_rounds_past_one(along, dip):
    accel = np.tile(ROUNDING_UP, (16, 1))  # acceleration-positive: the reading is up
    up = ROUNDING_UP / np.linalg.norm(ROUNDING_UP)
    got, strength, rows = fieldcheck.measured(accel, np.tile(along * up * 48.3, (16, 1)), "acceleration")
    assert rows == 16 and got == dip and strength == pytest.approx(48.3, rel=1e-15)


def test_describe_says_measured_against_modelled():
    found = fieldcheck.FieldCheck(69.31, 43.66, 1500, 66.42, 48.96, "WMM2025", False, "")
    assert found.describe() == ("measured dip 69.3 deg and |B| 43.7 uT (median of 1500 still rows) against "
                                "66.4 deg and 49.0 uT of WMM2025")
    unknown = fieldcheck.FieldCheck(69.31, None, 12, 66.42, 48.96, "IGRF-14", False, "")
    assert unknown.describe() == ("measured dip 69.3 deg (median of 12 still rows) against 66.4 deg and 49.0 uT "
                                  "of IGRF-14")


def test_fewer_than_three_rows_with_both_sensors_measure_nothing():
    accel, mag = still(model_ned_ut(), rows=30)
    mag[2:] = np.nan  # the accelerometer on every row, the magnetometer on two
    assert fieldcheck.measured(accel, mag, "acceleration")[2] == 0


def test_each_reason_says_by_how_much_and_both_are_given():
    b = model_ned_ut()
    horizontal = np.array([np.hypot(b[0], b[1]), 0.0, b[2]])
    accel, mag = still(tilted(horizontal, 16.0) * 0.59)
    found = fieldcheck.check(accel, mag, "acceleration", 1.0, LAT, LON, DATE)
    assert found.rows == 64
    assert found.why == "the dip is 16 deg off; |B| is 0.59 times the model's"


def test_unknown_units_compare_the_dip_only():
    accel, mag = still(model_ned_ut() * 1e6)  # a million times the field, in no known unit
    found = fieldcheck.check(accel, mag, "acceleration", None, LAT, LON, DATE)
    assert found.strength is None and not found.suspect and found.why == ""
    assert "|B|" not in found.describe()


def test_the_band_includes_its_edges():
    """README: a warning *outside* 0.6-1.6 of the model's |B|: exactly 0.6 and 1.6 are inside."""
    model = fieldcheck.model_field(LAT, LON, DATE)[1]
    for edge in (LOW, HIGH):
        strength = edge * model
        while strength / model != edge:  # the reading whose ratio is the edge itself, in float64
            strength = np.nextafter(strength, np.inf if strength / model < edge else -np.inf)
        accel, mag = still(np.array([0.0, 0.0, strength]))  # straight down: the dip is off, the strength is not
        found = fieldcheck.check(accel, mag, "acceleration", 1.0, LAT, LON, DATE)
        assert "times the model's" not in found.why, (edge, found.why)


def test_the_field_model_at_a_pole_is_read_without_declination_warnings():
    """Near the magnetic pole the declination is NaN with a warning (README); the dip and the strength
    are all the check reads, so it warns of nothing."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dip, strength, model = fieldcheck.model_field(86.0, 150.0, DATE)
    assert model == "IGRF-14" and dip > 80 and 40 < strength < 70


def test_the_readme_numbers_are_the_modules():
    assert fieldcheck.STRENGTH_RATIO == (LOW, HIGH) and fieldcheck.DIP_TOLERANCE_DEG == DIP_DEG


def scaled_sample(tmp_path, ratio: float):
    """The bundled sample with its magnetometer scaled to ``ratio`` of the model's field in Zurich: its median
    |m| is 43.6 uT, against the model's 48.3 (the cases below sit 0.1 from the band's edges, far wider than
    the uncertainty of that median over the still rows, or than the field's change from 2024 to today)."""
    rows = np.loadtxt(commands.sample_path(), delimiter=",", skiprows=1)
    field = np.median(np.linalg.norm(rows[:, 7:10], axis=1))
    assert 43.0 < field < 44.0
    rows[:, 7:10] *= ratio * np.linalg.norm(model_ned_ut()) / field
    src = tmp_path / "scaled.csv"
    write_csv(src, XIO_HEADER, [[f"{v:.9g}" for v in r] for r in rows])
    return src


BAND_CASES = [(0.5, True), (0.7, False), (1.5, False), (1.75, True)]


@pytest.mark.parametrize("ratio, warned", BAND_CASES)
def test_the_orient_summary_warns_outside_the_band(tmp_path, capsys, ratio, warned):
    src = scaled_sample(tmp_path, ratio)
    code, _, err = run_cli(["orient", src, "--method", "ecompass", "-o", tmp_path / "o.csv", "--location",
                            f"{LAT},{LON}", "--date", DATE.isoformat()], capsys)
    assert code == 0, err
    assert ("times the model's" in err) is warned and ("warning: magnetometer" in err) is warned, err
    assert "IGRF-14" in err


@pytest.mark.parametrize("ratio, warned", BAND_CASES)
def test_inspect_warns_outside_the_band(tmp_path, capsys, ratio, warned):
    pytest.importorskip("wmm", reason="inspect compares with today's field: WMM2025 (wmm-calculator, Python 3.11+)")
    code, out, err = run_cli(["inspect", scaled_sample(tmp_path, ratio), "--location", f"{LAT},{LON}"], capsys)
    assert code == 0, err
    assert ("times the model's" in out) is warned and ("warning" in out) is warned, out
