"""The horizontal SCARA on compliant joints: linear systems about a pose.

Two models, registered in :data:`scaralab.models.registry.MODELS`:

``flexible-joint`` (2 DOF, motors held rigid by a brake or a stiff servo)
    coordinates (q1_link, q2_link) [rad] about the pose q0;
    M = M(q0) of :mod:`scaralab.models.rigid_arm` (rigid links, quill/tool/payload lumped
    at the end of link 2), K = diag(k1, k2), C = diag(c1, c2) from ``robot.joints``.

``flexible-joint-4dof`` (two-inertia drives under a PD position servo)
    coordinates (q1_link, q2_link, q1_motor, q2_motor) [rad], the motor angles
    referred to the link side (motor shaft angle / N)::

        M = [[M(q0), 0], [0, B]],        B  = diag(N_i^2 J_m,i)
        K = [[Kg, -Kg], [-Kg, Kg + Kp]], Kg = diag(k_i), Kp = diag(kp_i)
        C = [[Cg, -Cg], [-Cg, Cg + Kd]], Cg = diag(c_i), Kd = diag(kd_i)

    (Spong's elastic-joint model; the servo's kp acts as a spring to ground on
    the motor coordinate and kd as a damper).  With kp = 0 the arm has a
    rigid-body mode (K singular), which the analyses accept (K semi-definite).

In both, ``tip_matrix`` is the tool-point Jacobian d(x, y)/d(q1, q2) at the pose
(zeros for the motor coordinates), so tip deflections and tool-point forces work
in every analysis.  The matrices are proved equal to the Lagrangian derivation of
:mod:`scaralab.models.symbolic.flexible_joint` by the tests.

The paper's model [1] (eqs (13)-(27)) is a vertical double pendulum stiffened by
gravity; a SCARA arm moves in the horizontal plane where gravity gives no
stiffness: its vibration stiffness is the joints' (see ``docs/models.md``).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (13)-(27).
.. [2] M. W. Spong, "Modeling and control of elastic joint robots", *ASME J.
   Dyn. Syst. Meas. Control* 109 (1987) 310-319.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scaralab.models import rigid_arm as dynamics

from scaralab.kinematics import closed_form as kinematics
from scaralab.errors import ConfigError
from scaralab.models.linear_system import LinearSystem, ServoStates
from scaralab.models.registry import ModelOptions

__all__ = [
    "DOF_NAMES_2",
    "DOF_NAMES_4",
    "check_robot",
    "pose_angles",
    "options_at_tool_point",
    "joint_matrices",
    "matrices_2dof",
    "matrices_4dof",
    "tip_matrix",
    "flexible_joint_system",
    "flexible_joint_4dof_system",
    "servo_states",
]

DOF_NAMES_2 = ("q1_link", "q2_link")
DOF_NAMES_4 = ("q1_link", "q2_link", "q1_motor", "q2_motor")


def check_robot(robot: Any) -> None:
    """Refuse a robot whose flexible-joint mass matrix would be singular.

    :class:`~scaralab.robot.Scara` already refuses non-positive stiffness,
    negative inertia and a payload offset beyond link 2; what remains is a link
    with no inertia about its joint (centre of mass on the axis and a zero
    inertia tensor), which makes M(q) singular: det M >= J1 J2 > 0 needs both
    J1 = I1 + m1 lc1^2 and J2 (link 2 with its tip bodies) positive.

    Parameters
    ----------
    robot : Scara
        The arm; its links and tip bodies (quill, tool, payload) are lumped by
        :func:`scaralab.models.rigid_arm.lumped_arm`.

    Raises
    ------
    ConfigError
        Naming the link and the constraint.
    """
    arm = dynamics.lumped_arm(robot)
    scale = max(arm.m2 * robot.link2.length**2, robot.link1.mass * robot.link1.length**2)
    for name, j in (("link1", arm.j1), ("link2", arm.j2)):
        if not j > 1e-12 * scale:
            raise ConfigError(
                f"{name}: inertia about its joint must be > 0 kg m^2 (com = 0 and a zero inertia tensor "
                f"make the mass matrix singular; got {j:g})"
            )


def pose_angles(options: Any) -> tuple[float, float]:
    """The pose (q1, q2) of a :class:`~scaralab.models.registry.ModelOptions`, checked finite.

    Parameters
    ----------
    options : ModelOptions
        Its ``q1``, ``q2`` [rad] (joint angles; an object without them gives 0).

    Returns
    -------
    q1, q2 : float [rad]
        Shoulder and elbow angle (q2 relative to link 1).

    Raises
    ------
    ConfigError
        If an angle is not finite (the message names ``q1`` or ``q2``).
    """
    out = []
    for nm in ("q1", "q2"):
        v = float(getattr(options, nm, 0.0))
        if not math.isfinite(v):
            raise ConfigError(f"{nm}: pose joint angle must be finite (got {v})")
        out.append(v)
    return out[0], out[1]


def options_at_tool_point(robot: Any, x: float, y: float, branch: str = "elbow-down", printed: bool = False) -> Any:
    """:class:`~scaralab.models.registry.ModelOptions` of the pose reaching the tool point (x, y) [m].

    Used by ``scaralab modal --pose X,Y``: the joint angles come from
    :func:`scaralab.kinematics.closed_form.inverse` on ``branch``.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (joint limits checked for a Scara).
    x, y : float [m]
        Tool-point target.
    branch : {"elbow-down", "elbow-up"}
        IK branch.
    printed : bool
        Carried into ``ModelOptions.printed`` (the paper's eq (27) as printed;
        not used by the flexible-joint models).

    Returns
    -------
    ModelOptions
        With ``q1``, ``q2`` [rad] of the pose.

    Raises
    ------
    UnreachableError, JointLimitError, ScaraError
        For a target outside the workspace or the joint limits.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> opts = options_at_tool_point(Scara.paper(), 1.0, 1.0)
    >>> round(opts.q1, 6), round(opts.q2, 6)
    (0.0, 1.570796)
    """
    sol = kinematics.inverse(robot, float(x), float(y), branch, raise_on_invalid=True)
    return ModelOptions(printed=printed, q1=float(sol.q1), q2=float(sol.q2))


def joint_matrices(robot: Any) -> tuple[np.ndarray, np.ndarray]:
    """Joint stiffness K = diag(k1, k2) and damping C = diag(c1, c2) of the link-side joints.

    Parameters
    ----------
    robot : Scara
        Its ``joints.stiffness`` [N m/rad] and ``joints.damping`` [N m s/rad].

    Returns
    -------
    K : ndarray [N m/rad], shape (2, 2)
        Diagonal joint stiffness.
    C : ndarray [N m s/rad], shape (2, 2)
        Diagonal joint damping.
    """
    return np.diag(np.array(robot.joints.stiffness, dtype=float)), np.diag(np.array(robot.joints.damping, dtype=float))


def _drive_matrices(robot: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reflected rotor inertia B = diag(N^2 J_m) and the servo gains Kp, Kd, on the link side.

    Parameters
    ----------
    robot : Scara
        Its ``drives``: gear ratios N, rotor inertias J_m [kg m^2], PD gains.

    Returns
    -------
    B : ndarray [kg m^2], shape (2, 2)
        Diagonal reflected rotor inertia N_i^2 J_m,i.
    Kp : ndarray [N m/rad], shape (2, 2)
        Diagonal proportional gains (a spring to ground on the motor angles).
    Kd : ndarray [N m s/rad], shape (2, 2)
        Diagonal derivative gains (a damper to ground on the motor angles).
    """
    d = robot.drives
    return (
        np.diag(np.array(d.reflected_inertia, dtype=float)),
        np.diag(np.array(d.kp, dtype=float)),
        np.diag(np.array(d.kd, dtype=float)),
    )


