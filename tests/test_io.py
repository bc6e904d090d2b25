"""Chunked readers and writers, layouts and the per-chunk functions of ``sensorframes.io``.

Expected values come from the standard library ``csv`` module, from SciPy and from the NOTES
examples, never from the code under test.
"""

from __future__ import annotations

import csv
import gzip

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

import sensorframes as sf
from sensorframes import io as sfio

XIO_HEADER = ["Time (s)", "Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)",
              "Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)",
              "Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)"]


def write_csv(path, header, rows, newline="\n"):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator=newline)
        w.writerow(header)
        w.writerows(rows)


def random_rows(n, seed=0):
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(n, 6))
    return [[f"{v:.17g}" for v in row] for row in data]


def read_all(reader, numeric, **kw):
    chunks = list(reader.chunks(numeric, **kw))
    return {c: np.concatenate([ch.columns[c] for ch in chunks]) for c in numeric}, chunks


@pytest.mark.parametrize("block", [64, 333, 4096, 1 << 22])
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_csv_blocks_give_every_row_exactly(tmp_path, block, newline):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(500)
    path = tmp_path / "log.csv"
    write_csv(path, header, rows, newline)
    with sfio.Reader(path, block_bytes=block) as r:
        got, chunks = read_all(r, header)
    expect = np.array([[float(v) for v in row] for row in rows])
    for k, name in enumerate(header):
        np.testing.assert_array_equal(got[name], expect[:, k])
    # chunk line numbers are the file lines of their first rows (header is line 1)
    assert chunks[0].first_line == 2
    assert sum(c.rows for c in chunks) == 500
    starts = np.cumsum([0] + [c.rows for c in chunks])[:-1] + 2
    assert [c.first_line for c in chunks] == list(starts)


def test_gzip_and_parquet_read_like_csv(tmp_path):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(300, seed=1)
    write_csv(tmp_path / "a.csv", header, rows)
    with open(tmp_path / "a.csv", "rb") as src, gzip.open(tmp_path / "a.csv.gz", "wb") as dst:
        dst.write(src.read())
    expect = np.array([[float(v) for v in row] for row in rows])
    pq.write_table(pa.table({h: expect[:, k] for k, h in enumerate(header)}), tmp_path / "a.parquet",
                   row_group_size=70)
    for name in ("a.csv.gz", "a.parquet"):
        with sfio.Reader(tmp_path / name, block_bytes=500, batch_rows=64) as r:
            got, _ = read_all(r, header)
        for k, h in enumerate(header):
            np.testing.assert_array_equal(got[h], expect[:, k])


def test_parquet_nulls_become_nan(tmp_path):
    t = pa.table({"ax": pa.array([1.0, None, 3.0]), "ay": pa.array([1, 2, None], pa.int32())})
    pq.write_table(t, tmp_path / "n.parquet")
    with sfio.Reader(tmp_path / "n.parquet") as r:
        got, _ = read_all(r, ["ax", "ay"])
    np.testing.assert_array_equal(got["ax"], [1.0, np.nan, 3.0])
    np.testing.assert_array_equal(got["ay"], [1.0, 2.0, np.nan])


@pytest.mark.parametrize(
    "cell, ok",
    [("1.5", True), (" 2 ", True), ("nan", True), ("-inf", True), ("1e-3", True), (".5", True),
     ("abc", False), ("", False), ("1_0", False), ("0x10", False), ("__import__('os')", False)],
)
def test_number_grammar_same_in_both_parsers(tmp_path, cell, ok):
    # the same cell in a big block (pyarrow path) and in a block that fails elsewhere (csv path)
    path = tmp_path / "c.csv"
    path.write_text(f"ax,ay\n1,{cell}\n")
    bad = tmp_path / "d.csv"
    bad.write_text(f"ax,ay\n1,{cell}\nx,1\n")
    with sfio.Reader(path) as r:
        if ok:
            got, _ = read_all(r, ["ax", "ay"])
            expect = float(cell)
            assert got["ay"][0] == expect or (np.isnan(expect) and np.isnan(got["ay"][0]))
        else:
            with pytest.raises(sfio.DataError) as exc:
                read_all(r, ["ax", "ay"])
            assert (exc.value.line, exc.value.column) == (2, 2)
    with sfio.Reader(bad) as r:
        with pytest.raises(sfio.DataError) as exc:
            read_all(r, ["ax", "ay"])
        assert (exc.value.line, exc.value.column) == ((3, 1) if ok else (2, 2))


