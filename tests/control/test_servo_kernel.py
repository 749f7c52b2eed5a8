"""The servo-driven arm's joint law defined once (scaralab.kernels.servo): its interpreted and compiled forms,
the array methods of ArmPlant on it, a closed form of the law, and the compiled Dormand-Prince steps
(scaralab.kernels.dopri) against the interpreted integrator."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from scaralab.control import plant as pl
from scaralab.control._ode import DormandPrince
from scaralab.control.moves import plan_move, standard_cycle_reference
from scaralab.control.plant import integrate
from scaralab.control.plant.reference import _reference_rows
from scaralab.kernels import dopri, engine
from scaralab.kernels import servo as law
from scaralab.models.rigid_arm import coriolis_vector, mass_matrix
from scaralab.robot import Scara, load_preset

PI_CL = {
    "velocity_integral_time": (0.05, 0.04),
    "current_loop_bandwidth": (2.0 * math.pi * 300.0, 2.0 * math.pi * 400.0),
}


def _robots():
    """Linear PD (Table 1), catalogue curves and limits (scara-600), and that with integrators and current loops."""
    s600 = load_preset("scara-600")
    cascade = dataclasses.replace(s600, drives=dataclasses.replace(s600.drives, **PI_CL))
    return {"table1": Scara.paper(), "scara-600": s600, "scara-600-pi-cl": cascade}


ROBOTS = _robots()


def _table(robots):
    ref = standard_cycle_reference(robots[0])
    plans = [plan_move(r, ref) for r in robots]
    rows = np.stack([_reference_rows(r, p.jref, "rigid", True) for r, p in zip(robots, plans)], axis=1)
    return pl.ReferenceTable(plans[0].jref.t, rows)


def _states(plant, table, rng, n):
    """Random states about the rest state: torsions over the catalogue curve's segments, speeds past the limits."""
    s0 = plant.rest_state(table.rows[0])
    scale = np.full(plant.n_state, 0.3)
    scale[2:4] = 0.02  # motor - link angles of a few 0.01 rad: every segment of the curves
    scale[6:8] = 30.0  # motor rates beyond the maximum speeds
    return s0 + rng.normal(0.0, 1.0, (n,) + s0.shape) * scale


def _one_law(plant, table, times, states):
    """The plant's closed loop (the kernel's loop), its command + derivative (the row loops on the same helpers),
    and the interpreted and compiled closed_loop_rows at each time and state: the same bits (asserted); the rates."""
    args = plant.law_arguments(table)
    lists = tuple(a.tolist() if isinstance(a, np.ndarray) else a for a in args)
    compiled = engine.compiled(law)["closed_loop_rows"]
    wholes = []
    for t, st in zip(times, states):
        ref = table(t)
        whole = plant.closed_loop(st, ref)
        u, zdot = plant.command(st, ref)
        assert np.array_equal(plant.derivative(st, u, zdot), whole)
        interpreted = [0.0] * st.size
        law.closed_loop_rows(float(t), st.ravel().tolist(), *lists, interpreted)
        out = np.empty(st.size)
        compiled(float(t), st.ravel(), *args, out)
        assert np.array_equal(np.asarray(interpreted), whole.ravel())
        assert np.array_equal(out, whole.ravel())
        wholes.append(whole)
    return np.array(wholes)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_closed_loop_forms_are_one_law(name):
    # the same IEEE operations in the same order in every form, so the bits
    robot = ROBOTS[name]
    plant = pl.ArmPlant([robot, robot])
    table = _table([robot, robot])
    rng = np.random.default_rng(3)
    _one_law(plant, table, rng.uniform(-0.1, 1.8, 40), _states(plant, table, rng, 40))


def test_law_is_the_pd_servo_on_the_rigid_arm():
    # Table 1 (no limits, linear springs): u = kp e + kd e' + tau_ff, f = K phi + D phi', M(q2) q'' + c = f,
    # B th'' = u - f; the 2x2 solve against Cramer's rule differs by rounding (cond(M) ~ 10: 1e-13 relative)
    robot = ROBOTS["table1"]
    plant = pl.ArmPlant([robot])
    table = _table([robot])
    rng = np.random.default_rng(5)
    kp, kd = np.asarray(robot.drives.kp), np.asarray(robot.drives.kd)
    k, c, b = (np.asarray(v) for v in (robot.joints.stiffness, robot.joints.damping, robot.drives.reflected_inertia))
    for t, st in zip(rng.uniform(0.0, 1.5, 20), _states(plant, table, rng, 20)):
        ref = table(t)
        s = st[0]
        r = ref.reshape(6)
        u = kp * (r[0:2] - s[2:4]) + kd * (r[2:4] - s[6:8]) + r[4:6]
        f = k * (s[2:4] - s[0:2]) + c * (s[6:8] - s[4:6])
        acc = np.linalg.solve(mass_matrix(robot, s[1]), f - coriolis_vector(robot, s[1], s[4], s[5]))
        expected = np.concatenate([s[4:8], acc, (u - f) / b])
        np.testing.assert_allclose(plant.closed_loop(st, ref)[0], expected, rtol=1e-12, atol=1e-9)


