"""``calibrate``'s refusals in a few words (issue 28.9): each reason once, the advice once, a smaller model
advised only where there is one, the interface's own name for the units; the bundled sample by default.

Expected values: readings written here on a plane (a ring of directions: no model is determined), and
the bundled sample, which turns about one axis only (README: calibrate refuses it).
"""

from __future__ import annotations

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf

ADVICE = "record the magnetometer while turning the sensor slowly"


def ring(n: int = 600) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return 40.0 * np.column_stack([np.cos(a), np.sin(a), 0.01 * np.sin(7 * a)]) + [5.0, -3.0, 2.0]


def test_calibrate_runs_on_the_bundled_sample_by_default_and_says_why_in_one_short_line(tmp_path, capsys):
    code, _, err = run_cli(["calibrate", "-o", tmp_path / "cal.json"], capsys)
    assert code == 1 and not (tmp_path / "cal.json").exists()
    assert "models 10, 7 and 4 not determined: too little of the sphere of directions was covered" in err
    assert err.count("too little of the sphere") == 1 and "smaller model" not in err
    assert err.count("figure-eights") == 1 and len(err) < 600


def test_calibrate_takes_the_accelerometer_sign(tmp_path, capsys):
    code, _, err = run_cli(["calibrate", "--accel-sign", "acceleration", "-o", tmp_path / "cal.json"], capsys)
    assert code == 1 and "usage:" not in err and "not determined" in err


@pytest.mark.parametrize("model, smaller", [(10, "use a smaller model (4 or 7) or "),
                                            (7, "use a smaller model (4) or "), (4, None)])
def test_a_smaller_model_is_advised_only_where_there_is_one(model, smaller):
    with pytest.raises(ValueError) as refused:
        sf.calibrate_magnetometer(ring(), model)
    text = str(refused.value)
    assert f"the {model}-parameter calibration" in text and ADVICE in text
    if smaller is None:
        assert "smaller model" not in text
    else:
        assert smaller + ADVICE in text


def test_auto_states_each_reason_and_the_advice_once():
    with pytest.raises(sf.CalibrationRefused) as refused:
        sf.calibrate_magnetometer(ring(), "auto")
    text = str(refused.value)
    assert text.count(ADVICE) == 1 and "smaller model" not in text
    assert [r.model for r in refused.value.refusals] == [10, 7, 4]


def test_wrong_units_name_the_interfaces_own_parameter(tmp_path, capsys):
    sphere = np.random.default_rng(2).normal(size=(2000, 3))
    sphere = 45.0 * sphere / np.linalg.norm(sphere, axis=1, keepdims=True)
    with pytest.raises(ValueError, match=r"the units are not uT \(give units=\)"):
        sf.calibrate_magnetometer(sphere * 1000.0, 4)  # nT read as uT: 45,000 "uT"
