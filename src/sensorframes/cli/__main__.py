"""``python -m sensorframes.cli``: the ``sensorframes`` command (ended by :func:`.main.exit_now`)."""

from .main import exit_now, main

try:
    code = main()
except SystemExit as exc:  # ended here too, not in the interpreter's teardown
    code = exc.code
exit_now(code)
