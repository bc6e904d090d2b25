"""Calibration exports: each peer's file, read back from its text and applied with the peer's own formula
(written here from the peers' documentation), gives the project's calibrated readings."""

import re

import numpy as np
import pytest

from sensorframes.calibration.exports import export_text, peer_calibration
from sensorframes.calibration.magnetometer import MagCalibration

RNG = np.random.default_rng(32)
# a deliberately asymmetric-looking but symmetric positive definite soft iron, and an offset in mG
W = np.array([[1.08, 0.05, -0.03], [0.05, 0.95, 0.02], [-0.03, 0.02, 0.98]])
V = np.array([120.0, -310.0, 45.5])  # mG
CAL = MagCalibration(offset=V, soft_iron=W, field=480.0, fit_error=1.0, coverage=0.5, model=10, samples=500,
                     units="mG")
RAW_MG = RNG.normal(scale=400.0, size=(50, 3)) + V


def numbers(text: str) -> np.ndarray:
    return np.array([float(x) for x in re.findall(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?", text)])


def test_matlab_magcal_row_vectors_in_microtesla():
    text = export_text(CAL, "matlab")
    A = numbers(re.search(r"^A = \[(.*)\];", text, re.M).group(1)).reshape(3, 3)
    b = numbers(re.search(r"^b = \[(.*)\];", text, re.M).group(1))
    expmfs = float(re.search(r"^expmfs = ([^;]*);", text, re.M).group(1))
    raw_ut = RAW_MG / 10.0  # 1 uT = 10 mG
    corrected = (raw_ut - b) @ A  # MATLAB: C = (D - b) * A, D rows
    np.testing.assert_allclose(corrected, CAL.apply(RAW_MG) / 10.0, rtol=0, atol=1e-9)
    assert expmfs == pytest.approx(48.0, abs=1e-12)
    assert "uT" in text


def test_fusion_soft_iron_times_raw_minus_hard_iron_in_log_units():
    text = export_text(CAL, "fusion")
    S = numbers(re.search(r"softIronMatrix = \{(.*)\};", text).group(1).replace("f", "")).reshape(3, 3)
    h = numbers(re.search(r"hardIronOffset = \{(.*)\};", text).group(1).replace("f", ""))
    corrected = np.array([S @ (m - h) for m in RAW_MG])  # FusionCalibrationMagnetic, one vector at a time
    np.testing.assert_allclose(corrected, CAL.apply(RAW_MG), rtol=0, atol=1e-9)
    wrong = np.array([S @ m - h for m in RAW_MG])  # the form users confuse it with is not this calibration
    assert np.abs(wrong - CAL.apply(RAW_MG)).max() > 1.0
    assert "mG" in text


def test_magneto_inverse_matrix_after_bias():
    text = export_text(CAL, "magneto")
    lines = text.splitlines()
    b = numbers(lines[lines.index("Combined bias (b):") + 1])
    k = next(i for i, line in enumerate(lines) if line.startswith("Correction for combined"))
    a_inv = np.array([numbers(line) for line in lines[k + 1:k + 4]])
    corrected = (a_inv @ (RAW_MG - b).T).T
    np.testing.assert_allclose(corrected, CAL.apply(RAW_MG), rtol=0, atol=1e-9)


def test_unknown_peer_is_refused_naming_the_peers():
    with pytest.raises(ValueError, match="matlab, fusion, magneto"):
        peer_calibration(CAL, "octave")
