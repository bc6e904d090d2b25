"""``listen --view`` (issue 31): the live page in headless Chromium while a Sensor Logger export is pushed,
and where the 3D device's axes land on the screen.

Expected values: the page's own text readouts (they must change as data flows and end on the last row
``listen`` wrote), and the device's axes worked out by hand (NED at rest: x north, y east, z down; the page looks
north and 30 deg down, x to the right, y down).
"""

from __future__ import annotations

import csv
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import livesender
import numpy as np
import pytest

from sensorframes.report.live_view import screen_axes

pytest.importorskip("vqf")
pytest.importorskip("pyarrow")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver") or ("/usr/bin/chromedriver" if Path("/usr/bin/chromedriver").exists() else None)
LIMIT_S = 60


S, C = np.sin(np.radians(30)), np.cos(np.radians(30))  # the page looks north, 30 deg down
NORTH, EAST, UP = (0, -S, -C), (1, 0, 0), (0, -C, S)  # on the page: x right, y down, z toward the viewer


def neg(v):
    return tuple(-x for x in v)


@pytest.mark.parametrize("frame, q, expected", [
    ("NED", (1, 0, 0, 0), [NORTH, EAST, neg(UP)]),  # at rest: x north, y east, z down
    ("ENU", (1, 0, 0, 0), [EAST, NORTH, UP]),
    # NED turned 90 deg about down (heading east): x east, y south
    ("NED", (np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)), [EAST, neg(NORTH), neg(UP)]),
])
def test_the_device_axes_on_the_page(frame, q, expected):
    m = np.array(screen_axes(np.array(q, dtype=float), frame)).reshape(3, 3)
    assert np.allclose(m, np.array(expected, dtype=float).T, atol=1e-5)  # expected: device x, y, z on the page


@pytest.fixture(scope="module")
def browser():
    try:
        import selenium  # noqa: F401
    except ImportError:
        pytest.skip("selenium is not installed (pip install -e '.[test]')")
    if CHROMIUM is None or DRIVER is None:
        if os.environ.get("CI"):
            pytest.fail("headless Chromium is not installed: .ci/run should have installed it")
        pytest.skip("headless Chromium is not installed here (apt-get install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_AVOID_STATS", "true")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"):
        options.add_argument(flag)
    profile = tempfile.mkdtemp(prefix="sensorframes-chromium-")
    options.add_argument(f"--user-data-dir={profile}")
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.set_page_load_timeout(LIMIT_S)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def readout(driver, name: str) -> str:
    return driver.find_element("id", name).text


def wait_until(check, what: str) -> None:
    deadline = time.monotonic() + LIMIT_S
    while time.monotonic() < deadline:
        if check():
            return
        time.sleep(0.05)
    pytest.fail(f"never: {what}")


def test_the_live_page_follows_the_stream(browser, tmp_path):
    out = tmp_path / "live.csv"
    proc = subprocess.Popen([sys.executable, "-m", "sensorframes.cli", "listen", "sensor-logger://127.0.0.1:0",
                             "--view", "127.0.0.1:0", "-o", str(out), "--duration", str(LIMIT_S)],
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        push = int(re.search(r"127\.0\.0\.1:(\d+)", proc.stderr.readline()).group(1))
        page = re.search(r"http://127\.0\.0\.1:(\d+)/", proc.stderr.readline())
        assert page, "no live page line"
        url = page.group(0)
        html = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "http" not in re.sub(r"<title>.*?</title>|<h1>.*?</h1>", "", html)  # nothing from the network
        browser.get(url)
        assert readout(browser, "heading") == "-"
        msgs = livesender.messages()
        livesender.replay("127.0.0.1", push, msgs[:20])
        wait_until(lambda: readout(browser, "heading") != "-", "the first readout")
        first = (readout(browser, "time"), readout(browser, "tilt"))
        livesender.replay("127.0.0.1", push, msgs[20:])
        wait_until(lambda: (readout(browser, "time"), readout(browser, "tilt")) != first, "the readout changing")
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=LIMIT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    last = next(r for r in reversed(rows) if r["valid"] == "true")
    wait_until(lambda: readout(browser, "tilt") == f"{float(last['tilt']):.1f}", "the last row's tilt")
    assert readout(browser, "heading") == f"{float(last['compass']):.1f}"
