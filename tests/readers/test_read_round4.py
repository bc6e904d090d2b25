"""Issue 34, the readers: Sensor Logger exports (two in one folder or zip, empty optional files, impossible
positions) and PX4 ULog files (fields missing, GPS messages without a fix, absurd clocks and positions).

Each test fails on the code before the fix; the numbers in the names are issue 34's. The ULog files are
written by the format's specification (``layoutmaker.ulog_bytes``), the Sensor Logger ones copied from the
committed layout and edited.
"""

from __future__ import annotations

import datetime
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from layoutmaker import PLACE, T0_NS, px4_rows, ulog_bytes

from sensorframes.errors import UsageError

pytest.importorskip("pyarrow")
LAYOUTS = Path(__file__).resolve().parents[1] / "data" / "layouts"


def _export(folder: Path) -> Path:
    shutil.copytree(LAYOUTS / "sensor_logger", folder)
    return folder


def _read(path):
    from sensorframes.readers.formats.sensorlogger import read_sensor_logger

    return read_sensor_logger(path)


# -- 5: two exports in one folder or zip are refused, naming them ------------------------------------------------


def test_finding_34_05_two_sensor_logger_exports_in_one_folder_are_refused(tmp_path):
    both = tmp_path / "both"
    _export(both / "phone_a")
    _export(both / "phone_b")
    (both / "phone_b" / "TotalAcceleration.csv").unlink()  # b's gyroscope must not be fused with a's accelerometer
    with pytest.raises(UsageError, match=r"2 Sensor Logger exports \('phone_a', 'phone_b'\)"):
        _read(both)
    archive = tmp_path / "both.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        for p in sorted(both.rglob("*.csv")):
            zf.write(p, str(p.relative_to(both)))
    with pytest.raises(UsageError, match="2 Sensor Logger exports"):
        _read(archive)
    _, notes, _, _ = _read(both / "phone_a")  # one export alone reads as before
    assert any("Gyroscope.csv" in n for n in notes)


# -- 22: an optional file holding only its header is a note ------------------------------------------------------


@pytest.mark.parametrize("name", ["Location.csv", "Gyroscope.csv", "Magnetometer.csv"])
def test_finding_34_22_an_empty_optional_file_is_a_note(tmp_path, name):
    folder = _export(tmp_path / "phone")
    path = folder / name
    path.write_text(path.read_text().splitlines()[0] + "\n")
    table, notes, meta, facts = _read(folder)
    assert any(n.startswith(f"{name} holds no data rows") for n in notes), notes
    assert table.num_rows > 0
    key = {"Gyroscope.csv": "gyro", "Magnetometer.csv": "mag"}.get(name)
    if key is not None:
        assert key not in facts.columns
    else:
        assert "location" not in meta


# -- 23: an impossible latitude is named as one ---------------------------------------------------------------------


def test_finding_34_23_an_impossible_latitude_in_location_csv_is_named(tmp_path):
    folder = _export(tmp_path / "phone")
    path = folder / "Location.csv"
    header, first, *_ = path.read_text().splitlines()
    t = first.split(",")[0]
    path.write_text(f"{header}\n{t},0.0,95.0,8.0,400.0\n")
    _, notes, meta, _ = _read(folder)
    assert "location" not in meta  # never a place beyond the pole
    assert any("impossible position" in n and "latitude 95" in n for n in notes), notes


# -- ULog: 8, 16, 17, 23 ----------------------------------------------------------------------------------------------

SC = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2")]
GPS = [("uint64_t", "timestamp"), ("uint64_t", "time_utc_usec"), ("int32_t", "lat"), ("int32_t", "lon"),
       ("uint8_t", "fix_type")]
GPS_EPOCH_US = 315_964_800_000_000  # 1980-01-06T00:00:00Z: a receiver's clock before its first fix


def _ulog(path: Path, gps_rows=None, extra=()) -> Path:
    p = px4_rows()
    topics = [("sensor_combined", 0, SC, [(t, *g, *a) for t, g, a in zip(p["t"], p["gyro"], p["accel"])])]
    if gps_rows is not None:
        topics.append(("vehicle_gps_position", 0, GPS, gps_rows))
    topics += list(extra)
    path.write_bytes(ulog_bytes(topics))
    return path


def _facts(path: Path):
    pytest.importorskip("pyulog")
    from sensorframes.readers.formats.ulog import read_ulog

    return read_ulog(path)


def _fix(t: int, utc: int, lat: float = PLACE[0], lon: float = PLACE[1], fix: int = 3) -> tuple:
    return (t, utc, round(lat * 1e7), round(lon * 1e7), fix)


