"""The flexible-link systems about a pose (the builders of :data:`scaralab.models.registry.MODELS`) and their modes.

:func:`pose_model` (one mesh and one reduction for many poses, cached), :func:`flexible_link_system` and
:func:`flexible_link_4dof_system` (the registry's builders), :func:`common_systems` (one mesh for a
parameter study) and :func:`flexible_link_modes` (the converged modes with their energy participation).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.flexible_joint import pose_angles
from scaralab.models.flexible_link.beam import PARTICIPATION_NAMES, FlexibleArmModel, _check_model, build_model
from scaralab.models.flexible_link.convergence import START_ELEMENTS, ConvergenceRecord, reduced_converged_model
from scaralab.models.linear_system import LinearSystem
from scaralab.outputs.serialize import csv_text, frozen_arrays
from scaralab.outputs.plottable import Plottable

__all__ = [
    "REFERENCE_Q2",
    "pose_model",
    "common_systems",
    "flexible_link_system",
    "flexible_link_4dof_system",
    "FlexibleLinkModes",
    "flexible_link_modes",
]

#: Short names of the parts in tables.
_SHORT_NAMES = {
    "link1_bending": "link 1",
    "link2_bending": "link 2",
    "quill_bending": "quill",
    "joint_torsion": "joints",
    "servo": "servo",
    "rigid-body": "rigid body",
}


#: elbow angles [rad] at which the pose model converges: stretched, right angle, folded
REFERENCE_Q2 = (0.0, 0.5 * math.pi, math.pi)


@functools.lru_cache(maxsize=16)
def _pose_model_cached(robot: Any, model: str, z: float) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    lo, hi = robot.limits.q2
    ref = [q for q in REFERENCE_Q2 if lo <= q <= hi] or [0.5 * (lo + hi)]
    return reduced_converged_model(robot, model, np.array(ref), z)


def pose_model(robot: Any, model: str = "flexible-link", z: float = 0.0) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The model used over many poses: one mesh and one reduction, converged at q2 = 0, 90 and 180 deg
    (those within the limits).  Cached per (robot, model, z): the pose maps call it repeatedly.

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives, limits.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The reduced model (:func:`reduced_converged_model` at the reference elbow angles).
    record : ConvergenceRecord
        Its convergence record.

    Raises
    ------
    ConfigError
        For a model that is not a flexible-link one, or data the model cannot represent.
    """
    _check_model(model)
    return _pose_model_cached(robot, model, float(z))


def _options(options: Any) -> tuple[float, float, float]:
    q1, q2 = pose_angles(options)
    z = float(getattr(options, "z", 0.0))
    return q1, q2, z


def flexible_link_system(robot: Any, options: Any) -> LinearSystem:
    """The flexible-link arm (motors held) linearised about the pose of ``options``, on the converged mesh.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    options : ModelOptions
        ``q1``, ``q2`` [rad] and ``z`` [m] (quill position, free length -z).

    Returns
    -------
    LinearSystem
        The Craig–Bampton model of the converged mesh (:func:`reduced_converged_model`):
        coordinates q1_link, q2_link, then per flexible beam (link1, link2, quill_along,
        quill_across) its tip deflection [m] and slope [rad] and its fixed-interface modal
        coordinates eta [m]; ``tip_matrix`` (2, n) includes the bending of links and quill;
        ``metadata``: ``convergence`` (the :class:`ConvergenceRecord`), ``converged_modes``
        (N: only the lowest N frequencies are converged), ``flexible_arm``, ``stiffness_parts``.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> sys = flexible_link_system(Scara.paper(), ModelOptions(q2=0.5))   # no bending data: rigid links
    >>> sys.dof_names
    ('q1_link', 'q2_link')
    """
    return _system(robot, options, "flexible-link")


