"""When a move has settled, and what the simulation can resolve.

**Settling that does not depend on the simulated window.**  After the reference
ends the closed loop is, about the target, a stable linear time-invariant
system x' = A x (PD servo; continuous) or x_{k+1} = Φ x_k (preview controller;
sampled), with the tool-point deviation y = C x.  With the eigen-decomposition
A = V Λ V⁻¹ and z = V⁻¹ x(t_e) the modal coordinates of the state at the end of
the record t_e,

    |y(t_e + s)| <= E(s) = Σ_i ‖C v_i‖ |z_i| e^{σ_i s},   σ_i = Re λ_i  (or ln|μ_i| / dt),

an envelope that only decreases when every mode decays (σ_i < 0).  The record
*proves* that the response stays in the band ±b after t_e when
E(0) <= b − r (r: the numerical resolution below); the settling time is then
the time after the reference ends of the first sample after the last one
outside the band, and a longer record cannot change it.  Otherwise the
simulation is extended to the time at which E falls to b − r, when that is at
most :data:`~scaralab.control.policy.SETTLE_LIMIT_S` after the reference ends
(for the linear loop the envelope computed later is exactly the one predicted
now, so a longer record cannot prove more), and a move that cannot be proved
settled is reported as "not settled within N s", N the record simulated.  This is the linearisation at the target: at the sub-millimetre
deviations where it is used the neglected terms are second order.

**Numerical resolution.**  A deviation of the tool point is a difference of
joint angles of about a radian, so its resolution is set by the accuracy of
the angles, mapped to the tip by the arm's geometry:
|δp| <= (a + b) ε1 + b ε2 (|∂p/∂q1| <= a + b, |∂p/∂q2| = b), with ε_j

* adaptive integration (RK45): the local error tolerance on each angle,
  ε_j = atol + rtol · max_t |q_j|;
* fixed-step RK4 (the sampled-data loop): the Richardson estimate
  16/15 · max_t |q_j(h) − q_j(h/2)| against the run with half the step;
* exact (matrix-exponential) discretisation of the linear model: round-off,
  ε_j = eps · (n_steps · max_t |δq_j| + max_t |q_j|), eps = 2.2e-16.

Deviations below the resolution are reported as bounds ("< r mm"; JSON null
with ``..._below_resolution: true`` and ``..._bound_mm: r``), and percentages
of them as "< 100 r / reference %".
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "modal_envelope",
    "has_growing_mode",
    "GROWTH_RTOL",
    "envelope",
    "time_to_envelope",
    "tip_resolution",
    "ode_angle_resolution",
    "roundoff_angle_resolution",
    "below_resolution",
    "bounded_entries",
    "format_bounded",
    "round_up",
    "percent_of",
    "PLOT_FLOOR_FRACTION",
    "MIN_FLOOR_FRACTION",
    "stated_resolution",
    "deviation_floors",
]

EPS = float(np.finfo(float).eps)


def modal_envelope(matrix: Any, output: Any, state: Any, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients and decay rates of the modal envelope E(s) = Σ_i c_i e^{σ_i s} of y = C x.

    Parameters
    ----------
    matrix : array_like, shape (n, n)
        A (continuous, ``dt`` None) or Φ (sampled with step ``dt`` [s]) of the closed loop.
    output : array_like, shape (m, n)
        C, the tool-point deviation [m] per state unit.
    state : array_like, shape (n,)
        The state at the end of the record (deviation coordinates).
    dt : float, optional
        Sample step [s] when ``matrix`` is the sampled transition matrix Φ;
        None for a continuous state matrix A.

    Returns
    -------
    coef : ndarray, shape (n,)
        c_i = ‖C v_i‖ |z_i| [m].
    rate : ndarray, shape (n,)
        σ_i [1/s] (Re λ_i, or ln|μ_i| / dt).
    """
    a = np.asarray(matrix, dtype=float)
    c = np.asarray(output, dtype=float)
    x = np.asarray(state, dtype=float)
    lam, v = np.linalg.eig(a)
    z = np.linalg.solve(v, x.astype(complex))
    coef = np.linalg.norm(c @ v, axis=0) * np.abs(z)
    if dt is None:
        rate = lam.real
    else:
        with np.errstate(divide="ignore"):
            rate = np.log(np.abs(lam)) / float(dt)
    return coef, rate


