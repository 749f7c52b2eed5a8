"""Report section "Derived equations vs multibody engine": Figs 9-11 and conclusion 5 of the paper, redone with MuJoCo."""

from __future__ import annotations

import json
import math
from typing import Any

from scaralab.outputs.serialize import strict_dumps
from scaralab.report import ReportOptions, Section, escape, table_html
from scaralab.verify.suite import run_verification

__all__ = ["verification_section"]


def _plain(obj: Any) -> Any:
    """numpy arrays and scalars as JSON lists and numbers."""
    return obj.tolist() if hasattr(obj, "tolist") else str(obj)


def _agreement(errors: Any, agree: str) -> str:
    """The sentence on a comparison's errors, from the numbers (not assumed)."""
    worst = max(errors, key=lambda e: e.max_rel_error / e.tolerance if e.tolerance > 0 else math.inf)
    if all(e.passed for e in errors):
        return (f"{agree}: the largest relative error is {worst.max_rel_error:.2g} ({escape(worst.quantity)}), "
                f"within the {worst.tolerance:g} tolerance.")
    return (f"<strong>They disagree</strong>: {escape(worst.quantity)} has a relative error of "
            f"{worst.max_rel_error:.3g}, above the {worst.tolerance:g} tolerance.")


def verification_section(robot: Any, options: ReportOptions) -> Section:
    """Every MuJoCo comparison of :func:`scaralab.verify.suite.run_verification`, with figures and the table.

    Parameters
    ----------
    robot : Scara
        The robot the report is about.
    options : ReportOptions
        ``quick``: the quick verification run (shorter simulations, fewer poses; same tolerances).

    Returns
    -------
    Section
        Title "Derived equations vs multibody engine"; figures one or more per comparison; data files ``verification.csv``, ``verification.json``.
    """
    report = run_verification(robot, quick=options.quick)
    rows = [[r.quantity, f"{r.max_abs_error:.3g} {r.unit}", f"{r.max_rel_error:.3g}", f"{r.tolerance:g}",
             "yes" if r.passed else "NO"] for r in report.rows]
    table = table_html(["quantity", "max abs error", "max rel error", "tolerance", "pass"], rows,
                       "Our equations vs MuJoCo (relative errors: kinematics and mass matrix against the peak "
                       "magnitude, frequencies and amplitudes per value)")
    freq_rows = []
    for f in report.frequencies:
        for i, pose in enumerate(f.poses):
            for j in range(f.ours_hz.shape[1]):
                freq_rows.append([f.model, f"({math.degrees(pose[0]):.0f}°, {math.degrees(pose[1]):.0f}°)",
                                  j + 1, f.ours_hz[i, j], f.linearised_hz[i, j], f.simulated_hz[i, j]])
    freq_table = table_html(["model", "pose (q1, q2)", "mode", "ours [Hz]", "MuJoCo linearised [Hz]",
                             "MuJoCo free vibration [Hz]"], freq_rows,
                            "Undamped natural frequencies (the free-vibration runs have MuJoCo's dampers removed)")
    verdict = ("every comparison is within its tolerance" if report.passed
               else "<strong>some comparisons exceed their tolerance</strong> (marked NO)")
    html = f"""
<p>The paper checks its derived kinematic equations against a MATLAB Simscape Multibody model and reports
agreement (Figs 9&ndash;11 and conclusion 5 of [1]), but shows only overlaid curves, without an error measure,
and checks neither the mass matrix nor the vibration model.  Here MuJoCo, an independent multibody engine,
plays Simscape's role on models exported by <code>scaralab export-mjcf</code>
(mapping in <code>docs/models.md</code>, &ldquo;MuJoCo models&rdquo;), and every comparison carries its error
and a stated tolerance. For {escape(robot.name)}: {verdict}.</p>
<h3>Kinematics along a trajectory (counterparts of Figs 9&ndash;11)</h3>
<p>The trajectory ({escape(str(report.kinematics.name))}) is converted to joint histories by our inverse
kinematics, joint rates and accelerations
(<code>scaralab.kinematics.trajectory</code>); MuJoCo receives <code>qpos</code>, <code>qvel</code>, <code>qacc</code>
(shoulder, elbow and quill) and returns the tool-site position, velocity and acceleration and the link
angles, rates and accelerations. {_agreement(report.kinematics.errors, "The curves coincide")}</p>
{{{{figure:verify_kinematics}}}}
<h3>Mass matrix and vibration models</h3>
<p>The horizontal arm's M(q) (<code>scaralab.models.rigid_arm</code>) against MuJoCo's <code>mj_fullM</code> at random
poses: {_agreement(report.mass_matrix.errors, "they are equal")} MuJoCo's continuous-time linearisation (central differences of <code>qacc</code>) reproduces the
mass, stiffness and damping matrices and the natural frequencies of the flexible-joint model at several poses
(and of its 4-DOF two-inertia version, with the drives as rotors, gear tendons and servo springs), of the
paper's model (eqs 13&ndash;27 as corrected; the MJCF is the hanging double pendulum that the paper's energies
describe) and of the physically consistent pendulum; free-vibration simulations (RK4) confirm the frequencies
through the FFT peak, and a harmonic tool-point force F0&nbsp;sin(&omega;t) confirms the damped frequency
response of the flexible-joint arm (figure) and of the paper's model under its own load, F0 horizontal at the
free end of link 2 (table), at half, at and at twice the first natural frequency. The paper's model is
undamped; for the forced check the same hinge damping is added to MuJoCo's joints and to our C.</p>
{{{{figure:verify_frequencies}}}}
{{{{figure:verify_forced}}}}
{table}
{freq_table}
<h3>Conclusion 5 of [1], revisited</h3>
<p>&ldquo;An agreement between the results for derived equation and the MATLAB software is certainly
obtained&rdquo; holds for the kinematics, once the equations are the corrected ones: the closed-form
kinematics agree with an independent multibody engine to round-off{"" if report.kinematics.passed else
" &mdash; <strong>not for this robot: see the table</strong>"}.  Such agreement is, however, a check of
consistency, not of the model: the engine integrates whatever system it is given. MuJoCo reproduces the paper's
vibration model exactly, which shows that its energies (eqs 13&ndash;16) describe a vertical double pendulum
with rotary inertias m<sub>i</sub>L<sub>i</sub>&sup2; and gravity in the plane of motion &mdash; not the
horizontal SCARA arm of Table 1, whose vibration is governed by joint compliance (the flexible-joint model,
verified here in the same way).</p>
"""
    summary = {"passed": report.passed, "rows": [r.to_dict() for r in report.rows],
               "frequencies": [{k: v for k, v in f.to_dict().items() if k != "errors"} for f in report.frequencies]}
    flex = report.frequencies[0]
    figures = {
        "verify_kinematics": report.kinematics.plot(quantity="overview"),
        "verify_frequencies": flex.plot(),
        "verify_forced": report.forced[0].plot(),
    }
    captions = {
        "verify_kinematics": "Counterparts of Figs. 9-11 of [1]: our kinematics against MuJoCo along the trajectory "
                             "(tool-site position, velocity, acceleration and link rates) and their differences.",
        "verify_frequencies": "Natural frequencies [Hz] of the flexible-joint model at several poses: ours, MuJoCo's "
                              "linearisation and MuJoCo's free-vibration FFT peak.",
        "verify_forced": "Damped forced response of the flexible-joint arm to a harmonic tool-point force: our "
                         "frequency response against MuJoCo's simulated steady state.",
    }
    return Section(title="Derived equations vs multibody engine", html=html, figures=figures, captions=captions,
                   data={"verification.csv": report.to_csv(), "verification.json": strict_dumps(json.loads(json.dumps(summary, default=_plain)))},
                   summary={"verification_passed": bool(report.passed), "comparison_count": len(report.rows)})
