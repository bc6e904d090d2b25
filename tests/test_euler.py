"""Euler angles <-> matrices and quaternions, checked against the note's equations, SciPy and identities."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import angles_deg, random_rotations, unit_quaternions
from hypothesis import given
from numpy import cos, sin
from scipy.spatial.transform import Rotation

import sensorframes as sf
from sensorframes import ANDROID, NED, WIN8

FRAMES = [NED, ANDROID, WIN8]
RNG = np.random.default_rng(42)
PHI, THE, PSI = RNG.uniform(-180, 180, (3, 500))


# -- the note's matrices, written out from the text ------------------------------------------


def spec_matrix(name, phi, the, psi):
    """Eq 2.2.5, 3.2.5 (zy erratum from NOTES) and 4.2.5, element by element."""
    f, t, p = np.radians(phi), np.radians(the), np.radians(psi)
    if name == "ned":
        rows = [
            [cos(t) * cos(p), cos(t) * sin(p), -sin(t)],
            [cos(p) * sin(t) * sin(f) - cos(f) * sin(p), cos(f) * cos(p) + sin(t) * sin(f) * sin(p), cos(t) * sin(f)],
            [cos(f) * cos(p) * sin(t) + sin(f) * sin(p), cos(f) * sin(t) * sin(p) - cos(p) * sin(f), cos(t) * cos(f)],
        ]
    elif name == "android":
        rows = [
            [cos(f) * cos(p), -cos(f) * sin(p), sin(f)],
            [cos(t) * sin(p) + cos(p) * sin(f) * sin(t), cos(p) * cos(t) - sin(f) * sin(p) * sin(t), -cos(f) * sin(t)],
            [-cos(p) * cos(t) * sin(f) + sin(p) * sin(t), cos(t) * sin(f) * sin(p) + cos(p) * sin(t), cos(f) * cos(t)],
        ]
    else:
        rows = [
            [cos(f) * cos(p) - sin(f) * sin(t) * sin(p), cos(f) * sin(p) + cos(p) * sin(f) * sin(t), -sin(f) * cos(t)],
            [-cos(t) * sin(p), cos(t) * cos(p), sin(t)],
            [cos(p) * sin(f) + cos(f) * sin(p) * sin(t), sin(f) * sin(p) - cos(f) * cos(p) * sin(t), cos(f) * cos(t)],
        ]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


def elementary(name, axis, angle):
    """Eq 2.2.1-3 (NED, Windows 8 Eq 4.2.1-3 are the same) and Eq 3.2.1-3 (Android, transposed)."""
    c, s = cos(np.radians(angle)), sin(np.radians(angle))
    m = {
        "x": [[1, 0, 0], [0, c, s], [0, -s, c]],
        "y": [[c, 0, -s], [0, 1, 0], [s, 0, c]],
        "z": [[c, s, 0], [-s, c, 0], [0, 0, 1]],
    }[axis]
    m = np.array(m, dtype=float)
    return m.T if name == "android" else m


def spec_quaternion(name, phi, the, psi):
    """Eq 2.3.6-9, 3.3.6-9 and 4.3.6-9."""
    cf, sf_ = cos(np.radians(phi) / 2), sin(np.radians(phi) / 2)
    ct, st = cos(np.radians(the) / 2), sin(np.radians(the) / 2)
    cp, sp = cos(np.radians(psi) / 2), sin(np.radians(psi) / 2)
    if name == "ned":
        q = [cp * ct * cf + sp * st * sf_, cp * ct * sf_ - sp * st * cf, cp * st * cf + sp * ct * sf_,
             sp * ct * cf - cp * st * sf_]
    elif name == "android":
        q = [cp * ct * cf - sp * st * sf_, -cp * st * cf - sp * ct * sf_, -cp * ct * sf_ + sp * st * cf,
             -sp * ct * cf - cp * st * sf_]
    else:
        q = [cp * ct * cf - sp * st * sf_, cp * st * cf - sp * ct * sf_, cp * ct * sf_ + sp * st * cf,
             sp * ct * cf + cp * st * sf_]
    return np.moveaxis(np.array(q), 0, -1)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_matrix_is_eq_x25(f):
    np.testing.assert_allclose(f.matrix(PHI, THE, PSI), spec_matrix(f.name, PHI, THE, PSI), atol=1e-15)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_matrix_is_product_eq_x24(f):
    """Eq 2.2.4, 3.2.4, 4.2.4 (with the NOTES erratum Ry Rx Rz): the product of the elementary rotations."""
    roll, pitch, yaw = 25.0, -40.0, 290.0
    if f.name == "ned":
        expected = elementary("ned", "x", roll) @ elementary("ned", "y", pitch) @ elementary("ned", "z", yaw)
    elif f.name == "android":
        a = "android"
        expected = elementary(a, "x", pitch) @ elementary(a, "y", roll) @ elementary(a, "z", yaw)
    else:
        expected = elementary("win8", "y", roll) @ elementary("win8", "x", pitch) @ elementary("win8", "z", yaw)
    np.testing.assert_allclose(f.matrix(roll, pitch, yaw), expected, atol=1e-15)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_quaternion_is_eq_x36_to_x39(f):
    q = f.quaternion(PHI, THE, PSI)
    ref = spec_quaternion(f.name, PHI, THE, PSI)
    ref = ref * np.where(ref[:, :1] < 0, -1, 1)  # same rotation, canonical sign q0 >= 0
    np.testing.assert_allclose(q, ref, atol=1e-15)
    assert (q[:, 0] >= 0).all()
    # the NOTES quaternion->matrix rule turns the note's quaternions into the note's matrices
    np.testing.assert_allclose(sf.matrix_from_quaternion(spec_quaternion(f.name, PHI, THE, PSI)),
                               spec_matrix(f.name, PHI, THE, PSI), atol=1e-14)


def test_gimbal_lock_forms():
    """Eq 2.4.1-2, 3.4.1-2, 4.4.1-2: only the sum or difference of the free angles remains."""
    a, b = np.radians(30.0), np.radians(-75.0)
    for sign in (1, -1):
        d = np.radians(-75.0 - sign * 30.0)  # ψ - φ at +90, ψ + φ at -90
        ned = NED.matrix(30.0, 90.0 * sign, -75.0)
        ref = [[0, 0, -1], [-sin(d), cos(d), 0], [cos(d), sin(d), 0]] if sign > 0 else \
              [[0, 0, 1], [-sin(d), cos(d), 0], [-cos(d), -sin(d), 0]]
        np.testing.assert_allclose(ned, ref, atol=1e-15)
        d = np.radians(-75.0 + sign * 30.0)  # ψ + θ at roll +90, ψ - θ at -90
        andr = ANDROID.matrix(90.0 * sign, 30.0, -75.0)
        ref = [[0, 0, 1], [sin(d), cos(d), 0], [-cos(d), sin(d), 0]] if sign > 0 else \
              [[0, 0, -1], [sin(d), cos(d), 0], [cos(d), -sin(d), 0]]
        np.testing.assert_allclose(andr, ref, atol=1e-15)
        d = np.radians(-75.0 + sign * 30.0)  # ψ + φ at pitch +90, ψ - φ at -90
        win = WIN8.matrix(30.0, 90.0 * sign, -75.0)
        ref = [[cos(d), sin(d), 0], [0, 0, 1], [sin(d), -cos(d), 0]] if sign > 0 else \
              [[cos(d), sin(d), 0], [0, 0, -1], [-sin(d), cos(d), 0]]
        np.testing.assert_allclose(win, ref, atol=1e-15)
    del a, b


# -- angles from matrices: sections 2.6, 3.6, 4.6 ----------------------------------------------


def spec_angles(name, R):
    """The note's closed forms, away from gimbal lock (Eq 2.6.1-4, 3.6.1-4, 4.6.1-8, tilt x.6.7/4.6.9)."""
    r = lambda m, n: R[..., m, n]  # noqa: E731
    deg = np.degrees
    if name == "ned":
        roll, pitch = deg(np.arctan2(r(1, 2), r(2, 2))), deg(np.arcsin(-r(0, 2)))
        yaw = deg(np.arctan2(r(0, 1), r(0, 0)))
        compass = yaw % 360
    elif name == "android":
        roll, pitch = deg(np.arcsin(r(0, 2))), deg(np.arctan2(-r(1, 2), r(2, 2)))
        yaw = deg(np.arctan2(-r(0, 1), r(0, 0)))
        compass = yaw % 360
    else:
        roll = deg(np.arctan(-r(0, 2) / r(2, 2)))
        pitch = np.arcsin(r(1, 2))
        pitch = np.where((r(2, 2) < 0) & (pitch > 0), np.pi - pitch, pitch)
        pitch = deg(np.where((r(2, 2) < 0) & (pitch <= 0), -np.pi - pitch, pitch))
        ct = cos(np.radians(pitch))
        yaw = deg(np.arctan2(-ct * r(1, 0), ct * r(1, 1)))
        compass = (-yaw) % 360
    tilt = deg(np.arccos(r(2, 2)))
    return roll, pitch, yaw % 360, compass, tilt