def flexible_link_4dof_system(robot: Any, options: Any) -> LinearSystem:
    """The flexible-link arm with two-inertia drives under PD servo about the pose of ``options``.

    As :func:`flexible_link_system` with the motor coordinates q1_motor, q2_motor
    (third and fourth), as ``flexible-joint-4dof`` is to ``flexible-joint``.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend, and ``drives``
        (rotor inertia, servo gains kp, kd).
    options : ModelOptions
        ``q1``, ``q2`` [rad] and ``z`` [m] (quill position, free length -z).

    Returns
    -------
    LinearSystem
        As :func:`flexible_link_system`, coordinates q1_link, q2_link, q1_motor, q2_motor, then the
        beam coordinates; ``joint_torque_matrix`` maps the link-side motor torques.
    """
    return _system(robot, options, "flexible-link-4dof")


def _system(robot: Any, options: Any, model: str) -> LinearSystem:
    q1, q2, z = _options(options)
    arm, rec = reduced_converged_model(robot, model, q2, z)
    sys = arm.system(q1, q2)
    sys.metadata["convergence"] = rec
    return sys


def common_systems(robots: list, model: str, options: Any) -> list[LinearSystem]:
    """The systems of several robots (a parameter study) on one mesh and one reduction, so that their
    coordinates line up: the finest mesh and the most modes per beam any of them needs by the rules
    (finer and more only tighten the convergence of each).

    Parameters
    ----------
    robots : list of Scara
        With the same flexible links and quill (a study varies values, not which parts bend).
    model : {"flexible-link", "flexible-link-4dof"}
    options : ModelOptions
        The pose q1, q2 [rad] and z [m].

    Raises
    ------
    ConfigError
        If the robots do not bend the same parts (their coordinates differ).
    """
    q1, q2, z = _options(options)
    recs = [reduced_converged_model(r, model, q2, z)[1] for r in robots]
    n_el = max(max(rec.n_elements[-1] for rec in recs), START_ELEMENTS)
    cb = max(rec.cb_modes or 0 for rec in recs)
    out = []
    for robot, rec in zip(robots, recs):
        arm = build_model(robot, model, n_el, z)
        if arm.n_elements:
            arm = arm.reduce(min(cb, 2 * n_el - 2))
        sys = arm.system(q1, q2)
        sys.metadata["convergence"] = replace(rec, cb_modes=arm.cb_modes)
        out.append(sys)
    if len({s.dof_names for s in out}) > 1:
        raise ConfigError(
            "bending_stiffness: a parameter study needs the same links and quill flexible at every "
            "value (the coordinates differ)"
        )
    return out


# -- participation and results --------------------------------------------------------------


