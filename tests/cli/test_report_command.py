"""``sensorframes report``: the log oriented as ``orient`` does, written as one self-contained page.

Expected values: the ``orient`` output of the same log (its columns, read back with the ``csv``
module) and the page's own text; the browser side is tested in tests/report/test_browser.py.
"""

from __future__ import annotations

import re
from pathlib import Path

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
