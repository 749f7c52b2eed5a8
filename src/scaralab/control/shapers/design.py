"""Closed-form input shapers for one mode (ω, ζ): the ZV ... three-hump EI family, and the family by name.

Each design places impulses so that the residual vibration ratio V(ω, ζ) of the mode
(:func:`~scaralab.control.shapers.measures.residual_vibration`) vanishes at the design point, or stays below
a tolerance V_tol around it.  Closed forms, with K = exp(−ζπ/√(1 − ζ²)) and the damped period
T_d = 2π/ω_d, ω_d = ω √(1 − ζ²):

* ZV  (Singer & Seering [1]):  A = [1, K]/(1 + K), t = [0, T_d/2];
* ZVD (Singer & Seering [1]):  A = [1, 2K, K²]/(1 + K)², t = [0, T_d/2, T_d];
* EI  (Singhose, Seering & Singer [2], tolerance V_tol, default 5 %):
  undamped A = [(1 + V)/4, (1 − V)/2, (1 + V)/4], t = [0, T_d/2, T_d]; for
  ζ > 0 the curve fit of [2] (valid for 0 <= ζ <= 0.3, 0 <= V_tol <= 0.15) for
  A1, A3, t2 with A2 = 1 − A1 − A3 and t3 = T_d.

* ZVDD (Singer & Seering [1], the second derivative also zero):
  A = [1, 3K, 3K², K³]/(1 + K)³, t = [0, T_d/2, T_d, 3T_d/2];
* MZV (the "modified ZV" of Klipper's shaper_defs [4]): three impulses spaced by
  3T_d/8.  Derivation: with amplitudes (a1, a2, a1) at phases 0, 3π/4, 3π/2 the
  undamped residual vector a1 + a2 e^{j3π/4} − j a1 vanishes when a2 = √2 a1,
  and Σ A = 1 gives a1 = 1/(2 + √2) = 1 − 1/√2, a2 = √2 − 1; with damping each
  impulse is weighted by K' ^ i, K' = exp(−0.75 ζπ/√(1 − ζ²)) = e^{−ζω·3T_d/8}
  (so the damped residual vanishes too), and the amplitudes are normalised to sum 1;
* two-hump EI and three-hump EI (Singhose, Porter, Tuttle & Singer [3]): for
  ζ = 0 the closed forms of [3] with V = V_tol,
  two-hump: X = (V² (√(1 − V²) + 1))^{1/3}, A1 = A4 = (3X² + 2X + 3V²)/(16X),
  A2 = A3 = 1/2 − A1, t = [0, 1/2, 1, 3/2] T;
  three-hump: A1 = A5 = (1 + 3V + 2√(2V(V + 1)))/16, A2 = A4 = (1 − V)/4,
  A3 = 1 − 2(A1 + A2), t = [0, 1/2, 1, 3/2, 2] T;
  for ζ > 0 the cubic curve fits in ζ of the amplitudes and of the times (in
  undamped periods 1/f) for V_tol = 5 % tabulated in Klipper's shaper_defs [4]
  (valid to ζ = 0.3 and 0.2), normalised to Σ A = 1.

:func:`make_shaper` builds one of them by name; the SI shaper, designed over a band rather than at a
point, is :func:`scaralab.control.shapers.robust.si`.

References
----------
.. [1] N. C. Singer, W. P. Seering, "Preshaping command inputs to reduce system
   vibration", J. Dyn. Sys. Meas. Control 112 (1990) 76-82.
.. [2] W. Singhose, W. Seering, N. Singer, "Residual vibration reduction using
   vector diagrams to generate shaping functions", J. Mech. Des. 116 (1994)
   654-659; and "Vibration reduction using multi-hump input shapers",
   J. Dyn. Sys. Meas. Control 119 (1997) 320-326 (EI curve fits).
.. [3] W. Singhose, L. Porter, T. Tuttle, N. Singer, "Vibration reduction using
   multi-hump input shapers", J. Dyn. Sys. Meas. Control 119 (1997) 320-326
   (two- and three-hump EI closed forms).
.. [4] Klipper, klippy/extras/shaper_defs.py (D. Butyugin, 2020-2021): MZV and the
   damped curve fits of the EI, two-hump EI and three-hump EI shapers
   (formulas re-derived or re-typed from the published coefficients, not copied code).
"""

from __future__ import annotations

import math