def angle_diff(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180) % 360 - 180)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_angles_match_section_x6(f):
    R = random_rotations(2000, seed=1)
    got = f.angles(R)
    for name, g, e in zip(got._fields, got, spec_angles(f.name, R)):
        assert angle_diff(g, e).max() < 1e-9, name


RANGES = {  # NOTES table: (low, high, high included)
    "ned": {"roll": (-180, 180, False), "pitch": (-90, 90, True)},
    "android": {"roll": (-90, 90, True), "pitch": (-180, 180, False)},
    "win8": {"roll": (-90, 90, False), "pitch": (-180, 180, False)},
}


def assert_in_ranges(f, a):
    for name, (lo, hi, closed) in RANGES[f.name].items():
        v = getattr(a, name)
        assert (v >= lo).all() and ((v <= hi) if closed else (v < hi)).all(), (name, v.min(), v.max())
    for name in ("yaw", "compass"):
        v = getattr(a, name)
        assert ((v >= 0) & (v < 360)).all(), (name, v.min(), v.max())
    assert ((a.tilt >= 0) & (a.tilt <= 180)).all()


def near_lock_matrices(f, n=3000, seed=3):
    """Matrices at, and within 1e-9 degrees of, gimbal lock, plus the exact lock matrices themselves."""
    rng = np.random.default_rng(seed)
    lock = rng.choice([-90.0, 90.0], n) + rng.choice([0, 1], n) * rng.uniform(-1e-9, 1e-9, n)
    free1, yaw = rng.uniform(-180, 180, n), rng.uniform(0, 360, n)
    # gimbal lock is at ±90 of the middle rotation: NED/Win8 pitch, Android roll
    roll, pitch = (free1, lock) if f.outer == "roll" else (lock, free1)
    R = f.matrix(roll, pitch, yaw)
    exact = np.round(R[:50])  # the same orientations snapped to exact 0/±1 where they are at lock
    exact = exact[np.abs(np.linalg.det(exact) - 1) < 1e-12]
    return np.concatenate([R, exact])


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_reconstruction_everywhere_and_at_gimbal_lock(f):
    for R in (random_rotations(20000, seed=7), near_lock_matrices(f)):
        a = f.angles(R)
        assert_in_ranges(f, a)
        assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_exact_gimbal_lock_free_angle_is_zero(f):
    """At exact lock the outer angle (NED/Win8 roll, Android pitch) is 0 and yaw carries the rest."""
    for lock in (90.0, -90.0):
        for yaw in (0.0, 37.0, 200.0):
            roll, pitch = (0.0, lock) if f.outer == "roll" else (lock, 0.0)
            R = np.round(f.matrix(roll, pitch, yaw), 12) + 0.0
            R[np.abs(R) < 1e-12] = 0.0
            R[np.isclose(np.abs(R), 1)] = np.sign(R[np.isclose(np.abs(R), 1)])
            a = f.angles(R)
            outer = a.roll if f.outer == "roll" else a.pitch
            assert outer == 0.0
            assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12


