"""VQF's rest detection and gyroscope bias as FusionResult carries them, on a simulated still-then-moving log.

The expected flags come from the simulation's own schedule (still for 10 s, then turning) and VQF's
documented rest rule (gyroscope within 2 deg/s and accelerometer within 0.5 m/s² of their low-pass values
for at least 1.5 s: ``restThGyr``, ``restThAcc``, ``restMinT``).
"""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf

vqf = pytest.importorskip("vqf")

RATE = 100.0
UNITS = {"gyro_units": "deg/s", "accel_units": "g"}  # the simulation's units
STILL_S = 10.0
BIAS = np.array([0.4, -0.3, 0.2])  # deg/s, NED sensor axes
FIELD_NED = 48.0 * np.array([np.cos(np.radians(66.0)), 0.0, np.sin(np.radians(66.0))])


def still_then_moving():
    """NED readings (gyro deg/s with bias, accel g gravity-positive, mag uT): still 10 s, then 20 s turning."""
    rng = np.random.default_rng(11)
    t = np.arange(int(30 * RATE)) / RATE
    moving = np.clip(t - STILL_S, 0.0, None)
    R = sf.NED.matrix(30.0 * np.sin(2 * np.pi * 0.4 * moving), 20.0 * np.sin(2 * np.pi * 0.3 * moving),
                      40.0 + 90.0 * np.sin(2 * np.pi * 0.1 * moving))
    step = sf.rotvec_from_matrix(R[1:] @ np.swapaxes(R[:-1], -1, -2))  # rotation from k-1 to k, sensor axes
    gyro = np.concatenate([np.zeros((1, 3)), step * RATE]) + BIAS + rng.normal(scale=0.05, size=(t.size, 3))
    accel = R @ np.array([0.0, 0.0, 1.0]) + rng.normal(scale=0.002, size=(t.size, 3))
    mag = R @ FIELD_NED + rng.normal(scale=0.2, size=(t.size, 3))
    return t, gyro, accel, mag


@pytest.mark.parametrize("offline", [False, True], ids=["online", "offline"])
@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID], ids=lambda f: f.name)
def test_rest_is_flagged_while_still_and_not_while_moving(frame, offline):
    t, gyro, accel, mag = still_then_moving()
    if frame is sf.ANDROID:  # ENU axes, acceleration-positive
        enu = lambda v: np.stack([v[:, 1], v[:, 0], -v[:, 2]], axis=1)  # noqa: E731
        gyro, accel, mag = enu(gyro), -enu(accel), enu(mag)
    res = frame.fuse(gyro, accel, mag, rate_hz=RATE, offline=offline, **UNITS)
    assert res.rest.shape == (t.size,) and res.rest.dtype == bool
    # still: flagged from VQF's 1.5 s minimum (plus its 0.5 s filter) to the end of the still part
    assert res.rest[(t > 2.5) & (t < STILL_S - 0.5)].all()
    # moving (the turn reaches several deg/s within a few tenths of a second): never at rest
    assert not res.rest[t > STILL_S + 1.0].any()
    if not offline:
        assert not res.rest[t < 1.4].any()  # online: not before restMinT has passed
    # the bias estimated at rest is the simulated one, in the frame's axes and deg/s
    expected = BIAS if frame is sf.NED else np.array([BIAS[1], BIAS[0], -BIAS[2]])
    k = int((STILL_S - 0.5) * RATE)
    np.testing.assert_allclose(res.gyro_bias[k], expected, atol=0.03)


def test_stream_rest_flags_equal_the_whole_run():
    t, gyro, accel, mag = still_then_moving()
    whole = sf.NED.fuse(gyro, accel, mag, rate_hz=RATE, **UNITS)
    stream = sf.FusionStream(sf.NED, rate_hz=RATE, **UNITS)
    parts = [stream.update(gyro[s:s + 333], accel[s:s + 333], mag[s:s + 333]).rest for s in range(0, t.size, 333)]
    np.testing.assert_array_equal(np.concatenate(parts), whole.rest)
    assert whole.rest.any() and not whole.rest.all()
