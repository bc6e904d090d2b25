"""The ``sensorframes`` command line: orient, convert, figures, plot (run in-process through ``main``).

Expected values are computed independently: the x-io readings are re-expressed in NED by hand
(the data README: ``(-ax, ay, az)``, ``(mx, -my, -mz)``) and handed to the library's eCompass.
"""

from __future__ import annotations

import csv
import gzip
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from conftest import xio_recording
from logtools import run_cli

import sensorframes as sf
from sensorframes import cli
from sensorframes.cli import commands
from sensorframes.cli.orient import ORIENT_COLUMNS

RECORDING = xio_recording()  # the full recording when present, else the committed excerpt
SAMPLE = commands.sample_path()


def read_table(path):
    path = str(path)
    if path.endswith(".parquet"):
        return pq.read_table(path)
    return pacsv.read_csv(path)


def col(table, name):
    return table.column(name).to_numpy(zero_copy_only=False)


def xio_expected(path, frame="ned"):
    """The library's eCompass on x-io readings converted by hand into ``frame``'s axes and sign.

    x-io is NWU and acceleration-positive (data README). NED, gravity-positive: ``(-ax, ay, az)``
    and ``(mx, -my, -mz)``. ENU (x = -W, y = N, z = U): ``(-ay, ax, az)`` for both sensors; Android
    is acceleration-positive like x-io, Windows 8 gravity-positive (accelerometer negated).
    """
    t = pacsv.read_csv(str(path))
    ax, ay, az = (col(t, f"Accelerometer {c} (g)") for c in "XYZ")
    mx, my, mz = (col(t, f"Magnetometer {c} (uT)") for c in "XYZ")
    if frame == "ned":
        a, m = np.stack([-ax, ay, az], -1), np.stack([mx, -my, -mz], -1)
    else:
        sign = 1.0 if frame == "android" else -1.0
        a, m = sign * np.stack([-ay, ax, az], -1), np.stack([-my, mx, mz], -1)
    f = sf.frame(frame)
    R, incl = f.ecompass(a, m)
    return f.angles(R), incl


