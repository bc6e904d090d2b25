"""Tests of ``sensorframes.cli.summary``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import numpy as np

import sensorframes as sf
from sensorframes.cli.summary import Summary


def test_summary_merges_like_one_run():
    rng = np.random.default_rng(3)
    compass = rng.uniform(0, 360, 100)
    incl = rng.uniform(60, 70, 100)
    valid = rng.uniform(size=100) > 0.1
    whole = Summary()
    whole.update({"compass": compass, "inclination": incl, "valid": valid})
    parts = Summary()
    for s in (slice(0, 37), slice(37, 100)):
        p = Summary()
        p.update({"compass": compass[s], "inclination": incl[s], "valid": valid[s]})
        parts.merge(p)
    assert (parts.rows, parts.invalid, parts.incl_min, parts.incl_max) == (100, int((~valid).sum()),
                                                                           incl[valid].min(), incl[valid].max())
    np.testing.assert_allclose(parts.incl_sum, incl[valid].sum())
    np.testing.assert_allclose(parts.heading_sin, whole.heading_sin)
    assert sf.NED.name == "ned"


def test_integer_time_stamps_are_reported_exactly():
    s = Summary()
    t = np.array([1_700_000_000_000_000_001, 1_700_000_000_010_000_001], dtype=np.int64)
    s.update({"t": t, "compass": np.zeros(2), "valid": np.ones(2, bool)}, "t")
    assert "time:            1700000000000000001 .. 1700000000010000001" in s.lines()
