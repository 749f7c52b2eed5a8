"""Closed-form kinematics of the SCARA arm (vectorised, float64).

Two angle conventions, always explicit in the names:

* joint angles ``q1, q2`` — q2 is the elbow angle *relative* to link 1, as robot
  controllers use;
* absolute link angles ``theta1, theta2`` from +x — the paper's eqs (1)-(12),
  from the loop closure ``a e^{j theta1} + b e^{j theta2} = d + j c`` with
  d = x and c = y of the tip.  theta1 = q1, theta2 = q1 + q2.

Branches of the inverse: **elbow-down** is q2 > 0 (link 2 turns counter-clockwise
from link 1; seen from above with the arm reaching along +x, the elbow lies on
the clockwise side of the base-tip line), **elbow-up** is q2 < 0 (the textbook
"elbow above" solution).  Controllers call these left/right-handed arms.

Every function takes scalars or arrays with any leading shape and returns the
same shape; no Python loops over poses.  The paper's half-angle formulas
(printed and corrected) live in :mod:`scaralab.kinematics.paper`.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (1)-(12).
.. [2] M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and Control*,
   Wiley 2006, §3.3 (planar two-link inverse kinematics).

Why one module: forward and inverse kinematics, the Jacobian and the rates are one closed-form solution
in one angle convention, sharing its branch and limit rules; about half of the module is docstrings and
doctests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import JointLimitError, ScaraError, SingularPoseError, UnreachableError
from scaralab.kernels import kinematics as kernels
from scaralab.outputs.serialize import frozen_arrays

__all__ = [
    "BRANCHES",
    "IKStatus",
    "IKSolution",
    "link_lengths",
    "wrap_angle",
    "joint_to_absolute",
    "absolute_to_joint",
    "forward",
    "elbow",
    "tool_pose",
    "inverse",
    "inverse_pose",
    "jacobian",
    "tip_velocity",
    "tip_acceleration",
    "joint_velocities",
    "joint_accelerations",
    "manipulability",
    "condition_number",
    "within_limits",
]

BRANCHES = ("elbow-down", "elbow-up")

# Relative tolerance on the radius for "on the workspace boundary".
BOUNDARY_TOLERANCE = 1e-9


class IKStatus:
    """Status codes of :class:`IKSolution` entries."""

    OK = 0
    BOUNDARY = 1  # reachable, on |a-b| or a+b: singular, both branches coincide
    UNREACHABLE = 2
    ORIGIN = 3  # target on the base axis with a = b: q1 indeterminate
    JOINT_LIMIT = 4
    NOT_FINITE = 5

    NAMES = {
        0: "ok",
        1: "boundary (singular)",
        2: "unreachable",
        3: "origin (q1 indeterminate)",
        4: "outside joint limits",
        5: "not finite",
    }


def link_lengths(robot: Any) -> tuple[float, float]:
    """The link lengths of an arm.

    Parameters
    ----------
    robot : Scara or (a, b)
        A :class:`~scaralab.robot.Scara`, or the two link lengths [m].

    Returns
    -------
    a, b : float
        Lengths of link 1 and link 2 [m].
    """
    if hasattr(robot, "link1"):
        return robot.link1.length, robot.link2.length
    a, b = robot
    return float(a), float(b)


_TWO_PI = 2.0 * np.pi


def _mod_two_pi(u: np.ndarray) -> np.ndarray:
    """``u % (2 pi)`` (numpy's Python-style float remainder) without its slow division loop.

    For -2 pi <= u < 4 pi the remainder is u + 0.0, u - 2 pi (exact by Sterbenz's
    lemma, as is fmod) or fl(u + 2 pi) (what numpy adds after fmod for a negative u):
    u + 2 pi k with k in {-1, 0, 1}, bit for bit numpy's result (-0.0 included), in a
    few branch-free passes.  Other inputs (and NaN or inf) take ``np.mod``.
    """
    if u.size and u.min() >= -_TWO_PI and u.max() < 2.0 * _TWO_PI:
        k = (u < 0.0).astype(float)
        k -= u >= _TWO_PI
        k *= _TWO_PI
        k += u
        return k
    return np.mod(u, _TWO_PI)


def wrap_angle(angle: Any) -> np.ndarray:
    """Wrap angles to [-pi, pi) (numpy's Python-style remainder, bit for bit).

    Parameters
    ----------
    angle : array_like
        Angles [rad], any shape.

    Returns
    -------
    ndarray
        The equal angles in [-pi, pi) [rad], same shape (NaN for NaN or infinite input).
    """
    u = np.asarray(angle, dtype=float) + np.pi
    if u.ndim == 0:
        return u % _TWO_PI - np.pi
    u = _mod_two_pi(u)
    u -= np.pi
    return u


def joint_to_absolute(q1: Any, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """Absolute link angles of the paper: theta1 = q1, theta2 = q1 + q2.

    Parameters
    ----------
    q1, q2 : array_like
        Joint angles [rad] (q2 relative to link 1), broadcastable shapes.

    Returns
    -------
    theta1, theta2 : ndarray
        Link angles from +x [rad], the broadcast shape.

    Examples
    --------
    >>> [float(v) for v in joint_to_absolute(0.5, 0.25)]
    [0.5, 0.75]
    """
    q1 = np.asarray(q1, dtype=float)
    return q1.copy(), np.asarray(q1 + np.asarray(q2, dtype=float))


def absolute_to_joint(theta1: Any, theta2: Any) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles from absolute link angles: q1 = theta1, q2 = theta2 - theta1 (not wrapped).

    Parameters
    ----------
    theta1, theta2 : array_like
        Link angles from +x [rad], broadcastable shapes.

    Returns
    -------
    q1, q2 : ndarray
        Joint angles [rad], the broadcast shape.
    """
    theta1 = np.asarray(theta1, dtype=float)
    return theta1.copy(), np.asarray(np.asarray(theta2, dtype=float) - theta1)


def _angle_pair(q1: Any, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """``q1, q2`` as float64 arrays of their broadcast shape."""
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    if q1.shape != q2.shape:
        q1, q2 = np.broadcast_arrays(q1, q2)
    return q1, q2


def forward(robot: Any, q1: Any, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """Tip position (x, y) [m] from joint angles [rad]: the real and imaginary parts of
    ``a e^{j theta1} + b e^{j theta2}`` (the loop closure behind eqs (1)-(4) of [1]).

    x = a cos q1 + b cos(q1 + q2), y = a sin q1 + b sin(q1 + q2), in one pass over the poses
    (:mod:`scaralab.kernels.kinematics`, compiled by numba; sin/cos within about 1 ulp for every finite
    angle, NaN for NaN or infinite angles).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Shoulder and elbow joint angles [rad], broadcastable shapes.

    Returns
    -------
    x, y : ndarray or float
        Tip coordinates [m], the broadcast shape of ``q1`` and ``q2`` (numpy floats for scalars).

    Examples
    --------
    >>> x, y = forward((1.0, 1.0), 0.0, np.pi / 2)
    >>> float(x), float(y)
    (1.0, 1.0)
    """
    a, b = link_lengths(robot)
    x, y = kernels.fk(*_angle_pair(q1, q2), a, b)
    if x.ndim == 0:
        return x[()], y[()]
    return x, y


def elbow(robot: Any, q1: Any, q2: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Elbow (joint 2) position (a cos q1, a sin q1).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1 : array_like
        Shoulder angle [rad], any shape.
    q2 : array_like, optional
        Accepted for symmetry with :func:`forward` and unused.

    Returns
    -------
    x, y : ndarray
        Elbow position [m], the shape of ``q1``.
    """
    a, _ = link_lengths(robot)
    q1 = np.asarray(q1, dtype=float)
    return a * np.cos(q1), a * np.sin(q1)


def tool_pose(robot: Any, q1: Any, q2: Any, z: Any = 0.0, q4: Any = 0.0) -> tuple[np.ndarray, ...]:
    """Full tool pose (x, y, z, yaw) from the four joints.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Shoulder and elbow joint angles [rad], broadcastable shapes.
    z : array_like
        Quill position [m] (0 at the top, negative downwards), passed through.
    q4 : array_like
        Wrist joint angle [rad] relative to link 2.

    Returns
    -------
    x, y, z, yaw : ndarray
        Tool point [m] and tool yaw = q1 + q2 + q4 [rad] (not wrapped).
    """
    x, y = forward(robot, q1, q2)
    q1, q2, z, q4 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q1, q2, z, q4)))
    return x, y, z + 0.0 * x, q1 + q2 + q4


@dataclass(frozen=True)
@frozen_arrays
class IKSolution:
    """Inverse-kinematics solutions of one branch.

    Attributes
    ----------
    q1, q2 : ndarray
        Joint angles [rad], q1 in [-pi, pi), q2 in [-pi, pi] -- or, for joint limits not
        containing that representative, the equal angle (mod 2 pi) within the limits;
        NaN where ``valid`` is False.
    status : ndarray of int
        :class:`IKStatus` code per target.
    branch : str
        ``"elbow-down"`` (q2 >= 0) or ``"elbow-up"`` (q2 <= 0).
    """

    q1: np.ndarray
    q2: np.ndarray
    status: np.ndarray
    branch: str

    @property
    def valid(self) -> np.ndarray:
        """Where a solution exists within the joint limits (boundary targets included).

        Returns
        -------
        ndarray of bool
            The shape of ``status``.
        """
        return (self.status == IKStatus.OK) | (self.status == IKStatus.BOUNDARY)

    @property
    def singular(self) -> np.ndarray:
        """Where the target is on the workspace boundary (stretched or folded arm, det J = 0).

        Returns
        -------
        ndarray of bool
            The shape of ``status``.
        """
        return self.status == IKStatus.BOUNDARY

    @property
    def theta1(self) -> np.ndarray:
        """Absolute angle of link 1, theta1 = q1.

        Returns
        -------
        ndarray
            theta1 [rad], the shape of ``q1``.
        """
        return self.q1

    @property
    def theta2(self) -> np.ndarray:
        """Absolute angle of link 2, theta2 = q1 + q2.

        Returns
        -------
        ndarray
            theta2 [rad], the shape of ``q1``.
        """
        return self.q1 + self.q2

    def raise_if_invalid(self, x: Any = None, y: Any = None, robot: Any = None) -> None:
        """Raise the typed error of the first invalid entry (used for scalar targets).

        Parameters
        ----------
        x, y : array_like, optional
            The targets [m] (shape of ``status``), named in the message.
        robot : Scara or (a, b), optional
            The arm, whose radii |a - b| and a + b the unreachable message quotes [m].

        Returns
        -------
        None
            When every entry is valid.

        Raises
        ------
        UnreachableError, SingularPoseError, JointLimitError, ScaraError
            By the status code of the first invalid entry.
        """
        bad = ~self.valid
        if not np.any(bad):
            return
        code = int(np.asarray(self.status)[bad].flat[0])
        where = ""
        if x is not None:
            xs = np.asarray(x, dtype=float)[np.broadcast_to(bad, np.shape(x))] if np.ndim(x) else x
            ys = np.asarray(y, dtype=float)[np.broadcast_to(bad, np.shape(y))] if np.ndim(y) else y
            where = f" ({float(np.ravel(xs)[0]):.6g}, {float(np.ravel(ys)[0]):.6g}) m"
        if code == IKStatus.UNREACHABLE:
            if robot is not None:
                a, b = link_lengths(robot)
                raise UnreachableError(
                    f"target{where} is unreachable: the radius must satisfy |a-b| = {abs(a - b):.6g} m "
                    f"<= r <= a+b = {a + b:.6g} m"
                )
            raise UnreachableError(f"target{where} is unreachable")
        if code == IKStatus.ORIGIN:
            raise SingularPoseError(
                f"target{where} is on the base axis: with a = b the shoulder angle q1 is indeterminate"
            )
        if code == IKStatus.JOINT_LIMIT:
            raise JointLimitError(f"target{where}: the {self.branch} solution is outside the joint limits")
        raise ScaraError(f"target{where}: coordinates must be finite")


def within_limits(robot: Any, q1: Any, q2: Any) -> np.ndarray:
    """Whether poses lie within the joint limits, each angle compared by its representative in [lo, lo + 2 pi).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm; a pair of lengths has no limits (everything is within).
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.

    Returns
    -------
    ndarray of bool
        True where both angles are within ``robot.limits`` (1e-12 rad tolerance), the broadcast shape.
    """
    if not hasattr(robot, "limits"):
        return np.ones(np.broadcast_shapes(np.shape(q1), np.shape(q2)), dtype=bool)
    ok = np.ones(np.broadcast_shapes(np.shape(q1), np.shape(q2)), dtype=bool)
    eps = 1e-12
    for q, (lo, hi) in ((q1, robot.limits.q1), (q2, robot.limits.q2)):
        q = np.asarray(q, dtype=float)
        if hi + eps >= lo + 2.0 * np.pi:
            # a full turn: every finite angle's representative rep <= lo + 2 pi <= hi + eps passes
            ok &= np.isfinite(q)
            continue
        # the representative of q in [lo, lo + 2 pi)
        rep = lo + (np.mod(q - lo, 2.0 * np.pi) if q.ndim == 0 else _mod_two_pi(q - lo))
        ok &= (rep <= hi + eps) | (np.abs(rep - (lo + 2.0 * np.pi)) <= eps)
    return ok


def _into_limits(robot: Any, q1: np.ndarray, q2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles outside [lo, hi] but equal to a value inside modulo 2 pi are returned as that value
    (e.g. q1 = -30 deg is reported as 330 deg for limits [0, 340] deg); others are unchanged."""
    if not hasattr(robot, "limits"):
        return q1, q2
    out = []
    for q, (lo, hi) in ((q1, robot.limits.q1), (q2, robot.limits.q2)):
        with np.errstate(invalid="ignore"):
            inside = (q >= lo - 1e-12) & (q <= hi + 1e-12)
            if inside.all():  # the usual case (e.g. full-turn limits): nothing to move, skip the remainder
                out.append(q)
                continue
            rep = lo + np.mod(q - lo, 2.0 * np.pi)
            out.append(np.where(inside | ~(rep <= hi + 1e-12), q, rep))
    return out[0], out[1]


def inverse(
    robot: Any,
    x: Any,
    y: Any,
    branch: str = "elbow-down",
    *,
    check_limits: bool = True,
    raise_on_invalid: bool | None = None,
) -> IKSolution:
    """Closed-form inverse kinematics of the two horizontal links, one branch.

    With r^2 = x^2 + y^2, cos q2 = (r^2 - a^2 - b^2) / (2ab) and
    sin q2 = ±sqrt((a+b-r)(a+b+r)(r-|a-b|)(r+|a-b|)) / (2ab), the factored form
    that stays accurate at the workspace boundary; q2 = atan2(sin q2, cos q2),
    q1 = atan2(y, x) - atan2(b sin q2, a + b cos q2) [2], evaluated as the one angle
    arg((x + jy) conj(a + b cos q2 + j b sin q2)) and wrapped to [-pi, pi).  The
    paper's half-angle form eqs (1)-(4) of [1] gives the same angles
    (:mod:`scaralab.kinematics.paper`).  Angles, status and the joint-limit test are
    one pass over the targets (:mod:`scaralab.kernels.kinematics`, compiled by numba; atan2
    within about 2 ulp); radii within ``BOUNDARY_TOLERANCE`` (a + b) of the
    boundary are clipped onto it.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (joint limits are checked when it is a :class:`Scara`).
    x, y : array_like
        Tip target [m], any broadcastable shapes.
    branch : {"elbow-down", "elbow-up"}
        elbow-down gives q2 >= 0, elbow-up q2 <= 0.
    check_limits : bool
        Mark solutions outside the joint limits invalid.
    raise_on_invalid : bool, optional
        Raise the typed error of an invalid target; default: True for scalar
        targets, False for arrays (which carry the ``status`` mask instead).

    Returns
    -------
    IKSolution
        q1, q2 [rad] and the status codes, of the broadcast shape of ``x`` and ``y``.

    Raises
    ------
    UnreachableError, SingularPoseError, JointLimitError, ScaraError
        For an invalid scalar target.

    Examples
    --------
    >>> sol = inverse((1.0, 1.0), 1.0, 1.0)
    >>> round(float(sol.q1), 12), round(float(sol.q2), 12)
    (0.0, 1.570796326795)
    """
    if branch not in BRANCHES:
        raise ScaraError(f"branch: must be one of {', '.join(BRANCHES)} (got {branch!r})")
    a, b = link_lengths(robot)
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    limits = (*robot.limits.q1, *robot.limits.q2) if check_limits and hasattr(robot, "limits") else None
    q1, q2, status, pending = kernels.ik(
        x, y, a, b, 1.0 if branch == "elbow-down" else -1.0, BOUNDARY_TOLERANCE * (a + b), limits
    )
    if pending:  # valid solutions outside [lo, hi] (within 1e-12 rad): the representative test of within_limits
        flat_status, flat_q1, flat_q2 = status.reshape(-1), q1.reshape(-1), q2.reshape(-1)
        idx = np.flatnonzero(flat_status >= kernels.LIMIT_PENDING)
        flat_status[idx] -= kernels.LIMIT_PENDING
        p1, p2 = flat_q1[idx], flat_q2[idx]
        ok = within_limits(robot, p1, p2)
        p1, p2 = _into_limits(robot, p1, p2)
        flat_status[idx[~ok]] = IKStatus.JOINT_LIMIT
        flat_q1[idx] = np.where(ok, p1, np.nan)
        flat_q2[idx] = np.where(ok, p2, np.nan)
    sol = IKSolution(q1=q1, q2=q2, status=status, branch=branch)
    if raise_on_invalid is None:
        raise_on_invalid = x.ndim == 0
    if raise_on_invalid:
        sol.raise_if_invalid(x, y, robot)
    return sol


def inverse_pose(
    robot: Any, x: Any, y: Any, z: Any = 0.0, yaw: Any = 0.0, branch: str = "elbow-down", **kwargs: Any
) -> tuple[IKSolution, np.ndarray, np.ndarray]:
    """Inverse kinematics of the full tool pose (x, y, z, yaw).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (joint limits and the quill stroke are checked for a :class:`Scara`).
    x, y : array_like
        Tool point in the plane [m], broadcastable shapes.
    z : array_like
        Quill position [m] (0 at the top, negative downwards).
    yaw : array_like
        Tool yaw from +x [rad].
    branch : {"elbow-down", "elbow-up"}
        The arm branch (:func:`inverse`).
    **kwargs
        ``check_limits``, ``raise_on_invalid`` of :func:`inverse`.

    Returns
    -------
    solution : IKSolution
        The arm joints q1, q2.
    z : ndarray
        Quill position [m], checked against the stroke (0 >= z >= -stroke) for a Scara.
    q4 : ndarray
        Wrist angle relative to link 2, yaw - q1 - q2 wrapped to [-pi, pi) [rad].
    """
    sol = inverse(robot, x, y, branch, **kwargs)
    z = np.broadcast_to(np.asarray(z, dtype=float), sol.q1.shape)
    if hasattr(robot, "quill"):
        bad = ~((z <= 1e-12) & (z >= -robot.quill.stroke - 1e-12))
        if np.any(bad & sol.valid):
            if z.ndim == 0 or kwargs.get("raise_on_invalid"):
                raise JointLimitError(
                    f"z: must lie within the quill stroke, -{robot.quill.stroke:g} m <= z <= 0 (got {float(np.ravel(z[bad])[0]):g})"
                )
            status = sol.status.copy()
            status[bad & sol.valid] = IKStatus.JOINT_LIMIT
            ok = (status == IKStatus.OK) | (status == IKStatus.BOUNDARY)
            sol = IKSolution(np.where(ok, sol.q1, np.nan), np.where(ok, sol.q2, np.nan), status, sol.branch)
    q4 = wrap_angle(np.asarray(yaw, dtype=float) - sol.q1 - sol.q2)
    return sol, z, q4


def jacobian(robot: Any, q1: Any, q2: Any) -> np.ndarray:
    """Tip Jacobian d(x, y)/d(q1, q2) [m/rad], shape ``(..., 2, 2)``.

    ``[[-a s1 - b s12, -b s12], [a c1 + b c12, b c12]]`` with s1 = sin q1, s12 = sin(q1 + q2), ...,
    in one pass over the poses (the kernel and trigonometry of :func:`forward`).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        The Jacobian [m/rad] per pose (leading shape: the broadcast shape of ``q1`` and ``q2``).

    Examples
    --------
    >>> jacobian((1.0, 1.0), 0.0, 0.0)
    array([[-0.,  0.],
           [ 2.,  1.]])
    """
    a, b = link_lengths(robot)
    return kernels.jacobian(*_angle_pair(q1, q2), a, b)


def _jacobian_determinant(robot: Any, q2: Any) -> np.ndarray:
    """det J = a b sin q2: zero with the arm stretched (q2 = 0) or folded (q2 = pi).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q2 : array_like
        Elbow angle [rad], any shape.

    Returns
    -------
    ndarray
        det J [m^2/rad^2], the shape of ``q2``.
    """
    a, b = link_lengths(robot)
    return a * b * np.sin(np.asarray(q2, dtype=float))


def _jacobian_derivative(robot: Any, q1: Any, q2: Any, dq1: Any, dq2: Any) -> np.ndarray:
    """Time derivative of the Jacobian along the motion, dJ/dt.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.
    dq1, dq2 : array_like
        Joint rates [rad/s], broadcastable with the angles.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        dJ/dt [m/(rad s)] per pose.
    """
    a, b = link_lengths(robot)
    q1, q2, dq1, dq2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (q1, q2, dq1, dq2)))
    t2 = q1 + q2
    w2 = dq1 + dq2
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(t2), np.cos(t2)
    djac = np.empty(q1.shape + (2, 2))
    djac[..., 0, 0] = -a * c1 * dq1 - b * c12 * w2
    djac[..., 0, 1] = -b * c12 * w2
    djac[..., 1, 0] = -a * s1 * dq1 - b * s12 * w2
    djac[..., 1, 1] = -b * s12 * w2
    return djac


def tip_velocity(robot: Any, q1: Any, q2: Any, dq1: Any, dq2: Any) -> tuple[np.ndarray, np.ndarray]:
    """Tip velocity (vx, vy) = J q'.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.
    dq1, dq2 : array_like
        Joint rates [rad/s], broadcastable with the angles.

    Returns
    -------
    vx, vy : ndarray
        Tip velocity [m/s], the broadcast shape.
    """
    jac = jacobian(robot, q1, q2)
    dq1, dq2 = np.broadcast_arrays(np.asarray(dq1, dtype=float), np.asarray(dq2, dtype=float))
    return jac[..., 0, 0] * dq1 + jac[..., 0, 1] * dq2, jac[..., 1, 0] * dq1 + jac[..., 1, 1] * dq2


def tip_acceleration(
    robot: Any, q1: Any, q2: Any, dq1: Any, dq2: Any, ddq1: Any, ddq2: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Tip acceleration (ax, ay) = J q'' + J' q'.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.
    dq1, dq2 : array_like
        Joint rates [rad/s].
    ddq1, ddq2 : array_like
        Joint accelerations [rad/s^2].

    Returns
    -------
    ax, ay : ndarray
        Tip acceleration [m/s^2], the broadcast shape.
    """
    jac = jacobian(robot, q1, q2)
    djac = _jacobian_derivative(robot, q1, q2, dq1, dq2)
    dq1, dq2, ddq1, ddq2 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (dq1, dq2, ddq1, ddq2)))
    ax = jac[..., 0, 0] * ddq1 + jac[..., 0, 1] * ddq2 + djac[..., 0, 0] * dq1 + djac[..., 0, 1] * dq2
    ay = jac[..., 1, 0] * ddq1 + jac[..., 1, 1] * ddq2 + djac[..., 1, 0] * dq1 + djac[..., 1, 1] * dq2
    return ax, ay


def _check_singular(det: np.ndarray, scale: float, raise_scalar: bool, what: str) -> np.ndarray:
    singular = np.abs(det) <= 1e-12 * scale
    if raise_scalar and det.ndim == 0 and bool(singular):
        raise SingularPoseError(f"{what}: the pose is singular (det J = a b sin q2 = 0, arm stretched or folded)")
    return singular


def joint_velocities(robot: Any, q1: Any, q2: Any, vx: Any, vy: Any) -> tuple[np.ndarray, np.ndarray]:
    """Joint rates (q1', q2') from the tip velocity: solves J q' = v.

    This is the singularity-free counterpart of eqs (5)-(6) of [1] (which divide by
    tan and fail at theta = ±90 deg).  The paper's absolute rates are
    omega1 = q1', omega2 = q1' + q2'.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.
    vx, vy : array_like
        Tip velocity [m/s], broadcastable with the angles.

    Returns
    -------
    dq1, dq2 : ndarray
        Joint rates [rad/s], the broadcast shape; NaN at singular poses of arrays.

    Raises
    ------
    SingularPoseError
        For a scalar singular pose (sin q2 = 0); arrays get NaN there — test with
        :func:`manipulability`.
    """
    a, b = link_lengths(robot)
    jac = jacobian(robot, q1, q2)
    vx, vy = np.broadcast_arrays(np.asarray(vx, dtype=float), np.asarray(vy, dtype=float))
    det = jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0]
    singular = _check_singular(det, a * b, vx.ndim == 0 and det.ndim == 0, "joint velocities")
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = np.where(singular, np.nan, 1.0 / np.where(singular, 1.0, det))
    dq1 = (jac[..., 1, 1] * vx - jac[..., 0, 1] * vy) * inv_det
    dq2 = (-jac[..., 1, 0] * vx + jac[..., 0, 0] * vy) * inv_det
    return dq1, dq2


def joint_accelerations(
    robot: Any, q1: Any, q2: Any, dq1: Any, dq2: Any, ax: Any, ay: Any
) -> tuple[np.ndarray, np.ndarray]:
    """Joint accelerations from the tip acceleration: solves J q'' = a - J' q'.

    The singularity-free counterpart of eqs (7)-(8) of [1].

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.
    dq1, dq2 : array_like
        Joint rates [rad/s].
    ax, ay : array_like
        Tip acceleration [m/s^2].

    Returns
    -------
    ddq1, ddq2 : ndarray
        Joint accelerations [rad/s^2], the broadcast shape; NaN at singular poses of arrays.

    Raises
    ------
    SingularPoseError
        For a scalar singular pose (sin q2 = 0).
    """
    djac = _jacobian_derivative(robot, q1, q2, dq1, dq2)
    dq1, dq2, ax, ay = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (dq1, dq2, ax, ay)))
    rx = ax - djac[..., 0, 0] * dq1 - djac[..., 0, 1] * dq2
    ry = ay - djac[..., 1, 0] * dq1 - djac[..., 1, 1] * dq2
    return joint_velocities(robot, q1, q2, rx, ry)


def manipulability(robot: Any, q1: Any, q2: Any) -> np.ndarray:
    """Yoshikawa's manipulability |det J| = a b |sin q2| (independent of q1); 0 at singular poses.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.

    Returns
    -------
    ndarray
        |det J| [m^2/rad^2], the broadcast shape.
    """
    q1, q2 = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
    return np.abs(_jacobian_determinant(robot, q2))


def condition_number(robot: Any, q1: Any, q2: Any) -> np.ndarray:
    """2-norm condition number of J, from its singular values in closed form.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    q1, q2 : array_like
        Joint angles [rad], broadcastable shapes.

    Returns
    -------
    ndarray
        sigma_max / sigma_min of J (dimensionless, >= 1; inf at singular poses), the broadcast shape.
    """
    jac = jacobian(robot, q1, q2)
    fro2 = np.sum(jac * jac, axis=(-2, -1))
    det = np.abs(jac[..., 0, 0] * jac[..., 1, 1] - jac[..., 0, 1] * jac[..., 1, 0])
    disc = np.sqrt(np.clip(fro2 * fro2 - 4.0 * det * det, 0.0, None))
    smax = np.sqrt(0.5 * (fro2 + disc))
    with np.errstate(divide="ignore", invalid="ignore"):
        smin_sq = np.where(det > 0, (2.0 * det * det) / (fro2 + disc), 0.0)
        return np.where(det > 0, smax / np.sqrt(smin_sq), np.inf)
