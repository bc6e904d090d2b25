"""How the command line names the core's parameters: ``accel_sign`` is ``--accel-sign``.

The core's messages name parameters through :func:`sensorframes.log.settle.spell`; a run of the
command line spells them as its flags (:func:`flags_spoken`), Python as its keywords. The flags of
the facts a user can state about a log are made here from their one declaration
(:data:`sensorframes.log.given.GIVEN_FACTS`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from ..log import settle


def flag(parameter: str) -> str:
    """The command line's flag of a parameter: ``accel_sign`` -> ``--accel-sign``."""
    return "--" + parameter.replace("_", "-")


@contextlib.contextmanager
def flags_spoken() -> Iterator[None]:
    """Within the block, the core's messages name flags (``--accel-sign``), not Python keywords."""
    with settle.spelling(flag):
        yield
