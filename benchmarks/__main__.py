"""``python -m benchmarks``: see :mod:`benchmarks.timing.suite`."""

import sys

from .timing.suite import main

sys.exit(main())
