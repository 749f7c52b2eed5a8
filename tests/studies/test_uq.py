"""Uncertainty quantification against cases with known answers.

* a linear function of independent normal inputs: exact mean and variance (PCE order 1 exactly,
  Monte Carlo within its standard error);
* the natural frequency sqrt(k/m) / 2 pi of a single-DOF oscillator with log-normal k: f is
  log-normal with median sqrt(k_med / m) / 2 pi and sigma_log / 2 (the whole distribution);
* Ishigami's function: analytic first-order and total Sobol indices (PCE and SALib's Saltelli).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scaralab.errors import ConfigError
from scaralab.studies.uq import Distribution, fit_pce, mc_statistics, saltelli_sobol, sample_function, unit_samples


def test_linear_function_of_normal_inputs_exact_mean_and_variance():
    dists = [
        Distribution("normal", 2.0, 0.5, name="x1"),
        Distribution("normal", -1.0, 2.0, name="x2"),
        Distribution("normal", 10.0, 0.1, name="x3"),
    ]
    a, c = np.array([3.0, -0.5, 4.0]), 7.0
    mean = c + a @ [2.0, -1.0, 10.0]
    var = float(np.sum(a**2 * np.array([0.5, 2.0, 0.1]) ** 2))
    u, x, y = sample_function(lambda x: c + x @ a, dists, 30, "lhs", seed=3)
    p = fit_pce(dists, u, y, order=1)
    assert p.mean == pytest.approx(mean, rel=1e-12)
    assert p.variance == pytest.approx(var, rel=1e-10)
    # the Sobol indices of a linear model are a_i^2 s_i^2 / var, first = total
    share = a**2 * np.array([0.5, 2.0, 0.1]) ** 2 / var
    assert np.allclose(p.sobol_first, share, atol=1e-10) and np.allclose(p.sobol_total, share, atol=1e-10)
    # Monte Carlo: an estimate, within 4 standard errors of the exact mean and 10 % of the variance
    _, _, ymc = sample_function(lambda x: c + x @ a, dists, 20000, "random", seed=4)
    st = mc_statistics(ymc)
    assert abs(st.mean - mean) < 4 * st.mean_standard_error
    assert st.std**2 == pytest.approx(var, rel=0.05)


def test_single_dof_frequency_under_lognormal_stiffness_has_the_exact_lognormal_law():
    from scipy import stats

    m, k_med, s = 2.0, 2.0e4, 0.1
    k = Distribution("lognormal", k_med, s, name="k")
    f_med, s_f = math.sqrt(k_med / m) / (2 * math.pi), s / 2  # ln f = (ln k - ln m) / 2 - ln 2 pi
    exact = stats.lognorm(s=s_f, scale=f_med)

    def freq(x):
        return np.sqrt(x[:, 0] / m) / (2 * math.pi)

    _, _, y = sample_function(freq, [k], 4000, "random", seed=11)
    assert stats.kstest(y, exact.cdf).pvalue > 0.01  # the whole distribution
    st = mc_statistics(y)
    assert st.quantiles["q50"] == pytest.approx(f_med, rel=3e-3)
    assert st.quantiles["q05"] == pytest.approx(exact.ppf(0.05), rel=3e-3)
    u, _, y = sample_function(freq, [k], 60, "lhs", seed=12)
    p = fit_pce([k], u, y, order=4)  # Hermite chaos in the normal germ: f = f_med exp(s_f xi)
    assert p.mean == pytest.approx(exact.mean(), rel=1e-8)
    assert p.std == pytest.approx(exact.std(), rel=1e-5)
    assert p.loo_error < 1e-8


ISHIGAMI_A, ISHIGAMI_B = 7.0, 0.1


def _ishigami(x):
    return np.sin(x[:, 0]) + ISHIGAMI_A * np.sin(x[:, 1]) ** 2 + ISHIGAMI_B * x[:, 2] ** 4 * np.sin(x[:, 0])


def _ishigami_indices():
    a, b, pi = ISHIGAMI_A, ISHIGAMI_B, math.pi
    v1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * pi**8 * (1 / 18 - 1 / 50)
    var = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / var, np.array([v1 + v13, v2, v13]) / var


def test_ishigami_sobol_indices_from_the_chaos_expansion():
    dists = [Distribution("uniform", -math.pi, math.pi, name=f"x{i + 1}") for i in range(3)]
    u, _, y = sample_function(_ishigami, dists, 700, "lhs", seed=5)
    p = fit_pce(dists, u, y, order=9)
    first, total = _ishigami_indices()
    assert np.allclose(p.sobol_first, first, atol=0.01)
    assert np.allclose(p.sobol_total, total, atol=0.01)
    assert p.mean == pytest.approx(ISHIGAMI_A / 2, abs=0.02)


def test_ishigami_sobol_indices_from_salib_saltelli():
    first, total = _ishigami_indices()
    u = unit_samples(2048, 3, "saltelli", seed=6)
    x = -math.pi + 2 * math.pi * u
    s = saltelli_sobol(_ishigami(x), 3, seed=6)
    assert np.allclose(s.first, first, atol=0.05)
    assert np.allclose(s.total, total, atol=0.05)
    assert np.all(s.first_conf > 0)


def test_truncated_distributions_stay_in_their_bounds_and_sampling_is_seeded():
    d = Distribution("lognormal", 2.5e4, 0.3, (2.0e4, 3.0e4), name="k")
    x = d.inv(unit_samples(500, 1, "lhs", seed=1)[:, 0])
    assert x.min() >= 2.0e4 and x.max() <= 3.0e4
    assert d.germ == "uniform" and Distribution("normal", 0.0, 1.0).germ == "normal"
    assert np.array_equal(unit_samples(8, 2, "lhs", 3), unit_samples(8, 2, "lhs", 3))
    assert not np.array_equal(unit_samples(8, 2, "lhs", 3), unit_samples(8, 2, "lhs", 4))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(kind="normal", a=1.0, b=0.0), "std"),
        (dict(kind="uniform", a=2.0, b=1.0), "uniform needs lower < upper"),
        (dict(kind="lognormal", a=-1.0, b=0.1), "median"),
        (dict(kind="normal", a=0.0, b=1.0, bounds=(3.0, 2.0)), "bounds"),
        (dict(kind="beta", a=0.0, b=1.0), "dist"),
    ],
)
def test_bad_distributions_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        Distribution(name="payload.mass", **kwargs)


def test_pce_refuses_too_few_samples():
    d = [Distribution("uniform", 0.0, 1.0, name="x")]
    with pytest.raises(ConfigError, match="sampling.n"):
        fit_pce(d, np.array([[0.2], [0.5], [0.7]]), [1.0, 2.0, 3.0], order=3)
