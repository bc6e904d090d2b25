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

STATE: dict[str, object] = {"signal": None, "count": 0, "armed": False, "defer": 0, "pending": False,
                            "partial": None}
"""The signal received (if any), how many, whether raising is armed, deferral depth, a signal not raised yet,
and what part of an output reached a stream before the run was stopped (None: nothing)."""


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM, so that cleanup runs and the exit code is 143."""


def reset() -> None:
    STATE.update(signal=None, count=0, armed=False, defer=0, pending=False, partial=None)


def partial_output(what: str) -> None:
    """Record that part of an output reached a stream (stdout, a device) before the run stopped."""
    STATE["partial"] = what


def unraisable(hook):
    """A :data:`sys.unraisablehook` that keeps our own signal quiet when it lands in a finalizer.

    Python cannot raise an exception out of a ``__del__`` or a weakref callback: it prints it as
    "Exception ignored in" with a traceback and goes on. The signal is recorded all the same
    (:data:`STATE`), and :func:`check` raises it again at the next check, so nothing is printed
    here; any other unraisable exception goes to ``hook``.
    """
    def quiet(info) -> None:
        if isinstance(info.exc_value, (KeyboardInterrupt, Terminated)) and STATE["signal"] is not None:
            STATE["pending"] = True
            return
        hook(info)

    return quiet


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


def taken() -> int | None:
    """The signal received (None: none), handled by the command itself (``listen`` stops on it cleanly, exit 0):
    forgotten, so that nothing raises it later. A third signal still ends the process at once."""
    signum = STATE["signal"]
    STATE.update(signal=None, pending=False)
    return signum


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
