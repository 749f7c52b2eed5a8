"""How scaralab writes what it gives the user: files, data and tables.

:mod:`~scaralab.outputs.files` (every file written atomically, never over what scaralab did not write,
with the folder's manifest), :mod:`~scaralab.outputs.serialize` (read-only result arrays, the one CSV
format, strict JSON), :mod:`~scaralab.outputs.html` (the notebooks' HTML tables) and
:mod:`~scaralab.outputs.plottable` (the ``plot`` every drawable result inherits, which reaches the plotter
:mod:`scaralab.plotting` registers for it).  Figures are encoded by :mod:`scaralab.plotting.render`, above
this package: every layer writes through it, and it never imports matplotlib.  The public names (the folder a
command writes, one atomic file, the manifest's name, an HTML table) are importable from the package itself; the
rest of its modules is for the layers above.
"""

from __future__ import annotations

import importlib
from typing import Any

from scaralab.outputs.files import MANIFEST, OutputDir, write_file
from scaralab.outputs.html import html_table

__all__ = ["OutputDir", "write_file", "MANIFEST", "html_table"]

#: resolved beside the public names for the modules that import them from the package; not public (the modules
#: :mod:`~scaralab.outputs.serialize` and :mod:`~scaralab.outputs.html` export them)
_ALSO = {"frozen_arrays": "serialize", "human_header": "html"}


def __getattr__(name: str) -> Any:
    if name in _ALSO:
        return getattr(importlib.import_module(f"{__name__}.{_ALSO[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
