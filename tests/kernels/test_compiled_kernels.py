"""The Numba backend (kernels/compiled.py) against the readable NumPy kernels, and the backend registry.

The NumPy kernels are the specification: every compiled result is compared with the NumPy path's
result for the same input (random rotations over several compiled blocks, gimbal lock, outer
angles at their range edges, signed zeros, NaN and inf rows, tiny and huge scales, non-contiguous
views, float32), and with the plain-``math`` per-sample reference ``angles_one``. The compiled
``atan2`` is checked against libm's (``np.arctan2``) directly. The angle tests of the contract
suite (tests/test_contract.py) run here again with the numba backend forced.

Tolerances: float64 results agree to 1e-12 degrees (the issue's bound; both are within a few ulp
of libm's atan2), compared modulo 360 (a value 1 ulp below 360 on one side may be 0 on the
other), with NaN in the same samples and the same sign for every zero. float32: the NumPy path
computes in float32, the compiled one in float64 rounded once, so the bound is the NumPy path's
own float32 error, measured against the float64 angles of the same float32 matrices.

numba is compiled once per signature and cached (``cache=True``), so after the first run of the
suite on a machine the compiled code loads in well under a second.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import random_rotations

import sensorframes as sf
from sensorframes.kernels import backends
from sensorframes.kernels import euler as kernels

numba = pytest.importorskip("numba")
compiled = backends.compiled()

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8, sf.Frame("nwu", axes="NWU", accelerometer="acceleration")]
IDS = [f.name for f in FRAMES]
NAMES = ("outer", "middle", "yaw", "compass", "tilt")


@pytest.fixture
def use():
    """``use(name)`` sets the backend; the setting goes back to the environment's afterwards."""
    yield sf.set_backend
    sf.set_backend(None)


def _both(use, call, *args):
    use("numpy")
    expected = call(*args)
    use("numba")
    got = call(*args)
    return expected, got


def _assert_same(expected, got, tol=1e-12):
    for name, e, g in zip(NAMES, expected, got):
        e, g = np.asarray(e), np.asarray(g)
        assert e.shape == g.shape and e.dtype == g.dtype, name
        nan = np.isnan(e)
        assert np.array_equal(nan, np.isnan(g)), f"{name}: NaN in different samples"
        d = np.abs(np.mod(g[~nan].astype(np.float64) - e[~nan] + 180.0, 360.0) - 180.0)
        assert d.size == 0 or d.max() <= tol, f"{name}: differs by {d.max()} degrees"
        zero = (e == 0) & (g == 0)
        assert np.array_equal(np.signbit(e[zero]), np.signbit(g[zero])), f"{name}: sign of zero"


def _edge_matrices(frame) -> np.ndarray:
    """Gimbal lock, outer angles at their range edges, signed zeros, half turns."""
    rng = np.random.default_rng(3)
    n = 600
    outer = rng.choice([0.0, -0.0, 30.0, -150.0, 89.99999999, -89.99999999, 90.0, -90.0, 179.9999999, 180.0], n)
    middle = rng.choice([90.0, -90.0, 89.9999999, -89.9999999, 0.0, 180.0], n)
    yaw = rng.choice([0.0, -0.0, 1e-13, 359.9999999, 180.0, 45.0], n)
    roll, pitch = (outer, middle) if frame.outer == "roll" else (middle, outer)
    R = frame.matrix(roll, pitch, yaw)
    signed = np.array([np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]),
                       -np.eye(3) * np.array([1.0, 1.0, -1.0])])
    signed[:, np.eye(3) == 0] = -0.0  # every off-diagonal zero negative
    return np.concatenate([R, signed, np.abs(signed)])


