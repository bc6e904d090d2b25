"""Gyro-aided fusion (sensorframes.orient.fusion): conventions around VQF and x-io Fusion, checked independently.

Expected values come from the engines called directly on readings converted by hand here (explicit sign
flips and column swaps), from a simulated rotation whose gyroscope, accelerometer and magnetometer are
written out below, from the NOTES quaternion->matrix rule written out below, and from real x-io data.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.orient import fusion

vqf = pytest.importorskip("vqf")
imufusion = pytest.importorskip("imufusion")

G = 9.80665
SAMPLE = Path(sf.__file__).parent / "data" / "xio_sample.csv"
EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"
NWU = dataclasses.replace(sf.NED, name="nwu", axes="NWU", accelerometer="acceleration")  # the x-io layout
FRAMES = [sf.NED, sf.ANDROID, sf.WIN8, NWU]
IDS = [f.name for f in FRAMES]
METHODS = ["vqf", "imufusion"]
DEG_G = {"gyro_units": "deg/s", "accel_units": "g"}  # the simulated motion's and the x-io logs' units


def run_child(code: str, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """``python -c code args...`` with this checkout's package and nothing else on the path."""
    src = str(Path(sf.__file__).resolve().parents[1])
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=timeout,
                          env={"PYTHONPATH": src, "PATH": ""})


def notes_matrix(q):
    """Global->sensor matrices of scalar-first quaternions, the NOTES rule written out."""
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([2 * q0**2 + 2 * q1**2 - 1, 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2)], -1),
        np.stack([2 * (q1 * q2 - q0 * q3), 2 * q0**2 + 2 * q2**2 - 1, 2 * (q2 * q3 + q0 * q1)], -1),
        np.stack([2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), 2 * q0**2 + 2 * q3**2 - 1], -1),
    ], -2)


def active_matrix(q):
    """The usual (active) rotation matrix of q: v_earth = A @ v_sensor for the engines' sensor->earth q."""
    return np.swapaxes(notes_matrix(q), -1, -2)


def angle_deg(Ra, Rb):
    """Rotation angle (degrees) between two stacks of orientation matrices."""
    cos = (np.einsum("nij,nij->n", Ra, Rb) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


# -- readings of one physical device, by hand, in each frame --------------------------------------------
# NED readings: gyro/mag (x=N, y=E, z=D), accel gravity-positive. Android/Win8 axes are (E, N, U) = (y, x, -z);
# NWU axes are (x, -y, -z). Android and NWU are acceleration-positive (negated), Win8 gravity-positive.
def readings_in(frame, gyro_ned, accel_ned_gravity, mag_ned):
    enu = lambda v: np.stack([v[:, 1], v[:, 0], -v[:, 2]], 1)  # noqa: E731
    nwu = lambda v: np.stack([v[:, 0], -v[:, 1], -v[:, 2]], 1)  # noqa: E731
    if frame is sf.NED:
        return gyro_ned, accel_ned_gravity, mag_ned
    if frame is sf.ANDROID:
        return enu(gyro_ned), -enu(accel_ned_gravity), enu(mag_ned)
    if frame is sf.WIN8:
        return enu(gyro_ned), enu(accel_ned_gravity), enu(mag_ned)
    return nwu(gyro_ned), -nwu(accel_ned_gravity), nwu(mag_ned)


# -- a simulated rotation ---------------------------------------------------------------------------
RATE = 100.0
FIELD_NED = np.array([19.0, 0.0, 46.0])  # uT, magnetic north and down (inclination 67.6 deg)


def euler_ned(t):
    """Smooth NED roll, pitch, yaw (rad) and their time derivatives."""
    w = 2 * np.pi * np.array([0.11, 0.07, 0.05])
    amp = np.radians([40.0, 25.0, 100.0])
    phase = np.array([0.0, 0.5, 1.0])
    angles = amp[:, None] * np.sin(w[:, None] * t + phase[:, None]) + np.radians([0.0, 0.0, 120.0])[:, None]
    rates = amp[:, None] * w[:, None] * np.cos(w[:, None] * t + phase[:, None])
    return angles, rates


def truth_matrix(t):
    """Global->sensor NED matrix Rx(roll) Ry(pitch) Rz(yaw) (clockwise elementary rotations, Eq 2.2.5)."""
    (phi, theta, psi), _ = euler_ned(t)
    c, s = np.cos, np.sin
    one, zero = np.ones_like(t), np.zeros_like(t)
    Rx = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c(phi), s(phi)], -1),
                   np.stack([zero, -s(phi), c(phi)], -1)], -2)
    Ry = np.stack([np.stack([c(theta), zero, -s(theta)], -1), np.stack([zero, one, zero], -1),
                   np.stack([s(theta), zero, c(theta)], -1)], -2)
    Rz = np.stack([np.stack([c(psi), s(psi), zero], -1), np.stack([-s(psi), c(psi), zero], -1),
                   np.stack([zero, zero, one], -1)], -2)
    return Rx @ Ry @ Rz


