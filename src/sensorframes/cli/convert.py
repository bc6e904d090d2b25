"""``convert``: which orientation columns to read (:class:`ConvertSpec`), and one chunk re-expressed.

The conventions (the note's frames, Android ``SensorManager``, Windows ``OrientationSensor``,
SciPy ``Rotation``) are the registry :func:`sensorframes.conventions.conventions`; this module
only finds the columns and hands the numbers to it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

import sensorframes as sf
from sensorframes import conventions as registry

from ..errors import UsageError
from ..log.settle import Missing, Note, Unsettled, info
from ..orient.block import ANGLE_COLUMNS
from ..readers.layouts import TIME_NAMES, time_column

REPRESENTATIONS = ("quaternion", "matrix", "euler")
MATRIX_COLUMNS = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
EULER_COLUMNS = ANGLE_COLUMNS
_SIZES = {"quaternion": 4, "matrix": 9, "euler": 3}


def convention_names() -> tuple[str, ...]:
    """The names ``--from-frame``/``--to-frame`` accept, read from the registry at call time."""
    return tuple(registry.conventions())


@dataclasses.dataclass(frozen=True)
class ConvertSpec:
    """What ``convert`` reads (``src_*``) and writes (``dst_*``); ``order`` is ``wxyz`` or ``xyzw``."""

    src_repr: str
    src_columns: tuple[str, ...]
    src_convention: str = "ned"
    src_order: str = "wxyz"
    dst_repr: str = "euler"
    dst_convention: str = "ned"
    dst_order: str = "wxyz"
    passthrough: tuple[str, ...] = ()
    continuous: bool = False
    notes: tuple[Note, ...] = ()  # how the input's convention was settled

    whole_file = False

    @property
    def numeric(self) -> tuple[str, ...]:
        return self.src_columns

    @property
    def outputs(self) -> tuple[str, ...]:
        return self.passthrough

    @property
    def computed(self) -> tuple[str, ...]:
        return self.output_names()[len(self.passthrough):]

    @property
    def time_column(self) -> str | None:
        return next((p for p in self.passthrough if p in TIME_NAMES), None)

    @property
    def stateful(self) -> bool:
        """Continuous traces carry the last angles from one chunk to the next."""
        return self.continuous

    def prepare(self, source) -> tuple[ConvertSpec, list[Note]]:
        return self, []  # its notes are the spec's own (printed with the command's header)

    def chunk(self, columns: dict, previous):
        return convert_chunk(self, columns, previous)

    def summary_lines(self, state) -> list[str]:
        return []

    def time_watch(self, label: str) -> None:
        """No time check: a conversion is row by row."""
        return None

    def describe(self) -> str:
        src = self.src_repr + (f" ({self.src_order})" if self.src_repr == "quaternion" else "")
        dst = self.dst_repr + (f" ({self.dst_order})" if self.dst_repr == "quaternion" else "")
        return f"{src} in {self.src_convention} -> {dst} in {self.dst_convention}"

    def output_names(self) -> tuple[str, ...]:
        if self.dst_repr == "euler":
            body = EULER_COLUMNS
        elif self.dst_repr == "matrix":
            body = MATRIX_COLUMNS
        else:
            body = ("q0", "q1", "q2", "q3") if self.dst_order == "wxyz" else ("qx", "qy", "qz", "qw")
        return tuple(self.passthrough) + body


def _candidates(lower: dict[str, str]) -> dict[str, tuple[tuple[str, ...], str]]:
    """Orientation columns found by name: representation -> (columns, quaternion order)."""
    found: dict[str, tuple[tuple[str, ...], str]] = {}
    if all(f"q{k}" in lower for k in range(4)):
        found["quaternion"] = (tuple(lower[f"q{k}"] for k in range(4)), "wxyz")
    elif all(f"q{c}" in lower for c in "wxyz"):
        found["quaternion"] = (tuple(lower[f"q{c}"] for c in "wxyz"), "wxyz")
    if all(c in lower for c in MATRIX_COLUMNS):
        found["matrix"] = (tuple(lower[c] for c in MATRIX_COLUMNS), "wxyz")
    if all(c in lower for c in ANGLE_COLUMNS[:3]):
        found["euler"] = (tuple(lower[c] for c in ANGLE_COLUMNS[:3]), "wxyz")
    return found


def _source(names, label, src_repr, columns, src_order) -> tuple[str, tuple[str, ...], str]:
    """(representation, columns, order) of the input orientation."""
    if columns is not None:
        cols = tuple(c.strip() for c in columns.split(","))
        rep = src_repr or {n: r for r, n in _SIZES.items()}.get(len(cols))
        if rep is None or len(cols) != _SIZES[rep]:
            raise UsageError(f"--columns needs 4 (quaternion), 9 (matrix) or 3 (Euler) names, got {len(cols)}")
        return rep, cols, src_order or "wxyz"
    lower: dict[str, str] = {}
    for n in names:
        if n.lower() in lower:  # 'q0' and 'Q0' (or one name twice): which one is meant is not ours to guess
            raise UsageError(f"{label}: columns {lower[n.lower()]!r} and {n!r} differ only in case; name the "
                             "orientation columns with --columns A,B,C[,D...]")
        lower[n.lower()] = n
    found = _candidates(lower)
    rep = src_repr or next((r for r in REPRESENTATIONS if r in found), None)
    if rep is None or rep not in found:
        raise UsageError(
            f"{label}: no orientation columns found; columns found: {', '.join(repr(n) for n in names)}.\n"
            "  Expected q0,q1,q2,q3 or qw,qx,qy,qz (quaternion), r11..r33 (matrix) or roll,pitch,yaw;\n"
            "  or name them with --columns A,B,C[,D...] and --from-repr quaternion|matrix|euler"
            " [--order wxyz|xyzw].")
    cols, order = found[rep]
    return rep, cols, src_order if (src_order is not None and rep == "quaternion") else order


def convert_layout(names: Sequence[str], *, src_repr: str | None = None, columns: str | None = None,
                   src_convention: str = "ned", src_order: str | None = None, dst_repr: str = "euler",
                   dst_convention: str | None = None, dst_order: str | None = None, keep: str | None = None,
                   continuous: bool = False, label: str = "input") -> ConvertSpec:
    """Find the orientation columns of ``convert``'s input.

    Without ``columns``: a quaternion ``q0,q1,q2,q3`` (wxyz) or ``qw,qx,qy,qz`` (any column order,
    matched by name), else a matrix ``r11..r33`` (row-major), else Euler ``roll,pitch,yaw`` (deg).
    ``src_repr`` picks one when several are present. The time column passes through, and so do the
    ``keep`` columns. ``dst_order`` defaults to the output convention's own order (scalar last for
    SciPy, scalar first elsewhere).
    """
    names = list(names)
    known = registry.conventions()
    for conv in (src_convention, dst_convention or src_convention):
        if conv not in known:
            raise UsageError(f"unknown convention {conv!r}; expected one of {', '.join(known)}")
    defaulted = dst_convention is None
    dst_convention = dst_convention or src_convention
    for rep in (src_repr, dst_repr):
        if rep is not None and rep not in REPRESENTATIONS:
            raise UsageError(f"unknown representation {rep!r}; expected one of {', '.join(REPRESENTATIONS)}")
    rep, cols, order = _source(names, label, src_repr, columns, src_order)
    euler_frames = ", ".join(n for n, c in known.items() if c.euler)
    if rep == "euler" and not known[src_convention].euler:
        raise UsageError(f"Euler angles are only read in the frames {euler_frames}, not {src_convention!r}")
    if dst_repr == "euler" and not known[dst_convention].euler:
        hint = (f"; give --to-frame {'|'.join(n for n, c in known.items() if c.euler)} (the output's convention, "
                "which defaults to the input's) or --to-repr quaternion|matrix") if defaulted else ""
        raise UsageError(f"Euler angles are only written in the frames {euler_frames}, not {dst_convention!r}{hint}")
    for c in cols:
        if c not in names:
            raise UsageError(f"{label}: no column {c!r}; columns found: {', '.join(repr(n) for n in names)}")
    passthrough = []
    time = time_column(names)
    if time:
        passthrough.append(time)
    for k in (keep.split(",") if keep else []):
        k = k.strip()
        if k not in names:
            raise UsageError(f"{label}: no column {k!r} to keep; columns found: {', '.join(names)}")
        if k not in passthrough and k not in cols:
            passthrough.append(k)
    dst_order = dst_order or known[dst_convention].default_order
    if order not in ("wxyz", "xyzw") or dst_order not in ("wxyz", "xyzw"):
        raise UsageError("quaternion order must be wxyz or xyzw")
    return ConvertSpec(src_repr=rep, src_columns=tuple(cols), src_convention=src_convention, src_order=order,
                       dst_repr=dst_repr, dst_convention=dst_convention, dst_order=dst_order,
                       passthrough=tuple(passthrough), continuous=continuous)


def convert_chunk(spec: ConvertSpec, columns: dict[str, object], previous=None):
    """Re-express the orientation columns of one chunk: (output columns dict, ``previous``)."""
    src = np.stack([columns[c] for c in spec.src_columns], axis=-1)
    known = registry.conventions()
    src_conv, dst_conv = known[spec.src_convention], known[spec.dst_convention]
    R = registry.to_matrix(src_conv, src, spec.src_repr, spec.src_order)
    if src_conv.frame_name != dst_conv.frame_name:
        R = sf.convert_matrix(R, sf.frame(src_conv.frame_name), sf.frame(dst_conv.frame_name))
    out: dict[str, object] = {c: columns[c] for c in spec.passthrough}
    names = spec.output_names()[len(spec.passthrough):]
    values = registry.from_matrix(dst_conv, R, spec.dst_repr, spec.dst_order, continuous=spec.continuous,
                                  previous=previous)
    if spec.dst_repr == "euler":
        for name, v in zip(names, values):
            out[name] = v
        valid = np.isfinite(values.roll)
        if spec.continuous and valid.any():
            k = np.flatnonzero(valid)[-1]
            previous = (values.roll[k], values.pitch[k], values.yaw[k])
        return out, previous
    flat = np.ascontiguousarray(values).reshape(len(src), -1)
    for k, name in enumerate(names):
        out[name] = flat[:, k]
    return out, previous


EVIDENCE_ROWS = 10_000
"""The first rows whose own Euler columns are compared with their quaternion or matrix."""


def settled_source_convention(source, *, src_repr: str | None = None, columns: str | None = None,
                              src_order: str | None = None) -> tuple[str, Note]:
    """The input's convention when ``--from-frame`` is not given, from the file's own evidence.

    A table holding its orientation twice (a quaternion or matrix beside its own ``roll, pitch, yaw``,
    as ``orient`` writes them) says its frame (:func:`sensorframes.conventions.agreeing_conventions`).
    Anything else is not guessed: :class:`~sensorframes.log.settle.Unsettled` names ``--from-frame``
    and its choices (an assumed convention gives wrong angles that look right).
    """
    names = list(source.names)
    known = registry.conventions()
    rep, cols, order = _source(names, source.label, src_repr, columns, src_order)
    lower = {n.lower(): n for n in names}
    euler = tuple(lower[c] for c in ANGLE_COLUMNS[:3] if c in lower)
    agreeing: tuple[str, ...] = ()
    why = "the file holds no roll, pitch, yaw beside its orientation to tell its frame"
    if rep == "euler":
        why = "Euler angles alone do not say their frame"
    elif len(euler) == 3:
        chunk = next(iter(source.reader.chunks(list(cols) + list(euler), on_error="skip")))
        take = slice(0, EVIDENCE_ROWS)
        values = np.stack([np.asarray(chunk.columns[c], dtype=np.float64)[take] for c in cols], axis=-1)
        angles = np.stack([np.asarray(chunk.columns[c], dtype=np.float64)[take] for c in euler], axis=-1)
        agreeing = registry.agreeing_conventions(values, rep, angles, order=order)
        why = ("its roll, pitch, yaw agree with its " + rep + " in " + " and ".join(agreeing) if agreeing
               else f"its roll, pitch, yaw agree with its {rep} in none of the frames")
    if len(agreeing) == 1:
        rows = min(len(values), EVIDENCE_ROWS)
        return agreeing[0], info(f"input convention {agreeing[0]}: {why} (the first {rows:,} rows)", "--from-frame")
    raise Unsettled([Missing("the input's orientation convention", why, "--from-frame", "|".join(known))],
                    source.label, what="convert")
