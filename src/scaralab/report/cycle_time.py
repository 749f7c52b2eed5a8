"""Report section: "Cycle time within the drives' limits"."""

from __future__ import annotations
from typing import Any

from scaralab.outputs.serialize import strict_dumps
from scaralab.report import ReportOptions, Section, escape, table_html
from scaralab.errors import ConfigError

__all__ = ["cycle_time_section", "QUICK_METHODS", "VENDOR_CLASS_CYCLE_S"]

#: vendors' standard cycle times of 400-800 mm SCARAs, the class range (no model's figure was verified)
VENDOR_CLASS_CYCLE_S = (0.3, 0.5)
#: methods the quick report runs (the full report runs every method of control.cycle_time.SHAPER_METHODS)
QUICK_METHODS = ("none", "zv")


def cycle_time_section(robot: Any, options: ReportOptions) -> Section:
    """Shortest standard cycle per suppression method, with its limit usage, and the best cycle's figure.

    Parameters
    ----------
    robot : Scara
        The arm; without motor data (``drives.motor``) the section says why it has no cycle time.
    options : ReportOptions
        ``quick``: the unshaped and the ZV cycle only, on a coarser search.

    Returns
    -------
    Section
        Figure ``cycle_time`` (the best cycle: tool deviation per leg, torques against the peak) and
        ``cycle_time.json``.
    """
    from scaralab.control.cycle_time import (CYCLE_BAND_MM, QUILL_LIMITS, SEARCH_GRID, SHAPER_METHODS,
                                             compare_cycle_times)  # local: heavy (ruckig)

    title = "Cycle time within the drives' limits"
    if robot.drives.motor is None:
        return Section(title, "<p>This robot file gives no motor data ([drives.motor]: rated and peak torque, "
                       "maximum speed), so no torque or speed limit is known and the shortest cycle is not defined. "
                       "Give the motors (or leave out [drives] entirely: drives are then sized from the arm, "
                       "announced) to get this section.</p>", summary={"cycle_time_s": None})
    methods = QUICK_METHODS if options.quick else SHAPER_METHODS
    band = CYCLE_BAND_MM if options.band_mm is None else options.band_mm
    kwargs: dict[str, Any] = {"band_mm": band}
    if options.quick:
        kwargs.update(grid=SEARCH_GRID[::2], refine_steps=3)
    try:
        comp = compare_cycle_times(robot, methods, **kwargs)
    except ConfigError as exc:  # e.g. the standard cycle does not fit a small arm
        return Section(title, f"<p>No cycle time: {escape(exc)}.</p>", summary={"cycle_time_s": None})
    head, rows = comp.table()
    best = comp.best()
    unshaped = next((r for r in comp.results if r.method == "none"), None)
    html = (f"<p>The shortest standard cycle (25 mm up, 300 mm across, 25 mm down and back) that ends settled "
            f"within ±{band:g} mm at each end with every drive limit respected (peak and RMS motor torque, "
            f"speed, reducer peak torque), found by a search over the acceleration override on the nonlinear "
            f"servo-driven arm with torque saturation (docs/control.md, 'Cycle time'). The Z axis limits are a class "
            f"estimate ({QUILL_LIMITS.velocity[0]:g} m/s, {QUILL_LIMITS.acceleration[0]:g} m/s²).</p>")
    html += table_html(head, rows, f"Cycle time per suppression method on {escape(robot.name)}")
    if best is not None and unshaped is not None and unshaped.settled:
        gain = best.cycle_time_s / unshaped.cycle_time_s - 1.0
        what = ("no shaper shortens the cycle: the unshaped cycle is the best" if best.method == "none" else
                f"{escape(best.method)} shortens the cycle by {-100 * gain:.1f} %")
        binding = ", ".join(best.limits_binding) or "no limit within 5 %"
        html += (f"<p>Best: <strong>{best.cycle_time_s:.3f} s</strong> ({escape(best.method)}); {what}. What stops a "
                 f"faster cycle: {escape(binding)}.</p>")
        lo, hi = VENDOR_CLASS_CYCLE_S
        where = ("inside" if lo <= best.cycle_time_s <= hi else "above" if best.cycle_time_s > hi else "below")
        html += (f"<p>Vendors publish standard cycle times of about {lo:g}&ndash;{hi:g} s for 400&ndash;800 mm arms "
                 f"(a class range: no single model's figure could be checked, docs/robots.md); this prediction is "
                 f"{where} it. A catalogue figure is a burst measured at the best place of the workspace by a tuned "
                 f"controller; this one is a cycle the drives sustain (RMS torque within the rated torque), settled "
                 f"within ±{band:g} mm, with the Z axis at class-estimate limits (docs/robots.md discusses the "
                 f"difference).</p>")
        html += "{{figure:cycle_time}}"
    elif best is None:
        html += "<p>No method found a feasible cycle; the JSON lists every candidate and its reason.</p>"
    figures = {"cycle_time": best.plot()} if best is not None else {}
    captions = {"cycle_time": "The best cycle: tool-point deviation [mm] on each leg and the motor torques [N m] "
                              "against their peak limit."}
    data = {"cycle_time.json": strict_dumps(comp.to_dict(), indent=1)}
    summary = {"cycle_time_s": None if best is None else best.cycle_time_s,
               "best_method": None if best is None else best.method}
    return Section(title, html, figures=figures, data=data, summary=summary, captions=captions)
