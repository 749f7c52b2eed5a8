"""Our derived equations against an independent multibody engine (MuJoCo).

The paper validates its kinematic equations against a Simscape Multibody model
(Figs 9-11 and conclusion 5 of [1]).  This module automates that check with
MuJoCo [2] on the models exported by :mod:`scaralab.verify.mjcf`:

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
  exact (non-iterative) float64 evaluations of the same mechanics, ours in closed
  form, MuJoCo's by its recursive multibody algorithms, so only round-off (~1e-15)
  separates them; 1e-9 leaves room for ill-conditioned poses and for the token
  regularisation of :mod:`scaralab.verify.mjcf` (<= 1e-11).
* linearised frequencies, stiffness and damping matrices: 1e-5 relative - the
  central difference with step h = 1e-6 has truncation error O(h^2) ~ 1e-12 and
  cancellation error O(eps / h) ~ 1e-10.
* simulated frequencies and forced amplitudes: 1e-2 relative - the RK4 phase
  error with 100-200 steps per period is 1e-7-1e-8, so the budget is the FFT peak
  interpolation (zero-padding x16, parabolic log-magnitude fit: a bias of ~1e-5
  for 10-20 periods, the same for every model), the residual transient after
  6-8 decay times and the geometric nonlinearity of the finite amplitude.

MuJoCo evaluates one state at a time, so the comparisons loop over samples in
Python; they are checks, not production numerics.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Figs 9-11, conclusion 5.
.. [2] E. Todorov, T. Erez, Y. Tassa, "MuJoCo: a physics engine for model-based
   control", IROS 2012.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from scaralab.kinematics import closed_form as kin
from scaralab.models.rigid_arm import mass_matrix
from scaralab.verify.mjcf import load_model
from scaralab.verify.common import Checked, TOLERANCES, ErrorMeasure, error_measure, full_mass_matrix
from scaralab.outputs.serialize import frozen_arrays
from scaralab.verify.vibration import (
    ForcedResponseComparison,
    FrequencyComparison,
    compare_forced_response,
    compare_frequencies,
    free_vibration_frequency,
    linearise,
)
import contextlib
from scaralab.errors import JointLimitError, UnreachableError
from scaralab.kinematics.trajectory import line, STANDARD_CYCLE, standard_cycle, to_joint
from scaralab.outputs.plottable import Plottable

__all__ = [
    "TOLERANCES",
    "ErrorMeasure",
    "KinematicsComparison",
    "MassMatrixComparison",
    "FrequencyComparison",
    "ForcedResponseComparison",
    "VerificationReport",
    "error_measure",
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
@frozen_arrays
class KinematicsComparison(Checked, Plottable):
    """Closed-form kinematics vs MuJoCo along a joint trajectory (Figs 9-11 of [1]).

    Attributes
    ----------
    time_s : ndarray [s], shape (n,)
        Sample times (singular samples dropped).
    q : ndarray [rad], shape (n, 2)
        Joint angles (q1, q2) of the samples.
    ours, mujoco : dict of str to ndarray
        The same keys on both sides: tool point ``position_m``, ``velocity_m_s``,
        ``acceleration_m_s2`` of shape (n, 3) (x, y, z), and the absolute link
        angles ``theta_rad`` (theta1, theta2), rates ``omega_rad_s`` and
        accelerations ``alpha_rad_s2`` of shape (n, 2).
    errors : tuple of ErrorMeasure
        One row per compared quantity (max abs and rel error, tolerance).
    name : str
        Label of the trajectory.

    See Also
    --------
    scaralab.plotting.verify.plot_kinematics
        ``plot(ax=None, quantity="velocity")``: ours and MuJoCo overlaid, with the error.
    """

    time_s: np.ndarray
    q: np.ndarray
    ours: dict
    mujoco: dict
    errors: tuple[ErrorMeasure, ...]
    name: str = "trajectory"

    def to_dict(self) -> dict:
        """JSON-ready data (keys carry units)."""
        return {
            "name": self.name,
            "time_s": self.time_s,
            "q_rad": self.q,
            "ours": dict(self.ours),
            "mujoco": dict(self.mujoco),
            **self.verdict(),
        }


def _default_trajectory(robot: Any, dt: float = 1e-3) -> Any:
    """The joint history the kinematics comparison runs along.

    The catalogue standard cycle (25 mm up, 300 mm across, 25 mm down and back,
    1 s, s-curve) through our inverse kinematics (:func:`scaralab.kinematics.trajectory.standard_cycle`,
    :func:`scaralab.kinematics.trajectory.to_joint`, elbow-down), sampled every ``dt`` [s].  An arm
    too small for it, or with less than 25 mm of quill stroke, runs a straight
    quintic move across the middle of its workspace instead.

    Parameters
    ----------
    robot : Scara
        The robot.
    dt : float [s]
        Sampling step.

    Returns
    -------
    JointTrajectory
        Elbow-down joint history with its tip history.
    """
    if robot.quill.stroke >= STANDARD_CYCLE["height_m"]:
        # an arm the cycle does not fit falls through to the straight move below
        with contextlib.suppress(UnreachableError, JointLimitError):
            return to_joint(robot, standard_cycle(robot, dt=dt))
    r = 0.5 * (robot.reach + robot.inner_radius)
    half = 0.25 * (robot.reach - robot.inner_radius)
    return to_joint(robot, line((r, -half, 0.0), (r, half, 0.0), 1.0, dt))


def _mujoco_kinematics(robot: Any, q: Any, dq: Any, ddq: Any, z: Any = 0.0, dz: Any = 0.0, ddz: Any = 0.0) -> dict:
    """Tool-point and link kinematics read from MuJoCo's rigid model for given joint states.

    Sets ``qpos``, ``qvel``, ``qacc`` (shoulder, elbow, quill; wrist held), runs
    ``mj_kinematics``, ``mj_comPos``, ``mj_comVel`` and ``mj_rnePostConstraint``
    (which fills the body accelerations ``cacc`` from ``qacc``), and reads the tool
    site and link bodies with ``mj_objectVelocity`` / ``mj_objectAcceleration``
    (world orientation).  MuJoCo's object acceleration includes the gravity
    offset (it is what an accelerometer reads), so gravity is added back.

    Parameters
    ----------
    robot : Scara
        The robot (its ``rigid`` MJCF model is compiled).
    q, dq, ddq : array_like, shape (n, 2)
        Arm joint angles [rad], rates [rad/s], accelerations [rad/s^2].
    z, dz, ddz : array_like, shape (n,) or scalar
        Quill position [m], velocity [m/s], acceleration [m/s^2].

    Returns
    -------
    dict
        ``position_m``, ``velocity_m_s``, ``acceleration_m_s2`` (n, 3);
        ``theta_rad``, ``omega_rad_s``, ``alpha_rad_s2`` (n, 2).
    """
    import mujoco  # local: heavy (mujoco)

    q, dq, ddq = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (q, dq, ddq))
    n = q.shape[0]
    quill = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (z, dz, ddz)], -1)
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
        d.qpos[2], d.qvel[2], d.qacc[2] = quill[i]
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


def _closed_form_kinematics(robot: Any, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, quill: np.ndarray) -> dict:
    """Eqs (1)-(12) of [1] in their corrected closed form (:mod:`scaralab.kinematics.closed_form`); the quill passes z through."""
    x, y = kin.forward(robot, q[:, 0], q[:, 1])
    vx, vy = kin.tip_velocity(robot, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1])
    ax, ay = kin.tip_acceleration(robot, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], ddq[:, 0], ddq[:, 1])
    th1, th2 = kin.joint_to_absolute(q[:, 0], q[:, 1])
    return {
        "position_m": np.stack([x, y, quill[:, 0]], -1),
        "velocity_m_s": np.stack([vx, vy, quill[:, 1]], -1),
        "acceleration_m_s2": np.stack([ax, ay, quill[:, 2]], -1),
        "theta_rad": np.stack([th1, th2], -1),
        "omega_rad_s": np.stack([dq[:, 0], dq[:, 0] + dq[:, 1]], -1),
        "alpha_rad_s2": np.stack([ddq[:, 0], ddq[:, 0] + ddq[:, 1]], -1),
    }


def compare_kinematics(robot: Any, trajectory: Any = None, *, dt: float = 1e-3) -> KinematicsComparison:
    """Tool-point and link kinematics from our closed form vs MuJoCo along ``trajectory``.

    Ours are eqs (1)-(12) of [1] in their corrected closed form
    (:mod:`scaralab.kinematics.closed_form`); the quill passes z through.

    Parameters
    ----------
    robot : Scara
        The robot.
    trajectory : scaralab.kinematics.trajectory.JointTrajectory, optional
        Joint history (with its tip history for the quill z); :func:`_default_trajectory`
        if omitted.  Singular samples (NaN rates) are dropped.
    dt : float [s]
        Sampling step of the default trajectory (ignored when one is given).

    Returns
    -------
    KinematicsComparison
        Six rows (tool-point position, velocity, acceleration; link angles,
        rates, accelerations), tolerance 1e-9 relative.
    """
    traj = trajectory if trajectory is not None else _default_trajectory(robot, dt)
    keep = ~np.asarray(traj.singular, dtype=bool)
    q = np.stack([traj.q1, traj.q2], -1)[keep]
    dq = np.stack([traj.dq1, traj.dq2], -1)[keep]
    ddq = np.stack([traj.ddq1, traj.ddq2], -1)[keep]
    quill = np.stack([traj.tip.z, traj.tip.vz, traj.tip.az], -1)[keep]
    ours = _closed_form_kinematics(robot, q, dq, ddq, quill)
    theirs = _mujoco_kinematics(robot, q, dq, ddq, quill[:, 0], quill[:, 1], quill[:, 2])
    dtheta = kin.wrap_angle(theirs["theta_rad"] - ours["theta_rad"])
    errors = (
        error_measure("tool-point position", "m", ours["position_m"], theirs["position_m"], "kinematics"),
        error_measure("tool-point velocity", "m/s", ours["velocity_m_s"], theirs["velocity_m_s"], "kinematics"),
        error_measure(
            "tool-point acceleration", "m/s^2", ours["acceleration_m_s2"], theirs["acceleration_m_s2"], "kinematics"
        ),
        error_measure("link angles theta1, theta2", "rad", ours["theta_rad"], ours["theta_rad"] + dtheta, "kinematics"),
        error_measure("link rates omega1, omega2", "rad/s", ours["omega_rad_s"], theirs["omega_rad_s"], "kinematics"),
        error_measure(
            "link accelerations alpha1, alpha2", "rad/s^2", ours["alpha_rad_s2"], theirs["alpha_rad_s2"], "kinematics"
        ),
    )
    return KinematicsComparison(np.asarray(traj.t, dtype=float)[keep], q, ours, theirs, errors, traj.tip.label)


# -- 2. mass matrix ------------------------------------------------------------------------


@dataclass(frozen=True)
@frozen_arrays
class MassMatrixComparison(Checked, Plottable):
    """M(q) of :mod:`scaralab.models.rigid_arm` vs ``mujoco.mj_fullM`` at random poses.

    Attributes
    ----------
    q : ndarray, shape (n, 2)
        Poses [rad].
    ours, rigid, flexible : ndarray, shape (n, 2, 2)
        Our M [kg m^2]; the arm block of MuJoCo's rigid model (wrist and quill
        held); MuJoCo's flexible-joint model (tip bodies welded).
    errors : tuple of ErrorMeasure
        One row per compared quantity (max abs and rel error, tolerance).
    """

    q: np.ndarray
    ours: np.ndarray
    rigid: np.ndarray
    flexible: np.ndarray
    errors: tuple[ErrorMeasure, ...]

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {
            "q_rad": self.q,
            "mass_matrix_ours_kg_m2": self.ours,
            "mass_matrix_mujoco_rigid_kg_m2": self.rigid,
            "mass_matrix_mujoco_flexible_kg_m2": self.flexible,
            **self.verdict(),
        }


def compare_mass_matrix(robot: Any, n: int = 200, seed: int = 0) -> MassMatrixComparison:
    """Our M(q2) vs MuJoCo at ``n`` random poses (q1 uniform on a turn, q2 within its limits).

    Parameters
    ----------
    robot : Scara
        The robot; both its ``rigid`` and ``flexible-joint`` MJCF models are compared.
    n : int
        Number of poses.
    seed : int
        Seed of the random poses (``numpy.random.default_rng``).

    Returns
    -------
    MassMatrixComparison
        Two rows, tolerance 1e-9 relative.
    """
    import mujoco  # local: heavy (mujoco)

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
    """All comparisons of :func:`run_verification`.

    Attributes
    ----------
    kinematics : KinematicsComparison
        Along the default trajectory.
    mass_matrix : MassMatrixComparison
        At random poses.
    frequencies : tuple of FrequencyComparison
        One per model (flexible-joint, flexible-joint-4dof first; the paper and
        pendulum models only when gravity > 0).
    forced : tuple of ForcedResponseComparison
        One per model (flexible-joint; the paper model when gravity > 0).
    quick : bool
        Whether the shorter, coarser run was made (same tolerances).
    """

    kinematics: KinematicsComparison
    mass_matrix: MassMatrixComparison
    frequencies: tuple[FrequencyComparison, ...]
    forced: tuple[ForcedResponseComparison, ...]
    quick: bool = False

    @property
    def rows(self) -> list[ErrorMeasure]:
        """Every error measure, in table order."""
        out = list(self.kinematics.errors) + list(self.mass_matrix.errors)
        for f in self.frequencies + self.forced:
            out += list(f.errors)
        return out

    @property
    def passed(self) -> bool:
        """All rows within tolerance."""
        return all(r.passed for r in self.rows)

    def to_csv(self) -> str:
        """Every comparison (:meth:`rows`) as CSV text: quantity, unit, max abs / rel error, tolerance, passed.

        Returns
        -------
        str
            Errors as ``repr`` (every digit), one line per quantity.
        """
        fh = io.StringIO(newline="")
        writer = csv.writer(fh)
        writer.writerow(["quantity", "unit", "max_abs_error", "max_rel_error", "tolerance", "passed"])
        for r in self.rows:
            writer.writerow([r.quantity, r.unit, repr(r.max_abs_error), repr(r.max_rel_error), r.tolerance, r.passed])
        return fh.getvalue()

    def to_dict(self) -> dict:
        """JSON-ready summary: the table rows and each comparison's data."""
        return {
            "passed": self.passed,
            "quick": self.quick,
            "rows": [r.to_dict() for r in self.rows],
            "kinematics": self.kinematics.to_dict(),
            "mass_matrix": self.mass_matrix.to_dict(),
            "frequencies": [f.to_dict() for f in self.frequencies],
            "forced_response": [f.to_dict() for f in self.forced],
        }


