"""Tests of ``sensorframes.cli.convert``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sensorframes.cli.convert import MATRIX_COLUMNS, convention_names, convert_chunk, convert_layout
from sensorframes.errors import UsageError


def _table(**cols):
    return {k: np.asarray(v, dtype=float) for k, v in cols.items()}


def test_convert_chunk_notes_example():
    # NOTES: NED (roll 0, pitch 10, yaw 30) is Android (0, -10, 30) and Windows 8 (0, 10, 330, compass 30)
    cols = _table(roll=[0.0], pitch=[10.0], yaw=[30.0])
    for conv, expect in (("android", (0, -10, 30, 30)), ("win8", (0, 10, 330, 30)), ("ned", (0, 10, 30, 30))):
        spec = convert_layout(list(cols), dst_convention=conv)
        out, _ = convert_chunk(spec, cols)
        np.testing.assert_allclose([out[k][0] for k in ("roll", "pitch", "yaw", "compass")], expect, atol=1e-9)


def test_convert_chunk_scipy_and_transposed_conventions():
    rng = np.random.default_rng(5)
    rot = Rotation.random(50, random_state=rng)
    xyzw = rot.as_quat()
    cols = _table(qx=xyzw[:, 0], qy=xyzw[:, 1], qz=xyzw[:, 2], qw=xyzw[:, 3])
    # scipy (active, scalar last) -> NED matrix: R = active.T (NOTES)
    spec = convert_layout(list(cols), src_convention="scipy", dst_repr="matrix", dst_convention="ned")
    out, _ = convert_chunk(spec, cols)
    R = np.stack([out[c] for c in MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(R, np.swapaxes(rot.as_matrix(), 1, 2), atol=1e-12)
    # NED -> Android SensorManager matrix is the transpose of P R P.T (P the ENU relabelling)
    P = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])
    mcols = {c: R.reshape(-1, 9)[:, k] for k, c in enumerate(MATRIX_COLUMNS)}
    spec = convert_layout(list(mcols), dst_repr="matrix", dst_convention="android-sm")
    out, _ = convert_chunk(spec, mcols)
    got = np.stack([out[c] for c in MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, np.swapaxes(P @ R @ P.T, 1, 2), atol=1e-12)
    # back to scipy quaternion, xyzw: same rotation (up to sign)
    spec = convert_layout(list(mcols), dst_repr="quaternion", dst_convention="scipy", dst_order="xyzw")
    out, _ = convert_chunk(spec, mcols)
    q = np.stack([out[c] for c in ("qx", "qy", "qz", "qw")], axis=-1)
    np.testing.assert_allclose(np.abs(np.sum(q * xyzw, axis=1)), 1.0, atol=1e-12)
    with pytest.raises(UsageError, match="Euler"):
        convert_layout(list(mcols), dst_repr="euler", dst_convention="scipy")


def test_convert_chunk_android_rotation_vector():
    # Android: the rotation-vector quaternion's matrix, by Android's own formula, is device->world
    rng = np.random.default_rng(6)
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    M = np.stack([[1 - 2 * y * y - 2 * z * z, 2 * x * y - 2 * z * w, 2 * x * z + 2 * y * w],
                  [2 * x * y + 2 * z * w, 1 - 2 * x * x - 2 * z * z, 2 * y * z - 2 * x * w],
                  [2 * x * z - 2 * y * w, 2 * y * z + 2 * x * w, 1 - 2 * x * x - 2 * y * y]]).transpose(2, 0, 1)
    cols = _table(qw=w, qx=x, qy=y, qz=z)
    spec = convert_layout(list(cols), src_convention="android-sm", dst_repr="matrix")
    assert spec.dst_convention == "android-sm"
    out, _ = convert_chunk(spec, cols)
    got = np.stack([out[c] for c in MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, M, atol=1e-12)
    # and the Android-frame global->sensor matrix is its transpose (NOTES)
    spec = convert_layout(list(cols), src_convention="android-sm", dst_repr="matrix", dst_convention="android")
    out, _ = convert_chunk(spec, cols)
    got = np.stack([out[c] for c in MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, np.swapaxes(M, 1, 2), atol=1e-12)


def test_convert_layout_detection():
    names = ["Time (s)", "roll", "pitch", "yaw", "q0", "q1", "q2", "q3", "valid"]
    spec = convert_layout(names)
    assert spec.src_repr == "quaternion" and spec.passthrough == ("Time (s)",)
    assert convert_layout(names, src_repr="euler").src_columns == ("roll", "pitch", "yaw")
    with pytest.raises(UsageError, match="no orientation columns"):
        convert_layout(["a", "b"])



def test_convert_round_trips_through_every_convention():
    rng = np.random.default_rng(8)
    q = rng.normal(size=(30, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    start = _table(q0=q[:, 0], q1=q[:, 1], q2=q[:, 2], q3=q[:, 3])
    P = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])
    R_ned = np.stack([  # NOTES quaternion -> matrix rule, written out
        [2 * q[:, 0] ** 2 + 2 * q[:, 1] ** 2 - 1, 2 * (q[:, 1] * q[:, 2] + q[:, 0] * q[:, 3]),
         2 * (q[:, 1] * q[:, 3] - q[:, 0] * q[:, 2])],
        [2 * (q[:, 1] * q[:, 2] - q[:, 0] * q[:, 3]), 2 * q[:, 0] ** 2 + 2 * q[:, 2] ** 2 - 1,
         2 * (q[:, 2] * q[:, 3] + q[:, 0] * q[:, 1])],
        [2 * (q[:, 1] * q[:, 3] + q[:, 0] * q[:, 2]), 2 * (q[:, 2] * q[:, 3] - q[:, 0] * q[:, 1]),
         2 * q[:, 0] ** 2 + 2 * q[:, 3] ** 2 - 1],
    ]).transpose(2, 0, 1)
    expect_matrix = {"ned": R_ned, "android": P @ R_ned @ P.T, "win8": P @ R_ned @ P.T,
                     "android-sm": np.swapaxes(P @ R_ned @ P.T, 1, 2), "windows": np.swapaxes(P @ R_ned @ P.T, 1, 2),
                     "scipy": np.swapaxes(R_ned, 1, 2)}
    for conv in convention_names():
        spec = convert_layout(list(start), dst_repr="matrix", dst_convention=conv)
        out, _ = convert_chunk(spec, start)
        M = np.stack([out[c] for c in MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
        np.testing.assert_allclose(M, expect_matrix[conv], atol=1e-12, err_msg=conv)
        for rep in ("quaternion", "matrix") + (("euler",) if conv in ("ned", "android", "win8") else ()):
            for order in ("wxyz", "xyzw"):
                spec = convert_layout(list(start), dst_repr=rep, dst_convention=conv, dst_order=order)
                mid, _ = convert_chunk(spec, start)
                back_spec = convert_layout(list(mid), src_convention=conv, src_repr=rep, dst_repr="quaternion",
                                                dst_convention="ned")
                assert back_spec.src_repr == rep
                back, _ = convert_chunk(back_spec, mid)
                qb = np.stack([back[f"q{k}"] for k in range(4)], axis=-1)
                np.testing.assert_allclose(qb, q, atol=1e-9, err_msg=f"{conv} {rep} {order}")


def test_case_variant_orientation_columns_are_refused():
    with pytest.raises(UsageError, match="'q0' and 'Q0' differ only in case"):
        convert_layout(["t", "q0", "q1", "q2", "q3", "Q0"])
    spec = convert_layout(["t", "q0", "q1", "q2", "q3", "Q0"][:5] + ["x"], columns="q0,q1,q2,q3")
    assert spec.src_columns == ("q0", "q1", "q2", "q3")
