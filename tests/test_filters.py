"""lpf_orientation against the reference recipe (NOTES, ``fLPFOrientationQuaternion``, steps 1-5).

The expected values are the recipe written out here one sample at a time with NumPy, independently
of the library's loops; the step quaternions are Hamilton products written out from the definition.
"""

import numpy as np
import pytest

import sensorframes as sf


def _hamilton(a, b):
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array([
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    ])


def _unit(q):
    q = np.asarray(q, float) / np.linalg.norm(q)
    return -q if q[0] < 0 else q


def _lpf_recipe(qs, lpf, dt, gain="notes"):
    """NOTES steps 1-5, sample by sample; ``gain="sqrt"`` is the old (wrong) gain, for contrast."""
    L = _unit(qs[0])
    out, rates = [L], [np.zeros(3)]
    for q in qs[1:]:
        d = _hamilton(L * [1, -1, -1, -1], _unit(q))  # 1. conj(L) q
        if d[0] < 0:  # the same rotation, the shorter way round
            d = -d
        if gain == "notes":
            k = min(1.0, lpf + 0.75 * (1.0 - d[0]))  # 2.
        else:
            k = lpf + (1 - lpf) * np.sqrt(abs(1 - d[0] ** 2))
        v = k * d[1:]  # 3.
        step = np.concatenate([[np.sqrt(max(0.0, 1.0 - v @ v))], v])
        s = np.linalg.norm(v)  # 4. rotation vector (deg) / dt: axis * angle
        angle = np.degrees(2 * np.arctan2(s, step[0]))
        rates.append(v / s * angle / dt if s > 0 else np.zeros(3))
        L = _unit(_hamilton(L, step))  # 5.
        out.append(L)
    return np.array(out), np.array(rates)


def _random_walk(n, seed, step_deg=8.0):
    rng = np.random.default_rng(seed)
    steps = sf.quaternion_from_rotvec(rng.normal(scale=step_deg, size=(n, 3)))
    q = [np.array([1.0, 0, 0, 0])]
    for s in steps[1:]:
        q.append(sf.quat_multiply(q[-1], s))
    q = np.array(q)
    return q * np.where(rng.random(n) < 0.3, -1.0, 1.0)[:, None]  # random signs: same orientations


def test_lpf_orientation_properties():
    q = _random_walk(60, 2)
    # constant input: constant output, zero rate
    const = np.tile(sf.NED.quaternion(10.0, 20.0, 30.0), (50, 1))
    out, omega = sf.lpf_orientation(const, 0.1, 0.02)
    np.testing.assert_allclose(out, const, atol=1e-15)
    np.testing.assert_allclose(omega, 0.0, atol=1e-12)
    # lpf = 1 tracks the input exactly; the rate is the step's rotation vector / dt
    out, omega = sf.lpf_orientation(q, 1.0, 0.5)
    np.testing.assert_allclose(out, sf.quat_normalize(q), atol=1e-12)
    steps = sf.quat_conj_multiply(q[:-1], q[1:])
    np.testing.assert_allclose(omega[1:], sf.rotvec_from_quaternion(steps) / 0.5, atol=1e-9)
    # a slow constant rotation: the filter lags but its rate converges to the true rate
    t = np.arange(400) * 0.01
    slow = sf.NED.quaternion(0.0, 0.0, 5.0 * t)  # 5 deg/s about z
    out, omega = sf.lpf_orientation(slow, 0.05, 0.01)
    np.testing.assert_allclose(omega[-1], [0.0, 0.0, 5.0], atol=1e-6)
    lag = sf.NED.angles_from_quaternion(out[-1]).yaw
    assert 5.0 * t[-1] - 2.0 < lag < 5.0 * t[-1] - 0.5  # ~ (1 - lpf) / lpf samples of lag


def test_lpf_orientation_batches_chunks_and_bad_samples():
    a, b = _random_walk(40, 3), _random_walk(40, 4)
    out, omega = sf.lpf_orientation(np.stack([a, b], axis=1), 0.2, 0.01)
    for k, stream in enumerate((a, b)):
        oq, ow = sf.lpf_orientation(stream, 0.2, 0.01)
        np.testing.assert_allclose(out[:, k], oq, atol=1e-15)
        np.testing.assert_allclose(omega[:, k], ow, atol=1e-12)
    # chunked with ``initial`` gives the same stream
    first, _ = sf.lpf_orientation(a[:15], 0.2, 0.01)
    second, w2 = sf.lpf_orientation(a[15:], 0.2, 0.01, initial=first[-1])
    np.testing.assert_allclose(np.concatenate([first, second]), sf.lpf_orientation(a, 0.2, 0.01)[0], atol=1e-13)
    # a bad sample is NaN and skipped
    bad = a.copy()
    bad[10] = np.nan
    out, omega = sf.lpf_orientation(bad, 0.2, 0.01)
    assert np.isnan(out[10]).all() and np.isnan(omega[10]).all()
    assert np.isfinite(out[11:]).all()
    skipped = sf.lpf_orientation(np.delete(a, 10, axis=0), 0.2, 0.01)[0]
    np.testing.assert_allclose(out[11:], skipped[10:], atol=1e-13)
    assert sf.lpf_orientation(a.astype(np.float32), 0.2, 0.01)[0].dtype == np.float32
    for kwargs in ({"lpf": 0.0, "dt": 0.01}, {"lpf": 1.5, "dt": 0.01}, {"lpf": 0.5, "dt": 0.0}):
        with pytest.raises(ValueError):
            sf.lpf_orientation(a, **kwargs)
    with pytest.raises(ValueError, match="q"):
        sf.lpf_orientation(a[0], 0.5, 0.01)


