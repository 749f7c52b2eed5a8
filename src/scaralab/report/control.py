"""Report section "Reducing vibration": the abstract's preview-control claim, quantified."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scaralab.outputs.serialize import strict_dumps
from scaralab.report import ReportOptions, Section, escape, table_html
from scaralab.control.comparison import compare_methods, dominant_mode, METHODS, RobustnessUnavailable
from scaralab.control.moves import MoveOptions, joint_reference, point_to_point_reference, standard_cycle_reference
from scaralab.control.policy import (DEFAULT_ATOL, DEFAULT_CYCLE_DURATION_S, DEFAULT_PREVIEW_HORIZON, DEFAULT_RTOL,
                                     REPORT_CYCLE_BOUNDS_S, REPORT_CYCLE_PERIODS, REPORT_QUICK_WINDOW_BOUNDS_S,
                                     REPORT_ROBUSTNESS_WINDOW_S, REPORT_WINDOW_BOUNDS_S, REPORT_WINDOW_PERIODS,
                                     SETTLE_LIMIT_S)
from scaralab.control.settling import below_resolution, deviation_floors, format_bounded, percent_of
from scaralab.errors import JointLimitError, SingularPoseError, UnreachableError
from scaralab.kinematics.closed_form import inverse

__all__ = ["control_section"]


def control_section(robot: Any, options: ReportOptions) -> Section:
    """Section "Reducing vibration": the abstract's preview-control claim of [1], quantified.

    The standard cycle (or, if it does not fit the arm, a straight move) unshaped,
    every suppression method overlaid, the comparison table (residuals [mm],
    settling and cycle-time penalties [s]) and the shaper sensitivity curves.

    Parameters
    ----------
    robot : Scara
        The robot the report is about.
    options : ReportOptions
        ``quick``: no robustness runs and a shorter residual window.

    Returns
    -------
    Section
        Title "Reducing vibration"; figures ``control_unshaped``, ``control_overlay``, ``control_sensitivity``; data files ``control_comparison.csv``, ``control_comparison.json``.
    """


    # the cycle and the window follow the robot: a cycle of CYCLE_PERIODS periods of the dominant closed-loop
    # mode at the end pose, a residual window of WINDOW_PERIODS periods (bounded)
    make0, _ = _move_factory(robot, DEFAULT_CYCLE_DURATION_S)
    end0 = inverse(robot, *make0("quintic").target)
    f_dom = dominant_mode(robot, float(end0.q1), float(end0.q2)).freq_hz
    duration = float(np.clip(REPORT_CYCLE_PERIODS / f_dom, *REPORT_CYCLE_BOUNDS_S))
    window = float(np.clip(REPORT_WINDOW_PERIODS / f_dom,
                           *(REPORT_QUICK_WINDOW_BOUNDS_S if options.quick else REPORT_WINDOW_BOUNDS_S)))
    make, fits = _move_factory(robot, duration)

    move = MoveOptions(settle_window=window)
    if options.band_mm is not None:
        move = move.replace(band_mm=options.band_mm)
    methods = METHODS if not options.quick else tuple(m for m in METHODS if m != "preview-nonlinear")
    robust_skipped = ""
    try:
        comp = compare_methods(robot, make, move, methods=methods, robustness=not options.quick,
                               robustness_window=REPORT_ROBUSTNESS_WINDOW_S)
    except RobustnessUnavailable as exc:
        # a servo-dominated mode that joint stiffness cannot move by 20 %: report without that study
        robust_skipped = f" Robustness runs skipped: {exc}."
        comp = compare_methods(robot, make, move, methods=methods, robustness=False)
    ref = make("quintic")
    tgt = inverse(robot, *ref.target)
    mode = dominant_mode(robot, float(tgt.q1), float(tgt.q2))
    base = comp.results["unshaped"]
    head, rows = comp.table()
    best = min((r for r in comp.rows if r["method"] in ("zv", "zvd", "ei", "zvd-2mode")),
               key=lambda r: r["residual_amplitude_mm"])
    unsh = comp.rows[0]["residual_amplitude_mm"]
    unsh_res = comp.rows[0]["resolution_mm"]
    byname = {r["method"]: r for r in comp.rows}

    def mm(row: dict, key: str = "residual_amplitude_mm") -> str:
        return escape(format_bounded(row[key], row["resolution_mm"], 3))

    def pct(method: str, digits: int = 3) -> str:
        r = byname[method]
        v, bound = percent_of(r["residual_amplitude_mm"], r["resolution_mm"], unsh, unsh_res)
        return escape(f"{'< ' if bound else ''}{v:.{digits}g} %")

    settle_rows = [r for r in comp.rows if r["method"] in ("unshaped", "zvd")]
    settle_text = "; ".join(
        f"{r['method']} {r['settling_time_s']:.3g} s" if r["settled"] else
        f"{r['method']} not settled within {r['settling_checked_s']:g} s" for r in settle_rows)

    pv = next((r for r in comp.rows if r["method"] == "preview"), None)
    pdl = next((r for r in comp.rows if r["method"] == "pd-linear"), None)
    pvo = next((r for r in comp.rows if r["method"] == "preview-observer"), None)
    pvn = next((r for r in comp.rows if r["method"] == "preview-nonlinear"), None)
    robust_note = (robust_skipped if (options.quick or robust_skipped) else
                   f" The robustness columns run every method, designed on the nominal arm, on arms whose "
                   f"{escape(comp.robustness_parameters[0])} is scaled by {comp.stiffness_scales[0]:.3g} and "
                   f"{escape(comp.robustness_parameters[1])} by {comp.stiffness_scales[1]:.3g} "
                   f"({'mass [kg]' if 'payload' in comp.robustness_parameters else 'scale'}), which moves the dominant "
                   f"mode by exactly &minus;20 % and +20 %. {_sensitivity_text(comp)}")
    html = f"""
