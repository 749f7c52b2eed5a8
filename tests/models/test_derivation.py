"""The symbolic derivation of eqs. (13)-(27) and of the pendulum, against the numeric models and the print.

Tier 1 (symbolic derivation, exact): every assertion below is an exact sympy
identity or a float comparison to 1e-12 relative.
"""

import numpy as np
import sympy as sp

from scaralab.models.symbolic.paper import (
    check_printed_steps,
    coordinates,
    lagrange_equations,
    linearize_equations,
    paper_derivation,
    paper_energies,
    pendulum_derivation,
    printed_equations,
    t,
)
from scaralab.models.paper import _paper_matrices, _pendulum_matrices

G = 9.81


def test_lagrange_of_a_simple_pendulum():
    # closed form: m l^2 th'' + m g l sin th = Q -> M = m l^2, K = m g l
    m, l, g = sp.symbols("m l g", positive=True)  # noqa: E741 (the length, as in the closed form)
    (th,) = coordinates(1)
    kin = m * (l * sp.diff(th, t)) ** 2 / 2
    pot = -m * g * l * sp.cos(th)
    mm, cc, kk, qq = linearize_equations(lagrange_equations(kin, pot, [th]), [th])
    assert mm == sp.Matrix([[m * l**2]]) and kk == sp.Matrix([[m * g * l]])
    assert cc == sp.zeros(1, 1) and qq == sp.zeros(1, 1)


def test_paper_derivation_matches_numeric_model():
    d = paper_derivation()
    rng = np.random.default_rng(0)
    for m1, m2, l1, l2 in rng.uniform(0.2, 3.0, size=(5, 4)):
        num = d.numeric(m1=m1, m2=m2, L1=l1, L2=l2, g=G, F0=1.0)
        mass, stiff = _paper_matrices(m1, m2, l1, l2, G)
        np.testing.assert_allclose(num["mass_matrix"], mass, rtol=1e-12)
        np.testing.assert_allclose(num["stiffness_matrix"], stiff, rtol=1e-12)
        # generalized force of a horizontal tip force = tip_matrix^T [F0, 0] (virtual work)
        np.testing.assert_allclose(np.ravel(num["forces"]), np.array(num["tip_matrix"]).T @ [1.0, 0.0], rtol=1e-12)


def test_eq14_is_the_small_angle_form_of_the_exact_speed():
    exact = paper_derivation(exact_v2=True)
    small = paper_derivation()
    assert sp.simplify(exact.mass_matrix - small.mass_matrix) == sp.zeros(2, 2)
    assert sp.simplify(exact.stiffness_matrix - small.stiffness_matrix) == sp.zeros(2, 2)
    # but the energies differ away from theta2 = theta1 (eq 14 is not exact)
    kin_e, _, q, _ = paper_energies(exact_v2=True)
    kin_s, _, _, _ = paper_energies()
    diff = sp.simplify(kin_e - kin_s)
    assert diff != 0
    assert sp.simplify(diff.subs(q[1], q[0])) == 0


def test_printed_steps_against_the_derivation():
    checks = check_printed_steps()
    # eqs (17), (18), (19), (21), (22) and the stiffness of (27) follow from eqs (13)-(16)
    for key in ("17", "18", "19", "21", "22", "27K", "26 left side"):
        assert checks[key], key
    # errata: Q2 = F0 (a force, not a moment), eq (25) "θ̈" lacks its subscript 2,
    # M22 of eq (27) has L1 where L2 belongs, right side [0, F0] of eq (27)
    for key in ("23", "25", "27M", "27Q"):
        assert not checks[key], key
    assert checks["25 with θ̈→θ̈2"]


def test_printed_m22_is_invisible_with_equal_lengths():
    p = printed_equations()
    d = paper_derivation()
    s = d.symbols
    diff = sp.simplify(p["27M"] - d.mass_matrix)
    assert diff[0, 0] == 0 and diff[0, 1] == 0
    assert sp.factor(diff[1, 1]) == sp.factor(sp.Rational(5, 4) * s["m2"] * (s["L1"] ** 2 - s["L2"] ** 2))
    assert diff.subs(s["L2"], s["L1"]) == sp.zeros(2, 2)


