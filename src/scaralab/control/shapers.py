"""Input shapers (the ZV ... three-hump EI family, SI, multi-mode) designed from the modes of the servo-driven arm.

An input shaper is a sequence of impulses A_i δ(t − t_i) with Σ A_i = 1; the
reference convolved with it excites a mode (ω, ζ) with the residual
vibration ratio [1]

    V(ω, ζ) = |Σ_i A_i e^{(ζω + jω_d) t_i}| e^{−ζω t_n},   ω_d = ω √(1 − ζ²)

(the residual amplitude of the shaped command relative to the unshaped one).
Closed forms, with K = exp(−ζπ/√(1 − ζ²)) and the damped period T_d = 2π/ω_d:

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
  (valid to ζ = 0.3 and 0.2), normalised to Σ A = 1;
* SI, specified insensitivity (Singhose, Seering & Singer [5]): V <= V_tol over a
  given band [f_lo, f_hi].  Formulation used here (:func:`si`): n impulses
  *equally spaced* by Δ; for given (n, Δ) the peak of V over 41 frequencies of
  the band is minimised over the amplitudes (A_i >= 0, Σ A_i = 1) as a linear
  programme (|z| bounded by the largest projection on 32 directions, an outer
  polygon; :func:`scipy.optimize.linprog`, HiGHS), which is convex; Δ is the
  smallest spacing on which that peak meets V_tol (a scan in steps of 5 % of
  the band-top period, then bisection), n = 3, 4, ... up to 12 until feasible;
  the result is checked on a 400-point grid of the band (tested).  Equal spacing
  is a restriction: the optimum of [5] over free times can be a little shorter.
  With damping the bound is put on the residual relative to the unshaped command
  *at the same instant*, R = |Σ A_i e^{(ζω + jω_d) t_i}| = V e^{ζω t_n} >= V
  (:func:`same_instant_residual`): V's reference, the unshaped command delayed to
  the last impulse, would credit the shaper with the decay during its own length,
  and the programme would buy its 5 % with a late, tiny last impulse (at ζ = 0.7 a
  shaper whose R is 150 %); bounding R keeps both promises.  The spacing scan is in
  damped periods; damping ratios above :data:`SI_MAX_DAMPING` are refused.

Figures of a shaper (:func:`shaper_figures`): duration t_n; residual at the
design frequency V(ω, ζ) [%]; the 5 % band, the widest interval of frequencies
around the design frequency on which V <= 5 %; and **smoothing**, defined as
the path deviation the shaper causes at a tool-point acceleration a: a command
p(t) convolved with the shaper is, to second order in the shaper's length,
p(t − t̄) + ½ σ² p''(t − t̄) (t̄ = Σ A_i t_i the centroid delay and
σ² = Σ A_i (t_i − t̄)² the variance of the impulse times), so on a corner
taken as an arc at centripetal acceleration a (or at the tip of a reversal of
acceleration a) the shaped path cuts inside the commanded one by
s = ½ a σ² [m] (reported in mm; a straight line stays straight).

Multi-mode shapers are the convolution of single-mode ones (:func:`convolve`).
The modes to shape come from the complex eigenvalues of the linearised
servo-driven flexible-joint model at the end pose
(:func:`scaralab.control.plant.linearised_servo_system`; servo damping makes it
non-proportionally damped, so the state-space eigenvalues λ = −ζω ± jω_d are
used rather than the undamped ``eigh(K, M)`` modes).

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
.. [5] W. Singhose, W. Seering, N. Singer, "Input shaping for vibration reduction
   with specified insensitivity to modeling errors", Japan-USA Symp. on Flexible
   Automation (1996) 307-313.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.outputs import frozen_arrays
from scaralab.control.plant import linearised_servo_system, reference_input
from scaralab.outputs.plottable import Plottable

__all__ = [
    "SHAPERS",
    "Shaper",
    "Mode",
    "SensitivityCurves",
    "zv",
    "zvd",
    "ei",
    "make_shaper",
    "convolve",
    "residual_vibration",
    "same_instant_residual",
    "SI_MAX_DAMPING",
    "shape_signal",
    "closed_loop_modes",
    "design_shaper",
    "design_damping",
    "EI_MAX_ZETA",
    "sensitivity_curves",
    "SHAPER_FAMILY",
    "SCHEDULABLE",
    "V_TOL",
    "mzv",
    "zvdd",
    "ei2",
    "ei3",
    "si",
    "shaper_of_type",
    "band_below",
    "smoothing",
    "ShaperFigures",
    "shaper_figures",
]

SHAPERS = ("none", "zv", "zvd", "ei")  # the shapers of `scaralab move --shaper` (designed at the end pose)
# the whole family of `scaralab shaper --type`; all but "si" have closed forms and can be scheduled
SHAPER_FAMILY = ("zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei", "si")
SCHEDULABLE = ("zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei")
V_TOL = 0.05  # the vibration tolerance of the EI family and the level of the band figures (5 %)


@dataclass(frozen=True)
@frozen_arrays
class Shaper:
    """An impulse sequence: amplitudes (sum 1) at times [s] (first at 0, ascending).

    Attributes
    ----------
    amplitudes : ndarray, shape (n,)
        Impulse amplitudes [-], summing to 1 (sorted with the times; read-only).
    times : ndarray, shape (n,)
        Impulse times [s], >= 0, ascending (read-only).
    name : str
        Shaper type or the names of the convolved shapers ("zv+zvd").
    design_omega : tuple of float
        Design frequencies [rad/s], one per shaped mode.
    design_zeta : tuple of float
        Design damping ratios [-], one per shaped mode.

    Raises
    ------
    ConfigError
        Amplitudes and times not finite 1-D arrays of equal length, a negative
        time, or amplitudes not summing to 1.
    """

    amplitudes: np.ndarray
    times: np.ndarray
    name: str = "shaper"
    design_omega: tuple[float, ...] = ()
    design_zeta: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        a = np.atleast_1d(np.asarray(self.amplitudes, dtype=float))
        t = np.atleast_1d(np.asarray(self.times, dtype=float))
        if a.shape != t.shape or a.ndim != 1 or not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            raise ConfigError("shaper: amplitudes and times must be finite 1-D arrays of equal length")
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order]
        if t[0] < 0.0:
            raise ConfigError(f"shaper: impulse times must be >= 0 s (got {t[0]:g})")
        if abs(a.sum() - 1.0) > 1e-9:
            raise ConfigError(f"shaper: amplitudes must sum to 1 (got {a.sum():.12g})")
        a.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration(self) -> float:
        """Time of the last impulse: the delay the shaper adds to a move [s]."""
        return float(self.times[-1])

    @classmethod
    def identity(cls) -> "Shaper":
        """The unshaped command (one unit impulse at 0)."""
        return cls(np.array([1.0]), np.array([0.0]), "none")

    def to_csv(self, cycle: float) -> str:
        """The impulses as CSV text, with each time rounded to a controller cycle.

        Parameters
        ----------
        cycle : float
            Controller cycle [s] (> 0).

        Returns
        -------
        str
            ``impulse, time_s, amplitude, time_quantised_s, controller_cycles``, one line per impulse.
        """
        rows = ["impulse,time_s,amplitude,time_quantised_s,controller_cycles"]
        for i, (t, a) in enumerate(zip(self.times, self.amplitudes)):
            tick = int(round(t / cycle))
            rows.append(f"{i},{t:.9g},{a:.12g},{tick * cycle:.9g},{tick}")
        return "\n".join(rows) + "\n"

    def to_dict(self) -> dict:
        """JSON-ready impulse sequence: amplitudes, ``times_s`` [s], ``duration_s`` [s], design modes [Hz]."""
        return {"name": self.name, "amplitudes": self.amplitudes, "times_s": self.times,
                "duration_s": self.duration,
                "design_freq_hz": [w / (2.0 * math.pi) for w in self.design_omega],
                "design_damping_ratio": list(self.design_zeta)}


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
    return Shaper(np.array([1.0, 2.0 * k, k * k]) / (1.0 + k) ** 2, np.array([0.0, 0.5 * td, td]), "zvd",
                  (omega,), (zeta,))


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
    t2 = 0.4999 + (0.46159 + 8.57843 * v) * v * z + (4.26169 - 108.644 * v) * v * z * z \
        + (1.75601 + 336.989 * v) * v * z ** 3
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
_EI2_T = ((0.0, 0.0, 0.0, 0.0), (0.49890, 0.16270, -0.54262, 6.16180), (0.99748, 0.18382, -1.58270, 8.17120),
          (1.49920, -0.09297, -0.28338, 1.85710))
_EI2_A = ((0.16054, 0.76699, 2.26560, -1.22750), (0.33911, 0.45081, -2.58080, 1.73650),
          (0.34089, -0.61533, -0.68765, 0.42261), (0.15997, -0.60246, 1.00280, -0.93145))
_EI3_T = ((0.0, 0.0, 0.0, 0.0), (0.49974, 0.23834, 0.44559, 12.4720), (0.99849, 0.29808, -2.36460, 23.3990),
          (1.49870, 0.10306, -2.01390, 17.0320), (1.99960, -0.28231, 0.61536, 5.40450))
_EI3_A = ((0.11275, 0.76632, 3.29160, -1.44380), (0.23698, 0.61164, -2.57850, 4.85220),
          (0.30008, -0.19062, -2.14560, 0.13744), (0.23775, -0.73297, 0.46885, -2.08650),
          (0.11244, -0.45439, 0.96382, -1.46000))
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


SI_MAX_IMPULSES = 12

#: the largest damping ratio an SI shaper is designed for: the same-instant residual (:func:`si`) over the default
#: band (f/1.2 .. 1.2 f) stays below 5 % with at most SI_MAX_IMPULSES impulses up to here (tested on a grid of ζ;
#: 0.8 is out of reach).  Beyond it the mode's envelope falls by e^(-2πζ/√(1-ζ²)) < 1e-3 per period and its own
#: step overshoot e^(-πζ/√(1-ζ²)) is below 3 %: cancelling the little that is left needs impulses growing as
#: e^(ζωt), and there is nothing a shaper could still promise
SI_MAX_DAMPING = 0.75

#: LP amplitudes at most this fraction of the largest are the solver's zeros: trailing ones are dropped, so the
#: shaper's duration is the time of its last impulse that acts
_SI_ZERO_AMPLITUDE = 1e-9
_SI_FREQS, _SI_DIRECTIONS, _SI_CHECK = 41, 32, 400


def _si_rows(times: np.ndarray, w: np.ndarray, zeta: float, delayed: bool = False) -> np.ndarray:
    """The LP's constraint rows: Re(e^(-i phi_k) z_j(w)) per (frequency, direction), shape (m*K, n); the
    same-instant ratio R, or with ``delayed`` Singer-Seering's V (times counted back from the last impulse)."""
    wd = w * math.sqrt(1.0 - zeta * zeta)
    z = np.exp((zeta * w[:, None] + 1j * wd[:, None]) * (times[None, :] - (times[-1] if delayed else 0.0)))
    phi = 2.0 * np.pi * np.arange(_SI_DIRECTIONS) / _SI_DIRECTIONS
    return (z[:, None, :] * np.exp(-1j * phi)[None, :, None]).real.reshape(-1, times.size)  # (m*K, n)


