"""The note's sweep figures, its behaviour table as measured, and plots of orientation logs.

The extracted note lacks its Figures 2-2 to 4-4: the Euler angles while the device, starting flat
and pointing north, turns through 360 degrees in roll, pitch or yaw, in each of the three systems
(sections 2.5, 3.5, 4.5). :func:`sweeps` computes those traces from the frame's own matrix
(Eq 2.2.5, 3.2.5, 4.2.5, global->sensor) and angle extraction (sections 2.6, 3.6, 4.6),
:func:`behaviours` and :func:`behaviour_table` find by code what the traces do (which angles change,
which jump, by how much and where: the section 1.5 table), and :func:`draw_figures` draws them.
:func:`plot_orientation` draws the time series of a ``sensorframes orient`` output file.

Plotting needs matplotlib (and reading files pyarrow), both imported only when used. Figures are
drawn on matplotlib's Agg canvas (``matplotlib.figure.Figure``, no pyplot), so no GUI is ever
opened and the user's matplotlib backend is left alone. Every PNG is written to a temporary file
beside its destination and renamed, so an interrupted run leaves no half-written file.
"""

from __future__ import annotations

import dataclasses
import os
import uuid
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from .euler import Angles
from .frames import ANDROID, NED, WIN8, Frame
from .frames import frame as _frame

SWEEP_STEP = 0.5
"""Step of the sweeps, degrees."""

JUMP_THRESHOLD = 90.0
"""A change larger than this between consecutive samples (degrees) counts as a jump."""

SWEEPS = ("roll", "pitch", "yaw")
ANGLES = ("roll", "pitch", "yaw", "compass")

_TITLES = {"ned": "Aerospace (NED)", "android": "Android (ENU)", "win8": "Windows 8 (ENU)"}
_SECTIONS = {"ned": 2, "android": 3, "win8": 4}
_COLOURS = {"roll": "tab:blue", "pitch": "tab:orange", "yaw": "tab:green", "compass": "tab:purple"}


def sweep_angles() -> np.ndarray:
    """The sweep angle of every sample: 0 to 360 degrees inclusive in steps of :data:`SWEEP_STEP`."""
    return np.linspace(0.0, 360.0, int(round(360.0 / SWEEP_STEP)) + 1)


def _title(f: Frame) -> str:
    return _TITLES.get(f.name, f.name)


def figure_number(f: Frame, sweep: str) -> str:
    """The note's figure number of a sweep, e.g. ``"2-2"`` for the NED roll sweep (``""`` if none)."""
    section = _SECTIONS.get(f.name)
    return f"{section}-{SWEEPS.index(sweep) + 2}" if section else ""


# ---------------------------------------------------------------------------------------------
# sweeps and what they do


def sweeps(frame: Frame | str, continuous: bool = False) -> dict[str, Angles]:
    """The 360-degree roll, pitch and yaw sweeps of ``frame`` from flat, pointing north.

    For each of ``"roll"``, ``"pitch"``, ``"yaw"``: the device turns about that Euler angle's own
    axis, in the frame's own sense of rotation, from 0 to 360 degrees (:func:`sweep_angles`, steps
    of :data:`SWEEP_STEP`) with the other two angles 0. Each sample's global->sensor matrix is
    ``frame.matrix`` of the single-axis rotation (Eq 2.2.5, 3.2.5, 4.2.5), and the traces are
    ``frame.angles(R, continuous=continuous)`` (sections 2.6, 3.6, 4.6): roll, pitch, yaw, compass
    and tilt in degrees, in the frame's ranges, or, with ``continuous=True``, without jumps.
    These are the traces of the note's Figures 2-2..2-4 (NED), 3-2..3-4 (Android), 4-2..4-4
    (Windows 8).
    """
    f = _frame(frame)
    t = sweep_angles()
    zero = np.zeros_like(t)
    args = {"roll": (t, zero, zero), "pitch": (zero, t, zero), "yaw": (zero, zero, t)}
    return {name: f.angles(f.matrix(*a), continuous=continuous) for name, a in args.items()}


