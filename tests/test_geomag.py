"""WMM2025 declination: NOAA's published test values, an independent implementation, refusals.

IGRF-14, which does not need WMM's package, is tested in ``test_geomag_igrf.py``."""

import datetime as dt
import warnings

import numpy as np
import pytest

geomag = pytest.importorskip("sensorframes.geomag")
pytest.importorskip("wmm", reason="WMM2025 needs NOAA's wmm-calculator (Python 3.11+; pip install -e '.[test]'); "
                    "the IGRF tests are in test_geomag_igrf.py")

# NOAA/NCEI WMM2025_TEST_VALUES.txt (published with the WMM2025 release): decimal year, height above the
# WGS-84 ellipsoid (km), geodetic latitude, longitude (deg E; 240 E written as -120), declination (deg,
# published to 0.01 deg).
NOAA_TEST_VALUES = [
    (2025.0, 0, 80, 0, 1.28),
    (2025.0, 0, 0, 120, -0.16),
    (2025.0, 0, -80, 240, 68.78),
    (2025.0, 100, 80, 0, 0.85),
    (2025.0, 100, 0, 120, -0.15),
    (2025.0, 100, -80, 240, 68.21),
    (2027.5, 0, 80, 0, 2.59),
    (2027.5, 0, 0, 120, -0.24),
    (2027.5, 0, -80, 240, 68.49),
    (2027.5, 100, 80, 0, 2.16),
    (2027.5, 100, 0, 120, -0.23),
    (2027.5, 100, -80, 240, 67.93),
]


def test_noaa_published_test_values():
    year, alt, lat, lon, expected = np.array(NOAA_TEST_VALUES).T
    got = geomag.declination(lat, lon, alt, year)
    # half a unit of the published last digit, plus float slack
    np.testing.assert_allclose(got, expected, atol=0.005 + 1e-9)


PLACES = [  # (lat, lon, alt_km, decimal year): mid latitudes, both hemispheres, high altitude, dateline
    (48.1, 11.6, 0.5, 2025.3),
    (-33.9, 151.2, 0.0, 2026.7),
    (40.0, -105.3, 1.6, 2027.9),
    (64.1, -21.9, 0.0, 2029.2),
    (-54.8, -68.3, 10.0, 2025.01),
    (0.0, 179.9, 300.0, 2028.5),
    (35.7, 139.7, 0.0, 2029.99),
]


def test_matches_pygeomag_independent_implementation():
    pygeomag = pytest.importorskip("pygeomag")
    model = pygeomag.GeoMag(coefficients_file="wmm/WMM_2025.COF")
    lat, lon, alt, year = np.array(PLACES).T
    got = geomag.field(lat, lon, alt, year)
    for i, (la, lo, al, yr) in enumerate(PLACES):
        ref = model.calculate(glat=la, glon=lo, alt=al, time=yr)
        assert abs(got.declination[i] - ref.d) < 1e-6
        assert abs(got.inclination[i] - ref.i) < 1e-6
        assert abs(got.total[i] - ref.f) < 1e-4
        assert abs(got.horizontal[i] - ref.h) < 1e-4


def test_field_identities():
    lat, lon, alt, year = np.array(PLACES).T
    f = geomag.field(lat, lon, alt, year)
    np.testing.assert_allclose(np.hypot(f.north, f.east), f.horizontal, rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(f.north**2 + f.east**2 + f.down**2), f.total, rtol=1e-12)
    np.testing.assert_allclose(np.tan(np.radians(f.declination)), f.east / f.north, rtol=1e-9)
    assert np.all((f.total > 20_000) & (f.total < 70_000))


def test_date_formats_equivalent():
    # 2026-07-02 12:00 UTC: day 183 of a 365-day year, half elapsed -> 2026 + 182.5/365
    expected = 2026 + 182.5 / 365
    forms = [
        expected,
        dt.datetime(2026, 7, 2, 12, 0),
        dt.datetime(2026, 7, 2, 14, 0, tzinfo=dt.timezone(dt.timedelta(hours=2))),
        np.datetime64("2026-07-02T12:00"),
    ]
    for form in forms:
        assert geomag.decimal_year(form) == pytest.approx(expected, abs=1e-12)
    values = [geomag.declination(47.0, 8.0, 0.4, form) for form in forms]
    np.testing.assert_allclose(values, values[0], atol=1e-10)
    assert geomag.decimal_year(dt.date(2028, 3, 1)) == pytest.approx(2028 + 60 / 366, abs=1e-12)  # leap year
    arr = np.array(["2025-01-01", "2029-12-31T23:59"], dtype="datetime64[m]")
    np.testing.assert_allclose(geomag.decimal_year(arr), [2025.0, 2030 - 1 / (365 * 1440)], atol=1e-12)
    np.testing.assert_allclose(geomag.decimal_year([dt.date(2025, 1, 1), dt.date(2026, 1, 1)]), [2025.0, 2026.0])


