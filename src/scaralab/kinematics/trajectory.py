"""Tip trajectories: paths x time laws -> tip histories -> joint histories.

Three layers:

* **time laws** -- normalised rest-to-rest profiles ``s(tau)`` on ``tau in [0, 1]``
  with ``s(0) = 0, s(1) = 1`` and their derivatives ``s'``, ``s''`` in closed form
  (:class:`TimeLaw`: constant, trapezoidal velocity, cubic, quintic, jerk-limited
  S-curve; defined in :mod:`scaralab.kinematics.time_laws`, re-exported here);
* **paths** -- geometric curves ``p(s)`` in (x, y, z) [m] with ``dp/ds`` and
  ``d2p/ds2`` (:class:`Line`, :class:`Arc`); a :class:`Segment` is a path run over a
  duration with a time law, and :func:`sample` strings segments together;
* **histories** -- :class:`TipTrajectory` (t, x, y, z and their rates) and, through
  the inverse kinematics and ``J q' = v``, ``J q'' = a - J' q'``,
  :class:`JointTrajectory` (q1, q2 and rates, and the paper's theta1, theta2,
  omega1, omega2, alpha1, alpha2 of Figs 9-11 of [1]).

With ``T`` the segment duration and ``tau = t / T``: ``v = p'(s) s' / T`` and
``a = p''(s) s'^2 / T^2 + p'(s) s'' / T^2``.

Unreachable tip points, points outside the joint limits or the quill stroke
are refused with a typed error naming the time; singular crossings (arm
stretched or folded, ``|sin q2|`` below a tolerance) are reported in
:attr:`JointTrajectory.singular`.

Why one module: paths, segments, the sampled tip history and its joint history are the one pipeline
above (path x time law -> tip -> joints), sharing the validation of points and times and the frozen
arrays; the time laws, the one layer with a use of their own, are in :mod:`scaralab.kinematics.time_laws`
already, and about half of the remaining lines are docstrings.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (5)-(8), Figs 9-11.
.. [2] L. Biagiotti, C. Melchiorri, *Trajectory Planning for Automatic Machines and
   Robots*, Springer 2008, §2-3 (polynomial, trapezoidal and double-S laws).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from scaralab.kinematics import closed_form as kin, paper as pk
from scaralab.errors import ConfigError, JointLimitError, ScaraError, SingularPoseError, UnreachableError
from scaralab.kinematics.time_laws import TIME_LAWS, TimeLaw, time_law
from scaralab.outputs.serialize import frozen_arrays
from scaralab.robot import Scara
from scaralab.outputs.plottable import Plottable

__all__ = [
    "TIME_LAWS",
    "TimeLaw",
    "time_law",
    "Line",
    "Arc",
    "Segment",
    "TipTrajectory",
    "JointTrajectory",
    "sample",
    "fitted_step_times",
    "line",
    "circle",
    "point_to_point",
    "pick_and_place",
    "standard_cycle",
    "STANDARD_CYCLE",
    "to_joint",
    "paper_history",
]


def _frozen(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


# -- paths --------------------------------------------------------------------------


def _point3(p: Sequence[float], name: str) -> tuple[float, float, float]:
    vals = [float(v) for v in p]
    if len(vals) == 2:
        vals.append(0.0)
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{name}: must be 2 or 3 finite coordinates [m] (got {p!r})")
    return vals[0], vals[1], vals[2]


@dataclass(frozen=True)
class Line:
    """Straight path from ``start`` to ``end``; ``start == end`` is a dwell.

    Parameters
    ----------
    start, end : (x, y) or (x, y, z) [m]
        End points; a missing z is 0.  Stored as 3-tuples of floats.

    Raises
    ------
    ConfigError
        If a point does not have 2 or 3 finite coordinates (the message names
        ``start`` or ``end``).
    """

    start: tuple[float, float, float]
    end: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point3(self.start, "start"))
        object.__setattr__(self, "end", _point3(self.end, "end"))

    @property
    def length(self) -> float:
        """Path length [m]."""
        return float(np.linalg.norm(np.subtract(self.end, self.start)))

    def evaluate(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point and its first two derivatives along the line at path parameter ``s``.

        Parameters
        ----------
        s : float or array_like [-], shape (...)
            Path parameter, 0 at ``start`` and 1 at ``end`` (not clipped).

        Returns
        -------
        p, dp, ddp : ndarray, shape (..., 3)
            ``p(s)`` [m], ``dp/ds`` [m] (constant, ``end - start``) and ``d2p/ds2`` [m] (zero).
        """
        s = np.asarray(s, dtype=float)[..., None]
        p0, d = np.asarray(self.start), np.subtract(self.end, self.start)
        return p0 + s * d, np.broadcast_to(d, s.shape[:-1] + (3,)).copy(), np.zeros(s.shape[:-1] + (3,))


