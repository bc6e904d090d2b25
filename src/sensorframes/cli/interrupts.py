"""SIGINT and SIGTERM as exceptions, raised only where the command can clean up after them.

:func:`on_signal` is the handler :mod:`.main` installs. It records the signal and raises
``KeyboardInterrupt`` (SIGINT) or :class:`Terminated` (SIGTERM) in the main thread, but only once
the command is *armed* (its imports done: an exception raised inside an ``import`` can leave the
import lock held) and outside :func:`deferred` sections (which must not be cut in the middle, such
as starting a Dask cluster or creating a temporary file); a signal recorded there is raised when
the section ends. A second signal is only recorded, so that the cleanup after the first finishes;
a third ends the process at once.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator

STATE: dict[str, object] = {"signal": None, "count": 0, "armed": False, "defer": 0, "pending": False}
"""The signal received (if any), how many, whether raising is armed, deferral depth, a signal not raised yet."""


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM, so that cleanup runs and the exit code is 143."""


def reset() -> None:
    STATE.update(signal=None, count=0, armed=False, defer=0, pending=False)


def _exception(signum) -> BaseException:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated()


def on_signal(signum, frame) -> None:
    """Record the signal; raise it now when armed and not deferred (see the module's docstring)."""
    STATE["count"] = int(STATE["count"]) + 1
    first = STATE["signal"] is None
    STATE["signal"] = STATE["signal"] or signum
    if int(STATE["count"]) >= 3:
        with contextlib.suppress(Exception):
            os.write(2, b"sensorframes: interrupted again; stopped at once\n")
        os._exit(130 if signum == signal.SIGINT else 143)
    if not first:
        return
    if STATE["armed"] and not STATE["defer"]:
        raise _exception(signum)
    STATE["pending"] = True


def check() -> None:
    """Raise the signal received, if any (called between chunks)."""
    if STATE["signal"] is not None:
        STATE["pending"] = False
        raise _exception(STATE["signal"])


def raise_pending() -> None:
    """Raise a signal that was recorded but not raised yet (deferred, or before arming)."""
    if STATE["pending"] and STATE["armed"] and not STATE["defer"]:
        check()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A section that a signal must not cut: the signal is raised when it ends."""
    STATE["defer"] = int(STATE["defer"]) + 1
    try:
        yield
    finally:
        STATE["defer"] = int(STATE["defer"]) - 1
    raise_pending()
