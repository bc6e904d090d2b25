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
    f = plots.load_orientation(src)
    cols = f.columns
    n = len(valid)
    if time_name:
        assert f.time_column == time_name and f.time_unit == "s"
        np.testing.assert_allclose(f.time, np.arange(n) * 0.01)
    else:
        assert f.time_column is None and f.time_unit is None
        np.testing.assert_array_equal(f.time, np.arange(n))
    np.testing.assert_array_equal(f.valid, valid)
    for a in ("roll", "pitch", "yaw", "compass", "tilt"):
        assert np.isnan(cols[a][~valid]).all()
        np.testing.assert_allclose(cols[a][valid], getattr(ang, a)[valid], rtol=0, atol=1e-9)
    out = plots.plot_orientation(src)
    assert out == tmp_path / "o.png"
    check_png(out, min_bytes=20_000)


def test_plot_orientation_explicit_output_and_text_flags(tmp_path):
    src = tmp_path / "log.csv"
    src.write_text("roll,pitch,yaw,compass,inclination,valid\n1,2,3,3,60,true\n4,5,6,6,61,false\n7,8,9,9,62,True\n")
    f = plots.load_orientation(src)
    np.testing.assert_array_equal(f.valid, [True, False, True])
    np.testing.assert_array_equal(f.columns["pitch"], [2, np.nan, 8])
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


# ---------------------------------------------------------------------------------------------
# any time base, the wrap-aware heading panel, true heading, the title

EPOCH_NS = 1_772_366_400_000_000_000  # 2026-03-01 12:00:00 UTC in ns


def with_time(table, name: str, values) -> pa.Table:
    """``table`` with its time column replaced by ``name`` holding ``values``."""
    table = table.drop_columns([c for c in table.column_names if c in ("Time (s)",)])
    return table.add_column(0, name, pa.array(values))


TIME_BASES = {  # name: (column name, its unit, values for rows 0..n-1 at 100 Hz)
    "ns since the epoch": ("time_ns", "ns", lambda n: EPOCH_NS + np.arange(n, dtype=np.int64) * 10_000_000),
    "ns since the epoch, unit not in the name": ("timestamp", "ns", lambda n: EPOCH_NS
                                                 + np.arange(n, dtype=np.int64) * 10_000_000),
    "ms since the epoch": ("time_ms", "ms", lambda n: EPOCH_NS // 1_000_000 + np.arange(n, dtype=np.int64) * 10),
    "us since boot": ("time_us", "us", lambda n: 123_456_789 + np.arange(n, dtype=np.int64) * 10_000),
    "s since the epoch": ("Time (s)", "s", lambda n: 1_772_366_400.0 + np.arange(n) * 0.01),
}


def drawn_lines(fig) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """(x, y) of every line of every panel, as matplotlib holds them."""
    return [[(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)) for line in ax.get_lines()]
            for ax in fig.axes]


@pytest.mark.parametrize("base", list(TIME_BASES), ids=lambda b: b.replace(" ", "-"))
def test_plot_draws_any_time_base_as_much_as_seconds(tmp_path, base):
    import pyarrow.parquet as pq

    table, ang, valid = orient_table(n=600)
    n = table.num_rows
    pq.write_table(table, tmp_path / "seconds.parquet")  # 'Time (s)' from 0, 0.01 s apart
    name, unit, values = TIME_BASES[base]
    src = tmp_path / "other.csv"
    write_csv(with_time(table, name, values(n)), src)
    ref = drawn_lines(plots.draw_orientation(tmp_path / "seconds.parquet"))
    got = drawn_lines(plots.draw_orientation(src))
    assert [len(panel) for panel in got] == [len(panel) for panel in ref] and sum(map(len, ref)) >= 4
    for ref_panel, got_panel in zip(ref, got):
        for (rx, ry), (gx, gy) in zip(ref_panel, got_panel):
            assert np.isfinite(ry).sum() > n // 2  # the reference draws its rows (the bug drew none)
            assert gx.shape == rx.shape and np.isfinite(gy).sum() == np.isfinite(ry).sum()
            np.testing.assert_allclose(gx, rx, atol=1e-6)  # seconds since the first sample in both
            np.testing.assert_array_equal(gy, ry)
    f = plots.load_orientation(src)
    np.testing.assert_allclose(f.time, np.arange(n) * 0.01, atol=1e-6)
    assert f.time_unit == unit and f.time_unit_from == ("data" if name == "timestamp" else "column name")
    assert f.time_base == ("offset" if "boot" in base else "epoch")
    label = plots.draw_orientation(src).axes[-1].get_xlabel()
    assert label.startswith("time since the first sample (s)")
    if "epoch" in base:
        assert "since the epoch, starting 2026-03-01 12:00:00 UTC" in label
    out = plots.plot_orientation(src)
    check_png(out, min_bytes=20_000)


