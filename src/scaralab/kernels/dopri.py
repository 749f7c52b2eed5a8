"""The Dormand-Prince 5(4) pair and its step loop on the servo-driven arm's right-hand side, compiled.

The tableau (C, A, B, E and the dense-output matrix P of scipy's ``RK45``) is defined here once: the
resumable integrator of the servo simulations (:class:`scaralab.control._ode.DormandPrince`) uses it for any
right-hand side; for the plants whose law the kernels run (every one but a ``flexible-link`` plant with both
quasi-static and dynamic bending vectors) its step loop runs as
:func:`dopri_advance`, the same steps (scipy's step-size control, error norm, initial-step rule and quartic
dense output) on :func:`scaralab.kernels.servo.closed_loop_rows`, compiled by numba so that a batch of moves
costs microseconds per step instead of the ~70 us of an interpreted right-hand side.  The sums of the stages
run in a fixed order (numpy's dot products in the interpreted integrator may sum in another): the two agree
to rounding, not bit for bit (tested).  Importing this module does not import numba.
"""

from __future__ import annotations

import math

import numpy as np

from scaralab.kernels import servo as servo_module
from scaralab.kernels.servo import closed_loop_rows

__all__ = [
    "HELPERS",
    "LOOPS",
    "SAFETY",
    "MIN_FACTOR",
    "MAX_FACTOR",
    "C",
    "A",
    "B",
    "E",
    "P",
    "ERROR_EXPONENT",
    "N_STAGES",
    "STATE_FIELDS",
    "BUDGET",
    "STEP_TOO_SMALL",
    "dopri_advance",
]

#: no helpers of its own, and the step loop of this module
HELPERS = ()
LOOPS = ("dopri_advance",)
#: the servo law's compiled helpers and loops (its closed loop, which the steps call) are reused, not compiled again
BUILT_ON = (servo_module,)

# scipy.integrate._ivp.rk: SAFETY, MIN_FACTOR, MAX_FACTOR and the RK45 tableau
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)
ERROR_EXPONENT = -1 / (4 + 1)  # error estimator order 4
N_STAGES = 6

#: the integrator's scalars in :func:`dopri_advance`'s ``st`` array, in order
STATE_FIELDS = (
    "t",
    "h_abs",
    "t_old",
    "rtol",
    "atol",
    "max_step",
    "max_step_until",
    "t_bound",
    "nfev",
    "max_calls",
    "n_steps",
    "min_step",
)
#: :func:`dopri_advance`'s status: the right-hand-side budget ran out; the step fell below the minimum
BUDGET = 1
STEP_TOO_SMALL = 2


