"""Vibration models by name: each turns a robot (and a pose) into a :class:`LinearSystem`.

=======================  ===========================================================
name                     system
=======================  ===========================================================
``paper``                eqs (13)-(27) of [1]: the paper's energies, algebra corrected
                         (``printed=True`` reproduces eq. (27) as printed)
``pendulum``             the physically consistent vertical double pendulum of Table 1
``flexible-joint``       horizontal arm, rigid links on compliant joints, motors held (2 DOF)
``flexible-joint-4dof``  the same with two-inertia drives under PD servo (4 DOF)
``flexible-link``        the flexible-joint arm whose links and quill bend (beam finite
                         elements; links without ``bending_stiffness`` stay rigid)
``flexible-link-4dof``   the same with the two-inertia drives under PD servo
=======================  ===========================================================

Every analysis (modal, response, frf, sweep, resonance, random) takes the
system this module builds, so it works unchanged for every model.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from scaralab.errors import ConfigError

__all__ = ["ModelOptions", "MODELS", "build_system"]


@dataclass(frozen=True)
class ModelOptions:
    """Choices a model may use.

    Parameters
    ----------
    printed : bool
        Use the paper's printed equations instead of the corrected ones (paper model only).
    q1, q2 : float
        Joint angles of the pose to linearise about [rad] (flexible-joint and flexible-link models).
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (flexible-link models): 0 is the top,
        the quill retracted (zero free length); the quill's free length below link 2 is -z.
    """

    printed: bool = False
    q1: float = 0.0
    q2: float = 0.0
    z: float = 0.0


# name -> "module:function(robot, options) -> LinearSystem"
MODELS: dict[str, str] = {
    "paper": "scaralab.models.paper:paper_system",
    "pendulum": "scaralab.models.paper:pendulum_system",
    "flexible-joint": "scaralab.models.flexible_joint:flexible_joint_system",
    "flexible-joint-4dof": "scaralab.models.flexible_joint:flexible_joint_4dof_system",
    "flexible-link": "scaralab.models.flexible_link:flexible_link_system",
    "flexible-link-4dof": "scaralab.models.flexible_link:flexible_link_4dof_system",
}


def _model_names() -> list[str]:
    """The registered model names."""
    return list(MODELS)


def build_system(robot, model: str = "paper", options: ModelOptions | None = None):
    """The :class:`~scaralab.models.linear_system.LinearSystem` of ``model`` for ``robot``.

    Parameters
    ----------
    robot : Scara
        The robot (SI units).
    model : str
        One of :data:`MODELS`: ``"paper"``, ``"pendulum"``, ``"flexible-joint"``,
        ``"flexible-joint-4dof"``.
    options : ModelOptions, optional
        The printed flag and the pose (q1, q2) [rad]; default ``ModelOptions()``.

    Returns
    -------
    LinearSystem
        M [kg m^2], K [N m/rad], C [N m s/rad], shape (n, n), n = 2 or 4.

    Raises
    ------
    ConfigError
        For an unknown model name, or a robot or pose the model refuses.
    InvalidSystemError
        When the matrices are not a valid system (e.g. eq. (27) as printed).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> build_system(Scara.paper(), "pendulum").dof_names
    ('theta1', 'theta2')
    """
    if model not in MODELS:
        raise ConfigError(f"model: unknown model {model!r} (choose from {', '.join(MODELS) or 'none'})")
    mod, fn = MODELS[model].split(":")
    return getattr(importlib.import_module(mod), fn)(robot, options or ModelOptions())
