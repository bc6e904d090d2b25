"""The report's plain-data contract and its NumPy helpers: ReportData, decimation, wraps, the replay's geometry."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.log.settle import Origin, Settled, warning
from sensorframes.report import Finding, ReportData, angles, decimate, replay


def orientation(n: int = 10, frame=sf.NED, **extra) -> ReportData:
    yaw = np.linspace(0.0, 350.0, n)
    q = frame.quaternion(0.0, 0.0, yaw)
    a = frame.angles_from_quaternion(q)
    fields = dict(log="log.csv", layout="columns", frame=frame.name, method="ecompass", time=np.arange(n) * 0.1,
                  roll=a.roll, pitch=a.pitch, yaw=a.yaw, compass=a.compass, tilt=a.tilt,
                  inclination=np.full(n, 60.0), quaternion=q, valid=np.ones(n, bool))
    return ReportData(**{**fields, **extra})


# ---------------------------------------------------------------------------------------------
# ReportData


def test_report_data_stores_read_only_arrays_of_the_stated_types():
    d = orientation(5, valid=[1, 0, 1, 1, 1], mag_raw=np.ones((5, 3), np.float32), disturbed=[0, 0, 1, 0, 0])
    assert d.rows == 5
    assert d.valid.dtype == bool and d.valid.tolist() == [True, False, True, True, True]
    assert d.mag_raw.dtype == np.float64 and d.disturbed.dtype == bool
    with pytest.raises(ValueError):
        d.roll[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.log = "other"


@pytest.mark.parametrize("change, message", [
    (dict(frame="enu"), "frame must be one of ned, android, win8"),
    (dict(quaternion=np.zeros((4, 4))), r"quaternion must have shape \(5, 4\)"),
    (dict(mag_raw=np.zeros((5, 2))), r"mag_raw must have shape \(5, 3\)"),
    (dict(time=[0.0, 2.0, 1.0, 3.0, 4.0]), "time must not decrease"),
    (dict(field_intensity=float("nan")), "field_intensity must be finite"),
    (dict(tilt=np.zeros(4)), r"tilt must have shape \(5,\)"),
])
def test_report_data_refuses_what_it_cannot_draw(change, message):
    good = orientation(5)
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(good, **change)


def test_findings_and_notes_are_typed_values():
    with pytest.raises(ValueError, match="source must be one of"):
        Finding("accelerometer sign", "gravity-positive", "guess")
    with pytest.raises(ValueError, match=r"confidence must be in \[0, 1\]"):
        Finding("accelerometer sign", "gravity-positive", "data", 1.5)
    with pytest.raises(TypeError, match="findings must hold Finding"):
        orientation(3, findings=[("accelerometer", "g")])
    d = orientation(3, findings=[Finding("heading", "magnetic north", "rule")], summary=["rows: 3"],
                    notes=[warning("VQF flagged a disturbance", "--mag-cal auto")])
    assert d.findings[0].source is Origin.RULE and d.findings[0].confidence is None and d.summary == ("rows: 3",)
    with pytest.raises(TypeError, match="notes must hold Note"):
        orientation(3, notes=["a sentence"])


def test_a_settled_fact_is_a_finding():
    fact = Settled(Origin.DATA, Origin.DATA, "median cos(a, m) -0.935", 0.6)  # any value; an enum gives its value
    f = Finding.from_settled("accelerometer sign", fact)
    assert (f.item, f.value, f.source, f.confidence, f.evidence) == ("accelerometer sign", "data", Origin.DATA, 0.6,
                                                                      "median cos(a, m) -0.935")


def test_from_columns_reads_orient_output_names():
    d = orientation(6)
    cols = {name: getattr(d, name) for name in ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "valid")}
    cols.update({f"q{k}": d.quaternion[:, k] for k in range(4)}, true_heading=d.compass)
    back = ReportData.from_columns(cols, log="x", layout="columns", frame="ned", method="ecompass", time=d.time)
    np.testing.assert_array_equal(back.quaternion, d.quaternion)
    np.testing.assert_array_equal(back.true_heading, d.compass)
    assert back.declination is None
    del cols["q3"]
    with pytest.raises(ValueError, match="orientation columns missing: q3"):
        ReportData.from_columns(cols, log="x", layout="columns", frame="ned", method="ecompass")


# ---------------------------------------------------------------------------------------------
# decimation


def envelope_by_hand(y: np.ndarray, k: int) -> set[int]:
    """Each run of k rows: the index of its smallest and largest finite value and of its first NaN."""
    keep: set[int] = set()
    for start in range(0, len(y), k):
        run = y[start:start + k]
        finite = np.flatnonzero(~np.isnan(run))
        if finite.size:
            keep.add(start + int(finite[np.argmin(run[finite])]))
            keep.add(start + int(finite[np.argmax(run[finite])]))
        nan = np.flatnonzero(np.isnan(run))
        if nan.size:
            keep.add(start + int(nan[0]))
    return keep


@pytest.mark.parametrize("n, buckets", [(1000, 100), (1003, 100), (999, 7), (50, 100)])
def test_envelope_keeps_extremes_and_first_gap_of_every_run(n, buckets):
    rng = np.random.default_rng(n)
    y = rng.normal(size=n)
    y[rng.random(n) < 0.03] = np.nan
    y[5:40] = np.nan  # a whole run invalid
    idx = decimate.envelope_index(y, buckets)
    k = decimate.bucket_size(n, buckets)
    expected = set(range(n)) if k == 1 else envelope_by_hand(y, k)
    assert set(idx.tolist()) == expected
    assert np.all(np.diff(idx) > 0) and (k == 1 or len(idx) <= 3 * buckets)


def test_unwrapped_and_wrapped_are_inverse_modulo_360():
    y = np.array([350.0, 355.0, np.nan, 5.0, 10.0, 190.0])
    u = angles.unwrapped(y)
    np.testing.assert_allclose(u, [350, 355, np.nan, 365, 370, 550])
    np.testing.assert_allclose(angles.wrapped(u, -180.0), [-10, -5, np.nan, 5, 10, -170])
    for values, mean in (([350.0, 10.0], 0.0), ([80.0, 100.0, np.nan], 90.0), ([170.0, 200.0], 185.0)):
        got = angles.circular_mean(values)
        assert 0.0 <= got < 360.0 and abs((got - mean + 180.0) % 360.0 - 180.0) < 1e-9, (values, got)
    assert angles.circular_mean([np.nan]) is None


def test_wrap_breaks_cut_the_line_at_the_edges_it_crosses():
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    y = np.array([340.0, 350.0, 10.0, 20.0, 350.0])  # 350 -> 10 crosses 360 going up; 20 -> 350 crosses 0 down
    xs, ys = angles.wrap_breaks(x, y, 0.0, 360.0)
    # 350 -> 10 is 20 degrees the short way, 10 of them before 360: the crossing is half-way, at x = 1.5
    np.testing.assert_allclose(xs, [0, 1, 1.5, 1.5, 1.5, 2, 3, 3 + 20 / 30, 3 + 20 / 30, 3 + 20 / 30, 4])
    np.testing.assert_allclose(ys, [340, 350, 360, np.nan, 0, 10, 20, 0, np.nan, 360, 350])
    # no segment between two drawn points is longer than half a turn any more
    seg = np.abs(np.diff(ys))
    assert np.nanmax(seg) < 180.0


def test_wrap_breaks_leave_a_line_without_wraps_alone():
    x = np.arange(4.0)
    y = np.array([-170.0, -10.0, 150.0, 170.0])  # steps of 160 degrees: no wrap on [-180, 180]
    xs, ys = angles.wrap_breaks(x, y, -180.0, 180.0)
    np.testing.assert_array_equal(xs, x)
    np.testing.assert_array_equal(ys, y)


# ---------------------------------------------------------------------------------------------
# the replay's geometry


def heading_direction(psi: float, frame: sf.Frame) -> np.ndarray:
    """The horizontal direction at compass heading psi in a frame's global coordinates, from the axes letters."""
    ned = np.array([np.cos(np.radians(psi)), np.sin(np.radians(psi)), 0.0])
    return sf.earth_axes(frame.axes) @ ned


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
@pytest.mark.parametrize("heading", [0.0, 90.0, 200.0])
def test_the_box_top_edge_points_at_the_compass_heading(frame, heading):
    yaw = heading if frame.compass == 1 else 360.0 - heading
    q = frame.quaternion(0.0, 0.0, yaw)
    axes = replay.device_axes(q)
    forward = int(np.flatnonzero(sf.earth_axes(frame.axes)[:, 0])[0])  # the sensor axis north at identity
    np.testing.assert_allclose(axes[forward], heading_direction(heading, frame), atol=1e-12)


