"""``sensorframes.orient.block``: the optional columns of an orientation table (issue 19).

Expected values are written out here (which columns, where, NaN and False on a row that was not fused) or
come from a whole run compared with the same run in blocks.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import EXCERPT

import sensorframes as sf
from sensorframes.orient.block import (
    ACCELERATION_COLUMNS,
    VQF_STATE_COLUMNS,
    Method,
    OrientSettings,
    OrientState,
    orient_block,
)

pytest.importorskip("vqf")


def test_a_row_that_is_not_fused_has_nan_acceleration_and_bias_and_no_flags():
    rec = sf.read_log(EXCERPT)
    accel_x = rec.conventions.accel.columns[0]
    broken = dict(rec.columns)
    broken[accel_x] = np.array(rec.columns[accel_x], dtype=float)
    broken[accel_x][100] = np.nan
    rec = dataclasses.replace(rec, columns=broken)
    table = rec.orient(method="vqf", linear_acceleration=True, vqf_state=True)
    names = list(table.columns)
    # the orientation, then the acceleration, then VQF's state, then valid
    assert names[-1] == "valid" and names[-13:-1] == [*ACCELERATION_COLUMNS, *VQF_STATE_COLUMNS]
    assert not table["valid"][100] and table["valid"][[99, 101]].all()
    for name in (*ACCELERATION_COLUMNS, *VQF_STATE_COLUMNS[:4]):
        assert np.isnan(table[name][100]) and np.isfinite(table[name][[99, 101]]).all(), name
    assert not table["rest_detected"][100] and not table["mag_dist_detected"][100]


@pytest.mark.parametrize("frame", ["ned", "win8"])
def test_blocks_give_the_whole_runs_columns(frame):
    rec = sf.read_log(EXCERPT)
    settings = OrientSettings(frame=frame, method=Method.VQF, rate_hz=5.0,
                                             linear_acceleration=True, vqf_state=True)
    whole, _ = orient_block(rec.conventions, settings, rec.columns)
    state, parts = OrientState(), []
    for lo, hi in ((0, 150), (150, 151), (151, len(rec))):
        out, state = orient_block(rec.conventions, settings, {k: v[lo:hi] for k, v in rec.columns.items()}, state)
        parts.append(out)
    for name in (*ACCELERATION_COLUMNS, *VQF_STATE_COLUMNS):
        np.testing.assert_array_equal(np.concatenate([p[name] for p in parts]), whole[name], err_msg=name)
    assert state.rest == int(np.count_nonzero(whole["rest_detected"]))


def test_the_ecompass_refuses_both():
    for flag in ("linear_acceleration", "vqf_state"):
        with pytest.raises(ValueError, match=f"{flag}=.*needs gyro-aided fusion"):
            OrientSettings(method=Method.ECOMPASS, **{flag: True})
