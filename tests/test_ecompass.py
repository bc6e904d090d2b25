"""Orientation from accelerometer and magnetometer: ecompass, tilt, mag_compass, gravity_reading.

Expected values come from the note's tables and the Microsoft examples it quotes, from synthetic
orientations built with ``frame.matrix`` (tested against the note's equations elsewhere) and from
hand-built matrices whose rows are the sensor axes written in global coordinates.
"""

from pathlib import Path

import numpy as np
import pytest
from conftest import xio_recording

import sensorframes as sf
from sensorframes.kernels import fastmath as _fastmath

FRAMES = [sf.NED, sf.ANDROID, sf.WIN8]
IDS = [f.name for f in FRAMES]


def _field(frame, inclination_deg, strength=48.0):
    """The earth field in the frame's global axes: north and down at ``inclination_deg``."""
    inc = np.radians(inclination_deg)
    ned = strength * np.array([np.cos(inc), 0.0, np.sin(inc)])
    return frame.earth @ ned  # component along global axis n = (NED direction of axis n) . B


def _random_angles(rng, n):
    return rng.uniform([-180, -90, 0], [180, 90, 360], (n, 3)).T


# -- gravity_reading ------------------------------------------------------------------------------
@pytest.mark.parametrize(("frame", "z"), [(sf.NED, 1.0), (sf.ANDROID, 1.0), (sf.WIN8, -1.0)], ids=IDS)
def test_gravity_reading_flat_matches_section_1_2_table(frame, z):
    np.testing.assert_allclose(frame.gravity_reading(np.eye(3)), [0, 0, z], atol=0)
    np.testing.assert_allclose(frame.gravity_reading(np.eye(3), g=9.81), [0, 0, 9.81 * z], atol=0)


def test_gravity_reading_microsoft_examples_section_4_1():
    # rows of R are the sensor axes in global (East, North, Up) coordinates
    right_side_up = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]], float)  # x = Up, y = North, z = -East
    top_up = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)  # x = East, y = Up, z = -North
    np.testing.assert_allclose(sf.WIN8.gravity_reading(right_side_up), [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sf.WIN8.gravity_reading(top_up), [0, -1, 0], atol=1e-15)
    # Android is acceleration-positive: the same poses read +1 g on the upward axis
    np.testing.assert_allclose(sf.ANDROID.gravity_reading(right_side_up), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sf.ANDROID.gravity_reading(top_up), [0, 1, 0], atol=1e-15)


def test_gravity_reading_acceleration_positive_ned_px4_style():
    px4 = sf.NED.with_accelerometer("acceleration")
    np.testing.assert_allclose(px4.gravity_reading(np.eye(3)), [0, 0, -1])
    # nose up 90 degrees: x points up, so a gravity-positive x axis reads -1 g, an acceleration-positive +1 g
    R = sf.NED.matrix(0, 90, 0)
    np.testing.assert_allclose(sf.NED.gravity_reading(R), [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(px4.gravity_reading(R), [1, 0, 0], atol=1e-15)


def test_gravity_reading_shapes_and_float32():
    R = np.broadcast_to(np.eye(3, dtype=np.float32), (4, 2, 3, 3))
    out = sf.WIN8.gravity_reading(R)
    assert out.shape == (4, 2, 3) and out.dtype == np.float32
    with pytest.raises(ValueError, match="R"):
        sf.NED.gravity_reading(np.eye(2))


# -- ecompass -------------------------------------------------------------------------------------
@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
@pytest.mark.parametrize("inclination", [69.0, -30.0, 0.0, 89.0])
def test_ecompass_recovers_synthetic_orientation(frame, inclination):
    rng = np.random.default_rng(3)
    R0 = frame.matrix(*_random_angles(rng, 200))
    accel = frame.gravity_reading(R0)
    mag = np.einsum("...ij,j->...i", R0, _field(frame, inclination))
    R, inc = frame.ecompass(accel, mag)
    assert R.shape == (200, 3, 3) and inc.shape == (200,)
    np.testing.assert_allclose(R, R0, atol=1e-12)
    np.testing.assert_allclose(inc, inclination, atol=1e-10)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_ecompass_scale_free_and_acceleration_sign(frame):
    rng = np.random.default_rng(4)
    R0 = frame.matrix(*_random_angles(rng, 50))
    other = frame.with_accelerometer("acceleration" if frame.accelerometer == "gravity" else "gravity")
    accel = 9.80665 * frame.gravity_reading(R0)
    mag = np.einsum("...ij,j->...i", R0, _field(frame, 60.0, 0.5))  # gauss
    R, _ = frame.ecompass(accel, mag, g=9.80665)
    np.testing.assert_allclose(R, R0, atol=1e-12)
    # the same pose read by the other accelerometer sign, declared as such
    R2, _ = other.ecompass(-accel, mag, g=9.80665)
    np.testing.assert_allclose(R2, R0, atol=1e-12)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_ecompass_heading_of_known_poses(frame):
    """Flat, pointing east: compass 90 in every frame (rows of R = sensor axes in global coordinates)."""
    if frame is sf.NED:  # x = East, y = South, z = Down
        R = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]], float)
    else:  # ENU frames, top (y) pointing east: x = South, y = East, z = Up
        R = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], float)
    accel = frame.gravity_reading(R)
    mag = R @ _field(frame, 50.0)
    Rc, inc = frame.ecompass(accel, mag)
    np.testing.assert_allclose(Rc, R, atol=1e-15)
    assert frame.angles(Rc).compass == pytest.approx(90.0)
    assert inc == pytest.approx(50.0)


