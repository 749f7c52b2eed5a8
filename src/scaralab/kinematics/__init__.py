"""Kinematics of the SCARA arm: where the tool is, and how fast it moves.

Modules: closed_form (FK, IK with status masks, Jacobian, rates; both angle conventions), paper (the paper's eqs (1)-(12),
printed and corrected), workspace (Figs 5-7: reachable region, manipulability, IK round trip), trajectory (tip paths
through IK, Figs 9-11) and time_laws (constant, trapezoidal, cubic, quintic, S-curve).

The public names below are importable from the wing itself (``from scaralab.kinematics import ...``); they are
resolved on first use, so importing the wing does not import its heavy dependencies.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "BRANCHES": "closed_form",
    "IKStatus": "closed_form",
    "IKSolution": "closed_form",
    "joint_to_absolute": "closed_form",
    "absolute_to_joint": "closed_form",
    "forward": "closed_form",
    "tool_pose": "closed_form",
    "inverse": "closed_form",
    "inverse_pose": "closed_form",
    "jacobian": "closed_form",
    "tip_velocity": "closed_form",
    "tip_acceleration": "closed_form",
    "joint_velocities": "closed_form",
    "joint_accelerations": "closed_form",
    "manipulability": "closed_form",
    "condition_number": "closed_form",
    "within_limits": "closed_form",
    "omega1": "paper",
    "omega2": "paper",
    "joint_rates": "paper",
    "alpha1": "paper",
    "alpha2": "paper",
    "link_accelerations": "paper",
    "TIME_LAWS": "time_laws",
    "TimeLaw": "time_laws",
    "time_law": "time_laws",
    "Line": "trajectory",
    "Arc": "trajectory",
    "TipTrajectory": "trajectory",
    "JointTrajectory": "trajectory",
    "sample": "trajectory",
    "line": "trajectory",
    "circle": "trajectory",
    "point_to_point": "trajectory",
    "pick_and_place": "trajectory",
    "standard_cycle": "trajectory",
    "to_joint": "trajectory",
    "ReachableRegion": "workspace",
    "DexterityMap": "workspace",
    "RoundTrip": "workspace",
    "WorkspaceAnalysis": "workspace",
    "reachable_region": "workspace",
    "dexterity_map": "workspace",
    "round_trip": "workspace",
    "analyse": "workspace",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
