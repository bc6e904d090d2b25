"""``sensorframes report``: the log oriented as ``orient`` does, written as one self-contained page.

Expected values: the ``orient`` output of the same log (its columns, read back with the ``csv``
module) and the page's own text; the browser side is tested in tests/report/test_browser.py.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from logtools import run_cli

pytest.importorskip("plotly")

EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"


def test_report_on_the_bundled_sample_needs_no_flag(tmp_path, capsys):
    out = tmp_path / "report.html"
    code, stdout, err = run_cli(["report", "-o", out], capsys)
    assert code == 0, err
    assert stdout.strip() == str(out)
    page = out.read_text(encoding="utf-8")
    assert out.stat().st_size < 20e6
    assert not re.search(r"<script[^>]*\ssrc\s*=", page)  # the scripts are in the page
    assert not re.search(r"""<(link|img|iframe)[^>]*(href|src)\s*=\s*["']?(https?:)?//""", page)
    for words in ("bundled sample", "accelerometer sign", "acceleration", "magnetometer units", "uT",
                  "magnetic north", "x-io", "vqf"):
        assert words in page, words
    code, _, err = run_cli(["report", "-o", out], capsys)
    assert code == 2 and "--overwrite" in err  # an existing page is not replaced without it
    assert run_cli(["report", "-o", out, "--overwrite", "-q"], capsys)[0] == 0


def test_report_takes_orients_flags_and_refuses_what_orient_refuses(tmp_path, capsys):
    plain = tmp_path / "plain.csv"
    plain.write_text("ax,ay,az,mx,my,mz\n" + "0,0,1,20,0,-40\n" * 20)
    code, _, err = run_cli(["report", plain, "-o", tmp_path / "p.html"], capsys)
    assert code == 1 and "--axes" in err and "--accel-sign" in err
    code, _, err = run_cli(["report", EXCERPT, "--method", "ecompass", "--frame", "android", "-o",
                            tmp_path / "e.html"], capsys)
    assert code == 0, err
    page = (tmp_path / "e.html").read_text(encoding="utf-8")
    assert "android" in page and "ecompass" in page


@pytest.mark.parametrize("kind", ["sample", "px4_new", "px4_old", "flags"])
def test_report_of_each_kind_of_log_is_one_self_contained_page(kind, tmp_path):
    """Issue 20's "Done when": the bundled sample without a flag, a PX4 ULog (old and new topic names) and a
    log needing its flags: exit 0, nothing outside the page referenced, under 20 MB, the log named, and
    the accelerometer, magnetometer and heading each said with where it came from."""
    from reportpages import external_references, make_page, page_figures

    out, name, code = make_page(kind, tmp_path)
    assert code == 0
    page = out.read_text(encoding="utf-8")
    assert out.stat().st_size < 20e6
    assert external_references(page) == []
    assert f"sensorframes report: <span class=\"log\">{name}</span>" in page
    findings = dict(re.findall(r"<tr><td>([^<]+)</td><td class=\"value\">([^<]+)</td>", page))
    sources = dict(re.findall(r"<tr><td>([^<]+)</td><td class=\"value\">[^<]+</td><td><span class=\"source (\w+)",
                              page))
    expected = {"sample": ("acceleration", "layout", "uT", "layout", "magnetic north", "rule"),
                "px4_new": ("acceleration", "layout", "G", "layout", "magnetic north; true north", "metadata"),
                "px4_old": ("acceleration", "layout", "G", "layout", "magnetic north; true north", "metadata"),
                "flags": ("acceleration", "flag", "uT", "data", "magnetic north; true north", "flag")}[kind]
    sign, sign_from, units, units_from, heading, heading_from = expected
    assert (findings["accelerometer sign"], sources["accelerometer sign"]) == (sign, sign_from)
    assert (findings["magnetometer units"], sources["magnetometer units"]) == (units, units_from)
    assert findings["heading"].startswith(heading) and sources["heading"] == heading_from
    # px4_old carries the autopilot's own attitude (vehicle_attitude): ours is drawn against it
    versus = {"versus"} if kind == "px4_old" else set()
    assert set(page_figures(page)) == {"heading", "attitude", "field", "sphere", "replay"} | versus


def test_the_flags_log_is_the_excerpt_fused_offline_in_android(tmp_path):
    """The page of the log with flags holds the same rows, times and compass as ``orient`` with the same
    flags writes (read back with the csv module), and ``vqf-offline`` ran on the whole log at once."""
    from reportpages import FLAGS, decoded, generic_log, make_page, page_figures

    out, _, code = make_page("flags", tmp_path)
    assert code == 0
    table = tmp_path / "o.csv"
    assert run_cli_plain(["orient", generic_log(tmp_path / "g.csv"), *FLAGS, "-o", table, "-q"]) == 0
    rows = list(csv.DictReader(open(table, newline="")))
    t = np.array([float(r["time"]) for r in rows])
    heading = page_figures(out.read_text(encoding="utf-8"))["heading"]["data"]
    true = next(tr for tr in heading if tr["name"].startswith("true heading"))
    x, y = decoded(true["x"]), decoded(true["y"]).astype(float)
    known = np.isfinite(y)
    got = dict(zip(np.round(x[known], 6), np.mod(y[known], 360.0)))
    want = {round(a - t[0], 6): float(r["true_heading"]) for a, r in zip(t, rows)}
    drawn = {k: v for k, v in got.items() if k in want}  # the others are where a line meets the axis's edge
    assert len(drawn) == len(rows) == 676  # every row drawn
    diff = [(v - want[k] + 180.0) % 360.0 - 180.0 for k, v in drawn.items()]
    assert np.max(np.abs(diff)) < 1e-3  # float32 on the page


def run_cli_plain(args) -> int:
    from sensorframes import cli

    return cli.main([str(a) for a in args])


def test_report_mag_cal_auto_says_why_the_raw_magnetometer_is_shown():
    # the x-io excerpt's one determined fit is refused by its evidence: the page says so, with the figures
    from sensorframes.cli.main import build_parser
    from sensorframes.cli.orient import orient_spec
    from sensorframes.cli.report import report_data
    from sensorframes.readers.log import LogSource
    from sensorframes.readers.read import Reader

    args = build_parser().parse_args(["report", str(EXCERPT), "--mag-cal", "auto", "-o", "unused.html"])
    with Reader(EXCERPT) as reader:
        source = LogSource(reader, str(EXCERPT))
        data = report_data(orient_spec(args, source), source, "excerpt")
    said = [line for line in data.summary if "kept no calibration" in line]
    assert len(said) == 1 and "model 4 does not help: dip_scatter" in said[0]
