"""``sensorframes calibrate``, ``orient --mag-cal FILE|auto`` and true north (``--declination``,
``--location``/``--date``, latitude/longitude columns).

Expected values are independent of the code under test: a calibration is applied by hand from its
JSON (``W (m - offset)``) to the raw columns before the eCompass; the WMM2025 declination comes from
pygeomag, a second implementation of the model, called directly.
"""

from __future__ import annotations

import json
from pathlib import Path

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


def test_calibrate_writes_a_calibration_and_orient_applies_it(tmp_path, capsys):
    cal = tmp_path / "cal.json"
    code, _, err = run(["calibrate", EXCERPT, "-o", cal], capsys)
    assert code == 0, err
    for word in ("hard iron:", "soft iron W:", "field:", "fit error:", "coverage:", "|m| spread:"):
        assert word in err
    saved = json.loads(cal.read_text())
    offset, W = np.array(saved["offset"]), np.array(saved["soft_iron"])
    # orient with the file equals orient of a log whose magnetometer was calibrated by hand
    c = columns(EXCERPT)
    raw = np.stack([c[n] for n in MAG], -1)
    fixed = (raw - offset) @ W.T
    by_hand = dict(c)
    for k, n in enumerate(MAG):
        by_hand[n] = fixed[:, k]
    write(tmp_path / "calibrated.csv", by_hand)
    code, _, err = run(["orient", EXCERPT, "--mag-cal", cal, "--method", "ecompass", "-o", tmp_path / "a.csv"], capsys)
    assert code == 0 and "calibrated (--mag-cal FILE" in err
    assert run(["orient", tmp_path / "calibrated.csv", "--method", "ecompass", "-o", tmp_path / "b.csv", "-q"],
               capsys)[0] == 0
    a, b = columns(tmp_path / "a.csv"), columns(tmp_path / "b.csv")
    for name in ("roll", "pitch", "compass", "inclination"):
        np.testing.assert_allclose(a[name], b[name], atol=1e-9)
    uncalibrated = columns_of_plain_run(tmp_path, capsys)
    assert np.max(np.abs((a["compass"] - uncalibrated + 180) % 360 - 180)) > 1.0  # it did change the heading


def test_the_bundled_sample_cannot_be_calibrated_and_says_why(capsys):
    code, _, err = run(["calibrate", SAMPLE], capsys)
    assert code == 1 and "a ring of directions" in err and "figure-eights" in err


def columns_of_plain_run(tmp_path, capsys):
    assert run(["orient", EXCERPT, "--method", "ecompass", "-o", tmp_path / "plain.csv", "-q"], capsys)[0] == 0
    return columns(tmp_path / "plain.csv")["compass"]


def test_auto_calibration_is_fitted_first_and_reported(tmp_path, capsys):
    code, _, err = run(["orient", EXCERPT, "--mag-cal", "auto", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    assert "--mag-cal auto: fitted on 676 of 676 rows" in err
    saved = json.loads(run(["calibrate", EXCERPT], capsys)[1])  # the same fit, printed on stdout
    assert f"field {saved['field']:.2f} uT" in err and f"model {saved['model']}" in err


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
    pytest.importorskip("wmm")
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
    pytest.importorskip("wmm")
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