#: a mode grows when its rate exceeds this fraction of the loop's fastest rate: an eigenvalue of a matrix
#: whose eigenvectors have a condition number up to ~1e6 is computed to ~1e6 eps ~ 2e-10 of its norm, so a
#: stable loop cannot be read as a growing one, and a marginal mode (a rigid-body drift) is not a growth
GROWTH_RTOL = 1e-9


def has_growing_mode(matrix: Any, dt: float | None = None) -> bool:
    """True when the closed loop has a mode that grows (an unstable loop: the response diverges).

    Parameters
    ----------
    matrix : array_like, shape (n, n)
        A (continuous, ``dt`` None) or Φ (sampled with step ``dt`` [s]) of the closed loop.
    dt : float, optional
        Sample step [s] when ``matrix`` is Φ.

    Returns
    -------
    bool
        Re λ > GROWTH_RTOL · max |λ| (continuous), or |μ| > 1 + GROWTH_RTOL (sampled); a matrix with
        non-finite entries counts as growing.

    Examples
    --------
    >>> has_growing_mode([[0.0, 1.0], [-4.0, -0.4]]), has_growing_mode([[0.0, 1.0], [-4.0, 0.4]])
    (False, True)
    >>> has_growing_mode([[1.001]], dt=1e-3), has_growing_mode([[0.999]], dt=1e-3)
    (True, False)
    """
    a = np.asarray(matrix, dtype=float)
    if not np.all(np.isfinite(a)):
        return True
    if a.size == 0:
        return False
    lam = np.linalg.eigvals(a)
    if dt is None:
        return bool(np.max(lam.real) > GROWTH_RTOL * max(float(np.max(np.abs(lam))), np.finfo(float).tiny))
    return bool(np.max(np.abs(lam)) > 1.0 + GROWTH_RTOL)


