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
The equations are integrated with :func:`scipy.integrate.solve_ivp`
(RK45, default ``rtol = 1e-8``, ``atol = 1e-10`` on angles [rad] and
rates [rad/s]).  Optionally the input work ∫ τᵀ θm' dt and the dissipated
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

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.models._arm_loop import arm_constants, forward_dynamics_flat
from scaralab.models.rigid_arm import coriolis_vector, forward_dynamics, lumped_arm, mass_matrix, LumpedArm
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import forward
from scaralab.models.linear_system import LinearSystem
from scaralab.robot import curve_torque
import dataclasses
from scaralab.models.flexible_joint import flexible_joint_4dof_system
from scaralab.models.registry import ModelOptions

__all__ = [
    "FEEDFORWARDS",
    "JointReference",
    "ServoSimulation",
    "linearised_servo_system",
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


def linearised_servo_system(robot: Any, q1: float, q2: float, *, servo: bool = True) -> LinearSystem:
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

    Returns
    -------
    LinearSystem
        M [kg m^2], C [N m s/rad], K [N m/rad], shape (4, 4); tip matrix
        [m/rad], shape (2, 4).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> linearised_servo_system(Scara.paper(), 0.0, 1.5).n
    4
    """
    if not servo:
        robot = dataclasses.replace(robot, drives=dataclasses.replace(robot.drives, kp=(0.0, 0.0), kd=(0.0, 0.0)))
    return flexible_joint_4dof_system(robot, ModelOptions(q1=float(q1), q2=float(q2)))


def servo_forcing(robot: Any, q_ref: Any, dq_ref: Any, tau_ff: Any = 0.0) -> np.ndarray:
    """Generalized force of the servo reference on the 4-DOF model [N m], shape (..., 4).

    Q = (0, 0, Kp q_ref + Kd q_ref' + τ_ff): the reference enters the motor rows
    of :func:`linearised_servo_system`.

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
        The solve_ivp tolerances used (atol on [rad], [rad/s], [J]).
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


class ArmPlant:
    """The equation of motion of B servo-driven flexible-joint arms, vectorised over a leading batch axis.

    State (..., 8) = (q, θm, q', θm') [rad, rad/s] (link angles, motor angles referred
    to the link side, their rates); inputs: motor torques (..., 2) [N m, link side].
    The link side is :func:`scaralab.dynamics.forward_dynamics` (the rigid arm's
    M(q), C(q, q') with the spring and damper torque), the motor side B θm'' = τ −
    K (θm − q) − D (θm' − q') (the module docstring).  :func:`simulate`,
    :func:`simulate_batch` and the sampled-data preview loop all call
    :meth:`derivative`.

    Parameters
    ----------
    robots : sequence of Scara
        One robot per batch entry (B >= 1).
    servo : bool
        Keep the PD gains (False: kp = kd = 0, motors free).
    """

    def __init__(self, robots: Any, servo: bool = True) -> None:
        robots = list(robots)
        arms = [lumped_arm(r) for r in robots]
        self.n = len(robots)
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

    def spring_elastic(self, st: np.ndarray) -> np.ndarray:
        """Elastic joint torque [N m], shape (B, 2): K (θm − q), or the reducer's catalogue curve.

        Parameters
        ----------
        st : ndarray, shape (B, 8)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).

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

        Parameters
        ----------
        st : ndarray, shape (B, 8)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).

        Returns
        -------
        ndarray [N m], shape (B, 2)
        """
        if self.curved:
            return self.spring_elastic(st) + self.c * (st[..., 6:8] - st[..., 4:6])
        return self.k * (st[..., 2:4] - st[..., 0:2]) + self.c * (st[..., 6:8] - st[..., 4:6])

    def servo_torque(self, st: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """τ = Kp (q_ref − θm) + Kd (q_ref' − θm') + τ_ff [N m], shape (B, 2), for reference rows
        ``ref`` (B, 6) = (q_ref, q_ref', τ_ff), within the drives' limits.

        Written as the cascade it is, τ = Kd (ω_cmd − θm') + τ_ff with the velocity command
        ω_cmd = q_ref' + (Kp/Kd)(q_ref − θm): speed limiting clips ω_cmd to ± the joint's maximum speed
        (motor maximum / N), and the torque saturates at ± N × the motor's peak torque.  Where no limit
        binds the expression is the plain PD law, bit for bit.

        Parameters
        ----------
        st : ndarray, shape (B, 8)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).
        ref : ndarray, shape (B, 6)
            Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]).

        Returns
        -------
        ndarray [N m], shape (B, 2)
            Motor torque, link side.
        """
        tau = self.kp * (ref[..., 0:2] - st[..., 2:4]) + self.kd * (ref[..., 2:4] - st[..., 6:8]) + ref[..., 4:6]
        if not self.limited:
            return tau
        return self.limit(tau, st, ref)

    def limit(self, tau: np.ndarray, st: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
        """Apply speed limiting (when ``ref`` is given) and torque saturation to motor torques ``tau`` (B, 2).

        Parameters
        ----------
        tau : ndarray [N m], shape (B, 2)
            Unlimited motor torques, link side.
        st : ndarray, shape (B, 8)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).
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

    def derivative(self, st: np.ndarray, u: np.ndarray) -> np.ndarray:
        """d(state)/dt, shape (B, 8), for state ``st`` (B, 8) and motor torques ``u`` (B, 2) [N m].

        Parameters
        ----------
        st : ndarray, shape (B, 8)
            State (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).
        u : ndarray [N m], shape (B, 2)
            Motor torques, link side.

        Returns
        -------
        ndarray, shape (B, 8)
            (q', θm' [rad/s], q'', θm'' [rad/s^2]).
        """
        f = self.spring(st)
        if st.ndim != 2:
            ddq = forward_dynamics(self.arm, st[..., 1], st[..., 4:6], f)
            return np.concatenate([st[..., 4:8], ddq, (u - f) / self.b], axis=-1)
        # the ODE solvers' call, tens of thousands of times: forward_dynamics' loop on the columns directly
        out = np.empty(st.shape)
        out[:, 4], out[:, 5] = forward_dynamics_flat(self._fd, st[:, 1], st[:, 4], st[:, 5], f[:, 0], f[:, 1])
        out[:, 0:4] = st[:, 4:8]
        out[:, 6:8] = (u - f) / self.b
        return out

    def rk4_hold(self, st: np.ndarray, u: np.ndarray, dt: float, substeps: int = 2) -> np.ndarray:
        """Advance the state (B, 8) over ``dt`` [s] with the torques (B, 2) held (zero-order hold), classical RK4.

        Parameters
        ----------
        st : ndarray, shape (B, 8)
            State at the start (q [rad], θm [rad], q' [rad/s], θm' [rad/s]).
        u : ndarray [N m], shape (B, 2)
            Motor torques held over the step, link side.
        dt : float
            Step [s].
        substeps : int
            RK4 steps within ``dt``.

        Returns
        -------
        ndarray, shape (B, 8)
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


# The explicit integrators are bounded: a move whose fastest closed-loop pole needs more steps than this is
# refused before the work starts (a stiff arm: huge servo gains against small inertias), and the solve_ivp
# runs stop with an error at 6 right-hand-side evaluations per step beyond it.  30 000 steps are 120 s of
# simulated time at the 4 ms maximum step (the longest settle window plus the settling extension is 90 s),
# about 20 s of computing.
MAX_INTEGRATOR_STEPS = 30_000
RK45_STABILITY_RADIUS = 3.3  # |h λ| on the negative real axis inside the Dormand-Prince stability region
MAX_STEP_SAMPLES = 4.0  # solve_ivp max_step, in reference samples


def fastest_pole(robot: Any, q1: float, q2: float, servo: bool = True) -> float:
    """Largest |λ| [rad/s] of the servo-driven arm linearised at a pose (what limits an explicit step).

    Parameters
    ----------
    robot : Scara
    q1, q2 : float
        Joint angles of the pose [rad].
    servo : bool
        With the PD gains (False: motors free, the plant of the sampled-data loop).

    Returns
    -------
    float
        max |λ| of the state matrix of :func:`linearised_servo_system` [rad/s] (inf if not finite).
    """
    a, _ = linearised_servo_system(robot, q1, q2, servo=servo).state_space()
    lam = np.linalg.eigvals(a)
    return float(np.abs(lam).max()) if np.all(np.isfinite(lam)) else math.inf


def check_integration_cost(robot: Any, reference: "JointReference", t_end: float, *,
                           max_steps: int = MAX_INTEGRATOR_STEPS, servo: bool = True) -> int:
    """Refuse a simulation whose explicit integration would need more than ``max_steps`` steps.

    The estimate is (t_end − t0) × max(1 / max_step, |λ|max / 3.3), with |λ|max the fastest pole
    of the linearised arm at the reference's start and end poses (:func:`fastest_pole`) and 3.3
    the RK45 stability radius; returns the estimate.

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
        With the PD gains (False: motors free).

    Returns
    -------
    int
        Estimated number of integrator steps.

    Raises
    ------
    ConfigError
        Naming the drive and joint parameters that set the fastest pole.
    """
    dt = float(reference.t[1] - reference.t[0])
    span = float(t_end) - float(reference.t[0])
    lam = max(fastest_pole(robot, *map(float, reference.q[i]), servo=servo) for i in (0, -1))
    steps = span * max(1.0 / (MAX_STEP_SAMPLES * dt), lam / RK45_STABILITY_RADIUS)
    if not steps <= max_steps:
        raise ConfigError(
            f"drives.kp, drives.kd, joints: the servo-driven arm's fastest closed-loop pole is {lam:.3g} rad/s, "
            f"which needs about {steps:.3g} integrator steps for {span:g} s of simulation (limit {max_steps}); "
            "the gains and stiffnesses against the link and rotor inertias are outside the range the simulation "
            "supports")
    return int(math.ceil(steps))


class _Budget(Exception):
    pass


def _integrate(plant: ArmPlant, table: ReferenceTable, s0: np.ndarray, t0: float, t_end: float, t_eval: np.ndarray, *,
               servo: bool, energy: bool, rtol: float, atol: float, method: str, max_step: float) -> Any:
    """Integrate the plant (B runs) under the PD servo following the reference rows of ``table``
    ((n, B, 6): q_ref, q_ref', τ_ff) from the state s0 (B, 8); with ``energy`` the input work and the
    dissipated energy (B, 2) are appended to the state.  The one integrator of :func:`simulate` and
    :func:`simulate_batch`."""
    from scipy.integrate import solve_ivp  # local: heavy (scipy.integrate)

    nb = plant.n
    budget = 6 * MAX_INTEGRATOR_STEPS + 50
    calls = [0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] > budget:
            raise _Budget
        st = y[: 8 * nb].reshape(nb, 8)
        u = plant.servo_torque(st, table(t)) if servo else np.zeros((nb, 2))
        d = plant.derivative(st, u)
        if not energy:
            return d.ravel()
        de = st[:, 6:8] - st[:, 4:6]
        extra = np.stack([np.sum(u * st[:, 6:8], axis=-1), np.sum(plant.c * de * de, axis=-1)], axis=-1)
        return np.concatenate([d.ravel(), extra.ravel()])

    y0 = s0.ravel() if not energy else np.concatenate([s0.ravel(), np.zeros(2 * nb)])
    scale = math.sqrt(nb)
    try:
        sol = solve_ivp(rhs, (t0, t_end), y0, method=method, t_eval=t_eval, rtol=rtol / scale, atol=atol / scale,
                        max_step=max_step)
    except _Budget:
        raise ConfigError(f"drives.kp, drives.kd, joints: the simulation needed more than {MAX_INTEGRATOR_STEPS} "
                          f"integrator steps for {t_end - t0:g} s (a stiff arm: the gains and stiffnesses against "
                          "the link and rotor inertias are outside the range the simulation supports)") from None
    if not sol.success:  # a programming or parameter problem, not a user input
        raise RuntimeError(f"servo simulation failed: {sol.message}")
    return sol


def _reference_rows(robot: Any, ref: JointReference, feedforward: str, servo: bool) -> np.ndarray:
    ff = feedforward_torque(robot, ref, feedforward) if servo else np.zeros_like(ref.q)
    return np.hstack([ref.q, ref.dq, ff])


def _histories(plant: ArmPlant, robot: Any, b: int, sol: Any, table: ReferenceTable, servo: bool, energy: bool,
               feedforward: str, rtol: float, atol: float) -> ServoSimulation:
    nb = plant.n
    ys = np.moveaxis(sol.y[: 8 * nb].reshape(nb, 8, -1), -1, 0)  # (n, B, 8)
    y = ys[:, b]  # (n, 8)
    refs_all = table.many(sol.t)  # (n, B, 6)
    refs = refs_all[:, b]
    # the torque the integration used: the same servo law (and limits) as the right-hand side
    tau = plant.servo_torque(ys, refs_all)[:, b] if servo else np.zeros((y.shape[0], 2))
    q, theta, dq, dtheta = y[:, 0:2], y[:, 2:4], y[:, 4:6], y[:, 6:8]
    x, yy = forward(robot, q[:, 0], q[:, 1])
    extra = sol.y[8 * nb:].reshape(nb, 2, -1)[b] if energy else None
    return ServoSimulation(
        t=sol.t, q=q, dq=dq, theta=theta, dtheta=dtheta, q_ref=refs[:, 0:2], tau=tau, x=x, y=yy,
        work=extra[0] if energy else None, dissipated=extra[1] if energy else None, nfev=int(sol.nfev),
        feedforward=feedforward if servo else "servo off", rtol=rtol, atol=atol)


def _rest_state(rows0: np.ndarray) -> np.ndarray:
    """At rest on the reference: links and motors at q_ref, rates q_ref'; rows0 (..., 6) -> (..., 8)."""
    return np.concatenate([rows0[..., 0:2], rows0[..., 0:2], rows0[..., 2:4], rows0[..., 2:4]], axis=-1)


def simulate(robot: Any, reference: JointReference, t_end: float | None = None, *,
             feedforward: str = "rigid", servo: bool = True, initial_state: Any = None,
             t_eval: Any = None, dt_out: float = 1e-3, energy: bool = False,
             rtol: float = 1e-8, atol: float = 1e-10, method: str = "RK45") -> ServoSimulation:
    """Simulate the servo-driven flexible-joint arm following ``reference``.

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
    initial_state : array_like, shape (8,), optional
        (q, θm, q', θm') at t = reference.t[0]; default: at rest on the reference.
    t_eval : array_like, optional
        Output times [s]; default a uniform grid of step ``dt_out``.
    dt_out : float
        Output step [s] when ``t_eval`` is not given.
    energy : bool
        Integrate the input work and the dissipated energy with the state.
    rtol, atol : float
        solve_ivp tolerances (atol on angles [rad], rates [rad/s], energies [J]).
    method : str
        solve_ivp method (explicit, e.g. "RK45").

    Returns
    -------
    ServoSimulation
        Histories on the output times.

    Raises
    ------
    ConfigError
        ``feedforward`` unknown, ``t_end`` not after the start, or a stiff arm beyond
        :data:`MAX_INTEGRATOR_STEPS`.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    t0 = float(reference.t[0])
    t_end = float(reference.t[-1] if t_end is None else t_end)
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    check_integration_cost(robot, reference, t_end, servo=servo)
    rows = _reference_rows(robot, reference, feedforward, servo)
    table = ReferenceTable(reference.t, rows[:, None, :])
    plant = ArmPlant([robot], servo=servo)
    s0 = _rest_state(rows[0]) if initial_state is None else np.asarray(initial_state, dtype=float).reshape(8)
    if t_eval is None:
        n = max(2, int(round((t_end - t0) / dt_out)) + 1)
        t_eval = np.linspace(t0, t_end, n)
    sol = _integrate(plant, table, s0[None, :], t0, t_end, np.asarray(t_eval, dtype=float), servo=servo,
                     energy=energy, rtol=rtol, atol=atol, method=method, max_step=MAX_STEP_SAMPLES * table.dt)
    return _histories(plant, robot, 0, sol, table, servo, energy, feedforward, rtol, atol)


def simulate_batch(robots: list, references: list, t_end: float, *, feedforward: str = "rigid",
                   dt_out: float = 1e-3, rtol: float = 1e-6, atol: float = 1e-8,
                   method: str = "RK45") -> list[ServoSimulation]:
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
    method : str
        solve_ivp method (explicit, e.g. "RK45").

    Returns
    -------
    list of ServoSimulation
        One per run, all on the common output grid from the start to ``t_end``.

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
        check_integration_cost(robot, ref, t_end)
    n_grid = max(r.t.size for r in references)
    rows = np.empty((n_grid, nb, 6))
    for b, (robot, ref) in enumerate(zip(robots, references)):
        data = _reference_rows(robot, ref, feedforward, True)
        rows[: ref.t.size, b] = data
        rows[ref.t.size:, b] = data[-1]  # held at the end values
    table = ReferenceTable(t0 + dt * np.arange(n_grid), rows)
    plant = ArmPlant(robots)
    n_out = max(2, int(round((t_end - t0) / dt_out)) + 1)
    sol = _integrate(plant, table, _rest_state(rows[0]), t0, t_end, np.linspace(t0, t_end, n_out), servo=True,
                     energy=False, rtol=rtol, atol=atol, method=method, max_step=MAX_STEP_SAMPLES * dt)
    return [_histories(plant, robot, b, sol, table, True, False, feedforward, rtol, atol)
            for b, robot in enumerate(robots)]
