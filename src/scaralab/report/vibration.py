"""Report section: vibration of the paper's model (§3-4, Fig. 12 and conclusions 1-3 of [1]).

The derivation of eq. (27) from the energies, its errata, the eigen table,
the Fig. 12 mode shapes, the time response of eqs. (31)-(36), the frequency
response, a parameter study, a resonance check and a random-vibration
example, for the report's robot (Table 1 by default).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure".
"""

from __future__ import annotations

import dataclasses

import numpy as np

from scaralab.plotting.labels import human_label
from scaralab.report import ReportOptions, Section, escape, table_html
from scaralab.errors import InvalidSystemError
from scaralab.models.loads import generalized_force
from scaralab.models.registry import build_system, ModelOptions
from scaralab.plotting.layout import new_axes
from scaralab.plotting.vibration import plot_frequency_response
from scaralab.vibration.damping import apply_damping, damping_of
from scaralab.vibration.frf import frequency_grid, frequency_response
from scaralab.vibration.modal import modal_analysis
from scaralab.vibration.random_vibration import random_response, white_noise
from scaralab.vibration.resonance import MARGIN_DEFINITION, resonance_check
from scaralab.vibration.sweeps import parameter_sweep
from scaralab.vibration.time_response import (DEFAULT_EXCITATION_FRACTION, free_response, harmonic_response,
                                              reference_response)

__all__ = ["vibration_section"]

_ERRATA = [
    ("Eq. (13)", "The 2nd and 4th terms ½m₁(L₁θ̇₁)², ½m₂(L₂θ̇₂)² act as rotary inertias m_iL_i² about the centres of "
     "mass: 12× a uniform rod's m L²/12 (Table 1: 0.083 kg m²). Kept as written in the paper model; the pendulum "
     "model uses Table 1's inertias."),
    ("Eq. (14)", "v₂² = (L₁θ̇₁ + ½L₂θ̇₂)² is the small-angle form (θ₂ − θ₁ ≈ 0) of the exact "
     "L₁²θ̇₁² + ¼L₂²θ̇₂² + L₁L₂θ̇₁θ̇₂cos(θ₂ − θ₁); both linearise to the same M."),
    ("Eq. (16)", "The potential energy is gravity acting in the plane of motion, θ from the downward vertical: "
     "the energies describe a double pendulum hanging in a vertical plane, not a horizontal SCARA."),
    ("Eq. (23), (27)", "Q₂ = F₀ puts a force [N] where the generalized force of an angle [N m] belongs, and Q₁ = 0 "
     "drops the moment about joint 1. Virtual work of a horizontal force F₀ at the free end of link 2 gives "
     "Q = Jᵀ F = [F₀L₁cos θ₁, F₀L₂cos θ₂] ≈ [F₀L₁, F₀L₂]."),
    ("Eq. (25)", "θ̈ lacks its subscript: it is θ̈₂."),
    ("Eq. (27)", "M₂₂ is printed (5/4)m₂L₁²; eq. (21) and the derivation give (5/4)m₂L₂² (invisible with "
     "Table 1's L₁ = L₂). The printed M is even indefinite (negative kinetic energy) when "
     "(L₂/L₁)² > (25m₁ + 20m₂)/(4m₂), e.g. L₂ > 3.35 L₁ for Table 1's masses."),
    ("§3", "\"The uncoupled equations of motion\": eqs. (25)-(26) are coupled through M₁₂ = ½m₂L₁L₂."),
    ("Eq. (29)", "The eigenvalues λ of D = M⁻¹K are ω² [rad²/s²], not the natural frequencies."),
    ("Eq. (31)", "The forcing is written {f₀, 0} (on θ₁), contradicting eq. (27)'s {0, F₀}."),
    ("Eqs. (32)-(36)", "Only the homogeneous solution is given. With the zero initial conditions (35)-(36) it is "
     "identically zero, so the procedure yields no forced response; the complete solution adds the particular "
     "solution X sin Ωt, X = (K − Ω²M)⁻¹F₀, and the ICs fix the homogeneous constants."),
    ("§4", "\"equation's (42, 43)\" do not exist: eqs. (33)-(34) are meant."),
    ("Nomenclature", "[K] in N/m and [M] in kg: for angle coordinates they are N m/rad and kg m²; L_i is given "
     "in mm while Table 1 is in m; θ_i in degrees while the small-angle model needs radians."),
]


