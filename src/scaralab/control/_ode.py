"""The explicit Runge-Kutta 5(4) integrator of the servo simulations: scipy's ``RK45``, re-stated so it can resume.

:class:`DormandPrince` performs, operation for operation, what ``scipy.integrate.solve_ivp(method="RK45")``
does (the Dormand-Prince pair, its error norm, step-size control and initial step, and its quartic dense
output at the output times; scipy 1.17's ``_ivp/rk.py``), with two additions the servo simulations need:

* it **resumes**: :meth:`DormandPrince.advance` integrates on from where the last call stopped, so a move
  whose record must be extended to prove its settling continues its integration instead of starting
  again (:func:`scaralab.control.plant.simulate` ``resume=``);
* the maximum step applies only up to ``max_step_until`` (the last reference sample): where the reference
  is held, the tolerances alone set the step.

With ``t_bound`` set to the end of the run it is solve_ivp's RK45 bit for bit (tested,
tests/control/test_ode.py).  The servo simulations leave ``t_bound`` at infinity, so the last step may
end beyond the requested time and the outputs are interpolated, as everywhere else: a run to t and a run
to t' > t resumed from it give the same bits.

Why not solve_ivp itself: ``import scipy.integrate`` costs 0.35-0.5 s of CPU (it imports scipy.special,
scipy.optimize, scipy.sparse.linalg), most of a single ``scaralab move``; and solve_ivp cannot resume.
"""

from __future__ import annotations

import bisect
import math
from typing import Any, Callable

import numpy as np

from scaralab.kernels import dopri

__all__ = ["DormandPrince"]

# scipy.integrate._ivp.rk: SAFETY, MIN_FACTOR, MAX_FACTOR and the RK45 tableau, defined once in the kernels
SAFETY, MIN_FACTOR, MAX_FACTOR = dopri.SAFETY, dopri.MIN_FACTOR, dopri.MAX_FACTOR
C, A, B, E, P = dopri.C, dopri.A, dopri.B, dopri.E, dopri.P
ERROR_EXPONENT = dopri.ERROR_EXPONENT
N_STAGES = dopri.N_STAGES
_STAGES = [(s, A[s, :s], C[s]) for s in range(1, N_STAGES)]


def _norm(x: np.ndarray) -> float:
    """RMS norm (scipy's ``common.norm``: ``np.linalg.norm(x) / sqrt(n)``, whose 1-D real case is sqrt(x.x))."""
    return math.sqrt(x.dot(x)) / x.size**0.5