def body_rates(t):
    """Angular velocity in sensor axes (rad/s) of the Euler trajectory (aerospace kinematic equations)."""
    (phi, theta, _), (dphi, dtheta, dpsi) = euler_ned(t)
    p = dphi - dpsi * np.sin(theta)
    q = dtheta * np.cos(phi) + dpsi * np.cos(theta) * np.sin(phi)
    r = -dtheta * np.sin(phi) + dpsi * np.cos(theta) * np.cos(phi)
    return np.stack([p, q, r], 1)


@pytest.fixture(scope="module")
def motion():
    t = np.arange(int(60 * RATE)) / RATE
    R = truth_matrix(t)
    gyro = np.degrees(body_rates(t))  # deg/s
    accel = R @ np.array([0.0, 0.0, 1.0])  # g, gravity-positive NED: a still sensor, rotating in place
    mag = R @ FIELD_NED
    return t, R, gyro, accel, mag


def test_simulated_gyro_is_the_derivative_of_the_truth(motion):
    # dR/dt = -[w]x R for a global->sensor R: the synthetic gyroscope is right before anything is fused
    t, R, gyro, _, _ = motion
    h = 1e-5
    W = -(truth_matrix(t + h) - truth_matrix(t - h)) / (2 * h) @ np.swapaxes(R, 1, 2)
    np.testing.assert_allclose(np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], 1), np.radians(gyro), atol=1e-8)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("with_mag", [True, False], ids=["9D", "6D"])
def test_same_motion_in_every_frame_is_the_same_orientation(motion, method, with_mag):
    _, _, gyro, accel, mag = motion
    ned = fusion.fuse(sf.NED, gyro, accel, mag if with_mag else None, rate_hz=RATE, **DEG_G, method=method)
    for frame in FRAMES[1:]:
        g, a, m = readings_in(frame, gyro, accel, mag)
        res = fusion.fuse(frame, g, a, m if with_mag else None, rate_hz=RATE, **DEG_G, method=method)
        assert res.uses_magnetometer is with_mag and (res.quaternion[:, 0] >= 0).all()
        back = sf.convert_quaternion(res.quaternion, frame, sf.NED)
        np.testing.assert_allclose(notes_matrix(back), notes_matrix(ned.quaternion), atol=1e-9, err_msg=frame.name)
        np.testing.assert_allclose(sf.convert_matrix(notes_matrix(res.quaternion), frame, sf.NED),
                                   notes_matrix(ned.quaternion), atol=1e-9, err_msg=frame.name)


@pytest.mark.parametrize(("method", "offline", "tolerance"),
                         [("vqf", False, 1.0), ("vqf", True, 1.0), ("imufusion", False, 2.0)])
def test_9d_against_the_simulated_truth(motion, method, offline, tolerance):
    t, R, gyro, accel, mag = motion
    for frame in FRAMES:
        g, a, m = readings_in(frame, gyro, accel, mag)
        res = fusion.fuse(frame, g, a, m, rate_hz=RATE, **DEG_G, method=method, offline=offline)
        ned = sf.convert_matrix(notes_matrix(res.quaternion), frame, sf.NED)
        error = angle_deg(ned, R)[t > 5]  # after the start-up transient
        assert error.max() < tolerance, (frame.name, error.max())
        # the frame's own Euler angles, read from its quaternion, are the truth's
        truth = frame.angles(sf.convert_matrix(R, sf.NED, frame))
        fused = frame.angles_from_quaternion(res.quaternion)
        assert np.abs(fused.tilt - truth.tilt)[t > 5].max() < tolerance
        d = np.abs((fused.compass - truth.compass + 180) % 360 - 180)[t > 5]
        assert d.max() < 2 * tolerance