def test_skip_collects_rows_and_keeps_the_rest(tmp_path):
    header = ["ax", "ay", "az", "mx", "my", "mz"]
    rows = random_rows(40, seed=2)
    rows[9] = rows[9][:3]  # missing fields: line 11
    rows[20][4] = "oops"  # text: line 22
    rows[30] = rows[30] + ["7"]  # extra field: line 32
    write_csv(tmp_path / "s.csv", header, rows)
    skipped = []
    with sfio.Reader(tmp_path / "s.csv", block_bytes=256) as r:
        got, _ = read_all(r, header, on_error="skip", on_skip=skipped.append)
    assert [(e.line, e.column) for e in skipped] == [(11, 4), (22, 5), (32, 7)]
    assert skipped[1].column_name == "my"
    good = [row for k, row in enumerate(rows) if k not in (9, 20, 30)]
    np.testing.assert_array_equal(got["ax"], [float(row[0]) for row in good])


def test_empty_header_only_and_missing(tmp_path):
    (tmp_path / "e.csv").write_bytes(b"")
    with pytest.raises(sfio.DataError, match="empty"):
        sfio.Reader(tmp_path / "e.csv")
    (tmp_path / "h.csv").write_text("ax,ay\n")
    with sfio.Reader(tmp_path / "h.csv") as r, pytest.raises(sfio.DataError, match="header only"):
        read_all(r, ["ax"])
    with pytest.raises(sfio.UsageError, match="no such file"):
        sfio.Reader(tmp_path / "missing.csv")


def test_atomic_output_commit_and_abort(tmp_path):
    t = pa.table({"a": np.arange(3.0), "valid": np.array([True, False, True])})
    for name in ("o.csv", "o.csv.gz", "o.parquet"):
        sink = sfio.AtomicOutput(tmp_path / name)
        sink.write(t)
        assert not (tmp_path / name).exists()
        assert len(list(tmp_path.glob(f".{name}.*.part"))) == 1
        sink.commit()
        assert (tmp_path / name).exists() and not list(tmp_path.glob("*.part"))
    assert gzip.open(tmp_path / "o.csv.gz", "rt").read() == (tmp_path / "o.csv").read_text() == (
        "a,valid\n0,true\n1,false\n2,true\n")
    assert pq.read_table(tmp_path / "o.parquet").equals(t)
    with pytest.raises(RuntimeError), sfio.AtomicOutput(tmp_path / "x.csv") as sink:
        sink.write(t)
        raise RuntimeError("boom")
    assert not (tmp_path / "x.csv").exists() and not list(tmp_path.glob("*.part"))


def test_check_output_refusals(tmp_path):
    inp = tmp_path / "in.csv"
    inp.write_text("ax\n1\n")
    with pytest.raises(sfio.UsageError, match="is the input"):
        sfio.check_output(inp, [inp], overwrite=True)
    with pytest.raises(sfio.UsageError, match="is the input"):
        sfio.check_output(tmp_path / "." / "in.csv", [inp], overwrite=True)
    with pytest.raises(sfio.UsageError, match="exists"):
        sfio.check_output(tmp_path / "in.csv", [tmp_path / "other.csv"], overwrite=False)
    with pytest.raises(sfio.UsageError, match="does not exist"):
        sfio.check_output(tmp_path / "nope" / "o.csv", [inp], overwrite=False)
    with pytest.raises(sfio.UsageError, match="does not exist"):
        sfio.check_output(inp / "o.csv", [inp], overwrite=False)


# -- layouts -----------------------------------------------------------------------------------


def test_xio_layout_recognised():
    spec = sfio.orient_layout(XIO_HEADER)
    assert (spec.layout, spec.axes, spec.accel_sign, spec.accel_units, spec.mag_units) == (
        "x-io", "NWU", "acceleration", "g", "uT")
    assert spec.time == "Time (s)" and spec.gyro == tuple(XIO_HEADER[1:4]) and spec.accel == tuple(XIO_HEADER[4:7])
    over = sfio.orient_layout(XIO_HEADER, axes="ned", accel_sign="gravity")
    assert (over.axes, over.accel_sign) == ("NED", "gravity")


@pytest.mark.parametrize("name, axes, sign", [("ned", "NED", "gravity"), ("android", "ENU", "acceleration"),
                                              ("win8", "ENU", "gravity")])
