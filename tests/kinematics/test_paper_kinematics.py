"""The paper's eqs (1)-(12): symbolic derivation (sympy), printed-vs-corrected proofs of each
erratum (named in docs/errata.md), and agreement with the closed-form kinematics module."""

import math
import warnings

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.kinematics import closed_form as kin
from scaralab.kinematics import paper as pk
from scaralab.errors import JointLimitError, SingularPoseError, UnreachableError
from scaralab.robot import JointLimits, Scara

ROBOT = Scara.paper()
UNEQUAL = (1.0, 0.7)

a, b, c, d, t = sp.symbols("a b c d t", real=True)
th1, th2 = sp.symbols("theta1 theta2", real=True)


def _half_angle_numerator(k_expr, coeffs):
    """Numerator of d cos(theta) + c sin(theta) - K with t = tan(theta/2), minus A t^2 + B t + C."""
    lhs = d * (1 - t**2) + 2 * c * t - k_expr * (1 + t**2)  # times (1 + t^2)
    A, B, C = coeffs
    return sp.expand(-lhs - (A * t**2 + B * t + C))


def test_eq3_theta1_coefficients_derived():
    # b^2 = |d + jc - a e^{j theta1}|^2  =>  d cos theta1 + c sin theta1 = K1
    elim = sp.expand((d - a * sp.cos(th1)) ** 2 + (c - a * sp.sin(th1)) ** 2 - b**2)
    k1 = (a**2 - b**2 + c**2 + d**2) / (2 * a)
    assert sp.simplify(elim - (-2 * a) * (d * sp.cos(th1) + c * sp.sin(th1) - k1)) == 0
    P, Q, R = k1 + d, -2 * c, k1 - d  # eq (3) as printed
    assert _half_angle_numerator(k1, (P, Q, R)) == 0


def test_eq4_printed_coefficients_wrong_and_corrected_derived():
    elim = sp.expand((d - b * sp.cos(th2)) ** 2 + (c - b * sp.sin(th2)) ** 2 - a**2)
    k2 = (b**2 - a**2 + c**2 + d**2) / (2 * b)
    assert sp.simplify(elim - (-2 * b) * (d * sp.cos(th2) + c * sp.sin(th2) - k2)) == 0
    assert _half_angle_numerator(k2, (k2 + d, -2 * c, k2 - d)) == 0  # corrected S, T, U
    kp = (a**2 - b**2 - c**2 - d**2) / (2 * b)  # printed
    assert sp.simplify(kp + k2) == 0  # printed constant is -K2
    assert _half_angle_numerator(k2, (kp + d, -2 * c, kp - d)) != 0
    # printed quadratic at t = -1/u equals -(correct quadratic in u) / u^2: its roots are -1/t
    u = sp.symbols("u", real=True)
    printed_q = (kp + d) * t**2 - 2 * c * t + (kp - d)
    correct_q = (k2 + d) * u**2 - 2 * c * u + (k2 - d)
    assert sp.simplify(printed_q.subs(t, -1 / u) * u**2 + correct_q) == 0


def test_printed_eq4_gives_theta2_plus_pi():
    # Over the whole workspace of an unequal arm: printed theta2 - true theta2 = pi (mod 2 pi), 1e-9 rad.
    q1, q2 = np.meshgrid(np.linspace(-3.1, 3.1, 41), np.linspace(0.05, 3.09, 40))
    x, y = kin.forward(UNEQUAL, q1, q2)
    for branch in kin.BRANCHES:
        true = kin.inverse(UNEQUAL, x, y, branch)
        pr = pk.inverse(UNEQUAL, x, y, branch, printed=True)
        assert np.abs(kin.wrap_angle(pr.theta1 - true.theta1)).max() < 1e-9
        assert np.abs(kin.wrap_angle(pr.theta2 - true.theta2 - np.pi)).max() < 1e-9
        xp, yp = kin.forward(UNEQUAL, pr.q1, pr.q2)
        # link 2 reversed: the printed angles reach a e^{j theta1} - b e^{j theta2}, 2b away from the target
        assert np.allclose(np.hypot(xp - x, yp - y), 2 * UNEQUAL[1], atol=1e-9)


