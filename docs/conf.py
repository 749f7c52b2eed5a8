"""Sphinx configuration of the scaralab documentation (``make docs``; built offline).

Sphinx rather than MkDocs: the docstrings are numpydoc (checked by tests/test_docstrings.py), which
numpydoc renders as they are written, and autosummary generates the reference pages from the code.
The user guide is the Markdown of this folder, read by MyST.  The theme is pydata-sphinx-theme, the one
of numpy, scipy and python-control.

The API reference is generated, never listed by hand: :func:`_api_index` writes ``api/index.rst``
from the packages (wings) found in ``scaralab`` at build time, and autosummary gives each wing one page
documenting the names of its ``__all__`` -- the public surface a user imports.  Moving or splitting a
module inside a wing changes nothing here.
"""

from __future__ import annotations

import os
import pkgutil
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")

import scaralab  # noqa: E402 (after the path above: the worktree's sources, not an installed copy)

project = "scaralab"
author = "the scaralab authors"
copyright = "the scaralab authors, MIT licence"
release = version = scaralab.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
]

#: not in the API reference: the command line is documented by its --help and the guides
API_SKIP = {"cli"}


def _api_index() -> None:
    """Write ``api/index.rst``: one recursive autosummary over every public package of ``scaralab``."""
    wings = sorted(
        m.name for m in pkgutil.iter_modules(scaralab.__path__) if not m.name.startswith("_") and m.name not in API_SKIP
    )
    lines = [
        "API reference",
        "=============",
        "",
        "Generated from the docstrings: one page per wing of the package, documenting the names of its ``__all__``.",
        "Units and shapes are in every parameter's description (SI and radians inside).",
        "",
        ".. autosummary::",
        "   :toctree: generated",
        "   :recursive:",
        "",
        *(f"   scaralab.{name}" for name in wings),
        "",
    ]
    target = HERE / "api" / "index.rst"
    text = "\n".join(lines)
    if not target.exists() or target.read_text() != text:
        target.parent.mkdir(exist_ok=True)
        target.write_text(text)


_api_index()

autosummary_generate = True
autosummary_ignore_module_all = False  # a module's public names are its __all__
autosummary_imported_members = False
autodoc_default_options = {"members": True}
autodoc_typehints = "none"  # numpydoc's parameter lists carry the types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "studies/*.toml"]

# a numpydoc References section lists a module's sources without every one being cited in its text
suppress_warnings = ["ref.citation"]

#: ``|x|`` (an absolute value in the plain-text formulas of the docstrings), outside literals: not a substitution
_BARS = re.compile(r"(?<![\\|`])\|([^|`\n]+?)\|(?![|`_])")
#: a literal glued to a superscript (````k``²``): docutils wants a separator after the end-string
_GLUED = re.compile(r"``(?=[²³⁻¹])")


def _plain_text_formulas(app, what, name, obj, options, lines) -> None:
    """Make the docstrings' plain-text formulas valid reStructuredText without changing what they read."""
    for i, line in enumerate(lines):
        bare = line.strip()
        if bare.startswith(("+-", "+=", "| ")) or (len(bare) > 1 and bare[0] == bare[-1] == "|"):  # a table row
            continue
        parts = line.split("``")
        # only the text outside ``literals`` (even-numbered parts) is touched
        parts[::2] = [_BARS.sub(lambda m: "\\|" + m.group(1) + "\\|", part) for part in parts[::2]]
        lines[i] = _GLUED.sub("``\\ ", "``".join(parts))


def setup(app):
    app.connect("autodoc-process-docstring", _plain_text_formulas)
    return {"parallel_read_safe": True}


html_theme = "pydata_sphinx_theme"
html_title = "scaralab"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []
