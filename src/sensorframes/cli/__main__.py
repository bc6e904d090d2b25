"""``python -m sensorframes.cli``: the ``sensorframes`` command."""

import sys

from .main import main

sys.exit(main())
