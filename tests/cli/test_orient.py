"""Tests of ``sensorframes.cli.orient``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from logtools import XIO_HEADER

from sensorframes.cli.orient import ORIENT_COLUMNS, orient_chunk, orient_layout
from sensorframes.errors import DataError, UsageError
from sensorframes.readers.layouts import STANDARD_GRAVITY

# -- layouts -----------------------------------------------------------------------------------


def test_xio_layout_recognised():
    spec = orient_layout(XIO_HEADER)
    assert (spec.layout, spec.axes, spec.accel_sign, spec.accel_units, spec.mag_units) == (
        "x-io", "NWU", "acceleration", "g", "uT")
    assert spec.time == "Time (s)" and spec.gyro == tuple(XIO_HEADER[1:4]) and spec.accel == tuple(XIO_HEADER[4:7])
    over = orient_layout(XIO_HEADER, axes="ned", accel_sign="gravity")
    assert (over.axes, over.accel_sign) == ("NED", "gravity")


@pytest.mark.parametrize("name, axes, sign", [("ned", "NED", "gravity"), ("android", "ENU", "acceleration"),
                                              ("win8", "ENU", "gravity")])
def test_plain_layout_defaults_to_the_output_frame(name, axes, sign):
    # the axes are a labelling (the output frame's own); the sign, units and magnetometer axes are not
    # implied by the plain layout: without data to tell them they are refused, naming the flags
    header = ["t", "ax", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz"]
    with pytest.raises(DataError) as exc:
        orient_layout(header, frame=name)
    for flag in ("--accel-sign", "--accel-units", "--mag-axes", "--gyro-units"):
        assert flag in str(exc.value)
    assert "--mag-units" not in str(exc.value)  # the orientation reads only the field's direction
    spec = orient_layout(header, frame=name, accel_sign=sign, accel_units="g", mag_units="uT", mag_axes="x,y,z",
                         method="ecompass")
    assert (spec.layout, spec.axes, spec.accel_sign, spec.time) == ("plain", axes, sign, "t")
    assert spec.accel == ("ax", "ay", "az") and spec.gyro == ("gx", "gy", "gz")


def test_plain_layout_gyroscope_units_are_never_assumed():
    names = ["t", "ax", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz"]
    given = dict(accel_sign="gravity", accel_units="g", mag_units="uT", mag_axes="x,y,z")
    with pytest.raises(DataError, match="--gyro-units"):
        orient_layout(names, **given)  # the default method with a gyroscope is VQF, which needs the units
    assert orient_layout(names, gyro_units="rad/s", **given).method == "vqf"
    assert orient_layout(names, method="ecompass", **given).method == "ecompass"  # the eCompass does not


def test_case_variant_duplicate_columns_are_refused():
    with pytest.raises(UsageError, match="'ax' and 'AX'"):
        orient_layout(["t", "ax", "ay", "az", "mx", "my", "mz", "AX"])


def test_unknown_layout_lists_columns_and_flags():
    with pytest.raises(UsageError) as exc:
        orient_layout(["a", "b", "c"])
    text = str(exc.value)
    for word in ("'a', 'b', 'c'", "--accel", "--mag", "--axes", "--accel-sign"):
        assert word in text
    spec = orient_layout(["a", "b", "c", "d", "e", "f"], accel="a,b,c", mag="d,e,f", axes="NWU",
                         accel_sign="acceleration", accel_units="g", mag_units="uT", mag_axes="x,y,z")
    assert spec.accel == ("a", "b", "c") and spec.layout == "columns"
    with pytest.raises(UsageError, match="3 comma-separated"):
        orient_layout(["a", "b"], accel="a,b", mag="a,b,c")


# -- per-chunk functions -------------------------------------------------------------------------


def test_orient_chunk_units_and_degenerate_rows():
    spec = orient_layout(["ax", "ay", "az", "mx", "my", "mz"], accel_units="m/s^2", mag_units="nT",
                         accel_sign="gravity", mag_axes="x,y,z")
    g = STANDARD_GRAVITY
    # flat, pointing north (NED gravity-positive: z = +1 g; field north and down), then free fall
    cols = {"ax": np.array([0.0, 0.0]), "ay": np.array([0.0, 0.0]), "az": np.array([g, 0.0]),
            "mx": np.array([20000.0, 20000.0]), "my": np.array([0.0, 0.0]), "mz": np.array([40000.0, 40000.0])}
    out, _ = orient_chunk(spec, cols)
    assert list(out) == list(ORIENT_COLUMNS)
    np.testing.assert_allclose([out[k][0] for k in ("roll", "pitch", "compass", "tilt")], 0, atol=1e-12)
    np.testing.assert_allclose(out["inclination"][0], np.degrees(np.arctan2(2, 1)), rtol=1e-12)
    np.testing.assert_allclose([out[f"q{k}"][0] for k in range(4)], [1, 0, 0, 0], atol=1e-12)
    assert out["valid"].tolist() == [True, False]
    assert all(np.isnan(out[k][1]) for k in ORIENT_COLUMNS[:-1])
