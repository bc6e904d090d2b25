"""The report page without a browser: self-contained, decimated under its size bound, its data as drawn."""

from __future__ import annotations

import dataclasses
import html.parser
import json
import re

import numpy as np
import pytest

import sensorframes as sf

pytest.importorskip("plotly")

from sample_report import sample_report_data  # noqa: E402

from sensorframes.report import Finding, ReportData, angles, figures, render, write  # noqa: E402

MAX_BYTES = 20_000_000


@pytest.fixture(scope="module")
def sample():
    return sample_report_data()


@pytest.fixture(scope="module")
def sample_page(sample):
    return render(sample)


class Resources(html.parser.HTMLParser):
    """Every attribute of the page that can make a browser fetch something, and every script's text."""

    def __init__(self):
        super().__init__()
        self.fetching: list[tuple[str, str, str]] = []
        self.tags: list[str] = []
        self.styles: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._in_style = tag == "style"
        for name, value in attrs:
            if name in ("src", "href", "srcset", "poster", "data", "action", "formaction") and value:
                self.fetching.append((tag, name, value))
            if name == "style" and value:
                self.styles.append(value)

    def handle_data(self, data):
        if self._in_style:
            self.styles.append(data)

    def handle_endtag(self, tag):
        self._in_style = False


def test_the_page_references_no_external_resource(sample_page):
    parser = Resources()
    parser.feed(sample_page)
    assert parser.fetching == []  # no <script src>, <link href>, <img src>, ... at all: everything is inline
    assert "link" not in parser.tags and "iframe" not in parser.tags and "img" not in parser.tags
    assert parser.tags.count("script") >= 3  # plotly.js, the figures' data, the page's script
    css = "\n".join(parser.styles)
    assert "url(" not in css and "@import" not in css and "@font-face" not in css


def test_a_page_with_a_remote_script_would_be_caught():
    parser = Resources()
    parser.feed('<html><head><script src="https://cdn.plot.ly/plotly.min.js"></script>'
                '<style>@font-face { src: url(https://fonts.example/x.woff) }</style></head></html>')
    assert parser.fetching == [("script", "src", "https://cdn.plot.ly/plotly.min.js")]
    assert "url(" in "".join(parser.styles)


def figure_json(page: str, div: str) -> dict:
    from reportpages import unpacked

    m = re.search(rf'<script type="application/gzip;base64" id="{div}-json">(.*?)</script>', page, re.S)
    assert m, div
    return json.loads(unpacked(m.group(1)))


def decode(value) -> np.ndarray:
    """A plotly array: a plain list or a base64 typed array ``{"dtype", "bdata"}``."""
    import base64

    if isinstance(value, dict):
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype=value["dtype"]).astype(float)
    return np.array([np.nan if v is None else v for v in value], dtype=float)


def test_the_page_names_the_log_and_what_was_inferred(sample, sample_page):
    assert "<title>sensorframes report: xio_sample.csv</title>" in sample_page
    assert "3,000 rows over 30.0689 s" in sample_page
    text = re.sub(r"<[^>]+>", " ", sample_page)
    for item, value in (("accelerometer sign", "acceleration-positive"), ("magnetometer units", "uT"),
                        ("heading", "magnetic north")):
        assert re.search(rf"{item}\s+{value}", text), item
    assert "decimated for the page" not in text  # 3000 rows are drawn whole


def test_time_plots_draw_every_row_of_a_small_log_and_carry_a_cursor(sample, sample_page):
    heading = figure_json(sample_page, "heading")
    tilt = next(t for t in heading["data"] if t["name"] == "tilt")
    np.testing.assert_allclose(decode(tilt["x"]), sample.time)
    np.testing.assert_allclose(decode(tilt["y"]), sample.tilt, atol=1e-4)  # float32 on the page
    for div in ("heading", "attitude", "field"):
        shape = figure_json(sample_page, div)["layout"]["shapes"][0]
        assert shape["type"] == "line" and shape["yref"] == "paper" and shape["x0"] == shape["x1"] == 0.0


def test_heading_lines_never_cross_the_plot():
    """A heading turning through north again and again: no drawn segment spans more than half a turn."""
    n = 5000
    t = np.arange(n) * 0.01
    q = sf.NED.quaternion(0.0, 0.0, (t * 97.0) % 360.0)
    d = synthetic(q, t)
    fig = figures.heading_figure(d, buckets=500)
    compass = fig.data[0]
    y = np.asarray(compass.y, dtype=float)
    assert np.nanmax(np.abs(np.diff(y))) < 180.0
    axis = angles.heading_axis([d.compass])
    assert axis["hi"] - axis["lo"] == 360.0 and np.nanmin(y) >= axis["lo"] and np.nanmax(y) <= axis["hi"]


