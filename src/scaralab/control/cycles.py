"""The standard cycle as a SCARA controller runs it: an arch (up, across, down) and back, jerk-limited.

Catalogue cycle times of SCARA robots are measured on the *standard cycle*: the tool goes 25 mm up,
300 mm across and 25 mm down, and back, with the rated payload (:data:`STANDARD_CYCLE` in
:mod:`scaralab.kinematics.trajectory`).  A controller runs it as an *arch* (Epson's ``Jump``, Yamaha's
arch motion): the quill rises, the horizontal joints make a synchronised point-to-point move in joint
space, the quill comes down; to save time the horizontal move starts before the quill has finished
rising and the descent starts before the horizontal move has ended, as long as the tool stays above
a clearance height.  Each piece is a time-optimal jerk-limited profile (:mod:`scaralab.control.motion`,
Ruckig).

Blending rule used here (stated so that a cycle time can be reproduced): the horizontal move starts
when the quill has risen to ``blend`` × the lift height, and the descent starts so that the quill
passes ``blend`` × the lift height on the way down exactly when the horizontal move ends.  ``blend = 1``
is the unblended gate motion (up, across, down, one after the other); ``blend = 0`` would move
horizontally at the bottom and is not allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.control.motion import MotionLimits, MotionProfile, plan_point_to_point
from scaralab.control.policy import DEFAULT_BLEND
from scaralab.errors import ConfigError
from scaralab.kinematics import closed_form as kin
from scaralab.kinematics.trajectory import STANDARD_CYCLE

__all__ = ["CyclePlan", "DEFAULT_BLEND", "plan_arch_cycle"]


def _standard_cycle_points(
    robot: Any, *, center: Any = None, direction: float = math.pi / 2
) -> tuple[tuple[float, float], tuple[float, float]]:
    """End points of the standard cycle's 300 mm horizontal move.

    Parameters
    ----------
    robot : Scara
        The arm; the default centre is (0.7 (a + b), 0), as in
        :func:`scaralab.kinematics.trajectory.standard_cycle`.
    center : (float, float), optional
        Midpoint of the move [m].
    direction : float, optional
        Direction of the move from +x [rad] (default +y: across the arm).

    Returns
    -------
    start, end : (float, float)
        Tool points [m].
    """
    if center is None:
        a, b = kin.link_lengths(robot)
        center = (0.7 * (a + b), 0.0)
    cx, cy = (float(v) for v in center)
    half = 0.5 * STANDARD_CYCLE["across_m"]
    ux, uy = math.cos(direction), math.sin(direction)
    return (cx - half * ux, cy - half * uy), (cx + half * ux, cy + half * uy)


@dataclass(frozen=True)
class CyclePlan:
    """A planned arch cycle: the joint and quill references over time.

    Parameters
    ----------
    segments : tuple of (float, str, MotionProfile)
        Start time [s], axis group (``"xy"``: joints q1, q2; ``"z"``: the quill) and profile of each piece.
    duration_s : float
        Time from the start of the first lift to the end of the last descent [s].
    start, end : (float, float)
        Tool points of the horizontal move [m].
    lift_m : float
        Arch height [m].
    blend : float
        Blending fraction (see the module notes).
    q_start, q_end : ndarray, shape (2,)
        Joint angles at the two ends [rad].
    """

    segments: tuple
    duration_s: float
    start: tuple[float, float]
    end: tuple[float, float]
    lift_m: float
    blend: float
    q_start: np.ndarray
    q_end: np.ndarray

    def sample(self, t: Any) -> dict[str, np.ndarray]:
        """Joint angles, rates, accelerations and quill height at the times ``t``.

        Parameters
        ----------
        t : array_like [s], shape (m,)
            Times from the start of the cycle.

        Returns
        -------
        dict
            ``q`` [rad], ``dq`` [rad/s], ``ddq`` [rad/s²], shape (m, 2); ``z`` [m], ``dz`` [m/s], shape (m,).
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        q = np.tile(self.q_start, (t.size, 1))
        dq = np.zeros((t.size, 2))
        ddq = np.zeros((t.size, 2))
        z = np.zeros(t.size)
        dz = np.zeros(t.size)
        for t0, group, prof in self.segments:
            inside = (t >= t0) & (t <= t0 + prof.duration_s)
            after = t > t0 + prof.duration_s
            p, v, a, _ = prof.sample(t[inside] - t0)
            if group == "xy":
                q[inside] = p
                dq[inside] = v
                ddq[inside] = a
                q[after] = prof.end
                dq[after] = 0.0
                ddq[after] = 0.0
            else:
                z[inside] = p[:, 0]
                dz[inside] = v[:, 0]
                z[after] = prof.end[0]
                dz[after] = 0.0
        return {"q": q, "dq": dq, "ddq": ddq, "z": z, "dz": dz}

    def leg_end_times(self) -> tuple[float, float]:
        """Ends of the two horizontal moves (there, back) [s]: where settling is measured."""
        ends = [t0 + prof.duration_s for t0, group, prof in self.segments if group == "xy"]
        return ends[0], ends[1]


