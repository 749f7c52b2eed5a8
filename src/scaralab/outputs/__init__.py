"""How scaralab writes what it gives the user: files, data and tables.

:mod:`~scaralab.outputs.files` (every file written atomically, never over what scaralab did not write,
with the folder's manifest), :mod:`~scaralab.outputs.serialize` (read-only result arrays, the one CSV
format, strict JSON), :mod:`~scaralab.outputs.html` (the notebooks' HTML tables) and
:mod:`~scaralab.outputs.plottable` (the ``plot`` every drawable result inherits, which reaches the plotter
:mod:`scaralab.plotting` registers for it).  Figures are encoded by :mod:`scaralab.plotting.render`, above
this package: every layer writes through it, and it never imports matplotlib.  The public names are importable from the package itself.
"""

from __future__ import annotations

from scaralab.outputs.files import (MANIFEST, DirectoryBuild, Interrupted, OutputDir, OutputError, check_replaceable,
                                    file_mode, probe_directory, write_file)
from scaralab.outputs.html import csv_html, html_table, human_header
from scaralab.outputs.plottable import Plottable
from scaralab.outputs.serialize import (NON_FINITE_KEY, csv_records, csv_text, freeze_arrays, frozen_arrays,
                                        strict_dumps, to_jsonable)

__all__ = [
    "csv_text",
    "csv_records",
    "frozen_arrays",
    "freeze_arrays",
    "NON_FINITE_KEY",
    "to_jsonable",
    "strict_dumps",
    "MANIFEST",
    "OutputError",
    "Interrupted",
    "OutputDir",
    "DirectoryBuild",
    "probe_directory",
    "check_replaceable",
    "write_file",
    "file_mode",
    "html_table",
    "human_header",
    "csv_html",
    "Plottable",
]
