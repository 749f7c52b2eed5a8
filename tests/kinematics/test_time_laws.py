"""Tier-1 tests of the time laws: boundary conditions, closed forms derived with sympy, finite
differences of s, s', s'' and the jerk, closed-form peaks."""

import numpy as np
import pytest
import sympy as sp

from scaralab.kinematics import time_laws as tl
from scaralab.kinematics import trajectory as tr
from scaralab.errors import ConfigError

LAWS = [
    tl.TimeLaw("cubic"),
    tl.TimeLaw("quintic"),
    tl.TimeLaw("trapezoidal", 0.3),
    tl.TimeLaw("s-curve", 0.3, 0.25),
    tl.TimeLaw("s-curve", 0.5, 0.5),
    tl.TimeLaw("trapezoidal", 0.5),
]


@pytest.mark.parametrize("law", LAWS, ids=lambda L: f"{L.name}-{L.accel_fraction}")
def test_time_law_boundary_conditions_and_finite_differences(law):
    s, ds, dds = law.evaluate(np.array([0.0, 1.0]))
    assert s.tolist() == pytest.approx([0.0, 1.0], abs=1e-14)
    assert ds.tolist() == pytest.approx([0.0, 0.0], abs=1e-14)  # rest to rest
    # finite differences away from the knots of the piecewise laws (tolerance: O(h^2) of a cubic)
    tau = np.linspace(0.013, 0.987, 157)
    h = 1e-6
    sp_, dsp, _ = law.evaluate(tau + h)
    sm, dsm, _ = law.evaluate(tau - h)
    s0, ds0, dds0 = law.evaluate(tau)
    assert np.allclose((sp_ - sm) / (2 * h), ds0, atol=1e-7)
    assert np.allclose((dsp - dsm) / (2 * h), dds0, atol=1e-5)
    # s is monotone and the advertised peaks are attained
    fine = np.linspace(0, 1, 20001)
    sf, dsf, ddsf = law.evaluate(fine)
    assert np.all(np.diff(sf) >= -1e-15)
    assert law.peak_velocity == pytest.approx(dsf.max(), rel=1e-6)
    assert law.peak_acceleration == pytest.approx(np.abs(ddsf).max(), rel=1e-3)


def test_polynomial_laws_derived_symbolically():
    tau = sp.symbols("tau")
    for degree, name in ((3, "cubic"), (5, "quintic")):
        cs = sp.symbols(f"c0:{degree + 1}")
        s = sum(c * tau**k for k, c in enumerate(cs))
        conds = [s.subs(tau, 0), s.subs(tau, 1) - 1, sp.diff(s, tau).subs(tau, 0), sp.diff(s, tau).subs(tau, 1)]
        if degree == 5:
            conds += [sp.diff(s, tau, 2).subs(tau, 0), sp.diff(s, tau, 2).subs(tau, 1)]
        sol = sp.solve(conds, cs)
        s_sym = s.subs(sol)
        f = sp.lambdify(tau, [s_sym, sp.diff(s_sym, tau), sp.diff(s_sym, tau, 2), sp.diff(s_sym, tau, 3)])
        x = np.linspace(0, 1, 11)
        law = tl.TimeLaw(name)
        got = law.evaluate(x)
        ref = [np.broadcast_to(np.asarray(v, dtype=float), x.shape) for v in f(x)]
        for g, r in zip(got, ref[:3]):
            assert np.allclose(g, r, atol=1e-12)
        assert np.allclose(law.jerk(x), ref[3], atol=1e-12)
    # closed-form peaks of the trapezoid (Biagiotti & Melchiorri §3.2): v = 1/(1-f), a = 1/(f(1-f))
    f = 0.2
    assert tl.TimeLaw("trapezoidal", f).peak_acceleration == pytest.approx(1 / (f * (1 - f)))


def test_s_curve_jerk_is_bounded_and_matches_finite_difference_of_acceleration():
    law = tl.TimeLaw("s-curve", 0.3, 0.25)
    tau = np.linspace(0.001, 0.999, 999)
    h = 1e-7
    fd = (law.evaluate(tau + h)[2] - law.evaluate(tau - h)[2]) / (2 * h)
    j = law.jerk(tau)
    knots = np.array([0.075, 0.225, 0.3, 0.7, 0.775, 0.925])
    away = np.min(np.abs(tau[:, None] - knots[None, :]), axis=1) > 1e-5
    assert np.allclose(fd[away], j[away], rtol=1e-6, atol=1e-3)
    # the acceleration is continuous (no jerk impulse), unlike the trapezoid
    _, _, a = law.evaluate(knots)
    _, _, a_left = law.evaluate(knots - 1e-12)
    assert np.allclose(a, a_left, atol=1e-6)


def test_bad_time_laws():
    with pytest.raises(ConfigError, match="law"):
        tl.TimeLaw("sine")
    with pytest.raises(ConfigError, match="accel_fraction"):
        tl.TimeLaw("trapezoidal", 0.6)
    with pytest.raises(ConfigError, match="jerk_fraction"):
        tl.TimeLaw("s-curve", 0.3, 0.0)


def test_reexported_by_trajectory():
    assert tr.TimeLaw is tl.TimeLaw and tr.TIME_LAWS == tl.TIME_LAWS and tr.time_law is tl.time_law
    law = tl.TimeLaw("cubic")
    assert tl.time_law(law) is law and tl.time_law("s-curve", accel_fraction=0.4).accel_fraction == 0.4
