"""The motion the drive-sizing rule sizes for: targets, jerk-limited joint moves and their rigid-arm torques.

Steps 1-3 of the rule of :mod:`scaralab.models.drive_selection`:

1. **Target.** Each joint's maximum speed and acceleration (:class:`SizingTarget`).  Default
   (:func:`default_target`): joint speeds :data:`TARGET_JOINT_SPEED_DEG_S` (450 and 720 deg/s; an
   estimate: the maximum joint speeds published for a 450-550 mm SCARA, used for every size), joint
   accelerations from one tool acceleration :data:`TARGET_TOOL_ACCELERATION_M_S2` (5 g; an estimate, the
   figure of the preset motor rule in docs/robots.md) on the stretched arm: joint 1 ``A / (a + b)``,
   joint 2 ``A / b``; jerk ramps of :data:`TARGET_JERK_TIME_S`.
2. **Sizing motion** (:func:`sizing_motion`). (a) The standard cycle
   (:data:`scaralab.kinematics.trajectory.STANDARD_CYCLE`): the 300 mm move centred at (0.7 (a + b), 0)
   along +y, elbow-down, there and back, as a synchronised joint-space move (:func:`ptp_profile`); the
   vertical moves are left out and the two legs follow each other after ``dwell_s`` (default 0): the RMS
   is that of the horizontal motion repeated without pause.  (b) Worst cases for the peaks: joint 1 alone
   over :data:`WORST_CASE_MOVE_DEG` on the stretched arm (q2 = 0: the largest M11 and M21, no velocity
   term), and joint 2 alone over the same angle centred on the stretched arm.
3. **Torques** (:func:`joint_torques`). Rigid-arm inverse dynamics
   (:func:`scaralab.models.rigid_arm.mass_matrix`, :func:`~scaralab.models.rigid_arm.coriolis_vector`):
   joint 2 carries ``M21 q1'' + a s2 sin(q2) q1'^2`` while joint 1 accelerates.

Pure numpy, closed form: no ODE and no motion planner (the models layer sits below the control layer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.kinematics import closed_form as kin
from scaralab.kinematics.trajectory import STANDARD_CYCLE
from scaralab.models.rigid_arm import LumpedArm, coriolis_vector, lumped_arm, mass_matrix

__all__ = [
    "TARGET_JOINT_SPEED_DEG_S",
    "TARGET_TOOL_ACCELERATION_M_S2",
    "TARGET_JERK_TIME_S",
    "TARGET_SPEED_RANGE_RAD_S",
    "TARGET_ACCELERATION_RANGE_RAD_S2",
    "WORST_CASE_MOVE_DEG",
    "SIZING_DT_S",
    "SizingTarget",
    "SizingMotion",
    "default_target",
    "ptp_profile",
    "joint_torques",
    "sizing_motion",
]

#: maximum joint speeds of the default target [deg/s] (estimate: the figures published for a 450-550 mm SCARA)
TARGET_JOINT_SPEED_DEG_S = (450.0, 720.0)
#: tool acceleration of the default target on the stretched arm [m/s^2] (estimate: 5 g)
TARGET_TOOL_ACCELERATION_M_S2 = 5.0 * 9.80665
#: ramp time of the jerk limit (moving-average width) of the sizing profiles [s]
TARGET_JERK_TIME_S = 0.02
#: the single-joint worst-case moves [deg]
WORST_CASE_MOVE_DEG = 90.0
#: time step of the sizing motion's grid [s] (the profile's breakpoints are added to it)
SIZING_DT_S = 5.0e-4


#: the joint speeds a sizing target may ask for [rad/s] (6 to 11,500 deg/s): slower, the sampled worst-case moves
#: last minutes at :data:`SIZING_DT_S`; faster, no catalogue drive comes near (the fastest motor, 6000 r/min,
#: through the lowest ratio, 5:1, turns a joint at 126 rad/s)
TARGET_SPEED_RANGE_RAD_S = (0.1, 200.0)
#: the joint accelerations a sizing target may ask for [rad/s^2] (the default target's are 20-400)
TARGET_ACCELERATION_RANGE_RAD_S2 = (0.1, 1.0e5)


def _pair(name: str, value: Any, unit: str, bounds: tuple[float, float]) -> tuple[float, float]:
    try:
        vals = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be two numbers [{unit}] (got {value!r})") from None
    if len(vals) != 2:
        raise ConfigError(f"{name}: must be two numbers [{unit}] (got {len(vals)})")
    lo, hi = bounds
    for i, v in enumerate(vals):
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ConfigError(f"{name}[{i}]: must be in [{lo:g}, {hi:g}] {unit} (got {v!r})")
    return vals[0], vals[1]


@dataclass(frozen=True)
class SizingTarget:
    """The motion each joint must be able to make: the sizing rule's input.

    Parameters
    ----------
    speed : (float, float)
        Maximum joint speed [rad/s] of joints 1 and 2, in :data:`TARGET_SPEED_RANGE_RAD_S`.
    acceleration : (float, float)
        Joint acceleration [rad/s^2], in :data:`TARGET_ACCELERATION_RANGE_RAD_S2`.
    jerk_time_s : float
        Ramp time of the acceleration [s], >= 0 (0: trapezoidal velocity, jerk unbounded).
    dwell_s : float
        Pause at zero torque after each leg of the standard cycle [s], >= 0 (counts in the RMS).
    """

    speed: tuple[float, float]
    acceleration: tuple[float, float]
    jerk_time_s: float = TARGET_JERK_TIME_S
    dwell_s: float = 0.0

    def __post_init__(self) -> None:
        speed = _pair("target.speed", self.speed, "rad/s", TARGET_SPEED_RANGE_RAD_S)
        acceleration = _pair("target.acceleration", self.acceleration, "rad/s^2", TARGET_ACCELERATION_RANGE_RAD_S2)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "acceleration", acceleration)
        for name in ("jerk_time_s", "dwell_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"target.{name}: must be finite and >= 0 s (got {v!r})")
            object.__setattr__(self, name, float(v))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``speed_rad_s``, ``acceleration_rad_s2``, ``jerk_time_s``, ``dwell_s``."""
        return {
            "speed_rad_s": list(self.speed),
            "acceleration_rad_s2": list(self.acceleration),
            "jerk_time_s": self.jerk_time_s,
            "dwell_s": self.dwell_s,
        }


