"""Issue 14, library items 8, 16 and 17: NaN in every output of a bad sample, empty inputs, masked arrays.

Each test states the value expected from first principles (a restarted trace equals the trace of the
chunk on its own; a NaN input sample gives NaN in every output of that sample) and fails on the code
before the fix.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.conventions import android

NAN3 = (np.nan, np.nan, np.nan)


def _series(frame, n=50):
    """A yaw sweep through the wrap at 360 with some roll and pitch: a trace that needs unwrapping."""
    yaw = np.linspace(300.0, 420.0, n) % 360.0
    return frame.matrix(np.full(n, 10.0), np.full(n, 20.0), yaw)


# -- item 8: a chunk after an invalid last sample --------------------------------------------------


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
@pytest.mark.parametrize("previous", [NAN3, (np.nan, 20.0, 300.0), (10.0, 20.0, np.inf)], ids=["nan", "one", "inf"])
def test_continuous_restarts_after_an_invalid_previous(frame, previous):
    R = _series(frame)
    alone = frame.angles(R, continuous=True)  # the trace of this chunk on its own
    after = frame.angles(R, continuous=True, previous=previous)
    for a, b in zip(alone, after):
        assert np.isfinite(b).all()
        np.testing.assert_array_equal(a, b)


def test_continuous_restart_is_per_stream():
    R = np.stack([_series(sf.NED), _series(sf.NED)], axis=1)  # (N, 2, 3, 3): two streams
    prev_yaw = np.array([np.nan, 300.0 + 720.0])
    out = sf.NED.angles(R, continuous=True, previous=(np.array([10.0, 10.0]), 20.0, prev_yaw))
    alone = sf.NED.angles(R[:, 0], continuous=True)
    np.testing.assert_array_equal(out.yaw[:, 0], alone.yaw)  # stream 0 restarts
    np.testing.assert_allclose(out.yaw[:, 1], alone.yaw + 720.0)  # stream 1 continues two turns up


def test_continuous_chunks_after_an_invalid_sample_match_the_whole_series():
    """The documented chunk pattern: the bad sample ends chunk 1, chunk 2 starts at the next good one."""
    R = _series(sf.NED, 40)
    R[19] = np.nan
    whole = sf.NED.angles(R, continuous=True)
    first = sf.NED.angles(R[:20], continuous=True)
    second = sf.NED.angles(R[20:], continuous=True, previous=tuple(v[-1] for v in first[:3]))
    assert np.isfinite(second.yaw).all()
    # after the gap the whole-series trace continues from the last good sample; the restarted chunk
    # takes its own first sample's natural value: equal up to whole turns
    turns = (whole.yaw[20:] - second.yaw) / 360.0
    np.testing.assert_allclose(turns, np.rint(turns), atol=1e-12)
    np.testing.assert_array_equal(second.roll, whole.roll[20:])


# -- item 16: NaN in every output --------------------------------------------------------------------


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
@pytest.mark.parametrize("where", [0, 1, 2])
def test_alternate_nan_in_every_output(frame, where):
    given = [10.0, 20.0, 30.0]
    given[where] = np.nan
    out = frame.alternate(tuple(given))
    assert all(np.isnan(v) for v in out), out
    good = frame.alternate((np.array([10.0, np.inf]), 20.0, 30.0))
    assert np.isfinite([v[0] for v in good]).all() and np.isnan([v[1] for v in good]).all()


def _nan_matrix(k):
    R = np.eye(3)
    R.flat[k] = np.nan
    return R


@pytest.mark.parametrize("k", range(9))
def test_android_angles_of_a_matrix_with_one_nan(k):
    R = np.stack([np.eye(3), _nan_matrix(k)])
    for v in android.get_orientation(R):
        assert v[0] == 0.0 and np.isnan(v[1])
    inc = android.get_inclination(R)
    assert inc[0] == 0.0 and np.isnan(inc[1])
    remapped = android.remap_coordinate_system(R, "x", "z")
    assert np.isfinite(remapped[0]).all() and np.isnan(remapped[1]).all()
    reading = sf.NED.gravity_reading(R)
    np.testing.assert_array_equal(reading[0], [0.0, 0.0, 1.0])  # NED, flat: +1 g on z
    assert np.isnan(reading[1]).all()


@pytest.mark.parametrize("rv", [[np.nan, 0, 0], [0, 0, np.nan], [0.1, 0.2, 0.3, np.nan], [np.inf, 0, 0]])
def test_android_rotation_vector_nan_in_every_output(rv):
    assert np.isnan(android.quaternion_from_vector(rv)).all()
    assert np.isnan(android.rotation_matrix_from_vector(rv)).all()


@pytest.mark.parametrize("gravity, field", [([0, 0, np.inf], [20, 0, -40]), ([0, 0, 1e200], [20, 0, -40]),
                                            ([0, 0, 9.8], [1e200, 0, -40]), ([0, 0, 9.8], [-np.inf, 0, 0])])
def test_android_get_rotation_matrix_no_warning_and_nan(gravity, field):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        R, inc = android.get_rotation_matrix(gravity, field)
        big = android.rotation_matrix_from_vector([1e200, 0, 0])
    assert np.isnan(R).all() and np.isnan(inc).all() and np.isnan(big).all()


# -- item 17: empty inputs, scale, masked arrays -------------------------------------------------------


@pytest.mark.parametrize("shape", [(0, 4), (0, 2, 4)])
def test_lpf_orientation_empty(shape):
    q, w = sf.lpf_orientation(np.zeros(shape), 0.5, 0.01)
    assert q.shape == shape and w.shape == shape[:-1] + (3,)
    q, w = sf.lpf_orientation(np.zeros(shape), 0.5, 0.01, initial=[1.0, 0, 0, 0])
    assert q.shape == shape


@pytest.mark.parametrize("shape", [(0, 3, 3), (0, 2, 3, 3)])
def test_continuous_angles_of_an_empty_chunk(shape):
    out = sf.NED.angles(np.zeros(shape), continuous=True, previous=(1.0, 2.0, 3.0))
    assert all(v.shape == shape[:-2] for v in out)
    out = sf.NED.angles(np.zeros(shape), continuous=True)
    assert all(v.shape == shape[:-2] for v in out)


@pytest.mark.parametrize("scale", ["2", b"2", True, np.array(["2"])])
def test_quaternion_from_rotvec_scale_must_be_a_number(scale):
    with pytest.raises(TypeError, match="scale"):
        sf.quaternion_from_rotvec([10.0, 20.0, 30.0], scale=scale)


def test_quaternion_from_rotvec_per_sample_scale():
    v = np.array([[10.0, 0, 0], [0, 20.0, 0]])
    q = sf.quaternion_from_rotvec(v, scale=np.array([2.0, 0.5]))
    np.testing.assert_allclose(q, sf.quaternion_from_rotvec(np.array([[20.0, 0, 0], [0, 10.0, 0]])), atol=1e-15)


MASKED = np.ma.masked_array([[1.0, 0, 0, 0], [0.9, 0.1, 0, 0]], mask=[[0, 0, 0, 0], [1, 0, 0, 0]])


@pytest.mark.parametrize("call", [
    lambda: sf.lpf_orientation(MASKED, 0.5, 0.01),
    lambda: sf.matrix_from_quaternion(MASKED),
    lambda: sf.NED.angles(np.ma.masked_array(np.eye(3), mask=np.eye(3))),
    lambda: sf.NED.matrix(np.ma.masked_array([1.0], mask=[1]), 0.0, 0.0),
    lambda: sf.NED.alternate((np.ma.masked_array([1.0], mask=[1]), 2.0, 3.0)),
    lambda: sf.convert_vector(np.ma.masked_array([1.0, 2, 3], mask=[0, 1, 0]), sf.NED, sf.ANDROID, "magnetometer"),
], ids=["lpf", "matrix_from_quaternion", "angles", "matrix", "alternate", "convert_vector"])
def test_masked_arrays_are_refused(call):
    """The policy (docs/contract.md): a masked array is a TypeError that says how to make its mask NaN."""
    with pytest.raises(TypeError, match=r"masked array.*np\.ma\.filled"):
        call()