@dataclasses.dataclass(frozen=True)
class Jump:
    """A discontinuity of a sweep trace.

    ``at`` is the sweep angle where it happens, in (-180, 180] degrees, located to within the
    sampling step and given to the nearest degree; ``before`` and ``after`` are the trace's limits
    on either side (the neighbouring samples extrapolated to ``at`` with the local slope), so
    ``size = after - before``. ``wrap`` marks a modulo-360 jump (|size| near 360): the same angle
    written the other way, as opposed to a change of Euler solution (|size| near 180).
    """

    at: float
    before: float
    after: float

    @property
    def size(self) -> float:
        return self.after - self.before

    @property
    def wrap(self) -> bool:
        return abs(self.size) > 270.0


@dataclasses.dataclass(frozen=True)
class Behaviour:
    """What one angle trace does during one sweep (degrees).

    ``unchanged``: the trace stays within 1e-6 of its start. ``start``, ``low``, ``high``: first,
    smallest and largest value. ``jumps``: the discontinuities (steps over :data:`JUMP_THRESHOLD`).
    ``turns``: values where the trace smoothly reverses direction (e.g. NED pitch at 90 and -90
    during a pitch sweep). ``story``: the trace told in order, e.g. ``"0, rises to 90, jumps to
    -90 at roll 90, ..."``.
    """

    angle: str
    sweep: str
    unchanged: bool
    start: float
    low: float
    high: float
    jumps: tuple[Jump, ...]
    turns: tuple[float, ...]
    story: str

    @property
    def flips(self) -> tuple[Jump, ...]:
        """Jumps that are not modulo-360 wraps (a change of Euler solution)."""
        return tuple(j for j in self.jumps if not j.wrap)

    @property
    def wraps(self) -> tuple[Jump, ...]:
        return tuple(j for j in self.jumps if j.wrap)

    def summary(self) -> str:
        """One phrase in the terms of the note's section 1.5 table, e.g. ``"jumps 180 at roll ±90"``."""
        if self.unchanged:
            return f"no change (stays {_fmt(self.start)})"
        parts = []
        if self.turns:
            parts.append("turns back smoothly at " + " and ".join(_fmt(v) for v in self.turns))
        for wrap, word in ((False, "jumps"), (True, "wraps")):
            groups: dict[float, list[float]] = {}
            for j in self.jumps:
                if j.wrap == wrap:
                    groups.setdefault(round(abs(j.size), 1), []).append(j.at)
            for size, places in groups.items():
                tail = " (modulo 360)" if wrap else ""
                parts.append(f"{word} {_fmt(size)} at {self.sweep} {_places(places)}{tail}")
        if not self.jumps:
            parts.insert(0, f"continuous over [{_fmt(self.low)}, {_fmt(self.high)}]")
        return "; ".join(parts)


def _fmt(x: float) -> str:
    """A number of degrees for the table: to 0.1, without a trailing .0, never -0."""
    x = round(float(x), 1) + 0.0
    return f"{x:.0f}" if x == int(x) else f"{x:.1f}"


def _places(places: Sequence[float]) -> str:
    """Sweep angles where jumps happen, ``±90`` where both signs occur."""
    out = []
    for p in sorted(set(places), key=lambda v: (abs(v), -v)):
        if p > 0 and -p in places:
            out.append(f"±{_fmt(p)}")
        elif not (p < 0 and -p in places):
            out.append(_fmt(p))
    return " and ".join(out)


def _wrap_sweep(x: float) -> float:
    """A sweep angle into (-180, 180]."""
    x = float(x) % 360.0
    return x - 360.0 if x > 180.0 else x + 0.0


