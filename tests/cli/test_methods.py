"""``orient --method vqf|vqf-offline|ecompass``, ``--rate``, ``--lpf``: the CLI against the engines called directly.

Expected values never go through the project's adapter: the x-io readings (NWU axes,
acceleration-positive, g, deg/s, uT) are relabelled by hand into the ENU-aligned sensor axes VQF's
earth frame uses (x = E = -W, y = N, z = U), VQF is called directly, and its sensor->ENU quaternion
is turned into the NED (or Windows 8) global->sensor matrix by writing the frames out here.
"""

from __future__ import annotations

import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.log.recording import SAMPLE_ROWS, fixed_rate
from sensorframes.timebase import seconds_since_first

vqf = pytest.importorskip("vqf")

SAMPLE = commands.sample_path()
G = 9.80665
# NED vectors -> ENU vectors (x_e = y_n, y_e = x_n, z_e = -z_n); ENU frames (Android, Windows 8) need none
NED_TO_ENU = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])


def run(args, capsys):
    return run_cli(args, capsys, ecompass=False)


def columns(path):
    t = pacsv.read_csv(str(path))
    return {name: t.column(name).to_numpy() for name in t.column_names}


def enu_readings(c):
    """x-io NWU readings in VQF's ENU-aligned sensor axes and units, written out by hand."""
    g = [c[f"Gyroscope {a} (deg/s)"] for a in "XYZ"]
    a = [c[f"Accelerometer {a} (g)"] for a in "XYZ"]
    m = [c[f"Magnetometer {a} (uT)"] for a in "XYZ"]
    relabel = lambda v: np.stack([-v[1], v[0], v[2]], axis=-1)  # noqa: E731  (E = -W, N, U)
    return (np.ascontiguousarray(relabel(g) * (np.pi / 180.0)), np.ascontiguousarray(relabel(a) * G),
            np.ascontiguousarray(relabel(m)))


def active(q):
    """The active rotation matrix of scalar-first unit quaternions (sensor -> earth for VQF)."""
    w, x, y, z = q.T
    return np.stack([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]).transpose(2, 0, 1)


def expected_matrices(q_vqf, frame):
    """Global->sensor matrices of ``frame`` from VQF's sensor->ENU quaternions.

    VQF: v_enu = A v_s (v_s in the ENU-aligned sensor axes). For an ENU frame that is the frame's
    own sensor axes, so R = A.T; for NED, v_s = C v_ned_sensor and v_enu = C v_ned with C = NED_TO_ENU,
    so R = C.T A.T C.
    """
    A = active(q_vqf)
    Rt = A.transpose(0, 2, 1)
    if frame == "ned":
        return NED_TO_ENU.T @ Rt @ NED_TO_ENU
    return Rt


def output_matrices(path):
    c = columns(path)
    return sf.matrix_from_quaternion(np.stack([c[f"q{k}"] for k in range(4)], axis=-1)), c


@pytest.mark.parametrize("frame", ["ned", "win8"])
@pytest.mark.parametrize("method", ["vqf", "vqf-offline"])
def test_fused_orientation_equals_vqf_called_directly(tmp_path, capsys, frame, method):
    out = tmp_path / "o.csv"
    code, _, err = run(["orient", SAMPLE, "-o", out, "--frame", frame, "--method", method, "--block-size", "50000"],
                       capsys)
    assert code == 0, err
    c = columns(SAMPLE)
    t = c["Time (s)"]
    rate = 1.0 / np.median(np.diff(t))
    gyr, acc, mag = enu_readings(c)
    if method == "vqf":
        q = vqf.VQF(1.0 / rate).updateBatch(gyr, acc, mag)["quat9D"]
    else:
        q = vqf.offlineVQF(gyr, acc, mag, 1.0 / rate)["quat9D"]
    R, got = output_matrices(out)
    np.testing.assert_allclose(R, expected_matrices(q, frame), atol=1e-9)
    assert got["valid"].all() and f"method:          {method}" in err
    assert f"{rate:.3f} Hz from 'Time (s)'" in err and "gyro bias:" in err and "magnetic field:  VQF" in err
    np.testing.assert_array_equal(got["Gyroscope X (deg/s)"], c["Gyroscope X (deg/s)"])  # passed through


