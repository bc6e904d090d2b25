"""Tests of `sensorframes.inspection.inspect`: conventions inferred from simulated motion and from real data.

The simulated log is built here from first principles: a smooth random body rate w (rad/s, sensor
axes) integrated as R[k+1] = exp(-[w dt]x) R[k] (global->sensor, NED world), so a still world
vector v reads R v and turns as dv/dt = -w x v; the accelerometer reads R @ up (+1 g along up,
acceleration-positive) plus a little linear acceleration and noise, the magnetometer R @ B with
B = 48 uT at 65 deg dip (north, down). Expected answers are what the simulation put in.
"""

from __future__ import annotations

import functools
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import sensorframes as sf
from sensorframes.cli.vocabulary import flag
from sensorframes.inspection import inspect as si

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "src" / "sensorframes" / "data" / "xio_sample.csv"
EXCERPT = ROOT / "tests" / "data" / "xio_sensor_data_excerpt.csv"
G0 = 9.80665
UP_NED = np.array([0.0, 0.0, -1.0])


def flags_of(found) -> list[str]:
    """The answers as the command line's flags, value after flag (as `sensorframes inspect` prints them)."""
    return [word for parameter, value in found.answers() for word in (flag(parameter), value)]


def _rodrigues(r: np.ndarray) -> np.ndarray:
    """Active rotation matrix of the rotation vector r (rad)."""
    th = np.linalg.norm(r)
    if th < 1e-15:
        return np.eye(3)
    k = r / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


@functools.lru_cache(maxsize=8)
def simulate(seed: int = 0, n: int = 3000, dip: float = 65.0, still: bool = False) -> dict:
    """A 100 Hz log of a sensor turning through many orientations (or resting): true R, w, a (g), m (uT)."""
    rng = np.random.default_rng(seed)
    dt = 0.01
    t = np.arange(n) * dt
    f, ph, amp = rng.uniform(0.05, 0.4, (4, 3)), rng.uniform(0, 2 * np.pi, (4, 3)), rng.uniform(0.3, 1.0, (4, 3))
    w = np.zeros((n, 3)) if still else np.sum(amp * np.sin(2 * np.pi * f * t[:, None, None] + ph), axis=1)
    R = np.empty((n, 3, 3))
    R[0] = _rodrigues(rng.normal(size=3))
    for k in range(n - 1):
        R[k + 1] = _rodrigues(-w[k] * dt) @ R[k]  # the world turns by -w in the sensor frame
    d = np.radians(dip)
    field = 48.0 * np.array([np.cos(d), 0.0, np.sin(d)])  # NED: north and (dip > 0) down
    lin = 0.02 * np.sin(2 * np.pi * rng.uniform(0.5, 2, 3) * t[:, None] + rng.uniform(0, 6, 3))
    return {
        "t": t, "R": R, "w": w,
        "accel": R @ UP_NED + (0 if still else lin) + rng.normal(0, 0.005, (n, 3)),
        "mag": R @ field + rng.normal(0, 0.3, (n, 3)),
        "gyro": w + rng.normal(0, 0.005, (n, 3)),
    }


def _raw_mag(true_mag: np.ndarray, remap: str) -> np.ndarray:
    """Readings of a magnetometer whose axes need ``remap``: (x', y', z') = remap of raw is the truth."""
    raw = np.empty_like(true_mag)
    for i, part in enumerate(remap.split(",")):
        raw[:, "xyz".index(part[-1])] = (-1.0 if part.startswith("-") else 1.0) * true_mag[:, i]
    return raw


def _proper_remaps() -> list[str]:
    out = []
    for perm in itertools.permutations("xyz"):
        for signs in itertools.product(("", "-"), repeat=3):
            p = np.zeros((3, 3))
            for i, (axis, s) in enumerate(zip(perm, signs)):
                p[i, "xyz".index(axis)] = -1.0 if s else 1.0
            if np.linalg.det(p) > 0:
                out.append(",".join(s + a for a, s in zip(perm, signs)))
    return out