def test_printed_mass_matrix_can_be_indefinite():
    # det of the derived M is m2 L1^2 L2^2 (25 m1 + 16 m2)/16 > 0 always; the printed one changes sign
    # at L2^2 / L1^2 = (25 m1 + 20 m2) / (4 m2)
    d = paper_derivation()
    s = d.symbols
    m1, m2, l1, l2 = s["m1"], s["m2"], s["L1"], s["L2"]
    assert sp.factor(d.mass_matrix.det() - m2 * l1**2 * l2**2 * (25 * m1 + 16 * m2) / 16) == 0
    det_p = sp.factor(printed_equations()["27M"].det())
    assert sp.simplify(det_p - m2 * l1**2 * (25 * m1 * l1**2 + 20 * m2 * l1**2 - 4 * m2 * l2**2) / 16) == 0


def test_printed_forcing_has_wrong_units():
    # Q2 = F0 [N] as printed; the virtual work gives F0 * L2 [N m]: the ratio is a length
    d = paper_derivation()
    s = d.symbols
    assert sp.simplify(d.forces[1] / s["F0"]) == s["L2"]
    assert printed_equations()["27Q"][1] == s["F0"]
    assert d.forces[0] == s["F0"] * s["L1"]  # the printed Q1 = 0 misses this moment too


def test_paper_energies_are_a_pendulum_with_twelve_times_the_rod_inertia():
    # eq (13) = hanging double pendulum with lc = L/2 and rotary inertia I_i = m_i L_i^2 about the centre
    paper = paper_derivation(exact_v2=True)
    pend = pendulum_derivation()
    s, ps = paper.symbols, pend.symbols
    subs = {
        ps["m1"]: s["m1"],
        ps["m2"]: s["m2"],
        ps["L1"]: s["L1"],
        ps["L2"]: s["L2"],
        ps["g"]: s["g"],
        ps["lc1"]: s["L1"] / 2,
        ps["lc2"]: s["L2"] / 2,
        ps["I1"]: s["m1"] * s["L1"] ** 2,
        ps["I2"]: s["m2"] * s["L2"] ** 2,
        ps["mt"]: 0,
        ps["mp"]: 0,
        ps["e"]: 0,
        ps["It"]: 0,
    }
    # the coordinates are the same functions theta1(t), theta2(t)
    assert sp.simplify(pend.kinetic.subs(subs) - paper.kinetic) == 0
    v_pend = pend.potential.subs(subs)
    v_paper = paper.potential
    # potentials agree up to a constant (the paper's zero is the hanging position)
    assert sp.simplify(sp.diff(v_pend - v_paper, paper.q[0])) == 0
    assert sp.simplify(sp.diff(v_pend - v_paper, paper.q[1])) == 0


def test_pendulum_derivation_matches_numeric_model():
    d = pendulum_derivation()
    rng = np.random.default_rng(1)
    for _ in range(4):
        m1, m2, l1, l2 = rng.uniform(0.3, 2.0, 4)
        lc1, lc2 = rng.uniform(0.1, 0.9) * l1, rng.uniform(0.1, 0.9) * l2
        i1, i2, mt, mp, e, it = rng.uniform(0.0, 0.5, 6)
        num = d.numeric(
            m1=m1, m2=m2, L1=l1, L2=l2, lc1=lc1, lc2=lc2, I1=i1, I2=i2, mt=mt, mp=mp, e=e, It=it, g=G, F0=1.0
        )
        mass, stiff = _pendulum_matrices(m1, m2, l1, lc1, lc2, i1, i2, G, [(mt, l2), (mp, l2 + e)], it)
        np.testing.assert_allclose(num["mass_matrix"], mass, rtol=1e-12)
        np.testing.assert_allclose(num["stiffness_matrix"], stiff, rtol=1e-12)
        np.testing.assert_allclose(num["tip_matrix"], [[l1, l2], [0.0, 0.0]], rtol=1e-12)


def test_latex_for_the_report():
    tex = paper_derivation().latex()
    assert tex["M"].startswith("M = \\begin{bmatrix}")
    assert "\\frac{5 L_{2}^{2} m_{2}}{4}" in tex["M"]
    assert "F_{0} L_{2}" in tex["Q"]
    assert "\\cos" in tex["V"]
