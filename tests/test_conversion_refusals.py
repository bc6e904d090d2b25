"""What ``convert_vector`` / ``convert_matrix`` / ``convert_quaternion`` refuse, and that each refusal names
the parameter that settles it (README: "an accelerometer in named axes needs its sign, there is no guess";
a left-handed set "is refused with the right-handed sets one change away").

Expected texts are the contract's own words; the right-handed neighbours of a left-handed set are worked
out here by hand and checked with cross products.
"""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf

UNIT = {"N": (1, 0, 0), "S": (-1, 0, 0), "E": (0, 1, 0), "W": (0, -1, 0), "D": (0, 0, 1), "U": (0, 0, -1)}


def right_handed(letters: str) -> bool:
    x, y, z = (np.array(UNIT[c], float) for c in letters)
    return bool(np.allclose(np.cross(x, y), z))


def test_an_accelerometer_in_letters_needs_its_sign_named_by_its_parameter():
    with pytest.raises(ValueError) as refused:
        sf.convert_vector([0.0, 0.0, 1.0], "ned", sf.NED, "accelerometer")
    text = str(refused.value)
    assert text.startswith("src_sign is required for accelerometer readings in axes given by letters (src='ned' "
                           "is read as the axis letters NED, which carry no accelerometer sign)")
    assert "src_sign='gravity' or src_sign='acceleration'" in text
    assert ", or the frame itself, sf.NED or sf.frame('ned'), which brings its own sign" in text
    assert text.endswith("; there is no default")
    with pytest.raises(ValueError) as refused:
        sf.convert_vector([0.0, 0.0, 1.0], sf.NED, "nwu", "accelerometer")
    text = str(refused.value)
    assert text.startswith("dst_sign is required") and "(dst='nwu' is read as the axis letters NWU" in text
    assert "dst_sign='gravity' or dst_sign='acceleration'; there is no default" in text
    assert "the frame itself" not in text  # NWU is no frame of the note


@pytest.mark.parametrize("label", ["src_sign", "dst_sign"])
def test_a_sign_is_one_of_two_words(label):
    kwargs = {"src_sign": "acceleration", "dst_sign": "acceleration", label: "up"}
    with pytest.raises(ValueError, match=f"^{label} must be 'gravity' or 'acceleration', got 'up'$"):
        sf.convert_vector([0.0, 0.0, 1.0], "NWU", "NED", "accelerometer", **kwargs)


def test_the_sign_is_applied_where_the_conventions_differ():
    # NWU acceleration-positive at rest reads +1 g up (z = U); NED gravity-positive reads +1 g down (z = D)
    got = sf.convert_vector([0.0, 0.0, 1.0], "NWU", "NED", "accelerometer", src_sign="acceleration",
                            dst_sign="gravity")
    np.testing.assert_array_equal(got, [0.0, 0.0, 1.0])
    got = sf.convert_vector([0.0, 0.0, 1.0], "NWU", "NED", "accelerometer", src_sign="acceleration",
                            dst_sign="acceleration")
    np.testing.assert_array_equal(got, [0.0, 0.0, -1.0])


def test_a_left_handed_set_is_refused_with_its_right_handed_neighbours():
    # ESU: reverse each axis (WSU, ENU, ESD), then swap each pair (SEU, USE, EUS)
    neighbours = ["WSU", "ENU", "ESD", "SEU", "USE", "EUS"]
    assert not right_handed("ESU") and all(right_handed(n) for n in neighbours)
    for spelling in ("ESU", "esu"):
        with pytest.raises(ValueError) as refused:
            sf.convert_vector([1.0, 0.0, 0.0], spelling, sf.NED, "magnetometer")
        assert str(refused.value) == (
            f"src: axes {spelling!r} are left-handed (x cross y = -z), so no rotation relates them to a frame; "
            f"right-handed sets: {', '.join(neighbours)} (one axis reversed, or two axes swapped)")


@pytest.mark.parametrize("axes", ["NEX", "nex", "N1U"])
def test_axes_are_three_direction_letters(axes):
    with pytest.raises(ValueError, match=f"^dst: axes must be three letters from N, S, E, W, U, D, got '{axes}'$"):
        sf.convert_vector([1.0, 0.0, 0.0], sf.NED, axes, "magnetometer")


@pytest.mark.parametrize("call", [
    lambda s, d: sf.convert_vector([1.0, 0.0, 0.0], s, d, "magnetometer"),
    lambda s, d: sf.convert_matrix(np.eye(3), s, d),
    lambda s, d: sf.convert_quaternion([1.0, 0.0, 0.0, 0.0], s, d),
    lambda s, d: sf.conversion.conversion_matrix(s, d),
], ids=["vector", "matrix", "quaternion", "conversion_matrix"])
def test_a_system_that_is_no_frame_or_axis_name_is_named_by_its_parameter(call):
    with pytest.raises(TypeError, match="^src must be a Frame or an axis name such as 'NED', got int$"):
        call(5, "NED")
    with pytest.raises(TypeError, match="^dst must be a Frame or an axis name such as 'NED', got float$"):
        call("NED", 5.0)


def test_shapes_and_kinds_are_named():
    with pytest.raises(ValueError, match=r"^v must have shape \(\.\.\., 3\), got shape \(2,\)$"):
        sf.convert_vector([0.0, 1.0], "NED", "NWU", "magnetometer")
    with pytest.raises(ValueError, match=r"^R must have shape \(\.\.\., 3, 3\), got shape \(2, 2\)$"):
        sf.convert_matrix(np.eye(2), "NED", "NWU")
    with pytest.raises(ValueError, match="^kind must be one of accelerometer, magnetometer, gyroscope, got 'compass'$"):
        sf.convert_vector([0.0, 0.0, 1.0], "NED", "NWU", "compass")
