"""The HTML report: sections present, files written, atomic replacement (a failing section leaves
no output directory and keeps a previous report)."""

import pytest

from scaralab.report import SECTIONS, ReportOptions, Section, write_report
from scaralab.robot import Scara, load_preset

ROBOT_SECTION = "scaralab.report.robot_section:robot_section"
KIN_SECTION = "scaralab.report.kinematics:kinematics_section"


def _failing_section(robot, options):
    raise RuntimeError("section failed on purpose")


def _tiny_section(robot, options):
    return Section(title="Tiny", html="<p>tiny</p>", data={"tiny.csv": "a,b\n1,2\n"})


FAILING = f"{__name__}:_failing_section"
TINY = f"{__name__}:_tiny_section"


def test_kinematics_section_registered_after_robot():
    assert SECTIONS.index(KIN_SECTION) == SECTIONS.index(ROBOT_SECTION) + 1


def test_report_contains_kinematics_section_figures_and_data(tmp_path):
    out = tmp_path / "report"
    path = write_report(Scara.paper(), out, ReportOptions(quick=True, svg=True, static=True),
                        sections=[ROBOT_SECTION, KIN_SECTION])
    html = path.read_text(encoding="utf-8")
    assert "Robot parameters" in html and "Kinematics: equations, errata" in html
    for text in ("Fig. 5", "Fig. 7", "Fig. 9", "(b² − a² + c² + d²)/(2b)", "test_printed_eq4_gives_theta2_plus_pi"):
        assert text in html, text
    assert "{{figure:" not in html  # every marker replaced by an embedded image
    assert html.count("data:image/png;base64,") >= 6  # the static page, quick: Figs 5, 6, 7, 9, 10, 11
    figs = {p.name for p in (out / "figures").iterdir()}
    for stem in ("kin_fig5_workspace", "kin_fig6_workspace", "kin_fig7_round_trip", "kin_fig9_theta2_vs_theta1",
                 "kin_fig10_angular_velocities", "kin_fig11_angular_accelerations"):
        assert {stem + ".png", stem + ".svg"} <= figs
    data = {p.name for p in (out / "data").iterdir()}
    assert {"kinematics_workspace.json", "kinematics_circle.csv", "kinematics_errata.csv", "robot.json"} <= data
    assert (out / "data" / "kinematics_circle.csv").read_text().startswith("t_s,x_m")


def test_failing_section_leaves_no_output(tmp_path):
    out = tmp_path / "report"
    with pytest.raises(RuntimeError, match="on purpose"):
        write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[TINY, FAILING])
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary directory left behind


def test_failing_section_keeps_previous_report(tmp_path):
    out = tmp_path / "report"
    write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[TINY])
    before = (out / "report.html").read_text(encoding="utf-8")
    with pytest.raises(RuntimeError):
        write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[ROBOT_SECTION, FAILING])
    assert (out / "report.html").read_text(encoding="utf-8") == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    # a successful run replaces it
    write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[ROBOT_SECTION])
    assert "Robot parameters" in (out / "report.html").read_text(encoding="utf-8")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_report_without_svg_writes_png_only(tmp_path):
    out = tmp_path / "report"
    write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[ROBOT_SECTION, KIN_SECTION])
    suffixes = {p.suffix for p in (out / "figures").iterdir()}
    assert suffixes == {".png"}


def test_kinematics_section_for_unequal_links():
    # review1: the Figs 9-11 circle (radius 0.25 (a + b) about max(a, b)) left the annulus
    # |a - b| <= r <= a + b whenever min(a, b) < 0.25 (a + b) -- e.g. a = 1, b = 4 m: r up to 5.25 m --
    # and the section failed with an UnreachableError. Its radius is now half the annulus' half-width,
    # min(a, b) / 2 (the same 0.5 m for Table 1).
    from scaralab.report.kinematics import kinematics_section

    robot = Scara.paper().replace_path("link2.length", 4.0).replace_path("link2.com", 2.0)
    s = kinematics_section(robot, ReportOptions(quick=True))
    assert "a circle of radius 0.5 m about\n(4, 0) m" in s.html


def test_kinematics_section_for_an_arm_too_small_for_the_standard_cycle():
    # review1: a = b = 0.1 m cannot make the catalogue cycle's 300 mm move; the section used to fail with
    # an UnreachableError instead of saying so
    from scaralab.report.kinematics import kinematics_section

    robot = Scara.paper()
    for link in ("link1", "link2"):
        robot = robot.replace_path(f"{link}.com", 0.05).replace_path(f"{link}.length", 0.1)
    s = kinematics_section(robot, ReportOptions(quick=False))
    assert "standard cycle (25 mm up, 300 mm across, 25 mm down and back) is not possible" in s.html
    assert "kinematics_standard_cycle.csv" not in s.data and "kin_standard_cycle_velocities" not in s.figures
    assert "{{figure:kin_standard_cycle_velocities}}" not in s.html
    full = kinematics_section(Scara.paper(), ReportOptions(quick=False))
    assert "kinematics_standard_cycle.csv" in full.data and "{{figure:kin_standard_cycle_velocities}}" in full.html


def _figure_section(robot, options):
    from matplotlib.figure import Figure

    fig = Figure(layout="constrained")
    fig.subplots().plot([0.0, 1.0], [robot.link1.length, robot.link2.length], label="links")
    fig.axes[0].set_xlabel("link [-]")
    return Section(title="Figure", html="<p>{{figure:links}}</p>", figures={"links": fig},
                   data={"links.csv": f"{robot.link1.length!r}\n"}, summary={"later": (lambda: 3.0)})


FIGURE = f"{__name__}:_figure_section"


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sections_built_in_worker_processes_write_the_same_files(tmp_path, monkeypatch, workers):
    from scaralab.report.parallel import built_sections

    robot = load_preset("scara-400")
    specs = [ROBOT_SECTION, FIGURE, TINY]
    monkeypatch.setenv("SCARALAB_REPORT_WORKERS", "1")
    serial = write_report(robot, tmp_path / "one", ReportOptions(quick=True), sections=specs).parent
    monkeypatch.setenv("SCARALAB_REPORT_WORKERS", workers)
    other = write_report(robot, tmp_path / "two", ReportOptions(quick=True), sections=specs).parent
    for path in sorted(p.relative_to(serial) for p in serial.rglob("*") if p.is_file()):
        assert (other / path).read_bytes() == (serial / path).read_bytes(), path
    # in a worker: figures come back encoded, other callables evaluated; order kept
    built = list(built_sections(robot, ReportOptions(quick=True), [FIGURE, TINY], workers=2))
    assert [spec for spec, _ in built] == [FIGURE, TINY]
    section = built[0][1]
    assert type(section.figures["links"]).__name__ == "RenderedFigure"
    assert section.summary["later"]() == 3.0


def test_a_failing_section_in_a_worker_fails_the_report_and_leaves_no_output(tmp_path, monkeypatch):
    monkeypatch.setenv("SCARALAB_REPORT_WORKERS", "2")
    out = tmp_path / "rep"
    with pytest.raises(RuntimeError, match="on purpose"):
        write_report(Scara.paper(), out, ReportOptions(quick=True), sections=[TINY, FAILING, ROBOT_SECTION])
    assert not out.exists()
