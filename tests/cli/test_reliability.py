"""Issue 14 (and the command-line points of issue 13): no input destroyed, no silent wrong value, no hang.

Every test reproduces one finding of the attack on a real file on disk (or a fake stream where a
full disk is needed without root) and fails on the code before the fix. Item numbers are issue 14's.
"""

from __future__ import annotations

import errno
import hashlib
import importlib
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest

import sensorframes as sf
from sensorframes import cli
from sensorframes.cli import commands
from sensorframes.cli.write import TEMP_TAG, AtomicFile, AtomicOutput, ErrorReport, remove_stale
from sensorframes.errors import UsageError

cli_main = importlib.import_module("sensorframes.cli.main")  # the module (the package's ``main`` is the function)

SAMPLE = commands.sample_path()
HEADER = ("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
          "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)")
GOOD = "0.5,0.1,0.2,0.3,0.01,-0.02,0.99,15.3,0.4,-41.0"
BAD = "0.5,0.1,0.2,0.3,0.01,abc,0.99,15.3,0.4,-41.0"
SRC = str(Path(__file__).resolve().parents[2] / "src")


def write_log(path, n=20, bad_at=()):
    rows = [BAD if k in bad_at else f"{0.01 * k:.2f},0.1,0.2,0.3,0.01,-0.02,0.99,15.3,0.4,-41.0" for k in range(n)]
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    return path


def ecompass(args):
    """These tests are about files, signals and exit codes: the eCompass path (no sample rate needed)."""
    args = [str(a) for a in args]
    return args + ["--method", "ecompass"] if args[:1] == ["orient"] and "--method" not in args else args


def run(args, capsys):
    code = cli.main(ecompass(args))
    out, err = capsys.readouterr()
    return code, out, err