def test_gimbal_lock_sum_and_difference_eq_265_266():
    """Eq 2.6.5-6 (NED), 3.6.5-6 (Android), 4.6.6-7 (Windows 8): the combination the matrix fixes."""
    R = NED.matrix(20.0, 90.0, 70.0)
    a = NED.angles(R)
    assert angle_diff(a.yaw - a.roll, np.degrees(np.arctan2(R[2, 1], R[1, 1]))) < 1e-9
    R = NED.matrix(20.0, -90.0, 70.0)
    a = NED.angles(R)
    assert angle_diff(a.yaw + a.roll, np.degrees(np.arctan2(-R[2, 1], R[1, 1]))) < 1e-9
    for lock, combo in ((90.0, 1), (-90.0, -1)):
        R = ANDROID.matrix(lock, 20.0, 70.0)
        a = ANDROID.angles(R)
        assert angle_diff(a.yaw + combo * a.pitch, np.degrees(np.arctan2(R[1, 0], R[1, 1]))) < 1e-9
        R = WIN8.matrix(20.0, lock, 70.0)
        a = WIN8.angles(R)
        assert angle_diff(a.yaw + combo * a.roll, np.degrees(np.arctan2(R[0, 1], R[0, 0]))) < 1e-9


def test_ned_agrees_with_scipy():
    R = random_rotations(1000, seed=11)
    a = NED.angles(R)
    yaw, pitch, roll = Rotation.from_matrix(R.transpose(0, 2, 1)).as_euler("ZYX", degrees=True).T
    assert angle_diff(a.roll, roll).max() < 1e-9
    assert angle_diff(a.pitch, pitch).max() < 1e-9
    assert angle_diff(a.yaw, yaw).max() < 1e-9


