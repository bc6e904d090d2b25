"""IGRF-14 (ppigrf): IAGA's own igrf14syn test values, the model named for a date, never extrapolated.

Runs without WMM's package (wmm-calculator needs Python 3.11; IGRF covers the older recordings on 3.10 too).
"""

import datetime as dt
import warnings

import numpy as np
import pytest

from sensorframes import geomag

pytest.importorskip("ppigrf", reason="IGRF-14 needs ppigrf (pip install -e '.[test]')")


# IGRF-14 test values generated with IAGA's own igrf14syn program (published by the SatelliteToolbox
# project, MIT, test/IGRF14_test_geodetic.txt): decimal year, height above the WGS-84 ellipsoid (km),
# geodetic colatitude (deg), east longitude (deg), north X, east Y, down Z (nT).
IGRF14_TEST_VALUES = [
    (1900.0, 232.32, 68.00, 165.11, 27505.75351, 3089.91355, 16985.87684),
    (1971.9, 372.19, 4.23, 244.39, -1032.48029, 117.36753, 48759.11091),
    (1991.7, 1517.37, 34.52, 186.99, 10117.52040, 1868.69273, 25416.40305),
    (2012.2, 77.18, 4.81, 190.69, 750.03774, 394.68103, 55395.16588),
    (2014.2, 864.95, 8.28, 235.41, 1182.76234, 447.65779, 40091.79119),
    (2017.2, 1029.13, 66.26, 261.15, 16402.51962, 1108.31298, 21223.24303),
    (2019.6, 861.84, 41.70, 23.47, 14724.38753, 1061.14256, 30350.70774),
    (2022.1, 829.10, 46.47, 114.85, 17590.40262, -1731.07191, 33147.28408),
    (2027.9, 139.86, 45.06, 138.29, 23759.41728, -4335.97718, 42511.80742),
]


@pytest.mark.parametrize("year, h, colat, lon, x, y, z", IGRF14_TEST_VALUES)
def test_igrf14_matches_iaga_igrf14syn(year, h, colat, lon, x, y, z):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", geomag.BlackoutZoneWarning)
        got = geomag.igrf_field(90.0 - colat, lon, h, year)
    # the published values carry 5 decimals; the geodetic conversions differ by a few 0.01 nT
    np.testing.assert_allclose([got.north, got.east, got.down], [x, y, z], atol=0.5)
    if np.hypot(x, y) >= geomag.BLACKOUT_H_NT:
        np.testing.assert_allclose(got.declination, np.degrees(np.arctan2(y, x)), atol=1e-3)
    else:  # near a magnetic pole the declination is refused as NaN, as for WMM
        assert np.isnan(got.declination)


def test_the_model_covers_the_date_and_is_named_never_extrapolated():
    assert geomag.model_for(dt.date(2016, 7, 1)) == "IGRF-14"
    field, name = geomag.field_at(47.37, 8.54, 0.0, dt.date(2016, 7, 1))
    assert name == "IGRF-14" and 60 < float(field.inclination) < 66  # Zurich: about 63 deg
    for date in (1899.9, 2030.0):
        with pytest.raises(ValueError, match="not extrapolated|outside every model"):
            geomag.field_at(0.0, 0.0, 0.0, date)
    with pytest.raises(ValueError, match="not extrapolated"):
        geomag.igrf_field(0.0, 0.0, 0.0, 1899.5)
