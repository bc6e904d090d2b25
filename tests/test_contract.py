"""The bad-input contract (docs/contract.md), fuzzed with hypothesis.

Short profile in CI; the long one: ``HYPOTHESIS_PROFILE=long pytest tests/test_contract.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_rotations, unit_quaternions
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import sensorframes as sf
from sensorframes import is_rotation, orthonormalize

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8]

special = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 5e-324, -5e-324, 1e-310, 1e-300, 1e300, -1e300, 1.7e308,
                           np.nan, np.inf, -np.inf, 90.0, -90.0, 180.0, -180.0, 360.0])
any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True), special)
float_dtypes = st.sampled_from([np.float64, np.float32])


def _cast(arr_dtype):
    arr, dtype = arr_dtype
    with np.errstate(over="ignore"):
        return arr.astype(dtype)


def arrays_ending_in(*trailing, elements=any_float):
    """float64 or float32 arrays of shape (lead..., *trailing), lead of 0 to 2 axes of 0 to 4."""
    lead = hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=4)
    arrays = lead.flatmap(lambda shape: hnp.arrays(np.float64, shape + trailing, elements=elements))
    return st.tuples(arrays, float_dtypes).map(_cast)


def in_range(f, a):
    lo_hi = {"ned": {"roll": (-180, 180), "pitch": (-90, 90.0001)},
             "android": {"roll": (-90, 90.0001), "pitch": (-180, 180)},
             "win8": {"roll": (-90, 90), "pitch": (-180, 180)}}[f.name]
    ok = np.ones(np.shape(a.roll), dtype=bool)
    for name, (lo, hi) in lo_hi.items():
        v = getattr(a, name)
        ok &= (v >= lo) & (v < hi)
    for v in (a.yaw, a.compass):
        ok &= (v >= 0) & (v < 360)
    ok &= (a.tilt >= 0) & (a.tilt <= 180)
    return ok


@given(arrays_ending_in(3, 3))
def test_angles_never_raise_and_nan_exactly_where_input_is_not_finite(R):
    finite = np.isfinite(R).all(axis=(-2, -1))
    for f in FRAMES:
        a = f.angles(R)
        for v in a:
            assert v.shape == R.shape[:-2]
            assert v.dtype == (np.float32 if R.dtype == np.float32 else np.float64)
            assert np.isnan(v[~finite]).all()
        # finite input: finite output in range, or NaN for values so large their products overflow
        with np.errstate(over="ignore"):
            sane = finite & (np.abs(R.astype(np.float64)).max(axis=(-2, -1), initial=0) < 1e150)
        assert in_range(f, a)[sane].all()
        assert all(np.isfinite(v[sane]).all() for v in a)
        series = R if R.ndim >= 3 else R[None]
        c = f.angles(series, continuous=True)
        assert all(np.isnan(v[~np.isfinite(series).all(axis=(-2, -1))]).all() for v in c)


@given(arrays_ending_in(4))
def test_quaternion_functions(q):
    finite = np.isfinite(q).all(axis=-1)
    nonzero = np.abs(q).max(axis=-1, initial=0) > 0
    valid = finite & nonzero
    R = sf.matrix_from_quaternion(q)
    assert np.isnan(R[~valid]).all()
    assert is_rotation(R[valid], tol=1e-5 if q.dtype == np.float32 else 1e-12).all()
    n = sf.quat_normalize(q)
    assert np.isnan(n[~valid]).all() and (n[valid][..., 0] >= 0).all()
    v = sf.rotvec_from_quaternion(q)
    assert np.isnan(v[~valid]).all()
    assert (np.linalg.norm(v[valid], axis=-1) <= 180 * (1 + 1e-6)).all()
    for f in FRAMES:
        a = f.angles_from_quaternion(q)
        assert np.isnan(a.roll[~valid]).all() and in_range(f, a)[valid].all()
    p = sf.quat_multiply(q, q)
    assert np.isnan(p[~finite]).all()


@given(arrays_ending_in(3))
def test_rotation_vectors(v):
    finite = np.isfinite(v).all(axis=-1)
    q = sf.quaternion_from_rotvec(v)
    assert np.isnan(q[~finite]).all()
    ok = q[finite]
    # huge finite vectors may overflow to NaN, never to a wrong finite quaternion
    fin = np.isfinite(ok).all(axis=-1)
    np.testing.assert_allclose(np.linalg.norm(ok[fin], axis=-1), 1, rtol=1e-5)


angle = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, 90.0, -90.0, 180.0, -180.0, 270.0, 360.0, -0.0]),
                  st.sampled_from([np.nan, np.inf, -np.inf]))


@given(angle, angle, angle)
def test_matrix_and_quaternion_from_angles(roll, pitch, yaw):
    finite = np.isfinite([roll, pitch, yaw]).all()
    for f in FRAMES:
        R, q = f.matrix(roll, pitch, yaw), f.quaternion(roll, pitch, yaw)
        if not finite:
            assert np.isnan(R).all() and np.isnan(q).all()
            continue
        assert is_rotation(R, tol=1e-12)
        a = f.angles(R)
        assert in_range(f, a)
        assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12  # round trip exact for valid input
        np.testing.assert_allclose(sf.matrix_from_quaternion(q), R, atol=1e-12)


def test_slightly_non_orthonormal_matrices_give_finite_angles():
    rng = np.random.default_rng(0)
    R = random_rotations(20000, seed=3)
    R = R + rng.uniform(-1e-3, 1e-3, R.shape)
    # push some right onto the asin domain edge: |R_xz| slightly above 1
    R[:100, 0, 2] = np.sign(R[:100, 0, 2]) * (1 + 1e-3)
    for f in FRAMES:
        for dtype in (np.float64, np.float32):
            a = f.angles(R.astype(dtype))
            assert in_range(f, a).all()
            assert all(np.isfinite(v).all() for v in a)


def test_is_rotation_and_orthonormalize():
    R = random_rotations(500, seed=8)
    assert is_rotation(R).all()
    assert not is_rotation(-R).any()  # reflections
    noisy = R + np.random.default_rng(1).normal(scale=1e-3, size=R.shape)
    assert not is_rotation(noisy).any()
    fixed = orthonormalize(noisy)
    assert is_rotation(fixed, tol=1e-12).all()
    # nearest: closer to the noisy matrix than the original rotation is
    assert (np.linalg.norm(fixed - noisy, axis=(1, 2)) <= np.linalg.norm(R - noisy, axis=(1, 2)) + 1e-15).all()
    np.testing.assert_allclose(orthonormalize(R), R, atol=1e-14)
    # the nearest rotation to a reflection is a proper rotation
    assert is_rotation(orthonormalize(-R), tol=1e-12).all()
    bad = np.stack([np.full((3, 3), np.nan), np.zeros((3, 3)), np.eye(3)])
    out = orthonormalize(bad)
    assert np.isnan(out[:2]).all() and np.array_equal(out[2], np.eye(3))
    assert not is_rotation(bad[:2]).any()


@pytest.mark.parametrize("call", [
    lambda: sf.NED.angles(np.zeros((4, 3))),
    lambda: sf.NED.angles(np.zeros(9)),
    lambda: sf.matrix_from_quaternion(np.zeros((2, 3))),
    lambda: sf.quaternion_from_rotvec(np.zeros((2, 4))),
    lambda: sf.quat_multiply(np.zeros((2, 4)), np.zeros((3, 4))),
    lambda: sf.NED.matrix(np.zeros(2), np.zeros(3), 0.0),
])
def test_wrong_shapes_raise_value_error_naming_the_shape(call):
    with pytest.raises(ValueError, match=r"shape"):
        call()


@pytest.mark.parametrize("value", [np.full((3, 3), "x"), np.eye(3, dtype=complex), np.eye(3, dtype=bool),
                                   np.array([[None] * 3] * 3)])
def test_non_numeric_dtypes_raise_type_error(value):
    with pytest.raises(TypeError):
        sf.NED.angles(value)
    with pytest.raises(TypeError):
        sf.quaternion_from_matrix(value)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_worst_reconstruction_over_fuzzed_valid_matrices(f):
    """Issue 6 item 4: below 1e-12 (float64) and 1e-5 (float32), run to run identical."""
    R = np.concatenate([random_rotations(50000, seed=21)] + [
        f.matrix(*np.random.default_rng(s).choice([-180, -90, 0, 90, 180], (3, 2000)).astype(float)) for s in (1, 2)])
    a = f.angles(R)
    assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12
    a32 = f.angles(R.astype(np.float32))
    assert np.abs(f.matrix(*a32[:3]).astype(np.float64) - R).max() < 1e-5
    again = f.angles(R)
    assert all(np.array_equal(x, y) for x, y in zip(a, again))


@given(unit_quaternions, st.integers(1, 7))
def test_chunk_size_independence(q, parts):
    assume(abs(q[0]) > 1e-3)
    R = sf.matrix_from_quaternion(q) @ sf.NED.matrix(0, np.linspace(-500, 500, 300), 0)
    whole = sf.NED.angles(R, continuous=True)
    prev, got = None, []
    for chunk in np.array_split(R, parts):
        a = sf.NED.angles(chunk, continuous=True, previous=prev)
        got.append(a.pitch)
        prev = (a.roll[-1], a.pitch[-1], a.yaw[-1])
    np.testing.assert_array_equal(np.concatenate(got), whole.pitch)


# -- issue 22 item 8: masked and complex arrays are refused at every public entry point ---------------
def _entry_points():
    """(name, call(wrap, n)) for every public function that takes arrays; ``wrap`` makes one argument masked
    or complex, ``n`` is the number of samples (0 to 5)."""
    from sensorframes import conventions
    from sensorframes.calibration import magnetometer as calibration
    from sensorframes.conventions import android, windows
    from sensorframes.conventions import scipy as sfs
    from sensorframes.inspection import inspect as inspection

    def v(n, k=3, value=1.0):
        return np.full((n, k), value)

    eye = lambda n: np.broadcast_to(np.eye(3), (n, 3, 3)).copy()  # noqa: E731
    q = lambda n: np.tile([1.0, 0, 0, 0], (n, 1))  # noqa: E731
    units = {"gyro_units": "deg/s", "accel_units": "g"}
    cal = sf.MagCalibration(np.zeros(3), np.eye(3), 40.0, 0.0, 1.0, 4, 100)
    return {
        "Frame.matrix": lambda w, n: sf.NED.matrix(w(np.zeros(n)), 0.0, 0.0),
        "Frame.quaternion": lambda w, n: sf.WIN8.quaternion(0.0, w(np.zeros(n)), 0.0),
        "Frame.angles": lambda w, n: sf.ANDROID.angles(w(eye(n))),
        "Frame.angles previous": lambda w, n: sf.NED.angles(eye(n), continuous=True, previous=(w(np.zeros(1)), 0, 0)),
        "Frame.angles_from_quaternion": lambda w, n: sf.NED.angles_from_quaternion(w(q(n))),
        "Frame.alternate": lambda w, n: sf.NED.alternate((0.0, w(np.zeros(n)), 0.0)),
        "Frame.alternate tilt": lambda w, n: sf.NED.alternate((0.0, 0.0, 0.0, 0.0, w(np.zeros(n)))),
        "Frame.ecompass": lambda w, n: sf.NED.ecompass(v(n), w(v(n))),
        "Frame.tilt_matrix": lambda w, n: sf.NED.tilt_matrix(w(v(n))),
        "Frame.mag_compass": lambda w, n: sf.NED.mag_compass(w(v(n))),
        "Frame.gravity_reading": lambda w, n: sf.NED.gravity_reading(w(eye(n))),
        "Frame.fuse": lambda w, n: sf.NED.fuse(v(n, value=0.0), w(v(n)), rate_hz=100, **units),
        "FusionStream.update": lambda w, n: sf.FusionStream(sf.NED, rate_hz=100, use_mag=False, **units).update(
            w(v(n, value=0.0)), v(n)),
        "quat_normalize": lambda w, n: sf.quat_normalize(w(q(n))),
        "quat_multiply": lambda w, n: sf.quat_multiply(q(n), w(q(n))),
        "quat_conj_multiply": lambda w, n: sf.quat_conj_multiply(w(q(n)), q(n)),
        "matrix_from_quaternion": lambda w, n: sf.matrix_from_quaternion(w(q(n))),
        "quaternion_from_matrix": lambda w, n: sf.quaternion_from_matrix(w(eye(n))),
        "rotvec_from_quaternion": lambda w, n: sf.rotvec_from_quaternion(w(q(n))),
        "rotvec_from_matrix": lambda w, n: sf.rotvec_from_matrix(w(eye(n))),
        "quaternion_from_rotvec": lambda w, n: sf.quaternion_from_rotvec(w(v(n))),
        "quaternion_from_rotvec scale": lambda w, n: sf.quaternion_from_rotvec(v(n), scale=w(np.ones(n))),
        "is_rotation": lambda w, n: sf.is_rotation(w(eye(n))),
        "orthonormalize": lambda w, n: sf.orthonormalize(w(eye(n))),
        "convert_vector": lambda w, n: sf.convert_vector(w(v(n)), sf.NED, "NWU", "magnetometer"),
        "convert_matrix": lambda w, n: sf.convert_matrix(w(eye(n)), sf.NED, sf.WIN8),
        "convert_quaternion": lambda w, n: sf.convert_quaternion(w(q(n)), sf.NED, sf.WIN8),
        "lpf_orientation": lambda w, n: sf.lpf_orientation(w(q(n)), 0.5, 0.01),
        "lpf_orientation initial": lambda w, n: sf.lpf_orientation(q(n), 0.5, 0.01, initial=w(q(1)[0])),
        "calibrate_magnetometer": lambda w, n: sf.calibrate_magnetometer(w(v(n)), model=4),
        "MagCalibration.apply": lambda w, n: cal.apply(w(v(n))),
        "field_directions_coverage": lambda w, n: calibration.field_directions_coverage(w(v(n))),
        "inspect_arrays accel": lambda w, n: sf.inspect_arrays(accel=w(v(n))),
        "inspect_arrays time": lambda w, n: sf.inspect_arrays(time=w(np.arange(n + 3.0))),
        "inspect_arrays quat": lambda w, n: sf.inspect_arrays(accel=v(n), quat=w(q(n))),
        "infer_gyroscope dt": lambda w, n: inspection.infer_gyroscope(v(n + 1), v(n + 1), w(np.full(n + 1, 0.01))),
        "android.get_rotation_matrix": lambda w, n: android.get_rotation_matrix(v(n), w(v(n))),
        "android.get_inclination": lambda w, n: android.get_inclination(w(eye(n))),
        "android.get_orientation": lambda w, n: android.get_orientation(w(eye(n))),
        "android.get_angle_change": lambda w, n: android.get_angle_change(eye(n), w(eye(n))),
        "android.quaternion_from_vector": lambda w, n: android.quaternion_from_vector(w(v(n, 4))),
        "android.rotation_matrix_from_vector": lambda w, n: android.rotation_matrix_from_vector(w(v(n))),
        "android.remap_coordinate_system": lambda w, n: android.remap_coordinate_system(w(eye(n)), "y", "-x"),
        "android.to_frame": lambda w, n: android.to_frame(w(eye(n))),
        "android.from_frame": lambda w, n: android.from_frame(w(eye(n))),
        "android.legacy_orientation": lambda w, n: android.legacy_orientation(w(eye(n))),
        "windows.orientation_sensor": lambda w, n: windows.orientation_sensor(w(eye(n))),
        "windows.from_orientation_sensor": lambda w, n: windows.from_orientation_sensor(w(q(n))),
        "windows.inclinometer": lambda w, n: windows.inclinometer(w(eye(n))),
        "scipy.to_scipy": lambda w, n: sfs.to_scipy(w(eye(max(n, 1)))),
        "scipy.angles_to_scipy": lambda w, n: sfs.angles_to_scipy(sf.NED, w(np.zeros(n)), 0.0, 0.0),
        "conventions.to_matrix": lambda w, n: conventions.to_matrix("windows", w(q(n)), "quaternion"),
        "conventions.from_matrix": lambda w, n: conventions.from_matrix("scipy", w(eye(n)), "quaternion"),
        "linear_acceleration": lambda w, n: sf.linear_acceleration(sf.NED, q(n), w(v(n)), accel_units="g"),
        "geomag.declination": lambda w, n: sf.geomag.declination(w(np.zeros(n)), 0.0, 0.0, 2026.0),
        "geomag.igrf_field": lambda w, n: sf.geomag.igrf_field(0.0, w(np.zeros(n)), 0.0, 2020.0),
    }


ENTRY_POINTS = _entry_points()
WRAPS = {"masked": lambda a: np.ma.masked_array(a, mask=np.zeros(np.shape(a), dtype=bool)),
         "complex": lambda a: np.asarray(a).astype(complex),
         "complex, zero imaginary part": lambda a: np.asarray(a) + 0j}


@pytest.mark.parametrize("name", list(ENTRY_POINTS))
@given(wrap=st.sampled_from(sorted(WRAPS)), n=st.integers(0, 5))
def test_masked_and_complex_arrays_are_refused_everywhere(name, wrap, n):
    """The contract: a masked array would lose its mask, a complex one its imaginary part. Never a result."""
    pytest.importorskip("scipy") if name.startswith("scipy") else None
    if name.startswith(("Frame.fuse", "FusionStream")):
        pytest.importorskip("vqf")
    if name.startswith("geomag"):
        pytest.importorskip("ppigrf" if "igrf" in name else "wmm")
    with pytest.raises(TypeError, match=r"masked array.*np\.ma\.filled|must hold real numbers, got dtype complex"):
        ENTRY_POINTS[name](WRAPS[wrap], n)


# -- issue 22 item 21: numeric parameters are one real number in range --------------------------------
PARAMETERS = {  # name: (call with that parameter, a valid value, the range as (low, high, low_open, high_open))
    "lpf": (lambda x: sf.lpf_orientation(np.tile([1.0, 0, 0, 0], (3, 1)), x, 0.01), 0.5, (0, 1, True, False)),
    "dt": (lambda x: sf.lpf_orientation(np.tile([1.0, 0, 0, 0], (3, 1)), 0.5, x), 0.01, (0, None, True, False)),
    "g": (lambda x: sf.NED.gravity_reading(np.eye(3), g=x), 9.81, (0, None, True, False)),
    "free_fall": (lambda x: sf.NED.ecompass([0, 0, 1.0], [20, 0, 40.0], free_fall=x), 0.1, (0, 1, False, True)),
    "min_horizontal": (lambda x: sf.ANDROID.mag_compass([20, 0, 40.0], min_horizontal=x), 1e-3, (0, 1, False, True)),
    "tol": (lambda x: sf.is_rotation(np.eye(3), tol=x), 1e-6, (0, None, False, False)),
    "rate_hz": (lambda x: sf.inspect_arrays(accel=np.tile([0, 0, 1.0], (10, 1)), rate_hz=x), 50.0,
                (0, None, True, False)),
}
not_a_number = st.one_of(st.text(max_size=5), st.booleans(), st.none(), st.complex_numbers(),
                         st.just(np.array([0.5, 0.5])), st.just(b"0.5"), st.just([0.5]), st.just(np.bool_(True)))


@pytest.mark.parametrize("name", list(PARAMETERS))
@given(value=not_a_number)
def test_a_parameter_that_is_not_a_real_number_is_a_type_error_naming_it(name, value):
    call, _, _ = PARAMETERS[name]
    assume(not (name == "rate_hz" and value is None))  # inspect_arrays: None is "no rate given"
    with pytest.raises(TypeError, match=name):
        call(value)


def _inside(x, low, high, low_open, high_open):
    ok = np.isfinite(x)
    if ok and low is not None:
        ok = x > low if low_open else x >= low
    if ok and high is not None:
        ok = x < high if high_open else x <= high
    return bool(ok)


@pytest.mark.parametrize("name", list(PARAMETERS))
@given(x=st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.sampled_from([0.0, 1.0, -0.0]),
                   st.integers(-3, 3), st.just(np.float32(0.5))))
def test_a_number_outside_its_range_is_a_value_error_naming_the_range(name, x):
    call, _, bounds = PARAMETERS[name]
    if _inside(float(x), *bounds):
        call(x)  # any number in range is taken
    else:
        with pytest.raises(ValueError, match=f"{name} must be a finite number"):
            call(x)


@pytest.mark.parametrize(("call", "words"), [
    (lambda: sf.lpf_orientation(np.tile([1.0, 0, 0, 0], (3, 1)), "0.5", 0.01), "lpf must be a real number"),
    (lambda: sf.lpf_orientation(np.tile([1.0, 0, 0, 0], (3, 1)), True, 0.01), "lpf must be a real number"),
    (lambda: sf.NED.gravity_reading(np.eye(3), g="1"), "g must be a real number"),
], ids=["lpf string", "lpf True", "g string"])
def test_the_parameters_the_attack_passed_are_refused(call, words):
    with pytest.raises(TypeError, match=words):
        call()
    with pytest.raises(ValueError, match="hemisphere must be one of 'north', 'south', got 'east'"):
        sf.inspect_arrays(accel=np.tile([0, 0, 1.0], (10, 1)), hemisphere="east")
    with pytest.raises(ValueError, match="time_unit must be one of 's', 'ms', 'us', 'ns'"):
        sf.inspect_arrays(time=np.arange(10.0), time_unit="seconds")


# -- issue 22 item 8: a matrix that is not a rotation has no quaternion ----------------------------------
def _rotation_error(R):
    """max |R Rᵀ - I| and det R, with NumPy's matmul and det (not the library's check)."""
    R = np.asarray(R, dtype=np.float64)
    with np.errstate(all="ignore"):
        err = np.abs(R @ np.swapaxes(R, -1, -2) - np.eye(3)).max(axis=(-2, -1), initial=0.0)
        det = np.linalg.det(R) if R.size else np.zeros(R.shape[:-2])
    return err, det


@given(arrays_ending_in(3, 3, elements=st.one_of(st.floats(-2, 2), special)))
def test_quaternion_from_matrix_is_nan_exactly_for_non_rotations(R):
    err, det = _rotation_error(R)
    assume(not (np.abs(err - sf.quaternion.ROTATION_TOL) < 1e-6).any())  # not on the boundary itself
    rotation = (err <= sf.quaternion.ROTATION_TOL) & (det > 0) & np.isfinite(R).all(axis=(-2, -1))
    q = sf.quaternion_from_matrix(R)
    assert q.shape == R.shape[:-2] + (4,) and q.dtype == R.dtype
    assert np.isnan(q[~rotation]).all()
    assert np.isfinite(q[rotation]).all()
    np.testing.assert_allclose(np.linalg.norm(q[rotation].astype(np.float64), axis=-1), 1, rtol=1e-5)
    assert np.isnan(sf.rotvec_from_matrix(R)[~rotation]).all()
    # within the tolerance: the quaternion of a rotation near R
    near = sf.matrix_from_quaternion(q[rotation]).astype(np.float64)
    assert (np.abs(near - R[rotation]).max(axis=(-2, -1), initial=0) < 0.05).all()
    np.testing.assert_array_equal(sf.is_rotation(R, tol=sf.quaternion.ROTATION_TOL), rotation)


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), -np.eye(3), np.diag([1.0, 1, -1]), 2 * np.eye(3),
                                 np.ones((3, 3)), np.diag([1.0, 1, 0]), np.eye(3) * 1.02],
                         ids=["zero", "minus identity", "reflection", "scaled", "ones", "singular", "2% scaled"])
def test_the_non_rotations_the_attack_converted_give_nan(bad):
    for R in (bad, bad.astype(np.float32)):
        assert np.isnan(sf.quaternion_from_matrix(R)).all()
        assert np.isnan(sf.windows.orientation_sensor(R)[0]).all()
    # the nearest rotation, when that is meant, has a quaternion
    fixed = sf.orthonormalize(bad)
    assert np.isfinite(sf.quaternion_from_matrix(fixed)).all() or not np.isfinite(fixed).all()


@given(unit_quaternions, st.floats(0, 1e-3), st.integers(0, 2**32 - 1))
def test_slightly_non_orthonormal_matrices_keep_their_quaternion(q, size, seed):
    """The contract's 1e-3-off matrices (and float32 rounding) are inside the tolerance."""
    R = sf.matrix_from_quaternion(q)
    noisy = R + np.random.default_rng(seed).uniform(-size, size, (3, 3))
    for M in (noisy, noisy.astype(np.float32)):
        out = sf.quaternion_from_matrix(M)
        assert np.isfinite(out).all()
        assert np.abs(sf.matrix_from_quaternion(out) - R).max() < 1e-2