def test_ned_yaw_90_points_device_x_east_and_pitch_lifts_the_nose():
    axes = replay.device_axes(sf.NED.quaternion(0.0, 0.0, 90.0))
    np.testing.assert_allclose(axes, [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], atol=1e-12)  # x east, y west, z down
    nose = replay.device_axes(sf.NED.quaternion(0.0, 30.0, 0.0))[0]
    np.testing.assert_allclose(nose, [np.cos(np.radians(30)), 0, -np.sin(np.radians(30))], atol=1e-12)  # up is -z
    wing = replay.device_axes(sf.NED.quaternion(90.0, 0.0, 0.0))[1]
    np.testing.assert_allclose(wing, [0, 0, 1], atol=1e-12)  # positive roll: right wing (y) down


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
def test_box_corners_follow_the_device_axes(frame):
    q = frame.quaternion(10.0, -20.0, 123.0)
    corners = replay.box_in_scene(frame.name, q)
    body = replay.box_vertices(frame.name)
    R = sf.matrix_from_quaternion(q)
    C = replay.to_scene(frame.name)
    np.testing.assert_allclose(corners @ C @ R.T, body, atol=1e-12)  # back in sensor axes: v_sensor = R v_global


def test_the_scene_is_east_north_up_for_every_frame():
    # NED's x is north, y east, z down; Android's and Windows 8's x east, y north, z up (README table)
    np.testing.assert_array_equal(replay.to_scene("ned"), [[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    np.testing.assert_array_equal(replay.to_scene("android"), np.eye(3))
    np.testing.assert_array_equal(replay.to_scene("win8"), np.eye(3))
    # NED yaw 90: the device's x axis points east, the scene's x
    np.testing.assert_allclose(replay.axes_in_scene("ned", sf.NED.quaternion(0, 0, 90))[0], [1, 0, 0], atol=1e-12)
    # Android yaw 90: compass 90, the top edge (y) points east
    np.testing.assert_allclose(replay.axes_in_scene("android", sf.ANDROID.quaternion(0, 0, 90))[1], [1, 0, 0],
                               atol=1e-12)


@pytest.mark.parametrize("frame", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
def test_the_device_z_axis_leans_by_the_tilt(frame):
    """Tilt is the angle between the sensor z axis and the vertical (README): in the scene (z up) the device's
    z axis has height cos(tilt), negated in NED, whose z points down at identity."""
    from conftest import random_rotations

    R = random_rotations(200, seed=5)
    q = sf.quaternion_from_matrix(R)
    tilt = frame.angles(R).tilt
    height = replay.axes_in_scene(frame.name, q)[:, 2, 2]
    down_at_identity = sf.earth_axes(frame.axes)[2, 2]  # +1 when sensor z is down at identity
    np.testing.assert_allclose(height, -down_at_identity * np.cos(np.radians(tilt)), atol=1e-9)


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_box_is_flat_top_edge_north_screen_up_at_identity(frame):
    body = replay.box_vertices(frame)
    earth = sf.FRAMES[frame].earth  # row n: NED direction of sensor axis n
    ned = body @ earth  # corners in north, east, down
    extent = ned.max(axis=0) - ned.min(axis=0)
    assert extent[0] > extent[1] > extent[2]  # long to the north, thin vertically
    face = replay.screen_face(frame)
    axis, sign = "xyz".index(face[1]), 1.0 if face[0] == "+" else -1.0
    assert (sign * earth[axis]) @ [0, 0, -1] == 1.0  # the screen's outward normal points up


def test_faces_are_outward():
    body = replay.box_vertices("ned")
    for face, triangles in replay.FACES.items():
        outward = np.zeros(3)
        outward["xyz".index(face[1])] = 1.0 if face[0] == "+" else -1.0
        for a, b, c in triangles:
            normal = np.cross(body[b] - body[a], body[c] - body[a])
            assert normal @ outward > 0, face


def test_earth_labels():
    assert replay.earth_labels("ned") == ("x: north", "y: east", "z: down")
    assert replay.earth_labels("android") == ("x: east", "y: north", "z: up")
