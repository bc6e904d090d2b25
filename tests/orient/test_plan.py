"""Tests of ``sensorframes.orient.plan`` and ``sensorframes.orient.engines``: one plan of an orientation for
the command line and for :class:`sensorframes.Recording`, and one table of engines.

Expected values: the command line's own output file (an independent path through the reader, the chunked
pass and the CSV writer), the field model called directly, and x-io Fusion (imufusion) driven by hand.
"""

from __future__ import annotations

import csv
import datetime
from pathlib import Path

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes import geomag
from sensorframes.cli import commands
from sensorframes.orient import plan
from sensorframes.orient.engines import ENGINES, METHODS, Method

SAMPLE = commands.sample_path()
DATA = Path(__file__).resolve().parents[1] / "data"
EXCERPT = DATA / "xio_sensor_data_excerpt.csv"
ANDROSENSOR = DATA / "layouts" / "androsensor.csv"  # GPS columns and a date of its own


def cli_quaternion(tmp_path, capsys, args) -> np.ndarray:
    out = tmp_path / "cli.csv"
    code, _, err = run_cli(["orient", *args, "-o", out], capsys)
    assert code == 0, err
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return np.array([[float(r[f"q{k}"]) for k in range(4)] for r in rows])


def cli_columns(tmp_path, capsys, args) -> dict[str, np.ndarray]:
    out = tmp_path / "cli.csv"
    code, _, err = run_cli(["orient", *args, "-o", out], capsys)
    assert code == 0, err
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


@pytest.mark.parametrize("path", [SAMPLE, EXCERPT])
def test_mag_cal_auto_is_the_same_in_both_interfaces(tmp_path, capsys, path):
    cli = cli_quaternion(tmp_path, capsys, [path, "--mag-cal", "auto"])
    table = sf.read_log(path).orient(mag_cal="auto")  # main: AttributeError 'str' object has no attribute 'apply'
    np.testing.assert_allclose(table.quaternion, cli, rtol=0, atol=1e-9)
    assert table.notes and all("mag_cal=" in n.message for n in table.notes if "auto" in n.message)


def test_the_automatic_calibration_is_the_recording_s_own_fit_on_the_same_rows():
    rec = sf.read_log(EXCERPT)
    table = rec.orient(mag_cal="auto", method="ecompass")
    try:
        fitted = rec.calibrate_magnetometer("auto")
    except sf.CalibrationRefused:
        assert table.settings.mag_cal is None  # the raw magnetometer, with a note saying why
        assert any("kept no calibration" in n.message for n in table.notes)
        return
    np.testing.assert_array_equal(table.settings.mag_cal.offset, fitted.offset)
    np.testing.assert_array_equal(table.settings.mag_cal.soft_iron, fitted.soft_iron)


def test_imufusion_is_offered_by_both_interfaces(tmp_path, capsys):
    pytest.importorskip("imufusion")
    cli = cli_quaternion(tmp_path, capsys, [SAMPLE, "--method", "imufusion"])
    table = sf.read_log(SAMPLE).orient(method="imufusion")  # main: ValueError 'imufusion' is not a valid Method
    np.testing.assert_allclose(table.quaternion, cli, rtol=0, atol=1e-9)
    assert table.method is Method.IMUFUSION


def test_imufusion_in_the_table_is_x_io_fusion_called_directly():
    pytest.importorskip("imufusion")
    rec = sf.read_log(SAMPLE)
    table = rec.orient(method="imufusion", frame="ned")
    r = rec.readings("ned")
    direct = sf.fuse(sf.NED, r.gyro, r.accel, r.mag, rate_hz=rec.rate_hz, gyro_units=r.gyro_units,
                     accel_units=r.accel_units, method="imufusion")
    np.testing.assert_allclose(table.quaternion, direct.quaternion, rtol=0, atol=1e-12)


def test_a_place_given_wins_over_the_log_s_gps_in_both_interfaces(tmp_path, capsys):
    where, when = (40.4, -3.7), datetime.date(2024, 6, 1)  # Madrid; the log says Zurich
    cli = cli_columns(tmp_path, capsys, [ANDROSENSOR, "--method", "ecompass", f"--location={where[0]},{where[1]}"])
    rec = sf.read_log(ANDROSENSOR, location=where)
    assert rec.conventions.position_columns and rec.conventions.date.value == when  # the log's own GPS and day
    table = rec.orient(method="ecompass")
    np.testing.assert_allclose(table.quaternion, np.stack([cli[f"q{k}"].astype(float) for k in range(4)], -1),
                               rtol=0, atol=1e-9)
    expected = float(geomag.declination_or_nan(where[0], where[1], 0.0, when))  # the model at the given place
    assert abs(expected - float(geomag.declination_or_nan(47.3769, 8.5417, 0.0, when))) > 1  # not the log's
    np.testing.assert_allclose(table["declination"], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cli["declination"].astype(float), expected, rtol=0, atol=1e-9)


def test_every_method_of_the_table_is_a_choice_of_both_interfaces():
    from sensorframes.cli.main import build_parser

    parser = build_parser()
    orient = next(a for a in parser._subparsers._group_actions[0].choices["orient"]._actions
                  if "--method" in a.option_strings)
    assert tuple(orient.choices) == METHODS == tuple(m.value for m in ENGINES)
    for m in Method:
        assert plan.method_of(m.value, gyroscope=True) is m


def test_the_engine_table_states_each_capability():
    assert not ENGINES[Method.ECOMPASS].needs_gyroscope and ENGINES[Method.VQF].needs_gyroscope
    assert ENGINES[Method.VQF_OFFLINE].offline and not ENGINES[Method.VQF].offline
    assert ENGINES[Method.VQF].state and not ENGINES[Method.IMUFUSION].state
    assert "tauAcc" in ENGINES[Method.VQF].parameters and "gain" in ENGINES[Method.IMUFUSION].parameters
    assert all(p.meaning for e in ENGINES.values() for p in e.parameters.values())


def test_an_unknown_method_lists_the_methods():
    with pytest.raises(ValueError, match="method=: 'madgwick' not known; give method= " + "\\|".join(METHODS)):
        sf.read_log(SAMPLE).orient(method="madgwick")


def test_vqf_state_is_refused_for_an_engine_without_it():
    with pytest.raises(ValueError, match="vqf_state="):
        sf.read_log(SAMPLE).orient(method="imufusion", vqf_state=True)
