"""``readers.fixes``: which of a log's own GPS fixes say where it was recorded.

Expected values: positions written by hand (finite, the (0, 0) placeholder, impossible ones).
"""

from __future__ import annotations

import numpy as np

from sensorframes.readers.fixes import usable_fixes


def test_placeholder_non_finite_and_impossible_fixes_are_left_out():
    lat = np.array([51.45, 0.0, np.nan, 95.0, -33.9, 10.0])
    lon = np.array([-2.59, 0.0, 1.0, 8.0, 18.4, 500.0])
    ok, notes = usable_fixes(lat, lon, "Location.csv")
    assert ok.tolist() == [True, False, False, False, True, False]
    assert notes == ("Location.csv: 2 fix(es) with an impossible position (the first: latitude 95, longitude 8; "
                     "latitude must be in [-90, 90], longitude in [-180, 180]): not used",)


def test_possible_fixes_need_no_note():
    ok, notes = usable_fixes([0.0, -90.0, 90.0], [1.0, -180.0, 180.0], "gps")
    assert ok.all() and notes == ()  # (0, 1) is a place; only (0, 0) is the placeholder
