"""The attack of issue 14 as a property: random files through the command line, in-process.

Headers (known layouts, case variants, duplicates, odd names), cells (numbers, NaN, huge, text,
empty, quoted, very long), row widths, line endings (LF, CRLF, CR, mixed), encodings (UTF-8 with and
without BOM, Latin-1, UTF-16), truncation, gzip and extensions that lie, and random flags. Whatever
the file, the command must end with exit code 0, 1 or 2, print no traceback (nor an "internal error"),
and create or change no file in the folder except OUTPUT and its error report.

CI runs a few examples (the default profile); ``HYPOTHESIS_PROFILE=long`` runs many.
"""

from __future__ import annotations

import contextlib
import gzip
import hashlib
import io
import stat
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sensorframes import cli

XIO = ["Time (s)", "Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)", "Accelerometer X (g)",
       "Accelerometer Y (g)", "Accelerometer Z (g)", "Magnetometer X (uT)", "Magnetometer Y (uT)",
       "Magnetometer Z (uT)"]
PLAIN = ["time", "ax", "ay", "az", "mx", "my", "mz"]
ORIENTATION = ["time", "q0", "q1", "q2", "q3", "roll", "pitch", "yaw", "compass", "tilt", "inclination", "valid"]
ODD_NAMES = ["AX", "Ax", "gx", "gy", "gz", "t", "", " ", "a,b", '"q"', "é", "\x00", "roll", "valid", "r11",
             "Magnetometer X (nT)", "Accelerometer X (m/s^2)", "x" * 300]
CELLS = ["0", "1", "-1", "0.99", "15.3", "-41.0", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "-0.0",
         "", " ", "abc", '"1.5"', '"a,b"', "1e999", " 2 ", "0x10", "true", "false", "9" * 400, "\x00", "é", '"',
         "1,5", "1700000000001234567"]
NUMBERS = st.one_of(st.integers(-100, 100).map(str), st.floats(-100, 100).map(repr),
                    st.sampled_from(["0.01", "-0.02", "0.99", "15.3", "0.4", "-41.0", "20", "40", "1", "0"]))
FLAG_CELLS = st.sampled_from(["true", "false", "1", "0", "True"])
FLAGS = [[], ["--on-error", "skip"], ["--continuous"], ["--frame", "android"], ["--frame", "win8"], ["-q"],
         ["--block-size", "64"], ["--threads", "1"], ["--axes", "NWU"], ["--axes", "ENU"], ["--axes", "XYZ"],
         ["--accel-sign", "acceleration"], ["--accel", "ax,ay,az", "--mag", "mx,my,mz"], ["--time", "t"],
         ["--mag-units", "nT"], ["--accel-units", "m/s^2"]]
CONVERT_FLAGS = [[], ["--to-frame", "android"], ["--to-repr", "quaternion"], ["--to-repr", "matrix"],
                 ["--from-frame", "scipy"], ["--keep", "valid"], ["--keep", "roll"], ["--continuous"],
                 ["--on-error", "skip"], ["--to-frame", "windows", "--to-repr", "quaternion"]]
EXAMPLES = settings.default.max_examples if settings.default.max_examples > 60 else 80


@st.composite
def headers(draw, command):
    usual = ["xio", "plain"] if command == "orient" else ["orientation"]
    base = draw(st.sampled_from(usual * 4 + ["xio", "plain", "orientation", "random"]))
    names = {"xio": XIO, "plain": PLAIN, "orientation": ORIENTATION, "random": []}[base]
    names = list(names)
    if base == "random" or draw(st.integers(0, 2)) == 0:
        extra = draw(st.lists(st.sampled_from(ODD_NAMES + PLAIN + ORIENTATION), min_size=1, max_size=4))
        for name in extra:
            names.insert(draw(st.integers(0, len(names))), name)
    if len(names) > 1 and draw(st.integers(0, 9)) == 0:
        names.pop(draw(st.integers(0, len(names) - 1)))
    return names


def quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"' if any(c in name for c in ',"\r\n') else name


