"""The note's sweeps (Figures 2-2..4-4) and the measured behaviour table (section 1.5): ``sensorframes.sweeps``.

Expected behaviours are the note's words (sections 1.5, 2.5, 3.5, 4.5), turned into numbers here:
the traces are compared with closed forms of the range rules (NOTES table, Eq 2.5.1, 3.5.1, 4.5.1),
never with the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf
from sensorframes import sweeps as plots

T = np.arange(0, 721) * 0.5  # the sweep: 0..360 in 0.5-degree steps, written out independently


def wrap180(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


# ---------------------------------------------------------------------------------------------
# the sweeps themselves, against closed forms of the note's range rules


def test_sweep_angles_are_0_to_360_in_half_degrees():
    np.testing.assert_array_equal(plots.sweep_angles(), T)


@pytest.mark.parametrize("f", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
def test_sweeps_start_flat_north_and_have_one_sample_per_step(f):
    s = plots.sweeps(f)
    assert set(s) == {"roll", "pitch", "yaw"}
    for ang in s.values():
        assert isinstance(ang, sf.Angles)
        for v in ang:
            assert v.shape == T.shape
        assert [float(v[0]) for v in ang] == [0.0] * 5  # flat, pointing north


def test_sweep_traces_match_the_range_rules():
    # NED roll is the sweep angle in [-180, 180) (section 2.5, Figure 2-2)
    np.testing.assert_allclose(plots.sweeps(sf.NED)["roll"].roll, wrap180(T), atol=1e-9)
    # NED pitch and Android roll: restricted to ±90, so a triangle wave (Eq 2.5.1, 3.5.1)
    triangle = np.where(T <= 90, T, np.where(T <= 270, 180 - T, T - 360))
    np.testing.assert_allclose(plots.sweeps(sf.NED)["pitch"].pitch, triangle, atol=1e-9)
    np.testing.assert_allclose(plots.sweeps(sf.ANDROID)["roll"].roll, triangle, atol=1e-9)
    # Windows 8 roll in [-90, 90): a sawtooth of period 180 (Eq 4.5.1, Figure 4-2)
    saw = (T + 90) % 180 - 90
    away = T % 180 != 90  # at the jump samples themselves rounding may pick either side
    np.testing.assert_allclose(plots.sweeps(sf.WIN8)["roll"].roll[away], saw[away], atol=1e-9)
    # yaw sweeps: yaw in [0, 360); Windows 8 compass is 360 - yaw (Eq 4.6.8)
    for f in (sf.NED, sf.ANDROID, sf.WIN8):
        np.testing.assert_allclose(plots.sweeps(f)["yaw"].yaw, T % 360, atol=1e-9)
    np.testing.assert_allclose(plots.sweeps(sf.WIN8)["yaw"].compass, (360 - T) % 360, atol=1e-9)


def test_tilt_of_a_roll_sweep_is_the_angle_from_vertical():
    # tilt χ = acos(Rzz): |roll| folded into [0, 180] (Eq 2.6.7, 4.6.9)
    expected = 180 - np.abs(180 - T)
    for f in (sf.NED, sf.WIN8):
        np.testing.assert_allclose(plots.sweeps(f)["roll"].tilt, expected, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# measure() on traces whose answer is known by construction


def test_measure_finds_a_flip_its_place_and_its_size():
    y = np.where(T < 100.2, 10.0, -170.0)  # a 180-degree flip between 100 and 100.5
    b = plots.measure(y, T, "roll")
    assert not b.unchanged
    assert len(b.jumps) == 1
    j = b.jumps[0]
    assert (j.at, j.before, j.after, j.size, j.wrap) == (100.0, 10.0, -170.0, -180.0, False)
    assert b.summary() == "jumps 180 at roll 100"


def test_measure_removes_the_smooth_part_of_a_jump_step():
    y = wrap180(T)  # 179.5 -> -180: a step of -359.5 that is a wrap of 360 at 180
    b = plots.measure(y, T, "roll")
    assert [(j.at, j.before, j.after) for j in b.jumps] == [(180.0, 180.0, -180.0)]
    assert b.jumps[0].wrap and b.flips == ()
    assert "wraps 360 at roll 180" in b.summary()


def test_measure_turning_points_and_no_change():
    tri = np.where(T <= 90, T, np.where(T <= 270, 180 - T, T - 360))
    b = plots.measure(tri, T, "pitch")
    assert b.jumps == () and b.turns == (90.0, -90.0)
    assert b.story == "0, rises to 90, falls to -90, rises to 0"
    flat = plots.measure(np.full_like(T, 5.0), T, "yaw")
    assert flat.unchanged and flat.summary() == "no change (stays 5)"


def test_measure_places_jumps_on_the_figures_0_to_360_scale():
    # issue 13: the figures' x axis runs 0..360, so the table's places do too (not -90 for 270)
    y = np.where((T > 90.2) & (T < 270.2), 180.0, 0.0)
    b = plots.measure(y, T, "roll")
    assert sorted(j.at for j in b.jumps) == [90.0, 270.0]
    assert b.summary() == "jumps 180 at roll 90 and 270"
    assert "jumps to 0 at roll 270" in b.story


def test_measure_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="same length"):
        plots.measure(np.zeros(5), np.zeros(6))


# ---------------------------------------------------------------------------------------------
# the note's sweep behaviours (sections 1.5, 2.5, 3.5, 4.5), as measured


@pytest.fixture(scope="module")
def measured():
    return plots.behaviours()


def flips_at(b):
    return sorted((j.at, round(abs(j.size), 6)) for j in b.flips)


def test_ned_roll_sweep_leaves_pitch_and_yaw_unchanged(measured):
    # section 2.5 / Figure 2-2: "Neither the pitch nor yaw angles change", roll wraps -180/+180
    m = measured["ned"]["roll"]
    assert m["pitch"].unchanged and m["yaw"].unchanged and m["compass"].unchanged
    assert m["roll"].flips == ()
    assert [(j.at, abs(j.size)) for j in m["roll"].wraps] == [(180.0, 360.0)]


def test_ned_pitch_sweep_flips_roll_and_yaw_at_pitch_90(measured):
    # section 2.5 / Figure 2-3 and the 1.5 table: pitch turns back at ±90 without a jump;
    # "roll and yaw have 180° discontinuity at +/-90° pitch"
    m = measured["ned"]["pitch"]
    assert m["pitch"].jumps == () and m["pitch"].turns == (90.0, -90.0)
    for a in ("roll", "yaw", "compass"):
        assert flips_at(m[a]) == [(90.0, 180.0), (270.0, 180.0)], a
    assert "jumps 180 at pitch 90 and 270" in m["yaw"].summary()


def test_android_roll_sweep_flips_pitch_and_yaw_at_roll_90(measured):
    # section 3.5 / Figure 3-2: roll reaches 90, decreases smoothly to -90; yaw flips by 180 at ±90
    m = measured["android"]["roll"]
    assert m["roll"].jumps == () and m["roll"].turns == (90.0, -90.0)
    for a in ("pitch", "yaw", "compass"):
        assert flips_at(m[a]) == [(90.0, 180.0), (270.0, 180.0)], a


def test_android_and_win8_pitch_sweeps_change_nothing_else(measured):
    # 1.5 table: "Smooth changes in pitch. No change in roll, yaw or compass." (Figures 3-3, 4-3)
    for name in ("android", "win8"):
        m = measured[name]["pitch"]
        assert m["roll"].unchanged and m["yaw"].unchanged and m["compass"].unchanged, name
        assert m["pitch"].flips == () and [j.at for j in m["pitch"].wraps] == [180.0]


def test_win8_roll_sweep_roll_jumps_from_90_to_minus_90(measured):
    # section 4.5 / Figure 4-2: roll reaches 90, jumps to -90, increases to 90, jumps to -90 again;
    # pitch and yaw/compass suffer 180-degree discontinuities at ±90 roll
    m = measured["win8"]["roll"]
    assert [(j.at, j.before, j.after) for j in m["roll"].jumps] == [(90.0, 90.0, -90.0), (270.0, 90.0, -90.0)]
    assert m["roll"].turns == ()
    for a in ("pitch", "yaw", "compass"):
        assert flips_at(m[a]) == [(90.0, 180.0), (270.0, 180.0)], a


def test_yaw_sweeps_change_only_yaw_and_compass(measured):
    # Figures 2-4, 3-4, 4-4: heading increases smoothly with the modulo-360 wrap pointing north
    for name in ("ned", "android", "win8"):
        m = measured[name]["yaw"]
        assert m["roll"].unchanged and m["pitch"].unchanged
        # yaw in [0, 360) is 0 again at the sweep's end: the wrap is at 360 on the figures' scale
        assert m["yaw"].flips == () and [j.at for j in m["yaw"].wraps] == [360.0]
        # the compass wraps where yaw does, except Windows 8's 360 - yaw, which wraps at the start
        assert m["compass"].flips == () and [j.at for j in m["compass"].wraps] == [0.0 if name == "win8" else 360.0]
    # Windows 8 compass is 360 - yaw: it decreases while yaw increases (Eq 4.6.8)
    assert "falls to 0" in measured["win8"]["yaw"]["compass"].story
    assert "rises to 360" in measured["ned"]["yaw"]["compass"].story


@pytest.mark.parametrize("f", [sf.NED, sf.ANDROID, sf.WIN8], ids=lambda f: f.name)
def test_continuous_sweeps_have_no_jumps(f):
    for sweep, ang in plots.sweeps(f, continuous=True).items():
        for a in ("roll", "pitch", "yaw", "compass"):
            step = np.abs(np.diff(getattr(ang, a)))
            assert step.max() <= 0.5 + 1e-9, (sweep, a, step.max())
        # the swept angle covers the full turn
        swept = np.abs(getattr(ang, sweep if sweep != "yaw" else "yaw"))
        assert swept.max() == pytest.approx(360.0)
    for by_angle in plots.behaviours([f], continuous=True)[f.name].values():
        assert all(b.jumps == () for b in by_angle.values())


def block(text: str, heading: str, system: str) -> str:
    """The lines of ``system`` under the sweep section starting with ``heading``."""
    section = text.split(heading, 1)[1].split("\nBehaviour during", 1)[0]
    part = section.split(system, 1)[1]
    for other in ("Aerospace (NED)", "Android (ENU)", "Windows 8 (ENU)"):
        if other != system and other in part:
            part = part.split(other, 1)[0]
    return part


def test_behaviour_table_text_states_the_spec_facts():
    text = plots.behaviour_table()
    roll = "Behaviour during ±180 deg roll rotation"
    pitch = "Behaviour during ±180 deg pitch rotation"
    assert "pitch/yaw/compass:   no change" in block(text, roll, "Aerospace (NED)")
    assert "yaw/compass:         jumps 180 at roll 90 and 270" in block(text, roll, "Android (ENU)")
    win8 = block(text, roll, "Windows 8 (ENU)")
    assert "jumps to -90 at roll 90" in win8 and "jumps to -90 at roll 270" in win8
    ned_pitch = block(text, pitch, "Aerospace (NED)")
    assert "jumps 180 at pitch 90 and 270" in ned_pitch and "turns back smoothly at 90 and -90" in ned_pitch
    assert "places are sweep angles from 0 to 360" in text and "(-180, 180]" not in text
    assert "roll/yaw/compass:    no change" in block(text, pitch, "Android (ENU)")
    assert "Figures 2-2, 3-2, 4-2" in text and "Figures 2-4, 3-4, 4-4" in text
    assert len(text.splitlines()) < 80


def test_behaviour_table_of_one_frame():
    text = plots.behaviour_table(["ned"])
    assert "Aerospace (NED)" in text and "Android" not in text and "Windows 8" not in text
