"""Tests of ``sensorframes.log.conventions`` (the settle rule applied to a log) and of one block of
``sensorframes.orient.block``, on headers alone (no data evidence).

Expected values come from the NOTES examples and the layouts' documentation, never from the code
under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from logtools import XIO_HEADER

from sensorframes.errors import DataError, UsageError
from sensorframes.log.conventions import Given, settle_conventions
from sensorframes.log.settle import Origin, Unsettled
from sensorframes.orient.block import ORIENT_COLUMNS, OrientSettings, orient_block
from sensorframes.readers.layouts import header_facts
from sensorframes.units import STANDARD_GRAVITY


def settle(names, fused=True, **given):
    names = list(names)
    cols = {k: tuple(v.split(",")) for k, v in given.items() if k in ("accel", "mag", "gyro")}
    rest = {k: v for k, v in given.items() if k not in cols}
    facts = header_facts(names, named="accel" in cols and "mag" in cols)
    return settle_conventions(facts, Given(**cols, **rest), None, fused=fused)


def test_xio_layout_recognised():
    conv = settle(XIO_HEADER)
    assert (conv.layout, conv.axes.value, conv.accel.sign.value, conv.accel.units.value, conv.mag.units.value) == (
        "x-io", "NWU", "acceleration", "g", "uT")
    assert conv.axes.origin is Origin.LAYOUT and conv.accel.units.origin is Origin.LAYOUT
    assert conv.time == "Time (s)" and conv.gyro.columns == tuple(XIO_HEADER[1:4])
    assert conv.accel.columns == tuple(XIO_HEADER[4:7]) and conv.gyro.units.value == "deg/s"
    over = settle(XIO_HEADER, axes="ned", accel_sign="gravity")
    assert (over.axes.value, over.accel.sign.value) == ("NED", "gravity")
    assert over.axes.origin is Origin.FLAG and over.accel.sign.origin is Origin.FLAG


@pytest.mark.parametrize("axes", ["NED", "ENU"])
def test_plain_layout_refuses_what_nothing_says_all_at_once(axes):
    # the plain layout states neither the device's axes nor the sign, units or magnetometer axes:
    # without data to tell them they are refused, naming every flag at once (the axes are never assumed)
    header = ["t", "ax", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz"]
    with pytest.raises(Unsettled) as exc:
        settle(header)
    assert isinstance(exc.value, DataError)
    assert {m.parameter for m in exc.value.missing} == {"axes", "accel_sign", "accel_units", "mag_axes",
                                                        "gyro_units"}
    assert "mag_units" not in str(exc.value)  # the orientation reads only the field's direction
    assert "a phone is ENU" in str(exc.value)
    conv = settle(header, axes=axes, accel_sign="gravity", accel_units="g", mag_units="uT",
                  mag_axes="x,y,z", fused=False)
    assert (conv.layout, conv.axes.value, conv.axes.origin, conv.accel.sign.value, conv.time) == (
        "plain", axes, Origin.FLAG, "gravity", "t")
    assert conv.accel.columns == ("ax", "ay", "az") and conv.gyro.columns == ("gx", "gy", "gz")


def test_plain_layout_gyroscope_units_are_never_assumed():
    names = ["t", "ax", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz"]
    given = dict(axes="NED", accel_sign="gravity", accel_units="g", mag_units="uT", mag_axes="x,y,z")
    with pytest.raises(Unsettled, match="gyro_units="):
        settle(names, **given)  # fusion needs the units
    assert settle(names, gyro_units="rad/s", **given).gyro.units.value == "rad/s"
    # the eCompass does not read it: not settled, and not guessed; a flag settles it (for a calibration's evidence)
    assert settle(names, fused=False, **given).gyro.units is None
    assert settle(names, fused=False, gyro_units="deg/s", **given).gyro.units.origin is Origin.FLAG


def test_case_variant_duplicate_columns_are_refused():
    with pytest.raises(UsageError, match="'ax' and 'AX'"):
        header_facts(["t", "ax", "ay", "az", "mx", "my", "mz", "AX"])


def test_named_columns_and_mixed_header_units():
    conv = settle(["a", "b", "c", "d", "e", "f"], accel="a,b,c", mag="d,e,f", axes="NWU",
                  accel_sign="acceleration", accel_units="g", mag_units="uT", mag_axes="x,y,z")
    assert conv.accel.columns == ("a", "b", "c") and conv.layout == "columns"
    with pytest.raises(UsageError, match="different units"):
        header_facts(["Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (m/s^2)",
                      "Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)"])
    with pytest.raises(ValueError, match="accel_units="):
        settle(XIO_HEADER, accel_units="furlong")


def test_orient_block_units_and_degenerate_rows():
    conv = settle(["ax", "ay", "az", "mx", "my", "mz"], axes="NED", accel_units="m/s^2", mag_units="nT",
                  accel_sign="gravity", mag_axes="x,y,z")
    g = STANDARD_GRAVITY
    # flat, pointing north (NED gravity-positive: z = +1 g; field north and down), then free fall
    cols = {"ax": np.array([0.0, 0.0]), "ay": np.array([0.0, 0.0]), "az": np.array([g, 0.0]),
            "mx": np.array([20000.0, 20000.0]), "my": np.array([0.0, 0.0]), "mz": np.array([40000.0, 40000.0])}
    out, _ = orient_block(conv, OrientSettings(frame="ned"), cols)
    assert list(out) == list(ORIENT_COLUMNS)
    np.testing.assert_allclose([out[k][0] for k in ("roll", "pitch", "compass", "tilt")], 0, atol=1e-12)
    np.testing.assert_allclose(out["inclination"][0], np.degrees(np.arctan2(2, 1)), rtol=1e-12)
    np.testing.assert_allclose([out[f"q{k}"][0] for k in range(4)], [1, 0, 0, 0], atol=1e-12)
    assert out["valid"].tolist() == [True, False]
    assert all(np.isnan(out[k][1]) for k in ORIENT_COLUMNS[:-1])


def test_the_hemisphere_says_where_its_place_came_from():
    """The magnetic hemisphere is settled by what told the place (here the flag), and is not settled by nothing."""
    from conftest import EXCERPT

    import sensorframes as sf

    told = sf.read_log(EXCERPT, location=(51.5, -0.1)).conventions.hemisphere
    assert (told.value, told.origin) == ("north", Origin.FLAG)
    assert sf.read_log(EXCERPT).conventions.hemisphere is None  # nothing tells it: assumed, never settled
