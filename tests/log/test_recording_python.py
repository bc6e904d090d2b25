"""A :class:`~sensorframes.Recording` and its :class:`~sensorframes.OrientationTable` as a Python user
of NumPy expects them: a short ``repr``, the time, seconds and rate all properties, and
``np.asarray(table)`` a 2-D float array.

Expected values: the bundled sample's own numbers read with the standard library ``csv`` module and
its layout's documented conventions (the x-io layout: NWU axes, g, deg/s, uT, seconds).
"""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.cli import commands

SAMPLE = commands.sample_path()


@pytest.fixture(scope="module")
def sample_columns() -> dict[str, np.ndarray]:
    with open(SAMPLE, newline="") as fh:
        rows = list(csv.reader(fh))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


@pytest.fixture(scope="module")
def rec() -> sf.Recording:
    return sf.read_log(SAMPLE)


def test_repr_is_a_short_summary_not_a_dump(rec, sample_columns):
    text = repr(rec)
    rows = len(sample_columns["Time (s)"])
    rate = 1.0 / np.median(np.diff(sample_columns["Time (s)"]))
    lines = text.splitlines()
    assert lines[0] == f"<Recording 'xio_sample.csv': x-io layout, {rows:,} rows, {rate:.6g} Hz"
    assert len(lines) == 6 and len(text) < 800
    assert "array(" not in text and "Settled(" not in text
    assert lines[1].split() == ["axes", "NWU", "(layout)"]
    assert "'Accelerometer X (g)'" in lines[2] and "g (layout)" in lines[2] and "acceleration-positive" in lines[2]
    assert "deg/s (layout)" in lines[3] and "uT (layout)" in lines[4] and "arranged x,y,z" in lines[4]
    assert lines[5] == "  time           'Time (s)' in s (layout)>"


def test_repr_says_what_the_data_settled_and_with_what_confidence(tmp_path, sample_columns):
    """Without its layout's header the same readings are settled from the data: the repr names that origin."""
    path = tmp_path / "plain.csv"
    names = ["t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"]  # the x-io column order
    keys = list(sample_columns)[:10]
    data = np.column_stack([sample_columns[k] for k in keys])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    rec = sf.read_log(path, axes="NWU", accel_sign="acceleration", gyro_units="deg/s", mag_axes="x,y,z",
                      time_units="s")
    text = repr(rec)
    lines = text.splitlines()
    assert "'ax', 'ay', 'az'; g (data " in lines[2]  # told by |a| at rest, with its confidence
    assert "acceleration-positive (flag)" in lines[2] and "uT (data " in lines[4]
    assert len(lines) == 6


def test_time_seconds_and_rate_are_all_properties(rec, sample_columns):
    for name in ("time", "seconds", "rate_hz", "accel", "gyro", "mag"):
        assert isinstance(getattr(sf.Recording, name), property), name
    t = sample_columns["Time (s)"]
    np.testing.assert_array_equal(rec.time, t)
    np.testing.assert_allclose(rec.seconds, t - t[0], atol=1e-12)
    assert rec.rate_hz == pytest.approx(1.0 / np.median(np.diff(t)), rel=1e-9)
    assert not hasattr(rec, "sample_rate")


def test_a_recording_without_a_time_column_says_so_from_each_property(rec):
    bare = dataclasses.replace(rec, conventions=dataclasses.replace(rec.conventions, time=None, time_unit=None))
    assert bare.time is None
    with pytest.raises(ValueError, match="time unit is not known"):
        _ = bare.seconds
    with pytest.raises(ValueError, match="no time column"):
        _ = bare.rate_hz
    assert "no fixed rate" in repr(bare).splitlines()[0]


def test_asarray_of_a_table_is_its_columns_as_floats(rec):
    table = rec.orient(method="ecompass")
    array = np.asarray(table)
    assert array.shape == (len(rec), len(table.columns)) and array.dtype == np.float64
    for k, name in enumerate(table.columns):
        np.testing.assert_array_equal(array[:, k], np.asarray(table[name], dtype=np.float64))
    assert np.asarray(table, dtype=np.float32).dtype == np.float32


def test_asarray_of_a_table_with_a_text_column_is_a_type_error(rec):
    table = rec.orient(method="ecompass")
    labelled = dataclasses.replace(table, columns={**table.columns, "label": np.array(["a"] * len(table))})
    with pytest.raises(TypeError, match="'label'"):
        np.asarray(labelled)