@given(unit_quaternions)
def test_reconstruction_property(q):
    R = sf.matrix_from_quaternion(q)
    for f in FRAMES:
        a = f.angles(R)
        assert_in_ranges(f, a)
        assert np.abs(f.matrix(*a[:3]) - R).max() < 1e-12
        b = f.angles_from_quaternion(q)
        assert all(angle_diff(x, y) < 1e-9 for x, y in zip(a, b))


@given(angles_deg, angles_deg, angles_deg)
def test_alternate_is_the_other_solution(roll, pitch, yaw):
    """Eq 2.5.1-2, 3.5.1-2, 4.5.1-2: the two solutions give the same matrix."""
    for f in FRAMES:
        alt = f.alternate((roll, pitch, yaw))
        np.testing.assert_allclose(f.matrix(*alt[:3]), f.matrix(roll, pitch, yaw), atol=1e-12)
        back = f.alternate(alt)
        np.testing.assert_allclose(f.matrix(*back[:3]), f.matrix(roll, pitch, yaw), atol=1e-12)


def random_rotations_for_alternate(rng, n=200):
    """Rotations away from gimbal lock (the two solutions are distinct there)."""
    q = rng.normal(size=(n, 4))
    R = sf.matrix_from_quaternion(q)
    return R[np.abs(R[:, 0, 2]) < 0.99][np.abs(R[np.abs(R[:, 0, 2]) < 0.99][:, 1, 2]) < 0.99]


def test_alternate_by_the_note():
    """In words (section 2.5): 180 + ψ in yaw, 180 - θ in pitch, 180 + φ in roll; Android 180 - φ, 180 + θ."""
    a = NED.alternate((10.0, 20.0, 30.0))
    assert np.allclose([a.roll, a.pitch, a.yaw], [-170.0, 160.0, 210.0])
    a = ANDROID.alternate((10.0, 20.0, 30.0))
    assert np.allclose([a.roll, a.pitch, a.yaw], [170.0, -160.0, 210.0])
    a = WIN8.alternate((10.0, 20.0, 30.0))
    assert np.allclose([a.roll, a.pitch, a.yaw], [-170.0, 160.0, 210.0])
    # the other solution even where it leaves the frame's ranges (Windows 8 roll -60 -> 120)
    a = WIN8.alternate((-60.0, 20.0, 10.0))
    assert np.allclose([a.roll, a.pitch, a.yaw, a.compass], [120.0, 160.0, 190.0, 170.0])
    rng = np.random.default_rng(3)
    for f in FRAMES:
        natural = f.angles(random_rotations_for_alternate(rng))
        alt = f.alternate(natural)
        moved = np.abs(np.stack(alt[:3]) - np.stack(natural[:3])).max(axis=0)
        assert (moved > 1.0).all(), f.name  # never the given solution back
        np.testing.assert_allclose(f.matrix(*alt[:3]), f.matrix(*natural[:3]), atol=1e-12)


# -- compass and tilt ----------------------------------------------------------------------------