<p>The abstract of [1] claims that its vibration analysis "gives the feasibility of the preview control" and that
"theoretical results show reduction in both vibration amplitude and time history response", but the paper never
shows a controller or a reduced response. This section makes the claim measurable on the physical model: the
horizontal arm on compliant joints with two-inertia drives under a joint PD servo (the paper's ref. 12 uses PD
per joint) with rigid-body feedforward, simulated nonlinearly (<code>scaralab.control.plant</code>, solve_ivp RK45,
rtol {DEFAULT_RTOL:g}, atol {DEFAULT_ATOL:g} rad) through {"the catalogue <em>standard cycle</em>" if fits else
"a straight move across the middle of the workspace (the catalogue standard cycle does not fit this arm)"}
({escape(ref.description)}).
Residual vibration is the peak tool-point deviation from the final target in the {window:g} s after the reference
ends; settling is into a &plusmn;{base.band_mm:g} mm band (about a SCARA's repeatability) <em>for good</em>: a
settling time counts only when the modal envelope of the closed loop at the end of the record proves that the
tool stays in the band, the simulation being extended up to {SETTLE_LIMIT_S:g} s after the reference to prove it
(so it does not depend on the window; {settle_text}). Deviations below the numerical resolution of the
simulation (the integrator's tolerance on the joint angles mapped to the tool point; {base.resolution_mm:.2g} mm
for the nonlinear runs here) are given as bounds, "&lt; r" (<code>scaralab.control.settling</code>).</p>
<p>The dominant closed-loop mode at the end pose is {mode.freq_hz:.3g} Hz with damping ratio {mode.zeta:.3g}. The
cycle follows the arm: it lasts {REPORT_CYCLE_PERIODS:g} periods of that mode ({duration:.3g} s), the residual window
{REPORT_WINDOW_PERIODS:g} periods ({window:.3g} s; both bounded). The shapers are designed from it (ZV, ZVD, EI with V<sub>tol</sub> = 5 %, and a two-mode ZVD by convolution).
{_shaping_text(comp.rows[0], best, mm, pct)}</p>
"""
    html += _preview_text(pv, pdl, pvn, pvo, options.quick, base.band_mm)
    html += "{{figure:control_unshaped}}"
    html += table_html(head, rows, f"Vibration suppression on the {'standard cycle' if fits else 'move'} "
                       "(residuals in mm; pd-linear, "
                       "preview and preview-observer on the linearised model at the end pose, the rest on the "
                       "nonlinear arm)")
    html += f"<p>{'Quick mode: robustness runs skipped.' if options.quick else ''}{robust_note}</p>"
    html += "{{figure:control_overlay}}{{figure:control_sensitivity}}"
    figs = {"control_unshaped": base.plot(), "control_overlay": comp.plot(), "control_sensitivity": comp.sensitivity.plot()}

    floor_bottom, _ = deviation_floors(list(comp.results.values()))
    captions = {
        "control_unshaped": f"The unshaped move: tool-point deviation from the target [mm] (log, down to the plot floor "
                            f"or numerical resolution, stated in the legend) with the ±{base.band_mm:g} mm band, and the "
                            "link-side motor torques [N m].",
        "control_overlay": f"Residual vibration of every method: tool-point deviation from the final target [mm] after "
                           f"each reference ends, log scale, dashed: the ±{base.band_mm:g} mm band. Each curve stops at "
                           "its own floor (grey): its numerical resolution, or the plot floor where it states none "
                           f"(the lowest here {floor_bottom:.2g} mm); curves of the linearised model are dashed. "
                           "The interactive page shows one panel per method, each axis spanning its data.",
        "control_sensitivity": "Shaper sensitivity curves: residual vibration [% of unshaped] against the ratio of "
                               "actual to design natural frequency [-]; dashed: the 5 % tolerance.",
    }
    interactive: dict = {}
    if not options.static:
        from scaralab.plotting import interactive as ia  # local: heavy (plotly); plotly: only for the interactive page

        interactive = {"control_overlay": lambda: ia.residual_overlay_figure(
            list(comp.results.values()), f"Residual vibration: {comp.description}")}
    data = {"control_comparison.csv": comp.to_csv(),
            "control_comparison.json": strict_dumps(comp.to_dict(), indent=1)}
    return Section(title="Reducing vibration", html=html, figures=figs, data=data, captions=captions,
                   interactive=interactive,
                   summary={"unshaped_residual_amplitude_mm": unsh, "best_shaper": best["method"],
                            "best_shaper_residual_amplitude_mm": best["residual_amplitude_mm"],
                            "best_shaper_cycle_time_penalty_s": best["cycle_time_penalty_s"]})


def _sensitivity_text(comp: Any) -> str:
    """Which parameter moves the dominant mode most (joint stiffness and servo gains ±20 %, payload 0 to rated)."""
    sens = comp.mode_sensitivity
    if not sens:
        return ""
    parts = [f"joint stiffness &plusmn;20 %: &times;{sens['joint stiffness'][0]:.3g}..{sens['joint stiffness'][1]:.3g}",
             f"servo gains &plusmn;20 %: &times;{sens['servo gains'][0]:.3g}..{sens['servo gains'][1]:.3g}",
             f"payload 0 instead of rated: &times;{sens['payload'][0]:.3g}"]
    return (f"What moves the dominant mode ({'; '.join(parts)}): mostly the {escape(comp.dominant_parameter())}.")


def _shaping_text(unshaped: dict, best: dict, mm: Any, pct: Any) -> str:
    """The shaping sentences; ratios only when the unshaped residual is above the numerical resolution."""
    if below_resolution(unshaped["residual_amplitude_mm"], unshaped["resolution_mm"]):
        return (f"Unshaped, the cycle leaves {mm(unshaped)} mm of residual vibration: below the numerical resolution "
                "of the nonlinear simulation, so what the shapers remove cannot be measured on this arm (the "
                "table gives every residual as a bound, and the cycle time each shaper costs).")
    return f"""Unshaped, the cycle leaves {mm(unshaped)} mm of residual vibration; the best shaper on the nonlinear model
({escape(best['method'])}) leaves {mm(best)} mm
({pct(best['method'], 2)} of it) at a time penalty of {best['cycle_time_penalty_s']:.3g} s.
On the linear model at the design point ZV and ZVD leave &le; 1 % of the unshaped residual
(tests/control/test_shaping.py); on the nonlinear arm ZV leaves {pct('zv')} and ZVD {pct('zvd')}: the arm's pose,
hence its frequency, changes during the move. The jerk-limited S-curve at the same duration leaves
{pct('s-curve')} of the quintic law's residual: the residual of a rest-to-rest law depends on where the
spectral zeros of its acceleration fall relative to the mode, not on jerk limitation as such
(<code>docs/control.md</code> compares other double-S parameters)."""


def _move_factory(robot: Any, duration: float) -> tuple[Any, bool]:
    """``(law -> ToolReference, fits)``: the catalogue standard cycle, or, for an arm it does not fit
    (out of reach, joint limits, quill stroke, a singular pose on the way), a straight move across
    the middle of the workspace, as the kinematics verification does."""
    try:
        joint_reference(robot, standard_cycle_reference(robot, duration, "quintic"))
        return (lambda law: standard_cycle_reference(robot, duration, law)), True
    except (UnreachableError, JointLimitError, SingularPoseError):
        r = 0.5 * (robot.reach + robot.inner_radius)
        half = 0.25 * (robot.reach - robot.inner_radius)
        return (lambda law: point_to_point_reference((r, -half), (r, half), duration / 3.0, law)), False


def _preview_text(pv: Any, pdl: Any, pvn: Any, pvo: Any, quick: bool, band_mm: float) -> str:
    """The preview-control paragraphs; every comparative statement follows from the rows given."""
    if pv is None or pdl is None:
        return ""

    def f(row: dict, key: str = "residual_amplitude_mm") -> str:
        return escape(format_bounded(row[key], row.get("resolution_mm", 0.0), 3))

    html = f"""
<p><strong>Preview control.</strong> The discrete LQ preview controller (Tomizuka 1975; Katayama et al. 1985;
<code>scaralab.control.preview</code>, Riccati solution by scipy, 1 ms samples, {DEFAULT_PREVIEW_HORIZON} samples of preview) is run on the
<em>linearised</em> model at the end pose and assumes <em>full state feedback</em> (link and motor angles and rates
measured; a real SCARA has motor encoders only, so an observer or link-side sensing is implied). On that model it
leaves {f(pv)} mm against {f(pdl)} mm for the PD servo on the
same linear model, with a maximum tracking error of {f(pv, 'max_tracking_error_mm')} mm against
{f(pdl, 'max_tracking_error_mm')} mm. This is the quantified version of the abstract's claim, with its
assumptions stated; it is not a result of the paper.</p>"""
    if pvn is not None:
        # "not the linearisation" only if the nonlinear run keeps the linear run's residual within
        # the settling band (or within a factor 2 of it)
        close = (pvn["residual_amplitude_mm"] <= max(2.0 * pv["residual_amplitude_mm"], band_mm)
                 and math.isfinite(pvn["residual_amplitude_mm"]))
        verdict = ("the linearisation is not what makes it work" if close else
                   f"<strong>much worse than on the linear model</strong> ({f(pv)} mm): "
                   "the change of pose along the move matters for this controller")
        html += f"""
<p>Run as a sampled-data loop on the <em>nonlinear</em> arm (row <em>preview-nonlinear</em>: the same
controller, designed at the end pose, while the pose changes along the move), it leaves
{f(pvn)} mm with a maximum tracking error of {f(pvn, 'max_tracking_error_mm')} mm:
{verdict}.</p>"""
    if pvo is not None and not quick:
        verdict = ("stays stable" if pvo["stable"] else
                   "<strong>loses stability</strong> on at least one of the &plusmn;20 % arms")
        a, b = pvo["residual_amplitude_mm"], pv["residual_amplitude_mm"]
        floor = pvo.get("resolution_mm", 0.0) + pv.get("resolution_mm", 0.0)
        same = math.isfinite(a) and abs(a - b) <= max(0.01 * abs(b), floor, 1e-12)
        nominal = ("is the same (no noise is simulated)" if same else
                   f"differs ({f(pvo)} mm against {f(pv)} mm with the state measured)")
        html += f"""
<p>With the realistic measurement &mdash; motor encoders only, the state estimated by a steady-state
Kalman predictor designed on the nominal model (row <em>preview-observer</em>) &mdash; the response on the
nominal plant {nominal}, and the loop {verdict}{": the classic robustness problem of observer-based LQ control with lightly damped joint modes" if not pvo["stable"] else ""}. Full-state numbers are an upper
bound on what preview control achieves on this arm.</p>"""
    return html
