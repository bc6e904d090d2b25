"""Drawing: the note's sweep figures (from :mod:`sensorframes.sweeps`) and plots of ``orient`` outputs.

Figures are drawn on matplotlib's Agg canvas (``matplotlib.figure.Figure``, no pyplot), so no GUI
is ever opened and the user's matplotlib backend is left alone. Every PNG goes through the one
atomic writer (:func:`sensorframes.cli.write.write_atomically`).
"""

from __future__ import annotations

import datetime
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import sensorframes as sf
from sensorframes.sweeps import ANGLES, JUMP_THRESHOLD, SWEEPS, behaviour_table, figure_number, sweep_angles, sweeps

from ..report.angles import heading_axis, wrap_breaks, wrapped
from .plotdata import HEADINGS, OrientationFile, load_orientation
from .write import write_atomically

__all__ = ["OrientationFile", "default_png", "draw_figures", "draw_orientation", "load_orientation",
           "plot_orientation"]

COLOURS = {"roll": "tab:blue", "pitch": "tab:orange", "yaw": "tab:green", "compass": "tab:purple",
           "true_heading": "tab:brown"}



def _figure_class():
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'sensorframes[cli]'") from exc
    return Figure


def _save(fig, path: Path, dpi: int, overwrite: bool = True) -> Path:
    """Write ``fig`` as PNG to ``path`` (its folder is created) through the atomic writer.

    Without ``overwrite`` a file that appears at ``path`` meanwhile is left alone (``UsageError``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_atomically(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi), overwrite=overwrite)


def _broken(x: np.ndarray, y: np.ndarray, threshold: float = JUMP_THRESHOLD):
    """``x, y`` with a NaN inserted at every jump of ``y`` (so no vertical line is drawn across it)."""
    cut = np.flatnonzero(np.abs(np.diff(y)) > threshold) + 1
    if cut.size == 0:
        return x, y
    return np.insert(x.astype(float), cut, np.nan), np.insert(y.astype(float), cut, np.nan)


def _degree_ticks(ax, lo: float, hi: float) -> None:
    from matplotlib.ticker import MultipleLocator

    span = hi - lo
    step = 90.0 if span > 360 else 45.0 if span > 90 else 15.0 if span > 20 else None
    if step:
        ax.yaxis.set_major_locator(MultipleLocator(step))


def _join_edge_wraps(y: np.ndarray) -> np.ndarray:
    """``y`` with a modulo-360 wrap at the sweep's first or last step written as the same angle ±360.

    A heading in [0, 360) is 0 at the sweep's end where it is 360 on the way there (NED yaw at
    360, Windows 8 compass ``360 - yaw`` at 0): drawn as read, that one sample is a lone dot at 0
    on the far side of the axis. Drawn as 360 (the same direction) the trace reaches the edge.
    """
    y = y.copy()
    d = np.diff(y)
    if y.size > 2 and abs(d[0]) > 270.0:
        y[0] += 360.0 * np.sign(d[0])
    if y.size > 2 and abs(d[-1]) > 270.0:
        y[-1] -= 360.0 * np.sign(d[-1])
    return y


def _draw_sweep(axes, f: sf.Frame, sweep: str, ang: sf.Angles, t: np.ndarray, continuous: bool,
                label_x: bool = True) -> None:
    """Four stacked panels (roll, pitch, yaw, compass) of one sweep; jumps drawn as gaps."""
    for ax, a in zip(axes, ANGLES):
        y = _join_edge_wraps(np.asarray(getattr(ang, a), dtype=float))
        xs, ys = _broken(t, y)
        ax.plot(xs, ys, color=COLOURS[a], lw=1.6)
        for k in np.flatnonzero(np.abs(np.diff(y)) > JUMP_THRESHOLD):
            ax.axvline(0.5 * (t[k] + t[k + 1]), color="0.5", lw=0.8, ls=":")
            ax.plot(t[k : k + 2], y[k : k + 2], ls="none", marker="o", ms=3.5, color=COLOURS[a], clip_on=False)
        lo, hi = float(np.nanmin(y)), float(np.nanmax(y))
        if hi - lo < 1.0:
            mid = 0.5 * (hi + lo)
            ax.set_ylim(mid - 20.0, mid + 20.0)
        else:
            pad = 0.08 * (hi - lo)
            ax.set_ylim(lo - pad, hi + pad)
        _degree_ticks(ax, *ax.get_ylim())
        ax.set_ylabel(f"{a} (deg)")
        ax.grid(True, color="0.9", lw=0.6)
        ax.set_xlim(0.0, 360.0)
    from matplotlib.ticker import MultipleLocator

    axes[-1].xaxis.set_major_locator(MultipleLocator(45.0))
    if label_x:
        axes[-1].set_xlabel(f"{sweep} rotation from flat, pointing north (deg)")


def _sweep_title(f: sf.Frame, sweep: str, continuous: bool) -> str:
    others = " and ".join(a for a in SWEEPS if a != sweep)
    number = figure_number(f, sweep)
    head = f"Figure {number}: " if number else ""
    tail = "\ncontinuous traces (continuous=True)" if continuous else "\nangles in the system's ranges"
    return f"{head}360° {sweep} rotation at zero {others}\n{f.title}{tail}"


def draw_figures(out_dir: str | os.PathLike = "figures", continuous: bool = True) -> tuple[list[Path], str]:
    """Draw the note's Figures 2-2..2-4, 3-2..3-4, 4-2..4-4 as PNG files in ``out_dir``.

    One file per system and sweep (roll, pitch, yaw, compass in degrees against the sweep angle,
    :func:`sweeps`), named ``fig2-2_ned_roll.png`` etc.; with ``continuous=True`` also the same
    nine with continuous traces (``..._continuous.png``), 18 files. Jumps (steps over
    :data:`JUMP_THRESHOLD` degrees) are drawn as gaps marked by a dotted vertical line; a modulo-360
    wrap at the sweep's first or last sample is drawn as the same angle ±360 instead. Returns
    the paths written and the behaviour table (:func:`behaviour_table`, plus, with
    ``continuous=True``, the same measured on the continuous traces).
    """
    Figure = _figure_class()
    out = Path(out_dir)
    t = sweep_angles()
    paths: list[Path] = []
    for cont in (False, True) if continuous else (False,):
        for f in sf.FRAMES.values():
            for sweep, ang in sweeps(f, continuous=cont).items():
                fig = Figure(figsize=(6.4, 7.2), layout="constrained")
                axes = fig.subplots(4, 1, sharex=True)
                _draw_sweep(axes, f, sweep, ang, t, cont)
                fig.suptitle(_sweep_title(f, sweep, cont), fontsize=11)
                name = f"fig{figure_number(f, sweep)}_{f.name}_{sweep}" + ("_continuous" if cont else "")
                paths.append(_save(fig, out / f"{name}.png", dpi=90))
    table = behaviour_table()
    if continuous:
        table += "\n\n" + behaviour_table(continuous=True)
    return paths, table


def draw_comparison(out_png: str | os.PathLike, frames: Sequence[sf.Frame | str] = ("ned", "win8"),
                    sweep: str = "roll", dpi: int = 72) -> Path:
    """The ``sweep`` of several systems side by side (the README's figure: NED and Windows 8 roll)."""
    Figure = _figure_class()
    frames = [sf.frame(f) for f in frames]
    t = sweep_angles()
    fig = Figure(figsize=(4.0 * len(frames), 6.4), layout="constrained")
    grid = fig.subplots(4, len(frames), sharex=True, squeeze=False)
    for col, f in enumerate(frames):
        _draw_sweep(grid[:, col], f, sweep, sweeps(f)[sweep], t, False)
        number = figure_number(f, sweep)
        grid[0, col].set_title((f"Figure {number}: " if number else "") + f.title, fontsize=10)
    for row in grid:  # one y scale per row, so that the systems compare at a glance
        lo = min(ax.get_ylim()[0] for ax in row)
        hi = max(ax.get_ylim()[1] for ax in row)
        for ax in row:
            ax.set_ylim(lo, hi)
            _degree_ticks(ax, lo, hi)
    others = " and ".join(a for a in SWEEPS if a != sweep)
    fig.suptitle(f"360° {sweep} rotation at zero {others}, from flat pointing north", fontsize=11)
    return _save(fig, Path(out_png), dpi=dpi)


# ---------------------------------------------------------------------------------------------
# orientation logs

def default_png(path: Path) -> Path:
    """The input's name with ``.png`` for its table extension."""
    name = path.name
    for ext in (".csv.gz", ".csv", ".parquet", ".pq"):
        if name.lower().endswith(ext):
            return path.with_name(name[: -len(ext)] + ".png")
    return path.with_name(name + ".png")


def _time_label(f: OrientationFile) -> tuple[float, str]:
    """(divisor, x label): seconds since the first sample shown in s, min or h by the span, and what the
    time column held."""
    if f.time_column is None:
        return 1.0, "sample (no time column)"
    if f.time_unit is None:
        return 1.0, f"{f.time_column} since its first value (its unit could not be told)"
    span = float(np.nanmax(f.time)) if np.isfinite(f.time).any() else 0.0
    scale, shown = (3600.0, "h") if span > 3 * 3600 else (60.0, "min") if span > 300 else (1.0, "s")
    base = {"epoch": "since the epoch", "since start": "since the start", "offset": "from an offset (e.g. boot)"}
    held = f"'{f.time_column}': {f.time_unit} {base.get(f.time_base or '', '')}".rstrip()
    if f.start_epoch_s is not None:
        start = datetime.datetime.fromtimestamp(f.start_epoch_s, datetime.timezone.utc)
        held += f", starting {start:%Y-%m-%d %H:%M:%S} UTC"
    return scale, f"time since the first sample ({shown}); {held}"


def _heading_panel(ax, x: np.ndarray, data: dict[str, np.ndarray], yaw_is_compass: bool) -> list[str]:
    """Compass, true heading and (unless ``yaw_is_compass``) yaw on one turn centred on their mean,
    each line broken where it crosses an end (no line across the panel). Returns the names drawn."""
    from matplotlib.ticker import FixedLocator

    names = [c for c in HEADINGS if c in data]
    if "yaw" in names and "compass" in data and yaw_is_compass:
        names.remove("yaw")  # yaw is the compass heading in NED and Android: one line
    if not names:
        return []
    axis = heading_axis([data[c] for c in names])
    for k, name in enumerate(names):
        xs, ys = wrap_breaks(x, wrapped(data[name], axis["lo"]), axis["lo"], axis["hi"])
        ax.plot(xs, ys, label=name, color=COLOURS.get(name, "tab:red"), lw=1.0 if k == 0 else 0.8,
                ls="-" if k == 0 else "--")
    ax.set_ylim(*axis["range"])
    ax.yaxis.set_major_locator(FixedLocator(axis["tickvals"]))
    ax.set_yticklabels(axis["ticktext"])
    return names


def _titles(path: Path, f: OrientationFile, frame: str | None, method: str | None) -> tuple[str, str]:
    """(the figure's title: rows, invalid rows and the frame and method the caller gave; the first panel's:
    the columns the file holds, and that it does not record a frame or method when none was given)."""
    gaps = f"{f.invalid} invalid rows (gaps)" if f.invalid else "no invalid rows"
    said = ([f"frame {frame}"] if frame else []) + ([f"method {method}"] if method else [])
    title = f"{path.name}: {f.rows} rows, {gaps}" + (f"; {', '.join(said)}" if said else "")
    if f.run > 1:
        title += f"\ndecimated for drawing: {f.time.size:,} rows kept, each run of {f.run:,} rows by its extremes"
    held = f"holds {', '.join(f.columns)}" + ("" if said else "; frame and method not recorded in the file")
    return title, held


def draw_orientation(path: str | os.PathLike, *, frame: str | None = None, method: str | None = None):
    """The figure :func:`plot_orientation` saves (a ``matplotlib.figure.Figure``), see there."""
    Figure = _figure_class()
    path = Path(path)
    f = load_orientation(path)
    scale, xlabel = _time_label(f)
    x = f.time / scale
    fig = Figure(figsize=(9.0, 7.5), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for ax, name in zip(axes, ("roll", "pitch", "heading", "inclination")):
        if name == "heading":
            drawn = _heading_panel(ax, x, f.columns, f.yaw_is_compass)
        elif name in f.columns:
            xs, ys = _broken(x, f.columns[name]) if name != "inclination" else (x, f.columns[name])
            ax.plot(xs, ys, label=name, lw=1.0, color=COLOURS.get(name, "tab:red"))
            drawn = [name]
        else:
            drawn = []
        ax.set_ylabel(f"{' / '.join(drawn) or name} (deg)")
        if len(drawn) > 1:
            ax.legend(loc="upper right", fontsize=8)
        if not drawn:
            ax.text(0.5, 0.5, f"no {name} column", transform=ax.transAxes, ha="center", va="center")
        ax.grid(True, color="0.9", lw=0.6)
    axes[-1].set_xlabel(xlabel)
    title, held = _titles(path, f, frame, method)
    fig.suptitle(title, fontsize=11)
    axes[0].set_title(held, fontsize=8.5, loc="left", color="0.3")
    return fig


def plot_orientation(path: str | os.PathLike, out_png: str | os.PathLike | None = None,
                     overwrite: bool = True, *, frame: str | None = None, method: str | None = None) -> Path:
    """Draw roll, pitch, heading and inclination of an ``orient`` output file as a PNG.

    ``path``: ``.csv``, ``.csv.gz`` or ``.parquet`` with columns ``roll, pitch, yaw, compass, tilt,
    inclination, q0..q3, valid`` (degrees), optionally ``true_heading`` and a time column in any unit
    and base (:func:`load_orientation`). Four panels against the time since the first sample (s, min
    or h by the span; the sample index without a time column): roll; pitch; heading (compass,
    true_heading when present, and yaw where it differs, as in Windows 8) on one turn centred on
    their mean direction, broken where a line crosses its ends (no line across the panel);
    geomagnetic inclination. Rows flagged invalid are gaps; so are jumps of more than
    :data:`JUMP_THRESHOLD` degrees of roll and pitch (range wraps and Euler solution changes). The
    title says the rows, the invalid ones and ``frame`` and ``method`` when the caller gives them (an
    ``orient`` output does not record them, and nothing is inferred); the first panel's title says
    the columns the file holds.
    ``out_png`` defaults to the input's name with ``.png``; without ``overwrite`` a file that appears
    there during the drawing is left alone (the command line checks an existing one first). Returns
    the path written.
    """
    path = Path(path)
    out = default_png(path) if out_png is None else Path(out_png)
    return _save(draw_orientation(path, frame=frame, method=method), out, dpi=100, overwrite=overwrite)
