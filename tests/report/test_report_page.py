"""The report page without a browser: no raw LaTeX, every figure captioned, plotly.js embedded exactly once (no
network), MathML equations, human labels, aligned table cells, the summary's links, and ``report --static``."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.report import SECTIONS as SECTIONS_ALL
from scaralab.report import ReportOptions, Section, _resolve, generate_report, select_sections, table_html
from scaralab.robot import Scara, load_robot

DATA = Path(__file__).resolve().parents[1] / "data"
SECTIONS = "robot,kinematics,paper-vibration,flexible"
RAW_LATEX = ("\\frac", "\\begin", "$$", "\\theta", "\\dot", "\\left")
PLOTLY_BANNER = "* plotly.js v"


class _Page(HTMLParser):
    """Visible text (outside <script>/<style>), the figures with their captions, and the tables' cells."""

    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []
        self.figures: list[dict] = []
        self.cells: list[tuple[str, str, str]] = []  # (tag, class, text)
        self.ids: set[str] = set()
        self.links: list[str] = []
        self._skip = 0
        self._fig: dict | None = None
        self._in_caption = False
        self._cell: list | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag in ("script", "style"):
            self._skip += 1
        elif tag == "figure":
            self._fig = {"id": a.get("id"), "caption": "", "img": 0, "plotly": 0}
        elif tag == "figcaption" and self._fig is not None:
            self._in_caption = True
        elif tag == "img" and self._fig is not None:
            self._fig["img"] += 1
        elif tag == "div" and self._fig is not None and "plotly-graph-div" in (a.get("class") or ""):
            self._fig["plotly"] += 1
        elif tag in ("td", "th"):
            self._cell = [tag, a.get("class") or "", ""]
        elif tag == "a" and self._fig is None and a.get("href", "").startswith("#"):
            self.links.append(a["href"][1:])

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self._skip -= 1
        elif tag == "figure" and self._fig is not None:
            self.figures.append(self._fig)
            self._fig = None
        elif tag == "figcaption":
            self._in_caption = False
        elif tag in ("td", "th") and self._cell is not None:
            self.cells.append(tuple(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._skip:
            return
        self.text.append(data)
        if self._in_caption and self._fig is not None:
            self._fig["caption"] += data
        if self._cell is not None:
            self._cell[2] += data


def _parse(html: str) -> _Page:
    p = _Page()
    p.feed(html)
    return p


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("page") / "report"
    res = generate_report(Scara.paper(), out, ReportOptions(quick=True), sections=select_sections(SECTIONS))
    return res, res.path.read_text(encoding="utf-8")


def _check_page(html: str, interactive: bool) -> _Page:
    p = _parse(html)
    text = "".join(p.text)
    assert not [t for t in RAW_LATEX if t in text]
    assert "{{figure:" not in html
    assert p.figures and all(len(f["caption"].strip()) > 20 for f in p.figures), p.figures
    assert all(f["img"] + f["plotly"] == 1 for f in p.figures), p.figures
    assert html.count(PLOTLY_BANNER) == (1 if interactive else 0)
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=.https?:", html)  # offline: nothing fetched (the browser test watches requests)
    assert len({f["id"] for f in p.figures}) == len(p.figures)  # one anchor per figure
    return p


def test_interactive_page(page):
    res, html = page
    p = _check_page(html, interactive=True)
    live = [f for f in p.figures if f["plotly"]]
    assert len(live) >= 8  # FRFs, modal maps over q2 and X-Y, time response, workspace, mode animations
    assert {"fig-vibration_frf", "fig-flexible_modal_map", "fig-flexible_frequency_vs_q2", "fig-flexible_tip_frf",
            "fig-flexible_mode_animation", "fig-vibration_fig12_modes"} <= {f["id"] for f in live}
    assert res.figure_count == len(p.figures)
    # the derivation in MathML, in wrappers that scroll instead of widening the page
    assert html.count("<math display='block'>") >= 7 and html.count("<div class='eq'>") >= 7


def test_figure_captions_are_numbered_in_page_order(page):
    _, html = page
    numbers = [int(n) for n in re.findall(r"<figcaption><strong>Figure (\d+)\.</strong>", html)]
    assert numbers == list(range(1, len(numbers) + 1))


def test_tables_human_labels_and_alignment(page):
    _, html = page
    p = _parse(html)
    heads = {c[2] for c in p.cells if c[0] == "th"}
    assert {"link 2 mass [kg]", "f1 [Hz]"} <= heads
    assert not {"link2.mass", "f1_hz", "f2_hz"} & heads
    tds = [c for c in p.cells if c[0] == "td"]
    numeric = [c for c in tds if re.fullmatch(r"-?\d+(\.\d+)?(e-?\d+)?", c[2].strip())]
    text = [c for c in tds if re.fullmatch(r"[A-Za-z (),.'-]{4,}", c[2].strip())]
    assert numeric and all(c[1] == "num" for c in numeric)
    assert text and all(c[1] != "num" for c in text)
    # one unit for the manipulability, table and figure
    assert "manipulability |det J| over the map [m²/rad²]" in html


def test_summary_links_to_sections(page):
    _, html = page
    p = _parse(html)
    summary = html[html.index("id='summary'"):html.index("</div>", html.index("id='summary'"))]
    assert "Lowest mode" in summary and "Hz at q2 =" in summary and "Resonance check" in summary
    hrefs = re.findall(r"href='#([^']+)'", summary)
    assert len(hrefs) >= 3 and set(hrefs) <= p.ids


def test_static_page_through_the_cli(tmp_path, capsys):
    out = tmp_path / "static"
    with pytest.raises(SystemExit) as exc:
        main(["report", "--quick", "--static", "--sections", "robot,flexible", "--config",
              str(DATA / "industrial-600.toml"), "--out", str(out)])
    assert exc.value.code in (0, None)
    html = (out / "report.html").read_text(encoding="utf-8")
    p = _check_page(html, interactive=False)
    assert all(f["img"] == 1 for f in p.figures)
    assert "fig-flexible_mode_animation" not in {f["id"] for f in p.figures}  # interactive only
    assert (out / "figures" / "flexible_modal_map.png").exists()


def test_interactive_page_through_the_cli_user_robot(tmp_path):
    out = tmp_path / "live"
    with pytest.raises(SystemExit) as exc:
        main(["report", "--quick", "--sections", "robot,flexible", "--config", str(DATA / "industrial-600.toml"),
              "--out", str(out)])
    assert exc.value.code in (0, None)
    html = (out / "report.html").read_text(encoding="utf-8")
    p = _check_page(html, interactive=True)
    assert sum(f["plotly"] for f in p.figures) == 5
    assert (out / "figures" / "flexible_modal_map.png").exists()  # the PNGs are still written for --out


def test_a_figure_without_caption_gets_the_section_title(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.add_subplot().plot([0, 1])
    mod = __name__
    globals()["_bare"] = lambda robot, options: Section(title="Bare section", html="<p>x</p>{{figure:bare}}",
                                                        figures={"bare": fig})
    res = generate_report(Scara.paper(), tmp_path / "r", ReportOptions(quick=True), sections=[f"{mod}:_bare"])
    html = res.path.read_text(encoding="utf-8")
    assert "<figcaption><strong>Figure 1.</strong> Bare section</figcaption>" in html


def test_table_html_aligns_numbers_right_and_text_left():
    html = table_html(["a", "b", "c", "d"], [["zvd", 1.5, "< 0.001", "12 %"]])
    assert "<td>zvd</td>" in html
    assert html.count("<td class='num'>") == 3
    assert html.startswith("<div class='table-wrap'>")


def test_interactive_phase_is_unwrapped_and_decimated():
    from scaralab.models.loads import generalized_force
    from scaralab.models.registry import build_system
    from scaralab.plotting.interactive import MAX_POINTS, frequency_response_figure
    from scaralab.vibration.damping import apply_damping
    from scaralab.vibration.frf import frequency_grid, frequency_response

    system = apply_damping(build_system(Scara.paper(), "paper"), required=True)
    frf = frequency_response(system, frequency_grid(system, 4000), generalized_force(system, 1.0), "test")
    fig = frequency_response_figure(frf)
    phases = [t for t in fig.data if t.yaxis == "y2"]
    assert len(phases) == 3  # theta1, theta2, tip
    wrapped_jumps = 0
    for t in phases:
        y = np.asarray(t.y, dtype=float)
        assert len(y) <= MAX_POINTS
        assert np.abs(np.diff(y)).max() < 90.0  # no ±360° jumps
        k = int(np.ceil(frf.freq_hz.size / MAX_POINTS))
        z = frf.tip[::k, 0] if t.legendgroup == "tip" else frf.response[::k, list(system.dof_names).index(t.legendgroup)]
        wrapped = np.degrees(np.angle(z))
        wrapped_jumps += int(np.abs(np.diff(wrapped)).max() > 180.0)
        np.testing.assert_allclose(np.mod(y - wrapped + 180.0, 360.0) - 180.0, 0.0, atol=1e-3)  # same angle
    assert wrapped_jumps >= 1  # unwrapping mattered: the wrapped phase of some response jumps by 360°


def test_static_frf_phase_is_unwrapped_too():
    from scaralab.models.loads import generalized_force
    from scaralab.models.registry import build_system
    from scaralab.plotting.vibration import plot_frequency_response
    from scaralab.vibration.damping import apply_damping
    from scaralab.vibration.frf import frequency_grid, frequency_response

    system = apply_damping(build_system(Scara.paper(), "paper"), required=True)
    frf = frequency_response(system, frequency_grid(system, 2000), generalized_force(system, 1.0), "test")
    phase_axes = plot_frequency_response(frf).axes[1]
    lines = [ln for ln in phase_axes.get_lines() if len(ln.get_ydata()) > 10]
    assert len(lines) == 3 and "unwrapped" in phase_axes.get_ylabel()
    for ln in lines:
        assert np.abs(np.diff(np.asarray(ln.get_ydata(), dtype=float))).max() < 90.0
    assert min(np.min(ln.get_ydata()) for ln in lines) < -180.0  # where the wrapped phase would jump


@pytest.mark.parametrize("spec", SECTIONS_ALL)
def test_every_section_captions_every_figure(spec):
    # Table 1 has no motors, hence no cycle-time figure: that section runs on the user robot
    robot = load_robot(DATA / "industrial-600.toml") if "cycle_time" in spec else Scara.paper()
    s = _resolve(spec)(robot, ReportOptions(quick=True))
    wrapped = set(re.findall(r"<figure>\{\{figure:([^}]+)\}\}<figcaption>", s.html))
    for name in set(s.figures) | set(s.interactive):
        assert name in wrapped or len(s.captions.get(name, "")) > 20, f"{spec}: figure {name} has no caption"