def _validity_html(validity) -> str:
    """The small-motion verdict of a linear result: a warning paragraph when it is outside (docs/models.md)."""
    if validity.ok:
        return f"<p>Linear validity: {escape(validity.describe())}.</p>"
    return f"<p class='erratum'><strong>Outside the linear model's validity:</strong> {escape(validity.describe())}.</p>"


def _math(*parts: str) -> str:
    """One displayed equation as MathML (rendered by the browser: no network, no JavaScript), in a wrapper that
    scrolls sideways when it is wider than the column."""
    return f"<div class='eq'><math display='block'><mrow>{''.join(parts)}</mrow></math></div>"


def derivation_mathml(d) -> dict[str, str]:
    """Presentation MathML of T, V, the equation of motion, M, K, Q and the tip map of a derivation.

    Parameters
    ----------
    d : scaralab.models.symbolic.paper.Derivation
        The derivation (:func:`scaralab.models.symbolic.paper.paper_derivation`).

    Returns
    -------
    dict
        ``T``, ``V``, ``eom``, ``M``, ``K``, ``Q``, ``tip`` -> ``<div class='eq'><math>...</math></div>``.
    """
    import sympy as sp  # local: heavy (sympy)
    from sympy.printing.mathml import mathml  # local: heavy (sympy)

    from scaralab.models.symbolic.paper import t  # local: heavy (sympy)

    n = len(d.q)
    dots = {sp.diff(qi, t): sp.Symbol(f"θ\u0307_{i + 1}") for i, qi in enumerate(d.q)}
    plain = {qi: sp.Symbol(f"theta_{i + 1}") for i, qi in enumerate(d.q)}

    def mm(expr) -> str:
        return mathml(expr, printer="presentation", mat_delim="[")

    def lhs(name: str) -> str:
        return mm(sp.Symbol(name)) + "<mo>=</mo>"

    theta = sp.Matrix([sp.Symbol(f"theta_{i + 1}") for i in range(n)])
    return {
        "T": _math(lhs("T"), mm(d.kinetic.subs(dots).subs(plain))),
        "V": _math(lhs("V"), mm(d.potential.subs(plain))),
        "eom": _math("<mi>M</mi><mover><mi>θ</mi><mo>¨</mo></mover><mo>+</mo><mi>K</mi><mi>θ</mi><mo>=</mo><mi>Q</mi>"
                     "<mo>,</mo><mspace width='1em'/><mi>θ</mi><mo>=</mo>", mm(theta)),
        "M": _math(lhs("M"), mm(d.mass_matrix)),
        "K": _math(lhs("K"), mm(d.stiffness_matrix)),
        "Q": _math(lhs("Q"), mm(d.forces)),
        "tip": _math(lhs("T_tip"), mm(d.tip_matrix)),
    }


