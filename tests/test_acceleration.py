"""Linear and earth-frame acceleration (sensorframes.linear_acceleration), checked independently.

Expected values come from readings written out by hand (a still device: gravity alone; a device
accelerating north), from x-io Fusion's own linear and earth acceleration on the real x-io recording, and
from a simulated device with a known trajectory fused by VQF.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import random_rotations, xio_recording

import sensorframes as sf

G = 9.80665
NWU = dataclasses.replace(sf.NED, name="nwu", axes="NWU", accelerometer="acceleration")  # the x-io layout
# what a still accelerometer reads at the identity, by hand: gravity-positive reads +1 g on the axis pointing
# down, acceleration-positive +1 g on the axis pointing up (NED: z is down; ENU: z is up)
STILL_FLAT = {"ned": [0.0, 0.0, 1.0], "android": [0.0, 0.0, 1.0], "win8": [0.0, 0.0, -1.0], "nwu": [0.0, 0.0, 1.0]}
# the earth's north in each frame's earth axes
NORTH = {"ned": [1.0, 0.0, 0.0], "android": [0.0, 1.0, 0.0], "win8": [0.0, 1.0, 0.0], "nwu": [1.0, 0.0, 0.0]}
FRAMES = [sf.NED, sf.ANDROID, sf.WIN8, NWU]


def q_of(R):
    return sf.quaternion_from_matrix(R)


@pytest.mark.parametrize("frame", FRAMES, ids=lambda f: f.name)
def test_a_still_device_has_no_acceleration(frame):
    R = random_rotations(500, seed=3)
    still = R @ np.array(STILL_FLAT[frame.name])  # gravity alone, in g
    lin, earth = sf.linear_acceleration(frame, q_of(R), still, accel_units="g")
    np.testing.assert_allclose(lin, 0.0, atol=1e-12)
    np.testing.assert_allclose(earth, 0.0, atol=1e-12)
    lin2, _ = sf.linear_acceleration(frame, q_of(R), still * G, accel_units="m/s^2")
    np.testing.assert_allclose(lin2, 0.0, atol=1e-12)


@pytest.mark.parametrize("frame", FRAMES, ids=lambda f: f.name)
def test_accelerating_north_shows_plus_north_whatever_the_sign_convention(frame):
    R = random_rotations(200, seed=4)
    north = np.array(NORTH[frame.name])
    # specific force = a_kin - g_vec; an acceleration-positive accelerometer reads it, a gravity-positive
    # one reads its negative; 2 m/s² north on top of gravity, in g:
    sign = 1.0 if frame.accelerometer == "acceleration" else -1.0
    still = R @ np.array(STILL_FLAT[frame.name])
    reading = still + sign * (R @ north) * (2.0 / G)
    lin, earth = sf.linear_acceleration(frame.name if frame.name in sf.FRAMES else frame, q_of(R), reading,
                                        accel_units="g")
    np.testing.assert_allclose(earth, np.tile(2.0 * north, (200, 1)), atol=1e-12)
    np.testing.assert_allclose(lin, 2.0 * (R @ north), atol=1e-12)  # the same vector in sensor axes


def test_shapes_nan_and_refusals():
    R = random_rotations(6, seed=5).reshape(2, 3, 3, 3)
    q = q_of(R)
    acc = R @ np.array([0.0, 0.0, 1.0])
    lin, earth = sf.linear_acceleration("ned", q, acc, accel_units="g")
    assert lin.shape == earth.shape == (2, 3, 3)
    q1 = q.reshape(-1, 4).copy()
    q1[1] = 0.0
    lin, earth = sf.linear_acceleration(sf.NED, q1, acc.reshape(-1, 3), accel_units="g")
    assert np.isnan(lin[1]).all() and np.isnan(earth[1]).all() and np.isfinite(lin[[0, 2]]).all()
    one = sf.linear_acceleration(sf.NED, [1.0, 0, 0, 0], [0.0, 0.0, 1.5], accel_units="g")
    np.testing.assert_allclose(one.earth, [0.0, 0.0, -0.5 * G], atol=1e-12)  # 0.5 g upwards: -down
    with pytest.raises(ValueError, match="accel_units"):
        sf.linear_acceleration(sf.NED, q, acc, accel_units="G")
    with pytest.raises(ValueError, match=r"quaternion must have shape \(\.\.\., 4\)"):
        sf.linear_acceleration(sf.NED, q[..., :3], acc, accel_units="g")
    with pytest.raises(ValueError, match="unknown frame"):
        sf.linear_acceleration("nwu", q, acc, accel_units="g")


def test_xio_recording_equals_imufusion():
    """x-io Fusion's own linear and earth acceleration (acceleration-positive, g, NWU) for its own orientation."""
    imufusion = pytest.importorskip("imufusion")
    rec = xio_recording()
    data = np.loadtxt(rec.path, delimiter=",", skiprows=1)
    t, gyro, accel, mag = data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10]
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=(len(t) - 1) / (t[-1] - t[0]),
                                             convention=imufusion.CONVENTION_NWU))
    q, lin_x, earth_x = (np.empty((len(t), k)) for k in (4, 3, 3))
    for k in range(len(t)):
        ahrs.update(gyro[k], accel[k], mag[k])
        q[k], lin_x[k] = ahrs.get_quaternion(), ahrs.get_linear_acceleration()
        earth_x[k] = ahrs.get_earth_acceleration()
    # x-io's quaternion is sensor->earth (NWU); sensorframes' global->sensor quaternion of the same
    # orientation has the same components (the NOTES matrix is the transpose of the usual active one)
    lin, earth = sf.linear_acceleration(NWU, q, accel, accel_units="g")
    assert np.abs(earth_x).max() > 0.5  # the recording moves: the comparison is not of zeros
    # imufusion computes in float32 (about 1e-7 relative): 1e-5 g is a few hundred float32 roundings
    np.testing.assert_allclose(lin / G, lin_x, atol=1e-5)
    np.testing.assert_allclose(earth / G, earth_x, atol=1e-5)


