"""The arch cycle (up, across, down, and back) planned from jerk-limited pieces."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from scaralab.control.cycles import plan_arch_cycle, _standard_cycle_points
from scaralab.control.motion import MotionLimits, rest_to_rest_time
from scaralab.errors import ConfigError
from scaralab.kinematics import closed_form as kin
from scaralab.robot import Scara, load_robot

INDUSTRIAL = str(pathlib.Path(__file__).resolve().parents[1] / "data" / "industrial-600.toml")
JL = MotionLimits(velocity=[6.0, 8.0], acceleration=[40.0, 60.0], jerk=[800.0, 1200.0])
ZL = MotionLimits(velocity=[1.5], acceleration=[20.0], jerk=[400.0])


@pytest.fixture(params=["table1", "industrial"])
def robot(request):
    return Scara.paper() if request.param == "table1" else load_robot(INDUSTRIAL)


def test_unblended_cycle_is_the_sum_of_its_pieces(robot):
    plan = plan_arch_cycle(robot, JL, ZL, blend=1.0)
    t_z = float(rest_to_rest_time(0.025, 1.5, 20.0, 400.0))
    dq = np.abs(plan.q_end - plan.q_start)
    t_xy = max(float(rest_to_rest_time(d, v, a, j)) for d, v, a, j in zip(dq, JL.velocity, JL.acceleration, JL.jerk))
    assert plan.duration_s == pytest.approx(2 * (2 * t_z + t_xy), rel=1e-9)


def test_blending_saves_time_and_keeps_the_clearance(robot):
    plain = plan_arch_cycle(robot, JL, ZL, blend=1.0)
    blended = plan_arch_cycle(robot, JL, ZL, blend=0.6)
    assert blended.duration_s < plain.duration_s
    t = np.linspace(0.0, blended.duration_s, 20001)
    s = blended.sample(t)
    moving = np.linalg.norm(s["dq"], axis=1) > 1e-9
    assert s["z"][moving].min() >= 0.6 * 0.025 - 1e-6
    np.testing.assert_allclose(s["q"][-1], blended.q_start, atol=1e-12)
    assert s["z"][-1] == pytest.approx(0.0, abs=1e-12)


def test_end_points_are_the_standard_cycle(robot):
    plan = plan_arch_cycle(robot, JL, ZL)
    start, end = _standard_cycle_points(robot)
    assert np.hypot(end[0] - start[0], end[1] - start[1]) == pytest.approx(0.300)
    x, y = kin.forward(robot, plan.q_end[0], plan.q_end[1])
    assert (float(x), float(y)) == pytest.approx(end, abs=1e-12)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(blend=0.0), "blend"),
        (dict(blend=1.5), "blend"),
        (dict(lift_m=-1.0), "lift_m"),
        (dict(lift_m=5.0), "lift_m"),
    ],
)
def test_bad_cycle_options_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=f"^{field}:"):
        plan_arch_cycle(load_robot(INDUSTRIAL), JL, ZL, **kwargs)