def circular_diff(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


def run(args, capsys):
    return run_cli(args, capsys, ecompass=True)


# -- the README's first command -----------------------------------------------------------------


def test_bundled_sample_prints_summary_and_first_rows(capsys):
    code, out, err = run(["orient"], capsys)
    assert code == 0
    lines = out.splitlines()
    assert len(lines) == 1 + commands.DEMO_ROWS
    assert lines[0].split(",")[:4] == ["Time (s)", "Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)"]
    assert lines[0].split(",")[4:] == list(ORIENT_COLUMNS)
    assert "rows:            3000" in err and "invalid rows:    0" in err and "x-io layout" in err
    assert (SAMPLE.parent / "LICENSE-xio_sample.md").read_text().count("MIT License") == 1


def test_bundled_sample_is_an_excerpt_of_the_recording(record_property):
    """Against the full recording when present (its first 3000 rows), else against the committed
    excerpt (every 20th row of the same recording: its first 150 rows are every 20th sample row)."""
    record_property("data", RECORDING.label)
    sample = SAMPLE.read_text().splitlines()
    assert len(sample) == 3001
    rows = RECORDING.path.read_text().splitlines()
    assert rows[0] == sample[0], RECORDING.label
    assert rows[1 : 1 + 3000 // RECORDING.step] == sample[1::RECORDING.step], RECORDING.label


def test_sample_to_file_has_every_row(tmp_path, capsys):
    code, out, err = run(["orient", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0 and out == ""
    t = read_table(tmp_path / "o.csv")
    assert t.num_rows == 3000
    angles, incl = xio_expected(SAMPLE)
    assert circular_diff(col(t, "compass"), angles.compass).max() < 1e-9
    np.testing.assert_allclose(col(t, "inclination"), incl, atol=1e-9)


# -- the real recording ------------------------------------------------------------------------------


@pytest.fixture
def xio(record_property):
    """The x-io recording: the full one when present, else the committed excerpt (every 20th row);
    each test records which (``record_property("data", ...)``, the JUnit report) and names it on failure."""
    record_property("data", RECORDING.label)
    return RECORDING.path


def test_xio_recording_compass_equals_library_ecompass_on_every_row(xio, tmp_path, capsys):
    code, _, err = run(["orient", xio, "-o", tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    t = read_table(tmp_path / "o.parquet")
    angles, incl = xio_expected(xio)
    assert t.num_rows == len(incl) == RECORDING.rows, RECORDING.label
    assert col(t, "valid").all()
    assert circular_diff(col(t, "compass"), angles.compass).max() < 1e-9
    for name in ("roll", "pitch", "tilt"):
        np.testing.assert_allclose(col(t, name), getattr(angles, name), atol=1e-9)
    np.testing.assert_allclose(col(t, "inclination"), incl, atol=1e-9)
    # quaternion: the same rotation (its matrix's z column is the NED down direction)
    q = np.stack([col(t, f"q{k}") for k in range(4)], -1)
    assert (q[:, 0] >= 0).all()
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(col(t, "Time (s)"), col(pacsv.read_csv(str(xio)), "Time (s)"))


@pytest.mark.parametrize("frame", ["android", "win8"])
def test_other_frames_equal_library_ecompass_on_hand_converted_readings(xio, tmp_path, capsys, frame):
    code, _, _ = run(["orient", xio, "--frame", frame, "-o", tmp_path / "o.parquet", "-q"], capsys)
    assert code == 0
    t = read_table(tmp_path / "o.parquet")
    angles, incl = xio_expected(xio, frame)
    assert circular_diff(col(t, "compass"), angles.compass).max() < 1e-9
    for name in ("roll", "pitch", "yaw", "tilt"):
        np.testing.assert_allclose(col(t, name), getattr(angles, name), atol=1e-9)
    np.testing.assert_allclose(col(t, "inclination"), incl, atol=1e-9)
    # tilt and inclination are physical: the same as in NED; the heading agrees where the device is level
    ned, ned_incl = xio_expected(xio, "ned")
    np.testing.assert_allclose(col(t, "tilt"), ned.tilt, atol=1e-9)
    np.testing.assert_allclose(col(t, "inclination"), ned_incl, atol=1e-9)
    level = ned.tilt < 2.0
    assert level.sum() > 1000 // RECORDING.step, RECORDING.label
    assert circular_diff(col(t, "compass")[level], ned.compass[level]).max() < 0.1


def test_formats_and_chunk_sizes_give_identical_values(xio, tmp_path, capsys):
    gz = tmp_path / "in.csv.gz"
    with open(xio, "rb") as src, gzip.open(gz, "wb") as dst:
        shutil.copyfileobj(src, dst)
    # row groups and batches scaled with the data, so that the excerpt is cut into pieces too
    pq.write_table(pacsv.read_csv(str(xio)), tmp_path / "in.parquet", row_group_size=1000 // RECORDING.step)
    runs = {
        "whole.csv": [xio],
        "small.csv": [xio, "--block-size", "3000"],
        "gz.csv.gz": [gz, "--block-size", "5000"],
        "pq.parquet": [tmp_path / "in.parquet", "--batch-rows", str(777 // RECORDING.step)],
    }
    tables = {}
    for out, args in runs.items():
        code, _, err = run(["orient", *args, "-o", tmp_path / out, "-q"], capsys)
        assert code == 0, err
        tables[out] = read_table(tmp_path / out)
    ref = tables["whole.csv"]
    for name, t in tables.items():
        assert t.column_names == ref.column_names, name
        for c in ref.column_names:
            np.testing.assert_array_equal(col(t, c), col(ref, c), err_msg=f"{name} {c} on {RECORDING.label}")


def test_continuous_traces_are_independent_of_chunking(xio, tmp_path, capsys):
    for out, extra in (("a.csv", []), ("b.csv", ["--block-size", "2000"])):
        assert run(["orient", xio, "--continuous", "-o", tmp_path / out, "-q", *extra], capsys)[0] == 0
    a, b = read_table(tmp_path / "a.csv"), read_table(tmp_path / "b.csv")
    angles, _ = xio_expected(xio)
    R = sf.NED.matrix(angles.roll, angles.pitch, angles.yaw)
    whole = sf.NED.angles(R, continuous=True)
    for name in ("roll", "pitch", "yaw", "compass"):
        np.testing.assert_array_equal(col(a, name), col(b, name))
        np.testing.assert_allclose(col(a, name), getattr(whole, name), atol=1e-6)
        assert np.abs(np.diff(col(a, name))).max() <= 180.0  # unwrapped: no 360-degree jumps
    # and it is the same orientation as the plain run, modulo 360
    assert circular_diff(col(a, "compass"), angles.compass).max() < 1e-6


def test_plain_layout_with_flags_and_degenerate_rows(tmp_path, capsys):
    path = tmp_path / "plain.csv"
    rows = [
        [0.0, 0.0, 0.0, 9.80665, 0.0, 20.0, -40.0],  # ENU (y forward), acceleration-positive, flat, north
        [0.1, 0.0, 0.0, 0.0, 0.0, 20.0, -40.0],  # free fall: degenerate
        [0.2, 0.0, 0.0, 9.80665, 0.0, 0.0, -40.0],  # field along gravity: degenerate
        [0.3, 0.0, 0.0, 9.80665, -20.0, 20.0, -40.0],  # north 45 degrees left of y: heading 45 (north-east)
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "ax", "ay", "az", "mx", "my", "mz"])
        w.writerows(rows)
    code, _, err = run(["orient", path, "--axes", "ENU", "--accel-sign", "acceleration", "--accel-units", "m/s^2",
                        "--mag-axes", "x,y,z", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    t = read_table(tmp_path / "o.csv")
    assert col(t, "valid").tolist() == [True, False, False, True]
    assert "invalid rows:    2" in err
    np.testing.assert_allclose(col(t, "compass")[[0, 3]], [0.0, 45.0], atol=1e-9)
    np.testing.assert_allclose(col(t, "inclination")[[0, 3]],
                               [np.degrees(np.arctan2(40, 20)), np.degrees(np.arctan2(40, np.hypot(20, 20)))])
    assert np.isnan(col(t, "roll")[1]) and np.isnan(col(t, "q0")[2])
    np.testing.assert_array_equal(col(t, "time"), [0.0, 0.1, 0.2, 0.3])


def test_stdout_csv_is_the_same_as_the_file(tmp_path, capsys):
    code, out, _ = run(["orient", SAMPLE, "-q"], capsys)
    assert code == 0
    assert run(["orient", SAMPLE, "-q", "-o", tmp_path / "o.csv"], capsys)[0] == 0
    assert out == (tmp_path / "o.csv").read_text()


def test_unknown_layout_is_a_usage_error(tmp_path, capsys):
    (tmp_path / "u.csv").write_text("alpha,beta\n1,2\n")
    code, out, err = run(["orient", tmp_path / "u.csv", "-o", tmp_path / "o.csv"], capsys)
    assert code == 2
    assert "'alpha', 'beta'" in err and "--accel" in err and "--axes" in err
    assert not (tmp_path / "o.csv").exists()


# -- convert -------------------------------------------------------------------------------------


def test_convert_round_trip_through_android_and_win8(tmp_path, capsys):
    assert run(["orient", "-o", tmp_path / "o.parquet", "-q"], capsys)[0] == 0
    o = read_table(tmp_path / "o.parquet")
    code, _, err = run(["convert", tmp_path / "o.parquet", "--to-frame", "android", "-o", tmp_path / "a.csv"], capsys)
    assert code == 0, err
    a = read_table(tmp_path / "a.csv")
    assert a.column_names == ["Time (s)", "roll", "pitch", "yaw", "compass", "tilt"]
    # the same as orient's own Android output (eCompass run in the Android frame)
    assert run(["orient", "--frame", "android", "-o", tmp_path / "oa.parquet", "-q"], capsys)[0] == 0
    oa = read_table(tmp_path / "oa.parquet")
    for name in ("roll", "pitch", "yaw", "tilt"):
        np.testing.assert_allclose(col(a, name), col(oa, name), atol=1e-9)
    assert circular_diff(col(a, "compass"), col(oa, "compass")).max() < 1e-9
    np.testing.assert_allclose(col(a, "tilt"), col(o, "tilt"), atol=1e-9)
    code, _, err = run(["convert", tmp_path / "a.csv", "--from-frame", "android", "--to-frame", "win8",
                        "--to-repr", "quaternion", "-o", tmp_path / "w.csv"], capsys)
    assert code == 0, err
    w = read_table(tmp_path / "w.csv")
    code, _, err = run(["convert", tmp_path / "w.csv", "--from-frame", "win8", "--to-frame", "ned",
                        "--to-repr", "quaternion", "-o", tmp_path / "n.csv"], capsys)
    assert code == 0, err
    n = read_table(tmp_path / "n.csv")
    q_back = np.stack([col(n, f"q{k}") for k in range(4)], -1)
    q_orig = np.stack([col(o, f"q{k}") for k in range(4)], -1)
    np.testing.assert_allclose(np.abs(np.sum(q_back * q_orig, axis=1)), 1.0, atol=1e-12)
    assert w.num_rows == n.num_rows == 3000


def test_convert_matrix_columns_named_by_flag(tmp_path, capsys):
    R = sf.NED.matrix([10.0, -20.0], [5.0, 60.0], [30.0, 300.0])
    with open(tmp_path / "m.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list("abcdefghi"))
        w.writerows(R.reshape(2, 9).tolist())
    code, _, err = run(["convert", tmp_path / "m.csv", "--columns", "a,b,c,d,e,f,g,h,i", "--from-frame", "ned",
                        "-o", tmp_path / "e.csv"], capsys)
    assert code == 0, err
    e = read_table(tmp_path / "e.csv")
    np.testing.assert_allclose(col(e, "roll"), [10, -20], atol=1e-9)
    np.testing.assert_allclose(col(e, "pitch"), [5, 60], atol=1e-9)
    np.testing.assert_allclose(col(e, "yaw"), [30, 300], atol=1e-9)


# -- interface -------------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["orient", "convert", "figures", "plot"])
def test_help_has_an_example(command, capsys):
    code, out, _ = run([command, "--help"], capsys)
    assert code == 0
    assert "example" in out and f"sensorframes {command}" in out


def test_usage_errors_exit_2(tmp_path, capsys):
    assert run([], capsys)[0] == 2
    assert run(["orient", "--frame", "nope"], capsys)[0] == 2
    code, _, err = run(["orient", tmp_path / "missing.csv"], capsys)
    assert code == 2 and "missing.csv" in err and "no such file" in err


def test_entry_point_runs_as_a_program(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "sensorframes.cli", "orient", "-q", "-o", str(tmp_path / "o.csv")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert read_table(tmp_path / "o.csv").num_rows == 3000


def test_plot_and_figures_are_wired_to_plots(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    from sensorframes.cli import plots

    assert run(["orient", "-q", "-o", tmp_path / "o.csv"], capsys)[0] == 0
    code, out, err = run(["plot", tmp_path / "o.csv", "-o", tmp_path / "o.png"], capsys)
    assert code == 0, err
    assert (tmp_path / "o.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    calls = []

    def fake(out_dir, continuous=True):  # drawn in a staging folder inside DIR, then moved into DIR
        calls.append((Path(out_dir).parent, continuous))
        (Path(out_dir) / "a.png").write_bytes(b"png")
        return [Path(out_dir) / "a.png"], "TABLE"

    monkeypatch.setattr(plots, "draw_figures", fake)
    code, out, _ = run(["figures", "-o", tmp_path / "figs"], capsys)
    assert code == 0 and calls == [(tmp_path / "figs", True)] and "TABLE" in out
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["a.png"]


def test_progress_bar_only_on_a_terminal(tmp_path, monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for quiet, tty in ((False, True), (True, True), (False, False)):
        err = Terminal() if tty else io.StringIO()
        monkeypatch.setattr(sys, "stderr", err)
        out = tmp_path / f"o-{quiet}-{tty}.csv"
        assert cli.main(["orient", "-o", str(out), "--block-size", "20000", "--method", "ecompass"]
                        + (["-q"] if quiet else [])) == 0
        text = err.getvalue()
        assert ("B/s" in text) == (tty and not quiet), (quiet, tty, text)
        assert ("rows:" in text) == (not quiet)