def _participation(parts: dict, phi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Strain-energy fractions per mode, shape (..., n_modes, len(PARTICIPATION_NAMES)); NaN for rigid modes."""
    e = np.stack([np.einsum("...im,ij,...jm->...m", phi, parts[nm], phi) for nm in PARTICIPATION_NAMES], axis=-1)
    tot = e.sum(axis=-1, keepdims=True)
    rigid = (lam <= 1e-12 * max(float(np.max(lam)), 1e-300))[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(rigid | ~(tot > 0), np.nan, e / np.where(tot > 0, tot, 1.0))
    return np.clip(out, 0.0, 1.0)


@dataclass(frozen=True)
@frozen_arrays
class FlexibleLinkModes(Plottable):
    """The converged modes of a flexible-link system with their energy participation.

    Attributes
    ----------
    natural_frequencies_hz : ndarray, shape (N,)
        The lowest N frequencies, converged by the rule (module docstring).
    all_frequencies_hz : ndarray, shape (n,)
        Every frequency of the finite-element model (the higher ones not converged).
    participation : ndarray, shape (N, 5)
        Strain-energy fractions per mode, columns :data:`PARTICIPATION_NAMES` (sum 1; NaN for a rigid-body mode).
    mode_shapes : ndarray, shape (n, N)
        Mass-normalised mode shapes (columns, one per mode).
    tip_shapes : ndarray, shape (2, N)
        Tool-point motion of each shape [m].
    convergence : ConvergenceRecord or None
    system : LinearSystem

    See Also
    --------
    scaralab.plotting.flexible_link.plot_deformed_modes
        ``plot(ax=None, modes=None)``: the deformed arm of each mode.
    """

    natural_frequencies_hz: np.ndarray
    all_frequencies_hz: np.ndarray
    participation: np.ndarray
    mode_shapes: np.ndarray
    tip_shapes: np.ndarray
    convergence: Any
    system: LinearSystem

    def dominant(self) -> list[str]:
        """The largest participation of each mode, by name."""
        out = []
        for row in self.participation:
            out.append("rigid-body" if not np.all(np.isfinite(row)) else PARTICIPATION_NAMES[int(np.argmax(row))])
        return out

    def table(self) -> tuple[list[str], list[list]]:
        """The converged modes as a table: mode, f [Hz], the participation [%] of each part, the dominant part.

        Returns
        -------
        header : list of str
            ``mode``, ``f [Hz]``, ``link1``, ``link2``, ``quill``, ``joints`` (and ``servo`` for the 4-DOF
            model), ``dominant``.
        rows : list of list
            One row per converged mode; participations as text to 0.1 %.
        """
        cols = [nm for nm in PARTICIPATION_NAMES if nm != "servo" or self.system.metadata["model"].endswith("4dof")]
        header = ["mode", "f [Hz]", *[_SHORT_NAMES[nm].replace(" ", "") for nm in cols], "dominant"]
        dom = [_SHORT_NAMES[d] for d in self.dominant()]
        rows = [
            [
                j + 1,
                float(self.natural_frequencies_hz[j]),
                *[f"{100 * self.participation[j, PARTICIPATION_NAMES.index(nm)]:.1f}" for nm in cols],
                dom[j],
            ]
            for j in range(self.natural_frequencies_hz.size)
        ]
        return header, rows

    def to_csv(self) -> str:
        """:meth:`table` as CSV text (:func:`scaralab.outputs.serialize.csv_text`)."""
        return csv_text(*self.table())

    def to_dict(self) -> dict:
        """JSON-ready data (fractions keyed by participation name)."""
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "converged_modes": int(self.natural_frequencies_hz.size),
            "fe_natural_frequencies_hz": self.all_frequencies_hz,
            "participation": {nm: self.participation[:, i] for i, nm in enumerate(PARTICIPATION_NAMES)},
            "dominant": self.dominant(),
            "tip_mode_shapes_m": self.tip_shapes,
            "convergence": None if self.convergence is None else self.convergence.to_dict(),
            "n_elements_per_beam": self.system.metadata.get("n_elements"),
            "quill_free_length_m": self.system.metadata.get("quill_free_length_m"),
        }


def flexible_link_modes(system: LinearSystem, n_modes: int | None = None) -> FlexibleLinkModes:
    """Converged modes and their link / quill / joint participation of a flexible-link system.

    Parameters
    ----------
    system : LinearSystem
        Built by :func:`flexible_link_system` (or ``FlexibleArmModel.system``).
    n_modes : int, optional
        How many modes (default: the N the convergence rule checked).

    Raises
    ------
    ConfigError
        For a system that is not a flexible-link one.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm = system.metadata.get("flexible_arm")
    if arm is None:
        raise ConfigError(f"model: participation needs a flexible-link system (got {system.name!r})")
    nm = arm.n_check if n_modes is None else int(n_modes)
    nm = max(1, min(nm, system.n))
    lam, phi = eigh(system.stiffness_matrix, system.mass_matrix)
    lam = np.where(np.abs(lam) < 1e-12 * max(1.0, np.abs(lam).max()), 0.0, lam)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    part = _participation(arm.stiffness_parts, phi[:, :nm], lam[:nm])
    tip = system.tip_matrix @ phi[:, :nm]
    return FlexibleLinkModes(f[:nm], f, part, phi[:, :nm], tip, system.metadata.get("convergence"), system)
