"""The conventions registry against the API modules it describes (android, windows, SciPy)."""

import numpy as np
import pytest

import sensorframes as sf
from sensorframes import android, windows
from sensorframes.conventions import Convention, convention, conventions, from_matrix, to_matrix

G = 9.81
FIELD_ENU = np.array([0.0, 22.0, -41.0])  # north and down, µT


def _rotations(n, seed):
    return sf.matrix_from_quaternion(np.random.default_rng(seed).normal(size=(n, 4)))


def test_names_and_flags():
    table = conventions()
    assert list(table)[:3] == ["ned", "android", "win8"]
    assert {"android-sm", "windows", "scipy"} <= set(table)
    assert table["windows"] == Convention("windows", "win8", True, True, "wxyz", False, table["windows"].description)
    assert (table["scipy"].frame, table["scipy"].default_order, table["scipy"].transposed) == (sf.NED, "xyzw", True)
    assert table["android-sm"].frame is sf.ANDROID and not table["android-sm"].conjugated
    assert all(table[f].euler and not table[f].transposed for f in ("ned", "android", "win8"))
    with pytest.raises(ValueError, match="android-sm, windows, scipy"):
        convention("enu")
    with pytest.raises(ValueError, match="Euler"):
        to_matrix("windows", np.zeros((1, 3)), "euler")
    with pytest.raises(ValueError, match="order"):
        from_matrix("ned", np.eye(3), "quaternion", order="zyxw")


@pytest.mark.parametrize("name", ["ned", "android", "win8"])
def test_frames_round_trip_every_representation(name):
    frame = sf.frame(name)
    R = _rotations(50, 1)
    q = from_matrix(name, R, "quaternion")
    np.testing.assert_array_equal(q, sf.quaternion_from_matrix(R))
    np.testing.assert_allclose(to_matrix(name, q, "quaternion"), R, atol=1e-14)
    np.testing.assert_allclose(to_matrix(name, q[:, [1, 2, 3, 0]], "quaternion", order="xyzw"), R, atol=1e-14)
    np.testing.assert_array_equal(to_matrix(name, R.reshape(-1, 9), "matrix"), R)
    angles = from_matrix(name, R, "euler")
    assert all(np.array_equal(a, b) for a, b in zip(angles, frame.angles(R)))
    np.testing.assert_allclose(to_matrix(name, np.stack(angles[:3], axis=-1), "euler"), R, atol=1e-12)


def test_android_sm_is_sensor_manager():
    rng = np.random.default_rng(2)
    R_frame = sf.ANDROID.matrix(*rng.uniform([-90, -180, 0], [90, 180, 360], (30, 3)).T)
    accel = sf.ANDROID.gravity_reading(R_frame, g=G)
    mag = np.einsum("...ij,j->...i", R_frame, FIELD_ENU)
    R_dw, _ = android.get_rotation_matrix(accel, mag)
    np.testing.assert_allclose(from_matrix("android-sm", R_frame, "matrix"), R_dw, atol=1e-12)
    np.testing.assert_allclose(to_matrix("android-sm", R_dw.reshape(-1, 9), "matrix"), R_frame, atol=1e-12)
    # the rotation-vector quaternion (x, y, z, w event -> w, x, y, z) gives the same frame matrix
    q = sf.quat_normalize(rng.normal(size=(30, 4)))
    event = q[:, [1, 2, 3, 0]]
    want = android.to_frame(android.rotation_matrix_from_vector(event))
    np.testing.assert_allclose(to_matrix("android-sm", android.quaternion_from_vector(event), "quaternion"), want,
                               atol=1e-14)
    np.testing.assert_allclose(from_matrix("android-sm", want, "quaternion"), q, atol=1e-14)


def test_windows_is_orientation_sensor():
    R = _rotations(40, 3)
    q_win, M_win = windows.orientation_sensor(R)
    np.testing.assert_array_equal(from_matrix("windows", R, "quaternion"), q_win)
    np.testing.assert_array_equal(from_matrix("windows", R, "matrix"), M_win)
    np.testing.assert_allclose(to_matrix("windows", q_win, "quaternion"), windows.from_orientation_sensor(q_win),
                               atol=1e-15)
    np.testing.assert_allclose(to_matrix("windows", M_win, "matrix"), R, atol=0)


def test_scipy_is_rotation_of_ned():
    Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    R = _rotations(40, 4)
    rot = Rotation.from_matrix(np.swapaxes(R, -1, -2))
    q = from_matrix("scipy", R, "quaternion")  # scalar last by default
    np.testing.assert_allclose(np.abs(np.einsum("ni,ni->n", q, rot.as_quat())), 1.0, atol=1e-12)
    np.testing.assert_allclose(from_matrix("scipy", R, "matrix"), rot.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(to_matrix("scipy", rot.as_quat(), "quaternion"), R, atol=1e-14)
    np.testing.assert_allclose(from_matrix("scipy", R, "quaternion", order="wxyz"), sf.quaternion_from_matrix(R))


def test_a_fourth_frame_row_appears_live():
    nwu = sf.Frame("nwu", axes="NWU", accelerometer="acceleration", rotation=+1, sequence="xy", outer="roll",
                   restricted="pitch", compass=+1)
    sf.FRAMES["nwu"] = nwu
    try:
        table = conventions()
        assert table["nwu"].frame is nwu and table["nwu"].euler
        assert "nwu" in table["nwu"].description
        # NWU is NED turned 180 degrees about north: the same orientation read in both frames
        R_ned = _rotations(20, 5)
        R_nwu = sf.convert_matrix(R_ned, sf.NED, nwu)
        angles = from_matrix("nwu", R_nwu, "euler")
        np.testing.assert_allclose(to_matrix("nwu", np.stack(angles[:3], -1), "euler"), R_nwu, atol=1e-12)
        np.testing.assert_allclose(nwu.matrix(*angles[:3]), R_nwu, atol=1e-12)
    finally:
        del sf.FRAMES["nwu"]
    assert "nwu" not in conventions()
