"""A fourth row added to ``sensorframes.FRAMES`` before ``main([...])`` reaches the whole command line:
``orient --frame``, ``convert --to-frame``, ``figures`` and ``plot``, with titles from the row.

Expected values come from the library in that frame on readings converted by hand (x-io is already
NWU and acceleration-positive, so in an NWU acceleration-positive frame the readings are as logged).
"""

from __future__ import annotations

import numpy as np
import pyarrow.csv as pacsv
import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands

SAMPLE = commands.sample_path()
NWU = sf.Frame("nwu", axes="NWU", accelerometer="acceleration", title="North-West-Up (x-io)")


@pytest.fixture
def nwu(monkeypatch):
    monkeypatch.setitem(sf.FRAMES, "nwu", NWU)
    return NWU


def run(args, capsys):
    return run_cli(args, capsys, ecompass=False)


def test_orient_and_convert_accept_the_new_frame(nwu, tmp_path, capsys):
    out = tmp_path / "o.csv"
    code, _, err = run(["orient", SAMPLE, "--frame", "nwu", "--method", "ecompass", "-o", out], capsys)
    assert code == 0 and "-> frame nwu" in err, err
    t = pacsv.read_csv(str(SAMPLE))
    a = np.stack([t.column(f"Accelerometer {c} (g)").to_numpy() for c in "XYZ"], -1)
    m = np.stack([t.column(f"Magnetometer {c} (uT)").to_numpy() for c in "XYZ"], -1)
    R, _ = nwu.ecompass(a, m)
    want = nwu.angles(R)
    got = pacsv.read_csv(str(out))
    for name in ("roll", "pitch", "yaw", "compass", "tilt"):
        np.testing.assert_allclose(got.column(name).to_numpy(), getattr(want, name), atol=1e-9)
    code, _, err = run(["convert", out, "--from-frame", "nwu", "--to-frame", "ned", "-o", tmp_path / "n.csv"], capsys)
    assert code == 0, err
    ned = pacsv.read_csv(str(tmp_path / "n.csv"))
    R_ned = sf.convert_matrix(R, nwu, sf.NED)
    np.testing.assert_allclose(ned.column("compass").to_numpy(), sf.NED.angles(R_ned).compass, atol=1e-9)


def test_the_new_frame_is_refused_without_its_row(tmp_path, capsys):
    assert run(["orient", SAMPLE, "--frame", "nwu", "-o", tmp_path / "o.csv"], capsys)[0] == 2


def test_figures_and_plot_take_titles_from_the_row(nwu, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    code, out, _ = run(["figures", "-o", tmp_path / "figs"], capsys)
    assert code == 0
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*nwu*.png"))
    assert len(pngs) == 6, pngs  # roll, pitch, yaw; plain and continuous
    assert "North-West-Up (x-io)" in out  # the behaviour table names the row by its title
    assert run(["orient", SAMPLE, "--frame", "nwu", "-o", tmp_path / "o.csv", "-q"], capsys)[0] == 0
    code, out, _ = run(["plot", tmp_path / "o.csv", "-o", tmp_path / "o.png"], capsys)
    assert code == 0 and (tmp_path / "o.png").read_bytes()[:4] == b"\x89PNG"
