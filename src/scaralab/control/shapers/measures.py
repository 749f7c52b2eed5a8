"""What a shaper leaves of a mode: residual vibration, its sensitivity to the frequency, the 5 % band, smoothing.

The command convolved with a shaper excites a mode (ω, ζ) with the residual vibration ratio [1]

    V(ω, ζ) = |Σ_i A_i e^{(ζω + jω_d) t_i}| e^{−ζω t_n},   ω_d = ω √(1 − ζ²)

(the residual amplitude of the shaped command relative to the unshaped one delayed to the last impulse,
:func:`residual_vibration`); relative to the unshaped command at the same instant it is
R = V e^{ζω t_n} >= V (:func:`same_instant_residual`, the bound of the SI design).

Figures of a shaper (:func:`shaper_figures`): duration t_n; residual at the
design frequency V(ω, ζ) [%]; the 5 % band, the widest interval of frequencies
around the design frequency on which V <= 5 % (:func:`band_below`); and **smoothing**, defined as
the path deviation the shaper causes at a tool-point acceleration a: a command
p(t) convolved with the shaper is, to second order in the shaper's length,
p(t − t̄) + ½ σ² p''(t − t̄) (t̄ = Σ A_i t_i the centroid delay and
σ² = Σ A_i (t_i − t̄)² the variance of the impulse times), so on a corner
taken as an arc at centripetal acceleration a (or at the tip of a reversal of
acceleration a) the shaped path cuts inside the commanded one by
s = ½ a σ² [m] (reported in mm; a straight line stays straight; :func:`smoothing`).
:func:`sensitivity_curves` gives V against the ratio of the actual to the design frequency for
shapers designed as :func:`scaralab.control.shapers.modes.design_shaper` designs them.

References
----------
.. [1] N. C. Singer, W. P. Seering, "Preshaping command inputs to reduce system
   vibration", J. Dyn. Sys. Meas. Control 112 (1990) 76-82.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.outputs import frozen_arrays
from scaralab.control.shapers.design import V_TOL, design_damping, make_shaper
from scaralab.control.shapers.sequence import Shaper
from scaralab.outputs.plottable import Plottable

__all__ = [
    "SensitivityCurves",
    "residual_vibration",
    "same_instant_residual",
    "sensitivity_curves",
    "band_below",
    "smoothing",
    "ShaperFigures",
    "shaper_figures",
]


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
    >>> from scaralab.control.shapers import zv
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


HUMP_ALLOWANCE = 0.001  # the humps of the fitted EI shapers may reach V_tol + 0.1 percentage point inside a band


def band_below(
    shaper: Shaper, omega: float, zeta: float = 0.0, level: float = V_TOL, span: float = 4.0, n: int = 8001
) -> tuple[float, float]:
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
    >>> from scaralab.control.shapers import zv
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
        return {
            "type": self.shaper.name,
            "times_s": self.shaper.times,
            "amplitudes": self.shaper.amplitudes,
            "duration_s": self.shaper.duration,
            "design_freq_hz": self.design_freq_hz,
            "damping_ratio": self.damping_ratio,
            "residual_at_design_percent": self.residual_at_design_percent,
            "band_5pct_hz": [lo, hi],
            "band_5pct_width_percent": 100.0 * (hi - lo) / self.design_freq_hz,
            "smoothing_mm": self.smoothing_mm,
            "smoothing_accel_m_s2": self.accel_m_s2,
        }


#: the sensitivity curve of :class:`ShaperFigures` spans these multiples of the design frequency [-] ...
CURVE_SPAN = (0.25, 2.0)
#: ... in this many frequencies (V varies over a fraction of the design frequency: 1200 draw it smoothly)
CURVE_POINTS = 1200
DEFAULT_SMOOTHING_ACCEL = 10.0  # [m/s^2], about 1 g: the acceleration of the smoothing figure


def shaper_figures(
    shaper: Shaper, freq_hz: float, damping_ratio: float = 0.0, accel: float = DEFAULT_SMOOTHING_ACCEL
) -> ShaperFigures:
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
    return ShaperFigures(
        shaper,
        float(freq_hz),
        float(damping_ratio),
        100.0 * float(residual_vibration(shaper, w, damping_ratio)),
        (lo / (2.0 * math.pi), hi / (2.0 * math.pi)),
        1e3 * smoothing(shaper, accel),
        float(accel),
        curve_hz,
        residual_vibration(shaper, 2.0 * np.pi * curve_hz, damping_ratio),
    )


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
        return {
            "frequency_ratio": self.frequency_ratio,
            "zeta": self.zeta,
            "residual_vibration_percent": {k: 100.0 * v for k, v in self.vibration.items()},
        }


def sensitivity_curves(
    omega: float, zeta: float = 0.0, kinds: tuple[str, ...] = ("zv", "zvd", "ei"), ratio: Any = None
) -> SensitivityCurves:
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
