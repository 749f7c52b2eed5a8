"""Tests of the nonlinear servo-driven flexible-joint simulation (scaralab.control.plant).

Tier 1 only (closed forms, conservation laws, linear limit); no golden files.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lsim

from scaralab.models.rigid_arm import coriolis_vector, forward_dynamics, mass_matrix
from scaralab.errors import ConfigError
from scaralab.robot import Scara
from scaralab.control.plant import (
    JointReference,
    feedforward_torque,
    linearised_servo_system,
    servo_forcing,
    simulate,
    total_energy,
)


def _quintic_reference(q0, dq, duration, n=None, t_total=None):
    n = n or int(round(duration / 1e-3)) + 1
    t = np.linspace(0.0, duration, n)
    tau = t / duration
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    dq = np.asarray(dq, dtype=float)
    return JointReference(t, np.asarray(q0) + s[:, None] * dq, ds[:, None] * dq, dds[:, None] * dq)


def test_unforced_undamped_energy_is_constant():
    # servo off, joint damping 0 (the default robot): E = T_links + T_rotors + V_springs is conserved;
    # tolerance: 1e-7 relative, the solve_ivp tolerance (rtol 1e-10) integrated over 1 s.
    robot = Scara.paper().replace_path("joints.damping", (0.0, 0.0))
    x0 = [0.2, 1.4, 0.26, 1.35, 0.5, -0.3, -0.2, 0.8]
    ref = JointReference.hold(0.2, 1.4)
    sim = simulate(robot, ref, 1.0, servo=False, initial_state=x0, rtol=1e-10, atol=1e-12)
    e = total_energy(robot, sim.q, sim.dq, sim.theta, sim.dtheta)
    assert e[0] > 0.1
    assert np.abs(e - e[0]).max() < 1e-7 * e[0]
    # the motion is not trivial: the springs exchange energy with the links
    spring = 0.5 * np.sum(np.asarray(robot.joints.stiffness) * (sim.theta - sim.q) ** 2, axis=-1)
    assert spring.max() - spring.min() > 0.1 * e[0]


def test_energy_change_equals_input_work_minus_dissipation():
    # with the PD servo, feedforward and joint dampers: E(t) - E(0) = W(t) - E_diss(t); tolerance 1e-6 J
    # against energies of ~1 J (integration tolerance rtol 1e-9).
    robot = Scara.paper().replace_path("joints.damping", (2.0, 1.0))
    ref = _quintic_reference([0.2, 1.5], [0.3, -0.2], 0.3)
    sim = simulate(robot, ref, 0.6, energy=True, rtol=1e-9, atol=1e-11)
    e = total_energy(robot, sim.q, sim.dq, sim.theta, sim.dtheta)
    assert np.max(np.abs(sim.work)) > 0.5
    assert sim.dissipated[-1] > 1e-3
    np.testing.assert_allclose(e - e[0], sim.work - sim.dissipated, atol=1e-6)


def test_link_accelerations_match_dynamics_module():
    # the fast scalar right-hand side equals scaralab.models.rigid_arm.forward_dynamics with the spring torque;
    # checked through one RK step-free quantity: the initial acceleration from a deflected state.
    robot = Scara.paper().replace_path("joints.damping", (1.5, 0.5))
    x0 = np.array([0.3, 1.1, 0.31, 1.08, 0.7, -0.4, 0.2, 0.1])
    ref = JointReference.hold(0.3, 1.1, 1e-3)
    sim = simulate(robot, ref, 1e-6, servo=False, initial_state=x0, t_eval=[0.0, 1e-6], rtol=1e-12, atol=1e-14)
    k, c = np.asarray(robot.joints.stiffness), np.asarray(robot.joints.damping)
    spring = k * (x0[2:4] - x0[0:2]) + c * (x0[6:8] - x0[4:6])
    ddq = forward_dynamics(robot, x0[1], x0[4:6], spring)
    np.testing.assert_allclose((sim.dq[1] - sim.dq[0]) / 1e-6, ddq, rtol=1e-4)


def test_small_motion_matches_linearised_4dof_system():
    # linear limit: a 1e-5 rad move about (0.3, 1.2) rad; nonlinear and linear responses agree to
    # 1e-3 of the motion amplitude (the neglected terms are O(amplitude) relative).
    robot = Scara.paper().replace_path("joints.damping", (1.0, 0.5))
    q0 = np.array([0.3, 1.2])
    amp = np.array([1e-5, -0.7e-5])
    ref = _quintic_reference(q0, amp, 0.15)
    t = np.linspace(0.0, 0.6, 1201)
    sim = simulate(robot, ref, 0.6, t_eval=t, feedforward="rigid", rtol=1e-10, atol=1e-14)
    system = linearised_servo_system(robot, *q0)
    a, b = system.state_space()
    qr = np.stack([np.interp(t, ref.t, ref.q[:, j]) for j in range(2)], -1)
    dqr = np.stack([np.interp(t, ref.t, ref.dq[:, j]) for j in range(2)], -1)
    ddqr = np.stack([np.interp(t, ref.t, ref.ddq[:, j]) for j in range(2)], -1)
    m0 = mass_matrix(robot, q0[1])
    ff = ddqr @ m0.T + np.asarray(robot.drives.reflected_inertia) * ddqr
    u = servo_forcing(robot, qr - q0, dqr, ff)  # deviation coordinates about q0
    c = np.hstack([np.eye(4), np.zeros((4, 4))])
    _, y, _ = lsim((a, b, c, np.zeros((4, 4))), u, t)
    dev = np.hstack([sim.q - q0, sim.theta - q0])
    assert np.abs(dev).max() > 0.9e-5
    np.testing.assert_allclose(dev, y, atol=1e-3 * 1e-5)


def test_rigid_feedforward_is_inverse_dynamics_plus_rotor_inertia():
    robot = Scara.paper()
    ref = _quintic_reference([0.1, 1.3], [0.2, 0.1], 0.2, n=21)
    tau = feedforward_torque(robot, ref, "rigid")
    m = mass_matrix(robot, ref.q[:, 1])
    expect = (
        np.einsum("nij,nj->ni", m, ref.ddq)
        + coriolis_vector(robot, ref.q[:, 1], ref.dq[:, 0], ref.dq[:, 1])
        + np.asarray(robot.drives.reflected_inertia) * ref.ddq
    )
    np.testing.assert_allclose(tau, expect, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(feedforward_torque(robot, ref, "none"), 0.0)


def test_servo_holds_and_tracks_a_move():
    # end of a 0.3 s move: with well-damped joints, after 3.7 s of settling the link angles are at the
    # reference within 2e-5 rad (no steady-state error: no gravity in the horizontal plane)
    robot = Scara.paper().replace_path("joints.damping", (8.0, 4.0))
    ref = _quintic_reference([0.2, 1.5], [0.1, -0.1], 0.3)
    sim = simulate(robot, ref, 4.0, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(sim.q[-1], ref.q[-1], atol=2e-5)
    assert np.abs(sim.tau).max() > 0.1


def test_bad_inputs_are_refused():
    robot = Scara.paper()
    ref = JointReference.hold(0.0, 1.0)
    with pytest.raises(ConfigError, match="feedforward"):
        simulate(robot, ref, 1.0, feedforward="magic")
    with pytest.raises(ConfigError, match="t_end"):
        simulate(robot, ref, -1.0)
    with pytest.raises(ConfigError, match="reference.t"):
        JointReference(np.array([0.0, 0.0]), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))


def test_linearised_system_structure():
    robot = Scara.paper()
    s = linearised_servo_system(robot, 0.2, 1.0)
    k = np.asarray(robot.joints.stiffness)
    np.testing.assert_allclose(s.stiffness_matrix[:2, 2:], -np.diag(k))
    np.testing.assert_allclose(np.diag(s.stiffness_matrix)[2:], k + np.asarray(robot.drives.kp))
    np.testing.assert_allclose(s.mass_matrix[:2, :2], mass_matrix(robot, 1.0))
    np.testing.assert_allclose(np.diag(s.mass_matrix)[2:], robot.drives.reflected_inertia)


def test_one_plant_code_single_and_batched():
    # ONE equation of motion: ArmPlant.derivative on a batch (leading axis) equals the per-robot call,
    # and its link accelerations are scaralab.dynamics.forward_dynamics with the spring torque
    from scaralab.control.plant import ArmPlant

    p = Scara.paper()
    robots = [p, p.replace_path("joints.stiffness", (3000.0, 800.0)), p.replace_path("payload.mass", 0.7)]
    rng = np.random.default_rng(3)
    st = rng.normal(size=(3, 8))
    u = rng.normal(size=(3, 2))
    batch = ArmPlant(robots).derivative(st, u)
    for b, robot in enumerate(robots):
        one = ArmPlant([robot]).derivative(st[b : b + 1], u[b : b + 1])[0]
        np.testing.assert_allclose(batch[b], one, rtol=1e-14, atol=0)
        k, c = np.asarray(robot.joints.stiffness), np.asarray(robot.joints.damping)
        spring = k * (st[b, 2:4] - st[b, 0:2]) + c * (st[b, 6:8] - st[b, 4:6])
        np.testing.assert_allclose(one[4:6], forward_dynamics(robot, st[b, 1], st[b, 4:6], spring), rtol=1e-13)


def _global_error_bound(sim, scale):
    """Worst-case global error [units of ``scale``] of one adaptive RK45 run: each of its N accepted steps
    (nfev / 6: six evaluations per step, FSAL) commits a local error <= rtol*|y| + atol, and no contraction
    of the servo loop is credited, so the errors add up to N*(rtol*scale + atol)."""
    return sim.nfev / 6.0 * (sim.rtol * scale + sim.atol)


def test_single_and_batched_simulations_agree_within_their_error_control():
    # the batched ODE (simulate_batch) and the single runs (simulate) share the plant and the reference
    # interpolation but take different steps (the batch controls the error over all its runs), so they
    # agree to the sum of their global errors, not to a fixed number of digits
    from scaralab.control.plant import simulate_batch

    p = Scara.paper()
    robots = [p, p.replace_path("joints.stiffness", (3000.0, 800.0))]
    refs = [_quintic_reference([0.2, 1.5], [0.3, -0.2], 0.3), _quintic_reference([0.1, 1.2], [-0.2, 0.3], 0.25)]

    def check(bat, one):
        span = np.abs(one.q - one.q[0]).max()
        assert span > 0.1
        # link angles [rad]: scale max|q|
        q_tol = _global_error_bound(bat, np.abs(bat.q).max()) + _global_error_bound(one, np.abs(one.q).max())
        err = np.abs(bat.q - one.q).max()
        assert err <= q_tol, f"link angles differ by {err:.3g} rad > the two runs' global error bound {q_tol:.3g}"
        # the PD torque is kp*(motor angle error) + kd*(motor rate error): its error is the gains times
        # the state errors (the feedforward is the same reference in both)
        kp, kd = np.asarray(p.drives.kp).max(), np.asarray(p.drives.kd).max()
        tau_tol = sum(
            kp * _global_error_bound(s, np.abs(s.theta).max()) + kd * _global_error_bound(s, np.abs(s.dtheta).max())
            for s in (bat, one)
        )
        err = np.abs(bat.tau - one.tau).max()
        assert err <= tau_tol, f"torques differ by {err:.3g} N m > kp, kd times the global error bounds {tau_tol:.3g}"
        # and the bound is tight enough to mean something: below 1 % of the motion and of the torque
        assert q_tol < 1e-2 * span and tau_tol < 1e-2 * np.abs(one.tau).max()

    batch = simulate_batch(robots, refs, 0.5, rtol=1e-12, atol=1e-14)
    for robot, ref, bat in zip(robots, refs, batch):
        check(bat, simulate(robot, ref, 0.5, rtol=1e-12, atol=1e-14))
        # one run in a batch is the same integration up to the rounding of differently shaped arrays,
        # which may flip a step-size decision: the same bound holds at the default-like tolerances
        check(
            simulate_batch([robot], [ref], 0.5, rtol=1e-8, atol=1e-10)[0],
            simulate(robot, ref, 0.5, rtol=1e-8, atol=1e-10),
        )


def test_reference_interpolation_is_one_function():
    from scaralab.control.plant import ReferenceTable

    ref = _quintic_reference([0.2, 1.5], [0.3, -0.2], 0.3, n=31)
    t = np.array([-1.0, 0.0, 0.0123, 0.15, 0.2999, 0.3, 5.0])
    q, dq, ddq = ref.sample(t)
    for j in range(2):
        np.testing.assert_allclose(q[:, j], np.interp(t, ref.t, ref.q[:, j]), rtol=1e-14)
        np.testing.assert_allclose(ddq[:, j], np.interp(t, ref.t, ref.ddq[:, j]), rtol=1e-13, atol=1e-13)
    table = ReferenceTable(ref.t, ref.q)
    for ti, row in zip(t, table.many(t)):
        np.testing.assert_allclose(table(ti), row, rtol=1e-14)


def test_stiff_arm_is_refused_before_work():
    # link2.mass 1e6 kg and kd 1e9 used to integrate for minutes: the step estimate refuses it at once
    import time

    from scaralab.control.plant import check_integration_cost

    robot = Scara.paper().replace_path("link2.mass", 1e6).replace_path("drives.kd", (1e9, 1e9))
    ref = _quintic_reference([0.2, 1.5], [0.3, -0.2], 0.3)
    t = time.perf_counter()
    with pytest.raises(ConfigError, match="^drives.kp, drives.kd, joints: .*integrator steps"):
        check_integration_cost(robot, ref, 3.3)
    with pytest.raises(ConfigError, match="integrator steps"):
        simulate(robot, ref, 3.3)
    assert time.perf_counter() - t < 10.0
    assert check_integration_cost(Scara.paper(), ref, 3.3) < 5000
