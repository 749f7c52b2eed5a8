"""``python -m benchmarks``: see :mod:`benchmarks.runner`."""

import os
import sys

# as the command line does (scaralab.cli.NUMPY_HUGEPAGE_DEFAULT, numpy/numpy#31590), before numpy loads; the
# machine line of the results says which setting ran
os.environ.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")

from .runner import main  # noqa: E402  (after the environment is set)

__all__: list[str] = []

sys.exit(main())