def test_corrected_half_angle_ik_equals_closed_form():
    q1, q2 = np.meshgrid(
        np.linspace(-np.pi, np.pi, 61),
        np.concatenate(
            [
                np.linspace(1e-9, 1e-3, 10),
                np.linspace(1e-3, np.pi - 1e-3, 50),
                np.pi - np.geomspace(1e-3, 1e-10, 10),
                [np.pi],
            ]
        ),
    )
    x, y = kin.forward(UNEQUAL, q1, q2)
    for branch in kin.BRANCHES:
        ref = kin.inverse(UNEQUAL, x, y, branch)
        got = pk.inverse(UNEQUAL, x, y, branch)
        assert got.valid.all()
        assert np.abs(kin.wrap_angle(got.q1 - ref.q1)).max() < 1e-7  # sqrt-conditioned at the boundary
        xr, yr = kin.forward(UNEQUAL, got.q1, got.q2)
        assert np.hypot(xr - x, yr - y).max() <= 1e-9


@settings(max_examples=200, deadline=None)
@given(st.floats(0.1, 2.0), st.floats(0.1, 2.0), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_paper_ik_round_trip_property(la, lb, q1, q2):
    x, y = kin.forward((la, lb), q1, q2)
    if math.hypot(x, y) < 1e-6 * (la + lb):
        return  # base axis with a = b, see test_paper_ik_bad_targets
    branch = "elbow-down" if q2 >= 0 else "elbow-up"
    sol = pk.inverse((la, lb), x, y, branch)
    xr, yr = kin.forward((la, lb), sol.q1, sol.q2)
    assert math.hypot(xr - x, yr - y) <= 1e-9
    assert float(sol.q2) * (1 if branch == "elbow-down" else -1) >= -1e-12


def test_sign_pairing_of_eqs_1_and_2():
    # + in (1) is theta1 = phi + beta1; the loop closes only with opposite signs; (+,-) is elbow-up.
    rng = np.random.default_rng(7)
    r = rng.uniform(0.35, 1.65, 200)
    phi = rng.uniform(-np.pi, np.pi, 200)
    x, y = r * np.cos(phi), r * np.sin(phi)
    k = pk._half_angle_coefficients(UNEQUAL, x, y)
    th1 = {s: pk._half_angle_root(k["P"], k["Q"], k["R"], s) for s in (1, -1)}
    th2 = {s: pk._half_angle_root(k["S"], k["T"], k["U"], s) for s in (1, -1)}
    beta1 = np.arccos((UNEQUAL[0] ** 2 - UNEQUAL[1] ** 2 + r**2) / (2 * UNEQUAL[0] * r))
    assert np.allclose(kin.wrap_angle(th1[1] - phi - beta1), 0, atol=1e-9)
    for s1 in (1, -1):
        for s2 in (1, -1):
            xr, yr = kin.forward(UNEQUAL, th1[s1], th2[s2] - th1[s1])
            closes = np.hypot(xr - x, yr - y) < 1e-9
            assert closes.all() if s1 == -s2 else not closes.any()
    assert np.all(kin.wrap_angle(th2[-1] - th1[1]) <= 0)  # (+, -): q2 <= 0, elbow-up
    assert np.all(kin.wrap_angle(th2[1] - th1[-1]) >= 0)  # (-, +): q2 >= 0, elbow-down
    assert pk._PAIRING == {"elbow-up": (1, -1), "elbow-down": (-1, 1)}


def test_half_angle_degenerate_P_zero_linear_case():
    # a = b = 1, target (-1, 1): K1 = (c^2 + d^2)/2 = 1 = -d, so P = 0 and S = 0; the roots are
    # theta = 180 deg (t = inf) and the linear-equation root; the printed form gives NaN (0/0).
    k = pk._half_angle_coefficients(ROBOT, -1.0, 1.0)
    assert float(k["P"]) == 0.0 and float(k["S"]) == 0.0
    for branch in kin.BRANCHES:
        ref = kin.inverse(ROBOT, -1.0, 1.0, branch)
        got = pk.inverse(ROBOT, -1.0, 1.0, branch)
        assert float(kin.wrap_angle(got.q1 - ref.q1)) == pytest.approx(0, abs=1e-12)
        assert float(got.q2) == pytest.approx(float(ref.q2), abs=1e-12)
    roots = {s: float(pk._half_angle_root(k["P"], k["Q"], k["R"], s)) for s in (1, -1)}
    assert abs(roots[1]) == pytest.approx(math.pi) and roots[-1] == pytest.approx(
        -2 * math.atan(float(k["R"] / k["Q"]))
    )
    printed = [float(pk._half_angle_root(k["P"], k["Q"], k["R"], s, printed=True)) for s in (1, -1)]
    assert abs(printed[0]) == pytest.approx(math.pi) and math.isnan(printed[1])


def test_paper_ik_bad_targets():
    with pytest.raises(UnreachableError):
        pk.inverse(ROBOT, 2.5, 0.0)
    with pytest.raises(SingularPoseError):
        pk.inverse(ROBOT, 0.0, 0.0)
    boundary = pk.inverse(ROBOT, 2.0, 0.0)
    assert boundary.singular and float(boundary.q2) == pytest.approx(0.0, abs=1e-12)
    folded = pk.inverse(UNEQUAL, 0.3, 0.0, "elbow-down")  # inner boundary r = a - b
    assert float(folded.q2) == pytest.approx(math.pi)
    sol = pk.inverse(ROBOT, np.array([2.5, np.nan, 1.0]), np.array([0.0, 0.0, 1.0]))
    assert sol.valid.tolist() == [False, False, True] and np.isnan(sol.q1[:2]).all()
    for printed in (False, True):  # coordinates whose squares overflow: unreachable, without a RuntimeWarning
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            far = pk.inverse(ROBOT, np.array([0.0, 1e200, -1e308]), np.array([-1e308, 1e200, 1.0]), printed=printed)
        assert (far.status == kin.IKStatus.UNREACHABLE).all(), far.status
    limited = Scara(limits=JointLimits(q1=(-math.radians(90), math.radians(90))))
    with pytest.raises(JointLimitError):
        pk.inverse(limited, -1.0, 0.2)
    asym = Scara(limits=JointLimits(q1=(0.0, math.radians(340))))
    x, y = kin.forward(asym, math.radians(-30), 1.0)
    assert float(pk.inverse(asym, x, y).q1) == pytest.approx(float(kin.inverse(asym, x, y).q1))


# -- eqs (5)-(8) --------------------------------------------------------------------

w1, w2, al1, al2 = sp.symbols("omega1 omega2 alpha1 alpha2", real=True)
dd, dc, ddd, ddc = sp.symbols("ddot_d dot_c ddot_dd ddot_cc", real=True)  # d', c', d'', c''


def _velocity_solution():
    # d/dt of the loop closure: x: -a w1 s1 - b w2 s2 = d';  y: a w1 c1 + b w2 c2 = c'
    eqs = [-a * w1 * sp.sin(th1) - b * w2 * sp.sin(th2) - dd, a * w1 * sp.cos(th1) + b * w2 * sp.cos(th2) - dc]
    return sp.solve(eqs, [w1, w2])


def _acceleration_solution():
    eqs = [
        -a * al1 * sp.sin(th1) - a * w1**2 * sp.cos(th1) - b * al2 * sp.sin(th2) - b * w2**2 * sp.cos(th2) - ddd,
        a * al1 * sp.cos(th1) - a * w1**2 * sp.sin(th1) + b * al2 * sp.cos(th2) - b * w2**2 * sp.sin(th2) - ddc,
    ]
    return sp.solve(eqs, [al1, al2])


def _sym_zero(expr):
    """True if ``expr`` simplifies to 0 (tan/cot rewritten as sin/cos first)."""
    expr = expr.subs({sp.tan(th1): sp.sin(th1) / sp.cos(th1), sp.tan(th2): sp.sin(th2) / sp.cos(th2)})
    return sp.simplify(sp.trigsimp(sp.together(expr))) == 0


def _numeric_equal(expr1, expr2, symbols, n=25, seed=0):
    f = sp.lambdify(symbols, expr1 - expr2, "numpy")
    rng = np.random.default_rng(seed)
    vals = rng.uniform(0.2, 1.3, (n, len(symbols)))
    return np.allclose([f(*v) for v in vals], 0, atol=1e-9)


def test_eq5_correct_and_eq6_printed_errors():
    sol = _velocity_solution()
    eq5 = (dc * sp.tan(th2) + dd) / (a * (sp.cos(th1) * sp.tan(th2) - sp.sin(th1)))
    eq6_correct = (dc * sp.tan(th1) + dd) / (b * (sp.cos(th2) * sp.tan(th1) - sp.sin(th2)))
    eq6_first_printed = (dc * sp.tan(th1) + dd) / (1 * (sp.cos(th1) * sp.sin(th2) - sp.sin(th1)))
    syms = [a, b, th1, th2, dd, dc]
    assert _sym_zero(sol[w1] - eq5)
    assert _sym_zero(sol[w2] - eq6_correct)
    assert not _numeric_equal(sol[w2], eq6_first_printed, syms)
    assert not _numeric_equal(sol[w2], eq6_first_printed.subs(1 * sp.cos(th1), b * sp.cos(th1)), syms)
    # the second printed (6) with c' restored for c and d' for u is the correct one
    c_pos, u = sp.symbols("c_pos u", real=True)
    eq6_second = (c_pos * sp.tan(th1) + u) / (b * (sp.cos(th2) * sp.tan(th1) - sp.sin(th2)))
    assert _sym_zero(eq6_second.subs({c_pos: dc, u: dd}) - sol[w2])


def test_velocity_formulas_against_jacobian():
    rng = np.random.default_rng(2)
    q = rng.uniform(-3, 3, (200, 2))
    dq = rng.normal(size=(200, 2))
    t1, t2 = kin.joint_to_absolute(q[:, 0], q[:, 1])
    vx, vy = kin.tip_velocity(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1])
    ok = np.abs(np.sin(q[:, 1])) > 0.05
    o1, o2 = pk.joint_rates(UNEQUAL, t1, t2, vx, vy)
    assert np.allclose(o1[ok], dq[ok, 0], atol=1e-9) and np.allclose(o2[ok], dq[ok, 0] + dq[ok, 1], atol=1e-9)
    good = ok & (np.abs(np.cos(t2)) > 0.05)
    assert np.allclose(
        pk.omega1(UNEQUAL, t1, t2, vx, vy, printed=True)[good], dq[good, 0], atol=1e-9
    )  # eq (5) is right
    p2 = pk.omega2(UNEQUAL, t1, t2, vx, vy, printed=True)
    assert np.mean(np.abs(p2[ok] - (dq[ok, 0] + dq[ok, 1])) > 1e-3) > 0.9  # the first printed (6) is wrong
    s2 = pk._omega2_printed_second(UNEQUAL, t1, t2, kin.forward(UNEQUAL, q[:, 0], q[:, 1])[1], vx)
    assert np.mean(np.abs(s2[ok] - (dq[ok, 0] + dq[ok, 1])) > 1e-3) > 0.9  # c for c' is wrong too


