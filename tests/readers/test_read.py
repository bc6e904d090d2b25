"""Tests of ``sensorframes.readers.read``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import gzip

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from logtools import random_rows, read_all, write_csv

from sensorframes.errors import DataError, UsageError
from sensorframes.readers.read import Reader


@pytest.mark.parametrize("block", [64, 333, 4096, 1 << 22])
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_csv_blocks_give_every_row_exactly(tmp_path, block, newline):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(500)
    path = tmp_path / "log.csv"
    write_csv(path, header, rows, newline)
    with Reader(path, block_bytes=block) as r:
        got, chunks = read_all(r, header)
    expect = np.array([[float(v) for v in row] for row in rows])
    for k, name in enumerate(header):
        np.testing.assert_array_equal(got[name], expect[:, k])
    # chunk line numbers are the file lines of their first rows (header is line 1)
    assert chunks[0].first_line == 2
    assert sum(c.rows for c in chunks) == 500
    starts = np.cumsum([0] + [c.rows for c in chunks])[:-1] + 2
    assert [c.first_line for c in chunks] == list(starts)


def test_gzip_and_parquet_read_like_csv(tmp_path):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(300, seed=1)
    write_csv(tmp_path / "a.csv", header, rows)
    with open(tmp_path / "a.csv", "rb") as src, gzip.open(tmp_path / "a.csv.gz", "wb") as dst:
        dst.write(src.read())
    expect = np.array([[float(v) for v in row] for row in rows])
    pq.write_table(pa.table({h: expect[:, k] for k, h in enumerate(header)}), tmp_path / "a.parquet",
                   row_group_size=70)
    for name in ("a.csv.gz", "a.parquet"):
        with Reader(tmp_path / name, block_bytes=500, batch_rows=64) as r:
            got, _ = read_all(r, header)
        for k, h in enumerate(header):
            np.testing.assert_array_equal(got[h], expect[:, k])


def test_parquet_nulls_become_nan(tmp_path):
    t = pa.table({"ax": pa.array([1.0, None, 3.0]), "ay": pa.array([1, 2, None], pa.int32())})
    pq.write_table(t, tmp_path / "n.parquet")
    with Reader(tmp_path / "n.parquet") as r:
        got, _ = read_all(r, ["ax", "ay"])
    np.testing.assert_array_equal(got["ax"], [1.0, np.nan, 3.0])
    np.testing.assert_array_equal(got["ay"], [1.0, 2.0, np.nan])


@pytest.mark.parametrize(
    "cell, ok",
    [("1.5", True), (" 2 ", True), ("", True), ("  ", True),
     ("nan", True), ("-inf", True), ("1e-3", True), (".5", True),
     ("abc", False), ("1_0", False), ("0x10", False), ("__import__('os')", False)],
)
def test_number_grammar_same_in_both_parsers(tmp_path, cell, ok):
    # the same cell in a big block (pyarrow path) and in a block that fails elsewhere (csv path)
    path = tmp_path / "c.csv"
    path.write_text(f"ax,ay\n1,{cell}\n")
    bad = tmp_path / "d.csv"
    bad.write_text(f"ax,ay\n1,{cell}\nx,1\n")
    with Reader(path) as r:
        if ok:
            got, _ = read_all(r, ["ax", "ay"])
            expect = float(cell) if cell.strip() else float("nan")  # an empty cell is a missing value
            assert got["ay"][0] == expect or (np.isnan(expect) and np.isnan(got["ay"][0]))
        else:
            with pytest.raises(DataError) as exc:
                read_all(r, ["ax", "ay"])
            assert (exc.value.line, exc.value.column) == (2, 2)
    with Reader(bad) as r:
        with pytest.raises(DataError) as exc:
            read_all(r, ["ax", "ay"])
        assert (exc.value.line, exc.value.column) == ((3, 1) if ok else (2, 2))


def test_skip_collects_rows_and_keeps_the_rest(tmp_path):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(40, seed=2)
    rows[9] = rows[9][:3]  # missing fields: line 11
    rows[20][4] = "oops"  # text: line 22
    rows[30] = rows[30] + ["7"]  # extra field: line 32
    write_csv(tmp_path / "s.csv", header, rows)
    skipped = []
    with Reader(tmp_path / "s.csv", block_bytes=256) as r:
        got, _ = read_all(r, header, on_error="skip", on_skip=skipped.append)
    assert [(e.line, e.column) for e in skipped] == [(11, 4), (22, 5), (32, 7)]
    assert skipped[1].column_name == "my"
    good = [row for k, row in enumerate(rows) if k not in (9, 20, 30)]
    np.testing.assert_array_equal(got["ax"], [float(row[0]) for row in good])


def test_empty_header_only_and_missing(tmp_path):
    (tmp_path / "e.csv").write_bytes(b"")
    with pytest.raises(DataError, match="empty"):
        Reader(tmp_path / "e.csv")
    (tmp_path / "h.csv").write_text("ax,ay\n")
    with Reader(tmp_path / "h.csv") as r, pytest.raises(DataError, match="header only"):
        read_all(r, ["ax"])
    with pytest.raises(UsageError, match="no such file"):
        Reader(tmp_path / "missing.csv")