def test_finding_34_08_the_ulog_date_comes_from_a_fixed_message(tmp_path):
    utc0 = T0_NS // 1000 - 20_000_000  # 2024-06-01 once the receiver has its fix
    rows = [(20_000_000, GPS_EPOCH_US, 0, 0, 0)]  # no fix yet: the receiver's clock at the GPS epoch
    rows += [_fix(t, utc0 + t) for t in range(21_000_000, 27_000_000, 1_000_000)]
    _, _, _, facts = _facts(_ulog(tmp_path / "f.ulg", rows))
    assert facts.date == datetime.date(2024, 6, 1)
    assert facts.location == pytest.approx(PLACE, abs=1e-6)


def test_finding_34_16_attitude_or_magnetometer_with_too_few_fields_is_a_note(tmp_path):
    p = px4_rows()
    att = ("vehicle_attitude", 0, [("uint64_t", "timestamp"), ("float[3]", "q")], [(t, 1.0, 0.0, 0.0) for t in p["t"]])
    mag = ("vehicle_magnetometer", 0, [("uint64_t", "timestamp"), ("float[2]", "magnetometer_ga")],
           [(t, 0.2, 0.0) for t in p["t"]])
    table, notes, _, facts = _facts(_ulog(tmp_path / "f.ulg", extra=(att, mag)))
    assert "quat" not in facts.columns and "mag" not in facts.columns
    assert any("vehicle_attitude" in n and "q[3]" in n for n in notes), notes
    assert any("vehicle_magnetometer" in n and "magnetometer_ga[2]" in n for n in notes), notes
    assert table.num_rows == len(p["t"])


def test_finding_34_17_a_gps_clock_beyond_any_date_is_not_a_date(tmp_path):
    utc0 = T0_NS // 1000 - 20_000_000
    rows = [_fix(20_000_000, 2**64 - 1)] + [_fix(t, utc0 + t) for t in range(21_000_000, 24_000_000, 1_000_000)]
    _, _, _, facts = _facts(_ulog(tmp_path / "f.ulg", rows))
    assert facts.date == datetime.date(2024, 6, 1)
    _, _, _, facts = _facts(_ulog(tmp_path / "g.ulg", [_fix(20_000_000, 2**64 - 1)]))
    assert facts.date is None


def test_finding_34_23_an_impossible_ulog_longitude_is_named(tmp_path):
    utc0 = T0_NS // 1000 - 20_000_000
    fields = [("uint64_t", "timestamp"), ("double", "latitude_deg"), ("double", "longitude_deg"),
              ("uint64_t", "time_utc_usec"), ("uint8_t", "fix_type")]  # degrees: 500 fits (1e-7 int32 would not)
    gps = ("sensor_gps", 0, fields, [(t, PLACE[0], 500.0, utc0 + t, 3) for t in range(21_000_000, 24_000_000, 10**6)])
    _, notes, _, facts = _facts(_ulog(tmp_path / "f.ulg", extra=(gps,)))
    assert facts.location is None
    assert any("impossible position" in n and "longitude 500" in n for n in notes), notes


# -- 27: a zip member is parsed as it is decompressed, never held whole --------------------------------------------


def test_finding_34_27_a_zip_member_is_streamed_not_read_whole(tmp_path, monkeypatch):
    folder = _export(tmp_path / "phone")
    archive = tmp_path / "phone.zip"
    with zipfile.ZipFile(archive, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for p in sorted(folder.iterdir()):
            zf.write(p, p.name)
    want = _read(folder)[0]

    def whole(self, *args, **kwargs):
        raise AssertionError("a member read whole into memory")

    monkeypatch.setattr(zipfile.ZipFile, "read", whole)
    got = _read(archive)[0]
    assert got.column_names == want.column_names
    for name in want.column_names:  # NaN where a sensor's span ends: compared as equal
        np.testing.assert_array_equal(got.column(name).to_numpy(), want.column(name).to_numpy())


def test_finding_34_22_an_empty_orientation_csv_is_a_note(tmp_path):
    folder = tmp_path / "iphone"
    shutil.copytree(LAYOUTS / "sensor_logger_ios", folder)
    path = folder / "Orientation.csv"
    path.write_text(path.read_text().splitlines()[0] + "\n")
    table, notes, _, facts = _read(folder)
    assert "quat" not in facts.columns and "qw" not in table.column_names
    assert any(n.startswith("Orientation.csv holds no data rows") for n in notes), notes
