"""Normalised rest-to-rest time laws ``s(tau)``, ``tau = t / T in [0, 1]``, in closed form.

:class:`TimeLaw` gives ``s``, ``s'``, ``s''`` (and the jerk) of the constant,
trapezoidal-velocity, cubic, quintic and jerk-limited double-S (S-curve) laws;
:mod:`scaralab.kinematics.trajectory` runs paths with them (and re-exports these names).

References
----------
.. [1] L. Biagiotti, C. Melchiorri, *Trajectory Planning for Automatic Machines and
   Robots*, Springer 2008, §2-3 (polynomial, trapezoidal and double-S laws).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError

__all__ = ["TIME_LAWS", "TimeLaw", "time_law"]

TIME_LAWS = ("constant", "trapezoidal", "cubic", "quintic", "s-curve")


@dataclass(frozen=True)
class TimeLaw:
    """A normalised rest-to-rest time law ``s(tau)``, ``tau = t / T in [0, 1]``.

    Parameters
    ----------
    name : {"constant", "trapezoidal", "cubic", "quintic", "s-curve"}
        ``constant``: s = tau (uniform speed, e.g. a circle at constant angular
        speed; not rest-to-rest). ``cubic``: 3 tau^2 - 2 tau^3. ``quintic``:
        10 tau^3 - 15 tau^4 + 6 tau^5. ``trapezoidal``: constant acceleration
        for ``accel_fraction`` of the time, cruise, symmetric deceleration.
        ``s-curve``: jerk-limited double-S, the acceleration ramps linearly
        during ``jerk_fraction`` of each acceleration phase.
    accel_fraction : float
        Acceleration-phase fraction of the duration, 0 < f <= 0.5
        (trapezoidal and s-curve).
    jerk_fraction : float
        Fraction of the acceleration phase with non-zero jerk, 0 < g <= 0.5
        (s-curve; 0.5 gives a triangular acceleration pulse).

    Raises
    ------
    ConfigError
        For an unknown ``name`` or a fraction outside (0, 0.5].

    Examples
    --------
    >>> s, ds, dds = TimeLaw("quintic").evaluate(0.5)
    >>> float(s), float(ds), float(dds)
    (0.5, 1.875, 0.0)
    """

    name: str = "quintic"
    accel_fraction: float = 0.25
    jerk_fraction: float = 0.25

    def __post_init__(self) -> None:
        if self.name not in TIME_LAWS:
            raise ConfigError(f"law: must be one of {', '.join(TIME_LAWS)} (got {self.name!r})")
        f = float(self.accel_fraction)
        g = float(self.jerk_fraction)
        if not (math.isfinite(f) and 0.0 < f <= 0.5):
            raise ConfigError(f"accel_fraction: must satisfy 0 < f <= 0.5 (got {self.accel_fraction!r})")
        if not (math.isfinite(g) and 0.0 < g <= 0.5):
            raise ConfigError(f"jerk_fraction: must satisfy 0 < g <= 0.5 (got {self.jerk_fraction!r})")
        object.__setattr__(self, "accel_fraction", f)
        object.__setattr__(self, "jerk_fraction", g)

    def evaluate(self, tau: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of the normalised law at ``tau``.

        Parameters
        ----------
        tau : float or array_like [-], shape (...)
            Normalised time ``t / T``; clipped to [0, 1].

        Returns
        -------
        s, ds, dds : ndarray [-], shape (...)
            ``s(tau)``, ``ds/dtau`` and ``d2s/dtau2``; multiply by the distance, the
            distance / T and the distance / T^2 for physical units.

        Examples
        --------
        >>> s, ds, dds = TimeLaw("cubic").evaluate([0.0, 1.0])
        >>> s.tolist(), ds.tolist()
        ([0.0, 1.0], [0.0, 0.0])
        """
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
        if self.name == "constant":
            return tau.copy(), np.ones_like(tau), np.zeros_like(tau)
        if self.name == "cubic":
            return 3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2, 6 - 12 * tau
        if self.name == "quintic":
            return (
                10 * tau**3 - 15 * tau**4 + 6 * tau**5,
                30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                60 * tau - 180 * tau**2 + 120 * tau**3,
            )
        if self.name == "trapezoidal":
            return _trapezoidal(tau, self.accel_fraction)
        return _s_curve(tau, self.accel_fraction, self.jerk_fraction)

    def jerk(self, tau: Any) -> np.ndarray:
        """Third derivative ``d3s/dtau3`` of the normalised law at ``tau``.

        Piecewise constant for the S-curve; the impulses of the trapezoidal law (whose
        acceleration jumps) are not represented, so it returns 0 there.

        Parameters
        ----------
        tau : float or array_like [-], shape (...)
            Normalised time ``t / T``; clipped to [0, 1].

        Returns
        -------
        ndarray [-], shape (...)
            ``d3s/dtau3``; multiply by distance / T^3 for the physical jerk.
        """
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
        if self.name in ("constant", "trapezoidal"):
            return np.zeros_like(tau)
        if self.name == "cubic":
            return np.full_like(tau, -12.0)
        if self.name == "quintic":
            return 60 - 360 * tau + 360 * tau**2
        knots, acc = _s_curve_knots(self.accel_fraction, self.jerk_fraction)
        k = np.clip(np.searchsorted(knots, tau, side="right") - 1, 0, len(knots) - 2)
        return (acc[k + 1] - acc[k]) / (knots[k + 1] - knots[k]) / _s_curve_end(self.accel_fraction, self.jerk_fraction)

    @property
    def peak_velocity(self) -> float:
        """max ds/dtau (multiply by distance / T for the physical peak speed), in closed form:
        1 (constant), 3/2 (cubic), 15/8 (quintic), 1/(1 - f) (trapezoidal and S-curve: the
        symmetric profiles cruise for 1 - 2f and s(1) = v (1 - f))."""
        return {"constant": 1.0, "cubic": 1.5, "quintic": 1.875}.get(self.name, 1.0 / (1.0 - self.accel_fraction))

    @property
    def peak_acceleration(self) -> float:
        """max |d2s/dtau2| (multiply by distance / T^2), in closed form: 6 (cubic), 10/sqrt(3)
        (quintic), 1/(f (1 - f)) (trapezoidal), 1/(f (1 - g)(1 - f)) (S-curve)."""
        if self.name == "constant":
            return 0.0
        if self.name == "cubic":
            return 6.0
        if self.name == "quintic":
            return 10.0 / math.sqrt(3.0)
        f = self.accel_fraction
        if self.name == "trapezoidal":
            return 1.0 / (f * (1.0 - f))
        # S-curve: the acceleration plateau A gives v = A f (1 - g) = 1 / (1 - f)
        return 1.0 / (f * (1.0 - self.jerk_fraction) * (1.0 - f))