def test_plot_labels_long_logs_in_minutes_and_unknown_units_as_they_are(tmp_path):
    table, _, _ = orient_table(n=100)
    write_csv(with_time(table, "time_ms", np.arange(100) * 10_000), tmp_path / "long.csv")  # 10 s apart
    fig = plots.draw_orientation(tmp_path / "long.csv")
    assert fig.axes[-1].get_xlabel().startswith("time since the first sample (min)")
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_xdata()[:3], [0, 10 / 60, 20 / 60])
    write_csv(with_time(table, "t", np.arange(100) * 0.2), tmp_path / "odd.csv")  # 5 Hz in s or 5 kHz in ms
    fig = plots.draw_orientation(tmp_path / "odd.csv")
    assert fig.axes[-1].get_xlabel() == "t since its first value (its unit could not be told)"


def heading_panel(fig):
    return next(ax for ax in fig.axes if "compass" in ax.get_ylabel())


def test_heading_near_north_is_not_split_between_the_panel_edges(tmp_path):
    n = 400
    compass = np.where(np.arange(n) % 2 == 0, 358.0, 2.0) + np.linspace(-1, 1, n)  # around north
    src = tmp_path / "north.csv"
    src.write_text("time,roll,pitch,yaw,compass,tilt,inclination,valid\n" + "".join(
        f"{k * 0.01:.2f},0,0,{c % 360:.3f},{c % 360:.3f},0,60,true\n" for k, c in enumerate(compass)))
    ax = heading_panel(plots.draw_orientation(src))
    (line,) = ax.get_lines()
    y = np.asarray(line.get_ydata(), float)
    assert np.isfinite(y).sum() == n  # every row drawn, no break inserted: north is mid-panel
    assert np.nanmax(np.abs(np.diff(y))) < 10.0  # no line across the panel
    lo, hi = ax.get_ylim()
    assert lo < -3.0 and hi > 3.0 and hi - lo < 90.0  # around 0, not the whole 0..360
    assert "N 0" in [t.get_text() for t in ax.get_yticklabels()]


def test_heading_turning_round_breaks_at_the_edges_and_true_heading_is_drawn(tmp_path):
    n = 720
    compass = (np.arange(n) * 2.5) % 360.0  # five turns
    true = (compass + 12.0) % 360.0
    src = tmp_path / "turning.csv"
    src.write_text("time,roll,pitch,yaw,compass,tilt,inclination,valid,declination,true_heading\n" + "".join(
        f"{k * 0.01:.2f},0,0,{c},{c},0,60,true,12,{t}\n" for k, (c, t) in enumerate(zip(compass, true))))
    fig = plots.draw_orientation(src, frame="ned", method="ecompass")
    ax = heading_panel(fig)
    assert [line.get_label() for line in ax.get_lines()] == ["compass", "true_heading"]
    assert ax.get_ylabel() == "compass / true_heading (deg)"
    lo, hi = ax.get_ylim()
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), float)
        assert np.nanmax(np.abs(np.diff(y))) < 180.0  # broken where it wraps: never across the panel
        assert np.isnan(y).sum() >= 4 and np.nanmin(y) >= lo - 1e-9 and np.nanmax(y) <= hi + 1e-9
    assert fig.get_suptitle() == "turning.csv: 720 rows, no invalid rows; frame ned, method ecompass"
    assert fig.axes[0].get_title(loc="left") == "holds roll, pitch, yaw, compass, tilt, inclination, true_heading"


def test_title_says_what_the_file_holds_and_infers_no_frame(tmp_path):
    table, _, _ = orient_table(n=50)
    write_csv(table, tmp_path / "o.csv")
    fig = plots.draw_orientation(tmp_path / "o.csv")
    assert fig.get_suptitle() == "o.csv: 50 rows, 7 invalid rows (gaps)"
    assert fig.axes[0].get_title(loc="left") == ("holds roll, pitch, yaw, compass, tilt, inclination; "
                                                 "frame and method not recorded in the file")


