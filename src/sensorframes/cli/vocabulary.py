"""How the command line names the core's parameters: ``accel_sign`` is ``--accel-sign``.

The core's messages name parameters through :func:`sensorframes.log.settle.spell`; a run of the
command line spells them as its flags (:func:`flags_spoken`), Python as its keywords. The flags of
the facts a user can state about a log are made here from their one declaration
(:data:`sensorframes.log.given.GIVEN_FACTS`).
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator

from ..log import settle
from ..log.given import FACTS

RENAMED = {"rate_hz": "--rate"}
"""Parameters whose flag is not their name with dashes (Python's ``rate_hz`` is ``--rate HZ``)."""


def flag(parameter: str) -> str:
    """The command line's flag of a parameter: ``accel_sign`` -> ``--accel-sign``."""
    return RENAMED.get(parameter) or "--" + parameter.replace("_", "-")


@contextlib.contextmanager
def flags_spoken() -> Iterator[None]:
    """Within the block, the core's messages name flags (``--accel-sign``), not Python keywords."""
    with settle.spelling(flag):
        yield


def add_given(parser: argparse.ArgumentParser, name: str, *, help: str | None = None,
              metavar: str | None = None) -> None:
    """The flag of the given fact ``name``, its form and choices from its declaration; its help the
    declared meaning (``help``: a command's own words for it)."""
    fact = FACTS[name]
    kw: dict = {"choices": fact.choices} if fact.choices is not None else {}
    if metavar or fact.metavar:
        kw["metavar"] = metavar or fact.metavar
    parser.add_argument(flag(name), help=fact.describe(flag) if help is None else help, **kw)
