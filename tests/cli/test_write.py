"""Tests of ``sensorframes.cli.write``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import gzip

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from sensorframes.cli.write import AtomicOutput, check_output
from sensorframes.errors import UsageError


def test_atomic_output_commit_and_abort(tmp_path):
    t = pa.table({"a": np.arange(3.0), "valid": np.array([True, False, True])})
    for name in ("o.csv", "o.csv.gz", "o.parquet"):
        sink = AtomicOutput(tmp_path / name)
        sink.write(t)
        assert not (tmp_path / name).exists()
        assert len(list(tmp_path.glob(f".{name}.*.part"))) == 1
        sink.commit()
        assert (tmp_path / name).exists() and not list(tmp_path.glob("*.part"))
    assert gzip.open(tmp_path / "o.csv.gz", "rt").read() == (tmp_path / "o.csv").read_text() == (
        "a,valid\n0,true\n1,false\n2,true\n")
    assert pq.read_table(tmp_path / "o.parquet").equals(t)
    with pytest.raises(RuntimeError), AtomicOutput(tmp_path / "x.csv") as sink:
        sink.write(t)
        raise RuntimeError("boom")
    assert not (tmp_path / "x.csv").exists() and not list(tmp_path.glob("*.part"))


def test_check_output_refusals(tmp_path):
    inp = tmp_path / "in.csv"
    inp.write_text("ax\n1\n")
    with pytest.raises(UsageError, match="is the input"):
        check_output(inp, [inp], overwrite=True)
    with pytest.raises(UsageError, match="is the input"):
        check_output(tmp_path / "." / "in.csv", [inp], overwrite=True)
    with pytest.raises(UsageError, match="exists"):
        check_output(tmp_path / "in.csv", [tmp_path / "other.csv"], overwrite=False)
    with pytest.raises(UsageError, match="does not exist"):
        check_output(tmp_path / "nope" / "o.csv", [inp], overwrite=False)
    with pytest.raises(UsageError, match="does not exist"):
        check_output(inp / "o.csv", [inp], overwrite=False)
