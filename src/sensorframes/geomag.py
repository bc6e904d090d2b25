"""Magnetic declination and the geomagnetic field: the World Magnetic Model 2025, and IGRF-14 before it.

WMM2025 is evaluated by NOAA/NCEI's own Python package ``wmm-calculator`` (module ``wmm``, built on
``geomaglib``), which bundles the WMM2025 coefficients and evaluates whole arrays at once
(:func:`field`, :func:`declination`: 2025.0-2030.0). Recordings from 1900.0 on are covered by the
International Geomagnetic Reference Field, 14th generation (IAGA, December 2024; definitive to 2020,
then its secular-variation forecast to 2030), evaluated by the ``ppigrf`` package (K. M. Laundal, MIT),
which ships the IGRF-14 coefficient file (:func:`igrf_field`). :func:`field_at` picks the model for a
date (WMM2025 where it is valid, else IGRF-14) and names it. Both are optional dependencies, imported
only when a function here is called: ``pip install "sensorframes[geomag]"`` (WMM2025) and
``"sensorframes[igrf]"`` (IGRF-14).

Conventions
-----------
- latitude: geodetic degrees in [-90, 90]; longitude: degrees east, any value (wrapped to [-180, 180));
- altitude: kilometres above the WGS-84 ellipsoid (GPS height, not height above mean sea level);
- date: a decimal year (float), ``datetime.date``/``datetime.datetime`` (aware datetimes are taken in UTC,
  naive ones as UTC) or ``numpy.datetime64``, scalar or array. Decimal year = year + (elapsed time since
  1 January 00:00) / (length of that year), the WMM convention;
- declination D: degrees, east positive (magnetic north east of true north); inclination I: degrees,
  positive down; intensities in nT; field components north/east/down in the geodetic NED frame.

Never a silent number
---------------------
- dates outside a model's validity (WMM2025 [2025.0, 2030.0), IGRF-14 [1900.0, 2030.0)) raise
  ``ValueError``: a model is never extrapolated;
- where the horizontal field H < 2000 nT (the WMM "blackout zone" around the magnetic poles) the declination
  is unreliable: it is returned as NaN and a ``BlackoutZoneWarning`` names how many points were affected;
- where 2000 <= H < 6000 nT (the "caution zone") the value is returned with a ``CautionZoneWarning``;
- altitudes outside the WMM's specified range -1 km to 850 km give a ``GeomagWarning`` (for IGRF-14, used far
  into space, only those below -1 km, under the ground), and
  altitudes deeper than the core-mantle boundary (:data:`CORE_DEPTH_KM` below the surface, where the sources
  of the main field are: the model says nothing there, and IGRF's series gave 8.7e15 nT at -7000 km) raise
  ``ValueError``;
- at a geographic pole (latitude exactly +-90) north and east are those of the limit along the meridian
  ``lon`` (the field is evaluated :data:`POLE_OFFSET_DEG` from the pole, about 110 m): the packages give
  the other pole's field there (WMM at -90) or NaN (IGRF at +90);
- a latitude, longitude or altitude that is not real numbers (complex, strings, a masked array) is a
  ``TypeError``, as everywhere in the package.
NaN is used in the blackout zone rather than an exception so that one polar sample does not abort a
whole vectorised batch; the warning makes it explicit.
"""

from __future__ import annotations

import datetime as _dt
import warnings
from typing import Any, NamedTuple

import numpy as np

from . import _arrays

__all__ = [
    "BLACKOUT_H_NT",
    "CAUTION_H_NT",
    "WMM_VALID_FROM",
    "WMM_VALID_TO",
    "BlackoutZoneWarning",
    "CautionZoneWarning",
    "GeomagField",
    "GeomagWarning",
    "decimal_year",
    "declination",
    "field",
    "field_at",
    "igrf_field",
]