def test_eq5_removable_singularity_at_cos_theta2_zero():
    # theta2 = 90 deg: tan theta2 is 1.6e16 in floating point; the regular form needs no tan
    t1, t2 = 0.3, math.pi / 2
    vx, vy = kin.tip_velocity(UNEQUAL, t1, t2 - t1, 0.7, -0.2)
    assert float(pk.omega1(UNEQUAL, t1, t2, vx, vy)) == pytest.approx(0.7, abs=1e-12)


def test_eq7_printed_sign_errors_and_corrected_form_derived():
    sol = _acceleration_solution()
    cot2 = sp.cos(th2) / sp.sin(th2)
    group = a * w1**2 * sp.cos(th1) * cot2 + b * w2**2 * sp.cos(th2) * cot2 + ddd * cot2
    printed = (a * w1**2 * sp.sin(th1) - group + ddc + b * w2**2 * sp.sin(th2)) / (
        a * (sp.cos(th1) + sp.sin(th1) * cot2)
    )
    corrected = (a * w1**2 * sp.sin(th1) + group + ddc + b * w2**2 * sp.sin(th2)) / (
        a * (sp.cos(th1) - sp.sin(th1) * cot2)
    )
    syms = [a, b, th1, th2, w1, w2, ddd, ddc]
    assert _sym_zero(sol[al1] - corrected)
    assert not _numeric_equal(sol[al1], printed, syms)
    # each sign alone is an error: fixing only one of them still gives a wrong alpha1
    only_num = (a * w1**2 * sp.sin(th1) + group + ddc + b * w2**2 * sp.sin(th2)) / (
        a * (sp.cos(th1) + sp.sin(th1) * cot2)
    )
    only_den = (a * w1**2 * sp.sin(th1) - group + ddc + b * w2**2 * sp.sin(th2)) / (
        a * (sp.cos(th1) - sp.sin(th1) * cot2)
    )
    assert not _numeric_equal(sol[al1], only_num, syms) and not _numeric_equal(sol[al1], only_den, syms)
    # the regular form used by the code
    regular = (ddc * sp.sin(th2) + ddd * sp.cos(th2) + a * w1**2 * sp.cos(th2 - th1) + b * w2**2) / (
        a * sp.sin(th2 - th1)
    )
    assert _numeric_equal(sol[al1], regular, syms)