def test_limits_and_curve_closed_forms():
    # one joint: the speed limiting's torque kd (w_max - th') + tau_ff, the saturation at the peak torque, the
    # integrator held while saturated in e_v's direction; the curve's three segments (continuous at the ends)
    kp, kd, ki, kpos = 400.0, 20.0, 100.0, 20.0
    u, zd = law.joint_command(1.0, 0.0, 5.0, 0.0, 0.0, 0.0, kp, kd, 0.0, 0.0, kp / kd, math.inf, 3.0, False, True, True)
    assert u == kd * (3.0 - 0.0) + 5.0 and zd == 0.0  # w_cmd = 20 rad/s clipped at 3
    u, _ = law.joint_command(1.0, 0.0, 5.0, 0.0, 0.0, 0.0, kp, kd, 0.0, 0.0, kp / kd, 50.0, 3.0, False, True, True)
    assert u == 50.0
    u, zd = law.joint_command(1.0, 0.0, 0.0, 0.0, 0.0, 0.5, kp, kd, ki, kpos, kp / kd, 50.0, 3.0, True, True, True)
    assert u == 50.0 and zd == 0.0  # saturated, e_v = 3 > 0 pushes further: held
    u, zd = law.joint_command(1.0, 0.0, 0.0, 0.0, 0.0, 0.5, kp, kd, ki, kpos, kp / kd, 50.0, 3.0, True, True, False)
    assert zd == 3.0  # without conditional integration it integrates e_v
    k1, k2, k3, t1, t2 = 1e4, 2e4, 3e4, 10.0, 30.0
    p1, p2 = t1 / k1, t1 / k1 + (t2 - t1) / k2
    for phi, expected in (
        (5e-4, k1 * 5e-4),
        (p1, t1),
        (1.5e-3, t1 + k2 * (1.5e-3 - p1)),
        (p2, t2),
        (3e-3, t2 + k3 * (3e-3 - p2)),
    ):  # noqa: E501
        assert law.joint_spring(phi, 0.0, 0.0, 0.0, True, k1, k2, k3, t1, t2, p1, p2) == pytest.approx(
            expected, rel=1e-14
        )
        assert law.joint_spring(-phi, 0.0, 0.0, 0.0, True, k1, k2, k3, t1, t2, p1, p2) == -law.joint_spring(
            phi, 0.0, 0.0, 0.0, True, k1, k2, k3, t1, t2, p1, p2
        )
    assert math.isnan(law.joint_spring(math.nan, 0.0, 0.0, 0.0, True, k1, k2, k3, t1, t2, p1, p2))


def _integrate_batch(robots, compiled, monkeypatch, t_end=1.2, rtol=1e-6, atol=1e-8):
    table = _table(robots)
    plant = pl.ArmPlant(robots)
    monkeypatch.setattr(integrate, "COMPILED_MIN_RUNS", 1 if compiled else 10**9)
    t_eval = np.linspace(0.0, t_end, 601)
    return integrate._integrate(
        plant,
        table,
        plant.rest_state(table.rows[0]),
        0.0,
        t_end,
        t_eval,
        servo=True,
        energy=False,
        rtol=rtol,
        atol=atol,
        method="RK45",
        max_step=4 * table.dt,
    )