def snapshot(folder):
    """Every file under ``folder`` with a hash of its bytes."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def cli_process(args, **kw):
    env = dict(kw.pop("env", os.environ))
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "sensorframes.cli", *ecompass(args)], env=env,
                          capture_output=kw.pop("capture_output", True), timeout=kw.pop("timeout", 120), **kw)


def one_clean_line(stderr: str | bytes) -> str:
    text = stderr.decode() if isinstance(stderr, bytes) else stderr
    assert "Traceback" not in text and "internal error" not in text, text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert len(lines) == 1, text
    return lines[0]


# -- 1: the Dask output folder is an ancestor of the inputs ---------------------------------------------


def test_dask_output_folder_holding_the_inputs_is_refused(tmp_path, capsys):
    pytest.importorskip("distributed")
    logs = tmp_path / "anc" / "data" / "logs"
    logs.mkdir(parents=True)
    t = pacsv.read_csv(str(SAMPLE))
    pq.write_table(t.slice(0, 100), logs / "a.parquet")
    pq.write_table(t.slice(100, 100), logs / "b.parquet")
    (tmp_path / "anc" / "data" / "README.txt").write_text("unrelated, precious\n")
    before = snapshot(tmp_path)
    for out in (tmp_path / "anc" / "data", tmp_path / "anc", tmp_path, logs):
        code, _, err = run(["orient", logs, "--engine", "dask", "-o", out, "--overwrite"], capsys)
        assert code == 2, err
        assert "holds the input files" in err or "input folder" in err
    assert snapshot(tmp_path) == before


def test_dask_overwrite_replaces_only_an_earlier_output_folder(tmp_path, capsys):
    pytest.importorskip("distributed")
    logs = tmp_path / "logs"
    logs.mkdir()
    pq.write_table(pacsv.read_csv(str(SAMPLE)).slice(0, 50), logs / "a.parquet")
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    code, _, err = run(["orient", logs, "--engine", "dask", "-o", out, "--overwrite"], capsys)
    assert code == 2 and "notes.txt" in err
    assert (out / "notes.txt").read_text() == "mine\n"


# -- 2: plot over any file ----------------------------------------------------------------------------


def test_plot_never_overwrites_its_input_or_another_table(tmp_path, capsys):
    o = tmp_path / "o.csv"
    assert run(["orient", SAMPLE, "-o", o, "-q"], capsys)[0] == 0
    raw = tmp_path / "raw.csv"
    raw.write_bytes(SAMPLE.read_bytes())
    before = snapshot(tmp_path)
    for target in (o, raw):
        for extra in ([], ["--overwrite"]):
            code, _, err = run(["plot", o, "-o", target, *extra], capsys)
            assert code == 2 and ".png" in err, err
    png = tmp_path / "o.png"
    png.write_bytes(b"an older picture")
    code, _, err = run(["plot", o], capsys)
    assert code == 2 and "--overwrite" in err
    assert snapshot(tmp_path) == {**before, "o.png": hashlib.sha256(b"an older picture").hexdigest()}
    code, out, err = run(["plot", o, "--overwrite"], capsys)
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- 3: the error report is OUTPUT ------------------------------------------------------------------------


@pytest.mark.parametrize("same", ["output", "input"])
def test_error_report_cannot_be_output_or_input(tmp_path, capsys, same):
    inp = write_log(tmp_path / "f.csv", bad_at={3})
    out = tmp_path / "col.csv"
    report = out if same == "output" else inp
    before = snapshot(tmp_path)
    code, _, err = run(["orient", inp, "-o", out, "--on-error", "skip", "--error-report", report, "--overwrite"],
                       capsys)
    assert code == 2, err
    assert snapshot(tmp_path) == before


# -- 4: short and failed writes to stdout ---------------------------------------------------------------


def test_stdout_on_a_full_device_is_exit_1():
    with open("/dev/full", "wb") as full:
        proc = cli_process(["orient", SAMPLE, "-q"], stdout=full, stderr=subprocess.PIPE, capture_output=False)
    assert proc.returncode == 1
    line = one_clean_line(proc.stderr)
    assert "<stdout>" in line and "No space left" in line


class ShortWriter(io.RawIOBase):
    """A stream that takes at most ``limit`` bytes in all, then refuses (0 bytes) or raises ENOSPC."""

    def __init__(self, limit, raise_at_end=False):
        self.data, self.limit, self.raise_at_end = bytearray(), limit, raise_at_end

    def writable(self):
        return True

    def write(self, b):
        room = self.limit - len(self.data)
        if room <= 0:
            if self.raise_at_end:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return 0
        take = bytes(b[: min(room, 1000)])  # short writes on the way
        self.data += take
        return len(take)


@pytest.mark.parametrize("raise_at_end", [False, True], ids=["short write", "ENOSPC"])
def test_a_short_write_to_a_stream_is_an_error(raise_at_end):
    stream = ShortWriter(5000, raise_at_end)
    sink = AtomicOutput(None, stream=stream)
    sink.write(pa.table({"a": list(range(5000))}))
    with pytest.raises(OSError, match="incomplete") as info:
        sink.commit()
    assert info.value.filename == "<stdout>"
    full = ShortWriter(10**9)  # room enough: everything arrives, in many short writes
    sink = AtomicOutput(None, stream=full)
    sink.write(pa.table({"a": list(range(5000))}))
    sink.commit()
    assert bytes(full.data) == b"a\n" + b"".join(b"%d\n" % k for k in range(5000))


def test_stdout_gets_nothing_when_the_input_fails_late(tmp_path):
    inp = write_log(tmp_path / "late.csv", n=30000, bad_at={29990})
    proc = cli_process(["orient", inp, "--block-size", "4096"])
    assert proc.returncode == 1 and proc.stdout == b""
    assert f"{inp}:29992" in one_clean_line(proc.stderr)


def test_full_file_system_leaves_no_output_and_no_temporary(tmp_path):
    """A 1 MB tmpfs (needs root to mount; skipped otherwise): the output, then the error report, fill it."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("cannot mount a small tmpfs (not root)")
    try:
        inp = write_log(tmp_path / "in.csv", n=40000, bad_at=set(range(0, 40000, 2)))
        for args in (["-o", disk / "out.csv"],
                     ["-o", tmp_path / "out.csv", "--on-error", "skip", "--error-report", disk / "report.csv"]):
            proc = cli_process(["orient", inp, *args, "--on-error", "skip", "-q"])
            assert proc.returncode == 1
            assert "No space left" in one_clean_line(proc.stderr)
            assert list(disk.iterdir()) == [] and not (tmp_path / "out.csv").exists()
        with open(disk / "redirected.csv", "wb") as fh:  # the attack: orient xio.csv > full-disk/out.csv
            proc = cli_process(["orient", inp, "--on-error", "skip", "-q"], stdout=fh, stderr=subprocess.PIPE,
                               capture_output=False)
        assert proc.returncode == 1
        assert "<stdout>: No space left" in one_clean_line(proc.stderr)
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


