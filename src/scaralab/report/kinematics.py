"""Report section: the kinematic equations of [1] with their errata, Figs 5-7 and 9-11 equivalents.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (1)-(12), Figs 5-11.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from scaralab.outputs.serialize import strict_dumps
from scaralab.errors import JointLimitError, SingularPoseError, UnreachableError
from scaralab.report import ReportOptions, Section, escape, table_html
import csv
import io
from scaralab.kinematics import trajectory as tr, workspace as wsp

__all__ = ["kinematics_section", "ERRATA"]

# (equation, as printed, corrected, proof in tests/test_paper_kinematics.py)
ERRATA = [
    ("(1), (3)", "θ1 = 2 tan⁻¹((−Q ± √(Q² − 4PR)) / 2P), P, R = (a² − b² + c² + d²)/(2a) ± d, Q = −2c",
     "correct; the ± pairs with the opposite sign in (2): (+, −) is elbow-up (q2 ≤ 0), (−, +) elbow-down; "
     "P = 0 (θ1 = 180°) is the linear case, where the printed form is 0/0 for the finite root",
     "test_eq3_theta1_coefficients_derived, test_sign_pairing_of_eqs_1_and_2, test_half_angle_degenerate_P_zero_linear_case"),
    ("(4)", "S, U = (a² − b² − c² − d²)/(2b) ± d",
     "S, U = (b² − a² + c² + d²)/(2b) ± d; the printed roots are −1/t: printed θ2 = true θ2 + 180° (link 2 reversed)",
     "test_eq4_printed_coefficients_wrong_and_corrected_derived, test_printed_eq4_gives_theta2_plus_pi"),
    ("(5)", "ω1 = (ċ tan θ2 + ḋ) / (a (cos θ1 tan θ2 − sin θ1))",
     "correct, but removable singularity at cos θ2 = 0; regular form (ċ sin θ2 + ḋ cos θ2) / (a sin(θ2 − θ1))",
     "test_eq5_correct_and_eq6_printed_errors, test_eq5_removable_singularity_at_cos_theta2_zero"),
    ("(6), first", "ω2 = (ċ tan θ1 + ḋ) / (1 (cos θ1 sin θ2 − sin θ1))",
     "ω2 = (ċ tan θ1 + ḋ) / (b (cos θ2 tan θ1 − sin θ2)) = (ċ sin θ1 + ḋ cos θ1) / (b sin(θ1 − θ2))",
     "test_eq5_correct_and_eq6_printed_errors, test_velocity_formulas_against_jacobian"),
    ("(6), second", "ω2 = (c tan θ1 + u) / (b (cos θ2 tan θ1 − sin θ2))",
     "c (position) must be ċ and u (undefined) must be ḋ", "test_eq5_correct_and_eq6_printed_errors"),
    ("(7)", "α1 = [aω1² sin θ1 − (aω1² cos θ1 cot θ2 + bω2² cos θ2 cot θ2 + d̈ cot θ2) + c̈ + bω2² sin θ2] / "
            "(a (cos θ1 + sin θ1 cot θ2))",
     "the bracket is added, not subtracted, and the denominator is a (cos θ1 − sin θ1 cot θ2)",
     "test_eq7_printed_sign_errors_and_corrected_form_derived"),
    ("(8)", "α2 = (aα1 sin θ1 + aω1² cos θ1 + bω2² cos θ2 + ä) / (b sin θ2)",
     "α2 = −(aα1 sin θ1 + aω1² cos θ1 + bω2² cos θ2 + d̈) / (b sin θ2): missing minus, ä (= 0) for d̈",
     "test_eq8_printed_missing_minus_and_a_ddot"),
    ("(9)-(12)", "A1 = a(jα1 − ω1²)e^{jθ1}, A2 = b(jα2 − ω2²)e^{jθ2}, A3 = c̈, A4 = d̈, \"accelerations of links\"",
     "formulas right; A1 is the elbow's acceleration, A2 the tip's relative to the elbow (tip = A1 + A2 = d̈ + jc̈), "
     "A3, A4 the tip's y and x accelerations (\"links 3, 4\" are the tip coordinates)",
     "test_eqs_9_to_12_elbow_and_relative_tip_accelerations"),
    ("Nomenclature", "θ in degrees; L_i in mm",
     "the formulas need radians (ω in rad/s); Table 1 lengths are in m", "test_degrees_would_be_wrong_units"),
]


def _csv_rows(header: list[str], rows: list[list[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def kinematics_section(robot: Any, options: ReportOptions) -> Section:
    """Equations with errata, workspace (Figs 5-7 of [1]) and a circular trajectory (Figs 9-11 of [1]).

    Eqs (1)-(12) of [1] as printed and corrected, the workspace analysis, one
    turn of a circle at 1 rad/s inside the workspace and, where it fits, the
    catalogue standard cycle.

    Parameters
    ----------
    robot : Scara
        The robot the report is about.
    options : ReportOptions
        ``quick``: coarser grids and time steps, and the paper's figures only.

    Returns
    -------
    Section
        Title "Kinematics: equations, errata, workspace and trajectories"; figures those of Figs 5-7 and 9-11 of [1] (and of the standard cycle); data files ``kinematics_workspace.json``, ``kinematics_grid_fig5.csv``, ``kinematics_round_trip_fig7.csv``, ``kinematics_circle.csv``, ``kinematics_errata.csv`` (and ``kinematics_standard_cycle.csv``).
    """
    n = 31 if options.quick else 61
    pixels = 101 if options.quick else 301
    an = wsp.analyse(robot, n=n, pixels=pixels)
    summary = an.to_dict()
    a, b = robot.a, robot.b
    # a circle well inside the workspace, one turn at 1 rad/s (the paper does not give its Simulink input):
    # about the middle of the annulus the elbow-down arm reaches within its q2 limit (r_lo <= r <= a + b, with
    # r_lo = max(|a - b|, |p(q2_max)|)), radius a quarter of its width (Table 1: centre 1 m, radius 0.5 m)
    q2_max = min(robot.limits.q2[1], math.pi)
    r_lo = max(abs(a - b), math.sqrt(max(a * a + b * b + 2 * a * b * math.cos(q2_max), 0.0)))
    radius = 0.25 * (a + b - r_lo)
    centre = (0.5 * (a + b + r_lo), 0.0)
    tip = tr.circle(centre, radius, omega=1.0, duration=2 * math.pi, dt=0.05 if options.quick else 0.01)
    jt = tr.to_joint(robot, tip, "elbow-down")
    printed = tr.paper_history(robot, tip, "elbow-down", printed=True)
    over = [(printed["label"], printed)]
    try:  # the catalogue cycle is 300 mm across: an arm too small for it gets a note instead
        cyc = tr.to_joint(robot, tr.standard_cycle(robot, duration=1.0, dt=0.01 if options.quick else 0.002))
        cycle_text = ("The catalogue standard cycle (25 mm up, 300 mm across, 25 mm down and back, 1 s), "
                      "data/kinematics_standard_cycle.csv:")
    except (UnreachableError, JointLimitError, SingularPoseError) as exc:
        cyc = None
        cycle_text = f"The catalogue standard cycle (25 mm up, 300 mm across, 25 mm down and back) is not possible: {exc}."

    err_rows = [[eq, printed, corrected, proof] for eq, printed, corrected, proof in ERRATA]
    errata_html = table_html(["eq.", "as printed in [1]", "corrected", "proof (tests/test_paper_kinematics.py)"],
                             err_rows, "Errata of eqs (1)-(12) of [1] (details and derivations in docs/errata.md)")
    rt = summary["round_trip"]
    numbers = [
        ["reachable area, pixel count [m²]", summary["area_m2"]],
        ["reachable area, closed form [m²]", summary["area_closed_form_m2"] if summary["area_closed_form_m2"] is not None else "n/a"],
        ["reach a + b [m]", summary["reach_m"]], ["inner radius |a − b| [m]", summary["inner_radius_m"]],
        ["max manipulability |det J| over the map [m²/rad²] (at most a b, at q2 = ±90°)", summary["dexterity"]["max_manipulability_m2"]],
    ]
    for m in ("closed-form", "paper", "paper-printed"):
        numbers.append([f"Fig. 7 round trip, {m}: max position error [m]", rt[m]["max_position_error_m"]])
        numbers.append([f"Fig. 7 round trip, {m}: max angle error [deg]", rt[m]["max_angle_error_deg"]])
    numbers.append(["Fig. 7 grid points with indeterminate IK (base axis, a = b)", rt["closed-form"]["undefined_points"]])
    notes = ("<p>Angle errors of ~1e-8 rad on the stretched/folded grid lines are the square-root conditioning of any "
             "inverse at the boundary (a 1e-16 m position error moves q2 by ~1e-8 rad); positions come back to 1e-15 m. "
             "With eq. (4) as printed, link 2 comes back reversed (2b off); where the printed half-angle expression "
             "also suffers 0/0 or cancellation (S ≈ 0) the error is larger or undefined.</p>")

    def peak(v: Any) -> float:
        return float(np.nanmax(np.abs(v)))

    traj_rows = [[t.tip.label, peak(t.omega1), peak(t.omega2), peak(t.alpha1), peak(t.alpha2), int(t.singular.sum())]
                 for t in (jt, cyc) if t is not None]
    html = f"""