def _si_peak(times: np.ndarray, w: np.ndarray, zeta: float,
             delayed: bool = False) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """Smallest peak (polygon bound) of V over the frequencies ``w`` for impulses at ``times``:
    (peak, amplitudes, the LP's dual weights on the rows of :func:`_si_rows`, summing to 1)."""
    from scipy.optimize import linprog  # local: heavy (scipy.optimize)

    proj = _si_rows(times, w, zeta, delayed)
    n = times.size
    c = np.zeros(n + 1)
    c[-1] = 1.0
    a_ub = np.hstack([proj, -np.ones((proj.shape[0], 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(proj.shape[0]), A_eq=np.hstack([np.ones((1, n)), [[0.0]]]),
                  b_eq=[1.0], bounds=[(0.0, None)] * n + [(0.0, None)], method="highs")
    if not res.success:
        return math.inf, None, None
    lam = np.clip(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0, None)
    total = float(lam.sum())
    return float(res.x[-1]) / math.cos(math.pi / _SI_DIRECTIONS), res.x[:n], (lam / total if total > 0 else None)


#: a lower bound on the LP's peak above the target by this much [-] decides "not feasible" without solving
#: (far beyond HiGHS's 1e-7 feasibility tolerance, so the decision is the one the LP would give)
_SI_BOUND_MARGIN = 1e-6


class _SiSearch:
    """The feasibility test of the SI spacing search, with certificates from the LPs already solved.

    A spacing is refused without solving its LP when the dual weights of a recent LP prove its peak above the
    target by :data:`_SI_BOUND_MARGIN` (weak duality: for weights λ >= 0 summing to 1 on the rows P, every
    amplitude vector has max(P a) >= min_j (λᵀP)_j), so the decision is the one the LP would give.
    """

    def __init__(self, w: np.ndarray, zeta: float, target: float, delayed: bool = False) -> None:
        self.w, self.zeta, self.target, self.delayed = w, zeta, target, delayed
        self.duals: list[np.ndarray] = []

    def feasible(self, times: np.ndarray) -> bool:
        if self.duals:
            proj = _si_rows(times, self.w, self.zeta, self.delayed)
            scale = 1.0 / math.cos(math.pi / _SI_DIRECTIONS)
            if any(max(0.0, float((lam @ proj).min())) * scale > self.target + _SI_BOUND_MARGIN for lam in self.duals):
                return False
        peak, _amps, lam = _si_peak(times, self.w, self.zeta, self.delayed)
        if lam is not None:
            self.duals = [lam] + self.duals[:7]
        return peak <= self.target


def si(omega_lo: float, omega_hi: float, zeta: float = 0.0, vtol: float = V_TOL,
       reference: str = "same-instant") -> Shaper:
    """Specified-insensitivity shaper [5]: V <= ``vtol`` over the band [ω_lo, ω_hi] (formulation: module docstring).

    Parameters
    ----------
    omega_lo, omega_hi : float
        Band of natural frequencies to suppress [rad/s], 0 < ω_lo < ω_hi.
    zeta : float
        Damping ratio the band is designed for, 0 <= ζ < 1.
    vtol : float
        Largest residual vibration ratio allowed over the band, 0 < vtol < 1.
    reference : {"same-instant", "delayed"}
        What the residual is relative to: the unshaped command at the same instant (R, the default: the
        promise holds for V too) or, as designed before, Singer-Seering's V alone (the unshaped command
        delayed to the last impulse; spacing scanned in undamped periods, any damping ratio).  With damping
        a "delayed" design may owe its V to the decay during the shaper; the residual map, which simulates
        what every shaper leaves, keeps it for its comparisons.

    Returns
    -------
    Shaper
        Equally spaced impulses; ``design_omega`` the band centre √(ω_lo ω_hi).

    Raises
    ------
    ConfigError
        A band that is empty or not finite, or one too wide for :data:`SI_MAX_IMPULSES` impulses.
    """
    lo, hi = float(omega_lo), float(omega_hi)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ConfigError(f"SI band: must satisfy 0 < low < high (got {lo:g}, {hi:g} rad/s)")
    _check_mode(hi, zeta)
    if not 0.0 < vtol < 1.0:
        raise ConfigError(f"SI vtol: must satisfy 0 < vtol < 1 (got {vtol:g})")
    if reference not in ("same-instant", "delayed"):
        raise ConfigError(f"SI reference: must be same-instant or delayed (got {reference!r})")
    delayed = reference == "delayed"
    if zeta > SI_MAX_DAMPING and not delayed:
        overshoot = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
        raise ConfigError(f"SI damping ratio: at most {SI_MAX_DAMPING:g} (got {zeta:g}): a mode this damped "
                          f"overshoots a step by only {100 * overshoot:.2g} % on its own and decays within a period; "
                          "cancelling the rest needs impulses growing as e^(zeta w t), beyond "
                          f"{SI_MAX_IMPULSES} equally spaced ones (use zv or zvd for such a mode)")
    w = np.linspace(lo, hi, _SI_FREQS)
    check = np.linspace(lo, hi, _SI_CHECK)
    root = 1.0 if delayed else math.sqrt(1.0 - zeta * zeta)
    period = 2.0 * math.pi / (hi * root)
    target = vtol * (1.0 - 1e-3)
    search = _SiSearch(w, zeta, target, delayed)
    measure = residual_vibration if delayed else same_instant_residual
    for n in range(3, SI_MAX_IMPULSES + 1):
        # spacing candidates: from a quarter of the band-top (damped) period to one band-bottom (damped) period
        grid = np.arange(0.25 * period, 2.0 * math.pi / (lo * root) + 0.05 * period, 0.05 * period)
        ok_prev, found = None, None
        for d in grid:
            if search.feasible(d * np.arange(n)):
                found = d
                break
            ok_prev = d
        if found is None:
            continue
        lo_d, hi_d = (ok_prev if ok_prev is not None else 0.5 * found), found
        for _ in range(14):
            mid = 0.5 * (lo_d + hi_d)
            if search.feasible(mid * np.arange(n)):
                hi_d = mid
            else:
                lo_d = mid
        times = hi_d * np.arange(n)
        _, amps, _ = _si_peak(times, w, zeta, delayed)
        amps = np.clip(amps, 0.0, None)
        if not delayed:  # no trailing empty impulses (for V they are its delay and stay)
            keep = int(np.flatnonzero(amps > _SI_ZERO_AMPLITUDE * amps.max())[-1]) + 1
            amps, times = amps[:keep], times[:keep]
        shaper = Shaper(amps / amps.sum(), times, "si", (math.sqrt(lo * hi),), (float(zeta),))
        if float(measure(shaper, check, zeta).max()) <= vtol * (1.0 + 1e-6):
            return shaper
    raise ConfigError(f"SI band: [{lo / (2 * math.pi):g}, {hi / (2 * math.pi):g}] Hz is too wide for "
                      f"{SI_MAX_IMPULSES} equally spaced impulses at {100 * vtol:g} %")


#: Design frequencies a shaper is made for [Hz]: a robot's modes lie far inside 1 mHz .. 100 kHz; outside it
#: the impulse times are meaningless (and 2 pi f overflows to inf near 1e308 Hz).
SHAPER_FREQ_RANGE_HZ: tuple[float, float] = (1e-3, 1e5)


def shaper_of_type(kind: str, freq_hz: float, damping_ratio: float = 0.0,
                   band_hz: tuple[float, float] | None = None) -> Shaper:
    """A shaper of the family by name, for a design frequency in Hz (the ``scaralab shaper`` entry point).

    Parameters
    ----------
    kind : str
        One of :data:`SHAPER_FAMILY`.
    freq_hz : float
        Design frequency [Hz], within :data:`SHAPER_FREQ_RANGE_HZ` (for ``si`` without ``band_hz``: the
        centre of a ±20 % band).
    damping_ratio : float
        Design damping ratio, 0 <= ζ < 1 (EI family: within its curve fit's range).
    band_hz : (float, float), optional
        The SI band [Hz], within :data:`SHAPER_FREQ_RANGE_HZ`; only for ``si``.

    Returns
    -------
    Shaper
    """
    if kind not in SHAPER_FAMILY:
        raise ConfigError(f"type: must be one of {', '.join(SHAPER_FAMILY)} (got {kind!r})")
    f = float(freq_hz)
    f_lo, f_hi = SHAPER_FREQ_RANGE_HZ
    if not (math.isfinite(f) and f_lo <= f <= f_hi):
        raise ConfigError(f"freq_hz: must be between {f_lo:g} and {f_hi:g} Hz (got {freq_hz!r})")
    if band_hz is not None and not all(f_lo <= float(b) <= f_hi for b in band_hz):
        raise ConfigError(f"band_hz: must lie between {f_lo:g} and {f_hi:g} Hz (got {band_hz!r})")
    if kind == "si":
        lo, hi = band_hz if band_hz is not None else (f / 1.2, f * 1.2)
        return si(2.0 * math.pi * lo, 2.0 * math.pi * hi, damping_ratio)
    if band_hz is not None:
        raise ConfigError("band_hz: only the si shaper is designed for a band")
    return make_shaper(kind, 2.0 * math.pi * f, damping_ratio)


HUMP_ALLOWANCE = 0.001  # the humps of the fitted EI shapers may reach V_tol + 0.1 percentage point inside a band


def band_below(shaper: Shaper, omega: float, zeta: float = 0.0, level: float = V_TOL,
               span: float = 4.0, n: int = 8001) -> tuple[float, float]:
    """The band of frequencies around ``omega`` on which V <= ``level`` [rad/s].

    The band is the contiguous interval containing ``omega`` on which V <= level +
    :data:`HUMP_ALLOWANCE` (so an EI-type hump that touches the level, or a curve fit
    that overshoots it by less than 0.1 percentage point, does not split it), with its
    two edges where V crosses ``level`` itself.

    Parameters
    ----------
    shaper : Shaper
    omega : float
        Frequency the interval must contain (the design frequency) [rad/s].
    zeta : float
        Damping ratio of the plant mode.
    level : float
        Residual level (default 5 %).
    span : float
        The search runs over [ω/span, ω·span].
    n : int
        Grid points of the search (log-spaced), refined by bisection on each edge.

    Returns
    -------
    (float, float)
        (ω_low, ω_high) [rad/s]; (nan, nan) when V(ω) > level + allowance (no band at the design).
    """
    grid = omega * np.geomspace(1.0 / span, span, n)
    v = residual_vibration(shaper, grid, zeta)
    loose = level + HUMP_ALLOWANCE
    i0 = int(np.argmin(np.abs(grid - omega)))
    if v[i0] > loose:
        return math.nan, math.nan
    i_lo = i0
    while i_lo > 0 and v[i_lo - 1] <= loose:
        i_lo -= 1
    i_hi = i0
    while i_hi < n - 1 and v[i_hi + 1] <= loose:
        i_hi += 1
    # the edges: the outermost grid points at or below the level itself
    while i_lo < i_hi and v[i_lo] > level:
        i_lo += 1
    while i_hi > i_lo and v[i_hi] > level:
        i_hi -= 1
    if v[i_lo] > level:
        return math.nan, math.nan

    def edge(inside: float, outside: float) -> float:
        for _ in range(50):
            mid = 0.5 * (inside + outside)
            if float(residual_vibration(shaper, mid, zeta)) <= level:
                inside = mid
            else:
                outside = mid
        return inside

    low = edge(grid[i_lo], grid[i_lo - 1]) if i_lo > 0 else float(grid[0])
    high = edge(grid[i_hi], grid[i_hi + 1]) if i_hi < n - 1 else float(grid[-1])
    return float(low), float(high)


def smoothing(shaper: Shaper, accel: float) -> float:
    """Smoothing: the path deviation s = ½ a σ² the shaper causes at acceleration ``accel`` [m] (module docstring).

    Parameters
    ----------
    shaper : Shaper
    accel : float
        Tool-point (centripetal) acceleration on the corner [m/s^2].

    Returns
    -------
    float
        [m]; σ² = Σ A_i (t_i − t̄)², t̄ = Σ A_i t_i.

    Examples
    --------
    >>> round(smoothing(zv(2 * np.pi), 1.0), 6)  # two halves 0.5 s apart: σ² = 1/16 s²
    0.03125
    """
    a, t = shaper.amplitudes, shaper.times
    mean = float(a @ t)
    return 0.5 * float(accel) * float(a @ (t - mean) ** 2)


@dataclass(frozen=True)
@frozen_arrays
class ShaperFigures(Plottable):
    """The figures practitioners compare shapers by (module docstring), and the shaper's sensitivity curve.

    Attributes
    ----------
    shaper : Shaper
    design_freq_hz, damping_ratio : float
        The design mode [Hz], [-].
    residual_at_design_percent : float
        100 V(ω_design, ζ) [%].
    band_5pct_hz : (float, float)
        Frequencies around the design on which V <= 5 % [Hz] (nan, nan: none).
    smoothing_mm : float
        ½ a σ² at ``accel_m_s2`` [mm].
    accel_m_s2 : float
        The acceleration of the smoothing figure [m/s^2].
    curve_freq_hz : ndarray, shape (n,)
        Plant natural frequencies of the sensitivity curve [Hz], ascending, over :data:`CURVE_SPAN` times the
        design frequency (read-only).
    curve_residual : ndarray, shape (n,)
        Residual vibration V [-] (fraction of the unshaped) at ``curve_freq_hz`` with ``damping_ratio``
        (read-only).
    """

    shaper: Shaper
    design_freq_hz: float
    damping_ratio: float
    residual_at_design_percent: float
    band_5pct_hz: tuple[float, float]
    smoothing_mm: float
    accel_m_s2: float
    curve_freq_hz: np.ndarray
    curve_residual: np.ndarray

    def to_dict(self) -> dict:
        """JSON-ready figures with unit-suffixed keys (``times_s``, ``amplitudes``, ``band_5pct_hz`` ...)."""
        lo, hi = self.band_5pct_hz
        return {"type": self.shaper.name, "times_s": self.shaper.times, "amplitudes": self.shaper.amplitudes,
                "duration_s": self.shaper.duration, "design_freq_hz": self.design_freq_hz,
                "damping_ratio": self.damping_ratio, "residual_at_design_percent": self.residual_at_design_percent,
                "band_5pct_hz": [lo, hi], "band_5pct_width_percent": 100.0 * (hi - lo) / self.design_freq_hz,
                "smoothing_mm": self.smoothing_mm, "smoothing_accel_m_s2": self.accel_m_s2}


#: the sensitivity curve of :class:`ShaperFigures` spans these multiples of the design frequency [-] ...
CURVE_SPAN = (0.25, 2.0)
#: ... in this many frequencies (V varies over a fraction of the design frequency: 1200 draw it smoothly)
CURVE_POINTS = 1200
DEFAULT_SMOOTHING_ACCEL = 10.0  # [m/s^2], about 1 g: the acceleration of the smoothing figure


def shaper_figures(shaper: Shaper, freq_hz: float, damping_ratio: float = 0.0,
                   accel: float = DEFAULT_SMOOTHING_ACCEL) -> ShaperFigures:
    """Duration, residual at design, 5 % band and smoothing of ``shaper`` for the mode (freq_hz, damping_ratio).

    Parameters
    ----------
    shaper : Shaper
    freq_hz : float
        Design (plant) frequency [Hz].
    damping_ratio : float
        Plant damping ratio.
    accel : float
        Acceleration of the smoothing figure [m/s^2].

    Returns
    -------
    ShaperFigures
    """
    w = 2.0 * math.pi * float(freq_hz)
    lo, hi = band_below(shaper, w, damping_ratio)
    curve_hz = np.linspace(CURVE_SPAN[0] * float(freq_hz), CURVE_SPAN[1] * float(freq_hz), CURVE_POINTS)
    return ShaperFigures(shaper, float(freq_hz), float(damping_ratio),
                         100.0 * float(residual_vibration(shaper, w, damping_ratio)),
                         (lo / (2.0 * math.pi), hi / (2.0 * math.pi)), 1e3 * smoothing(shaper, accel), float(accel),
                         curve_hz, residual_vibration(shaper, 2.0 * np.pi * curve_hz, damping_ratio))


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


def convolve(*shapers: Shaper) -> Shaper:
    """Multi-mode shaper: the convolution of impulse sequences (times add, amplitudes multiply).

    Parameters
    ----------
    *shapers : Shaper
        The shapers convolved (none: the identity).

    Returns
    -------
    Shaper
        Coincident impulses merged; duration the sum of the durations [s]; the
        design frequencies and damping ratios of all of them.

    Examples
    --------
    >>> s = convolve(zv(2 * np.pi), zv(4 * np.pi))
    >>> s.times.tolist(), s.amplitudes.tolist()
    ([0.0, 0.25, 0.5, 0.75], [0.25, 0.25, 0.25, 0.25])
    """
    if not shapers:
        return Shaper.identity()
    a, t = np.array([1.0]), np.array([0.0])
    for s in shapers:
        a = (a[:, None] * s.amplitudes[None, :]).ravel()
        t = (t[:, None] + s.times[None, :]).ravel()
    # merge coincident impulses
    tr = np.round(t, 12)
    uniq, inv = np.unique(tr, return_inverse=True)
    amp = np.zeros(uniq.size)
    np.add.at(amp, inv, a)
    name = "+".join(s.name for s in shapers)
    return Shaper(amp / amp.sum(), uniq, name, sum((s.design_omega for s in shapers), ()),
                  sum((s.design_zeta for s in shapers), ()))


def same_instant_residual(shaper: Shaper, omega: Any, zeta: Any = 0.0) -> np.ndarray:
    """Residual of the shaped command relative to the unshaped one at the same instant, R(ω, ζ).

    R = |Σ A_i e^{(ζω + jω_d) t_i}| >= V = R e^{−ζω t_n} (:func:`residual_vibration`, whose reference is the
    unshaped command delayed to the last impulse): R does not credit a shaper with the decay of the mode during
    the shaper's own length.  Equal to V without damping.

    Parameters
    ----------
    shaper : Shaper
        The impulse sequence.
    omega : array_like [rad/s]
        Natural frequencies of the mode evaluated.
    zeta : array_like
        Damping ratios [-], 0 <= ζ < 1 (broadcast with ``omega``).

    Returns
    -------
    ndarray [-], shape broadcast(omega, zeta)
        Residual vibration relative to the unshaped command at the same time after the shaper ends.

    Examples
    --------
    >>> s = zv(2 * math.pi, 0.1)
    >>> float(same_instant_residual(s, 2 * math.pi, 0.1)) < 1e-12
    True
    """
    omega = np.asarray(omega, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    omega, zeta = np.broadcast_arrays(omega, zeta)
    wd = omega * np.sqrt(1.0 - zeta**2)
    ph = (zeta[..., None] * omega[..., None] + 1j * wd[..., None]) * shaper.times
    return np.abs(np.sum(shaper.amplitudes * np.exp(ph), axis=-1))


def residual_vibration(shaper: Shaper, omega: Any, zeta: Any = 0.0) -> np.ndarray:
    """Residual vibration ratio V(ω, ζ) of the shaped command, shape of broadcast(omega, zeta).

    V = |Σ A_i e^{(ζω + jω_d) t_i}| e^{−ζω t_n}: 1 for the unshaped command, 0 at
    a ZV/ZVD design point.

    Parameters
    ----------
    shaper : Shaper
        The impulse sequence.
    omega : array_like [rad/s]
        Natural frequencies of the mode evaluated.
    zeta : array_like
        Damping ratios [-], 0 <= ζ < 1 (broadcast with ``omega``).

    Returns
    -------
    ndarray [-], shape broadcast(omega, zeta)
        Residual vibration relative to the unshaped command.
    """
    omega = np.asarray(omega, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    omega, zeta = np.broadcast_arrays(omega, zeta)
    wd = omega * np.sqrt(1.0 - zeta**2)
    sw = zeta * omega
    t = shaper.times
    ph = (sw[..., None] + 1j * wd[..., None]) * (t - t[-1])
    return np.abs(np.sum(shaper.amplitudes * np.exp(ph), axis=-1))


def shape_signal(t: Any, values: Any, shaper: Shaper, extend: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Convolve sampled signals with the shaper: Σ A_i f(t − t_i).

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times [s]; the signals are held at their first value before
        t[0] and their last value after t[-1] (a move between rests).
    values : array_like, shape (n, ...)
        Signals sampled on ``t`` (positions, rates, accelerations alike: the
        convolution commutes with differentiation).
    shaper : Shaper
        The impulse sequence.
    extend : bool
        Extend the grid by the shaper duration so the shaped signal reaches its end.

    Returns
    -------
    t_out, shaped : ndarray
        The (extended) grid and the shaped signals, shape (m, ...).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    dt = float(t[1] - t[0])
    n_ext = int(math.ceil(shaper.duration / dt - 1e-9)) if extend else 0
    t_out = t[0] + dt * np.arange(t.size + n_ext)
    flat = v.reshape(v.shape[0], -1)
    out = np.zeros((t_out.size, flat.shape[1]))
    for a, ti in zip(shaper.amplitudes, shaper.times):
        tt = t_out - ti
        for j in range(flat.shape[1]):
            out[:, j] += a * np.interp(tt, t, flat[:, j])
    return t_out, out.reshape((t_out.size,) + v.shape[1:])


@dataclass(frozen=True)
class Mode:
    """A mode of the (non-proportionally damped) closed loop: ω [rad/s], ζ, tip participation [m per rad of reference].

    Attributes
    ----------
    omega : float
        Undamped natural frequency |λ| [rad/s].
    zeta : float
        Damping ratio −Re λ / |λ| [-].
    participation : float
        Tool-point participation [m per rad of reference] (:func:`closed_loop_modes`).
    """

    omega: float
    zeta: float
    participation: float

    @property
    def freq_hz(self) -> float:
        return self.omega / (2.0 * math.pi)


def closed_loop_modes(system: Any, input_matrix: Any = None) -> list[Mode]:
    """Underdamped modes of a LinearSystem from its state-space eigenvalues, ascending in ω
    (rigid-body modes, |λ| <= 1e-6 max |λ|, are left out).

    ``participation`` is the magnitude of the mode's residue from the
    generalized-force input ``input_matrix`` (n, m) to the tool-point deflection
    (``system.tip_matrix``), divided by |λ| (the modal contribution to a step
    response); it ranks which modes a move excites at the tool point.

    Parameters
    ----------
    system : LinearSystem
        M, C, K (n, n) and ``tip_matrix`` (2, n) [m per coordinate unit]; without
        a tip matrix the coordinates themselves are the output.
    input_matrix : array_like, shape (n, m) or (2n + r, m), optional
        Maps the inputs to generalized forces (default: the generalized forces
        themselves, m = n); a matrix with as many rows as the state space is the state input
        itself (:func:`scaralab.control.plant.reference_input`: a servo with integrator or current-loop
        states).

    Returns
    -------
    list of Mode
        Underdamped elastic modes, ascending in ω.
    """
    a, b = system.state_space()
    n = system.n
    lam, vr = np.linalg.eig(a)
    vl = np.linalg.inv(vr)
    inp = None if input_matrix is None else np.asarray(input_matrix, dtype=float)
    bin_ = b if inp is None else (inp if inp.shape[0] == a.shape[0] and inp.shape[0] != n else b @ inp)
    tip = system.tip_matrix if system.tip_matrix is not None else np.eye(n)
    c = np.hstack([tip, np.zeros((tip.shape[0], a.shape[0] - n))])
    modes = []
    # rigid-body modes (a free motor, kp = 0: a double eigenvalue 0 that eig may split into a tiny
    # complex pair) are not vibration modes: a shaper "designed" on them would last for years
    elastic = np.abs(lam) > 1e-6 * np.abs(lam).max()
    for i in np.flatnonzero((lam.imag > 1e-9) & elastic):
        w = abs(lam[i])
        res = (c @ vr[:, i:i + 1]) @ (vl[i:i + 1, :] @ bin_)
        zeta = float(-lam[i].real / w)
        if -1e-7 < zeta < 0.0:  # an undamped mode: eig's round-off may put it a hair right of the axis
            zeta = 0.0
        modes.append(Mode(float(w), zeta, float(2.0 * np.abs(res).max() / w)))
    return sorted(modes, key=lambda m: m.omega)


def design_shaper(robot: Any, q1: float, q2: float, kind: str = "zvd", n_modes: int = 1,
                  frequency_scale: float = 1.0, model: str = "flexible-joint", z: float = 0.0) -> Shaper:
    """Shaper of type ``kind`` for the dominant mode(s) of the servo-driven arm at pose (q1, q2).

    The modes are those of :func:`closed_loop_modes` on
    :func:`scaralab.control.plant.linearised_servo_system`; the ``n_modes`` with the
    largest tool-point participation are shaped (their shapers convolved).
    ``frequency_scale`` multiplies the design frequencies (to study a
    frequency error: a plant frequency 20 % above the design is
    ``frequency_scale = 1/1.2``).

    Parameters
    ----------
    robot : Scara
        The robot (with its servo gains).
    q1, q2 : float
        Joint angles of the pose [rad] (the move's end pose).
    kind : str
        Shaper type (one of :data:`SHAPERS`; "none": the identity).
    n_modes : int
        Number of modes shaped, >= 1.
    frequency_scale : float
        Factor on the design frequencies [-].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model the modes come from (:data:`scaralab.control.plant.PLANT_MODELS`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    Shaper
        The shaper, or the convolution of one per mode.

    Raises
    ------
    ConfigError
        ``n_modes`` < 1, an unknown ``kind``, or no underdamped mode at the pose.
    """
    if kind == "none":
        return Shaper.identity()
    if n_modes < 1:
        raise ConfigError(f"n_modes: must be >= 1 (got {n_modes})")
    system = linearised_servo_system(robot, q1, q2, model=model, z=z)
    inp = reference_input(robot, system)
    modes = sorted(closed_loop_modes(system, inp), key=lambda m: -m.participation)[:n_modes]
    if not modes:
        raise ConfigError("shaper: the servo-driven arm has no underdamped mode at this pose (nothing to shape)")
    parts = [make_shaper(kind, m.omega * frequency_scale, design_damping(kind, m.zeta))
             for m in sorted(modes, key=lambda m: m.omega)]
    shaper = convolve(*parts) if len(parts) > 1 else parts[0]
    return shaper


@dataclass(frozen=True)
@frozen_arrays
class SensitivityCurves(Plottable):
    """Residual vibration ratio V against the ratio of the actual to the design frequency.

    Attributes
    ----------
    frequency_ratio : ndarray, shape (n,)
        ω_actual / ω_design.
    vibration : dict
        Shaper name -> V(ω), shape (n,), in [0, ∞) (1 = unshaped).
    zeta : float
        Damping ratio used.
    """

    frequency_ratio: np.ndarray
    vibration: dict
    zeta: float

    def at(self, name: str, ratio: float) -> float:
        """V of shaper ``name`` at one frequency ratio (linear interpolation).

        Parameters
        ----------
        name : str
            A shaper of the curves (a key of ``vibration``).
        ratio : float
            ω_actual / ω_design [-] (held at the ends of the curve outside it).

        Returns
        -------
        float
            Residual vibration ratio V [-].

        Raises
        ------
        KeyError
            If there is no curve for ``name``.
        """
        return float(np.interp(ratio, self.frequency_ratio, self.vibration[name]))

    def to_dict(self) -> dict:
        return {"frequency_ratio": self.frequency_ratio, "zeta": self.zeta,
                "residual_vibration_percent": {k: 100.0 * v for k, v in self.vibration.items()}}


def sensitivity_curves(omega: float, zeta: float = 0.0, kinds: tuple[str, ...] = ("zv", "zvd", "ei"),
                       ratio: Any = None) -> SensitivityCurves:
    """Sensitivity curves V(ω/ω_design) of the shapers designed for (ω, ζ).

    The shapers are designed as :func:`design_shaper` designs them (EI with
    ζ clipped to the curve fit's 0.3) and evaluated on the mode's own ζ.

    Parameters
    ----------
    omega : float
        Design frequency of the mode [rad/s], > 0.
    zeta : float
        Damping ratio of the mode [-].
    kinds : tuple of str
        Shaper types (from :data:`SHAPERS`, not "none").
    ratio : array_like, optional
        ω_actual / ω_design [-]; default 201 points on 0.5 .. 1.5.

    Returns
    -------
    SensitivityCurves

    Raises
    ------
    ConfigError
        For an unknown kind or a bad mode.

    Examples
    --------
    >>> c = sensitivity_curves(10.0, 0.0, ("zv",))
    >>> round(c.at("zv", 1.0), 12)
    0.0
    """
    ratio = np.linspace(0.5, 1.5, 201) if ratio is None else np.asarray(ratio, dtype=float)
    # each shaper designed as design_shaper would (EI at most at zeta = 0.3), evaluated at the mode's zeta
    vib = {k: residual_vibration(make_shaper(k, omega, design_damping(k, zeta)), ratio * omega, zeta) for k in kinds}
    return SensitivityCurves(ratio, vib, float(zeta))
