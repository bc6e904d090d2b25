"""The report page in a real browser: headless Chromium from the system's packages, driven by Selenium.

The pages are the command line's own (``sensorframes report`` on the bundled sample without a flag, on
a PX4 ULog and on a log that needs its flags: tests/reportpages.py). Each must load without an error,
draw its figures (SVG for the time plots, WebGL for the 3D ones), fetch nothing, name the log and what
was inferred about the accelerometer, magnetometer and heading, and its time slider must turn the 3D
device and move the cursor on the time plots. Where Chromium or its driver is not installed these tests skip saying so;
under CI (``CI`` set, where ``.ci/run`` installs them) a missing browser fails instead. The run saves a
screenshot of the bundled sample's report to ``docs/figures/report.png`` (rewritten only when it looks
different).
"""

from __future__ import annotations

import io
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import sensorframes as sf

pytest.importorskip("plotly")

from reportpages import EXCERPT, make_page  # noqa: E402

from sensorframes.report import ReportData, page, write  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SCREENSHOT = REPO / "docs" / "figures" / "report.png"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver") or ("/usr/bin/chromedriver" if Path("/usr/bin/chromedriver").exists() else None)
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-unsafe-swiftshader", "--hide-scrollbars")
CATCH_ERRORS = """
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push(String(e.message || e)); });
window.addEventListener('unhandledrejection', function (e) { window.__errors.push(String(e.reason)); });
"""


def _missing() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[test]')"
    if CHROMIUM is None or DRIVER is None:
        return "headless Chromium is not installed here (apt-get install chromium chromium-driver; CI installs it)"
    return None


