"""The comparison core on rotations built with known errors: a tilt of known size about a horizontal
axis, a heading offset across the +-180 deg seam, a burst at a known time, still and moving rows.

Expected values: the errors the rotations were built with (SciPy's ``Rotation`` builds them; the
project's quaternion is SciPy's sensor->earth quaternion with the scalar moved first).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from sensorframes.orient.compare import HeadingOffset, compare_orientations

Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
OFFSET = HeadingOffset("same north", "test")


def _project(r: Rotation) -> np.ndarray:
    return r.as_quat()[:, [3, 0, 1, 2]]


def _ours(n: int) -> Rotation:
    rng = np.random.default_rng(3)
    yaw = rng.uniform(-180, 180, n)
    pitch = rng.uniform(-40, 40, n)
    roll = rng.uniform(-60, 60, n)
    return Rotation.from_euler("ZYX", np.stack([yaw, pitch, roll], -1), degrees=True)


def test_a_known_tilt_and_heading_offset_across_the_seam():
    n = 600
    ours = _ours(n)
    t = np.arange(n) / 20.0  # 30 s
    tilt = np.where((t >= 12) & (t < 14), 5.0, 1.0)  # a burst of 5 deg from 12 to 14 s
    # the device: ours turned about the earth's vertical by 179 deg +- 2 (across the seam), then tilted
    # about the earth's north: its vertical is off by exactly `tilt`, its heading by the turn (to first order)
    turn = 179.0 + 2.0 * np.sign(np.sin(t))
    device = (Rotation.from_rotvec(np.radians(tilt)[:, None] * [1.0, 0, 0])
              * Rotation.from_rotvec(np.radians(turn)[:, None] * [0, 0, 1.0]) * ours)
    still = t > 20
    c = compare_orientations(_project(ours), _project(device), t + 100.0, still, reference="test", offset=OFFSET)
    assert c.rows_compared == n
    assert np.allclose(c.tilt_deg, tilt, atol=1e-9)
    assert c.whole.tilt_rmse_deg == pytest.approx(np.sqrt(np.mean(tilt**2)), abs=1e-9)
    assert c.whole.tilt_median_deg == pytest.approx(1.0, abs=1e-9)
    assert c.heading_offset_deg == pytest.approx(179.0 + 2.0 * np.mean(np.sign(np.sin(t))), abs=0.5)
    assert 103.99 < c.worst_tilt.start_s < 112.01  # on the clock given: a window holding the whole burst (4-12 s)
    assert c.worst_tilt.rmse_deg == pytest.approx(np.sqrt((2 * 25 + 8 * 1) / 10), abs=1e-6)
    assert c.stretches["still"].rows == int(still.sum())
    assert c.stretches["still"].tilt_rmse_deg == pytest.approx(1.0, abs=1e-9)
    found = json.loads(c.to_json())
    for key in ("reference", "rows_compared", "tilt_rmse_deg", "tilt_median_deg", "tilt_p95_deg", "heading_rmse_deg",
                "heading_offset_deg", "heading_rmse_after_offset_deg", "worst_window"):
        assert key in found


def test_the_same_rotation_any_sign_and_rows_left_out():
    n = 50
    ours = _project(_ours(n))
    device = -ours * 3.0  # the same orientations: q and -q, any norm
    device[7] = np.nan
    c = compare_orientations(ours, device, np.arange(n) * 0.1, reference="test", offset=OFFSET)
    assert c.rows_compared == n - 1
    assert c.whole.tilt_rmse_deg < 1e-5 and abs(c.heading_offset_deg) < 1e-5
    assert c.stretches == {}
    assert c.worst_tilt.seconds == pytest.approx(4.9)  # shorter than 10 s: the whole log
    with pytest.raises(ValueError, match=r"\(n, 4\)"):
        compare_orientations(ours[:, :3], device[:, :3], np.arange(n), reference="x", offset=OFFSET)
