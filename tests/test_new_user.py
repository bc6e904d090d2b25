"""What a new user trips on (issue 13), library side: left-handed axes, names that are not frames,
the tilt docstring, and Android's ``getAngleChange``.

Expected values are derived here: handedness from the cross product of the axes' earth directions,
``getAngleChange`` from rotations built out of known angles with matrices written out in the test.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import random_rotations

import sensorframes as sf

DIRECTION = {"N": (1, 0, 0), "S": (-1, 0, 0), "E": (0, 1, 0), "W": (0, -1, 0), "D": (0, 0, 1), "U": (0, 0, -1)}


def handedness(axes: str) -> float:
    """(x cross y) . z of the axes' (North, East, Down) directions: +1 right-handed, -1 left-handed."""
    x, y, z = (np.array(DIRECTION[c], dtype=float) for c in axes)
    return float(np.dot(np.cross(x, y), z))


def valid_axis_sets():
    """Every string naming one north/south, one east/west and one up/down letter, in any order."""
    for pair in itertools.product("NS", "EW", "DU"):
        for perm in itertools.permutations(pair):
            yield "".join(perm)


# -- (a) left-handed axes are refused everywhere -------------------------------------------------------


def test_left_handed_axes_are_refused_with_right_handed_alternatives():
    left = [a for a in valid_axis_sets() if handedness(a) < 0]
    right = [a for a in valid_axis_sets() if handedness(a) > 0]
    assert len(left) == len(right) == 24 and "ESU" in left and "NED" in right
    for axes in right:
        assert np.linalg.det(sf.earth_axes(axes)) == pytest.approx(1.0)
    for axes in left:
        with pytest.raises(ValueError, match="left-handed") as info:
            sf.earth_axes(axes)
        listed = str(info.value).split("right-handed sets: ")[1].split(" (")[0].split(", ")
        assert len(listed) == 6
        for alt in listed:  # each alternative is right-handed and one reversal or one swap away
            assert handedness(alt) > 0, (axes, alt)
            reversed_one = sum(a != b for a, b in zip(alt, axes)) == 1
            swapped_two = sorted(alt) == sorted(axes) and sum(a != b for a, b in zip(alt, axes)) == 2
            assert reversed_one or swapped_two, (axes, alt)


def test_esu_message_names_esd_and_enu():
    with pytest.raises(ValueError, match=r"'ESU' are left-handed.*WSU, ENU, ESD, SEU, USE, EUS"):
        sf.earth_axes("ESU")


@pytest.mark.parametrize("call", [
    lambda: sf.convert_vector([0.0, 0.0, 1.0], "ESU", sf.NED, "magnetometer"),
    lambda: sf.convert_vector([0.0, 0.0, 1.0], sf.NED, "esu", "gyroscope"),
    lambda: sf.convert_matrix(np.eye(3), "ESU", sf.NED),
    lambda: sf.convert_quaternion([1.0, 0.0, 0.0, 0.0], sf.ANDROID, "ESU"),
    lambda: sf.Frame("esu", axes="ESU"),
], ids=["convert_vector-src", "convert_vector-dst", "convert_matrix", "convert_quaternion", "Frame"])
def test_conversions_and_frames_refuse_left_handed_axes(call):
    with pytest.raises(ValueError, match="left-handed"):
        call()


# -- (d) names that are not what they look like ---------------------------------------------------------


def test_frame_name_read_as_axis_letters_says_what_to_pass():
    with pytest.raises(ValueError) as info:
        sf.convert_vector([0.0, 0.0, 1.0], sf.ANDROID, "ned", "accelerometer")
    msg = str(info.value)
    assert "dst_sign" in msg and "axis letters NED" in msg
    assert "sf.NED" in msg and "sf.frame('ned')" in msg and "'gravity'" in msg
    # and what it says works: the frame object brings its sign (Android flat +1 g z -> NED flat +1 g z)
    np.testing.assert_array_equal(sf.convert_vector([0.0, 0.0, 1.0], sf.ANDROID, sf.frame("ned"), "accelerometer"),
                                  [0.0, 0.0, 1.0])


def test_axis_letters_that_are_no_frame_name_say_to_give_a_sign():
    with pytest.raises(ValueError) as info:
        sf.convert_vector([0.0, 0.0, 1.0], "NWU", sf.NED, "accelerometer")
    msg = str(info.value)
    assert "src_sign='gravity' or src_sign='acceleration'" in msg and "sf.frame" not in msg


def test_frame_of_axis_letters_says_they_are_not_a_frame():
    with pytest.raises(ValueError) as info:
        sf.frame("enu")
    msg = str(info.value)
    assert "axis letters" in msg and "not a frame" in msg
    for name in sf.FRAMES:
        assert repr(name) in msg and f"sf.{name.upper()}" in msg
    assert "android and win8 use ENU axes" in msg
    with pytest.raises(ValueError, match="unknown frame 'nope'; the frames are 'ned'") as info:
        sf.frame("nope")
    assert "axis letters" not in str(info.value)