@dataclass(frozen=True)
class Arc:
    """Circular arc in a horizontal plane: ``c + r (cos phi, sin phi)``, ``phi = phase + sweep s``.

    Parameters
    ----------
    center : (x, y)
        Centre [m].
    radius : float
        Radius [m], > 0.
    phase : float
        Start phase [rad] from +x.
    sweep : float
        Swept angle [rad] (positive counter-clockwise; 2 pi for a full circle).
    z : float
        Height [m].
    """

    center: tuple[float, float]
    radius: float
    phase: float = 0.0
    sweep: float = 2.0 * math.pi
    z: float = 0.0

    def __post_init__(self) -> None:
        cx, cy, _ = _point3(self.center, "center")
        object.__setattr__(self, "center", (cx, cy))
        for nm in ("radius", "phase", "sweep", "z"):
            v = float(getattr(self, nm))
            if not math.isfinite(v):
                raise ConfigError(f"{nm}: must be finite (got {v})")
            object.__setattr__(self, nm, v)
        if self.radius <= 0.0:
            raise ConfigError(f"radius: must be > 0 m (got {self.radius:g})")

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return abs(self.sweep) * self.radius

    def evaluate(self, s: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Point and its first two derivatives along the arc at path parameter ``s``.

        ``phi = phase + sweep s``; ``p = c + r (cos phi, sin phi, z)``.

        Parameters
        ----------
        s : float or array_like [-], shape (...)
            Path parameter, 0 at the start phase and 1 after the full sweep.

        Returns
        -------
        p, dp, ddp : ndarray, shape (..., 3)
            ``p(s)`` [m], ``dp/ds`` [m] and ``d2p/ds2`` [m]; the z components of the
            derivatives are zero.
        """
        s = np.asarray(s, dtype=float)
        phi = self.phase + self.sweep * s
        c, sn = np.cos(phi), np.sin(phi)
        r, w = self.radius, self.sweep
        zero = np.zeros_like(phi)
        p = np.stack([self.center[0] + r * c, self.center[1] + r * sn, zero + self.z], -1)
        dp = np.stack([-r * w * sn, r * w * c, zero], -1)
        ddp = np.stack([-r * w * w * c, -r * w * w * sn, zero], -1)
        return p, dp, ddp


@dataclass(frozen=True)
class Segment:
    """A path run over a duration with a time law.

    With ``tau = t / duration`` and ``s = law(tau)``: ``v = p'(s) s' / T`` and
    ``a = p''(s) s'^2 / T^2 + p'(s) s'' / T^2``.

    Parameters
    ----------
    path : Line or Arc
        The geometric path ``p(s)``, ``s in [0, 1]``.
    duration : float [s]
        Time to run the path, > 0.
    law : TimeLaw or str
        Time law ``s(tau)`` (a name is turned into a :class:`TimeLaw`); default quintic.

    Raises
    ------
    ConfigError
        For a non-positive or non-finite ``duration`` or an unknown ``law``.
    """

    path: Line | Arc
    duration: float
    law: TimeLaw = field(default_factory=TimeLaw)

    def __post_init__(self) -> None:
        d = float(self.duration)
        if not (math.isfinite(d) and d > 0.0):
            raise ConfigError(f"duration: must be > 0 s (got {self.duration!r})")
        object.__setattr__(self, "duration", d)
        object.__setattr__(self, "law", time_law(self.law))

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tip position, velocity and acceleration at local times ``t``.

        Parameters
        ----------
        t : float or array_like [s], shape (...)
            Time from the start of the segment; clipped to [0, duration] by the law.

        Returns
        -------
        p, v, a : ndarray, shape (..., 3)
            Tip (x, y, z) [m], velocity [m/s] and acceleration [m/s^2].
        """
        T = self.duration
        s, ds, dds = self.law.evaluate(np.asarray(t, dtype=float) / T)
        p, dp, ddp = self.path.evaluate(s)
        v = dp * (ds / T)[..., None]
        a = ddp * ((ds / T) ** 2)[..., None] + dp * (dds / T**2)[..., None]
        return p, v, a


# -- tip histories ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class TipTrajectory(Plottable):
    """Sampled tip history.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s].
    position, velocity, acceleration : ndarray, shape (n, 3)
        Tip (x, y, z) [m], [m/s], [m/s^2].
    segment : ndarray of int, shape (n,)
        Index of the segment each sample belongs to.
    label : str
        Description (e.g. ``"circle r=0.5 m"``).

    See Also
    --------
    scaralab.plotting.kinematics.plot_tip_path
        ``plot(ax=None, overlays=())``: the tip path, other runs overlaid.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    segment: np.ndarray
    label: str = "trajectory"

    x = property(lambda self: self.position[:, 0], doc="x [m]")
    y = property(lambda self: self.position[:, 1], doc="y [m]")
    z = property(lambda self: self.position[:, 2], doc="z [m]")
    vx = property(lambda self: self.velocity[:, 0], doc="x velocity [m/s]")
    vy = property(lambda self: self.velocity[:, 1], doc="y velocity [m/s]")
    vz = property(lambda self: self.velocity[:, 2], doc="z velocity [m/s]")
    ax = property(lambda self: self.acceleration[:, 0], doc="x acceleration [m/s^2]")
    ay = property(lambda self: self.acceleration[:, 1], doc="y acceleration [m/s^2]")
    az = property(lambda self: self.acceleration[:, 2], doc="z acceleration [m/s^2]")

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.t[-1] - self.t[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready arrays keyed with units."""
        return {
            "label": self.label,
            "t_s": self.t.tolist(),
            "x_m": self.x.tolist(),
            "y_m": self.y.tolist(),
            "z_m": self.z.tolist(),
            "vx_m_s": self.vx.tolist(),
            "vy_m_s": self.vy.tolist(),
            "vz_m_s": self.vz.tolist(),
            "ax_m_s2": self.ax.tolist(),
            "ay_m_s2": self.ay.tolist(),
            "az_m_s2": self.az.tolist(),
            "segment": self.segment.tolist(),
        }


def fitted_step_times(duration: float, dt: float) -> np.ndarray:
    """Equally spaced sample times from 0 to ``duration`` inclusive, the step fitted to the duration.

    ``n = ceil(duration/dt) + 1`` samples (at least 2); the step is ``dt`` when it
    divides the duration, slightly smaller otherwise, so a path always ends on its last
    sample.  (:func:`scaralab.vibration.time_response.fixed_step_times` keeps the step
    instead and may stop short of the end.)

    Parameters
    ----------
    duration : float [s]
        Total time, > 0.
    dt : float [s]
        Requested time step, > 0.

    Returns
    -------
    ndarray [s], shape (n,)
        Sample times, first 0, last ``duration``.

    Raises
    ------
    ConfigError
        For a non-positive ``duration`` or ``dt``, or more than 5e6 samples.
    """
    duration = float(duration)
    dt = float(dt)
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration: must be > 0 s (got {duration!r})")
    if not (math.isfinite(dt) and dt > 0):
        raise ConfigError(f"dt: must be > 0 s (got {dt!r})")
    if duration / dt > 5e6:  # also an infinite ratio (a denormal dt)
        raise ConfigError(f"dt: too small for the duration ({duration / dt:.3g} samples > 5e6)")
    n = int(math.ceil(duration / dt - 1e-9)) + 1
    if n > 5_000_001:
        raise ConfigError(f"dt: too small for the duration ({n} samples > 5e6)")
    return np.linspace(0.0, duration, max(n, 2))


def sample(segments: Sequence[Segment], dt: float, label: str = "trajectory") -> TipTrajectory:
    """Sample consecutive segments every ``dt`` (boundary samples belong to the later segment).

    Parameters
    ----------
    segments : sequence of Segment
        Segments run one after the other; each must start where the previous ends.
    dt : float [s]
        Time step (see :func:`fitted_step_times`).
    label : str
        Description stored in the result.

    Returns
    -------
    TipTrajectory
        ``n = ceil(total duration / dt) + 1`` samples, read-only arrays.

    Raises
    ------
    ConfigError
        If there is no segment, if the segments do not join (end of one != start
        of the next, 1e-9 m), or for a bad ``dt``.
    """
    if not segments:
        raise ConfigError("segments: at least one segment is needed")
    for i in range(1, len(segments)):
        end = segments[i - 1].path.evaluate(1.0)[0]
        start = segments[i].path.evaluate(0.0)[0]
        if np.max(np.abs(end - start)) > 1e-9:
            raise ConfigError(f"segments[{i}]: must start where segment {i - 1} ends ({end.tolist()} m)")
    bounds = np.concatenate([[0.0], np.cumsum([s.duration for s in segments])])
    t = fitted_step_times(bounds[-1], dt)
    idx = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(segments) - 1)
    pos = np.empty(t.shape + (3,))
    vel = np.empty_like(pos)
    acc = np.empty_like(pos)
    for i, seg in enumerate(segments):  # a handful of segments, not a loop over samples
        m = idx == i
        pos[m], vel[m], acc[m] = seg.evaluate(t[m] - bounds[i])
    seg_idx = idx.astype(np.int64)
    seg_idx.setflags(write=False)
    return TipTrajectory(_frozen(t), _frozen(pos), _frozen(vel), _frozen(acc), seg_idx, label)


