"""The documentation site builds from the repository with warnings as errors, and its internal links resolve.

Sphinx's linkcheck needs the network; the internal links are checked offline instead: every relative
``href``/``src`` of every built HTML page must name a file of the build, and its ``#fragment`` an ``id``
of that page.  A ``{ref}``/``{doc}`` or a Markdown link that names nothing is a Sphinx warning, so ``-W``
fails the build on it.  One build, under a minute of CPU (the API pages import every wing).

The docs extra (Sphinx, numpydoc, the theme, MyST) is part of the test extra: ``make test`` installs it, and
a missing one fails here with the line to run, never a skip.
"""

from __future__ import annotations

import importlib.util
import os
import pkgutil
import re
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

import scaralab

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: the pages read on GitHub beside the site: their relative links must name files of the repository
TOP_PAGES = ("README.md", "CONTRIBUTING.md")
#: README and docs/performance.md are read first: each stays short (bytes)
SHORT_PAGES = {"README.md": 8192, "docs/performance.md": 8192}
#: a tracker reference (the tracker keeps the history; the code and the docs state the reason)
ISSUE_NUMBER = re.compile(r"[Ii]ssues? ?#?[0-9]+")
#: a Markdown link or image target: ``[text](target)``
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")


class _Links(HTMLParser):
    """Every ``id`` of a page, and every link target (``href``, ``src``) in it."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.targets: list[str] = []

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("id", "name") and value:
                self.ids.add(value)
            if key in ("href", "src") and value:
                self.targets.append(value)


def _build(out: Path) -> Path:
    """Build the site from a copy of docs/ under ``out``; return its html folder."""
    needed = ("sphinx", "numpydoc", "pydata_sphinx_theme", "myst_parser")
    missing = [m for m in needed if importlib.util.find_spec(m) is None]
    assert not missing, f"the docs extra is missing ({', '.join(missing)}): pip install -e '.[test]' (it has docs)"
    # built from a copy: the generated pages (api/) go to the tmp folder, not into the checkout
    source = shutil.copytree(DOCS, out / "source", ignore=shutil.ignore_patterns("_build", "api"))
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]), MPLBACKEND="Agg"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-b",
            "html",
            "-q",
            "-W",
            "--keep-going",
            "-d",
            str(out / ".doctrees"),
            str(source),
            str(out / "html"),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert proc.returncode == 0, f"the docs build warned or failed:\n{proc.stderr[-4000:]}"
    return out / "html"


def _parse(page: Path) -> _Links:
    links = _Links()
    links.feed(page.read_text(encoding="utf-8"))
    return links


def test_the_site_builds_without_warnings_with_every_page_and_every_internal_link_resolving(tmp_path):
    # one test, one build (about a minute): xdist would build once per worker for tests sharing a fixture
    site = _build(tmp_path)
    _check_pages(site)
    _check_links(site)


def _check_pages(site: Path) -> None:
    pages = {p.relative_to(site).as_posix() for p in site.rglob("*.html")}
    for md in DOCS.glob("*.md"):
        assert f"{md.stem}.html" in pages, f"docs/{md.name} is not in the site (missing from a toctree?)"
    wings = [m.name for m in pkgutil.iter_modules(scaralab.__path__) if not m.name.startswith("_") and m.name != "cli"]
    missing = [w for w in wings if f"api/generated/scaralab.{w}.html" not in pages]
    assert not missing, f"no API reference page for {missing}"
    text = (site / "api" / "generated" / "scaralab.kinematics.html").read_text(encoding="utf-8")
    assert 'id="scaralab.kinematics.forward"' in text and "Parameters" in text, "the numpydoc sections are rendered"


def _check_links(site: Path) -> None:
    ids: dict[Path, set[str]] = {}
    broken = []
    # the pages of the site; _static/ holds the theme's files (its .html there are Jinja templates, not pages)
    for page in sorted(p for p in site.rglob("*.html") if p.relative_to(site).parts[0] != "_static"):
        links = _parse(page)
        ids.setdefault(page.resolve(), links.ids)
        for target in links.targets:
            parts = urlsplit(target)
            if parts.scheme or parts.netloc or target.startswith(("mailto:", "javascript:", "data:")):
                continue  # not internal
            dest = (page.parent / unquote(parts.path)).resolve() if parts.path else page.resolve()
            if dest.is_dir():
                dest = dest / "index.html"
            if not dest.exists():
                broken.append(f"{page.relative_to(site)} -> {target}")
                continue
            if parts.fragment and dest.suffix == ".html":
                if dest not in ids:
                    ids[dest] = _parse(dest).ids
                if unquote(parts.fragment) not in ids[dest]:
                    broken.append(f"{page.relative_to(site)} -> {target} (no such anchor)")
    assert not broken, f"{len(broken)} broken internal links:\n" + "\n".join(broken[:40])


def test_no_issue_numbers_in_the_docs_the_top_pages_or_the_sources():
    files = [*(ROOT / "src").rglob("*.py"), *DOCS.rglob("*.md"), *DOCS.glob("*.py"), *(ROOT / n for n in TOP_PAGES)]
    found = [
        f"{f.relative_to(ROOT)}:{i}: {line.strip()}"
        for f in files
        for i, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1)
        if ISSUE_NUMBER.search(line)
    ]
    assert not found, "issue numbers belong to the tracker, not the code or docs:\n" + "\n".join(found)


@pytest.mark.parametrize("name", TOP_PAGES)
def test_the_relative_links_of_the_top_pages_name_files_of_the_repository(name):
    text = (ROOT / name).read_text(encoding="utf-8")
    targets = [t for t in MD_LINK.findall(text) if not urlsplit(t).scheme and not t.startswith("#")]
    assert targets, f"{name} links to no guide"
    broken = [t for t in targets if not (ROOT / unquote(urlsplit(t).path)).exists()]
    assert not broken, f"{name} links to files that do not exist: {broken}"


@pytest.mark.parametrize("name", sorted(SHORT_PAGES))
def test_the_pages_read_first_stay_short(name):
    size = len((ROOT / name).read_bytes())
    assert size <= SHORT_PAGES[name], f"{name} is {size} bytes (limit {SHORT_PAGES[name]}): move detail to a guide"


def test_the_readme_starts_with_the_two_commands_and_keeps_its_tests_section():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    head = "\n".join(text.splitlines()[:6])
    assert "make report" in head and "make test" in head, head
    assert "\n## Tests\n" in text
