"""Simulating planned moves (:func:`run_moves`, :func:`run_moves_fixed_step`, :func:`run_move`) until their
settling is proved or refuted, and the measures of each run (:class:`~scaralab.control.moves.result.MoveResult`).

The simulation is extended as the modal envelope of the closed loop at the end of the record asks
(:mod:`scaralab.control.settling`), at most :data:`~scaralab.control.policy.MAX_EXTENSIONS` times and up to
the plan's ``settle_limit``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scaralab.control import settling as _settle
from scaralab.control.batch import DEFAULT_BATCH_STEP_S, record_length, simulate_moves
from scaralab.control.limits import limit_usage
from scaralab.control.moves.options import MoveOptions
from scaralab.control.moves.plan import MovePlan, plan_move
from scaralab.control.moves.reference import ToolReference
from scaralab.control.moves.result import MoveResult, measure_move
from scaralab.control.plant import FLEXIBLE_PLANTS, bending_split, servo_tail_matrices, simulate, simulate_batch
from scaralab.control.policy import DEFAULT_ATOL, DEFAULT_RTOL, DIVERGED_MM, MAX_EXTENSIONS
from scaralab.control.preview import design_preview, simulate_linear_pd, simulate_preview, simulate_preview_nonlinear
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import forward

__all__ = ["run_moves", "run_moves_fixed_step", "run_move"]


def _tail_bound(
    plan: MovePlan,
    matrix: np.ndarray,
    output: np.ndarray,
    state: np.ndarray,
    dt: float | None,
    resolution_m: float,
    after: float,
) -> tuple[bool, float | None]:
    """(proved, next record length): whether the modal envelope at the end of the record stays inside
    the band, and if not the record length after the reference [s] to try next (None: stop)."""
    level = 1e-3 * plan.band_mm - resolution_m
    if not (np.all(np.isfinite(state)) and level > 0.0):
        return False, None
    coef, rate = _settle.modal_envelope(matrix, output, state, dt)
    need = _settle.time_to_envelope(coef, rate, level)
    if need == 0.0:
        return True, None
    if after >= plan.settle_limit - 1e-9 or not after + need <= plan.settle_limit:
        # at the limit, or the envelope (a mode that does not decay: need = inf) cannot reach the band
        # before it: a longer record cannot prove settling, so none is simulated
        return False, None
    return False, min(plan.settle_limit, after + 1.1 * need + 0.1)


def _finish(
    plan: MovePlan,
    t: np.ndarray,
    q: np.ndarray,
    tau: np.ndarray,
    model: str,
    *,
    state: np.ndarray,
    closed_loop: np.ndarray,
    output: np.ndarray,
    dt: float | None,
    angle_resolution: np.ndarray,
    bend: np.ndarray | None = None,
    drive: tuple[np.ndarray, np.ndarray] | None = None,
    tool: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[MoveResult, float | None]:
    """Measures of one run cut at the plan's record end, and the record length to try next (None: final).
    ``bend`` (n, 2) [m]: the tool-point deflection of bending links and quill (added to the kinematics);
    ``drive``: motor speeds [rad/s] and joint torsions [rad], (n, 2) each (default: from the 8-entry state);
    ``tool``: the tool point (x, y) [m] of ``q`` (plus ``bend``) when the simulation computed it already."""
    keep = t <= plan.t_end + 1e-9
    t, q, tau, state = t[keep], q[keep], tau[keep], state[keep]
    if drive is None:
        speed, torsion = state[:, 6:8], state[:, 2:4] - state[:, 0:2]
    else:
        speed, torsion = drive[0][keep], drive[1][keep]
    with np.errstate(invalid="ignore", over="ignore"):  # a diverged run is reported (stable False), not warned
        if tool is not None:
            x, y = tool[0][keep], tool[1][keep]
        else:
            x, y = forward(plan.plant, q[:, 0], q[:, 1])
            if bend is not None:
                x, y = x + bend[keep, 0], y + bend[keep, 1]
        # divergence: a growing closed-loop mode at the target, or a tool point a DIVERGED_MM away from it
        dev = 1e3 * np.hypot(x - plan.ref.target[0], y - plan.ref.target[1])
        bad = ~(np.all(np.isfinite(state), axis=1) & np.all(np.isfinite(tau), axis=1) & (dev <= DIVERGED_MM))
    stable = not (bad.any() or _settle.has_growing_mode(closed_loop, dt))
    if bad.any():  # the record stops before the first diverged sample, so every history stays finite
        n_ok = max(int(np.argmax(bad)), 1)
        t, q, tau, state, speed, torsion, x, y = (v[:n_ok] for v in (t, q, tau, state, speed, torsion, x, y))
        if bend is not None:
            bend = bend[:n_ok]
    cmd, jref = plan.cmd, plan.jref
    x_cmd = np.interp(t, cmd.t, cmd.x)
    y_cmd = np.interp(t, cmd.t, cmd.y)
    q_ref = jref.sample(t)[0]
    resolution_m = _settle.tip_resolution(plan.plant, *(float(v) for v in angle_resolution))
    after = float(t[-1] - cmd.end_time)
    with np.errstate(invalid="ignore", over="ignore"):
        proved, nxt = _tail_bound(plan, closed_loop, output, state[-1], dt, resolution_m, after)
        m = measure_move(
            t,
            x,
            y,
            x_cmd,
            y_cmd,
            tau,
            plan.ref.target,
            cmd.end_time,
            plan.band_mm,
            window=plan.settle_window,
            stays_in_band=proved,
        )
    if not stable:
        m.update(residual_amplitude_mm=math.inf, settling_time_s=math.nan, cycle_time_s=math.nan)
        nxt = None
    result = MoveResult(
        t=t,
        x=x,
        y=y,
        x_cmd=x_cmd,
        y_cmd=y_cmd,
        q=q,
        q_ref=q_ref,
        tau=tau,
        deviation_mm=m["deviation_mm"],
        target=plan.ref.target,
        reference_end_s=cmd.end_time,
        residual_amplitude_mm=m["residual_amplitude_mm"],
        settling_time_s=m["settling_time_s"],
        cycle_time_s=m["cycle_time_s"],
        max_tracking_error_mm=m["max_tracking_error_mm"],
        peak_torque_nm=m["peak_torque_nm"],
        band_mm=plan.band_mm,
        shaper=plan.shaper,
        label=plan.label,
        controller=plan.controller,
        model=model,
        resolution_mm=1e3 * resolution_m,
        settling_checked_s=round(after, 9),
        settle_window_s=plan.settle_window,
        limits=limit_usage(plan.plant, t, tau, speed, torsion),
        motor_speed=speed,
        deflection=torsion,
        bending=bending_split(plan.plant, plan.z, plan.model) if plan.model in FLEXIBLE_PLANTS else None,
        stable=stable,
    )
    return result, nxt


def _model_name(plan: MovePlan) -> str:
    if plan.controller == "preview":
        meas = "motor encoders + Kalman observer" if plan.observer else "full state"
        where = (
            "linearised flexible-joint at the end pose" if plan.linear else "nonlinear flexible-joint (sampled-data)"
        )
        return f"{where}, LQ preview designed at the end pose (N = {plan.preview_horizon}, {meas})"
    ff = f" + {plan.feedforward} feedforward" if plan.feedforward != "none" else ""
    d = plan.plant.drives
    servo = (
        "PD servo"
        + (" with PI velocity loop" if d.velocity_integral_time is not None else "")
        + (" and current loop" if d.current_loop_bandwidth is not None else "")
    )
    if plan.model in FLEXIBLE_PLANTS:
        split = bending_split(plan.plant, plan.z, plan.model)
        return f"nonlinear {plan.model} (reduced bending links and quill: {split.text()}), {servo}" + ff
    return (
        f"linearised flexible-joint at the end pose, {servo}" if plan.linear else f"nonlinear flexible-joint, {servo}"
    ) + ff


def _pd_tail(plan: MovePlan) -> tuple[np.ndarray, np.ndarray]:
    """A and C of the servo closed loop linearised at the end pose (the simulated plant)."""
    q_end = plan.jref.q[-1]
    return servo_tail_matrices(plan.plant, float(q_end[0]), float(q_end[1]), model=plan.model, z=plan.z)


def servo_tail_state(sim: Any, q_end: Any) -> np.ndarray:
    """The simulated state as deviations from rest at ``q_end`` in the order of the linearised closed loop.

    (q − q_end, θm − q_end, η, q', θm', η', ξ): the coordinates of
    :func:`scaralab.control.plant.linearised_servo_system` and their rates, then its servo states.

    Parameters
    ----------
    sim : ServoSimulation
        The run (its ``extra`` columns: η, η', z, τ of :class:`scaralab.control.plant.ArmPlant`).
    q_end : array_like [rad], shape (2,)
        The final joint angles.

    Returns
    -------
    ndarray, shape (n, 2 n_coord + r)
    """
    nf = int(sim.n_bending)
    ex = np.zeros((sim.t.size, 0)) if sim.extra is None else sim.extra
    return np.hstack(
        [sim.q - q_end, sim.theta - q_end, ex[:, :nf], sim.dq, sim.dtheta, ex[:, nf : 2 * nf], ex[:, 2 * nf :]]
    )


def _finish_servo(plan: MovePlan, sim: Any, rtol: float, atol: float) -> tuple[MoveResult, float | None]:
    q_end = plan.jref.q[-1]
    state = servo_tail_state(sim, q_end)
    a, c = _pd_tail(plan)
    keep = sim.t <= plan.t_end + 1e-9
    return _finish(
        plan,
        sim.t,
        sim.q,
        sim.tau,
        _model_name(plan),
        state=state,
        closed_loop=a,
        output=c,
        dt=None,
        angle_resolution=_settle.ode_angle_resolution(sim.q[keep], rtol, atol),
        bend=sim.tool_deflection,
        drive=(sim.dtheta, sim.theta - sim.q),
        tool=(sim.x, sim.y),
    )


def _finish_sampled(plan: MovePlan, sim: Any) -> tuple[MoveResult, float | None]:
    return _finish(
        plan,
        sim.t,
        sim.q,
        sim.tau,
        _model_name(plan),
        state=sim.state,
        closed_loop=sim.closed_loop,
        output=sim.closed_loop_output,
        dt=sim.dt,
        angle_resolution=sim.angle_resolution,
    )


def _run_pass(
    plans: list[MovePlan], rtol: float, atol: float, ids: list[int] | None = None, previous: dict | None = None
) -> list[tuple[MoveResult, float | None]]:
    """One simulation of every plan (the grouping of :func:`run_moves`).  ``previous`` maps a plan's id (``ids``)
    to its nonlinear PD simulation of the pass before: an extended record continues it (simulate_batch's
    resume), and the new one is stored there."""
    results: list[Any] = [None] * len(plans)
    groups: dict[str, list[int]] = {}
    preview_groups: dict[tuple, list[int]] = {}
    designs: dict[tuple, Any] = {}

    def design(p: MovePlan) -> Any:  # one preview design per controller model, end pose, horizon and observer
        q_end = p.jref.q[-1]
        key = (id(p.robot), float(q_end[0]), float(q_end[1]), p.preview_horizon, p.dt, p.observer)
        if key not in designs:
            designs[key] = design_preview(
                p.robot, float(q_end[0]), float(q_end[1]), p.preview_horizon, p.dt, observer=p.observer
            )
        return designs[key]

    for i, p in enumerate(plans):
        if p.batchable:
            groups.setdefault((p.feedforward, p.model, p.z), []).append(i)
        elif p.controller == "pd":
            lin = simulate_linear_pd(p.plant, p.jref, p.t_end, dt=p.dt, feedforward=p.feedforward)
            results[i] = _finish_sampled(p, lin)
        elif p.linear:
            lin = simulate_preview(p.robot, p.jref, p.t_end, design=design(p), plant=p.plant)
            results[i] = _finish_sampled(p, lin)
        else:  # nonlinear preview runs of one controller and reference: one vectorised loop
            key = (id(p.robot), hash(p.jref.q.tobytes()), p.jref.q.shape, p.preview_horizon, p.observer)
            preview_groups.setdefault(key, []).append(i)
    for idx in preview_groups.values():
        p0 = plans[idx[0]]
        sims = simulate_preview_nonlinear(
            p0.robot, p0.jref, max(plans[i].t_end for i in idx), design=design(p0), plant=[plans[i].plant for i in idx]
        )
        for i, sim in zip(idx, sims):
            results[i] = _finish_sampled(plans[i], sim)
    for (ff, model, z), idx in groups.items():
        t_end = max(plans[i].t_end for i in idx)
        before = None if previous is None else [previous.get(ids[i]) for i in idx]
        # the histories of a run never extended end at its record; the others reach the batch's end, so
        # that an extension can continue them
        batch = simulate_batch(
            [plans[i].plant for i in idx],
            [plans[i].jref for i in idx],
            t_end,
            feedforward=ff,
            dt_out=plans[idx[0]].dt,
            rtol=rtol,
            atol=atol,
            model=model,
            z=z,
            resume=before if before and all(b is not None for b in before) else None,
            t_ends=[plans[i].t_end if plans[i].settle_limit <= plans[i].settle_window else t_end for i in idx],
        )
        for i, sim in zip(idx, batch):
            results[i] = _finish_servo(plans[i], sim, rtol, atol)
            if previous is not None:
                previous[ids[i]] = sim
    return results


def run_moves(
    plans: list[MovePlan], rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, on_done: Any = None
) -> list[MoveResult]:
    """Simulate planned moves until their settling is proved or refuted.

    The nonlinear PD runs with the same feedforward are integrated together
    (:func:`scaralab.control.plant.simulate_batch`), the nonlinear preview runs of one
    controller in one vectorised loop, the linear ones one by one.  A run whose record
    does not prove its settling (:mod:`scaralab.control.settling`) is simulated again
    with the record its modal envelope asks for, at most :data:`MAX_EXTENSIONS` times
    and up to the plan's ``settle_limit``.  ``on_done(i)`` is called as run ``i``
    finishes.

    Parameters
    ----------
    plans : list of MovePlan
        From :func:`~scaralab.control.moves.plan_move`.
    rtol, atol : float
        Integration tolerances of the nonlinear PD runs ([-], [rad]).
    on_done : callable, optional
        Called with the plan's index as each run finishes (progress).

    Returns
    -------
    list of MoveResult
        One per plan, in order.
    """
    sims: dict[int, Any] = {}  # the last simulation of each nonlinear PD plan, continued when it is extended
    return _until_settled(plans, lambda batch, ids: _run_pass(batch, rtol, atol, ids, sims), on_done)


def _fixed_step_pass(plans: list[MovePlan], step: float) -> list[tuple[MoveResult, float | None]]:
    """One RK4 simulation of every plan (those of one feedforward, reference step and plant model together)."""
    results: list[Any] = [None] * len(plans)
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(plans):
        groups.setdefault((p.feedforward, round(p.dt, 12), float(p.jref.t[0]), p.model, p.z), []).append(i)
    for (ff, _, t0, model, z), idx in groups.items():
        dt = plans[idx[0]].dt
        t_end = max(plans[i].t_end for i in idx)
        robots, refs = [plans[i].plant for i in idx], [plans[i].jref for i in idx]
        run = simulate_moves(robots, refs, t_end, feedforward=ff, step=step, dt_out=dt, torques=True, model=model, z=z)
        fine = simulate_moves(robots, refs, t_end, feedforward=ff, step=0.5 * step, dt_out=dt, model=model, z=z)
        nf = run.n_bending
        for b, i in enumerate(idx):
            p = plans[i]
            m = record_length(t0, p.t_end, step, dt)
            mf = min(m, record_length(t0, p.t_end, 0.5 * step, dt))
            st = run.state[:m, b]
            q_end = p.jref.q[-1]
            # the order of the linearised closed loop (servo_tail_state): q, θm, η, their rates, servo states
            state = np.hstack(
                [
                    st[:, 0:2] - q_end,
                    st[:, 2:4] - q_end,
                    st[:, 8 : 8 + nf],
                    st[:, 4:6],
                    st[:, 6:8],
                    st[:, 8 + nf : 8 + 2 * nf],
                    st[:, 8 + 2 * nf :],
                ]
            )
            keep = run.t[:mf] <= p.t_end + 1e-9
            err = 16.0 / 15.0 * np.abs(fine.state[:mf, b, 0:2] - st[:mf, 0:2])[keep].max(axis=0)
            a, c = _pd_tail(p)
            bend = None if run.tool_deflection is None else run.tool_deflection[:m, b]
            results[i] = _finish(
                p,
                run.t[:m],
                st[:, 0:2],
                run.tau[:m, b],
                f"{_model_name(p)}, fixed-step RK4 (h = {1e3 * step:g} ms)",
                state=state,
                closed_loop=a,
                output=c,
                dt=None,
                angle_resolution=err,
                bend=bend,
                drive=(st[:, 6:8], st[:, 2:4] - st[:, 0:2]),
            )
    return results


def run_moves_fixed_step(plans: list[MovePlan], *, step: float | None = None, on_done: Any = None) -> list[MoveResult]:
    """The nonlinear PD plans of :func:`run_moves`, integrated together by fixed-step RK4.

    The same plant and measures as :func:`run_moves` — the residual over the settle window, the
    settling time proved by the closed loop's modal envelope, the record extended as the envelope asks
    (at most :data:`MAX_EXTENSIONS` times, up to the plan's ``settle_limit``) — with every move in one
    vectorised loop (:func:`scaralab.control.batch.simulate_moves`, RK4 at ``step``).  A move's result
    is the one it has alone, bit for bit, whatever else is in the batch.  Numerical resolution: the
    Richardson estimate ε_j = 16/15 max_t |q_j(h) − q_j(h/2)| of each move over its record (a second
    run at half the step), mapped to the tool point (:func:`scaralab.control.settling.tip_resolution`).

    Parameters
    ----------
    plans : list of MovePlan
        From :func:`~scaralab.control.moves.plan_move`, every one a nonlinear PD run (``batchable``).
    step : float, optional
        RK4 step [s] (default :data:`scaralab.control.batch.DEFAULT_BATCH_STEP_S`, 1 ms).
    on_done : callable, optional
        Called with the plan's index as each run finishes (progress).

    Returns
    -------
    list of MoveResult
        One per plan, in order.

    Raises
    ------
    ConfigError
        A plan that is not a nonlinear PD run, or a step too long for an arm's fastest pole
        (:func:`scaralab.control.batch.check_step`).
    """
    h = DEFAULT_BATCH_STEP_S if step is None else float(step)
    for p in plans:
        if not p.batchable:
            raise ConfigError(
                "integrator: rk4 integrates the nonlinear PD servo only (not the preview controller "
                "nor the linearised model)"
            )
    return _until_settled(plans, lambda batch, ids: _fixed_step_pass(batch, h), on_done)


def _until_settled(plans: list[MovePlan], run_pass: Any, on_done: Any) -> list[MoveResult]:
    """Run the plans, then again with the record each unproved run's modal envelope asks for (at most
    :data:`MAX_EXTENSIONS` times): the extension loop of :func:`run_moves` and :func:`run_moves_fixed_step`.
    ``run_pass(plans, ids)`` gives a (result, next record length or None) per plan (``ids``: their indices)."""
    current = list(plans)
    results: list[MoveResult | None] = [None] * len(plans)
    pending = list(range(len(plans)))
    for attempt in range(MAX_EXTENSIONS + 1):
        done = run_pass([current[i] for i in pending], pending)
        again = []
        for i, (res, nxt) in zip(pending, done):
            results[i] = res
            if nxt is not None and attempt < MAX_EXTENSIONS:
                current[i] = current[i].with_record(nxt)
                again.append(i)
            else:
                _notify(on_done, i)
        pending = again
        if not pending:
            break
    return results  # type: ignore[return-value]


def _notify(callback: Any, i: int) -> None:
    if callback is not None:
        callback(i)


def run_move(
    robot: Any, ref: ToolReference, options: MoveOptions | None = None, *, plant: Any = None, label: str | None = None
) -> MoveResult:
    """Shape, plan and simulate a move; return its measures.

    Parameters
    ----------
    robot : Scara
        The model the shaper (or preview controller) is designed on, and the
        inverse kinematics solved with.
    ref : ToolReference
        The unshaped tool reference (:func:`~scaralab.control.moves.point_to_point_reference`,
        :func:`~scaralab.control.moves.standard_cycle_reference`).
    options : MoveOptions, optional
        Shaper, controller, plant model, windows, band, integrator and tolerances
        (default ``MoveOptions()``).
    plant : Scara, optional
        The arm actually simulated when it differs from the model ``robot`` the
        shaper or preview controller is designed on (robustness studies).
    label : str, optional
        Name of the run (default the shaper's name, or "unshaped").

    Returns
    -------
    MoveResult
        Measures and histories of the move.

    Raises
    ------
    ConfigError, UnreachableError, JointLimitError, SingularPoseError
        From :func:`~scaralab.control.moves.plan_move` (before any simulation).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.control.moves import MoveOptions, point_to_point_reference
    >>> arm = Scara.paper()
    >>> ref = point_to_point_reference((1.2, 0.0), (1.2, 0.05), 0.1)
    >>> r = run_move(arm, ref, MoveOptions(shaper="zv", settle_window=0.2, settle_limit=0.2))
    >>> r.label, r.band_mm
    ('zv', 0.02)
    """
    opts = MoveOptions() if options is None else options
    plan = plan_move(robot, ref, opts, plant=plant, label=label)
    rtol, atol = opts.rtol, opts.atol
    if opts.integrator == "rk4":
        return run_moves_fixed_step([plan])[0]
    if not plan.batchable:
        return run_moves([plan], rtol, atol)[0]
    sim = None
    for attempt in range(MAX_EXTENSIONS + 1):
        # an extended record continues the integration of the shorter one (simulate's resume)
        sim = simulate(
            plan.plant,
            plan.jref,
            plan.t_end,
            feedforward=opts.feedforward,
            dt_out=plan.dt,
            rtol=rtol,
            atol=atol,
            model=plan.model,
            z=plan.z,
            resume=sim,
        )
        result, nxt = _finish_servo(plan, sim, rtol, atol)
        if nxt is None or attempt == MAX_EXTENSIONS:
            return result
        plan = plan.with_record(nxt)
    raise AssertionError("unreachable")
