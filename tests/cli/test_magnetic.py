"""``sensorframes calibrate``, ``orient --mag-cal FILE|auto`` and true north (``--declination``,
``--location``/``--date``, latitude/longitude columns).

Expected values are independent of the code under test: a calibration is applied by hand from its
JSON (``W (m - offset)``) to the raw columns before the eCompass; the WMM2025 declination comes from
pygeomag, a second implementation of the model, called directly.
"""

from __future__ import annotations

import json
from pathlib import Path

import maglog
import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli

from sensorframes.cli import commands

SAMPLE = commands.sample_path()  # 30 s of mostly flat turns: too few orientations for a calibration
EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"  # the whole recording
MAG = [f"Magnetometer {a} (uT)" for a in "XYZ"]


def run(args, capsys):
    return run_cli(args, capsys, ecompass=False)


def columns(path):
    t = pacsv.read_csv(str(path))
    return {name: t.column(name).to_numpy() for name in t.column_names}


def write(path, cols):
    names = list(cols)
    with open(path, "w") as fh:
        fh.write(",".join(names) + "\n")
        for row in zip(*(cols[n] for n in names)):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return path


@pytest.fixture(scope="module")
def sim():
    return maglog.simulate(seconds=40.0)


@pytest.fixture
def logs(tmp_path, sim):
    """(the simulated device's log, the same with a known hard- and soft-iron distortion)."""
    return (maglog.write_log(tmp_path / "good.csv", sim),
            maglog.write_log(tmp_path / "bad.csv", sim, maglog.distort(sim["mag"])))


def test_calibrate_writes_a_calibration_and_orient_applies_it(tmp_path, capsys, logs):
    cal = tmp_path / "cal.json"
    code, _, err = run(["calibrate", logs[1], "-o", cal, *maglog.CAL_FLAGS], capsys)
    assert code == 0, err
    for word in ("hard iron:", "soft iron W:", "field:", "fit error:", "coverage:", "dip_scatter:"):
        assert word in err
    saved = json.loads(cal.read_text())
    offset, W = np.array(saved["offset"]), np.array(saved["soft_iron"])
    # orient with the file equals orient of a log whose magnetometer was calibrated by hand
    c = columns(logs[1])
    raw = np.stack([c[n] for n in ("mx", "my", "mz")], -1)
    fixed = (raw - offset) @ W.T
    by_hand = dict(c)
    for k, n in enumerate(("mx", "my", "mz")):
        by_hand[n] = fixed[:, k]
    write(tmp_path / "calibrated.csv", by_hand)
    flags = ["--method", "ecompass", *maglog.FLAGS]
    code, _, err = run(["orient", logs[1], "--mag-cal", cal, "-o", tmp_path / "a.csv", *flags], capsys)
    assert code == 0 and "calibrated (--mag-cal FILE" in err and "warning" not in err
    assert run(["orient", tmp_path / "calibrated.csv", "-o", tmp_path / "b.csv", "-q", *flags], capsys)[0] == 0
    a, b = columns(tmp_path / "a.csv"), columns(tmp_path / "b.csv")
    for name in ("roll", "pitch", "compass", "inclination"):
        np.testing.assert_allclose(a[name], b[name], atol=1e-9)
    assert run(["orient", logs[1], "-o", tmp_path / "plain.csv", "-q", *flags], capsys)[0] == 0
    uncalibrated = columns(tmp_path / "plain.csv")["compass"]
    assert np.max(np.abs((a["compass"] - uncalibrated + 180) % 360 - 180)) > 1.0  # it did change the heading


def test_the_bundled_sample_cannot_be_calibrated_and_says_why(capsys):
    code, _, err = run(["calibrate", SAMPLE], capsys)
    assert code == 1 and "a ring of directions" in err and "figure-eights" in err


def test_calibrate_refuses_a_log_turned_about_one_axis(tmp_path, capsys):
    n = 400
    psi = np.linspace(0, 4 * np.pi, n)  # flat, turning about the vertical only
    cols = {"ax": np.zeros(n), "ay": np.zeros(n), "az": np.ones(n),
            "mx": 20 * np.cos(psi) + 5, "my": -20 * np.sin(psi) - 3, "mz": np.full(n, 40.0)}
    code, _, err = run(["calibrate", write(tmp_path / "ring.csv", cols), "--model", "10"], capsys)
    assert code == 1 and "figure-eights" in err


def test_fixed_declination_gives_true_heading(tmp_path, capsys):
    code, _, err = run(["orient", SAMPLE, "--method", "ecompass", "--declination", "-3.5", "-o", tmp_path / "o.csv"],
                       capsys)
    assert code == 0 and "true_heading:    compass + -3.5 deg (--declination): true north" in err
    assert "compass:         magnetic north" in err
    c = columns(tmp_path / "o.csv")
    np.testing.assert_array_equal(c["declination"], -3.5)
    want = np.mod(c["compass"] - 3.5, 360.0)
    np.testing.assert_allclose(c["true_heading"], want, atol=1e-9)
    assert ((c["true_heading"] >= 0) & (c["true_heading"] < 360)).all()


