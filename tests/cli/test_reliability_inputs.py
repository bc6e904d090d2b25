"""Issue 22, inputs: numeric flags range-checked, bounded work on hostile inputs (malformed rows, zip
bombs, endless stdin), FIFOs, block-size independence, time stamps, messages. Item numbers are issue 22's.
"""

from __future__ import annotations

import csv
import io
import os
import subprocess
import sys
import threading
import warnings
import zipfile
from pathlib import Path

import maglog
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from logtools import run_cli
from test_reliability_outputs import ORIENT_FLAGS, sensor_logger, sphere_log

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.cli.timecheck import TimeWatch
from sensorframes.errors import DataError
from sensorframes.readers import read
from sensorframes.readers.formats import sensorlogger
from sensorframes.readers.log import KEPT_ERRORS, LogSource
from sensorframes.readers.read import Chunk, Reader

SRC = str(Path(__file__).resolve().parents[2] / "src")


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err and "internal error" not in err, err
    return lines[0]


# -- 6: --declination, --location's altitude, --rate ------------------------------------------------------------


@pytest.mark.parametrize("flags", [["--declination=nan"], ["--declination=inf"], ["--declination=1e308"],
                                   ["--declination=-181"], ["--location", "45,7,-7000"], ["--location", "45,7,900"],
                                   ["--rate", "inf", "--lpf", "0.5"], ["--rate", "nan", "--lpf", "0.5"]])
def test_numeric_flags_out_of_range_are_usage_errors(tmp_path, capsys, flags):
    code, _, err = run_cli(["orient", "-o", tmp_path / "o.csv", "--method", "ecompass", *flags], capsys)
    assert code == 2, err
    line = one_line(err)
    if "--location" in flags:
        assert "-1" in line and "850" in line and "km" in line


def test_a_declination_and_an_altitude_in_range_are_accepted(tmp_path, capsys):
    code, _, err = run_cli(["orient", "-q", "-o", tmp_path / "o.csv", "--method", "ecompass", "--declination=-180"],
                           capsys)
    assert code == 0, err
    code, _, err = run_cli(["orient", "-q", "-o", tmp_path / "p.csv", "--method", "ecompass", "--location",
                            "45,7,0.4"], capsys)
    assert code == 0, err


# -- 9: time going backwards or irregular anywhere in the log -------------------------------------------------


def _chunks(t, per=4):
    return [Chunk({"t": pa.array(t[k:k + per])}, 2 + k, len(t[k:k + per])) for k in range(0, len(t), per)]


def test_time_watch_names_the_line_where_time_goes_backwards():
    t = np.arange(20, dtype=np.int64) * 10
    t[13] = t[12]  # line 15: the 14th data row stands still
    watch = TimeWatch("t", 10.0, 100.0, "log.csv", checked=0)
    with pytest.raises(DataError) as caught:
        for chunk in _chunks(t):
            watch.feed(chunk)
    assert caught.value.line == 15 and caught.value.path == "log.csv" and "backwards" in str(caught.value)


def test_time_watch_counts_irregular_steps_and_refuses_beyond_the_share():
    t = np.arange(1000, dtype=np.float64) * 0.01
    t[600:] += 0.5  # one gap at line 602
    watch = TimeWatch("t", 0.01, 100.0, "log.csv", checked=100)
    for chunk in _chunks(t, 64):
        watch.feed(chunk)
    lines = watch.finish()
    assert watch.irregular == 1 and "line 602" in lines[0]
    t = np.cumsum(np.where(np.arange(1000) % 50 == 0, 0.03, 0.01))  # 2% of the steps three times as long
    watch = TimeWatch("t", 0.01, 100.0, "log.csv", checked=100)
    for chunk in _chunks(t, 64):
        watch.feed(chunk)
    with pytest.raises(DataError, match="fixed rate"):
        watch.finish()


def test_orient_refuses_time_going_backwards_after_the_sample(tmp_path, capsys):
    n = 200_100  # the rate is read from the first 200,000 rows; row 200,050 goes backwards
    t = np.arange(n) * 0.01
    t[200_050] = 0.0
    acc = np.tile([0.0, 0.0, 1.0], (n, 1))
    mag = np.tile([20.0, 0.0, -40.0], (n, 1))
    table = pa.table({"time": t, **{f"a{c}": acc[:, k] for k, c in enumerate("xyz")},
                      **{f"m{c}": mag[:, k] for k, c in enumerate("xyz")}})
    pq.write_table(table, tmp_path / "log.parquet")
    code, _, err = run_cli(["orient", tmp_path / "log.parquet", "-o", tmp_path / "o.parquet", "--method", "ecompass",
                            "--lpf", "0.5", "--time-units", "s", "--axes", "NED", "--accel-sign", "acceleration",
                            "--mag-axes", "x,y,z"], capsys)
    assert code == 1
    assert "log.parquet:200051" in one_line(err) and "backwards" in err
    assert not (tmp_path / "o.parquet").exists()


