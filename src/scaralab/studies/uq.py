"""Uncertainty quantification: distributions, sampling, Monte Carlo, polynomial chaos and Sobol indices.

Every uncertain parameter has an independent distribution (:class:`Distribution`: normal,
uniform or log-normal, each optionally truncated to bounds).  Samples are drawn on the unit
hypercube (plain random or Latin hypercube with a seed, or SALib's Saltelli design) and mapped
through the inverse CDFs, so every sample keeps its unit coordinates ``u``.

* :func:`mc_statistics` — mean, standard deviation and quantiles of sampled outputs;
* :func:`fit_pce` — a polynomial chaos expansion by least squares on orthonormal polynomials of
  a *germ* per parameter: Hermite polynomials of a standard normal for a normal or an untruncated
  log-normal parameter (x = mu + sigma xi, x = exp(mu + sigma xi)), Legendre polynomials of a
  uniform germ for a uniform or truncated parameter (x = F^-1((xi + 1) / 2)).  The mean is the
  constant coefficient, the variance the sum of the squared others, and the first-order and total
  Sobol indices are sums of squared coefficients (Sudret 2008), so they come for free;
* :func:`saltelli_sobol` — the Monte-Carlo (Saltelli/Jansen) estimators of SALib on a Saltelli
  design, a model-free check of the expansion.

Library choice: chaospy supplies the orthonormal polynomial families (three-term
recurrences, normalised); its own ``Sens_m``/``Sens_t`` took minutes for a 3-parameter order-8
expansion and its Stieltjes recurrences for truncated distributions were not orthonormal to
within 10 %, so the indices are computed here from the coefficients and truncated parameters use
the uniform germ.  SALib supplies the Saltelli design and the Monte-Carlo Sobol estimators with
their confidence intervals.  Both are imported only when a study uses them.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", reference 7 (polynomial chaos).
.. [2] B. Sudret, "Global sensitivity analysis using polynomial chaos expansions",
   Reliability Engineering & System Safety 93 (2008) 964-979.
.. [3] A. Saltelli et al., "Variance based sensitivity analysis of model output", Computer
   Physics Communications 181 (2010) 259-270.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from scaralab.errors import ConfigError
from scaralab.outputs.serialize import frozen_arrays

__all__ = [
    "DISTRIBUTIONS",
    "SAMPLING_METHODS",
    "Distribution",
    "unit_samples",
    "MCStatistics",
    "mc_statistics",
    "PCE",
    "fit_pce",
    "SobolEstimate",
    "saltelli_sobol",
]

#: Distribution families of an uncertain parameter.
DISTRIBUTIONS = ("normal", "uniform", "lognormal")
#: Sampling rules on the unit hypercube.
SAMPLING_METHODS = ("random", "lhs", "saltelli")
#: Unit coordinates are kept this far from 0 and 1, so unbounded inverse CDFs stay finite.
_U_EPS = 1e-12


@dataclass(frozen=True)
class Distribution:
    """An independent distribution of one parameter.

    Parameters
    ----------
    kind : {"normal", "uniform", "lognormal"}
    a, b : float
        normal: mean, standard deviation; uniform: lower, upper; lognormal: median
        (exp mu) [SI units of the parameter] and sigma of the logarithm [-].
    bounds : (float, float) or None
        Truncation [lower, upper] (a normal or log-normal parameter truncated to its bounds).
    name : str
        The parameter's path, for error messages.
    """

    kind: str
    a: float
    b: float
    bounds: tuple[float, float] | None = None
    name: str = "parameter"

    def __post_init__(self) -> None:
        n = self.name
        if self.kind not in DISTRIBUTIONS:
            raise ConfigError(f"{n}.dist: must be one of {', '.join(DISTRIBUTIONS)} (got {self.kind!r})")
        for label, v in (("a", self.a), ("b", self.b)):
            if not math.isfinite(v):
                raise ConfigError(f"{n}: distribution parameters must be finite (got {v})")
        if self.kind == "uniform" and not self.a < self.b:
            raise ConfigError(f"{n}: uniform needs lower < upper (got {self.a:g}, {self.b:g})")
        if self.kind == "normal" and not self.b > 0:
            raise ConfigError(f"{n}.std: must be > 0 (got {self.b:g})")
        if self.kind == "lognormal":
            if not self.a > 0:
                raise ConfigError(f"{n}.median: must be > 0 (got {self.a:g})")
            if not self.b > 0:
                raise ConfigError(f"{n}.sigma_log: must be > 0 (got {self.b:g})")
        if self.bounds is not None:
            lo, hi = (float(x) for x in self.bounds)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ConfigError(f"{n}.bounds: need two finite numbers lower < upper (got {list(self.bounds)})")
            if self.kind == "uniform":
                raise ConfigError(f"{n}.bounds: a uniform distribution is bounded by lower and upper already")
            if self.kind == "lognormal" and lo < 0:
                raise ConfigError(f"{n}.bounds: a log-normal parameter is positive (got lower {lo:g})")
            if not self._cdf(hi) - self._cdf(lo) > 1e-9:
                raise ConfigError(f"{n}.bounds: [{lo:g}, {hi:g}] holds no probability of the distribution")
            object.__setattr__(self, "bounds", (lo, hi))

    # -- the untruncated law ---------------------------------------------------------------------
    def _cdf(self, x: Any) -> Any:
        from scipy.special import ndtr  # local: heavy (scipy.special)

        x = np.asarray(x, dtype=float)
        with np.errstate(over="ignore", divide="ignore"):  # an extreme law gives 0 or 1, which the callers check
            if self.kind == "normal":
                return ndtr((x - self.a) / self.b)
            if self.kind == "lognormal":
                return ndtr((np.log(np.maximum(x, 0.0)) - math.log(self.a)) / self.b)
            return np.clip((x - self.a) / (self.b - self.a), 0.0, 1.0)

    def _ppf(self, u: Any) -> np.ndarray:
        from scipy.special import ndtri  # local: heavy (scipy.special)

        u = np.asarray(u, dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):  # beyond the floats: +-inf, refused by the variable's check
            if self.kind == "normal":
                return self.a + self.b * ndtri(u)
            if self.kind == "lognormal":
                return self.a * np.exp(self.b * ndtri(u))
            return self.a + (self.b - self.a) * u

    # -- public -----------------------------------------------------------------------------------
    def inv(self, u: Any) -> np.ndarray:
        """Inverse CDF of the (truncated) distribution at unit coordinates ``u`` in (0, 1).

        Parameters
        ----------
        u : array_like
            Unit coordinates (clipped just inside (0, 1)).

        Returns
        -------
        ndarray, shape of ``u``
            Values [SI unit of the variable], within the bounds when truncated.
        """
        u = np.clip(np.asarray(u, dtype=float), _U_EPS, 1.0 - _U_EPS)
        if self.bounds is None:
            return self._ppf(u)
        lo, hi = self._cdf(self.bounds[0]), self._cdf(self.bounds[1])
        return np.clip(self._ppf(lo + u * (hi - lo)), *self.bounds)

    @property
    def germ(self) -> str:
        """``"normal"`` (Hermite chaos) for a normal or untruncated log-normal law, else ``"uniform"`` (Legendre)."""
        return "normal" if self.kind in ("normal", "lognormal") and self.bounds is None else "uniform"

    def germ_values(self, u: Any) -> np.ndarray:
        """The germ xi of samples with unit coordinates ``u``: Phi^-1(u) or 2u - 1.

        Parameters
        ----------
        u : array_like
            Unit coordinates (clipped just inside (0, 1)).

        Returns
        -------
        ndarray, shape of ``u``
            Standard-normal or [-1, 1] germ values [-].
        """
        from scipy.special import ndtri  # local: heavy (scipy.special)

        u = np.clip(np.asarray(u, dtype=float), _U_EPS, 1.0 - _U_EPS)
        return ndtri(u) if self.germ == "normal" else 2.0 * u - 1.0

    def to_dict(self) -> dict:
        """The law as written in a study file."""
        keys = {"normal": ("mean", "std"), "uniform": ("lower", "upper"), "lognormal": ("median", "sigma_log")}[
            self.kind
        ]
        out: dict[str, Any] = {"dist": self.kind, keys[0]: self.a, keys[1]: self.b}
        if self.bounds is not None:
            out["bounds"] = list(self.bounds)
        return out


def unit_samples(n: int, d: int, method: str = "lhs", seed: int = 0) -> np.ndarray:
    """Points of the unit hypercube, shape (N, d).

    Parameters
    ----------
    n : int
        Number of samples; for ``"saltelli"`` the base sample size, giving n (d + 2) points.
    d : int
        Number of parameters.
    method : {"random", "lhs", "saltelli"}
        Independent uniform draws, a Latin hypercube (scipy.stats.qmc), or SALib's Saltelli
        design (first and total order, no second order) for :func:`saltelli_sobol`.
    seed : int
        Seed; the same seed gives the same points.
    """
    if method not in SAMPLING_METHODS:
        raise ConfigError(f"sampling.method: must be one of {', '.join(SAMPLING_METHODS)} (got {method!r})")
    if int(n) < 2:
        raise ConfigError(f"sampling.n: need at least 2 samples (got {n})")
    n, d = int(n), int(d)
    if method == "random":
        return np.random.default_rng(seed).random((n, d))
    if method == "lhs":
        from scipy.stats import qmc  # local: heavy (scipy.stats)

        return qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    from SALib.sample import sobol as salib_sobol  # local: heavy (SALib)

    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
    return np.asarray(salib_sobol.sample(problem, n, calc_second_order=False, seed=seed), dtype=float)


@dataclass(frozen=True)
@frozen_arrays
class MCStatistics:
    """Monte Carlo statistics of one output.

    Attributes
    ----------
    mean, std : float
        Sample mean and standard deviation (ddof = 1) [unit of the output].
    quantiles : dict
        The 5 %, 50 % and 95 % quantiles.
    n : int
        Finite samples used.
    """

    mean: float
    std: float
    quantiles: dict
    n: int

    @property
    def mean_standard_error(self) -> float:
        """std / sqrt(n) [unit of the output]."""
        return self.std / math.sqrt(self.n)


def mc_statistics(values: Any) -> MCStatistics:
    """Mean, standard deviation and quantiles of sampled outputs (non-finite samples dropped).

    Parameters
    ----------
    values : array_like, shape (N,)
    """
    y = np.asarray(values, dtype=float).ravel()
    y = y[np.isfinite(y)]
    if y.size < 2:
        raise ConfigError("uq: need at least 2 finite samples of the output")
    q = np.quantile(y, [0.05, 0.5, 0.95])
    return MCStatistics(
        float(y.mean()), float(y.std(ddof=1)), {"q05": float(q[0]), "q50": float(q[1]), "q95": float(q[2])}, int(y.size)
    )


def _multi_indices(d: int, order: int) -> np.ndarray:
    """Total-degree multi-indices |alpha| <= order, graded (constant first), shape (P, d)."""
    # a multiset of `order` picks from d + 1 symbols (the last: "no parameter") is one alpha, and each is met
    # once: the enumeration costs the number of terms, not (order + 1)^d
    rows = [tuple(c.count(i) for i in range(d)) for c in itertools.combinations_with_replacement(range(d + 1), order)]
    rows.sort(key=lambda a: (sum(a), tuple(-x for x in a)))
    return np.array(rows, dtype=int).reshape(-1, d)


def _basis_1d(germ: str, order: int, xi: np.ndarray) -> np.ndarray:
    """Orthonormal polynomials 0..order of the germ at ``xi``, shape (order + 1, N) (chaospy)."""
    import chaospy  # local: heavy (chaospy)

    dist = chaospy.Normal(0.0, 1.0) if germ == "normal" else chaospy.Uniform(-1.0, 1.0)
    polys = chaospy.generate_expansion(order, dist, normed=True)
    return np.asarray(polys(xi), dtype=float).reshape(order + 1, -1)


@dataclass(frozen=True)
@frozen_arrays
class PCE:
    """A polynomial chaos expansion y ~ sum_alpha c_alpha Psi_alpha(xi) in orthonormal polynomials.

    Attributes
    ----------
    names : tuple of str
        Parameters (one germ each).
    germs : tuple of str
        ``"normal"`` or ``"uniform"`` per parameter.
    order : int
        Total degree.
    indices : ndarray of int, shape (P, d)
        Multi-indices, constant first.
    coefficients : ndarray, shape (P,)
    n_samples : int
        Samples of the least-squares fit.
    loo_error : float
        Relative leave-one-out error of the fit (0 = exact); above about 1e-2 the order or the
        sample count is too small.
    """

    names: tuple
    germs: tuple
    order: int
    indices: np.ndarray
    coefficients: np.ndarray
    n_samples: int
    loo_error: float

    @property
    def mean(self) -> float:
        """The constant coefficient."""
        return float(self.coefficients[0])

    @property
    def variance(self) -> float:
        """Sum of the squared non-constant coefficients."""
        return float(np.sum(self.coefficients[1:] ** 2))

    @property
    def std(self) -> float:
        """sqrt(variance)."""
        return math.sqrt(self.variance)

    @property
    def sobol_first(self) -> np.ndarray:
        """First-order Sobol indices, shape (d,): terms in parameter i alone, over the variance."""
        alpha = self.indices[1:]
        c2 = self.coefficients[1:] ** 2
        var = max(c2.sum(), 1e-300)
        only = (alpha > 0) & ((alpha > 0).sum(axis=1, keepdims=True) == 1)
        return (only * c2[:, None]).sum(axis=0) / var

    @property
    def sobol_total(self) -> np.ndarray:
        """Total Sobol indices, shape (d,): every term involving parameter i, over the variance."""
        alpha = self.indices[1:]
        c2 = self.coefficients[1:] ** 2
        var = max(c2.sum(), 1e-300)
        return ((alpha > 0) * c2[:, None]).sum(axis=0) / var

    def __call__(self, xi: Any) -> np.ndarray:
        """The expansion at germ values ``xi``, shape (N, d) -> (N,)."""
        return _design(self.germs, self.order, self.indices, np.atleast_2d(xi)) @ self.coefficients


def _design(germs, order, indices, xi) -> np.ndarray:
    basis = [_basis_1d(g, order, xi[:, i]) for i, g in enumerate(germs)]
    out = np.ones((xi.shape[0], indices.shape[0]))
    for i, b in enumerate(basis):
        out *= b[indices[:, i]].T
    return out


def fit_pce(distributions: list[Distribution], u: Any, values: Any, order: int = 3) -> PCE:
    """Least-squares polynomial chaos expansion of sampled outputs.

    Parameters
    ----------
    distributions : list of Distribution, length d
    u : array_like, shape (N, d)
        Unit coordinates of the samples (as drawn by :func:`unit_samples`).
    values : array_like, shape (N,)
        Output at each sample; non-finite samples are dropped.
    order : int
        Total degree of the expansion, >= 1.

    Returns
    -------
    PCE

    Raises
    ------
    ConfigError
        When there are fewer finite samples than twice the number of terms.

    Examples
    --------
    >>> d = [Distribution("normal", 1.0, 0.5, name="x"), Distribution("uniform", 0.0, 2.0, name="y")]
    >>> u = unit_samples(40, 2, "lhs", seed=1)
    >>> x = np.column_stack([di.inv(u[:, i]) for i, di in enumerate(d)])
    >>> p = fit_pce(d, u, 2.0 * x[:, 0] + 3.0 * x[:, 1], order=1)
    >>> round(p.mean, 9), round(p.variance, 9)     # 2 + 3, 4 (0.25) + 9 (1/3)
    (5.0, 4.0)
    """
    order = int(order)
    if order < 1:
        raise ConfigError(f"uq.order: must be >= 1 (got {order})")
    u = np.atleast_2d(np.asarray(u, dtype=float))
    y = np.asarray(values, dtype=float).ravel()
    keep = np.isfinite(y)
    u, y = u[keep], y[keep]
    d = len(distributions)
    indices = _multi_indices(d, order)
    if y.size < 2 * indices.shape[0]:
        raise ConfigError(
            f"sampling.n: a PCE of order {order} in {d} parameters has {indices.shape[0]} terms and "
            f"needs at least {2 * indices.shape[0]} finite samples (got {y.size})"
        )
    germs = tuple(di.germ for di in distributions)
    xi = np.column_stack([di.germ_values(u[:, i]) for i, di in enumerate(distributions)])
    a = _design(germs, order, indices, xi)
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    # leave-one-out residuals from the hat matrix
    q, _ = np.linalg.qr(a)
    h = np.einsum("ij,ij->i", q, q)
    resid = (y - a @ coef) / np.clip(1.0 - h, 1e-12, None)
    var_y = y.var()
    loo = float(np.mean(resid**2) / var_y) if var_y > 0 else 0.0
    return PCE(tuple(di.name for di in distributions), germs, order, indices, coef, int(y.size), loo)


@dataclass(frozen=True)
@frozen_arrays
class SobolEstimate:
    """Monte-Carlo Sobol indices (SALib, Saltelli design).

    Attributes
    ----------
    first, total : ndarray, shape (d,)
    first_conf, total_conf : ndarray, shape (d,)
        95 % bootstrap confidence half-widths.
    """

    first: np.ndarray
    total: np.ndarray
    first_conf: np.ndarray
    total_conf: np.ndarray


def saltelli_sobol(values: Any, d: int, seed: int = 0) -> SobolEstimate:
    """First and total Sobol indices from outputs on the Saltelli design of :func:`unit_samples`.

    Parameters
    ----------
    values : array_like, shape (n (d + 2),)
        Output at each design point, in the order of the design.
    d : int
        Number of parameters.
    seed : int
        Seed of SALib's bootstrap of the confidence intervals.
    """
    from SALib.analyze import sobol as salib_sobol  # local: heavy (SALib)

    y = np.asarray(values, dtype=float).ravel()
    if y.size % (d + 2) or not np.all(np.isfinite(y)):
        raise ConfigError("uq: the Saltelli estimators need a finite output at every point of the Saltelli design")
    problem = {"num_vars": d, "names": [f"x{i}" for i in range(d)], "bounds": [[0.0, 1.0]] * d}
    r = salib_sobol.analyze(problem, y, calc_second_order=False, seed=seed)
    return SobolEstimate(np.asarray(r["S1"]), np.asarray(r["ST"]), np.asarray(r["S1_conf"]), np.asarray(r["ST_conf"]))


def sample_function(
    fn: Callable[[np.ndarray], np.ndarray],
    distributions: list[Distribution],
    n: int,
    method: str = "lhs",
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw samples and evaluate ``fn`` on them (a helper for functions given in closed form).

    Parameters
    ----------
    fn : callable
        ``x (N, d) -> y (N,)``.
    distributions : list of Distribution
        One law per parameter (d of them).
    n : int
        Number of samples N.
    method : str
        Sampling method of :func:`unit_samples` (default Latin hypercube).
    seed : int
        Random seed.

    Returns
    -------
    u : ndarray, shape (N, d)
        Unit-hypercube coordinates.
    x : ndarray, shape (N, d)
        Parameter values [SI].
    y : ndarray, shape (N,)
        ``fn(x)``.
    """
    u = unit_samples(n, len(distributions), method, seed)
    x = np.column_stack([di.inv(u[:, i]) for i, di in enumerate(distributions)])
    return u, x, np.asarray(fn(x), dtype=float)


__all__.append("sample_function")
