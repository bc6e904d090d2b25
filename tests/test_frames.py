"""The frames table: names, axes and accelerometer conventions of sections 1.2 and 2.1, 3.1, 4.1."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import sensorframes as sf


def test_lookup_by_name():
    assert sf.frame("NED") is sf.NED and sf.frame("Android") is sf.ANDROID and sf.frame("win8") is sf.WIN8
    assert sf.frame(sf.WIN8) is sf.WIN8
    with pytest.raises(ValueError, match="unknown frame 'enu'"):
        sf.frame("enu")


def test_axes_when_flat_pointing_north():
    """NED: x=N, y=E, z=Down; Android and Windows 8: x=E, y=N, z=Up."""
    np.testing.assert_array_equal(sf.NED.earth, np.eye(3))
    np.testing.assert_array_equal(sf.ANDROID.earth, [[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    np.testing.assert_array_equal(sf.WIN8.earth, sf.ANDROID.earth)


def test_accelerometer_reading_when_flat():
    """Section 1.2 table: G[Z] = +1 g (NED), +1 g (Android), -1 g (Windows 8)."""
    np.testing.assert_array_equal(sf.NED.accelerometer_flat, [0, 0, 1])
    np.testing.assert_array_equal(sf.ANDROID.accelerometer_flat, [0, 0, 1])
    np.testing.assert_array_equal(sf.WIN8.accelerometer_flat, [0, 0, -1])
    # PX4/ROS-style NED is acceleration-positive: flat reads z = -1 g
    np.testing.assert_array_equal(sf.NED.with_accelerometer("acceleration").accelerometer_flat, [0, 0, -1])
    assert sf.NED.with_accelerometer("acceleration").angles is not None
    with pytest.raises(ValueError):
        sf.NED.with_accelerometer("up")


def test_earth_axes_validation():
    np.testing.assert_array_equal(sf.earth_axes("nwu"), [[1, 0, 0], [0, -1, 0], [0, 0, -1]])
    for bad in ("NNU", "NE", "NEX", "UDE"):
        with pytest.raises(ValueError):
            sf.earth_axes(bad)


def test_a_fourth_system_is_one_row():
    """A NED variant that restricts roll instead of pitch works through the same code."""
    ned_roll_restricted = dataclasses.replace(sf.NED, name="ned-r", restricted="roll")
    rng = np.random.default_rng(0)
    R = sf.matrix_from_quaternion(rng.normal(size=(1000, 4)))
    a = ned_roll_restricted.angles(R)
    assert (np.abs(a.roll) <= 90).all()
    assert np.abs(ned_roll_restricted.matrix(*a[:3]) - R).max() < 1e-12


# -- derived properties, labels, a user's row ----------------------------------------------------
@pytest.mark.parametrize(
    ("frame", "outer_axis", "middle_axis", "parity", "middle", "restricts_outer", "sign", "title", "section"),
    [
        (sf.NED, 0, 1, 1, "pitch", False, 1.0, "Aerospace (NED)", 2),
        (sf.ANDROID, 0, 1, 1, "roll", False, -1.0, "Android (ENU)", 3),
        (sf.WIN8, 1, 0, -1, "pitch", True, 1.0, "Windows 8 (ENU)", 4),
    ],
    ids=["ned", "android", "win8"],
)
def test_public_derived_properties_follow_the_notes_table(
    frame, outer_axis, middle_axis, parity, middle, restricts_outer, sign, title, section
):
    assert (frame.outer_axis, frame.middle_axis, frame.parity) == (outer_axis, middle_axis, parity)
    assert (frame.middle, frame.restricts_outer, frame.accelerometer_sign) == (middle, restricts_outer, sign)
    assert (frame.title, frame.section) == (title, section)
    # a still device flat: accelerometer_sign * down, with down = +z (NED) or -z (ENU)
    np.testing.assert_array_equal(frame.accelerometer_flat, sign * frame.earth[:, 2])


def test_a_user_row_with_defaults():
    nwu = sf.Frame("nwu", axes="NWU", accelerometer="acceleration")
    full = sf.Frame("nwu", axes="NWU", accelerometer="acceleration", rotation=+1, sequence="xy", outer="roll",
                    restricted="pitch", compass=+1)
    assert nwu == full and nwu.title == "nwu (NWU)" and nwu.section is None
    assert dataclasses.replace(sf.NED, title="x") == sf.NED  # labels do not take part in equality
    # the NWU frame reads x-io's (acceleration-positive) still reading as the NED frame reads its own
    R = sf.NED.matrix(10.0, 20.0, 30.0)
    R_nwu = sf.convert_matrix(R, sf.NED, nwu)
    np.testing.assert_allclose(nwu.gravity_reading(R_nwu),
                               sf.convert_vector(sf.NED.gravity_reading(R), sf.NED, nwu, "accelerometer"), atol=1e-15)
    for bad in ({"rotation": 2}, {"compass": 0}, {"outer": "yaw"}, {"restricted": "yaw"}):
        with pytest.raises(ValueError):
            sf.Frame("bad", axes="NED", **bad)


def test_the_facade_has_explicit_keyword_only_options_each_documented():
    """Issue 17 item 7: no ``**options`` on Frame's methods; every option keyword-only and in the docstring."""
    import inspect
    methods = {n: m for n, m in vars(sf.Frame).items() if callable(m) and not n.startswith("_")}
    assert {"matrix", "quaternion", "angles", "angles_from_quaternion", "alternate", "ecompass", "tilt_matrix",
            "mag_compass", "gravity_reading", "fuse", "with_accelerometer"} <= set(methods)
    assert "tilt" not in methods  # a matrix, not the angle Angles.tilt: renamed without a shim
    readings = {"roll", "pitch", "yaw", "R", "q", "angles", "accel", "mag", "gyro", "sign"}
    for name, method in methods.items():
        params = list(inspect.signature(method).parameters.values())[1:]
        doc = method.__doc__.split("Parameters\n", 1)[-1].split("Returns\n", 1)[0]
        for p in params:
            assert p.kind is not inspect.Parameter.VAR_KEYWORD, f"{name}(**{p.name})"
            assert p.name in doc, f"{name}: {p.name} is not documented"
            if p.name not in readings:
                assert p.kind is inspect.Parameter.KEYWORD_ONLY, f"{name}: {p.name} is not keyword-only"
    with pytest.raises(TypeError):
        sf.NED.ecompass([0, 0, 1.0], [20, 0, 40.0], 9.81)  # g only by name
    R, _ = sf.NED.ecompass([0, 0, 9.81], [20, 0, 40.0], g=9.81, free_fall=0.5, min_horizontal=0.01)
    np.testing.assert_allclose(R, sf.NED.ecompass([0, 0, 1.0], [20, 0, 40.0])[0], atol=1e-15)
    with pytest.raises(ValueError, match="free_fall must be a finite number in \\[0, 1\\)"):
        sf.NED.tilt_matrix([0, 0, 1.0], free_fall=1.5)
