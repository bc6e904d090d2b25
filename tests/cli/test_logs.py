"""Real logs in (issue 12): the layouts people export, ``inspect``, and ``orient`` refusing to guess.

Expected values are derived independently: the example files in ``tests/data/layouts`` were written
from the committed x-io excerpt in each layout's documented format (units, sign, axes, clock), so
the readings they must give back are the excerpt's, converted here with the unit factors written out;
the orientation they must give is computed here with the public library from those readings and the
layout's documented convention. Rewritten logs are made in the test from the excerpt.
"""

from __future__ import annotations

import csv
import json
import struct
import zipfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.readers.read import Reader

ROOT = Path(__file__).resolve().parents[2]
LAYOUTS = ROOT / "tests" / "data" / "layouts"
EXCERPT = ROOT / "tests" / "data" / "xio_sensor_data_excerpt.csv"
G0 = 9.80665
T0 = 1_700_000_000_000_000_000
N_EXAMPLE = 150  # rows of the excerpt in each example file
BRISTOL = "51.45,-2.59"  # any place in the northern magnetic hemisphere (the recording's dip is positive)


def run(args, capsys):
    return run_cli(args, capsys, ecompass=True)


def excerpt(n: int | None = None) -> dict:
    with open(EXCERPT, newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    d = np.array([[float(v) for v in r] for r in rows[:n]])
    return {"t": d[:, 0], "gyro": d[:, 1:4], "accel": d[:, 4:7], "mag": d[:, 7:10]}


def expected_angles(accel_g, mag_ut, axes: str, sign: str, frame=sf.NED):
    """roll, pitch, compass (deg) by the public library, from readings in g and uT."""
    a = sf.convert_vector(accel_g, axes, frame, "accelerometer", src_sign=sign)
    m = sf.convert_vector(mag_ut, axes, frame, "magnetometer")
    R, _ = frame.ecompass(a, m)
    ang = frame.angles(R)
    return np.stack([ang.roll, ang.pitch, ang.compass], axis=-1)


def output_angles(path) -> np.ndarray:
    t = pq.read_table(path) if str(path).endswith(".parquet") else pacsv.read_csv(path)
    return np.stack([t.column(k).to_numpy() for k in ("roll", "pitch", "compass")], axis=-1)


def assert_angles(got, want, atol=1e-6):
    d = got - want
    d[:, 2] = (d[:, 2] + 180) % 360 - 180
    ok = np.isfinite(want).all(axis=1)
    assert np.isfinite(got[ok]).all()
    np.testing.assert_allclose(d[ok], 0, atol=atol)


# -- layouts on their example files ------------------------------------------------------------


def test_sensor_logger_folder_is_merged_on_the_accelerometer_clock(tmp_path, capsys):
    ex = excerpt(N_EXAMPLE)
    ns = T0 + np.round(ex["t"] * 1e9).astype(np.int64)
    with Reader(LAYOUTS / "sensor_logger") as r:
        names = r.names
        cols = {}
        for ch in r.chunks([n for n in names if "(" in n], ["time"]):
            for k, v in ch.columns.items():
                cols.setdefault(k, []).append(np.asarray(v))
        notes = r.notes
    cols = {k: np.concatenate(v) for k, v in cols.items()}
    assert cols["time"].dtype == np.int64 and np.array_equal(cols["time"], ns)
    np.testing.assert_allclose(np.stack([cols[f"TotalAcceleration {c} (m/s^2)"] for c in "xyz"], -1),
                               ex["accel"] * G0, rtol=1e-15)
    # the gyroscope was logged 3 ms later: interpolated back onto the accelerometer's clock
    want = np.interp(ex["t"], ex["t"] + 0.003, np.radians(ex["gyro"][:, 0]), left=np.nan)
    np.testing.assert_allclose(cols["Gyroscope x (rad/s)"], want, rtol=1e-9, atol=1e-12)
    # the magnetometer at half the rate: every even row exact, the odd ones on the line between their neighbours
    np.testing.assert_allclose(cols["Magnetometer y (uT)"][::2], ex["mag"][::2, 1], rtol=1e-12)
    t, m = ex["t"], ex["mag"][:, 1]
    w = (t[1:-1:2] - t[:-2:2]) / (t[2::2] - t[:-2:2])
    np.testing.assert_allclose(cols["Magnetometer y (uT)"][1:-1:2], m[:-2:2] + w * (m[2::2] - m[:-2:2]), rtol=1e-9)
    assert np.isnan(cols["Magnetometer y (uT)"][-1])  # after the magnetometer's last sample: missing, not made up
    assert any("interpolated" in n for n in notes)
    code, _, err = run(["orient", LAYOUTS / "sensor_logger", "-o", tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    assert "interpolated" in err and "accelerometer sign told from the data: acceleration" in err
    mag = np.stack([cols[f"Magnetometer {c} (uT)"] for c in "xyz"], -1)
    assert_angles(output_angles(tmp_path / "o.parquet"), expected_angles(ex["accel"], mag, "ENU", "acceleration"))
    assert pq.read_table(tmp_path / "o.parquet").column("time").to_pylist() == ns.tolist()


def _ios_zip(path: Path, with_gravity: bool = True) -> Path:
    """The example as iOS writes it: Accelerometer.csv without gravity and Gravity.csv, zipped in a folder."""
    total = list(csv.reader(open(LAYOUTS / "sensor_logger" / "TotalAcceleration.csv", newline="")))
    grav = [total[0]] + [r[:2] + [repr(float(v) * 0.75) for v in r[2:]] for r in total[1:]]
    user = [total[0]] + [r[:2] + [repr(float(v) - float(g)) for v, g in zip(r[2:], gr[2:])]
                         for r, gr in zip(total[1:], grav[1:])]
    with zipfile.ZipFile(path, "w") as zf:
        for name, rows in (("Accelerometer.csv", user), ("Gravity.csv", grav)):
            if name == "Gravity.csv" and not with_gravity:
                continue
            zf.writestr(f"2023-11-14_22-13-40/{name}", "".join(",".join(r) + "\n" for r in rows))
        for name in ("Gyroscope.csv", "Magnetometer.csv"):
            zf.write(LAYOUTS / "sensor_logger" / name, f"2023-11-14_22-13-40/{name}")
    return path


def test_sensor_logger_zip_ios_files_and_the_refusals(tmp_path, capsys):
    z = _ios_zip(tmp_path / "rec.zip")
    # no Location.csv: the sign rests on an assumed hemisphere, so orient refuses and names the flag
    code, _, err = run(["orient", z, "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "--accel-sign" in err and "Traceback" not in err and not (tmp_path / "o.csv").exists()
    code, _, err = run(["orient", z, "-o", tmp_path / "o.csv", "--accel-sign", "acceleration"], capsys)
    assert code == 0, err
    assert "Accelerometer.csv + Gravity.csv" in err
    run(["orient", LAYOUTS / "sensor_logger", "-o", tmp_path / "folder.csv"], capsys)
    assert_angles(output_angles(tmp_path / "o.csv"), output_angles(tmp_path / "folder.csv"), atol=1e-9)
    code, _, err = run(["orient", _ios_zip(tmp_path / "nog.zip", False), "-o", tmp_path / "n.csv"], capsys)
    assert code == 1 and "excludes gravity" in err
    (tmp_path / "empty").mkdir()
    code, _, err = run(["orient", tmp_path / "empty", "-o", tmp_path / "e.csv"], capsys)
    assert code == 2 and "not a Sensor Logger export" in err


def test_phyphox_tab_separated_units_from_the_names(tmp_path, capsys):
    ex = excerpt(N_EXAMPLE)
    with Reader(LAYOUTS / "phyphox.csv") as r:
        assert r.delimiter == "\t" and r.names[7] == "Magnetic field x (µT)"
    code, _, err = run(["orient", LAYOUTS / "phyphox.csv", "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "--accel-sign" in err  # the sign is not implied by phyphox, and the place is unknown
    code, _, err = run(["orient", LAYOUTS / "phyphox.csv", "--accel-sign", "acceleration", "-o", tmp_path / "o.csv"],
                       capsys)
    assert code == 0, err
    assert "phyphox layout, axes ENU" in err and "in m/s^2" in err
    assert_angles(output_angles(tmp_path / "o.csv"), expected_angles(ex["accel"], ex["mag"], "ENU", "acceleration"))


def test_sensorlog_is_gravity_positive_in_g_with_text_times(tmp_path, capsys):
    ex = excerpt(N_EXAMPLE)
    code, _, err = run(["orient", LAYOUTS / "sensorlog.csv", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert "sensorlog layout, axes ENU, accelerometer gravity-positive in g" in err
    # the file holds -a (Core Motion: flat, screen up, z reads -1 g)
    assert_angles(output_angles(tmp_path / "o.csv"), expected_angles(-ex["accel"], ex["mag"], "ENU", "gravity"))
    # an ISO-8601 column passes through as the text it is
    with open(LAYOUTS / "sensorlog.csv", newline="") as fh:
        text = [r[0] for r in list(csv.reader(fh))[1:]]
    with Reader(LAYOUTS / "sensorlog.csv", block_bytes=2000) as r:
        got = [v for ch in r.chunks(["gyroRotationX(rad/s)"], ["loggingTime(txt)"])
               for v in ch.columns["loggingTime(txt)"].to_pylist()]
    assert got == text


def test_named_layout_semicolons_integer_ns_and_an_empty_cell(tmp_path, capsys):
    with open(LAYOUTS / "named.csv", newline="") as fh:
        rows = list(csv.reader(fh, delimiter=";"))[1:]
    ns = [int(r[0]) for r in rows]
    code, _, err = run(["orient", LAYOUTS / "named.csv", "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "--mag-axes" in err and "--accel-sign" in err and "--accel-units" not in err
    assert "--axes" in err  # one refusal names everything missing, the device's axes too
    for out in ("o.csv", "o.parquet"):
        code, _, err = run(["orient", LAYOUTS / "named.csv", "--axes", "ENU", "--accel-sign", "acceleration",
                            "--mag-axes", "x,y,z", "-o", tmp_path / out], capsys)
        assert code == 0, err
        assert "accelerometer units told from the data: m/s^2" in err
        t = pq.read_table(tmp_path / out) if out.endswith("parquet") else pacsv.read_csv(tmp_path / out)
        assert t.schema.field("time_ns").type == pa.int64() and t.column("time_ns").to_pylist() == ns
        valid = t.column("valid").to_pylist()
        assert valid[10] is False and sum(valid) == len(rows) - 1  # the row with an empty cell is kept, invalid
    with open(tmp_path / "o.csv") as fh:  # the text itself: the integers as written
        assert [line.split(",")[0] for line in fh.read().splitlines()[1:]] == [r[0] for r in rows]


def _ulog_message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: Path, t_us, gyro, accel, mag_t_us, mag_ga) -> None:
    """A minimal ULog file by the PX4 format spec: header, flag bits, formats, subscriptions, data."""
    out = b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0)
    out += _ulog_message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    out += _ulog_message(b"F", b"sensor_combined:uint64_t timestamp;float[3] gyro_rad;float[3] accelerometer_m_s2;")
    out += _ulog_message(b"F", b"vehicle_magnetometer:uint64_t timestamp;float[3] magnetometer_ga;")
    out += _ulog_message(b"A", struct.pack("<BH", 0, 0) + b"sensor_combined")
    out += _ulog_message(b"A", struct.pack("<BH", 0, 1) + b"vehicle_magnetometer")
    rows = [(int(t), 0, struct.pack("<Q6f", int(t), *g, *a)) for t, g, a in zip(t_us, gyro, accel)]
    rows += [(int(t), 1, struct.pack("<Q3f", int(t), *m)) for t, m in zip(mag_t_us, mag_ga)]
    for _, mid, data in sorted(rows, key=lambda r: (r[0], r[1])):
        out += _ulog_message(b"D", struct.pack("<H", mid) + data)
    path.write_bytes(out)


def test_px4_ulog_frd_specific_force_gauss_microseconds(tmp_path, capsys):
    pytest.importorskip("pyulog")
    ex = excerpt(N_EXAMPLE)
    t_us = 5_000_000 + np.round(ex["t"] * 1e6).astype(np.int64)
    acc = (ex["accel"] * G0).astype(np.float32)
    mag = (ex["mag"] / 100.0).astype(np.float32)  # uT -> gauss
    write_ulog(tmp_path / "flight.ulg", t_us, np.radians(ex["gyro"]).astype(np.float32), acc, t_us, mag)
    code, _, err = run(["orient", tmp_path / "flight.ulg", "-o", tmp_path / "o.parquet"], capsys)
    assert code == 0, err
    assert "px4 layout, axes NED, accelerometer acceleration-positive in m/s^2, magnetometer in G" in err
    want = expected_angles(acc.astype(float) / G0, mag.astype(float) * 100.0, "NED", "acceleration")
    assert_angles(output_angles(tmp_path / "o.parquet"), want, atol=1e-6)
    assert pq.read_table(tmp_path / "o.parquet").column("timestamp").to_pylist() == t_us.tolist()


# -- inspect on rewritten real data ------------------------------------------------------------


def rewrite(path: Path, units: str, sign: str, remap: str, time_base: str, n: int | None = None) -> Path:
    """The excerpt as a plain ax..mz log in other units, sign, magnetometer axes and time base."""
    ex = excerpt(n)
    a = ex["accel"] * (-1.0 if sign == "gravity" else 1.0) * (G0 if units == "m/s^2" else 1.0)
    raw = np.empty_like(ex["mag"])  # readings whose remap gives the true (accelerometer-axes) field
    for i, part in enumerate(remap.split(",")):
        raw[:, "xyz".index(part[-1])] = (-1.0 if part.startswith("-") else 1.0) * ex["mag"][:, i]
    t = {"s": [repr(float(v)) for v in ex["t"]], "ms": [str(round(v * 1e3)) for v in ex["t"]],
         "ns": [str(T0 + round(v * 1e9)) for v in ex["t"]]}[time_base]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"])
        for k in range(len(t)):
            w.writerow([t[k], *a[k].tolist(), *ex["gyro"][k].tolist(), *raw[k].tolist()])
    return path


CASES = [("g", "acceleration", "x,y,z", "s"), ("m/s^2", "gravity", "y,x,-z", "ms"),
         ("m/s^2", "acceleration", "z,x,y", "ns"), ("g", "gravity", "-y,x,z", "ns")]


@pytest.mark.parametrize("units, sign, remap, time_base", CASES)
def test_inspect_json_names_units_sign_axes_and_time_base(tmp_path, capsys, units, sign, remap, time_base):
    path = rewrite(tmp_path / "log.csv", units, sign, remap, time_base)
    code, out, err = run(["inspect", path, "--json", "--location", BRISTOL], capsys)
    assert code == 0, err
    d = json.loads(out)
    for key in ("rows", "rate_hz", "time", "accelerometer", "gyroscope", "magnetometer", "orientation", "flags"):
        assert key in d
    assert d["rows"] == len(excerpt()["t"]) and d["time"]["column"] == "t" and d["time"]["unit"] == time_base
    assert d["accelerometer"]["columns"] == ["ax", "ay", "az"]
    assert (d["accelerometer"]["units"], d["accelerometer"]["sign"]) == (units, sign)
    assert d["accelerometer"]["confidence"] >= 0.8
    assert (d["magnetometer"]["units"], d["magnetometer"]["remap"]) == ("uT", remap)
    assert d["gyroscope"]["units"] == "deg/s" and d["orientation"] is None
    flags = d["flags"]
    assert flags[flags.index("--accel-sign") + 1] == sign and flags[flags.index("--mag-axes") + 1] == remap
    # orient without convention flags: the hemisphere is unknown to it, so it refuses and says why ...
    code, _, err = run(["orient", path, "--axes", "NWU", "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "--accel-sign" in err and "--accel-units" not in err and "--mag-axes" not in err
    # ... and with the sign given, what it takes from the data is right
    code, _, err = run(["orient", path, "--axes", "NWU", "--accel-sign", sign, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert f"magnetometer axes told from the data: {remap}" in err
    ex = excerpt()
    assert_angles(output_angles(tmp_path / "o.csv"), expected_angles(ex["accel"], ex["mag"], "NWU", "acceleration"))


def test_contradicting_flags_warn_and_a_static_log_without_magnetometer_is_undetermined(tmp_path, capsys):
    path = rewrite(tmp_path / "log.csv", "m/s^2", "acceleration", "x,y,z", "s")
    code, _, err = run(["orient", path, "--axes", "NWU", "--accel-units", "g", "--accel-sign", "acceleration",
                        "-o", tmp_path / "o.csv"], capsys)
    assert code == 0 and "warning: accelerometer units: --accel-units g, but the data suggest m/s^2" in err
    # a dip of the wrong sign for the flag: the data (northern hemisphere assumed, and said) disagree
    code, _, err = run(["orient", EXCERPT, "--accel-sign", "gravity", "-o", tmp_path / "x.csv"], capsys)
    assert code == 0 and "warning: accelerometer sign: --accel-sign gravity, but the data suggest acceleration" in err
    assert "northern magnetic hemisphere assumed" in err
    still = tmp_path / "still.csv"
    still.write_text("t,ax,ay,az\n" + "".join(f"{k / 100},0.01,-0.02,0.999\n" for k in range(300)))
    code, out, _ = run(["inspect", still, "--json"], capsys)
    d = json.loads(out)
    assert code == 0 and d["magnetometer"] is None and d["accelerometer"]["sign"] is None
    assert d["accelerometer"]["units"] == "g" and "--accel-sign" not in d["flags"]
    code, out, _ = run(["inspect", path], capsys)
    assert code == 0 and "orient flags:" in out and "--mag-axes x,y,z" in out


def _attitude(accel: np.ndarray, mag: np.ndarray, earth: str) -> np.ndarray:
    """(n, 3, 3) earth->sensor matrices M (v_sensor = M @ v_earth) built from the readings by the
    definition of the earth axes: up along the (acceleration-positive) accelerometer, east along
    m x up, north along up x east; the columns of M are the earth frame's axes in sensor coordinates."""
    up = accel / np.linalg.norm(accel, axis=1, keepdims=True)
    east = np.cross(mag, up)
    east /= np.linalg.norm(east, axis=1, keepdims=True)
    north = np.cross(up, east)
    axes = {"ENU": (east, north, up), "NED": (north, east, -up), "NWU": (north, -east, up)}[earth]
    return np.stack(axes, axis=-1)


@pytest.mark.parametrize("order, direction, earth", [("xyzw", "sensor->earth", "ENU"),
                                                     ("wxyz", "earth->sensor", "ENU"),
                                                     ("wxyz", "sensor->earth", "NED"),
                                                     ("xyzw", "earth->sensor", "NED"),
                                                     ("wxyz", "sensor->earth", "NWU")])
def test_inspect_names_the_quaternion_convention_in_the_fields_words(tmp_path, capsys, order, direction, earth):
    """sensor->earth is v_earth = q v_sensor q* (VQF, PX4 vehicle_attitude, Android's rotation vector):
    SciPy's active rotation taking sensor vectors to the earth, M.T; earth->sensor its inverse, M."""
    from scipy.spatial.transform import Rotation

    ex = excerpt()
    m = _attitude(ex["accel"], ex["mag"], earth)
    q = Rotation.from_matrix(m.transpose(0, 2, 1) if direction == "sensor->earth" else m).as_quat()  # xyzw
    if order == "wxyz":
        q = q[:, [3, 0, 1, 2]]
    path = rewrite(tmp_path / "log.csv", "g", "acceleration", "x,y,z", "s")
    t = pacsv.read_csv(path)
    named = earth == "ENU"  # Sensor Logger's names, recognised without --quat
    names = ["qx", "qy", "qz", "qw"] if named else ["a", "b", "c", "d"]
    for k, name in enumerate(names):
        t = t.append_column(name, pa.array(q[:, k]))
    pacsv.write_csv(t, path)
    flags = [] if named else ["--quat", "a,b,c,d"]
    code, out, err = run(["inspect", path, "--json", *flags, "--location", BRISTOL], capsys)
    assert code == 0, err
    o = json.loads(out)["orientation"]
    assert o["columns"] == names
    assert (o["order"], o["direction"], o["earth"]) == (order, direction, earth)


@pytest.mark.parametrize("body", [
    "t,ax,ay,az,mx,my,mz\n0,,,,,,\n1,,,,,,\n",  # every cell missing
    "t,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,0\n",  # one row of zeros
    "t,ax,ay,az\n0,0,0,1\n1,0,0,1\n",  # no magnetometer
    "t,ax,ay,az,mx,my,mz\nx,1,2,3,4,5,6\ny,1,2,3,4,5,6\n",  # text times
    "t,ax,ay,az,mx,my,mz\n0,inf,0,1,20,0,40\n1,0,0,1,20,0,40\n",  # infinite reading
    "t,ax,ay,az,mx,my,mz\n0,a,0,1,20,0,40\n",  # only a malformed row
], ids=["missing", "zeros", "no-mag", "text-time", "inf", "malformed"])
def test_degenerate_logs_give_an_answer_or_a_clean_refusal(tmp_path, capsys, body):
    path = tmp_path / "d.csv"
    path.write_text(body)
    for argv in (["inspect", path], ["inspect", path, "--json"], ["orient", path, "-o", tmp_path / "o.csv"]):
        code, out, err = run(argv, capsys)
        assert code in (0, 1, 2) and "Traceback" not in err
        if code == 0 and "--json" in argv:
            json.loads(out)


def test_a_header_the_data_contradict_strongly_is_refused(tmp_path, capsys):
    # x-io names say g, the numbers are m/s^2: neither is taken on trust; the flag settles it
    with open(EXCERPT, newline="") as fh:
        rows = list(csv.reader(fh))
    for r in rows[1:]:
        r[4:7] = [repr(float(v) * G0) for v in r[4:7]]
    path = tmp_path / "x.csv"
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    code, _, err = run(["orient", path, "-o", tmp_path / "o.csv"], capsys)
    assert code == 1 and "the layout or header says g, the data say m/s^2" in err and "--accel-units" in err
    code, _, err = run(["orient", path, "-o", tmp_path / "o.csv", "--accel-units", "m/s^2"], capsys)
    assert code == 0 and "warning" not in err