WMM_VALID_FROM = 2025.0  # WMM2025 epoch
WMM_VALID_TO = 2030.0  # exclusive: the next model takes over
IGRF_VALID_FROM = 1900.0  # IGRF-14's first epoch
IGRF_VALID_TO = 2030.0  # the end of its secular-variation forecast (exclusive here, as for WMM)
WMM2025, IGRF14 = "WMM2025", "IGRF-14"
"""The names the models are reported by."""
BLACKOUT_H_NT = 2000.0  # WMM military specification (MIL-PRF-89500B) blackout threshold
CAUTION_H_NT = 6000.0  # caution threshold of the same specification
ALT_RANGE_KM = (-1.0, 850.0)  # altitude range over which the WMM is specified
_ALT_RANGE_KM = ALT_RANGE_KM
CORE_DEPTH_KM = 2890.0  # depth of the core-mantle boundary (PREM): the main field's sources lie below it
POLE_OFFSET_DEG = 1e-3  # a pole is evaluated this far from it, along its meridian (about 110 m; the field moves
# by about 1 nT over that). geomaglib moves every colatitude within 1.8e-3 deg of 180 to the north pole once any
# point lies within 1.8e-4 deg of it (its np.isclose tolerances): 1e-3 keeps the south pole clear of that.
_CHUNK = 50_000  # points per model evaluation: keeps the per-degree temporaries in cache-friendly sizes


class GeomagWarning(UserWarning):
    """A geomagnetic value was computed outside the conditions the model guarantees."""


class BlackoutZoneWarning(GeomagWarning):
    """Horizontal field below 2000 nT: declination unreliable, returned as NaN."""


class CautionZoneWarning(GeomagWarning):
    """Horizontal field between 2000 and 6000 nT: compass accuracy degraded."""


class GeomagField(NamedTuple):
    """WMM2025 field elements (arrays of the broadcast input shape).

    declination (deg, east positive; NaN in the blackout zone), inclination (deg, down positive),
    total and horizontal intensity (nT), north, east, down components (nT, geodetic NED).
    """

    declination: np.ndarray
    inclination: np.ndarray
    total: np.ndarray
    horizontal: np.ndarray
    north: np.ndarray
    east: np.ndarray
    down: np.ndarray


def _wmm_module() -> Any:
    try:
        import wmm  # optional dependency, imported lazily
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            'sensorframes.geomag needs NOAA\'s WMM package: pip install "sensorframes[geomag]" '
            "(installs wmm-calculator)"
        ) from exc
    return wmm


def _datetime_to_datetime64(value: _dt.date) -> np.datetime64:
    if isinstance(value, _dt.datetime):
        if value.tzinfo is not None:
            value = value.astimezone(_dt.timezone.utc).replace(tzinfo=None)
        return np.datetime64(value, "us")
    return np.datetime64(value, "D")


def _decimal_year_from_datetime64(t: np.ndarray) -> np.ndarray:
    t = t.astype("datetime64[us]")
    year = t.astype("datetime64[Y]")
    start = year.astype("datetime64[us]")
    length = (year + 1).astype("datetime64[us]") - start
    elapsed = t - start
    return year.astype(np.int64) + 1970 + elapsed / length


def decimal_year(date: Any) -> np.ndarray:
    """Convert dates to decimal years (WMM convention).

    Parameters
    ----------
    date : float, datetime.date, datetime.datetime, numpy.datetime64, or an array/sequence of them
        Floats are taken as decimal years already. Aware datetimes are converted to UTC.

    Returns
    -------
    numpy.ndarray
        Decimal years, float64, the shape of ``date``.

    Raises
    ------
    ValueError
        ``date`` is None (the field drifts: the recording's date is required), contains NaT, or is
        of a dtype that is no date.
    """
    if date is None:
        raise ValueError("date is required: the field drifts by up to ~0.2 deg/year; pass the recording's date")
    if isinstance(date, _dt.date):
        return _decimal_year_from_datetime64(np.asarray(_datetime_to_datetime64(date)))
    arr = np.asarray(date)
    if np.issubdtype(arr.dtype, np.datetime64):
        if np.any(np.isnat(arr)):
            raise ValueError("date contains NaT")
        return _decimal_year_from_datetime64(arr)
    if arr.dtype == object:
        flat = [_datetime_to_datetime64(v) if isinstance(v, _dt.date) else v for v in arr.ravel()]
        if all(isinstance(v, np.datetime64) for v in flat):
            return _decimal_year_from_datetime64(np.array(flat, dtype="datetime64[us]").reshape(arr.shape))
        arr = np.array(flat, dtype=float).reshape(arr.shape)
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"date of dtype {arr.dtype} is not a decimal year, date, datetime or datetime64")
    return arr.astype(np.float64)


