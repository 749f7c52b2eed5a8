"""Vibration suppression: the servo-driven arm in motion.

Modules: plant (the one nonlinear equation of motion of the servo-driven flexible-joint arm, single and batched), moves (point-to-point
moves and the standard cycle through IK, residual and settling measures), shapers (the ZV ... three-hump EI and SI family, multi-mode input shapers), scheduling (pose-scheduled shaping and its
controller table), batch (many moves at once), residual_map (every method over the workspace),
motion (time-optimal jerk-limited point-to-point profiles, by Ruckig), cycles (the standard cycle as an arch:
up, across, down and back), preview (LQ preview control), comparison (the methods side by side, robustness),
settling (when a move has settled for good, and the numerical resolution of its deviations) and policy (the
wing's defaults, named once).

The public names below are importable from the wing itself (``from scaralab.control import ...``); they are
resolved on first use, so importing the wing does not import its heavy dependencies.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "CyclePlan": "cycles",
    "DEFAULT_BLEND": "cycles",
    "plan_arch_cycle": "cycles",
    "standard_cycle_points": "cycles",
    "MotionLimits": "motion",
    "MotionProfile": "motion",
    "plan_point_to_point": "motion",
    "rest_to_rest_time": "motion",
    "METHODS": "comparison",
    "UNSTABLE_MM": "comparison",
    "RobustnessUnavailable": "comparison",
    "Comparison": "comparison",
    "compare_methods": "comparison",
    "scaled_stiffness": "comparison",
    "scaled_gains": "comparison",
    "with_payload": "comparison",
    "mode_sensitivity": "comparison",
    "ROBUSTNESS_PARAMETERS": "comparison",
    "dominant_mode": "comparison",
    "frequency_error_arm": "comparison",
    "TIME_LAWS": "moves",
    "CONTROLLERS": "moves",
    "ToolReference": "moves",
    "MoveResult": "moves",
    "point_to_point_reference": "moves",
    "standard_cycle_reference": "moves",
    "shape_reference": "moves",
    "joint_reference": "moves",
    "measure_move": "moves",
    "MoveOptions": "moves",
    "MovePlan": "moves",
    "plan_move": "moves",
    "run_moves": "moves",
    "run_move": "moves",
    "FEEDFORWARDS": "plant",
    "JointReference": "plant",
    "ServoSimulation": "plant",
    "linearised_servo_system": "plant",
    "servo_forcing": "plant",
    "feedforward_torque": "plant",
    "simulate": "plant",
    "simulate_batch": "plant",
    "ArmPlant": "plant",
    "total_energy": "plant",
    "ReferenceTable": "plant",
    "MAX_INTEGRATOR_STEPS": "plant",
    "fastest_pole": "plant",
    "check_integration_cost": "plant",
    "check_endpoint": "moves",
    "modal_envelope": "settling",
    "time_to_envelope": "settling",
    "tip_resolution": "settling",
    "DEFAULT_BAND_MM": "policy",
    "DEFAULT_SETTLE_WINDOW_S": "policy",
    "SETTLE_LIMIT_S": "policy",
    "PreviewDesign": "preview",
    "PreviewSimulation": "preview",
    "discretise": "preview",
    "plant_model": "preview",
    "design_preview": "preview",
    "observer_gain": "preview",
    "augmented_gains": "preview",
    "simulate_preview": "preview",
    "simulate_preview_nonlinear": "preview",
    "simulate_linear_pd": "preview",
    "SHAPERS": "shapers",
    "Shaper": "shapers",
    "Mode": "shapers",
    "SensitivityCurves": "shapers",
    "zv": "shapers",
    "zvd": "shapers",
    "ei": "shapers",
    "make_shaper": "shapers",
    "convolve": "shapers",
    "residual_vibration": "shapers",
    "shape_signal": "shapers",
    "closed_loop_modes": "shapers",
    "design_shaper": "shapers",
    "design_damping": "shapers",
    "EI_MAX_ZETA": "shapers",
    "sensitivity_curves": "shapers",
    "SHAPER_FAMILY": "shapers",
    "SCHEDULABLE": "shapers",
    "mzv": "shapers",
    "zvdd": "shapers",
    "ei2": "shapers",
    "ei3": "shapers",
    "si": "shapers",
    "shaper_of_type": "shapers",
    "shaper_figures": "shapers",
    "ShaperFigures": "shapers",
    "smoothing": "shapers",
    "band_below": "shapers",
    "ModeTable": "scheduling",
    "mode_table": "scheduling",
    "scheduled_reference": "scheduling",
    "ShaperSchedule": "scheduling",
    "shaper_schedule": "scheduling",
    "quantise": "scheduling",
    "simulate_moves": "batch",
    "residual_amplitudes": "batch",
    "BatchRun": "batch",
    "ResidualMap": "residual_map",
    "schedule_comparison": "residual_map",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
