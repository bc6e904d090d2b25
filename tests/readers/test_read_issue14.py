"""Regression tests of the reader items of issue 14 (6, 7, 9, 12, 13) and of delimiter sniffing.

Each builds the input of the attack in the test and checks the outcome the contract promises:
values exact, or one clear error line (exit 1 bad data, 2 bad usage) and no traceback.
"""

from __future__ import annotations

import gzip

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from logtools import read_all, run_cli

from sensorframes.errors import DataError
from sensorframes.readers.read import MAX_LINE_BYTES, Reader

FLAGS = ["--axes", "NED", "--accel-sign", "gravity", "--mag-axes", "x,y,z", "--accel-units", "g", "--mag-units", "uT"]
ROWS = ["0,0,1,20,0,40", "0.1,0,0.99,20,1,40", "0,0.1,0.99,21,0,40"]


def run(args, capsys):
    return run_cli(args, capsys, ecompass=True)


def one_clean_line(err: str) -> bool:
    return "Traceback" not in err and len(err.strip().splitlines()) == 1


# -- item 6: pass-through columns come out exactly as they went in ------------------------------


@pytest.mark.parametrize("out", ["o.csv", "o.csv.gz", "o.parquet"])
def test_integer_ns_and_iso_times_pass_through_exactly(tmp_path, capsys, out):
    ns = [1700000000001234567, 1700000000011234567, 9223372036854775807]
    src = tmp_path / "in.csv"
    src.write_text("time,ax,ay,az,mx,my,mz\n" + "".join(f"{t},{r}\n" for t, r in zip(ns, ROWS)))
    code, _, err = run(["orient", src, "-o", tmp_path / out, *FLAGS], capsys)
    assert code == 0, err
    t = pq.read_table(tmp_path / out) if out.endswith("parquet") else pacsv.read_csv(tmp_path / out)
    assert t.schema.field("time").type == pa.int64() and t.column("time").to_pylist() == ns
    iso = ["2023-11-14T22:13:40.000001+01:00", "2023-11-14T22:13:40.100001+01:00", "2023-11-14T22:13:40.2+01:00"]
    src.write_text("time,ax,ay,az,mx,my,mz\n" + "".join(f"{t},{r}\n" for t, r in zip(iso, ROWS)))
    code, _, err = run(["orient", src, "-o", tmp_path / out, "--overwrite", *FLAGS], capsys)
    assert code == 0, err
    if out.endswith("parquet"):
        assert pq.read_table(tmp_path / out).column("time").to_pylist() == iso
    else:
        opener = gzip.open if out.endswith(".gz") else open
        with opener(tmp_path / out, "rt") as fh:
            assert [line.split(",")[0].strip('"') for line in fh.read().splitlines()[1:]] == iso


def test_small_integers_then_fractions_stay_numbers(tmp_path):
    # a still gyroscope reads whole numbers at first: the column is not an integer column for that
    src = tmp_path / "in.csv"
    lines = ["0,0,0,1"] * 200 + ["0.125,0,0,1", ",0,0,1"]
    src.write_text("gx,ax,ay,az\n" + "\n".join(lines) + "\n")
    with Reader(src, block_bytes=300) as r:
        got = [v for ch in r.chunks(["ax"], ["gx"]) for v in ch.columns["gx"].to_pylist()]
    assert got == [0.0] * 200 + [0.125, None]


def test_a_later_block_that_breaks_the_integer_type_is_a_bad_row(tmp_path):
    src = tmp_path / "in.csv"
    lines = [f"{1700000000000000000 + k},0,0,1" for k in range(200)] + ["1.5,0,0,1"]
    src.write_text("time,ax,ay,az\n" + "\n".join(lines) + "\n")
    with Reader(src, block_bytes=300) as r, pytest.raises(DataError) as exc:
        list(r.chunks(["ax", "ay", "az"], ["time"]))
    assert (exc.value.line, exc.value.column) == (202, 1) and "integer" in str(exc.value)


