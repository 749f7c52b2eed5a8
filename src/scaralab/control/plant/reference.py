"""The joint-space reference of a simulated move and its one interpolation.

:class:`JointReference` (q_ref, q_ref', q_ref'' [rad, rad/s, rad/s^2] on a uniform time grid),
:class:`ReferenceTable` (the linear interpolation every simulation, the preview controller and the
move measures use) and :func:`feedforward_torque` (the servo's τ_ff, :data:`FEEDFORWARDS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.rigid_arm import coriolis_vector, mass_matrix

__all__ = ["FEEDFORWARDS", "JointReference", "ReferenceTable", "feedforward_torque"]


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


def _reference_rows(robot: Any, ref: JointReference, feedforward: str, servo: bool) -> np.ndarray:
    ff = feedforward_torque(robot, ref, feedforward) if servo else np.zeros_like(ref.q)
    return np.hstack([ref.q, ref.dq, ff])