@pytest.mark.parametrize("lpf", [0.05, 0.3, 1.0])
def test_lpf_orientation_matches_the_notes_recipe_sample_by_sample(lpf):
    q = _random_walk(120, 1, step_deg=20.0)
    out, omega = sf.lpf_orientation(q, lpf, 0.01)
    want_q, want_w = _lpf_recipe(q, lpf, 0.01)
    np.testing.assert_allclose(out, want_q, atol=1e-12)
    np.testing.assert_allclose(omega, want_w, atol=1e-8)
    assert (out[:, 0] >= 0).all()
    # several streams (the vectorised path) give the same numbers
    many, omegas = sf.lpf_orientation(np.stack([q, q[::-1]], axis=1), lpf, 0.01)
    np.testing.assert_allclose(many[:, 0], out, atol=1e-13)
    np.testing.assert_allclose(omegas[:, 0], omega, atol=1e-9)
    np.testing.assert_allclose(many[:, 1], _lpf_recipe(q[::-1], lpf, 0.01)[0], atol=1e-12)


def test_lpf_gain_is_linear_in_one_minus_d0_not_a_square_root():
    # 20-degree steps: the old gain lpf + (1 - lpf) sqrt(1 - d0²) is ~0.22 at lpf 0.05, the NOTES
    # gain lpf + 0.75 (1 - d0) ~0.06: the two filters part by far more than the tolerance
    q = _random_walk(60, 5, step_deg=20.0)
    out, omega = sf.lpf_orientation(q, 0.05, 0.02)
    notes_q, notes_w = _lpf_recipe(q, 0.05, 0.02)
    sqrt_q, sqrt_w = _lpf_recipe(q, 0.05, 0.02, gain="sqrt")
    np.testing.assert_allclose(out, notes_q, atol=1e-12)
    np.testing.assert_allclose(omega, notes_w, atol=1e-8)
    assert np.abs(out - sqrt_q).max() > 1e-2
    # a big step saturates the gain at 1: the filter jumps to the sample
    # (lpf 0.5, 160 degrees: d0 = cos 80 = 0.17, 0.5 + 0.75 * 0.83 > 1)
    big = np.array([[1.0, 0, 0, 0], sf.NED.quaternion(0.0, 0.0, 160.0)])
    out, omega = sf.lpf_orientation(big, 0.5, 0.5)
    np.testing.assert_allclose(out[1], big[1], atol=1e-12)
    np.testing.assert_allclose(omega[1], [0.0, 0.0, 320.0], atol=1e-9)


def test_lpf_orientation_empty_input():
    for shape in ((0, 4), (0, 3, 4)):
        out, omega = sf.lpf_orientation(np.zeros(shape), 0.2, 0.01)
        assert out.shape == shape and omega.shape == shape[:-1] + (3,)
    out, _ = sf.lpf_orientation(np.zeros((0, 4), np.float32), 0.2, 0.01, initial=[1.0, 0, 0, 0])
    assert out.shape == (0, 4) and out.dtype == np.float32


def test_lpf_orientation_late_start_and_bad_initial():
    a = _random_walk(30, 6)
    bad = a.copy()
    bad[:3] = 0.0  # zero quaternions: NaN, and the filter starts at sample 3
    out, omega = sf.lpf_orientation(bad, 0.2, 0.01)
    assert np.isnan(out[:3]).all() and np.isnan(omega[:3]).all()
    np.testing.assert_allclose(out[3:], _lpf_recipe(a[3:], 0.2, 0.01)[0], atol=1e-12)
    np.testing.assert_array_equal(omega[3], 0.0)
    # the same through the vectorised path, and with a non-finite ``initial``
    many, _ = sf.lpf_orientation(np.stack([bad, a], axis=1), 0.2, 0.01, initial=[[np.nan] * 4, a[0]])
    np.testing.assert_allclose(many[3:, 0], out[3:], atol=1e-13)
    one, _ = sf.lpf_orientation(bad, 0.2, 0.01, initial=[np.nan] * 4)
    np.testing.assert_allclose(one[3:], out[3:], atol=1e-15)
