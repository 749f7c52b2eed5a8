"""Tool references of a move: a straight point-to-point move or the catalogue standard cycle, shaped in tool
space and turned into joint references by inverse kinematics (refusing unreachable or near-singular paths).

Paths, time laws and the inverse kinematics come from :mod:`scaralab.kinematics.trajectory`.
The Z quill moves (25 mm up/down) do not load the planar arm model (quill,
tool and payload are lumped at the end of link 2); they are dwell phases for
the horizontal dynamics and are kept in the tool reference (``z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaralab.control.plant import JointReference
from scaralab.control.policy import DEFAULT_CYCLE_DURATION_S
from scaralab.control.shapers import Shaper, shape_signal
from scaralab.errors import ConfigError, SingularPoseError, UnreachableError
from scaralab.kinematics import trajectory as _traj
from scaralab.outputs import frozen_arrays

__all__ = [
    "TIME_LAWS",
    "ToolReference",
    "point_to_point_reference",
    "standard_cycle_reference",
    "shape_reference",
    "joint_reference",
    "check_endpoint",
    "SINGULAR_MARGIN",
]

# rest-to-rest time laws of scaralab.kinematics.trajectory ("constant" is not rest-to-rest)
TIME_LAWS = tuple(law for law in _traj.TIME_LAWS if law != "constant")


@dataclass(frozen=True)
@frozen_arrays
class ToolReference:
    """A commanded tool-point move: a :class:`~scaralab.kinematics.trajectory.TipTrajectory` (uniform grid,
    positions [m], velocities [m/s], accelerations [m/s^2]) with the time its motion ends [s]
    and the shaper it was convolved with.

    Attributes
    ----------
    tip : TipTrajectory
        The sampled tool-point path (time [s], position [m], velocity [m/s],
        acceleration [m/s^2]).
    end_time : float
        Time the commanded motion ends [s] (the unshaped end plus the shaper's duration).
    description : str
        Human-readable description of the move.
    shaper : Shaper
        The shaper the path was convolved with (identity: unshaped).
    """

    tip: _traj.TipTrajectory
    end_time: float
    description: str = "move"
    shaper: Shaper = field(default_factory=Shaper.identity)

    t = property(lambda self: self.tip.t, doc="time [s]")
    x = property(lambda self: self.tip.x, doc="x [m]")
    y = property(lambda self: self.tip.y, doc="y [m]")

    @property
    def target(self) -> tuple[float, float]:
        """Final tool point (x, y) [m]."""
        return float(self.tip.x[-1]), float(self.tip.y[-1])

    @classmethod
    def from_tip(cls, tip: _traj.TipTrajectory) -> "ToolReference":
        """An unshaped reference ending with the trajectory's last sample.

        Parameters
        ----------
        tip : TipTrajectory
            A uniform-grid tool-point path (its ``label`` becomes the description).

        Returns
        -------
        ToolReference
        """
        return cls(tip, float(tip.t[-1]), tip.label)


def _law(law: str) -> Any:
    if law not in TIME_LAWS:
        raise ConfigError(f"law: must be one of {', '.join(TIME_LAWS)} (got {law!r})")
    return _traj.time_law(law)


MIN_SAMPLES = 10  # shortest move, in reference samples (a time law needs a few samples to exist)
MAX_DURATION = 60.0  # [s]: longest move or cycle (6e4 reference samples of 1 ms)


def _check_duration(duration: float, dt: float = 1e-3, option: str = "duration") -> float:
    d = float(duration)
    if not (math.isfinite(d) and d > 0.0):
        raise ConfigError(f"{option}: must be a finite duration > 0 s (got {duration!r})")
    if d > MAX_DURATION:
        raise ConfigError(f"{option}: must be <= {MAX_DURATION:g} s, a move and not a soak test (got {duration!r})")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ConfigError(f"dt: must be a finite sample time > 0 s (got {dt!r})")
    if d < MIN_SAMPLES * dt * (1.0 - 1e-9):
        # shorter moves are sampled on a grid of step `duration` (trajectory.fitted_step_times), so the
        # settling window would be simulated on billions of samples
        raise ConfigError(
            f"{option}: must be >= {MIN_SAMPLES} samples of {dt:g} s, i.e. >= {MIN_SAMPLES * dt:g} s (got {duration!r})"
        )
    return d


def point_to_point_reference(
    start: tuple[float, float], end: tuple[float, float], duration: float, law: str = "quintic", dt: float = 1e-3
) -> ToolReference:
    """A straight rest-to-rest tool move from ``start`` to ``end`` [m] in ``duration`` [s]
    (:func:`scaralab.kinematics.trajectory.point_to_point`); ``duration`` must span at least
    ``MIN_SAMPLES`` samples of ``dt`` [s].

    Parameters
    ----------
    start, end : tuple of float
        Tool points (x, y) [m], finite, within 1e6 m, different.
    duration : float
        Move time [s], >= ``MIN_SAMPLES`` dt.
    law : str
        Time law (one of :data:`TIME_LAWS`).
    dt : float
        Sample step [s], > 0.

    Returns
    -------
    ToolReference

    Raises
    ------
    ConfigError
        Bad ``duration``, ``dt``, ``law`` or end points (named in the message).
    """
    duration = _check_duration(duration, dt)
    for name, p in (("start", start), ("end", end)):
        if len(p) != 2 or not all(math.isfinite(float(v)) and abs(float(v)) < 1e6 for v in p):
            raise ConfigError(f"{name}: must be two finite coordinates X, Y within 1e6 m (got {tuple(p)!r})")
    if math.dist(start, end) <= 0.0:
        raise ConfigError(f"end: must differ from the start point (both {tuple(float(v) for v in end)!r})")
    tip = _traj.point_to_point(start, end, duration, _law(law), dt)
    return ToolReference(
        tip,
        float(tip.t[-1]),
        f"{law} point-to-point ({start[0]:.3f}, {start[1]:.3f}) -> ({end[0]:.3f}, {end[1]:.3f}) m, {duration:g} s",
    )


def standard_cycle_reference(
    robot: Any, duration: float = DEFAULT_CYCLE_DURATION_S, law: str = "quintic", dt: float = 1e-3, **kwargs: Any
) -> ToolReference:
    """The catalogue standard cycle (25 mm up, 300 mm across, 25 mm down and back) of
    :func:`scaralab.kinematics.trajectory.standard_cycle` (centre 0.7 (a + b) on +x, moving across the arm);
    ``duration`` must span at least ``MIN_SAMPLES`` samples of ``dt`` [s].

    Parameters
    ----------
    robot : Scara
        Sets the default centre 0.7 (a + b) [m].
    duration : float
        Cycle time [s], >= ``MIN_SAMPLES`` dt.
    law : str
        Time law (one of :data:`TIME_LAWS`).
    dt : float
        Sample step [s], > 0.
    **kwargs
        ``center``, ``direction``, ``cycles``, ``dwell`` of
        :func:`scaralab.kinematics.trajectory.standard_cycle`.

    Returns
    -------
    ToolReference

    Raises
    ------
    ConfigError
        Bad ``duration``, ``dt`` or ``law`` (named in the message).
    """
    duration = _check_duration(duration, dt)
    tip = _traj.standard_cycle(robot, duration=duration, dt=dt, law=_law(law), **kwargs)
    return ToolReference(tip, float(tip.t[-1]), f"{law} {tip.label}")


#: a move's path may not come within |sin q2| <= this of a singular pose (arm stretched or folded), where the
#: joint rates blow up (:func:`joint_reference`'s default margin; :func:`check_endpoint` refuses an end point there)
SINGULAR_MARGIN = 0.02


def check_endpoint(
    robot: Any, point: Any, name: str = "end", min_sin_q2: float = SINGULAR_MARGIN
) -> tuple[float, float]:
    """Refuse a move end point [m] that is not finite, outside the arm's annulus or at a singular pose, before any work.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths a, b [m]).
    point : sequence of 2 float
        (x, y) [m].
    name : str
        The parameter named in the error ("start", "end").
    min_sin_q2 : float
        Refuse a point where the arm's ``|sin q2|`` is at or below this (the singular-pose margin of
        :func:`joint_reference`): a path from or to it passes a near-singular pose.

    Returns
    -------
    tuple of float
        (x, y) [m] as floats.

    Raises
    ------
    UnreachableError
        Outside |a − b| <= r <= a + b (or not finite).
    SingularPoseError
        Within the singular-pose margin (the arm stretched or folded at the point).
    """
    x, y = (float(v) for v in point)
    r = math.hypot(x, y) if math.isfinite(x) and math.isfinite(y) else math.inf
    lo, hi = abs(robot.link1.length - robot.link2.length), robot.link1.length + robot.link2.length
    if not lo - 1e-12 <= r <= hi + 1e-12:
        raise UnreachableError(
            f"{name}: ({x:g}, {y:g}) m is unreachable: the radius must satisfy |a-b| = {lo:g} m <= r <= a+b = {hi:g} m"
        )
    a, b = robot.link1.length, robot.link2.length
    cos_q2 = min(1.0, max(-1.0, (r * r - a * a - b * b) / (2.0 * a * b)))
    sin_q2 = math.sqrt(1.0 - cos_q2 * cos_q2)
    if sin_q2 <= min_sin_q2:
        raise SingularPoseError(
            f"{name}: ({x:g}, {y:g}) m is a near-singular pose (|sin q2| = {sin_q2:.3g} <= "
            f"{min_sin_q2:g}: the arm stretched or folded, where the joint rates blow up)"
        )
    return x, y


def shape_reference(ref: ToolReference, shaper: Shaper) -> ToolReference:
    """Convolve the tool reference with the shaper (positions, rates and accelerations alike).

    Parameters
    ----------
    ref : ToolReference
        The unshaped reference.
    shaper : Shaper
        Impulse amplitudes and times [s].

    Returns
    -------
    ToolReference
        Longer by the shaper's duration [s]; ``ref`` itself for the identity shaper.
    """
    if shaper.duration == 0.0:
        return ref
    tip = ref.tip
    vals = np.concatenate([tip.position, tip.velocity, tip.acceleration], axis=-1)
    t, out = shape_signal(tip.t, vals, shaper)
    seg = np.full(t.shape, int(tip.segment[-1]), dtype=np.int64)
    seg[: tip.segment.size] = tip.segment
    shaped = _traj.TipTrajectory(t, out[:, 0:3], out[:, 3:6], out[:, 6:9], seg, f"{tip.label}, {shaper.name} shaped")
    return ToolReference(shaped, ref.end_time + shaper.duration, f"{ref.description}, {shaper.name} shaped", shaper)


def joint_reference(
    robot: Any, ref: ToolReference, branch: str = "elbow-down", min_sin_q2: float = SINGULAR_MARGIN
) -> JointReference:
    """Joint reference through inverse kinematics (:func:`scaralab.kinematics.trajectory.to_joint`);
    refuses unreachable or near-singular paths.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths, joint limits).
    ref : ToolReference
        The (shaped) tool reference.
    branch : {"elbow-down", "elbow-up"}
        Inverse-kinematics branch.
    min_sin_q2 : float
        Refuse poses with ``|sin q2|`` at or below this (singular-pose margin).

    Returns
    -------
    JointReference
        q [rad], q' [rad/s], q'' [rad/s^2] on the reference's time grid, shape (n, 2).

    Raises
    ------
    UnreachableError, JointLimitError
        If a point of the path is outside the workspace or the joint limits.
    SingularPoseError
        If the path passes within ``|sin q2| <= min_sin_q2`` of a singular pose
        (arm stretched or folded), where the joint rates blow up.
    """
    jt = _traj.to_joint(robot, ref.tip, branch, singular_tolerance=min_sin_q2)
    if np.any(jt.singular):
        i = int(np.flatnonzero(jt.singular)[0])
        raise SingularPoseError(
            f"path: passes through a near-singular pose at t = {jt.t[i]:.4g} s, ({ref.x[i]:.4g}, {ref.y[i]:.4g}) m "
            f"(|sin q2| = {abs(math.sin(jt.q2[i])):.3g} <= {min_sin_q2:g}: arm stretched or folded)"
        )
    return JointReference(
        jt.t, np.stack([jt.q1, jt.q2], -1), np.stack([jt.dq1, jt.dq2], -1), np.stack([jt.ddq1, jt.ddq2], -1)
    )
