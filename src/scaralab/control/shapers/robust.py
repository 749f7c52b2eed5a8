"""The robust shaper over a band: specified insensitivity (SI) and its optimiser.

SI, specified insensitivity (Singhose, Seering & Singer [1]): V <= V_tol over a
given band [f_lo, f_hi].  Formulation used here (:func:`si`): n impulses
*equally spaced* by Δ; for given (n, Δ) the peak of V over 41 frequencies of
the band is minimised over the amplitudes (A_i >= 0, Σ A_i = 1) as a linear
programme (|z| bounded by the largest projection on 32 directions, an outer
polygon; :func:`scipy.optimize.linprog`, HiGHS), which is convex; Δ is the
smallest spacing on which that peak meets V_tol (a scan in steps of 5 % of
the band-top period, then bisection), n = 3, 4, ... up to 12 until feasible;
the result is checked on a 400-point grid of the band (tested).  Equal spacing
is a restriction: the optimum of [1] over free times can be a little shorter.
With damping the bound is put on the residual relative to the unshaped command
*at the same instant*, R = |Σ A_i e^{(ζω + jω_d) t_i}| = V e^{ζω t_n} >= V
(:func:`~scaralab.control.shapers.measures.same_instant_residual`): V's reference, the unshaped command
delayed to the last impulse, would credit the shaper with the decay during its own length,
and the programme would buy its 5 % with a late, tiny last impulse (at ζ = 0.7 a
shaper whose R is 150 %); bounding R keeps both promises.  The spacing scan is in
damped periods; damping ratios above :data:`SI_MAX_DAMPING` are refused.  A spacing is refused without
its LP when the dual weights of a recent LP already prove it infeasible (:class:`_SiSearch`).

References
----------
.. [1] W. Singhose, W. Seering, N. Singer, "Input shaping for vibration reduction
   with specified insensitivity to modeling errors", Japan-USA Symp. on Flexible
   Automation (1996) 307-313.
"""

from __future__ import annotations

import math

import numpy as np

from scaralab.errors import ConfigError
from scaralab.control.shapers.design import V_TOL, _check_mode
from scaralab.control.shapers.measures import residual_vibration, same_instant_residual
from scaralab.control.shapers.sequence import Shaper

__all__ = [
    "SI_MAX_DAMPING",
    "si",
]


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


def _si_peak(
    times: np.ndarray, w: np.ndarray, zeta: float, delayed: bool = False
) -> tuple[float, np.ndarray | None, np.ndarray | None]:
    """Smallest peak (polygon bound) of V over the frequencies ``w`` for impulses at ``times``:
    (peak, amplitudes, the LP's dual weights on the rows of :func:`_si_rows`, summing to 1)."""
    from scipy.optimize import linprog  # local: heavy (scipy.optimize)

    proj = _si_rows(times, w, zeta, delayed)
    n = times.size
    c = np.zeros(n + 1)
    c[-1] = 1.0
    a_ub = np.hstack([proj, -np.ones((proj.shape[0], 1))])
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=np.zeros(proj.shape[0]),
        A_eq=np.hstack([np.ones((1, n)), [[0.0]]]),
        b_eq=[1.0],
        bounds=[(0.0, None)] * n + [(0.0, None)],
        method="highs",
    )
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


def si(
    omega_lo: float, omega_hi: float, zeta: float = 0.0, vtol: float = V_TOL, reference: str = "same-instant"
) -> Shaper:
    """Specified-insensitivity shaper [1]: V <= ``vtol`` over the band [ω_lo, ω_hi] (formulation: module docstring).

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
        raise ConfigError(
            f"SI damping ratio: at most {SI_MAX_DAMPING:g} (got {zeta:g}): a mode this damped "
            f"overshoots a step by only {100 * overshoot:.2g} % on its own and decays within a period; "
            "cancelling the rest needs impulses growing as e^(zeta w t), beyond "
            f"{SI_MAX_IMPULSES} equally spaced ones (use zv or zvd for such a mode)"
        )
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
    raise ConfigError(
        f"SI band: [{lo / (2 * math.pi):g}, {hi / (2 * math.pi):g}] Hz is too wide for "
        f"{SI_MAX_IMPULSES} equally spaced impulses at {100 * vtol:g} %"
    )