def test_vectorised_equals_loop_and_broadcasts():
    rng = np.random.default_rng(3)
    lat = rng.uniform(-60, 60, (4, 3))
    lon = rng.uniform(-400, 400, (4, 3))  # any longitude: wrapped
    alt = np.array([0.0, 5.0, 50.0])  # broadcasts along the last axis
    years = np.array([[2025.5], [2026.5], [2027.5], [2028.5]])  # along the first
    got = geomag.declination(lat, lon, alt, years)
    assert got.shape == (4, 3)
    for i in range(4):
        for j in range(3):
            one = geomag.declination(lat[i, j], lon[i, j] % 360.0, alt[j], years[i, 0])
            assert np.ndim(one) == 0
            assert got[i, j] == pytest.approx(float(one), abs=1e-10)


@pytest.mark.parametrize("year", [2024.99, 2030.0, 2031.5])
def test_refuses_dates_outside_validity(year):
    with pytest.raises(ValueError, match="outside WMM2025's validity"):
        geomag.declination(45.0, 0.0, 0.0, year)
    with pytest.raises(ValueError, match="validity"):
        geomag.declination([45.0, 46.0], 0.0, 0.0, [2026.0, year])


def test_refuses_bad_inputs():
    with pytest.raises(ValueError, match="date is required"):
        geomag.declination(45.0, 0.0)
    with pytest.raises(ValueError, match="latitude"):
        geomag.declination(91.0, 0.0, 0.0, 2026.0)
    with pytest.raises(ValueError, match="non-finite"):
        geomag.declination(np.nan, 0.0, 0.0, 2026.0)
    with pytest.raises(ValueError, match="NaT"):
        geomag.declination(45.0, 0.0, 0.0, np.datetime64("NaT"))
    with pytest.warns(geomag.GeomagWarning, match="altitude"):
        geomag.declination(45.0, 0.0, 2000.0, 2026.0)


def test_blackout_zone_nan_with_warning():
    # near the north magnetic pole in 2025 the horizontal field is ~100 nT, far below 2000 nT
    with pytest.warns(geomag.BlackoutZoneWarning, match="blackout"):
        f = geomag.field([86.0, 45.0], [140.0, 0.0], 0.0, 2025.5)
    assert f.horizontal[0] < geomag.BLACKOUT_H_NT
    assert np.isnan(f.declination[0])
    assert np.isfinite(f.declination[1])  # the other point is untouched
    assert np.isfinite(f.inclination[0]) and f.inclination[0] > 89.0


def test_caution_zone_warns_but_returns_value():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f = geomag.field(80.5, -70.0, 0.0, 2025.5)
    assert geomag.BLACKOUT_H_NT <= f.horizontal < geomag.CAUTION_H_NT
    assert np.isfinite(f.declination)
    assert [type(w.message) for w in caught] == [geomag.CautionZoneWarning]


def test_a_caller_of_the_dip_alone_is_not_warned_of_the_declination():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f, _ = geomag.field_at([86.0, 80.5], [140.0, -70.0], 0.0, 2025.5, declination_warnings=False)
        said = geomag.field_at([86.0, 80.5], [140.0, -70.0], 0.0, 2025.5)[0]
    # the same values; only the default call warns (blackout, then caution)
    np.testing.assert_array_equal(f.inclination, said.inclination)
    assert [type(w.message) for w in caught] == [geomag.BlackoutZoneWarning, geomag.CautionZoneWarning]


def test_orient_in_the_blackout_zone_refuses_in_one_line(tmp_path, capsys):
    from logtools import run_cli

    code, _, err = run_cli(["orient", "--location", "86,150", "--date", "2026-03-01", "-o", tmp_path / "o.csv"],
                           capsys)
    assert code == 2 and err.count("\n") == 1 and "blackout zone" in err and "--declination" in err