def _prepare(lat: Any, lon: Any, alt_km: Any, date: Any, stacklevel: int) -> tuple[tuple[int, ...], list[np.ndarray]]:
    years = decimal_year(date)
    lat, lon, alt = _places(lat, lon, alt_km)
    lat, lon, alt, years = np.broadcast_arrays(lat, lon, alt, years)
    _check_places(lat, lon, alt, years)
    if np.any(years < WMM_VALID_FROM) or np.any(years >= WMM_VALID_TO):
        bad = years[(years < WMM_VALID_FROM) | (years >= WMM_VALID_TO)]
        raise ValueError(
            f"date {bad.ravel()[0]:.4f} is outside WMM2025's validity [{WMM_VALID_FROM}, {WMM_VALID_TO}); "
            "the model is not extrapolated"
        )
    _warn_altitude(alt, stacklevel + 1)
    lon = (lon + 180.0) % 360.0 - 180.0  # the package accepts [-180, 360]; wrap any longitude
    return lat.shape, [np.ravel(v) for v in (_off_pole(lat), lon, alt, years)]


def _places(lat: Any, lon: Any, alt_km: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Latitude, longitude and altitude as float64 arrays; ``TypeError`` for what is not real numbers."""
    return tuple(_arrays.as_real(v, name, np.dtype(np.float64))
                 for v, name in ((lat, "lat"), (lon, "lon"), (alt_km, "alt_km")))


def _check_places(lat: np.ndarray, lon: np.ndarray, alt: np.ndarray, years: np.ndarray | None = None) -> None:
    for name, v in (("latitude", lat), ("longitude", lon), ("altitude", alt), ("date", years)):
        if v is not None and not np.all(np.isfinite(v)):
            raise ValueError(f"{name} contains non-finite values")
    if np.any(np.abs(lat) > 90.0):
        raise ValueError("latitude must be in [-90, 90] degrees (geodetic)")
    if np.any(alt < -CORE_DEPTH_KM):
        raise ValueError(f"altitude {float(np.min(alt)):g} km is below the core-mantle boundary "
                         f"({-CORE_DEPTH_KM:g} km), inside the main field's sources: no field model holds there")


def _warn_altitude(alt: np.ndarray, stacklevel: int, model: str = WMM2025) -> None:
    """WMM: outside its specified range; IGRF (a potential field, used far into space): below the ground,
    where the crust's own sources are and neither model holds."""
    if model == WMM2025 and (np.any(alt < _ALT_RANGE_KM[0]) or np.any(alt > _ALT_RANGE_KM[1])):
        warnings.warn(
            f"altitude outside the WMM's specified range {_ALT_RANGE_KM} km above the WGS-84 ellipsoid",
            GeomagWarning,
            stacklevel=stacklevel,
        )
    elif model != WMM2025 and np.any(alt < _ALT_RANGE_KM[0]):
        warnings.warn(f"altitude {float(np.min(alt)):g} km is below the ground (under {_ALT_RANGE_KM[0]:g} km): "
                      f"{model} describes the field above it", GeomagWarning, stacklevel=stacklevel)


def _off_pole(lat: np.ndarray) -> np.ndarray:
    """``lat`` with the poles moved :data:`POLE_OFFSET_DEG` towards the equator (along the meridian)."""
    return np.clip(lat, -90.0 + POLE_OFFSET_DEG, 90.0 - POLE_OFFSET_DEG)


def _components(lat: np.ndarray, lon: np.ndarray, alt: np.ndarray, years: np.ndarray) -> np.ndarray:
    """North, east, down (nT), shape (3, n), evaluated chunk by chunk by the wmm package."""
    wmm = _wmm_module()
    out = np.empty((3, lat.size))
    with warnings.catch_warnings():
        # The package warns by itself about blackout zones and altitude; this module issues its own.
        warnings.simplefilter("ignore")
        for i in range(0, lat.size, _CHUNK):
            s = slice(i, i + _CHUNK)
            model = wmm.wmm_calc()
            model.setup_time(dyear=years[s])
            model.setup_env(lat[s], lon[s], alt[s], unit="km", msl=False)
            bx, by, bz = model.forward_base()
            out[0, s], out[1, s], out[2, s] = bx, by, bz
    return out


def _evaluate(lat: Any, lon: Any, alt_km: Any, date: Any, stacklevel: int) -> GeomagField:
    # stacklevel points the zone warnings at the caller of the public function
    shape, (la, lo, al, yr) = _prepare(lat, lon, alt_km, date, stacklevel + 1)
    north, east, down = _components(la, lo, al, yr)
    horizontal = np.hypot(north, east)
    total = np.hypot(horizontal, down)
    decl = np.degrees(np.arctan2(east, north))
    incl = np.degrees(np.arctan2(down, horizontal))
    blackout = horizontal < BLACKOUT_H_NT
    caution = ~blackout & (horizontal < CAUTION_H_NT)
    if np.any(blackout):
        warnings.warn(
            f"{int(blackout.sum())} point(s) in the WMM blackout zone (horizontal field < {BLACKOUT_H_NT:.0f} nT, "
            "near a magnetic pole): declination unreliable, returned as NaN",
            BlackoutZoneWarning,
            stacklevel=stacklevel,
        )
        decl = np.where(blackout, np.nan, decl)
    if np.any(caution):
        warnings.warn(
            f"{int(caution.sum())} point(s) in the WMM caution zone ({BLACKOUT_H_NT:.0f} <= horizontal field < "
            f"{CAUTION_H_NT:.0f} nT, approaching a magnetic pole): compass accuracy degraded",
            CautionZoneWarning,
            stacklevel=stacklevel,
        )
    values = (decl, incl, total, horizontal, north, east, down)
    return GeomagField(*(np.reshape(v, shape) for v in values))


def field(lat: Any, lon: Any, alt_km: Any = 0.0, date: Any = None) -> GeomagField:
    """WMM2025 geomagnetic field at geodetic positions and dates (broadcast together).

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, degrees, [-90, 90].
    lon : array_like
        Longitude, degrees east, any value (wrapped).
    alt_km : array_like, optional
        Height above the WGS-84 ellipsoid, km (default 0).
    date : array_like
        Decimal year, ``datetime.date``/``datetime.datetime`` or ``numpy.datetime64``; required,
        in [2025.0, 2030.0).

    Returns
    -------
    GeomagField
        Arrays of the broadcast shape (0-d for scalar inputs). Declination is NaN where H < 2000 nT.

    Raises
    ------
    ValueError
        Date outside WMM2025's validity, latitude outside [-90, 90], an altitude below the core-mantle
        boundary (:data:`CORE_DEPTH_KM`), non-finite input, missing date.
    TypeError
        Positions that are not real numbers (complex, strings, a masked array).
    """
    return _evaluate(lat, lon, alt_km, date, stacklevel=3)


def declination(lat: Any, lon: Any, alt_km: Any = 0.0, date: Any = None) -> np.ndarray:
    """WMM2025 magnetic declination, degrees, east positive (true heading = magnetic heading + D).

    Parameters
    ----------
    lat, lon, alt_km, date : array_like
        As for :func:`field` (geodetic latitude in degrees [-90, 90], longitude in degrees east,
        height above the WGS-84 ellipsoid in km, default 0; date in [2025.0, 2030.0), required);
        broadcast together.

    Returns
    -------
    numpy.ndarray
        Declination D in degrees, in (-180, 180], east positive (magnetic north east of true
        north), of the broadcast shape of the inputs; NaN (with a ``BlackoutZoneWarning``) where
        the horizontal field is below 2000 nT.

    Raises
    ------
    ValueError
        The refusals of :func:`field`.
    """
    return _evaluate(lat, lon, alt_km, date, stacklevel=3).declination


def declination_or_nan(lat: Any, lon: Any, alt_km: Any, date: Any) -> np.ndarray:
    """The declination (deg, east positive) at per-row positions on one date, from the model that covers
    it (:func:`model_for`), NaN (without a warning) where a position is missing (non-finite, |lat| > 90,
    |lon| > 360, or exactly (0, 0): a logger's placeholder before its first fix, the rule the log's
    location and hemisphere follow too) or in the blackout zone: for GPS columns, whose gaps are expected.
    IGRF-14 (slower) evaluates each position once after rounding to 1e-4 degrees (about 10 m: the field
    does not change over that)."""
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    out = np.full(np.broadcast_shapes(lat.shape, lon.shape), np.nan)
    ok = (np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & (np.abs(lon) <= 360)
          & ~((lat == 0) & (lon == 0)))
    if not ok.any():
        return out
    places = np.stack([np.broadcast_to(lat, out.shape)[ok], np.broadcast_to(lon, out.shape)[ok]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeomagWarning)
        if model_for(date) == WMM2025:
            out[ok] = declination(places[0], places[1], alt_km, date)
        else:
            unique, back = np.unique(np.round(places, 4), axis=1, return_inverse=True)
            out[ok] = igrf_field(unique[0], unique[1], alt_km, date).declination[np.ravel(back)]
    return out


def _ppigrf() -> Any:
    try:
        import ppigrf  # optional dependency, imported lazily
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError('IGRF-14 (dates before 2025) needs ppigrf: pip install "sensorframes[igrf]"') from exc
    return ppigrf


def _datetime_of(year: float) -> _dt.datetime:
    """A decimal year (the WMM convention, :func:`decimal_year`) as a naive UTC datetime."""
    start = _dt.datetime(int(year), 1, 1)
    return start + (_dt.datetime(int(year) + 1, 1, 1) - start) * (year - int(year))


def igrf_field(lat: Any, lon: Any, alt_km: Any = 0.0, date: Any = None) -> GeomagField:
    """IGRF-14 geomagnetic field at geodetic positions on one date (``ppigrf``).

    Parameters
    ----------
    lat, lon, alt_km : array_like
        As for :func:`field` (geodetic latitude in degrees [-90, 90], longitude in degrees east,
        height above the WGS-84 ellipsoid in km); broadcast together.
    date : scalar
        One date (decimal year, ``datetime.date``/``datetime.datetime`` or ``numpy.datetime64``) in
        [1900.0, 2030.0): the coefficients are interpolated linearly between IGRF-14's 5-year epochs
        (its definitive models to 2020, then its forecast), as IAGA specifies.

    Returns
    -------
    GeomagField
        As :func:`field` (nT, degrees; declination NaN where H < 2000 nT, with the same warnings).

    Raises
    ------
    ValueError
        A date outside [1900.0, 2030.0) (never extrapolated), more than one date, latitude outside
        [-90, 90], an altitude below the core-mantle boundary, non-finite input.
    TypeError
        Positions that are not real numbers.
    """
    years = np.atleast_1d(decimal_year(date))
    if years.size != 1:
        raise ValueError("igrf_field takes one date (a recording's); call it once per date")
    year = float(years[0])
    if not IGRF_VALID_FROM <= year < IGRF_VALID_TO:
        raise ValueError(f"date {year:.4f} is outside IGRF-14's validity [{IGRF_VALID_FROM}, {IGRF_VALID_TO}); "
                         "the model is not extrapolated")
    lat, lon, alt = np.broadcast_arrays(*_places(lat, lon, alt_km))
    _check_places(lat, lon, alt)
    _warn_altitude(alt, 3, IGRF14)
    ppigrf = _ppigrf()
    shape, out = lat.shape, np.empty((3, lat.size))
    flat = [np.ravel(v) for v in (_off_pole(lat), (lon + 180.0) % 360.0 - 180.0, alt)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pandas deprecations inside the package
        for i in range(0, lat.size, 2000):  # its design matrices take ~6 kB per point and coefficient set
            s = slice(i, i + 2000)
            east, north, up = ppigrf.igrf(flat[1][s], flat[0][s], flat[2][s], _datetime_of(year))
            out[0, s], out[1, s], out[2, s] = north[0], east[0], -up[0]
    return _elements(*(np.reshape(v, shape) for v in out), stacklevel=3)


def _elements(north: np.ndarray, east: np.ndarray, down: np.ndarray, stacklevel: int) -> GeomagField:
    horizontal = np.hypot(north, east)
    decl = np.degrees(np.arctan2(east, north))
    blackout = horizontal < BLACKOUT_H_NT
    if np.any(blackout):
        warnings.warn(f"{int(blackout.sum())} point(s) in the blackout zone (horizontal field < {BLACKOUT_H_NT:.0f} "
                      "nT, near a magnetic pole): declination unreliable, returned as NaN", BlackoutZoneWarning,
                      stacklevel=stacklevel)
        decl = np.where(blackout, np.nan, decl)
    return GeomagField(decl, np.degrees(np.arctan2(down, horizontal)), np.hypot(horizontal, down), horizontal,
                       north, east, down)


def model_for(date: Any) -> str:
    """The model :func:`field_at` uses on a date: WMM2025 in [2025.0, 2030.0) when ``wmm-calculator`` is
    installed, else IGRF-14 in [1900.0, 2030.0). ValueError for a date neither covers, ImportError
    (naming the extra) when the covering model's package is missing."""
    year = float(np.atleast_1d(decimal_year(date))[0])
    if WMM_VALID_FROM <= year < WMM_VALID_TO:
        try:
            _wmm_module()
            return WMM2025
        except ImportError:
            pass
    if IGRF_VALID_FROM <= year < IGRF_VALID_TO:
        _ppigrf()
        return IGRF14
    raise ValueError(f"date {year:.4f} is outside every model here (IGRF-14 {IGRF_VALID_FROM:g}-{IGRF_VALID_TO:g}, "
                     f"WMM2025 {WMM_VALID_FROM:g}-{WMM_VALID_TO:g}); no model is extrapolated")


def field_at(lat: Any, lon: Any, alt_km: Any, date: Any, *,
             declination_warnings: bool = True) -> tuple[GeomagField, str]:
    """(the field, the model's name) at positions on one date, from the model that covers it (:func:`model_for`).

    ``declination_warnings=False`` for a caller that reads only the dip and the intensities, which
    the blackout and caution zones (:class:`BlackoutZoneWarning`, :class:`CautionZoneWarning`: a weak
    horizontal field) leave well defined."""
    name = model_for(date)
    with warnings.catch_warnings():
        if not declination_warnings:
            warnings.simplefilter("ignore", BlackoutZoneWarning)
            warnings.simplefilter("ignore", CautionZoneWarning)
        if name == WMM2025:
            return _evaluate(lat, lon, alt_km, date, stacklevel=3), name
        return igrf_field(lat, lon, alt_km, date), name