def _read(path: Path) -> dict:
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    return {"t": d[:, 0], "gyro": d[:, 1:4], "accel": d[:, 4:7], "mag": d[:, 7:10]}


# ---------------------------------------------------------------- time


EPOCH_S = 1_700_000_000  # 2023-11-14


@pytest.mark.parametrize(
    ("column", "unit", "base"),
    [
        (np.arange(2000) * 0.01, "s", "since start"),
        (np.arange(2000) * 10.0, "ms", "since start"),
        (np.arange(2000, dtype=np.int64) * 10, "ms", "since start"),
        (np.arange(2000, dtype=np.int64) * 10_000, "us", "since start"),
        (EPOCH_S + np.arange(2000) * 0.01, "s", "epoch"),
        (EPOCH_S * 1000 + np.arange(2000, dtype=np.int64) * 10, "ms", "epoch"),
        (EPOCH_S * 10**6 + np.arange(2000, dtype=np.int64) * 10_000, "us", "epoch"),
        (EPOCH_S * 10**9 + 123_456_789 + np.arange(2000, dtype=np.int64) * 10_000_000, "ns", "epoch"),
        # 50 minutes since boot in ns: a "ms epoch" magnitude (year 2065) whose steps would be 1e-4 Hz
        (3 * 10**12 + np.arange(2000, dtype=np.int64) * 10_000_000, "ns", "offset"),
    ],
)
def test_time_unit_and_base_at_100_hz(column, unit, base):
    found = si.infer_time(column)
    assert (found.unit, found.base) == (unit, base)
    exact = column.dtype.kind == "i"  # float epoch seconds carry 2.4e-7 s of rounding (float64 at 1.7e9)
    assert found.rate_hz == pytest.approx(100.0, rel=1e-12 if exact else 1e-5)
    assert found.monotonic and found.gaps["count"] == 0 and found.jitter == pytest.approx(0.0, abs=1e-4)
    assert found.confidence >= si.STRONG


def test_int64_epoch_nanoseconds_keep_their_precision():
    # steps of 10,000,001 ns: a float64 copy of 1.7e18 has a 256 ns resolution and would get them wrong
    t = EPOCH_S * 10**9 + np.arange(5000, dtype=np.int64) * 10_000_001
    assert float(t[1]) - float(t[0]) != 10_000_001  # the trap is real
    found = si.infer_time(t)
    assert found.unit == "ns" and found.rate_hz == pytest.approx(1e9 / 10_000_001, rel=1e-12)
    assert found.jitter == 0.0


def test_datetime_columns_are_nanoseconds():
    t = np.datetime64("2024-03-01T12:00:00") + np.arange(300) * np.timedelta64(5, "ms")
    found = si.infer_time(t)
    assert (found.unit, found.base) == ("ns", "epoch") and found.rate_hz == pytest.approx(200.0, rel=1e-12)


def test_time_gaps_jitter_and_order():
    rng = np.random.default_rng(3)
    t = np.arange(1000) * 0.01 + rng.normal(0, 0.0002, 1000)
    t = np.delete(t, list(range(300, 305)) + [700])  # a 60 ms gap and a 20 ms gap
    found = si.infer_time(t)
    assert found.unit == "s" and found.gaps["count"] == 2
    assert found.gaps["largest_s"] == pytest.approx(t[300] - t[299])
    assert found.jitter == pytest.approx(np.sqrt(2) * 0.0002 / 0.01, rel=0.25)
    t[10], t[11] = t[11], t[10]
    assert si.infer_time(t).monotonic is False


def test_ambiguous_step_is_refused_until_a_hint():
    t = np.arange(500) * 0.2  # 5 Hz in s, or 5 kHz in ms
    found = si.infer_time(t)
    assert found.unit is None and found.rate_hz is None and found.confidence == 0.0
    assert set(found.evidence["candidates"]) == {"s", "ms"}
    assert si.infer_time(t, unit_hint="s").unit == "s"
    assert si.infer_time(t, unit_hint="ms").rate_hz == pytest.approx(5000.0)
    hinted = si.infer_time(t, unit_hint="us")
    assert hinted.unit is None and "hint_conflict" in hinted.evidence


