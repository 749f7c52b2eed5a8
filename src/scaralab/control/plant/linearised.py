"""The plant models and the servo-driven arm linearised about a pose at rest.

:data:`PLANT_MODELS` (rigid links on compliant joints, or the reduced bending links and quill of
:mod:`scaralab.models.flexible_link`), :func:`linearised_servo_system` (the 4-DOF linearisation, with the
bending coordinates for a flexible-link plant, as a :class:`~scaralab.models.linear_system.LinearSystem`:
the model the shapers and the preview controller are designed on), how the reference enters it
(:func:`servo_forcing`, :func:`reference_input`) and the closed loop's state and tool-point output
matrices (:func:`servo_tail_matrices`, the settling proofs' model).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from scaralab.control.plant.bending import (
    BendingSplit,
    condensed_model,
    quasi_static_model,
    series_compliance,
    series_compliance_correction,
    time_model,
)
from scaralab.errors import ConfigError
from scaralab.models.flexible_joint import flexible_joint_4dof_system
from scaralab.models.linear_system import LinearSystem
from scaralab.models.registry import ModelOptions

__all__ = [
    "PLANT_MODELS",
    "FLEXIBLE_PLANTS",
    "check_plant_model",
    "flexible_plant_model",
    "bending_split",
    "linearised_servo_system",
    "servo_off",
    "reference_input",
    "servo_forcing",
    "servo_tail_matrices",
]


def linearised_servo_system(
    robot: Any, q1: float, q2: float, *, servo: bool = True, model: str = "flexible-joint", z: float = 0.0
) -> LinearSystem:
    """The 4-DOF linearisation of the servo-driven flexible-joint arm about a pose at rest.

    This is :func:`scaralab.models.flexible_joint.flexible_joint_4dof_system` (coordinates
    (q1_link, q2_link, q1_motor, q2_motor) [rad], motor angles referred to the link side;
    M = blkdiag(M(q2), B), K = [[K, −K], [−K, K + Kp]], C = [[D, −D], [−D, D + Kd]]);
    the reference enters as the generalized force of :func:`servo_forcing`, and
    ``tip_matrix`` = [J(q), 0] maps to the tool-point deflection [m].  The
    nonlinear equations of :func:`simulate` linearised about a pose at rest give
    exactly these matrices (Coriolis terms are quadratic in the rates; tested).

    Parameters
    ----------
    robot : Scara
        The robot (links, joint stiffness and damping, drives).
    q1, q2 : float
        Joint angles of the pose [rad].
    servo : bool
        Include the servo gains (False: kp = kd = 0, motors free, the plant of
        the preview controller).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model (:data:`PLANT_MODELS`): the flexible-link one is the reduced model of
        :func:`flexible_plant_model` at the pose (coordinates q1_link, q2_link, q1_motor, q2_motor,
        then the beam coordinates); with quasi-static vectors its joint springs and dampers are the series
        ones of the plant (:func:`scaralab.control.plant.bending.series_compliance_correction`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    LinearSystem
        M [kg m^2], C [N m s/rad], K [N m/rad], shape (4, 4) (n, n with bending); tip matrix
        [m/rad], shape (2, 4); the servo's integrator and current-loop states
        (:func:`scaralab.models.flexible_joint.servo_states`) when the drives have them.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> linearised_servo_system(Scara.paper(), 0.0, 1.5).n
    4
    """
    if not servo:
        robot = servo_off(robot)
    if check_plant_model(model) in FLEXIBLE_PLANTS:
        system = flexible_plant_model(robot, z, model).system(float(q1), float(q2))
        if model == "flexible-link":
            arm, split = quasi_static_model(robot, float(z))
            if split.n_quasi_static:
                # the joint springs in series with the quasi-static vectors' compliance (docs/models.md)
                dk, dc = series_compliance_correction(arm, split.n_dynamic, float(q2))
                system = dataclasses.replace(
                    system, stiffness_matrix=system.stiffness_matrix + dk, damping_matrix=system.damping_matrix + dc
                )
        return system
    return flexible_joint_4dof_system(robot, ModelOptions(q1=float(q1), q2=float(q2)))


def reference_input(robot: Any, system: LinearSystem) -> np.ndarray:
    """State-space input of the position reference q_ref [rad] on :func:`linearised_servo_system`'s closed loop.

    x' = A x + (this) q_ref for a constant reference (q_ref' = 0): the servo's kp on the motor rows
    (ideal current loop) or on the current-loop torques (w_c kp), and kp/kd on the integrators.

    Parameters
    ----------
    robot : Scara
        Its drives (the system's servo).
    system : LinearSystem
        From :func:`linearised_servo_system` (motor coordinates third and fourth).

    Returns
    -------
    ndarray, shape (2n + r, 2)
        [1/s^2 per rad] on the rate rows, [1/s] on the integrators, [N m/(s rad)] on the torques.
    """
    a, b = system.state_space()
    d = robot.drives
    n = system.n
    force = np.zeros((n, 2))
    ss = system.servo_states
    cl = d.current_loop_bandwidth is not None
    if not cl:
        force[2, 0], force[3, 1] = d.kp
    out = b @ force
    if ss is not None:
        i = 2 * n
        if d.velocity_integral_time is not None:
            out[i, 0], out[i + 1, 1] = d.position_loop_gain
            i += 2
        if cl:
            out[i, 0] = d.current_loop_bandwidth[0] * d.kp[0]
            out[i + 1, 1] = d.current_loop_bandwidth[1] * d.kp[1]
    return out


def servo_off(robot: Any) -> Any:
    """The robot with its servo switched off: kp = kd = 0, no integrator, an ideal current loop.

    (A cascade servo is turned into a PD servo with zero gains: its gains would otherwise be
    recomputed from ``position_gain`` and ``velocity_gain``.)

    Parameters
    ----------
    robot : Scara
        The robot.

    Returns
    -------
    Scara
        The same arm and drives with the motors free.
    """
    drives = dataclasses.replace(
        robot.drives,
        servo="pd",
        position_gain=None,
        velocity_gain=None,
        kp=(0.0, 0.0),
        kd=(0.0, 0.0),
        velocity_integral_time=None,
        current_loop_bandwidth=None,
    )
    return dataclasses.replace(robot, drives=drives)


def servo_forcing(robot: Any, q_ref: Any, dq_ref: Any, tau_ff: Any = 0.0) -> np.ndarray:
    """Generalized force of the servo reference on the 4-DOF model [N m], shape (..., 4).

    Q = (0, 0, Kp q_ref + Kd q_ref' + τ_ff): the reference enters the motor rows
    of :func:`linearised_servo_system` (a P velocity loop with an ideal current loop; with an
    integrator or a current loop the reference also drives those states: :func:`reference_input`).

    Parameters
    ----------
    robot : Scara
        The robot (servo gains ``drives.kp`` [N m/rad], ``drives.kd`` [N m s/rad]).
    q_ref : array_like [rad], shape (..., 2)
        Reference joint angles.
    dq_ref : array_like [rad/s], shape (..., 2)
        Reference joint rates.
    tau_ff : array_like [N m], shape (..., 2) or scalar
        Feedforward torque (link side).

    Returns
    -------
    ndarray [N m], shape (..., 4)
        Generalized force on (q1_link, q2_link, q1_motor, q2_motor).
    """
    q_ref = np.asarray(q_ref, dtype=float)
    u = (
        np.asarray(robot.drives.kp) * q_ref
        + np.asarray(robot.drives.kd) * np.asarray(dq_ref, dtype=float)
        + np.asarray(tau_ff, dtype=float)
    )
    return np.concatenate([np.zeros_like(u), u], axis=-1)


#: the plant models the time simulations accept (``--model`` of ``move``, ``cycle-time``, ``residual-map``):
#: ``flexible-link`` treats the bending vectors far above the servo band quasi-statically
#: (:func:`scaralab.control.plant.bending.quasi_static_model`), ``flexible-link-full`` integrates every one
PLANT_MODELS = ("flexible-joint", "flexible-link", "flexible-link-full")
#: the plant models with bending links
FLEXIBLE_PLANTS = ("flexible-link", "flexible-link-full")


def check_plant_model(model: str) -> str:
    """The plant model name, checked.

    Parameters
    ----------
    model : str
        ``"flexible-joint"`` (rigid links on compliant joints), ``"flexible-link"`` (the same with the
        reduced bending links and quill of :mod:`scaralab.models.flexible_link`, the bending vectors far
        above the servo band quasi-static) or ``"flexible-link-full"`` (every bending vector dynamic).

    Returns
    -------
    str
        ``model``.

    Raises
    ------
    ConfigError
        Naming ``model``.
    """
    if model not in PLANT_MODELS:
        raise ConfigError(f"model: the time simulation takes one of {', '.join(PLANT_MODELS)} (got {model!r})")
    return model


def flexible_plant_model(robot: Any, z: float = 0.0, model: str = "flexible-link") -> Any:
    """The reduced flexible-link model of the motion a time simulation of ``robot`` integrates.

    :func:`scaralab.control.plant.bending.time_model`: the ``flexible-link-4dof`` pose model (one converged
    mesh and one Craig–Bampton reduction for every pose, converged at q2 = 0, 90 and 180 deg) truncated
    to the few bending vectors that keep its lowest frequencies within 1 %; with ``"flexible-link"`` only
    its dynamic vectors (:func:`scaralab.control.plant.bending.quasi_static_model`,
    :func:`~scaralab.control.plant.bending.condensed_model`).  The same model
    :func:`linearised_servo_system` gives with that ``model``.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m] (free length -z), held during the move.
    model : {"flexible-link", "flexible-link-full"}
        Quasi-static vectors left out (their deflection is an output), or every vector kept.

    Returns
    -------
    FlexibleArmModel
        Coordinates (q1_link, q2_link, q1_motor, q2_motor, bend1, ...).
    """
    if model == "flexible-link-full":
        return time_model(robot, float(z))[0]
    arm, split = quasi_static_model(robot, float(z))
    return condensed_model(arm, split.n_dynamic)


def bending_split(robot: Any, z: float = 0.0, model: str = "flexible-link") -> BendingSplit:
    """How many bending vectors a flexible-link time simulation of ``robot`` integrates and how many are quasi-static.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m].
    model : {"flexible-link", "flexible-link-full"}
        The plant model (``flexible-link-full``: every vector dynamic).

    Returns
    -------
    BendingSplit
        :func:`scaralab.control.plant.bending.quasi_static_model`'s split (all dynamic for the full model).
    """
    if model == "flexible-link-full":
        arm, _, _ = time_model(robot, float(z))
        return BendingSplit(arm.n - arm.n_joint, 0)
    return quasi_static_model(robot, float(z))[1]


def servo_tail_matrices(
    robot: Any, q1: float, q2: float, model: str = "flexible-joint", z: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """State matrix A and tool-point output matrix C of the servo closed loop linearised at a pose at rest.

    The settling proofs' model (:mod:`scaralab.control.settling`): x' = A x, tool deviation C x [m], x in
    the order of :func:`linearised_servo_system` (coordinates, rates, servo states).  With quasi-static
    bending vectors C includes their deflection η_s = −K_ss⁻¹ (M_sy y'' + C_sd η_d'), y'' from A's rows
    (the velocity terms vanish at rest), seen from the mean-axis link angles y: (T_s − T_y A) η_s; A carries
    the series springs (:func:`linearised_servo_system`).

    Parameters
    ----------
    robot : Scara
        The robot simulated.
    q1, q2 : float
        Joint angles of the pose [rad].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model.
    z : float
        Quill position [m] of the flexible-link models.

    Returns
    -------
    a : ndarray, shape (N, N)
        Closed-loop state matrix.
    c : ndarray, shape (2, N)
        Tool-point deviation (x, y) per state [m per unit].
    """
    system = linearised_servo_system(robot, q1, q2, model=model, z=z)
    a, _ = system.state_space()
    n = system.n
    c = np.hstack([system.tip_matrix, np.zeros((2, a.shape[0] - n))])
    if model == "flexible-link":
        arm, split = quasi_static_model(robot, float(z))
        if split.n_quasi_static:
            nd = split.n_dynamic
            ys = np.r_[0:2, 4 : 4 + nd]  # link and dynamic bending coordinates (the rotors do not couple)
            s = slice(4 + nd, arm.n)
            m = arm.mass_matrix(float(q2))
            kss = arm.stiffness_matrix[s, s]
            acc = a[n + ys, :]
            rate = a[4 : 4 + nd, :]  # d(eta_d)/dt rows
            eta = -np.linalg.solve(kss, m[s][:, ys] @ acc + arm.damping_matrix[s, 4 : 4 + nd] @ rate)
            relief, _ = series_compliance(arm, nd, float(q2))  # the hubs q = y - A_q eta_s
            tip = arm.tip_matrix(float(q1), float(q2))
            c = c + (tip[:, s] - tip[:, ys] @ relief) @ eta
    return a, c
