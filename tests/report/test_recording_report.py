"""``sensorframes.report.page(recording)``: the library's page of a log, the command line's page by the same builder.

Expected values: the command line's page of the same log (``sensorframes report``, its figures read back
from the HTML), the committed excerpt's own columns (np.loadtxt: its time in s and its magnetometer in uT,
whose norm no change of axes alters) and the keywords given.
"""

from __future__ import annotations

import html
import re
from html.parser import HTMLParser

import numpy as np
import pytest

import sensorframes as sf

pytest.importorskip("plotly")

from reportpages import EXCERPT, decoded, external_references, page_figures  # noqa: E402

from sensorframes import cli  # noqa: E402
from sensorframes.report import page  # noqa: E402


@pytest.fixture(scope="module")
def excerpt():
    return sf.read_log(EXCERPT)


@pytest.fixture(scope="module")
def report(excerpt):
    return page(excerpt)


def findings(page: str) -> list[tuple[str, ...]]:
    return re.findall(r"<tr><td>([^<]+)</td><td class=\"value\">([^<]+)</td><td><span class=\"source (\w+)", page)


def test_the_library_and_the_command_line_draw_the_same_page(report, tmp_path):
    out = tmp_path / "cli.html"
    assert cli.main(["report", str(EXCERPT), "-o", str(out), "-q", "--batch-rows", "100"]) == 0  # in 7 chunks
    page = out.read_text(encoding="utf-8")
    ours, theirs = page_figures(report.html), page_figures(page)
    assert set(ours) == set(theirs) == {"heading", "attitude", "field", "sphere", "replay"}
    for name in ours:
        for a, b in zip(ours[name]["data"], theirs[name]["data"], strict=True):
            assert a["name"] == b["name"]
            for axis in ("x", "y", "z"):
                if axis in a:
                    np.testing.assert_allclose(decoded(a[axis]), decoded(b[axis]), atol=1e-4, err_msg=name)
    assert findings(report.html) == findings(page)
    assert len(findings(page)) >= 8


def test_the_page_holds_the_logs_time_and_rows(report):
    t = np.loadtxt(EXCERPT, delimiter=",", skiprows=1, usecols=0)
    assert report.data.rows == 676 and report.data.decimation is None
    np.testing.assert_allclose(report.data.time, t - t[0], atol=1e-12)
    assert "676 rows over 135.198 s" in report.html
    assert f"sensorframes report: <span class=\"log\">{html.escape(str(EXCERPT))}</span>" in report.html


class _Iframe(HTMLParser):
    def handle_starttag(self, tag, attrs):
        if tag == "iframe":
            self.attrs = dict(attrs)


def test_html_save_and_the_notebook_view(report, tmp_path):
    page = report.html
    assert page.startswith("<!DOCTYPE html>") and page is report.html  # rendered once
    assert external_references(page) == []
    path = tmp_path / "page.html"
    for _ in range(2):  # a second save replaces the first
        assert report.save(path) == path
        assert path.read_text(encoding="utf-8") == page
    parser = _Iframe()
    parser.feed(report._repr_html_())
    assert parser.attrs["srcdoc"] == page  # the whole page, its scripts run inside the frame
    assert parser.attrs["sandbox"] == "allow-scripts"
    assert "676 rows" in repr(report)


def test_the_keywords_are_orients(excerpt):
    raw = np.loadtxt(EXCERPT, delimiter=",", skiprows=1, usecols=(7, 8, 9))
    offset = np.array([10.0, -5.0, 3.0])
    cal = sf.MagCalibration(offset=offset, soft_iron=np.eye(3), field=45.0, fit_error=1.0, coverage=0.5, model=4,
                            samples=676)
    drawn = page(excerpt, frame="android", method="ecompass", declination=10.0, mag_cal=cal)
    assert drawn.data.frame == "android" and drawn.data.method == "ecompass"
    assert "frame <b>Android (ENU)</b>" in drawn.html and "method <b>ecompass</b>" in drawn.html
    np.testing.assert_allclose(drawn.data.declination, 10.0)
    assert ("heading", "magnetic north; true north with declination +10.00 deg", "flag") in findings(drawn.html)
    np.testing.assert_allclose(np.linalg.norm(drawn.data.mag_raw, axis=1), np.linalg.norm(raw, axis=1), rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(drawn.data.mag_calibrated, axis=1),
                               np.linalg.norm(raw - offset, axis=1), rtol=1e-12)
    field = page_figures(drawn.html)["field"]["data"]
    calibrated = decoded(next(tr for tr in field if tr["name"] == "|B| calibrated")["y"])
    np.testing.assert_allclose(calibrated, np.linalg.norm(raw - offset, axis=1), rtol=1e-6)  # every row drawn


def test_the_page_names_the_true_north_the_orientation_used():
    """A ULog's GPS fix gives one place and date: ``orient`` adds ``true_heading`` from it, and the page's
    heading finding names that declination (the difference of its two heading columns), as the command line's."""
    rec = sf.read_log(EXCERPT.parent / "layouts" / "px4_new.ulg")
    table = rec.orient()
    declination = np.nanmedian((table["true_heading"] - table["compass"] + 180.0) % 360.0 - 180.0)
    heading = [f for f in findings(page(rec).html) if f[0] == "heading"]
    assert heading == [("heading", f"magnetic north; true north with declination {declination:+.2f} deg",
                        "metadata")]