def test_gyroscope_logs_fuse_by_default_and_ecompass_on_request(tmp_path, capsys):
    code, _, err = run(["orient", SAMPLE, "-o", tmp_path / "f.csv"], capsys)
    assert code == 0 and "method:          vqf " in err
    code, _, err = run(["orient", SAMPLE, "-o", tmp_path / "e.csv", "--method", "ecompass"], capsys)
    assert code == 0 and "method:          ecompass" in err
    c = columns(SAMPLE)
    a = np.stack([-c["Accelerometer X (g)"], c["Accelerometer Y (g)"], c["Accelerometer Z (g)"]], -1)
    m = np.stack([c["Magnetometer X (uT)"], -c["Magnetometer Y (uT)"], -c["Magnetometer Z (uT)"]], -1)
    R, _ = sf.NED.ecompass(a, m)
    np.testing.assert_allclose(output_matrices(tmp_path / "e.csv")[0], R, atol=1e-9)


def test_streaming_fusion_is_independent_of_the_chunks(tmp_path, capsys):
    for name, block in (("small.csv", "7000"), ("large.csv", "10000000")):
        assert run(["orient", SAMPLE, "-o", tmp_path / name, "-q", "--block-size", block], capsys)[0] == 0
    assert (tmp_path / "small.csv").read_bytes() == (tmp_path / "large.csv").read_bytes()


def plain_log(path, t, rows=400):
    """A plain-layout log of the sample's first rows, with the given time column (None: no column)."""
    c = columns(SAMPLE)
    names = ["ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"]
    src = ["Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)", "Gyroscope X (deg/s)",
           "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)", "Magnetometer X (uT)", "Magnetometer Y (uT)",
           "Magnetometer Z (uT)"]
    data = np.stack([c[s][:rows] for s in src], -1)
    head = (["time"] if t is not None else []) + names
    with open(path, "w") as fh:
        fh.write(",".join(head) + "\n")
        for k in range(rows):
            cells = ([repr(float(t[k]))] if t is not None else []) + [repr(float(v)) for v in data[k]]
            fh.write(",".join(cells) + "\n")
    return path


def test_missing_or_irregular_time_is_refused_naming_rate(tmp_path, capsys):
    flags = ["--axes", "NWU", "--accel-sign", "acceleration", "--gyro-units", "deg/s"]
    code, _, err = run(["orient", plain_log(tmp_path / "none.csv", None), "-o", tmp_path / "o.csv", *flags], capsys)
    assert code == 2 and "--rate HZ" in err
    t = np.cumsum(np.where(np.arange(400) % 10 == 0, 0.05, 0.01))  # every tenth step five times longer
    code, _, err = run(["orient", plain_log(tmp_path / "irr.csv", t), "-o", tmp_path / "o.csv", *flags], capsys)
    assert code == 1 and "irregular" in err and "--rate HZ" in err
    code, _, err = run(["orient", tmp_path / "irr.csv", "-o", tmp_path / "o.csv", *flags, "--rate", "100"], capsys)
    assert code == 0 and "100 Hz (--rate)" in err
    code, _, err = run(["orient", tmp_path / "irr.csv", "-o", tmp_path / "o2.csv", "--axes", "NWU",
                        "--accel-sign", "acceleration", "--rate", "100"], capsys)
    # a plain log's gyroscope units are never assumed: here 4 s of slow motion cannot tell them either
    assert code == 1 and "gyroscope units" in err and "--gyro-units" in err


def test_rate_from_time_reports_jitter_and_refuses_disorder():
    rate, stats = fixed_rate(np.arange(100) * 0.01, "s", "t")
    assert rate == pytest.approx(100.0) and stats.jitter < 1e-9 and stats.steps == 99
    with pytest.raises(ValueError, match="not strictly increasing"):
        fixed_rate(np.array([0.0, 0.01, 0.01, 0.02]), "s", "t")
    ms = np.array([0, 10, 20, 30, 40, 50, 60, 70, 80, 90])
    assert fixed_rate(ms, "ms", "t")[0] == pytest.approx(100.0)
    ns = np.int64(1_700_000_000_000_000_000) + np.arange(5, dtype=np.int64) * 10_000_000
    np.testing.assert_array_equal(seconds_since_first(ns, "ns"), np.arange(5) * 10_000_000 * 1e-9)  # exact


