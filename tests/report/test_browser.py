"""The report in a real browser: headless Chromium (Debian's ``chromium``) driven by Playwright.

The reports of the Table 1 robot and of a user robot file are built through the CLI (quick), opened
at a wide and a narrow viewport, and checked: no console error, every figure rendered (an image
with pixels, or a Plotly plot with traces drawn), nothing wider than the page, no raw LaTeX, the
mode animation moves, hovering a trace shows a value with its unit.  Screenshots at 1280 px are
written into the test's tmp folder and, when ``SCARALAB_SCREENSHOT_DIR`` is set, into that folder.

Without Chromium or Playwright the tests are skipped with the reason, except where the browser
is required (``CI`` set, or ``SCARALAB_REQUIRE_BROWSER=1``, as ``make test`` does): there they fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("SCARALAB_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
DATA = Path(__file__).resolve().parents[1] / "data"
WIDE, NARROW = 1280, 720
RAW_LATEX = ("\\frac", "\\begin", "$$", "\\theta", "\\dot", "\\left")


def _required() -> bool:
    return (os.environ.get("CI", "").lower() not in ("", "0", "false", "no")
            or os.environ.get("SCARALAB_REQUIRE_BROWSER") == "1")


def _unavailable(reason: str) -> None:
    if _required():
        pytest.fail(f"the browser test is required here (CI / SCARALAB_REQUIRE_BROWSER) but {reason}")
    pytest.skip(f"{reason} (run `make test`, which installs it)")


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the Python package playwright is not installed")
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        _unavailable(f"{CHROMIUM} is missing (Debian package chromium)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        yield b
        b.close()


def _build(out: Path, *args: str) -> Path:
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", "from scaralab.cli import main; main()", "report", "--quick",
                           "--out", str(out), *args], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out / "report.html"


@pytest.fixture(scope="module", params=["table1", "industrial-600"])
def report(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"report-{request.param}") / "report"
    if request.param == "table1":
        return request.param, _build(out)
    return request.param, _build(out, "--config", str(DATA / "industrial-600.toml"),
                                 "--sections", "robot,kinematics,flexible,control")


def _open(browser, path: Path, width: int):
    page = browser.new_page(viewport={"width": width, "height": 900})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: errors.append(f"network request {r.url}")
            if not r.url.startswith(("file:", "data:", "about:")) else None)
    page.goto(path.as_uri(), wait_until="load")
    page.wait_for_function("() => [...document.querySelectorAll('.plotly-fig > div > div')]"
                           ".every(d => d.classList.contains('js-plotly-plot'))", timeout=60000)
    return page, errors


_FIGURES_JS = """() => [...document.querySelectorAll('figure')].map(f => {
  const img = f.querySelector('img');
  const gd = f.querySelector('.js-plotly-plot');
  const cap = f.querySelector('figcaption');
  let ok = false, what = '';
  if (gd) {
    const svg = gd.querySelector('svg.main-svg');
    const drawn = gd.querySelectorAll('.scatterlayer .trace, .heatmaplayer image, .gl-container canvas, .hm').length;
    ok = !!svg && svg.getBoundingClientRect().width > 100 && gd.data.length > 0 && drawn > 0;
    what = 'plotly ' + gd.id;
  } else if (img) {
    ok = img.complete && img.naturalWidth > 0 && img.getBoundingClientRect().width > 50;
    what = 'img ' + img.alt;
  }
  return {id: f.id, what, ok, caption: cap ? cap.innerText.trim().length : 0};
})"""

_WIDE_JS = """() => {
  const page = document.documentElement.clientWidth;
  const out = [];
  for (const el of document.querySelectorAll('body *')) {
    if (el.closest('.table-wrap, .eq, pre, .erratum, svg')) continue;  // scroll containers and their content
    const r = el.getBoundingClientRect();
    if (r.width > 0 && r.right > page + 1) out.push(el.tagName + '#' + el.id + '.' + el.className + ' ' + r.right);
  }
  return {scroll: document.documentElement.scrollWidth, page, out: out.slice(0, 10)};
}"""


_CLIPPED_JS = """() => [...document.querySelectorAll('.js-plotly-plot')].flatMap(gd => {
  const box = gd.querySelector('svg.main-svg').getBoundingClientRect();
  return [...gd.querySelectorAll('.gtitle, .xtitle, .ytitle, .legendtext, .annotation-text')].filter(t => {
    const r = t.getBoundingClientRect();
    return r.width > 0 && (r.left < box.left - 1 || r.right > box.right + 1 || r.top < box.top - 1
                           || r.bottom > box.bottom + 1);
  }).map(t => gd.id + ': ' + t.textContent.slice(0, 60));
})"""


def test_report_in_browser(browser, report, tmp_path):
    name, path = report
    page, errors = _open(browser, path, WIDE)
    figures = page.evaluate(_FIGURES_JS)
    assert len(figures) >= 8, figures
    bad = [f for f in figures if not f["ok"]]
    assert not bad, f"figures not rendered: {bad}"
    assert all(f["caption"] > 20 for f in figures), [f for f in figures if f["caption"] <= 20]
    assert page.evaluate("() => document.querySelectorAll('.js-plotly-plot').length") >= 4
    text = page.evaluate("() => document.body.innerText")
    assert not [t for t in RAW_LATEX if t in text], [t for t in RAW_LATEX if t in text]
    if name == "table1":
        assert page.evaluate("() => document.querySelectorAll('math').length") >= 5  # the derivation, as MathML
    # the summary links to its sections
    links = page.evaluate("() => [...document.querySelectorAll('#summary a')].map(a => a.getAttribute('href'))")
    assert len(links) >= 2 and all(page.evaluate(f"() => !!document.querySelector('{h}')") for h in links)

    wide = page.evaluate(_WIDE_JS)
    assert wide["scroll"] <= wide["page"] and not wide["out"], wide
    assert not page.evaluate(_CLIPPED_JS)  # no title or label cut off at the figure's edge
    shots = [tmp_path / f"{name}-{WIDE}.png"]
    page.screenshot(path=str(shots[0]), full_page=True)
    if os.environ.get("SCARALAB_SCREENSHOT_DIR"):
        keep = Path(os.environ["SCARALAB_SCREENSHOT_DIR"])
        keep.mkdir(parents=True, exist_ok=True)
        shutil.copy(shots[0], keep / shots[0].name)
    assert shots[0].stat().st_size > 10_000
    assert not errors, errors
    page.close()

    narrow, errors = _open(browser, path, NARROW)
    wide = narrow.evaluate(_WIDE_JS)
    assert wide["scroll"] <= wide["page"] and not wide["out"], wide
    assert not narrow.evaluate(_CLIPPED_JS)
    assert not errors, errors
    narrow.close()


def test_hover_shows_value_with_unit(browser, report):
    _, path = report
    page, errors = _open(browser, path, WIDE)
    gid = page.evaluate("() => document.querySelector('#fig-flexible_frequency_vs_q2 .js-plotly-plot').id")
    label = page.evaluate(f"""async () => {{
        const gd = document.getElementById('{gid}');
        gd.scrollIntoView();
        Plotly.Fx.hover(gd, [{{curveNumber: 0, pointNumber: 20}}]);
        await new Promise(r => setTimeout(r, 300));
        return [...gd.querySelectorAll('.hoverlayer .hovertext')].map(n => n.textContent).join(' | ');
    }}""")
    assert "Hz" in label and any(c.isdigit() for c in label), label
    assert not errors, errors
    page.close()


def test_mode_animation_plays(browser, report):
    _, path = report
    page, errors = _open(browser, path, WIDE)
    sel = "#fig-flexible_mode_animation .js-plotly-plot"
    page.wait_for_selector(f"{sel}[data-animation-ready]", timeout=30000)  # play/pause handlers attached
    # the drawn line of the first panel's moving arm (trace 1; trace 0 is the arm at rest)
    arm = f"document.querySelectorAll('{sel} .scatterlayer .trace')[1].querySelector('path.js-line').getAttribute('d')"

    def changes_from(d: str) -> str:
        page.wait_for_function(f"d => {arm} !== d", arg=d, timeout=15000)
        return page.evaluate(f"() => {arm}")

    before = page.evaluate(f"() => {arm}")
    assert before
    page.locator(f"{sel} .updatemenu-button", has_text="play").first.click()
    after = changes_from(before)  # the arm moves
    changes_from(after)  # and keeps moving
    page.wait_for_timeout(1600)  # past one period (24 frames of 60 ms): it loops on
    changes_from(page.evaluate(f"() => {arm}"))
    page.locator(f"{sel} .updatemenu-button", has_text="pause").first.click()
    page.wait_for_timeout(500)
    paused = page.evaluate(f"() => {arm}")
    page.wait_for_timeout(600)
    assert page.evaluate(f"() => {arm}") == paused  # pause stops it
    assert not errors, errors
    page.close()