@pytest.fixture(scope="module")
def browser():
    reason = _missing()
    if reason:
        if os.environ.get("CI"):
            pytest.fail(f"{reason}: .ci/run should have installed it")
        pytest.skip(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_AVOID_STATS", "true")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="sensorframes-chromium-")
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": CATCH_ERRORS})
    driver.set_window_size(1400, 1500)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


DRAW_BOUND_S = 120
"""How long a page may take to draw: pages of five time plots took 23-35 s on a loaded 2-core machine."""


def open_page(driver, path: Path) -> list[dict]:
    """Load ``path`` and wait for the page's script to finish drawing; the browser's log entries so far."""
    driver.get(path.as_uri())
    deadline = time.monotonic() + DRAW_BOUND_S
    while driver.execute_script("return document.body && document.body.getAttribute('data-ready')") != "true":
        errors = driver.execute_script("return window.__errors || []")
        assert not errors, errors
        assert time.monotonic() < deadline, f"the page did not finish drawing within {DRAW_BOUND_S} s"
        time.sleep(0.1)
    return driver.get_log("browser")


KINDS = ("sample", "px4_new", "flags")
SAMPLE = Path(sf.__file__).parent / "data" / "xio_sample.csv"


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """The command line's page of each kind of log (made once)."""
    folder = tmp_path_factory.mktemp("report")
    made = {}
    for kind in KINDS:
        path, name, code = make_page(kind, folder)
        assert code == 0, kind
        made[kind] = path, name
    return made


@pytest.fixture(scope="module", params=KINDS)
def cli_page(request, browser, pages):
    """(kind, path, log name, the browser's log entries) of one command-line page, loaded."""
    path, name = pages[request.param]
    return request.param, path, name, open_page(browser, path)


DRAWN = """
return Array.from(document.querySelectorAll('.js-plotly-plot')).map(function (gd) {
  var lines = Array.from(gd.querySelectorAll('.scatterlayer .trace path.js-line'))
      .filter(function (p) { var d = p.getAttribute('d'); return d && d.length > 20; }).length;
  var canvas = Array.from(gd.querySelectorAll('.gl-container canvas'))
      .filter(function (c) { return c.width > 0 && c.height > 0; }).length;
  return {id: gd.id, lines: lines, canvas: canvas};
});
"""


def element_colours(driver, element_id: str) -> int:
    """Distinct colours in a screenshot of one element (a blank WebGL canvas has one or two)."""
    from PIL import Image

    png = driver.find_element("id", element_id).screenshot_as_png
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    return len(np.unique(img.reshape(-1, 3) // 8, axis=0))


def test_the_page_loads_without_an_error(browser, cli_page):
    _, _, _, log = cli_page
    severe = [e["message"] for e in log if e["level"] == "SEVERE"]
    assert severe == []
    assert browser.execute_script("return window.__errors") == []
    resources = browser.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert resources == []  # nothing fetched: no script, style, font or image from anywhere


def test_at_least_five_figures_are_drawn(browser, cli_page):
    drawn = browser.execute_script(DRAWN)
    by_id = {d["id"]: d for d in drawn}
    assert by_id["heading"]["lines"] >= 2 and by_id["attitude"]["lines"] >= 2 and by_id["field"]["lines"] >= 2
    for gl in ("replay", "sphere"):
        assert by_id[gl]["canvas"] >= 1, gl
        assert element_colours(browser, gl) > 20, gl  # the WebGL scene rendered something
    assert sum(1 for d in drawn if d["lines"] or d["canvas"]) >= 5


INFERRED = {  # what each log's page must say: value (its start), source; confidence where the data told it
    "sample": {"accelerometer sign": ("acceleration", "layout"), "magnetometer units": ("uT", "layout"),
               "heading": ("magnetic north", "rule")},
    "px4_new": {"accelerometer sign": ("acceleration", "layout"), "magnetometer units": ("G", "layout"),
                "heading": ("magnetic north; true north with declination +3.34 deg", "metadata")},
    "flags": {"accelerometer sign": ("acceleration", "flag"), "magnetometer units": ("uT", "data"),
              "heading": ("magnetic north; true north with declination +0.29 deg", "flag")},
}


def test_the_page_names_the_log_and_what_was_inferred(browser, cli_page):
    kind, _, name, _ = cli_page
    text = browser.find_element("tag name", "body").text
    assert f"sensorframes report: {name}" in text
    rows = {}
    for tr in browser.find_elements("css selector", "table.findings tbody tr"):
        cells = [" ".join(td.text.split()) for td in tr.find_elements("tag name", "td")]
        rows[cells[0]] = cells[1:4]  # value, source, confidence as the reader sees them
    for item, (value, source) in INFERRED[kind].items():
        assert rows[item][0].startswith(value) and rows[item][1] == source, (item, rows[item])
    if kind == "flags":  # told from the data: a confidence is shown
        assert float(rows["magnetometer units"][2]) >= 0.8


def replay_state(driver) -> dict:
    return driver.execute_script("""
var gd = document.getElementById('replay');
return {x: Array.from(gd.data[0].x), y: Array.from(gd.data[0].y), z: Array.from(gd.data[0].z),
        tip: [gd.data[1].x[1], gd.data[1].y[1], gd.data[1].z[1]],
        cursors: Array.from(document.querySelectorAll('[data-timeplot]')).map(function (d) {
          return d.layout.shapes[0].x0; }),
        drawn: Array.from(document.querySelectorAll('[data-timeplot] .shapelayer path')).map(function (p) {
          return p.getAttribute('d'); }),
        readout: document.getElementById('time-readout').textContent,
        slider: Number(document.getElementById('time-slider').value)};
""")


def test_the_slider_turns_the_device_and_moves_the_cursors(browser, cli_page):
    from selenium.webdriver.common.keys import Keys

    kind, path, _, _ = cli_page
    before = replay_state(browser)
    assert before["slider"] == 0 and before["cursors"] == [0, 0, 0]
    slider = browser.find_element("id", "time-slider")
    slider.send_keys(Keys.END)  # a real key press: the browser fires the input event
    for _ in range(4):  # then back by 4 tenths of the range (on the sample, about 18 s, where it is tilted)
        slider.send_keys(Keys.PAGE_DOWN)
    after = replay_state(browser)
    assert 0 < after["slider"] < int(browser.find_element("id", "time-slider").get_attribute("max"))
    shown = re.search(r"t = ([\d.]+) s \(row (\d+)\)", after["readout"])
    assert shown, after["readout"]
    t_shown, row = float(shown.group(1)), int(shown.group(2))
    assert after["cursors"] == [pytest.approx(t_shown, abs=5e-4)] * 3  # every cursor where the readout says
    assert after["drawn"] != before["drawn"]  # the cursor lines were redrawn where the slider is
    if kind in ("sample", "flags"):  # the slider's row and time are the log's own (x-io: time in s)
        log = SAMPLE if kind == "sample" else EXCERPT
        t = np.loadtxt(log, delimiter=",", skiprows=1, usecols=0)
        assert row == after["slider"]  # every row is a step (3000 and 676 rows)
        assert t_shown == pytest.approx(t[row] - t[0], abs=5e-4)
    moved = np.abs(np.array([after["x"], after["y"], after["z"]]) - np.array([before["x"], before["y"], before["z"]]))
    assert moved.max() > (0.2 if kind == "sample" else 0.02)  # the box turned (the sample the most, at 18 s)
    if kind == "sample":
        save_screenshot(browser)
    assert path.exists()


def save_screenshot(driver) -> None:
    """The top of the report (heading, findings, replay, heading and tilt) as docs/figures/report.png."""
    from PIL import Image

    driver.execute_script("document.activeElement.blur(); window.scrollTo(0, 0)")
    time.sleep(0.5)
    shot = Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB")
    if SCREENSHOT.exists():
        old = np.asarray(Image.open(SCREENSHOT).convert("RGB"), dtype=float)
        new = np.asarray(shot, dtype=float)
        if old.shape == new.shape and (np.abs(old - new).max(axis=-1) > 40).mean() < 1e-4:
            return  # the same picture (under 0.01% of the pixels differ): leave the committed file alone
    SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    shot.save(SCREENSHOT, optimize=True)


def test_a_known_orientation_is_drawn_where_it_points(browser, tmp_path):
    """NED, yaw 0 for the first half of the log and 90 for the second: the device's x axis points north,
    (0, 1, 0) in the scene's (east, north, up), then east, (1, 0, 0), the long box turned with it."""
    from selenium.webdriver.common.keys import Keys

    n = 100
    yaw = np.where(np.arange(n) < n // 2, 0.0, 90.0)
    q = sf.NED.quaternion(0.0, 0.0, yaw)
    a = sf.NED.angles_from_quaternion(q)
    data = ReportData(log="turned east", layout="columns", frame="ned", method="ecompass", time=np.arange(n) * 0.1,
                      roll=a.roll, pitch=a.pitch, yaw=a.yaw, compass=a.compass, tilt=a.tilt,
                      inclination=np.full(n, 65.0), quaternion=q, valid=np.ones(n, bool))
    log = open_page(browser, write(data, tmp_path / "east.html"))
    assert [e for e in log if e["level"] == "SEVERE"] == []
    first = replay_state(browser)
    np.testing.assert_allclose(first["tip"], [0, 1, 0], atol=1e-3)  # yaw 0: x north
    corners = np.array([first["x"], first["y"], first["z"]]).T
    assert np.ptp(corners[:, 1]) > 1.5 * np.ptp(corners[:, 0]) > 0  # long to the north
    browser.find_element("id", "time-slider").send_keys(Keys.END)
    last = replay_state(browser)
    np.testing.assert_allclose(last["tip"], [1, 0, 0], atol=1e-3)  # yaw 90: x east
    corners = np.array([last["x"], last["y"], last["z"]]).T
    assert np.ptp(corners[:, 0]) > 1.5 * np.ptp(corners[:, 1]) > 0  # long to the east
    assert np.ptp(corners[:, 2]) < 0.2  # still flat
    assert last["cursors"] == [pytest.approx(9.9)] * 3  # heading, attitude and the dip (no magnetometer rows)


def test_the_notebook_view_draws_the_page_in_its_frame(browser, tmp_path):
    """``Report._repr_html_`` (what Jupyter shows) in a host page: the page inside the iframe runs its
    scripts (plotly embedded) to the end, draws its figures and logs no error."""
    report = page(sf.read_log(EXCERPT))
    host = tmp_path / "notebook.html"
    host.write_text(f"<!DOCTYPE html><html><body><h1>a notebook cell</h1>{report._repr_html_()}</body></html>",
                    encoding="utf-8")
    browser.get(host.as_uri())
    browser.switch_to.frame(browser.find_element("tag name", "iframe"))
    try:
        deadline = time.monotonic() + 30
        while browser.execute_script("return document.body && document.body.getAttribute('data-ready')") != "true":
            assert time.monotonic() < deadline, "the page in the frame did not finish drawing within 30 s"
            time.sleep(0.1)
        drawn = browser.execute_script(DRAWN)
        assert sum(1 for d in drawn if d["lines"] or d["canvas"]) >= 5
        assert "sensorframes report:" in browser.find_element("tag name", "h1").text
        assert browser.execute_script("return window.__errors || []") == []
    finally:
        browser.switch_to.default_content()
    assert [e["message"] for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []
