"""The paper's kinematic formulas, eqs (1)-(12) of [1], as printed and corrected.

Notation of [1]: link lengths ``a``, ``b``; tip coordinates ``d = x`` and
``c = y``; absolute link angles ``theta1``, ``theta2`` from +x [rad]; the loop
closure ``a e^{j theta1} + b e^{j theta2} = d + j c``.  Every function takes a
``printed`` flag: ``printed=True`` evaluates the equation exactly as printed
(errors included), ``printed=False`` the corrected one.  The errata and their
proofs are in ``docs/errata.md`` (section "Kinematics, eqs (1)-(12)").

Derivation in brief (checked symbolically in ``tests/test_paper_kinematics.py``):

* eliminating theta2 gives ``d cos theta1 + c sin theta1 = K1``,
  ``K1 = (a^2 - b^2 + c^2 + d^2) / (2a)``; with ``t = tan(theta1/2)`` this is
  ``(K1 + d) t^2 - 2 c t + (K1 - d) = 0`` -- eq (3)'s P, Q, R are right;
* eliminating theta1 gives ``d cos theta2 + c sin theta2 = K2``,
  ``K2 = (b^2 - a^2 + c^2 + d^2) / (2b)``, so ``S = K2 + d, T = -2c, U = K2 - d``.
  Eq (4) prints ``(a^2 - b^2 - c^2 - d^2)/(2b) = -K2``: its roots are ``-1/t``,
  i.e. the printed theta2 is the true theta2 + pi (link 2 reversed);
* with ``phi = atan2(c, d)`` and ``beta_i = arccos(K_i / r)``, the roots are
  ``theta1 = phi ± beta1`` and ``theta2 = phi ± beta2``, the ``+`` root of eq (1)
  being ``phi + beta1``.  The loop closes only with opposite signs: ``+`` in (1)
  with ``-`` in (2) is **elbow-up** (q2 = theta2 - theta1 <= 0), ``-`` in (1) with
  ``+`` in (2) is **elbow-down** (q2 >= 0).  With the printed eq (4) the pairing
  that gives theta2 + pi is the same-sign one.

The half-angle form divides by P (or S): where ``P = 0`` one root is at
``t = ±inf`` (theta1 = ±180 deg) and the other is the root of the linear equation
``Q t + R = 0``.  The corrected implementation evaluates the two roots as
``theta = 2 atan2(q, P)`` and ``2 atan2(R, q)`` with
``q = -(Q + sign(Q) sqrt(Q^2 - 4 P R)) / 2``, which is exact in both cases and
free of cancellation; the printed form returns NaN there (0/0).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (1)-(12).
.. [2] W. H. Press et al., *Numerical Recipes*, 3rd ed., §5.6 (stable quadratic roots).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scaralab.kinematics import closed_form as kin
from scaralab.errors import SingularPoseError

__all__ = [
    "inverse",
    "omega1",
    "omega2",
    "joint_rates",
    "alpha1",
    "alpha2",
    "joint_accelerations",
    "link_accelerations",
]

# Which sign of the ± in eqs (1) and (2) belongs to which branch (corrected eq (4)).
_PAIRING = {"elbow-up": (+1, -1), "elbow-down": (-1, +1)}
# With the printed eq (4), the pairing whose theta2 is the true one + pi.
_PAIRING_PRINTED = {"elbow-up": (+1, +1), "elbow-down": (-1, -1)}


def _arr(*vals: Any) -> list[np.ndarray]:
    return list(np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in vals)))


def _half_angle_coefficients(robot: Any, x: Any, y: Any, printed: bool = False) -> dict[str, np.ndarray]:
    """Coefficients P, Q, R (eq (3)) and S, T, U (eq (4)) of [1] for the tip (x, y) = (d, c).

    ``P, R = K1 ± d``, ``Q = -2c`` with ``K1 = (a^2 - b^2 + c^2 + d^2)/(2a)``;
    ``S, U = K2 ± d``, ``T = -2c``.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    x, y : float or array_like [m]
        Tip coordinates d = x and c = y of [1]; broadcastable shapes ``(...)``.
    printed : bool
        True: eq (4) as printed, ``S, U = (a^2 - b^2 - c^2 - d^2)/(2b) ± d``;
        False: the corrected ``S, U = (b^2 - a^2 + c^2 + d^2)/(2b) ± d``.

    Returns
    -------
    dict of str to ndarray
        Keys ``"P"``, ``"Q"``, ``"R"``, ``"S"``, ``"T"``, ``"U"`` [m], each of the
        broadcast shape ``(...)`` of x and y.

    Examples
    --------
    >>> k = _half_angle_coefficients((1.0, 1.0), 1.0, 1.0)
    >>> [float(k[n]) for n in "PQRSTU"]
    [2.0, -2.0, 0.0, 2.0, -2.0, 0.0]
    """
    a, b = kin.link_lengths(robot)
    d, c = _arr(x, y)
    k1 = (a * a - b * b + c * c + d * d) / (2.0 * a)
    k2 = (a * a - b * b - c * c - d * d) / (2.0 * b) if printed else (b * b - a * a + c * c + d * d) / (2.0 * b)
    return {"P": k1 + d, "Q": -2.0 * c, "R": k1 - d, "S": k2 + d, "T": -2.0 * c, "U": k2 - d}


def _half_angle_root(A: Any, B: Any, C: Any, sign: int, printed: bool = False, disc: Any = None) -> np.ndarray:
    """One root ``theta = 2 atan((-B + sign sqrt(B^2 - 4AC)) / (2A))`` of eqs (1), (2) of [1].

    ``theta`` [rad] solves ``A t^2 + B t + C = 0`` with ``t = tan(theta/2)``.
    ``printed=True`` evaluates the printed expression literally (NaN where the
    discriminant is negative or where ``A = 0`` for the finite root).
    ``printed=False`` returns the same root, stably, in [-pi, pi): from the two
    equivalent forms ``tan(theta/2) = (-B + sign sqrt D) / (2A) = 2C / (-B - sign sqrt D)``
    (their product identity is ``B^2 - D = 4AC``) it takes, per element, the one
    whose (numerator, denominator) pair is larger, as ``2 atan2(num, den)``.  This
    is exact in the linear case ``A = 0`` (one root at theta = ±pi, the other
    ``t = -C/B``) and at the stretched/folded boundary, where one of the two
    forms can be 0/0 but never both.

    Parameters
    ----------
    A, B, C : float or array_like [m]
        Coefficients of the quadratic in ``t`` (P, Q, R of eq (3) or S, T, U of
        eq (4)); broadcastable shapes ``(...)``.
    sign : {+1, -1}
        The sign taken for the ± of eq (1) or (2).
    printed : bool
        Evaluate the printed expression literally instead of the stable form.
    disc : float or array_like [m^2], optional
        The discriminant ``B^2 - 4AC`` if known more accurately (e.g. in factored
        form); negative values are clipped to 0 (boundary targets).  Ignored when
        ``printed`` is True.

    Returns
    -------
    ndarray [rad], shape (...)
        The root theta, in [-pi, pi) for ``printed=False``.

    Raises
    ------
    ValueError
        If ``sign`` is not +1 or -1.
    """
    A, B, C = _arr(A, B, C)
    if sign not in (1, -1):
        raise ValueError("sign must be +1 or -1")
    if printed:
        with np.errstate(invalid="ignore", divide="ignore"):
            return 2.0 * np.arctan((-B + sign * np.sqrt(B * B - 4.0 * A * C)) / (2.0 * A))
    D = B * B - 4.0 * A * C if disc is None else np.asarray(disc, dtype=float)
    root = np.sqrt(np.clip(D, 0.0, None))
    n1, d1 = -B + sign * root, 2.0 * A
    n2, d2 = 2.0 * C, -B - sign * root
    use1 = np.hypot(n1, d1) >= np.hypot(n2, d2)
    theta = np.where(use1, 2.0 * np.arctan2(n1, d1), 2.0 * np.arctan2(n2, d2))
    return kin.wrap_angle(theta)


def inverse(
    robot: Any,
    x: Any,
    y: Any,
    branch: str = "elbow-down",
    printed: bool = False,
    *,
    check_limits: bool = True,
    raise_on_invalid: bool | None = None,
) -> kin.IKSolution:
    """Inverse kinematics by the paper's half-angle formulas, eqs (1)-(4) of [1].

    The sign pair of the ± in eqs (1), (2) is chosen by the branch
    (:data:`_PAIRING`; with ``printed=True`` :data:`_PAIRING_PRINTED`).  The
    status mask (unreachable, boundary, origin, not finite) is the one of
    :func:`scaralab.kinematics.closed_form.inverse`; joint limits are checked on the angles
    found here.  ``printed=True`` returns the printed result, whose theta2 is
    the true one + pi (link 2 reversed, FK misses the target); where the printed
    expression is 0/0 (P = 0 or S = 0) the status is ``NOT_FINITE``.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
        Joint limits are checked only for a :class:`~scaralab.robot.Scara`.
    x, y : float or array_like [m]
        Tip target (d, c of [1]); broadcastable shapes ``(...)``.
    branch : {"elbow-down", "elbow-up"}
        elbow-down gives q2 >= 0, elbow-up q2 <= 0.
    printed : bool
        Use eqs (1)-(4) exactly as printed (eq (4) wrong) instead of corrected.
    check_limits : bool
        Mark solutions outside the joint limits invalid (status ``JOINT_LIMIT``).
    raise_on_invalid : bool, optional
        Raise the typed error of an invalid target; default: True for scalar
        targets, False for arrays (which carry the ``status`` mask instead).

    Returns
    -------
    IKSolution
        q1 = theta1 wrapped to [-pi, pi), q2 = theta2 - theta1 wrapped to [-pi, pi)
        [rad], shape (...), NaN where invalid; the status mask; the branch.

    Raises
    ------
    UnreachableError, SingularPoseError, JointLimitError, ScaraError
        For an invalid scalar target (or any invalid target with
        ``raise_on_invalid=True``); ScaraError also for an unknown ``branch``.

    Examples
    --------
    >>> sol = inverse((1.0, 1.0), 1.0, 1.0, "elbow-down")
    >>> round(float(sol.q1), 12), round(float(sol.q2), 12)
    (0.0, 1.570796326795)
    """
    ref = kin.inverse(robot, x, y, branch, check_limits=False, raise_on_invalid=False)
    s1, s2 = (_PAIRING_PRINTED if printed else _PAIRING)[branch]
    # a target whose coordinates square to more than the largest float is far outside the workspace: its
    # status is UNREACHABLE (from ``ref``) and its coefficients, which overflow, are never used
    with np.errstate(over="ignore", invalid="ignore"):
        k = _half_angle_coefficients(robot, x, y, printed)
        if printed:
            theta1 = _half_angle_root(k["P"], k["Q"], k["R"], s1, printed=True)
            theta2 = _half_angle_root(k["S"], k["T"], k["U"], s2, printed=True)
        else:
            # Q^2 - 4PR = 4 (r^2 - K1^2) = (a+b-r)(a+b+r)(r-a+b)(r+a-b) / a^2 (and / b^2 for eq (2)):
            # the factored form keeps full accuracy next to the workspace boundary
            a, b = kin.link_lengths(robot)
            r = np.clip(np.hypot(*_arr(x, y)), abs(a - b), a + b)
            quartic = np.clip((a + b - r) * (a + b + r) * (r - a + b) * (r + a - b), 0.0, None)
            theta1 = _half_angle_root(k["P"], k["Q"], k["R"], s1, disc=quartic / (a * a))
            theta2 = _half_angle_root(k["S"], k["T"], k["U"], s2, disc=quartic / (b * b))
    status = ref.status.copy()
    q1 = kin.wrap_angle(theta1)
    q2 = kin.wrap_angle(theta2 - theta1)
    if not printed:
        # keep the branch sign convention of kinematics.inverse near the fold q2 = ±pi
        if branch == "elbow-down":
            q2 = np.where(q2 < -0.5 * np.pi, q2 + 2.0 * np.pi, q2)
        else:
            q2 = np.where(q2 > 0.5 * np.pi, q2 - 2.0 * np.pi, q2)
    ok = (status == kin.IKStatus.OK) | (status == kin.IKStatus.BOUNDARY)
    # the printed formula can fail (0/0 where P or S = 0, a negative rounded discriminant)
    failed = ok & ~(np.isfinite(q1) & np.isfinite(q2))
    status[failed] = kin.IKStatus.NOT_FINITE
    ok &= ~failed
    if check_limits:
        with np.errstate(invalid="ignore"):
            bad = ok & ~kin.within_limits(robot, np.where(ok, q1, 0.0), np.where(ok, q2, 0.0))
        status[bad] = kin.IKStatus.JOINT_LIMIT
        ok &= ~bad
        q1, q2 = kin._into_limits(robot, q1, q2)  # same representation as kinematics.inverse
    sol = kin.IKSolution(np.where(ok, q1, np.nan), np.where(ok, q2, np.nan), status, branch)
    if raise_on_invalid is None:
        raise_on_invalid = np.ndim(ref.status) == 0
    if raise_on_invalid:
        sol.raise_if_invalid(x, y, robot)
    return sol


# -- velocities, eqs (5)-(6) --------------------------------------------------------


def omega1(robot: Any, theta1: Any, theta2: Any, vx: Any, vy: Any, printed: bool = False) -> np.ndarray:
    """Angular velocity of link 1, eq (5) of [1], from the tip velocity (ḋ, ċ) = (vx, vy).

    Eq (5), ``(ċ tan θ2 + ḋ) / (a (cos θ1 tan θ2 − sin θ1))``, is correct but has a
    removable singularity at cos θ2 = 0; ``printed=False`` evaluates it multiplied
    through by cos θ2: ``(ċ sin θ2 + ḋ cos θ2) / (a sin(θ2 − θ1))``.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    vx, vy : float or array_like [m/s]
        Tip velocity (ḋ, ċ of [1]).
    printed : bool
        Evaluate eq (5) in its printed tan form.

    Returns
    -------
    ndarray [rad/s], shape (...)
        ω1 = θ̇1; inf or NaN at singular poses (sin(θ2 − θ1) = 0).
    """
    a, _ = kin.link_lengths(robot)
    t1, t2, vx, vy = _arr(theta1, theta2, vx, vy)
    with np.errstate(divide="ignore", invalid="ignore"):
        if printed:
            return (vy * np.tan(t2) + vx) / (a * (np.cos(t1) * np.tan(t2) - np.sin(t1)))
        return (vy * np.sin(t2) + vx * np.cos(t2)) / (a * np.sin(t2 - t1))


def omega2(robot: Any, theta1: Any, theta2: Any, vx: Any, vy: Any, printed: bool = False) -> np.ndarray:
    """Angular velocity of link 2, eq (6) of [1].

    ``printed=True`` is the first printed eq (6):
    ``(ċ tan θ1 + ḋ) / (1 (cos θ1 sin θ2 − sin θ1))`` (``1`` for b, ``cos θ1 sin θ2``
    for ``cos θ2 tan θ1``).  The correct form is
    ``(ċ tan θ1 + ḋ) / (b (cos θ2 tan θ1 − sin θ2)) = (ċ sin θ1 + ḋ cos θ1) / (b sin(θ1 − θ2))``,
    evaluated in the latter (regular at cos θ1 = 0) form.  The second printed
    eq (6) is :func:`_omega2_printed_second`.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    vx, vy : float or array_like [m/s]
        Tip velocity (ḋ, ċ of [1]).
    printed : bool
        Evaluate the first printed eq (6) (wrong) instead of the corrected one.

    Returns
    -------
    ndarray [rad/s], shape (...)
        ω2 = θ̇2 (absolute); inf or NaN at singular poses.
    """
    _, b = kin.link_lengths(robot)
    t1, t2, vx, vy = _arr(theta1, theta2, vx, vy)
    with np.errstate(divide="ignore", invalid="ignore"):
        if printed:
            return (vy * np.tan(t1) + vx) / (1.0 * (np.cos(t1) * np.sin(t2) - np.sin(t1)))
        return (vy * np.sin(t1) + vx * np.cos(t1)) / (b * np.sin(t1 - t2))


def _omega2_printed_second(robot: Any, theta1: Any, theta2: Any, y: Any, vx: Any) -> np.ndarray:
    """The second printed eq (6) of [1]: ``(c tan θ1 + u) / (b (cos θ2 tan θ1 − sin θ2))``.

    The position c = y stands where ċ belongs, and ``u`` (defined nowhere) is read
    as ḋ = vx.  Kept to reproduce the printed equation; the correct ω2 is
    :func:`omega2`.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    y : float or array_like [m]
        Tip y coordinate c, as the printed equation uses it.
    vx : float or array_like [m/s]
        Tip x velocity ḋ, read for the printed ``u``.

    Returns
    -------
    ndarray [rad/s], shape (...)
        The printed eq (6)'s value (not the true ω2).
    """
    _, b = kin.link_lengths(robot)
    t1, t2, y, vx = _arr(theta1, theta2, y, vx)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (y * np.tan(t1) + vx) / (b * (np.cos(t2) * np.tan(t1) - np.sin(t2)))


def _refuse_scalar_singular(theta1: Any, theta2: Any, what: str) -> None:
    """A scalar pose with sin(theta2 - theta1) = 0 (arm stretched or folded) raises, like
    :func:`scaralab.kinematics.closed_form.joint_velocities`; arrays carry inf/NaN there instead."""
    t1, t2 = np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float)
    if t1.ndim == 0 and t2.ndim == 0 and abs(math.sin(float(t2 - t1))) <= 1e-12:
        raise SingularPoseError(f"{what}: the pose is singular (sin(theta2 - theta1) = 0, arm stretched or folded)")


def joint_rates(
    robot: Any, theta1: Any, theta2: Any, vx: Any, vy: Any, printed: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(omega1, omega2)`` of eqs (5)-(6) of [1] (absolute rates; q2' = omega2 − omega1).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    vx, vy : float or array_like [m/s]
        Tip velocity (ḋ, ċ of [1]).
    printed : bool
        Evaluate the printed eqs (5), (6) instead of the corrected ones.

    Returns
    -------
    omega1, omega2 : ndarray [rad/s], shape (...)
        Absolute angular velocities of links 1 and 2.

    Raises
    ------
    SingularPoseError
        For a scalar singular pose (the formulas divide by sin(theta2 - theta1));
        arrays carry inf/NaN there instead.
    """
    _refuse_scalar_singular(theta1, theta2, "joint rates (eqs 5-6)")
    return omega1(robot, theta1, theta2, vx, vy, printed), omega2(robot, theta1, theta2, vx, vy, printed)


# -- accelerations, eqs (7)-(8) -----------------------------------------------------


def alpha1(
    robot: Any,
    theta1: Any,
    theta2: Any,
    omega1: Any,
    omega2: Any,
    ax: Any,
    ay: Any,
    printed: bool = False,
    form: str = "regular",
) -> np.ndarray:
    """Angular acceleration of link 1, eq (7) of [1], from the tip acceleration (d̈, c̈) = (ax, ay).

    Corrected (derived by differentiating the loop closure twice)::

        α1 = [c̈ + d̈ cot θ2 + a ω1² (sin θ1 + cos θ1 cot θ2) + b ω2² (sin θ2 + cos θ2 cot θ2)]
             / (a (cos θ1 − sin θ1 cot θ2))

    The printed eq (7) has the bracket ``(a ω1² cos θ1 cot θ2 + b ω2² cos θ2 cot θ2 + d̈ cot θ2)``
    subtracted instead of added, and ``+`` instead of ``−`` in the denominator.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    omega1, omega2 : float or array_like [rad/s]
        Absolute angular velocities of links 1 and 2 (eqs (5), (6)).
    ax, ay : float or array_like [m/s^2]
        Tip acceleration (d̈, c̈ of [1]).
    printed : bool
        Evaluate eq (7) as printed (wrong signs); ``form`` is then ignored.
    form : {"regular", "paper"}
        For the corrected equation: ``"paper"`` evaluates the cot form above
        (removable singularity at sin θ2 = 0); ``"regular"`` multiplies it through
        by sin θ2: ``[c̈ sin θ2 + d̈ cos θ2 + a ω1² cos(θ2 − θ1) + b ω2²] / (a sin(θ2 − θ1))``.

    Returns
    -------
    ndarray [rad/s^2], shape (...)
        α1 = θ̈1; inf or NaN at singular poses.

    Raises
    ------
    ValueError
        For an unknown ``form``.
    """
    a, b = kin.link_lengths(robot)
    t1, t2, w1, w2, ax, ay = _arr(theta1, theta2, omega1, omega2, ax, ay)
    s1, c1, s2, c2 = np.sin(t1), np.cos(t1), np.sin(t2), np.cos(t2)
    with np.errstate(divide="ignore", invalid="ignore"):
        if printed or form == "paper":
            cot2 = c2 / s2
            group = a * w1**2 * c1 * cot2 + b * w2**2 * c2 * cot2 + ax * cot2
            if printed:
                return (a * w1**2 * s1 - group + ay + b * w2**2 * s2) / (a * (c1 + s1 * cot2))
            return (a * w1**2 * s1 + group + ay + b * w2**2 * s2) / (a * (c1 - s1 * cot2))
        if form != "regular":
            raise ValueError("form must be 'regular' or 'paper'")
        return (ay * s2 + ax * c2 + a * w1**2 * np.cos(t2 - t1) + b * w2**2) / (a * np.sin(t2 - t1))


def alpha2(
    robot: Any,
    theta1: Any,
    theta2: Any,
    omega1: Any,
    omega2: Any,
    alpha1: Any,
    ax: Any,
    ay: Any = 0.0,
    printed: bool = False,
    form: str = "regular",
) -> np.ndarray:
    """Angular acceleration of link 2, eq (8) of [1].

    Corrected: ``α2 = −(a α1 sin θ1 + a ω1² cos θ1 + b ω2² cos θ2 + d̈) / (b sin θ2)``
    (``form="paper"``; singular at sin θ2 = 0 although α2 exists there).  The
    printed eq (8) has no minus sign and ``ä`` (= 0, a is a constant length)
    where d̈ belongs.  ``form="regular"`` eliminates α1 from the two components instead:
    ``(d̈ cos θ1 + c̈ sin θ1 + a ω1² + b ω2² cos(θ2 − θ1)) / (b sin(θ1 − θ2))``,
    which does not need α1 and is regular wherever sin(θ2 − θ1) ≠ 0.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    omega1, omega2 : float or array_like [rad/s]
        Absolute angular velocities of links 1 and 2 (eqs (5), (6)).
    alpha1 : float or array_like [rad/s^2]
        Angular acceleration of link 1 (eq (7)); used by the printed and the
        ``"paper"`` forms only.
    ax : float or array_like [m/s^2]
        Tip x acceleration d̈ (unused by the printed form, which has ``ä`` = 0).
    ay : float or array_like [m/s^2]
        Tip y acceleration c̈; used by the ``"regular"`` form only.
    printed : bool
        Evaluate eq (8) as printed; ``form`` is then ignored.
    form : {"regular", "paper"}
        Form of the corrected equation, see above.

    Returns
    -------
    ndarray [rad/s^2], shape (...)
        α2 = θ̈2 (absolute); inf or NaN at singular poses.

    Raises
    ------
    ValueError
        For an unknown ``form``.
    """
    a, b = kin.link_lengths(robot)
    t1, t2, w1, w2, al1, ax, ay = _arr(theta1, theta2, omega1, omega2, alpha1, ax, ay)
    with np.errstate(divide="ignore", invalid="ignore"):
        if printed:
            a_ddot = 0.0  # "ä" as printed: the second derivative of the constant length a
            return (a * al1 * np.sin(t1) + a * w1**2 * np.cos(t1) + b * w2**2 * np.cos(t2) + a_ddot) / (b * np.sin(t2))
        if form == "paper":
            return -(a * al1 * np.sin(t1) + a * w1**2 * np.cos(t1) + b * w2**2 * np.cos(t2) + ax) / (b * np.sin(t2))
        if form != "regular":
            raise ValueError("form must be 'regular' or 'paper'")
        return (ax * np.cos(t1) + ay * np.sin(t1) + a * w1**2 + b * w2**2 * np.cos(t2 - t1)) / (b * np.sin(t1 - t2))


def joint_accelerations(
    robot: Any, theta1: Any, theta2: Any, omega1: Any, omega2: Any, ax: Any, ay: Any, printed: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(alpha1, alpha2)`` by eqs (7)-(8) of [1]; α2 uses the α1 found (as the paper does).

    The corrected equations use ``form="regular"`` for α1 and α2; the printed ones
    the printed forms of both.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m].
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    omega1, omega2 : float or array_like [rad/s]
        Absolute angular velocities of links 1 and 2 (eqs (5), (6)).
    ax, ay : float or array_like [m/s^2]
        Tip acceleration (d̈, c̈ of [1]).
    printed : bool
        Evaluate eqs (7), (8) as printed instead of corrected.

    Returns
    -------
    alpha1, alpha2 : ndarray [rad/s^2], shape (...)
        Absolute angular accelerations of links 1 and 2.

    Raises
    ------
    SingularPoseError
        For a scalar singular pose (sin(theta2 - theta1) = 0); arrays carry inf/NaN.
    """
    _refuse_scalar_singular(theta1, theta2, "joint accelerations (eqs 7-8)")
    al1 = alpha1(robot, theta1, theta2, omega1, omega2, ax, ay, printed)
    form = "paper" if printed else "regular"
    return al1, alpha2(robot, theta1, theta2, omega1, omega2, al1, ax, ay, printed, form)


# -- translational accelerations, eqs (9)-(12) --------------------------------------


def link_accelerations(
    robot: Any, theta1: Any, theta2: Any, omega1: Any, omega2: Any, alpha1: Any, alpha2: Any
) -> dict[str, np.ndarray]:
    """Translational accelerations of eqs (9)-(12) of [1] (printed correctly; their meaning is clarified here).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or its two link lengths ``a``, ``b`` [m] (centres of mass then at
        mid-link, as in [1]).
    theta1, theta2 : float or array_like [rad]
        Absolute link angles from +x (the paper's convention); broadcastable
        shapes ``(...)``.
    omega1, omega2 : float or array_like [rad/s]
        Absolute angular velocities of links 1 and 2 (eqs (5), (6)).
    alpha1, alpha2 : float or array_like [rad/s^2]
        Absolute angular accelerations of links 1 and 2 (eqs (7), (8)).

    Returns
    -------
    dict of str to ndarray, shape (...)
        ``A1`` (complex, x + j y) [m/s^2]: acceleration of the **elbow** (end of link 1),
        ``a (j α1 − ω1²) e^{j θ1}`` (eq (9)); ``A2``: acceleration of the **tip relative to the
        elbow**, ``b (j α2 − ω2²) e^{j θ2}`` (eq (10)); ``tip = A1 + A2`` (the absolute tip
        acceleration d̈ + j c̈); ``A3 = c̈`` and ``A4 = d̈`` (eqs (11), (12)), real, are the tip's y and x
        accelerations (the "links 3 and 4" of the vector loop are the tip's y and
        x coordinates, not bodies).  Also ``com1 = (com1/a) A1`` and
        ``com2 = A1 + (com2/b) A2``, the accelerations of the links' centres of mass
        (at mid-link in [1], so A1/2 and A1 + A2/2 -- not A1 and A2); the centre-of-mass
        distances come from a :class:`~scaralab.robot.Scara`, mid-link for a pair of lengths.
    """
    a, b = kin.link_lengths(robot)
    t1, t2, w1, w2, al1, al2 = _arr(theta1, theta2, omega1, omega2, alpha1, alpha2)
    a1 = a * (1j * al1 - w1**2) * np.exp(1j * t1)
    a2 = b * (1j * al2 - w2**2) * np.exp(1j * t2)
    tip = a1 + a2
    f1 = robot.link1.com / a if hasattr(robot, "link1") else 0.5
    f2 = robot.link2.com / b if hasattr(robot, "link2") else 0.5
    return {"A1": a1, "A2": a2, "tip": tip, "A3": tip.imag, "A4": tip.real, "com1": f1 * a1, "com2": a1 + f2 * a2}