@pytest.mark.parametrize("name", ["table1", "scara-600", "scara-600-pi-cl"])
def test_compiled_steps_are_as_accurate_as_the_interpreted_integrator(name, monkeypatch):
    # the same Dormand-Prince steps on the same law; the stage sums run in a fixed order in the compiled loop and
    # as BLAS dot products in the interpreted one, so the states differ by rounding until the step control,
    # fed by them, picks a step a few ulp different: from there the two runs are two samples of RK45's global
    # error at rtol 1e-6, atol 1e-8.  Both are measured against a run at rtol 1e-10, atol 1e-12: the compiled
    # one within twice the interpreted one's error (plus 1e-8 rad, the absolute tolerance), in as many
    # evaluations to the spread of the step control's count under rounding
    robots = [ROBOTS[name], ROBOTS[name].replace_path("payload.mass", 0.5 * ROBOTS[name].payload.mass)]
    slow = _integrate_batch(robots, False, monkeypatch)
    fast = _integrate_batch(robots, True, monkeypatch)
    tight = _integrate_batch(robots, False, monkeypatch, rtol=1e-10, atol=1e-12)
    assert slow.solver.kernel is None and fast.solver.kernel is not None
    # rounding-level perturbations alone (the initial state times 1 + 1e-15 .. 1e-14) move either integrator's
    # count by up to 5 % either way (measured on table1: 4082-4310 interpreted, 3992-4268 compiled), so two
    # samples may differ by twice that
    assert abs(fast.nfev - slow.nfev) <= 0.10 * slow.nfev, (fast.nfev, slow.nfev)
    err_slow = np.abs(slow.y - tight.y).max()
    err_fast = np.abs(fast.y - tight.y).max()
    assert err_fast <= 2.0 * err_slow + 1e-8, (err_fast, err_slow)
    # before the first step the control sees differently, the same states to rounding
    assert np.allclose(fast.y[:, :50], slow.y[:, :50], rtol=1e-12, atol=1e-14)


def _two_arm_steps():
    """scara-600 twice: its reference table, the kernels' law arguments, the compiled steps, the rest state and the
    interpreted right-hand side on lists."""
    robots = [ROBOTS["scara-600"]] * 2
    table = _table(robots)
    plant = pl.ArmPlant(robots)
    args = plant.law_arguments(table)
    loop = engine.compiled(dopri)["dopri_advance"]
    y0 = plant.rest_state(table.rows[0]).ravel()
    lists = tuple(a.tolist() if isinstance(a, np.ndarray) else a for a in args)

    def rhs(t, y):
        out = [0.0] * y.size
        law.closed_loop_rows(t, y.tolist(), *lists, out)
        return out

    return table, args, loop, y0, rhs


def test_compiled_steps_resume_and_are_the_interpreted_kernel(monkeypatch):
    # the compiled loop continued from where it stopped gives the run done at once (to the bits of the output
    # times, as the interpreted integrator); the interpreted kernel (plain Python) takes the compiled loop's steps
    table, args, loop, y0, rhs = _two_arm_steps()

    def solver(kernel):
        return DormandPrince(rhs, 0.0, y0, rtol=1e-6, atol=1e-8, max_step=4 * table.dt, kernel=kernel)

    t_eval = np.linspace(0.0, 0.6, 61)
    whole = solver((loop, args)).advance(0.6, t_eval)
    part = solver((loop, args))
    first = part.advance(0.25, t_eval[:26])
    second = part.copy().advance(0.6, t_eval[26:])
    assert np.array_equal(np.hstack([first, second]), whole)
    interpreted = solver((dopri.dopri_advance, args)).advance(0.1, t_eval[:11])
    assert np.array_equal(interpreted, whole[:, :11])


def test_compiled_steps_report_the_budget_and_the_step_floor():
    table, args, loop, y0, rhs = _two_arm_steps()
    small = DormandPrince(rhs, 0.0, y0, rtol=1e-6, atol=1e-8, max_calls=60, kernel=(loop, args))
    with pytest.raises(DormandPrince.BudgetExceeded):
        small.advance(1.0, np.array([1.0]))
    stuck = DormandPrince(rhs, 0.0, y0, rtol=1e-6, atol=1e-8, kernel=(loop, args))
    stuck.y = y0.copy()
    stuck.y[6] = math.nan  # a diverged state: the step shrinks to the floor and the run stops with the error
    with pytest.raises(RuntimeError, match="step size fell below"):
        stuck.advance(1.0, np.array([1.0]))


def _quasi_static_600(curve=True):
    """scara-600 with stiff box-section links: the flexible-link plant keeps every bending vector quasi-static."""
    robot = (
        load_preset("scara-600")
        .replace_path("link1.bending_stiffness", 1e5)
        .replace_path("link2.bending_stiffness", 5e4)
    )
    return robot if curve else robot.replace_path("drives.reducer", None)