def measure(trace, sweep=None, sweep_name: str = "sweep") -> Behaviour:
    """Find what an angle trace does along a sweep: change, jumps, turning points.

    ``trace`` is in degrees, one value per sample of ``sweep`` (default :func:`sweep_angles`).
    A jump is a step larger than :data:`JUMP_THRESHOLD` between consecutive samples; its place is
    the midpoint of the two samples rounded to the nearest degree and its size the step less the
    smooth change the neighbouring steps show (so 89.5 -> -90 at 0.5-degree steps is a jump of 180
    from 90 to -90). Turning points are sign changes of the steps that are not jumps.
    """
    v = np.asarray(trace, dtype=np.float64)
    t = sweep_angles() if sweep is None else np.asarray(sweep, dtype=np.float64)
    if v.ndim != 1 or v.shape != t.shape or v.size < 2:
        raise ValueError(f"trace and sweep must be 1-D of the same length >= 2, got {v.shape} and {t.shape}")
    d = np.diff(v)
    big = np.abs(d) > JUMP_THRESHOLD
    smooth = np.where(big, 0.0, d)
    h = np.diff(t)
    slope = smooth / h
    jumps = []
    for k in np.flatnonzero(big):  # a handful of jumps per trace: a loop over events, not samples
        left = slope[k - 1] if k > 0 else slope[k + 1] if k + 1 < d.size else 0.0
        right = slope[k + 1] if k + 1 < d.size else left
        at = float(np.round(0.5 * (t[k] + t[k + 1])))
        before = v[k] + left * (at - t[k])
        after = v[k + 1] - right * (t[k + 1] - at)
        jumps.append((k, at, Jump(_wrap_sweep(at), round(before, 6) + 0.0, round(after, 6) + 0.0)))
    # direction of each step that moves: +1 / -1; turning points where it changes between jumps
    eps = 1e-9
    sign = np.sign(np.where(np.abs(smooth) > eps, smooth, 0.0))
    moving = np.flatnonzero(sign != 0)
    jump_idx = np.flatnonzero(big)
    turns = []
    if moving.size > 1:
        change = np.flatnonzero(sign[moving[1:]] != sign[moving[:-1]])
        for c in change:
            a, b = moving[c], moving[c + 1]
            if not np.any((jump_idx >= a) & (jump_idx <= b)):
                turns.append(round(float(v[b]), 6) + 0.0)
    unchanged = bool(np.nanmax(np.abs(v - v[0])) <= 1e-6)
    story = _story(v, t, sign, jumps, sweep_name)
    return Behaviour(
        angle="",
        sweep=sweep_name,
        unchanged=unchanged,
        start=float(v[0]) + 0.0,
        low=float(np.nanmin(v)) + 0.0,
        high=float(np.nanmax(v)) + 0.0,
        jumps=tuple(j for _, _, j in jumps),
        turns=tuple(turns),
        story=story,
    )


def _story(v, t, sign, jumps, sweep_name) -> str:
    """The trace in order: start value, smooth runs (rises/falls to), jumps (to, where)."""
    words = [_fmt(v[0])]
    events = [(k, j) for k, _, j in jumps]
    cuts = [0] + [k + 1 for k, _ in events] + [v.size]
    for n, (lo, hi) in enumerate(zip(cuts[:-1], cuts[1:])):
        # smooth part: steps lo .. hi-2 (samples lo .. hi-1); split where direction changes
        seg = sign[lo : hi - 1]
        start = lo
        while start < hi - 1:
            s = seg[start - lo]
            end = start
            while end < hi - 1 and seg[end - lo] in (s, 0):
                end += 1
            if s != 0:
                last = events[n][1].before if end == hi - 1 and n < len(events) else v[end]
                words.append(("rises to " if s > 0 else "falls to ") + _fmt(last))
            start = end
        if n < len(events):
            j = events[n][1]
            words.append(f"jumps to {_fmt(j.after)} at {sweep_name} {_fmt(j.at)}")
    return ", ".join(words)


def behaviours(frames: Iterable[Frame | str] = (NED, ANDROID, WIN8), continuous: bool = False
               ) -> dict[str, dict[str, dict[str, Behaviour]]]:
    """``result[frame name][sweep][angle]``: the :class:`Behaviour` of every trace of :func:`sweeps`.

    Sweeps are ``"roll"``, ``"pitch"``, ``"yaw"``; angles ``"roll"``, ``"pitch"``, ``"yaw"``,
    ``"compass"`` (degrees).
    """
    t = sweep_angles()
    out: dict[str, dict[str, dict[str, Behaviour]]] = {}
    for f in map(_frame, frames):
        out[f.name] = {}
        for sweep, ang in sweeps(f, continuous=continuous).items():
            out[f.name][sweep] = {
                a: dataclasses.replace(measure(getattr(ang, a), t, sweep), angle=a) for a in ANGLES
            }
    return out