import numpy as np

from scaralab.errors import ConfigError
from scaralab.control.shapers.sequence import Shaper

__all__ = [
    "SHAPERS",
    "zv",
    "zvd",
    "ei",
    "make_shaper",
    "design_damping",
    "EI_MAX_ZETA",
    "SCHEDULABLE",
    "V_TOL",
    "mzv",
    "zvdd",
    "ei2",
    "ei3",
]


SHAPERS = ("none", "zv", "zvd", "ei")  # the shapers of `scaralab move --shaper` (designed at the end pose)

#: the closed forms (the whole family but "si", which needs a band): they can be scheduled
SCHEDULABLE = ("zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei")
V_TOL = 0.05  # the vibration tolerance of the EI family and the level of the band figures (5 %)


def _check_mode(omega: float, zeta: float) -> tuple[float, float]:
    omega, zeta = float(omega), float(zeta)
    if not (math.isfinite(omega) and omega > 0.0):
        raise ConfigError(f"shaper frequency: must be > 0 rad/s (got {omega:g})")
    if not (math.isfinite(zeta) and 0.0 <= zeta < 1.0):
        raise ConfigError(f"shaper damping ratio: must satisfy 0 <= zeta < 1 (got {zeta:g})")
    return omega, zeta


def _k_and_period(omega: float, zeta: float) -> tuple[float, float]:
    root = math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * math.pi / root), 2.0 * math.pi / (omega * root)


def zv(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper [1]: A = [1, K]/(1 + K), t = [0, T_d/2].

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s].
    zeta : float
        Its damping ratio, 0 <= ζ < 1.

    Examples
    --------
    >>> s = zv(2 * np.pi, 0.0)
    >>> s.amplitudes.tolist(), s.times.tolist()
    ([0.5, 0.5], [0.0, 0.5])
    """
    omega, zeta = _check_mode(omega, zeta)
    k, td = _k_and_period(omega, zeta)
    return Shaper(np.array([1.0, k]) / (1.0 + k), np.array([0.0, 0.5 * td]), "zv", (omega,), (zeta,))


def zvd(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-derivative shaper [1]: A = [1, 2K, K²]/(1 + K)², t = [0, T_d/2, T_d].

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s], > 0.
    zeta : float
        Its damping ratio, 0 <= ζ < 1.

    Returns
    -------
    Shaper
        Three impulses, duration T_d = 2π / (ω √(1 − ζ²)) [s].

    Raises
    ------
    ConfigError
        If ω is not > 0 or ζ is outside [0, 1).
    """
    omega, zeta = _check_mode(omega, zeta)
    k, td = _k_and_period(omega, zeta)
    return Shaper(
        np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2, np.array([0.0, 0.5 * td, td]), "zvd", (omega,), (zeta,)
    )


def ei(omega: float, zeta: float = 0.0, vtol: float = 0.05) -> Shaper:
    """Extra-insensitive shaper [2] with vibration tolerance ``vtol`` (default 5 %).

    Undamped: A = [(1+V)/4, (1−V)/2, (1+V)/4], t = [0, T_d/2, T_d] exactly;
    damped: the curve fit of [2] (0 <= ζ <= 0.3, 0 <= V <= 0.15), which tends
    to the undamped closed form within 1e-3 as ζ → 0 (tested).

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s], > 0.
    zeta : float
        Its damping ratio, 0 <= ζ <= 0.3 (:data:`EI_MAX_ZETA`).
    vtol : float
        Tolerated residual vibration V at the design point [-], 0 < V <= 0.15.

    Returns
    -------
    Shaper
        Three impulses, duration T_d [s].

    Raises
    ------
    ConfigError
        If ω is not > 0, ζ is outside [0, 0.3] or ``vtol`` outside (0, 0.15].
    """
    omega, zeta = _check_mode(omega, zeta)
    vtol = float(vtol)
    if not 0.0 < vtol <= 0.15:
        raise ConfigError(f"EI shaper vtol: must satisfy 0 < vtol <= 0.15 (got {vtol:g})")
    if zeta > 0.3:
        raise ConfigError(f"EI shaper damping ratio: the design formulas hold for zeta <= 0.3 (got {zeta:g})")
    _, td = _k_and_period(omega, zeta)
    if zeta == 0.0:
        a = np.array([(1.0 + vtol) / 4.0, (1.0 - vtol) / 2.0, (1.0 + vtol) / 4.0])
        return Shaper(a, np.array([0.0, 0.5 * td, td]), "ei", (omega,), (zeta,))
    v, z = vtol, zeta
    a1 = 0.24968 + 0.24961 * v + (0.80008 + 1.23328 * v) * z + (0.49599 + 3.17316 * v) * z * z
    a3 = 0.25149 + 0.21474 * v + (-0.83249 + 1.41498 * v) * z + (0.85181 - 4.90094 * v) * z * z
    t2 = (
        0.4999
        + (0.46159 + 8.57843 * v) * v * z
        + (4.26169 - 108.644 * v) * v * z * z
        + (1.75601 + 336.989 * v) * v * z**3
    )
    return Shaper(np.array([a1, 1.0 - a1 - a3, a3]), np.array([0.0, t2 * td, td]), "ei", (omega,), (zeta,))