@settings(max_examples=8)
@given(rate=st.floats(12, 900), unit=st.sampled_from(["s", "ms", "us", "ns"]))
def test_time_unit_for_rates_with_one_plausible_unit(rate, unit):
    # 10-1000 Hz: 1000 times faster or slower is outside 1-10000 Hz, so one unit fits
    per_second = {"s": 1.0, "ms": 1e3, "us": 1e6, "ns": 1e9}[unit]
    found = si.infer_time(np.arange(100) * per_second / rate)
    assert found.unit == unit and found.rate_hz == pytest.approx(rate)


# ---------------------------------------------------------------- accelerometer


@pytest.mark.parametrize("units", ["g", "m/s^2"])
@pytest.mark.parametrize("sign", ["acceleration", "gravity"])
def test_accelerometer_units_and_sign(units, sign):
    s = simulate()
    accel = s["accel"] * (G0 if units == "m/s^2" else 1.0) * (1 if sign == "acceleration" else -1)
    found = si.infer_accelerometer(accel, s["mag"], hemisphere="north")
    assert (found.units, found.sign) == (units, sign)
    assert found.units_confidence >= si.STRONG and found.sign_confidence >= si.STRONG
    assumed = si.infer_accelerometer(accel, s["mag"])
    assert assumed.sign == sign and assumed.evidence["sign"]["assumed_hemisphere"] is True
    assert assumed.sign_confidence < si.STRONG


def test_southern_hemisphere_hint_flips_the_sign():
    s = simulate(dip=-55.0)  # the field points above the horizon
    north = si.infer_accelerometer(s["accel"], s["mag"], hemisphere="north")
    south = si.infer_accelerometer(s["accel"], s["mag"], hemisphere="south")
    assert south.sign == "acceleration" and north.sign == "gravity"
    assert si.infer_accelerometer(s["accel"], s["mag"]).sign == "gravity"  # north assumed, and said so


def test_accelerometer_refuses_what_it_cannot_tell():
    s = simulate()
    counts = si.infer_accelerometer(s["accel"] * 16384)  # raw LSB
    assert counts.units is None and counts.evidence["norm_at_rest"] == pytest.approx(16384, rel=0.02)
    assert si.infer_accelerometer(s["accel"]).sign is None  # no magnetometer
    equator = simulate(dip=2.0)
    assert si.infer_accelerometer(equator["accel"], equator["mag"], hemisphere="north").sign is None


# ---------------------------------------------------------------- gyroscope


@pytest.mark.parametrize(("units", "scale"), [("rad/s", 1.0), ("deg/s", 180 / np.pi)])
@pytest.mark.parametrize("with_mag", [False, True])
def test_gyroscope_units(units, scale, with_mag):
    s = simulate(seed=1)
    found = si.infer_gyroscope(s["gyro"] * scale, s["accel"], s["t"], s["mag"] if with_mag else None)
    assert found.units == units and found.confidence >= si.STRONG
    assert found.scale == pytest.approx(1 / scale, rel=0.05)
    assert found.evidence["axes"] == "x,y,z"
    assert si.infer_gyroscope(s["gyro"] * scale, s["accel"], 0.01).units == units  # a step instead of a column


def test_gyroscope_swapped_axes_are_shown():
    s = simulate(seed=1)
    swapped = s["gyro"][:, [1, 0, 2]] * np.array([1, 1, -1])  # a y,x,-z gyro (a proper rotation of the axes)
    found = si.infer_gyroscope(swapped, s["accel"], s["t"])
    assert found.evidence["axes"] == "y,x,-z"
    assert found.units == "rad/s" and found.confidence < si.STRONG  # right units, unusable columns
    reversed_ = si.infer_gyroscope(-np.degrees(s["gyro"]), s["accel"], s["t"])
    assert reversed_.evidence["axes"] == "-x,-y,-z (left-handed)" and reversed_.units == "deg/s"


