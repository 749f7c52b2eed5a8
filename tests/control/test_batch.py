"""Many moves at once: the batched fixed-step loop agrees with the single-move simulation."""

from __future__ import annotations

import numpy as np
import pytest

from scaralab.control.batch import batch_resolution, residual_amplitudes, simulate_moves
from scaralab.control.moves import (
    MoveOptions,
    joint_reference,
    plan_move,
    point_to_point_reference,
    run_move,
    run_moves_fixed_step,
    standard_cycle_reference,
)
from scaralab.control.plant import simulate
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import forward
from scaralab.robot import Scara, load_preset


def _moves(robot):
    tools = [
        point_to_point_reference((1.4, -0.3), (1.4, 0.0), 0.3),
        point_to_point_reference((0.9, 0.8), (0.7, 1.0), 0.3),
        point_to_point_reference((-0.2, 1.3), (-0.4, 1.1), 0.4),
    ]
    return tools, [joint_reference(robot, t) for t in tools]


@pytest.mark.parametrize("step", [2.5e-4, 1e-3])
def test_batched_residual_equals_single_move_simulation_to_1e6(step):
    robot = Scara.paper()
    tools, refs = _moves(robot)
    t_end, window = 0.8, 0.35
    run = simulate_moves(robot, refs, t_end, step=step)
    targets = np.array([t.target for t in tools])
    ends = [t.end_time for t in tools]
    batch = residual_amplitudes(robot, run, targets, ends, window)
    for i, ref in enumerate(refs):
        sim = simulate(robot, ref, t_end, t_eval=run.t, rtol=1e-11, atol=1e-13)
        x, y = forward(robot, sim.q[:, 0], sim.q[:, 1])
        after = (sim.t >= ends[i] - 1e-12) & (sim.t <= ends[i] + window + 1e-12)
        single = np.hypot(x - targets[i, 0], y - targets[i, 1])[after].max()
        assert abs(batch[i] - single) <= 1e-6 * single
        assert np.abs(run.q[:, i] - sim.q).max() <= 1e-8


def test_batch_resolution_bounds_the_error():
    robot = Scara.paper()
    tools, refs = _moves(robot)
    run = simulate_moves(robot, refs[:2], 0.5)
    res = batch_resolution(robot, refs[:2], 0.5, run)
    assert 0.0 < res < 1e-6  # [m]: far below the residuals of interest


def test_simulate_moves_refuses_a_step_beyond_the_fastest_pole():
    robot = Scara.paper()
    _, refs = _moves(robot)
    with pytest.raises(ConfigError, match="^step"):
        simulate_moves(robot, refs, 0.5, step=1e-2, dt_out=1e-2)


def test_fixed_step_moves_are_independent_of_their_batch_and_agree_with_rk45():
    arm = load_preset("scara-400")
    heavy = arm.replace_path("payload.mass", 3.0)
    plans = [
        plan_move(r, standard_cycle_reference(r), MoveOptions(shaper=s, settle_window=0.5))
        for r in (arm, heavy)
        for s in ("none", "ei")
    ]
    together = run_moves_fixed_step(plans)
    for plan, res in zip(plans, together):
        alone = run_moves_fixed_step([plan])[0]
        assert res.residual_amplitude_mm == alone.residual_amplitude_mm
        assert res.resolution_mm == alone.resolution_mm and np.array_equal(res.tau, alone.tau)
        assert res.settling_time_s == alone.settling_time_s or (
            np.isnan(res.settling_time_s) and np.isnan(alone.settling_time_s)
        )
    adaptive = run_move(arm, standard_cycle_reference(arm), MoveOptions(settle_window=0.5))
    fixed = together[0]
    assert abs(adaptive.residual_amplitude_mm - fixed.residual_amplitude_mm) <= adaptive.resolution_mm
    assert abs(adaptive.max_tracking_error_mm - fixed.max_tracking_error_mm) <= adaptive.resolution_mm
    assert 0 < fixed.resolution_mm < adaptive.resolution_mm and "fixed-step RK4" in fixed.model
    assert fixed.limits is not None


def test_fixed_step_integrator_refuses_what_it_does_not_integrate():
    robot = Scara.paper()
    ref = standard_cycle_reference(robot)
    with pytest.raises(ConfigError, match="^integrator: must be one of"):
        run_move(robot, ref, MoveOptions(integrator="euler"))
    with pytest.raises(ConfigError, match="^integrator: rk4 integrates the nonlinear PD servo only"):
        run_move(robot, ref, MoveOptions(controller="preview", integrator="rk4"))


def test_a_shared_reference_takes_each_arms_own_feedforward():
    # fixed: the reference rows were cached by the reference alone, so a second arm got the first arm's feedforward
    arm = load_preset("scara-400")
    heavy = arm.replace_path("payload.mass", 3.0)
    jref = joint_reference(arm, standard_cycle_reference(arm))
    both = simulate_moves([arm, heavy], [jref, jref], 1.6)
    alone = simulate_moves([heavy], [jref], 1.6)
    assert np.array_equal(both.state[:, 1], alone.state[:, 0])
