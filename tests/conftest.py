"""Shared strategies and helpers for the test suite."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

# A short profile for CI and a long one for fuzzing sessions: HYPOTHESIS_PROFILE=long pytest
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)  # same examples every run
settings.register_profile("long", max_examples=5000, deadline=None)  # random examples, many
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# The project's shared folder beside the repository (the full x-io recording is in its data/), or
# wherever SENSORFRAMES_SHARED points; a plain clone has none and the tests use the committed excerpt.
SHARED = Path(os.environ.get("SENSORFRAMES_SHARED") or Path(__file__).resolve().parents[1].parent / "shared")
EXCERPT = Path(__file__).resolve().parent / "data" / "xio_sensor_data_excerpt.csv"


@dataclasses.dataclass(frozen=True)
class Recording:
    """The x-io recording a test runs on: the full one when present, else the committed excerpt."""

    path: Path
    rows: int
    step: int  # every step-th row of the full recording (1: the full recording itself)
    label: str


def xio_recording() -> Recording:
    """The full x-io recording (13,514 rows, 100 Hz) if ``SHARED/data`` has it, else the committed excerpt
    (every 20th row, 676 rows): the same recording either way, so a plain clone runs every test."""
    full = SHARED / "data" / "xio_sensor_data.csv"
    if full.exists():
        return Recording(full, 13514, 1, "the full x-io recording (SHARED/data/xio_sensor_data.csv, 13514 rows)")
    return Recording(EXCERPT, 676, 20, "the committed excerpt (tests/data/xio_sensor_data_excerpt.csv, 676 rows)")


def pytest_report_header(config):
    return f"x-io recording for the real-data tests: {xio_recording().label}"


def pytest_terminal_summary(terminalreporter):
    # printed under -q too (the header is not): which data the real-data tests ran on
    terminalreporter.write_line(f"x-io recording for the real-data tests: {xio_recording().label}")
    # every skip with its reason, under -q too: a test that could not run here is never silent
    # (README, Development, lists the skips a run can have and why)
    skipped = skip_lines(terminalreporter.stats.get("skipped", []))
    if skipped:
        terminalreporter.write_line(f"skipped here, each with its reason ({sum(n for n, _ in skipped)}):")
        for n, line in skipped:
            terminalreporter.write_line(f"  {line}" + (f" (x{n})" if n > 1 else ""))


def skip_lines(reports) -> list[tuple[int, str]]:
    """(count, "test: reason") for the skipped reports, in the order first seen; parametrized cases of one
    test with one reason are counted together."""
    seen: dict[str, int] = {}
    for rep in reports:
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        reason = reason.removeprefix("Skipped: ")
        test = rep.nodeid.split("[")[0] or (rep.longrepr[0] if isinstance(rep.longrepr, tuple) else "?")
        line = f"{test}: {reason}"
        seen[line] = seen.get(line, 0) + 1
    return [(n, line) for line, n in seen.items()]


def random_rotations(n: int, seed: int = 0) -> np.ndarray:
    """Uniformly random global->sensor matrices (n, 3, 3), built from normalised Gaussian quaternions."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    # the usual active matrix of q, transposed (NOTES convention), written out independently here
    active = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    return active.transpose(0, 2, 1)


unit_quaternions = (
    hnp.arrays(np.float64, 4, elements=st.floats(-1, 1, allow_nan=False, allow_infinity=False))
    .filter(lambda q: np.linalg.norm(q) > 1e-3)
    .map(lambda q: q / np.linalg.norm(q))
)

angles_deg = st.floats(-720, 720, allow_nan=False, allow_infinity=False)