def test_plain_layout_defaults_to_the_output_frame(name, axes, sign):
    spec = sfio.orient_layout(["t", "AX", "ay", "az", "mx", "my", "mz", "gx", "gy", "gz"], frame=name)
    assert (spec.layout, spec.axes, spec.accel_sign, spec.time) == ("plain", axes, sign, "t")
    assert spec.accel == ("AX", "ay", "az") and spec.gyro == ("gx", "gy", "gz")


def test_unknown_layout_lists_columns_and_flags():
    with pytest.raises(sfio.UsageError) as exc:
        sfio.orient_layout(["a", "b", "c"])
    text = str(exc.value)
    for word in ("'a', 'b', 'c'", "--accel", "--mag", "--axes", "--accel-sign"):
        assert word in text
    spec = sfio.orient_layout(["a", "b", "c", "d", "e", "f"], accel="a,b,c", mag="d,e,f", axes="NWU",
                              accel_sign="acceleration")
    assert spec.accel == ("a", "b", "c") and spec.layout == "columns"
    with pytest.raises(sfio.UsageError, match="3 comma-separated"):
        sfio.orient_layout(["a", "b"], accel="a,b", mag="a,b,c")


# -- per-chunk functions -------------------------------------------------------------------------


def test_orient_chunk_units_and_degenerate_rows():
    spec = sfio.orient_layout(["ax", "ay", "az", "mx", "my", "mz"], accel_units="m/s^2", mag_units="nT")
    g = sfio.STANDARD_GRAVITY
    # flat, pointing north (NED gravity-positive: z = +1 g; field north and down), then free fall
    cols = {"ax": np.array([0.0, 0.0]), "ay": np.array([0.0, 0.0]), "az": np.array([g, 0.0]),
            "mx": np.array([20000.0, 20000.0]), "my": np.array([0.0, 0.0]), "mz": np.array([40000.0, 40000.0])}
    out, _ = sfio.orient_chunk(spec, cols)
    assert list(out) == list(sfio.ORIENT_COLUMNS)
    np.testing.assert_allclose([out[k][0] for k in ("roll", "pitch", "compass", "tilt")], 0, atol=1e-12)
    np.testing.assert_allclose(out["inclination"][0], np.degrees(np.arctan2(2, 1)), rtol=1e-12)
    np.testing.assert_allclose([out[f"q{k}"][0] for k in range(4)], [1, 0, 0, 0], atol=1e-12)
    assert out["valid"].tolist() == [True, False]
    assert all(np.isnan(out[k][1]) for k in sfio.ORIENT_COLUMNS[:-1])


def _table(**cols):
    return {k: np.asarray(v, dtype=float) for k, v in cols.items()}


def test_convert_chunk_notes_example():
    # NOTES: NED (roll 0, pitch 10, yaw 30) is Android (0, -10, 30) and Windows 8 (0, 10, 330, compass 30)
    cols = _table(roll=[0.0], pitch=[10.0], yaw=[30.0])
    for conv, expect in (("android", (0, -10, 30, 30)), ("win8", (0, 10, 330, 30)), ("ned", (0, 10, 30, 30))):
        spec = sfio.convert_layout(list(cols), dst_convention=conv)
        out, _ = sfio.convert_chunk(spec, cols)
        np.testing.assert_allclose([out[k][0] for k in ("roll", "pitch", "yaw", "compass")], expect, atol=1e-9)