def test_tilt_docstrings_say_they_return_a_matrix():
    for doc in (sf.NED.tilt_matrix.__doc__, sf.ecompass.tilt_matrix.__doc__):
        first = doc.strip().splitlines()[0]
        assert "matrix" in first and "(..., 3, 3)" in first and "not an angle" in first
    # which is true: a 3x3 rotation, the angle is .angles(R).tilt
    R = sf.NED.tilt_matrix([0.0, np.sin(np.radians(20)), np.cos(np.radians(20))])
    assert R.shape == (3, 3) and sf.is_rotation(R)
    assert sf.NED.angles(R).tilt == pytest.approx(20.0)
    assert not hasattr(sf.NED, "tilt") and not hasattr(sf.ecompass, "tilt")  # renamed, no shim


# -- (e) Android SensorManager.getAngleChange ---------------------------------------------------------


def rz(t):
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rx(t):
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def ry(t):
    c, s = np.cos(t), np.sin(t)
    o, z = np.ones_like(t), np.zeros_like(t)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def device_to_world(azimuth, pitch, roll):
    """Android's device->world matrix of (azimuth, pitch, roll), derived for this test.

    getOrientation reads azimuth = atan2(R01, R11), pitch = asin(-R21), roll = atan2(-R20, R22).
    With active rotations, Rz(-azimuth) Rx(-pitch) Ry(roll) has row 2 = (-cos p sin r, -sin p,
    cos p cos r) and (R01, R11) = cos p (sin a, cos a): exactly those angles back (|pitch| < 90°).
    """
    return rz(-azimuth) @ rx(-pitch) @ ry(roll)


def test_get_angle_change_is_the_orientation_of_the_rotation_from_prev_to_current():
    rng = np.random.default_rng(13)
    n = 500
    a = rng.uniform(-np.pi, np.pi, n)
    p = rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n)
    r = rng.uniform(-np.pi, np.pi, n)
    prev = np.swapaxes(random_rotations(n, seed=4), -1, -2)  # any device->world matrices
    # Android: the change D = prevR^T R, so R = prevR D with D the rotation of known angles
    current = prev @ device_to_world(a, p, r)
    got = sf.android.get_angle_change(current, prev)
    np.testing.assert_allclose(got[0], a, atol=1e-12)
    np.testing.assert_allclose(got[1], p, atol=1e-9)
    np.testing.assert_allclose(got[2], r, atol=1e-12)


def test_get_angle_change_from_identity_and_to_itself():
    R = sf.android.from_frame(sf.ANDROID.matrix(10.0, -25.0, 70.0))
    for got, expect in zip(sf.android.get_angle_change(R, np.eye(3)), sf.android.get_orientation(R)):
        assert got == pytest.approx(expect, abs=1e-15)
    np.testing.assert_allclose(sf.android.get_angle_change(R, R), 0.0, atol=1e-15)


def test_get_angle_change_of_a_pure_heading_turn_is_minus_the_turn_about_up():
    # device flat, pointing north, turns 30 degrees clockwise seen from above (towards east): the
    # device->world matrix is a rotation of -30 degrees about the world up axis; azimuth change +30
    prev = np.eye(3)
    current = rz(np.array(-np.radians(30.0)))
    az, pitch, roll = sf.android.get_angle_change(current, prev)
    assert (az, pitch, roll) == (pytest.approx(np.radians(30.0)), pytest.approx(0.0), pytest.approx(0.0))


def test_get_angle_change_broadcasts_keeps_float32_and_propagates_nan():
    prev = np.swapaxes(random_rotations(1, seed=1), -1, -2)[0]
    many = np.swapaxes(random_rotations(6, seed=2), -1, -2).reshape(2, 3, 3, 3)
    out = sf.android.get_angle_change(many, prev)
    assert all(o.shape == (2, 3) for o in out)
    ref = sf.android.get_angle_change(many[1, 2], prev)
    np.testing.assert_allclose([o[1, 2] for o in out], ref, atol=0)
    out32 = sf.android.get_angle_change(many.astype(np.float32), prev.astype(np.float32))
    assert all(o.dtype == np.float32 for o in out32)
    bad = many.copy()
    bad[0, 0, 1, 1] = np.nan
    assert np.isnan(sf.android.get_angle_change(bad, prev)[0][0, 0])
    with pytest.raises(ValueError, match="prevR must have shape"):
        sf.android.get_angle_change(many, np.eye(4))
    with pytest.raises(ValueError, match="do not broadcast"):
        sf.android.get_angle_change(many, np.stack([np.eye(3)] * 4))
