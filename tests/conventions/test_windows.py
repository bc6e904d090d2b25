"""Windows OrientationSensor and Inclinometer conventions (sensor->world, Microsoft ranges)."""

import numpy as np
import pytest

import sensorframes as sf
from sensorframes import windows


def _global_to_sensor(x, y):
    """WIN8 matrix from the (East, North, Up) directions of the sensor x and y axes (rows of R)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return np.stack([x, y, np.cross(x, y)])


def test_flat_pointing_north():
    q, M = windows.orientation_sensor(np.eye(3))
    np.testing.assert_allclose(q, [1, 0, 0, 0])
    np.testing.assert_allclose(M, np.eye(3))
    assert windows.inclinometer(np.eye(3)) == pytest.approx((0.0, 0.0, 0.0))


def test_flat_pointing_east():
    R = _global_to_sensor([0, -1, 0], [1, 0, 0])  # x south, y (top) east
    q, M = windows.orientation_sensor(R)
    # sensor->world: column n of M is sensor axis n in world coordinates
    np.testing.assert_allclose(M[:, 1], [1, 0, 0], atol=1e-15)
    # the project's quaternion of Rz(270) is (cos 135, 0, 0, sin 135) ~ (0.707, 0, 0, -0.707); Windows': conjugate
    np.testing.assert_allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-15)
    pitch, roll, yaw = windows.inclinometer(R)
    assert (pitch, roll, yaw) == pytest.approx((0.0, 0.0, 270.0), abs=1e-12)  # compass 90 = 360 - yaw


def test_pitch_and_roll_signs_and_ranges():
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    top_up = _global_to_sensor([1, 0, 0], [0, c, s])
    assert windows.inclinometer(top_up) == pytest.approx((30.0, 0.0, 0.0), abs=1e-12)
    rng = np.random.default_rng(0)
    R = sf.matrix_from_quaternion(rng.normal(size=(500, 4)))
    pitch, roll, yaw = windows.inclinometer(R)
    assert ((pitch >= -180) & (pitch < 180)).all()
    assert ((roll >= -90) & (roll < 90)).all()
    assert ((yaw >= 0) & (yaw < 360)).all()
    np.testing.assert_allclose(sf.WIN8.matrix(roll, pitch, yaw), R, atol=1e-12)


def test_quaternion_is_the_conjugate_and_matches_the_matrix():
    """The note (end of section 4.6): Microsoft's quaternion and matrix are the conjugate and transpose."""
    rng = np.random.default_rng(1)
    R = sf.matrix_from_quaternion(rng.normal(size=(40, 4)))
    q, M = windows.orientation_sensor(R)
    np.testing.assert_allclose(M, np.swapaxes(R, -1, -2), atol=0)
    assert (q[:, 0] >= 0).all()
    q_project = sf.quaternion_from_matrix(R)
    np.testing.assert_allclose(q, q_project * [1, -1, -1, -1], atol=1e-15)
    # the note's quaternion->matrix rule, written out here, takes Windows' quaternion to Windows' matrix
    w, x, y, z = q.T
    rule = np.stack([
        [2 * w * w + 2 * x * x - 1, 2 * (x * y + w * z), 2 * (x * z - w * y)],
        [2 * (x * y - w * z), 2 * w * w + 2 * y * y - 1, 2 * (y * z + w * x)],
        [2 * (x * z + w * y), 2 * (y * z - w * x), 2 * w * w + 2 * z * z - 1],
    ]).transpose(2, 0, 1)
    np.testing.assert_allclose(rule, M, atol=1e-12)
    # q* v q maps sensor coordinates to world coordinates
    v = rng.normal(size=(40, 3))
    u = -q[:, 1:]  # conj(q) as the rotation q' v q'*
    rotated = v + 2 * q[:, :1] * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))
    np.testing.assert_allclose(rotated, np.einsum("nij,nj->ni", M, v), atol=1e-12)
    np.testing.assert_allclose(windows.from_orientation_sensor(q), R, atol=1e-12)