class DormandPrince:
    """Explicit Runge-Kutta 5(4) (Dormand-Prince) with step-size control and dense output, resumable.

    Parameters
    ----------
    fun : callable
        ``fun(t, y) -> dy/dt``, ``y`` a 1-D float64 array of ``n`` states (returns an array or a sequence of
        ``n`` floats).
    t0 : float
        Start time [s].
    y0 : array_like, shape (n,)
        Initial state.
    rtol, atol : float
        Relative and absolute tolerances (scipy's meaning: the RMS of error / (atol + rtol |y|) < 1).
    max_step : float
        Largest step [s] while t < ``max_step_until`` (inf: none).
    max_step_until : float
        Time [s] from which on steps are not bounded by ``max_step`` (inf: always bounded).
    t_bound : float
        Time [s] the integration never steps beyond (the last step is cut to end there, as in solve_ivp);
        inf: steps end where the step control puts them.
    first_interval : float
        The interval length [s] of scipy's initial-step rule (solve_ivp: ``t_bound - t0``).
    max_calls : int
        Right-hand-side evaluations allowed before :meth:`advance` raises :class:`BudgetExceeded`.
    kernel : tuple, optional
        ``(loop, args)``: the steps run by ``loop`` (:func:`scaralab.kernels.dopri.dopri_advance`, compiled)
        on the right-hand side its ``args`` define, which must be the one ``fun`` evaluates (``fun`` then
        serves the first step's rule only).  Set or replaced on a running solver as :attr:`kernel`.
    """

    class BudgetExceeded(Exception):
        """More right-hand-side evaluations than ``max_calls``."""

    def __init__(
        self,
        fun: Callable[[float, np.ndarray], Any],
        t0: float,
        y0: Any,
        *,
        rtol: float,
        atol: float,
        max_step: float = math.inf,
        max_step_until: float = math.inf,
        t_bound: float = math.inf,
        first_interval: float | None = None,
        max_calls: int | float = math.inf,
        kernel: tuple | None = None,
    ) -> None:
        self.fun = fun
        #: ``(loop, args)`` of the compiled steps, or None (see the class parameters)
        self.kernel = kernel
        self.rtol, self.atol = float(rtol), float(atol)
        self.max_step = float(max_step)
        self.max_step_until = float(max_step_until)
        self.t_bound = float(t_bound)
        self.max_calls = max_calls
        self.nfev = 0
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.n = self.y.size
        self.f = self._call(self.t, self.y)
        interval = (self.t_bound - self.t) if first_interval is None else float(first_interval)
        self.h_abs = self._initial_step(interval)
        self._stages(np.empty((N_STAGES + 1, self.n)))
        self.t_old: float | None = None
        self.y_old: np.ndarray | None = None
        #: accepted steps so far
        self.n_steps = 0

    def _stages(self, k: np.ndarray) -> None:
        """Use ``k`` (7, n) as the stage storage, with the transposed views the step combines."""
        self.K = k
        self._kt = [k[:s].T for s, _, _ in _STAGES]
        self._kt_b = k[:-1].T
        self._kt_e = k.T

    def _call(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        if self.nfev > self.max_calls:
            raise DormandPrince.BudgetExceeded
        return np.asarray(self.fun(t, y), dtype=float)

    def _initial_step(self, interval: float) -> float:
        """scipy's ``select_initial_step`` (Hairer, Norsett, Wanner, Sec. II.4)."""
        y0, f0 = self.y, self.f
        if y0.size == 0:
            return math.inf
        interval = abs(interval)
        if interval == 0.0:
            return 0.0
        max_step = self.max_step if self.t < self.max_step_until else math.inf
        scale = self.atol + np.abs(y0) * self.rtol
        d0 = _norm(y0 / scale)
        d1 = _norm(f0 / scale)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h0 = min(h0, interval)
        y1 = y0 + h0 * f0
        f1 = self._call(self.t + h0, y1)
        d2 = _norm((f1 - f0) / scale) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1 / (4 + 1))
        return min(100 * h0, h1, interval, max_step)

    def _step(self) -> None:
        """One accepted step (rejected trials repeated with smaller steps): scipy's ``RungeKutta._step_impl``."""
        t, y, K = self.t, self.y, self.K
        rtol, atol = self.rtol, self.atol
        max_step = self.max_step if t < self.max_step_until else math.inf
        min_step = 10 * abs(math.nextafter(t, math.inf) - t)
        h_abs = self.h_abs
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        fun, stages, abs_y = self.fun, list(zip(_STAGES, self._kt)), np.abs(y)
        while True:
            if h_abs < min_step:
                raise RuntimeError(f"servo simulation failed: the step size fell below {min_step:g} s at t = {t:g} s")
            t_new = t + h_abs
            if t_new - self.t_bound > 0:
                t_new = self.t_bound
            h = t_new - t
            h_abs = abs(h)
            self.nfev += N_STAGES
            if self.nfev > self.max_calls:
                raise DormandPrince.BudgetExceeded
            K[0] = self.f
            for (s, a, c), kt in stages:  # K[s] = f(...) as float64 (what _call's asarray gives)
                dy = np.dot(kt, a) * h
                K[s] = fun(t + c * h, y + dy)
            y_new = y + h * np.dot(self._kt_b, B)
            K[-1] = fun(t + h, y_new)
            f_new = K[-1].copy()
            scale = atol + np.maximum(abs_y, np.abs(y_new)) * rtol
            error_norm = _norm(np.dot(self._kt_e, E) * h / scale)
            if error_norm < 1:
                factor = MAX_FACTOR if error_norm == 0 else min(MAX_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
                if rejected:
                    factor = min(1, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
            rejected = True
        self.t_old, self.y_old = t, y
        self.t, self.y, self.h_abs, self.f = t_new, y_new, h_abs, f_new
        self.n_steps += 1

    def _dense(self, t_out: np.ndarray) -> np.ndarray:
        """The last step's quartic interpolant at ``t_out`` (scipy's ``RkDenseOutput``), shape (n, m)."""
        q = self.K.T.dot(P)
        h = self.t - self.t_old
        x = (t_out - self.t_old) / h
        p = np.empty((4, x.size))  # the powers x, x^2, x^3, x^4 as scipy's cumprod forms them
        p[0] = x
        np.multiply(x, x, out=p[1])
        np.multiply(p[1], x, out=p[2])
        np.multiply(p[2], x, out=p[3])
        y = h * np.dot(q, p)
        y += self.y_old[:, None]
        return y

    def advance(self, t_end: float, t_eval: np.ndarray) -> np.ndarray:
        """Integrate until t >= ``t_end``; the states at the output times ``t_eval`` passed on the way.

        Parameters
        ----------
        t_end : float
            Time [s] to reach (at most ``t_bound``).
        t_eval : ndarray, shape (m,)
            Increasing output times [s] in [t, t_end] of the state before the call (a time equal to that
            start is taken from the step that ends there, or for the first call the initial state).

        Returns
        -------
        ndarray, shape (n, m)
            The states at ``t_eval`` (as solve_ivp: each from the step whose end is the first at or after it).
        """
        t_eval = np.asarray(t_eval, dtype=float)
        times = t_eval.tolist()
        out = np.empty((self.n, t_eval.size))
        i = 0
        if self.t_old is None:  # the initial state at t0, as solve_ivp's first step interpolates it (x = 0)
            while i < t_eval.size and t_eval[i] <= self.t:
                out[:, i] = self.y
                i += 1
        elif i < t_eval.size and t_eval[0] <= self.t:  # outputs at or before the current time: the last step
            j = bisect.bisect_right(times, self.t)
            out[:, :j] = self._dense(t_eval[:j])
            i = j
        if self.kernel is not None and self.t < t_end:
            self._advance_kernel(t_end, t_eval, out, i)
            return out
        while self.t < t_end:
            self._step()
            j = bisect.bisect_right(times, self.t, i)
            if j > i:
                out[:, i:j] = self._dense(t_eval[i:j])
                i = j
        return out

    def _advance_kernel(self, t_end: float, t_eval: np.ndarray, out: np.ndarray, i: int) -> None:
        """The steps of :meth:`advance` by the compiled loop of :attr:`kernel` (the same steps as :meth:`_step`)."""
        loop, args = self.kernel
        nan = math.nan
        st = np.array(
            [
                self.t,
                self.h_abs,
                nan if self.t_old is None else self.t_old,
                self.rtol,
                self.atol,
                self.max_step,
                self.max_step_until,
                self.t_bound,
                float(self.nfev),
                float(self.max_calls),
                float(self.n_steps),
                0.0,
            ]
        )
        y, f = self.y.copy(), self.f.copy()
        y_old = self.y.copy() if self.y_old is None else self.y_old.copy()
        status, _ = loop(st, y, f, self.K, y_old, np.ascontiguousarray(t_eval), i, out, float(t_end), *args)
        self.nfev, self.n_steps = int(st[8]), int(st[10])
        if status == dopri.BUDGET:
            raise DormandPrince.BudgetExceeded
        if status == dopri.STEP_TOO_SMALL:
            raise RuntimeError(f"servo simulation failed: the step size fell below {st[11]:g} s at t = {st[0]:g} s")
        self.t, self.h_abs = float(st[0]), float(st[1])
        if not math.isnan(st[2]):
            self.t_old = float(st[2])
            self.y_old = y_old
        self.y, self.f = y, f

    def copy(self) -> "DormandPrince":
        """An independent copy (the stages are the only state changed in place).

        Returns
        -------
        DormandPrince
        """
        new = object.__new__(DormandPrince)
        new.__dict__.update(self.__dict__)
        new._stages(self.K.copy())
        return new

    def subset(
        self, keep: np.ndarray, fun: Callable[[float, np.ndarray], Any], rtol: float, atol: float
    ) -> "DormandPrince":
        """A solver that integrates on the state components ``keep`` only (independent runs of a batch).

        Parameters
        ----------
        keep : ndarray of int
            State indices kept.
        fun : callable
            The right-hand side of the kept components.
        rtol, atol : float
            Their tolerances.

        Returns
        -------
        DormandPrince
            At this solver's time and step size, with the kept states, derivatives and last step.
        """
        new = object.__new__(DormandPrince)
        new.__dict__.update(self.__dict__)
        new.fun, new.rtol, new.atol = fun, float(rtol), float(atol)
        new.y, new.f = self.y[keep].copy(), self.f[keep].copy()
        new.n = new.y.size
        new._stages(self.K[:, keep].copy())
        new.y_old = None if self.y_old is None else self.y_old[keep].copy()
        return new
