"""The command line under faults (issue 6, section 3): each case runs against a real file on disk.

Bad rows fail with exit code 1 and ``FILE:LINE: column N`` on stderr, or are skipped and listed with
``--on-error skip``; damaged, empty and header-only files fail cleanly; an interrupted run exits
130/143; no case ever leaves a partial OUTPUT (nor a temporary file) behind.
"""

from __future__ import annotations

import gzip
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from logtools import run_cli

HEADER = ("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
          "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)")
NAMES = HEADER.split(",")
GOOD = "0.5,0.1,0.2,0.3,0.01,-0.02,0.99,15.3,0.4,-41.0"


def good_lines(n, start=0.0):
    return [f"{start + 0.01 * k:.2f},0.1,0.2,0.3,0.01,-0.02,0.99,15.3,0.4,-41.0" for k in range(n)]


def write(path, lines, gz=False):
    data = ("\n".join([HEADER, *lines]) + "\n").encode()
    if gz:
        data = gzip.compress(data)
    path.write_bytes(data)
    return path


def run(args, capsys):
    return run_cli(args, capsys, ecompass=True)


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


MALFORMED = {
    "text": ("0.5,0.1,0.2,0.3,0.01,abc,0.99,15.3,0.4,-41.0", 6, "not a number"),
    "two numbers": ("0.5,0.1,0.2,0.3,0.01,1 2,0.99,15.3,0.4,-41.0", 6, "not a number"),
    "missing field": ("0.5,0.1,0.2,0.3,0.01,-0.02,0.99,15.3,0.4", 10, "missing field"),
    "extra field": (GOOD + ",7", 11, "extra field"),
}


@pytest.mark.parametrize("gz", [False, True], ids=["csv", "csv.gz"])
@pytest.mark.parametrize("block", ["8388608", "300"])
@pytest.mark.parametrize("kind", list(MALFORMED))
def test_malformed_row_fails_with_file_line_column(tmp_path, capsys, kind, block, gz):
    bad, column, words = MALFORMED[kind]
    lines = good_lines(500)
    lines[349] = bad  # file line 351 (the header is line 1)
    inp = write(tmp_path / ("in.csv.gz" if gz else "in.csv"), lines, gz)
    out = tmp_path / "out.csv"
    code, stdout, err = run(["orient", inp, "-o", out, "--block-size", block], capsys)
    assert code == 1
    assert f"{inp}:351: column {column}" in err and words in err
    if column <= 10:
        assert repr(NAMES[column - 1]) in err
    assert not out.exists() and leftovers(tmp_path) == []


def test_skip_lists_bad_rows_and_writes_every_other_row(tmp_path, capsys):
    lines = good_lines(400)
    bad_at = {10: "text", 200: "missing field", 399: "extra field", 250: "two numbers"}
    for k, kind in bad_at.items():
        lines[k] = MALFORMED[kind][0]
    inp = write(tmp_path / "in.csv", lines)
    out = tmp_path / "out.parquet"
    code, _, err = run(["orient", inp, "-o", out, "--on-error", "skip", "--block-size", "1000"], capsys)
    assert code == 0, err
    assert "skipped rows:    4" in err
    t = pq.read_table(out)
    expect_time = [0.01 * k for k in range(400) if k not in bad_at]
    np.testing.assert_allclose(t.column("Time (s)").to_numpy(), expect_time)
    report = pacsv.read_csv(str(out) + ".errors.csv").to_pylist()
    assert [(r["line"], r["column"]) for r in report] == [
        (k + 2, MALFORMED[kind][1]) for k, kind in sorted(bad_at.items())]
    assert all(r["file"] == str(inp) for r in report)
    assert report[0]["text"] == MALFORMED["text"][0]


