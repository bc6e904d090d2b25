"""vqf-offline's documented limit, at its real value: at most 2,000,000 rows (README, "Moving devices").

The command line holds the whole file for it and ``Recording.orient`` checks the same limit; both are
tested at the README's number, never a patched one. Cheaply: the refusal comes before any fusion, so
the rows over the limit are NaN or constant readings that would be refused or fused in no time, and a
log of exactly 2,000,000 rows is shown to pass the limit by failing on something that comes after it.
"""

from __future__ import annotations

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.cli.run import whole
from sensorframes.errors import DataError
from sensorframes.readers.read import Chunk

README_LIMIT = 2_000_000  # "at most 2,000,000 rows (refused above, not swapped to disk)"
SAMPLE = commands.sample_path()


def test_the_command_line_refuses_one_row_over_the_readme_limit(tmp_path, capsys):
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    n = README_LIMIT + 1
    nan, zero = np.full(n, np.nan), np.zeros(n)
    src = tmp_path / "big.parquet"
    pq.write_table(pa.table({"t": np.arange(n) * 0.01, "ax": nan, "ay": nan, "az": nan,
                             "gx": zero, "gy": zero, "gz": zero}), src)
    del nan, zero
    code, _, err = run_cli(["orient", src, "--accel", "ax,ay,az", "--gyro", "gx,gy,gz", "--time", "t", "--axes", "NED",
                            "--accel-sign", "gravity", "--accel-units", "g", "--gyro-units", "rad/s",
                            "--method", "vqf-offline", "-o", tmp_path / "o.parquet"], capsys)
    assert code == 1
    assert "takes at most 2,000,000 rows" in err and "--method vqf" in err
    assert not (tmp_path / "o.parquet").exists()


def test_whole_file_keeps_exactly_the_limit_and_refuses_one_more():
    """The boundary itself, on row counts alone (the columns are never joined before the count is known)."""

    def chunks(*sizes):
        return iter([Chunk({"x": np.zeros(1)}, 1, rows) for rows in sizes])

    half = README_LIMIT // 2
    kept = whole(chunks(half, README_LIMIT - half), README_LIMIT, "this method")
    assert kept.rows == README_LIMIT
    with pytest.raises(DataError, match="at most 2,000,000 rows"):
        whole(chunks(half, README_LIMIT - half + 1), README_LIMIT, "this method")


def _constant_recording(rows: int) -> sf.Recording:
    """The bundled sample's conventions over ``rows`` rows of one constant value (no memory: broadcast)."""
    rec = sf.read_log(SAMPLE)
    columns = {name: np.broadcast_to(np.float64(0.0), (rows,)) for name in rec.columns}
    return sf.Recording(rec.conventions, columns, label="constant")


def test_recording_orient_refuses_one_row_over_the_readme_limit():
    rec = _constant_recording(README_LIMIT + 1)
    with pytest.raises(ValueError, match="at most 2,000,000 rows"):
        rec.orient(method="vqf-offline")


def test_recording_orient_lets_exactly_the_limit_through():
    """2,000,000 rows pass the limit and stop at the next check (a constant time column has no sample rate)."""
    rec = _constant_recording(README_LIMIT)
    with pytest.raises(ValueError, match="sample rate") as refused:
        rec.orient(method="vqf-offline")
    assert "at most" not in str(refused.value)