# -- item 7: ambiguous headers are refused, naming the columns ----------------------------------


def test_case_variant_and_exact_duplicate_columns_are_refused(tmp_path, capsys):
    src = tmp_path / "dup.csv"
    src.write_text("time,ax,ay,az,mx,my,mz,AX\n0,0,0,1,20,0,40,5\n")
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv", *FLAGS], capsys)
    assert code == 2 and "'ax'" in err and "'AX'" in err and one_clean_line(err)
    src.write_text("ax,ay,az,mx,my,mz,ax\n0,0,1,20,0,40,5\n")
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv", *FLAGS], capsys)
    assert code == 2 and "'ax'" in err
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv", "--accel", "ax,ay,az", "--mag", "mx,my,mz", *FLAGS],
                       capsys)
    assert code == 1 and "columns 1, 7" in err and one_clean_line(err)


# -- item 9: mixed units across the axes of one sensor -------------------------------------------


def test_mixed_units_across_axes_are_refused(tmp_path, capsys):
    src = tmp_path / "x.csv"
    src.write_text("Time (s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),"
                   "Magnetometer X (nT),Magnetometer Y (uT),Magnetometer Z (uT)\n0,0,0,1,20000,0,40\n")
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv"], capsys)
    assert code == 2 and "different units" in err and "nT" in err and one_clean_line(err)


# -- item 12: a line without an end is bad data at its line, read in linear time -----------------


def test_a_line_longer_than_the_bound_is_bad_data_at_its_line(tmp_path):
    src = tmp_path / "pad.csv"
    with open(src, "wb") as fh:
        fh.write(b"ax,ay,az\n0,0,1\n0,0,1\n")
        fh.write(b"\0" * (5 * MAX_LINE_BYTES))
    with Reader(src) as r, pytest.raises(DataError) as exc:
        list(r.chunks(["ax", "ay", "az"]))
    assert exc.value.line == 4 and "longer than" in str(exc.value)
    head = tmp_path / "head.csv"
    head.write_bytes(b"a" * (MAX_LINE_BYTES + 10))
    with pytest.raises(DataError, match="header line longer") as exc:
        Reader(head)
    assert "no line end (LF, CRLF or CR)" in str(exc.value) and "b'aaaa" in str(exc.value)  # what it saw


@pytest.mark.parametrize("end", [b"\n", b"\r\n", b"\r"], ids=["LF", "CRLF", "CR"])
@pytest.mark.parametrize("gz", [False, True], ids=["csv", "gzip"])
def test_lf_crlf_and_cr_line_ends_read_alike(tmp_path, end, gz):
    rows = [b"t,ax,ay,az"] + [b"%d,0.%d,-1.5,%d" % (k, k, 2 * k) for k in range(40)]
    data = end.join(rows) + end
    src = tmp_path / ("e.csv.gz" if gz else "e.csv")
    src.write_bytes(gzip.compress(data) if gz else data)
    with Reader(src, block_bytes=64) as r:  # small blocks: many cuts, and a second pass rewinds
        assert r.names == ["t", "ax", "ay", "az"]
        for _ in range(2):
            got, _ = read_all(r, ["t", "ax", "az"])
            np.testing.assert_array_equal(got["t"], np.arange(40.0))
            np.testing.assert_array_equal(got["ax"], [float(f"0.{k}") for k in range(40)])
            np.testing.assert_array_equal(got["az"], 2 * np.arange(40.0))
    bad = tmp_path / "bad.csv"  # a malformed row of a CR-only file is reported at its own line
    bad.write_bytes(b"t,ax\r0,1\r1,x\r2,3\r")
    with Reader(bad) as r, pytest.raises(DataError) as exc:
        list(r.chunks(["t", "ax"]))
    assert exc.value.line == 3


# -- item 13: one clear line, never a traceback --------------------------------------------------