@pytest.mark.parametrize("method", METHODS)
def test_the_accelerometer_sign_is_read_from_the_frame(motion, method):
    _, _, gyro, accel, mag = motion
    gravity = fusion.fuse(sf.NED, gyro, accel, mag, rate_hz=RATE, **DEG_G, method=method)
    acceleration = fusion.fuse(sf.NED.with_accelerometer("acceleration"), gyro, -accel, mag, rate_hz=RATE, **DEG_G,
                               method=method)
    np.testing.assert_array_equal(acceleration.quaternion, gravity.quaternion)
    wrong = fusion.fuse(sf.NED, gyro, -accel, mag, rate_hz=RATE, **DEG_G, method=method)  # upside down
    assert np.abs(wrong.quaternion - gravity.quaternion).max() > 0.5


@pytest.mark.parametrize("method", METHODS)
def test_still_flat_pointing_north_is_the_identity(method):
    n = 500
    for frame in FRAMES:
        g, a, m = readings_in(frame, np.zeros((n, 3)), np.tile([0.0, 0, 1], (n, 1)), np.tile(FIELD_NED, (n, 1)))
        q = fusion.fuse(frame, g, a, m, rate_hz=RATE, **DEG_G, method=method).quaternion
        np.testing.assert_allclose(q[-1], [1, 0, 0, 0], atol=1e-6, err_msg=frame.name)


def test_the_engine_conventions_the_adapter_relies_on():
    # VQF: sensor->earth in East-North-Up. Sensor x=North, y=West, z=Up: +90 deg about Up.
    n = 500
    acc, mag = np.tile([0.0, 0, G], (n, 1)), np.tile([19.0, 0, -46], (n, 1))
    q = vqf.VQF(0.01).updateBatch(np.zeros((n, 3)), acc, mag)["quat9D"][-1]
    np.testing.assert_allclose(q, [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-9)
    # x-io Fusion, CONVENTION_NWU: sensor->earth in North-West-Up. Sensor x=East, y=North, z=Up: -90 about Up.
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=100.0, convention=imufusion.CONVENTION_NWU))
    for _ in range(n):
        ahrs.update(np.zeros(3), np.array([0.0, 0, 1]), np.array([0.0, 19, -46]))
    np.testing.assert_allclose(ahrs.get_quaternion(), [np.sqrt(0.5), 0, 0, -np.sqrt(0.5)], atol=1e-5)


