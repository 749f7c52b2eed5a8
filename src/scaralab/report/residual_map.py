"""Report section "Residual vibration over the workspace": every shaping method, pose-scheduled shaping included,
on a move ending at each point of a grid (maps side by side and a table), and on the standard cycle and long moves."""

from __future__ import annotations

import json
from typing import Any

from scaralab.control.policy import DEFAULT_BAND_MM
from scaralab.control.residual_map import residual_map, schedule_comparison
from scaralab.control.settling import format_bounded
from scaralab.errors import ScaraError
from scaralab.outputs.serialize import to_jsonable
from scaralab.report import ReportOptions, Section, escape, table_html

__all__ = ["residual_map_section", "REPORT_GRID", "REPORT_QUICK_GRID"]

REPORT_GRID = 7  # grid points per side of the report's map
REPORT_QUICK_GRID = 4  # ... in quick mode
REPORT_WINDOW_S = 1.0  # residual window of the map [s]


def residual_map_section(robot: Any, options: ReportOptions) -> Section:
    """The residual map (:func:`scaralab.control.residual_map.residual_map`) and the comparison on long moves.

    Parameters
    ----------
    robot : Scara
    options : ReportOptions
        ``quick``: a 4 × 4 grid, elbow-down only, and no long-move comparison.

    Returns
    -------
    Section
        Figure ``residual_map``, tables of the worst point and spread per method, data files
        ``residual_map.csv`` / ``residual_map.json`` (and ``schedule_comparison.csv``).
    """
    band_mm = getattr(options, "band_mm", None) or DEFAULT_BAND_MM
    branches = ("elbow-down",) if options.quick else ("elbow-down", "elbow-up")
    grid = REPORT_QUICK_GRID if options.quick else REPORT_GRID
    try:
        rmap = residual_map(robot, grid, branches=branches, window=REPORT_WINDOW_S, band_mm=band_mm)
    except ScaraError as exc:  # an arm too small for 300 mm moves, or without an underdamped mode
        return Section(title="Residual vibration over the workspace",
                       html=f"<p>No residual map for this arm: {escape(exc)}.</p>", summary={"skipped": str(exc)})
    res = rmap.resolution_mm
    rows = []
    summary = rmap.summary()
    for r in summary:
        rows.append([r["method"], format_bounded(r["worst_residual_mm"], res, 4),
                     f"({r['worst_point_m'][0]:.3g}, {r['worst_point_m'][1]:.3g}) m, {r['worst_branch']}",
                     format_bounded(r["median_residual_mm"], res, 4), f"{r['spread_mm']:.4g}",
                     str(r["not_settled_moves"])])
    by = {r["method"]: r for r in summary}
    fixed_worst = min(by[m]["worst_residual_mm"] for m in ("start", "end", "centre", "si"))
    sched = by["scheduled"]["worst_residual_mm"]
    verdict = ("beats every fixed shaper and SI on the worst point" if sched < fixed_worst else
               "does <em>not</em> beat the best fixed shaper on the worst point")
    html = f"""<p>A {300:g} mm rest-to-rest move ({rmap.duration_s:g} s, quintic) ends at each reachable point of a
{grid} × {grid} grid over the workspace ({', '.join(branches)}); every method shapes every underdamped closed-loop mode
({escape(rmap.kind)} per mode, convolved): fixed shapers designed at the start pose, at the end pose and at the centre
of the band the modes sweep along the move, SI covering that band, and the pose-scheduled shaper
(<code>scaralab.control.scheduling</code>). All {rmap.residual_mm.size} moves are simulated together on the nonlinear
arm ({escape(rmap.model)}); residual = peak deviation over {rmap.window_s:g} s after the shaped reference, numerical
resolution {res:.2g} mm. Pose-scheduled shaping {verdict}: {format_bounded(sched, res, 3)} mm against
{format_bounded(fixed_worst, res, 3)} mm (docs/control.md discusses why).</p>
{{{{figure:residual_map}}}}"""
    html += table_html(["method", "worst [mm]", "worst point", "median [mm]", "spread [mm]", "not settled"], rows,
                       "Residual over the workspace per method (spread = worst − best)")
    data = {"residual_map.csv": rmap.to_csv(), "residual_map.json": json.dumps(to_jsonable(rmap.to_dict()), indent=1)}
    out_summary: dict[str, Any] = {"worst_residual_mm": {r["method"]: r["worst_residual_mm"] for r in summary}}
    comp = None
    if not options.quick:
        try:
            comp = schedule_comparison(robot, window=REPORT_WINDOW_S, band_mm=band_mm)
        except ScaraError as exc:
            html += f"<p>No long-move comparison for this arm: {escape(exc)}.</p>"
    if comp is not None:
        crow = []
        for p in range(comp.end_xy.shape[0]):
            crow.append([f"({comp.start_xy[p, 0]:.3g}, {comp.start_xy[p, 1]:.3g}) → ({comp.end_xy[p, 0]:.3g}, "
                         f"{comp.end_xy[p, 1]:.3g})", f"{comp.band_hz[p, 0]:.3g}–{comp.band_hz[p, 1]:.3g}"]
                        + [format_bounded(float(comp.residual_mm[m, p]), comp.resolution_mm, 3)
                           for m in range(len(comp.methods))])
        html += table_html(["move [m]", "first mode [Hz]"] + list(comp.methods), crow,
                           "The standard cycle (first row, it returns to its start) and long moves across the "
                           "workspace: residual [mm] per method")
        data["schedule_comparison.csv"] = comp.to_csv()
    captions = {"residual_map": f"Residual amplitude [mm] (log colour scale) of a {rmap.duration_s:g} s, 300 mm move "
                                f"ending at each grid point [m], one panel per method ({', '.join(rmap.methods)}); "
                                f"values below the numerical resolution ({res:.2g} mm) are drawn at it."}
    interactive: dict = {}
    if not getattr(options, "static", False):
        from scaralab.plotting import interactive as ia  # local: heavy (plotly); plotly: only for the interactive page

        interactive = {"residual_map": lambda: ia.residual_map_figure(rmap)}
    return Section(title="Residual vibration over the workspace", html=html, figures={"residual_map": rmap.plot()},
                   data=data, summary=out_summary, captions=captions, interactive=interactive)