def vibration_section(robot, options: ReportOptions) -> Section:
    """The section "Vibration of the paper's model" for ``robot``: eqs (13)-(36) and Fig 12 of [1].

    The sympy derivation with every printed step of eqs (17)-(27) checked, the
    eigen table (eqs (28)-(30)), the mode shapes (Fig 12), the time response
    (eqs (31)-(36)), the frequency response, the m2 sweep, the resonance check and
    random vibration, for the corrected, the printed (when its M is positive
    definite) and the pendulum models.

    Parameters
    ----------
    robot : Scara
        The robot the report is about.
    options : ReportOptions
        ``quick``: coarser frequency and parameter grids and shorter simulations.

    Returns
    -------
    Section
        Title "Vibration of the paper's model"; figures ``vibration_fig12_modes``, ``vibration_time_response``, ``vibration_frf``, ``vibration_sweep_m2``, ``vibration_interference``, ``vibration_random``; data files ``vibration_modes.csv``, ``vibration_sweep_m2.csv``.
    """
    from scaralab.models.symbolic.paper import check_printed_steps, paper_derivation  # local: heavy (sympy)

    quick = options.quick
    paper = build_system(robot, "paper")
    try:
        printed = build_system(robot, "paper", ModelOptions(printed=True))
        printed_note = ""
    except InvalidSystemError as exc:  # eq. (27)'s printed M is indefinite for a long link 2 (erratum V1)
        printed = None
        printed_note = f" Eq. (27) as printed has no modes for this robot: {exc}."
    pend = build_system(robot, "pendulum")
    figures: dict = {}
    data: dict = {}
    html: list[str] = []
    captions: dict = {}
    interactive: dict = {}
    if not options.static:
        from scaralab.plotting import interactive as ia  # local: heavy (plotly); plotly: only for the interactive page

    html.append(
        "<p><strong>What the paper's energies describe.</strong> Eqs. (13)-(16) of [1] are the energies of a "
        "double pendulum hanging in a <em>vertical</em> plane (gravity in the plane of motion; θ₁, θ₂ the absolute "
        "link angles from the downward vertical, small angles) &mdash; a SCARA turned on its side. Link i is a "
        "point mass at L_i/2 with a rotary inertia m_iL_i² about it, twelve times a uniform rod's. A real SCARA "
        "moves in a horizontal plane where gravity does no work on the two rotary joints; its vibration comes "
        "from joint and drive compliance (the flexible-joint models). The <code>paper</code> model keeps the "
        "energies as written and corrects the algebra between them and eq. (27); the <code>pendulum</code> model "
        "is the same hanging arm with Table 1's centres of mass and inertias (and any quill, tool and payload).</p>")

    # -- derivation ------------------------------------------------------------------------------
    d = paper_derivation()
    eq = derivation_mathml(d)
    html.append("<h3>Derivation (sympy, Lagrange's equation eq. (24))</h3>")
    html.append("<p>Kinetic energy, eqs. (13)-(15), and potential energy, eq. (16):</p>" + eq["T"] + eq["V"])
    html.append("<p>Linearised about θ = 0, with the generalized forces of a horizontal force F₀ at the free end of "
                "link 2 by virtual work (Q = Jᵀ F) and the tip deflection map:</p>"
                + "".join(eq[k] for k in ("eom", "M", "K", "Q", "tip")))
    checks = check_printed_steps()
    labels = {"17": "eq. (17) d/dt ∂T/∂θ̇₁", "18": "eq. (18) ∂V/∂θ₁", "19": "eq. (19) ∂V/∂θ₁, small angle",
              "21": "eq. (21) d/dt ∂T/∂θ̇₂", "22": "eq. (22) ∂V/∂θ₂", "23": "eq. (23) Q₂ = F₀",
              "25": "eq. (25) as printed (θ̈)", "25 with θ̈→θ̈2": "eq. (25) with θ̈ read as θ̈₂",
              "26 left side": "eq. (26) left side", "27M": "eq. (27) mass matrix", "27K": "eq. (27) stiffness matrix",
              "27Q": "eq. (27) right side [0, F₀]"}
    html.append(table_html(["printed step", "equals the derivation?"],
                           [[labels[k], "yes" if v else "NO (erratum)"] for k, v in checks.items()],
                           "Every printed step of eqs. (17)-(27) checked symbolically"))
    html.append("<h3>Errata of §3-4</h3><div class='erratum'><ul>"
                + "".join(f"<li><strong>{escape(w)}</strong>: {escape(t)}</li>" for w, t in _ERRATA)
                + "</ul>Proofs: <code>docs/errata.md</code>, tests in <code>tests/test_derivation.py</code>.</div>")

    # -- eigen table -----------------------------------------------------------------------------
    modal = {nm: modal_analysis(s) for nm, s in (("paper (corrected)", paper), ("paper as printed, eq. (27)", printed),
                                                  ("pendulum (Table 1 inertias)", pend)) if s is not None}
    rows = []
    for nm, r in modal.items():
        for j in range(r.system.n):
            rows.append([nm, j + 1, float(r.natural_frequencies[j]), float(r.freq_hz[j]),
                         ", ".join(f"{x:.5g}" for x in r.mode_shapes[:, j])])
    html.append("<h3>Natural frequencies and mode shapes (eqs. (28)-(30))</h3>")
    html.append("<p>The paper prints no frequency values; the printed-model rows are what eq. (27) as printed gives "
                f"for this robot. M (corrected) = {escape(np.round(paper.mass_matrix, 6).tolist())} kg m², "
                f"K = {escape(np.round(paper.stiffness_matrix, 6).tolist())} N m/rad. Both eigen routes agree: "
                f"eigh(K, M) and D = M⁻¹K differ by "
                f"{np.abs(modal['paper (corrected)'].eigenvalues - modal['paper (corrected)'].eigenvalues_dynamic).max():.1e} rad²/s²."
                f"{escape(printed_note)}</p>")
    html.append(table_html(["model", "mode", "ω [rad/s]", "f [Hz]", "mode shape (θ₁, θ₂), first = 1"], rows,
                           "Eigen table"))
    data["vibration_modes.csv"] = "model,mode,omega_rad_s,freq_hz,shape\n" + "\n".join(
        f"{r[0]},{r[1]},{r[2]:.10g},{r[3]:.10g},\"{r[4]}\"" for r in rows) + "\n"
    if abs(robot.link1.length - robot.link2.length) < 1e-12:
        alt = robot.replace_path("link2", dataclasses.replace(robot.link2, length=0.6 * robot.link2.length,
                                                              com=0.6 * robot.link2.com))
        fa = modal_analysis(build_system(alt, "paper")).freq_hz
        fb = modal_analysis(build_system(alt, "paper", ModelOptions(printed=True))).freq_hz
        html.append(f"<p>With L₁ = L₂ the M₂₂ erratum is invisible. For L₂ = 0.6 L₁ the corrected model gives "
                    f"f = {fa[0]:.4g}, {fa[1]:.4g} Hz, the printed one {fb[0]:.4g}, {fb[1]:.4g} Hz.</p>")

    fig, axes = new_axes(None, nrows=2, ncols=paper.n, figsize=(3.6 * paper.n, 8.4))
    modal["paper (corrected)"].plot(axes[0])
    modal["pendulum (Table 1 inertias)"].plot(axes[1])
    figures["vibration_fig12_modes"] = fig
    html.append("{{figure:vibration_fig12_modes}}")
    if options.static:
        captions["vibration_fig12_modes"] = (
            "Fig. 12 of [1] redrawn: each mode as the deformed arm (solid and dotted: ± half a cycle) over the "
            "undeformed hanging arm; top the paper model, bottom the pendulum.")
    else:
        captions["vibration_fig12_modes"] = (
            "Fig. 12 of [1], animated: each mode's motion of the arm hanging in its vertical plane (grey: at rest; "
            f"amplitude exaggerated to {100 * ia.MODE_AMPLITUDE:g} % of the reach), the paper model and the "
            "pendulum. Press play; the slider steps through one period.")
        modes_shown = [("paper", modal["paper (corrected)"]), ("pendulum", modal["pendulum (Table 1 inertias)"])]
        interactive["vibration_fig12_modes"] = lambda: ia.mode_animation_figure(modes_shown)

    # -- time response ---------------------------------------------------------------------------
    f1 = float(modal["paper (corrected)"].freq_hz[0])
    w = 2 * np.pi * DEFAULT_EXCITATION_FRACTION * f1
    t = np.linspace(0.0, 20.0 if quick else 40.0, 801 if quick else 2001)
    fvec = generalized_force(paper, 1.0)
    resp = harmonic_response(paper, t, fvec, w)
    homog = free_response(paper, t)
    ref = reference_response(paper, t, lambda tau: fvec * np.sin(w * tau))
    figures["vibration_time_response"] = resp.plot()
    html.append("<h3>Time response (eqs. (31)-(36))</h3>"
                f"<p>F₀ = 1 N at the free end of link 2, Ω = 0.8 ω₁ = {w:.4g} rad/s, zero initial conditions "
                "(eqs. (35)-(36)). The paper's homogeneous solution (32)-(34) with these conditions is identically "
                f"zero (max |θ| = {np.abs(homog.q).max():.1g} rad); the complete solution below adds the particular "
                "solution X sin Ωt, X = (K − Ω²M)⁻¹Q, and the free terms the ICs demand. Closed form against "
                f"solve_ivp: max difference {np.abs(resp.q - ref.q).max():.2e} rad. Largest tip deflection "
                f"{1e3 * np.abs(resp.tip[:, 0]).max():.4g} mm (linear model).</p>"
                + _validity_html(resp.linear_validity) + "{{figure:vibration_time_response}}")
    captions["vibration_time_response"] = (
        "Complete forced response of eqs. (31)-(36) of [1] (corrected): joint angles [deg] and the horizontal tip "
        "deflection [mm] against time, F₀ = 1 N at 0.8 ω₁ from rest.")
    if not options.static:
        interactive["vibration_time_response"] = lambda: ia.time_response_figure(resp)

    # -- frequency response ----------------------------------------------------------------------
    damped = apply_damping(paper, required=True)  # the paper's model is undamped: the library default
    damping_text = escape(damping_of(damped).describe())
    grid = frequency_grid(damped, 300 if quick else 1200)
    corr = frequency_response(damped, grid, generalized_force(damped, 1.0), "Q = Jᵀ F (corrected)")
    prn = frequency_response(damped, grid, generalized_force(damped, 1.0, printed=True), "Q = [0, F0] (printed)")
    figures["vibration_frf"] = plot_frequency_response(corr, others=(prn,))
    peaks = corr.peaks_hz()
    html.append("<h3>Frequency response</h3><p>Steady-state amplitude of each angle and of the tip (the "
                f"\"accumulated deflection at the free end\") for F₀ = 1 N, damping {damping_text} (the paper has "
                "none; undamped amplitudes are infinite at resonance). Dashed: the tip under the printed forcing "
                f"[0, F₀]. Tip resonance peaks at {', '.join(f'{p:.4g}' for p in peaks['tip_x'])} Hz; static tip "
                f"deflection {1e3 * abs(corr.tip[0, 0]):.4g} mm (K⁻¹Q).</p>"
                + _validity_html(corr.linear_validity) + "{{figure:vibration_frf}}")
    captions["vibration_frf"] = (
        "Frequency response of the paper's model (corrected forcing Q = Jᵀ F; dashed: the printed [0, F₀]): "
        "amplitude of each angle [deg] and of the tip [mm] (log), and phase unwrapped [deg]; dotted: the natural "
        "frequencies.")
    if not options.static:
        interactive["vibration_frf"] = lambda: ia.frequency_response_figure(corr, others=(prn,))

    # -- parameter study -------------------------------------------------------------------------
    values = np.linspace(0.2, 3.0, 8 if quick else 15)
    sweep = parameter_sweep(robot, "link2.mass", values, "paper")
    sweep_p = parameter_sweep(robot, "link2.mass", values, "pendulum")
    figures["vibration_sweep_m2"] = sweep.plot()
    sweep_p.plot(figures["vibration_sweep_m2"].axes[0])
    ax = figures["vibration_sweep_m2"].axes[0]
    n_modes = paper.n
    for k, line in enumerate(ax.get_lines()):
        kind = "paper" if k < n_modes else "pendulum"
        line.set_label(f"{kind} mode {k % n_modes + 1}")
        if k >= n_modes:
            line.set_linestyle("--")
    ax.legend()
    ax.set_title("Parameter study: m₂ (solid: paper model, dashed: pendulum)")
    captions["vibration_sweep_m2"] = ("Conclusion 1 of [1]: natural frequencies [Hz] against the link 2 mass "
                                      "[kg], paper model (solid) and pendulum (dashed).")
    html.append("<h3>Parameter study (conclusion 1)</h3>"
                + table_html([human_label(h) for h in sweep.header()], [[round(x, 6) for x in r] for r in sweep.rows()],
                             "Paper model: natural frequencies and mode shapes against m₂")
                + "{{figure:vibration_sweep_m2}}")
    data["vibration_sweep_m2.csv"] = sweep.to_csv()

    # -- resonance -------------------------------------------------------------------------------
    cycle = 0.15
    res = resonance_check(modal["paper (corrected)"], [cycle], harmonics=5)
    figures["vibration_interference"] = res.plot()
    html.append("<h3>Resonance check (conclusion 2)</h3>"
                f"<p>Example: a pick-and-place cycle at {cycle:g} Hz and its first 5 harmonics against the natural "
                f"frequencies, band ±{100 * res.band:.0f} %. {escape(MARGIN_DEFINITION)}.</p>"
                + table_html(["mode", "f_n [Hz]", "nearest h·f_e [Hz]", "h", "margin [%]", "side", "status"],
                             [[c["mode"], c["natural_frequency_hz"], c["exciting_frequency_hz"], c["harmonic"],
                               100 * c["margin"], c["side"], c["status"]]
                              for c in res.closest()], "Separation margins")
                + "{{figure:vibration_interference}}")
    captions["vibration_interference"] = (
        f"Interference diagram (conclusion 2 of [1]): the natural frequencies with their ±{100 * res.band:.0f} % "
        "bands against the harmonics of the example cycle rate; crosses mark harmonics inside a band.")
    resonance_status = ("clear (no harmonic of the example cycle inside a band)" if res.ok else
                        "an excitation inside a band")

    # -- random vibration ------------------------------------------------------------------------
    rv = random_response(damped, white_noise(0.01), generalized_force(damped, 1.0), points=800 if quick else 4000)
    figures["vibration_random"] = rv.plot()
    rows = [[nm, float(rv.rms[i]), float(rv.lyapunov_rms[i])] for i, nm in enumerate(damped.dof_names)]
    rows.append(["tip x [m]", float(rv.tip_rms[0]), float(rv.lyapunov_tip_rms[0])])
    html.append("<h3>Random vibration (conclusion 3)</h3><p>A white horizontal tip force, one-sided PSD 0.01 N²/Hz, "
                f"damping {damping_text}: RMS by integrating S_yy = H S_FF Hᴴ, cross-checked by the Lyapunov "
                "equation.</p>" + _validity_html(rv.linear_validity)
                + table_html(["response", "RMS (spectral) [rad or m]", "RMS (Lyapunov)"], rows, "RMS response")
                + "{{figure:vibration_random}}")
    captions["vibration_random"] = ("Random vibration (conclusion 3 of [1]): force PSD [N²/Hz] and the response "
                                    "PSDs of the angles [deg²/Hz] and the tip [mm²/Hz], log-log, with their RMS.")

    return Section(title="Vibration of the paper's model", html="\n".join(html), figures=figures, data=data,
                   captions=captions, interactive=interactive,
                   summary={"resonance_status": resonance_status,
                            "paper_natural_frequencies_hz": [float(f) for f in modal["paper (corrected)"].freq_hz],
                            "pendulum_natural_frequencies_hz": [float(f) for f in
                                                                modal["pendulum (Table 1 inertias)"].freq_hz]})
