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
    np.testing.assert_allclose(sf.NED.angles(scope["R"]).compass, 1.4975877, atol=1e-6)
    np.testing.assert_allclose(scope["inclination"], 69.575174, atol=1e-5)
    assert np.allclose(sf.NED.angles(scope["sweep"], continuous=True).pitch, np.arange(0, 720.5, 0.5))
    alt = sf.NED.alternate((10, 20, 30))
    assert np.allclose([alt.roll, alt.pitch, alt.yaw], [-170, 160, 210])