# -- issue 22 item 8: huge angles are reduced in degrees, exactly, before radians --------------------------
def _remainder(x):
    """x mod 360 exactly (Python's Fraction), as a float: what an exact angle reduction gives."""
    from fractions import Fraction
    return float(Fraction(float(x)) % 360)


@given(st.one_of(st.floats(-1e300, 1e300), st.sampled_from([1e20, -1e20, 3.6e5 + 0.25, 1.7e308, 2.0**60])),
       st.sampled_from(FRAMES), st.integers(0, 2))
def test_huge_angles_give_the_matrix_of_their_exact_remainder(x, f, which):
    args = [10.0, 20.0, 30.0]
    args[which] = x
    reduced = list(args)
    reduced[which] = _remainder(x)
    np.testing.assert_allclose(f.matrix(*args), f.matrix(*reduced), atol=1e-12)
    np.testing.assert_allclose(sf.matrix_from_quaternion(f.quaternion(*args)), f.matrix(*reduced), atol=1e-12)
    a, b = f.alternate(args), f.alternate(reduced)
    np.testing.assert_allclose(np.cos(np.radians(np.array(a[:3], dtype=float) - np.array(b[:3], dtype=float))), 1,
                               atol=1e-12)


def test_ned_matrix_of_1e20_is_that_of_280():
    assert _remainder(1e20) == 280.0  # 1e20 is an exact integer: 1e20 mod 360 = 280
    np.testing.assert_array_equal(sf.NED.matrix(0, 1e20, 0), sf.NED.matrix(0, np.fmod(1e20, 360), 0))
    np.testing.assert_allclose(sf.NED.matrix(0, 1e20, 0), sf.NED.matrix(0, 280.0, 0), atol=0)
    np.testing.assert_allclose(sf.NED.matrix(np.float32(1e20), 0, 0), sf.NED.matrix(np.float32(_remainder(
        np.float32(1e20))), 0, 0), atol=0)
    assert sf.NED.angles(sf.NED.matrix(0, 1e20, 0)).pitch == pytest.approx(-80.0, abs=1e-12)  # 280 = -80 + 360