@st.composite
def files(draw, command="orient"):
    """(file bytes, extension) for ``command``: mostly a header it reads, sometimes any other."""
    names = draw(headers(command))
    width = len(names)
    noise = draw(st.sampled_from([0, 0, 2, 10, 50]))  # percent of odd cells and rows: many files are clean
    rows = []
    for _ in range(draw(st.sampled_from([0, 1, 3, 25]))):
        n = width + (draw(st.sampled_from([1, -1])) if draw(st.integers(0, 99)) < noise else 0)
        cells = [draw(st.sampled_from(CELLS)) if draw(st.integers(0, 99)) < noise
                 else draw(FLAG_CELLS if k < width and names[k] == "valid" else NUMBERS) for k in range(max(n, 0))]
        rows.append(",".join(cells))
    lines = [",".join(quote(n) for n in names), *rows]
    ending = draw(st.sampled_from(["\n"] * 4 + ["\r\n"] * 2 + ["\r", "mixed"]))
    if ending == "mixed":
        text = "".join(line + draw(st.sampled_from(["\n", "\r\n", "\r"])) for line in lines)
    else:
        text = ending.join(lines) + (ending if draw(st.booleans()) else "")
    encoding = draw(st.sampled_from(["utf-8"] * 6 + ["utf-8-sig", "latin-1", "utf-16"]))
    data = text.encode(encoding, errors="replace")
    if draw(st.integers(0, 5)) == 0:
        data = data[: draw(st.integers(0, len(data)))]
    container = draw(st.sampled_from(["csv"] * 6 + ["gz", "gz", "gz as csv", "parquet", "txt"]))
    if container.startswith("gz"):
        data = gzip.compress(data, mtime=0)
        if draw(st.integers(0, 5)) == 0:
            data = data[: draw(st.integers(0, len(data)))]
    ext = {"csv": ".csv", "gz": ".csv.gz", "gz as csv": ".csv", "parquet": ".parquet", "txt": ".txt"}[container]
    return data, ext


def snapshot(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}


def run_cli(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    out = io.TextIOWrapper(io.BytesIO(), encoding="utf-8")
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = cli.main(args)
    return code, err.getvalue()


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=st.sampled_from(["orient", "orient", "orient", "convert", "plot"]).flatmap(
    lambda command: st.tuples(st.just(command), files(command))), flags=st.lists(st.integers(0, 100), max_size=2))
def test_any_file_exits_cleanly_and_touches_only_output(case, flags):
    command, (content, ext) = case
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        inp = folder / f"input{ext}"
        inp.write_bytes(content)
        (folder / "neighbour.csv").write_text("ax,ay,az\n1,2,3\n")
        out = folder / ("out.png" if command == "plot" else "out.csv")
        args = [command, str(inp), "-o", str(out)]
        if command != "plot":
            pool = FLAGS if command == "orient" else CONVERT_FLAGS
            for k in flags:
                args += pool[k % len(pool)]
        before = snapshot(folder)
        code, err = run_cli(args)
        event(f"{command} exit {code}")
        assert code in (0, 1, 2), (args, err)
        assert "Traceback" not in err and "internal error" not in err, (args, err)
        after = snapshot(folder)
        allowed = {out.name, out.name + ".errors.csv"}
        changed = {n for n in set(before) | set(after) if before.get(n) != after.get(n)}
        assert changed <= allowed, (args, changed, err)
        assert before[inp.name] == after[inp.name]
        if code != 0:
            assert out.name not in after, (args, err)
        assert not [n for n in after if n.endswith(".part")]


# -- issue 22: special outputs, folder and zip inputs, hand-edited calibrations, endless stdin ----------------

LAYOUTS = Path(__file__).resolve().parents[1] / "data" / "layouts"
CAL = {"model": 10, "offset": [1.0, -2.0, 0.5], "soft_iron": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
       "field": 48.0, "fit_error": 1.0, "coverage": 0.9, "samples": 1000, "units": "uT"}
CAL_EDITS = [("soft_iron", [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]), ("soft_iron", [[0, 0, 0], [0, 0, 0], [0, 0, 0]]),
             ("soft_iron", [[1, 2, 0], [0, 1, 0], [0, 0, 1]]), ("soft_iron", [[1, 0], [0, 1]]),
             ("offset", ["nan", 0, 0]), ("offset", None), ("field", -5.0), ("field", 1e308), ("units", "furlongs"),
             ("model", 11), ("samples", "x")]