def dopri_advance(
    st, y, f, k, y_old, t_eval, i_out, out, t_end, rows, t0, dt, last, nb, ns, iz, itau, servo, pi, cl, limited, aw,
    curved, energy, par, fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc,
):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """Accepted Dormand-Prince steps on :func:`~scaralab.kernels.servo.closed_loop_rows` until t >= ``t_end``.

    scipy's ``RungeKutta._step_impl`` (the step bounded by ``max_step`` while t < ``max_step_until``, at
    least 10 ulp of t, rejected trials repeated with smaller steps, the step cut to end at ``t_bound``) and,
    after each accepted step, the quartic dense output at the output times it passed.

    Parameters
    ----------
    st : ndarray, shape (12,)
        The integrator's scalars (:data:`STATE_FIELDS`; t_old NaN before the first step), updated in place.
    y, f : ndarray, shape (n,)
        State and its derivative at t, updated in place.
    k : ndarray, shape (7, n)
        Stage storage (the last step's stages on return: the dense output of outputs at or before t).
    y_old : ndarray, shape (n,)
        The state at the start of the last step, updated in place.
    t_eval : ndarray, shape (m,)
        Increasing output times [s].
    i_out : int
        The first output not yet written.
    out : ndarray, shape (n, m)
        Outputs, written in place.
    t_end : float
        Time to reach [s].
    rows, t0, dt, last, nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, energy, par, fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc
        The right-hand side's arguments (:func:`~scaralab.kernels.servo.closed_loop_rows`).

    Returns
    -------
    status : int
        0, or :data:`BUDGET` (more than ``max_calls`` evaluations), or :data:`STEP_TOO_SMALL` (``st``'s
        ``min_step`` then holds the limit, ``t`` the time).
    i_out : int
        The first output not yet written.
    """
    n = y.size
    m = t_eval.size
    t = st[0]
    h_abs = st[1]
    rtol = st[3]
    atol = st[4]
    max_step = st[5]
    until = st[6]
    t_bound = st[7]
    nfev = st[8]
    max_calls = st[9]
    root_n = n**0.5
    y_new = np.empty(n)
    y_tmp = np.empty(n)
    q = np.empty((n, 4))
    i = i_out
    status = 0
    while t < t_end:
        step_max = max_step if t < until else math.inf
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        if h_abs > step_max:
            h_abs = step_max
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        t_new = t
        while True:
            if h_abs < min_step:
                status = STEP_TOO_SMALL
                st[11] = min_step
                break
            t_new = t + h_abs
            if t_new - t_bound > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            nfev += N_STAGES
            if nfev > max_calls:
                status = BUDGET
                break
            for j in range(n):
                k[0, j] = f[j]
            for s in range(1, N_STAGES + 1):  # the stages, then f at the new state (one call site: inlined once)
                if s < N_STAGES:
                    for j in range(n):
                        acc = 0.0
                        for r in range(s):
                            acc += k[r, j] * A[s, r]
                        y_tmp[j] = y[j] + acc * h
                    t_s = t + C[s] * h
                else:
                    for j in range(n):
                        acc = 0.0
                        for r in range(N_STAGES):
                            acc += k[r, j] * B[r]
                        y_new[j] = y[j] + h * acc
                        y_tmp[j] = y_new[j]
                    t_s = t + h
                closed_loop_rows(
                    t_s, y_tmp, rows, t0, dt, last, nb, ns, iz, itau, servo, pi, cl, limited, aw, curved, energy,
                    par, fd, nq, sparts, kinv, seg, nf, mparts, kbend, cbend, sc, k[s],
                )  # fmt: skip
            err = 0.0
            for j in range(n):
                ya = abs(y[j])
                yb = abs(y_new[j])
                big = ya if (ya > yb or ya != ya) else yb  # np.maximum (NaN kept)
                acc = 0.0
                for r in range(N_STAGES + 1):
                    acc += k[r, j] * E[r]
                x = acc * h / (atol + big * rtol)
                err += x * x
            error_norm = math.sqrt(err) / root_n
            if error_norm < 1:
                if error_norm == 0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm**ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            shrink = SAFETY * error_norm**ERROR_EXPONENT
            h_abs *= shrink if shrink > MIN_FACTOR else MIN_FACTOR  # max(MIN_FACTOR, shrink), NaN -> MIN_FACTOR
            rejected = True
        if status:
            break
        t_old = t
        for j in range(n):
            y_old[j] = y[j]
            y[j] = y_new[j]
            f[j] = k[N_STAGES, j]
        t = t_new
        st[2] = t_old
        st[10] += 1
        first = i
        while i < m and t_eval[i] <= t:
            i += 1
        if i > first:
            hh = t - t_old
            for j in range(n):
                for c in range(4):
                    acc = 0.0
                    for r in range(N_STAGES + 1):
                        acc += k[r, j] * P[r, c]
                    q[j, c] = acc
            for col in range(first, i):
                x = (t_eval[col] - t_old) / hh
                x2 = x * x
                x3 = x2 * x
                x4 = x3 * x
                for j in range(n):
                    out[j, col] = hh * (q[j, 0] * x + q[j, 1] * x2 + q[j, 2] * x3 + q[j, 3] * x4) + y_old[j]
    st[0] = t
    st[1] = h_abs
    st[8] = nfev
    return status, i
