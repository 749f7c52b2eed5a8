"""Analyses of a LinearSystem: modes, responses, parameter sweeps.

Modules: damping (the one damping rule: a model keeps its own, added damping by add/replace, the announced default),
validity (the small-motion range of the linear models and its flag),
modal (modal analysis, eqs (28)-(30)), pose_maps (modes over the workspace), tip_response (tip compliance and tip FRF),
time_response (free, harmonic, forced response, eqs (31)-(36)), frf (frequency response functions, Fig 12), frf_export (the complex FRF matrix, tool point or joint space, and its CSV/JSON/UFF 58 export), sweeps (parameter
sweeps), resonance (resonance check), random_vibration (PSD response) and identify (from measured FRFs to joint stiffness
and damping: readers, LSCF/LSFD, model updating, the virtual test).

The public names below are importable from the wing itself (``from scaralab.vibration import ...``); they are
resolved on first use, so importing the wing does not import its heavy dependencies.  The eigen solvers
every analysis here uses (one argument order (K, M)) are :mod:`scaralab.models.eigen`, below both wings.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "DEFAULT_DAMPING_RATIO": "damping",
    "DAMPING_RULE": "damping",
    "Damping": "damping",
    "apply_damping": "damping",
    "SMALL_ANGLE_BOUND_RAD": "validity",
    "LinearValidity": "validity",
    "linear_validity": "validity",
    "FrequencyResponse": "frf",
    "receptance": "frf",
    "frequency_response": "frf",
    "FRFMatrix": "frf_export",
    "frf_matrix": "frf_export",
    "ModalResult": "modal",
    "modal_analysis": "modal",
    "pose_frequencies_hz": "pose_maps",
    "PoseSweepResult": "pose_maps",
    "frequencies_vs_q2": "pose_maps",
    "WorstPose": "pose_maps",
    "worst_pose": "pose_maps",
    "ModalMapResult": "pose_maps",
    "first_frequency_map": "pose_maps",
    "PayloadStudyResult": "pose_maps",
    "frequencies_vs_payload": "pose_maps",
    "ForcePSD": "random_vibration",
    "white_noise": "random_vibration",
    "band_limited": "random_vibration",
    "RandomResponse": "random_vibration",
    "random_response": "random_vibration",
    "ResonanceResult": "resonance",
    "resonance_check": "resonance",
    "SweepResult": "sweeps",
    "GridResult": "sweeps",
    "parameter_sweep": "sweeps",
    "parameter_grid": "sweeps",
    "vary": "sweeps",
    "TimeResponse": "time_response",
    "free_response": "time_response",
    "harmonic_response": "time_response",
    "forced_response": "time_response",
    "reference_response": "time_response",
    "fixed_step_times": "time_response",
    "energy": "time_response",
    "pose_tip_frf": "tip_response",
    "TipModes": "tip_response",
    "tip_modes": "tip_response",
    "TipCompliance": "tip_response",
    "tip_compliance": "tip_response",
    "pose_tip_compliance": "tip_response",
    "TipFRF": "tip_response",
    "tip_frf": "tip_response",
    "load_manifest": "identify.measurement",
    "identify_pose": "identify.stage1",
    "update_model": "identify.updating",
    "IdentificationResult": "identify.updating",
    "simulate_test": "identify.simulate",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