# -- real data: the adapter equals the engine called on readings converted by hand -------------------------
def load(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    t = data[:, 0]
    return (len(t) - 1) / (t[-1] - t[0]), data[:, 1:4], data[:, 4:7], data[:, 7:10]  # NWU, deg/s, g (acc+), uT


def expected_by_hand(q_engine, frame_name):
    """Engine sensor->earth quaternions as global->sensor matrices of the NED / NWU frame, by hand."""
    A = active_matrix(q_engine)  # v_earth = A v_sensor in the engine's own labels
    if frame_name == "vqf->ned":  # engine sensor/earth axes ENU; NED = (y, x, -z) of ENU
        P = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    elif frame_name == "vqf->nwu":  # NWU = (y, -x, z) of ENU
        P = np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    elif frame_name == "imufusion->ned":  # engine axes NWU; NED = (x, -y, -z) of NWU
        P = np.diag([1.0, -1, -1])
    return P @ np.swapaxes(A, 1, 2) @ P.T


@pytest.fixture(scope="module", params=[SAMPLE, EXCERPT], ids=["sample-100Hz", "excerpt-5Hz"])
def xio(request):
    return load(request.param)


def ned_readings(gyro, accel, mag):
    """x-io NWU readings in the note's NED: (x, -y, -z); its accelerometer gravity-positive, so negated."""
    flip = np.array([1.0, -1, -1])
    return gyro * flip, -accel * flip, mag * flip


@pytest.mark.parametrize("offline", [False, True], ids=["online", "offline"])
@pytest.mark.parametrize("with_mag", [True, False], ids=["9D", "6D"])
def test_real_data_equals_vqf_called_directly(xio, offline, with_mag):
    rate, gyro, accel, mag = xio
    # what VQF is given, by hand: NWU -> ENU labels are (-y, x, z); rad/s; m/s² (already acceleration-positive)
    enu = lambda v: np.ascontiguousarray(np.stack([-v[:, 1], v[:, 0], v[:, 2]], 1))  # noqa: E731
    g_in, a_in, m_in = enu(np.radians(gyro)), enu(accel * G), enu(mag) if with_mag else None
    if offline:
        out = vqf.offlineVQF(g_in, a_in, m_in, 1.0 / rate, None)
    else:
        out = vqf.VQF(1.0 / rate).updateBatch(g_in, a_in, m_in)
    q_vqf = out["quat9D" if with_mag else "quat6D"]
    for frame, key, (g, a, m) in [(sf.NED, "vqf->ned", ned_readings(gyro, accel, mag)),
                                  (NWU, "vqf->nwu", (gyro, accel, mag))]:
        res = fusion.fuse(frame, g, a, m if with_mag else None, rate_hz=rate, **DEG_G, offline=offline)
        np.testing.assert_allclose(notes_matrix(res.quaternion), expected_by_hand(q_vqf, key), atol=1e-9)
        assert (res.quaternion[:, 0] >= 0).all()
        # the bias is VQF's, rad/s in ENU labels -> deg/s in the frame's axes
        b = np.degrees(np.stack([out["bias"][:, 1], -out["bias"][:, 0], out["bias"][:, 2]], 1))  # NWU
        np.testing.assert_allclose(res.gyro_bias, b * ([1, -1, -1] if frame is sf.NED else 1), atol=1e-12)
        np.testing.assert_array_equal(res.rest, out["restDetected"])
        np.testing.assert_allclose(res.gyro_bias_sigma, np.degrees(out["biasSigma"]), rtol=1e-12)  # rad/s -> deg/s
        if with_mag:
            np.testing.assert_array_equal(res.mag_disturbance, out["magDistDetected"])
        else:
            assert res.mag_disturbance is None
    # NED quaternion by hand: (q0, q2, q1, -q3), sign so that q0 >= 0. Bit for bit: VQF is given the same
    # numbers (sign flips and one multiplication by pi/180 or 9.80665) and the output is a signed permutation.
    expected = q_vqf[:, [0, 2, 1, 3]] * [1, 1, 1, -1] * np.where(q_vqf[:, :1] < 0, -1, 1)
    res = fusion.fuse(sf.NED, *ned_readings(gyro, accel, mag)[:2], mag * [1, -1, -1] if with_mag else None,
                      rate_hz=rate, **DEG_G, offline=offline)
    np.testing.assert_array_equal(res.quaternion, expected)


@pytest.mark.parametrize("with_mag", [True, False], ids=["9D", "6D"])
def test_real_data_equals_imufusion_called_directly(with_mag):
    rate, gyro, accel, mag = load(SAMPLE)
    ahrs = imufusion.Ahrs()  # x-io data is already NWU, deg/s, g, acceleration-positive: no conversion
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=rate, convention=imufusion.CONVENTION_NWU))
    q = np.empty((len(gyro), 4))
    for k in range(len(gyro)):
        if with_mag:
            ahrs.update(gyro[k], accel[k], mag[k])
        else:
            ahrs.update_no_magnetometer(gyro[k], accel[k])
        q[k] = ahrs.get_quaternion()
    g, a, m = ned_readings(gyro, accel, mag)
    res = fusion.fuse(sf.NED, g, a, m if with_mag else None, rate_hz=rate, **DEG_G, method="imufusion")
    np.testing.assert_allclose(notes_matrix(res.quaternion), expected_by_hand(q, "imufusion->ned"), atol=1e-9)
    assert res.gyro_bias is None and res.rest is None and res.method == "imufusion"


