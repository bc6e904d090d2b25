"""A long log's report stays bounded: rows are decimated while the log streams, and the page says so.

Expected values come from the synthetic log itself: each run's extremes and first invalid row found by
slicing the full arrays here, the planted spike's tilt from its own accelerometer reading (the angle of
(0, sin 80, cos 80) from the vertical is 80 degrees), the row counts from the file written.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from sensorframes.report.decimate import RowKeeper


def log_series(n: int, seed: int = 3) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {"a": np.cumsum(rng.normal(size=n)), "b": rng.normal(size=n), "valid": rng.random(n) > 0.002}


def test_the_keeper_holds_each_runs_extremes_and_gaps_within_its_bound():
    n, runs = 1_000_003, 512
    rows = log_series(n)
    rows["b"][::7919] = np.nan  # NaN readings are never an extreme
    keeper = RowKeeper(("a", "b"), "valid", runs)
    sizes = np.random.default_rng(0).integers(1, 40_000, size=200)
    start = 0
    for size in sizes:
        keeper.add({k: v[start:start + size] for k, v in rows.items()})
        start += size
    keeper.add({k: v[start:] for k, v in rows.items()})
    kept = keeper.kept()
    index = kept["index"]
    run = 2 ** int(np.ceil(np.log2(n / runs)))  # the shortest doubling of one row that makes <= runs runs
    assert keeper.run == run and keeper.seen == n
    assert np.all(np.diff(index) > 0)
    assert len(index) <= runs * (2 + 2 * 2) + 40_000
    assert len(index) < n / 50
    for name in ("a", "b", "valid"):
        np.testing.assert_array_equal(kept[name], rows[name][index])  # each kept row's own values
    expected = set()
    for first in range(0, n, run):
        part = slice(first, min(first + run, n))
        expected |= {first, first + int(np.nanargmin(rows["a"][part])), first + int(np.nanargmax(rows["a"][part])),
                     first + int(np.nanargmin(rows["b"][part])), first + int(np.nanargmax(rows["b"][part]))}
        gaps = np.flatnonzero(~rows["valid"][part])
        if gaps.size:
            expected.add(first + int(gaps[0]))
    assert expected <= set(index.tolist())


def test_a_short_log_is_kept_whole():
    rows = log_series(3000)
    keeper = RowKeeper(("a", "b"), "valid", 4096)
    for start in range(0, 3000, 700):
        keeper.add({k: v[start:start + 700] for k, v in rows.items()})
    assert keeper.run == 1
    np.testing.assert_array_equal(keeper.kept()["index"], np.arange(3000))


def test_a_big_logs_page_is_bounded_in_points_and_says_it_was_decimated(tmp_path):
    pytest.importorskip("plotly")
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq
    from logtools import XIO_HEADER
    from reportpages import decoded, page_figures

    from sensorframes import cli
    from sensorframes.report.build import TRACKED
    from sensorframes.report.decimate import KEEP_RUNS
    from sensorframes.report.html import MAX_POINTS

    n, spike, dead = 150_000, 90_001, 120_007
    rng = np.random.default_rng(1)
    accel = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0.0, 0.002, (n, 3))  # flat, in g
    accel[spike] = [0.0, np.sin(np.radians(80.0)), np.cos(np.radians(80.0))]  # one row tilted by 80 degrees
    accel[dead] = 0.0  # no gravity: the eCompass cannot tell this row (invalid)
    columns = np.column_stack([np.arange(n) * 0.01, np.zeros((n, 3)), accel, np.tile([20.0, 0.0, -40.0], (n, 1))])
    log = tmp_path / "long.parquet"
    pq.write_table(pa.table({h: columns[:, k] for k, h in enumerate(XIO_HEADER)}), log, row_group_size=10_000)
    out = tmp_path / "long.html"
    assert cli.main(["report", str(log), "--method", "ecompass", "-o", str(out), "-q", "--batch-rows", "2048"]) == 0
    page = out.read_text(encoding="utf-8")
    note = re.search(r'<p class="decimated">This log has ([\d,]+) rows, more than the page draws whole: each line '
                     r"shows the lowest and the highest value of every ([\d,]+) rows, and every gap", page)
    assert note, "the page does not say, in one sentence, that it was decimated"
    rows, stretch = (int(g.replace(",", "")) for g in note.groups())
    # 150,000 rows in at most 4096 runs while read: 64 rows each, at least
    assert rows == n and 64 <= stretch <= 64 * (2 + 2 * len(TRACKED))
    assert "1 invalid row " in page
    figures = page_figures(page)
    lines = [tr for name in ("heading", "attitude", "field") for tr in figures[name]["data"]]
    assert lines and all(len(decoded(tr["x"])) <= 3 * MAX_POINTS + 400 for tr in lines)  # + the wrap breaks
    tilt = decoded(next(tr for tr in figures["heading"]["data"] if tr["name"] == "tilt")["y"]).astype(float)
    assert np.nanmax(tilt) == pytest.approx(80.0, abs=1e-3)  # the one tilted row of 150,000 is drawn
    assert np.isnan(tilt).sum() >= 1  # and the invalid row is a gap
    assert KEEP_RUNS >= MAX_POINTS  # the streamed runs are no coarser than the page's own
    assert sum(len(decoded(tr["x"])) for tr in lines) < n
