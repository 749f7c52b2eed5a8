"""Rigid-body dynamics of the horizontal SCARA arm (fast numeric, vectorised).

The arm moves in the horizontal plane, so gravity (along the joint axes) does no
work: ``M(q) q'' + C(q, q') q' = tau``.  The quill, the tool and the payload are
lumped at the end of link 2 and turn with it (wrist held).  In joint angles
q1, q2 (q2 relative) the mass matrix is the textbook two-link one [1]_,

    M11 = J1 + J2 + m2' a^2 + 2 a s2 cos q2,   M12 = J2 + a s2 cos q2,   M22 = J2,

with J1 = I1 + m1 lc1^2 (link 1 about joint 1), and for link 2 with its lumped tip
bodies m2' (mass), s2 (first moment about joint 2) and J2 (inertia about joint 2):

    m2' = m2 + m_quill + m_tool + m_payload
    s2  = m2 lc2 + (m_quill + m_tool) b + m_payload (b + e)
    J2  = I2 + m2 lc2^2 + I_quill + I_tool + I_payload + (m_quill + m_tool) b^2 + m_payload (b + e)^2

(e: payload radial offset, taken along link 2).  The symbolic derivation that
proves these expressions lives in :mod:`scaralab.models.symbolic.flexible_joint` and its tests.

References
----------
.. [1] M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and Control*,
   Wiley 2006, §7.4 (two-link planar arm).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.kernels.arm import arm_constants, forward_dynamics_flat

__all__ = [
    "LumpedArm",
    "lumped_arm",
    "mass_matrix",
    "coriolis_matrix",
    "coriolis_vector",
    "inverse_dynamics",
    "forward_dynamics",
    "kinetic_energy",
]


@dataclass(frozen=True)
class LumpedArm:
    """The inertial constants of the two-link arm with its tip bodies lumped.

    Attributes
    ----------
    a : float
        Length of link 1 [m].
    j1 : float
        Inertia of link 1 about joint 1, I1 + m1 lc1^2 [kg m^2].
    m2 : float
        Mass of link 2 with quill, tool and payload [kg].
    s2 : float
        First moment of link 2 and its tip bodies about joint 2 [kg m].
    j2 : float
        Inertia of link 2 and its tip bodies about joint 2 [kg m^2].
    """

    a: float
    j1: float
    m2: float
    s2: float
    j2: float


def lumped_arm(robot: Any) -> LumpedArm:
    """The :class:`LumpedArm` constants of a :class:`~scaralab.robot.Scara`.

    Quill, tool (at the end of link 2) and payload (at L2 + offset) are lumped
    into link 2 by the formulas of the module docstring.

    Parameters
    ----------
    robot : Scara
        Links (length, mass [kg], ``com`` [m], ``inertia_zz`` [kg m^2]) and tip
        bodies.

    Returns
    -------
    LumpedArm
        a [m], j1 [kg m^2], m2 [kg], s2 [kg m], j2 [kg m^2].

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> arm = lumped_arm(Scara.paper())
    >>> round(arm.j1, 3), round(arm.s2, 3), round(arm.j2, 3)
    (0.333, 0.5, 0.333)
    """
    l1, l2 = robot.link1, robot.link2
    b = l2.length
    mq, mt, mp = robot.quill.mass, robot.tool.mass, robot.payload.mass
    e = robot.payload.offset
    return LumpedArm(
        a=l1.length,
        j1=l1.inertia_zz + l1.mass * l1.com**2,
        m2=l2.mass + mq + mt + mp,
        s2=l2.mass * l2.com + (mq + mt) * b + mp * (b + e),
        j2=(
            l2.inertia_zz
            + l2.mass * l2.com**2
            + robot.quill.inertia_zz
            + robot.tool.inertia_zz
            + robot.payload.inertia_zz
            + (mq + mt) * b * b
            + mp * (b + e) ** 2
        ),
    )


def _arm(robot: Any) -> LumpedArm:
    return robot if isinstance(robot, LumpedArm) else lumped_arm(robot)


def mass_matrix(robot: Any, q2: Any) -> np.ndarray:
    """Joint-space mass matrix M(q2) [kg m^2], shape ``(..., 2, 2)``; independent of q1.

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad], shape (...)
        Elbow joint angle.

    Returns
    -------
    ndarray [kg m^2], shape (..., 2, 2)
        Symmetric positive definite M(q2).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> mass_matrix(Scara.paper(), 0.0).round(3)
    array([[2.667, 0.833],
           [0.833, 0.333]])
    """
    arm = _arm(robot)
    q2 = np.asarray(q2, dtype=float)
    c = arm.a * arm.s2 * np.cos(q2)
    m = np.empty(q2.shape + (2, 2))
    m[..., 0, 0] = arm.j1 + arm.j2 + arm.m2 * arm.a**2 + 2.0 * c
    m[..., 0, 1] = arm.j2 + c
    m[..., 1, 0] = m[..., 0, 1]
    m[..., 1, 1] = arm.j2
    return m


def coriolis_matrix(robot: Any, q2: Any, dq1: Any, dq2: Any) -> np.ndarray:
    """Coriolis/centrifugal matrix C(q, q') [kg m^2/s] from the Christoffel symbols, shape ``(..., 2, 2)``.

    With h = -a s2 sin q2: C = [[h q2', h (q1' + q2')], [-h q1', 0]], so that
    M' - 2C is skew-symmetric (tested).

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad]
        Elbow joint angle (q2 relative to link 1).
    dq1, dq2 : float or array_like [rad/s]
        Joint rates; q2, dq1, dq2 broadcast to a common shape (...).

    Returns
    -------
    ndarray [kg m^2/s], shape (..., 2, 2)
        C(q, q'); C(q, q') q' is :func:`coriolis_vector`.
    """
    arm = _arm(robot)
    q2, dq1, dq2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q2, dq1, dq2)))
    h = -arm.a * arm.s2 * np.sin(q2)
    c = np.empty(q2.shape + (2, 2))
    c[..., 0, 0] = h * dq2
    c[..., 0, 1] = h * (dq1 + dq2)
    c[..., 1, 0] = -h * dq1
    c[..., 1, 1] = 0.0
    return c


def coriolis_vector(robot: Any, q2: Any, dq1: Any, dq2: Any) -> np.ndarray:
    """Coriolis and centrifugal torques C(q, q') q' [N m], shape ``(..., 2)``.

    ``h (2 q1' q2' + q2'^2, -q1'^2)`` with h = -a s2 sin q2.

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad]
        Elbow joint angle (q2 relative to link 1).
    dq1, dq2 : float or array_like [rad/s]
        Joint rates; q2, dq1, dq2 broadcast to a common shape (...).

    Returns
    -------
    ndarray [N m], shape (..., 2)
        Velocity-product torques on joints 1 and 2.
    """
    arm = _arm(robot)
    q2, dq1, dq2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q2, dq1, dq2)))
    h = -arm.a * arm.s2 * np.sin(q2)
    return np.stack([h * (2.0 * dq1 * dq2 + dq2 * dq2), -h * dq1 * dq1], axis=-1)


def inverse_dynamics(robot: Any, q2: Any, dq: Any, ddq: Any) -> np.ndarray:
    """Joint torques tau = M(q) q'' + C(q, q') q' [N m], shape ``(..., 2)``.

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad], shape (...)
        Elbow angle.
    dq, ddq : array_like, shape (..., 2)
        Joint rates (q1', q2') [rad/s] and accelerations (q1'', q2'') [rad/s^2].

    Returns
    -------
    ndarray [N m], shape (..., 2)
        Joint torques (tau1, tau2).
    """
    dq = np.asarray(dq, dtype=float)
    ddq = np.asarray(ddq, dtype=float)
    m = mass_matrix(robot, q2)
    return np.einsum("...ij,...j->...i", m, ddq) + coriolis_vector(robot, q2, dq[..., 0], dq[..., 1])


def forward_dynamics(robot: Any, q2: Any, dq: Any, tau: Any) -> np.ndarray:
    """Joint accelerations q'' = M^-1 (tau - C q') (closed-form 2x2 inverse).

    One loop over the poses (:mod:`scaralab.kernels.arm`, compiled by numba for more than a few
    poses), the M and C q' of :func:`mass_matrix` and :func:`coriolis_vector` bit for bit.

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad], shape (...)
        Elbow angle.
    dq : array_like [rad/s], shape (..., 2)
        Joint rates (q1', q2').
    tau : array_like [N m], shape (..., 2)
        Joint torques (tau1, tau2).

    Returns
    -------
    ndarray [rad/s^2], shape (..., 2)
        Joint accelerations (q1'', q2'').
    """
    q2 = np.asarray(q2, dtype=float)
    dq = np.asarray(dq, dtype=float)
    tau = np.asarray(tau, dtype=float)
    consts = [np.asarray(c) for c in arm_constants(_arm(robot), flat=False)]
    shape = np.broadcast_shapes(q2.shape, dq.shape[:-1], tau.shape[:-1], *(c.shape for c in consts if c.size > 1))

    def flat(v: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(np.broadcast_to(v, shape), dtype=float).reshape(-1)

    consts = tuple(flat(c) if c.size > 1 else c.reshape(1) for c in consts)
    dd1, dd2 = forward_dynamics_flat(
        consts, flat(q2), flat(dq[..., 0]), flat(dq[..., 1]), flat(tau[..., 0]), flat(tau[..., 1])
    )
    out = np.empty(shape + (2,))
    out[..., 0] = dd1.reshape(shape)
    out[..., 1] = dd2.reshape(shape)
    return out


def kinetic_energy(robot: Any, q2: Any, dq: Any) -> np.ndarray:
    """Kinetic energy 1/2 q'^T M(q2) q' of the arm.

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm, or its lumped inertial constants.
    q2 : float or array_like [rad], shape (...)
        Elbow angle.
    dq : array_like [rad/s], shape (..., 2)
        Joint rates (q1', q2').

    Returns
    -------
    ndarray [J], shape (...)
        Kinetic energy of the links and the tip bodies.
    """
    dq = np.asarray(dq, dtype=float)
    return 0.5 * np.einsum("...i,...ij,...j->...", dq, mass_matrix(robot, q2), dq)