def test_eq8_printed_missing_minus_and_a_ddot():
    sol = _acceleration_solution()
    corrected = -(a * al1 * sp.sin(th1) + a * w1**2 * sp.cos(th1) + b * w2**2 * sp.cos(th2) + ddd) / (b * sp.sin(th2))
    al1_true = sol[al1]
    syms = [a, b, th1, th2, w1, w2, ddd, ddc]
    assert _numeric_equal(sol[al2], corrected.subs(al1, al1_true), syms)
    printed = (a * al1 * sp.sin(th1) + a * w1**2 * sp.cos(th1) + b * w2**2 * sp.cos(th2) + 0) / (b * sp.sin(th2))
    assert not _numeric_equal(sol[al2], printed.subs(al1, al1_true), syms)
    printed_dd = (a * al1 * sp.sin(th1) + a * w1**2 * sp.cos(th1) + b * w2**2 * sp.cos(th2) + ddd) / (b * sp.sin(th2))
    assert _numeric_equal(sol[al2], -printed_dd.subs(al1, al1_true), syms)  # exactly the missing minus


def test_acceleration_formulas_against_jacobian_and_printed_differs():
    rng = np.random.default_rng(4)
    q = rng.uniform(-3, 3, (300, 2))
    dq = rng.normal(size=(300, 2))
    ddq = rng.normal(size=(300, 2))
    t1, t2 = kin.joint_to_absolute(q[:, 0], q[:, 1])
    o1, o2 = dq[:, 0], dq[:, 0] + dq[:, 1]
    ax, ay = kin.tip_acceleration(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], ddq[:, 0], ddq[:, 1])
    a1_true, a2_true = ddq[:, 0], ddq[:, 0] + ddq[:, 1]
    ok = (np.abs(np.sin(q[:, 1])) > 0.05) & (np.abs(np.sin(t2)) > 0.05)
    g1, g2 = pk.joint_accelerations(UNEQUAL, t1, t2, o1, o2, ax, ay)
    assert np.allclose(g1[ok], a1_true[ok], atol=1e-8) and np.allclose(g2[ok], a2_true[ok], atol=1e-8)
    paper1 = pk.alpha1(UNEQUAL, t1, t2, o1, o2, ax, ay, form="paper")
    paper2 = pk.alpha2(UNEQUAL, t1, t2, o1, o2, a1_true, ax, form="paper")
    assert np.allclose(paper1[ok], a1_true[ok], atol=1e-8) and np.allclose(paper2[ok], a2_true[ok], atol=1e-8)
    p1, p2 = pk.joint_accelerations(UNEQUAL, t1, t2, o1, o2, ax, ay, printed=True)
    assert np.mean(np.abs(p1[ok] - a1_true[ok]) > 1e-3) > 0.9
    assert np.mean(np.abs(p2[ok] - a2_true[ok]) > 1e-3) > 0.9
    # cot theta2 form is undefined at theta2 = 0 where the regular form is fine
    i = 0
    t1z, t2z = 0.7, 0.0
    axz, ayz = kin.tip_acceleration(UNEQUAL, t1z, t2z - t1z, o1[i], o2[i] - o1[i], a1_true[i], a2_true[i] - a1_true[i])
    assert math.isnan(float(pk.alpha1(UNEQUAL, t1z, t2z, o1[i], o2[i], axz, ayz, form="paper")))
    assert float(pk.alpha1(UNEQUAL, t1z, t2z, o1[i], o2[i], axz, ayz)) == pytest.approx(a1_true[i], abs=1e-9)