def line(
    start: Sequence[float], end: Sequence[float], duration: float, dt: float = 1e-3, law: str | TimeLaw = "quintic"
) -> TipTrajectory:
    """Straight tip move from ``start`` to ``end`` in ``duration`` with a time law.

    Parameters
    ----------
    start, end : (x, y) or (x, y, z) [m]
        End points (z defaults to 0).
    duration : float [s]
        Duration of the move, > 0.
    dt : float [s]
        Sampling step.
    law : str or TimeLaw
        Time law ``s(tau)`` (one of :data:`TIME_LAWS` or a :class:`TimeLaw`).

    Returns
    -------
    TipTrajectory
        One segment, sampled every ``dt`` (about).

    Raises
    ------
    ConfigError
        For bad points, duration, ``dt`` or law.

    Examples
    --------
    >>> tr = line((1.0, 0.0), (1.0, 0.5), duration=1.0, dt=0.5)
    >>> tr.y.tolist()
    [0.0, 0.25, 0.5]
    """
    path = Line(start, end)
    return sample([Segment(path, duration, time_law(law))], dt, label=f"line {path.length:.4g} m, {time_law(law).name}")


def circle(
    center: Sequence[float],
    radius: float,
    omega: float,
    duration: float,
    dt: float = 1e-3,
    phase: float = 0.0,
    law: str | TimeLaw = "constant",
    z: float = 0.0,
) -> TipTrajectory:
    """Circle or arc about ``center`` at mean angular speed ``omega``.

    The swept angle is ``omega * duration`` [rad].  With the default
    ``law="constant"`` the angular speed is exactly ``omega`` throughout (the tip
    accelerates only centripetally).

    Parameters
    ----------
    center : (x, y) [m]
        Centre of the circle.
    radius : float [m]
        Radius, > 0.
    omega : float [rad/s]
        Mean angular speed about the centre, non-zero (sign = direction,
        positive counter-clockwise).
    duration : float [s]
        Duration, > 0.
    dt : float [s]
        Sampling step.
    phase : float [rad]
        Start phase from +x.
    law : str or TimeLaw
        Time law ``s(tau)`` (one of :data:`TIME_LAWS` or a :class:`TimeLaw`).
    z : float [m]
        Height of the circle.

    Returns
    -------
    TipTrajectory
        One arc segment at height ``z``.

    Raises
    ------
    ConfigError
        For a zero or non-finite ``omega``, a non-positive ``radius`` or ``duration``.
    """
    omega = float(omega)
    if not math.isfinite(omega) or omega == 0.0:
        raise ConfigError(f"omega: must be finite and non-zero rad/s (got {omega!r})")
    arc = Arc(center, radius, phase, omega * float(duration), z)
    return sample(
        [Segment(arc, duration, time_law(law))], dt, label=f"circle r={arc.radius:.4g} m, omega={omega:.4g} rad/s"
    )