def test_lpf_smooths_the_ecompass_like_the_library_filter(tmp_path, capsys):
    for name, block in (("a.csv", "9000"), ("b.csv", "10000000")):
        code, _, err = run(["orient", SAMPLE, "-o", tmp_path / name, "--method", "ecompass", "--lpf", "0.2",
                            "--block-size", block], capsys)
        assert code == 0, err
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()  # carried across chunks
    c = columns(SAMPLE)
    a = np.stack([-c["Accelerometer X (g)"], c["Accelerometer Y (g)"], c["Accelerometer Z (g)"]], -1)
    m = np.stack([c["Magnetometer X (uT)"], -c["Magnetometer Y (uT)"], -c["Magnetometer Z (uT)"]], -1)
    R, _ = sf.NED.ecompass(a, m)
    dt = float(np.median(np.diff(c["Time (s)"])))
    want, _ = sf.lpf_orientation(sf.quaternion_from_matrix(R), 0.2, dt)
    got = np.stack([columns(tmp_path / "a.csv")[f"q{k}"] for k in range(4)], -1)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert not np.allclose(got, sf.quaternion_from_matrix(R), atol=1e-3)  # it did smooth
    assert run(["orient", SAMPLE, "-o", tmp_path / "c.csv", "--lpf", "0.2"], capsys)[0] == 2  # not with vqf


@pytest.mark.parametrize("method, mag_scale", [("vqf", 1.0), ("vqf-offline", 1.0), ("vqf", 1 / 43.6)],
                         ids=["vqf", "vqf-offline", "vqf-mag-in-no-known-unit"])
def test_a_phone_style_plain_log_fuses_to_the_same_orientation(tmp_path, capsys, method, mag_scale):
    """The sample rewritten as a plain ENU log (m/s², rad/s, acceleration-positive) gives the same NED
    orientation as the x-io original: the conventions are the flags', not guessed. A magnetometer in no
    known unit (here normalised) is fine: the orientation reads only the field's direction."""
    c = columns(SAMPLE)
    gyr, acc, mag = enu_readings(c)  # ENU sensor axes, rad/s, m/s² specific force, uT
    mag = mag * mag_scale
    cols = {"t": c["Time (s)"]}
    for k, a in enumerate("xyz"):
        cols[f"a{a}"], cols[f"g{a}"], cols[f"m{a}"] = acc[:, k], gyr[:, k], mag[:, k]
    src = tmp_path / "phone.csv"
    with open(src, "w") as fh:
        names = list(cols)
        fh.write(",".join(names) + "\n")
        for row in zip(*(cols[n] for n in names)):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    code, _, err = run(["orient", src, "-o", tmp_path / "phone_ned.csv", "--axes", "ENU", "--accel-sign",
                        "acceleration", "--accel-units", "m/s^2", "--gyro-units", "rad/s", "--method", method], capsys)
    assert code == 0, err
    assert run(["orient", SAMPLE, "-o", tmp_path / "xio_ned.csv", "-q", "--method", method], capsys)[0] == 0
    np.testing.assert_allclose(output_matrices(tmp_path / "phone_ned.csv")[0],
                               output_matrices(tmp_path / "xio_ned.csv")[0], atol=1e-9)


def test_the_x_io_recording_fuses_like_vqf_called_directly(tmp_path, capsys, record_property):
    """The whole recording (or, in a plain clone, its committed excerpt), NED, streaming."""
    from conftest import xio_recording

    rec = xio_recording()
    record_property("data", rec.label)
    out = tmp_path / "o.parquet"
    code, _, err = run(["orient", rec.path, "-o", out, "--method", "vqf"], capsys)
    assert code == 0, (rec.label, err)
    import pyarrow.parquet as pq

    t = pq.read_table(out)
    q_cli = np.stack([t.column(f"q{k}").to_numpy() for k in range(4)], -1)
    c = columns(rec.path)
    gyr, acc, mag = enu_readings(c)
    steps = np.diff(c["Time (s)"][:SAMPLE_ROWS])  # the rate as the command line reads it
    q = vqf.VQF(float(np.median(steps))).updateBatch(gyr, acc, mag)["quat9D"]
    np.testing.assert_allclose(sf.matrix_from_quaternion(q_cli), expected_matrices(q, "ned"), atol=1e-9,
                               err_msg=rec.label)