def _awkward(R: np.ndarray) -> np.ndarray:
    """Rows with NaN and inf, zero matrices, and scales whose squares underflow or overflow."""
    R = R.copy()
    R[1, 0, 0] = np.nan
    R[4, 2, 2] = np.inf
    R[7, 1, 0] = -np.inf
    R[9] = 0.0
    R[10] *= 1e-160  # h < TINY: the careful path
    R[11] *= 1e-300
    R[12] *= 1e150
    R[13] = 5e-324 * np.sign(R[13])
    return R


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_matrix_angles_agree_with_the_numpy_kernels(frame, use):
    n = 3 * compiled.BLOCK + 17  # several blocks and a short last one
    R = np.concatenate([_awkward(random_rotations(n, seed=11)), _edge_matrices(frame)])
    expected, got = _both(use, frame.angles, R)
    _assert_same(expected, got)
    assert np.isnan(got.tilt).sum() == 3  # the three non-finite rows (a zero matrix gives finite angles)
    continuous = _both(use, lambda m: frame.angles(m, continuous=True), R)
    _assert_same(*continuous)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_non_contiguous_and_read_only_matrices(frame, use):
    R = _awkward(random_rotations(2 * compiled.BLOCK, seed=5))
    views = [R[::3], R.transpose(0, 2, 1).copy().transpose(0, 2, 1), R.reshape(8, -1, 3, 3)[:, ::2],
             np.broadcast_to(R[2], (50, 3, 3))]
    for view in views:
        assert not view.flags.c_contiguous or not view.flags.writeable
        _assert_same(*_both(use, frame.angles, view))
    # longer than one of the contiguous chunks the backend copies a non-contiguous input in
    long = np.empty((backends.CHUNK + 1000, 3, 4))[:, :, :3]
    long[:] = np.concatenate([_awkward(random_rotations(long.shape[0] // 2, seed=8))] * 2)
    _assert_same(*_both(use, frame.angles, long))
    q = sf.quaternion_from_matrix(long)[::-1]
    _assert_same(*_both(use, frame.angles_from_quaternion, q))


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_quaternion_angles_agree_with_the_numpy_kernels(frame, use):
    q = sf.quaternion_from_matrix(random_rotations(2 * compiled.BLOCK + 5, seed=2))
    q[::7] *= -1.0  # q0 < 0: the same rotation
    q[1] = np.nan
    q[2] = 0.0
    q[3, 2] = np.inf
    q[4] *= 1e-160  # |q|² underflows: divided by the largest component first
    q[5] *= 1e160
    q[6] *= 3.5  # any positive norm
    q[8] = [0.0, -0.0, 1.0, -0.0]  # a half turn with signed zeros
    q[9] = [math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0]  # gimbal lock for NED
    expected, got = _both(use, frame.angles_from_quaternion, q)
    _assert_same(expected, got)
    assert np.isnan(got.tilt).sum() == 3
    wide = np.zeros((q.shape[0], 8))
    wide[:, ::2] = q  # a strided view
    _assert_same(*_both(use, frame.angles_from_quaternion, wide[:, ::2]))


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_float32_is_within_the_numpy_float32_error(frame, use):
    R = np.concatenate([random_rotations(3000, seed=9), _edge_matrices(frame)]).astype(np.float32)
    expected, got = _both(use, frame.angles, R)
    truth = sf.euler.angles_from_matrix(frame, R.astype(np.float64))
    for name, e, g, t in zip(NAMES, expected, got, truth):
        assert g.dtype == np.float32
        numpy_error = np.abs(np.mod(e - t + 180.0, 360.0) - 180.0)
        numba_error = np.abs(np.mod(g - t + 180.0, 360.0) - 180.0)
        # the compiled path rounds once to float32 (half an ulp of the angle, at most 1e-5 degree)
        assert numba_error.max() <= max(2 * numpy_error.max(), 1e-4), name
    ok = sf.euler.angles_from_matrix  # the ranges hold after rounding to float32
    use("numba")
    a = ok(frame, R)
    restricted = a.roll if frame.restricted == "roll" else a.pitch
    other = a.pitch if frame.restricted == "roll" else a.roll
    assert (restricted >= -90).all() and (restricted <= 90).all()
    assert (other >= -180).all() and (other < 180).all()
    assert (a.yaw >= 0).all() and (a.yaw < 360).all() and (a.compass >= 0).all() and (a.compass < 360).all()


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_agrees_with_the_math_reference_sample_by_sample(frame, use):
    R = np.concatenate([random_rotations(60, seed=4), _edge_matrices(frame)[:60]])
    use("numba")
    got = frame.angles(R)
    for n in range(R.shape[0]):
        want = kernels.angles_one(frame, R[n])  # (roll, pitch, yaw, compass, tilt)
        for w, h in zip(want, (v[n] for v in got)):
            assert abs((h - w + 180.0) % 360.0 - 180.0) <= 1e-12, (n, want, [v[n] for v in got])


def _readings(n: int):
    rng = np.random.default_rng(6)
    a = rng.normal(size=(n, 3))
    m = rng.normal(size=(n, 3)) * 50.0
    a[3], a[4], m[5], m[8] = np.nan, 0.0, 0.0, np.inf
    m[6] = 3.0 * a[6]  # the field along gravity: no heading
    a[7] *= 0.05 / np.linalg.norm(a[7])  # free fall
    a[9] *= 1e-200  # |a|² underflows
    a[10] = [-0.0, 0.0, -1.0]
    m[11] = [0.0, -0.0, 1.0]  # the field straight up: refused
    return a, m


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_ecompass_agrees_with_the_numpy_kernel(frame, use):
    a, m = _readings(3000)
    for dtype, tol in ((np.float64, 1e-12), (np.float32, None)):
        (R0, i0), (R1, i1) = _both(use, frame.ecompass, a.astype(dtype), m.astype(dtype))
        assert R1.dtype == R0.dtype == dtype and i1.dtype == dtype
        assert np.array_equal(np.isnan(R0), np.isnan(R1)) and np.array_equal(np.isnan(i0), np.isnan(i1))
        assert np.isnan(i1[:12]).sum() == 7  # NaN, zero, zero field, inf, along gravity, free fall, straight up
        ok = ~np.isnan(i0)
        if tol is not None:
            assert np.abs(R1[ok] - R0[ok]).max() <= 1e-15 and np.abs(i1[ok] - i0[ok]).max() <= tol
        else:  # float32: the compiled path (float64 inside) no further from float64 than NumPy's float32 path
            R64, i64 = frame.ecompass(a.astype(np.float32).astype(np.float64), m.astype(np.float32).astype(np.float64))
            assert np.abs(R1[ok] - R64[ok]).max() <= max(2 * np.abs(R0[ok] - R64[ok]).max(), 1e-6)
            assert np.abs(i1[ok] - i64[ok]).max() <= max(2 * np.abs(i0[ok] - i64[ok]).max(), 1e-5)
    # one accelerometer reading broadcast against every field: a stride-0 view, copied in chunks
    (R0, i0), (R1, i1) = _both(use, frame.ecompass, a[0], m)
    assert np.array_equal(np.isnan(i0), np.isnan(i1))
    assert np.nanmax(np.abs(R1 - R0)) <= 1e-15


def test_atan2_against_libm():
    specials = [0.0, -0.0, 1.0, -1.0, 5e-324, -5e-324, 1e-300, 1e300, np.inf, -np.inf, np.nan, 1.7e308]
    for y in specials:
        for x in specials:
            want = math.degrees(math.atan2(y, x)) if not (math.isnan(y) or math.isnan(x)) else math.nan
            got = compiled.atan2d(y, x)
            assert (math.isnan(want) and math.isnan(got)) or (got == want and math.copysign(1, got) ==
                                                               math.copysign(1, want)) or abs(got - want) <= 1e-13, \
                (y, x, got, want)
    rng = np.random.default_rng(0)
    y, x = rng.normal(size=(2, 4000)) * 10.0 ** rng.integers(-30, 30, (2, 4000))
    got = np.array([compiled.atan2d(a, b) for a, b in zip(y.tolist(), x.tolist())])
    want = np.degrees(np.arctan2(y, x))
    assert (np.abs(got - want) <= 4 * np.spacing(np.abs(want))).all()


def test_the_contract_holds_on_the_numba_backend(use):
    import test_contract as contract  # tests/ is on the path, as for conftest

    use("numba")
    contract.test_angles_never_raise_and_nan_exactly_where_input_is_not_finite()
    contract.test_quaternion_functions()
    contract.test_slightly_non_orthonormal_matrices_give_finite_angles()
    contract.test_chunk_size_independence()
    for frame in contract.FRAMES:
        contract.test_worst_reconstruction_over_fuzzed_valid_matrices(frame)


def test_the_choice(use, monkeypatch):
    monkeypatch.delenv(backends.ENVIRONMENT_VARIABLE, raising=False)
    use(None)
    assert sf.get_backend() == "auto"
    assert backends.backend_for(backends.AUTO_MIN_SAMPLES - 1) == "numpy"
    assert backends.backend_for(backends.AUTO_MIN_SAMPLES) == "numba"
    assert backends.backend_for(10**7, auto=False) == "numpy"  # the float32 eCompass stays on NumPy
    monkeypatch.setenv(backends.ENVIRONMENT_VARIABLE, "numpy")
    assert backends.backend_for(10**9) == "numpy"
    monkeypatch.setenv(backends.ENVIRONMENT_VARIABLE, "NUMBA")
    assert backends.backend_for(1) == "numba" and backends.backend_for(1, auto=False) == "numba"
    use("numpy")  # the function wins over the environment
    assert backends.backend_for(10**9) == "numpy"
    monkeypatch.setenv(backends.ENVIRONMENT_VARIABLE, "fast")
    use(None)
    with pytest.raises(ValueError, match=backends.ENVIRONMENT_VARIABLE):
        sf.get_backend()
    with pytest.raises(ValueError, match="auto, numpy, numba"):
        sf.set_backend("cuda")


def _run(code: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != backends.ENVIRONMENT_VARIABLE}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout


def test_import_and_small_calls_never_import_numba():
    code = ("import sys, numpy as np, sensorframes as sf\n"
            "sf.NED.angles(np.eye(3)); sf.WIN8.angles(np.tile(np.eye(3), (1000, 1, 1)))\n"
            "sf.ANDROID.angles_from_quaternion(np.tile([1.0, 0, 0, 0], (1000, 1)))\n"
            "print('numba' in sys.modules, sf.get_backend())")
    assert _run(code).split() == ["False", "auto"]


def test_without_numba_auto_is_numpy_and_forcing_names_the_extra():
    code = ("import sys; sys.modules['numba'] = None\n"
            "import sensorframes as sf\nfrom sensorframes.kernels import backends\n"
            "print(backends.backend_for(10**7))\n"
            "try:\n    sf.set_backend('numba')\nexcept ImportError as err:\n    print(err)")
    out = _run(code)
    assert out.splitlines()[0] == "numpy"
    assert 'pip install "sensorframes[fast]"' in out
