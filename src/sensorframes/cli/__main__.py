"""``python -m sensorframes.cli``: the ``sensorframes`` command (ended by :func:`.main.exit_now`)."""

from .main import run_process

run_process()
