"""``orient --linear-acceleration``, ``--vqf-state`` and the compass line (issue 19, items 3 and 4).

Expected values come from x-io Fusion (imufusion) given the very orientation ``orient`` wrote, from VQF
called directly, from a simulated device whose readings are derived here with SciPy's ``Rotation`` (not
with the code under test), and from Android's ``getOrientation`` formula written out here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli

from sensorframes.cli import commands

G = 9.80665  # standard gravity, m/s² (imufusion's unit of acceleration is g)
EXCERPT = "tests/data/xio_sensor_data_excerpt.csv"
SAMPLE = commands.sample_path()
LIN, EARTH = ("lin_ax", "lin_ay", "lin_az"), ("earth_ax", "earth_ay", "earth_az")
# NED <-> ENU relabelling of both sensor and earth axes (NOTES, "The three coordinate systems")
P_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
# NED <-> NWU: x-io's axes; a rotation by 180 degrees about x
P_NWU = np.diag([1.0, -1.0, -1.0])

pytest.importorskip("vqf")


def run(args, capsys):
    return run_cli(args, capsys)


def table(path) -> dict[str, np.ndarray]:
    t = pacsv.read_csv(str(path))
    return {n: t.column(n).to_numpy() for n in t.column_names}


def stack(c, names) -> np.ndarray:
    return np.stack([c[n] for n in names], axis=-1)


@pytest.fixture(scope="module")
def excerpt_out(tmp_path_factory):
    """``orient --linear-acceleration --vqf-state`` of the committed x-io excerpt (frame ned)."""
    out = tmp_path_factory.mktemp("xio") / "o.csv"
    from sensorframes import cli

    assert cli.main(["orient", EXCERPT, "-q", "--linear-acceleration", "--vqf-state", "-o", str(out)]) == 0
    return table(out)


def test_linear_and_earth_acceleration_equal_imufusions_for_the_same_orientation(excerpt_out):
    """x-io Fusion's FusionAhrsGetLinearAcceleration / FusionAhrsGetEarthAcceleration (imufusion
    ``Ahrs.get_linear_acceleration`` / ``get_earth_acceleration``, Fusion README "AHRS"): the accelerometer
    (specific force, in g) with 1 g of gravity removed, in the sensor frame and in the earth frame of its
    convention (NWU here). ``set_quaternion`` after ``update`` makes them use ``orient``'s orientation."""
    imufusion = pytest.importorskip("imufusion")
    c = excerpt_out
    raw = np.loadtxt(EXCERPT, delimiter=",", skiprows=1)
    accel_g = raw[:, 4:7]  # x-io: NWU axes, acceleration-positive, g
    # orient's ned quaternion, global->sensor; in NWU (sensor and earth both relabelled by the rotation P):
    # (q0, P @ (q1, q2, q3)). x-io's sensor->earth quaternion has the same components (NOTES' matrix rule).
    q = stack(c, ("q0", "q1", "q2", "q3"))
    q_nwu = np.column_stack([q[:, 0], q[:, 1:] @ P_NWU.T])
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(sample_rate=5.0, convention=imufusion.CONVENTION_NWU))
    lin_x, earth_x = np.empty((len(q), 3)), np.empty((len(q), 3))
    for k in range(len(q)):
        ahrs.update_no_magnetometer(np.zeros(3), accel_g[k])  # stores the reading; the orientation is set next
        ahrs.set_quaternion(q_nwu[k])
        lin_x[k], earth_x[k] = ahrs.get_linear_acceleration(), ahrs.get_earth_acceleration()
    # imufusion: g, NWU axes, kinematic sign (specific force minus gravity's reading) -> m/s², NED axes
    want_lin, want_earth = lin_x @ P_NWU.T * G, earth_x @ P_NWU.T * G
    assert np.abs(want_earth).max() > 3.0  # the recording moves: not a comparison of zeros
    # imufusion computes in float32 (1e-7 relative of ~10 m/s²), the CSV holds 17 significant digits
    np.testing.assert_allclose(stack(c, LIN), want_lin, atol=2e-5)
    np.testing.assert_allclose(stack(c, EARTH), want_earth, atol=2e-5)