# -- a simulated device fused by VQF -----------------------------------------------------------------------
RATE = 100.0
FIELD_NED = 48.0 * np.array([np.cos(np.radians(66.0)), 0.0, np.sin(np.radians(66.0))])


def simulated_device():
    """(R global->sensor NED, gyro deg/s, accel g gravity-positive, mag uT, kinematic acceleration NED m/s²).

    Still for 5 s, then 55 s of turning (roll, pitch, yaw) while moving back and forth with accelerations of
    about 1 m/s² on every axis (zero-mean, 0.27-0.45 Hz); gyroscope bias 0.2 deg/s and white noise on all.
    """
    rng = np.random.default_rng(7)
    t = np.arange(int(60 * RATE)) / RATE
    ramp = np.clip((t - 5.0) / 2.0, 0.0, 1.0) ** 2 * (3 - 2 * np.clip((t - 5.0) / 2.0, 0.0, 1.0))  # smoothstep
    roll = 25.0 * np.sin(2 * np.pi * 0.11 * t) * ramp
    pitch = 15.0 * np.sin(2 * np.pi * 0.07 * t + 1.0) * ramp
    yaw = 30.0 + 60.0 * np.sin(2 * np.pi * 0.03 * t) * ramp
    R = sf.NED.matrix(roll, pitch, yaw)
    a_kin = np.stack([np.sin(2 * np.pi * 0.35 * t), np.sin(2 * np.pi * 0.27 * t + 1.0),
                      0.7 * np.sin(2 * np.pi * 0.45 * t + 2.0)], axis=1) * ramp[:, None]
    # angular rate over (k-1, k), read at k: Exp(w dt) = R_(k-1) R_k.T, the rotation of R_k R_(k-1).T
    step = sf.rotvec_from_matrix(R[1:] @ np.swapaxes(R[:-1], -1, -2))
    gyro = np.concatenate([np.zeros((1, 3)), step * RATE]) + [0.2, -0.1, 0.15]
    accel = np.einsum("nij,nj->ni", R, np.array([0.0, 0.0, G]) - a_kin) / G  # gravity-positive, g
    mag = R @ FIELD_NED
    noise = [rng.normal(scale=s, size=gyro.shape) for s in (0.05, 0.003, 0.2)]  # deg/s, g, uT
    return R, gyro + noise[0], accel + noise[1], mag + noise[2], a_kin


def ned_to_enu(v):
    return np.stack([v[:, 1], v[:, 0], -v[:, 2]], axis=1)


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID], ids=lambda f: f.name)
def test_vqf_recovers_a_simulated_devices_earth_acceleration(frame):
    pytest.importorskip("vqf")
    R, gyro, accel, mag, a_kin = simulated_device()
    if frame is sf.ANDROID:  # ENU axes (a rotation of NED's), acceleration-positive
        gyro, accel, mag, a_kin = ned_to_enu(gyro), -ned_to_enu(accel), ned_to_enu(mag), ned_to_enu(a_kin)
    res = frame.fuse(gyro, accel, mag, rate_hz=RATE, gyro_units="deg/s", accel_units="g")
    lin, earth = sf.linear_acceleration(frame, res.quaternion, accel, accel_units="g")
    rmse = np.sqrt(np.mean(np.sum((earth - a_kin) ** 2, axis=1) / 3))
    assert rmse < 0.2, rmse
    assert np.sqrt(np.mean(np.sum(a_kin**2, axis=1) / 3)) > 0.4  # there was something to recover
    np.testing.assert_allclose(np.linalg.norm(lin, axis=1), np.linalg.norm(earth, axis=1), rtol=1e-12, atol=1e-12)
    still = slice(int(2 * RATE), int(5 * RATE))  # after VQF has settled, before the device moves
    # zero at rest: the mean within 0.02 m/s², the scatter that of the accelerometer's noise (0.03 m/s²)
    assert np.abs(earth[still].mean(axis=0)).max() < 0.02
    assert earth[still].std(axis=0).max() < 0.04


# -- issue 34 ------------------------------------------------------------------------------------------------


def test_finding_34_09_linear_acceleration_requires_accel_units():
    """A phone at rest reading 9.81 m/s² on z: a "g" default made it 9.81 g, 86 m/s² of acceleration."""
    with pytest.raises(TypeError, match=r"accel_units is required.*'g', 'm/s\^2'"):
        sf.linear_acceleration("android", [1.0, 0, 0, 0], [0.0, 0.0, G])
    lin, _ = sf.linear_acceleration("android", [1.0, 0, 0, 0], [0.0, 0.0, G], accel_units="m/s^2")
    np.testing.assert_allclose(lin, 0.0, atol=1e-12)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1e308])
def test_finding_34_14_a_non_finite_reading_gives_an_all_nan_row(bad):
    q = np.tile([1.0, 0, 0, 0], (3, 1))
    acc = np.tile([0.0, 0.0, 1.0], (3, 1))
    acc[1, 0] = bad
    lin, earth = sf.linear_acceleration(sf.NED, q, acc, accel_units="g")  # 1e308 g overflows
    assert np.isnan(lin[1]).all() and np.isnan(earth[1]).all(), (lin[1], earth[1])
    assert np.isfinite(lin[[0, 2]]).all() and np.isfinite(earth[[0, 2]]).all()
