"""Drawing: the sweep figures' PNG files and plots of ``orient`` outputs (``sensorframes.cli.plots``)."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

import sensorframes as sf

pytest.importorskip("matplotlib")
pa = pytest.importorskip("pyarrow")

from conftest import random_rotations  # noqa: E402

from sensorframes.cli import plots  # noqa: E402
from sensorframes.errors import DataError, UsageError  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
REPO = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------------------------
# the PNG files


def check_png(path: Path, min_bytes: int = 10_000, max_bytes: int = 400_000) -> None:
    import matplotlib.image as mpimg

    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    assert min_bytes < len(data) < max_bytes, (path, len(data))
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 300
    rgb = img[..., :3]
    inked = (rgb < 0.9).any(axis=-1).mean()  # fraction of pixels that are not (near) white
    assert 0.01 < inked < 0.6, (path, inked)
    colour = (rgb.max(axis=-1) - rgb.min(axis=-1) > 0.3).mean()  # coloured traces are there
    assert colour > 0.002, (path, colour)


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    return out, *plots.draw_figures(out)


def test_draw_figures_writes_eighteen_pngs(figures):
    out, paths, table = figures
    assert len(paths) == 18 and len(set(paths)) == 18
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)  # no temporary left
    plain = sorted(p.name for p in paths if "continuous" not in p.name)
    assert plain == sorted(
        f"fig{s}-{k}_{n}_{w}.png"
        for s, n in ((2, "ned"), (3, "android"), (4, "win8"))
        for k, w in ((2, "roll"), (3, "pitch"), (4, "yaw"))
    )
    assert sorted(p.name for p in paths if "continuous" in p.name) == [n[:-4] + "_continuous.png" for n in plain]
    for p in paths:
        check_png(p)


def test_draw_figures_returns_both_tables(figures):
    _, _, table = figures
    assert table.startswith(plots.behaviour_table())
    assert "continuous=True" in table


def test_readme_figure_is_small_and_valid():
    png = REPO / "docs" / "figures" / "roll_sweep_ned_win8.png"
    if not png.exists():
        pytest.skip("README figure not generated")
    check_png(png, max_bytes=150_000)


def test_draw_comparison(tmp_path):
    p = plots.draw_comparison(tmp_path / "cmp.png", ["ned", "android"], sweep="pitch")
    check_png(p)


# ---------------------------------------------------------------------------------------------
# plot_orientation on orient-style files


def orient_table(n=400, seed=1, time_name="Time (s)", valid_kind="bool"):
    """An orient-like table: angles of random NED rotations, every 7th row invalid."""
    ang = sf.NED.angles(random_rotations(n, seed))
    valid = np.arange(n) % 7 != 3
    cols = {}
    if time_name:
        cols[time_name] = np.arange(n) * 0.01
    cols.update(
        roll=ang.roll, pitch=ang.pitch, yaw=ang.yaw, compass=ang.compass, tilt=ang.tilt,
        inclination=np.full(n, 60.0),
        q0=np.ones(n), q1=np.zeros(n), q2=np.zeros(n), q3=np.zeros(n),
    )
    cols["valid"] = {"bool": valid, "int": valid.astype(int)}[valid_kind]
    return pa.table(cols), ang, valid


def write_csv(table, path: Path) -> None:
    import pyarrow.csv as pcsv

    if path.suffix == ".gz":
        raw = path.with_suffix("")
        pcsv.write_csv(table, raw)
        path.write_bytes(gzip.compress(raw.read_bytes()))
        raw.unlink()
    else:
        pcsv.write_csv(table, path)


@pytest.mark.parametrize(
    "name, time_name, valid_kind",
    [("o.csv", "Time (s)", "bool"), ("o.csv.gz", "time", "int"), ("o.parquet", "t", "bool"), ("o.csv", None, "int")],
)
def test_plot_orientation_formats_time_columns_and_gaps(tmp_path, name, time_name, valid_kind):
    import pyarrow.parquet as pq

    table, ang, valid = orient_table(time_name=time_name, valid_kind=valid_kind)
    src = tmp_path / name
    if name.endswith(".parquet"):
        pq.write_table(table, src)
    else:
        write_csv(table, src)
    x, label, cols = plots.load_orientation(src)
    n = len(valid)
    if time_name:
        assert label == time_name
        np.testing.assert_allclose(x, np.arange(n) * 0.01)
    else:
        assert label == "sample"
        np.testing.assert_array_equal(x, np.arange(n))
    np.testing.assert_array_equal(cols["valid"], valid)
    for a in ("roll", "pitch", "yaw", "compass", "tilt"):
        assert np.isnan(cols[a][~valid]).all()
        np.testing.assert_allclose(cols[a][valid], getattr(ang, a)[valid], rtol=0, atol=1e-9)
    out = plots.plot_orientation(src)
    assert out == tmp_path / "o.png"
    check_png(out, min_bytes=20_000)


def test_plot_orientation_explicit_output_and_text_flags(tmp_path):
    src = tmp_path / "log.csv"
    src.write_text("roll,pitch,yaw,compass,inclination,valid\n1,2,3,3,60,true\n4,5,6,6,61,false\n7,8,9,9,62,True\n")
    x, label, cols = plots.load_orientation(src)
    np.testing.assert_array_equal(cols["valid"], [True, False, True])
    np.testing.assert_array_equal(cols["pitch"], [2, np.nan, 8])
    out = plots.plot_orientation(src, tmp_path / "sub" / "view.png")
    assert out == tmp_path / "sub" / "view.png" and out.read_bytes()[:8] == PNG_SIGNATURE


def test_plot_orientation_rejects_other_files(tmp_path):
    src = tmp_path / "raw.csv"
    src.write_text("ax,ay,az\n0,0,1\n")
    with pytest.raises(DataError, match="columns found are ax, ay, az"):
        plots.plot_orientation(src)
    assert not (tmp_path / "raw.png").exists()
    with pytest.raises(UsageError, match="no such file"):
        plots.plot_orientation(tmp_path / "missing.csv")