def test_vqf_state_columns_are_vqfs_own(excerpt_out):
    """gyro_bias_* and gyro_bias_sigma (deg/s, ned axes), rest_detected, mag_dist_detected: VQF's ``bias``,
    ``biasSigma``, ``restDetected``, ``magDistDetected`` from ``vqf.VQF.updateBatch`` on the same readings."""
    vqf = pytest.importorskip("vqf")
    raw = np.loadtxt(EXCERPT, delimiter=",", skiprows=1)
    t = raw[:, 0]
    # VQF wants ENU-like sensor axes that are earth-aligned at the identity: NWU (x, y, z) -> (-y, x, z),
    # rad/s and m/s² specific force (x-io is already acceleration-positive)
    enu = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    gyr = np.ascontiguousarray(np.radians(raw[:, 1:4]) @ enu.T)
    acc = np.ascontiguousarray(raw[:, 4:7] * G @ enu.T)
    mag = np.ascontiguousarray(raw[:, 7:10] @ enu.T)
    rate = 1.0 / np.median(np.diff(t))  # the rate orient reads from the time stamps: 1 / the median step
    out = vqf.VQF(1.0 / rate).updateBatch(gyr, acc, mag)
    c = excerpt_out
    # ENU-like -> NWU -> NED: (e, n, u) -> NWU (n, -e, u) -> NED (n, e, -u)
    bias_ned = np.degrees(out["bias"]) @ enu @ P_NWU.T
    np.testing.assert_allclose(stack(c, ("gyro_bias_x", "gyro_bias_y", "gyro_bias_z")), bias_ned, atol=1e-12)
    np.testing.assert_allclose(c["gyro_bias_sigma"], np.degrees(out["biasSigma"]), rtol=1e-12)
    np.testing.assert_array_equal(c["rest_detected"], out["restDetected"])
    np.testing.assert_array_equal(c["mag_dist_detected"], out["magDistDetected"])
    assert c["rest_detected"].any() and not c["rest_detected"].all()  # the flag says something here


def test_summary_reports_bias_in_degrees_per_second_and_the_share_at_rest(tmp_path, capsys):
    code, _, err = run(["orient", SAMPLE, "-o", tmp_path / "o.csv", "--vqf-state"], capsys)
    assert code == 0, err
    c = table(tmp_path / "o.csv")
    last = [f"{c[f'gyro_bias_{a}'][-1]:.4f}" for a in "xyz"]
    assert f"gyro bias:       ({', '.join(last)}) +- {c['gyro_bias_sigma'][-1]:.4f} deg/s" in err
    share = 100 * np.count_nonzero(c["rest_detected"]) / len(c["rest_detected"])
    assert f"at rest:         {share:.1f}% of the {len(c['rest_detected'])} fused samples" in err
    assert 5 < share < 95


# -- a simulated device: known trajectory, readings derived with SciPy --------------------------------------
RATE = 100.0
FIELD_NED = 48.0 * np.array([np.cos(np.radians(64.0)), 0.0, np.sin(np.radians(64.0))])  # uT, dip 64 deg


def simulated_device(seed: int = 11):
    """(time s, gyro rad/s, specific force m/s², mag uT, kinematic acceleration m/s²), NED axes (sensor and earth).

    Still for 4 s, then 36 s of turning (yaw, pitch, roll) while accelerating back and forth about 1 m/s² on
    each earth axis; gyroscope bias and white noise on every sensor.
    """
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    t = np.arange(int(40 * RATE)) / RATE
    ramp = np.clip((t - 4.0) / 1.5, 0.0, 1.0)
    ramp = ramp * ramp * (3.0 - 2.0 * ramp)  # smoothstep: still, then moving
    yaw = 40.0 + 70.0 * np.sin(2 * np.pi * 0.04 * t) * ramp
    pitch = 20.0 * np.sin(2 * np.pi * 0.09 * t + 0.5) * ramp
    roll = 30.0 * np.sin(2 * np.pi * 0.13 * t) * ramp
    body_to_earth = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]), degrees=True)  # aerospace
    # back and forth: zero-mean, as a device that goes nowhere far (a lasting acceleration reads as tilt)
    a_kin = np.column_stack([np.sin(2 * np.pi * 0.3 * t), np.sin(2 * np.pi * 0.23 * t + 0.7),
                             0.8 * np.sin(2 * np.pi * 0.41 * t + 2.0)]) * ramp[:, None]
    # angular rate in body axes over (k-1, k]: R_k = R_(k-1) Exp(w dt)
    step = (body_to_earth[:-1].inv() * body_to_earth[1:]).as_rotvec() * RATE
    gyro = np.vstack([np.zeros(3), step]) + np.radians([0.3, -0.2, 0.25])
    gravity = np.array([0.0, 0.0, G])  # NED: gravity points down
    force = body_to_earth.inv().apply(a_kin - gravity)  # specific force, what an accelerometer measures
    mag = body_to_earth.inv().apply(FIELD_NED)
    noisy = [v + rng.normal(scale=s, size=v.shape) for v, s in ((gyro, 0.002), (force, 0.02), (mag, 0.3))]
    return t, *noisy, a_kin


