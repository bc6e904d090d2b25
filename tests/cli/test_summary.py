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


def test_statistics_skip_nan_in_valid_rows_and_float_integers_print_exactly():
    # a fused run's valid rows can lack the eCompass inclination: the mean is over the finite values
    incl = np.array([np.nan, 60.0, 70.0, np.nan, 80.0])
    s = Summary()
    s.update({"t": np.array([112614000.0, 112624000.0, 112634000.0, 112644000.0, 112654000.0]),
              "compass": np.array([10.0, np.nan, 10.0, 10.0, 10.0]), "inclination": incl,
              "tilt": np.array([1.0, 2.0, np.nan, 3.0, 4.0]), "valid": np.ones(5, bool)}, "t")
    lines = "\n".join(s.lines())
    assert "nan" not in lines.lower()
    assert "mean 70.00 deg, std 8.16, min 60.00, max 80.00" in lines  # of 60, 70, 80: std sqrt(200/3)
    assert "time:            112614000 .. 112654000" in lines  # not 1.12614e+08
    assert "circular mean 10.0 deg" in lines and "tilt:            max 4.0 deg" in lines


def test_a_time_step_is_written_in_a_readable_unit():
    from sensorframes.units import MAGNETIC_FIELD, TIME

    # each expected value worked by hand: the largest unit in which the value is at least 1
    assert TIME.readable(2e7, "ns") == "20 ms"
    assert TIME.readable(0.0100794, "s") == "10.0794 ms"
    assert TIME.readable(5e-4, "s") == "500 us"
    assert TIME.readable(2.5, "s") == "2.5 s"
    assert TIME.readable(0.5, "ns") == "0.5 ns"
    assert MAGNETIC_FIELD.readable(0.48, "G") == "48 uT"


def test_the_rate_line_of_nanosecond_stamps_shows_the_step_in_ms(tmp_path, capsys):
    from logtools import run_cli

    n = 300
    rows = [f"{1_772_366_400_000_000_000 + 20_000_000 * k},0,0,1,20,0,-40" for k in range(n)]  # 50 Hz in ns
    (tmp_path / "log.csv").write_text("time_ns,ax,ay,az,mx,my,mz\n" + "\n".join(rows) + "\n")
    code, _, err = run_cli(["orient", tmp_path / "log.csv", "-o", tmp_path / "o.csv", "--lpf", "0.5", "--method",
                            "ecompass", "--axes", "NED", "--accel-sign", "acceleration", "--mag-axes", "x,y,z"],
                           capsys)
    assert code == 0, err
    line = next(ln for ln in err.splitlines() if "Hz from" in ln)
    assert "50.000 Hz from 'time_ns' (median step 20 ms," in line and "e+" not in line, line
