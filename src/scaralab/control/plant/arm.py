"""Nonlinear time simulation of the servo-driven flexible-joint SCARA.

Two rigid links on compliant joints (the gear as a torsional spring), each
joint driven by a motor whose angle is referred to the link side
(θm = motor angle / N, rotor inertia N² Jm):

* link side   M(q) q'' + C(q, q') q' = K (θm − q) + D (θm' − q')
* motor side  B θm'' = τ − K (θm − q) − D (θm' − q'),   B = diag(N² Jm)
* servo       τ = Kp (q_ref − θm) + Kd (q_ref' − θm') + τ_ff

with M, C from :mod:`scaralab.models.rigid_arm` (quill, tool and payload lumped at the
end of link 2), K, D from ``robot.joints`` and Kp, Kd, N, Jm from
``robot.drives`` (all referred to the link side).  The PD servo acts on the
motor encoder only, as in a catalogue SCARA (the paper's ref. 12 uses PD per
joint).  Feedforward ``τ_ff`` options:

``"none"``    pure PD;
``"motor"``   the motor inertia, B q_ref'';
``"rigid"``   inverse dynamics of the rigid arm plus the motor inertia,
              (M(q_ref) + B) q_ref'' + C(q_ref, q_ref') q_ref'.

The equations are written once, in :class:`ArmPlant` (vectorised over a
leading batch axis; the link side is
:func:`scaralab.models.rigid_arm.forward_dynamics`), and the reference is
interpolated once, by :class:`ReferenceTable`: :func:`simulate` (one run),
:func:`simulate_batch` (B runs as one ODE) and the sampled-data preview loop
all use them.  The work is bounded before it starts
(:func:`check_integration_cost`, :data:`MAX_INTEGRATOR_STEPS`).
The equations are integrated by RK45 (:class:`scaralab.control._ode.DormandPrince`: scipy's
``solve_ivp`` RK45 re-stated so that a run can be continued; default ``rtol = 1e-8``, ``atol = 1e-10`` on
angles [rad] and rates [rad/s]; the stiff flexible-link runs by solve_ivp's Radau).  Optionally the input work ∫ τᵀ θm' dt and the dissipated
energy ∫ (θm' − q')ᵀ D (θm' − q') dt are integrated with the state, so the
energy balance E(t) − E(0) = W − E_diss can be checked (tests).

:func:`linearised_servo_system` gives the 4-DOF linearisation about a pose at
rest (Coriolis terms vanish to first order), as a
:class:`~scaralab.models.linear_system.LinearSystem`, the model the shapers and the
preview controller are designed on; the linear-limit test checks that small
motions of the nonlinear simulation match it.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure" (abstract;
   ref. 12 therein: Das and Dülger, PD control per joint).
.. [2] M. W. Spong, "Modeling and control of elastic joint robots",
   J. Dyn. Sys. Meas. Control 109 (1987) 310-319.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.control._ode import DormandPrince
from scaralab.models._arm_loop import _fd_loop, arm_constants, forward_dynamics_flat
from scaralab.models.rigid_arm import coriolis_vector, forward_dynamics, lumped_arm, mass_matrix, LumpedArm
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import forward
from scaralab.models.linear_system import LinearSystem
from scaralab.robot import curve_torque
from scaralab.models.flexible_joint import flexible_joint_4dof_system
from scaralab.models.flexible_link import (BendingSplit, condensed_model, quasi_static_model, series_compliance,
                                           series_compliance_correction, time_model)
from scaralab.models.registry import ModelOptions

__all__ = [
    "FEEDFORWARDS",
    "JointReference",
    "ServoSimulation",
    "linearised_servo_system",
    "servo_off",
    "reference_input",
    "servo_forcing",
    "feedforward_torque",
    "simulate",
    "simulate_batch",
    "ArmPlant",
    "ReferenceTable",
    "total_energy",
    "MAX_INTEGRATOR_STEPS",
    "fastest_pole",
    "check_integration_cost",
    "integration_method",
    "STIFF_METHOD",
    "PLANT_MODELS",
    "FLEXIBLE_PLANTS",
    "check_plant_model",
    "flexible_plant_model",
    "bending_split",
    "servo_tail_matrices",
]

FEEDFORWARDS = ("none", "motor", "rigid")


@dataclass(frozen=True)
class JointReference:
    """Joint-space reference on a uniform time grid (held constant outside it).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Uniform sample times [s], n >= 2.
    q, dq, ddq : ndarray, shape (n, 2)
        Reference joint angles [rad], rates [rad/s], accelerations [rad/s^2].
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
            raise ConfigError("reference.t: must be an increasing 1-D time grid with at least 2 samples [s]")
        for nm in ("q", "dq", "ddq"):
            arr = np.asarray(getattr(self, nm), dtype=float)
            if arr.shape != (t.size, 2) or not np.all(np.isfinite(arr)):
                raise ConfigError(f"reference.{nm}: must be a finite ({t.size}, 2) array")
            object.__setattr__(self, nm, arr)
        object.__setattr__(self, "t", t)

    @property
    def duration(self) -> float:
        """Length of the reference [s]."""
        return float(self.t[-1] - self.t[0])

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at times ``t`` [s] (linear interpolation, held outside the grid).

        Parameters
        ----------
        t : array_like, shape (m,)
            Times [s].

        Returns
        -------
        q, dq, ddq : ndarray, shape (m, 2)
            [rad], [rad/s], [rad/s^2] (:class:`ReferenceTable`, the one interpolation the
            simulations, the preview controller and the move measures use).
        """
        rows = ReferenceTable(self.t, np.hstack([self.q, self.dq, self.ddq])).many(t)
        return rows[:, 0:2], rows[:, 2:4], rows[:, 4:6]

    @classmethod
    def hold(cls, q1: float, q2: float, duration: float = 1.0) -> "JointReference":
        """A constant reference at (q1, q2) [rad].

        Parameters
        ----------
        q1, q2 : float
            Joint angles held [rad].
        duration : float
            Length of the two-sample grid [s], > 0.

        Returns
        -------
        JointReference
            Two samples at t = 0 and ``duration``, zero rates and accelerations.

        Raises
        ------
        ConfigError
            If ``duration`` is not > 0 or an angle is not finite.
        """
        t = np.array([0.0, float(duration)])
        q = np.array([[q1, q2], [q1, q2]], dtype=float)
        return cls(t, q, np.zeros_like(q), np.zeros_like(q))


def feedforward_torque(robot: Any, reference: JointReference, kind: str = "rigid") -> np.ndarray:
    """Feedforward torques τ_ff [N m] on the reference samples, shape (n, 2).

    Parameters
    ----------
    robot : Scara
        The robot (rotor inertias and rigid-arm mass matrix).
    reference : JointReference
        Reference samples q [rad], q' [rad/s], q'' [rad/s^2], shape (n, 2).
    kind : {"none", "motor", "rigid"}
        "none": zero; "motor": B q_ref'' (rotor inertia only); "rigid": rotor
        inertia plus the rigid-arm inverse dynamics M(q) q'' + c(q, q')
        (the module docstring).

    Returns
    -------
    ndarray [N m], shape (n, 2)
        Feedforward torque per reference sample, link side.

    Raises
    ------
    ConfigError
        If ``kind`` is not one of :data:`FEEDFORWARDS`.
    """
    if kind not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {kind!r})")
    b = np.asarray(robot.drives.reflected_inertia)
    if kind == "none":
        return np.zeros_like(reference.q)
    tau = b * reference.ddq
    if kind == "rigid":
        m = mass_matrix(robot, reference.q[:, 1])
        tau = tau + np.einsum("nij,nj->ni", m, reference.ddq)
        tau = tau + coriolis_vector(robot, reference.q[:, 1], reference.dq[:, 0], reference.dq[:, 1])
    return tau


def linearised_servo_system(robot: Any, q1: float, q2: float, *, servo: bool = True, model: str = "flexible-joint",
                            z: float = 0.0) -> LinearSystem:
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
        ones of the plant (:func:`scaralab.models.flexible_link.series_compliance_correction`).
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
                system = dataclasses.replace(system, stiffness_matrix=system.stiffness_matrix + dk,
                                             damping_matrix=system.damping_matrix + dc)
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
    drives = dataclasses.replace(robot.drives, servo="pd", position_gain=None, velocity_gain=None, kp=(0.0, 0.0),
                                 kd=(0.0, 0.0), velocity_integral_time=None, current_loop_bandwidth=None)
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
    u = (np.asarray(robot.drives.kp) * q_ref + np.asarray(robot.drives.kd) * np.asarray(dq_ref, dtype=float)
         + np.asarray(tau_ff, dtype=float))
    return np.concatenate([np.zeros_like(u), u], axis=-1)


def total_energy(robot: Any, q: Any, dq: Any, theta: Any, dtheta: Any) -> np.ndarray:
    """Kinetic energy of links and rotors plus the spring energy [J], shape (...).

    E = ½ q'ᵀ M(q) q' + ½ θm'ᵀ B θm' + ½ (θm − q)ᵀ K (θm − q).

    Parameters
    ----------
    robot : Scara
        The robot (mass matrix, rotor inertias, joint stiffness).
    q : array_like [rad], shape (..., 2)
        Link angles.
    dq : array_like [rad/s], shape (..., 2)
        Link rates.
    theta : array_like [rad], shape (..., 2)
        Motor angles referred to the link side.
    dtheta : array_like [rad/s], shape (..., 2)
        Motor rates referred to the link side.

    Returns
    -------
    ndarray [J], shape (...)
        Total mechanical energy.
    """
    q, dq, theta, dtheta = (np.asarray(v, dtype=float) for v in (q, dq, theta, dtheta))
    m = mass_matrix(robot, q[..., 1])
    e = theta - q
    return (0.5 * np.einsum("...i,...ij,...j->...", dq, m, dq)
            + 0.5 * np.sum(np.asarray(robot.drives.reflected_inertia) * dtheta**2, axis=-1)
            + 0.5 * np.sum(np.asarray(robot.joints.stiffness) * e**2, axis=-1))


@dataclass(frozen=True)
class ServoSimulation:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times [s].
    q, dq : ndarray, shape (n, 2)
        Link angles [rad] and rates [rad/s].
    theta, dtheta : ndarray, shape (n, 2)
        Motor angles and rates referred to the link side [rad], [rad/s].
    q_ref : ndarray, shape (n, 2)
        The reference at the output times [rad].
    tau : ndarray, shape (n, 2)
        Motor torques referred to the link side [N m].
    x, y : ndarray, shape (n,)
        Tool point from the link angles (forward kinematics) [m].
    work, dissipated : ndarray, shape (n,) or None
        Input work ∫ τᵀθm' dt and energy dissipated in the joint dampers [J]
        (with ``energy=True``).
    nfev : int
        Right-hand-side evaluations.
    feedforward : str
        The feedforward used ("none", "motor" or "rigid").
    rtol, atol : float
        The integration tolerances used (atol on [rad], [rad/s], [J]).
    extra : ndarray, shape (n, S - 8)
        The rest of the plant state (:class:`ArmPlant`): bending coordinates and rates, integrators
        [rad], current-loop torques [N m] (zero columns for a PD servo on rigid links).
    tool_deflection : ndarray, shape (n, 2)
        Tool-point displacement by the bending of links and quill [m], included in ``x``, ``y`` (the
        dynamic and the quasi-static bending vectors, :meth:`ArmPlant.tool_deflection`).
    n_bending : int
        Dynamic bending coordinates nf of a flexible-link plant (the first nf columns of ``extra``, then
        their rates; the quasi-static ones are not states).
    continuation : dict or None
        What ``resume=`` of :func:`simulate` and :func:`simulate_batch` continues: the RK45 integrator
        at the end of the record and what it was run for (None: a run that cannot be continued).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    y: np.ndarray
    work: np.ndarray | None
    dissipated: np.ndarray | None
    nfev: int
    feedforward: str
    rtol: float
    atol: float
    extra: np.ndarray | None = None
    tool_deflection: np.ndarray | None = None
    n_bending: int = 0
    #: what :func:`simulate` ``resume=`` continues from (the integrator at the end of the record)
    continuation: Any = dataclasses.field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready histories with unit-suffixed keys."""
        out = {
            "t_s": self.t, "q_rad": self.q, "dq_rad_s": self.dq, "theta_m_rad": self.theta,
            "dtheta_m_rad_s": self.dtheta, "q_ref_rad": self.q_ref, "tau_nm": self.tau,
            "x_m": self.x, "y_m": self.y, "feedforward": self.feedforward, "rtol": self.rtol,
            "atol": self.atol, "nfev": self.nfev,
        }
        if self.work is not None:
            out["work_j"] = self.work
            out["dissipated_j"] = self.dissipated
        return out




class ReferenceTable:
    """Linear interpolation of sampled rows on a uniform time grid, held at the end values.

    The one reference interpolation of the control wing: the ODE right-hand sides
    (scalar call per time), the output histories and the preview controller's
    resampling (:meth:`many`) all use it.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniform sample times [s], n >= 2.
    rows : array_like, shape (n, ...)
        Samples (any trailing shape, e.g. (n, 6) or (n, B, 6) for a batch).
    """

    def __init__(self, t: Any, rows: Any) -> None:
        t = np.asarray(t, dtype=float)
        self.t0 = float(t[0])
        self.dt = float(t[1] - t[0])
        if not np.allclose(np.diff(t), self.dt, rtol=1e-6, atol=1e-12):
            raise ConfigError("reference.t: must be uniformly spaced")
        self.rows = np.asarray(rows, dtype=float)
        self.last = self.rows.shape[0] - 1

    def __call__(self, t: float) -> np.ndarray:
        """Rows at one time ``t`` [s], shape rows.shape[1:] (fast scalar path for the ODE)."""
        s = (t - self.t0) / self.dt
        if s <= 0.0:
            return self.rows[0]
        if s >= self.last:
            return self.rows[self.last]
        i = int(s)
        w = s - i
        return self.rows[i] * (1.0 - w) + self.rows[i + 1] * w

    def many(self, t: Any) -> np.ndarray:
        """Rows at the times ``t`` [s], shape (m,) + rows.shape[1:].

        Parameters
        ----------
        t : array_like [s], shape (m,)
            Times; held at the first/last row outside the grid.

        Returns
        -------
        ndarray, shape (m,) + rows.shape[1:]
            Linearly interpolated rows.
        """
        s = np.clip((np.asarray(t, dtype=float) - self.t0) / self.dt, 0.0, float(self.last))
        i = np.minimum(np.floor(s).astype(np.int64), max(self.last - 1, 0))
        w = (s - i).reshape(s.shape + (1,) * (self.rows.ndim - 1))
        return self.rows[i] * (1.0 - w) + self.rows[np.minimum(i + 1, self.last)] * w


#: the plant models the time simulations accept (``--model`` of ``move``, ``cycle-time``, ``residual-map``):
#: ``flexible-link`` treats the bending vectors far above the servo band quasi-statically
#: (:func:`scaralab.models.flexible_link.quasi_static_model`), ``flexible-link-full`` integrates every one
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

    :func:`scaralab.models.flexible_link.time_model`: the ``flexible-link-4dof`` pose model (one converged
    mesh and one Craig–Bampton reduction for every pose, converged at q2 = 0, 90 and 180 deg) truncated
    to the few bending vectors that keep its lowest frequencies within 1 %; with ``"flexible-link"`` only
    its dynamic vectors (:func:`scaralab.models.flexible_link.quasi_static_model`,
    :func:`~scaralab.models.flexible_link.condensed_model`).  The same model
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
        :func:`scaralab.models.flexible_link.quasi_static_model`'s split (all dynamic for the full model).
    """
    if model == "flexible-link-full":
        arm, _, _ = time_model(robot, float(z))
        return BendingSplit(arm.n - arm.n_joint, 0)
    return quasi_static_model(robot, float(z))[1]


def servo_tail_matrices(robot: Any, q1: float, q2: float, model: str = "flexible-joint",
                        z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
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
            ys = np.r_[0:2, 4:4 + nd]  # link and dynamic bending coordinates (the rotors do not couple)
            s = slice(4 + nd, arm.n)
            m = arm.mass_matrix(float(q2))
            kss = arm.stiffness_matrix[s, s]
            acc = a[n + ys, :]
            rate = a[4:4 + nd, :]  # d(eta_d)/dt rows
            eta = -np.linalg.solve(kss, m[s][:, ys] @ acc + arm.damping_matrix[s, 4:4 + nd] @ rate)
            relief, _ = series_compliance(arm, nd, float(q2))  # the hubs q = y - A_q eta_s
            tip = arm.tip_matrix(float(q1), float(q2))
            c = c + (tip[:, s] - tip[:, ys] @ relief) @ eta
    return a, c


class ArmPlant:
    """The equation of motion of B servo-driven arms, vectorised over a leading batch axis.

    State (..., S): ``(q, θm, q', θm')`` [rad, rad/s] (link angles, motor angles referred to the link
    side, their rates; the first 8 entries, always), then the bending coordinates η and rates η' of
    a flexible-link plant (``nf`` each), the velocity-loop integrators z [rad] (2, if a drive has
    ``velocity_integral_time``) and the current-loop torques τ [N m] (2, if a drive has
    ``current_loop_bandwidth``); :attr:`n_state` = 8 + 2 nf + (2) + (2).  Inputs: the motor torque
    commands (..., 2) [N m, link side].

    * link side (rigid links) :func:`scaralab.models.rigid_arm.forward_dynamics`: M(q2) q'' + c(q, q') = f;
      (flexible links) the same Lagrangian with x = (q, η) and the reduced model's M(q2) (a function of
      q2 alone): M x'' + q2' M'(q2) x' − ½ e_q2 x'ᵀ M'(q2) x' + K_b x = B_j f, K_b the bending stiffness,
      B_j the joint columns; with ``model="flexible-link"`` the bending vectors far above the servo band
      (:func:`scaralab.models.flexible_link.quasi_static_model`) leave the state: its link coordinates are
      then the mean-axis ones y = x + A η_s (x = (q, η_d), A = M_xx⁻¹ M_xs), η_s = −K_ss⁻¹ (M_sx y'' +
      q2' M'_sx y' + C_sd η_d') is evaluated from y'' (:meth:`quasi_static_bending`, in
      :meth:`tool_deflection`), and the hubs q = y_q + G f − ... put the beams' compliance
      G = A_q K_ss⁻¹ A_qᵀ in series with the joint springs (:meth:`spring`; docs/models.md);
    * joint springs f = K (θm − q) + D (θm' − q') (or the reducer's catalogue curve), motor side
      B θm'' = τ − f;
    * servo (the cascade): velocity command w_cmd = q_ref' + (kp/kd)(q_ref − θm), clipped at the
      joint's maximum speed; velocity error e_v = w_cmd − θm'; command τ_cmd = kd e_v + k_i z + τ_ff
      (k_i = kd / Ti), saturated at the motor's peak torque; integrator z' = e_v except while the
      command saturates in the direction e_v drives it (conditional integration, the anti-windup rule);
      current loop τ' = w_c (τ_cmd − τ) (ideal: τ = τ_cmd).  Without integrator, current loop, limits
      or flexible links this is the plain PD law and the 8-entry state, bit for bit.

    :func:`simulate`, :func:`simulate_batch`, :func:`scaralab.control.batch.simulate_moves` and the
    sampled-data preview loop all call :meth:`derivative` (:meth:`closed_loop` with the servo).

    Parameters
    ----------
    robots : sequence of Scara
        One robot per batch entry (B >= 1).
    servo : bool
        Keep the servo (False: kp = kd = 0, no integrator, motors free; an ideal current loop).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        Rigid links, or the reduced bending links and quill (:func:`flexible_plant_model`).
    z : float
        Quill position [m] of a flexible-link plant (free length -z), held during the move.
    """

    def __init__(self, robots: Any, servo: bool = True, model: str = "flexible-joint", z: float = 0.0) -> None:
        robots = list(robots)
        check_plant_model(model)
        arms = [lumped_arm(r) for r in robots]
        self.n = len(robots)
        self.model = model
        self.arm = LumpedArm(*(np.array([getattr(a, f) for a in arms]) for f in ("a", "j1", "m2", "s2", "j2")))
        self._fd = arm_constants(self.arm)  # the constants of the forward-dynamics loop, (B,) each

        def stack(get: Any) -> np.ndarray:
            return np.array([[float(v) for v in get(r)] for r in robots]).reshape(self.n, 2)

        self.k = stack(lambda r: r.joints.stiffness)
        self.c = stack(lambda r: r.joints.damping)
        self.b = stack(lambda r: r.drives.reflected_inertia)
        zero = (0.0, 0.0)
        self.kp = stack(lambda r: r.drives.kp if servo else zero)
        self.kd = stack(lambda r: r.drives.kd if servo else zero)
        inf = (math.inf, math.inf)
        # limits (link side): saturation at the motors' peak torque, speed limiting of the velocity command
        self.tau_max = stack(lambda r: r.drives.peak_torque_link or inf)
        self.speed_max = stack(lambda r: r.drives.max_joint_speed or inf)
        self.limited = bool(servo and (np.isfinite(self.tau_max).any() or np.isfinite(self.speed_max).any()))
        # the reducers' catalogue curves (piecewise-linear springs); linear springs elsewhere
        curves = [r.drives.reducer if r.drives.reducer is not None and r.drives.reducer.has_curve else None
                  for r in robots]
        self.curved = any(c is not None for c in curves)
        if self.curved:
            segs = [c.segments() if c is not None else (np.repeat(np.array(r.joints.stiffness, float)[:, None], 3, 1),
                                                         np.full((2, 2), np.inf))
                    for c, r in zip(curves, robots)]
            self.k_seg = np.array([s[0] for s in segs])  # (B, 2, 3) [N m/rad]
            self.t_seg = np.array([s[1] for s in segs])  # (B, 2, 2) [N m]
        # the servo's states: velocity-loop integrators (conditional integration), current-loop lags
        self.pi = bool(servo and any(r.drives.velocity_integral_time is not None for r in robots))
        self.ki = stack(lambda r: r.drives.velocity_integral_gain if servo else zero)
        self.kpos = stack(lambda r: r.drives.position_loop_gain if servo else zero)
        cl = [r.drives.current_loop_bandwidth for r in robots]
        self.current_loop = any(w is not None for w in cl)
        self.wc = np.array([w if w is not None else inf for w in cl], dtype=float).reshape(self.n, 2)
        #: conditional integration (the anti-windup rule); False only to show what it prevents (tests)
        self.anti_windup = True
        #: a quasi-static plant without dynamic vectors evaluates its series springs in the compiled loop
        #: (False: the array expressions, the reference; tests)
        self.compiled_series = True
        # flexible links: the reduced model's link-side mass parts, bending stiffness and tool-point rows; the
        # quasi-static vectors' rows (mass coupling, stiffness, damping coupling, tool-point rows)
        self.nf = 0
        self.nq = 0
        self.split = None
        if model in FLEXIBLE_PLANTS:
            if model == "flexible-link-full":
                full = [time_model(r, float(z))[0] for r in robots]
                splits = [BendingSplit(f.n - 4, 0) for f in full]
            else:
                pairs = [quasi_static_model(r, float(z)) for r in robots]
                full, splits = [p[0] for p in pairs], [p[1] for p in pairs]
            sizes = {(f.n, s.n_dynamic) for f, s in zip(full, splits)}
            if len(sizes) != 1:
                raise ConfigError("robots: a flexible-link batch needs one reduced model size for every arm "
                                  f"(got {sorted(sizes)} coordinates and dynamic bending vectors)")
            self.split = splits[0] if len(robots) == 1 else max(splits, key=lambda sp: sp.error)
            nd = splits[0].n_dynamic
            n_all = full[0].n
            keep = np.r_[0:2, 4:4 + nd]  # links and dynamic beams (the rotors are decoupled: their inertia is B)
            self.flex = [condensed_model(f, nd) for f in full]
            self.nf = nd
            self.nq = n_all - 4 - nd
            self.m_parts = np.array([f.mass_parts[:, keep][:, :, keep] for f in full])  # (B, 6, nx, nx)
            bend = [sum(v for nm, v in f.stiffness_parts.items() if nm.endswith("bending")) for f in full]
            self.k_bend = np.array([kb[np.ix_(keep, keep)] for kb in bend])  # (B, nx, nx)
            self.tip_parts = np.array([f.tip_rows[..., 4:4 + nd] for f in full])  # (B, 3, 2, nf)
            self.c_bend = np.array([f.damping_matrix[4:4 + nd, 4:4 + nd] for f in full])  # (B, nf, nf)
            if self.nq:
                s = np.r_[4 + nd:n_all]
                self.m_sx = np.array([f.mass_parts[:, s][:, :, keep] for f in full])  # (B, 6, nq, nx)
                self.k_ss_inv = np.array([np.linalg.inv(kb[np.ix_(s, s)]) for kb in bend])  # (B, nq, nq)
                self.c_sd = np.array([f.damping_matrix[np.ix_(s, np.r_[4:4 + nd])] for f in full])  # (B, nq, nf)
                self.tip_qs = np.array([f.tip_rows[..., s] for f in full])  # (B, 3, 2, nq)
                # the series compliance (docs/models.md): A = M_xx^-1 M_xs, the hub angles q = y - A_q eta_s
                self.m_xs = np.swapaxes(self.m_sx, -1, -2)  # (B, 6, nx, nq)
                self.tip_x = np.array([f.tip_rows[..., keep] for f in full])  # (B, 3, 2, nx)
                self.k_mat = np.einsum("bi,ij->bij", self.k, np.eye(2))
                self.m_all = np.concatenate([self.m_parts, self.m_xs], axis=-1)  # (B, 6, nx, nx + nq)
                if self.curved:  # the curve's segments: torsions where they end, and their offsets
                    k, t = self.k_seg, self.t_seg
                    with np.errstate(invalid="ignore"):
                        p1 = t[..., 0] / k[..., 0]
                        p2 = p1 + (t[..., 1] - t[..., 0]) / k[..., 1]
                        self._segments = (p1, p2, t[..., 0] - k[..., 1] * p1, t[..., 1] - k[..., 2] * p2)
                    self._seg_table = np.ascontiguousarray(np.concatenate(
                        [np.stack(self._segments, axis=-1), k], axis=-1))  # (B, 2, 7)
                else:
                    self._seg_table = np.zeros((self.n, 2, 7))
                self._loop_args = (np.ascontiguousarray(self.m_all[:, :, :2, :]),
                                   np.ascontiguousarray(self.k_ss_inv), np.ascontiguousarray(self.k),
                                   np.ascontiguousarray(self.c), self.curved, self._seg_table, _SERIES_NEWTON_STEPS)
        self.i_eta = 8
        self.i_z = 8 + 2 * self.nf
        self.i_tau = self.i_z + (2 if self.pi else 0)
        self.n_state = self.i_tau + (2 if self.current_loop else 0)

    # -- state pieces ---------------------------------------------------------------------------------
    def rest_state(self, rows0: np.ndarray) -> np.ndarray:
        """At rest on the reference: links and motors at q_ref, rates q_ref', no bending, integrators at 0,
        the torques at the feedforward; ``rows0`` (..., 6) -> (..., :attr:`n_state`).

        Parameters
        ----------
        rows0 : ndarray, shape (..., 6)
            Reference rows at the start (q_ref [rad], q_ref' [rad/s], τ_ff [N m]).

        Returns
        -------
        ndarray, shape (..., n_state)
            The initial state.
        """
        parts = [rows0[..., 0:2], rows0[..., 0:2], rows0[..., 2:4], rows0[..., 2:4]]
        lead = rows0.shape[:-1]
        if self.nf:
            parts.append(np.zeros(lead + (2 * self.nf,)))
        if self.pi:
            parts.append(np.zeros(lead + (2,)))
        if self.current_loop:
            parts.append(rows0[..., 4:6])
        return np.concatenate(parts, axis=-1)

    def applied_torque(self, st: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The motor torque acting on the rotors [N m], shape (B, 2): the current loop's state, or the command.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State.
        u : ndarray [N m], shape (B, 2)
            Torque command, link side.

        Returns
        -------
        ndarray [N m], shape (B, 2)
        """
        if not self.current_loop:
            return u
        return np.where(np.isfinite(self.wc), st[..., self.i_tau:self.i_tau + 2], u)

    def quasi_static_bending(self, st: np.ndarray) -> np.ndarray:
        """The quasi-static bending coordinates η_s = −K_ss⁻¹ (M_sx(q2) x'' + q2' M'_sx(q2) x' + C_sd η_d') [m].

        x = (q, η_d) the coordinates of the state (a quasi-static plant's: the mean-axis link angles y) and
        x'' from the same derivative (:meth:`link_dynamics` under the joint torques of the state, which do
        not depend on the motor torques); the joints-free inertia of η_s dropped, relative error
        O((f_motion / f_bending)²) (docs/models.md).

        Parameters
        ----------
        st : ndarray, shape (..., B, n_state)
            States (the batch on the last axis but one).

        Returns
        -------
        ndarray [m], shape (..., B, nq)
            The quasi-static vectors' coordinates (nq = 0: an empty last axis).
        """
        if not self.nq:
            return np.zeros(st.shape[:-1] + (0,))
        nf = self.nf
        acc = self.link_dynamics(st, self.spring(st))  # (..., B, 2 + nf)
        v = np.concatenate([st[..., 4:6], st[..., 8 + nf:8 + 2 * nf]], axis=-1)
        w, dw = self._weights(st[..., 1])
        m = np.einsum("...k,...kij->...ij", w, self.m_sx)
        dm = np.einsum("...k,...kij->...ij", dw, self.m_sx)
        rhs = np.einsum("...ij,...j->...i", m, acc) + st[..., 5:6] * np.einsum("...ij,...j->...i", dm, v)
        if nf:
            rhs = rhs + np.einsum("...ij,...j->...i", self.c_sd, v[..., 2:])
        return -np.einsum("...ij,...j->...i", self.k_ss_inv, rhs)

    def tool_deflection(self, st: np.ndarray) -> np.ndarray:
        """Tool-point displacement (x, y) by the bending of links and quill [m], shape (..., 2) (zeros if rigid).

        Parameters
        ----------
        st : ndarray, shape (..., B, n_state)
            States (the batch on the last axis but one).

        Returns
        -------
        ndarray [m], shape (..., B, 2)
            Base-frame deflection, linear in the bending coordinates (the reduced model's tip rows): the
            dynamic ones of the state and the quasi-static ones (:meth:`quasi_static_bending`, from the
            derivative at the same states, vectorised over every leading axis).
        """
        if not (self.nf or self.nq):
            return np.zeros(st.shape[:-1] + (2,))
        q1, q2 = st[..., 0], st[..., 1]
        c, s = np.cos(q2)[..., None, None], np.sin(q2)[..., None, None]
        local = np.zeros(st.shape[:-1] + (2,))
        if self.nf:
            eta = st[..., self.i_eta:self.i_eta + self.nf]
            rows = self.tip_parts[:, 0] + c * self.tip_parts[:, 1] + s * self.tip_parts[:, 2]  # (..., B, 2, nf)
            local = local + np.einsum("...ij,...j->...i", rows, eta)  # along, across link 2
        if self.nq:
            # the tool moves with the hubs q = y - A_q eta_s and the bending: (T_s - T_x A) eta_s
            eta_s = self.quasi_static_bending(st)
            rows = self.tip_qs[:, 0] + c * self.tip_qs[:, 1] + s * self.tip_qs[:, 2]  # (..., B, 2, nq)
            rows_x = self.tip_x[:, 0] + c * self.tip_x[:, 1] + s * self.tip_x[:, 2]  # (..., B, 2, nx)
            a, _ = self._relief(st)
            local = local + np.einsum("...ij,...j->...i", rows - rows_x @ a, eta_s)
        th = q1 + q2
        ct, sn = np.cos(th), np.sin(th)
        return np.stack([ct * local[..., 0] - sn * local[..., 1], sn * local[..., 0] + ct * local[..., 1]], axis=-1)

    def spring_elastic(self, st: np.ndarray) -> np.ndarray:
        """Elastic joint torque [N m], shape (B, 2): K (θm − q), or the reducer's catalogue curve.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s], ...).

        Returns
        -------
        ndarray [N m], shape (B, 2)
        """
        phi = st[..., 2:4] - st[..., 0:2]
        if not self.curved:
            return self.k * phi
        return curve_torque(phi, self.k_seg, self.t_seg)

    def spring(self, st: np.ndarray) -> np.ndarray:
        """Joint spring and damper torque K (θm − q) + D (θm' − q') [N m], shape (B, 2).

        With quasi-static bending vectors the hubs q are not the state's link angles y: the springs act in
        series with the beams' compliance (:meth:`_series_spring`).

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s], ...).

        Returns
        -------
        ndarray [N m], shape (B, 2)
        """
        if self.nq:
            return self._series_spring(st)
        if self.curved:
            return self.spring_elastic(st) + self.c * (st[..., 6:8] - st[..., 4:6])
        return self.k * (st[..., 2:4] - st[..., 0:2]) + self.c * (st[..., 6:8] - st[..., 4:6])

    def _weights(self, q2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (1, cos, sin, cos², sin², sin cos) weights of the mass parts and their q2-derivatives."""
        c, s = np.cos(q2), np.sin(q2)
        w, dw = np.empty(q2.shape + (6,)), np.empty(q2.shape + (6,))
        sc = s * c
        w[..., 0], w[..., 1], w[..., 2], w[..., 3], w[..., 4], w[..., 5] = 1.0, c, s, c * c, s * s, sc
        dw[..., 0], dw[..., 1], dw[..., 2], dw[..., 3], dw[..., 4], dw[..., 5] = 0.0, -s, c, -2.0 * sc, 2.0 * sc, \
            c * c - s * s
        return w, dw

    def _relief(self, st: np.ndarray, w: np.ndarray | None = None,
                m: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """A = M_xx⁻¹ M_xs (..., B, nx, nq) and the series compliance G = A_q K_ss⁻¹ A_qᵀ (..., B, 2, 2)."""
        if m is None:
            m = np.einsum("...k,...kij->...ij", self._weights(st[..., 1])[0] if w is None else w, self.m_all)
        nx = 2 + self.nf
        if nx == 2:
            m_xx = m[..., :2]
            det = m_xx[..., 0, 0] * m_xx[..., 1, 1] - m_xx[..., 0, 1] * m_xx[..., 1, 0]
            inv = np.empty(m_xx.shape)
            inv[..., 0, 0], inv[..., 0, 1] = m_xx[..., 1, 1], -m_xx[..., 0, 1]
            inv[..., 1, 0], inv[..., 1, 1] = -m_xx[..., 1, 0], m_xx[..., 0, 0]
            a = (inv / det[..., None, None]) @ m[..., 2:]
        else:
            a = np.linalg.solve(m[..., :nx], m[..., nx:])
        aq = a[..., :2, :]
        return a, aq @ self.k_ss_inv @ np.swapaxes(aq, -1, -2)

    def _series_spring(self, st: np.ndarray) -> np.ndarray:
        """The joint torques of a quasi-static plant: the springs in series with the quasi-static compliance.

        The link coordinates of the state are y = x + A η_s (:func:`scaralab.models.flexible_link.series_compliance`),
        the hub angles q = y_q + G f − A_q η_v, η_v = K_ss⁻¹ (r_s − Aᵀ r_x) from the velocity-product
        terms r (Coriolis and centrifugal); so f = spring(e − G f) + D (I + G K_t)⁻¹ e', e = θm − y_q + A_q η_v,
        e' = θm' − y_q' (K_t the spring's tangent stiffness; the damper acts on the rate of the series
        deflection to first order in D).  Linear springs: f = (I + K G)⁻¹ (K e + D (I + G K)⁻¹ e'); the
        catalogue curve: the linear relation on the segment of the torsion, solved again on the segment
        found until it stays (Newton's method on the piecewise-linear relation, exact on the segment).
        """
        nf = self.nf
        if nf == 0 and self.compiled_series:
            flat = st.reshape(-1, st.shape[-1])
            cols = [np.ascontiguousarray(flat[:, j]) for j in (1, 4, 5)]
            e = flat[:, 2:4] - flat[:, 0:2]
            de = flat[:, 6:8] - flat[:, 4:6]
            ib = np.tile(np.arange(self.n), flat.shape[0] // self.n)
            out = np.empty((flat.shape[0], 2))
            _series_compiled()(*cols, np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1]),
                               np.ascontiguousarray(de[:, 0]), np.ascontiguousarray(de[:, 1]), ib,
                               *self._loop_args, out)
            return out.reshape(st.shape[:-1] + (2,))
        nx = 2 + nf
        w, dw = self._weights(st[..., 1])
        m = np.einsum("...k,...kij->...ij", w, self.m_all)  # (M_xx, M_xs) and their q2-derivatives
        dm = np.einsum("...k,...kij->...ij", dw, self.m_all)
        a, g = self._relief(st, m=m)
        aq = a[..., :2, :]
        v = np.concatenate([st[..., 4:6], st[..., 8 + nf:8 + 2 * nf]], axis=-1)
        dmv = np.einsum("...ij,...i->...j", dm, v)  # (dM_xx v, dM_sx v): dM_xx is symmetric
        r_x = -st[..., 5:6] * dmv[..., :nx]
        r_x[..., 1] += 0.5 * np.einsum("...i,...i->...", v, dmv[..., :nx])
        r_s = -st[..., 5:6] * dmv[..., nx:]
        eta_v = np.einsum("...ij,...j->...i", self.k_ss_inv, r_s - np.einsum("...ji,...j->...i", a, r_x))
        e = st[..., 2:4] - st[..., 0:2] + np.einsum("...ij,...j->...i", aq, eta_v)
        de = st[..., 6:8] - st[..., 4:6]
        eye = _EYE2
        solve = _solve2
        if not self.curved:
            damp = self.c * solve(eye + g @ self.k_mat, de)
            return solve(eye + self.k_mat @ g, self.k * e + damp)
        # on a segment the curve is k_t phi + b: solve the linear relation there, and again on the segment
        # the torsion found lies on until it stays
        p1, p2, b2, b3 = self._segments
        k1, k2, k3 = self.k_seg[..., 0], self.k_seg[..., 1], self.k_seg[..., 2]

        def segment(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            x = np.abs(phi)
            first, second = x <= p1, x <= p2
            return (np.where(first, k1, np.where(second, k2, k3)),
                    np.sign(phi) * np.where(first, 0.0, np.where(second, b2, b3)))

        kt, b = segment(e)
        for _ in range(_SERIES_NEWTON_STEPS):
            ktm = kt[..., :, None] * eye
            f = solve(eye + ktm @ g, kt * e + b + self.c * solve(eye + g @ ktm, de))
            phi = e - np.einsum("...ij,...j->...i", g, f)
            new, new_b = segment(phi)
            if np.array_equal(new, kt) and np.array_equal(new_b, b):
                break
            kt, b = new, new_b
        return f

    # -- the servo ------------------------------------------------------------------------------------
    def command(self, st: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Torque command within the limits and the integrator rate (anti-windup), for reference rows ``ref``.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State.
        ref : ndarray, shape (B, 6)
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]).

        Returns
        -------
        u : ndarray [N m], shape (B, 2)
            Motor torque command, link side (:meth:`servo_torque`).
        zdot : ndarray [rad/s], shape (B, 2), or None
            z' = e_v, zero where the command saturates in the direction e_v pushes it (None without
            integrator).
        """
        tau = self.kp * (ref[..., 0:2] - st[..., 2:4]) + self.kd * (ref[..., 2:4] - st[..., 6:8]) + ref[..., 4:6]
        if not self.pi:
            return (tau if not self.limited else self.limit(tau, st, ref)), None
        tau = tau + self.ki * st[..., self.i_z:self.i_z + 2]
        ev = ref[..., 2:4] + self.kpos * (ref[..., 0:2] - st[..., 2:4]) - st[..., 6:8]
        if not self.limited:
            return tau, ev
        w_cmd = ref[..., 2:4] + self.kpos * (ref[..., 0:2] - st[..., 2:4])
        w_lim = np.clip(w_cmd, -self.speed_max, self.speed_max)
        ev = w_lim - st[..., 6:8]
        over = w_lim != w_cmd
        if np.any(over):
            tau = np.where(over, self.kd * ev + self.ki * st[..., self.i_z:self.i_z + 2] + ref[..., 4:6], tau)
        u = np.clip(tau, -self.tau_max, self.tau_max)
        # conditional integration: hold the integrator while the command saturates in e_v's direction
        if not self.anti_windup:
            return u, ev
        zdot = np.where((u != tau) & (ev * tau > 0), 0.0, ev)
        return u, zdot

    def servo_torque(self, st: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """τ = Kp (q_ref − θm) + Kd (q_ref' − θm') + k_i z + τ_ff [N m], shape (B, 2), for reference rows
        ``ref`` (B, 6) = (q_ref, q_ref', τ_ff), within the drives' limits (the torque command).

        Written as the cascade it is, τ = Kd (ω_cmd − θm') + k_i z + τ_ff with the velocity command
        ω_cmd = q_ref' + (Kp/Kd)(q_ref − θm): speed limiting clips ω_cmd to ± the joint's maximum speed
        (motor maximum / N), and the torque saturates at ± N × the motor's peak torque.  Where no limit
        binds and there is no integrator the expression is the plain PD law, bit for bit.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s], ...).
        ref : ndarray, shape (B, 6)
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]).

        Returns
        -------
        ndarray [N m], shape (B, 2)
            Motor torque command, link side.
        """
        return self.command(st, ref)[0]

    def limit(self, tau: np.ndarray, st: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
        """Apply speed limiting (when ``ref`` is given) and torque saturation to motor torques ``tau`` (B, 2).

        Parameters
        ----------
        tau : ndarray [N m], shape (B, 2)
            Unlimited motor torques, link side.
        st : ndarray, shape (B, n_state)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s], ...).
        ref : ndarray, shape (B, 6), optional
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]); without
            them only the torque saturation applies.

        Returns
        -------
        ndarray [N m], shape (B, 2)
            Torques within ± the drives' peak torque (link side).
        """
        if ref is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                w_cmd = ref[..., 2:4] + np.where(self.kd > 0, self.kp / self.kd, 0.0) * (ref[..., 0:2] - st[..., 2:4])
            over = np.abs(w_cmd) > self.speed_max
            if np.any(over):
                w_lim = np.clip(w_cmd, -self.speed_max, self.speed_max)
                tau = np.where(over, self.kd * (w_lim - st[..., 6:8]) + ref[..., 4:6], tau)
        return np.clip(tau, -self.tau_max, self.tau_max)

    # -- the equation of motion -----------------------------------------------------------------------
    def link_dynamics(self, st: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Link-side accelerations under the joint torques ``f`` (B, 2): q'' (B, 2), or (q'', η'') (B, 2 + nf).

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State.
        f : ndarray [N m], shape (B, 2)
            Joint spring and damper torques on the links.

        Returns
        -------
        ndarray, shape (B, 2 + nf)
            [rad/s^2] for q, [m/s^2 or rad/s^2] for the bending coordinates.
        """
        if not self.nf:
            if st.ndim != 2:
                return forward_dynamics(self.arm, st[..., 1], st[..., 4:6], f)
            # the ODE solvers' call, tens of thousands of times: forward_dynamics' loop on the columns directly
            acc = np.empty((st.shape[0], 2))
            acc[:, 0], acc[:, 1] = forward_dynamics_flat(self._fd, st[:, 1], st[:, 4], st[:, 5], f[:, 0], f[:, 1])
            return acc
        nf = self.nf
        x = np.concatenate([st[..., 0:2], st[..., 8:8 + nf]], axis=-1)
        v = np.concatenate([st[..., 4:6], st[..., 8 + nf:8 + 2 * nf]], axis=-1)
        w, dw = self._weights(st[..., 1])
        m = np.einsum("...k,...kij->...ij", w, self.m_parts)
        dm = np.einsum("...k,...kij->...ij", dw, self.m_parts)
        dmv = np.einsum("...ij,...j->...i", dm, v)
        rhs = -np.einsum("...ij,...j->...i", self.k_bend, x) - st[..., 5:6] * dmv
        rhs[..., 2:] -= np.einsum("...ij,...j->...i", self.c_bend, v[..., 2:])
        rhs[..., 1] += 0.5 * np.einsum("...i,...i->...", v, dmv)
        rhs[..., 0:2] += f
        return np.linalg.solve(m, rhs[..., None])[..., 0]

    def derivative(self, st: np.ndarray, u: np.ndarray, zdot: np.ndarray | None = None) -> np.ndarray:
        """d(state)/dt, shape (B, n_state), for state ``st`` (B, n_state) and motor torque commands ``u`` (B, 2).

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s], [η, η'], [z], [τ]).
        u : ndarray [N m], shape (B, 2)
            Motor torque commands, link side (with an ideal current loop the torques applied).
        zdot : ndarray [rad/s], shape (B, 2), optional
            Integrator rates (:meth:`command`); None: the integrators hold.

        Returns
        -------
        ndarray, shape (B, n_state)
            (q', θm' [rad/s], q'', θm'' [rad/s^2], [η', η''], [z'], [τ' (N m/s)]).
        """
        f = self.spring(st)
        acc = self.link_dynamics(st, f)
        tau = self.applied_torque(st, u)
        if self.n_state == 8:
            return np.concatenate([st[..., 4:8], acc, (tau - f) / self.b], axis=-1)
        nf = self.nf
        parts = [st[..., 4:8], acc[..., 0:2], (tau - f) / self.b]
        if nf:
            parts += [st[..., 8 + nf:8 + 2 * nf], acc[..., 2:]]
        if self.pi:
            parts.append(np.zeros_like(u) if zdot is None else zdot)
        if self.current_loop:
            tq = st[..., self.i_tau:self.i_tau + 2]
            parts.append(np.where(np.isfinite(self.wc), self.wc * (u - tq), 0.0))
        return np.concatenate(parts, axis=-1)

    def closed_loop(self, st: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """d(state)/dt under the servo following reference rows ``ref`` (B, 6): the right-hand side of every
        servo simulation.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State.
        ref : ndarray, shape (B, 6)
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]).

        Returns
        -------
        ndarray, shape (B, n_state)
        """
        u, zdot = self.command(st, ref)
        return self.derivative(st, u, zdot)

    def one_arm_rhs(self, table: "ReferenceTable") -> Any:
        """The right-hand side of :meth:`closed_loop` for one arm on Python floats, or None where it does not apply.

        The ODE solver's call of a single simulated move (:func:`simulate`), tens of thousands of times on one
        8-entry state: there the array version spends its time in ~40 numpy calls on 2-element arrays, not in
        the arithmetic.  This is the same law operation for operation — the reference rows interpolated as
        :class:`ReferenceTable` does, the PD command of :meth:`command`, the springs of :meth:`spring`, the
        link side by the forward-dynamics loop :func:`scaralab.models.rigid_arm.forward_dynamics` runs
        (:mod:`scaralab.models._arm_loop`), the motor side of :meth:`derivative` — so it returns the same
        bits (tested).  It applies to one arm (B = 1) on rigid links with linear springs and a PD servo
        without limits, integrator or current loop (the 8-entry state); None otherwise.

        Parameters
        ----------
        table : ReferenceTable
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]), shape (n, 1, 6) or (n, 6).

        Returns
        -------
        callable or None
            ``rhs(t, y) -> list`` of the 8 state rates, ``y`` the state (8,) at time ``t`` [s].
        """
        if not (self.n == 1 and self.n_state == 8 and not self.nf and not self.curved and not self.limited
                and not self.pi and not self.current_loop and self.model == "flexible-joint"):
            return None
        kp1, kp2 = (float(v) for v in self.kp[0])
        kd1, kd2 = (float(v) for v in self.kd[0])
        k1, k2 = (float(v) for v in self.k[0])
        c1, c2 = (float(v) for v in self.c[0])
        b1, b2 = (float(v) for v in self.b[0])
        consts = [c.tolist() for c in self._fd]
        rows = table.rows.reshape(table.rows.shape[0], 6).tolist()
        t0, dt, last = table.t0, table.dt, table.last
        fd = _fd_loop
        acc1, acc2 = [0.0], [0.0]

        def rhs(t: float, y: np.ndarray) -> list:
            s = (t - t0) / dt
            if s <= 0.0:
                r = rows[0]
            elif s >= last:
                r = rows[last]
            else:
                i = int(s)
                w = s - i
                v = 1.0 - w
                r = [a * v + b * w for a, b in zip(rows[i], rows[i + 1])]
            q1, q2, th1, th2, dq1, dq2, dth1, dth2 = y.tolist()
            u1 = kp1 * (r[0] - th1) + kd1 * (r[2] - dth1) + r[4]
            u2 = kp2 * (r[1] - th2) + kd2 * (r[3] - dth2) + r[5]
            f1 = k1 * (th1 - q1) + c1 * (dth1 - dq1)
            f2 = k2 * (th2 - q2) + c2 * (dth2 - dq2)
            fd([q2], [dq1], [dq2], [f1], [f2], *consts, acc1, acc2)
            return [dq1, dq2, dth1, dth2, acc1[0], acc2[0], (u1 - f1) / b1, (u2 - f2) / b2]

        return rhs

    def energy(self, st: np.ndarray) -> np.ndarray:
        """Kinetic energy of links (and bending) and rotors plus the joint-spring and bending energy [J].

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State.

        Returns
        -------
        ndarray [J], shape (B,)
            (Linear joint springs: the stiffness K; a catalogue curve is not integrated here.)
        """
        e = st[..., 2:4] - st[..., 0:2]
        rot = 0.5 * np.sum(self.b * st[..., 6:8] ** 2 + self.k * e * e, axis=-1)
        if not self.nf:
            m = mass_matrix(self.arm, st[..., 1])
            return 0.5 * np.einsum("...i,...ij,...j->...", st[..., 4:6], m, st[..., 4:6]) + rot
        nf = self.nf
        x = np.concatenate([st[..., 0:2], st[..., 8:8 + nf]], axis=-1)
        v = np.concatenate([st[..., 4:6], st[..., 8 + nf:8 + 2 * nf]], axis=-1)
        w = self._weights(st[..., 1])[0]
        m = np.einsum("...k,...kij->...ij", w, self.m_parts)
        return (0.5 * np.einsum("...i,...ij,...j->...", v, m, v)
                + 0.5 * np.einsum("...i,...ij,...j->...", x, self.k_bend, x) + rot)

    def rk4_hold(self, st: np.ndarray, u: np.ndarray, dt: float, substeps: int = 2) -> np.ndarray:
        """Advance the state (B, n_state) over ``dt`` [s] with the torques (B, 2) held (zero-order hold), classical RK4.

        Parameters
        ----------
        st : ndarray, shape (B, n_state)
            State at the start.
        u : ndarray [N m], shape (B, 2)
            Motor torque commands held over the step, link side (no integrator runs: the sampled-data
            controller replaces the servo).
        dt : float
            Step [s].
        substeps : int
            RK4 steps within ``dt``.

        Returns
        -------
        ndarray, shape (B, n_state)
            The state at the end of the step.
        """
        h = dt / substeps
        for _ in range(substeps):
            k1 = self.derivative(st, u)
            k2 = self.derivative(st + 0.5 * h * k1, u)
            k3 = self.derivative(st + 0.5 * h * k2, u)
            k4 = self.derivative(st + h * k3, u)
            st = st + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return st


#: at most this many segment solves of the series spring relation of a quasi-static plant with a
#: catalogue-curve reducer (piecewise linear: exact once on the right segment; the series compliance is a
#: few per cent of the spring's, so the first solve's segment almost always is, the second then is)
_SERIES_NEWTON_STEPS = 4


_EYE2 = np.eye(2)
#: the compiled :func:`_series_loop` (numba, loaded on the first quasi-static plant without dynamic vectors)
_SERIES_COMPILED: list = []


def _series_loop(q2, dq1, dq2, e1, e2, de1, de2, ib, parts, kinv, k, c, curved, seg, steps, out):  # noqa: ANN001
    """:meth:`ArmPlant._series_spring` without dynamic vectors, one loop over the B rows (numba-compiled).

    The same operations (tested against the array version): ``parts`` (B, 6, 2, 2 + nq) the (M_qq, M_qs)
    parts, ``kinv`` (B, nq, nq), ``k``, ``c`` (B, 2), ``seg`` (B, 2, 7) = (p1, p2, b2, b3, k1, k2, k3) of
    the curve's segments, row i of the states taking those of arm ``ib[i]``; ``out`` (n, 2) the joint torques.
    """
    nb = out.shape[0]
    nq = kinv.shape[1]
    nc = 2 + nq
    m = np.empty((2, nc))
    dm = np.empty((2, nc))
    a = np.empty((2, nq))
    w = np.empty(6)
    dw = np.empty(6)
    rhs = np.empty(nq)
    eta = np.empty(nq)
    e = np.empty(2)
    kt = np.empty(2)
    bt = np.empty(2)
    phi = np.empty(2)
    for i in range(nb):
        b = ib[i]
        cs = math.cos(q2[i])
        sn = math.sin(q2[i])
        sc = sn * cs
        w[0], w[1], w[2], w[3], w[4], w[5] = 1.0, cs, sn, cs * cs, sn * sn, sc
        dw[0], dw[1], dw[2], dw[3], dw[4], dw[5] = 0.0, -sn, cs, -2.0 * sc, 2.0 * sc, cs * cs - sn * sn
        for r in range(2):
            for j in range(nc):
                x = 0.0
                y = 0.0
                for kk in range(6):
                    x += w[kk] * parts[b, kk, r, j]
                    y += dw[kk] * parts[b, kk, r, j]
                m[r, j] = x
                dm[r, j] = y
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        for j in range(nq):  # A = M_qq^-1 M_qs
            a[0, j] = (m[1, 1] * m[0, 2 + j] - m[0, 1] * m[1, 2 + j]) / det
            a[1, j] = (m[0, 0] * m[1, 2 + j] - m[1, 0] * m[0, 2 + j]) / det
        g00 = 0.0
        g01 = 0.0
        g11 = 0.0
        for j in range(nq):  # G = A K_ss^-1 A^T
            for kk in range(nq):
                g00 += a[0, j] * kinv[b, j, kk] * a[0, kk]
                g01 += a[0, j] * kinv[b, j, kk] * a[1, kk]
                g11 += a[1, j] * kinv[b, j, kk] * a[1, kk]
        v1 = dq1[i]
        v2 = dq2[i]
        d0 = dm[0, 0] * v1 + dm[1, 0] * v2  # dM_qq v (symmetric)
        d1 = dm[0, 1] * v1 + dm[1, 1] * v2
        rx0 = -v2 * d0
        rx1 = -v2 * d1 + 0.5 * (v1 * d0 + v2 * d1)
        for j in range(nq):  # r_s - A^T r_x, r_s = -q2' dM_sq v
            rhs[j] = -v2 * (dm[0, 2 + j] * v1 + dm[1, 2 + j] * v2) - (a[0, j] * rx0 + a[1, j] * rx1)
        for j in range(nq):
            x = 0.0
            for kk in range(nq):
                x += kinv[b, j, kk] * rhs[kk]
            eta[j] = x
        e[0] = e1[i]
        e[1] = e2[i]
        for r in range(2):
            x = 0.0
            for j in range(nq):
                x += a[r, j] * eta[j]
            e[r] += x
        kt[0] = k[b, 0]
        kt[1] = k[b, 1]
        bt[0] = 0.0
        bt[1] = 0.0
        phi[0] = e[0]
        phi[1] = e[1]
        fa = 0.0
        fb = 0.0
        for it in range(steps + 1):
            if curved:  # the segment of each torsion: slope kt and offset bt
                same = it > 0
                for r in range(2):
                    x = abs(phi[r])
                    if x <= seg[b, r, 0]:
                        ks, off = seg[b, r, 4], 0.0
                    elif x <= seg[b, r, 1]:
                        ks, off = seg[b, r, 5], seg[b, r, 2]
                    else:
                        ks, off = seg[b, r, 6], seg[b, r, 3]
                    off = off if phi[r] > 0 else (-off if phi[r] < 0 else 0.0)
                    if ks != kt[r] or off != bt[r]:
                        same = False
                    kt[r] = ks
                    bt[r] = off
                if same or it == steps:
                    break
            # damper: c (I + G K_t)^-1 de
            m00 = 1.0 + g00 * kt[0]
            m01 = g01 * kt[1]
            m10 = g01 * kt[0]
            m11 = 1.0 + g11 * kt[1]
            dt = m00 * m11 - m01 * m10
            da = c[b, 0] * ((m11 * de1[i] - m01 * de2[i]) / dt)
            db = c[b, 1] * ((m00 * de2[i] - m10 * de1[i]) / dt)
            # (I + K_t G) f = K_t e + b + damp
            m00 = 1.0 + kt[0] * g00
            m01 = kt[0] * g01
            m10 = kt[1] * g01
            m11 = 1.0 + kt[1] * g11
            dt = m00 * m11 - m01 * m10
            ra = kt[0] * e[0] + bt[0] + da
            rb = kt[1] * e[1] + bt[1] + db
            fa = (m11 * ra - m01 * rb) / dt
            fb = (m00 * rb - m10 * ra) / dt
            if not curved:
                break
            phi[0] = e[0] - (g00 * fa + g01 * fb)
            phi[1] = e[1] - (g01 * fa + g11 * fb)
        out[i, 0] = fa
        out[i, 1] = fb


def _series_compiled():  # noqa: ANN202
    if not _SERIES_COMPILED:
        import numba  # local: heavy (numba), loaded for a quasi-static plant's first evaluation

        _SERIES_COMPILED.append(numba.njit(cache=True, nogil=True, error_model="numpy")(_series_loop))
    return _SERIES_COMPILED[0]


def _solve2(m: np.ndarray, r: np.ndarray) -> np.ndarray:
    """m⁻¹ r for stacks of 2 x 2 matrices m (..., 2, 2) and vectors r (..., 2), by Cramer's rule."""
    det = m[..., 0, 0] * m[..., 1, 1] - m[..., 0, 1] * m[..., 1, 0]
    out = np.empty(np.broadcast_shapes(m.shape[:-1], r.shape))
    out[..., 0] = (m[..., 1, 1] * r[..., 0] - m[..., 0, 1] * r[..., 1]) / det
    out[..., 1] = (m[..., 0, 0] * r[..., 1] - m[..., 1, 0] * r[..., 0]) / det
    return out


# The explicit integrators are bounded: a move whose fastest closed-loop pole needs more steps than this is
# refused before the work starts (a stiff arm: huge servo gains against small inertias), and the solve_ivp
# runs stop with an error at 6 right-hand-side evaluations per step beyond it.  30 000 steps are 120 s of
# simulated time at the 4 ms maximum step (the longest settle window plus the settling extension is 90 s),
# about 20 s of computing.
MAX_INTEGRATOR_STEPS = 30_000
RK45_STABILITY_RADIUS = 3.3  # |h λ| on the negative real axis inside the Dormand-Prince stability region
MAX_STEP_SAMPLES = 4.0  # solve_ivp max_step, in reference samples
FLEXIBLE_BUDGET_FACTOR = 10  # right-hand-side budget of a flexible-link run, in multiples of the rigid-link one


def fastest_pole(robot: Any, q1: float, q2: float, servo: bool = True, model: str = "flexible-joint",
                 z: float = 0.0) -> float:
    """Largest |λ| [rad/s] of the servo-driven arm linearised at a pose (what limits an explicit step).

    Parameters
    ----------
    robot : Scara
    q1, q2 : float
        Joint angles of the pose [rad].
    servo : bool
        With the servo (False: motors free, the plant of the sampled-data loop).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model (:data:`PLANT_MODELS`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    float
        max |λ| of the state matrix of :func:`linearised_servo_system` [rad/s] (inf if not finite).
    """
    a, _ = linearised_servo_system(robot, q1, q2, servo=servo, model=model, z=z).state_space()
    lam = np.linalg.eigvals(a)
    return float(np.abs(lam).max()) if np.all(np.isfinite(lam)) else math.inf


#: solve_ivp method of the stiff runs: Radau IIA (order 5, L-stable), for the kHz bending modes of
#: realistic links, which would make every explicit step stability-limited (about 7.8e5 RK45 steps for a
#: standard cycle of scara-600 with 1e5 / 5e4 N m^2 links; Radau: 4 s, agreeing with BDF and LSODA to 1e-10 m)
STIFF_METHOD = "Radau"


def _explicit_cost(robot: Any, reference: "JointReference", t_end: float, servo: bool, model: str,
                   z: float) -> tuple[float, float, float, float]:
    """(RK45 steps, fastest pole [rad/s], span [s], implicit steps) of a simulation (:func:`check_integration_cost`)."""
    dt = float(reference.t[1] - reference.t[0])
    span = float(t_end) - float(reference.t[0])
    lam = max(fastest_pole(robot, *map(float, reference.q[i]), servo=servo, model=model, z=z) for i in (0, -1))
    return span * max(1.0 / (MAX_STEP_SAMPLES * dt), lam / RK45_STABILITY_RADIUS), lam, span, \
        span / (MAX_STEP_SAMPLES * dt)


def integration_method(robot: Any, reference: "JointReference", t_end: float, *, servo: bool = True,
                       model: str = "flexible-joint", z: float = 0.0) -> str:
    """The solve_ivp method of a servo simulation: ``"RK45"``, or :data:`STIFF_METHOD` for a flexible-link
    arm whose bending modes would need more than :data:`MAX_INTEGRATOR_STEPS` explicit steps.

    Parameters
    ----------
    robot : Scara
        The robot simulated.
    reference : JointReference
        The reference (its sample step and its first and last poses).
    t_end : float
        Final simulated time [s].
    servo : bool
        With the servo (False: motors free).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model.
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    str
        ``"RK45"`` or ``"Radau"``.
    """
    steps = _explicit_cost(robot, reference, t_end, servo, model, z)[0]
    return STIFF_METHOD if (model in FLEXIBLE_PLANTS and not steps <= MAX_INTEGRATOR_STEPS) else "RK45"


def check_integration_cost(robot: Any, reference: "JointReference", t_end: float, *,
                           max_steps: int = MAX_INTEGRATOR_STEPS, servo: bool = True, model: str = "flexible-joint",
                           z: float = 0.0) -> int:
    """Refuse a simulation whose integration would need more than ``max_steps`` steps.

    The explicit estimate is (t_end − t0) × max(1 / max_step, |λ|max / 3.3), with |λ|max the fastest
    pole of the linearised arm at the reference's start and end poses (:func:`fastest_pole`) and 3.3
    the RK45 stability radius.  A flexible-link arm beyond it (stiff bending links) is integrated by
    :data:`STIFF_METHOD` instead (:func:`integration_method`), whose steps are set by the reference's
    sampling, (t_end − t0) / max_step; returns the estimate of the method used.

    Parameters
    ----------
    robot : Scara
        The robot simulated.
    reference : JointReference
        The reference (its sample step sets the maximum step, its first and
        last poses the poles).
    t_end : float
        Final simulated time [s].
    max_steps : int
        Step budget (default :data:`MAX_INTEGRATOR_STEPS`).
    servo : bool
        With the servo (False: motors free).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model.
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    int
        Estimated number of integrator steps.

    Raises
    ------
    ConfigError
        Naming the drive and joint parameters that set the fastest pole.
    """
    steps, lam, span, implicit = _explicit_cost(robot, reference, t_end, servo, model, z)
    if not steps <= max_steps and model in FLEXIBLE_PLANTS and implicit <= max_steps:
        return int(math.ceil(implicit))
    if not steps <= max_steps:
        what = "drives.kp, drives.kd, joints" + (", bending_stiffness" if model in FLEXIBLE_PLANTS else "")
        raise ConfigError(
            f"{what}: the servo-driven arm's fastest closed-loop pole is {lam:.3g} rad/s, "
            f"which needs about {steps:.3g} integrator steps for {span:g} s of simulation (limit {max_steps}); "
            "the gains and stiffnesses against the link and rotor inertias are outside the range the simulation "
            "supports (a current loop far faster than the servo makes it stiff: leave current_loop_bandwidth_hz "
            "out for an ideal current loop)")
    return int(math.ceil(steps))


class _Solution:
    """What :func:`_integrate` returns: solve_ivp's ``t``, ``y``, ``nfev`` and the integrator to resume."""

    def __init__(self, t: np.ndarray, y: np.ndarray, nfev: int, solver: Any = None) -> None:
        self.t, self.y, self.nfev, self.solver = t, y, nfev, solver


def _budget_error(span: float) -> ConfigError:
    return ConfigError(f"drives.kp, drives.kd, joints: the simulation needed more than {MAX_INTEGRATOR_STEPS} "
                       f"integrator steps for {span:g} s (a stiff arm: the gains and stiffnesses against "
                       "the link and rotor inertias are outside the range the simulation supports)")


def _integrate(plant: ArmPlant, table: ReferenceTable, s0: np.ndarray, t0: float, t_end: float, t_eval: np.ndarray, *,
               servo: bool, energy: bool, rtol: float, atol: float, method: str, max_step: float,
               resume: Any = None, keep: np.ndarray | None = None) -> _Solution:
    """Integrate the plant (B runs) under the servo following the reference rows of ``table``
    ((n, B, 6): q_ref, q_ref', τ_ff) from the state s0 (B, S); with ``energy`` the input work and the
    dissipated energy (B, 2) are appended to the state.  The one integrator of :func:`simulate` and
    :func:`simulate_batch`.

    RK45 runs on :class:`scaralab.control._ode.DormandPrince` (scipy's RK45, resumable: ``resume`` is the
    integrator of a previous call, continued to ``t_end``, on its state components ``keep`` when given;
    the outputs ``t_eval`` are the new ones); the
    maximum step ``max_step`` holds while the reference changes, up to its last sample, and the
    tolerances alone set the steps where it is held.  Other methods (the stiff runs' Radau) go to
    solve_ivp."""
    nb = plant.n
    ns = plant.n_state
    # undamped bending modes make the steps accuracy-limited (resolving their ringing), not stability-limited:
    # a flexible-link plant gets FLEXIBLE_BUDGET_FACTOR times the evaluations
    budget = 6 * MAX_INTEGRATOR_STEPS * (FLEXIBLE_BUDGET_FACTOR if plant.nf else 1) + 50
    calls = [0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] > budget:
            raise DormandPrince.BudgetExceeded
        st = y[: ns * nb].reshape(nb, ns)
        if servo:
            u, zdot = plant.command(st, table(t))
        else:
            u, zdot = np.zeros((nb, 2)), None
        d = plant.derivative(st, u, zdot)
        if not energy:
            return d.ravel()
        de = st[:, 6:8] - st[:, 4:6]
        extra = np.stack([np.sum(plant.applied_torque(st, u) * st[:, 6:8], axis=-1),
                          np.sum(plant.c * de * de, axis=-1)], axis=-1)
        return np.concatenate([d.ravel(), extra.ravel()])

    scale = math.sqrt(nb)
    if method == "RK45":
        if resume is not None and keep is not None:
            solver = resume.subset(keep, rhs, rtol / scale, atol / scale)
        elif resume is not None:
            solver = resume.copy()
        else:
            fast = plant.one_arm_rhs(table) if servo and not energy else None
            y0 = s0.ravel() if not energy else np.concatenate([s0.ravel(), np.zeros(2 * nb)])
            solver = DormandPrince(fast or rhs, t0, y0, rtol=rtol / scale, atol=atol / scale, max_step=max_step,
                                   max_step_until=table.t0 + table.dt * table.last, first_interval=t_end - t0,
                                   max_calls=budget)
        try:
            y = solver.advance(t_end, t_eval)
        except DormandPrince.BudgetExceeded:
            raise _budget_error(t_end - t0) from None
        return _Solution(t_eval, y, solver.nfev, solver.copy())
    from scipy.integrate import solve_ivp  # local: heavy (scipy.integrate), only for the stiff (Radau) runs

    y0 = s0.ravel() if not energy else np.concatenate([s0.ravel(), np.zeros(2 * nb)])

    def counted(t: float, y: np.ndarray) -> np.ndarray:
        try:
            return rhs(t, y)
        except DormandPrince.BudgetExceeded:
            raise _Budget from None

    try:
        sol = solve_ivp(counted, (t0, t_end), y0, method=method, t_eval=t_eval, rtol=rtol / scale,
                        atol=atol / scale, max_step=max_step)
    except _Budget:
        raise _budget_error(t_end - t0) from None
    if not sol.success:  # a programming or parameter problem, not a user input
        raise RuntimeError(f"servo simulation failed: {sol.message}")
    return _Solution(sol.t, sol.y, int(sol.nfev))


class _Budget(Exception):
    """The right-hand-side budget ran out inside solve_ivp (carried out of it, then reported as the budget error)."""


def _reference_rows(robot: Any, ref: JointReference, feedforward: str, servo: bool) -> np.ndarray:
    ff = feedforward_torque(robot, ref, feedforward) if servo else np.zeros_like(ref.q)
    return np.hstack([ref.q, ref.dq, ff])


def _histories(plant: ArmPlant, robots: list, sol: Any, table: ReferenceTable, servo: bool, energy: bool,
               feedforward: str, rtol: float, atol: float, lengths: list[int] | None = None) -> list[ServoSimulation]:
    """The histories of every run of a batch (B = len(robots)) on the output times of ``sol`` (run b: the
    first ``lengths[b]`` of them)."""
    nb = plant.n
    ns = plant.n_state
    ys = np.moveaxis(sol.y[: ns * nb].reshape(nb, ns, -1), -1, 0)  # (n, B, S)
    refs_all = table.many(sol.t)  # (n, B, 6)
    # the torque the integration used: the same servo law (and limits) as the right-hand side; with a
    # current loop the torque acting (its state)
    if servo:
        tau_all = plant.applied_torque(ys, plant.servo_torque(ys, refs_all))
    else:
        tau_all = np.zeros(ys.shape[:2] + (2,))
    bend_all = plant.tool_deflection(ys)
    extra_all = sol.y[ns * nb:].reshape(nb, 2, -1) if energy else None
    out = []
    for b, robot in enumerate(robots):
        m = sol.t.size if lengths is None else lengths[b]
        y = ys[:m, b]  # (m, S)
        q, theta, dq, dtheta = y[:, 0:2], y[:, 2:4], y[:, 4:6], y[:, 6:8]
        x, yy = forward(robot, q[:, 0], q[:, 1])
        bend = bend_all[:m, b]
        extra = extra_all[b, :, :m] if energy else None
        out.append(ServoSimulation(
            t=sol.t[:m], q=q, dq=dq, theta=theta, dtheta=dtheta, q_ref=refs_all[:m, b, 0:2], tau=tau_all[:m, b],
            x=x + bend[:, 0], y=yy + bend[:, 1], work=extra[0] if energy else None,
            dissipated=extra[1] if energy else None, nfev=int(sol.nfev),
            feedforward=feedforward if servo else "servo off", rtol=rtol, atol=atol, extra=y[:, 8:],
            tool_deflection=bend, n_bending=plant.nf))
    return out


def _joined(old: ServoSimulation, new: ServoSimulation) -> ServoSimulation:
    """The histories of ``old`` followed by those of ``new`` (a resumed run; every history is per sample)."""
    def cat(name: str) -> Any:
        a, b = getattr(old, name), getattr(new, name)
        return None if a is None else np.concatenate([a, b])

    names = ("t", "q", "dq", "theta", "dtheta", "q_ref", "tau", "x", "y", "work", "dissipated", "extra",
             "tool_deflection")
    return dataclasses.replace(new, **{nm: cat(nm) for nm in names})


def simulate(robot: Any, reference: JointReference, t_end: float | None = None, *,
             feedforward: str = "rigid", servo: bool = True, initial_state: Any = None,
             t_eval: Any = None, dt_out: float = 1e-3, energy: bool = False,
             rtol: float = 1e-8, atol: float = 1e-10, method: str | None = None, model: str = "flexible-joint",
             z: float = 0.0, resume: ServoSimulation | None = None) -> ServoSimulation:
    """Simulate the servo-driven arm following ``reference``.

    RK45 is :class:`scaralab.control._ode.DormandPrince` (scipy's RK45, operation for operation): its step
    is at most :data:`MAX_STEP_SAMPLES` reference samples while the reference changes and set by the
    tolerances alone once it is held after its last sample; ``resume`` continues a previous run's
    integration to a later ``t_end`` (a record extended to prove settling), which gives the run to
    ``t_end`` that had been asked for at once (to the last bits of the output times).  One arm with a plain
    PD servo on rigid links is integrated through :meth:`ArmPlant.one_arm_rhs` (the same bits as
    :meth:`ArmPlant.closed_loop`).

    Parameters
    ----------
    robot : Scara
    reference : JointReference
        q_ref(t) and its derivatives (linearly interpolated between samples,
        held at the end values after the last sample; :class:`ReferenceTable`).
    t_end : float, optional
        Final time [s] (default: the end of the reference).
    feedforward : {"none", "motor", "rigid"}
    servo : bool
        False: τ = 0 (motors free; the energy test).
    initial_state : array_like, shape (S,), optional
        The :class:`ArmPlant` state ((q, θm, q', θm', ...), :attr:`ArmPlant.n_state` entries) at
        t = reference.t[0]; default: at rest on the reference.
    t_eval : array_like, optional
        Output times [s]; default a uniform grid of step ``dt_out``.
    dt_out : float
        Output step [s] when ``t_eval`` is not given.
    energy : bool
        Integrate the input work and the dissipated energy with the state.
    rtol, atol : float
        solve_ivp tolerances (atol on angles [rad], rates [rad/s], energies [J]).
    method : str, optional
        solve_ivp method; default :func:`integration_method` ("RK45", or "Radau" for stiff bending links).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        Rigid links, or the reduced bending links and quill (:class:`ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model (free length -z).
    resume : ServoSimulation, optional
        A previous result of this function for the same robot, ``reference`` (the same object) and options,
        with the default output grid, ending before ``t_end``: its integration is continued (RK45; other
        methods run again from the start) and its histories are kept.

    Returns
    -------
    ServoSimulation
        Histories on the output times.

    Raises
    ------
    ConfigError
        ``feedforward`` unknown, ``t_end`` not after the start, a stiff arm beyond
        :data:`MAX_INTEGRATOR_STEPS`, or a ``resume`` of another run or of one not ending before ``t_end``.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    t0 = float(reference.t[0])
    t_end = float(reference.t[-1] if t_end is None else t_end)
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    check_integration_cost(robot, reference, t_end, servo=servo, model=model, z=z)
    if method is None:
        method = integration_method(robot, reference, t_end, servo=servo, model=model, z=z)
    rows = _reference_rows(robot, reference, feedforward, servo)
    table = ReferenceTable(reference.t, rows[:, None, :])
    plant = ArmPlant([robot], servo=servo, model=model, z=z)
    if initial_state is None:
        s0 = plant.rest_state(rows[0])
    else:
        s0 = np.asarray(initial_state, dtype=float)
        if s0.size != plant.n_state:
            raise ConfigError(f"initial_state: needs {plant.n_state} entries for this plant (got {s0.size})")
        s0 = s0.reshape(plant.n_state)
    key = (robot, feedforward, servo, energy, rtol, atol, method, model, z, dt_out, initial_state is None)
    cont = None
    if resume is not None:
        cont = resume.continuation
        if (cont is None or cont["reference"] is not reference or cont["key"] != key or t_eval is not None
                or not cont["t"][-1] < t_end):
            raise ConfigError("resume: must be a simulation of the same robot, reference and options, with the "
                              "default output grid, ending before t_end")
        if method != "RK45":
            cont = None
    if t_eval is None:
        n = max(2, int(round((t_end - t0) / dt_out)) + 1)
        t_eval = np.linspace(t0, t_end, n)
    t_eval = np.asarray(t_eval, dtype=float)
    if cont is None:
        sol = _integrate(plant, table, s0[None, :], t0, t_end, t_eval, servo=servo, energy=energy, rtol=rtol,
                         atol=atol, method=method, max_step=MAX_STEP_SAMPLES * table.dt)
        sim = _histories(plant, [robot], sol, table, servo, energy, feedforward, rtol, atol)[0]
    else:  # the new samples only, after the resumed run's histories
        sol = _integrate(plant, table, s0[None, :], t0, t_end, t_eval[resume.t.size:], servo=servo, energy=energy,
                         rtol=rtol, atol=atol, method=method, max_step=MAX_STEP_SAMPLES * table.dt,
                         resume=cont["solver"])
        sim = _joined(resume, _histories(plant, [robot], sol, table, servo, energy, feedforward, rtol, atol)[0])
    if sol.solver is None:
        return sim
    return dataclasses.replace(sim, continuation={"solver": sol.solver, "t": sim.t, "reference": reference,
                                                  "key": key})


def simulate_batch(robots: list, references: list, t_end: float, *, feedforward: str = "rigid",
                   dt_out: float = 1e-3, rtol: float = 1e-6, atol: float = 1e-8,
                   method: str | None = None, model: str = "flexible-joint", z: float = 0.0,
                   resume: list | None = None, t_ends: list | None = None) -> list[ServoSimulation]:
    """Several independent runs of :func:`simulate` integrated together (one vectorised ODE).

    Every run has its own robot (plant) and reference; the references must share
    their start time and sample step (they are held at their end values up to
    ``t_end``).  The same plant code (:class:`ArmPlant`) and reference
    interpolation (:class:`ReferenceTable`) as :func:`simulate`, with the batch on
    the leading axis.  The tolerances are divided by √B for B runs, because solve_ivp
    controls the RMS error over all components; each run then meets about the
    tolerance it would alone (tested; with one run it *is* :func:`simulate`).

    Parameters
    ----------
    robots : list of Scara, length B
    references : list of JointReference, length B
    t_end : float
        Common final time [s].
    feedforward : {"none", "motor", "rigid"}
        Feedforward of every run (:func:`feedforward_torque`).
    dt_out : float
        Output step [s].
    rtol, atol : float
        Tolerances per run (see above).
    method : str, optional
        solve_ivp method; default "RK45", or :data:`STIFF_METHOD` when a run needs it
        (:func:`integration_method`).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model of every run (:class:`ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model.
    resume : list of ServoSimulation, optional
        One per run: results of one earlier call with these robots and references among its runs (the
        same objects) and the same options, ending before ``t_end``; their integration is continued
        (RK45), the runs not listed are dropped from it (the tolerances are then those of B runs), and
        their histories are kept.  Anything else runs from the start.
    t_ends : list of float, optional
        One per run: the end of its histories [s] (at most ``t_end``, on the common grid; the batch is
        integrated to ``t_end``); default ``t_end`` for every run.

    Raises
    ------
    ConfigError
        Unknown ``feedforward``, no runs or unequal lengths, references that do
        not share start and step, ``t_end`` not after the start, or a stiff arm
        beyond :data:`MAX_INTEGRATOR_STEPS`.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    nb = len(references)
    if nb == 0 or len(robots) != nb:
        raise ConfigError("simulate_batch: need one robot per reference (at least one run)")
    t0 = float(references[0].t[0])
    dt = float(references[0].t[1] - references[0].t[0])
    for r in references:
        if abs(float(r.t[0]) - t0) > 1e-12 or abs(float(r.t[1] - r.t[0]) - dt) > 1e-12 * max(1.0, dt):
            raise ConfigError("simulate_batch: references must share their start time and sample step")
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    for robot, ref in zip(robots, references):
        check_integration_cost(robot, ref, t_end, model=model, z=z)
    if method is None:
        stiff = any(integration_method(r, ref, t_end, model=model, z=z) == STIFF_METHOD
                    for r, ref in zip(robots, references))
        method = STIFF_METHOD if stiff else "RK45"
    n_grid = max(r.t.size for r in references)
    rows = np.empty((n_grid, nb, 6))
    for b, (robot, ref) in enumerate(zip(robots, references)):
        data = _reference_rows(robot, ref, feedforward, True)
        rows[: ref.t.size, b] = data
        rows[ref.t.size:, b] = data[-1]  # held at the end values
    table = ReferenceTable(t0 + dt * np.arange(n_grid), rows)
    plant = ArmPlant(robots, model=model, z=z)
    n_out = max(2, int(round((t_end - t0) / dt_out)) + 1)
    t_eval = np.linspace(t0, t_end, n_out)
    lengths = None if t_ends is None else [int(np.searchsorted(t_eval, float(e) + 1e-9, side="right")) for e in t_ends]
    key = (feedforward, dt_out, rtol, atol, method, model, z)
    conts = [None if r is None else r.continuation for r in (resume or [None] * nb)]
    if len(conts) == nb and method == "RK45" and all(
            c is not None and c["key"] == key and c["solver"] is conts[0]["solver"] and c["whole"]
            and c["reference"] is ref and c.get("robot") is rb and c["t"][-1] < t_end
            for c, ref, rb in zip(conts, references, robots)):
        # continue the earlier batch's integration of these runs: their state components only
        ns = plant.n_state
        keep = np.concatenate([np.arange(ns) + ns * c["index"] for c in conts])
        sol = _integrate(plant, table, None, t0, t_end, t_eval[conts[0]["t"].size:], servo=True, energy=False,
                         rtol=rtol, atol=atol, method=method, max_step=MAX_STEP_SAMPLES * dt,
                         resume=conts[0]["solver"], keep=keep)
        start = conts[0]["t"].size
        sims = [_joined(old, new) for old, new in
                zip(resume, _histories(plant, robots, sol, table, True, False, feedforward, rtol, atol,
                                       None if lengths is None else [max(m - start, 0) for m in lengths]))]
    else:
        sol = _integrate(plant, table, plant.rest_state(rows[0]), t0, t_end, t_eval, servo=True, energy=False,
                         rtol=rtol, atol=atol, method=method, max_step=MAX_STEP_SAMPLES * dt)
        sims = _histories(plant, robots, sol, table, True, False, feedforward, rtol, atol, lengths)
    if sol.solver is None:
        return sims
    # a run whose histories stop before the batch's end cannot be continued (its last samples are not kept)
    return [dataclasses.replace(sim, continuation={"solver": sol.solver, "t": sim.t, "reference": ref, "robot": rb,
                                                   "index": b, "key": key, "whole": sim.t.size == t_eval.size})
            for b, (sim, ref, rb) in enumerate(zip(sims, references, robots))]
