"""The README's Python tour runs as written and its commented results are what the library gives."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_python_tour_runs_and_states_true_results():
    block = re.search(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S).group(1)
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)  # the project's own README, not user input
    sf = scope["sf"]
    # flat x-io unit (NWU): the field leans 0.4 uT west of the x axis, so x points that far east of
    # magnetic north; the field dips below the horizon by atan(41.1 / |horizontal|)
    heading = np.degrees(np.arctan2(0.4, 15.3))
    dip = np.degrees(np.arctan2(41.1, np.hypot(15.3, 0.4)))
    np.testing.assert_allclose(sf.NED.angles(scope["R"]).compass, heading, atol=1e-9)
    np.testing.assert_allclose(scope["inclination"], dip, atol=1e-9)
    assert "compass 1.50 deg, inclination 69.6 deg" in block and round(heading, 2) == 1.50 and round(dip, 1) == 69.6
    assert np.allclose(sf.NED.angles(scope["sweep"], continuous=True).pitch, np.arange(0, 720.5, 0.5))
    alt = sf.NED.alternate((10, 20, 30))
    assert np.allclose([alt.roll, alt.pitch, alt.yaw], [-170, 160, 210])
