"""The ``sensorframes`` command's entry point: outside the package, so that it runs before the package loads.

Importing ``sensorframes`` (NumPy, and the package itself) takes 0.1 s to a few seconds on a busy
machine; a Ctrl-C then would print a ``KeyboardInterrupt`` traceback from inside an import. Here
SIGINT and SIGTERM (unless the caller ignores them) end the process at once with one line and exit
code 130 or 143 until the imports are done: nothing has been opened or written yet. Then
:func:`sensorframes.cli.main.main` runs with its own handlers, and the process ends through
:func:`sensorframes.cli.main.exit_now` (flushed, without the interpreter's teardown).
"""

import _signal  # built in: ``signal`` itself imports enum, functools, collections... (a window of its own)
import os


def _early(signum, frame) -> None:
    """A signal while the package imports: one line, and the exit code of that signal."""
    what = b"interrupted" if signum == _signal.SIGINT else b"terminated"
    try:
        os.write(2, b"sensorframes: " + what + b"; no output written\n")
    finally:
        os._exit(130 if signum == _signal.SIGINT else 143)


_PREVIOUS = {}
for _signum, _usual in ((_signal.SIGINT, _signal.default_int_handler), (_signal.SIGTERM, _signal.SIG_DFL)):
    if _signal.getsignal(_signum) is _usual:
        _PREVIOUS[_signum] = _signal.signal(_signum, _early)


def main() -> None:
    """Run the ``sensorframes`` command (the console script)."""
    previous = _PREVIOUS
    from sensorframes.cli.main import run_process

    def hand_over() -> None:  # Python's handlers back: the command arms its own (recording until its imports)
        for signum, handler in previous.items():
            _signal.signal(signum, handler)

    try:
        run_process(hand_over)
    except KeyboardInterrupt:  # between the two handlers, before the command's run started
        os.write(2, b"sensorframes: interrupted; no output written\n")
        os._exit(130)


if __name__ == "__main__":
    main()
