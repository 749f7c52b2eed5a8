"""Report section: "Flexible links and quill" — rigid-link against flexible-link modes over q2."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from scaralab.report import ReportOptions, Section, escape, table_html
from scaralab.models.flexible_link import flexible_link_modes, pose_model, reduction_convergence
from scaralab.models.registry import build_system, ModelOptions
from scaralab.plotting.flexible_link import plot_link_lowering
from scaralab.models.eigen import eigh_batched, natural_frequencies_hz
from scaralab.vibration.modal import modal_analysis
from scaralab.vibration.pose_maps import pose_frequencies_hz

__all__ = ["flexible_link_section", "link_lowering"]

_TITLE = "Flexible links and quill"
_POSES_DEG = (0.0, 45.0, 90.0, 135.0, 180.0)


def _has_bending(robot: Any) -> bool:
    return any(x is not None for x in (robot.link1.bending_stiffness, robot.link2.bending_stiffness,
                                       robot.quill.bending_stiffness))


def link_lowering(robot: Any, q2: Any, z: float) -> dict:
    """The two natural frequencies of the rigid-link arm (``flexible-joint``) and of the flexible-link arm at
    elbow angles ``q2`` [rad].

    The flexible-link arm is the rigid-link one with constraints released, so by Rayleigh's
    theorem of constraint its j-th natural frequency is never above the rigid-link j-th one:
    ``lowering`` = 1 - f_flexible / f_rigid >= 0 (tested).

    Parameters
    ----------
    robot : Scara
    q2 : array_like, shape (P,)
        Elbow angles [rad].
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    dict
        ``rigid_hz`` (P, 2), ``flexible_hz`` (P, 2), ``lowering`` (P, 2) and ``modes``, the
        :class:`~scaralab.models.flexible_link.FlexibleLinkModes` of each pose.
    """
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    rigid, flex, modes = [], [], []
    for q in q2:
        opts = ModelOptions(q2=float(q), z=z)
        rigid.append(modal_analysis(build_system(robot, "flexible-joint", opts)).freq_hz[:2])
        res = flexible_link_modes(build_system(robot, "flexible-link", opts))
        flex.append(res.natural_frequencies_hz[:2])
        modes.append(res)
    rigid, flex = np.array(rigid), np.array(flex)
    return {"rigid_hz": rigid, "flexible_hz": flex, "lowering": 1.0 - flex / rigid, "modes": modes}


def flexible_link_section(robot: Any, options: ReportOptions) -> Section:
    """Rigid-link against flexible-link modes over q2, how much the links lower each mode, participation.

    Parameters
    ----------
    robot : Scara
        The robot; without any ``bending_stiffness`` [N m^2] (links or quill) the section only says
        that every link is rigid.
    options : ReportOptions
        ``quick`` selects a coarser q2 grid.

    Returns
    -------
    Section
        The HTML body, its figures, data files and summary.
    """
    if not _has_bending(robot):
        body = ("<p>The robot file gives no <code>bending_stiffness</code> in <code>[link1]</code>, "
                "<code>[link2]</code> or <code>[quill]</code>: every link is rigid, and the "
                "<code>flexible-link</code> model is the <code>flexible-joint</code> model of the previous "
                "section exactly. Add the flexural rigidity EI [N m&sup2;] of the links and the quill to "
                "compare (see <code>docs/models.md</code>, section \"Flexible-link model\").</p>")
        return Section(title=_TITLE, html=body, summary={"bending_stiffness_given": False})

    lo, hi = robot.limits.q2
    z = -robot.quill.stroke  # the longest quill: the lowest quill modes
    poses = [d for d in _POSES_DEG if lo <= math.radians(d) <= hi] or [math.degrees(0.5 * (lo + hi))]
    low = link_lowering(robot, np.radians(poses), z)
    modes0 = low["modes"][0]
    rows = []
    for i, deg in enumerate(poses):
        res = low["modes"][i]
        dom = res.dominant()
        first = {k: next((float(f) for f, d in zip(res.natural_frequencies_hz, dom) if d == k), float("nan"))
                 for k in ("link1_bending", "link2_bending", "quill_bending")}
        rows.append([f"{deg:g}", *[float(v) for v in low["rigid_hz"][i]], *[float(v) for v in low["flexible_hz"][i]],
                     *[f"{100 * v:.2f}" for v in low["lowering"][i]],
                     *[("—" if not math.isfinite(v) else f"{v:.4g}") for v in first.values()]])
    header = ["q2 [deg]", "f1 rigid links [Hz]", "f2 rigid links [Hz]", "f1 flexible [Hz]", "f2 flexible [Hz]",
              "f1 lowered by [%]", "f2 lowered by [%]", "first link-1 mode [Hz]", "first link-2 mode [Hz]",
              "first quill mode [Hz]"]
    table = table_html(header, rows, f"Rigid-link (flexible-joint) and flexible-link modes, motors held, quill at "
                       f"z = {z:g} m (its longest free length)")
    # the q2 curves: one mesh and reduction for all poses (batched), quill at z = -stroke
    q2 = np.linspace(lo, hi, 37 if options.quick else 181)
    arm, rec = pose_model(robot, "flexible-link", z)
    lam, _ = eigh_batched(arm.stiffness_matrix, arm.mass_matrix(q2), vectors=False)
    flex_hz = natural_frequencies_hz(lam)[:, :arm.n_check]
    rigid_hz = pose_frequencies_hz(robot, q2, "flexible-joint")
    fig = plot_link_lowering(np.degrees(q2), rigid_hz, flex_hz,
                             title=f"Rigid-link (dashed) and flexible-link (solid) modes, z = {z:g} m")
    study = reduction_convergence(robot, "flexible-link", q2=math.radians(poses[min(2, len(poses) - 1)]), z=z,
                                  modes=(0, 1, 2, 3, 4, 6) if options.quick else (0, 1, 2, 3, 4, 6, 8, 12))
    ei = [robot.link1.bending_stiffness, robot.link2.bending_stiffness, robot.quill.bending_stiffness]
    ei_text = ", ".join(f"{nm} {('rigid' if v is None else f'{v:g} N m&sup2;')}"
                        for nm, v in zip(("link 1", "link 2", "quill"), ei))
    worst = int(np.argmax(low["lowering"][:, 0]))
    conv = modes0.convergence.to_dict() if modes0.convergence is not None else {}
    body = f"""
