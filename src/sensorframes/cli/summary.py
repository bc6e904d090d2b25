"""Running statistics of a run, mergeable across files: rows, invalid rows, heading, inclination, tilt."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..log import settle

MAX_OTHER_NOTES = 20
"""A merged run's summary names at most this many differing notes of the files after the first (every warning
is named)."""


def _flags(values, n: int) -> np.ndarray:
    """A ``valid`` column as booleans: bool as it is, numbers != 0 (NaN false), text true/1 (any case), nulls false.

    A kept ``valid`` column may arrive as Arrow booleans, numbers or text; ``np.asarray(text,
    dtype=bool)`` would call every non-empty string true.
    """
    if hasattr(values, "to_pylist"):  # an Arrow array (passed through)
        import pyarrow as pa

        if pa.types.is_boolean(values.type):
            values = values.fill_null(False).to_numpy(zero_copy_only=False)
        elif pa.types.is_integer(values.type) or pa.types.is_floating(values.type):
            values = values.cast(pa.float64()).fill_null(float("nan")).to_numpy(zero_copy_only=False)
        else:
            values = values.to_pylist()
    arr = np.asarray(values)
    if arr.dtype.kind in "iuf":
        with np.errstate(invalid="ignore"):
            arr = np.nan_to_num(arr.astype(np.float64), nan=0.0) != 0
    elif arr.dtype.kind != "b":
        arr = np.array([_truthy(v) for v in arr.tolist()], dtype=bool)
    return np.broadcast_to(arr, (n,))


def _truthy(v) -> bool:
    if v is None:
        return False
    if isinstance(v, (str, bytes)):
        text = v.decode(errors="replace") if isinstance(v, bytes) else v
        return text.strip().lower() in ("true", "1")
    try:
        return bool(v == v and v != 0)  # NaN is not valid
    except (TypeError, ValueError):
        return False


@dataclasses.dataclass
class Summary:
    """Running statistics of a run (mergeable, for many files): rows, invalid rows, heading, inclination."""

    rows: int = 0
    invalid: int = 0
    skipped: int = 0
    files: int = 0
    heading_cos: float = 0.0
    heading_sin: float = 0.0
    heading_n: int = 0
    incl_n: int = 0
    incl_sum: float = 0.0
    incl_sq: float = 0.0
    incl_min: float = float("inf")
    incl_max: float = float("-inf")
    tilt_max: float = float("-inf")
    time_first: float | None = None
    time_last: float | None = None
    notes: list = dataclasses.field(default_factory=list)  # what the run decided: method, calibration, north
    label: str = ""  # the file the notes are of (a Dask task's); a merged summary: the first file
    merged: int = 0  # summaries merged into this one
    other_notes: int = 0  # other files' info notes added (named by their file)
    unsaid: int = 0  # other files' differing info notes beyond MAX_OTHER_NOTES, counted only

    def update(self, out: dict[str, object], time: str | None = None) -> None:
        n = len(next(iter(out.values()))) if out else 0
        self.rows += n
        if "valid" in out:
            ok = _flags(out["valid"], n)
        else:
            body = [np.asarray(v) for k, v in out.items() if k in ("roll", "q0", "qw", "r11")]
            ok = np.isfinite(body[0]) if body else np.ones(n, dtype=bool)
        self.invalid += int(n - np.count_nonzero(ok))
        if "compass" in out:  # NaN-aware: a valid row may lack one output (a 6-axis run's inclination)
            c = np.radians(_finite(out["compass"], ok))
            self.heading_cos += float(np.cos(c).sum())
            self.heading_sin += float(np.sin(c).sum())
            self.heading_n += int(c.size)
        if "inclination" in out:
            d = _finite(out["inclination"], ok)
            if d.size:
                self.incl_n += int(d.size)
                self.incl_sum += float(d.sum())
                self.incl_sq += float((d * d).sum())
                self.incl_min = min(self.incl_min, float(d.min()))
                self.incl_max = max(self.incl_max, float(d.max()))
        if "tilt" in out:
            t = _finite(out["tilt"], ok)
            if t.size:
                self.tilt_max = max(self.tilt_max, float(t.max()))
        if time and time in out and n:
            tv = out[time]
            try:
                first, last = (_number(tv[k].as_py() if hasattr(tv[k], "as_py") else tv[k]) for k in (0, -1))
            except (TypeError, ValueError):
                first = last = None
            if first is not None:
                if self.time_first is None:
                    self.time_first = first
                self.time_last = last

    def merge(self, other: Summary) -> Summary:
        for f in ("rows", "invalid", "skipped", "files", "heading_cos", "heading_sin", "heading_n", "incl_n",
                  "incl_sum", "incl_sq"):
            setattr(self, f, getattr(self, f) + getattr(other, f))
        if not self.merged:
            self.notes, self.label = list(other.notes), other.label
        else:
            self._note_other(other)
        self.merged += 1
        self.incl_min = min(self.incl_min, other.incl_min)
        self.incl_max = max(self.incl_max, other.incl_max)
        self.tilt_max = max(self.tilt_max, other.tilt_max)
        if self.time_first is None:
            self.time_first = other.time_first
        if other.time_last is not None:
            self.time_last = other.time_last
        return self

    def _note_other(self, other: Summary) -> None:
        """Another file's notes after the first file's: each typed note (a decision of the run: a
        calibration kept or not, a warning) that the notes do not hold yet, named by its file; every
        warning, and other notes up to :data:`MAX_OTHER_NOTES`, counted beyond. Its figure lines (bias,
        rest) are not repeated: the first file's stand, and a line says so."""
        if self.merged == 1:
            self.notes.append(f"(the lines above are {self.label or 'the first file'}'s; the other files' "
                              "decisions where they differ follow)")
        for note in other.notes:
            if not isinstance(note, settle.Note) or note in self.notes:
                continue
            if not note.is_warning:
                if self.other_notes >= MAX_OTHER_NOTES:
                    self.unsaid += 1
                    continue
                self.other_notes += 1
            self.notes.append(dataclasses.replace(note, message=f"{other.label}: {note.message}"))

    def lines(self) -> list[str]:
        """The one-screen summary."""
        pct = 100.0 * self.invalid / self.rows if self.rows else 0.0
        out = [f"rows:            {self.rows}" + (f" in {self.files} files" if self.files > 1 else "")]
        out.append(f"invalid rows:    {self.invalid} ({pct:.2f}%, degenerate or non-finite; kept, valid=false)")
        if self.skipped:
            out.append(f"skipped rows:    {self.skipped} (malformed, --on-error skip)")
        if self.time_first is not None and self.time_last is not None:
            out.append(f"time:            {_when(self.time_first)} .. {_when(self.time_last)}")
        if self.heading_n:
            r = min(np.hypot(self.heading_cos, self.heading_sin) / self.heading_n, 1.0)
            mean = np.degrees(np.arctan2(self.heading_sin, self.heading_cos)) % 360.0
            spread = np.degrees(np.sqrt(-2.0 * np.log(r))) if r > 0 else float("inf")
            out.append(f"compass heading: circular mean {mean:.1f} deg, circular std {spread:.1f} deg")
        if self.incl_n:
            m = self.incl_sum / self.incl_n
            sd = np.sqrt(max(self.incl_sq / self.incl_n - m * m, 0.0))
            out.append(f"inclination:     mean {m:.2f} deg, std {sd:.2f}, min {self.incl_min:.2f}, "
                       f"max {self.incl_max:.2f}")
        if self.tilt_max > float("-inf"):
            out.append(f"tilt:            max {self.tilt_max:.1f} deg")
        if self.unsaid:
            out.append(f"notes:           {self.unsaid} more of other files, not shown (run a file on its own "
                       "to see its notes)")
        return out


def _finite(values, ok: np.ndarray) -> np.ndarray:
    """The finite values of a column on the rows ``ok`` (float64)."""
    v = np.asarray(values, dtype=np.float64)[ok]
    return v[np.isfinite(v)]


def _number(value) -> float | int:
    """A time stamp as a number: integers (epoch ns, us, ms) stay exact ints, the rest float."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return int(value)
    return float(value)


def _when(t: float | int) -> str:
    """A time stamp as written: integers exactly (1126140000, not 1.12614e+09), fractions to 12 digits."""
    if isinstance(t, int):
        return str(t)
    if np.isfinite(t) and float(t).is_integer() and abs(t) < 2**53:
        return str(int(t))
    return f"{t:.12g}"