EI_MAX_ZETA = 0.3  # validity limit of the EI curve fit of [2]


def design_damping(kind: str, zeta: float) -> float:
    """Damping ratio a ``kind`` shaper is designed with for a mode of damping ``zeta``.

    Parameters
    ----------
    kind : str
        Shaper type.
    zeta : float
        Damping ratio of the mode.

    Returns
    -------
    float
        The mode's own, except for the fitted EI types above their curve fit's limit (EI and
        two-hump EI 0.3, three-hump EI 0.2), designed at the limit (the best valid fit).
    """
    limits = {"ei": EI_MAX_ZETA, "2hump_ei": EI2_MAX_ZETA, "3hump_ei": EI3_MAX_ZETA}
    return min(float(zeta), limits[kind]) if kind in limits else float(zeta)


def zvdd(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-derivative-derivative shaper [1]: A = [1, 3K, 3K², K³]/(1 + K)³, t = [0, 1, 2, 3] T_d/2.

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s].
    zeta : float
        Its damping ratio, 0 <= ζ < 1.

    Returns
    -------
    Shaper
        Four impulses over one and a half damped periods.
    """
    omega, zeta = _check_mode(omega, zeta)
    k, td = _k_and_period(omega, zeta)
    a = np.array([1.0, 3.0 * k, 3.0 * k * k, k**3]) / (1.0 + k) ** 3
    return Shaper(a, 0.5 * td * np.arange(4.0), "zvdd", (omega,), (zeta,))


def mzv(omega: float, zeta: float = 0.0) -> Shaper:
    """The MZV shaper (module docstring, [4]): three impulses 3T_d/8 apart.

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s].
    zeta : float
        Its damping ratio, 0 <= ζ < 1.

    Returns
    -------
    Shaper
        A ∝ [1 − 1/√2, (√2 − 1) K', (1 − 1/√2) K'²], t = [0, 3/8, 3/4] T_d,
        K' = exp(−0.75 ζπ/√(1 − ζ²)), normalised to Σ A = 1.
    """
    omega, zeta = _check_mode(omega, zeta)
    _, td = _k_and_period(omega, zeta)
    kk = math.exp(-0.75 * zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    a = np.array([a1, (math.sqrt(2.0) - 1.0) * kk, a1 * kk * kk])
    return Shaper(a / a.sum(), np.array([0.0, 0.375 * td, 0.75 * td]), "mzv", (omega,), (zeta,))


# Cubic curve fits in zeta of the hump EI shapers for V_tol = 5 % ([4], from [3]): rows = impulses,
# columns = coefficients of 1, zeta, zeta^2, zeta^3; times in undamped periods 1/f.
_EI2_T = (
    (0.0, 0.0, 0.0, 0.0),
    (0.49890, 0.16270, -0.54262, 6.16180),
    (0.99748, 0.18382, -1.58270, 8.17120),
    (1.49920, -0.09297, -0.28338, 1.85710),
)
_EI2_A = (
    (0.16054, 0.76699, 2.26560, -1.22750),
    (0.33911, 0.45081, -2.58080, 1.73650),
    (0.34089, -0.61533, -0.68765, 0.42261),
    (0.15997, -0.60246, 1.00280, -0.93145),
)
_EI3_T = (
    (0.0, 0.0, 0.0, 0.0),
    (0.49974, 0.23834, 0.44559, 12.4720),
    (0.99849, 0.29808, -2.36460, 23.3990),
    (1.49870, 0.10306, -2.01390, 17.0320),
    (1.99960, -0.28231, 0.61536, 5.40450),
)
_EI3_A = (
    (0.11275, 0.76632, 3.29160, -1.44380),
    (0.23698, 0.61164, -2.57850, 4.85220),
    (0.30008, -0.19062, -2.14560, 0.13744),
    (0.23775, -0.73297, 0.46885, -2.08650),
    (0.11244, -0.45439, 0.96382, -1.46000),
)
EI2_MAX_ZETA, EI3_MAX_ZETA = 0.3, 0.2  # validity of the hump curve fits [4]


def _hump_fit(omega: float, zeta: float, times: tuple, amps: tuple, name: str) -> Shaper:
    period = 2.0 * math.pi / omega
    powers = zeta ** np.arange(4)
    a = np.asarray(amps) @ powers
    return Shaper(a / a.sum(), (np.asarray(times) @ powers) * period, name, (omega,), (zeta,))


def ei2(omega: float, zeta: float = 0.0) -> Shaper:
    """Two-hump extra-insensitive shaper [3] (V_tol = 5 %, the humps of V rise to 5 %).

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s].
    zeta : float
        Damping ratio, 0 <= ζ <= 0.3 (the curve fit's range).

    Returns
    -------
    Shaper
        ζ = 0: the closed form of [3] (module docstring), times [0, 1/2, 1, 3/2] T;
        ζ > 0: the curve fit of [4], normalised.
    """
    omega, zeta = _check_mode(omega, zeta)
    if zeta > EI2_MAX_ZETA:
        raise ConfigError(f"2hump_ei damping ratio: the design formulas hold for zeta <= {EI2_MAX_ZETA} (got {zeta:g})")
    if zeta > 0.0:
        return _hump_fit(omega, zeta, _EI2_T, _EI2_A, "2hump_ei")
    v = V_TOL
    x = (v * v * (math.sqrt(1.0 - v * v) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v * v) / (16.0 * x)
    a = np.array([a1, 0.5 - a1, 0.5 - a1, a1])
    return Shaper(a, np.pi / omega * np.arange(4.0), "2hump_ei", (omega,), (zeta,))


def ei3(omega: float, zeta: float = 0.0) -> Shaper:
    """Three-hump extra-insensitive shaper [3] (V_tol = 5 %).

    Parameters
    ----------
    omega : float
        Natural frequency of the mode [rad/s].
    zeta : float
        Damping ratio, 0 <= ζ <= 0.2 (the curve fit's range).

    Returns
    -------
    Shaper
        ζ = 0: the closed form of [3], times [0, 1/2, 1, 3/2, 2] T; ζ > 0: the curve fit of [4], normalised.
    """
    omega, zeta = _check_mode(omega, zeta)
    if zeta > EI3_MAX_ZETA:
        raise ConfigError(f"3hump_ei damping ratio: the design formulas hold for zeta <= {EI3_MAX_ZETA} (got {zeta:g})")
    if zeta > 0.0:
        return _hump_fit(omega, zeta, _EI3_T, _EI3_A, "3hump_ei")
    v = V_TOL
    a1 = (1.0 + 3.0 * v + 2.0 * math.sqrt(2.0 * v * (v + 1.0))) / 16.0
    a2 = (1.0 - v) / 4.0
    a = np.array([a1, a2, 1.0 - 2.0 * (a1 + a2), a2, a1])
    return Shaper(a, np.pi / omega * np.arange(5.0), "3hump_ei", (omega,), (zeta,))


def make_shaper(kind: str, omega: float, zeta: float = 0.0) -> Shaper:
    """The shaper named ``kind`` for one mode.

    Parameters
    ----------
    kind : str
        "none" or one of :data:`SCHEDULABLE` (the closed forms; SI needs a band: :func:`si`).
    omega : float
        Natural frequency [rad/s].
    zeta : float
        Damping ratio.

    Returns
    -------
    Shaper
    """
    if kind == "none":
        return Shaper.identity()
    builders = {"zv": zv, "mzv": mzv, "zvd": zvd, "zvdd": zvdd, "ei": ei, "2hump_ei": ei2, "3hump_ei": ei3}
    if kind not in builders:
        raise ConfigError(f"shaper: must be one of {', '.join(SHAPERS)} (got {kind!r})")
    return builders[kind](omega, zeta)