def _table(frames: Iterable[Frame | str], continuous: bool) -> str:
    frames = [_frame(f) for f in frames]
    measured = behaviours(frames, continuous=continuous)
    kind = "continuous traces, continuous=True" if continuous else "angles in each frame's ranges"
    lines = [
        f"Behaviour during 360-degree sweeps from flat, pointing north, as measured ({kind});",
        f"{_fmt(SWEEP_STEP)}-degree steps, a jump is a step over {_fmt(JUMP_THRESHOLD)} degrees, "
        "places are sweep angles in (-180, 180]",
    ]
    for sweep in SWEEPS:
        figs = ", ".join(n for n in (figure_number(f, sweep) for f in frames) if n)
        others = " and ".join(a for a in SWEEPS if a != sweep)
        lines += ["", f"Behaviour during ±180 deg {sweep} rotation at zero {others}"
                  + (f" (Figures {figs})" if figs else "")]
        for f in frames:
            lines.append(f"  {_title(f)}")
            rows = measured[f.name][sweep]
            done: set[str] = set()
            for a in ANGLES:
                if a in done:
                    continue
                same = [b for b in ANGLES if b not in done and rows[b].summary() == rows[a].summary()
                        and rows[b].story == rows[a].story]
                done.update(same)
                name = "/".join(same) + ":"
                b = rows[a]
                lines.append(f"    {name:<21}{b.summary()}")
                if not b.unchanged:
                    lines.append(f"      trace: {b.story}")
    return "\n".join(lines)


def behaviour_table(frames: Iterable[Frame | str] = (NED, ANDROID, WIN8)) -> str:
    """The note's section 1.5 behaviour table ("Behavior during ±180 deg roll / pitch rotation", plus
    yaw) as measured from :func:`sweeps`: for each sweep and frame, which angles change, which jump,
    by how much and where (:func:`measure`), and each trace in order. Text, one screen wide.
    """
    return _table(frames, continuous=False)


# ---------------------------------------------------------------------------------------------
# drawing


def _figure_class():
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'sensorframes[cli]'") from exc
    return Figure


def _save(fig, path: Path, dpi: int) -> Path:
    """Write ``fig`` as PNG to ``path`` through a temporary file renamed at the end."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "xb") as fh:  # default permissions, unlike mkstemp's 0600
            fig.savefig(fh, format="png", dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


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


def _draw_sweep(axes, f: Frame, sweep: str, ang: Angles, t: np.ndarray, continuous: bool,
                label_x: bool = True) -> None:
    """Four stacked panels (roll, pitch, yaw, compass) of one sweep; jumps drawn as gaps."""
    for ax, a in zip(axes, ANGLES):
        y = np.asarray(getattr(ang, a), dtype=float)
        xs, ys = _broken(t, y)
        ax.plot(xs, ys, color=_COLOURS[a], lw=1.6)
        for k in np.flatnonzero(np.abs(np.diff(y)) > JUMP_THRESHOLD):
            ax.axvline(0.5 * (t[k] + t[k + 1]), color="0.5", lw=0.8, ls=":")
            ax.plot(t[k : k + 2], y[k : k + 2], ls="none", marker="o", ms=3.5, color=_COLOURS[a], clip_on=False)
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


def _sweep_title(f: Frame, sweep: str, continuous: bool) -> str:
    others = " and ".join(a for a in SWEEPS if a != sweep)
    number = figure_number(f, sweep)
    head = f"Figure {number}: " if number else ""
    tail = "\ncontinuous traces (continuous=True)" if continuous else "\nangles in the system's ranges"
    return f"{head}360° {sweep} rotation at zero {others}\n{_title(f)}{tail}"


def draw_figures(out_dir: str | os.PathLike = "figures", continuous: bool = True) -> tuple[list[Path], str]:
    """Draw the note's Figures 2-2..2-4, 3-2..3-4, 4-2..4-4 as PNG files in ``out_dir``.

    One file per system and sweep (roll, pitch, yaw, compass in degrees against the sweep angle,
    :func:`sweeps`), named ``fig2-2_ned_roll.png`` etc.; with ``continuous=True`` also the same
    nine with continuous traces (``..._continuous.png``), 18 files. Jumps (steps over
    :data:`JUMP_THRESHOLD` degrees) are drawn as gaps marked by a dotted vertical line. Returns
    the paths written and the behaviour table (:func:`behaviour_table`, plus, with
    ``continuous=True``, the same measured on the continuous traces).
    """
    Figure = _figure_class()
    out = Path(out_dir)
    t = sweep_angles()
    paths: list[Path] = []
    for cont in (False, True) if continuous else (False,):
        for f in (NED, ANDROID, WIN8):
            for sweep, ang in sweeps(f, continuous=cont).items():
                fig = Figure(figsize=(6.4, 7.2), layout="constrained")
                axes = fig.subplots(4, 1, sharex=True)
                _draw_sweep(axes, f, sweep, ang, t, cont)
                fig.suptitle(_sweep_title(f, sweep, cont), fontsize=11)
                name = f"fig{figure_number(f, sweep)}_{f.name}_{sweep}" + ("_continuous" if cont else "")
                paths.append(_save(fig, out / f"{name}.png", dpi=90))
    table = behaviour_table()
    if continuous:
        table += "\n\n" + _table((NED, ANDROID, WIN8), continuous=True)
    return paths, table


def draw_comparison(out_png: str | os.PathLike, frames: Sequence[Frame | str] = (NED, WIN8),
                    sweep: str = "roll", dpi: int = 72) -> Path:
    """The ``sweep`` of several systems side by side (the README's figure: NED and Windows 8 roll)."""
    Figure = _figure_class()
    frames = [_frame(f) for f in frames]
    t = sweep_angles()
    fig = Figure(figsize=(4.0 * len(frames), 6.4), layout="constrained")
    grid = fig.subplots(4, len(frames), sharex=True, squeeze=False)
    for col, f in enumerate(frames):
        _draw_sweep(grid[:, col], f, sweep, sweeps(f)[sweep], t, False)
        number = figure_number(f, sweep)
        grid[0, col].set_title((f"Figure {number}: " if number else "") + _title(f), fontsize=10)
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

TIME_COLUMNS = ("Time (s)", "time", "t")
_PLOT_COLUMNS = ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "valid")
_TRUE = {"1", "true", "t", "yes", "y"}