# -- bias estimate: axes and units ----------------------------------------------------------------------
def test_gyro_bias_is_in_the_frame_axes_and_input_units():
    n = int(40 * RATE)
    R = sf.NED.matrix(10.0, -20.0, 70.0)
    bias_ned = np.array([0.3, -0.2, 0.4])  # deg/s, a still sensor: its gyroscope reads only its bias
    gyro, accel, mag = np.tile(bias_ned, (n, 1)), np.tile(R @ [0.0, 0, 1], (n, 1)), np.tile(R @ FIELD_NED, (n, 1))
    for frame in FRAMES:
        g, a, m = readings_in(frame, gyro, accel, mag)
        expected, _, _ = readings_in(frame, bias_ned[None], bias_ned[None], bias_ned[None])
        res = fusion.fuse(frame, g, a, m, rate_hz=RATE, **DEG_G)
        assert res.rest[-1]
        np.testing.assert_allclose(res.gyro_bias[-1], expected[0], atol=0.01, err_msg=frame.name)
        res_rad = fusion.fuse(frame, np.radians(g), a * G, m, rate_hz=RATE, gyro_units="rad/s", accel_units="m/s^2")
        np.testing.assert_allclose(res_rad.gyro_bias, np.radians(res.gyro_bias), rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(res_rad.quaternion, res.quaternion, atol=1e-9)


# -- streaming ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("with_mag", [True, False], ids=["9D", "6D"])
def test_chunked_equals_whole_bit_for_bit(method, with_mag):
    rate, gyro, accel, mag = load(SAMPLE)
    g, a, m = ned_readings(gyro, accel, mag)
    m = m if with_mag else None
    whole = fusion.fuse(sf.NED, g, a, m, rate_hz=rate, **DEG_G, method=method)
    for size in (1, 7, 1000):
        stream = fusion.FusionStream(sf.NED, rate_hz=rate, **DEG_G, method=method, use_mag=with_mag)
        parts = [stream.update(g[s:s + size], a[s:s + size], None if m is None else m[s:s + size])
                 for s in range(0, len(g), size)]
        assert stream.samples == len(g)
        for field in ("quaternion", "gyro_bias", "mag_disturbance", "rest"):
            if getattr(whole, field) is None:
                assert all(getattr(p, field) is None for p in parts)
            else:
                np.testing.assert_array_equal(np.concatenate([getattr(p, field) for p in parts]),
                                              getattr(whole, field), err_msg=f"{field} chunk {size}")


def test_stream_refuses_a_missing_or_unexpected_magnetometer():
    rate, gyro, accel, mag = load(EXCERPT)
    with pytest.raises(ValueError, match="mag is required"):
        fusion.FusionStream(NWU, rate_hz=rate, **DEG_G).update(gyro, accel)
    with pytest.raises(ValueError, match="mag must be None"):
        fusion.FusionStream(NWU, rate_hz=rate, **DEG_G, use_mag=False).update(gyro, accel, mag)
    empty = fusion.FusionStream(NWU, rate_hz=rate, **DEG_G).update(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    assert empty.quaternion.shape == (0, 4)


# -- bad input ---------------------------------------------------------------------------------------
def test_bad_units_shapes_rate_method_and_params():
    rate, gyro, accel, mag = load(EXCERPT)
    with pytest.raises(ValueError, match="gyro_units must be one of 'deg/s', 'rad/s'"):
        fusion.fuse(NWU, gyro, accel, rate_hz=rate, gyro_units="dps", accel_units="g")
    with pytest.raises(ValueError, match="accel_units must be one of 'g', 'm/s\\^2'"):
        fusion.fuse(NWU, gyro, accel, rate_hz=rate, gyro_units="deg/s", accel_units="m/s2")
    for bad in (0, -5, np.nan, np.inf):
        with pytest.raises(ValueError, match="rate_hz must be a finite number > 0"):
            fusion.fuse(NWU, gyro, accel, rate_hz=bad, **DEG_G)
    for bad in ("fast", "100", None, True):
        with pytest.raises(TypeError, match="rate_hz must be a real number"):
            fusion.fuse(NWU, gyro, accel, rate_hz=bad, **DEG_G)
    with pytest.raises(ValueError, match=r"gyro must have shape \(N, 3\), got shape \(676, 2\)"):
        fusion.fuse(NWU, gyro[:, :2], accel, rate_hz=rate, **DEG_G)
    with pytest.raises(ValueError, match="accel has 675 rows but gyro has 676"):
        fusion.fuse(NWU, gyro, accel[1:], rate_hz=rate, **DEG_G)
    with pytest.raises(ValueError, match=r"mag must have shape"):
        fusion.fuse(NWU, gyro, accel, mag[None], rate_hz=rate, **DEG_G)
    with pytest.raises(ValueError, match="method must be one of 'vqf', 'imufusion'"):
        fusion.fuse(NWU, gyro, accel, rate_hz=rate, **DEG_G, method="madgwick")
    with pytest.raises(ValueError, match="offline=True is VQF's"):
        fusion.fuse(NWU, gyro, accel, rate_hz=rate, **DEG_G, method="imufusion", offline=True)
    with pytest.raises(ValueError, match="must not set gyrTs"):
        fusion.fuse(NWU, gyro, accel, rate_hz=rate, **DEG_G, params={"gyrTs": 0.1})
    with pytest.raises(TypeError, match="sensorframes.Frame"):
        fusion.fuse("ned", gyro, accel, rate_hz=rate, **DEG_G)
    with pytest.raises(ValueError, match="left-handed"):
        fusion.fuse(dataclasses.replace(sf.NED, name="neu", axes="NEU"), gyro, accel, rate_hz=rate, **DEG_G)


# Issue 17 item 5: no default units. Radians per second read as x-io's deg/s turned the tilt by tens of degrees.
@pytest.mark.parametrize("missing", ["gyro_units", "accel_units"])
@pytest.mark.parametrize("call", ["fuse", "Frame.fuse", "offline", "FusionStream"])
def test_units_have_no_default_and_the_refusal_names_the_choices(missing, call):
    rate, gyro, accel, mag = load(EXCERPT)
    given = {k: v for k, v in DEG_G.items() if k != missing}
    choices = {"gyro_units": "'deg/s', 'rad/s'", "accel_units": "'g', 'm/s\\^2'"}[missing]
    run = {"fuse": lambda: fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **given),
           "Frame.fuse": lambda: sf.NED.fuse(gyro, accel, mag, rate_hz=rate, **given),
           "offline": lambda: fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, offline=True, **given),
           "FusionStream": lambda: fusion.FusionStream(NWU, rate_hz=rate, **given)}[call]
    with pytest.raises(TypeError, match=f"{missing} is required.*{choices}.*no default"):
        run()