def default_target(robot: Any) -> SizingTarget:
    """The default sizing target of an arm (rule step 1).

    Parameters
    ----------
    robot : Scara
        The arm (link lengths a, b [m]).

    Returns
    -------
    SizingTarget
        Speeds :data:`TARGET_JOINT_SPEED_DEG_S` in rad/s; accelerations
        :data:`TARGET_TOOL_ACCELERATION_M_S2` over (a + b) and over b [rad/s^2].

    Examples
    --------
    >>> from scaralab.robot import load_preset
    >>> t = default_target(load_preset("scara-600"))
    >>> [round(v, 2) for v in t.speed], [round(v, 1) for v in t.acceleration]
    ([7.85, 12.57], [81.7, 178.3])
    """
    a, b = kin.link_lengths(robot)
    acc = TARGET_TOOL_ACCELERATION_M_S2
    return SizingTarget(
        speed=tuple(math.radians(v) for v in TARGET_JOINT_SPEED_DEG_S),  # type: ignore[arg-type]
        acceleration=(acc / (a + b), acc / b),
    )


# -- the profile -------------------------------------------------------------------------------------------


def _ramp_integrals(t: np.ndarray, knots: np.ndarray, jumps: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th integral of the step sum ``sum_k jumps_k H(t - knots_k)``: ``sum_k jumps_k (t-t_k)_+^n / n!``.

    t: (m,), knots and jumps: (..., k) -> (..., m).
    """
    d = t[None, None, :] - knots.reshape(-1, knots.shape[-1])[:, :, None]
    powers = (d >= 0.0).astype(float) if order == 0 else np.maximum(d, 0.0) ** order / math.factorial(order)
    terms = jumps.reshape(-1, jumps.shape[-1])[:, :, None] * powers
    return terms.sum(axis=1).reshape(jumps.shape[:-1] + (t.size,))


def ptp_profile(
    distance: Any, speed: Any, acceleration: Any, jerk_time: float, t: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Synchronised rest-to-rest moves of several joints: trapezoidal velocity smoothed to a jerk limit.

    Each joint runs a trapezoidal velocity profile at its acceleration; the common duration is the
    slowest joint's, the others cruise at the lower speed that meets it (same acceleration).  The
    trapezoids are then averaged over a moving window of ``jerk_time``: acceleration piecewise linear,
    jerk <= acceleration / ``jerk_time``, same peak acceleration when the ramps last at least
    ``jerk_time``, duration longer by ``jerk_time``.  Everything in closed form (truncated powers).

    Parameters
    ----------
    distance : array_like [rad], shape (j,)
        Signed displacement of each joint.
    speed, acceleration : array_like, shape (j,)
        Speed [rad/s] and acceleration [rad/s^2] limits, > 0.
    jerk_time : float
        Moving-average width [s], >= 0.
    t : array_like [s], shape (m,), optional
        Times; default a grid of step :data:`SIZING_DT_S` over the move with the profile's breakpoints.

    Returns
    -------
    t : ndarray [s], shape (m,)
    q, dq, ddq : ndarray, shape (j, m)
        Displacement from the start [rad], speed [rad/s], acceleration [rad/s^2].
    duration : float
        Length of the move [s].

    Examples
    --------
    >>> t, q, dq, ddq, T = ptp_profile([1.0], [2.0], [10.0], 0.0)
    >>> round(T, 4), round(float(q[0, -1]), 12), round(float(dq.max()), 12)
    (0.7, 1.0, 2.0)
    """
    d = np.asarray(distance, dtype=float).reshape(-1)
    v = np.asarray(speed, dtype=float).reshape(-1)
    a = np.asarray(acceleration, dtype=float).reshape(-1)
    mag = np.abs(d)
    full = mag >= v * v / a
    t_min = np.where(full, mag / v + v / a, 2.0 * np.sqrt(mag / a))
    duration = float(t_min.max()) if t_min.size else 0.0
    if duration > 0.0:
        disc = np.maximum(a * a * duration * duration - 4.0 * a * mag, 0.0)
        vc = np.minimum(0.5 * (a * duration - np.sqrt(disc)), v)  # the cruise speed that takes ``duration``
    else:
        vc = np.zeros_like(v)
    ta = np.where(a > 0, vc / a, 0.0)
    sign = np.sign(d)
    knots = np.stack([np.zeros_like(ta), ta, duration - ta, np.full_like(ta, duration)], axis=-1)
    jumps = (sign * a)[:, None] * np.array([1.0, -1.0, -1.0, 1.0])
    tj = float(jerk_time)
    total = duration + tj
    if t is None:
        grid = np.linspace(0.0, total, max(int(math.ceil(total / SIZING_DT_S)), 1) + 1)
        t = np.union1d(grid, np.concatenate([knots.ravel(), knots.ravel() + tj]))
        t = t[(t >= 0.0) & (t <= total)]
    t = np.asarray(t, dtype=float).reshape(-1)
    if tj > 0.0:
        ddq = (_ramp_integrals(t, knots, jumps, 1) - _ramp_integrals(t - tj, knots, jumps, 1)) / tj
        dq = (_ramp_integrals(t, knots, jumps, 2) - _ramp_integrals(t - tj, knots, jumps, 2)) / tj
        q = (_ramp_integrals(t, knots, jumps, 3) - _ramp_integrals(t - tj, knots, jumps, 3)) / tj
    else:
        ddq = _ramp_integrals(t, knots, jumps, 0)
        ddq = np.where(t[None, :] >= duration, 0.0, ddq)  # (t - t_k)_+^0 counts the last knot at t = T
        dq = _ramp_integrals(t, knots, jumps, 1)
        q = _ramp_integrals(t, knots, jumps, 2)
    after = t[None, :] >= total
    q = np.where(after, d[:, None], q)
    dq = np.where(after, 0.0, dq)
    ddq = np.where(after, 0.0, ddq)
    return t, q, dq, ddq, total


# -- the sizing motion and its torques ---------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SizingMotion:
    """The sizing motion sampled, with its link torques (rule steps 2 and 3).

    Attributes
    ----------
    names : tuple of str
        One label per scenario (``"standard cycle, there"``, ..., ``"joint 1 alone, stretched arm"``).
    in_cycle : tuple of bool
        Whether the scenario belongs to the repeated cycle (counts in the RMS and average).
    t : tuple of ndarray [s], each shape (m,)
        Sample times of each scenario, from 0.
    q, dq, ddq : tuple of ndarray, each shape (m, 2)
        Joint angles [rad], speeds [rad/s], accelerations [rad/s^2].
    tau : tuple of ndarray [N m], each shape (m, 2)
        Link-side joint torques of the rigid arm, ``M(q) q'' + C(q, q') q'``.
    coupling : tuple of ndarray [N m], each shape (m,)
        The part of joint 2's torque due to joint 1's motion: ``M21 q1'' + a s2 sin(q2) q1'^2``.
    cycle_time_s : float
        Length of the repeated cycle [s] (the legs plus their dwells).
    q_start, q_end : ndarray [rad], shape (2,)
        Joint angles at the two ends of the standard cycle's horizontal move.
    """

    names: tuple[str, ...]
    in_cycle: tuple[bool, ...]
    t: tuple[np.ndarray, ...]
    q: tuple[np.ndarray, ...]
    dq: tuple[np.ndarray, ...]
    ddq: tuple[np.ndarray, ...]
    tau: tuple[np.ndarray, ...]
    coupling: tuple[np.ndarray, ...]
    cycle_time_s: float
    q_start: np.ndarray
    q_end: np.ndarray


def _standard_cycle_ends(robot: Any) -> tuple[np.ndarray, np.ndarray]:
    a, b = kin.link_lengths(robot)
    cx, half = 0.7 * (a + b), 0.5 * STANDARD_CYCLE["across_m"]
    ends = []
    for y in (-half, half):
        sol = kin.inverse(robot, cx, y, "elbow-down")
        ends.append(np.array([float(sol.q1), float(sol.q2)]))
    return ends[0], ends[1]


def joint_torques(robot: Any, q: Any, dq: Any, ddq: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-arm joint torques and joint 2's coupling torque (rule step 3, link side, rotor excluded).

    Parameters
    ----------
    robot : Scara or LumpedArm
        The arm.
    q, dq, ddq : array_like, shape (..., 2)
        Joint angles [rad], speeds [rad/s], accelerations [rad/s^2].

    Returns
    -------
    tau : ndarray [N m], shape (..., 2)
        ``M(q2) q'' + C(q, q') q'``.
    coupling : ndarray [N m], shape (...)
        The part of ``tau[..., 1]`` due to joint 1's motion, ``M21 q1'' + a s2 sin(q2) q1'^2``.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> tau, c = joint_torques(Scara.paper(), [0.0, 0.0], [0.0, 0.0], [1.0, 0.0])
    >>> tau.round(3), round(float(c), 3)
    (array([2.667, 0.833]), 0.833)
    """
    arm = robot if isinstance(robot, LumpedArm) else lumped_arm(robot)
    q, dq, ddq = (np.asarray(v, dtype=float) for v in (q, dq, ddq))
    m = mass_matrix(arm, q[..., 1])
    tau = np.einsum("...ij,...j->...i", m, ddq) + coriolis_vector(arm, q[..., 1], dq[..., 0], dq[..., 1])
    coupling = m[..., 1, 0] * ddq[..., 0] + arm.a * arm.s2 * np.sin(q[..., 1]) * dq[..., 0] ** 2
    return tau, coupling


def sizing_motion(robot: Any, target: SizingTarget | None = None) -> SizingMotion:
    """The sizing motion of rule step 2 and its rigid-arm torques (step 3).

    Parameters
    ----------
    robot : Scara
        The arm, with its rated payload as ``payload``.
    target : SizingTarget, optional
        Default :func:`default_target`.

    Returns
    -------
    SizingMotion

    Raises
    ------
    ConfigError
        An end point of the standard cycle is out of reach or outside the joint limits.

    Examples
    --------
    >>> from scaralab.robot import load_preset
    >>> m = sizing_motion(load_preset("scara-600"))
    >>> m.names[-2:]
    ('joint 1 alone, stretched arm', 'joint 2 alone')
    """
    target = default_target(robot) if target is None else target
    arm = lumped_arm(robot)
    q0, q1 = _standard_cycle_ends(robot)
    worst = math.radians(WORST_CASE_MOVE_DEG)
    v, acc = np.array(target.speed), np.array(target.acceleration)
    cases = [
        ("standard cycle, there", True, q0, q1 - q0),
        ("standard cycle, back", True, q1, q0 - q1),
        ("joint 1 alone, stretched arm", False, np.zeros(2), np.array([worst, 0.0])),
        ("joint 2 alone", False, np.array([0.0, -0.5 * worst]), np.array([0.0, worst])),
    ]
    out: dict[str, list[Any]] = {k: [] for k in ("t", "q", "dq", "ddq", "tau", "coupling")}
    cycle = 0.0
    for _, in_cycle, start, dist in cases:
        moving = np.abs(dist) > 0.0
        t, p, w, al, total = ptp_profile(dist[moving], v[moving], acc[moving], target.jerk_time_s)
        q = np.tile(start, (t.size, 1))
        dq = np.zeros((t.size, 2))
        ddq = np.zeros((t.size, 2))
        q[:, moving] += p.T
        dq[:, moving] = w.T
        ddq[:, moving] = al.T
        tau, coupling = joint_torques(arm, q, dq, ddq)
        for k, val in (("t", t), ("q", q), ("dq", dq), ("ddq", ddq), ("tau", tau), ("coupling", coupling)):
            val.setflags(write=False)
            out[k].append(val)
        if in_cycle:
            cycle += total + target.dwell_s
    for arr in (q0, q1):
        arr.setflags(write=False)
    return SizingMotion(
        names=tuple(c[0] for c in cases),
        in_cycle=tuple(c[1] for c in cases),
        cycle_time_s=cycle,
        q_start=q0,
        q_end=q1,
        **{k: tuple(v) for k, v in out.items()},
    )