# -- 10: bounded work ------------------------------------------------------------------------------------------


def test_a_log_of_malformed_rows_is_not_read_to_its_end_by_the_sample(tmp_path):
    path = tmp_path / "bad.csv"
    with open(path, "w") as fh:
        fh.write("time,ax,ay,az,mx,my,mz\n")
        fh.write("0,0,0,1,20,0,-40\n")
        fh.write('0,"1\n2",0,1,20,0,-40\n' * 200_000)  # a quoted field with a line end inside
    with Reader(path, block_bytes=4096) as reader:
        source = LogSource(reader)
        sample = source._read(["ax", "ay", "az", "mx", "my", "mz"], "time", 1000)
        assert sample.rows == 1 and not sample.complete
        assert source.skipped_count == 1000 and len(source.skipped) == KEPT_ERRORS
        assert reader.position < reader.size / 10


def test_inspect_of_malformed_rows_reads_a_bounded_sample(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("ax,ay,az\n" + "0,0,1\n" * 50 + "x,y,z\n" * 3000 + "0,0,1\n" * 50)
    code, out, err = run_cli(["inspect", path, "--json", "--rows", "1000"], capsys)
    assert code == 0, err
    assert "1000 malformed rows left out" in out
    path.write_text("ax,ay,az\n" + "x,y,z\n" * 30_000)
    code, out, err = run_cli(["inspect", path, "--json", "--rows", "1000"], capsys)
    assert code == 1 and "bad.csv:2: column 1 ('ax')" in one_line(err)


def quoted_log(path: Path, repeats: int, closed_later: bool) -> Path:
    """300 good rows, a quote opened and never closed (line 302), then quoted fields holding line ends."""
    with open(path, "w") as fh:
        fh.write("ax,ay,az,mx,my,mz\n" + "0,0,1,20,0,-40\n" * 300)
        fh.write('0,0,"1,20,0,-40\n')
        fh.write('0,"1\n\n2",0,1,20,"0\n-40"\n' * repeats)
        if closed_later:
            fh.write('"\n' + "0,0,1,20,0,-40\n" * 300)
    return path


@pytest.mark.parametrize("closed_later", [False, True])
def test_a_quote_never_closed_and_quoted_line_ends_stay_in_blocks(tmp_path, capsys, monkeypatch, closed_later):
    """No quote spans a line (a quoted line end is a malformed row): Arrow never gets more than a block and
    its last line, and the sample stops after its bound of bad rows (the 2 GB ``inspect`` of issue 22)."""
    path = quoted_log(tmp_path / "quoted.csv", 5_000, closed_later)
    code, out, err = run_cli(["inspect", path, "--rows", "1000"], capsys)
    assert code == 0, err
    good = 600 if closed_later else 300  # the block's good rows, the 300 after the quote closes too
    assert f"rows:          {good} (the first {good} of more)" in out
    assert "1000 malformed rows left out of the sample, the first: " in out
    assert f"{path}:302: malformed CSV row: unexpected end of data" in out
    path = quoted_log(tmp_path / "big.csv", 100_000, closed_later)  # 2.4 MB
    blocks = []
    cut = Reader._blocks

    def recording(self):
        for block, first in cut(self):
            blocks.append(len(block))
            yield block, first

    monkeypatch.setattr(Reader, "_blocks", recording)
    with Reader(path, block_bytes=16_384) as reader:
        sample = LogSource(reader)._read(["ax", "ay", "az", "mx", "my", "mz"], None, 1000)
        assert sample.rows == 300 and not sample.complete
        assert max(blocks) <= 16_384 + read.MAX_LINE_BYTES
        assert reader.position < reader.size / 10


def test_a_zip_member_larger_than_the_bound_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    folder = sensor_logger(tmp_path)
    archive = tmp_path / "phone.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in folder.iterdir():
            zf.write(p, p.name)
    monkeypatch.setattr(sensorlogger, "MAX_MEMBER_BYTES", 100)
    code, _, err = run_cli(["orient", archive, "-o", tmp_path / "o.csv", "--method", "ecompass"], capsys)
    assert code == 1 and "at most 100" in one_line(err)


def test_a_damaged_zip_member_is_bad_data(tmp_path, capsys):
    folder = sensor_logger(tmp_path)
    archive = tmp_path / "phone.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("TotalAcceleration.csv", (folder / "TotalAcceleration.csv").read_text() * 50)
    data = bytearray(archive.read_bytes())
    start = data.index(b"TotalAcceleration.csv") + len("TotalAcceleration.csv")
    for k in range(start + 20, start + 60):  # the deflated data, not the headers
        data[k] ^= 0x5A
    archive.write_bytes(bytes(data))
    code, _, err = run_cli(["orient", archive, "-o", tmp_path / "o.csv", "--method", "ecompass"], capsys)
    assert code == 1, err
    one_line(err)


class _Endless(io.RawIOBase):
    """A stdin that never ends (``/dev/zero``, ``yes``): ``unit`` repeated; counts what was read."""

    def __init__(self, unit: bytes):
        self.unit, self.read_bytes = unit, 0

    def readable(self):
        return True

    def readinto(self, buf):
        n = len(buf)
        buf[:n] = (self.unit * (n // len(self.unit) + 1))[:n]
        self.read_bytes += n
        return n


@pytest.mark.parametrize("unit", [b"\0", b"abc"], ids=["NUL", "no line end"])
def test_endless_stdin_is_refused_after_its_header(monkeypatch, capsys, unit):
    endless = _Endless(unit)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BufferedReader(endless)))
    code, _, err = run_cli(["inspect", "-"], capsys)
    assert code == 1 and "<stdin>:1" in one_line(err)
    assert endless.read_bytes < 4 << 20


# -- 11, 19: FIFOs and /dev/stdin ----------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["inspect", "calibrate"])
def test_inspect_and_calibrate_read_a_fifo_whole(tmp_path, capsys, command):
    log = sphere_log(tmp_path / "log.csv")
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)

    def feed():
        with open(fifo, "wb") as fh:
            fh.write(log.read_bytes())

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    extra = ["--mag-units", "uT", "-o", tmp_path / "cal.json"] if command == "calibrate" else []
    code, out, err = run_cli([command, fifo, *extra], capsys)
    writer.join(30)
    assert code == 0, err
    if command == "calibrate":
        assert "2000 of 2000 rows fitted" in err
    else:
        assert "2000" in out or "2,000" in out