def test_the_units_change_the_result_as_the_factor_says():
    """The same recording given in rad/s and m/s² is the same orientation; given as deg/s it is not."""
    rate, gyro, accel, mag = load(SAMPLE)
    deg = fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G)
    rad = fusion.fuse(NWU, np.radians(gyro), accel * G, mag, rate_hz=rate, gyro_units="rad/s", accel_units="m/s^2")
    np.testing.assert_allclose(notes_matrix(rad.quaternion), notes_matrix(deg.quaternion), atol=1e-9)
    misread = fusion.fuse(NWU, np.radians(gyro), accel, mag, rate_hz=rate, **DEG_G)  # what a default did
    assert angle_deg(notes_matrix(misread.quaternion), notes_matrix(deg.quaternion)).max() > 5


VQF_ARGUMENTS = ("tauAcc", "tauMag", "motionBiasEstEnabled", "restBiasEstEnabled", "magDistRejectionEnabled",
                 "biasSigmaInit", "biasForgettingTime", "biasClip", "biasSigmaMotion", "biasVerticalForgettingFactor",
                 "biasSigmaRest", "restMinT", "restFilterTau", "restThGyr", "restThAcc", "magCurrentTau", "magRefTau",
                 "magNormTh", "magDipTh", "magNewTime", "magNewFirstTime", "magNewMinGyr", "magMinUndisturbedTime",
                 "magMaxRejectionTime", "magRejectionFactor")


