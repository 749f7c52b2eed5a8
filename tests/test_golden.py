"""Tier-3 golden files: key numbers of the default (Table 1) robot, frozen.

A change here means a computed result changed. If the change is intended,
regenerate with ``make golden`` and review the diff of ``tests/golden/*.json``.
"""

import numpy as np

from scaralab.models import rigid_arm as dynamics

from scaralab.kinematics import closed_form as kinematics
from scaralab.robot import Scara

ROBOT = Scara.paper()
Q1 = np.radians([0.0, 30.0, 90.0, 135.0, -60.0])
Q2 = np.radians([0.0, 45.0, 90.0, 150.0, -120.0])


def test_golden_kinematics(golden):
    x, y = kinematics.forward(ROBOT, Q1, Q2)
    up = kinematics.inverse(ROBOT, x, y, "elbow-up")
    down = kinematics.inverse(ROBOT, x, y, "elbow-down")
    golden(
        "kinematics",
        {
            "x_m": x,
            "y_m": y,
            "ik_elbow_up_q1_rad": np.nan_to_num(up.q1, nan=-999.0),
            "ik_elbow_up_q2_rad": np.nan_to_num(up.q2, nan=-999.0),
            "ik_elbow_down_q1_rad": down.q1,
            "ik_elbow_down_q2_rad": down.q2,
            "status_up": up.status.tolist(),
            "status_down": down.status.tolist(),
            "jacobian": kinematics.jacobian(ROBOT, Q1, Q2),
            "condition_number": np.nan_to_num(kinematics.condition_number(ROBOT, Q1, Q2), posinf=-1.0),
        },
        rtol=1e-12,
        atol=1e-12,
    )


def test_golden_rigid_arm_mass_matrix(golden):
    golden("rigid_mass_matrix", {"q2_rad": Q2, "mass_matrix_kg_m2": dynamics.mass_matrix(ROBOT, Q2)}, rtol=1e-12)