def verification_steps(robot: Any, quick: bool = False) -> list[tuple[str, Callable[[], Any]]]:
    """The comparisons as (description, thunk) pairs, for progress bars; see :func:`run_verification`.

    Parameters
    ----------
    robot : Scara
        The robot.
    quick : bool
        Shorter, coarser simulations (10 periods at 100 RK4 steps instead of 20
        at 200) and fewer poses; the tolerances are unchanged.

    Returns
    -------
    list of (str, callable)
        Each callable runs one comparison and returns its result; the
        gravity-stiffened models are included only when gravity > 0.
    """
    # quick: shorter, coarser simulations (RK4 at 100 steps per period still has ~1e-7 phase error)
    # and fewer poses; the tolerances are unchanged
    sim = {"periods": 10.0, "steps_per_period": 100} if quick else {"periods": 20.0, "steps_per_period": 200}
    flex_poses = np.radians([[0.0, 30.0], [20.0, 90.0], [-40.0, 150.0]])
    steps = [
        ("kinematics along a trajectory", lambda: compare_kinematics(robot, dt=1e-2 if quick else 2e-3)),
        ("mass matrix at random poses", lambda: compare_mass_matrix(robot, n=50 if quick else 200)),
        (
            "flexible-joint frequencies",
            lambda: compare_frequencies(robot, "flexible-joint", flex_poses[:2] if quick else flex_poses, **sim),
        ),
        (
            "flexible-joint-4dof frequencies",
            lambda: compare_frequencies(robot, "flexible-joint-4dof", flex_poses[1:2] if quick else flex_poses, **sim),
        ),
        ("flexible-joint forced response", lambda: compare_forced_response(robot, "flexible-joint", quick=quick)),
    ]
    if robot.gravity > 0:  # the pendulums have no stiffness without gravity
        steps += [
            ("paper-model frequencies", lambda: compare_frequencies(robot, "paper", **sim)),
            ("pendulum frequencies", lambda: compare_frequencies(robot, "pendulum", **sim)),
            ("paper-model forced response", lambda: compare_forced_response(robot, "paper", quick=quick)),
        ]
    return steps


def run_verification(
    robot: Any, quick: bool = False, on_step: Callable[[str], None] | None = None
) -> VerificationReport:
    """Run every comparison of :func:`verification_steps` against MuJoCo.

    Parameters
    ----------
    robot : Scara
        The robot.
    quick : bool
        The shorter, coarser run (same tolerances).
    on_step : callable, optional
        Called as ``on_step(description)`` after each comparison (progress bars).

    Returns
    -------
    VerificationReport
        Every comparison; ``passed`` when every row is within its tolerance.
    """
    results = []
    for description, thunk in verification_steps(robot, quick):
        results.append(thunk())
        if on_step is not None:
            on_step(description)

    def of(kind: type) -> tuple:
        return tuple(r for r in results if isinstance(r, kind))

    return VerificationReport(
        of(KinematicsComparison)[0],
        of(MassMatrixComparison)[0],
        of(FrequencyComparison),
        of(ForcedResponseComparison),
        quick,
    )
