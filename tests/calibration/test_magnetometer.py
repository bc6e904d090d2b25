"""Magnetometer calibration: synthetic ellipsoids with known truth, invariances, refusals, real data."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from sensorframes.calibration.magnetometer import (
    COVERAGE_AZIMUTH_SECTORS,
    COVERAGE_TILT_BANDS,
    MagCalibration,
    calibrate_magnetometer,
    field_directions_coverage,
)

B_TRUE = 48.0  # uT
V_TRUE = np.array([12.0, -30.0, 5.0])
# a symmetric positive definite soft-iron correction, deliberately not of unit determinant
S_TRUE = np.array([[1.15, 0.08, -0.05], [0.08, 0.92, 0.06], [-0.05, 0.06, 1.04]]) * 1.3
EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"


def unit_directions(n, rng):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def raw_readings(u, soft=S_TRUE, offset=V_TRUE, field=B_TRUE, noise=0.05, rng=None):
    """The calibrated truth is field * u; the sensor reads inv(W_true) @ (field * u) + offset (+ noise)."""
    raw = (field * u) @ np.linalg.inv(soft).T + offset
    if noise:
        raw = raw + rng.normal(scale=noise, size=raw.shape)
    return raw


def expected(soft=S_TRUE, field=B_TRUE):
    # W (m - V) = W inv(S) (B u) must have length B' for all u: W = (B'/B) S; det(W) = 1 fixes
    # B'/B = det(S)^(-1/3).
    k = np.cbrt(np.linalg.det(soft))
    return soft / k, field / k


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(20240611)


@pytest.fixture(scope="module")
def ellipsoid_data(rng):
    return raw_readings(unit_directions(3000, rng), rng=rng)


def test_recovers_offset_soft_iron_and_field(ellipsoid_data):
    cal = calibrate_magnetometer(ellipsoid_data, model=10)
    w_exp, b_exp = expected()
    # noise 0.05 uT on 3000 samples: parameter errors are ~1e-3 uT; tolerances leave a factor ~20
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.02)
    np.testing.assert_allclose(cal.soft_iron, w_exp, atol=5e-4)
    assert cal.field == pytest.approx(b_exp, abs=0.02)
    assert np.linalg.det(cal.soft_iron) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(cal.soft_iron, cal.soft_iron.T)
    assert cal.model == 10 and cal.samples == 3000 and cal.dropped == 0 and cal.outliers == 0
    # fit error ~ 100 * noise / B = 0.1%; every direction visited
    assert 0.05 < cal.fit_error < 0.2
    assert cal.coverage > 0.97
    norms = np.linalg.norm(cal.apply(ellipsoid_data), axis=1)
    assert abs(norms.mean() - cal.field) < 0.01 and norms.std() < 0.1


def test_sample_order_does_not_matter(ellipsoid_data, rng):
    a = calibrate_magnetometer(ellipsoid_data)
    b = calibrate_magnetometer(ellipsoid_data[rng.permutation(len(ellipsoid_data))])
    np.testing.assert_array_equal(a.offset, b.offset)
    np.testing.assert_array_equal(a.soft_iron, b.soft_iron)
    assert a.field == b.field


def test_sample_order_does_not_matter_when_subsampled(rng):
    big = raw_readings(unit_directions(120_000, rng), rng=rng)  # above the 100,000-sample refinement limit
    a = calibrate_magnetometer(big, model=4)
    b = calibrate_magnetometer(big[::-1], model=4)
    np.testing.assert_array_equal(a.offset, b.offset)
    assert a.field == b.field and a.samples == b.samples == 120_000


@pytest.mark.parametrize("model", [4, 10])
def test_rotating_the_data_rotates_the_calibration(ellipsoid_data, rng, model):
    q = random_rotation(rng)
    data = ellipsoid_data if model == 10 else raw_readings(unit_directions(2000, rng), soft=np.eye(3), rng=rng)
    a = calibrate_magnetometer(data, model=model)
    b = calibrate_magnetometer(data @ q.T, model=model)
    np.testing.assert_allclose(b.offset, q @ a.offset, atol=1e-8)
    np.testing.assert_allclose(b.soft_iron, q @ a.soft_iron @ q.T, atol=1e-9)
    assert b.field == pytest.approx(a.field, abs=1e-9)


def test_model_4_on_sphere_data(rng):
    data = raw_readings(unit_directions(1000, rng), soft=np.eye(3), rng=rng)
    cal = calibrate_magnetometer(data, model=4)
    np.testing.assert_array_equal(cal.soft_iron, np.eye(3))
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.02)
    assert cal.field == pytest.approx(B_TRUE, abs=0.02)


def test_model_7_on_axis_aligned_data(rng):
    soft = np.diag([1.2, 0.85, 1.05])
    data = raw_readings(unit_directions(1500, rng), soft=soft, rng=rng)
    cal = calibrate_magnetometer(data, model=7)
    w_exp, b_exp = expected(soft)
    assert np.count_nonzero(cal.soft_iron - np.diag(np.diag(cal.soft_iron))) == 0
    np.testing.assert_allclose(cal.soft_iron, w_exp, atol=5e-4)
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.02)
    assert cal.field == pytest.approx(b_exp, abs=0.02)


def test_smaller_model_fits_ellipsoid_data_worse(ellipsoid_data):
    errors = [calibrate_magnetometer(ellipsoid_data, model=m).fit_error for m in (4, 7, 10)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] > 10 * errors[2]


def disturbed(data, rng, share=0.05):
    """5% of the samples get a large extra field (a nearby magnet or a passing vehicle)."""
    out = data.copy()
    idx = rng.choice(len(data), int(share * len(data)), replace=False)
    out[idx] += rng.normal(size=(idx.size, 3)) * 25.0 + np.array([20.0, 0.0, 0.0])
    return out, idx


def test_robust_fit_ignores_disturbances(ellipsoid_data, rng):
    bad, idx = disturbed(ellipsoid_data, rng)
    cal = calibrate_magnetometer(bad)
    w_exp, b_exp = expected()
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.05)
    np.testing.assert_allclose(cal.soft_iron, w_exp, atol=1e-3)
    assert cal.field == pytest.approx(b_exp, abs=0.05)
    assert 0.8 * idx.size <= cal.outliers <= idx.size + 10
    # the same data without robust weights is dragged (or not an ellipsoid at all)
    try:
        plain = calibrate_magnetometer(bad, robust=False)
    except ValueError:
        return
    assert np.max(np.abs(plain.offset - V_TRUE)) > 0.3


def test_drops_non_finite_rows_and_counts_them(ellipsoid_data):
    data = ellipsoid_data.copy()
    data[[3, 10, 500], [0, 2, 1]] = [np.nan, np.inf, -np.inf]
    cal = calibrate_magnetometer(data)
    assert cal.dropped == 3 and cal.samples == len(data) - 3
    ref = calibrate_magnetometer(np.delete(ellipsoid_data, [3, 10, 500], axis=0))
    np.testing.assert_array_equal(cal.offset, ref.offset)


def test_refuses_too_few_samples(ellipsoid_data):
    with pytest.raises(ValueError, match="too few samples.*need at least 100.*figure-eights"):
        calibrate_magnetometer(ellipsoid_data[:99], model=10)
    sphere = raw_readings(unit_directions(40, np.random.default_rng(5)), soft=np.eye(3), rng=np.random.default_rng(6))
    assert calibrate_magnetometer(sphere, model=4).samples == 40  # 10 per parameter is enough
    data = ellipsoid_data[:150].copy()
    data[:60, 0] = np.nan
    with pytest.raises(ValueError, match="90 finite.*60 non-finite rows dropped"):
        calibrate_magnetometer(data, model=10)


def test_refuses_a_ring_of_directions(rng):
    # rotation about the sensor z axis only: the field direction sweeps a cone, the readings a circle
    phi = rng.uniform(0, 2 * np.pi, 2000)
    u = np.stack([np.cos(phi) * 0.6, np.sin(phi) * 0.6, np.full_like(phi, -0.8)], axis=1)
    data = raw_readings(u, rng=rng)
    for model in (4, 7, 10):
        with pytest.raises(ValueError, match="do not determine.*close to a plane.*figure-eights"):
            calibrate_magnetometer(data, model=model)


def test_a_patch_of_directions_is_refused_or_fitted_well_never_garbage(rng):
    u = unit_directions(12000, rng)
    cap = u[u[:, 2] > 0.5]  # a 60-degree cap: a quarter of the sphere of directions
    for noise in (0.05, 0.5, 2.0):
        data = raw_readings(cap, soft=np.eye(3), rng=rng, noise=noise)
        for model in (7, 10):
            try:
                cal = calibrate_magnetometer(data, model=model)
            except ValueError as exc:
                assert "do not determine" in str(exc) and "figure-eights" in str(exc)
                continue
            np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.5)  # fitted: then close to the truth
            np.testing.assert_allclose(cal.soft_iron, np.eye(3), atol=0.01)
    data = raw_readings(cap, soft=np.eye(3), rng=rng)
    cal = calibrate_magnetometer(data, model=4)  # the sphere is always determined
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.1)
    assert 0.2 < cal.coverage < 0.3
    with pytest.raises(ValueError, match="below min_coverage"):
        calibrate_magnetometer(data, model=4, min_coverage=0.5)


def test_a_small_cap_determines_the_sphere_to_its_noise_or_is_refused():
    """A 25-degree cap of directions (8% of the cells) with 0.3 uT of noise: the sphere's largest standard
    error is about 1.7% of the spread, within model 4's 3% (not the 1% of models 7 and 10), and the fit
    lands within 0.5 uT of the known offset and field. A 20-degree cap with 0.5 uT of noise is refused."""
    rng = np.random.default_rng(20240611)
    u = unit_directions(40000, rng)
    cap = u[u[:, 2] > np.cos(np.radians(25.0))][:2000]
    cal = calibrate_magnetometer(raw_readings(cap, soft=np.eye(3), rng=rng, noise=0.3), model=4)
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.5)
    assert abs(cal.field - B_TRUE) < 0.5 and cal.coverage < 0.1
    small = u[u[:, 2] > np.cos(np.radians(20.0))][:2000]
    with pytest.raises(ValueError, match=r"standard error is .* \(at most 3%\)"):
        calibrate_magnetometer(raw_readings(small, soft=np.eye(3), rng=rng, noise=0.5), model=4)


def test_refuses_a_surface_that_is_not_an_ellipsoid(rng):
    t, a = rng.uniform(-1.2, 1.2, 2000), rng.uniform(0, 2 * np.pi, 2000)
    hyperboloid = np.stack([np.cosh(t) * np.cos(a), np.cosh(t) * np.sin(a), np.sinh(t)], axis=1) * 40.0
    with pytest.raises(ValueError, match="not an ellipsoid"):
        calibrate_magnetometer(hyperboloid + rng.normal(scale=0.05, size=hyperboloid.shape), model=10)


def test_refuses_implausible_soft_iron(rng):
    soft = np.diag([3.0, 1.0, 0.25])  # condition number 12 > 10
    data = raw_readings(unit_directions(2000, rng), soft=soft, rng=rng)
    with pytest.raises(ValueError, match="implausible soft iron: condition number 12"):
        calibrate_magnetometer(data, model=10)


def test_field_range_and_units(rng):
    u = unit_directions(1000, rng)
    nanotesla = raw_readings(u, soft=np.eye(3), offset=V_TRUE * 1000, field=48_000.0, noise=50.0, rng=rng)
    with pytest.raises(ValueError, match="outside the plausible geomagnetic range.*units"):
        calibrate_magnetometer(nanotesla, model=4)  # read as uT: 48,000 uT
    cal = calibrate_magnetometer(nanotesla, model=4, units="nT")
    assert cal.field == pytest.approx(48_000.0, rel=1e-3) and cal.units == "nT"
    gauss = raw_readings(u, soft=np.eye(3), offset=V_TRUE / 100, field=0.48, noise=0.0005, rng=rng)
    assert calibrate_magnetometer(gauss, model=4, units="G").field == pytest.approx(0.48, rel=1e-3)
    with pytest.raises(ValueError, match="outside the plausible"):
        calibrate_magnetometer(raw_readings(u, soft=np.eye(3), field=5.0, noise=0.01, rng=rng), model=4)


def test_refuses_bad_arguments(ellipsoid_data):
    with pytest.raises(ValueError, match="model must be 4, 7 or 10"):
        calibrate_magnetometer(ellipsoid_data, model=9)
    with pytest.raises(ValueError, match="units"):
        calibrate_magnetometer(ellipsoid_data, units="T")
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        calibrate_magnetometer(ellipsoid_data[:, :2])
    with pytest.raises(ValueError, match="identical"):
        calibrate_magnetometer(np.tile([1.0, 2.0, 3.0], (200, 1)))


def test_json_round_trip(ellipsoid_data):
    cal = calibrate_magnetometer(ellipsoid_data)
    text = json.dumps(cal.to_dict())
    back = MagCalibration.from_dict(json.loads(text))
    np.testing.assert_array_equal(back.offset, cal.offset)
    np.testing.assert_array_equal(back.soft_iron, cal.soft_iron)
    for name in ("field", "fit_error", "coverage", "model", "samples", "dropped", "outliers", "units"):
        assert getattr(back, name) == getattr(cal, name)
    np.testing.assert_array_equal(back.apply(ellipsoid_data), cal.apply(ellipsoid_data))


def test_exports_match_their_written_conventions(ellipsoid_data):
    cal = calibrate_magnetometer(ellipsoid_data)
    m = ellipsoid_data[:50]
    ours = cal.apply(m)
    s, h = cal.as_fusion()  # x-io Fusion: calibrated = S (u - h), column vectors
    np.testing.assert_allclose(np.array([s @ (row - h) for row in m]), ours, atol=1e-12)
    a, b = cal.as_magcal()  # MATLAB magcal: C = (D - b) A, row vectors
    np.testing.assert_allclose((m - b) @ a, ours, atol=1e-12)
    v, inv_w = cal.as_nxp()  # NXP: calibrated = invW (m - V); NXP's fW = inv(invW) maps back
    np.testing.assert_allclose(np.array([inv_w @ (row - v) for row in m]), ours, atol=1e-12)
    np.testing.assert_allclose(ours @ np.linalg.inv(inv_w).T + v, m, atol=1e-10)
    s[0, 0] = 99.0  # exports are copies
    assert cal.soft_iron[0, 0] != 99.0


def test_apply_shapes_and_never_in_place(ellipsoid_data):
    cal = calibrate_magnetometer(ellipsoid_data)
    batch = ellipsoid_data[:30].reshape(2, 5, 3, 3).swapaxes(2, 3).copy()  # (2, 5, 3, 3): last axis xyz
    before = batch.copy()
    out = cal.apply(batch)
    assert out.shape == batch.shape
    np.testing.assert_array_equal(batch, before)
    assert not np.shares_memory(out, batch)
    np.testing.assert_allclose(out[1, 2, 0], cal.soft_iron @ (batch[1, 2, 0] - cal.offset), atol=1e-12)
    assert cal.apply(list(ellipsoid_data[0])).shape == (3,)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        cal.apply(np.zeros((4, 2)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.field = 1.0
    with pytest.raises(ValueError):
        cal.offset[0] = 0.0  # read-only arrays


def test_coverage_grid():
    cells = COVERAGE_TILT_BANDS * COVERAGE_AZIMUTH_SECTORS
    assert field_directions_coverage([[0.0, 0.0, 1.0]] * 5) == 1 / cells
    # one vector at the centre of every cell: z band centres times azimuth sector centres
    z = (np.arange(COVERAGE_TILT_BANDS) + 0.5) / COVERAGE_TILT_BANDS * 2 - 1
    az = (np.arange(COVERAGE_AZIMUTH_SECTORS) + 0.5) / COVERAGE_AZIMUTH_SECTORS * 2 * np.pi
    zz, aa = np.meshgrid(z, az)
    rho = np.sqrt(1 - zz**2)
    grid = np.stack([rho * np.cos(aa), rho * np.sin(aa), zz], axis=-1).reshape(-1, 3)
    assert field_directions_coverage(grid * 40.0) == 1.0
    assert field_directions_coverage(grid[grid[:, 2] > 0]) == 0.5


def test_real_recording_excerpt():
    mag = np.loadtxt(EXCERPT, delimiter=",", skiprows=1, usecols=(7, 8, 9))
    raw = np.linalg.norm(mag, axis=1)
    cal = calibrate_magnetometer(mag, model=4)
    norms = np.linalg.norm(cal.apply(mag), axis=1)
    assert norms.std() / norms.mean() < raw.std() / raw.mean()
    assert 25.0 < cal.field < 65.0  # a geomagnetic field strength
    # the recording is mostly flat (headings turned, little tilt): about a tenth of the directions,
    # too few for the soft-iron models, which are refused rather than guessed
    assert cal.coverage < 0.2
    for model in (7, 10):
        with pytest.raises(ValueError, match="do not determine|not an ellipsoid"):
            calibrate_magnetometer(mag, model=model)


def test_hand_held_coverage_determines_the_full_model(rng):
    """Tilts within +-60 degrees at every heading (a careful hand-held recording) recover a known distortion."""
    t = np.arange(20000) / 100.0
    roll = 60 * np.sin(2 * np.pi * 0.05 * t) * np.sin(2 * np.pi * 0.013 * t)
    pitch = 60 * np.sin(2 * np.pi * 0.031 * t + 1)
    yaw = np.mod(7 * t, 360)
    cr, sr, cp, sp, cy, sy = (f(np.radians(a)) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    # the field (66 degrees of dip) in sensor axes, NED Rx(roll) Ry(pitch) Rz(yaw) written out
    h, z = B_TRUE * np.cos(np.radians(66)), B_TRUE * np.sin(np.radians(66))
    x1, y1 = cy * h, -sy * h
    x2, z2 = cp * x1 - sp * z, sp * x1 + cp * z
    y3, z3 = cr * y1 + sr * z2, -sr * y1 + cr * z2
    field = np.stack([x2, y3, z3], -1)
    u = field / B_TRUE
    soft = np.array([[1.08, 0.04, -0.02], [0.04, 0.93, 0.03], [-0.02, 0.03, 1.0]])
    cal = calibrate_magnetometer(raw_readings(u, soft=soft, rng=rng, noise=0.4), model=10)
    w, b = expected(soft)
    np.testing.assert_allclose(cal.offset, V_TRUE, atol=0.3)
    np.testing.assert_allclose(cal.soft_iron, w, atol=0.005)
    np.testing.assert_allclose(cal.field, b, rtol=0.005)


# -- issue 34, item 25: the fit's options are refused by name -------------------------------------------------


@pytest.mark.parametrize("option, value, error, message", [
    ("min_coverage", -1.0, ValueError, r"min_coverage must be a finite number in \[0, 1\]"),
    ("min_coverage", float("nan"), ValueError, "min_coverage"),
    ("min_coverage", 1.5, ValueError, "min_coverage"),
    ("min_coverage", "0.5", TypeError, "min_coverage"),
    ("max_iterations", 0, ValueError, "max_iterations must be a whole number >= 1"),
    ("max_iterations", 2.5, TypeError, "max_iterations"),
    ("max_iterations", True, TypeError, "max_iterations"),
    ("field_range", (100.0, 10.0), ValueError, r"field_range\[1\]"),
    ("field_range", (0.0, 10.0), ValueError, r"field_range\[0\]"),
    ("field_range", 50.0, TypeError, "field_range"),
    ("robust", "yes", TypeError, "robust"),
])
def test_finding_34_25_fit_options_out_of_range_are_refused_by_name(option, value, error, message):
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    mag = 48.0 * d / np.linalg.norm(d, axis=1, keepdims=True) + [10.0, -5.0, 3.0]  # a sphere: determined
    with pytest.raises(error, match=message):
        calibrate_magnetometer(mag, 4, **{option: value})
    assert calibrate_magnetometer(mag, 4, max_iterations=1, min_coverage=0.0).model == 4  # the bounds hold