def test_heading_axis_is_centred_on_the_mean_direction():
    near_north = np.array([355.0, 358.0, 2.0, 6.0])
    axis = angles.heading_axis([near_north])
    assert (axis["lo"], axis["hi"]) == (-180.0, 180.0)
    assert axis["range"][0] < -5.0 and axis["range"][1] > 6.0 and axis["range"][1] - axis["range"][0] >= 40.0
    assert "N 0" in axis["ticktext"] and "350" in axis["ticktext"]
    west = angles.heading_axis([np.array([250.0, 280.0, 300.0])])
    assert (west["lo"], west["hi"]) == (90.0, 450.0)


def synthetic(q: np.ndarray, t: np.ndarray | None = None, frame: str = "ned", **extra) -> ReportData:
    n = q.shape[0]
    a = sf.FRAMES[frame].angles_from_quaternion(q)
    return ReportData(log="synthetic", layout="columns", frame=frame, method="ecompass", time=t,
                      roll=a.roll, pitch=a.pitch, yaw=a.yaw, compass=a.compass, tilt=a.tilt,
                      inclination=np.full(n, 64.0), quaternion=q, valid=np.ones(n, bool), **extra)


def test_replay_frames_hold_the_turned_box_at_each_step():
    yaw = np.r_[np.zeros(10), np.full(10, 90.0)]
    d = synthetic(sf.NED.quaternion(0.0, 0.0, yaw), np.arange(20) * 0.5)
    frames = figures.replay_frames(d, np.arange(20))
    assert frames["t"][15] == 7.5
    # the scene is (east, north, up): yaw 90 in NED points x east, yaw 0 north
    np.testing.assert_allclose(frames["tips"][15][0], [1, 0, 0], atol=1e-4)
    np.testing.assert_allclose(frames["tips"][0][0], [0, 1, 0], atol=1e-4)
    assert frames["readout"]["compass"][15] == 90.0


def test_invalid_rows_are_gaps_and_have_no_pose():
    n = 40
    q = sf.NED.quaternion(0.0, 0.0, np.linspace(0, 30, n))
    valid = np.ones(n, bool)
    valid[10:15] = False
    d = dataclasses.replace(synthetic(q, np.arange(n) * 0.1), valid=valid)
    frames = figures.replay_frames(d, np.arange(n))
    assert frames["corners"][12] is None and frames["corners"][9] is not None
    roll = figures.attitude_figure(d, buckets=1000).data[0]
    assert np.isnan(np.asarray(roll.y, float)[10:15]).all()


def test_a_million_rows_fit_in_20_mb_and_say_they_were_decimated(tmp_path):
    n = 1_000_000
    rng = np.random.default_rng(3)
    t = np.arange(n) * 0.01
    q = sf.NED.quaternion(30 * np.sin(t / 17), 15 * np.sin(t / 29), np.cumsum(rng.normal(0, 0.5, n)) % 360)
    mag = rng.normal(0, 0.5, (n, 3)) + [18.0, 1.0, 44.0]
    valid = rng.random(n) > 1e-4
    d = dataclasses.replace(synthetic(q, t, mag_raw=mag, mag_calibrated=mag - [2.0, 1.0, 0.0], field_intensity=48.0,
                                      field_inclination=66.0, disturbed=rng.random(n) > 0.95,
                                      true_heading=np.zeros(n), findings=[Finding("heading", "magnetic north",
                                                                                   "rule")]), valid=valid)
    path = write(d, tmp_path / "big.html")
    size = path.stat().st_size
    assert size < MAX_BYTES, size
    page = path.read_text(encoding="utf-8")
    assert "This log has 1,000,000 rows, more than the page draws whole" in page
    assert "the highest value of every 250 rows" in page
    roll = figure_json(page, "attitude")["data"][0]
    assert len(decode(roll["y"])) <= 3 * 4000 + 3 * 50  # the envelope and a few wrap breaks
    assert [p.name for p in tmp_path.iterdir()] == ["big.html"]  # no temporary left behind


def test_write_leaves_no_partial_file_when_rendering_fails(tmp_path, sample, monkeypatch):
    from sensorframes.report import html as page

    def broken(*_a, **_k):
        raise RuntimeError("no")

    monkeypatch.setattr(page.figures, "heading_figure", broken)
    with pytest.raises(RuntimeError):
        write(sample, tmp_path / "r.html")
    assert list(tmp_path.iterdir()) == []


def test_importing_sensorframes_does_not_import_the_report():
    import subprocess
    import sys

    code = "import sys, sensorframes; print(any(m.startswith(('sensorframes.report', 'plotly')) for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
