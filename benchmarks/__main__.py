"""``python -m benchmarks``: see :mod:`benchmarks.runner`."""

import sys

from .runner import main

__all__: list[str] = []

sys.exit(main())
