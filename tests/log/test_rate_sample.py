"""The sample rate is read from the first 200,000 rows of the time column (README, "Moving devices"), in
the library and the command line alike: a step going backwards is seen at row 200,000 and not after."""

from __future__ import annotations

import numpy as np
import pytest

from sensorframes.log.recording import fixed_rate

README_ROWS = 200_000


def stamps(backwards_at: int | None, rows: int = README_ROWS + 50) -> np.ndarray:
    """100 Hz time stamps in s; with the stamp of row ``backwards_at`` (0-based) earlier than the one before."""
    t = np.arange(rows) * 0.01
    if backwards_at is not None:
        t[backwards_at] = t[backwards_at - 1] - 0.005
    return t


def test_a_fixed_rate_is_read_in_hz():
    rate, stats = fixed_rate(stamps(None), "s", "t")
    assert rate == pytest.approx(100.0, rel=1e-9) and stats.steps == README_ROWS - 1


def test_a_backward_step_within_the_first_200000_rows_is_refused():
    with pytest.raises(ValueError, match="goes backwards at data row 200000"):
        fixed_rate(stamps(README_ROWS - 1), "s", "t")  # the 200,000th row


def test_rows_after_the_first_200000_are_not_read_for_the_rate():
    rate, _ = fixed_rate(stamps(README_ROWS), "s", "t")  # the 200,001st row goes backwards: not read
    assert rate == pytest.approx(100.0, rel=1e-9)
