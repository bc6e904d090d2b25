"""The shared clock (readers/clock.py) against values worked out by hand and in exact arithmetic."""

from fractions import Fraction

import numpy as np

from sensorframes.readers.clock import onto


def test_linear_between_readings_and_nan_outside_their_span():
    t = np.array([0.0, 0.5, 1.0, 2.5, 3.0, 4.0])
    stamps = np.array([0.5, 1.5, 3.0])
    values = np.array([[1.0, 10.0], [3.0, 30.0], [0.0, 0.0]])  # rows: readings; columns: axes
    x, y = onto(t, stamps, values)
    # 1.0 lies halfway from 0.5 to 1.5 -> 2; 2.5 lies two thirds from 1.5 to 3.0 -> 3 + (0 - 3) * 2/3 = 1
    np.testing.assert_allclose(x, [np.nan, 1.0, 2.0, 1.0, 0.0, np.nan], equal_nan=True)
    np.testing.assert_allclose(y, [np.nan, 10.0, 20.0, 10.0, 0.0, np.nan], equal_nan=True)


def test_nearest_takes_the_closer_reading_and_the_earlier_on_a_tie():
    t = np.array([-5, 0, 4, 5, 6, 10, 99])
    stamps = np.array([10, 0])  # unsorted: sorted stably first
    (q,) = onto(t, stamps, [np.array([7.0, 3.0])], nearest=True)
    # reading 3.0 at 0, 7.0 at 10; 5 is a tie -> the earlier (3.0); outside the span: the end readings
    assert q.tolist() == [3.0, 3.0, 3.0, 3.0, 7.0, 7.0, 7.0]


def test_epoch_nanoseconds_stay_exact():
    base = 1_700_000_000_000_000_000  # beyond float64's 2**53: differenced in int64 first
    stamps = np.array([base + 1, base + 4], dtype=np.int64)
    t = np.array([base, base + 2, base + 3], dtype=np.int64)
    (v,) = onto(t, stamps, [np.array([0.0, 1.0])])
    expected = [None, Fraction(1, 3), Fraction(2, 3)]
    assert np.isnan(v[0])
    assert [float(e) for e in expected[1:]] == v[1:].tolist()
    # done in float64 directly, the stamps would collapse onto one value and the answer be lost
    assert float(base + 1) == float(base + 4)


def test_no_readings_give_nan():
    (v,) = onto(np.arange(3.0), np.array([]), [np.array([])])
    assert np.isnan(v).all() and len(v) == 3