@pytest.mark.parametrize("name, content, words", [
    ("bare.csv", b"ax,ay,az\rmx,my,mz\n0,0,1,20,0,40\n", "carriage return"),
    ("twice.csv.gz", gzip.compress(gzip.compress(b"ax,ay,az,mx,my,mz\n0,0,1,20,0,40\n", mtime=0), mtime=0),
     "compressed twice"),
    ("nul.csv", b"ax,a\0y,az,mx,my,mz\n0,0,1,20,0,40\n", "NUL"),
])
def test_malformed_files_give_one_clean_line(tmp_path, capsys, name, content, words):
    (tmp_path / name).write_bytes(content)
    code, _, err = run(["orient", tmp_path / name, "-o", tmp_path / "o.csv", *FLAGS], capsys)
    assert code == 1 and words in err and ":1:" in err and one_clean_line(err)
    assert not (tmp_path / "o.csv").exists()


def test_parquet_with_duplicate_column_names(tmp_path, capsys):
    arrays = [pa.array([0.0]), pa.array([0.0]), pa.array([1.0]), pa.array([20.0]), pa.array([0.0]),
              pa.array([40.0]), pa.array([1.0])]
    table = pa.Table.from_arrays(arrays, names=["ax", "ay", "az", "mx", "my", "mz", "az"])
    pq.write_table(table, tmp_path / "d.parquet")
    code, _, err = run(["orient", tmp_path / "d.parquet", "-o", tmp_path / "o.csv", "--accel", "ax,ay,az",
                        "--mag", "mx,my,mz", *FLAGS], capsys)
    assert code == 1 and "columns 3, 7" in err and one_clean_line(err)


@pytest.mark.parametrize("time", [
    pa.array([{"s": 1, "ns": 2}] * 3), pa.array([[1, 2]] * 3), pa.array([b"\x00\x01"] * 3, pa.binary())],
    ids=["struct", "list", "binary"])
def test_nested_or_binary_time_columns_are_refused(tmp_path, capsys, time):
    cols = {"time": time, **{n: pa.array(np.array(v, float)) for n, v in
                             zip(["ax", "ay", "az", "mx", "my", "mz"], np.array([[float(x) for x in r.split(",")]
                                                                                 for r in ROWS]).T)}}
    pq.write_table(pa.table(cols), tmp_path / "n.parquet")
    code, _, err = run(["orient", tmp_path / "n.parquet", "-o", tmp_path / "o.csv", *FLAGS], capsys)
    assert code == 1 and "'time'" in err and one_clean_line(err)
    assert not (tmp_path / "o.csv").exists()


# -- delimiters ----------------------------------------------------------------------------------


@pytest.mark.parametrize("delim", [";", "\t", ","])
def test_delimiter_is_sniffed_and_can_be_given(tmp_path, capsys, delim):
    src = tmp_path / "d.csv"
    src.write_text(delim.join(["t", "ax", "ay", "az", "mx", "my", "mz"]) + "\n"
                   + "".join(delim.join([str(k), *r.split(",")]) + "\n" for k, r in enumerate(ROWS)))
    code, _, err = run(["orient", src, "-o", tmp_path / "o.csv", *FLAGS], capsys)
    assert code == 0, err
    ref = pacsv.read_csv(tmp_path / "o.csv")
    given = {";": ";", "\t": "tab", ",": ","}[delim]
    code, _, err = run(["orient", src, "-o", tmp_path / "g.csv", "--delimiter", given, *FLAGS], capsys)
    assert code == 0, err
    assert pacsv.read_csv(tmp_path / "g.csv").equals(ref)
    np.testing.assert_allclose(ref.column("roll").to_numpy()[0], 0.0, atol=1e-12)
    code, _, err = run(["orient", src, "-o", tmp_path / "x.csv", "--delimiter", "#", *FLAGS], capsys)
    assert code == 2 and "--delimiter" in err


@pytest.mark.parametrize("axes", ["XYZ", "NNN", "NE"])
def test_bad_axes_are_bad_usage(capsys, axes):
    code, _, err = run(["orient", "--axes", axes, "-q"], capsys)
    assert code == 2 and "--axes" in err and one_clean_line(err)
