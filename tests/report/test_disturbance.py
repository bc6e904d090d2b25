"""VQF's magnetic disturbance flag on the report page: the ``mag_dist_detected`` column that
``orient --vqf-state`` writes (read back with the csv module), drawn as the field figure's
"VQF disturbance" line where VQF accepted a reference field at some row (a flag set on every row says
nothing, and the page says so instead); kept through decimation (every stretch of disturbed rows keeps one).
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from logtools import run_cli

from sensorframes.orient.block import VQF_STATE_COLUMNS
from sensorframes.report.build import DISTURBED, ReportBuilder

pytest.importorskip("plotly")
pytest.importorskip("vqf")


def _disturbance_trace(page: str):
    from reportpages import decoded, page_figures

    traces = [t for t in page_figures(page)["field"]["data"] if t.get("name") == "VQF disturbance"]
    return decoded(traces[0]["y"]) if traces else None


def test_the_page_draws_orients_disturbance_flag(tmp_path, capsys):
    assert DISTURBED in VQF_STATE_COLUMNS
    code, _, err = run_cli(["orient", "--vqf-state", "-o", tmp_path / "o.csv", "-q"], capsys)
    assert code == 0, err
    flags = [row[DISTURBED] == "true" for row in csv.DictReader(open(tmp_path / "o.csv", newline=""))]
    assert run_cli(["report", "-o", tmp_path / "r.html", "-q"], capsys)[0] == 0
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    # the bundled sample never gets a reference field accepted: flagged on every row, so not drawn but said
    assert all(flags) and _disturbance_trace(page) is None
    assert "it never accepted a reference field in this log, so its flag says nothing here" in page
    assert run_cli(["report", "--method", "ecompass", "-o", tmp_path / "e.html", "-q"], capsys)[0] == 0
    assert _disturbance_trace((tmp_path / "e.html").read_text(encoding="utf-8")) is None  # no VQF, no flag


def test_a_decimated_log_keeps_every_disturbed_stretch():
    from conftest import EXCERPT

    import sensorframes as sf

    rec = sf.read_log(EXCERPT)
    table = rec.orient(method="ecompass")
    n, reps = len(rec), 200  # the excerpt's rows repeated: 135,200 rows, far more than the page's runs
    out = {k: np.tile(np.asarray(v), reps) for k, v in table.columns.items()}
    block = {k: np.tile(np.asarray(v), reps) for k, v in rec.columns.items()}
    disturbed = np.zeros(n * reps, dtype=bool)
    stretches = [(1000, 1003), (70_001, 70_002), (135_000, 135_100)]
    for a, b in stretches:
        disturbed[a:b] = True
    out[DISTURBED] = disturbed
    builder = ReportBuilder(rec.conventions, table.frame, "vqf", runs=512)
    for start in range(0, n * reps, 10_000):
        builder.add({k: v[start:start + 10_000] for k, v in block.items()},
                    {k: v[start:start + 10_000] for k, v in out.items()})
    data = builder.data(log="repeated excerpt")
    assert data.decimation is not None and data.rows < n * reps / 20
    rows = data.row[data.disturbed]
    for a, b in stretches:
        assert np.any((rows >= a) & (rows < b)), (a, b)
    np.testing.assert_array_equal(data.disturbed, disturbed[data.row])
    from sensorframes.report.html import render

    drawn = _disturbance_trace(render(data))  # clear on most rows: the flag means something, and is drawn
    assert drawn is not None and set(np.unique(drawn[np.isfinite(drawn)])) == {0.0, 1.0}