def _is_parquet(path: Path) -> bool:
    return path.is_dir() or path.suffix.lower() in (".parquet", ".pq")


def _default_png(path: Path) -> Path:
    name = path.name
    for ext in (".csv.gz", ".csv", ".parquet", ".pq"):
        if name.lower().endswith(ext):
            return path.with_name(name[: -len(ext)] + ".png")
    return path.with_name(name + ".png")


def _as_flags(col) -> np.ndarray:
    """The ``valid`` column as booleans: bool, numbers (non-zero) or text (true/1/yes); null is False."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if pa.types.is_boolean(col.type):
        return np.asarray(pc.fill_null(col, False).to_numpy(zero_copy_only=False), dtype=bool)
    if pa.types.is_integer(col.type) or pa.types.is_floating(col.type):
        x = np.asarray(col.to_numpy(zero_copy_only=False), dtype=float)
        return np.nan_to_num(x, nan=0.0) != 0
    text = pc.utf8_lower(pc.utf8_trim_whitespace(pc.cast(col, pa.string())))
    return np.asarray([s in _TRUE for s in text.to_pylist()], dtype=bool)


def load_orientation(path: str | os.PathLike) -> tuple[np.ndarray, str, dict[str, np.ndarray]]:
    """Read the columns :func:`plot_orientation` draws from an ``orient`` output file.

    ``path`` is ``.csv``, ``.csv.gz`` or ``.parquet`` (a file or a Parquet dataset folder). Returns
    ``(x, x_label, columns)``: the time column (``Time (s)``, ``time`` or ``t``, matched
    case-insensitively) or the sample index when there is none, and float arrays of the present
    columns among ``roll, pitch, yaw, compass, tilt, inclination`` (degrees), with rows whose
    ``valid`` flag is false (or 0, or empty) set to NaN, and ``columns["valid"]`` (bool; all true
    when the file has no ``valid`` column). Raises ``FileNotFoundError`` for a missing
    file and ``ValueError`` naming the file and the columns found when no angle column is present.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if _is_parquet(path):
        import pyarrow.parquet as pq

        names = pq.read_schema(path).names if path.is_file() else pq.ParquetDataset(path).schema.names
    else:
        import pyarrow.csv as pcsv

        with pcsv.open_csv(path) as reader:
            names = reader.schema.names
    lower = {n.lower(): n for n in names}
    time_col = next((lower[c.lower()] for c in TIME_COLUMNS if c.lower() in lower), None)
    wanted = [lower[c] for c in _PLOT_COLUMNS if c in lower]
    if not any(c in lower for c in ("roll", "pitch", "yaw", "compass", "inclination")):
        raise ValueError(
            f"{path}: not an orientation file: columns found are {', '.join(names) or '(none)'}; "
            "expected roll, pitch, yaw, compass, tilt, inclination, valid (from `sensorframes orient`)"
        )
    cols = wanted + ([time_col] if time_col else [])
    if _is_parquet(path):
        table = pq.read_table(path, columns=cols)
    else:
        table = pcsv.read_csv(path, convert_options=pcsv.ConvertOptions(include_columns=cols))
    n = table.num_rows
    valid = _as_flags(table.column(lower["valid"])) if "valid" in lower else np.ones(n, dtype=bool)
    data: dict[str, np.ndarray] = {}
    for c in _PLOT_COLUMNS[:-1]:
        if c in lower:
            try:
                x = np.asarray(table.column(lower[c]).to_numpy(zero_copy_only=False), dtype=float)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{path}: column {lower[c]!r} is not numeric") from exc
            data[c] = np.where(valid, x, np.nan)
    if time_col:
        try:
            x = np.asarray(table.column(time_col).to_numpy(zero_copy_only=False), dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: time column {time_col!r} is not numeric") from exc
        label = time_col
    else:
        x, label = np.arange(n, dtype=float), "sample"
    data["valid"] = valid
    return x, label, data


def plot_orientation(path: str | os.PathLike, out_png: str | os.PathLike | None = None) -> Path:
    """Draw roll, pitch, yaw/compass and inclination of an ``orient`` output file as a PNG.

    ``path``: ``.csv``, ``.csv.gz`` or ``.parquet`` with columns ``roll, pitch, yaw, compass, tilt,
    inclination, q0..q3, valid`` (degrees) and optionally a time column (:func:`load_orientation`).
    Four panels against time (or sample index): roll; pitch; compass heading (and yaw where it
    differs, as in Windows 8); geomagnetic inclination. Rows flagged invalid are gaps; so are jumps
    of more than :data:`JUMP_THRESHOLD` degrees between consecutive rows (range wraps and Euler
    solution changes), so that no vertical line crosses the plot. ``out_png`` defaults to the input's
    name with ``.png``. Returns the path written.
    """
    Figure = _figure_class()
    path = Path(path)
    x, xlabel, data = load_orientation(path)
    out = _default_png(path) if out_png is None else Path(out_png)
    n = x.size
    invalid = int(np.count_nonzero(~data.pop("valid")))
    panels = [
        ("roll", ["roll"]),
        ("pitch", ["pitch"]),
        ("heading", ["compass", "yaw"]),
        ("inclination", ["inclination"]),
    ]
    fig = Figure(figsize=(9.0, 7.5), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True)
    for ax, (title, names) in zip(axes, panels):
        drawn = []
        for name in names:
            if name not in data:
                continue
            y = data[name]
            if name == "yaw" and "compass" in data and np.allclose(y, data["compass"], equal_nan=True):
                continue  # yaw is the compass heading in NED and Android: one line
            xs, ys = _broken(x, y) if name != "inclination" else (x, y)
            style = {"lw": 1.0, "color": _COLOURS.get(name, "tab:red")}
            if drawn:
                style.update(lw=0.8, ls="--")
            ax.plot(xs, ys, label=name, **style)
            drawn.append(name)
        if "compass" in drawn and "yaw" not in drawn and "yaw" in data:
            drawn[drawn.index("compass")] = "compass = yaw"
        if title == "heading" and drawn:
            from matplotlib.ticker import MultipleLocator

            lo, hi = ax.get_ylim()
            if lo >= -20.0 and hi <= 380.0:  # headings in [0, 360): show the whole circle
                ax.set_ylim(-10.0, 370.0)
            if hi - lo > 180.0:
                ax.yaxis.set_major_locator(MultipleLocator(90.0))
        ax.set_ylabel(f"{' / '.join(drawn) or title} (deg)")
        if len(drawn) > 1:
            ax.legend(loc="upper right", fontsize=8)
        if not drawn:
            ax.text(0.5, 0.5, f"no {title} column", transform=ax.transAxes, ha="center", va="center")
        ax.grid(True, color="0.9", lw=0.6)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(f"{path.name}: {n} rows, {invalid} invalid (gaps)", fontsize=11)
    return _save(fig, out, dpi=100)
