"""The one table of units (``sensorframes.units``) against the units' definitions, written out here.

SI and CGS definitions: 1 T = 1e4 G (so 1 G = 100 uT, 1 mG = 0.1 uT, 1 uT = 1000 nT); one standard
gravity is 9.80665 m/s² exactly (3rd CGPM, 1901); 1 deg = pi / 180 rad; 1 s = 1e3 ms = 1e6 us = 1e9 ns.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sensorframes import units
from sensorframes.units import ACCELERATION, ANGULAR_RATE, MAGNETIC_FIELD, TIME, convert, parse_unit

TESLA = {"G": 1e-4, "mG": 1e-7, "uT": 1e-6, "nT": 1e-9}  # one unit in tesla
MPS2 = {"g": 9.80665, "m/s^2": 1.0}
RADPS = {"deg/s": math.pi / 180.0, "rad/s": 1.0}
SECOND = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
TABLES = [(MAGNETIC_FIELD, TESLA), (ACCELERATION, MPS2), (ANGULAR_RATE, RADPS), (TIME, SECOND)]


@pytest.mark.parametrize("quantity, si", TABLES, ids=lambda v: getattr(v, "name", ""))
def test_every_factor_is_the_definitions_ratio(quantity, si):
    assert set(quantity.units) == set(si)
    for src in si:
        for dst in si:
            assert quantity.factor(src, dst) == pytest.approx(si[src] / si[dst], rel=1e-15), (src, dst)


def test_the_magnetometer_factors_a_reader_leans_on():
    # a ULog's gauss and a phone's uT: 0.483 G is the 48.3 uT of the field in Zurich
    assert convert(np.array([0.483]), "G", "uT", MAGNETIC_FIELD)[0] == pytest.approx(48.3, rel=1e-15)
    assert convert(np.array([48300.0]), "nT", "uT", MAGNETIC_FIELD)[0] == pytest.approx(48.3, rel=1e-15)
    assert convert(np.array([483.0]), "mG", "uT", MAGNETIC_FIELD)[0] == pytest.approx(48.3, rel=1e-15)
    assert units.STANDARD_GRAVITY == 9.80665
    assert convert(np.array([1.0]), "g", "m/s^2", ACCELERATION)[0] == 9.80665
    assert convert(np.array([180.0]), "deg/s", "rad/s", ANGULAR_RATE)[0] == pytest.approx(math.pi, rel=1e-15)


def test_convert_keeps_the_array_when_the_units_agree_and_refuses_unknown_ones():
    a = np.array([1.0, 2.0])
    assert convert(a, "uT", "uT", MAGNETIC_FIELD) is a
    with pytest.raises(ValueError, match="magnetic field: unit 'T' not known; one of uT, nT, mG, G"):
        convert(a, "T", "T", MAGNETIC_FIELD)
    with pytest.raises(ValueError, match="unit 'furlong' not known"):
        convert(a, "uT", "furlong", MAGNETIC_FIELD)
    with pytest.raises(ValueError, match="unit 'furlong' not known"):
        MAGNETIC_FIELD.factor("furlong", "uT")


def test_convert_keeps_float32_and_turns_integers_into_float64():
    assert convert(np.ones(3, np.float32), "G", "uT", MAGNETIC_FIELD).dtype == np.float32
    got = convert(np.array([1, 2]), "G", "uT", MAGNETIC_FIELD)
    assert got.dtype == np.float64 and got.tolist() == [100.0, 200.0]


@pytest.mark.parametrize("spelling, quantity, unit", [
    ("G", MAGNETIC_FIELD, "G"), ("G", ACCELERATION, "g"),  # as written first: gauss for a field, g for gravity
    ("(G)", MAGNETIC_FIELD, "G"), ("[uT]", MAGNETIC_FIELD, "uT"), ("µT", MAGNETIC_FIELD, "uT"),
    ("μT", MAGNETIC_FIELD, "uT"), ("Gauss", MAGNETIC_FIELD, "G"), ("mGa", MAGNETIC_FIELD, "mG"),
    ("NT", MAGNETIC_FIELD, "nT"), (" m/s² ", ACCELERATION, "m/s^2"), ("°/s", ANGULAR_RATE, "deg/s"),
    ("DPS", ANGULAR_RATE, "deg/s"), ("µs", TIME, "us"), ("sec", TIME, "s"),
])
def test_header_spellings_are_read_as_their_unit(spelling, quantity, unit):
    assert parse_unit(spelling, quantity) == unit


@pytest.mark.parametrize("spelling, quantity", [("T", MAGNETIC_FIELD), ("m/s", ACCELERATION), ("Hz", TIME),
                                                ("", ANGULAR_RATE), ("XuT", MAGNETIC_FIELD), ("uT.", MAGNETIC_FIELD)])
def test_what_is_no_unit_of_the_quantity_is_none(spelling, quantity):
    # only surrounding blanks and brackets are taken off a spelling, nothing else
    assert parse_unit(spelling, quantity) is None


def test_mg_in_lower_case_is_milligauss_not_gauss():
    # "mG" as written; "mg" lower-cased finds "mG" (milligauss), never "G"
    assert parse_unit("mg", MAGNETIC_FIELD) == "mG"


@pytest.mark.parametrize("value, unit, text", [
    (2e7, "ns", "20 ms"), (1.5, "s", "1.5 s"), (999.0, "ns", "999 ns"), (0.5, "ns", "0.5 ns"),
    (0.00125, "s", "1.25 ms"), (48300.0, "nT", "48.3 uT"), (1.0, "G", "1 G"), (0.5, "uT", "5 mG"),
    (0.05, "uT", "50 nT"),
])
def test_readable_uses_the_largest_unit_at_least_one(value, unit, text):
    quantity = TIME if unit in SECOND else MAGNETIC_FIELD
    assert quantity.readable(value, unit) == text


def test_the_sensor_keys_name_their_quantities():
    assert units.QUANTITIES == {"accel": ACCELERATION, "gyro": ANGULAR_RATE, "mag": MAGNETIC_FIELD, "time": TIME}
