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
    """Tip position (x, y) [m] of joint angles q1, q2 [rad], for :func:`scaralab.kinematics.closed_form.forward`.

    x = a cos q1 + b cos(q1 + q2), y = a sin q1 + b sin(q1 + q2), one pass over the poses
    (:func:`scaralab.kernels.trig.fk_loop`).

    Parameters
    ----------
    q1, q2 : ndarray [rad], any shape (the same for both)
        Shoulder and (relative) elbow joint angles, float64 (the caller broadcasts them).
    a, b : float
        Lengths of link 1 and link 2 [m].

    Returns
    -------
    x, y : ndarray [m], shape ``q1.shape``
        Tip coordinates (sin/cos within about 1 ulp for every finite angle; NaN for NaN or infinite
        angles).
    """
    x, y = np.empty(q1.shape), np.empty(q1.shape)
    run("fk_loop", x.size, (flat(q1), flat(q2)), (float(a), float(b)), (x.reshape(-1), y.reshape(-1)))
    return x, y


def jacobian(q1: np.ndarray, q2: np.ndarray, a: float, b: float) -> np.ndarray:
    """Tip Jacobian d(x, y)/d(q1, q2) [m/rad] per pose, for :func:`scaralab.kinematics.closed_form.jacobian`.

    ``[[-a s1 - b s12, -b s12], [a c1 + b c12, b c12]]`` with s1 = sin q1, s12 = sin(q1 + q2), c1, c12 the
    cosines, one pass over the poses (:func:`scaralab.kernels.trig.jacobian_loop`).

    Parameters
    ----------
    q1, q2 : ndarray [rad], any shape (the same for both)
        Shoulder and (relative) elbow joint angles, float64 (the caller broadcasts them).
    a, b : float
        Lengths of link 1 and link 2 [m].

    Returns
    -------
    ndarray [m/rad], shape ``q1.shape + (2, 2)``
        The Jacobian of each pose (rows: x, y; columns: q1, q2).
    """
    jac = np.empty(q1.shape + (2, 2))
    run("jacobian_loop", q1.size, (flat(q1), flat(q2)), (float(a), float(b)), (jac.reshape(-1),))
    return jac


def ik(
    x: np.ndarray,
    y: np.ndarray,
    a: float,
    b: float,
    sign: float,
    tol: float,
    limits: tuple[float, float, float, float] | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """One branch of the closed-form inverse kinematics, for :func:`scaralab.kinematics.closed_form.inverse`.

    Angles, status codes and the joint-limit test in one pass over the targets
    (:func:`scaralab.kernels.trig.ik_loop`); the caller resolves the ``pending`` entries (angles outside the
    limits that may be inside them a turn away) and raises for invalid scalar targets.

    Parameters
    ----------
    x, y : ndarray [m], any shape (the same for both)
        Tip targets, float64 (the caller broadcasts them).
    a, b : float
        Lengths of link 1 and link 2 [m].
    sign : float
        The branch: +1.0 elbow-down (q2 >= 0), -1.0 elbow-up (q2 <= 0).
    tol : float
        Radius tolerance [m] of the workspace's rims |a - b| and a + b and of the base axis (the caller
        passes ``BOUNDARY_TOLERANCE * (a + b)``): within it a target is reachable, BOUNDARY (clipped onto
        the rim) or ORIGIN.
    limits : tuple of float or None
        Joint limits ``(lo1, hi1, lo2, hi2)`` [rad] of q1 and q2 (inside within 1e-12 rad), or None for no
        joint-limit test.

    Returns
    -------
    q1, q2 : ndarray [rad], shape ``x.shape``
        Shoulder angle in [-pi, pi) and elbow angle in [-pi, pi]; NaN where the status is neither OK nor
        BOUNDARY.
    status : ndarray of int8, shape ``x.shape``
        The ``IKStatus`` codes, plus ``LIMIT_PENDING`` for the valid entries outside ``limits`` that the
        caller still has to test.
    pending : int
        How many entries of ``status`` have ``LIMIT_PENDING`` added (0 without ``limits``).
    """
    q1, q2 = np.empty(x.shape), np.empty(x.shape)
    status = np.empty(x.shape, dtype=np.int8)
    check = limits is not None
    lo1, hi1, lo2, hi2 = limits if check else (0.0, 0.0, 0.0, 0.0)
    pending = run(
        "ik_loop",
        x.size,
        (flat(x), flat(y)),
        (float(a), float(b), float(sign), float(tol), check, float(lo1), float(hi1), float(lo2), float(hi2)),
        (q1.reshape(-1), q2.reshape(-1), status.reshape(-1)),
    )
    return q1, q2, status, int(pending)
