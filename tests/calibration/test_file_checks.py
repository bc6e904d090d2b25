"""A calibration file a user may have edited: every field checked on the way in, and units converted, never
applied as they are (issue 22, items 4 and 5)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sensorframes.calibration.magnetometer import CalibrationFieldError, MagCalibration

W = np.array([[1.05, 0.02, -0.01], [0.02, 0.97, 0.03], [-0.01, 0.03, 0.99]])
GOOD = {"offset": [12.0, -30.0, 5.0], "soft_iron": W.tolist(), "field": 48.0, "fit_error": 0.4, "coverage": 0.6,
        "model": 10, "samples": 3000, "dropped": 0, "outliers": 2, "units": "uT"}


def edited(**changes):
    d = json.loads(json.dumps(GOOD))
    d.update(changes)
    return d


def test_a_good_file_loads_and_round_trips():
    cal = MagCalibration.from_dict(GOOD)
    back = MagCalibration.from_dict(json.loads(json.dumps(cal.to_dict())))
    np.testing.assert_array_equal(back.soft_iron, W)
    assert back.to_dict() == cal.to_dict() and back.evidence is None
    old = {k: v for k, v in GOOD.items() if k not in ("dropped", "outliers", "units")}  # an older file
    assert MagCalibration.from_dict(old).units == "uT"


REFUSALS = [
    ("soft_iron", [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "symmetric"),
    ("soft_iron", [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], "symmetric"),  # a rotation about z
    ("soft_iron", [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], "not positive definite"),  # 180 deg
    ("soft_iron", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]], "reflection"),
    ("soft_iron", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]], "singular"),
    ("soft_iron", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.01]], "condition number 100"),
    ("soft_iron", [[1.0, 0.0], [0.0, 1.0]], "9 numbers"),
    ("soft_iron", [[1.0, 0.0, 0.0], [0.0, float("nan"), 0.0], [0.0, 0.0, 1.0]], "finite"),
    ("offset", [float("nan"), 0.0, 0.0], "finite"),
    ("offset", [1.0, 2.0], "3 numbers"),
    ("offset", "0,0,0", "3 numbers"),
    ("field", -48.0, r"\(0, inf\]"),
    ("field", 0.0, r"\(0, inf\]"),
    ("field", float("inf"), "finite"),
    ("field", "48", "a number"),
    ("field", True, "a number"),
    ("units", "T", "uT, nT, mG, G"),
    ("units", None, "uT, nT, mG, G"),
    ("model", 9, "4, 7, 10"),
    ("model", True, "whole number"),
    ("samples", -1, ">= 0"),
    ("samples", 2.5, "whole number"),
    ("coverage", 1.5, r"\[0, 1\]"),
    ("fit_error", float("nan"), "finite"),
    ("evidence", {"figures": []}, "evidence"),
]


@pytest.mark.parametrize("field,value,message", REFUSALS, ids=[f"{f}={v!r}"[:40] for f, v, _ in REFUSALS])
def test_each_bad_field_is_refused_by_name(field, value, message):
    with pytest.raises(CalibrationFieldError, match=message) as info:
        MagCalibration.from_dict(edited(**{field: value}))
    assert info.value.field == field and isinstance(info.value, ValueError)
    assert repr(field) in str(info.value)


def test_missing_keys_and_non_objects():
    d = edited()
    del d["soft_iron"], d["field"]
    with pytest.raises(CalibrationFieldError, match="'soft_iron': missing \\(and field\\)") as info:
        MagCalibration.from_dict(d)
    assert info.value.field == "soft_iron"
    with pytest.raises(ValueError, match="JSON object"):
        MagCalibration.from_dict([GOOD])


def test_a_tiny_asymmetry_from_rounding_is_accepted():
    w = W.copy()
    w[0, 1] += 1e-9  # below 1e-6 of the largest element
    assert MagCalibration.from_dict(edited(soft_iron=w.tolist())).soft_iron[0, 1] == w[0, 1]


# -- units ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("units,per_ut", [("nT", 1000.0), ("mG", 10.0), ("G", 0.01), ("uT", 1.0)])
def test_readings_in_other_units_are_converted(units, per_ut):
    cal = MagCalibration.from_dict(GOOD)  # in uT
    rng = np.random.default_rng(2)
    m_ut = rng.normal(scale=40.0, size=(50, 3))
    expected = (m_ut - GOOD["offset"]) @ W.T * per_ut  # the calibrated field in the readings' units
    np.testing.assert_allclose(cal.apply(m_ut * per_ut, units=units), expected, rtol=1e-12, atol=1e-9 * per_ut)
    other = cal.to_units(units)
    assert other.units == units and other.field == pytest.approx(48.0 * per_ut, rel=1e-15)
    np.testing.assert_allclose(other.offset, np.array(GOOD["offset"]) * per_ut, rtol=1e-15)
    np.testing.assert_array_equal(other.soft_iron, cal.soft_iron)
    np.testing.assert_allclose(other.apply(m_ut * per_ut), expected, rtol=1e-12, atol=1e-9 * per_ut)
    np.testing.assert_allclose(other.to_units("uT").offset, cal.offset, rtol=1e-15)


def test_a_nanotesla_calibration_is_not_applied_as_it_is_to_microtesla_readings():
    cal_nt = MagCalibration.from_dict(edited(offset=[12000.0, -30000.0, 5000.0], field=48000.0, units="nT"))
    m_ut = np.array([[40.0, -10.0, 30.0]])
    out = cal_nt.apply(m_ut, units="uT")
    np.testing.assert_allclose(out, (m_ut - GOOD["offset"]) @ W.T, rtol=1e-12)
    assert cal_nt.to_units("nT") is cal_nt  # already in its units: itself
    with pytest.raises(ValueError, match="units"):
        cal_nt.apply(m_ut, units="T")


def test_apply_does_not_depend_on_how_the_rows_are_split():
    cal = MagCalibration.from_dict(GOOD)
    m = np.random.default_rng(4).normal(scale=40.0, size=(10_007, 3))
    whole = cal.apply(m)
    for size in (1, 7, 64, 4096):
        parts = np.concatenate([cal.apply(m[i:i + size]) for i in range(0, len(m), size)])
        np.testing.assert_array_equal(parts, whole)
    np.testing.assert_allclose(whole, (m - cal.offset) @ W.T, rtol=1e-13, atol=1e-12)


# -- issue 34, item 24: a soft iron that scales every reading, numbers written as text ------------------------


@pytest.mark.parametrize("field,value,message", [
    ("soft_iron", (2.0 * np.eye(3)).tolist(), "determinant 8"),  # every reading doubled, applied silently before
    ("soft_iron", (0.5 * np.eye(3)).tolist(), "determinant 0.125"),
    ("offset", ["12", "-30", "5"], "not text"),  # as "field": "50" is refused
    ("soft_iron", [["1", 0, 0], [0, 1, 0], [0, 0, 1]], "not text"),
])
def test_finding_34_24_a_scaling_soft_iron_and_text_numbers_are_refused(field, value, message):
    with pytest.raises(CalibrationFieldError, match=message) as info:
        MagCalibration.from_dict(edited(**{field: value}))
    assert info.value.field == field
    rounded = edited(soft_iron=np.round(W, 2).tolist())  # a hand-rounded W (det 1.008) still loads
    assert MagCalibration.from_dict(rounded).model == 10