def test_no_warning_at_mid_latitudes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        geomag.declination(48.0, 11.0, 0.0, 2026.0)


def test_wmm_and_igrf_agree_where_both_cover_the_date():
    pytest.importorskip("ppigrf", reason="IGRF-14 needs ppigrf (pip install -e '.[test]')")
    assert geomag.model_for(dt.date(2026, 3, 1)) == "WMM2025"
    # where both models cover a date they agree on the declination to a few tenths of a degree
    wmm = geomag.field(47.37, 8.54, 0.0, 2026.0)
    igrf = geomag.igrf_field(47.37, 8.54, 0.0, 2026.0)
    assert abs(float(wmm.declination - igrf.declination)) < 0.3


# -- issue 34: the poles, absurd altitudes, inputs that are not real numbers, the (0, 0) placeholder ---------


def test_finding_34_06_the_south_pole_gets_the_south_poles_field():
    """geomaglib moves colatitudes near 180 deg to the north pole: WMM gave +56,882 nT down (north) at -90."""
    pygeomag = pytest.importorskip("pygeomag")
    ref = pygeomag.GeoMag(coefficients_file="wmm/WMM_2025.COF").calculate(glat=-90.0, glon=0.0, alt=0.0,
                                                                          time=2026.0)
    got = geomag.field(-90.0, 0.0, 0.0, 2026.0)
    assert got.down < 0 and got.inclination < -70  # the field points up out of the ground there
    assert abs(float(got.inclination) - ref.i) < 0.01 and abs(float(got.total) - ref.f) < 5
    both = geomag.field([-90.0, -89.9999, 45.0], 0.0, 0.0, 2026.0)  # a batch holding a pole moves no other point
    assert np.all(both.down[:2] < 0) and both.down[2] > 0
    from sensorframes.log.conventions import hemisphere_of

    assert hemisphere_of((-90.0, 0.0), "--location")[0] == "south"


def test_finding_34_13_igrf_at_the_pole_and_at_absurd_altitudes():
    ppigrf = pytest.importorskip("ppigrf")
    with pytest.warns(geomag.BlackoutZoneWarning):  # H is 530 nT there: the declination alone is NaN
        got = geomag.igrf_field(90.0, 0.0, 2000.0, 2020.0)
    assert np.isfinite([got.north, got.east, got.down, got.total, got.inclination]).all(), got
    e, n, u = ppigrf.igrf(0.0, 89.99, 2000.0, dt.datetime(2020, 1, 1))  # ppigrf itself, 1.1 km from the pole
    assert abs(float(got.total) - float(np.sqrt(e**2 + n**2 + u**2).ravel()[0])) < 5
    with pytest.raises(ValueError, match="core-mantle boundary"):
        geomag.igrf_field(10.0, 0.0, -7000.0, 2020.0)
    with pytest.raises(ValueError, match="core-mantle boundary"):
        geomag.field(10.0, 0.0, -7000.0, 2026.0)
    with pytest.warns(geomag.GeomagWarning, match="below the ground"):
        geomag.igrf_field(10.0, 0.0, -50.0, 2020.0)


@pytest.mark.parametrize("bad", [np.ma.array([10.0], mask=[True]), np.array([10 + 0j]), "10"])
def test_finding_34_29_a_masked_complex_or_string_latitude_is_a_type_error(bad):
    with pytest.raises(TypeError, match="lat"):
        geomag.declination(bad, 0.0, 0.0, 2026.0)
    pytest.importorskip("ppigrf")
    with pytest.raises(TypeError, match="lat"):
        geomag.igrf_field(bad, 0.0, 0.0, 2020.0)


def test_finding_34_07_the_00_placeholder_gets_no_declination():
    lat, lon = np.array([0.0, 47.3769, 0.0]), np.array([0.0, 8.5417, 1e-7])
    got = geomag.declination_or_nan(lat, lon, 0.0, 2026.0)
    assert np.isnan(got[0])  # "no fix yet": not the 0N 0E declination (-3.9 deg there)
    np.testing.assert_allclose(got[1:], geomag.declination(lat[1:], lon[1:], 0.0, 2026.0))
