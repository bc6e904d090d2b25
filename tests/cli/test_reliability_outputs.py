"""Issue 22, outputs: an output never replaces an input (folder and zip layouts included), a special file
(FIFO, device node, the error report) is written to and never renamed over, figures and plots never
replace a file without ``--overwrite`` nor write through a link, and the Dask folder's details.

Each test reproduces one finding of the attack on real files and fails on the code before the fix;
item numbers are issue 22's.
"""

from __future__ import annotations

import errno
import importlib
import os
import shutil
import stat
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
from logtools import run_cli

from sensorframes.cli import folders, interrupts
from sensorframes.cli.write import AtomicOutput

LAYOUTS = Path(__file__).resolve().parents[1] / "data" / "layouts"


def sensor_logger(tmp_path) -> Path:
    folder = tmp_path / "phone"
    shutil.copytree(LAYOUTS / "sensor_logger", folder)
    return folder


def contents(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def sphere_log(path: Path, n: int = 2000, seed: int = 0) -> Path:
    """A plain log whose magnetometer turns through every direction (hard iron (10, -5, 3) uT): calibratable
    (the accelerometer shakes, never at rest, so the roundness of |m| is the only evidence there is)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    mag = 48.0 * d + np.array([10.0, -5.0, 3.0])
    acc = np.tile([0.0, 0.0, 1.0], (n, 1)) + 0.1 * rng.normal(size=(n, 3))
    rows = [",".join(f"{v:.6f}" for v in (*a, *m)) for a, m in zip(acc, mag)]
    path.write_text("ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    return path


CAL_FLAGS = ["--mag-units", "uT"]
ORIENT_FLAGS = ["--method", "ecompass", "--axes", "NED", "--accel-sign", "acceleration", "--mag-axes", "x,y,z"]


# -- 1: an output inside a folder input, or the zip input itself ----------------------------------------------


@pytest.mark.parametrize("command, name", [("orient", "TotalAcceleration.csv"), ("calibrate", "Magnetometer.csv"),
                                           ("orient", "sub/new.csv")])
def test_output_inside_a_folder_input_is_refused(tmp_path, capsys, command, name):
    folder = sensor_logger(tmp_path)
    (folder / "sub").mkdir()
    before = contents(folder)
    extra = ["--method", "ecompass", "--accel-sign", "acceleration"] if command == "orient" else ["--mag-units", "uT"]
    code, _, err = run_cli([command, folder, "-o", folder / name, "--overwrite", *extra], capsys)
    assert code == 2, err
    assert "inside the input folder" in err and len(err.strip().splitlines()) == 1, err
    assert contents(folder) == before


def test_error_report_inside_a_folder_input_and_the_zip_itself_are_refused(tmp_path, capsys):
    folder = sensor_logger(tmp_path)
    before = contents(folder)
    code, _, err = run_cli(["orient", folder, "-o", tmp_path / "o.csv", "--on-error", "skip", "--error-report",
                            folder / "Gyroscope.csv", "--overwrite", "--method", "ecompass"], capsys)
    assert code == 2 and "inside the input folder" in err, err
    assert contents(folder) == before
    archive = tmp_path / "phone.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for p in folder.iterdir():
            zf.write(p, p.name)
    data = archive.read_bytes()
    code, _, err = run_cli(["orient", archive, "-o", archive, "--overwrite", "--method", "ecompass"], capsys)
    assert code == 2 and "is the input" in err, err
    assert archive.read_bytes() == data


# -- 2: FIFOs and device nodes are written to, never replaced --------------------------------------------------


def _drain(fifo: Path, box: dict) -> threading.Thread:
    def read():
        with open(fifo, "rb") as fh:
            box["data"] = fh.read()

    t = threading.Thread(target=read, daemon=True)
    t.start()
    return t


def _null_device(path: Path) -> Path:
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the device /dev/null is
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here: {exc}")
    return path


def test_calibrate_into_a_fifo_writes_the_json_through_it(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv")
    fifo = tmp_path / "cal.fifo"
    os.mkfifo(fifo)
    box: dict = {}
    reader = _drain(fifo, box)
    code, _, err = run_cli(["calibrate", log, "-o", fifo, *CAL_FLAGS], capsys)
    reader.join(30)
    assert code == 0, err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert box["data"].startswith(b"{") and b'"offset"' in box["data"]


def test_a_device_node_output_and_error_report_stay_devices(tmp_path, capsys):
    dev = _null_device(tmp_path / "null")
    log = sphere_log(tmp_path / "log.csv")
    for args in (["calibrate", log, "-o", dev, "--overwrite", *CAL_FLAGS],
                 ["orient", log, "-o", dev, "--overwrite", *ORIENT_FLAGS]):
        code, _, err = run_cli(args, capsys)
        assert code == 0, err
        assert stat.S_ISCHR(os.lstat(dev).st_mode), args
    bad = tmp_path / "bad.csv"
    bad.write_text(log.read_text() + "1,2,x,4,5,6\n")
    code, _, err = run_cli(["orient", bad, "-o", tmp_path / "o.csv", "--on-error", "skip", "--error-report", dev,
                            "--overwrite", *ORIENT_FLAGS], capsys)
    assert code == 0, err
    assert stat.S_ISCHR(os.lstat(dev).st_mode)


def test_error_report_into_a_fifo(tmp_path, capsys):
    log = sphere_log(tmp_path / "log.csv", n=50)
    log.write_text(log.read_text() + "1,2,x,4,5,6\n")
    fifo = tmp_path / "report.fifo"
    os.mkfifo(fifo)
    box: dict = {}
    reader = _drain(fifo, box)
    code, _, err = run_cli(["orient", log, "-o", tmp_path / "o.csv", "--on-error", "skip", "--error-report", fifo,
                            "--overwrite", *ORIENT_FLAGS], capsys)
    reader.join(30)
    assert code == 0, err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    lines = box["data"].decode().splitlines()
    assert lines[0] == "file,line,column,column_name,message,text" and lines[1].split(",")[1] == "52"


# -- 3: figures and plot ---------------------------------------------------------------------------------------


def _fake_figures(monkeypatch, fail_after: int | None = None):
    from sensorframes.cli import plots

    def fake(out_dir, continuous=True):
        paths = []
        for k in range(3):
            if fail_after is not None and k == fail_after:
                raise OSError(errno.ENOSPC, "No space left on device", str(Path(out_dir) / f"f{k}.png"))
            p = Path(out_dir) / f"f{k}.png"
            p.write_bytes(b"\x89PNG new %d" % k)
            paths.append(p)
        return paths, "TABLE"

    monkeypatch.setattr(plots, "draw_figures", fake)


def test_figures_replace_nothing_without_overwrite_and_never_write_through_a_link(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    _fake_figures(monkeypatch)
    out = tmp_path / "figs"
    out.mkdir()
    (out / "f0.png").write_bytes(b"mine")
    elsewhere = tmp_path / "precious.txt"
    elsewhere.write_bytes(b"precious")
    (out / "f1.png").symlink_to(elsewhere)
    code, _, err = run_cli(["figures", "-o", out], capsys)
    assert code == 2 and "--overwrite" in err, err
    assert (out / "f0.png").read_bytes() == b"mine" and not (out / "f2.png").exists()
    assert sorted(p.name for p in out.iterdir()) == ["f0.png", "f1.png"]
    code, _, err = run_cli(["figures", "-o", out, "--overwrite"], capsys)
    assert code == 0, err
    assert elsewhere.read_bytes() == b"precious"  # the link was replaced, its target never written
    assert not (out / "f1.png").is_symlink() and (out / "f1.png").read_bytes() == b"\x89PNG new 1"
    assert sorted(p.name for p in out.iterdir()) == ["f0.png", "f1.png", "f2.png"]


def test_figures_on_a_full_disk_leave_nothing(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    _fake_figures(monkeypatch, fail_after=2)
    code, _, err = run_cli(["figures", "-o", tmp_path / "new"], capsys)
    assert code == 1 and "No space left" in err, err
    assert not (tmp_path / "new").exists()
    (tmp_path / "kept").mkdir()
    code, _, err = run_cli(["figures", "-o", tmp_path / "kept"], capsys)
    assert code == 1 and list((tmp_path / "kept").iterdir()) == []


def test_plot_replaces_a_link_never_its_target(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert run_cli(["orient", "-q", "-o", tmp_path / "o.csv"], capsys)[0] == 0
    target = tmp_path / "precious.png"
    target.write_bytes(b"precious")
    link = tmp_path / "link.png"
    link.symlink_to(target)
    code, _, err = run_cli(["plot", tmp_path / "o.csv", "-o", link], capsys)
    assert code == 2 and "exists" in err
    code, _, err = run_cli(["plot", tmp_path / "o.csv", "-o", link, "--overwrite"], capsys)
    assert code == 0, err
    assert target.read_bytes() == b"precious"
    assert not link.is_symlink() and link.read_bytes()[:4] == b"\x89PNG"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


# -- 15, 21: long names, dangling links ----------------------------------------------------------------------


def test_a_long_valid_output_name_is_written(tmp_path, capsys):
    out = tmp_path / ("o" * 250 + ".csv")  # 254 bytes: a valid name, whose temporary must be valid too
    code, _, err = run_cli(["orient", "-q", "-o", out], capsys)
    assert code == 0, err
    assert out.exists() and not [p for p in tmp_path.iterdir() if p.name.endswith(".part")]


def test_a_dangling_output_link_says_where_it_points(tmp_path, capsys):
    link = tmp_path / "out.csv"
    link.symlink_to(tmp_path / "gone" / "out.csv")
    code, _, err = run_cli(["orient", "-q", "-o", link, "--overwrite"], capsys)
    assert code == 2
    assert "symbolic link" in err and "gone" in err and "folder '.'" not in err, err


# -- 13: an interrupt while the stdout spool is copied --------------------------------------------------------


class _Stops:
    """A binary stream that takes one write, then is interrupted (Ctrl-C while the copy runs)."""

    def __init__(self):
        self.got = b""

    def write(self, data):
        if self.got:
            raise KeyboardInterrupt
        self.got += bytes(data)
        return len(data)

    def flush(self):
        pass


def test_an_interrupt_while_copying_the_spool_says_what_reached_the_stream(monkeypatch):
    import pyarrow as pa

    from sensorframes.cli import streams

    cli_main = importlib.import_module("sensorframes.cli.main")  # the module (the package's main is the function)

    monkeypatch.setattr(streams, "COPY_BYTES", 1000)
    interrupts.reset()
    stream = _Stops()
    sink = AtomicOutput(None, stream=stream)
    sink.write(pa.table({"a": np.arange(2000.0)}))
    sink.finish()
    with pytest.raises(KeyboardInterrupt) as caught:
        sink.publish()
    assert len(stream.got) == 1000
    messages = []
    monkeypatch.setattr(cli_main, "_say", messages.append)
    assert cli_main._report_failure(caught.value, "sensorframes orient") == 130
    assert "received 1,000 of" in messages[0] and "no output written" not in messages[0], messages
    interrupts.reset()


# -- 16: the Dask output folder ---------------------------------------------------------------------------------


def test_dask_output_folder_gets_the_permissions_of_a_new_folder(tmp_path):
    out = tmp_path / "out"
    with folders.staging_folder(out) as staging:
        (staging / "a.parquet").write_bytes(b"x")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~mask


def test_two_overwriting_runs_at_once_end_with_one_folder(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.parquet").write_bytes(b"old")
    rename = os.rename
    raced = []

    def racing(src, dst):  # another run's folder lands at out just before ours
        if not raced:
            raced.append(1)
            other = tmp_path / "other"
            other.mkdir()
            (other / "theirs.parquet").write_bytes(b"theirs")
            rename(other, dst)
        return rename(src, dst)

    monkeypatch.setattr(folders.os, "rename", racing)
    with folders.staging_folder(out, overwrite=True) as staging:
        (staging / "ours.parquet").write_bytes(b"ours")
    assert sorted(p.name for p in out.iterdir()) == ["ours.parquet"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