# -- issue 34: the field models everywhere on the globe, poles and absurd altitudes included -----------------
latitudes = st.one_of(st.floats(-90, 90), st.sampled_from([-90.0, 90.0, -89.9999, 89.9999, -89.999, 0.0]))
altitudes = st.one_of(st.floats(-2890, 1000), st.sampled_from([-1.0, 0.0, 850.0]))


@given(lat=latitudes, lon=st.floats(-1e4, 1e4), alt=altitudes, year=st.floats(2025.0, 2029.99))
def test_the_field_models_give_a_field_everywhere_or_refuse(lat, lon, alt, year):
    """WMM2025 and IGRF-14, two models fitted independently to the same field, give finite components at every
    place and altitude above the core, both poles included, of the same field (within 2% of |B|, 0.5 deg of
    dip) where the WMM is specified; the declination is NaN only where the horizontal field is below the
    blackout threshold."""
    import warnings

    pytest.importorskip("wmm")
    pytest.importorskip("ppigrf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sf.geomag.GeomagWarning)
        w = sf.geomag.field(lat, lon, alt, year)
        i = sf.geomag.igrf_field(lat, lon, alt, year)
    for f in (w, i):
        assert np.isfinite([f.north, f.east, f.down, f.total, f.inclination, f.horizontal]).all(), f
        assert np.isnan(f.declination) == (f.horizontal < sf.geomag.BLACKOUT_H_NT)
    if -1.0 <= alt <= 850.0:  # where the WMM is specified (deep down their small-scale terms part)
        assert abs(float(w.total) - float(i.total)) < 0.02 * float(i.total), (w, i)
        assert abs(float(w.inclination) - float(i.inclination)) < 0.5, (w, i)


@given(alt=st.one_of(st.floats(-1e6, -2890.01), st.just(-7000.0)), lat=latitudes)
def test_the_field_models_refuse_altitudes_inside_the_core(alt, lat):
    pytest.importorskip("wmm")
    pytest.importorskip("ppigrf")
    for call in (sf.geomag.field, sf.geomag.igrf_field):
        with pytest.raises(ValueError, match="core-mantle boundary"):
            call(lat, 0.0, alt, 2026.0)
