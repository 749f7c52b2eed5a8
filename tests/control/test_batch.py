"""Many moves at once: the batched fixed-step loop agrees with the single-move simulation."""

from __future__ import annotations

from pathlib import Path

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
from scaralab.robot import Scara, load_preset, load_robot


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


def _stepwise(monkeypatch, *args, **kwargs):
    """simulate_moves with the plant's compiled loop declined: the same steps taken here, one stage at a time."""
    from scaralab.control import batch

    with monkeypatch.context() as m:
        m.setattr(batch, "rk4_compiled", lambda *a: None)
        return simulate_moves(*args, **kwargs)


@pytest.mark.parametrize(
    ("preset", "model", "edit", "step", "t_end"),
    [
        ("scara-400", "flexible-joint", {}, 1e-3, 0.9),  # catalogue curves, cascade servo
        ("scara-600", "flexible-joint", {"drives.velocity_integral_time": [0.05, 0.04]}, 1e-3, 0.9),  # integrators
        ("scara-600", "flexible-joint", {"drives.current_loop_bandwidth": [5000.0, 5000.0]}, 2e-4, 0.5),  # [rad/s]
        ("table-1", "flexible-joint", {}, 1e-3, 0.9),  # no limits, linear joints
        ("stiff-links-800", "flexible-link", {}, 1e-5, 0.05),  # the bending vectors quasi-static: series springs
        ("stiff-links-800", "flexible-link-full", {}, 1e-5, 0.05),  # every bending vector dynamic
    ],
)
def test_the_compiled_rk4_loop_takes_the_same_steps_bit_for_bit(monkeypatch, preset, model, edit, step, t_end):
    """kernels.servo.rk4_rows repeats simulate_moves' own RK4 (the stage times, the reference interpolated as
    ReferenceTable does and held at each move's own end, the stage sums in their order): the same bits, for
    moves of different lengths in one batch and a second arm."""
    if preset == "table-1":
        arm = Scara.paper()
    elif preset == "stiff-links-800":
        arm = load_robot(Path(__file__).resolve().parents[1] / "data" / "stiff-links-800.toml")
    else:
        arm = load_preset(preset)
    for path, value in edit.items():
        arm = arm.replace_path(path, value)
    other = arm.replace_path("payload.mass", arm.payload.mass + 1.0)
    if preset == "table-1":
        _, refs = _moves(arm)
        refs = refs[:2]
    else:
        long = joint_reference(arm, standard_cycle_reference(arm))
        short = joint_reference(arm, point_to_point_reference(*_ends(arm), 0.2))
        refs = [long, short]
    from scaralab.control import batch

    ran = []
    follow = batch.rk4_compiled
    with monkeypatch.context() as m:
        m.setattr(batch, "rk4_compiled", lambda *a: ran.append(follow(*a)) or ran[-1])
        compiled = simulate_moves([arm, other], refs, t_end, model=model, torques=True, step=step)
    assert ran and ran[0] is not None, "the compiled loop ran (the plant's law is the kernels')"
    stepwise = _stepwise(monkeypatch, [arm, other], refs, t_end, model=model, torques=True, step=step)
    assert np.array_equal(compiled.t, stepwise.t)
    assert np.array_equal(compiled.state, stepwise.state)
    assert np.array_equal(compiled.tau, stepwise.tau)


def _ends(arm):
    """Two tool points 50 mm apart inside the arm's reach."""
    r = 0.6 * (arm.link1.length + arm.link2.length)
    return (r, -0.025), (r, 0.025)