def test_the_parameter_tables_are_the_engines_own_names():
    # vqf.VQF's signature, as its docstring states it, less the sampling times the adapter sets
    header = vqf.VQF.__doc__.splitlines()[0]
    names = [a.split("=")[0].strip() for a in header[header.index("(") + 1:header.index(")")].split(",")]
    assert tuple(n for n in names if not n.endswith("Ts")) == VQF_ARGUMENTS
    from sensorframes.orient import fusion_params as _fusion_params
    assert tuple(_fusion_params.VQF) == VQF_ARGUMENTS
    fields = {n for n in dir(imufusion.AhrsSettings()) if not n.startswith("_")} - {"sample_rate", "convention"}
    assert set(_fusion_params.IMUFUSION) == fields


@pytest.mark.parametrize(("method", "params", "error", "words"), [
    ("vqf", {"tauAcc": 0}, ValueError, r"params\['tauAcc'\] must be a finite number > 0, got 0"),
    ("vqf", {"tauAcc": -1.0}, ValueError, "tauAcc"),
    ("vqf", {"restFilterTau": 0.0}, ValueError, r"restFilterTau.*> 0"),
    ("vqf", {"tauMag": np.nan}, ValueError, "tauMag"),
    ("vqf", {"biasForgettingTime": 0}, ValueError, "biasForgettingTime"),
    ("vqf", {"magRejectionFactor": 0.5}, ValueError, r"magRejectionFactor.*>= 1"),
    ("vqf", {"biasClip": -1}, ValueError, r"biasClip.*>= 0"),
    ("vqf", {"tauAcc": "3"}, TypeError, r"tauAcc.*real number"),
    ("vqf", {"tauAcc": True}, TypeError, r"tauAcc.*real number"),
    ("vqf", {"restBiasEstEnabled": 1}, TypeError, r"restBiasEstEnabled.*True or False"),
    ("vqf", {"tauAccel": 1.0}, ValueError, r"unknown vqf parameter 'tauAccel'; the parameters are tauAcc, tauMag"),
    ("vqf", [("tauAcc", 1.0)], TypeError, "params must be a dict"),
    ("imufusion", {"gain": np.nan}, ValueError, r"params\['gain'\] must be a finite number >= 0, got nan"),
    ("imufusion", {"gain": -0.5}, ValueError, "gain"),
    ("imufusion", {"acceleration_rejection": 120.0}, ValueError, r"acceleration_rejection.*in \[0, 90\]"),
    ("imufusion", {"rejection_timeout": np.inf}, ValueError, "rejection_timeout"),
    ("imufusion", {"rejection_timeout": 1e9}, ValueError, "more samples"),
    ("imufusion", {"tauAcc": 1.0}, ValueError, "unknown imufusion parameter 'tauAcc'; the parameters are gain"),
    ("imufusion", {"convention": 0}, ValueError, "must not set convention"),
])
def test_engine_parameters_are_checked_before_the_engine_runs(method, params, error, words):
    """Issue 22 items 7 and 21: VQF's assertion aborted the interpreter; imufusion's NaN gain gave NaN."""
    rate, gyro, accel, mag = load(EXCERPT)
    for call in (lambda: fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G, method=method, params=params),
                 lambda: fusion.FusionStream(NWU, rate_hz=rate, **DEG_G, method=method, params=params)):
        with pytest.raises(error, match=words):
            call()
    if method == "vqf":
        with pytest.raises(error, match=words):
            fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G, offline=True, params=params)