def test_eqs_9_to_12_elbow_and_relative_tip_accelerations():
    # A1 = elbow acceleration, A2 = tip relative to elbow, A1 + A2 = d'' + j c'', A3 = c'', A4 = d''
    rng = np.random.default_rng(5)
    q0, dq, ddq = rng.normal(size=(3, 50, 2))
    h = 1e-4

    def q_at(s):
        return q0 + dq * s + 0.5 * ddq * s * s

    def elbow(s):
        ex, ey = kin.elbow(UNEQUAL, q_at(s)[:, 0])
        return ex + 1j * ey

    def tip(s):
        tx, ty = kin.forward(UNEQUAL, q_at(s)[:, 0], q_at(s)[:, 1])
        return tx + 1j * ty

    t1, t2 = kin.joint_to_absolute(q0[:, 0], q0[:, 1])
    acc = pk.link_accelerations(UNEQUAL, t1, t2, dq[:, 0], dq[:, 0] + dq[:, 1], ddq[:, 0], ddq[:, 0] + ddq[:, 1])
    fd_elbow = (elbow(h) - 2 * elbow(0) + elbow(-h)) / h**2
    fd_tip = (tip(h) - 2 * tip(0) + tip(-h)) / h**2
    assert np.allclose(acc["A1"], fd_elbow, atol=1e-5)
    assert np.allclose(acc["A2"], fd_tip - fd_elbow, atol=1e-5)
    assert np.allclose(acc["A1"] + acc["A2"], fd_tip, atol=1e-5)
    ax, ay = kin.tip_acceleration(UNEQUAL, q0[:, 0], q0[:, 1], dq[:, 0], dq[:, 1], ddq[:, 0], ddq[:, 1])
    assert np.allclose(acc["A4"], ax, atol=1e-12) and np.allclose(acc["A3"], ay, atol=1e-12)

    # centres of mass at mid-link (Table 1 of [1]): A1/2 and A1 + A2/2, by finite differences
    def com2(s):
        return elbow(s) + 0.5 * (tip(s) - elbow(s))

    assert np.allclose(acc["com1"], 0.5 * fd_elbow, atol=1e-5)
    assert np.allclose(acc["com2"], (com2(h) - 2 * com2(0) + com2(-h)) / h**2, atol=1e-5)
    # a robot with link 2's centre of mass 0.3 m from the elbow (same lengths as UNEQUAL)
    off = Scara.paper().replace_path("link2.length", 0.7).replace_path("link2.com", 0.3)
    acc_off = pk.link_accelerations(off, t1, t2, dq[:, 0], dq[:, 0] + dq[:, 1], ddq[:, 0], ddq[:, 0] + ddq[:, 1])

    def com2_off(s):
        return elbow(s) + (0.3 / 0.7) * (tip(s) - elbow(s))

    assert np.allclose(acc_off["com2"], (com2_off(h) - 2 * com2_off(0) + com2_off(-h)) / h**2, atol=1e-5)