<p>The links and the quill bend (Euler&ndash;Bernoulli beams in the horizontal plane, inextensible; the quill a
vertical cantilever below link 2, bending both ways): EI = {ei_text}. Hermite beam elements, their number
chosen by the convergence rule ({escape(conv.get('rule', ''))}), and a Craig&ndash;Bampton reduction of each
beam; the rigid-body mass, centre of mass and inertia of every link are kept exactly by the mass rule of
<code>docs/models.md</code>. The joint springs and the payload are those of the previous section.</p>
{table}
<p>The flexible links and quill lower the first natural frequency by at most
<b>{100 * low['lowering'][worst, 0]:.2f} %</b> (at q2 = {poses[worst]:g}&deg;) and the second by at most
<b>{100 * np.max(low['lowering'][:, 1]):.2f} %</b> (the j-th frequency of the flexible arm is never above the
rigid arm's: releasing constraints only lowers frequencies). Where a quill mode falls below the rigid arm's
second mode, the second frequency is the quill's (see the participation); the last three columns give the
first mode dominated by each beam. Each mode's participation (strain-energy shares of link 1, link 2, quill
and joints) at q2 = {poses[0]:g}&deg;:</p>
{table_html(["mode", "f [Hz]", "link 1 [%]", "link 2 [%]", "quill [%]", "joints [%]"],
            [[j + 1, float(modes0.natural_frequencies_hz[j]), *[f"{100 * v:.1f}" for v in modes0.participation[j, :4]]]
             for j in range(modes0.natural_frequencies_hz.size)])}
{{{{figure:flexible_link_vs_q2}}}}
{{{{figure:flexible_link_modes}}}}
<p>The reduced model (a few fixed-interface modes per beam, for time simulations) converges to the full
finite-element model as modes are added:</p>
{{{{figure:flexible_link_reduction}}}}
"""
    figures = {"flexible_link_vs_q2": fig, "flexible_link_modes": modes0.plot(),
               "flexible_link_reduction": study.plot()}
    captions = {
        "flexible_link_vs_q2": f"Natural frequencies [Hz] against the elbow angle q2 [deg]: rigid links (dashed) and "
                               f"flexible links and quill (solid), quill at z = {z:g} m.",
        "flexible_link_modes": f"Mode shapes of the flexible-link arm at q2 = {poses[0]:g}°: the deformed links and "
                               "quill.",
        "flexible_link_reduction": "Convergence of the Craig-Bampton reduced model to the full finite-element model "
                                   "[Hz, relative error] as fixed-interface modes are added.",
    }
    data = {"flexible_link_lowering.json": json.dumps(
        {"q2_deg": list(poses), "z_m": z, "rigid_hz": low["rigid_hz"].tolist(),
         "flexible_hz": low["flexible_hz"].tolist(), "lowering": low["lowering"].tolist(),
         "convergence": conv}, indent=2)}
    return Section(title=_TITLE, html=body, figures=figures, data=data, captions=captions,
                   summary={"bending_stiffness_given": True,
                            "max_lowering_mode1": float(np.max(low["lowering"][:, 0])),
                            "max_lowering_mode2": float(np.max(low["lowering"][:, 1]))})