def test_tau_acc_zero_is_refused_in_a_process_that_survives():
    """Had the check gone, VQF's C++ assertion would end this process: run it in a child."""
    code = ("import sensorframes as sf\n"
            "try:\n    sf.NED.fuse([[0, 0, 0]] * 3, [[0, 0, 1]] * 3, rate_hz=100, gyro_units='deg/s', "
            "accel_units='g', params={'tauAcc': 0})\n"
            "except ValueError as e:\n    print('refused:', e)")
    proc = run_child(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("refused: params['tauAcc'] must be a finite number > 0, got 0")


def test_every_accepted_boundary_runs_the_engine_to_finite_quaternions():
    """The edge of each range the tables accept (0 where closed, a tiny value where open, -1 where any real
    number goes), one parameter at a time, in a child process: no assertion, no NaN."""
    from sensorframes.orient import fusion_params as _fusion_params
    cases = []
    for method, table in _fusion_params.ENGINES.items():
        for name, spec in table.items():
            if spec.kind == "bool":
                cases += [(method, name, False)]
            elif spec.low is None:
                cases += [(method, name, -1.0), (method, name, 0.0)]
            else:
                cases += [(method, name, 1e-9 if spec.low_open else spec.low)]
                if spec.high is not None:
                    cases += [(method, name, spec.high)]
    code = ("import sys, json, numpy as np, sensorframes as sf\n"
            "rng = np.random.default_rng(0)\n"
            "g = rng.normal(0, 20, (300, 3)); a = np.tile([0, 0, 1.0], (300, 1)) + rng.normal(0, 0.3, (300, 3))\n"
            "m = np.tile([19, 0, 46.0], (300, 1)) + rng.normal(0, 5, (300, 3))\n"
            "for method, name, value in json.loads(sys.argv[1]):\n"
            "    for offline in ((False, True) if method == 'vqf' else (False,)):\n"
            "        q = sf.NED.fuse(g, a, m, rate_hz=100, gyro_units='deg/s', accel_units='g', method=method,\n"
            "                        offline=offline, params={name: value}).quaternion\n"
            "        print(method, name, value, offline, bool(np.isfinite(q).all()))\n")
    proc = run_child(code, json.dumps(cases), timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert len(lines) == sum(2 if c[0] == "vqf" else 1 for c in cases)
    assert all(line.endswith("True") for line in lines), [line for line in lines if not line.endswith("True")]


def test_masked_readings_are_refused():
    rate, gyro, accel, mag = load(EXCERPT)
    masked = np.ma.masked_array(gyro, mask=np.zeros(gyro.shape, bool))
    with pytest.raises(TypeError, match=r"gyro is a masked array.*np\.ma\.filled"):
        fusion.fuse(NWU, masked, accel, mag, rate_hz=rate, **DEG_G)
    with pytest.raises(TypeError, match="accel must hold real numbers, got dtype complex128"):
        fusion.FusionStream(NWU, rate_hz=rate, **DEG_G).update(gyro, accel.astype(complex), mag)


def test_params_reach_the_engine():
    rate, gyro, accel, mag = load(SAMPLE)
    default = fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G)
    tuned = fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G, params={"tauAcc": 0.5, "tauMag": 1.0})
    assert np.abs(tuned.quaternion - default.quaternion).max() > 1e-3
    ahrs = fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G, method="imufusion", params={"gain": 0.1})
    assert np.abs(ahrs.quaternion - fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G,
                                                method="imufusion").quaternion).max() > 1e-3


@pytest.mark.parametrize("offline", [False, True])
def test_non_finite_rows_are_refused_naming_the_first(offline):
    rate, gyro, accel, mag = load(EXCERPT)
    accel = accel.copy()
    accel[[40, 90]] = np.nan
    with pytest.raises(ValueError, match="accel row 40 is not finite .*2 such rows"):
        fusion.fuse(NWU, gyro, accel, mag, rate_hz=rate, **DEG_G, offline=offline)
    stream = fusion.FusionStream(NWU, rate_hz=rate, **DEG_G)
    stream.update(gyro[:30], accel[:30], mag[:30])
    with pytest.raises(ValueError, match="accel row 40 is not finite"):  # counted from the start of the stream
        stream.update(gyro[30:], accel[30:], mag[30:])


def test_import_is_lazy_and_a_missing_engine_names_the_extra():
    code = ("import sys; import sensorframes, sensorframes.orient.fusion as f; "
            "print('vqf' in sys.modules, 'imufusion' in sys.modules); "
            "sys.modules['vqf'] = None\n"
            "try:\n    f.fuse(sensorframes.NED, [[0, 0, 0]], [[0, 0, 1]], rate_hz=100, gyro_units='deg/s', "
            "accel_units='g')\n"
            "except ImportError as e:\n    print(e)")
    proc = run_child(code)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "False False"
    assert lines[1] == "method='vqf' needs the vqf package: pip install \"sensorframes[fusion]\""