<p>Loop closure of [1]: <code>a e^(jθ1) + b e^(jθ2) = d + j c</code> with link lengths a = {a:g} m, b = {b:g} m,
tip x = d, y = c, absolute link angles θ1, θ2 (the controller's joint angles are q1 = θ1, q2 = θ2 − θ1).
Elbow-down is q2 &gt; 0, elbow-up q2 &lt; 0. The paper's half-angle inverse (eqs 1-4) and rate equations (5-8) are
implemented as printed and corrected in <code>scaralab.kinematics.paper</code>; the library itself uses the
singularity-free forms J·q̇ = v, J·q̈ = a − J̇·q̇.</p>
<div class="erratum">{errata_html}</div>
<h3>Workspace (Figs. 5-7 of [1])</h3>
{table_html(["quantity", "value"], numbers, "Workspace numbers (data/kinematics_workspace.json)")}
{notes}
<figure>{{{{figure:kin_fig5_workspace}}}}<figcaption>Fig. 5 of [1] equivalent: tip points of the 0…180° × 0…180° (θ1, θ2) grid.</figcaption></figure>
<figure>{{{{figure:kin_fig6_workspace}}}}<figcaption>Fig. 6 of [1] equivalent: tip points of the 0…360° × 0…360° grid.</figcaption></figure>
<p>Fig. 7 equivalent: the tip points of the Fig. 6 grid fed back through the paper's corrected half-angle inverse;
then with eq. (4) as printed (θ2 off by 180°).</p>
<figure>{{{{figure:kin_fig7_round_trip}}}}<figcaption>Fig. 7 of [1] equivalent: angles recovered by the corrected half-angle inverse (eqs 1-4) versus the angles given; FK∘IK position error.</figcaption></figure>
<figure>{{{{figure:kin_fig7_round_trip_printed}}}}<figcaption>Fig. 7 with eq. (4) as printed: θ2 comes back 180° off (link 2 reversed).</figcaption></figure>
<figure>{{{{figure:kin_reachable_region}}}}<figcaption>Reachable region with the robot's joint limits (pixel-centre IK membership) and its area.</figcaption></figure>
<figure>{{{{figure:kin_manipulability}}}}<figcaption>Manipulability |det J| = a b |sin q2| [m²/rad²] over the workspace (the same unit as the table above).</figcaption></figure>
<h3>Trajectories (Figs. 9-11 of [1])</h3>
<p>The paper does not state the tip motion behind Figs. 9-11; shown here: a circle of radius {radius:g} m about
({centre[0]:g}, {centre[1]:g}) m at 1 rad/s for one turn, elbow-down. Data: data/kinematics_circle.csv.</p>
{table_html(["trajectory", "peak |ω1| [rad/s]", "peak |ω2| [rad/s]", "peak |α1| [rad/s²]", "peak |α2| [rad/s²]", "singular samples"], traj_rows)}
<figure>{{{{figure:kin_fig9_theta2_vs_theta1}}}}<figcaption>Fig. 9 of [1] equivalent: θ2 versus θ1 along the circle.</figcaption></figure>
<figure>{{{{figure:kin_fig10_angular_velocities}}}}<figcaption>Fig. 10 of [1] equivalent: angular velocities ω1, ω2.</figcaption></figure>
<figure>{{{{figure:kin_fig11_angular_accelerations}}}}<figcaption>Fig. 11 of [1] equivalent: angular accelerations α1, α2.</figcaption></figure>
<p>{escape(cycle_text)}</p>
<figure>{{{{figure:kin_standard_cycle_velocities}}}}<figcaption>Angular velocities of the standard cycle (S-curve legs, stop at each corner).</figcaption></figure>
"""
    # quick: the paper's figures only (rendering dominates the time of this section)
    makers = {
        "kin_fig5_workspace": an.fig5.plot,
        "kin_fig6_workspace": an.fig6.plot,
        "kin_fig7_round_trip": an.round_trips["paper"].plot,
        "kin_fig7_round_trip_printed": None if options.quick else an.round_trips["paper-printed"].plot,
        "kin_reachable_region": None if options.quick else an.region.plot,
        "kin_manipulability": None if options.quick else an.dexterity.plot,
        "kin_fig9_theta2_vs_theta1": lambda: jt.plot(kind="angles", overlays=over),
        "kin_fig10_angular_velocities": lambda: jt.plot(kind="velocities", overlays=over),
        "kin_fig11_angular_accelerations": lambda: jt.plot(kind="accelerations", overlays=over),
        "kin_standard_cycle_velocities": None if options.quick or cyc is None else (lambda: cyc.plot(kind="velocities")),
    }
    figures = {name: make() for name, make in makers.items() if make is not None}
    interactive: dict = {}
    if not options.static:
        from scaralab.plotting import interactive as ia  # local: heavy (plotly); plotly: only for the interactive page

        interactive = {
            "kin_fig5_workspace": lambda: ia.workspace_grid_figure(an.fig5),
            "kin_fig6_workspace": lambda: ia.workspace_grid_figure(an.fig6),
            "kin_manipulability": lambda: ia.dexterity_figure(an.dexterity),
            "kin_fig10_angular_velocities": lambda: ia.trajectory_figure(jt, "velocities", over),
            "kin_fig11_angular_accelerations": lambda: ia.trajectory_figure(jt, "accelerations", over),
        }
        interactive = {k: v for k, v in interactive.items() if k in figures}
    for name, make in makers.items():
        if make is None:  # drop the placeholder of a figure skipped in quick mode
            html = re.sub(r"<figure>\{\{figure:" + name + r"\}\}<figcaption>.*?</figcaption></figure>", "", html)
    data = {
        "kinematics_workspace.json": strict_dumps(summary),
        "kinematics_grid_fig5.csv": an.fig5.to_csv(),
        "kinematics_round_trip_fig7.csv": an.round_trips["paper"].to_csv(),
        "kinematics_circle.csv": jt.to_csv(),
        **({} if cyc is None else {"kinematics_standard_cycle.csv": cyc.to_csv()}),
        "kinematics_errata.csv": _csv_rows(["equation", "printed", "corrected", "proof"],
                                           err_rows),
    }
    return Section(title="Kinematics: equations, errata, workspace and trajectories", html=html,
                   figures=figures, data=data, interactive=interactive,
                   summary={"workspace_area_m2": summary["area_m2"], "inner_radius_m": summary["inner_radius_m"]})