def matrices_2dof(robot: Any, q2: Any, arm: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M(q2), K and C of the 2-DOF model (motors held), vectorised over q2.

    Parameters
    ----------
    robot : Scara
        Links, tip bodies and ``joints`` (stiffness, damping).
    q2 : float or array_like [rad], shape (...)
        Elbow angle (M does not depend on q1).
    arm : LumpedArm, optional
        Overrides the inertia of ``robot`` (payload studies); its fields may be
        arrays broadcasting against q2.

    Returns
    -------
    M : ndarray [kg m^2], shape (..., 2, 2)
        Rigid-arm mass matrix at each q2 (:func:`scaralab.models.rigid_arm.mass_matrix`).
    K : ndarray [N m/rad], shape (2, 2)
        diag(k1, k2), independent of the pose.
    C : ndarray [N m s/rad], shape (2, 2)
        diag(c1, c2), independent of the pose.
    """
    m = dynamics.mass_matrix(arm if arm is not None else robot, q2)
    k, c = joint_matrices(robot)
    return m, k, c


def matrices_4dof(robot: Any, q2: Any, arm: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M(q2), K and C of the 4-DOF two-inertia model under PD servo, vectorised over q2.

    Coordinates (q1_link, q2_link, q1_motor, q2_motor), motor angles referred to
    the link side; the block structure is in the module docstring.

    Parameters
    ----------
    robot : Scara
        Links, tip bodies, ``joints`` and ``drives``.
    q2 : float or array_like [rad], shape (...)
        Elbow angle.
    arm : LumpedArm, optional
        Overrides the inertia of ``robot`` (payload studies).

    Returns
    -------
    M : ndarray [kg m^2], shape (..., 4, 4)
        ``[[M(q2), 0], [0, B]]``.
    K : ndarray [N m/rad], shape (4, 4)
        ``[[Kg, -Kg], [-Kg, Kg + Kp]]``.
    C : ndarray [N m s/rad], shape (4, 4)
        ``[[Cg, -Cg], [-Cg, Cg + Kd]]``.
    """
    m2 = dynamics.mass_matrix(arm if arm is not None else robot, q2)
    kg, cg = joint_matrices(robot)
    b, kp, kd = _drive_matrices(robot)
    m = np.zeros(m2.shape[:-2] + (4, 4))
    m[..., :2, :2] = m2
    m[..., 2:, 2:] = b
    k = np.block([[kg, -kg], [-kg, kg + kp]])
    c = np.block([[cg, -cg], [-cg, cg + kd]])
    return m, k, c


def servo_states(robot: Any, n: int = 4, motor: tuple[int, int] = (2, 3)) -> ServoStates | None:
    """The servo's first-order states about a pose at rest: velocity-loop integrators, current-loop lags.

    The servo of :class:`scaralab.control.plant.ArmPlant`, linearised (deviations from rest, no limit
    binding), per joint i on its motor coordinate θ_i (link side)::

        e_v = w_cmd − θ',  w_cmd = q_ref' + (kp / kd)(q_ref − θ)        velocity error (the cascade)
        z'  = e_v                                                     PI integrator (velocity_integral_time Ti)
        τ_cmd = kd e_v + (kd / Ti) z + τ_ff = kp (q_ref − θ) + kd (q_ref' − θ') + k_i z + τ_ff
        τ'  = w_c (τ_cmd − τ)                                           current loop (current_loop_bandwidth w_c)

    With an ideal current loop the motor row keeps kp, kd in K, C and the integrator adds −k_i z;
    with a current loop the motor row is driven by the torque state τ (ΔK = −Kp, ΔC = −Kd move the
    servo into the lag).  States: ``z1, z2`` [rad] (if Ti is given), then ``tau1, tau2`` [N m] (if
    w_c is given), in the :class:`~scaralab.models.linear_system.ServoStates` convention.

    Parameters
    ----------
    robot : Scara
        Its ``drives`` (kp [N m/rad], kd [N m s/rad], ``velocity_integral_time`` [s],
        ``current_loop_bandwidth`` [rad/s]).
    n : int
        Coordinates of the model.
    motor : (int, int)
        Indices of the motor coordinates.

    Returns
    -------
    ServoStates or None
        None for a P velocity loop with an ideal current loop (the model is M, C, K alone).
    """
    d = robot.drives
    pi = d.velocity_integral_time is not None
    cl = d.current_loop_bandwidth is not None
    if not (pi or cl):
        return None
    kp, kd = np.array(d.kp, dtype=float), np.array(d.kd, dtype=float)
    kpos = np.array(d.position_loop_gain, dtype=float)
    ki = np.array(d.velocity_integral_gain, dtype=float)
    r = 2 * (int(pi) + int(cl))
    g, h, e, f = np.zeros((n, r)), np.zeros((r, n)), np.zeros((r, n)), np.zeros((r, r))
    dk, dc = np.zeros((n, n)), np.zeros((n, n))
    names: list[str] = []
    units: list[str] = []
    iz = 0 if pi else None
    it = (2 if pi else 0) if cl else None
    for j, m in enumerate(motor):
        if pi:
            h[iz + j, m] = -kpos[j]
            e[iz + j, m] = -1.0
        if cl:
            wc = float(d.current_loop_bandwidth[j])
            g[m, it + j] = -1.0
            dk[m, m] = -kp[j]
            dc[m, m] = -kd[j]
            h[it + j, m] = -wc * kp[j]
            e[it + j, m] = -wc * kd[j]
            f[it + j, it + j] = -wc
            if pi:
                f[it + j, iz + j] = wc * ki[j]
        elif pi:
            g[m, iz + j] = -ki[j]
    if pi:
        names += ["z1_velocity_integral", "z2_velocity_integral"]
        units += ["rad", "rad"]
    if cl:
        names += ["tau1_motor", "tau2_motor"]
        units += ["N m", "N m"]
    return ServoStates(tuple(names), tuple(units), g, h, e, f, dk, dc)


def tip_matrix(robot: Any, q1: Any, q2: Any, n: int = 2) -> np.ndarray:
    """Tool-point deflection per coordinate: the Jacobian d(x, y)/d(q1, q2), zero-padded.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm.
    q1, q2 : float or array_like [rad], shape (...)
        Pose (joint angles).
    n : int
        Number of coordinates; columns 3.. (motor angles) are zero.

    Returns
    -------
    ndarray [m/rad], shape (..., 2, n)
        Rows x, y; columns the coordinates.
    """
    jac = kinematics.jacobian(robot, q1, q2)
    if n == 2:
        return jac
    out = np.zeros(jac.shape[:-1] + (n,))
    out[..., :, :2] = jac
    return out


def _metadata(robot: Any, q1: float, q2: float, model: str, n: int) -> dict:
    x, y = kinematics.forward(robot, q1, q2)
    # the drawing contract of plotting.vibration.arm_points (docs/models.md): absolute link
    # angles theta1 = q1, theta2 = q1 + q2 from +x; motor coordinates do not move the links
    angle_map = [[1.0, 0.0] + [0.0] * (n - 2), [1.0, 1.0] + [0.0] * (n - 2)]
    return {
        "model": model,
        "q1_rad": q1,
        "q2_rad": q2,
        "x_m": float(x),
        "y_m": float(y),
        "plane": "horizontal",
        "link_lengths_m": [robot.link1.length, robot.link2.length],
        "link_angle_matrix": angle_map,
        "base_angles_rad": [q1, q1 + q2],
    }


def flexible_joint_system(robot: Any, options: Any) -> LinearSystem:
    """The 2-DOF flexible-joint arm (motors held) linearised about the pose of ``options``.

    Parameters
    ----------
    robot : Scara
        Links, tip bodies and ``joints`` (stiffness [N m/rad], damping [N m s/rad]).
    options : ModelOptions
        ``q1``, ``q2`` [rad]: the pose (q1 only moves the tip matrix).

    Returns
    -------
    LinearSystem
        dof_names ``("q1_link", "q2_link")``, tip_matrix = J(q1, q2) [m/rad].

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> sys = flexible_joint_system(Scara.paper(), ModelOptions(q2=0.0))
    >>> sys.dof_names, sys.stiffness_matrix.diagonal().tolist()
    (('q1_link', 'q2_link'), [1000.0, 1000.0])
    """
    check_robot(robot)
    q1, q2 = pose_angles(options)
    m, k, c = matrices_2dof(robot, q2)
    return LinearSystem(
        m,
        k,
        c,
        DOF_NAMES_2,
        ("rad", "rad"),
        tip_matrix(robot, q1, q2),
        name=f"flexible-joint arm (motors held) at q2 = {math.degrees(q2):.4g} deg",
        metadata=_metadata(robot, q1, q2, "flexible-joint", 2),
    )


def flexible_joint_4dof_system(robot: Any, options: Any) -> LinearSystem:
    """The 4-DOF two-inertia flexible-joint arm under PD servo about the pose of ``options``.

    Coordinates ``("q1_link", "q2_link", "q1_motor", "q2_motor")`` [rad], motor
    angles referred to the link side; gains and rotor inertias from ``robot.drives``.

    Parameters
    ----------
    robot : Scara
        Links, tip bodies, ``joints`` (stiffness [N m/rad], damping [N m s/rad])
        and ``drives`` (rotor inertia, gear ratio, kp, kd).
    options : ModelOptions
        ``q1``, ``q2`` [rad]: the pose (q1 only moves the tip matrix).

    Returns
    -------
    LinearSystem
        4 x 4 M [kg m^2], K [N m/rad], C [N m s/rad]; tip_matrix [m/rad], shape (2, 4); the servo's
        integrator and current-loop states (:func:`servo_states`) when the drives have them.

    Raises
    ------
    ConfigError
        For a link with no inertia about its joint or a non-finite pose.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> sys = flexible_joint_4dof_system(Scara.paper(), ModelOptions(q2=0.5))
    >>> sys.n, sys.tip_matrix.shape
    (4, (2, 4))
    """
    check_robot(robot)
    q1, q2 = pose_angles(options)
    m, k, c = matrices_4dof(robot, q2)
    return LinearSystem(
        m,
        k,
        c,
        DOF_NAMES_4,
        ("rad",) * 4,
        tip_matrix(robot, q1, q2, 4),
        name=f"flexible-joint arm with servo drives (4 DOF) at q2 = {math.degrees(q2):.4g} deg",
        metadata=_metadata(robot, q1, q2, "flexible-joint-4dof", 4),
        servo_states=servo_states(robot, 4),
    )
