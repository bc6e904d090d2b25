"""Conversions between coordinate systems: matrices, quaternions and sensor readings."""

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.conversion import conversion_matrix

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8]


def test_issue_example_ned_to_android_and_win8():
    R = sf.NED.matrix(0.0, 10.0, 30.0)
    a = sf.ANDROID.angles(sf.convert_matrix(R, sf.NED, sf.ANDROID))
    assert (a.roll, a.pitch, a.yaw) == pytest.approx((0.0, -10.0, 30.0), abs=1e-12)
    w = sf.WIN8.angles(sf.convert_matrix(R, sf.NED, sf.WIN8))
    assert (w.roll, w.pitch, w.yaw, w.compass) == pytest.approx((0.0, 10.0, 330.0, 30.0), abs=1e-12)
    q = sf.convert_quaternion(sf.NED.quaternion(0.0, 10.0, 30.0), sf.NED, sf.WIN8)
    w = sf.WIN8.angles_from_quaternion(q)
    assert (w.roll, w.pitch, w.yaw) == pytest.approx((0.0, 10.0, 330.0), abs=1e-12)
    assert q[0] >= 0
    # and back
    back = sf.convert_matrix(sf.convert_matrix(R, sf.NED, sf.ANDROID), "ENU", "NED")
    np.testing.assert_allclose(back, R, atol=1e-15)


def test_conversion_matrix_is_the_notes_permutation():
    P = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], float)  # NOTES: R_enu = P R_ned P^T
    np.testing.assert_array_equal(conversion_matrix(sf.NED, sf.ANDROID), P)
    np.testing.assert_array_equal(conversion_matrix("NED", "ENU"), P)
    # NWU -> NED: x stays, y and z flip
    np.testing.assert_array_equal(conversion_matrix("NWU", "NED"), np.diag([1.0, -1.0, -1.0]))
    assert conversion_matrix("android", "win8").tolist() == np.eye(3).tolist()


def test_convert_matrix_same_physics_in_every_frame():
    """A pose built by hand in NED (rows = sensor axes in N, E, D) read in ENU terms by hand."""
    # NED device: nose (x) pointing east and up 30 degrees, wings level
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    x = [0, c, -s]  # east and up
    y = [-1, 0, 0]  # right wing south
    z = np.cross(x, y)
    R_ned = np.array([x, y, z])
    np.testing.assert_allclose(sf.NED.matrix(0, 30, 90), R_ned, atol=1e-15)
    R_enu = sf.convert_matrix(R_ned, sf.NED, sf.ANDROID)
    # ENU sensor axes: x_enu = y_ned (wing), y_enu = x_ned (nose), z_enu = -z_ned; global (E, N, U)
    def enu(v):
        return [v[1], v[0], -v[2]]

    expected = np.array([enu(y), enu(x), enu(-z)])
    np.testing.assert_allclose(R_enu, expected, atol=1e-15)
    a = sf.ANDROID.angles(R_enu)
    assert a.compass == pytest.approx(90.0) and a.pitch == pytest.approx(-30.0)


@pytest.mark.parametrize("src", FRAMES, ids=lambda f: f.name)
@pytest.mark.parametrize("dst", FRAMES, ids=lambda f: f.name)
def test_readings_follow_the_matrix(src, dst):
    """Converted accelerometer/magnetometer readings are the readings of the converted matrix."""
    rng = np.random.default_rng(7)
    R = src.matrix(*rng.uniform([-180, -90, 0], [180, 90, 360], (20, 3)).T)
    R_dst = sf.convert_matrix(R, src, dst)
    accel = sf.convert_vector(src.gravity_reading(R), src, dst, "accelerometer")
    np.testing.assert_allclose(accel, dst.gravity_reading(R_dst), atol=1e-14)
    B_src = src.earth @ np.array([20.0, -3.0, 40.0])
    B_dst = dst.earth @ np.array([20.0, -3.0, 40.0])
    mag = sf.convert_vector(np.einsum("...ij,j->...i", R, B_src), src, dst, "magnetometer")
    np.testing.assert_allclose(mag, np.einsum("...ij,j->...i", R_dst, B_dst), atol=1e-12)
    q = sf.convert_quaternion(sf.quaternion_from_matrix(R), src, dst)
    np.testing.assert_allclose(sf.matrix_from_quaternion(q), R_dst, atol=1e-14)


def test_xio_readme_formula_nwu_acceleration_positive_to_ned():
    a = np.array([0.1, -0.2, 0.97])
    m = np.array([15.3, 0.4, -41.0])
    np.testing.assert_allclose(
        sf.convert_vector(a, "NWU", sf.NED, "accelerometer", src_sign="acceleration"), [-0.1, -0.2, 0.97]
    )
    np.testing.assert_allclose(sf.convert_vector(m, "NWU", sf.NED, "magnetometer"), [15.3, -0.4, 41.0])
    # to acceleration-positive NED (PX4/ROS style) only the axes change
    np.testing.assert_allclose(
        sf.convert_vector(a, "NWU", "NED", "accelerometer", src_sign="acceleration", dst_sign="acceleration"),
        [0.1, 0.2, -0.97],
    )
    np.testing.assert_allclose(
        sf.convert_vector(a, "NWU", sf.NED.with_accelerometer("acceleration"), "accelerometer",
                          src_sign="acceleration"),
        [0.1, 0.2, -0.97],
    )


