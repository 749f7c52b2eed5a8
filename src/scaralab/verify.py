"""Our derived equations against an independent multibody engine (MuJoCo).

The paper validates its kinematic equations against a Simscape Multibody model
(Figs 9-11 and conclusion 5 of [1]).  This module automates that check with
MuJoCo [2] on the models exported by :mod:`scaralab.mjcf`:

1. :func:`compare_kinematics` - tool-point position, velocity and acceleration
   and the link angles, rates and accelerations along a trajectory (Figs 9-11).
2. :func:`compare_mass_matrix` - M(q) at random poses vs ``mujoco.mj_fullM``.
3. :func:`compare_frequencies` - natural frequencies of a linear model vs
   MuJoCo's continuous-time linearisation (central differences of ``qacc``) and
   vs the FFT peak of a free-vibration simulation.
4. :func:`compare_forced_response` - steady-state tool-point amplitude of our
   frequency response vs a MuJoCo simulation driven by F0 sin(w t).

Each returns a frozen result carrying :class:`ErrorMeasure` rows (max abs error,
max rel error, tolerance, passed).  Tolerances (:data:`TOLERANCES`):

* kinematics, mass matrix: 1e-9 relative to the peak magnitude - both sides are
  closed-form double-precision evaluations of the same mechanics, so only
  round-off (~1e-15) separates them; 1e-9 leaves room for ill-conditioned poses
  and for the token regularisation of :mod:`scaralab.mjcf` (<= 1e-11).
* linearised frequencies, stiffness and damping matrices: 1e-5 relative - the
  central difference with step h = 1e-6 has truncation error O(h^2) ~ 1e-12 and
  cancellation error O(eps / h) ~ 1e-10.
* simulated frequencies and forced amplitudes: 1e-2 relative - the RK4 phase
  error with 200 steps per period is ~1e-8, so the budget is the FFT peak
  interpolation (zero-padding x16, parabolic log-magnitude fit), the residual
  transient and the geometric nonlinearity of the finite amplitude.

MuJoCo evaluates one state at a time, so the comparisons loop over samples in
Python; they are checks, not production numerics.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Figs 9-11, conclusion 5.
.. [2] E. Todorov, T. Erez, Y. Tassa, "MuJoCo: a physics engine for model-based
   control", IROS 2012.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from . import kinematics as kin
from .dynamics import mass_matrix
from .mjcf import load_model
from .verify_common import TOLERANCES, ErrorMeasure, error_measure, full_mass_matrix
from .verify_vibration import (
    ForcedResponseComparison,
    FrequencyComparison,
    compare_forced_response,
    compare_frequencies,
    free_vibration_frequency,
    linearise,
)

__all__ = [
    "TOLERANCES",
    "ErrorMeasure",
    "KinematicsComparison",
    "MassMatrixComparison",
    "FrequencyComparison",
    "ForcedResponseComparison",
    "VerificationReport",
    "error_measure",
    "default_trajectory",
    "mujoco_kinematics",
    "compare_kinematics",
    "compare_mass_matrix",
    "linearise",
    "free_vibration_frequency",
    "compare_frequencies",
    "compare_forced_response",
    "run_verification",
    "verification_steps",
]

# -- 1. kinematics along a trajectory ------------------------------------------------------


@dataclass(frozen=True)
class KinematicsComparison:
    """Closed-form kinematics vs MuJoCo along a joint trajectory (Figs 9-11 of [1]).

    Arrays have a leading time axis of length n; ``*_ours`` and ``*_mujoco`` pairs:
    tool point ``position_m``, ``velocity_m_s``, ``acceleration_m_s2`` of shape
    (n, 3) (x, y, z), and the absolute link angles ``theta_rad`` (theta1, theta2),
    rates ``omega_rad_s`` and accelerations ``alpha_rad_s2`` of shape (n, 2).
    """

    time_s: np.ndarray
    q: np.ndarray
    ours: dict
    mujoco: dict
    errors: tuple[ErrorMeasure, ...]
    name: str = "trajectory"

    @property
    def passed(self) -> bool:
        """All rows within tolerance."""
        return all(e.passed for e in self.errors)

    def to_dict(self) -> dict:
        """JSON-ready data (keys carry units)."""
        return {"name": self.name, "time_s": self.time_s, "q_rad": self.q,
                "ours": dict(self.ours), "mujoco": dict(self.mujoco),
                "errors": [e.to_dict() for e in self.errors], "passed": self.passed}

    def plot(self, quantity: str = "velocity", ax: Any = None) -> Any:
        """Overlay of ours and MuJoCo with the error curve.

        ``quantity``: ``position`` (Fig. 9 of [1]), ``velocity`` (Fig. 10),
        ``acceleration`` (Fig. 11), or ``overview`` (all three side by side).
        """
        from .plotting.verify import plot_kinematics

        return plot_kinematics(self, quantity, ax=ax)


def default_trajectory(robot: Any, n: int = 201, duration: float = 1.0) -> tuple[np.ndarray, ...]:
    """A tip path: a straight line across the workspace with a quintic time law, through our IK.

    From (0.6 R, -0.3 R) to (0.3 R, 0.6 R) (R = a + b) in ``duration`` [s]; joint
    histories by :func:`scaralab.kinematics.inverse`, :func:`joint_velocities` and
    :func:`joint_accelerations` (elbow-down).

    Returns
    -------
    t, q, dq, ddq : ndarray
        Time [s], shape (n,); joint angles [rad], rates [rad/s], accelerations
        [rad/s^2], shape (n, 2).
    """
    t = np.linspace(0.0, duration, n)
    s = t / duration
    u = 10 * s**3 - 15 * s**4 + 6 * s**5
    du = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    ddu = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    reach = robot.reach
    p0, p1 = np.array([0.6, -0.3]) * reach, np.array([0.3, 0.6]) * reach
    x, y = p0[0] + (p1[0] - p0[0]) * u, p0[1] + (p1[1] - p0[1]) * u
    vx, vy = (p1[0] - p0[0]) * du, (p1[1] - p0[1]) * du
    ax, ay = (p1[0] - p0[0]) * ddu, (p1[1] - p0[1]) * ddu
    sol = kin.inverse(robot, x, y, "elbow-down", check_limits=False)
    dq1, dq2 = kin.joint_velocities(robot, sol.q1, sol.q2, vx, vy)
    ddq1, ddq2 = kin.joint_accelerations(robot, sol.q1, sol.q2, dq1, dq2, ax, ay)
    return t, np.stack([sol.q1, sol.q2], -1), np.stack([dq1, dq2], -1), np.stack([ddq1, ddq2], -1)


def mujoco_kinematics(robot: Any, q: Any, dq: Any, ddq: Any, z: Any = 0.0) -> dict:
    """Tool-point and link kinematics read from MuJoCo's rigid model for given joint states.

    Sets ``qpos``, ``qvel``, ``qacc`` (shoulder, elbow; quill z; wrist held), runs
    ``mj_kinematics``, ``mj_comPos``, ``mj_comVel`` and ``mj_rnePostConstraint``
    (which fills the body accelerations ``cacc`` from ``qacc``), and reads the tool
    site and link bodies with ``mj_objectVelocity`` / ``mj_objectAcceleration``
    (world orientation).  MuJoCo's object acceleration includes the gravity
    offset (it is what an accelerometer reads), so gravity is added back.

    Returns
    -------
    dict
        ``position_m``, ``velocity_m_s``, ``acceleration_m_s2`` (n, 3);
        ``theta_rad``, ``omega_rad_s``, ``alpha_rad_s2`` (n, 2).
    """
    import mujoco

    q, dq, ddq = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (q, dq, ddq))
    n = q.shape[0]
    z = np.broadcast_to(np.asarray(z, dtype=float), (n,))
    m = load_model(robot, "rigid")
    d = mujoco.MjData(m)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, nm) for nm in ("link1", "link2")]
    out = {k: np.empty((n, 3)) for k in ("position_m", "velocity_m_s", "acceleration_m_s2")}
    out.update({k: np.empty((n, 2)) for k in ("theta_rad", "omega_rad_s", "alpha_rad_s2")})
    res = np.zeros(6)
    g = np.array(m.opt.gravity)
    for i in range(n):
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        d.qpos[:2], d.qvel[:2], d.qacc[:2] = q[i], dq[i], ddq[i]
        d.qpos[2] = z[i]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        out["position_m"][i] = d.site_xpos[site]
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, site, res, 0)
        out["velocity_m_s"][i] = res[3:]
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_SITE, site, res, 0)
        out["acceleration_m_s2"][i] = res[3:] + g
        for j, b in enumerate(bodies):
            xmat = d.xmat[b].reshape(3, 3)
            out["theta_rad"][i, j] = np.arctan2(xmat[1, 0], xmat[0, 0])
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, res, 0)
            out["omega_rad_s"][i, j] = res[2]
            mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, b, res, 0)
            out["alpha_rad_s2"][i, j] = res[2]
    return out


def _closed_form_kinematics(robot: Any, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, z: np.ndarray) -> dict:
    zeros = np.zeros(q.shape[0])
    x, y = kin.forward(robot, q[:, 0], q[:, 1])
    vx, vy = kin.tip_velocity(robot, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1])
    ax, ay = kin.tip_acceleration(robot, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], ddq[:, 0], ddq[:, 1])
    th1, th2 = kin.joint_to_absolute(q[:, 0], q[:, 1])
    return {
        "position_m": np.stack([x, y, z], -1), "velocity_m_s": np.stack([vx, vy, zeros], -1),
        "acceleration_m_s2": np.stack([ax, ay, zeros], -1),
        "theta_rad": np.stack([th1, th2], -1), "omega_rad_s": np.stack([dq[:, 0], dq[:, 0] + dq[:, 1]], -1),
        "alpha_rad_s2": np.stack([ddq[:, 0], ddq[:, 0] + ddq[:, 1]], -1),
    }


def compare_kinematics(robot: Any, trajectory: tuple[np.ndarray, ...] | None = None, *, n: int = 201,
                       name: str = "straight line, quintic time law") -> KinematicsComparison:
    """Tool-point and link kinematics from our closed form vs MuJoCo along ``trajectory``.

    Parameters
    ----------
    trajectory : (t, q, dq, ddq), optional
        Time [s] (n,) and joint histories (n, 2) [rad, rad/s, rad/s^2];
        :func:`default_trajectory` if omitted.
    """
    t, q, dq, ddq = trajectory if trajectory is not None else default_trajectory(robot, n)
    q, dq, ddq = (np.asarray(v, dtype=float)[:, :2] for v in (q, dq, ddq))
    z = np.zeros(q.shape[0])
    ours = _closed_form_kinematics(robot, q, dq, ddq, z)
    theirs = mujoco_kinematics(robot, q, dq, ddq, z)
    dtheta = kin.wrap_angle(theirs["theta_rad"] - ours["theta_rad"])
    errors = (
        error_measure("tool-point position", "m", ours["position_m"], theirs["position_m"], "kinematics"),
        error_measure("tool-point velocity", "m/s", ours["velocity_m_s"], theirs["velocity_m_s"], "kinematics"),
        error_measure("tool-point acceleration", "m/s^2", ours["acceleration_m_s2"], theirs["acceleration_m_s2"],
                      "kinematics"),
        error_measure("link angles theta1, theta2", "rad", ours["theta_rad"], ours["theta_rad"] + dtheta, "kinematics"),
        error_measure("link rates omega1, omega2", "rad/s", ours["omega_rad_s"], theirs["omega_rad_s"], "kinematics"),
        error_measure("link accelerations alpha1, alpha2", "rad/s^2", ours["alpha_rad_s2"], theirs["alpha_rad_s2"],
                      "kinematics"),
    )
    return KinematicsComparison(np.asarray(t, dtype=float), q, ours, theirs, errors, name)


# -- 2. mass matrix ------------------------------------------------------------------------


@dataclass(frozen=True)
class MassMatrixComparison:
    """M(q) of :mod:`scaralab.dynamics` vs ``mujoco.mj_fullM`` at random poses.

    Attributes
    ----------
    q : ndarray, shape (n, 2)
        Poses [rad].
    ours, rigid, flexible : ndarray, shape (n, 2, 2)
        Our M [kg m^2]; the arm block of MuJoCo's rigid model (wrist and quill
        held); MuJoCo's flexible-joint model (tip bodies welded).
    """

    q: np.ndarray
    ours: np.ndarray
    rigid: np.ndarray
    flexible: np.ndarray
    errors: tuple[ErrorMeasure, ...]

    @property
    def passed(self) -> bool:
        """All rows within tolerance."""
        return all(e.passed for e in self.errors)

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {"q_rad": self.q, "mass_matrix_ours_kg_m2": self.ours, "mass_matrix_mujoco_rigid_kg_m2": self.rigid,
                "mass_matrix_mujoco_flexible_kg_m2": self.flexible,
                "errors": [e.to_dict() for e in self.errors], "passed": self.passed}

    def plot(self, ax: Any = None) -> Any:
        """Elementwise error against q2."""
        from .plotting.verify import plot_mass_matrix

        return plot_mass_matrix(self, ax=ax)


def compare_mass_matrix(robot: Any, n: int = 200, seed: int = 0) -> MassMatrixComparison:
    """Our M(q2) vs MuJoCo at ``n`` random poses (q1 uniform on a turn, q2 within its limits)."""
    import mujoco

    rng = np.random.default_rng(seed)
    lo, hi = robot.limits.q2
    q = np.stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(lo, hi, n)], -1)
    ours = mass_matrix(robot, q[:, 1])
    blocks = []
    for model in ("rigid", "flexible-joint"):
        m = load_model(robot, model)
        d = mujoco.MjData(m)
        out = np.empty((n, 2, 2))
        for i in range(n):
            d.qpos[:] = 0.0
            d.qpos[:2] = q[i]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_makeM(m, d)
            out[i] = full_mass_matrix(m, d)[:2, :2]
        blocks.append(out)
    errors = (
        error_measure("mass matrix (rigid model, arm block)", "kg m^2", ours, blocks[0], "mass_matrix"),
        error_measure("mass matrix (flexible-joint model)", "kg m^2", ours, blocks[1], "mass_matrix"),
    )
    return MassMatrixComparison(q, ours, blocks[0], blocks[1], errors)


# -- everything ----------------------------------------------------------------------------


@dataclass(frozen=True)
class VerificationReport:
    """All comparisons of :func:`run_verification`."""

    kinematics: KinematicsComparison
    mass_matrix: MassMatrixComparison
    frequencies: tuple[FrequencyComparison, ...]
    forced: ForcedResponseComparison
    quick: bool = False
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def rows(self) -> list[ErrorMeasure]:
        """Every error measure, in table order."""
        out = list(self.kinematics.errors) + list(self.mass_matrix.errors)
        for f in self.frequencies:
            out += list(f.errors)
        return out + list(self.forced.errors)

    @property
    def passed(self) -> bool:
        """All rows within tolerance."""
        return all(r.passed for r in self.rows)

    def to_dict(self) -> dict:
        """JSON-ready summary: the table rows and each comparison's data."""
        return {"passed": self.passed, "quick": self.quick, "rows": [r.to_dict() for r in self.rows],
                "kinematics": self.kinematics.to_dict(), "mass_matrix": self.mass_matrix.to_dict(),
                "frequencies": [f.to_dict() for f in self.frequencies], "forced_response": self.forced.to_dict()}


