"""The writers' rows: exact integer times, and the registry by name and suffix (NumPy only on import)."""

import subprocess
import sys

import numpy as np
import pytest

from sensorframes import writers
from sensorframes.writers.rows import time_ns


def test_integer_stamps_are_exact_and_floats_round_to_the_nanosecond():
    epoch_ns = np.array([1_700_000_000_123_456_789, 1_700_000_000_133_456_789], dtype=np.int64)
    assert time_ns(epoch_ns, "ns").tolist() == epoch_ns.tolist()  # beyond float64's 2**53: kept exact
    assert time_ns(np.array([1_700_000_000_123_456], dtype=np.int64), "us").tolist() == [1_700_000_000_123_456_000]
    assert time_ns(np.array([0.0, 0.010078907, 30.06886721]), "s").tolist() == [0, 10_078_907, 30_068_867_210]
    assert time_ns(np.array([1.5, 2.25]), "ms").tolist() == [1_500_000, 2_250_000]
    with pytest.raises(ValueError, match="time stamp"):
        time_ns(np.array([0.0, np.nan]), "s")


def test_registry_by_name_and_suffix():
    assert writers.writer_for_suffix("a/b/Flight.MCAP") is writers.McapWriter
    assert writers.writer_for_suffix("out.csv") is None and writers.writer_for_suffix("bag") is None
    assert writers.writer_named("ros2bag") is writers.Ros2BagWriter
    with pytest.raises(ValueError, match="mcap, ros2bag"):
        writers.writer_named("rosbag1")


def test_importing_the_writers_imports_numpy_only():
    code = ("import sys, sensorframes.writers; "
            "print(sorted(m for m in ('mcap', 'rosbags', 'pyarrow', 'scipy') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
