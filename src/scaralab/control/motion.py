"""Jerk-limited, time-optimal point-to-point motion, as industrial motion controllers plan it.

A move between two states of ``n`` axes (joint angles [rad] or tool coordinates [m]) under per-axis
limits on velocity, acceleration and jerk.  The profile solver is Ruckig [1]_ (the ``ruckig`` package,
its community version: state-to-state motion, time-optimal for these limits, all axes synchronised to
the slowest one).  Ruckig's intermediate waypoints need its cloud API, which a machine without network
cannot reach, so a path through several points (the standard cycle's arch) is planned as a chain of
state-to-state segments, each ending at the velocity the next one starts with (``end_velocity``).

What this module adds to Ruckig: validation that names the parameter, the profile as frozen arrays
(seven phases per axis: durations, jerks and the state at each phase boundary), and vectorised sampling
of position, velocity, acceleration and jerk at any array of times (no Python loop over samples), plus
the closed-form rest-to-rest minimum time of one axis, against which the solver is tested.

References
----------
.. [1] L. Berscheid and T. Kröger, "Jerk-limited Real-time Trajectory Generation with Arbitrary Target
   States", Robotics: Science and Systems, 2021.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import ruckig

from scaralab.errors import ConfigError
from scaralab.outputs.serialize import frozen_arrays

__all__ = ["MotionLimits", "MotionProfile", "plan_point_to_point", "rest_to_rest_time"]

#: number of phases of a jerk-limited profile (jerk up, constant acceleration, jerk down, cruise, ...)
PHASES = 7


def _axis_vector(name: str, value: Any, n: int | None = None, *, positive: bool = False) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a number or a list of numbers (got {value!r})") from None
    if arr.ndim != 1:
        raise ConfigError(f"{name}: must be a list of numbers, one per axis (got shape {arr.shape})")
    if n is not None and arr.size == 1 and n > 1:
        arr = np.repeat(arr, n)
    if n is not None and arr.size != n:
        raise ConfigError(f"{name}: must have {n} values, one per axis (got {arr.size})")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: must be finite (got {arr.tolist()})")
    if positive and not np.all(arr > 0.0):
        raise ConfigError(f"{name}: must be > 0 (got {arr.tolist()})")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
@frozen_arrays
class MotionLimits:
    """Per-axis kinematic limits of a move.

    Parameters
    ----------
    velocity : array_like, shape (n,)
        Largest speed of each axis [rad/s or m/s].
    acceleration : array_like, shape (n,)
        Largest acceleration of each axis [rad/s² or m/s²].
    jerk : array_like, shape (n,)
        Largest jerk of each axis [rad/s³ or m/s³].

    Raises
    ------
    ConfigError
        A limit that is not finite and positive, or lists of different lengths.

    Examples
    --------
    >>> MotionLimits(velocity=[6.0, 8.0], acceleration=[40.0, 60.0], jerk=[800.0, 1200.0]).n_axes
    2
    """

    velocity: Any
    acceleration: Any
    jerk: Any

    def __post_init__(self) -> None:
        v = _axis_vector("velocity", self.velocity, positive=True)
        object.__setattr__(self, "velocity", v)
        object.__setattr__(self, "acceleration", _axis_vector("acceleration", self.acceleration, v.size, positive=True))
        object.__setattr__(self, "jerk", _axis_vector("jerk", self.jerk, v.size, positive=True))

    @property
    def n_axes(self) -> int:
        """Number of axes."""
        return int(self.velocity.size)

    def scaled(self, factor: float) -> "MotionLimits":
        """The limits of the same move run ``factor`` times faster in time.

        Parameters
        ----------
        factor : float
            Time scale (> 0): velocity × factor, acceleration × factor², jerk × factor³, so the planned
            path is the same and its duration is divided by ``factor``.

        Returns
        -------
        MotionLimits
        """
        f = float(factor)
        if not (math.isfinite(f) and f > 0.0):
            raise ConfigError(f"factor: must be finite and > 0 (got {factor!r})")
        return MotionLimits(velocity=self.velocity * f, acceleration=self.acceleration * f**2, jerk=self.jerk * f**3)


@dataclass(frozen=True)
@frozen_arrays
class MotionProfile:
    """A planned jerk-limited move: seven phases per axis, sampled on demand.

    Parameters
    ----------
    duration_s : float
        Duration of the move [s] (every axis ends at the same time).
    phase_durations_s : ndarray, shape (n, 7)
        Duration of each phase of each axis [s]; the rows sum to ``duration_s``.
    phase_jerk : ndarray, shape (n, 7)
        Constant jerk of each phase [unit/s³].
    boundary_position, boundary_velocity, boundary_acceleration : ndarray, shape (n, 8)
        State of each axis at the start of each phase and at the end of the move [unit, unit/s, unit/s²].
    limits : MotionLimits
        The limits the move was planned for.
    """

    duration_s: float
    phase_durations_s: np.ndarray
    phase_jerk: np.ndarray
    boundary_position: np.ndarray
    boundary_velocity: np.ndarray
    boundary_acceleration: np.ndarray
    limits: MotionLimits

    def __post_init__(self) -> None:
        for name in (
            "phase_durations_s",
            "phase_jerk",
            "boundary_position",
            "boundary_velocity",
            "boundary_acceleration",
        ):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_axes(self) -> int:
        """Number of axes."""
        return int(self.phase_jerk.shape[0])

    @property
    def start(self) -> np.ndarray:
        """Start position of each axis, shape (n,)."""
        return self.boundary_position[:, 0]

    @property
    def end(self) -> np.ndarray:
        """End position of each axis, shape (n,)."""
        return self.boundary_position[:, -1]

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk of every axis at the times ``t``.

        Parameters
        ----------
        t : float or array_like [s], shape (...)
            Times from the start of the move; before 0 the start state holds, after ``duration_s`` the
            end state (at rest or moving on at the end velocity).

        Returns
        -------
        position, velocity, acceleration, jerk : ndarray, shape (..., n)
            [unit], [unit/s], [unit/s²], [unit/s³].
        """
        t = np.asarray(t, dtype=float)
        flat = t.reshape(-1)
        n = self.n_axes
        starts = np.concatenate([np.zeros((n, 1)), np.cumsum(self.phase_durations_s, axis=1)], axis=1)  # (n, 8)
        pos = np.empty((flat.size, n))
        vel = np.empty_like(pos)
        acc = np.empty_like(pos)
        jerk = np.empty_like(pos)
        for axis in range(n):  # n is 1-4 axes; the samples are vectorised
            tt = np.clip(flat, 0.0, starts[axis, -1])
            k = np.clip(np.searchsorted(starts[axis], tt, side="right") - 1, 0, PHASES - 1)
            tau = tt - starts[axis, k]
            j = self.phase_jerk[axis, k]
            a0 = self.boundary_acceleration[axis, k]
            v0 = self.boundary_velocity[axis, k]
            p0 = self.boundary_position[axis, k]
            pos[:, axis] = p0 + tau * (v0 + tau * (a0 / 2.0 + tau * j / 6.0))
            vel[:, axis] = v0 + tau * (a0 + tau * j / 2.0)
            acc[:, axis] = a0 + tau * j
            jerk[:, axis] = np.where((flat >= 0.0) & (flat < starts[axis, -1]), j, 0.0)
            after = flat > starts[axis, -1]
            if np.any(after):  # constant end velocity beyond the move (zero for a stop)
                pos[after, axis] += self.boundary_velocity[axis, -1] * (flat[after] - starts[axis, -1])
        shape = t.shape + (n,)
        return pos.reshape(shape), vel.reshape(shape), acc.reshape(shape), jerk.reshape(shape)

    def peaks(self) -> dict[str, np.ndarray]:
        """Largest |velocity| and |acceleration| of each axis over the move.

        Returns
        -------
        dict
            ``velocity`` and ``acceleration``, each shape (n,) [unit/s], [unit/s²]: the extremes are at
            phase boundaries or where the acceleration crosses zero, so they are exact.
        """
        vel = np.abs(self.boundary_velocity)
        # |v| peaks where a = 0 inside a phase: a0 + j tau = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            tau = -self.boundary_acceleration[:, :-1] / self.phase_jerk
        inside = np.isfinite(tau) & (tau > 0) & (tau < self.phase_durations_s)
        tau = np.where(inside, tau, 0.0)
        v_in = self.boundary_velocity[:, :-1] + tau * (self.boundary_acceleration[:, :-1] + tau * self.phase_jerk / 2)
        vmax = np.maximum(vel.max(axis=1), np.abs(np.where(inside, v_in, 0.0)).max(axis=1))
        return {"velocity": vmax, "acceleration": np.abs(self.boundary_acceleration).max(axis=1)}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary with unit-suffixed keys (units of the axes: ``axis_unit``-free SI)."""
        pk = self.peaks()
        return {
            "duration_s": self.duration_s,
            "start": self.start.tolist(),
            "end": self.end.tolist(),
            "peak_velocity": pk["velocity"].tolist(),
            "peak_acceleration": pk["acceleration"].tolist(),
            "max_velocity": self.limits.velocity.tolist(),
            "max_acceleration": self.limits.acceleration.tolist(),
            "max_jerk": self.limits.jerk.tolist(),
        }


def plan_point_to_point(
    start: Any,
    end: Any,
    limits: MotionLimits,
    *,
    start_velocity: Any = 0.0,
    end_velocity: Any = 0.0,
    synchronize: bool = True,
) -> MotionProfile:
    """Time-optimal jerk-limited move from ``start`` to ``end`` (Ruckig, state to state).

    Parameters
    ----------
    start, end : array_like, shape (n,)
        Start and end positions of the axes [rad or m].
    limits : MotionLimits
        Velocity, acceleration and jerk limits of the axes.
    start_velocity, end_velocity : array_like, shape (n,), optional
        Velocities at the start and at the end [rad/s or m/s] (0: rest to rest); used to chain segments
        of a path without stopping.  Each must be within ``limits.velocity``.
    synchronize : bool, optional
        True (the default): every axis ends at the same time, that of the slowest axis (what a controller
        does for a coordinated PTP move); False: every axis moves in its own minimum time.

    Returns
    -------
    MotionProfile

    Raises
    ------
    ConfigError
        Non-finite positions, a velocity beyond its limit, or a move Ruckig cannot plan.

    Examples
    --------
    >>> lim = MotionLimits(velocity=[10.0], acceleration=[5.0], jerk=[50.0])
    >>> round(plan_point_to_point([0.0], [1.0], lim).duration_s, 12)
    1.0
    """
    n = limits.n_axes
    p0 = _axis_vector("start", start, n)
    p1 = _axis_vector("end", end, n)
    v0 = _axis_vector("start_velocity", start_velocity, n)
    v1 = _axis_vector("end_velocity", end_velocity, n)
    for name, v in (("start_velocity", v0), ("end_velocity", v1)):
        if np.any(np.abs(v) > limits.velocity * (1 + 1e-12)):
            raise ConfigError(
                f"{name}: must be within the velocity limits {limits.velocity.tolist()} (got {v.tolist()})"
            )
    inp = ruckig.InputParameter(n)
    inp.current_position = p0.tolist()
    inp.current_velocity = v0.tolist()
    inp.current_acceleration = [0.0] * n
    inp.target_position = p1.tolist()
    inp.target_velocity = v1.tolist()
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    if not synchronize:
        inp.synchronization = ruckig.Synchronization.No
    traj = ruckig.Trajectory(n)
    result = ruckig.Ruckig(n).calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise ConfigError(f"move: Ruckig could not plan it ({result.name})")
    profiles = traj.profiles[0]
    if any(p.brake.duration > 0.0 or p.accel.duration > 0.0 for p in profiles):
        raise ConfigError("start_velocity: the start state needs a braking pre-phase (outside the limits)")
    return MotionProfile(
        duration_s=float(traj.duration),
        phase_durations_s=[list(p.t) for p in profiles],
        phase_jerk=[list(p.j) for p in profiles],
        boundary_position=[list(p.p) for p in profiles],
        boundary_velocity=[list(p.v) for p in profiles],
        boundary_acceleration=[list(p.a) for p in profiles],
        limits=limits,
    )


def rest_to_rest_time(distance: Any, velocity: Any, acceleration: Any, jerk: Any) -> np.ndarray:
    """Closed-form minimum time of a jerk-limited rest-to-rest move of one axis.

    The symmetric seven-phase profile: the acceleration phase reaching the peak speed v lasts
    ``v/a + a/j`` when ``v >= a²/j`` (the acceleration limit is reached) and ``2 sqrt(v/j)`` otherwise,
    and covers ``v T_acc / 2``; the move is ``T = T_acc(v) + |d| / v`` with ``v`` the velocity limit if
    the distance allows a cruise, else the peak speed that covers exactly ``|d|`` without one.

    Parameters
    ----------
    distance : float or array_like [unit], shape (...)
        Signed distance of the move.
    velocity, acceleration, jerk : float or array_like, broadcastable with ``distance``
        Limits [unit/s], [unit/s²], [unit/s³], > 0.

    Returns
    -------
    ndarray, shape (...)
        Minimum duration [s] (0 for a zero distance).

    Examples
    --------
    >>> float(rest_to_rest_time(1.0, 10.0, 5.0, 50.0))
    1.0
    """
    d = np.abs(np.asarray(distance, dtype=float))
    v, a, j = (np.asarray(x, dtype=float) for x in (velocity, acceleration, jerk))
    if np.any(~(v > 0)) or np.any(~(a > 0)) or np.any(~(j > 0)):
        raise ConfigError("velocity, acceleration, jerk: must be > 0")

    def t_acc(vp):
        return np.where(vp >= a * a / j, vp / a + a / j, 2.0 * np.sqrt(vp / j))

    cruise = d >= v * t_acc(v)
    # without cruise: the peak speed covering d; first assume the acceleration limit is reached
    vp_a = 0.5 * a * (-a / j + np.sqrt((a / j) ** 2 + 4.0 * d / a))
    vp_j = np.cbrt(d * np.sqrt(j) / 2.0) ** 2
    vp = np.where(vp_a >= a * a / j, vp_a, vp_j)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cruise = t_acc(v) + d / v
        t_no = 2.0 * t_acc(vp)
    return np.where(d == 0.0, 0.0, np.where(cruise, t_cruise, t_no))
