"""Writing outputs a user can trust (:mod:`scaralab.outputs.files`)."""

from __future__ import annotations

from scaralab.outputs.files import (MANIFEST, NON_FINITE_KEY, DirectoryBuild, Interrupted, OutputDir, OutputError,
                                    RenderedFigure, check_replaceable, csv_html, csv_records, csv_text, figure_bytes,
                                    file_mode, freeze_arrays, frozen_arrays, html_table, human_header,
                                    probe_directory, strict_dumps, to_jsonable, write_file)
from scaralab.outputs.files import __all__  # noqa: F401
