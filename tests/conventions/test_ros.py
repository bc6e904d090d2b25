"""REP-103/REP-145 conversions checked against SciPy's Rotation and the REPs' words, written here directly."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import sensorframes as sf
from sensorframes.conventions import ros

# REP-103: world x east, y north, z up; body x forward, y left, z up. In the NED frame's axes (sensor x the
# axis pointing north when flat pointing north: forward; y right; z down) and its earth axes (N, E, D):
NED_TO_ENU = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]])  # (E, N, U) = (n_E, n_N, -n_D)
FRD_TO_FLU = np.diag([1, -1, -1])  # forward stays, right -> left, down -> up
# the android/win8 frames' axes (x east, y north, z up when flat pointing north): right, forward, up
RFU_TO_FLU = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
BODY = {"ned": FRD_TO_FLU, "android": RFU_TO_FLU, "win8": RFU_TO_FLU}
WORLD = {"ned": NED_TO_ENU, "android": np.eye(3), "win8": np.eye(3)}


@pytest.mark.parametrize("name", ["ned", "android", "win8"])
def test_ros_quaternion_is_world_enu_from_body_flu(name):
    rng = np.random.default_rng(7)
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # the project's q acts as v_global = q v_sensor q* (NOTES: R = active(q).T): SciPy takes x, y, z, w
    sensor_to_earth = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    expected = WORLD[name] @ sensor_to_earth @ BODY[name].T
    got = Rotation.from_quat(ros.ros_quaternion(name, q)).as_matrix()
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_pointing_north_flat_is_ros_yaw_90():
    R = sf.FRAMES["ned"].matrix(np.array([0.0]), np.array([0.0]), np.array([0.0]))  # flat, pointing north
    qr = ros.ros_quaternion("ned", sf.quaternion_from_matrix(R))
    yaw, pitch, roll = Rotation.from_quat(qr[0]).as_euler("ZYX", degrees=True)
    assert (yaw, pitch, roll) == pytest.approx((90.0, 0.0, 0.0), abs=1e-9)


@pytest.mark.parametrize("name", ["ned", "android", "win8"])
def test_specific_force_reads_plus_g_up_at_rest(name):
    flat = sf.FRAMES[name].accelerometer_flat  # the frame's still reading at the identity, g
    f = ros.to_body(name, ros.specific_force(name, flat))
    np.testing.assert_allclose(f, [0.0, 0.0, 9.80665], atol=1e-12)


def test_vectors_and_earth_names():
    np.testing.assert_allclose(ros.to_body("ned", [1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    np.testing.assert_allclose(ros.to_body("android", [1.0, 2.0, 3.0]), [2.0, -1.0, 3.0])
    assert [ros.earth_frame_name(n) for n in ("ned", "android", "win8")] == ["ned", "enu", "enu"]