# -- 5: a file created at OUTPUT during the run ------------------------------------------------------------


def test_output_created_during_the_run_is_not_replaced(tmp_path, capsys):
    inp = write_log(tmp_path / "in.csv", n=3000)
    out = tmp_path / "out.csv"
    args = cli_main.build_parser().parse_args(["orient", str(inp), "-o", str(out), "-q", "--block-size", "2048"])

    def someone_else_writes():  # called between chunks
        if not out.exists():
            out.write_text("written by another program\n")

    with pytest.raises(UsageError, match="appeared"):
        commands.run_local(args, someone_else_writes)
    assert out.read_text() == "written by another program\n"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_atomic_file_without_overwrite_keeps_a_newcomer(tmp_path):
    target = tmp_path / "x.csv"
    f = AtomicFile(target, overwrite=False)
    Path(f.tmp).write_text("new\n")
    target.write_text("newcomer\n")
    with pytest.raises(UsageError, match="appeared"):
        f.commit()
    f.abort()
    assert target.read_text() == "newcomer\n" and sorted(tmp_path.iterdir()) == [target]
    g = AtomicFile(target, overwrite=True)
    Path(g.tmp).write_text("new\n")
    g.commit()
    assert target.read_text() == "new\n"


# -- 10: pass-through columns that would be replaced by computed ones ------------------------------------------


@pytest.mark.parametrize("args", [["orient", "--time", "roll"], ["orient", "--gyro", "gx,gy,Yaw"],
                                  ["convert", "--keep", "roll"], ["convert", "--keep", "compass,pitch"]],
                         ids=["orient --time roll", "orient --gyro yaw", "convert --keep roll", "convert --keep 2"])
def test_pass_through_that_clashes_with_a_computed_column_is_refused(tmp_path, capsys, args):
    src = tmp_path / "in.csv"
    if args[0] == "orient":
        src.write_text("roll,ax,ay,az,mx,my,mz,gx,gy,Yaw\n5,0,0,1,20,0,40,0,0,0\n")
    else:
        src.write_text("q0,q1,q2,q3,roll,compass,pitch\n1,0,0,0,77,88,99\n")
    out = tmp_path / "o.csv"
    code, _, err = run([args[0], src, *args[1:], "-o", out], capsys)
    assert code == 2 and "computed column" in err, err
    assert not out.exists()


def test_convert_keep_valid_of_an_orient_parquet_output(tmp_path, capsys):
    o = tmp_path / "o.parquet"
    assert run(["orient", SAMPLE, "-o", o, "-q"], capsys)[0] == 0
    c = tmp_path / "c.parquet"
    code, _, err = run(["convert", o, "--keep", "valid", "--to-frame", "android", "-o", c, "-q"], capsys)
    assert code == 0, err
    assert pq.read_table(c).column("valid").equals(pq.read_table(o).column("valid"))


# -- 11: interrupts ---------------------------------------------------------------------------------------------


def _wait_for(pred, proc, limit=60.0):
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        if pred():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.005)
    return False


def _maps(pid):
    try:
        return Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return ""


@pytest.fixture(scope="module")
def big_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("big") / "big.csv"
    write_log(path, n=150_000)
    return path


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see how far the run got")
@pytest.mark.parametrize("sig, when", [(signal.SIGINT, "importing"), (signal.SIGINT, 0.0), (signal.SIGINT, 0.05),
                                       (signal.SIGINT, 0.15), (signal.SIGINT, 0.3), (signal.SIGTERM, "importing"),
                                       (signal.SIGTERM, 0.1)])