def write_device(path, frame: str, magnetometer: bool = True) -> np.ndarray:
    """The simulated device as a plain CSV in ``frame``'s own axes and accelerometer sign; its true earth
    acceleration in that frame's earth axes."""
    t, gyro, force, mag, a_kin = simulated_device()
    if frame == "ned":  # NED axes, gravity-positive (a still axis pointing down reads +g)
        accel, truth = -force, a_kin
    else:  # android: ENU axes (the relabelling P of both sensor and earth), acceleration-positive
        gyro, force, mag, truth = gyro @ P_ENU.T, force @ P_ENU.T, mag @ P_ENU.T, a_kin @ P_ENU.T
        accel = force
    cols, header = np.column_stack([t, gyro, accel, mag]), "time,gx,gy,gz,ax,ay,az,mx,my,mz"
    if not magnetometer:
        cols, header = cols[:, :7], header[:header.index(",mx")]
    np.savetxt(path, cols, delimiter=",", fmt="%.9f", header=header, comments="")
    return truth


DEVICE_FLAGS = ["--time", "time", "--gyro", "gx,gy,gz", "--accel", "ax,ay,az", "--mag", "mx,my,mz",
                "--gyro-units", "rad/s", "--accel-units", "m/s^2", "--mag-units", "uT", "--time-units", "s"]
CONVENTION = {"ned": ["--axes", "NED", "--accel-sign", "gravity"],
              "android": ["--axes", "ENU", "--accel-sign", "acceleration"]}


README_RMSE = {"vqf": 0.055, "vqf-offline": 0.028}  # m/s², README: "within 0.055 m/s² RMSE with vqf and 0.028"
README_ANDROID_GAP = 9.1  # deg, README: "they differ by up to 9.1 degrees on the bundled sample"