def test_compass_rule_table():
    """ρ = ψ in NED and Android, ρ = 360 - ψ in Windows 8 (section 1.2, Eq 4.6.8)."""
    assert NED.angles(NED.matrix(0, 0, 30.0)).compass == pytest.approx(30.0)
    assert ANDROID.angles(ANDROID.matrix(0, 0, 30.0)).compass == pytest.approx(30.0)
    assert WIN8.angles(WIN8.matrix(0, 0, 30.0)).compass == pytest.approx(330.0)
    assert WIN8.angles(WIN8.matrix(0, 0, 0.0)).compass == 0.0


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_tilt_is_angle_from_vertical(f):
    """Eq 2.6.7 / 3.6.7 / 4.6.9: cos χ = R_zz = cos θ cos φ."""
    a = f.angles(f.matrix(PHI, THE, PSI))
    np.testing.assert_allclose(np.cos(np.radians(a.tilt)), cos(np.radians(PHI)) * cos(np.radians(THE)), atol=1e-12)


# -- dtypes, shapes -------------------------------------------------------------------------------


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_float32_stays_float32(f):
    R = random_rotations(5000, seed=5).astype(np.float32)
    a = f.angles(R)
    assert all(v.dtype == np.float32 for v in a)
    assert f.matrix(*a[:3]).dtype == np.float32
    assert np.abs(f.matrix(*a[:3]).astype(np.float64) - R).max() < 1e-5
    assert f.matrix(np.float32(1), 0.0, 0.0).dtype == np.float32
    assert f.matrix(1, 2, 3).dtype == np.float64


def test_broadcasting_and_shapes():
    R = NED.matrix(np.zeros((4, 1)), np.zeros((1, 5)), 10.0)
    assert R.shape == (4, 5, 3, 3)
    assert NED.angles(R).roll.shape == (4, 5)
    assert NED.quaternion(0.0, [1.0, 2.0], 0.0).shape == (2, 4)
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\), got shape \(3, 4\)"):
        NED.angles(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="roll"):
        NED.matrix(np.zeros(3), np.zeros(4), 0.0)
    with pytest.raises(TypeError):
        NED.angles(np.full((3, 3), "a"))


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_non_finite_samples_give_nan(f):
    R = random_rotations(4, seed=2)
    R[1, 0, 0] = np.nan
    R[2, 1, 2] = np.inf
    a = f.angles(R)
    for v in a:
        assert np.isnan(v[[1, 2]]).all() and np.isfinite(v[[0, 3]]).all()


# -- continuous traces and the sweeps of Figures 2-2 to 4-4 ----------------------------------------


def sweep(f, axis, start=0.0, stop=360.0, step=0.5):
    t = np.arange(start, stop + step / 2, step)
    args = [np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)]
    args[["roll", "pitch", "yaw"].index(axis)] = t
    return t, f.matrix(*args)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw"])
def test_continuous_720_sweep_has_no_jumps(f, axis):
    t, R = sweep(f, axis, -360.0, 360.0)
    a = f.angles(R, continuous=True)
    for name in ("roll", "pitch", "yaw", "compass"):
        assert np.abs(np.diff(getattr(a, name))).max() <= 0.5 + 1e-9, name
    np.testing.assert_allclose(f.matrix(*a[:3]), R, atol=1e-12)
    # the swept angle itself is followed exactly, up to a constant multiple of 360
    swept = getattr(a, axis)
    offset = swept[0] - t[0]
    assert abs(offset / 360 - round(offset / 360)) < 1e-9
    np.testing.assert_allclose(swept - offset, t, atol=1e-9)


@pytest.mark.parametrize("f", FRAMES, ids=lambda f: f.name)
def test_continuous_in_chunks_equals_whole(f):
    R = random_rotations(1, seed=9)[0] @ sweep(f, "pitch", -400.0, 400.0)[1] @ random_rotations(1, seed=10)[0]
    whole = f.angles(R, continuous=True)
    parts, prev = [], None
    for chunk in np.array_split(R, 7):
        a = f.angles(chunk, continuous=True, previous=prev)
        parts.append(a)
        prev = tuple(v[-1] for v in a[:3])
    for n in range(5):
        np.testing.assert_array_equal(np.concatenate([p[n] for p in parts]), whole[n])


