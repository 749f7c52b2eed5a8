"""Shared pieces of the MuJoCo verification: tolerances, error measures, our reference systems.

The tolerances and their justification are explained in :mod:`scaralab.verify.suite`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.models.registry import ModelOptions, build_system
from scaralab.outputs.serialize import frozen_arrays

__all__ = ["TOLERANCES", "JUSTIFY", "Checked", "ErrorMeasure", "error_measure", "full_mass_matrix", "our_system"]

TOLERANCES = {
    "kinematics": 1e-9,
    "mass_matrix": 1e-9,
    "linearised": 1e-5,
    "simulated": 1e-2,
}

JUSTIFY = {
    "kinematics": "round-off: both sides evaluate the same closed-form kinematics in float64",
    "mass_matrix": "round-off (and the <= 1e-11 token regularisation of the MJCF)",
    "linearised": "central differences, h = 1e-6: O(h^2) truncation + O(eps/h) cancellation",
    "simulated": "RK4 integration, FFT peak interpolation, residual transient, finite amplitude",
}


class Checked:
    """What every comparison of the suite shares: ``errors``, one :class:`ErrorMeasure` per compared quantity,
    and the verdict on them (a mixin of the comparison dataclasses)."""

    @property
    def passed(self) -> bool:
        """All rows within tolerance."""
        return all(e.passed for e in self.errors)

    def verdict(self) -> dict:
        """The JSON entries ``errors`` (each row's :meth:`ErrorMeasure.to_dict`) and ``passed``."""
        return {"errors": [e.to_dict() for e in self.errors], "passed": self.passed}


@dataclass(frozen=True)
@frozen_arrays
class ErrorMeasure:
    """One row of the verification table.

    Attributes
    ----------
    quantity : str
        What is compared, e.g. ``"tool-point velocity"``.
    unit : str
        Unit of ``max_abs_error``.
    max_abs_error : float
        max |ours - MuJoCo| [unit].
    max_rel_error : float
        The relative error the tolerance applies to (see :func:`error_measure`).
    tolerance : float
        Bound on ``max_rel_error``.
    justification : str
        Why the tolerance is what it is.
    """

    quantity: str
    unit: str
    max_abs_error: float
    max_rel_error: float
    tolerance: float
    justification: str = ""

    @property
    def passed(self) -> bool:
        """Whether ``max_rel_error <= tolerance`` (NaN fails)."""
        return bool(self.max_rel_error <= self.tolerance)

    def to_dict(self) -> dict:
        """JSON-ready row."""
        return {
            "quantity": self.quantity,
            "unit": self.unit,
            "max_abs_error": float(self.max_abs_error),
            "max_rel_error": float(self.max_rel_error),
            "tolerance": float(self.tolerance),
            "passed": self.passed,
            "justification": self.justification,
        }


def error_measure(
    quantity: str, unit: str, ours: Any, theirs: Any, kind: str, *, elementwise: bool = False
) -> ErrorMeasure:
    """Error of ``theirs`` against ``ours`` with the tolerance of ``kind`` (a :data:`TOLERANCES` key).

    The relative error is max |ours - theirs| / max |ours| (peak-normalised, robust
    at zero crossings), or with ``elementwise`` the largest |ours - theirs| / |ours|.

    Parameters
    ----------
    quantity : str
        What is compared, e.g. ``"tool-point velocity"``.
    unit : str
        Unit of both arrays, e.g. ``"m/s"``.
    ours, theirs : array_like [unit], same shape (...)
        Our values and MuJoCo's.
    kind : {"kinematics", "mass_matrix", "linearised", "simulated"}
        The :data:`TOLERANCES` (and :data:`JUSTIFY`) entry to apply.
    elementwise : bool
        Relative error per element instead of against the peak of ``ours``.

    Returns
    -------
    ErrorMeasure
        ``max_abs_error`` [unit], ``max_rel_error`` [-], the tolerance and its
        justification.

    Examples
    --------
    >>> e = error_measure("x", "m", [1.0, 2.0], [1.0, 2.0 + 1e-12], "kinematics")
    >>> e.passed, e.max_abs_error < 2e-12
    (True, True)
    """
    ours = np.asarray(ours, dtype=float)
    theirs = np.asarray(theirs, dtype=float)
    err = np.abs(ours - theirs)
    abs_err = float(np.max(err)) if err.size else 0.0
    if elementwise:
        rel = float(np.max(err / np.abs(ours)))
    else:
        peak = float(np.max(np.abs(ours)))
        rel = abs_err / peak if peak > 0 else abs_err
    return ErrorMeasure(quantity, unit, abs_err, rel, TOLERANCES[kind], JUSTIFY[kind])


def full_mass_matrix(m: Any, d: Any) -> np.ndarray:
    """MuJoCo's dense mass matrix from ``mj_fullM``.

    Parameters
    ----------
    m : mujoco.MjModel
        The compiled model.
    d : mujoco.MjData
        Its data; ``d.qM`` must be current (after ``mj_forward`` or ``mj_crb``).

    Returns
    -------
    ndarray [kg m^2 for hinges, kg for slides], shape (nv, nv)
        The joint-space mass matrix in MuJoCo's coordinates.
    """
    import mujoco  # local: heavy (mujoco)

    out = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, out)
    return out


def our_system(robot: Any, model: str, q1: float = 0.0, q2: float = 0.0) -> Any:
    """Our :class:`~scaralab.models.linear_system.LinearSystem` of ``model`` at a pose.

    Parameters
    ----------
    robot : Scara
        The robot.
    model : str
        A name of :data:`scaralab.models.registry.MODELS`.
    q1, q2 : float [rad]
        The pose (used by the flexible-joint models).

    Returns
    -------
    LinearSystem
        From :func:`scaralab.models.registry.build_system`.
    """
    return build_system(robot, model, ModelOptions(q1=q1, q2=q2))