def test_convert_chunk_scipy_and_transposed_conventions():
    rng = np.random.default_rng(5)
    rot = Rotation.random(50, random_state=rng)
    xyzw = rot.as_quat()
    cols = _table(qx=xyzw[:, 0], qy=xyzw[:, 1], qz=xyzw[:, 2], qw=xyzw[:, 3])
    # scipy (active, scalar last) -> NED matrix: R = active.T (NOTES)
    spec = sfio.convert_layout(list(cols), src_convention="scipy", dst_repr="matrix", dst_convention="ned")
    out, _ = sfio.convert_chunk(spec, cols)
    R = np.stack([out[c] for c in sfio.MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(R, np.swapaxes(rot.as_matrix(), 1, 2), atol=1e-12)
    # NED -> Android SensorManager matrix is the transpose of P R P.T (P the ENU relabelling)
    P = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]])
    mcols = {c: R.reshape(-1, 9)[:, k] for k, c in enumerate(sfio.MATRIX_COLUMNS)}
    spec = sfio.convert_layout(list(mcols), dst_repr="matrix", dst_convention="android-sm")
    out, _ = sfio.convert_chunk(spec, mcols)
    got = np.stack([out[c] for c in sfio.MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, np.swapaxes(P @ R @ P.T, 1, 2), atol=1e-12)
    # back to scipy quaternion, xyzw: same rotation (up to sign)
    spec = sfio.convert_layout(list(mcols), dst_repr="quaternion", dst_convention="scipy", dst_order="xyzw")
    out, _ = sfio.convert_chunk(spec, mcols)
    q = np.stack([out[c] for c in ("qx", "qy", "qz", "qw")], axis=-1)
    np.testing.assert_allclose(np.abs(np.sum(q * xyzw, axis=1)), 1.0, atol=1e-12)
    with pytest.raises(sfio.UsageError, match="Euler"):
        sfio.convert_layout(list(mcols), dst_repr="euler", dst_convention="scipy")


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
    spec = sfio.convert_layout(list(cols), src_convention="android-sm", dst_repr="matrix")
    assert spec.dst_convention == "android-sm"
    out, _ = sfio.convert_chunk(spec, cols)
    got = np.stack([out[c] for c in sfio.MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, M, atol=1e-12)
    # and the Android-frame global->sensor matrix is its transpose (NOTES)
    spec = sfio.convert_layout(list(cols), src_convention="android-sm", dst_repr="matrix", dst_convention="android")
    out, _ = sfio.convert_chunk(spec, cols)
    got = np.stack([out[c] for c in sfio.MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
    np.testing.assert_allclose(got, np.swapaxes(M, 1, 2), atol=1e-12)


def test_convert_layout_detection():
    names = ["Time (s)", "roll", "pitch", "yaw", "q0", "q1", "q2", "q3", "valid"]
    spec = sfio.convert_layout(names)
    assert spec.src_repr == "quaternion" and spec.passthrough == ("Time (s)",)
    assert sfio.convert_layout(names, src_repr="euler").src_columns == ("roll", "pitch", "yaw")
    with pytest.raises(sfio.UsageError, match="no orientation columns"):
        sfio.convert_layout(["a", "b"])


def test_summary_merges_like_one_run():
    rng = np.random.default_rng(3)
    compass = rng.uniform(0, 360, 100)
    incl = rng.uniform(60, 70, 100)
    valid = rng.uniform(size=100) > 0.1
    whole = sfio.Summary()
    whole.update({"compass": compass, "inclination": incl, "valid": valid})
    parts = sfio.Summary()
    for s in (slice(0, 37), slice(37, 100)):
        p = sfio.Summary()
        p.update({"compass": compass[s], "inclination": incl[s], "valid": valid[s]})
        parts.merge(p)
    assert (parts.rows, parts.invalid, parts.incl_min, parts.incl_max) == (100, int((~valid).sum()),
                                                                           incl[valid].min(), incl[valid].max())
    np.testing.assert_allclose(parts.incl_sum, incl[valid].sum())
    np.testing.assert_allclose(parts.heading_sin, whole.heading_sin)
    assert sf.NED.name == "ned"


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
    for conv in sfio.CONVENTIONS:
        spec = sfio.convert_layout(list(start), dst_repr="matrix", dst_convention=conv)
        out, _ = sfio.convert_chunk(spec, start)
        M = np.stack([out[c] for c in sfio.MATRIX_COLUMNS], axis=-1).reshape(-1, 3, 3)
        np.testing.assert_allclose(M, expect_matrix[conv], atol=1e-12, err_msg=conv)
        for rep in ("quaternion", "matrix") + (("euler",) if conv in ("ned", "android", "win8") else ()):
            for order in ("wxyz", "xyzw"):
                spec = sfio.convert_layout(list(start), dst_repr=rep, dst_convention=conv, dst_order=order)
                mid, _ = sfio.convert_chunk(spec, start)
                back_spec = sfio.convert_layout(list(mid), src_convention=conv, src_repr=rep, dst_repr="quaternion",
                                                dst_convention="ned")
                assert back_spec.src_repr == rep
                back, _ = sfio.convert_chunk(back_spec, mid)
                qb = np.stack([back[f"q{k}"] for k in range(4)], axis=-1)
                np.testing.assert_allclose(qb, q, atol=1e-9, err_msg=f"{conv} {rep} {order}")
