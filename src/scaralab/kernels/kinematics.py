"""The array entry points of the kinematics loops (:mod:`scaralab.kernels.trig`): FK, Jacobian, IK, sin/cos, atan2.

The loops of :mod:`scaralab.kinematics.closed_form`, one pass over memory each, run by
:func:`scaralab.kernels.engine.run` (compiled by numba, or interpreted for a few poses: the same bits).
Importing this module does not import numba.
"""

from __future__ import annotations

import numpy as np

from scaralab.kernels.engine import flat, run
from scaralab.kernels.trig import LIMIT_PENDING, REDUCTION_LIMIT

__all__ = ["REDUCTION_LIMIT", "LIMIT_PENDING", "sincos", "atan2", "fk", "jacobian", "ik"]


def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(sin x, cos x)`` of the kernels' trigonometry, elementwise (for tests and benchmarks).

    Parameters
    ----------
    x : array_like
        Angles [rad], any shape.

    Returns
    -------
    sin, cos : ndarray
        Same shape as ``x``, float64.
    """
    x = np.asarray(x, dtype=np.float64)
    s, c = np.empty(x.shape), np.empty(x.shape)
    run("sincos_loop", x.size, (flat(x),), (), (s.reshape(-1), c.reshape(-1)))
    return s, c


def atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The IK kernel's ``atan2(y, x)`` [rad] in [-pi, pi], elementwise (for tests and benchmarks).

    Parameters
    ----------
    y, x : array_like
        Broadcastable coordinates.

    Returns
    -------
    ndarray
        The angle [rad]; NaN where both are zero or both infinite.
    """
    y, x = np.broadcast_arrays(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64))
    out = np.empty(x.shape)
    run("atan2_loop", x.size, (flat(y), flat(x)), (), (out.reshape(-1),))
    return out


def fk(q1: np.ndarray, q2: np.ndarray, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Tip (x, y) [m] of equal-shape float64 arrays q1, q2 [rad] (the loop of :func:`closed_form.forward`)."""
    x, y = np.empty(q1.shape), np.empty(q1.shape)
    run("fk_loop", x.size, (flat(q1), flat(q2)), (float(a), float(b)), (x.reshape(-1), y.reshape(-1)))
    return x, y


def jacobian(q1: np.ndarray, q2: np.ndarray, a: float, b: float) -> np.ndarray:
    """Jacobian [m/rad], shape ``q1.shape + (2, 2)``, of equal-shape float64 arrays q1, q2 [rad]."""
    jac = np.empty(q1.shape + (2, 2))
    run("jacobian_loop", q1.size, (flat(q1), flat(q2)), (float(a), float(b)), (jac.reshape(-1),))
    return jac


def ik(x: np.ndarray, y: np.ndarray, a: float, b: float, sign: float, tol: float,
       limits: tuple[float, float, float, float] | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One IK branch of equal-shape float64 arrays x, y [m]: ``(q1, q2, status, pending)``.

    ``status`` holds the IKStatus codes, plus ``LIMIT_PENDING`` for the ``pending`` valid entries outside
    ``limits`` ``(lo1, hi1, lo2, hi2)`` [rad] (within 1e-12 rad) that the caller still has to check.
    """
    q1, q2 = np.empty(x.shape), np.empty(x.shape)
    status = np.empty(x.shape, dtype=np.int8)
    check = limits is not None
    lo1, hi1, lo2, hi2 = limits if check else (0.0, 0.0, 0.0, 0.0)
    pending = run("ik_loop", x.size, (flat(x), flat(y)),
                   (float(a), float(b), float(sign), float(tol), check, float(lo1), float(hi1), float(lo2), float(hi2)),
                   (q1.reshape(-1), q2.reshape(-1), status.reshape(-1)))
    return q1, q2, status, int(pending)
