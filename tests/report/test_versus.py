"""The device's own estimate on the report page: its findings are ``sensorframes compare``'s figures, and
its lines are the errors and the device's angles, row for row.

Expected values: ``compare --json`` on the same log (the figures), and SciPy's ``Rotation`` on the log's
own vehicle_attitude quaternions read back with pyulog (the device's tilt on the page).
"""

from __future__ import annotations

import html
import json
import re

import numpy as np
import pytest
from logtools import run_cli
from reportpages import LAYOUTS, decoded, page_figures

import sensorframes as sf

pytest.importorskip("plotly")
pytest.importorskip("vqf")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
ULOG = LAYOUTS / "px4_old.ulg"


def _findings(page: str) -> dict[str, str]:
    rows = re.findall(r'<tr><td>([^<]*)</td><td class="value">([^<]*)</td>', page)
    return {html.unescape(k): html.unescape(v) for k, v in rows}


def test_the_pages_findings_are_compares_figures(tmp_path, capsys):
    code, out, err = run_cli(["compare", ULOG, "--json"], capsys)
    assert code == 0, err
    found = json.loads(out)
    assert run_cli(["report", ULOG, "-o", tmp_path / "r.html", "-q"], capsys)[0] == 0
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    said = _findings(page)
    assert said["tilt error"].startswith(f"RMSE {found['tilt_rmse_deg']:.2f} deg, median "
                                         f"{found['tilt_median_deg']:.2f} deg, p95 {found['tilt_p95_deg']:.2f} deg")
    assert said["heading error"] == (f"RMSE {found['heading_rmse_after_offset_deg']:.2f} deg after the offset of "
                                     f"{found['heading_offset_deg']:.2f} deg ({found['heading_rmse_deg']:.2f} deg raw)")
    assert said["device estimate"].startswith("vehicle_attitude (wxyz, sensor->earth, earth NED)")
    python = sf.report.page(sf.read_log(ULOG))
    assert _findings(python.html)["tilt error"] == said["tilt error"]  # the same from Python


def test_the_devices_tilt_is_drawn_as_the_log_says():
    from pyulog import ULog

    report = sf.report.page(sf.read_log(ULOG))
    ulog = ULog(str(ULOG), ["vehicle_attitude"])
    q = np.stack([ulog.data_list[0].data[f"q[{k}]"] for k in range(4)], -1).astype(float)
    # the tilt of body FRD -> NED: the angle between the body's z and the earth's down
    tilt = np.degrees(np.arccos(np.clip(Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply([0.0, 0, 1])[:, 2], -1, 1)))
    np.testing.assert_allclose(report.data.device_tilt, tilt, atol=1e-3)  # every row (400: drawn whole)
    drawn = page_figures(report.html)
    device = next(t for t in drawn["heading"]["data"] if t["name"] == "the device's tilt (vehicle_attitude)")
    np.testing.assert_allclose(decoded(device["y"]).astype(float), tilt, atol=1e-3)
    errors = next(t for t in drawn["versus"]["data"] if t["name"] == "tilt error")
    np.testing.assert_allclose(decoded(errors["y"]).astype(float), report.data.comparison.tilt_deg, atol=1e-4)