def test_inspect_dev_stdin_reads_the_whole_log(tmp_path):
    log = commands.sample_path()
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    piped = subprocess.run([sys.executable, "-m", "sensorframes.cli", "inspect", "/dev/stdin", "--json"],
                           input=log.read_bytes(), capture_output=True, env=env, timeout=300)
    direct = subprocess.run([sys.executable, "-m", "sensorframes.cli", "inspect", str(log), "--json"],
                            capture_output=True, env=env, timeout=300)
    assert piped.returncode == 0, piped.stderr
    assert piped.stdout.replace(b"/dev/stdin", str(log).encode()) == direct.stdout


def test_a_pipe_separated_log_is_read(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv")
    piped = tmp_path / "pipe.csv"
    piped.write_text(log.read_text().replace(",", "|"))
    code, _, err = run_cli(["orient", piped, "-q", "-o", tmp_path / "a.csv", *ORIENT_FLAGS], capsys)
    assert code == 0, err
    assert run_cli(["orient", log, "-q", "-o", tmp_path / "b.csv", *ORIENT_FLAGS], capsys)[0] == 0
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    colons = tmp_path / "colons.csv"
    colons.write_text(log.read_text().replace(",", ":"))
    for command in ("orient", "inspect"):
        code, _, err = run_cli([command, colons, *(["-o", tmp_path / "c.csv"] if command == "orient" else [])], capsys)
        assert code == 2 and "give --delimiter" in one_line(err), err


# -- 12: output bytes independent of the block size ----------------------------------------------------------


@pytest.mark.parametrize("segment, kept_rows", [(10_000, 200_000), (300, 1_000)])
def test_mag_cal_auto_output_does_not_depend_on_the_block_size(tmp_path, capsys, monkeypatch, segment, kept_rows):
    # a distorted simulated sensor (the calibration is kept); small segments make the pass drop some
    from sensorframes.cli import magnetic

    monkeypatch.setattr(magnetic, "SEGMENT_ROWS", segment)
    monkeypatch.setattr(magnetic, "EVIDENCE_ROWS", kept_rows)
    sim = maglog.simulate(seconds=30.0, seed=2)
    log = maglog.write_log(tmp_path / "log.csv", sim, maglog.distort(sim["mag"]))
    outs = []
    for block in ("4096", "65536", "1000000"):
        out = tmp_path / f"o{block}.csv"
        code, _, err = run_cli(["orient", log, "-o", out, "--mag-cal", "auto", "--block-size", block,
                                *maglog.FLAGS], capsys)
        assert code == 0, err
        assert "kept on the evidence" in err
        outs.append(out.read_bytes())
    assert outs[0] == outs[1] == outs[2]


def test_calibration_apply_is_the_same_in_any_block():
    rng = np.random.default_rng(3)
    a = 0.1 * rng.normal(size=(3, 3))
    w = np.eye(3) + (a + a.T) / 2  # symmetric positive definite: a soft-iron correction
    w /= np.cbrt(np.linalg.det(w))
    cal = sf.MagCalibration(offset=rng.normal(size=3), soft_iron=w, field=50.0, model=10, fit_error=0.0,
                            coverage=1.0, samples=10, units="uT")
    m = 50.0 * rng.normal(size=(1001, 3))
    whole = cal.apply(m)
    parts = np.concatenate([cal.apply(m[k:k + 7]) for k in range(0, len(m), 7)])
    assert np.array_equal(whole, parts)
    expected = np.einsum("ij,nj->ni", w, m - cal.offset)  # W (m - V), written independently
    assert np.allclose(whole, expected, rtol=0, atol=1e-12)


# -- 14, 18: time stamps kept exact, or a bad row ---------------------------------------------------------------


def test_an_integer_beyond_int64_in_a_later_block_is_a_bad_row(tmp_path, capsys):
    rows = [f"{1_700_000_000_000_000_000 + 10_000_000 * k},0,0,1,20,0,-40" for k in range(400)]
    rows[300] = "99999999999999999999,0,0,1,20,0,-40"
    path = tmp_path / "log.csv"
    path.write_text("time,ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    code, _, err = run_cli(["orient", path, "-o", tmp_path / "o.csv", "--block-size", "2048", *ORIENT_FLAGS],
                           capsys)
    assert code == 1
    assert "log.csv:302: column 1 ('time')" in one_line(err) and "64-bit" in err


def test_integers_mixed_with_decimals_pass_through_exactly(tmp_path, capsys):
    stamps = ["1700000000001234567", "1700000000011234567.5", "1700000000021234567"]
    path = tmp_path / "log.csv"
    path.write_text("time,ax,ay,az,mx,my,mz\n" + "".join(f"{t},0,0,1,20,0,-40\n" for t in stamps))
    code, _, err = run_cli(["orient", path, "-q", "-o", tmp_path / "o.csv", *ORIENT_FLAGS], capsys)
    assert code == 0, err
    with open(tmp_path / "o.csv", newline="") as fh:
        column = [row[0] for row in list(csv.reader(fh))[1:]]
    assert column == stamps


def test_a_truncated_ulog_is_said(tmp_path, capsys):
    pytest.importorskip("pyulog")
    from test_logs import write_ulog

    n = 200
    t_us = 1_000_000 + 10_000 * np.arange(n, dtype=np.uint64)
    z = np.zeros((n, 3), np.float32)
    acc = np.tile(np.float32([0, 0, -9.8]), (n, 1))
    mag = np.tile(np.float32([0.2, 0, 0.4]), (n, 1))
    write_ulog(tmp_path / "f.ulg", t_us, z, acc, t_us, mag)
    code, _, err = run_cli(["orient", tmp_path / "f.ulg", "-o", tmp_path / "a.csv", "--method", "ecompass"], capsys)
    assert code == 0 and "cut short" not in err, err
    data = (tmp_path / "f.ulg").read_bytes()
    (tmp_path / "cut.ulg").write_bytes(data[: len(data) - 7])
    code, _, err = run_cli(["orient", tmp_path / "cut.ulg", "-o", tmp_path / "b.csv", "--method", "ecompass"], capsys)
    assert code == 0 and "cut short" in err, err


# -- 17: an ambiguous time unit ------------------------------------------------------------------------------


def test_a_time_unit_nothing_tells_is_refused_naming_the_flags(tmp_path, capsys):
    rows = [f"{k},0,0,1,20,0,-40" for k in range(500)]  # sample counts: 1 s? 1 ms? nothing says
    path = tmp_path / "counts.csv"
    path.write_text("time,ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    code, _, err = run_cli(["orient", path, "-o", tmp_path / "o.csv", "--lpf", "0.5", *ORIENT_FLAGS], capsys)
    assert code == 1, err
    line = one_line(err)
    assert "--time-units" in line and "--rate" in line and "counts.csv" in line
    code, _, err = run_cli(["orient", path, "-q", "-o", tmp_path / "o.csv", "--lpf", "0.5", "--rate", "100",
                            *ORIENT_FLAGS], capsys)
    assert code == 0, err


# -- 15, 21: messages ---------------------------------------------------------------------------------------------


def test_a_file_name_with_a_newline_stays_on_one_line(tmp_path, capsys):
    path = tmp_path / "two\nlines.csv"
    path.write_text("time,ax,ay,az,mx,my,mz\n0,0,0,1,x,0,-40\n")
    code, _, err = run_cli(["orient", path, "-o", tmp_path / "o.csv", "--accel-units", "g", "--mag-units", "uT",
                            *ORIENT_FLAGS], capsys)
    assert code == 1
    assert "two\\nlines.csv:2" in one_line(err)


def test_a_huge_header_gives_a_bounded_line(tmp_path, capsys):
    path = tmp_path / "wide.csv"
    path.write_text(",".join(f"c{k}" for k in range(120_000)) + "\n" + ",".join("1" * 120_000) + "\n")
    code, _, err = run_cli(["orient", path, "-o", tmp_path / "o.csv"], capsys)
    assert code == 2
    line = one_line(err)
    assert len(line) < 3000 and "characters left out" in line and "--accel" in line


def test_python_warnings_are_one_line_of_ours(tmp_path, capsys, monkeypatch):
    table_spec = commands.table_spec

    def warned(args, source):  # what a library warning (WMM's caution zone, NumPy's empty slice) looks like
        warnings.warn("the field is weak here:\n  declination less reliable", UserWarning, stacklevel=1)
        return table_spec(args, source)

    monkeypatch.setattr(commands, "table_spec", warned)
    code, _, err = run_cli(["orient", "-q", "-o", tmp_path / "o.csv", "--method", "ecompass"], capsys)
    assert code == 0, err
    assert err == "sensorframes orient: warning: the field is weak here: declination less reliable\n", err


def test_a_malformed_scheduler_address_is_bad_usage(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    pq.write_table(pa.table({"ax": [0.0], "ay": [0.0], "az": [1.0], "mx": [20.0], "my": [0.0], "mz": [-40.0]}),
                   tmp_path / "a.parquet")
    code, _, err = run_cli(["orient", tmp_path / "a.parquet", "--engine", "dask", "--scheduler", "garbage", "-o",
                            tmp_path / "out", *ORIENT_FLAGS], capsys)
    assert code == 2 and "--scheduler" in one_line(err)


def test_a_dask_task_whose_time_goes_backwards_names_its_file(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    logs = tmp_path / "logs"
    logs.mkdir()
    n = 300
    for name, back in (("a.parquet", None), ("b.parquet", 250)):
        t = np.arange(n) * 0.01
        if back is not None:
            t[back] = 0.0
        pq.write_table(pa.table({"time": t, "ax": np.zeros(n), "ay": np.zeros(n), "az": np.ones(n),
                                 "mx": np.full(n, 20.0), "my": np.zeros(n), "mz": np.full(n, -40.0)}), logs / name)
    code, _, err = run_cli(["orient", logs, "--engine", "dask", "--workers", "1", "-o", tmp_path / "out", "--lpf",
                            "0.5", "--time-units", "s", "--accel-units", "g", *ORIENT_FLAGS], capsys)
    assert code == 1, err
    # the task settles its own file (its rate from its own stamps), so the step back is met there
    assert "b.parquet" in one_line(err) and "goes backwards at data row 251" in err
    assert not (tmp_path / "out").exists()


def test_an_infinite_magnetometer_reading_under_a_remap_warns_of_nothing(tmp_path, capsys):
    rows = [f"0,0,1,{20 + k % 3},0,-40" for k in range(300)]
    rows[10] = "0,0,1,inf,0,-40"
    (tmp_path / "log.csv").write_text("ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    flags = ["--method", "ecompass", "--axes", "NED", "--accel-sign", "acceleration", "--mag-axes", "y,x,-z"]
    code, _, err = run_cli(["orient", tmp_path / "log.csv", "-q", "-o", tmp_path / "o.csv", *flags], capsys)
    assert code == 0, err
    assert "encountered in" not in err and "RuntimeWarning" not in err, err  # was "invalid value encountered in matmul"
    out = pa.csv.read_csv(tmp_path / "o.csv")
    assert out.column("valid").to_pylist() == [k != 10 for k in range(300)]
