"""Issue 34, the command line: one writer for every output, and the internal errors the fourth attack found.

Each test reproduces one finding on real files and fails on the code before the fix; the numbers in the
names are issue 34's. FIFOs stand in for devices (nothing here writes to a real device); every reader
thread is joined with a bound, and a FIFO nobody opened is opened here once so that no thread waits on it.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import threading
from pathlib import Path

import numpy as np
import pytest
from logtools import run_cli

pytest.importorskip("pyarrow")

EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"
CAL_FLAGS = ["--mag-units", "uT"]
REPORT_FLAGS = ["--method", "ecompass"]


def sphere_log(path: Path, n: int = 2000, seed: int = 0) -> Path:
    """A plain log whose magnetometer turns through every direction (hard iron (10, -5, 3) uT)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    mag = 48.0 * d + np.array([10.0, -5.0, 3.0])
    acc = np.tile([0.0, 0.0, 1.0], (n, 1)) + 0.1 * rng.normal(size=(n, 3))
    rows = [",".join(f"{v:.6f}" for v in (*a, *m)) for a, m in zip(acc, mag)]
    path.write_text("ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    return path


@contextlib.contextmanager
def drained(fifo: Path):
    """A thread reading ``fifo`` to its end into the box it yields; never left waiting on the FIFO."""
    box: dict = {}

    def read():
        with open(fifo, "rb") as fh:
            box["data"] = fh.read()

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    try:
        yield box
    finally:
        if thread.is_alive() and "data" not in box:  # the command never opened it: let the reader go
            with contextlib.suppress(OSError):
                fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
                os.close(fd)
        thread.join(30)


# -- 1: a FIFO (or a device) as report's OUTPUT is written into, never replaced --------------------------------


def test_finding_34_01_report_writes_into_a_fifo(tmp_path, capsys):
    pytest.importorskip("plotly")
    fifo = tmp_path / "page.fifo"
    os.mkfifo(fifo)
    with drained(fifo) as box:
        code, _, err = run_cli(["report", EXCERPT, *REPORT_FLAGS, "-o", fifo], capsys)
    assert code == 0, err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # still the FIFO, not a regular file put in its place
    assert box["data"].startswith(b"<!DOCTYPE html>") and box["data"].rstrip().endswith(b"</html>")


def test_finding_34_01_the_python_report_save_writes_into_a_fifo(tmp_path):
    pytest.importorskip("plotly")
    from sensorframes.report import ReportData
    from sensorframes.report.html import Report

    class Page(Report):
        @property
        def html(self) -> str:
            return "<!DOCTYPE html><html>page</html>"

    fifo = tmp_path / "page.fifo"
    os.mkfifo(fifo)
    with drained(fifo) as box:
        Page(ReportData.__new__(ReportData)).save(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert box["data"] == b"<!DOCTYPE html><html>page</html>"


# -- 2: a file that appeared at OUTPUT during the run is kept without --overwrite ------------------------------


def test_finding_34_02_calibrate_keeps_a_file_that_appeared_during_the_run(tmp_path, capsys, monkeypatch):
    from sensorframes.cli import calibrate

    log = sphere_log(tmp_path / "log.csv")
    out = tmp_path / "cal.json"
    fit = calibrate._fit

    def fit_then_someone_writes(*args, **kwargs):
        out.write_text("someone else's\n")
        return fit(*args, **kwargs)

    monkeypatch.setattr(calibrate, "_fit", fit_then_someone_writes)
    code, _, err = run_cli(["calibrate", log, "-o", out, *CAL_FLAGS], capsys)
    assert code == 2 and "appeared while the run was writing" in err, err
    assert out.read_text() == "someone else's\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []


def test_finding_34_02_report_keeps_a_file_that_appeared_during_the_run(tmp_path, capsys, monkeypatch):
    pytest.importorskip("plotly")
    from sensorframes.cli import report

    out = tmp_path / "page.html"
    render = report.render

    def render_then_someone_writes(*args, **kwargs):
        out.write_text("someone else's\n")
        return render(*args, **kwargs)

    monkeypatch.setattr(report, "render", render_then_someone_writes)
    code, _, err = run_cli(["report", EXCERPT, *REPORT_FLAGS, "-o", out], capsys)
    assert code == 2 and "appeared while the run was writing" in err, err
    assert out.read_text() == "someone else's\n"
    code, _, err = run_cli(["report", EXCERPT, *REPORT_FLAGS, "-o", out, "--overwrite", "-q"], capsys)
    assert code == 0, err  # with --overwrite it is replaced
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


# -- 3: -o - is stdout for every command that writes one file ---------------------------------------------------


def test_finding_34_03_dash_output_is_stdout_for_calibrate_report_and_orient(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = sphere_log(tmp_path / "log.csv")
    code, out, err = run_cli(["calibrate", log, "-o", "-", *CAL_FLAGS], capsys)
    assert code == 0, err
    assert json.loads(out)["units"] == "uT"
    code, out, err = run_cli(["orient", log, "-o", "-", "--method", "ecompass", "--axes", "NED", "--accel-sign",
                              "acceleration", "--mag-axes", "x,y,z"], capsys)
    assert code == 0, err
    assert out.splitlines()[0].startswith("roll,pitch,yaw") and len(out.splitlines()) == 2001
    if pytest.importorskip("plotly"):
        code, out, err = run_cli(["report", EXCERPT, *REPORT_FLAGS, "-o", "-"], capsys)
        assert code == 0, err
        assert out.startswith("<!DOCTYPE html>") and out.rstrip().endswith("</html>")
    assert not (tmp_path / "-").exists()


# -- 28: interrupted in the middle of a block, the message says what reached the stream -------------------------


class _TakesSomeThenStops:
    """A stream that takes 100 bytes of the first write, then is interrupted (a pipe whose reader is slow)."""

    def __init__(self):
        self.got = b""

    def write(self, data):
        if self.got:
            raise KeyboardInterrupt
        self.got = bytes(data[:100])
        return 100

    def flush(self):
        pass


def test_finding_34_28_an_interrupt_inside_a_block_says_how_much_reached_the_stream(monkeypatch):
    import importlib

    import pyarrow as pa

    from sensorframes.cli import interrupts
    from sensorframes.cli.write import AtomicOutput

    cli_main = importlib.import_module("sensorframes.cli.main")
    interrupts.reset()
    stream = _TakesSomeThenStops()
    sink = AtomicOutput(None, stream=stream)
    sink.write(pa.table({"a": np.arange(2000.0)}))
    sink.finish()
    with pytest.raises(KeyboardInterrupt) as caught:
        sink.publish()
    messages: list = []
    monkeypatch.setattr(cli_main, "_say", messages.append)
    assert cli_main._report_failure(caught.value, "sensorframes orient") == 130
    assert "received 100 of" in messages[0] and "no output written" not in messages[0], messages
    interrupts.reset()


# -- 15, 18: a report of a log with a bad time stamp, or at a pole ----------------------------------------------


@pytest.mark.parametrize("stamp", ["nan", "inf", ""])
def test_finding_34_15_a_missing_or_non_finite_time_stamp_gives_a_page_not_an_internal_error(tmp_path, capsys,
                                                                                             stamp):
    pytest.importorskip("plotly")
    lines = EXCERPT.read_text().splitlines()
    cells = lines[100].split(",")
    cells[0] = stamp
    lines[100] = ",".join(cells)
    log = tmp_path / "log.csv"
    log.write_text("\n".join(lines) + "\n")
    code, _, err = run_cli(["report", log, *REPORT_FLAGS, "-o", tmp_path / "p.html"], capsys)
    assert code == 0, err
    assert "internal error" not in err and "drawn against the row number" in err
    assert (tmp_path / "p.html").read_text(encoding="utf-8").rstrip().endswith("</html>")


def test_finding_34_18_a_report_at_the_north_pole_is_a_page(tmp_path, capsys):
    pytest.importorskip("plotly")
    pytest.importorskip("ppigrf")
    code, _, err = run_cli(["report", EXCERPT, "--location=90,0", "--date", "2020-01-01", "--declination", "0",
                            "-o", tmp_path / "p.html"], capsys)
    assert code == 0, err
    assert "internal error" not in err and "nan times" not in err


# -- 19, 20, 24: --mag-cal files: deep nesting, endless input, a byte-order mark ---------------------------------


GOOD_CAL = {"offset": [10.0, -5.0, 3.0], "soft_iron": np.eye(3).tolist(), "field": 48.0, "fit_error": 0.4,
            "coverage": 0.6, "model": 10, "samples": 2000, "units": "uT"}
ORIENT_CAL_FLAGS = ["--method", "ecompass", "--axes", "NED", "--accel-sign", "acceleration", "--mag-axes", "x,y,z",
                    "--mag-units", "uT"]


def test_finding_34_19_a_deeply_nested_calibration_file_is_bad_data(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv", n=200)
    cal = tmp_path / "deep.json"
    cal.write_text("[" * 100_000 + "]" * 100_000)
    code, _, err = run_cli(["orient", log, "--mag-cal", cal, "-o", tmp_path / "o.csv", *ORIENT_CAL_FLAGS], capsys)
    assert code == 1 and "internal error" not in err and "nested more than" in err, err


def test_finding_34_20_an_endless_calibration_file_is_read_with_a_bound(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv", n=200)
    fifo = tmp_path / "endless.fifo"
    os.mkfifo(fifo)
    sent = [0]

    def endless():  # 64 MiB of zeros at most, like /dev/zero until the reader stops reading
        with contextlib.suppress(OSError), open(fifo, "wb") as fh:
            for _ in range(64):
                fh.write(bytes(1 << 20))
                sent[0] += 1

    writer = threading.Thread(target=endless, daemon=True)
    writer.start()
    code, _, err = run_cli(["orient", log, "--mag-cal", fifo, "-o", tmp_path / "o.csv", *ORIENT_CAL_FLAGS], capsys)
    writer.join(30)
    assert code == 1 and "larger than 1,048,576 bytes" in err, err
    assert sent[0] < 64  # it stopped reading


def test_finding_34_24_a_calibration_file_with_a_byte_order_mark_loads(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv", n=200)
    plain, bom = tmp_path / "plain.json", tmp_path / "bom.json"
    plain.write_text(json.dumps(GOOD_CAL), encoding="utf-8")
    bom.write_text(json.dumps(GOOD_CAL), encoding="utf-8-sig")  # what Notepad saves
    for cal, out in ((plain, "p.csv"), (bom, "b.csv")):
        code, _, err = run_cli(["orient", log, "--mag-cal", cal, "-o", tmp_path / out, "-q", *ORIENT_CAL_FLAGS],
                               capsys)
        assert code == 0, err
    assert (tmp_path / "p.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


# -- 21: a value that starts with a minus sign, given after a space ----------------------------------------------


@pytest.mark.parametrize("command", ["orient", "report", "calibrate"])
def test_finding_34_21_a_southern_location_and_a_signed_arrangement_after_a_space(command):
    from sensorframes.cli.parser import build_parser

    parser = build_parser()
    spaced = parser.parse_args([command, "log.csv", "--location", "-33.9,18.4", "--mag-axes", "-y,x,z"])
    joined = parser.parse_args([command, "log.csv", "--location=-33.9,18.4", "--mag-axes=-y,x,z"])
    assert vars(spaced) == vars(joined)
    assert "18.4" in str(spaced.location) and spaced.mag_axes is not None


def test_finding_34_21_the_space_form_runs(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv", n=200)
    code, _, err = run_cli(["orient", log, "--location", "-33.9,18.4", "--date", "2026-01-01", "--mag-axes",
                            "-y,x,z", "--method", "ecompass", "--axes", "NED", "--accel-sign", "acceleration",
                            "--declination", "-5", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert "expected one argument" not in err
