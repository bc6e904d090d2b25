"""The angle rules of _angles.py: the array, in-place and scalar forms agree, and the rules are the note's."""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf
from sensorframes import _angles


def test_wrap_forms_agree():
    rng = np.random.default_rng(0)
    v = np.concatenate([rng.uniform(-360, 360, 1000), [-360.0, -180.0, -0.0, 0.0, 180.0, 359.99999999999994, -1e-300]])
    w360 = _angles.wrap360(v)
    assert ((w360 >= 0) & (w360 < 360)).all()
    np.testing.assert_allclose(np.mod(w360 - v, 360.0) % 360.0, 0.0, atol=1e-9)
    inplace = v.copy()
    _angles.wrap360_in_place(inplace, np.empty(v.shape, bool), np.empty_like(v))
    np.testing.assert_array_equal(inplace, [_angles.wrap360_one(float(x)) for x in v])
    np.testing.assert_allclose(inplace, w360, atol=1e-12)
    assert np.signbit(inplace).sum() == 0  # no -0.0
    half = np.clip(v, -180.0, 180.0)
    inplace = half.copy()
    _angles.wrap180_in_place(inplace, np.empty(v.shape, bool))
    np.testing.assert_array_equal(inplace, [_angles.wrap180_one(float(x)) for x in half])
    np.testing.assert_allclose(inplace, _angles.wrap180(half), atol=1e-12)  # the mod form rounds


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=["ned", "android", "win8"])
def test_other_solution_is_the_same_orientation(frame):
    rng = np.random.default_rng(1)
    outer, middle, yaw = rng.uniform(90, 180, 50), rng.uniform(-180, 180, 50), rng.uniform(0, 360, 50)

    def matrix(o, m, y):
        return frame.matrix(*((o, m) if frame.outer == "roll" else (m, o)), y)

    for solution in (_angles.other_solution(outer, middle, yaw), _angles.other_solution_below_90(outer, middle, yaw)):
        np.testing.assert_allclose(matrix(*solution), matrix(outer, middle, yaw), atol=1e-12)
    o, m, y = _angles.other_solution_below_90(outer, middle, yaw)
    assert ((o >= -90) & (o < 0)).all() and ((m >= -180) & (m < 180)).all() and ((y >= 0) & (y < 360)).all()
    scalar = _angles.other_solution_below_90(float(outer[0]), float(middle[0]), float(yaw[0]))
    assert scalar == (o[0], m[0], y[0])


def test_compass_rule():
    yaw = np.array([0.0, 30.0, 180.0, 359.5])
    np.testing.assert_array_equal(_angles.compass(sf.NED, yaw), yaw)
    np.testing.assert_array_equal(_angles.compass(sf.WIN8, yaw), [0.0, 330.0, 180.0, 0.5])  # Eq 4.6.8
    assert _angles.compass(sf.WIN8, 30.0) == 330.0 and _angles.compass(sf.WIN8, 0.0) == 0.0
    np.testing.assert_array_equal(_angles.compass(sf.WIN8, np.array([400.0]), continuous=True), [-400.0])