class _Endless(io.RawIOBase):
    def __init__(self, unit: bytes):
        self.unit = unit

    def readable(self):
        return True

    def readinto(self, buf):
        buf[:] = (self.unit * (len(buf) // len(self.unit) + 1))[: len(buf)]
        return len(buf)


def _input(folder: Path, kind: str) -> Path:
    import shutil
    import zipfile

    export = folder / "phone"
    shutil.copytree(LAYOUTS / "sensor_logger", export)
    if kind == "folder":
        return export
    if kind == "zip":
        archive = folder / "phone.zip"
        with zipfile.ZipFile(archive, "w") as zf:
            for p in export.iterdir():
                zf.write(p, p.name)
        return archive
    return Path(shutil.copy(Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv",
                            folder / "log.csv"))


def _output(folder: Path, kind: str, inp: Path, box: dict):
    import os
    import threading

    if kind == "fifo":
        out = folder / "out.fifo"
        os.mkfifo(out)

        def drain():
            with open(out, "rb") as fh:
                box["data"] = fh.read()

        box["reader"] = threading.Thread(target=drain, daemon=True)
        box["reader"].start()
        return out
    if kind == "device":
        out = folder / "null"
        os.mknod(out, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        return out
    if kind == "link":
        (folder / "target.csv").write_text("")
        (folder / "out.csv").symlink_to(folder / "target.csv")
        return folder / "out.csv"
    if kind == "dangling":
        (folder / "out.csv").symlink_to(folder / "gone" / "out.csv")
        return folder / "out.csv"
    if kind == "inside":
        return (inp / "TotalAcceleration.csv") if inp.is_dir() else inp.parent / "out.csv"
    if kind == "stdout":
        return Path("-")  # every command that writes one file takes -o - for stdout (issue 34)
    return inp  # the input itself


def _release(box: dict, out: Path) -> None:
    """A FIFO nobody wrote to: open it once for writing so that its reader ends."""
    import os

    reader = box.get("reader")
    if reader is not None and reader.is_alive():
        fd = os.open(out, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        reader.join(10)


def tree(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and not p.is_symlink() and p.name != "target.csv"}


@settings(max_examples=min(EXAMPLES, 40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(command=st.sampled_from(["orient", "orient", "calibrate", "inspect", "report"]),
       inp=st.sampled_from(["csv", "folder", "zip"]),
       out=st.sampled_from(["fifo", "device", "link", "dangling", "inside", "input", "stdout"]),
       overwrite=st.booleans(), cal=st.sampled_from([None, *range(len(CAL_EDITS))]))
def test_special_shapes_exit_cleanly(command, inp, out, overwrite, cal):
    import json
    import os

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        source = _input(folder, inp)
        box: dict = {}
        target = _output(folder, out, source, box) if command != "inspect" else None
        special = {p: os.lstat(p).st_mode for p in folder.iterdir() if not stat.S_ISREG(os.lstat(p).st_mode)}
        args = [command, str(source)] + (["-o", str(target)] if target is not None else [])
        args += ["--overwrite"] if overwrite and command != "inspect" else []
        if command in ("orient", "report"):  # report: the page goes through the same writer (issue 34)
            args += ["--method", "ecompass", "--accel-sign", "acceleration"]
            if cal is not None:
                key, value = CAL_EDITS[cal]
                (folder / "cal.json").write_text(json.dumps({**CAL, key: value}))
                args += ["--mag-cal", str(folder / "cal.json")]
        before = tree(source.parent if source.is_file() else source)
        code, err = run_cli(args)
        if target is not None and out != "stdout":
            _release(box, target)
        event(f"{command} {out} exit {code}")
        assert code in (0, 1, 2), (args, err)
        assert "Traceback" not in err and "internal error" not in err and "Exception ignored" not in err, (args, err)
        for p, mode in special.items():  # a FIFO, a device or a link is still what it was
            assert os.lstat(p).st_mode == mode, (args, p)
        after = tree(source.parent if source.is_file() else source)
        changed = {n for n in set(before) | set(after) if before.get(n) != after.get(n)}
        replaces_input = out == "input" or (out == "inside" and source.is_dir())
        writes = target is not None and not replaces_input and out != "stdout"
        allowed = {target.name, target.name + ".errors.csv"} if writes else set()
        assert changed <= allowed, (args, changed, err)
        assert not [n for n in after if n.endswith(".part")]
        assert out != "stdout" or not os.path.lexists("-")  # never a file named "-"


@pytest.mark.parametrize("unit", [b"\0", b"\0\0\0x", b"no line end "])
@pytest.mark.parametrize("command", ["orient", "inspect", "calibrate", "convert"])
def test_endless_stdin_ends(monkeypatch, command, unit):
    import sys

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BufferedReader(_Endless(unit))))
    code, err = run_cli([command, "-"])
    assert code == 1 and "<stdin>:1" in err and "Traceback" not in err, err