def envelope(coef: np.ndarray, rate: np.ndarray, s: Any) -> np.ndarray:
    """E(s) = Σ_i c_i e^{σ_i s} [m] at times ``s`` >= 0 [s] after the end of the record.

    Parameters
    ----------
    coef : ndarray [m], shape (n,)
        Modal coefficients c_i (:func:`modal_envelope`).
    rate : ndarray [1/s], shape (n,)
        Decay rates σ_i.
    s : array_like [s], shape (...)
        Times after the end of the record, >= 0.

    Returns
    -------
    ndarray [m], shape (...)
        The envelope at ``s`` (modes with c_i = 0 ignored).
    """
    s = np.asarray(s, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        terms = coef * np.exp(np.multiply.outer(s, rate))
    return np.nansum(np.where(coef > 0, terms, 0.0), axis=-1)


def time_to_envelope(coef: np.ndarray, rate: np.ndarray, level: float) -> float:
    """Smallest s >= 0 [s] with E(s) <= ``level`` [m]; inf when a non-decaying mode keeps E above it.

    Parameters
    ----------
    coef : ndarray [m], shape (n,)
        Modal coefficients c_i (:func:`modal_envelope`).
    rate : ndarray [1/s], shape (n,)
        Decay rates σ_i.
    level : float
        Tolerance [m]; inf is returned for ``level`` <= 0.

    Returns
    -------
    float
        Time after the end of the record [s] (bisection to about 1e-18 relative), or inf.
    """
    if level <= 0.0:
        return math.inf
    if envelope(coef, rate, 0.0) <= level:
        return 0.0
    live = coef > 1e-3 * level / max(coef.size, 1)
    if np.any(live & ~(rate < 0.0)):
        return math.inf
    lo, hi = 0.0, 1.0
    while envelope(coef, rate, hi) > level:
        lo, hi = hi, 2.0 * hi
        if hi > 1e9:
            return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if envelope(coef, rate, mid) > level:
            lo = mid
        else:
            hi = mid
    return hi


def tip_resolution(robot: Any, eps1: float, eps2: float) -> float:
    """Tool-point resolution [m] of joint angles known to ε1, ε2 [rad]: (a + b) ε1 + b ε2.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths a, b [m]).
    eps1, eps2 : float
        Resolution of the joint angles q1, q2 [rad].

    Returns
    -------
    float
        Worst-case tool-point resolution [m].
    """
    a, b = robot.link1.length, robot.link2.length
    return float((a + b) * eps1 + b * eps2)


def ode_angle_resolution(q: Any, rtol: float, atol: float) -> np.ndarray:
    """ε_j = atol + rtol · max_t |q_j| [rad] of an adaptive integration; ``q`` shape (n, 2).

    Parameters
    ----------
    q : array_like [rad], shape (n, 2)
        Joint-angle history.
    rtol : float
        Relative tolerance of the integration.
    atol : float
        Absolute tolerance [rad].

    Returns
    -------
    ndarray [rad], shape (2,)
        Resolution per joint.
    """
    return atol + rtol * np.abs(np.asarray(q, dtype=float)).max(axis=0)


def roundoff_angle_resolution(q: Any, q_end: Any, n_steps: int) -> np.ndarray:
    """ε_j = eps · (n_steps · max_t |q_j − q_end,j| + max_t |q_j|) [rad] of an exact linear recursion.

    Parameters
    ----------
    q : array_like [rad], shape (n, 2)
        Joint-angle history.
    q_end : array_like [rad], shape (2,)
        Final (target) joint angles.
    n_steps : int
        Number of recursion steps (round-off accumulates per step).

    Returns
    -------
    ndarray [rad], shape (2,)
        Resolution per joint (eps = machine epsilon).
    """
    q = np.asarray(q, dtype=float)
    return EPS * (n_steps * np.abs(q - np.asarray(q_end, dtype=float)).max(axis=0) + np.abs(q).max(axis=0))


def below_resolution(value: float, resolution: float) -> bool:
    """True when ``value`` is a finite number below ``resolution`` (both in the same unit).

    Parameters
    ----------
    value : float
        The quantity (any unit).
    resolution : float
        What the computation resolves (same unit).

    Returns
    -------
    bool
    """
    return bool(math.isfinite(value) and value < resolution)


def bounded_entries(key: str, stem: str, value: float, resolution_mm: float) -> dict:
    """JSON entries of a deviation [mm]: ``key`` (null below the resolution), ``{stem}_below_resolution``
    and ``{stem}_bound_mm`` (the resolution when below it, else null).

    Parameters
    ----------
    key : str
        JSON key of the value (unit-suffixed, e.g. ``"overshoot_mm"``).
    stem : str
        Prefix of the two flag keys.
    value : float
        The deviation [mm].
    resolution_mm : float
        The resolution [mm].

    Returns
    -------
    dict
        Three entries: ``key``, ``{stem}_below_resolution``, ``{stem}_bound_mm``.
    """
    below = below_resolution(value, resolution_mm)
    return {
        key: None if below or not math.isfinite(value) else float(value),
        f"{stem}_below_resolution": below,
        f"{stem}_bound_mm": float(resolution_mm) if below else None,
    }


def round_up(value: float, digits: int = 2) -> float:
    """``value`` > 0 rounded *up* to ``digits`` significant digits (a printed bound must not understate it).

    Parameters
    ----------
    value : float
        The bound (any unit); returned unchanged unless finite and > 0.
    digits : int
        Significant digits kept.

    Returns
    -------
    float
    """
    if not (math.isfinite(value) and value > 0.0):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.ceil(value / scale * (1.0 - 1e-12)) * scale


def format_bounded(value: float, resolution: float, digits: int = 3, unit: str = "") -> str:
    """``value`` with ``digits`` significant digits, or ``< r`` below the resolution, r rounded up to two
    significant digits ('-' if not finite).

    Parameters
    ----------
    value : float or None
        The quantity (any unit).
    resolution : float
        Its resolution (same unit).
    digits : int
        Significant digits printed.
    unit : str
        Appended to the number (e.g. ``" mm"``).

    Returns
    -------
    str
    """
    if value is None or not math.isfinite(value):
        return "-"
    if value < resolution:
        return f"< {float(f'{round_up(resolution):.2g}'):g}{unit}"
    return f"{value:.{digits}g}{unit}"


def percent_of(value: float, resolution: float, reference: float, reference_resolution: float) -> tuple[float, bool]:
    """100 · value / reference [%], or its bound 100 · resolution / reference when ``value`` is below its
    resolution (flag True); NaN when the reference itself is below its resolution (no ratio to give).

    Parameters
    ----------
    value : float
        The quantity (any unit).
    resolution : float
        Its resolution (same unit).
    reference : float
        The quantity it is a percentage of (any unit).
    reference_resolution : float
        The reference's resolution (its unit).

    Returns
    -------
    percent : float
        [%], or NaN.
    is_bound : bool
        True when ``percent`` is an upper bound (value below its resolution).
    """
    if not (math.isfinite(reference) and reference >= reference_resolution and reference > 0.0):
        return math.nan, False
    if below_resolution(value, resolution):
        return 100.0 * resolution / reference, True
    return 100.0 * value / reference, False


#: without a stated numerical resolution, a deviation on a log axis is drawn down to this fraction of the settling
#: band (the plot floor, named in the figure's legend)
PLOT_FLOOR_FRACTION = 1e-2
#: a log deviation axis never reaches below this fraction of the band (a resolution may be 1e-10 mm)
MIN_FLOOR_FRACTION = 1e-6


def stated_resolution(result: Any) -> float:
    """The numerical resolution a move result states [mm] (0: none stated).

    Parameters
    ----------
    result : object
        A move result; its ``resolution_mm`` [mm] is read when present.

    Returns
    -------
    float
        ``result.resolution_mm`` when it is finite and positive, else 0.0.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> stated_resolution(SimpleNamespace(resolution_mm=2e-4)), stated_resolution(SimpleNamespace())
    (0.0002, 0.0)
    """
    r = float(getattr(result, "resolution_mm", 0.0) or 0.0)
    return r if np.isfinite(r) and r > 0.0 else 0.0


def deviation_floors(results: Any) -> tuple[float, list[float]]:
    """Where the deviations of several moves stop on one log axis [mm].

    Each deviation is resolved down to its own numerical resolution (smaller deviations are not figures);
    a result without one stops at :data:`PLOT_FLOOR_FRACTION` of the smallest settling band.  The axis
    starts at the smallest of these floors, but not below :data:`MIN_FLOOR_FRACTION` of the band.

    Parameters
    ----------
    results : sequence of MoveResult
        The moves (``band_mm`` [mm] and, when stated, ``resolution_mm`` [mm]); at least one.

    Returns
    -------
    bottom : float
        The axis' lower edge [mm].
    floors : list of float
        Per result, the level below which its deviation is drawn on the floor [mm] (>= ``bottom``).

    Examples
    --------
    >>> from types import SimpleNamespace as R
    >>> deviation_floors([R(band_mm=0.1, resolution_mm=1e-5), R(band_mm=0.1)])
    (1e-05, [1e-05, 0.001])
    """
    band = min(float(r.band_mm) for r in results)
    own = [stated_resolution(r) or PLOT_FLOOR_FRACTION * band for r in results]
    bottom = max(min(own), MIN_FLOOR_FRACTION * band)
    return bottom, [max(f, bottom) for f in own]