@pytest.mark.parametrize("curve", [True, False])
def test_quasi_static_plant_runs_the_kernels_law_of_its_array_expressions(curve):
    # the series springs in the kernels' closed loop (scaralab.kernels.series.series_row) against the plant's
    # array expressions of the same law (the implicit series relation solved with numpy's matrix products, the
    # rigid links' numpy forward dynamics): the same operations in other orders, so equal to rounding -- the
    # rates are sums of terms up to ~1e5 times larger than the smallest (stiffness times torsion against the
    # damping's), 1e-10 relative to the largest rate of each column is a few hundred ulp of it
    robot = _quasi_static_600(curve)
    plant = pl.ArmPlant([robot, robot], model="flexible-link")
    assert plant.nq and not plant.nf and plant.kernel_law and plant.curved == curve
    table = _table([robot, robot])
    assert plant.law_arguments(table) is not None
    rng = np.random.default_rng(5)
    times, states = rng.uniform(-0.1, 1.8, 30), _states(plant, table, rng, 30)
    wholes = _one_law(plant, table, times, states)
    plant.compiled_series = False
    assert not plant.kernel_law and plant.law_arguments(table) is None
    arrays = np.array([plant.closed_loop(st, table(t)) for t, st in zip(times, states)])
    scale = np.abs(arrays).max(axis=(0, 1))
    assert np.all(np.abs(wholes - arrays) <= 1e-10 * scale + 1e-300), np.abs(wholes - arrays).max(axis=(0, 1)) / scale


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_derivative_rows_are_the_array_form(name):
    # ArmPlant.derivative on (B, n_state) states runs the kernels' derivative_rows; on states with more leading
    # axes the row loops of the springs and motors and numpy's rigid forward dynamics: equal to rounding (the
    # forward dynamics' 2 x 2 solve in another order; 1e-12 of each column's largest rate, tens of ulp)
    robot = ROBOTS[name]
    plant = pl.ArmPlant([robot, robot])
    table = _table([robot, robot])
    rng = np.random.default_rng(11)
    states = _states(plant, table, rng, 20)
    ts = rng.uniform(0.0, 1.5, 20)
    u = np.stack([plant.command(st, table(t))[0] for t, st in zip(ts, states)])
    rows = np.stack([plant.derivative(st, uu) for st, uu in zip(states, u)])
    batch = plant.derivative(states, u)
    scale = np.abs(batch).max(axis=(0, 1))
    assert np.all(np.abs(rows - batch) <= 1e-12 * scale), np.abs(rows - batch).max(axis=(0, 1)) / scale
    if plant.pi:  # the integrators hold without rates, and run at the rates given
        assert np.all(rows[..., plant.i_z : plant.i_z + 2] == 0.0)
        zd = rng.normal(size=(2, 2))
        assert np.array_equal(plant.derivative(states[0], u[0], zd)[:, plant.i_z : plant.i_z + 2], zd)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_held_rk4_kernel_is_the_array_steps(name):
    # ArmPlant.rk4_hold on (B, n_state) states runs the kernels' hold_rows; the same steps written with numpy on
    # ArmPlant.derivative (the elementwise operations in the same order): the same bits, interpreted and compiled
    robot = ROBOTS[name]
    plant = pl.ArmPlant([robot, robot])
    table = _table([robot, robot])
    rng = np.random.default_rng(13)
    dt, substeps = np.array([[3e-3], [1.7e-3]]), 3
    h = dt / substeps  # as rk4_hold divides it (a step per arm, as the preview's estimate rows take)
    for t, st in zip(rng.uniform(0.0, 1.5, 10), _states(plant, table, rng, 10)):
        u = plant.command(st, table(t))[0]
        ref = st
        for _ in range(substeps):
            k1 = plant.derivative(ref, u)
            k2 = plant.derivative(ref + 0.5 * h * k1, u)
            k3 = plant.derivative(ref + 0.5 * h * k2, u)
            k4 = plant.derivative(ref + h * k3, u)
            ref = ref + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        assert np.array_equal(plant.rk4_hold(st, u, dt, substeps), ref)
        assert np.array_equal(plant.rk4_hold(st, u, 2e-3, 2), plant.rk4_hold(st, u, np.full((2, 1), 2e-3), 2))
        n = st.size
        out = np.empty(n)
        args = (st.ravel(), u.ravel(), np.zeros(4), h.ravel(), substeps, 2, plant.n_state, plant.i_z, plant.i_tau,
                plant.pi, plant.current_loop, plant.curved) + plant._link_args() + (plant._par, plant._fd_rows)  # fmt: skip
        engine.compiled(law)["hold_rows"](*args, np.empty((4, n)), np.empty(n), out)
        assert np.array_equal(out, ref.ravel())


