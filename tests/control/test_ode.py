"""The servo simulations' RK45 (scaralab.control._ode.DormandPrince) against scipy's, and resuming (its compiled
steps: tests/control/test_servo_kernel.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from scaralab.control import plant as pl
from scaralab.control.plant.integrate import MAX_STEP_SAMPLES
from scaralab.control.plant.reference import _reference_rows
from scaralab.control._ode import DormandPrince
from scaralab.control.moves import MoveOptions, plan_move, point_to_point_reference, run_move, standard_cycle_reference
from scaralab.errors import ConfigError
from scaralab.robot import Scara

ROBOT = Scara.paper()


def _van_der_pol(t, y):
    return np.array([y[1], 2.0 * (1 - y[0] ** 2) * y[1] - y[0] + 0.3 * math.sin(3 * t)])


@pytest.mark.parametrize("max_step", [math.inf, 0.05])
def test_dormand_prince_is_scipys_rk45_bit_for_bit(max_step):
    t_eval = np.linspace(0.0, 7.0, 701)
    ref = solve_ivp(
        _van_der_pol, (0.0, 7.0), [2.0, 0.0], method="RK45", t_eval=t_eval, rtol=1e-7, atol=1e-9, max_step=max_step
    )
    ours = DormandPrince(_van_der_pol, 0.0, [2.0, 0.0], rtol=1e-7, atol=1e-9, max_step=max_step, t_bound=7.0)
    y = ours.advance(7.0, t_eval)
    assert ours.nfev == ref.nfev
    assert np.array_equal(y, ref.y)


def test_dormand_prince_resumes_to_the_bits_of_one_run():
    t_eval = np.linspace(0.0, 6.0, 601)
    whole = DormandPrince(_van_der_pol, 0.0, [2.0, 0.0], rtol=1e-7, atol=1e-9).advance(6.0, t_eval)
    part = DormandPrince(_van_der_pol, 0.0, [2.0, 0.0], rtol=1e-7, atol=1e-9)
    first = part.advance(2.5, t_eval[:251])
    second = part.copy().advance(6.0, t_eval[251:])
    assert np.array_equal(np.hstack([first, second]), whole)


def test_max_step_holds_only_until_the_given_time():
    slow = DormandPrince(lambda t, y: -0.1 * y, 0.0, [1.0], rtol=1e-6, atol=1e-9, max_step=0.01, max_step_until=1.0)
    slow.advance(10.0, np.array([10.0]))
    # 100 bounded steps up to t = 1 s, then a few long ones: the tolerance alone sets them
    assert 100 <= slow.n_steps < 130


def test_budget_is_enforced():
    stiff = DormandPrince(lambda t, y: -1e6 * y, 0.0, [1.0], rtol=1e-6, atol=1e-9, max_calls=500)
    with pytest.raises(DormandPrince.BudgetExceeded):
        stiff.advance(1.0, np.array([1.0]))


def _table(robot, ref):
    plan = plan_move(robot, ref)
    rows = _reference_rows(robot, plan.jref, "rigid", True)
    return pl.ReferenceTable(plan.jref.t, rows[:, None, :]), rows


def test_simulate_resume_continues_the_run():
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    plan = plan_move(ROBOT, ref)
    jref = plan.jref
    whole = pl.simulate(ROBOT, jref, 1.5, rtol=1e-6, atol=1e-8)
    short = pl.simulate(ROBOT, jref, 0.7, rtol=1e-6, atol=1e-8)
    longer = pl.simulate(ROBOT, jref, 1.5, rtol=1e-6, atol=1e-8, resume=short)
    assert longer.t.shape == whole.t.shape
    np.testing.assert_allclose(longer.t, whole.t, rtol=0, atol=1e-14)
    np.testing.assert_allclose(longer.q, whole.q, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(longer.q[: short.t.size], short.q)
    # the continuation is not used up: resuming twice gives the same run
    again = pl.simulate(ROBOT, jref, 1.5, rtol=1e-6, atol=1e-8, resume=short)
    np.testing.assert_array_equal(again.q, longer.q)
    with pytest.raises(ConfigError, match="resume"):
        pl.simulate(ROBOT, jref, 1.5, rtol=1e-7, atol=1e-8, resume=short)  # other options
    with pytest.raises(ConfigError, match="resume"):
        pl.simulate(ROBOT, jref, 0.5, rtol=1e-6, atol=1e-8, resume=short)  # not later


def test_simulate_agrees_with_solve_ivp_within_the_tolerance():
    # the default run (DormandPrince, unbounded steps once the reference is held) against scipy's RK45 with the
    # maximum step everywhere, both at 1e-8 / 1e-10: the same move to far below the 1e-6 / 1e-8 move tolerance
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    jref = plan_move(ROBOT, ref).jref
    ours = pl.simulate(ROBOT, jref, 1.5)
    rows = _reference_rows(ROBOT, jref, "rigid", True)
    table = pl.ReferenceTable(jref.t, rows[:, None, :])
    plant = pl.ArmPlant([ROBOT])
    sol = solve_ivp(
        lambda t, y: plant.closed_loop(y.reshape(1, 8), table(t)).ravel(),
        (0.0, 1.5),
        plant.rest_state(rows[0]).ravel(),
        t_eval=ours.t,
        rtol=1e-8,
        atol=1e-10,
        max_step=MAX_STEP_SAMPLES * table.dt,
    )
    np.testing.assert_allclose(ours.q, sol.y[0:2].T, rtol=0, atol=1e-8)


def test_move_measures_unchanged_within_the_tolerance():
    # run_move resumes its extended records; its measures are those of fresh runs at tight tolerance
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    fast = run_move(ROBOT, ref, MoveOptions(settle_window=0.5))
    tight = run_move(ROBOT, ref, MoveOptions(settle_window=0.5, rtol=1e-9, atol=1e-11))
    assert fast.residual_amplitude_mm == pytest.approx(tight.residual_amplitude_mm, rel=1e-3)
    assert fast.settling_time_s == pytest.approx(tight.settling_time_s, abs=2e-3)
    assert fast.max_tracking_error_mm == pytest.approx(tight.max_tracking_error_mm, rel=1e-3)


def test_simulate_batch_resume_continues_the_kept_runs():
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    jref = plan_move(ROBOT, ref).jref
    soft = ROBOT.replace_path("joints.stiffness", tuple(0.7 * k for k in ROBOT.joints.stiffness))
    first = pl.simulate_batch([ROBOT, soft, ROBOT], [jref, jref, jref], 0.8, t_ends=[0.8, 0.5, 0.8])
    assert first[1].t[-1] == pytest.approx(0.5) and first[0].t[-1] == pytest.approx(0.8)  # t_ends trims
    np.testing.assert_array_equal(
        first[1].q, pl.simulate_batch([ROBOT, soft, ROBOT], [jref, jref, jref], 0.8)[1].q[: first[1].t.size]
    )
    # continue runs 0 and 2 only: their histories are kept, the rest agrees with a fresh pair within the tolerance
    cont = pl.simulate_batch([ROBOT, ROBOT], [jref, jref], 1.6, resume=[first[0], first[2]])
    fresh = pl.simulate_batch([ROBOT, ROBOT], [jref, jref], 1.6)
    assert cont[0].t.shape == fresh[0].t.shape
    np.testing.assert_array_equal(cont[0].q[: first[0].t.size], first[0].q)
    # (the batch tolerances are rtol 1e-6, atol 1e-8 per run; the continued pair was integrated as three runs)
    np.testing.assert_allclose(cont[0].q, fresh[0].q, rtol=0, atol=1e-6)
    np.testing.assert_allclose(cont[1].x, fresh[1].x, rtol=0, atol=1e-6)
    # a run whose histories were trimmed, or one of another batch, is not continued: it runs again
    again = pl.simulate_batch([soft], [jref], 1.6, resume=[first[1]])
    np.testing.assert_array_equal(again[0].q, pl.simulate_batch([soft], [jref], 1.6)[0].q)


def test_plan_move_reuse_takes_the_shaped_command():
    from scaralab.control.comparison import _scaled_stiffness

    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    nominal = plan_move(ROBOT, ref, MoveOptions(shaper="zvd"))
    soft = _scaled_stiffness(ROBOT, 0.8)
    reused = plan_move(ROBOT, ref, MoveOptions(shaper="zvd", settle_window=1.0), plant=soft, reuse=nominal)
    fresh = plan_move(ROBOT, ref, MoveOptions(shaper="zvd", settle_window=1.0), plant=soft)
    assert reused.jref is nominal.jref and reused.plant is soft
    np.testing.assert_array_equal(reused.jref.q, fresh.jref.q)
    assert reused.t_end == fresh.t_end
    np.testing.assert_array_equal(reused.shaper.times, fresh.shaper.times)
    with pytest.raises(ConfigError, match="reuse"):
        plan_move(ROBOT, point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic"), reuse=nominal)


def test_bisection_finds_the_robustness_arm():
    from scaralab.control.comparison import _bisect, dominant_mode, _frequency_error_arm

    assert _bisect(lambda x: x * x - 2.0, 0.0, 2.0, -2.0) == pytest.approx(math.sqrt(2.0), abs=1e-9)
    ref = standard_cycle_reference(ROBOT)
    from scaralab.kinematics.closed_form import inverse

    tgt = inverse(ROBOT, *ref.target)
    q1, q2 = float(tgt.q1), float(tgt.q2)
    arm, scale, parameter = _frequency_error_arm(ROBOT, q1, q2, 1.2)
    assert parameter == "joint stiffness"
    assert dominant_mode(arm, q1, q2).omega / dominant_mode(ROBOT, q1, q2).omega == pytest.approx(1.2, abs=1e-8)


def test_preview_feedforward_is_the_windowed_sum():
    from scaralab.control import preview as pv

    ref = standard_cycle_reference(ROBOT)
    jref = plan_move(ROBOT, ref).jref
    q_end = jref.q[-1]
    design = pv.design_preview(ROBOT, float(q_end[0]), float(q_end[1]), 40, 1e-3)
    _, qr, _, _ = pv._record(jref, 2.0, 1e-3)
    r, uff = pv._preview_feedforward(design, qr, q_end)
    rp = np.vstack([r, np.repeat(r[-1:], 40, axis=0)])
    windows = np.lib.stride_tricks.sliding_window_view(rp, (41, 2))[:, 0]
    expected = np.einsum("jab,kjb->ka", design.preview_gains, windows)
    np.testing.assert_allclose(uff, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_preview_nonlinear_error_estimate_runs_beside_the_loop():
    from scaralab.control import preview as pv
    from scaralab.control.comparison import _scaled_stiffness
    from scaralab.control.settling import roundoff_angle_resolution

    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3, "quintic")
    jref = plan_move(ROBOT, ref).jref
    plants = [ROBOT, _scaled_stiffness(ROBOT, 0.8)]
    both = pv.simulate_preview_nonlinear(ROBOT, jref, 1.0, horizon=50, plant=plants)
    alone = pv.simulate_preview_nonlinear(ROBOT, jref, 1.0, horizon=50, plant=plants, error_estimate=False)
    fine = pv.simulate_preview_nonlinear(ROBOT, jref, 1.0, horizon=50, plant=plants, error_estimate=False, substeps=2)
    q_end = jref.q[-1]
    for b in range(2):
        np.testing.assert_array_equal(both[b].q, alone[b].q)  # the estimate's rows do not touch the loop's
        expected = roundoff_angle_resolution(alone[b].q, q_end, alone[b].q.shape[0]) + 16.0 / 15.0 * np.abs(
            alone[b].q - fine[b].q
        ).max(axis=0)
        np.testing.assert_allclose(both[b].angle_resolution, expected, rtol=1e-6)