def plan_arch_cycle(
    robot: Any,
    joint_limits: MotionLimits,
    quill_limits: MotionLimits,
    *,
    start: Any = None,
    end: Any = None,
    lift_m: float = STANDARD_CYCLE["height_m"],
    blend: float = DEFAULT_BLEND,
    branch: str = "elbow-down",
) -> CyclePlan:
    """Plan the arch cycle: up, across (joint-space PTP), down, and back.

    Parameters
    ----------
    robot : Scara
        The arm (link lengths, joint limits, quill stroke).
    joint_limits : MotionLimits
        Velocity [rad/s], acceleration [rad/s²] and jerk [rad/s³] limits of joints 1 and 2.
    quill_limits : MotionLimits
        The same for the quill (one axis) [m/s, m/s², m/s³].
    start, end : (float, float), optional
        Tool points of the horizontal move [m] (default: the standard cycle's, :func:`_standard_cycle_points`).
    lift_m : float, optional
        Arch height [m] (default 25 mm), within the quill stroke.
    blend : float, optional
        Fraction of the lift height at which the horizontal move starts and ends, in (0, 1].
    branch : str, optional
        IK branch at both ends (``"elbow-down"`` or ``"elbow-up"``).

    Returns
    -------
    CyclePlan

    Raises
    ------
    ConfigError
        An unreachable end point, a lift beyond the stroke, a blend outside (0, 1], wrong limit sizes.
    """
    if joint_limits.n_axes != 2:
        raise ConfigError(f"joint_limits: must have 2 axes (q1, q2) (got {joint_limits.n_axes})")
    if quill_limits.n_axes != 1:
        raise ConfigError(f"quill_limits: must have 1 axis (got {quill_limits.n_axes})")
    if not (isinstance(blend, (int, float)) and 0.0 < blend <= 1.0):
        raise ConfigError(f"blend: must be in (0, 1] (got {blend!r})")
    lift = float(lift_m)
    if not (math.isfinite(lift) and lift > 0.0):
        raise ConfigError(f"lift_m: must be > 0 m (got {lift_m!r})")
    stroke = float(robot.quill.stroke)
    if stroke > 0.0 and lift > stroke:
        raise ConfigError(f"lift_m: {lift:g} m exceeds the quill stroke {stroke:g} m")
    if start is None or end is None:
        s0, s1 = _standard_cycle_points(robot)
        start = s0 if start is None else start
        end = s1 if end is None else end
    q_ends = []
    for name, pt in (("start", start), ("end", end)):
        sol = kin.inverse(robot, float(pt[0]), float(pt[1]), branch)
        q_ends.append(np.array([float(sol.q1), float(sol.q2)]))
    q0, q1 = q_ends
    up = plan_point_to_point([0.0], [lift], quill_limits)
    down = plan_point_to_point([lift], [0.0], quill_limits)
    there = plan_point_to_point(q0, q1, joint_limits)
    back = plan_point_to_point(q1, q0, joint_limits)
    t_blend_up = _first_time_above(up, blend * lift)
    t_blend_down = down.duration_s - _first_time_above(up, blend * lift)  # the descent mirrors the rise
    # with full blending the descent may start before the rise has ended: keep the order up -> down
    segments = []
    t = 0.0
    for horizontal in (there, back):
        segments.append((t, "z", up))
        t_h = t + t_blend_up
        segments.append((t_h, "xy", horizontal))
        t_down = max(t + up.duration_s, t_h + horizontal.duration_s - t_blend_down)
        segments.append((t_down, "z", down))
        t = t_down + down.duration_s
    return CyclePlan(
        segments=tuple(segments),
        duration_s=t,
        start=tuple(map(float, start)),
        end=tuple(map(float, end)),
        lift_m=lift,
        blend=float(blend),
        q_start=q0,
        q_end=q1,
    )


def _first_time_above(profile: MotionProfile, level: float) -> float:
    """First time a rising one-axis profile reaches ``level`` (bisection on its monotone position)."""
    if level >= profile.end[0]:
        return profile.duration_s
    lo, hi = 0.0, profile.duration_s
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if profile.sample(mid)[0][0] >= level:
            hi = mid
        else:
            lo = mid
    return hi