def point_to_point(
    start_xy: Sequence[float],
    end_xy: Sequence[float],
    duration: float,
    law: str | TimeLaw = "quintic",
    dt: float = 1e-3,
    z: float = 0.0,
) -> TipTrajectory:
    """Rest-to-rest straight move between two tip points at height ``z``.

    Parameters
    ----------
    start_xy, end_xy : (x, y) [m]
        Start and end points.
    duration : float [s]
        Duration of the move, > 0.
    law : str or TimeLaw
        Time law ``s(tau)`` (one of :data:`TIME_LAWS` or a :class:`TimeLaw`).
    dt : float [s]
        Sampling step.
    z : float [m]
        Height of the move.

    Returns
    -------
    TipTrajectory
        See :func:`line`.
    """
    sx, sy = (float(v) for v in start_xy)
    ex, ey = (float(v) for v in end_xy)
    return line((sx, sy, z), (ex, ey, z), duration, dt, law)


def _leg_durations(lengths: np.ndarray, total: float) -> np.ndarray:
    # rest-to-rest at a common peak acceleration: time grows with sqrt(distance)
    w = np.sqrt(np.maximum(lengths, 1e-12 * max(1.0, lengths.max())))
    return total * w / w.sum()


def pick_and_place(
    pick_xy: Sequence[float],
    place_xy: Sequence[float],
    height: float,
    duration: float,
    dt: float = 1e-3,
    law: str | TimeLaw = "s-curve",
    cycles: int = 1,
    z_low: float | None = None,
    dwell: float = 0.0,
    label: str | None = None,
) -> TipTrajectory:
    """Periodic pick-and-place: up ``height``, over to ``place_xy``, down, [dwell], and back.

    Each leg is a rest-to-rest straight move with ``law`` (no corner blending);
    the moving time of one cycle, ``duration - 2 dwell`` [s], is split over the six
    legs in proportion to the square root of their lengths (equal peak
    acceleration for similar legs).  z runs from ``z_low`` (default ``-height``) up
    to ``z_low + height``.

    Parameters
    ----------
    pick_xy, place_xy : (x, y) [m]
        Pick and place points.
    height : float [m]
        Vertical lift, > 0.
    duration : float [s]
        Duration of one full cycle (there and back).
    dt : float [s]
        Sampling step.
    law : str or TimeLaw
        Time law ``s(tau)`` (one of :data:`TIME_LAWS` or a :class:`TimeLaw`).
    cycles : int
        Number of repetitions (>= 1).
    z_low : float [m], optional
        Height of the pick and place points; default ``-height`` (so the top of
        the lift is at z = 0, the top of the quill stroke).
    dwell : float [s]
        Pause at the place point and at the pick point, >= 0.
    label : str, optional
        Description; by default one naming the lift, the distance and the cycles.

    Returns
    -------
    TipTrajectory
        Six legs (eight with dwells) per cycle, repeated ``cycles`` times.

    Raises
    ------
    ConfigError
        For a non-positive ``height``, ``cycles`` < 1 or not an integer, a negative
        ``dwell``, or a ``duration`` not longer than ``2 dwell``.
    """
    height = float(height)
    if not (math.isfinite(height) and height > 0):
        raise ConfigError(f"height: must be > 0 m (got {height!r})")
    if int(cycles) != cycles or cycles < 1:
        raise ConfigError(f"cycles: must be an integer >= 1 (got {cycles!r})")
    dwell = float(dwell)
    if not (math.isfinite(dwell) and dwell >= 0):
        raise ConfigError(f"dwell: must be >= 0 s (got {dwell!r})")
    moving = float(duration) - 2.0 * dwell
    if not (math.isfinite(moving) and moving > 0):
        raise ConfigError(f"duration: must exceed 2 dwell = {2 * dwell:g} s (got {duration!r})")
    zl = -height if z_low is None else float(z_low)
    zh = zl + height
    px, py = (float(v) for v in pick_xy)
    qx, qy = (float(v) for v in place_xy)
    pts = [(px, py, zl), (px, py, zh), (qx, qy, zh), (qx, qy, zl)]
    legs = [
        Line(pts[0], pts[1]),
        Line(pts[1], pts[2]),
        Line(pts[2], pts[3]),
        Line(pts[3], pts[2]),
        Line(pts[2], pts[1]),
        Line(pts[1], pts[0]),
    ]
    times = _leg_durations(np.array([leg.length for leg in legs]), moving)
    lw = time_law(law)
    one: list[Segment] = [Segment(leg, tt, lw) for leg, tt in zip(legs[:3], times[:3])]
    if dwell > 0:
        one.append(Segment(Line(pts[3], pts[3]), dwell, lw))
    one += [Segment(leg, tt, lw) for leg, tt in zip(legs[3:], times[3:])]
    if dwell > 0:
        one.append(Segment(Line(pts[0], pts[0]), dwell, lw))
    lab = label or f"pick-and-place {height * 1e3:.4g} mm up, {legs[1].length * 1e3:.4g} mm over, x{int(cycles)}"
    return sample(one * int(cycles), dt, label=lab)