def test_degrees_would_be_wrong_units():
    # Nomenclature says theta in degrees; the trigonometric formulas need radians.
    t1, t2 = 0.4, 1.3
    vx, vy = kin.tip_velocity(UNEQUAL, t1, t2 - t1, 1.0, 0.5)
    assert float(pk.omega1(UNEQUAL, t1, t2, vx, vy)) == pytest.approx(1.0)
    assert float(pk.omega1(UNEQUAL, math.degrees(t1), math.degrees(t2), vx, vy)) != pytest.approx(1.0, rel=0.05)


def test_golden_paper_formulas(golden):
    # Tier 3: regenerate with `SCARALAB_REGENERATE_GOLDEN=1 pytest tests/test_paper_kinematics.py -k golden`.
    x = np.array([1.2, -1.0, 0.3, 1.0, 0.5])
    y = np.array([0.5, 0.5, -1.4, 1.0, 0.0])
    out = {}
    for printed in (False, True):
        for br in kin.BRANCHES:
            s = pk.inverse(ROBOT, x, y, br, printed=printed)
            out[f"{br}_{'printed' if printed else 'corrected'}_q_rad"] = np.nan_to_num(
                np.stack([s.q1, s.q2]), nan=-999.0
            )
    t1, t2, vx, vy, w1, w2, ax, ay = 0.4, 1.3, 0.2, -0.3, 0.5, -0.7, 0.1, 0.25
    for printed in (False, True):
        tag = "printed" if printed else "corrected"
        out[f"omega_{tag}_rad_s"] = np.array(pk.joint_rates(ROBOT, t1, t2, vx, vy, printed), dtype=float)
        out[f"alpha_{tag}_rad_s2"] = np.array(
            pk.joint_accelerations(ROBOT, t1, t2, w1, w2, ax, ay, printed), dtype=float
        )
    golden("paper_kinematics_table1", out, rtol=1e-9, atol=1e-12)


def test_scalar_singular_pose_is_refused_by_the_paper_rate_equations():
    # theta1 = theta2 (arm stretched): eqs (5)-(8) divide by sin(theta2 - theta1) = 0.
    import numpy as np
    import pytest

    from scaralab.kinematics import paper as pk
    from scaralab.errors import SingularPoseError
    from scaralab.robot import Scara

    robot = Scara.paper()
    with pytest.raises(SingularPoseError, match="eqs 5-6"):
        pk.joint_rates(robot, 0.4, 0.4, 0.1, 0.0)
    with pytest.raises(SingularPoseError, match="eqs 7-8"):
        pk.joint_accelerations(robot, 0.4, 0.4 + np.pi, 0.0, 0.0, 0.1, 0.0)
    w1, _ = pk.joint_rates(robot, np.array([0.4, 0.4]), np.array([0.4, 1.0]), 0.1, 0.0)
    assert not np.isfinite(w1[0]) and np.isfinite(w1[1])  # arrays: no exception, inf/NaN at the singular pose