def test_the_readme_states_these_figures():
    text = " ".join((Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8").split())
    assert "within 0.055 m/s² RMSE with `vqf` and 0.028 with `vqf-offline`" in text
    assert "they differ by up to 9.1 degrees on the bundled sample with VQF's orientation" in text


@pytest.mark.parametrize("method", ["vqf", "vqf-offline"])
@pytest.mark.parametrize("frame", ["ned", "android"])
def test_a_simulated_devices_earth_acceleration_is_recovered(tmp_path, capsys, frame, method):
    truth = write_device(tmp_path / "device.csv", frame)
    out = tmp_path / "o.csv"
    code, _, err = run(["orient", tmp_path / "device.csv", *DEVICE_FLAGS, *CONVENTION[frame], "--frame", frame,
                        "--method", method, "--linear-acceleration", "-o", out], capsys)
    assert code == 0, err
    c = table(out)
    earth, lin = stack(c, EARTH), stack(c, LIN)
    rmse = np.sqrt(np.mean((earth - truth) ** 2))
    assert round(rmse, 3) == README_RMSE[method], rmse  # the README's figure, at its printed precision
    assert np.sqrt(np.mean(truth**2)) > 0.5  # there was something to recover
    np.testing.assert_allclose(np.linalg.norm(lin, axis=1), np.linalg.norm(earth, axis=1), rtol=1e-12, atol=1e-12)
    still = slice(int(1 * RATE), int(4 * RATE))  # zero at rest, within the accelerometer's noise
    assert np.abs(earth[still].mean(axis=0)).max() < 0.05
    axes = "north, east, down" if frame == "ned" else "east, north, up"
    assert f"earth_a* {axes}" in err


def test_accelerating_north_shows_plus_north_in_every_frame(tmp_path, capsys):
    """The same device in ned and android output frames (the ned-axes log read into android): the earth
    columns are the same vector, relabelled (north is earth_ax in ned, earth_ay in android)."""
    write_device(tmp_path / "device.csv", "ned")
    outs = {}
    for frame in ("ned", "android", "win8"):
        outs[frame] = tmp_path / f"{frame}.csv"
        assert run(["orient", tmp_path / "device.csv", *DEVICE_FLAGS, *CONVENTION["ned"], "--frame", frame, "-q",
                    "--linear-acceleration", "-o", outs[frame]], capsys)[0] == 0
    ned = stack(table(outs["ned"]), EARTH)
    for frame in ("android", "win8"):
        np.testing.assert_allclose(stack(table(outs[frame]), EARTH), ned @ P_ENU.T, atol=1e-9)


def test_without_fusion_both_flags_are_refused(tmp_path, capsys):
    for flag in ("--linear-acceleration", "--vqf-state"):
        code, _, err = run(["orient", SAMPLE, "--method", "ecompass", flag, "-o", tmp_path / "o.csv"], capsys)
        assert code == 2 and "needs gyro-aided fusion" in err and flag in err, err
        assert not (tmp_path / "o.csv").exists()


def test_six_axis_has_no_disturbance_column_and_says_where_north_is(tmp_path, capsys):
    write_device(tmp_path / "device.csv", "ned", magnetometer=False)
    flags = [f for f in DEVICE_FLAGS if f not in ("--mag", "mx,my,mz", "--mag-units", "uT")]
    code, _, err = run(["orient", tmp_path / "device.csv", *flags, *CONVENTION["ned"], "--linear-acceleration",
                        "--vqf-state", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    c = table(tmp_path / "o.csv")
    assert "rest_detected" in c and "mag_dist_detected" not in c
    assert "north is the heading at the first sample" in err


# -- the compass line --------------------------------------------------------------------------------------
def top_edge_bearing(c, frame: str) -> np.ndarray:
    """The bearing (deg east of north) of the sensor axis that points north at the identity, from the
    quaternion by the NOTES matrix rule: row n of R is sensor axis n in earth axes."""
    q0, q1, q2, q3 = (c[f"q{k}"] for k in range(4))
    if frame == "ned":  # x axis: row 0 = (2q0²+2q1²-1, 2(q1q2+q0q3), ...) in N, E, D
        north, east = 2 * q0**2 + 2 * q1**2 - 1, 2 * (q1 * q2 + q0 * q3)
    else:  # y axis: row 1 = (2(q1q2-q0q3), 2q0²+2q2²-1, ...) in E, N, U
        east, north = 2 * (q1 * q2 - q0 * q3), 2 * q0**2 + 2 * q2**2 - 1
    return np.degrees(np.arctan2(east, north)) % 360.0


def angle_gap(a, b) -> np.ndarray:
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("frame", ["ned", "android", "win8"])
def test_the_compass_line_says_which_heading_the_compass_column_is(tmp_path, capsys, frame):
    code, _, err = run(["orient", SAMPLE, "--frame", frame, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    line = next(x for x in err.splitlines() if x.strip().startswith("compass:"))
    c = table(tmp_path / "o.csv")
    gap = angle_gap(c["compass"], top_edge_bearing(c, frame))
    if frame == "android":
        assert "Android's legacy azimuth (Sensor.TYPE_ORIENTATION values[0]" in line
        assert "not the top edge's bearing (SensorManager.getOrientation's azimuth) when tilted" in line
        assert round(gap.max(), 1) == README_ANDROID_GAP  # the README's "up to 9.1 degrees" (VQF's orientation)
    else:
        axis = "x" if frame == "ned" else "y"
        assert f"the top edge's bearing (sensor {axis} axis, north at the identity)" in line
        assert "legacy" not in line
        assert gap.max() < 1e-6
