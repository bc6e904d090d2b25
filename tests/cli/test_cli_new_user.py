"""What a new user trips on (issue 13), command-line side: left-handed ``--axes``, SciPy's quaternion
order, the sweep figures' stray point and the plot title.

Expected values: SciPy's ``Rotation`` called directly, the sweeps' closed forms written out here.
"""

from __future__ import annotations

import numpy as np
import pyarrow.csv as pacsv
import pytest
from scipy.spatial.transform import Rotation

import sensorframes as sf
from sensorframes import cli
from sensorframes.cli import commands


def run(args, capsys):
    code = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


# -- (a) a left-handed --axes is bad usage ------------------------------------------------------------


def test_orient_left_handed_axes_exits_2_naming_right_handed_sets(tmp_path, capsys):
    out = tmp_path / "o.csv"
    code, _, err = run(["orient", commands.sample_path(), "--axes", "ESU", "-o", out], capsys)
    assert code == 2, err
    assert "left-handed" in err and "ESD" in err and "ENU" in err and "Traceback" not in err
    assert not out.exists()


# -- (c) the SciPy target writes SciPy's scalar-last order --------------------------------------------


def test_convert_to_scipy_quaternion_is_scalar_last_by_default(tmp_path, capsys):
    oriented = tmp_path / "ned.csv"
    assert run(["orient", "-o", oriented, "-q"], capsys)[0] == 0
    out = tmp_path / "scipy.csv"
    code, _, err = run(["convert", oriented, "--to-frame", "scipy", "--to-repr", "quaternion", "-o", out], capsys)
    assert code == 0, err
    t = pacsv.read_csv(str(out))
    assert [n for n in t.column_names if n.startswith("q")] == ["qx", "qy", "qz", "qw"]
    q = np.stack([t.column(c).to_numpy() for c in ("qx", "qy", "qz", "qw")], -1)
    # SciPy reads them as they are (scalar last) and gives the NED matrix's transpose (NOTES)
    src = pacsv.read_csv(str(oriented))
    R = sf.NED.matrix(*(src.column(c).to_numpy() for c in ("roll", "pitch", "yaw")))
    np.testing.assert_allclose(Rotation.from_quat(q).as_matrix(), np.swapaxes(R, -1, -2), atol=1e-9)
    # an explicit order still wins
    out2 = tmp_path / "scipy_wxyz.csv"
    assert run(["convert", oriented, "--to-frame", "scipy", "--to-repr", "quaternion", "--to-order", "wxyz",
                "-o", out2, "-q"], capsys)[0] == 0
    assert [n for n in pacsv.read_csv(str(out2)).column_names if n.startswith("q")] == ["q0", "q1", "q2", "q3"]


def test_convert_to_ned_quaternion_stays_scalar_first(tmp_path, capsys):
    oriented = tmp_path / "ned.csv"
    assert run(["orient", "-o", oriented, "-q"], capsys)[0] == 0
    out = tmp_path / "q.csv"
    assert run(["convert", oriented, "--to-repr", "quaternion", "-o", out, "-q"], capsys)[0] == 0
    assert [n for n in pacsv.read_csv(str(out)).column_names if n.startswith("q")] == ["q0", "q1", "q2", "q3"]


# -- (f) the figures: no stray point, and the plot title ---------------------------------------------


@pytest.fixture
def saved_figures(monkeypatch):
    """The matplotlib figures the plotting functions save, captured as they are written."""
    from matplotlib.figure import Figure

    figures = []
    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return figures


def drawn_points(ax):
    """Every finite (x, y) drawn on ``ax`` by a data line (the dotted vertical jump lines excluded)."""
    pts = []
    for line in ax.get_lines():
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        if x.size == 2 and x[0] == x[1] and line.get_linestyle() == ":":
            continue  # an axvline marking a jump
        ok = np.isfinite(x) & np.isfinite(y)
        pts.append(np.stack([x[ok], y[ok]], -1))
    return np.concatenate(pts)


def test_yaw_sweep_figures_have_no_stray_point_at_the_ends(tmp_path, saved_figures):
    from sensorframes.cli import plots

    plots.draw_comparison(tmp_path / "yaw.png", ["ned", "win8"], sweep="yaw")
    (fig,) = saved_figures
    grid = np.array(fig.axes).reshape(4, 2)  # rows roll, pitch, yaw, compass; columns NED, Windows 8
    t = np.arange(721) * 0.5
    # NED yaw = the sweep angle, Windows 8 compass = 360 - sweep angle: straight lines edge to edge,
    # with the end sample drawn as 360 (the same heading as 0), not as a lone dot at 0
    for ax, expect in ((grid[2, 0], t), (grid[3, 1], 360.0 - t), (grid[2, 1], t)):
        pts = drawn_points(ax)
        np.testing.assert_allclose(pts[:, 1], np.interp(pts[:, 0], t, expect), atol=1e-9)
        assert pts[:, 0].min() == 0.0 and pts[:, 0].max() == 360.0
        assert not any(line.get_marker() not in ("None", "", None) for line in ax.get_lines())


def test_roll_sweep_figures_still_mark_real_jumps(tmp_path, saved_figures):
    from sensorframes.cli import plots

    plots.draw_comparison(tmp_path / "roll.png", ["win8"], sweep="roll")
    (fig,) = saved_figures
    roll_ax = fig.axes[0]
    # Windows 8 roll jumps from 90 to -90 at roll 90 and 270: both marked by dotted lines
    marks = sorted(line.get_xdata()[0] for line in roll_ax.get_lines() if line.get_linestyle() == ":")
    assert marks == [pytest.approx(90.25, abs=0.5), pytest.approx(270.25, abs=0.5)]


def test_plot_title_says_no_invalid_rows(tmp_path, capsys, saved_figures):
    oriented = tmp_path / "ned.csv"
    assert run(["orient", "-o", oriented, "-q"], capsys)[0] == 0
    code, _, err = run(["plot", oriented, "-o", tmp_path / "ned.png"], capsys)
    assert code == 0, err
    (fig,) = saved_figures
    assert fig.get_suptitle() == "ned.csv: 3000 rows, no invalid rows"
    bad = tmp_path / "bad.csv"
    bad.write_text("roll,pitch,yaw,compass,inclination,valid\n1,2,3,3,60,true\n4,5,6,6,61,false\n")
    assert run(["plot", bad, "-o", tmp_path / "bad.png"], capsys)[0] == 0
    assert saved_figures[1].get_suptitle() == "bad.csv: 2 rows, 1 invalid rows (gaps)"