def _trapezoidal(tau: np.ndarray, f: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = 1.0 / (1.0 - f)
    acc = v / f
    s = np.where(
        tau < f,
        0.5 * acc * tau**2,
        np.where(tau <= 1.0 - f, 0.5 * acc * f * f + v * (tau - f), 1.0 - 0.5 * acc * (1.0 - tau) ** 2),
    )
    ds = np.where(tau < f, acc * tau, np.where(tau <= 1.0 - f, v, acc * (1.0 - tau)))
    dds = np.where(tau < f, acc, np.where(tau <= 1.0 - f, 0.0, -acc))
    return s, ds, dds


def _s_curve_knots(f: float, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Knots and (unnormalised, unit-amplitude) acceleration values of the double-S law."""
    tj = g * f
    knots = np.array([0.0, tj, f - tj, f, 1.0 - f, 1.0 - f + tj, 1.0 - tj, 1.0])
    acc = np.array([0.0, 1.0, 1.0, 0.0, 0.0, -1.0, -1.0, 0.0])
    return knots, acc


def _piecewise_linear_accel(knots: np.ndarray, acc: np.ndarray, tau: np.ndarray):
    """Exact integrals of a piecewise-linear acceleration (zero-length intervals allowed)."""
    h = np.diff(knots)
    with np.errstate(divide="ignore", invalid="ignore"):
        m = np.where(h > 0, np.diff(acc) / np.where(h > 0, h, 1.0), 0.0)
    v_k = np.concatenate([[0.0], np.cumsum(acc[:-1] * h + 0.5 * m * h * h)])
    s_k = np.concatenate([[0.0], np.cumsum(v_k[:-1] * h + 0.5 * acc[:-1] * h * h + m * h**3 / 6.0)])
    k = np.clip(np.searchsorted(knots, tau, side="right") - 1, 0, len(knots) - 2)
    u = tau - knots[k]
    a = acc[k] + m[k] * u
    v = v_k[k] + acc[k] * u + 0.5 * m[k] * u * u
    s = s_k[k] + v_k[k] * u + 0.5 * acc[k] * u * u + m[k] * u**3 / 6.0
    return s, v, a, s_k[-1]


def _s_curve_end(f: float, g: float) -> float:
    knots, acc = _s_curve_knots(f, g)
    return float(_piecewise_linear_accel(knots, acc, np.array([1.0]))[3])


def _s_curve(tau: np.ndarray, f: float, g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    knots, acc = _s_curve_knots(f, g)
    s, v, a, end = _piecewise_linear_accel(knots, acc, tau)
    return s / end, v / end, a / end


def time_law(law: str | TimeLaw, **params: Any) -> TimeLaw:
    """A :class:`TimeLaw` from its name (or pass one through).

    Parameters
    ----------
    law : str or TimeLaw
        One of :data:`TIME_LAWS`, or a ready law (returned unchanged, ``params``
        ignored).
    **params
        ``accel_fraction``, ``jerk_fraction`` [-] for a law given by name.

    Returns
    -------
    TimeLaw
        ``law`` itself, or a new law of that name.

    Raises
    ------
    ConfigError
        For an unknown name (the message names ``law``) or a fraction outside (0, 0.5].
    """
    if isinstance(law, TimeLaw):
        return law
    return TimeLaw(str(law), **params)