# The "standard cycle" of SCARA catalogues (cycle-time rating): 25 mm up, 300 mm across,
# 25 mm down, and back (some catalogues quote 305 mm = 12 in).
STANDARD_CYCLE = {"height_m": 0.025, "across_m": 0.300}


def standard_cycle(
    robot: Any = None,
    *,
    center: Sequence[float] | None = None,
    direction: float = math.pi / 2,
    duration: float = 1.0,
    dt: float = 1e-3,
    law: str | TimeLaw = "s-curve",
    cycles: int = 1,
    dwell: float = 0.0,
) -> TipTrajectory:
    """The catalogue "standard cycle": 25 mm up, 300 mm across, 25 mm down, and back.

    Parameters
    ----------
    robot : Scara or (a, b), optional
        Sets the default centre (0.7 (a + b), 0) [m]; default :meth:`Scara.paper`.
    center : (x, y) [m], optional
        Midpoint of the 300 mm horizontal move.
    direction : float [rad]
        Direction of the horizontal move from +x (default +y: across the arm).
    duration : float [s]
        One cycle, there and back.
    dt : float [s]
        Sampling step.
    law : str or TimeLaw
        Time law ``s(tau)`` (one of :data:`TIME_LAWS` or a :class:`TimeLaw`).
    cycles : int
        Number of repetitions (>= 1).
    dwell : float [s]
        Pause at each end, >= 0.

    Returns
    -------
    TipTrajectory
        See :func:`pick_and_place` (lift :data:`STANDARD_CYCLE` ``height_m``,
        ``across_m``).
    """
    if center is None:
        if robot is None:
            robot = Scara.paper()
        a, b = kin.link_lengths(robot)
        center = (0.7 * (a + b), 0.0)
    cx, cy = (float(v) for v in center)
    half = 0.5 * STANDARD_CYCLE["across_m"]
    ux, uy = math.cos(direction), math.sin(direction)
    return pick_and_place(
        (cx - half * ux, cy - half * uy),
        (cx + half * ux, cy + half * uy),
        STANDARD_CYCLE["height_m"],
        duration,
        dt,
        law,
        cycles,
        dwell=dwell,
        label=f"standard cycle 25/300/25 mm, {float(duration):g} s",
    )