def test_static_gyroscope_has_no_units():
    s = simulate(still=True)
    found = si.infer_gyroscope(np.degrees(s["gyro"]), s["accel"], s["t"])
    assert found.units is None and found.confidence == 0.0 and "no motion" in found.evidence["reason"]


# ---------------------------------------------------------------- magnetometer

REMAPS = ["x,y,z", "y,x,-z", *[r for r in np.random.default_rng(7).choice(_proper_remaps(), 3)]]


@pytest.mark.parametrize(("units", "per_ut"), [("uT", 1.0), ("nT", 1000.0), ("mG", 10.0), ("G", 0.01)])
@pytest.mark.parametrize("remap", REMAPS)
def test_magnetometer_units_and_axes(units, per_ut, remap):
    s = simulate(seed=2)
    found = si.infer_magnetometer(_raw_mag(s["mag"], remap) * per_ut, s["accel"])
    assert (found.units, found.remap) == (units, remap)
    assert found.units_confidence >= si.STRONG and found.remap_confidence >= si.STRONG


@settings(max_examples=6)
@given(remap=st.sampled_from(_proper_remaps()))
def test_magnetometer_axes_with_a_hard_iron_offset(remap):
    s = simulate(seed=3)
    raw = _raw_mag(s["mag"], remap) + np.array([25.0, -18.0, 12.0])
    found = si.infer_magnetometer(raw, -s["accel"] * G0)  # units and sign of the accelerometer do not matter
    assert (found.units, found.remap) == ("uT", remap)
    assert found.evidence["sphere_fit"]["offset"] == pytest.approx([25.0, -18.0, 12.0], abs=1.0)


def test_inspect_arrays_sign_through_a_remap_and_a_hard_iron_offset():
    s = simulate(seed=6)
    raw = _raw_mag(s["mag"], "y,x,-z") + np.array([-60.0, 35.0, 80.0])  # an offset larger than the field
    for sign in (1, -1):
        found = si.inspect_arrays(accel=sign * s["accel"], mag=raw, hemisphere="north")
        assert found.magnetometer.remap == "y,x,-z"
        assert found.accelerometer.sign == ("acceleration" if sign > 0 else "gravity")
        assert found.accelerometer.sign_confidence >= si.STRONG


def test_magnetometer_axes_need_orientation_change():
    s = simulate(still=True)
    found = si.infer_magnetometer(s["mag"], s["accel"])
    assert found.units == "uT" and found.remap is None
    assert si.infer_magnetometer(s["mag"] * 1e6).units is None  # no Earth field in any unit
    assert si.infer_magnetometer(simulate()["mag"]).remap is None  # no accelerometer


# ---------------------------------------------------------------- orientation

FRAMES = ["ENU", "NWU", "WSU", "SEU", "NED", "ESD", "SWD", "WND"]
DECLINATION = 8.0  # magnetic north is this far east of the quaternions' (true) north