# ---------------------------------------------------------------------------------------------
# a long log: streamed and decimated, the points drawn bounded


def smooth_table(n: int, time_name: str, times) -> tuple[pa.Table, np.ndarray]:
    """An orient-like table of a slow roll and pitch, a heading turning through north, rows 40%..41% invalid."""
    k = np.arange(n)
    valid = ~((k >= 4 * n // 10) & (k < 41 * n // 100))
    roll = 170.0 * np.sin(k / n * 40.0)
    pitch = 80.0 * np.cos(k / n * 23.0)
    heading = np.mod(k / n * 3 * 360.0, 360.0)
    cols = {time_name: times, "roll": roll, "pitch": pitch, "yaw": heading, "compass": heading,
            "tilt": np.hypot(roll, pitch) % 90.0, "inclination": 60.0 + np.sin(k / 997.0), "valid": valid}
    return pa.table(cols), valid


def drawn_points(fig) -> int:
    return sum(len(line.get_xdata()) for ax in fig.axes for line in ax.get_lines())


def test_a_long_log_is_drawn_with_a_bounded_number_of_points_and_its_envelope(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    from sensorframes.cli import plotdata

    monkeypatch.setattr(plotdata, "DRAWN_RUNS", 100)
    monkeypatch.setattr(plotdata, "WHOLE_ROWS", 1000)
    counts = {}
    for n in (20_000, 200_000):
        table, valid = smooth_table(n, "Time (s)", np.arange(n) * 0.001)  # 1 kHz: under 300 s, drawn in seconds
        src = tmp_path / f"long{n}.parquet"
        pq.write_table(table, src, row_group_size=30_000)  # read in several chunks
        fig = plots.draw_orientation(src)
        counts[n] = drawn_points(fig)
        assert counts[n] < 100 * 4 * 13  # four panels' lines: at most 13 rows a run, and the wraps' 3 points
        assert f"long{n}.parquet: {n} rows, {n // 100} invalid rows (gaps)" in fig.get_suptitle()
        assert "decimated for drawing" in fig.get_suptitle()
        for ax, name in zip(fig.axes, ("roll", "pitch", None, "inclination")):
            if name is None:
                continue
            (line,) = ax.get_lines()
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            full = table.column(name).to_numpy()[valid]
            assert np.nanmin(y) == full.min() and np.nanmax(y) == full.max()  # the envelope of every row
            t_gap = np.arange(n)[~valid] * 0.001
            inside = (x >= t_gap[0]) & (x <= t_gap[-1])
            assert not np.isfinite(y[inside]).any()  # the invalid rows stay a gap
            assert np.isnan(y[(x >= t_gap[0] - 0.001 * (n // 100)) & (x <= t_gap[-1] + 0.001 * (n // 100))]).any()
            assert x[0] == 0.0 and x[-1] == pytest.approx((n - 1) * 0.001)  # first and last rows kept
    assert counts[200_000] < 1.5 * counts[20_000]  # ten times the rows, about the same points


def test_a_long_log_in_epoch_nanoseconds_draws_as_much_as_seconds(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    from sensorframes.cli import plotdata

    monkeypatch.setattr(plotdata, "DRAWN_RUNS", 100)
    monkeypatch.setattr(plotdata, "WHOLE_ROWS", 1000)
    n = 60_000
    seconds, _ = smooth_table(n, "Time (s)", np.arange(n) * 0.01)
    pq.write_table(seconds, tmp_path / "s.parquet", row_group_size=7_000)
    ns, _ = smooth_table(n, "time_ns", EPOCH_NS + np.arange(n, dtype=np.int64) * 10_000_000)
    write_csv(ns, tmp_path / "ns.csv")
    ref = drawn_lines(plots.draw_orientation(tmp_path / "s.parquet"))
    got = drawn_lines(plots.draw_orientation(tmp_path / "ns.csv"))
    assert [len(p) for p in got] == [len(p) for p in ref] and sum(map(len, ref)) >= 4
    for ref_panel, got_panel in zip(ref, got):
        for (rx, ry), (gx, gy) in zip(ref_panel, got_panel):
            assert 100 < rx.size < 100 * 13
            np.testing.assert_allclose(gx, rx, atol=1e-6)
            np.testing.assert_array_equal(gy, ry)