# -- joint histories ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class JointTrajectory(Plottable):
    """Joint history of a tip trajectory, in both angle conventions.

    Attributes
    ----------
    tip : TipTrajectory
        The tip history it was computed from.
    q1, q2, dq1, dq2, ddq1, ddq2 : ndarray, shape (n,)
        Joint angles [rad] (q1 unwrapped, continuous), rates [rad/s], accelerations [rad/s^2].
    branch : str
        IK branch used (``"elbow-down"``: q2 > 0).
    singular : ndarray of bool, shape (n,)
        Samples with ``|sin q2| <= singular_tolerance`` (rates there are unreliable or NaN).
    singular_tolerance : float
        The threshold used.

    The paper's absolute angles (Figs 9-11 of [1]) are the properties
    ``theta1 = q1``, ``theta2 = q1 + q2``, ``omega1, omega2``, ``alpha1, alpha2``.

    See Also
    --------
    scaralab.plotting.kinematics.plot_joint_trajectory
        ``plot(ax=None, kind="angles", overlays=())``: Fig 9, 10 or 11 of [1].
    """

    tip: TipTrajectory
    q1: np.ndarray
    q2: np.ndarray
    dq1: np.ndarray
    dq2: np.ndarray
    ddq1: np.ndarray
    ddq2: np.ndarray
    branch: str
    singular: np.ndarray
    singular_tolerance: float = 1e-3

    t = property(lambda self: self.tip.t, doc="time [s]")
    theta1 = property(lambda self: self.q1, doc="absolute angle of link 1 [rad]")
    theta2 = property(lambda self: self.q1 + self.q2, doc="absolute angle of link 2 [rad]")
    omega1 = property(lambda self: self.dq1, doc="angular velocity of link 1 [rad/s]")
    omega2 = property(lambda self: self.dq1 + self.dq2, doc="angular velocity of link 2 [rad/s]")
    alpha1 = property(lambda self: self.ddq1, doc="angular acceleration of link 1 [rad/s^2]")
    alpha2 = property(lambda self: self.ddq1 + self.ddq2, doc="angular acceleration of link 2 [rad/s^2]")

    @property
    def singular_times(self) -> np.ndarray:
        """Times [s] of the singular samples."""
        return self.t[self.singular]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready arrays keyed with units, both conventions, the branch and singular crossings."""
        out = self.tip.to_dict()
        out.update(
            {
                "branch": self.branch,
                "q1_rad": self.q1.tolist(),
                "q2_rad": self.q2.tolist(),
                "dq1_rad_s": self.dq1.tolist(),
                "dq2_rad_s": self.dq2.tolist(),
                "ddq1_rad_s2": self.ddq1.tolist(),
                "ddq2_rad_s2": self.ddq2.tolist(),
                "theta1_rad": self.theta1.tolist(),
                "theta2_rad": self.theta2.tolist(),
                "omega1_rad_s": self.omega1.tolist(),
                "omega2_rad_s": self.omega2.tolist(),
                "alpha1_rad_s2": self.alpha1.tolist(),
                "alpha2_rad_s2": self.alpha2.tolist(),
                "singular_times_s": self.singular_times.tolist(),
                "singular_tolerance": self.singular_tolerance,
            }
        )
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """The per-sample arrays of :meth:`to_dict` (for CSV files)."""
        return {
            "t_s": self.t,
            "x_m": self.tip.x,
            "y_m": self.tip.y,
            "z_m": self.tip.z,
            "vx_m_s": self.tip.vx,
            "vy_m_s": self.tip.vy,
            "ax_m_s2": self.tip.ax,
            "ay_m_s2": self.tip.ay,
            "q1_rad": self.q1,
            "q2_rad": self.q2,
            "dq1_rad_s": self.dq1,
            "dq2_rad_s": self.dq2,
            "ddq1_rad_s2": self.ddq1,
            "ddq2_rad_s2": self.ddq2,
            "theta1_rad": self.theta1,
            "theta2_rad": self.theta2,
            "omega1_rad_s": self.omega1,
            "omega2_rad_s": self.omega2,
            "alpha1_rad_s2": self.alpha1,
            "alpha2_rad_s2": self.alpha2,
            "singular": self.singular.astype(float),
        }

    def to_csv(self) -> str:
        """CSV text (header row of unit-suffixed names, one row per sample)."""
        cols = self.columns()
        buf = io.StringIO()
        buf.write(",".join(cols) + "\n")
        np.savetxt(buf, np.column_stack(list(cols.values())), delimiter=",", fmt="%.12g")
        return buf.getvalue()


_STATUS_ERRORS = {
    kin.IKStatus.UNREACHABLE: (UnreachableError, "is unreachable"),
    kin.IKStatus.ORIGIN: (SingularPoseError, "is on the base axis (q1 indeterminate with a = b)"),
    kin.IKStatus.JOINT_LIMIT: (JointLimitError, "needs joint angles outside the limits"),
    kin.IKStatus.NOT_FINITE: (ScaraError, "is not finite"),
}


def to_joint(
    robot: Any, tip: TipTrajectory, branch: str = "elbow-down", *, singular_tolerance: float = 1e-3
) -> JointTrajectory:
    """Joint history of a tip trajectory through the closed-form IK of one branch.

    Joint rates solve ``J q' = v`` and ``J q'' = a - J' q'`` (the
    singularity-free counterpart of eqs (5)-(8) of [1]).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (joint limits and quill stroke are checked for a Scara).
    tip : TipTrajectory
        Tip history, ``n`` samples.
    branch : {"elbow-down", "elbow-up"}
        IK branch.
    singular_tolerance : float [-]
        Samples with ``|sin q2|`` at or below it are marked singular, >= 0.

    Returns
    -------
    JointTrajectory
        q1 (unwrapped), q2 [rad], rates [rad/s], accelerations [rad/s^2], shape (n,).

    Raises
    ------
    UnreachableError, JointLimitError, SingularPoseError
        At the first sample (time named) outside the workspace, the joint limits
        or the quill stroke, or on the base axis of an a = b arm.
    ConfigError
        For a negative ``singular_tolerance``.
    """
    tol = float(singular_tolerance)
    if not (math.isfinite(tol) and tol >= 0):
        raise ConfigError(f"singular_tolerance: must be >= 0 (got {singular_tolerance!r})")
    sol = kin.inverse(robot, tip.x, tip.y, branch, raise_on_invalid=False)
    bad = ~sol.valid
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        err, what = _STATUS_ERRORS.get(int(sol.status[i]), (ScaraError, "is invalid"))
        extra = ""
        if err is UnreachableError:
            a, b = kin.link_lengths(robot)
            extra = f" (need |a-b| = {abs(a - b):.6g} m <= r <= a+b = {a + b:.6g} m)"
        raise err(
            f"trajectory: the {branch} tip point at t = {tip.t[i]:.6g} s "
            f"({tip.x[i]:.6g}, {tip.y[i]:.6g}) m {what}{extra}"
        )
    if hasattr(robot, "quill"):
        zbad = (tip.z > 1e-12) | (tip.z < -robot.quill.stroke - 1e-12)
        if np.any(zbad):
            i = int(np.flatnonzero(zbad)[0])
            raise JointLimitError(
                f"trajectory: z = {tip.z[i]:.6g} m at t = {tip.t[i]:.6g} s must lie within the "
                f"quill stroke, -{robot.quill.stroke:g} m <= z <= 0"
            )
    q1 = np.unwrap(sol.q1)
    q2 = np.asarray(sol.q2, dtype=float)
    singular = np.abs(np.sin(q2)) <= tol
    dq1, dq2 = kin.joint_velocities(robot, q1, q2, tip.vx, tip.vy)
    with np.errstate(invalid="ignore"):
        ddq1, ddq2 = kin.joint_accelerations(robot, q1, q2, dq1, dq2, tip.ax, tip.ay)
    singular = singular | ~np.isfinite(dq1) | ~np.isfinite(ddq1)
    singular.setflags(write=False)
    return JointTrajectory(
        tip, _frozen(q1), _frozen(q2), _frozen(dq1), _frozen(dq2), _frozen(ddq1), _frozen(ddq2), branch, singular, tol
    )


def paper_history(robot: Any, tip: TipTrajectory, branch: str = "elbow-down", printed: bool = False) -> dict[str, Any]:
    """Angles, rates and accelerations of a tip history by the paper's own formulas, eqs (1)-(8) of [1].

    theta from the half-angle inverse (eqs 1-4), omega from eqs (5)-(6), alpha from
    eqs (7)-(8) (:mod:`scaralab.kinematics.paper`), with ``printed=True`` exactly as
    printed (errors included).  Points where a formula is undefined are NaN (no
    error is raised: the printed formulas fail at many points).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (joint limits are not checked).
    tip : TipTrajectory
        Tip history, ``n`` samples.
    branch : {"elbow-down", "elbow-up"}
        Branch of the half-angle inverse (sign pair of eqs (1), (2)).
    printed : bool
        Use the equations as printed instead of corrected.

    Returns
    -------
    dict
        A mapping with the keys of :meth:`JointTrajectory.to_dict` (``t_s``,
        ``theta1_rad``, ``theta2_rad``, ``omega1_rad_s``, ``omega2_rad_s``,
        ``alpha1_rad_s2``, ``alpha2_rad_s2``: lists of length n) plus ``label`` and
        ``branch``, ready to overlay on Figs 9-11 (``overlays=[(label, it)]``).
    """
    sol = pk.inverse(robot, tip.x, tip.y, branch, printed=printed, check_limits=False, raise_on_invalid=False)
    t1 = np.unwrap(np.where(np.isfinite(sol.theta1), sol.theta1, 0.0))
    t2 = np.unwrap(np.where(np.isfinite(sol.theta2), sol.theta2, 0.0))
    bad = ~(np.isfinite(sol.theta1) & np.isfinite(sol.theta2))
    t1 = np.where(bad, np.nan, t1)
    t2 = np.where(bad, np.nan, t2)
    w1, w2 = pk.joint_rates(robot, t1, t2, tip.vx, tip.vy, printed)
    a1, a2 = pk.joint_accelerations(robot, t1, t2, w1, w2, tip.ax, tip.ay, printed)

    def clean(v: np.ndarray) -> list:
        return np.where(np.isfinite(v), v, np.nan).tolist()

    return {
        "label": f"eqs (1)-(8) of [1] {'as printed' if printed else 'corrected'}",
        "branch": branch,
        "t_s": tip.t.tolist(),
        "theta1_rad": clean(t1),
        "theta2_rad": clean(t2),
        "omega1_rad_s": clean(w1),
        "omega2_rad_s": clean(w2),
        "alpha1_rad_s2": clean(a1),
        "alpha2_rad_s2": clean(a2),
    }
