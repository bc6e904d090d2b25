"""Tests of ``sensorframes.log.recording`` and ``sensorframes.read_log``: one value for what a log means,
read once, the same for Python and the command line.

Expected values: the log's own numbers read with the standard library ``csv`` module, the note's
axis relabelling written out by hand, the command line's output file, VQF called directly.
"""

from __future__ import annotations

import builtins
import csv
import datetime
import subprocess
import sys
from pathlib import Path

import maglog
import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.log import recording
from sensorframes.log.settle import Origin, Unsettled

SAMPLE = commands.sample_path()
DATA = Path(__file__).resolve().parents[1] / "data"
EXCERPT = DATA / "xio_sensor_data_excerpt.csv"


def csv_columns(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    def value(text: str):
        return {"true": True, "false": False}.get(text, None) if text in ("true", "false") else float(text)

    return {name: np.array([value(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


def test_the_bundled_sample_reads_into_a_recording():
    rec = sf.read_log(SAMPLE)
    c = csv_columns(SAMPLE)
    assert rec.accel.shape == rec.gyro.shape == rec.mag.shape == (3000, 3) and rec.time.shape == (3000,)
    np.testing.assert_array_equal(rec.accel[:, 1], c["Accelerometer Y (g)"])
    np.testing.assert_array_equal(rec.mag[:, 2], c["Magnetometer Z (uT)"])
    np.testing.assert_array_equal(rec.time, c["Time (s)"])
    conv = rec.conventions
    assert (conv.layout, conv.axes.value, conv.axes.origin) == ("x-io", "NWU", Origin.LAYOUT)
    assert (conv.accel.sign.value, conv.accel.units.value, conv.gyro.units.value) == ("acceleration", "g", "deg/s")


def test_readings_are_the_note_relabelling_written_out():
    rec = sf.read_log(SAMPLE)
    r = rec.readings("ned")
    a, m = rec.accel, rec.mag
    # x-io NWU -> NED: x = N, y = -W, z = -U; acceleration-positive -> NED's gravity-positive: the sign flips
    np.testing.assert_array_equal(r.accel, -np.stack([a[:, 0], -a[:, 1], -a[:, 2]], axis=-1))
    np.testing.assert_array_equal(r.mag, np.stack([m[:, 0], -m[:, 1], -m[:, 2]], axis=-1))
    assert (r.accel_units, r.mag_units, r.gyro_units) == ("g", "uT", "deg/s")


@pytest.mark.parametrize("method, frame", [("vqf", "ned"), ("vqf-offline", "win8"), ("ecompass", "android")])
def test_recording_orient_equals_the_command_line(tmp_path, capsys, method, frame):
    out = tmp_path / "o.csv"
    code, _, err = run_cli(["orient", EXCERPT, "--method", method, "--frame", frame, "-o", out], capsys)
    assert code == 0, err
    cli = csv_columns(out)
    table = sf.read_log(EXCERPT).orient(method=method, frame=frame)
    assert list(table.columns) == list(cli)
    q = table.quaternion
    np.testing.assert_allclose(q, np.stack([cli[f"q{k}"] for k in range(4)], -1), atol=1e-9, rtol=0)
    np.testing.assert_allclose(table["compass"], cli["compass"], atol=1e-9)
    df = table.to_pandas() if _has("pandas") else None
    if df is not None:
        assert list(df.columns) == list(cli) and len(df) == len(q)


def test_recording_orient_takes_true_north_from_the_logs_place_and_date_as_the_command_line(tmp_path, capsys):
    pytest.importorskip("pyulog")
    pytest.importorskip("ppigrf")
    log = DATA / "layouts" / "px4_new.ulg"  # one GPS place (Zurich) and its date, 2024-06-01: IGRF-14's years
    out = tmp_path / "o.csv"
    code, _, err = run_cli(["orient", log, "-o", out], capsys)
    assert code == 0, err
    cli = csv_columns(out)
    table = sf.read_log(log).orient()
    assert list(table.columns) == list(cli)
    # the model called at the GPS fix the ULog holds
    wanted = sf.geomag.igrf_field(47.3769, 8.5417, 0.0, datetime.date(2024, 6, 1)).declination
    np.testing.assert_allclose(table["declination"], wanted, atol=1e-9)
    np.testing.assert_allclose(table["true_heading"], cli["true_heading"], atol=1e-9)


@pytest.mark.parametrize("method, frame", [("vqf", "android"), ("vqf-offline", "ned")])
def test_recording_orient_adds_acceleration_and_vqf_state_as_the_command_line(tmp_path, capsys, method, frame):
    out = tmp_path / "o.csv"
    code, _, err = run_cli(["orient", EXCERPT, "--method", method, "--frame", frame, "--linear-acceleration",
                            "--vqf-state", "-o", out], capsys)
    assert code == 0, err
    cli = csv_columns(out)
    table = sf.read_log(EXCERPT).orient(method=method, frame=frame, linear_acceleration=True, vqf_state=True)
    assert list(table.columns) == list(cli) and list(cli)[-1] == "valid"
    for name in ("lin_ax", "lin_az", "earth_ay", "gyro_bias_z", "gyro_bias_sigma"):
        np.testing.assert_allclose(table[name], cli[name], atol=1e-9, rtol=0, err_msg=name)
    for name in ("rest_detected", "mag_dist_detected"):
        np.testing.assert_array_equal(table[name], cli[name].astype(bool))
    with pytest.raises(ValueError, match="needs gyro-aided fusion"):
        sf.read_log(EXCERPT).orient(method="ecompass", linear_acceleration=True)


def test_recording_orient_is_vqf_called_directly_on_the_readings():
    vqf = pytest.importorskip("vqf")
    rec = sf.read_log(SAMPLE)
    table = rec.orient(method="vqf", frame="ned")
    r = rec.readings("ned")
    # VQF's own axes: ENU, rad/s, m/s^2 specific force (= acceleration-positive); NED -> ENU relabelling
    to_enu = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    gyr = np.radians(r.gyro) @ to_enu.T
    acc = -(r.accel @ to_enu.T) * sf.units.STANDARD_GRAVITY  # NED is gravity-positive
    mag = r.mag @ to_enu.T
    rate = 1.0 / np.median(np.diff(rec.time))
    q = vqf.VQF(1.0 / rate).updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc),
                                         np.ascontiguousarray(mag))["quat9D"]
    # VQF's sensor->earth quaternion: body vectors to ENU; the project's NED R = (NED<-ENU) A(q) ... transposed
    from scipy.spatial.transform import Rotation

    body_to_enu = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    ned_from_enu = to_enu.T
    R = (ned_from_enu @ body_to_enu @ to_enu.T).transpose(0, 2, 1)  # global (NED) -> sensor (NED axes)
    np.testing.assert_allclose(sf.matrix_from_quaternion(table.quaternion), R, atol=1e-9)


def _has(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def remapped_device(tmp_path):
    """The simulated device of ``maglog`` with its magnetometer's raw axes (x, y, z) lying along the
    accelerometer's (z, x, y), so ``mag_axes="y,z,x"``, and a known distortion in those raw axes; with
    the raw axes and the undistorted readings written out by hand."""
    sim = maglog.simulate(seconds=40.0)
    raw_axes = [2, 0, 1]  # raw x is the accelerometer's z, raw y its x, raw z its y
    mag = maglog.distort(sim["mag"][:, raw_axes])
    log = maglog.write_log(tmp_path / "remapped.csv", sim, mag)
    rec = sf.read_log(log, axes="NED", accel_sign="acceleration", accel_units="g", gyro_units="deg/s",
                      mag_units="uT", mag_axes="y,z,x", time_units="s")
    return sim, rec, raw_axes, mag


def test_recording_calibrate_magnetometer_judges_in_the_magnetometers_own_axes(tmp_path):
    sim, rec, raw_axes, _ = remapped_device(tmp_path)
    cal = rec.calibrate_magnetometer()
    assert cal.model == 10 and cal.evidence.helps
    np.testing.assert_allclose(cal.offset, maglog.HARD_IRON, atol=0.5)  # in the raw axes, where it was added
    # the same as the function given the log's readings (as written: 6 decimals), the other sensors turned
    # into the raw axes here, by hand
    direct = sf.calibrate_magnetometer(rec.mag, accel=rec.accel[:, raw_axes], gyro=rec.gyro[:, raw_axes],
                                       rate_hz=100.0, gyro_units="deg/s", accel_units="g")
    np.testing.assert_allclose(cal.offset, direct.offset, rtol=1e-9, atol=1e-9)
    for ours, theirs in zip(cal.evidence.figures, direct.evidence.figures):
        assert ours.verdict is theirs.verdict and ours.verdict is not sf.Verdict.UNAVAILABLE \
            or ours.kind.value in ("dip_model", "field_model")  # the log says nothing of where it was
        assert ours.calibrated == pytest.approx(theirs.calibrated, rel=1e-6, nan_ok=True)
    # and it undoes the distortion: the heading against the undistorted device's
    good = sf.read_log(maglog.write_log(tmp_path / "good.csv", sim), axes="NED", accel_sign="acceleration",
                       accel_units="g", gyro_units="deg/s", mag_units="uT", mag_axes="x,y,z", time_units="s")
    truth = good.orient(method="ecompass")["compass"]
    fixed, raw = (rec.orient(method="ecompass", mag_cal=c)["compass"] for c in (cal, None))
    def rms(a):
        return np.sqrt(np.mean(((a - truth + 180) % 360 - 180) ** 2))
    assert rms(raw) > 10.0 and rms(fixed) < 0.5


def test_recording_calibrate_magnetometer_refuses_as_orient_does(tmp_path, capsys):
    rec = sf.read_log(EXCERPT)  # the x-io recording, every 20th row: only the sphere is determined
    with pytest.raises(sf.CalibrationRefused) as refused:
        rec.calibrate_magnetometer()
    causes = {r.model: r.cause.value for r in refused.value.refusals}
    assert causes == {10: "not_determined", 7: "not_determined", 4: "evidence"}
    # the same figures as orient --mag-cal auto prints for the same log
    code, _, err = run_cli(["orient", EXCERPT, "--mag-cal", "auto", "-o", tmp_path / "out.csv"], capsys)
    assert code == 0, err
    said = err.split("model 4 does not help: ")[1].split(")\n")[0]
    assert "gyro_agreement" in said and said in str(refused.value)


def test_recording_calibrate_magnetometer_needs_a_magnetometer(tmp_path):
    sim = maglog.simulate(seconds=5.0)
    log = tmp_path / "imu.csv"
    np.savetxt(log, np.column_stack([sim["t"], sim["accel"], sim["gyro"]]), delimiter=",",
               header="time,ax,ay,az,gx,gy,gz", comments="", fmt="%.6f")
    rec = sf.read_log(log, axes="NED", accel_sign="acceleration", accel_units="g", gyro_units="deg/s",
                      time_units="s")
    with pytest.raises(ValueError, match="no magnetometer"):
        rec.calibrate_magnetometer()


def test_units_and_recording_import_numpy_only():
    code = ("import sys, sensorframes.units, sensorframes.log.recording, sensorframes.log.conventions, "
            "sensorframes.log.settle, sensorframes.orient.block, sensorframes.timebase; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'pyarrow', 'pandas', 'scipy', 'vqf', "
            "'matplotlib', 'pyulog', 'imufusion', 'wmm_calculator', 'dask'}))")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "[]\n"


def _count_opens(monkeypatch, path: Path) -> list:
    opened: list = []
    real = builtins.open

    def counting(file, *args, **kwargs):
        if isinstance(file, (str, Path)) and Path(file).resolve() == path.resolve():
            opened.append(file)
        return real(file, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", counting)
    return opened


@pytest.mark.parametrize("flags, most", [((), 2), (("--method", "ecompass"), 2), (("--mag-cal", "auto"), 3)])
def test_an_orient_run_opens_its_input_at_most_twice(tmp_path, capsys, monkeypatch, flags, most):
    opened = _count_opens(monkeypatch, EXCERPT)
    code, _, err = run_cli(["orient", EXCERPT, *flags, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert 1 <= len(opened) <= most, opened


def test_a_merged_log_is_merged_once(tmp_path, capsys, monkeypatch):
    import dataclasses

    from sensorframes.readers import formats

    calls = []
    real = formats.by_name("sensor-logger")

    def counting(*args, **kwargs):
        calls.append(args)
        return real.read(*args, **kwargs)

    patched = tuple(dataclasses.replace(f, read=counting) if f is real else f for f in formats.registered())
    monkeypatch.setattr(formats, "registered", lambda: patched)  # the registry's reader of the format, counted
    folder = DATA / "layouts" / "sensor_logger"
    code, _, err = run_cli(["orient", folder, "--accel-sign", "acceleration", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert len(calls) == 1


@pytest.mark.parametrize("entry", ["orient", "read_log"])
def test_a_ulog_is_parsed_once(tmp_path, capsys, monkeypatch, entry):
    pyulog = pytest.importorskip("pyulog")
    made = []
    real = pyulog.ULog

    class Counting(real):
        def __init__(self, *args, **kwargs):
            made.append(args)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(pyulog, "ULog", Counting)
    log = DATA / "layouts" / "px4_new.ulg"
    if entry == "orient":
        code, _, err = run_cli(["orient", log, "-o", tmp_path / "o.csv"], capsys)
        assert code == 0, err
    else:
        assert sf.read_log(log).accel.shape[1] == 3
    assert len(made) == 1


@pytest.mark.parametrize("command", ["inspect", "calibrate"])
def test_inspect_and_calibrate_read_standard_input(command, tmp_path):
    args = [sys.executable, "-m", "sensorframes.cli", command, "-"]
    log = EXCERPT
    if command == "calibrate":  # a distorted simulated sensor, whose calibration its evidence keeps
        sim = maglog.simulate(seconds=20.0)
        log = maglog.write_log(tmp_path / "log.csv", sim, maglog.distort(sim["mag"]))
        args += ["-q", *maglog.CAL_FLAGS]
    with open(log, "rb") as fh:
        done = subprocess.run(args, stdin=fh, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    if command == "inspect":
        assert "x-io" in done.stdout and "<stdin>" in done.stdout
    else:
        assert '"offset"' in done.stdout


def test_what_nothing_settles_is_refused_naming_every_keyword():
    path = DATA / "layouts" / "named.csv"
    with pytest.raises(Unsettled) as exc:
        sf.read_log(path, time_units="s")
    text = str(exc.value)
    names = {m.parameter for m in exc.value.missing}
    assert "axes" in names and names <= {"axes", "accel_sign", "accel_units", "gyro_units", "mag_axes"}
    assert "accel_sign=" in text and "--accel-sign" not in text
    assert "location=" in text and "--" not in text  # the reasons' own advice too ("give location= LAT,LON")


def test_the_rate_refusal_names_the_row_that_does_not_increase_past_missing_stamps():
    t = np.arange(20.0)
    t[3] = np.nan  # a missing stamp is skipped, as the step statistics skip it
    t[10] = t[9]  # data row 11 (the 11th stamp) repeats the 10th
    with pytest.raises(ValueError, match=r"does not increase at data row 11, 9\.0 after 9\.0"):
        recording.fixed_rate(t, "s", "t")
    ints = np.arange(20, dtype=np.int64)
    ints[5] = 2
    with pytest.raises(ValueError, match="goes backwards at data row 6, 2 after 4"):
        recording.fixed_rate(ints, "s", "t")