def test_continuous_steps_over_nan():
    t, R = sweep(NED, "yaw", 0.0, 720.0)
    R[100] = np.nan
    a = NED.angles(R, continuous=True)
    assert np.isnan(a.yaw[100]) and np.isfinite(np.delete(a.yaw, 100)).all()
    np.testing.assert_allclose(np.delete(a.yaw, 100), np.delete(t, 100), atol=1e-9)


def jumps(v, threshold=90.0):
    """Indices i where v jumps between samples i and i+1."""
    return np.flatnonzero(np.abs(np.diff(v)) > threshold)


def test_ned_roll_sweep_figure_2_2():
    """A 360-degree roll leaves pitch and yaw unchanged; roll wraps once at ±180."""
    t, R = sweep(NED, "roll")
    a = NED.angles(R)
    assert np.abs(a.pitch).max() < 1e-9 and np.minimum(a.yaw, 360 - a.yaw).max() < 1e-9
    assert [t[i + 1] for i in jumps(a.roll)] == [180.0]


def test_ned_pitch_sweep_figure_2_3():
    """Pitch turns back at ±90 without a jump; roll and yaw flip by 180 there."""
    t, R = sweep(NED, "pitch")
    a = NED.angles(R)
    assert len(jumps(a.pitch)) == 0 and a.pitch.max() == pytest.approx(90) and a.pitch.min() == pytest.approx(-90)
    flips = [t[i] for i in jumps(a.yaw)]
    assert flips == [90.0, 270.0] or flips == [89.5, 269.5]
    assert np.allclose(angle_diff(a.yaw[(t > 90) & (t < 270)], 180.0), 0)


def test_android_roll_sweep_figure_3_2():
    """Roll turns back at ±90; pitch and yaw/compass flip by 180 at ±90 roll."""
    t, R = sweep(ANDROID, "roll")
    a = ANDROID.angles(R)
    assert len(jumps(a.roll)) == 0 and a.roll.max() == pytest.approx(90)
    assert np.allclose(angle_diff(a.compass[(t > 90) & (t < 270)], 180.0), 0)
    assert np.allclose(angle_diff(a.compass[(t < 90) | (t > 270)], 0.0), 0)


def test_android_pitch_sweep_figure_3_3():
    """Smooth changes in pitch; no change in roll, yaw or compass."""
    t, R = sweep(ANDROID, "pitch")
    a = ANDROID.angles(R)
    assert np.abs(a.roll).max() < 1e-9 and np.allclose(angle_diff(a.compass, 0.0), 0, atol=1e-9)
    assert [t[i + 1] for i in jumps(a.pitch)] == [180.0]


def test_win8_roll_sweep_figure_4_2():
    """Roll reaches 90, jumps to -90, rises to 90 and jumps again; pitch and yaw jump by 180 there."""
    t, R = sweep(WIN8, "roll")
    a = WIN8.angles(R)
    # at 90 and 270 degrees (the float matrix at "270" is a hair short of it, so the jump comes one step later)
    roll_jumps = [t[i + 1] for i in jumps(a.roll)]
    assert len(roll_jumps) == 2 and abs(roll_jumps[0] - 90) <= 0.5 and abs(roll_jumps[1] - 270) <= 0.5
    for i in jumps(a.roll):
        assert a.roll[i] == pytest.approx(90, abs=0.51) and a.roll[i + 1] == pytest.approx(-90.0, abs=0.51)
    assert np.allclose(angle_diff(a.compass[(t >= 90) & (t < 270)], 180.0), 0)
    assert np.allclose(angle_diff(a.pitch[(t >= 90) & (t < 270)], 180.0), 0)


def test_win8_pitch_and_yaw_sweeps_figures_4_3_4_4():
    t, R = sweep(WIN8, "pitch")
    a = WIN8.angles(R)
    assert np.abs(a.roll).max() < 1e-9 and np.allclose(angle_diff(a.compass, 0.0), 0, atol=1e-9)
    t, R = sweep(WIN8, "yaw", 0.0, 359.5)
    a = WIN8.angles(R)
    np.testing.assert_allclose(a.yaw, t, atol=1e-9)
    np.testing.assert_allclose(a.compass, (360 - t) % 360, atol=1e-9)