def test_ecompass_degenerate_samples_are_nan_and_others_are_not():
    f = sf.NED
    accel = np.array(
        [
            [0, 0, 1.0],  # good
            [0, 0, 0.0],  # zero acceleration
            [0, 0, 0.05],  # free fall (below 0.1 g)
            [0, 0, 1.0],  # zero field
            [0, 0, 1.0],  # field parallel to gravity
            [0, 0, 1.0],  # field antiparallel to gravity
            [np.nan, 0, 1.0],  # NaN accel
            [0, 0, 1.0],  # infinite field
            [0, 0, 0.2],  # low but not free fall
        ]
    )
    mag = np.array(
        [
            [20, 0, 40.0],
            [20, 0, 40.0],
            [20, 0, 40.0],
            [0, 0, 0.0],
            [0, 0, 40.0],
            [1e-6, 0, -40.0],
            [20, 0, 40.0],
            [np.inf, 0, 40.0],
            [20, 0, 40.0],
        ]
    )
    R, inc = f.ecompass(accel, mag)
    bad = np.array([False, True, True, True, True, True, True, True, False])
    assert np.isnan(R[bad]).all() and np.isnan(inc[bad]).all()
    assert np.isfinite(R[~bad]).all() and np.isfinite(inc[~bad]).all()
    np.testing.assert_allclose(R[0], np.eye(3), atol=1e-15)
    # the thresholds are keywords
    R, _ = f.ecompass(accel[2], mag[2], free_fall=0.01)
    assert np.isfinite(R).all()
    R, _ = f.ecompass(accel[8], mag[8], free_fall=0.3)
    assert np.isnan(R).all()
    R, _ = f.ecompass([0, 0, 1.0], [0.01, 0, 40.0])  # 0.014 degrees from vertical
    assert np.isnan(R).all()
    R, _ = f.ecompass([0, 0, 1.0], [0.01, 0, 40.0], min_horizontal=1e-4)
    assert np.isfinite(R).all()


