"""``python docs/make_figures.py`` (the README's command for the x-io figures and numbers) runs on a plain
clone: on the committed excerpt, into a temporary folder, drawing what the tool does today."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXCERPT = ROOT / "tests" / "data" / "xio_sensor_data_excerpt.csv"


def load_script():
    spec = importlib.util.spec_from_file_location("make_figures", ROOT / "docs" / "make_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_make_figures_runs_on_the_committed_excerpt(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("vqf")
    pytest.importorskip("pyarrow")
    script = load_script()
    assert script.main([str(EXCERPT), str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in ("xio_ecompass_vs_vqf.png", "xio_mag_calibration.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "input: xio_sensor_data_excerpt.csv, 676 rows at 5.0 Hz" in out  # every 20th row of 99.2 Hz
    for line in ("vqf - ecompass: heading RMS", "vqf-offline - ecompass: heading RMS", "median heading step",
                 "spin at 65-72 s: max tilt ecompass", "disturbance at 100-116 s: the measured field turns"):
        assert line in out, out
    # calibrate refuses this recording (too few directions, and the evidence refuses model 4): printed and
    # drawn as refused, never as a calibration
    assert "exit 1: sensorframes calibrate: error: no magnetometer calibration kept" in out
    assert "the 4-parameter fit it refused:" in out and "gyro_agreement:" in out


def test_make_figures_refuses_extra_arguments(capsys):
    assert load_script().main(["a", "b", "c"]) == 2
    assert "make_figures.py [RECORDING.csv [FIGURES_DIR]]" in capsys.readouterr().err
