"""SciPy Rotation interoperability and the Euler sequence of each frame, verified numerically."""

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.conventions import scipy as scipy_interop

Rotation = pytest.importorskip("scipy.spatial.transform").Rotation


def test_to_scipy_is_the_active_rotation_sensor_to_global():
    # NED: nose pointing east (yaw 90): the sensor x axis is east in global coordinates
    R = sf.NED.matrix(0.0, 0.0, 90.0)
    rot = sf.to_scipy(R)
    np.testing.assert_allclose(rot.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(sf.from_scipy(rot), R, atol=1e-15)
    rng = np.random.default_rng(0)
    Rs = sf.matrix_from_quaternion(rng.normal(size=(20, 4)))
    rots = sf.to_scipy(Rs)
    assert len(rots) == 20
    np.testing.assert_allclose(sf.from_scipy(rots), Rs, atol=1e-14)
    # the project's quaternion is SciPy's quaternion (scalar last) of the same Rotation, up to sign
    q = sf.quaternion_from_matrix(Rs)
    np.testing.assert_allclose(np.abs(np.einsum("ni,ni->n", rots.as_quat()[:, [3, 0, 1, 2]], q)), 1.0,
                               atol=1e-12)


@pytest.mark.parametrize(
    ("frame", "seq", "order", "signs"),
    [
        (sf.NED, "ZYX", ("yaw", "pitch", "roll"), (1, 1, 1)),
        (sf.ANDROID, "ZYX", ("yaw", "roll", "pitch"), (-1, -1, -1)),
        (sf.WIN8, "ZXY", ("yaw", "pitch", "roll"), (1, 1, 1)),
    ],
    ids=["ned", "android", "win8"],
)
def test_euler_sequence(frame, seq, order, signs):
    es = scipy_interop.euler_sequence(frame)
    assert (es.seq, es.order, es.signs) == (seq, order, signs)
    rng = np.random.default_rng(1)
    angles = {"roll": rng.uniform(-180, 180, 100), "pitch": rng.uniform(-180, 180, 100),
              "yaw": rng.uniform(0, 360, 100)}
    R = frame.matrix(angles["roll"], angles["pitch"], angles["yaw"])
    rot = Rotation.from_euler(seq, np.stack([s * angles[n] for n, s in zip(order, signs)], -1), degrees=True)
    np.testing.assert_allclose(rot.as_matrix(), np.swapaxes(R, -1, -2), atol=1e-13)
    rot2 = scipy_interop.angles_to_scipy(frame, angles["roll"], angles["pitch"], angles["yaw"])
    np.testing.assert_allclose(sf.from_scipy(rot2), R, atol=1e-13)
    # as_euler gives angles of the same orientation back
    back = sf.to_scipy(R).as_euler(seq, degrees=True)
    named = {n: s * back[:, k] for k, (n, s) in enumerate(zip(order, signs))}
    np.testing.assert_allclose(frame.matrix(named["roll"], named["pitch"], named["yaw"]), R, atol=1e-10)