def test_interrupt_at_any_moment_is_one_line_and_no_leftovers(tmp_path, big_log, sig, when):
    """``importing``: as soon as Arrow's library is being loaded (the lazy imports that hung before);
    a number: that many seconds after the run opened its input."""
    out = tmp_path / "x.parquet"
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "orient", str(big_log), "-o", str(out),
                             "--block-size", "16384", "--method", "ecompass"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        if when == "importing":
            reached = _wait_for(lambda: "libarrow" in _maps(proc.pid), proc)
        else:
            def opened():
                with_fd = []
                for fd in Path(f"/proc/{proc.pid}/fd").iterdir():
                    try:
                        with_fd.append(os.readlink(fd))
                    except OSError:
                        pass
                return str(big_log) in with_fd
            reached = _wait_for(opened, proc)
            time.sleep(when)
        if proc.poll() is None:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)  # a hang fails here
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert reached or proc.returncode == 0, err
    expected = 130 if sig == signal.SIGINT else 143
    if proc.returncode == 0:  # finished before the signal landed: a whole output is fine too
        assert pq.read_table(out).num_rows == 150_000
    elif b"its output was complete" in err:  # landed after the output was published (a slow, loaded machine)
        assert proc.returncode == expected, err
        assert one_clean_line(err).endswith("as the run ended; its output was complete")
        assert pq.read_table(out).num_rows == 150_000
    else:
        assert proc.returncode == expected, err
        assert "no output written" in one_clean_line(err)
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_second_signal_does_not_cut_the_cleanup_short(monkeypatch):
    monkeypatch.setitem(cli_main._STOP, "signal", None)
    monkeypatch.setitem(cli_main._STOP, "count", 0)
    monkeypatch.setitem(cli_main._STOP, "armed", True)
    with pytest.raises(KeyboardInterrupt):
        cli_main._on_signal(signal.SIGINT, None)
    cli_main._on_signal(signal.SIGINT, None)  # recorded, not raised: the cleanup goes on
    assert cli_main._STOP["signal"] == signal.SIGINT


# -- 13: one clean line and the right exit code ------------------------------------------------------------------


@pytest.mark.parametrize("axes", ["XYZ", "NNN", "NE", "NEDU"])
def test_bad_axes_are_usage_errors(tmp_path, capsys, axes):
    code, _, err = run(["orient", SAMPLE, "--axes", axes, "-o", tmp_path / "o.csv"], capsys)
    assert code == 2 and "axes" in one_clean_line(err)