def test_skip_report_path_and_stdout(tmp_path, capsys):
    lines = good_lines(20)
    lines[4] = MALFORMED["text"][0]
    inp = write(tmp_path / "in.csv", lines)
    rep = tmp_path / "bad rows.csv"
    code, out, err = run(["orient", inp, "--on-error", "skip", "--error-report", rep], capsys)
    assert code == 0
    assert len(out.splitlines()) == 1 + 19
    assert f"{inp}:6: column 6" in err and rep.exists()
    # no bad row: no report file
    clean = write(tmp_path / "clean.csv", good_lines(5))
    assert run(["orient", clean, "-o", tmp_path / "c.csv", "--on-error", "skip"], capsys)[0] == 0
    assert not (tmp_path / "c.csv.errors.csv").exists()


def test_truncated_gzip(tmp_path, capsys):
    full = gzip.compress(("\n".join([HEADER, *good_lines(20000)]) + "\n").encode())
    inp = tmp_path / "cut.csv.gz"
    inp.write_bytes(full[: len(full) // 2])
    out = tmp_path / "out.csv"
    code, _, err = run(["orient", inp, "-o", out, "--block-size", "4096"], capsys)
    assert code == 1 and str(inp) in err and "gzip" in err
    assert not out.exists() and leftovers(tmp_path) == []


@pytest.mark.parametrize("cut", [0.5, 0.999])
def test_truncated_parquet(tmp_path, capsys, cut):
    src = tmp_path / "full.parquet"
    table = pacsv.read_csv(pa.BufferReader(("\n".join([HEADER, *good_lines(5000)]) + "\n").encode()))
    pq.write_table(table, src, row_group_size=1000)
    data = src.read_bytes()
    inp = tmp_path / "cut.parquet"
    inp.write_bytes(data[: int(len(data) * cut)])
    out = tmp_path / "out.parquet"
    code, _, err = run(["orient", inp, "-o", out], capsys)
    assert code == 1 and str(inp) in err and "Parquet" in err
    assert not out.exists() and leftovers(tmp_path) == []


@pytest.mark.parametrize("name, content", [("junk.parquet", b"\x00garbage, not Parquet" * 100),
                                           ("plain.csv.gz", HEADER.encode() + b"\n" + GOOD.encode() + b"\n"),
                                           ("packed.csv", gzip.compress(HEADER.encode() + b"\n", mtime=0))])
def test_content_that_contradicts_the_extension(tmp_path, capsys, name, content):
    """A file is read as what its name says, or refused as bad data: never parsed as something else."""
    inp = tmp_path / name
    inp.write_bytes(content)
    out = tmp_path / "out.csv"
    code, _, err = run(["orient", inp, "-o", out], capsys)
    assert code == 1 and str(inp) in err and "disagree" in err, err
    assert not out.exists() and leftovers(tmp_path) == []


def test_empty_and_header_only(tmp_path, capsys):
    (tmp_path / "empty.csv").write_bytes(b"")
    write(tmp_path / "header.csv", [])
    write(tmp_path / "header.csv.gz", [], gz=True)
    (tmp_path / "blank.csv").write_bytes(b"\n\n")
    for name, words in (("empty.csv", "empty file"), ("header.csv", "no data rows"),
                        ("header.csv.gz", "no data rows"), ("blank.csv", "empty file")):
        out = tmp_path / "out.csv"
        code, _, err = run(["orient", tmp_path / name, "-o", out], capsys)
        assert code == 1, name
        assert str(tmp_path / name) in err and words in err, err
        assert not out.exists() and leftovers(tmp_path) == []


def test_failed_run_keeps_the_existing_output(tmp_path, capsys):
    inp = write(tmp_path / "in.csv", good_lines(100) + ["oops"])
    out = tmp_path / "out.csv"
    out.write_text("precious\n")
    code, _, _ = run(["orient", inp, "-o", out, "--overwrite"], capsys)
    assert code == 1 and out.read_text() == "precious\n" and leftovers(tmp_path) == []


def test_output_equal_to_input_or_existing_is_refused(tmp_path, capsys):
    inp = write(tmp_path / "in.csv", good_lines(10))
    before = inp.read_bytes()
    for target in (inp, tmp_path / "." / "in.csv"):
        code, _, err = run(["orient", inp, "-o", target, "--overwrite"], capsys)
        assert code == 2 and "input" in err
    assert inp.read_bytes() == before
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    code, _, err = run(["orient", inp, "-o", out], capsys)
    assert code == 2 and "--overwrite" in err and out.read_text() == "old\n"
    assert run(["orient", inp, "-o", out, "--overwrite", "-q"], capsys)[0] == 0
    assert pacsv.read_csv(str(out)).num_rows == 10


def test_unwritable_destination(tmp_path, capsys):
    inp = write(tmp_path / "in.csv", good_lines(10))
    for target, words in ((tmp_path / "no" / "such" / "out.csv", "does not exist"),
                          (inp / "out.csv", "does not exist")):
        code, _, err = run(["orient", inp, "-o", target], capsys)
        assert code == 2 and str(target) in err and words in err
    ro = tmp_path / "readonly"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):
            pytest.skip("running as a user who can write anywhere (root)")
        code, _, err = run(["orient", inp, "-o", ro / "out.csv"], capsys)
        assert code == 2 and "not writable" in err
    finally:
        ro.chmod(0o700)


def test_input_is_only_parsed_as_data(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    payload = "__import__('os').system('touch pwned')"
    inp = write(tmp_path / "in.csv", good_lines(3) + [f'0.5,0.1,0.2,0.3,"{payload}",0,1,15,0,-41'])
    code, _, err = run(["orient", inp, "-o", tmp_path / "out.csv"], capsys)
    assert code == 1 and "not a number" in err and "column 5" in err
    assert not (tmp_path / "pwned").exists()
    # a header that looks like code or a formula is just a name
    (tmp_path / "odd.csv").write_text("=cmd|' /C calc'!A0,ax,ay,az,mx,my,mz\n1,0,0,1,20,0,40\n")
    code, _, err = run(["orient", tmp_path / "odd.csv", "-o", tmp_path / "odd_out.csv", "-q", "--accel-sign",
                        "gravity", "--mag-axes", "x,y,z", "--axes", "NED"], capsys)
    assert code == 0, err


def test_paths_with_spaces_and_non_ascii(tmp_path, capsys):
    folder = tmp_path / "dossier été 測試"
    folder.mkdir()
    inp = write(folder / "entrée données.csv", good_lines(30))
    out = folder / "sortie ü ø.parquet"
    code, _, err = run(["orient", inp, "-o", out], capsys)
    assert code == 0, err
    assert pq.read_table(out).num_rows == 30
    code, _, err = run(["convert", out, "--to-frame", "win8", "-o", folder / "conv é.csv.gz"], capsys)
    assert code == 0, err
    bad = write(folder / "mauvais é.csv", good_lines(3) + ["x"])
    code, _, err = run(["orient", bad, "-o", folder / "o.csv"], capsys)
    assert code == 1 and f"{bad}:5" in err


def test_error_on_stdout_run(tmp_path, capsys):
    inp = write(tmp_path / "in.csv", good_lines(3) + [MALFORMED["missing field"][0]])
    code, out, err = run(["orient", inp], capsys)
    assert code == 1 and f"{inp}:5: column 10" in err


# -- interruption --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def big_csv(tmp_path_factory):
    """A 200k-row x-io-layout log (about 12 MB), written with pyarrow."""
    path = tmp_path_factory.mktemp("big") / "big log.csv"
    n = 200_000
    rng = np.random.default_rng(0)
    cols = {name: rng.normal(size=n) for name in NAMES}
    cols["Time (s)"] = np.arange(n) * 0.01
    cols["Accelerometer Z (g)"] += 3.0
    pacsv.write_csv(pa.table(cols), path)
    return path


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_leaves_no_output(tmp_path, big_csv, sig, code):
    out = tmp_path / "out.csv"
    # small blocks make the run long enough to be interrupted in the middle; SIGINT's default disposition
    # is restored in the child, as for a program run from a terminal (a background job inherits "ignore")
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "orient", str(big_csv), "-o", str(out),
                             "--block-size", "2048"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            parts = [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
            if parts and parts[0].stat().st_size > 100_000:
                break
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        else:
            pytest.fail("the run never started writing")
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, err
    assert "no output written" in err
    assert not out.exists() and leftovers(tmp_path) == []
