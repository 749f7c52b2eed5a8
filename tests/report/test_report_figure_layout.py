"""The figures drawn at fixed margins (plotting.fixed_grid) keep every text inside the figure and off the
other panels, for small and large arms."""

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from scaralab.plotting.layout import fixed_grid, new_axes
from scaralab.plotting.control import plot_residual_map
from scaralab.robot import Scara, load_preset
from scaralab.verify.suite import run_verification


def _layout_problems(fig, tol_px=2.0):
    """Panels (with their tick labels, axis labels and titles) or figure texts outside the figure or overlapping."""
    fig.dpi = 110
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    boxes = [(f"axes {i}", ax.get_tightbbox(renderer)) for i, ax in enumerate(fig.axes) if ax.get_visible()]
    boxes += [(f"text {t.get_text()[:20]!r}", t.get_window_extent(renderer)) for t in fig.texts if t.get_text()]
    out = [f"{name} outside the figure" for name, bb in boxes
           if bb.x0 < -tol_px or bb.y0 < -tol_px or bb.x1 > width + tol_px or bb.y1 > height + tol_px]
    for i, (na, a) in enumerate(boxes):
        for nb, b in boxes[i + 1:]:
            if min(a.x1, b.x1) - max(a.x0, b.x0) > tol_px and min(a.y1, b.y1) - max(a.y0, b.y0) > tol_px:
                out.append(f"{na} overlaps {nb}")
    return out


def _residual_map(reach_m, worst_mm, branches):
    methods = ("unshaped", "start", "end", "centre", "si", "scheduled")
    g = np.linspace(-reach_m, reach_m, 4)
    xy = np.array([(x, y) for x in g for y in g] * len(branches))
    branch = tuple(b for b in branches for _ in range(g.size ** 2))
    rng = np.random.default_rng(1)
    residual = worst_mm * rng.uniform(1e-4, 1.0, (len(methods), xy.shape[0]))
    return SimpleNamespace(methods=methods, branch=branch, end_xy=xy, residual_mm=residual, resolution_mm=1e-5,
                           kind="zvd")


@pytest.mark.parametrize("reach_m, worst_mm", [(0.15, 4.9e-5), (1.4, 38.3), (3.2, 1234.5)])
@pytest.mark.parametrize("branches", [("elbow-down",), ("elbow-down", "elbow-up")])
def test_residual_map_figure_fits(reach_m, worst_mm, branches):
    fig = plot_residual_map(_residual_map(reach_m, worst_mm, branches))
    assert fig.get_layout_engine() is None  # drawn at fixed margins
    assert len(fig.axes) == 6 * len(branches) + 1  # the panels and the colour bar
    assert _layout_problems(fig) == []


@pytest.mark.parametrize("robot", [Scara.paper(), load_preset("scara-800")], ids=["table1", "scara-800"])
def test_kinematics_overview_fits(robot):
    fig = run_verification(robot, quick=True).kinematics.plot(quantity="overview")
    assert fig.get_layout_engine() is None and len(fig.axes) == 6
    assert _layout_problems(fig) == []


@pytest.mark.parametrize("robot", [Scara.paper(), load_preset("scara-400")], ids=["table1", "scara-400"])
def test_stacked_panel_figures_fit(robot):
    from scaralab.report import ReportOptions
    from scaralab.report.vibration import vibration_section

    section = vibration_section(robot, ReportOptions(quick=True, static=True))
    stacked = {n: f for n, f in section.figures.items() if f.get_layout_engine() is None}
    assert {"vibration_time_response", "vibration_frf", "vibration_random"} <= set(stacked)
    for name, fig in stacked.items():
        assert _layout_problems(fig) == [], name


def test_fixed_grid_places_the_panels_at_the_margins():
    fig, axes = new_axes(nrows=2, ncols=3, figsize=(12.0, 6.0), margins_in=(1.0, 0.5, 0.6, 0.4, 0.8, 0.7))
    assert fig.get_layout_engine() is None and axes.shape == (2, 3)
    boxes = np.array([[a.get_position().bounds for a in row] for row in axes]) * [12.0, 6.0, 12.0, 6.0]
    assert np.allclose(boxes[0, 0, 0], 1.0) and np.allclose(boxes[1, 0, 1], 0.6)  # left, bottom [inch]
    assert np.allclose(boxes[0, 2, 0] + boxes[0, 2, 2], 12.0 - 0.5)  # right
    assert np.allclose(boxes[0, 0, 1] + boxes[0, 0, 3], 6.0 - 0.4)  # top
    assert np.allclose(boxes[0, 1, 0] - (boxes[0, 0, 0] + boxes[0, 0, 2]), 0.8)  # width gap
    assert np.allclose(boxes[0, 0, 1] - (boxes[1, 0, 1] + boxes[1, 0, 3]), 0.7)  # height gap
    from matplotlib.figure import Figure

    grid = fixed_grid(Figure(figsize=(4.0, 3.0)), 1, 1, (0.5, 0.5, 0.5, 0.5, 0.0, 0.0))
    assert grid.get_geometry() == (1, 1)


def test_the_layout_check_sees_clipped_and_overlapping_texts():
    fig, axes = new_axes(ncols=2, figsize=(4.0, 3.0), margins_in=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    for ax in axes:
        ax.plot([0.0, 1.0], [-1e4, 1e4])
        ax.set_ylabel("a long y label [unit]")
    problems = _layout_problems(fig)
    assert any("outside" in p for p in problems) and any("overlaps" in p for p in problems)