def _quaternions(R_ned: np.ndarray, frame: str, direction: str, order: str) -> np.ndarray:
    """File columns of the true orientation in a true-north ``frame`` (SciPy, independent of the library)."""
    c, s = np.cos(np.radians(DECLINATION)), np.sin(np.radians(DECLINATION))
    to_true = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # magnetic NED -> true NED: north goes 8 deg east
    axes = sf.earth_axes(frame)  # row n: NED direction of the frame's axis n
    r = R_ned @ to_true.T @ axes.T  # frame -> sensor
    # sensor->earth (v_earth = q v_sensor q*): SciPy's active rotation taking sensor vectors to the earth, r.T
    xyzw = Rotation.from_matrix(r.transpose(0, 2, 1) if direction == "sensor->earth" else r).as_quat()
    return xyzw if order == "xyzw" else xyzw[:, [3, 0, 1, 2]]


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("direction", ["sensor->earth", "earth->sensor"])
@pytest.mark.parametrize("order", ["wxyz", "xyzw"])
def test_orientation_conventions(frame, direction, order):
    s = simulate(seed=4)
    q = _quaternions(s["R"], frame, direction, order)
    found = si.infer_orientation(q, s["accel"], s["mag"], accel_sign="acceleration")
    assert (found.order, found.direction, found.earth) == (order, direction, frame)
    assert found.vertical == ("z-up" if frame[2] == "U" else "z-down")
    assert found.heading_offset_deg == pytest.approx(DECLINATION, abs=1.0)
    assert found.confidence >= si.STRONG
    # a gravity-positive accelerometer reads the opposite: the same answer once its sign is given
    assert si.infer_orientation(q, -s["accel"], s["mag"], accel_sign="gravity").earth == frame


def test_orientation_without_magnetometer_or_sign():
    s = simulate(seed=4)
    q = _quaternions(s["R"], "NWU", "sensor->earth", "wxyz")
    no_mag = si.infer_orientation(q, s["accel"], accel_sign="acceleration")
    assert (no_mag.order, no_mag.direction, no_mag.vertical, no_mag.earth) == ("wxyz", "sensor->earth", "z-up", None)
    no_sign = si.infer_orientation(q, s["accel"], s["mag"])
    assert (no_sign.order, no_sign.direction, no_sign.vertical, no_sign.earth) == ("wxyz", "sensor->earth", None, None)
    still = simulate(still=True)
    q_still = _quaternions(still["R"], "NED", "sensor->earth", "wxyz")
    assert si.infer_orientation(q_still, still["accel"], accel_sign="acceleration").order is None


# ---------------------------------------------------------------- the whole log


def test_inspect_arrays_finds_every_convention():
    s = simulate(seed=5)
    t = EPOCH_S * 10**9 + np.arange(len(s["t"]), dtype=np.int64) * 10_000_000
    q = _quaternions(s["R"], "ENU", "earth->sensor", "xyzw")
    found = si.inspect_arrays(t, s["accel"] * G0, s["gyro"], _raw_mag(s["mag"], "y,x,-z") * 1000, q,
                              hemisphere="north")
    assert flags_of(found) == ["--accel-units", "m/s^2", "--accel-sign", "acceleration", "--gyro-units", "rad/s",
                             "--mag-units", "nT", "--mag-axes", "y,x,-z", "--time-units", "ns"]
    out = json.loads(json.dumps(found.to_dict(), allow_nan=False))
    assert out["rows"] == len(t) and out["rate_hz"] == pytest.approx(100.0)
    assert (out["time"]["unit"], out["time"]["base"]) == ("ns", "epoch")
    o = out["orientation"]
    assert (o["order"], o["direction"], o["earth"]) == ("xyzw", "earth->sensor", "ENU")
    assert set(out["accelerometer"]) >= {"units", "sign", "confidence", "evidence"}


def test_inspect_arrays_skips_missing_values():
    s = simulate(seed=5)
    t, a, g, m = s["t"].copy(), s["accel"].copy(), s["gyro"].copy(), s["mag"].copy()
    q = _quaternions(s["R"], "NED", "sensor->earth", "wxyz")
    for column in (a, g, m, q):
        column[::97] = np.nan
    t[0] = t[500] = np.nan
    found = si.inspect_arrays(t, a, g, m, q, hemisphere="north")
    assert flags_of(found) == ["--accel-units", "g", "--accel-sign", "acceleration", "--gyro-units", "rad/s",
                             "--mag-units", "uT", "--mag-axes", "x,y,z", "--time-units", "s"]
    assert found.orientation.earth == "NED"


