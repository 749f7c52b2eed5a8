"""From measurement to model: joint stiffness and damping from measured tool-point FRFs.

Modules: measurement (UFF 58 via pyuff, CSV FRFs and time histories, tap-test H1 with coherence, the manifest),
estimator (LSCF poles with a stability diagram, the automatic pole-selection rule, LSFD residues), stage1 (the
modal parameters of one pose), model (damped poles, tool-point residues and FRFs of the flexible-joint models),
updating (Stage 2: least-squares model updating across poses with parameter uncertainty) and simulate (the
virtual test).  See ``docs/identification.md``.

Example
-------
>>> import math
>>> from scaralab.robot import Scara
>>> from scaralab.vibration.identify import identify, simulate_test
>>> truth = Scara.paper().replace_path("joints.damping", (3.0, 1.0))
>>> test = simulate_test(truth, [(0.0, math.radians(q)) for q in (45, 90, 135)], noise_db=-40.0, seed=1)
>>> result = identify(truth.replace_path("joints.stiffness", (800.0, 1300.0)), test.poses)
>>> [round(k) for k in result.to_dict()["stiffness_n_m_rad"]]
[1000, 1000]
"""

from __future__ import annotations

from typing import Any, Sequence

from scaralab.vibration.identify.estimator import lscf_poles, lsfd_residues, select_poles
from scaralab.vibration.identify.measurement import (
    FRFMeasurement,
    MeasurementSet,
    PoseMeasurement,
    h1_estimate,
    load_manifest,
    read_csv_frf,
    read_csv_time,
    read_uff,
)
from scaralab.vibration.identify.simulate import simulate_test, write_virtual_test
from scaralab.vibration.identify.stage1 import PoseModes, identify_pose
from scaralab.vibration.identify.updating import DEFAULT_FIT, PARAMETERS, IdentificationResult, update_model

__all__ = [
    "FRFMeasurement",
    "PoseMeasurement",
    "MeasurementSet",
    "h1_estimate",
    "read_uff",
    "read_csv_frf",
    "read_csv_time",
    "load_manifest",
    "lscf_poles",
    "select_poles",
    "lsfd_residues",
    "PoseModes",
    "identify_pose",
    "PARAMETERS",
    "DEFAULT_FIT",
    "IdentificationResult",
    "update_model",
    "simulate_test",
    "write_virtual_test",
    "identify",
]


def identify(
    robot: Any,
    poses: Sequence[Any],
    model: str = "flexible-joint",
    fit: Sequence[str] | str | None = None,
    objective: str = "modes",
    manual_poles: dict[int, Sequence[float]] | None = None,
) -> IdentificationResult:
    """Both stages: modal parameters of every pose, then the model updated against all of them.

    Parameters
    ----------
    robot : Scara
        Start values (and every parameter not fitted).
    poses : sequence of PoseMeasurement
    model : {"flexible-joint", "flexible-joint-4dof"}
    fit : str or sequence of str, optional
        Parameters to fit (default k1, k2, c1, c2).
    objective : {"modes", "frf"}
    manual_poles : dict, optional
        Pose index (0-based) -> frequencies [Hz] chosen by hand.

    Returns
    -------
    IdentificationResult
    """
    manual_poles = manual_poles or {}
    stage1 = [identify_pose(p, manual_poles.get(i)) for i, p in enumerate(poses)]
    return update_model(robot, stage1, model=model, fit=fit, objective=objective)
