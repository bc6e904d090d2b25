"""``python -m sensorframes.cli``: the ``sensorframes`` command (ended by :func:`.main.exit_now`)."""

from .main import exit_now, main

exit_now(main())
