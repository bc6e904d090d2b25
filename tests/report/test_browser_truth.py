"""The report page says only what is true, checked in headless Chromium (the fixtures of test_browser.py).

- A 6-axis log (Sensor Logger on an iPhone: no magnetometer) names no magnetic north, has no compass
  ticks, and draws no empty figure: every figure on it has a line or a 3D scene.
- VQF's disturbance strip is not drawn where VQF never accepted a reference field (the bundled sample:
  every row flagged); the page says why instead.
- A log under 20,000 rows is drawn whole, with no decimation notice; a longer one says so in one sentence.

Expected values: the page's own figures as the browser holds them (``gd.data``), and the rows written.
"""

from __future__ import annotations

import numpy as np
import pytest

import sensorframes as sf

pytest.importorskip("plotly")
pytest.importorskip("vqf")

import test_browser as chromium  # noqa: E402
from reportpages import LAYOUTS, make_page  # noqa: E402

from sensorframes.report import ReportData, write  # noqa: E402

browser = chromium.browser  # the module's headless Chromium (a fixture)
DRAWN = chromium.DRAWN


open_page = chromium.open_page

FIGURES = """
return Array.from(document.querySelectorAll('.js-plotly-plot')).map(function (gd) {
  return {id: gd.id, traces: gd.data.map(function (t) { return t.name || ''; }),
          ticks: Array.from(gd.querySelectorAll('.ytick text')).map(function (t) { return t.textContent; })};
});
"""


def _no_severe(log):
    assert [e["message"] for e in log if e["level"] == "SEVERE"] == []


def test_a_six_axis_page_names_no_magnetic_north_and_draws_no_empty_figure(browser, tmp_path):
    from sensorframes import cli

    out = tmp_path / "ios.html"
    assert cli.main(["report", str(LAYOUTS / "sensor_logger_ios"), "-o", str(out), "-q"]) == 0
    html = out.read_text(encoding="utf-8")
    assert "magnetic north" not in html.lower()
    _no_severe(open_page(browser, out))
    text = browser.find_element("tag name", "body").text
    assert "magnetic north" not in text.lower() and "relative to the first sample" in text
    assert "no field to draw" in text
    drawn = browser.execute_script(DRAWN)
    assert all(d["lines"] or d["canvas"] for d in drawn), drawn  # no figure without a line or a scene
    figures = {f["id"]: f for f in browser.execute_script(FIGURES)}
    assert "field" not in figures and "sphere" not in figures
    heading = figures["heading"]
    assert "heading relative to the first sample" in heading["traces"]
    assert not any(t.split(" ")[0] in ("N", "E", "S", "W") for t in heading["ticks"]), heading["ticks"]


def test_the_disturbance_strip_is_not_drawn_where_vqf_never_accepted_a_field(browser, tmp_path):
    out, _, code = make_page("sample", tmp_path)  # the bundled sample: VQF flags every row
    assert code == 0
    _no_severe(open_page(browser, out))
    figures = {f["id"]: f for f in browser.execute_script(FIGURES)}
    assert "VQF disturbance" not in figures["field"]["traces"] and "|B| raw" in figures["field"]["traces"]
    text = browser.find_element("tag name", "body").text
    assert "never accepted a reference field in this log" in text


def _synthetic(n: int) -> ReportData:
    t = np.arange(n) * 0.01
    q = sf.NED.quaternion(20 * np.sin(t / 7), 10 * np.sin(t / 11), (40 * t) % 360)
    a = sf.NED.angles_from_quaternion(q)
    return ReportData(log=f"{n} rows", layout="columns", frame="ned", method="ecompass", time=t, roll=a.roll,
                      pitch=a.pitch, yaw=a.yaw, compass=a.compass, tilt=a.tilt, inclination=np.full(n, 65.0),
                      quaternion=q, valid=np.ones(n, bool))


POINTS = """
var gd = document.getElementById('attitude');
return gd._fullData.map(function (t) { return t._length; });
"""


@pytest.mark.parametrize("n, notice", [(7_800, False), (19_999, False), (30_000, True)])
def test_decimation_only_above_20000_rows_said_in_one_sentence(browser, tmp_path, n, notice):
    out = write(_synthetic(n), tmp_path / f"{n}.html")
    _no_severe(open_page(browser, out))
    notes = browser.find_elements("css selector", "p.decimated")
    assert len(notes) == int(notice)
    points = browser.execute_script(POINTS)
    if not notice:
        assert min(points) >= n  # roll and pitch drawn whole (wrap breaks add points, none is left out)
    else:
        sentence = notes[0].text
        assert sentence.startswith(f"This log has {n:,} rows, more than the page draws whole:")
        assert sentence.count(". ") == 0 and sentence.endswith(".")  # one sentence
        assert "runs of" not in sentence and max(points) < n


def test_the_comparison_with_the_devices_estimate_is_drawn(browser, tmp_path):
    out, _, code = make_page("px4_old", tmp_path)  # PX4's vehicle_attitude in the log
    assert code == 0
    _no_severe(open_page(browser, out))
    by_id = {d["id"]: d for d in browser.execute_script(DRAWN)}
    assert by_id["versus"]["lines"] >= 2  # the tilt error and the heading error after the offset
    figures = {f["id"]: f for f in browser.execute_script(FIGURES)}
    assert figures["versus"]["traces"] == ["tilt error", "heading error after the offset"]
    assert "the device's heading (vehicle_attitude)" in figures["heading"]["traces"]
    assert "the device's tilt (vehicle_attitude)" in figures["heading"]["traces"]
    assert by_id["heading"]["lines"] >= 4
    text = browser.find_element("tag name", "body").text
    assert "Ours against the device's estimate" in text and "tilt error" in text


def test_a_small_logs_page_is_at_most_3_mb_and_draws_offline(browser, tmp_path):
    """plotly.js and the figures' data ship compressed inside the page and are inflated by the browser."""
    out, _, code = make_page("px4_new", tmp_path)  # 400 rows
    assert code == 0
    assert out.stat().st_size <= 3_000_000, out.stat().st_size
    _no_severe(open_page(browser, out))
    assert browser.execute_script("return window.__errors") == []
    assert browser.execute_script("return performance.getEntriesByType('resource').length") == 0  # nothing fetched
    drawn = browser.execute_script(DRAWN)
    assert sum(1 for d in drawn if d["lines"] or d["canvas"]) >= 5
