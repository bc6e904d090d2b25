"""Android SensorManager conventions: expectations derived by hand from Android's documentation.

Poses are written as device->world matrices whose columns are the device axes in (East, North,
Up) coordinates, so each expected value follows from the pose, not from the code under test.
"""

import numpy as np
import pytest

import sensorframes as sf
from sensorframes import android

G = 9.81
FIELD_ENU = np.array([0.0, 20.0, -40.0])  # north and down, µT


def _pose(x, y):
    """Device->world matrix from the world directions of the device x and y axes."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    return np.stack([x, y, np.cross(x, y)], axis=-1)


def _readings(R_dw):
    """Still accelerometer (acceleration-positive: up reads +g) and magnetometer in device axes."""
    return R_dw.T @ np.array([0.0, 0.0, G]), R_dw.T @ FIELD_ENU


def test_flat_pointing_north_is_identity_with_android_inclination_sign():
    R, inc = android.get_rotation_matrix([0.0, 0.0, G], FIELD_ENU)
    np.testing.assert_allclose(R, np.eye(3), atol=1e-15)
    az, pitch, roll = android.get_orientation(R)
    assert (az, pitch, roll) == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)
    # field 63.4 degrees below the horizon: Android reports it negative
    assert android.get_inclination(inc) == pytest.approx(-np.arctan2(40.0, 20.0))


@pytest.mark.parametrize(
    ("x", "y", "azimuth_deg", "pitch_deg", "roll_deg"),
    [
        ([0, -1, 0], [1, 0, 0], 90.0, 0.0, 0.0),  # flat, top pointing east
        ([-1, 0, 0], [0, -1, 0], 180.0, 0.0, 0.0),  # flat, top pointing south
        ([1, 0, 0], [0, np.cos(np.radians(30)), np.sin(np.radians(30))], 0.0, -30.0, 0.0),  # top raised 30
        ([np.cos(np.radians(20)), 0, -np.sin(np.radians(20))], [0, 1, 0], 0.0, 0.0, 20.0),  # right edge down 20
    ],
)
def test_get_rotation_matrix_and_orientation_of_known_poses(x, y, azimuth_deg, pitch_deg, roll_deg):
    R_dw = _pose(x, y)
    accel, mag = _readings(R_dw)
    R, inc = android.get_rotation_matrix(accel, mag)
    np.testing.assert_allclose(R, R_dw, atol=1e-14)
    got = np.degrees(android.get_orientation(R))
    np.testing.assert_allclose(((got - [azimuth_deg, pitch_deg, roll_deg] + 180) % 360) - 180, 0.0, atol=1e-12)
    assert android.get_inclination(inc) == pytest.approx(-np.arctan2(40.0, 20.0))


def test_get_orientation_reconstructs_the_matrix():
    """Android: azimuth about -z, pitch about x, roll about y: R = Rz(-azimuth) Rx(-pitch) Ry(roll)."""

    def rx(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    rng = np.random.default_rng(0)
    for _ in range(50):
        R = rz(rng.uniform(-3, 3)) @ rx(rng.uniform(-1.5, 1.5)) @ ry(rng.uniform(-3, 3))
        az, pitch, roll = android.get_orientation(R)
        np.testing.assert_allclose(rz(-az) @ rx(-pitch) @ ry(roll), R, atol=1e-12)


def test_false_cases_are_nan_and_vectorised():
    gravity = np.array([[0, 0, G], [0, 0, 0.5], [0, 0, G], [0, 0, G], [np.nan, 0, G]])
    field = np.array([FIELD_ENU, FIELD_ENU, [0, 0, -40.0], [0, 1e-3, -40.0], FIELD_ENU])
    R, inc = android.get_rotation_matrix(gravity, field)
    assert np.isfinite(R[0]).all() and np.isfinite(inc[0]).all()
    assert np.isnan(R[1:]).all() and np.isnan(inc[1:]).all()
    # just above both thresholds: |a| = 0.99 m/s² is not free fall for Android
    R, _ = android.get_rotation_matrix([0, 0, 0.99], FIELD_ENU)
    assert np.isfinite(R).all()
    R, _ = android.get_rotation_matrix(np.zeros((4, 1, 3)) + [0, 0, G], np.zeros((5, 3)) + FIELD_ENU)
    assert R.shape == (4, 5, 3, 3)
    R, inc = android.get_rotation_matrix(np.float32([0, 0, G]), np.float32(FIELD_ENU))
    assert R.dtype == np.float32


def test_android_matrix_is_the_transpose_of_the_android_frame():
    rng = np.random.default_rng(1)
    R_frame = sf.ANDROID.matrix(*rng.uniform([-90, -180, 0], [90, 180, 360], (30, 3)).T)
    # the frame's own eCompass and Android's getRotationMatrix see the same readings
    accel = sf.ANDROID.gravity_reading(R_frame, g=G)
    mag = np.einsum("...ij,j->...i", R_frame, FIELD_ENU)
    R_dw, _ = android.get_rotation_matrix(accel, mag)
    np.testing.assert_allclose(android.to_frame(R_dw), R_frame, atol=1e-12)
    np.testing.assert_allclose(android.from_frame(R_frame), R_dw, atol=1e-12)
    # flat (pure yaw): getOrientation's azimuth is the legacy azimuth
    flat = sf.ANDROID.matrix(0.0, 0.0, np.arange(0.0, 360.0, 15.0))
    az, _, _ = android.get_orientation(android.from_frame(flat))
    legacy_az, _, _ = android.legacy_orientation(flat)
    np.testing.assert_allclose(np.degrees(az) % 360, legacy_az, atol=1e-12)


def test_legacy_orientation_type_orientation_convention():
    """Section 3.5: azimuth 0..360 (90 = east), pitch positive when z moves toward y, roll -90..90."""
    east = _pose([0, -1, 0], [1, 0, 0])
    az, pitch, roll = android.legacy_orientation(android.to_frame(east))
    assert (az, pitch, roll) == pytest.approx((90.0, 0.0, 0.0), abs=1e-12)
    # top tipped down 30 degrees (pointing north): the z axis moves toward the old y axis: pitch +30
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    down = _pose([1, 0, 0], [0, c, -s])
    az, pitch, roll = android.legacy_orientation(android.to_frame(down))
    assert (az, pitch, roll) == pytest.approx((0.0, 30.0, 0.0), abs=1e-12)
    # right edge raised 20 degrees: the x axis moves toward the old z axis: roll +20
    c, s = np.cos(np.radians(20)), np.sin(np.radians(20))
    up = _pose([c, 0, s], [0, 1, 0])
    az, pitch, roll = android.legacy_orientation(android.to_frame(up))
    assert (az, pitch, roll) == pytest.approx((0.0, 0.0, 20.0), abs=1e-12)
    # and getOrientation's roll has the opposite sign (rotation about y by the right-hand rule)
    assert np.degrees(android.get_orientation(up)[2]) == pytest.approx(-20.0)


def test_rotation_vector():
    # device turned 90 degrees anticlockwise seen from above (top pointing west)
    rv = np.array([0.0, 0.0, np.sin(np.pi / 4)])
    q = android.quaternion_from_vector(rv)
    np.testing.assert_allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-15)
    R = android.rotation_matrix_from_vector(rv)
    np.testing.assert_allclose(R, _pose([0, 1, 0], [-1, 0, 0]), atol=1e-15)
    assert np.degrees(android.get_orientation(R)[0]) == pytest.approx(-90.0)
    # 4- and 5-element events use the given w; 3-element ones clamp w at 0
    np.testing.assert_allclose(android.rotation_matrix_from_vector(np.append(rv, [np.cos(np.pi / 4), 0.1])), R,
                               atol=1e-15)
    assert android.quaternion_from_vector([1.0, 0.5, 0.0])[0] == 0.0
    # identity with the core: Android's matrix is the transpose of the quaternion's frame matrix
    rng = np.random.default_rng(2)
    qs = sf.quat_normalize(rng.normal(size=(40, 4)))
    np.testing.assert_allclose(android.rotation_matrix_from_vector(qs[:, [1, 2, 3, 0]]),
                               android.from_frame(sf.matrix_from_quaternion(qs)), atol=1e-14)
    with pytest.raises(ValueError, match="rv"):
        android.quaternion_from_vector(np.ones(2))


def test_remap_coordinate_system_documented_examples():
    # Surface.ROTATION_90, phone flat with its x axis (the display's up) pointing north
    R_dw = _pose([0, 1, 0], [-1, 0, 0])
    az, _, _ = android.get_orientation(R_dw)
    assert np.degrees(az) == pytest.approx(-90.0)
    out = android.remap_coordinate_system(R_dw, "y", "-x")
    az, pitch, roll = android.get_orientation(out)
    assert (az, pitch, roll) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # camera (looking along -z) of an upright phone pointing east: remap (x, z) gives azimuth 90, pitch 0
    upright_east = _pose([0, -1, 0], [0, 0, 1])  # x south, y up, so -z = east
    out = android.remap_coordinate_system(upright_east, "x", "z")
    az, pitch, roll = android.get_orientation(out)
    assert np.degrees(az) == pytest.approx(90.0) and pitch == pytest.approx(0.0, abs=1e-12)
    # always a rotation; identity remap; vectorised
    rng = np.random.default_rng(3)
    Rs = android.from_frame(sf.matrix_from_quaternion(rng.normal(size=(6, 4))))
    for x, y in [("x", "y"), ("-y", "z"), ("-z", "-x"), ("z", "x")]:
        out = android.remap_coordinate_system(Rs, x, y)
        np.testing.assert_allclose(np.linalg.det(out), 1.0, atol=1e-12)
    np.testing.assert_allclose(android.remap_coordinate_system(Rs, "x", "y"), Rs, atol=0)
    for bad in [("x", "x"), ("x", "-x"), ("-z", "z"), ("w", "y"), ("x", "Y")]:
        with pytest.raises(ValueError):
            android.remap_coordinate_system(np.eye(3), *bad)
