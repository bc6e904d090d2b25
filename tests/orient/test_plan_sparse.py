"""A gyroscope too sparse to integrate (issue 28.1): not fused by default, fused with a warning when asked.

Expected values: the rotation per sample of a log written here (rate / sample rate by hand), the
eCompass of the same readings asked for by name, and the bundled 100 Hz sample (still fused).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands

FLAGS = ["--axes", "NED", "--accel-sign", "acceleration", "--gyro-units", "deg/s", "--mag-axes", "x,y,z",
         "--time-units", "s"]
KEYWORDS = dict(axes="NED", accel_sign="acceleration", gyro_units="deg/s", mag_axes="x,y,z", time_units="s",
                accel_units="g", mag_units="uT")


def walk(path, rate_hz: float, mag: bool = True):
    """A phone swaying at 96 deg/s peak, logged at ``rate_hz``: 48 degrees between rows at 2 Hz."""
    t = np.arange(int(60 * rate_hz)) / rate_hz
    gyro = np.column_stack([96 * np.sin(2 * np.pi * 0.3 * t), 60 * np.cos(2 * np.pi * 0.2 * t), np.full(t.size, 10.0)])
    cols = [t, *np.tile([0.0, 0.0, 1.0], (t.size, 1)).T, *gyro.T]
    names = "time,ax,ay,az,gx,gy,gz"
    if mag:
        cols += list(np.tile([20.0, 0.0, 40.0], (t.size, 1)).T)
        names += ",mx,my,mz"
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=names, comments="", fmt="%.9g")
    return path


def test_the_default_is_the_ecompass_with_a_note_naming_the_rate(tmp_path, capsys):
    path = walk(tmp_path / "walk.csv", 2.0)
    rec = sf.read_log(path, **KEYWORDS)
    table = rec.orient()
    assert table.method.value == "ecompass"
    note = next(n.message for n in table.notes if n.message.startswith("method ecompass, not fused"))
    assert "at 2 Hz" in note and "too sparse to integrate" in note and "give method= vqf" in note
    asked = rec.orient(method="ecompass")
    np.testing.assert_array_equal(table.quaternion, asked.quaternion)
    out, named = tmp_path / "o.csv", tmp_path / "e.csv"
    code, _, err = run_cli(["orient", path, *FLAGS, "-o", out], capsys)
    assert code == 0 and "method ecompass, not fused: the gyroscope at 2 Hz" in err and "--method vqf" in err
    assert run_cli(["orient", path, *FLAGS, "--method", "ecompass", "-o", named, "-q"], capsys)[0] == 0
    assert out.read_bytes() == named.read_bytes()


def test_a_fused_method_asked_for_runs_with_a_warning(tmp_path, capsys):
    path = walk(tmp_path / "walk.csv", 2.0)
    rec = sf.read_log(path, **KEYWORDS)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        table = rec.orient(method="vqf")
    assert table.method.value == "vqf"
    assert any("at 2 Hz turns" in str(w.message) and "not to be trusted" in str(w.message) for w in caught)
    code, _, err = run_cli(["orient", path, *FLAGS, "--method", "vqf", "-o", tmp_path / "o.csv"], capsys)
    assert code == 0 and "warning: the gyroscope at 2 Hz turns" in err


def test_without_a_magnetometer_the_default_is_refused_naming_method(tmp_path, capsys):
    path = walk(tmp_path / "walk.csv", 2.0, mag=False)
    rec = sf.read_log(path, **{k: v for k, v in KEYWORDS.items() if k not in ("mag_axes", "mag_units")})
    with pytest.raises(ValueError, match=r"too sparse to integrate.*method= ?vqf"):
        rec.orient()


def test_the_rotation_per_sample_is_measured_from_the_gyroscope(tmp_path):
    rec = sf.read_log(walk(tmp_path / "walk.csv", 2.0), **KEYWORDS)
    sampling = rec.plan().gyro_sampling
    per_sample = np.linalg.norm(rec.gyro, axis=1) / 2.0
    assert sampling.rotation_p90_deg == pytest.approx(np.percentile(per_sample, 90))
    assert sampling.too_sparse


@pytest.mark.parametrize("rate", [50.0, 100.0])
def test_a_dense_gyroscope_is_fused(tmp_path, rate):
    rec = sf.read_log(walk(tmp_path / "walk.csv", rate), **KEYWORDS)
    table = rec.orient()
    assert table.method.value == "vqf" and not any("not fused" in n.message for n in table.notes)


def test_the_bundled_sample_is_still_fused():
    rec = sf.read_log(commands.sample_path())
    assert rec.orient().method.value == "vqf" and not rec.plan().gyro_sampling.too_sparse
