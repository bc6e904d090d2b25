"""The note's 360-degree sweeps and its behaviour table, measured (NumPy only; ``cli.plots`` draws them).

The extracted note lacks its Figures 2-2 to 4-4: the Euler angles while the device, starting flat
and pointing north, turns through 360 degrees in roll, pitch or yaw, in each of the three systems
(sections 2.5, 3.5, 4.5). :func:`sweeps` computes those traces from the frame's own matrix
(Eq 2.2.5, 3.2.5, 4.2.5, global->sensor) and angle extraction (sections 2.6, 3.6, 4.6);
:func:`behaviours` and :func:`behaviour_table` find by code what the traces do (which angles change,
which jump, by how much and where: the section 1.5 table). Every frame of
:data:`sensorframes.FRAMES` is swept, its title and figure numbers read from its row.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

import numpy as np

from .euler import Angles
from .frames import FRAMES, Frame
from .frames import frame as _frame

SWEEP_STEP = 0.5
"""Step of the sweeps, degrees."""

JUMP_THRESHOLD = 90.0
"""A change larger than this between consecutive samples (degrees) counts as a jump."""

SWEEPS = ("roll", "pitch", "yaw")
ANGLES = Angles._fields[:4]  # roll, pitch, yaw, compass


def sweep_angles() -> np.ndarray:
    """The sweep angle of every sample: 0 to 360 degrees inclusive in steps of :data:`SWEEP_STEP`."""
    return np.linspace(0.0, 360.0, int(round(360.0 / SWEEP_STEP)) + 1)


def figure_number(f: Frame, sweep: str) -> str:
    """The note's figure number of a sweep, e.g. ``"2-2"`` for the NED roll sweep (``""`` if none)."""
    return f"{f.section}-{SWEEPS.index(sweep) + 2}" if f.section else ""


# ---------------------------------------------------------------------------------------------
# drawing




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

    ``at`` is the sweep angle where it happens, on the sweep's own scale (0 to 360 degrees, the
    x axis of the figures), located to within the sampling step and given to the nearest degree;
    ``before`` and ``after`` are the trace's limits on either side (the neighbouring samples
    extrapolated to ``at`` with the local slope), so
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
        """One phrase in the terms of the note's section 1.5 table, e.g. ``"jumps 180 at roll 90 and 270"``."""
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
    """Sweep angles where jumps happen, in increasing order (the figures' 0-360 scale)."""
    return " and ".join(_fmt(p) for p in sorted(set(places)))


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
        jumps.append((k, at, Jump(at + 0.0, round(before, 6) + 0.0, round(after, 6) + 0.0)))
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


def behaviours(frames: Iterable[Frame | str] | None = None, continuous: bool = False
               ) -> dict[str, dict[str, dict[str, Behaviour]]]:
    """``result[frame name][sweep][angle]``: the :class:`Behaviour` of every trace of :func:`sweeps`.

    Sweeps are ``"roll"``, ``"pitch"``, ``"yaw"``; angles ``"roll"``, ``"pitch"``, ``"yaw"``,
    ``"compass"`` (degrees).
    """
    t = sweep_angles()
    out: dict[str, dict[str, dict[str, Behaviour]]] = {}
    for f in map(_frame, FRAMES.values() if frames is None else frames):
        out[f.name] = {}
        for sweep, ang in sweeps(f, continuous=continuous).items():
            out[f.name][sweep] = {
                a: dataclasses.replace(measure(getattr(ang, a), t, sweep), angle=a) for a in ANGLES
            }
    return out


def behaviour_table(frames: Iterable[Frame | str] | None = None, continuous: bool = False) -> str:
    """The note's section 1.5 behaviour table ("Behavior during ±180 deg roll / pitch rotation", plus
    yaw) as measured from :func:`sweeps`: for each sweep and frame (default: every row of
    :data:`sensorframes.FRAMES`), which angles change, which jump, by how much and where
    (:func:`measure`), and each trace in order. Text, one screen wide. ``continuous=True`` measures
    the continuous traces instead.
    """
    frames = [_frame(f) for f in (FRAMES.values() if frames is None else frames)]
    measured = behaviours(frames, continuous=continuous)
    kind = "continuous traces, continuous=True" if continuous else "angles in each frame's ranges"
    lines = [
        f"Behaviour during 360-degree sweeps from flat, pointing north, as measured ({kind});",
        f"{_fmt(SWEEP_STEP)}-degree steps, a jump is a step over {_fmt(JUMP_THRESHOLD)} degrees, "
        "places are sweep angles from 0 to 360, as on the figures' x axis",
    ]
    for sweep in SWEEPS:
        figs = ", ".join(n for n in (figure_number(f, sweep) for f in frames) if n)
        others = " and ".join(a for a in SWEEPS if a != sweep)
        lines += ["", f"Behaviour during ±180 deg {sweep} rotation at zero {others}"
                  + (f" (Figures {figs})" if figs else "")]
        for f in frames:
            lines.append(f"  {f.title}")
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