def verification_steps(robot: Any, quick: bool = False) -> list[tuple[str, Callable[[], Any]]]:
    """The comparisons as (description, thunk) pairs, for progress bars; see :func:`run_verification`."""
    periods = 12.0 if quick else 20.0
    return [
        ("kinematics along a trajectory", lambda: compare_kinematics(robot, n=101 if quick else 201)),
        ("mass matrix at random poses", lambda: compare_mass_matrix(robot, n=50 if quick else 200)),
        ("flexible-joint frequencies", lambda: compare_frequencies(robot, "flexible-joint", periods=periods)),
        ("paper-model frequencies", lambda: compare_frequencies(robot, "paper", periods=periods)),
        ("pendulum frequencies", lambda: compare_frequencies(robot, "pendulum", periods=periods)),
        ("forced response", lambda: compare_forced_response(robot, quick=quick)),
    ]


def run_verification(robot: Any, quick: bool = False, on_step: Callable[[str], None] | None = None) -> VerificationReport:
    """Run every comparison; ``on_step(description)`` is called after each (progress bars).
    """
    results = []
    for description, thunk in verification_steps(robot, quick):
        results.append(thunk())
        if on_step is not None:
            on_step(description)
    kinem, mass, flex, paper, pend, forced = results
    return VerificationReport(kinem, mass, (flex, paper, pend), forced, quick)