def test_inspect_arrays_static_log_without_magnetometer():
    s = simulate(still=True)
    found = si.inspect_arrays(s["t"], s["accel"], np.degrees(s["gyro"]))
    assert found.accelerometer.units == "g" and found.accelerometer.sign is None
    assert found.gyroscope.units is None and found.magnetometer is None and found.orientation is None
    assert flags_of(found) == ["--accel-units", "g", "--time-units", "s"]


def test_inspect_arrays_without_established_mag_axes_keeps_the_sign_an_assumption():
    s = simulate(still=True)
    found = si.inspect_arrays(accel=s["accel"], mag=s["mag"], hemisphere="north")
    assert found.accelerometer.sign == "acceleration"
    assert found.accelerometer.evidence["sign"]["mag_axes_assumed"] is True
    assert "--accel-sign" not in flags_of(found)
    with pytest.raises(ValueError, match="differ in length"):
        si.inspect_arrays(accel=s["accel"], mag=s["mag"][:-1])


# ---------------------------------------------------------------- real data (x-io recording: NWU, g, deg/s, uT)


def test_real_sample_100_hz():
    d = _read(SAMPLE)
    found = si.inspect_arrays(d["t"], d["accel"], d["gyro"], d["mag"], hemisphere="north")
    assert (found.time.unit, found.time.base) == ("s", "since start")
    assert found.rate_hz == pytest.approx(100.0, rel=0.02)
    assert (found.accelerometer.units, found.accelerometer.sign) == ("g", "acceleration")
    assert found.gyroscope.units == "deg/s" and found.magnetometer.units == "uT"
    # the first 30 s tilt about one axis only: x,y,z and x,-y,-z keep the dip equally constant
    assert found.magnetometer.remap in (None, "x,y,z")


def test_real_excerpt_5_hz():
    d = _read(EXCERPT)
    found = si.inspect_arrays(d["t"], d["accel"], d["gyro"], d["mag"], hemisphere="north")
    assert found.magnetometer.units == "uT" and found.magnetometer.remap == "x,y,z"
    assert (found.accelerometer.units, found.accelerometer.sign) == ("g", "acceleration")
    assert found.gyroscope.units == "deg/s"
    # 0.2 s steps are 5 Hz in s or 5 kHz in ms: only the gyroscope (assumed rad/s or deg/s) settles it
    assert found.time.unit == "s" and found.time.confidence < si.STRONG
    assert flags_of(found) == ["--accel-units", "g", "--accel-sign", "acceleration", "--mag-units", "uT",
                             "--mag-axes", "x,y,z"]
    hinted = si.inspect_arrays(d["t"], d["accel"], d["gyro"], d["mag"], hemisphere="north", time_unit="s")
    assert "--gyro-units" in flags_of(hinted) and "--time-units" in flags_of(hinted)


@pytest.mark.parametrize("text", ["x,y,z", "y,x,-z", "-z,x,-y", "+y,-x,z"])
def test_remap_axes_is_the_remap_matrix_product_and_keeps_infinities_in_their_axis(text):
    rng = np.random.default_rng(5)
    v = rng.normal(size=(50, 3)) * 40.0
    signs = {"": 1.0, "+": 1.0, "-": -1.0}
    # the remap read directly from the text: output axis i is input axis text[i] with its sign
    expected = np.stack([signs[s[:-1]] * v[:, "xyz".index(s[-1])] for s in text.split(",")], axis=1)
    np.testing.assert_array_equal(si.remap_axes(v, text), expected)
    np.testing.assert_array_equal(si.remap_axes(v, text), v @ si.remap_matrix(text).T)
    bad = np.array([[np.inf, 1.0, 2.0], [np.nan, 1.0, 2.0], [1e308, -1e308, 3.0]])
    with np.errstate(all="raise"):  # no inf * 0, no overflow: nothing to warn about
        got = si.remap_axes(bad, text)
    for row, out in zip(bad, got):
        for i, s in enumerate(text.split(",")):
            j = "xyz".index(s[-1])
            assert out[i] == signs[s[:-1]] * row[j] or (np.isnan(out[i]) and np.isnan(row[j]))