def test_ecompass_broadcasts_and_keeps_float32():
    accel = np.array([0, 0, 1], dtype=np.float32)
    mag = np.tile(np.array([20, 5, 40], dtype=np.float32), (3, 2, 1))
    R, inc = sf.NED.ecompass(accel, mag)
    assert R.shape == (3, 2, 3, 3) and inc.shape == (3, 2)
    assert R.dtype == np.float32 and inc.dtype == np.float32
    R, inc = sf.NED.ecompass([0, 0, 1], [20, 5, 40])
    assert R.dtype == np.float64
    with pytest.raises(ValueError, match="mag"):
        sf.NED.ecompass([0, 0, 1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="broadcast"):
        sf.NED.ecompass(np.ones((2, 3)), np.ones((3, 3)))
    with pytest.raises(TypeError):
        sf.NED.ecompass(["a", "b", "c"], [1.0, 2.0, 3.0])


def _ecompass_reference(frame, accel, mag, g=1.0, free_fall=0.1, min_horizontal=1e-3):
    """The module docstring's construction, written out with np.cross and norms, in float64."""
    a = np.asarray(accel, float)
    m = np.asarray(mag, float)
    a, m = np.broadcast_arrays(a, m)
    sign = 1.0 if frame.accelerometer == "gravity" else -1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        norm_a = np.linalg.norm(a, axis=-1, keepdims=True)
        down = sign * a / norm_a
        m_down = np.sum(m * down, axis=-1, keepdims=True)
        horizontal = m - m_down * down
        norm_h = np.linalg.norm(horizontal, axis=-1, keepdims=True)
        north = horizontal / norm_h
        east = np.cross(down, north)
        inclination = np.degrees(np.arctan2(m_down, norm_h))[..., 0]
    basis = np.stack([north, east, down], axis=-1)  # columns N, E, D
    R = basis @ frame.earth.T  # column c = sum_k basis_k earth[c, k]
    bad = ~(np.isfinite(norm_a) & (norm_a > 0) & (norm_a >= free_fall * g))[..., 0]
    bad |= ~(np.isfinite(np.linalg.norm(m, axis=-1)) & (norm_h[..., 0] > min_horizontal * np.linalg.norm(m, axis=-1)))
    R[bad] = np.nan
    inclination[bad] = np.nan
    return R, inclination


def _readings_with_degenerate_rows(rng, n, g=1.0):
    """Random directions and sizes, with every degenerate case planted across block boundaries."""
    unit = rng.normal(size=(n, 3))
    unit /= np.linalg.norm(unit, axis=-1, keepdims=True)
    accel = unit * rng.uniform(0.3, 3.0, (n, 1)) * g
    mag = rng.normal(size=(n, 3)) * 40.0
    rows = rng.choice(n, 40, replace=False)
    edges = [r for r in (0, 4095, 4096, n - 1) if r < n]  # first and last sample, both sides of a block edge
    rows = np.concatenate([edges, rows[~np.isin(rows, edges)]])[:40]
    cases = np.resize(np.arange(10), rows.size)
    for row, case in zip(rows, cases):
        if case == 0:
            accel[row] = 0.0
        elif case == 1:
            accel[row] = unit[row] * 0.05 * g  # free fall
        elif case == 2:
            accel[row, rng.integers(3)] = np.nan
        elif case == 3:
            accel[row, rng.integers(3)] = -np.inf
        elif case == 4:
            mag[row] = 0.0
        elif case == 5:
            mag[row, rng.integers(3)] = np.inf
        elif case == 6:
            mag[row, rng.integers(3)] = np.nan
        elif case == 7:
            mag[row] = unit[row] * rng.choice([-30.0, 30.0])  # (anti)parallel to gravity
        elif case == 8:  # 0.01 degrees from the vertical: below min_horizontal
            side = np.cross(unit[row], [1.0, 0.0, 0.0])
            mag[row] = 30.0 * unit[row] + 30.0 * np.radians(0.01) * side / np.linalg.norm(side)
        else:  # 0.2 degrees from the vertical: a valid heading, badly conditioned
            side = np.cross(unit[row], [0.0, 1.0, 0.0])
            mag[row] = -30.0 * unit[row] + 30.0 * np.radians(0.2) * side / np.linalg.norm(side)
    return accel, mag, rows, cases


@pytest.fixture
def blocks_of_4096(monkeypatch):
    """The kernel in blocks of 4096 samples (its default is larger), so that these sizes cross blocks."""
    monkeypatch.setattr(_fastmath, "BLOCK", 4096)


@pytest.mark.parametrize("frame", [*FRAMES, sf.NED.with_accelerometer("acceleration")], ids=[*IDS, "ned-acc"])
@pytest.mark.parametrize("n", [1, 4095, 2 * 4096 + 123])
def test_ecompass_blocks_equal_the_reference_with_degenerate_rows(frame, n, blocks_of_4096):
    rng = np.random.default_rng(n)
    g = 9.80665
    if n == 1:
        accel, mag = rng.normal(size=(1, 3)) * g, rng.normal(size=(1, 3))
        rows, cases = np.zeros(0, int), np.zeros(0, int)
    else:
        accel, mag, rows, cases = _readings_with_degenerate_rows(rng, n, g)
    R, inc = frame.ecompass(accel, mag, g=g)
    R0, inc0 = _ecompass_reference(frame, accel, mag, g=g)
    assert R.shape == (n, 3, 3) and inc.shape == (n,)
    np.testing.assert_array_equal(np.isnan(R).any(axis=(1, 2)), np.isnan(R0[:, 0, 0]))
    np.testing.assert_array_equal(np.isnan(R).all(axis=(1, 2)), np.isnan(R).any(axis=(1, 2)))
    np.testing.assert_array_equal(np.isnan(inc), np.isnan(inc0))
    # the 0.2-degree rows lose about 300x in conditioning: 1e-13 leaves room for that
    np.testing.assert_allclose(R, R0, rtol=0, atol=1e-13)
    np.testing.assert_allclose(inc, inc0, rtol=0, atol=1e-11)
    assert np.isnan(inc[rows[cases < 9]]).all() and np.isfinite(inc[rows[cases == 9]]).all()
    assert np.isfinite(inc).sum() == n - np.count_nonzero(cases < 9)


@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_ecompass_blocks_float32_and_broadcasting(frame, blocks_of_4096):
    rng = np.random.default_rng(7)
    n = 4096 + 1000
    accel, mag, rows, cases = _readings_with_degenerate_rows(rng, n)
    R0, inc0 = _ecompass_reference(frame, accel, mag)
    R, inc = frame.ecompass(accel.astype(np.float32), mag.astype(np.float32))
    assert R.dtype == np.float32 and inc.dtype == np.float32
    np.testing.assert_array_equal(np.isnan(R).any(axis=(1, 2)), np.isnan(R0[:, 0, 0]))
    np.testing.assert_array_equal(np.isnan(inc), np.isnan(inc0))
    # float32 rounding of the inputs already moves the 0.2-degree rows by ~1e-5: compare the rest tightly
    sharp = np.ones(n, bool)
    sharp[rows[cases == 9]] = False
    np.testing.assert_allclose(R[sharp], R0[sharp], rtol=0, atol=2e-6)
    np.testing.assert_allclose(R[~sharp], R0[~sharp], rtol=0, atol=1e-3)
    np.testing.assert_allclose(inc, inc0, rtol=0, atol=2e-4)
    # one accelerometer reading for a grid of fields, and a column of readings against a row of fields
    grid = mag[:5000].reshape(50, 100, 3)
    R, inc = frame.ecompass(accel[3], grid)
    R0, inc0 = _ecompass_reference(frame, accel[3], grid)
    assert R.shape == (50, 100, 3, 3)
    np.testing.assert_allclose(R, R0, rtol=0, atol=1e-11)
    np.testing.assert_allclose(inc, inc0, rtol=0, atol=1e-9)
    col, row = accel[:70, None, :], mag[None, 100:161, :]
    R, inc = frame.ecompass(col, row)
    R0, inc0 = _ecompass_reference(frame, col, row)
    assert R.shape == (70, 61, 3, 3)
    np.testing.assert_allclose(R, R0, rtol=0, atol=1e-11)
    np.testing.assert_allclose(inc, inc0, rtol=0, atol=1e-9)


# -- tilt -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_tilt_yaw_zero_in_own_convention_and_vertical_right(frame):
    rng = np.random.default_rng(5)
    R0 = frame.matrix(*_random_angles(rng, 300))
    accel = frame.gravity_reading(R0) * 3.0
    T = frame.tilt_matrix(accel, g=3.0)
    np.testing.assert_allclose(np.einsum("...ji,...jk->...ik", T, T), np.broadcast_to(np.eye(3), T.shape), atol=1e-12)
    # the vertical is right: the accelerometer reading of T is the input's direction
    np.testing.assert_allclose(frame.gravity_reading(T), accel / 3.0, atol=1e-12)
    a = frame.angles(T)
    yaw = (a.yaw + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(yaw, 0.0, atol=1e-9)
    # roll and pitch are those of the original orientation's solution in the frame's ranges
    a0 = frame.angles(R0)
    np.testing.assert_allclose(frame.matrix(a.roll, a.pitch, 0.0), T, atol=1e-12)
    if frame is sf.WIN8:
        assert ((a.roll >= -90) & (a.roll < 90)).all()
    if frame is sf.ANDROID:
        assert ((a.roll >= -90) & (a.roll <= 90)).all()
    if frame is sf.NED:
        assert ((a.pitch >= -90) & (a.pitch <= 90)).all()
    # away from gimbal lock the tilt angles are the original roll and pitch
    far = np.abs(np.cos(np.radians(a0.pitch if frame is not sf.ANDROID else a0.roll))) > 0.1
    np.testing.assert_allclose(a.roll[far], a0.roll[far], atol=1e-8)
    np.testing.assert_allclose(a.pitch[far], a0.pitch[far], atol=1e-8)


def test_tilt_known_poses_and_degenerate():
    # NED nose up 30 degrees (pitch 30): gravity-positive x reads -sin 30
    T = sf.NED.tilt_matrix([-0.5, 0, np.sqrt(3) / 2])
    np.testing.assert_allclose(T, sf.NED.matrix(0, 30, 0), atol=1e-15)
    # Windows 8 roll beyond 90 (upside down and rolled) is written with restricted roll and pitch 180
    a = sf.WIN8.angles(sf.WIN8.tilt_matrix(sf.WIN8.gravity_reading(sf.WIN8.matrix(120, 0, 0))))
    assert a.roll == pytest.approx(-60.0) and abs(a.pitch) == pytest.approx(180.0)
    out = sf.ANDROID.tilt_matrix([[0, 0, 0], [0, 0, 0.01], [np.nan, 0, 1], [0, 0, 1]])
    assert np.isnan(out[:3]).all() and np.isfinite(out[3]).all()


# -- mag_compass ----------------------------------------------------------------------------------
@pytest.mark.parametrize("frame", FRAMES, ids=IDS)
def test_mag_compass_flat_device(frame):
    yaw = np.linspace(0.0, 359.0, 37)
    R0 = frame.matrix(0.0, 0.0, yaw)
    mag = np.einsum("...ij,j->...i", R0, _field(frame, 65.0))
    R = frame.mag_compass(mag)
    np.testing.assert_allclose(R, R0, atol=1e-12)
    # a flat device's heading does not depend on the vertical component
    mag2 = mag.copy()
    mag2[..., 2] *= -0.3
    np.testing.assert_allclose(frame.mag_compass(mag2), R0, atol=1e-12)
    assert np.isnan(frame.mag_compass([0.0, 0.0, 40.0])).all()


# -- real data: tilt-compensated heading against an independent implementation -------------------
DATA = Path(__file__).resolve().parent / "data" / "xio_sensor_data_excerpt.csv"
RECORDING = xio_recording()  # the full recording when present, else the committed excerpt


def _circular(x, y):
    return np.abs((x - y + 180.0) % 360.0 - 180.0)


def _imufusion_headings(path):
    """Per frame, the compass heading of each row computed by x-io's ``imufusion.compass``.

    imufusion (checked on hand-made readings) takes acceleration-positive accelerometer readings
    in every convention (NED flat reads z = -1 g) and returns the heading of the horizontal
    projection of the sensor x axis: clockwise from north for NED, anticlockwise from north (NWU)
    or from east (ENU). Each frame's compass ρ is its Euler yaw, the heading of the horizontal
    projection of the axis of its outer rotation (R = R_outer R_middle R_z):

    * NED: x (the nose)           -> imufusion NED on NED readings;
    * Android (outer pitch, x):    ρ = heading of x - 90 -> minus imufusion ENU on ENU readings;
    * Windows 8 (outer roll, y):   ρ = heading of y -> imufusion NWU on readings relabelled by hand
      so that its x is the Windows y (x_nwu = y, y_nwu = -x, z_nwu = z).

    The recording's NWU axes are relabelled here by hand, independently of ``convert_vector``.
    """
    imufusion = pytest.importorskip("imufusion")
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    (ax, ay, az), (mx, my, mz) = d[:, 4:7].T, d[:, 7:10].T

    def run(a, m, convention):
        return np.array([imufusion.compass(ai, mi, convention) for ai, mi in zip(a, m)])

    ned = run(np.stack([ax, -ay, -az], -1), np.stack([mx, -my, -mz], -1), imufusion.CONVENTION_NED) % 360
    enu_a, enu_m = np.stack([-ay, ax, az], -1), np.stack([-my, mx, mz], -1)
    android = -run(enu_a, enu_m, imufusion.CONVENTION_ENU) % 360
    # Windows y -> NWU x, Windows -x -> NWU y: back to the recording's own axes
    win8 = -run(np.stack([enu_a[:, 1], -enu_a[:, 0], enu_a[:, 2]], -1),
                np.stack([enu_m[:, 1], -enu_m[:, 0], enu_m[:, 2]], -1), imufusion.CONVENTION_NWU) % 360
    return d, {"ned": ned, "android": android, "win8": win8}


def _check_recording(path):
    d, reference = _imufusion_headings(path)
    accel, mag = d[:, 4:7], d[:, 7:10]
    worst = {}
    for frame in FRAMES:
        a = sf.convert_vector(accel, "NWU", frame, "accelerometer", src_sign="acceleration")
        m = sf.convert_vector(mag, "NWU", frame, "magnetometer")
        R, inclination = frame.ecompass(a, m)
        compass = frame.angles(R).compass
        assert np.isfinite(compass).all()
        worst[frame.name] = _circular(compass, reference[frame.name]).max()
        # the README's inclination of about 69 degrees is in the range seen while moving
        assert 20 < np.median(inclination) < 89
    assert max(worst.values()) < 0.01, worst
    # the frames' compasses are different quantities when tilted (different Euler sequences)
    assert _circular(reference["android"], reference["win8"]).max() > 1.0
    return worst


def test_real_data_heading_matches_imufusion_excerpt():
    worst = _check_recording(DATA)
    assert set(worst) == {"ned", "android", "win8"}


def test_real_data_heading_matches_imufusion_full_recording(record_property):
    """On the full recording when present; in a plain clone on the committed excerpt (the same check again)."""
    record_property("data", RECORDING.label)
    worst = _check_recording(RECORDING.path)
    assert max(worst.values()) < 0.01, (RECORDING.label, worst)