def pygeomag_declination(lat, lon, year):
    pygeomag = pytest.importorskip("pygeomag")
    return pygeomag.GeoMag(coefficients_file="wmm/WMM_2025.COF").calculate(glat=lat, glon=lon, alt=0,
                                                                            time=year).d


def test_location_and_date_use_wmm2025(tmp_path, capsys):
    pytest.importorskip("wmm", reason="WMM2025 needs wmm-calculator (Python 3.11+)")
    code, _, err = run(["orient", SAMPLE, "--method", "ecompass", "--location", "51.45,-2.59", "--date",
                        "2026-07-02", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    d = columns(tmp_path / "o.csv")["declination"]
    year = 2026 + (31 + 28 + 31 + 30 + 31 + 30 + 1) / 365  # 2 July 2026: 182 days into a 365-day year
    np.testing.assert_allclose(d, pygeomag_declination(51.45, -2.59, year), atol=1e-3)
    assert "WMM2025 at 51.45, -2.59" in err
    code, _, err = run(["orient", SAMPLE, "--method", "ecompass", "--location", "51.45,-2.59", "-o",
                        tmp_path / "x.csv"], capsys)  # no date: the hemisphere only, no true heading
    assert code == 0 and "true_heading:    not computed: --location without --date" in err
    assert "true_heading" not in (tmp_path / "x.csv").read_text().splitlines()[0]
    code, _, err = run(["orient", SAMPLE, "--location", "51,-2", "--date", "2031-01-01", "-o", tmp_path / "y.csv"],
                       capsys)
    assert code == 2 and "WMM2025" in err  # outside the model's validity: refused, not extrapolated


def test_latitude_longitude_columns_give_a_declination_per_row(tmp_path, capsys):
    pytest.importorskip("wmm", reason="WMM2025 needs wmm-calculator (Python 3.11+)")
    c = columns(SAMPLE)
    n = 50
    cols = {k: v[:n] for k, v in c.items()}
    cols["latitude"] = np.linspace(40.0, 60.0, n)
    cols["longitude"] = np.linspace(-10.0, 20.0, n)
    cols["latitude"][5] = np.nan  # a GPS fix missing
    src = write(tmp_path / "gps.csv", cols)
    code, _, err = run(["orient", src, "--method", "ecompass", "--date", "2025-01-01", "-o", tmp_path / "o.csv"],
                       capsys)
    assert code == 0, err
    out = columns(tmp_path / "o.csv")
    for k in (0, 17, 49):
        np.testing.assert_allclose(out["declination"][k], pygeomag_declination(cols["latitude"][k],
                                                                              cols["longitude"][k], 2025.0), atol=1e-3)
    assert np.isnan(out["declination"][5]) and np.isnan(out["true_heading"][5])


# -- --mag-cal auto and FILE judged on the log's own evidence (issue 19) --------------------------------------


def wrapped(a, b):
    return (np.asarray(a) - np.asarray(b) + 180) % 360 - 180


def test_auto_falls_back_to_the_raw_magnetometer_with_a_note(tmp_path, capsys):
    # the x-io recording covers 14% of the directions: its one determined fit makes the dip scatter
    code, _, err = run(["orient", EXCERPT, "--mag-cal", "auto", "-o", tmp_path / "auto.csv"], capsys)
    assert code == 0, err
    assert "raw (--mag-cal auto kept no calibration" in err and "model 4 does not help: dip_scatter" in err
    assert run(["orient", EXCERPT, "-o", tmp_path / "plain.csv", "-q"], capsys)[0] == 0
    assert (tmp_path / "auto.csv").read_bytes() == (tmp_path / "plain.csv").read_bytes()


def test_the_fallback_is_a_typed_note_and_no_calibration():
    from sensorframes.cli.main import build_parser
    from sensorframes.cli.orient import orient_spec
    from sensorframes.log import settle
    from sensorframes.readers.log import LogSource
    from sensorframes.readers.read import Reader

    args = build_parser().parse_args(["orient", str(EXCERPT), "--mag-cal", "auto"])
    with Reader(EXCERPT) as reader:
        source = LogSource(reader, str(EXCERPT))
        spec, notes = orient_spec(args, source).prepare(source)
    assert spec.settings.mag_cal is None and not spec.mag_cal_auto
    assert len(notes) == 1 and isinstance(notes[0], settle.Note) and notes[0].level is settle.Level.INFO
    assert notes[0].parameter == "mag_cal" and "kept no calibration" in notes[0].message


def test_auto_keeps_a_calibration_that_undoes_a_known_distortion(tmp_path, capsys, logs):
    flags = ["--method", "ecompass", *maglog.FLAGS]
    code, _, err = run(["orient", logs[1], "--mag-cal", "auto", "-o", tmp_path / "auto.csv", *flags], capsys)
    assert code == 0, err
    assert "model 10 kept on the evidence" in err
    for line in ("dip_scatter:", "field_scatter:", "gyro_agreement:"):
        assert line in err  # the evidence figures, each raw -> calibrated
    assert "dip_scatter:     unavailable" not in err
    for name, log in (("good", logs[0]), ("bad", logs[1])):
        assert run(["orient", log, "-o", tmp_path / f"{name}_out.csv", "-q", *flags], capsys)[0] == 0
    truth = columns(tmp_path / "good_out.csv")["compass"]  # the undistorted sensor
    raw = columns(tmp_path / "bad_out.csv")["compass"]
    fixed = columns(tmp_path / "auto.csv")["compass"]
    assert np.sqrt(np.mean(wrapped(raw, truth) ** 2)) > 10.0  # the distortion matters
    assert np.sqrt(np.mean(wrapped(fixed, truth) ** 2)) < 0.5  # and the kept calibration undoes it


def test_auto_keeps_no_calibration_for_a_hard_iron_gone_from_part_of_the_log(tmp_path, capsys, sim):
    """The distortion on the first 28 s only (a magnet taken off the board): a fit that undoes it would
    spoil the last 12 s, which only the worst part's gyroscope figure sees, so the raw readings are used."""
    mag = maglog.distort(sim["mag"])
    mag[2800:] = sim["mag"][2800:]
    log = maglog.write_log(tmp_path / "partly.csv", sim, mag)
    flags = ["--method", "ecompass", *maglog.FLAGS]
    code, _, err = run(["orient", log, "--mag-cal", "auto", "-o", tmp_path / "auto.csv", *flags], capsys)
    assert code == 0, err
    assert "kept no calibration" in err
    for model in (10, 7, 4):  # each refused on that figure alone
        assert f"model {model} does not help: gyro_worst_part" in err, err
    assert "gyro_agreement" not in err.split("kept no calibration")[1]
    assert run(["orient", log, "-o", tmp_path / "plain.csv", "-q", *flags], capsys)[0] == 0
    assert (tmp_path / "auto.csv").read_bytes() == (tmp_path / "plain.csv").read_bytes()


def calibration_file(path, offset, soft_iron=None, field=50.0):
    soft_iron = np.eye(3) if soft_iron is None else np.asarray(soft_iron)
    cal = {"offset": list(offset), "soft_iron": soft_iron.tolist(), "field": field, "fit_error": 0.5,
           "coverage": 0.5, "model": 10, "samples": 1000, "units": "uT"}
    path.write_text(json.dumps(cal))
    return path


def test_a_calibration_file_that_does_not_help_is_applied_with_a_warning(tmp_path, capsys, logs):
    # a hard iron of 15 uT "corrected" on a sensor that has none: every figure worsens
    wrong = calibration_file(tmp_path / "wrong.json", [15.0, 0.0, 0.0])
    flags = ["--method", "ecompass", *maglog.FLAGS]
    code, _, err = run(["orient", logs[0], "--mag-cal", wrong, "-o", tmp_path / "w.csv", "-q", *flags], capsys)
    assert code == 0, err
    assert "warning: the calibration" in err and "does not help on this log (applied as asked)" in err
    assert "dip_scatter" in err and "(worse)" in err
    pytest.importorskip("plotly")
    code, _, err = run(["report", logs[0], "--mag-cal", wrong, "-o", tmp_path / "w.html", "-q", *flags], capsys)
    assert code == 0 and err.count("warning: the calibration") == 1  # report says it as orient does, once
    assert run(["orient", logs[0], "-o", tmp_path / "plain.csv", "-q", *flags], capsys)[0] == 0
    applied = columns(tmp_path / "w.csv")["compass"]
    assert np.max(np.abs(wrapped(applied, columns(tmp_path / "plain.csv")["compass"]))) > 5.0  # still applied
    # the true inverse of the distortion, on the distorted log: no warning
    inverse = np.linalg.inv(maglog.SOFT_IRON)
    right = calibration_file(tmp_path / "right.json", maglog.HARD_IRON, inverse / np.cbrt(np.linalg.det(inverse)))
    code, _, err = run(["orient", logs[1], "--mag-cal", right, "-o", tmp_path / "r.csv", *flags], capsys)
    assert code == 0 and "warning" not in err and "dip_scatter:" in err and "(better" in err