def test_announced_holds_run_compiled_with_the_same_bits():
    # a sampled-data loop that announces more held steps than the interpreted budget runs compiled from its first
    # call (engine.reserve); the interpreted hold_rows on lists gives the compiled call's bits
    robot = ROBOTS["scara-600"]
    plant = pl.ArmPlant([robot, robot])
    assert engine.reserve(engine.INTERPRET_BUDGET + 1, law) and engine.is_compiled(law)
    plant.reserve_holds(10)  # returns at once once compiled
    table = _table([robot, robot])
    st = _states(plant, table, np.random.default_rng(17), 1)[0]
    u = plant.command(st, table(0.3))[0]
    args = (st.ravel().tolist(), u.ravel().tolist(), [0.0] * 4, [1e-3, 1e-3], 2, 2, plant.n_state, plant.i_z,
            plant.i_tau, plant.pi, plant.current_loop, plant.curved) + tuple(
        a.tolist() if isinstance(a, np.ndarray) else a for a in plant._link_args() + (plant._par, plant._fd_rows)
    )  # fmt: skip
    out = [0.0] * st.size
    law.hold_rows(*args, [[0.0] * st.size for _ in range(4)], [0.0] * st.size, out)
    assert np.array_equal(plant.rk4_hold(st, u, 2e-3, 2).ravel(), np.asarray(out))


@pytest.mark.parametrize("curve", [True, False])
def test_bending_plant_runs_the_kernels_law_of_its_array_expressions(curve):
    # every bending vector dynamic (flexible-link-full): the links' accelerations in the kernels' closed loop
    # (scaralab.kernels.bending.bending_accel, Gaussian elimination with partial pivoting) against the plant's
    # array expressions (numpy's LAPACK solve), reached with a leading axis more: equal to rounding.  Two
    # backward-stable solves of M a = r agree to ~cond(M) eps relative to the solution: 10 cond(M) eps of each
    # column's largest rate (M mixes rad and m coordinates: cond ~1e7)
    robot = _quasi_static_600(curve)
    plant = pl.ArmPlant([robot, robot], model="flexible-link-full")
    assert plant.nf and not plant.nq and plant.kernel_law
    table = _table([robot, robot])
    rng = np.random.default_rng(19)
    s0 = plant.rest_state(table.rows[0])
    scale = np.full(plant.n_state, 0.3)
    scale[2:4], scale[6:8] = 0.02, 30.0
    scale[8 : 8 + 2 * plant.nf] = 1e-4  # bending coordinates [m or rad] and rates of a vibrating link
    conds = [np.linalg.cond(np.einsum("k,kij->ij", np.r_[1, math.cos(q), math.sin(q), math.cos(q) ** 2,
             math.sin(q) ** 2, math.sin(q) * math.cos(q)], plant.m_parts[0])) for q in (0.3, 1.5, 2.5)]  # fmt: skip
    tol = 10.0 * max(conds) * np.finfo(float).eps
    assert tol < 1e-7
    times = rng.uniform(-0.1, 1.8, 20)
    states = s0 + rng.normal(size=(20,) + s0.shape) * scale
    wholes = _one_law(plant, table, times, states)
    arrays = np.array([plant.closed_loop(st[None], table(t)[None])[0] for t, st in zip(times, states)])
    big = np.abs(arrays).max(axis=(0, 1))
    assert np.all(np.abs(wholes - arrays) <= tol * big + 1e-300), np.abs(wholes - arrays).max(axis=(0, 1)) / big


def test_rows_of_states_of_one_arm_are_each_the_arm():
    # a one-arm plant asked for the rates of several states (rows of a record): every row is that arm's, the
    # kernels' one call per state and the array form over the rows agreeing to rounding (numpy's forward
    # dynamics; 1e-12 of each column's largest rate)
    robot = ROBOTS["scara-600-pi-cl"]
    plant = pl.ArmPlant([robot])
    table = _table([robot])
    states = _states(plant, table, np.random.default_rng(23), 5)[:, 0]  # (5, n_state)
    ref = np.asarray(table(0.4)).reshape(1, 6)
    rows = np.stack([plant.closed_loop(st[None], ref)[0] for st in states])
    together = plant.closed_loop(states, np.broadcast_to(ref, (5, 6)))
    big = np.abs(rows).max(axis=0)
    assert np.all(np.abs(together - rows) <= 1e-12 * big), np.abs(together - rows).max(axis=0) / big
    u = plant.command(states, np.broadcast_to(ref, (5, 6)))[0]
    held = plant.rk4_hold(states, u, 1e-3)
    each = np.stack([plant.rk4_hold(st[None], uu[None], 1e-3)[0] for st, uu in zip(states, u)])
    assert np.all(np.abs(held - each) <= 1e-12 * np.abs(each).max(axis=0) + 1e-15)
