"""How one fact about a log is settled, and the typed record of where it came from.

The rule, in one place (:meth:`Settler.settle`): a value **given** (a command-line flag, a keyword
of :func:`sensorframes.read_log`) wins; else what the **layout** or the log's own **metadata** says;
else what the **data** show when the evidence is strong (confidence >= :data:`STRONG`); else the
fact is **missing**, and :meth:`Settler.refuse` raises :class:`Unsettled` naming every missing fact
and the parameter that settles it, all at once. A given or implied value that strong evidence
contradicts is a warning :class:`Note` (naming the parameter); a layout or header contradicted by
strong evidence is not picked either way: that fact becomes missing.

Messages name *parameters* (``accel_sign``), never an interface's spelling of them: :func:`spell`
renders one the way the interface that runs asks for (:func:`spelling`); the default is Python's
keyword (``accel_sign=``), the command line installs its own (its flags).

NumPy-free: this module holds values and the rule only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Generic, TypeVar

from ..errors import DataError

T = TypeVar("T")

STRONG = 0.8
"""Evidence at or above this confidence settles a fact the flags and the layout leave open."""
CONTRADICTS = 0.5
"""Evidence at or above this confidence that disagrees with a given or implied value is warned about."""


def keyword(parameter: str) -> str:
    """A parameter as Python's keyword: ``accel_sign`` -> ``accel_sign=``."""
    return f"{parameter}="


_SPELLER: list[Callable[[str], str]] = [keyword]


def spell(parameter: str) -> str:
    """``parameter`` (a key such as ``accel_sign``) as the running interface names it (see :func:`spelling`)."""
    return _SPELLER[-1](parameter)


@contextlib.contextmanager
def spelling(speller: Callable[[str], str]) -> Iterator[None]:
    """Within the block, :func:`spell` names parameters with ``speller`` (the command line: its flags).

    A module-level stack rather than a context variable: the worker threads of a run spell as it does."""
    _SPELLER.append(speller)
    try:
        yield
    finally:
        _SPELLER.pop()


class Origin(enum.Enum):
    """Where a settled fact came from, strongest first."""

    FLAG = "flag"
    LAYOUT = "layout"
    METADATA = "metadata"
    DATA = "data"
    RULE = "rule"  # a fact nothing stated, decided by a documented rule (e.g. units that cannot matter)


SAYS = {Origin.FLAG: "flag", Origin.LAYOUT: "layout or header", Origin.METADATA: "log's metadata",
        Origin.DATA: "data", Origin.RULE: "rule"}
"""Who says a fact of each origin, in messages."""


@dataclasses.dataclass(frozen=True)
class Settled(Generic[T]):
    """A settled fact: its ``value``, its :class:`Origin`, why (the evidence or the source) and, for
    data evidence, its confidence in [0, 1]."""

    value: T
    origin: Origin
    why: str = ""
    confidence: float | None = None

    def describe(self) -> str:
        conf = f", confidence {self.confidence:.2f}" if self.confidence is not None else ""
        why = f": {self.why}" if self.why else ""
        return f"{self.value} ({self.origin.value}{why}{conf})"


class Level(enum.Enum):
    INFO = "info"
    WARNING = "warning"


@dataclasses.dataclass(frozen=True)
class Note:
    """What a run decided or doubts: ``level``, the ``message``, and the ``parameter`` (a key such as
    ``accel_sign``; :func:`spell` names it) that settles it, if any."""

    level: Level
    message: str
    parameter: str | None = None

    @property
    def is_warning(self) -> bool:
        return self.level is Level.WARNING


def info(message: str, parameter: str | None = None) -> Note:
    return Note(Level.INFO, message, parameter)


def warning(message: str, parameter: str | None = None) -> Note:
    return Note(Level.WARNING, message, parameter)


@dataclasses.dataclass(frozen=True)
class Told:
    """What the data say about one fact: a value (None: undetermined), a confidence, the evidence."""

    value: Any
    confidence: float
    why: str


@dataclasses.dataclass(frozen=True)
class Missing:
    """A fact nothing settled: what it is, why not, and the parameter (a key such as ``accel_sign``,
    with its choices) that settles it."""

    what: str
    why: str
    parameter: str
    choices: str

    def __str__(self) -> str:
        return f"{self.what} ({self.why}): give {spell(self.parameter)} {self.choices}".rstrip()


class Unsettled(DataError):
    """Facts a log needs that neither the given values, the layout, the metadata nor strong evidence
    settle; ``missing`` names each one with the parameter that settles it (``parameters``: all of them)."""

    def __init__(self, missing: Sequence[Missing], path: str | None = None, what: str = "orient"):
        self.missing = tuple(missing)
        self.parameters = tuple(sorted({m.parameter for m in self.missing}))
        flags = sorted({spell(m.parameter) for m in self.missing})
        super().__init__(f"cannot tell from the data (or the layout) what {what} needs "
                         f"(settled by {', '.join(flags)}):\n  " + "\n  ".join(str(m) for m in self.missing), path)


class Settler:
    """Settles facts one by one with the project's rule and collects the notes and what is missing."""

    def __init__(self, notes: Sequence[Note] = ()):
        self.notes: list[Note] = list(notes)
        self.missing: list[Missing] = []

    def settle(self, what: str, parameter: str, choices: str, *, given: Any = None, implied: Any = None,
               implied_origin: Origin = Origin.LAYOUT, told: Told | None = None,
               required: bool = True) -> Settled | None:
        """``given`` (a flag), else ``implied`` (layout or metadata), else ``told`` when strong; None
        otherwise, recorded as :class:`Missing` when ``required``. See the module notes for
        contradictions."""
        value, conf, why = (told.value, told.confidence, told.why) if told is not None else (None, 0.0, "")
        if given is None and implied is not None and value is not None and value != implied and conf >= STRONG:
            self.missing.append(Missing(what, f"the {SAYS[implied_origin]} says {implied}, the data say {value} "
                                              f"({why}; confidence {conf:.2f})", parameter, choices))
            return None
        if given is not None or implied is not None:
            origin = Origin.FLAG if given is not None else implied_origin
            chosen = given if given is not None else implied
            if value is not None and value != chosen and conf >= CONTRADICTS:
                source = f"{spell(parameter)} {chosen}" if given is not None else \
                    f"the {SAYS[implied_origin]}'s {chosen}"
                self.notes.append(warning(f"{what}: {source}, but the data suggest {value} ({why}; "
                                          f"confidence {conf:.2f})", parameter))
            return Settled(chosen, origin, spell(parameter) if given is not None else "", None)
        if value is not None and conf >= STRONG:
            self.notes.append(info(f"{what} told from the data: {value} ({why}; confidence {conf:.2f})", parameter))
            return Settled(value, Origin.DATA, why, conf)
        if required:
            if value is not None:  # weak evidence: say in words which way it leans before the figures
                why = f"the data favour {value}, but not clearly enough to settle it (confidence {conf:.2f}, " \
                      f"{STRONG:.2f} needed: {why})"
            self.missing.append(Missing(what, why or "no evidence read", parameter, choices))
        return None

    def refuse(self, path: str | None = None, what: str = "orient") -> None:
        """Raise :class:`Unsettled` naming every missing fact (nothing when none is missing)."""
        if self.missing:
            raise Unsettled(self.missing, path, what)