def test_accelerometer_sign_is_never_guessed():
    with pytest.raises(ValueError, match="src_sign"):
        sf.convert_vector([0, 0, 1.0], "NWU", sf.NED, "accelerometer")
    with pytest.raises(ValueError, match="dst_sign"):
        sf.convert_vector([0, 0, 1.0], sf.NED, "ENU", "accelerometer")
    with pytest.raises(ValueError, match="kind"):
        sf.convert_vector([0, 0, 1.0], sf.NED, "ENU", "accel")
    with pytest.raises(ValueError, match="accelerometer readings only"):
        sf.convert_vector([0, 0, 1.0], sf.NED, "ENU", "magnetometer", src_sign="gravity")
    with pytest.raises(ValueError, match="three letters|once"):
        sf.convert_matrix(np.eye(3), "NEE", sf.NED)
    with pytest.raises(ValueError):
        sf.convert_matrix(np.eye(3), "nowhere", sf.NED)


def _rate_from_matrices(R, dt):
    """Body rates (right-hand rule, sensor axes) from global->sensor matrices: dR/dt = -[w]x R."""
    W = -(R[2:] - R[:-2]) / (2 * dt) @ np.swapaxes(R[1:-1], -1, -2)
    W = 0.5 * (W - np.swapaxes(W, -1, -2))  # the skew part (finite differences are not exactly skew)
    return np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=-1)


def test_gyroscope_right_hand_rule_in_every_frame():
    """Finite differences of each frame's own matrices give the converted gyroscope readings."""
    t = np.linspace(0.0, 1.0, 201)
    dt = t[1] - t[0]
    R_ned = sf.NED.matrix(20 * t, 40 * t - 10, 90 * t)  # a tumbling motion in degrees
    w_ned = _rate_from_matrices(R_ned, dt)
    for dst in (sf.ANDROID, sf.WIN8):
        w_dst = _rate_from_matrices(sf.convert_matrix(R_ned, sf.NED, dst), dt)
        np.testing.assert_allclose(sf.convert_vector(w_ned, sf.NED, dst, "gyroscope"), w_dst, atol=1e-12)
    # turning right (clockwise seen from above) is +z for NED and -z for the ENU frames
    w = sf.convert_vector([0.0, 0.0, 10.0], sf.NED, sf.ANDROID, "gyroscope")
    np.testing.assert_allclose(w, [0.0, 0.0, -10.0])


def test_shapes_and_dtypes():
    R = np.broadcast_to(np.eye(3, dtype=np.float32), (5, 3, 3))
    out = sf.convert_matrix(R, sf.NED, sf.WIN8)
    assert out.shape == (5, 3, 3) and out.dtype == np.float32
    v = sf.convert_vector(np.ones((2, 4, 3), dtype=np.float32), "NED", "ENU", "magnetometer")
    assert v.shape == (2, 4, 3) and v.dtype == np.float32
    q = sf.convert_quaternion(np.array([[1.0, 0, 0, 0]] * 3), sf.NED, "NWU")
    assert q.shape == (3, 4)
    with pytest.raises(ValueError, match="v"):
        sf.convert_vector(np.ones(4), "NED", "ENU", "gyroscope")
    with pytest.raises(TypeError):
        sf.convert_matrix(np.eye(3), 3, sf.NED)


def test_quaternion_relabelling_is_the_matrix_conversion_for_every_right_handed_axis_set():
    """convert_quaternion relabels q's vector part; its matrix is C R Cᵀ with C from the axis letters by hand."""
    import itertools
    letters = ["".join(p) for p in itertools.product("NS", "EW", "UD")]
    sets = [s for p in letters for s in {"".join(x) for x in itertools.permutations(p)}]
    right = [s for s in sets if np.linalg.det(_rows_by_hand(s)) > 0]
    assert len(right) == 24
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    R = sf.matrix_from_quaternion(q)
    for src, dst in zip(right, right[5:] + right[:5]):
        C = _rows_by_hand(dst) @ _rows_by_hand(src).T
        out = sf.convert_quaternion(q, src, dst)
        assert (out[:, 0] >= 0).all()
        np.testing.assert_allclose(sf.matrix_from_quaternion(out), C @ R @ C.T, atol=1e-14)


def _rows_by_hand(axes: str) -> np.ndarray:
    """Row n: the (N, E, D) direction of axis letter n, written out (not through earth_axes)."""
    unit = {"N": (1, 0, 0), "S": (-1, 0, 0), "E": (0, 1, 0), "W": (0, -1, 0), "D": (0, 0, 1), "U": (0, 0, -1)}
    return np.array([unit[c] for c in axes], dtype=float)