def _plot_inputs(folder):
    (folder / "raw.csv").write_bytes(SAMPLE.read_bytes())
    (folder / "empty.csv").write_bytes(b"")
    (folder / "header.csv").write_text("roll,pitch,yaw\n")
    (folder / "text.csv").write_text("roll,pitch\n1,x\n")
    (folder / "cut.csv").write_text("roll,pitch\n1,2\n3")
    (folder / "flag.csv").write_text("roll,valid\n1,maybe\n")
    (folder / "junk.csv").write_bytes(b"\x00\x01\x02garbage\xff\n")
    (folder / "inf.csv").write_text("roll,pitch,valid\ninf,-inf,true\nnan,1e308,true\n")
    (folder / "huge.csv").write_text("time,roll,compass,yaw\n1,1e300,1e300,-1e300\n2,-1e300,5,6\n")
    pq.write_table(pa.table({"roll": [1.0, 2.0], "valid": pa.array([{"a": 1}, {"a": 2}])}), folder / "struct.parquet")
    pq.write_table(pa.table({"roll": [1.0], "time": pa.array([[1]])}), folder / "list.parquet")
    data = (folder / "struct.parquet").read_bytes()
    (folder / "cut.parquet").write_bytes(data[: len(data) // 2])
    return ["raw.csv", "empty.csv", "header.csv", "text.csv", "cut.csv", "flag.csv", "junk.csv", "inf.csv",
            "huge.csv", "struct.parquet", "list.parquet", "cut.parquet"]


def test_plot_of_any_file_is_a_png_or_one_line(tmp_path, capsys):
    for name in _plot_inputs(tmp_path):
        code, out, err = run(["plot", tmp_path / name], capsys)
        if code == 0:
            assert Path(out.strip()).read_bytes()[:4] == b"\x89PNG", name
        else:
            assert code == 1, (name, err)
            assert name in one_clean_line(err)
    assert run(["plot", tmp_path / "raw.csv"], capsys)[0] == 1  # issue 13: a raw sensor log


def test_closed_stdout_is_a_usage_error(tmp_path):
    proc = cli_process(["orient", SAMPLE], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       capture_output=False, preexec_fn=lambda: os.close(1))
    assert proc.returncode == 2 and "stdout is closed" in one_clean_line(proc.stderr)
    proc = cli_process(["orient", SAMPLE, "-q", "-o", tmp_path / "o.csv"], capture_output=False,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, preexec_fn=lambda: os.close(1))
    assert proc.returncode == 0 and pacsv.read_csv(str(tmp_path / "o.csv")).num_rows == 3000
    # a closed stderr: the table still goes to stdout whole, and the run still succeeds
    proc = cli_process(["orient", SAMPLE], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, capture_output=False,
                       preexec_fn=lambda: os.close(2))
    assert proc.returncode == 0 and proc.stdout.count(b"\n") == 1 + 3000


def test_dev_stdout_is_stdout_even_behind_a_file(tmp_path):
    target = tmp_path / "log.txt"
    target.write_bytes(b"earlier lines\n")
    with open(target, "ab") as fh:  # the shell's ">>"
        proc = cli_process(["orient", SAMPLE, "-q", "-o", "/dev/stdout"], stdout=fh, stderr=subprocess.PIPE,
                           capture_output=False)
    assert proc.returncode == 0, proc.stderr
    assert cli_process(["orient", SAMPLE, "-q", "-o", tmp_path / "o.csv"]).returncode == 0
    assert target.read_bytes() == b"earlier lines\n" + (tmp_path / "o.csv").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.txt", "o.csv"]


def test_dev_null_version_and_an_unexpected_error(capsys, monkeypatch):
    assert run(["orient", SAMPLE, "-o", os.devnull, "-q"], capsys)[0] == 0  # issue 13: written to, not renamed
    assert Path(os.devnull).is_char_device()
    with pytest.raises(SystemExit) as info:
        cli_main.build_parser().parse_args(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"sensorframes {sf.__version__}"

    def broken(*a, **k):
        raise KeyError("boom")

    monkeypatch.setattr(commands, "process_file", broken)
    code, _, err = run(["orient", SAMPLE, "-q"], capsys)
    assert code == 1 and "internal error: KeyError" in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


# -- 14: temporaries left by a killed run --------------------------------------------------------------------------


def _dead_pid():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporaries_of_dead_runs_are_removed(tmp_path, capsys):
    dead = _dead_pid()
    stale = tmp_path / f".out.csv.{TEMP_TAG}-{dead}-abc123.part"
    stale.write_bytes(b"x" * 1000)
    stale_dir = tmp_path / f".out.csv.{TEMP_TAG}-{dead}-dir.part"
    stale_dir.mkdir()
    alive = tmp_path / f".out.csv.{TEMP_TAG}-{os.getppid()}-live.part"  # a running process: kept
    alive.write_bytes(b"y")
    other = tmp_path / f".other.csv.{TEMP_TAG}-{dead}-abc.part"  # another OUTPUT: not ours to touch
    other.write_bytes(b"z")
    foreign = tmp_path / ".out.csv.abc.part"  # not our naming: kept
    foreign.write_bytes(b"w")
    assert run(["orient", SAMPLE, "-o", tmp_path / "out.csv", "-q"], capsys)[0] == 0
    assert not stale.exists() and not stale_dir.exists()
    assert alive.exists() and other.exists() and foreign.exists()
    assert remove_stale(tmp_path / "other.csv") == [other]


def test_sigkill_leaves_a_temporary_that_the_next_run_removes(tmp_path, big_log):
    out = tmp_path / "o.csv"
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "orient", str(big_log), "-o", str(out),
                             "--block-size", "4096", "--method", "ecompass"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    try:
        assert _wait_for(lambda: any(p.name.endswith(".part") for p in tmp_path.iterdir()), proc)
        proc.kill()
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    parts = [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")]
    assert len(parts) == 1 and parts[0].startswith(f".o.csv.{TEMP_TAG}-{proc.pid}-")
    assert cli_process(["orient", SAMPLE, "-o", out, "-q"]).returncode == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.csv"]


class FailingClose(io.StringIO):
    def close(self):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_error_report_abort_deletes_even_when_close_fails(tmp_path):
    from sensorframes.errors import RowError

    report = ErrorReport(tmp_path / "report.csv")
    report.add(RowError("f.csv", 2, 1, "a", "not a number", "x"))
    real = report._fh
    real.close()
    report._fh = FailingClose()
    with pytest.raises(OSError):
        report.commit()
    report.abort()
    assert list(tmp_path.iterdir()) == []


# -- 15: every row bad, stdin, quiet Dask ----------------------------------------------------------------------------


def test_every_row_bad_keeps_the_report(tmp_path, capsys):
    inp = write_log(tmp_path / "bad.csv", n=5, bad_at=set(range(5)))
    out = tmp_path / "o.csv"
    code, _, err = run(["orient", inp, "-o", out, "--on-error", "skip"], capsys)
    assert code == 1 and "every data row is malformed" in one_clean_line(err)
    assert not out.exists()
    report = pacsv.read_csv(str(out) + ".errors.csv").to_pylist()
    assert [r["line"] for r in report] == [2, 3, 4, 5, 6]


@pytest.mark.parametrize("name", ["-", "/dev/stdin"])
def test_stdin_input(tmp_path, name):
    spool = tmp_path / "spool"
    spool.mkdir()
    env = dict(os.environ, TMPDIR=str(spool))
    data = SAMPLE.read_bytes()
    proc = cli_process(["orient", name, "-q"], input=data, env=env)
    assert proc.returncode == 0, proc.stderr
    assert cli_process(["orient", SAMPLE, "-q", "-o", tmp_path / "o.csv"]).returncode == 0
    assert proc.stdout == (tmp_path / "o.csv").read_bytes()
    bad = data.replace(b"\n", b"\nnot,a,row\n", 1)
    proc = cli_process(["orient", name, "-q"], input=bad, env=env)
    assert proc.returncode == 1 and proc.stdout == b""
    label = "<stdin>" if name == "-" else name
    assert one_clean_line(proc.stderr).startswith(f"sensorframes orient: error: {label}:2: ")
    assert list(spool.iterdir()) == []  # the spool file is gone


def test_quiet_dask_failure_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    logs = tmp_path / "logs"
    logs.mkdir()
    t = pacsv.read_csv(str(SAMPLE))
    pq.write_table(t.slice(0, 100), logs / "a.parquet")
    pq.write_table(t.slice(100, 100), logs / "b.parquet")
    data = (logs / "b.parquet").read_bytes()
    (logs / "b.parquet").write_bytes(data[: len(data) // 2])
    proc = cli_process(["orient", logs, "--engine", "dask", "--workers", "1", "-o", tmp_path / "out", "-q"])
    assert proc.returncode == 1
    assert "b.parquet" in one_clean_line(proc.stderr)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flag, value", [("--threads", "100000"), ("--threads", "0"), ("--block-size", str(1 << 40)),
                                         ("--batch-rows", str(10**12)), ("--workers", "-1"), ("--threads", "x")])
def test_sizes_that_would_unbound_memory_are_usage_errors(tmp_path, capsys, flag, value):
    """``--threads 100000`` would read the whole file into memory before writing (threads + 1 chunks in flight)."""
    code, _, err = run(["orient", SAMPLE, "-o", tmp_path / "o.csv", flag, value], capsys)
    assert code == 2 and flag in err
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("valid", [pa.array(["true", "false", "False", "1", None]), pa.array([1, 0, 0, 1, None]),
                                   pa.array([True, False, False, True, None]), ["true", "false", "FALSE", "1", "0"]],
                         ids=["arrow text", "arrow int", "arrow bool", "text"])
def test_summary_reads_a_kept_valid_column_of_any_type(valid):
    """A ``valid`` column passed through as text must not count every non-empty string as valid."""
    from sensorframes.cli.summary import Summary

    s = Summary()
    s.update({"roll": [1.0, 2.0, 3.0, 4.0, 5.0], "valid": valid})
    assert s.rows == 5 and s.invalid == 3


def _children(pid):
    try:
        return Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return []


@pytest.mark.skipif(not Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children").exists(),
                    reason="needs /proc/PID/task/PID/children to see the workers start")
def test_interrupt_while_the_dask_cluster_starts_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    logs = tmp_path / "logs"
    logs.mkdir()
    pq.write_table(pacsv.read_csv(str(SAMPLE)).slice(0, 100), logs / "a.parquet")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "orient", str(logs), "--engine", "dask",
                             "--workers", "1", "-o", str(out), "--method", "ecompass"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        started = _wait_for(lambda: _children(proc.pid), proc)  # the first worker process is being made
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert started or proc.returncode == 0, err
    if proc.returncode != 0 and b"its output was complete" in err:  # the signal came after the output
        assert proc.returncode == 130 and out.is_dir()
    elif proc.returncode != 0:
        assert proc.returncode == 130
        assert "no output written" in one_clean_line(err)
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
