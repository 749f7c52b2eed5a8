"""Simulating the servo-driven arm: :func:`simulate` (one run) and :func:`simulate_batch` (B runs as one ODE).

Both build an :class:`~scaralab.control.plant.arm.ArmPlant` and a
:class:`~scaralab.control.plant.reference.ReferenceTable`, check the work first
(:func:`~scaralab.control.plant.integrate.check_integration_cost`), integrate with the one integrator
(:mod:`scaralab.control.plant.integrate`) and return :class:`ServoSimulation` histories, which a later
call can continue (``resume=``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.control.plant.arm import ArmPlant
from scaralab.control.plant.integrate import (
    MAX_STEP_SAMPLES,
    STIFF_METHOD,
    _integrate,
    check_integration_cost,
    integration_method,
)
from scaralab.control.plant.reference import (
    FEEDFORWARDS,
    JointReference,
    ReferenceTable,
    _link_start,
    _reference_rows,
)
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import forward

__all__ = ["ServoSimulation", "simulate", "simulate_batch"]


@dataclass(frozen=True)
class ServoSimulation:
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times [s].
    q, dq : ndarray, shape (n, 2)
        Link angles [rad] and rates [rad/s].
    theta, dtheta : ndarray, shape (n, 2)
        Motor angles and rates referred to the link side [rad], [rad/s].
    q_ref : ndarray, shape (n, 2)
        The link reference at the output times [rad] (with ``"flatness"`` the servo tracks the motor
        reference that leads it by the wind-up; this is still the links' reference).
    tau : ndarray, shape (n, 2)
        Motor torques referred to the link side [N m].
    x, y : ndarray, shape (n,)
        Tool point from the link angles (forward kinematics) [m].
    work, dissipated : ndarray, shape (n,) or None
        Input work ∫ τᵀθm' dt and energy dissipated in the joint dampers [J]
        (with ``energy=True``).
    nfev : int
        Right-hand-side evaluations.
    feedforward : str
        The feedforward used ("none", "motor", "rigid" or "flatness").
    rtol, atol : float
        The integration tolerances used (atol on [rad], [rad/s], [J]).
    extra : ndarray, shape (n, S - 8)
        The rest of the plant state (:class:`ArmPlant`): bending coordinates and rates, integrators
        [rad], current-loop torques [N m] (zero columns for a PD servo on rigid links).
    tool_deflection : ndarray, shape (n, 2)
        Tool-point displacement by the bending of links and quill [m], included in ``x``, ``y`` (the
        dynamic and the quasi-static bending vectors, :meth:`ArmPlant.tool_deflection`).
    n_bending : int
        Dynamic bending coordinates nf of a flexible-link plant (the first nf columns of ``extra``, then
        their rates; the quasi-static ones are not states).
    continuation : dict or None
        What ``resume=`` of :func:`simulate` and :func:`simulate_batch` continues: the RK45 integrator
        at the end of the record and what it was run for (None: a run that cannot be continued).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    y: np.ndarray
    work: np.ndarray | None
    dissipated: np.ndarray | None
    nfev: int
    feedforward: str
    rtol: float
    atol: float
    extra: np.ndarray | None = None
    tool_deflection: np.ndarray | None = None
    n_bending: int = 0
    #: what :func:`simulate` ``resume=`` continues from (the integrator at the end of the record)
    continuation: Any = dataclasses.field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready histories with unit-suffixed keys."""
        out = {
            "t_s": self.t,
            "q_rad": self.q,
            "dq_rad_s": self.dq,
            "theta_m_rad": self.theta,
            "dtheta_m_rad_s": self.dtheta,
            "q_ref_rad": self.q_ref,
            "tau_nm": self.tau,
            "x_m": self.x,
            "y_m": self.y,
            "feedforward": self.feedforward,
            "rtol": self.rtol,
            "atol": self.atol,
            "nfev": self.nfev,
        }
        if self.work is not None:
            out["work_j"] = self.work
            out["dissipated_j"] = self.dissipated
        return out


def _histories(
    plant: ArmPlant,
    robots: list,
    sol: Any,
    table: ReferenceTable,
    servo: bool,
    energy: bool,
    feedforward: str,
    rtol: float,
    atol: float,
    lengths: list[int] | None = None,
    link_table: ReferenceTable | None = None,
) -> list[ServoSimulation]:
    """The histories of every run of a batch (B = len(robots)) on the output times of ``sol`` (run b: the
    first ``lengths[b]`` of them); ``link_table`` (rows (n, B, 2)): the links' reference where the servo's
    rows hold another (the flatness feedforward's motor reference)."""
    nb = plant.n
    ns = plant.n_state
    ys = np.moveaxis(sol.y[: ns * nb].reshape(nb, ns, -1), -1, 0)  # (n, B, S)
    refs_all = table.many(sol.t)  # (n, B, 6)
    q_ref_all = refs_all[..., 0:2] if link_table is None else link_table.many(sol.t)
    # the torque the integration used: the same servo law (and limits) as the right-hand side; with a
    # current loop the torque acting (its state)
    if servo:
        tau_all = plant.applied_torque(ys, plant.servo_torque(ys, refs_all))
    else:
        tau_all = np.zeros(ys.shape[:2] + (2,))
    bend_all = plant.tool_deflection(ys)
    extra_all = sol.y[ns * nb :].reshape(nb, 2, -1) if energy else None
    out = []
    for b, robot in enumerate(robots):
        m = sol.t.size if lengths is None else lengths[b]
        y = ys[:m, b]  # (m, S)
        q, theta, dq, dtheta = y[:, 0:2], y[:, 2:4], y[:, 4:6], y[:, 6:8]
        x, yy = forward(robot, q[:, 0], q[:, 1])
        bend = bend_all[:m, b]
        extra = extra_all[b, :, :m] if energy else None
        out.append(
            ServoSimulation(
                t=sol.t[:m],
                q=q,
                dq=dq,
                theta=theta,
                dtheta=dtheta,
                q_ref=q_ref_all[:m, b],
                tau=tau_all[:m, b],
                x=x + bend[:, 0],
                y=yy + bend[:, 1],
                work=extra[0] if energy else None,
                dissipated=extra[1] if energy else None,
                nfev=int(sol.nfev),
                feedforward=feedforward if servo else "servo off",
                rtol=rtol,
                atol=atol,
                extra=y[:, 8:],
                tool_deflection=bend,
                n_bending=plant.nf,
            )
        )
    return out


def _joined(old: ServoSimulation, new: ServoSimulation) -> ServoSimulation:
    """The histories of ``old`` followed by those of ``new`` (a resumed run; every history is per sample)."""

    def cat(name: str) -> Any:
        a, b = getattr(old, name), getattr(new, name)
        return None if a is None else np.concatenate([a, b])

    names = (
        "t",
        "q",
        "dq",
        "theta",
        "dtheta",
        "q_ref",
        "tau",
        "x",
        "y",
        "work",
        "dissipated",
        "extra",
        "tool_deflection",
    )
    return dataclasses.replace(new, **{nm: cat(nm) for nm in names})


def simulate(
    robot: Any,
    reference: JointReference,
    t_end: float | None = None,
    *,
    feedforward: str = "rigid",
    servo: bool = True,
    initial_state: Any = None,
    t_eval: Any = None,
    dt_out: float = 1e-3,
    energy: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    method: str | None = None,
    model: str = "flexible-joint",
    z: float = 0.0,
    resume: ServoSimulation | None = None,
) -> ServoSimulation:
    """Simulate the servo-driven arm following ``reference``.

    RK45 is :class:`scaralab.control._ode.DormandPrince` (scipy's RK45, operation for operation): its step
    is at most :data:`MAX_STEP_SAMPLES` reference samples while the reference changes and set by the
    tolerances alone once it is held after its last sample; ``resume`` continues a previous run's
    integration to a later ``t_end`` (a record extended to prove settling), which gives the run to
    ``t_end`` that had been asked for at once (to the last bits of the output times).  Links that accelerate as
    rigid ones (:attr:`ArmPlant.kernel_law`) are integrated on the kernels' closed loop (:meth:`ArmPlant.law_arguments`; interpreted for one run,
    compiled steps for a batch: :data:`~scaralab.control.plant.integrate.COMPILED_MIN_RUNS`).

    Parameters
    ----------
    robot : Scara
    reference : JointReference
        q_ref(t) and its derivatives (linearly interpolated between samples,
        held at the end values after the last sample; :class:`ReferenceTable`).
    t_end : float, optional
        Final time [s] (default: the end of the reference).
    feedforward : {"none", "motor", "rigid", "flatness"}
        :func:`~scaralab.control.plant.reference.feedforward_torque` (``"flatness"``: the servo tracks the
        motor reference of :func:`~scaralab.control.plant.reference.flatness_reference`).
    servo : bool
        False: τ = 0 (motors free; the energy test).
    initial_state : array_like, shape (S,), optional
        The :class:`ArmPlant` state ((q, θm, q', θm', ...), :attr:`ArmPlant.n_state` entries) at
        t = reference.t[0]; default: at rest on the reference.
    t_eval : array_like, optional
        Output times [s]; default a uniform grid of step ``dt_out``.
    dt_out : float
        Output step [s] when ``t_eval`` is not given.
    energy : bool
        Integrate the input work and the dissipated energy with the state.
    rtol, atol : float
        solve_ivp tolerances (atol on angles [rad], rates [rad/s], energies [J]).
    method : str, optional
        solve_ivp method; default :func:`integration_method` ("RK45", or "Radau" for stiff bending links).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        Rigid links, or the reduced bending links and quill (:class:`ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model (free length -z).
    resume : ServoSimulation, optional
        A previous result of this function for the same robot, ``reference`` (the same object) and options,
        with the default output grid, ending before ``t_end``: its integration is continued (RK45; other
        methods run again from the start) and its histories are kept.

    Returns
    -------
    ServoSimulation
        Histories on the output times.

    Raises
    ------
    ConfigError
        ``feedforward`` unknown, ``t_end`` not after the start, a stiff arm beyond
        :data:`MAX_INTEGRATOR_STEPS`, or a ``resume`` of another run or of one not ending before ``t_end``.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    t0 = float(reference.t[0])
    t_end = float(reference.t[-1] if t_end is None else t_end)
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    check_integration_cost(robot, reference, t_end, servo=servo, model=model, z=z)
    if method is None:
        method = integration_method(robot, reference, t_end, servo=servo, model=model, z=z)
    rows = _reference_rows(robot, reference, feedforward, servo)
    t_rows = reference.t  # the flatness rows carry held samples after the reference's: the grid continued
    if rows.shape[0] != t_rows.size:
        t_rows = t_rows[0] + (t_rows[1] - t_rows[0]) * np.arange(rows.shape[0])
    table = ReferenceTable(t_rows, rows[:, None, :])
    plant = ArmPlant([robot], servo=servo, model=model, z=z)
    if initial_state is None:
        s0 = _link_start(plant.rest_state(rows[0]), [reference], feedforward if servo else "none")
    else:
        s0 = np.asarray(initial_state, dtype=float)
        if s0.size != plant.n_state:
            raise ConfigError(f"initial_state: needs {plant.n_state} entries for this plant (got {s0.size})")
        s0 = s0.reshape(plant.n_state)
    key = (robot, feedforward, servo, energy, rtol, atol, method, model, z, dt_out, initial_state is None)
    cont = None
    if resume is not None:
        cont = resume.continuation
        if (
            cont is None
            or cont["reference"] is not reference
            or cont["key"] != key
            or t_eval is not None
            or not cont["t"][-1] < t_end
        ):
            raise ConfigError(
                "resume: must be a simulation of the same robot, reference and options, with the "
                "default output grid, ending before t_end"
            )
        if method != "RK45":
            cont = None
    link_table = ReferenceTable(reference.t, reference.q[:, None, :]) if servo and feedforward == "flatness" else None
    if t_eval is None:
        n = max(2, int(round((t_end - t0) / dt_out)) + 1)
        t_eval = np.linspace(t0, t_end, n)
    t_eval = np.asarray(t_eval, dtype=float)
    if cont is None:
        sol = _integrate(
            plant,
            table,
            s0[None, :],
            t0,
            t_end,
            t_eval,
            servo=servo,
            energy=energy,
            rtol=rtol,
            atol=atol,
            method=method,
            max_step=MAX_STEP_SAMPLES * table.dt,
        )
        sim = _histories(plant, [robot], sol, table, servo, energy, feedforward, rtol, atol, link_table=link_table)[0]
    else:  # the new samples only, after the resumed run's histories
        sol = _integrate(
            plant,
            table,
            s0[None, :],
            t0,
            t_end,
            t_eval[resume.t.size :],
            servo=servo,
            energy=energy,
            rtol=rtol,
            atol=atol,
            method=method,
            max_step=MAX_STEP_SAMPLES * table.dt,
            resume=cont["solver"],
        )
        sim = _joined(
            resume,
            _histories(plant, [robot], sol, table, servo, energy, feedforward, rtol, atol, link_table=link_table)[0],
        )
    if sol.solver is None:
        return sim
    return dataclasses.replace(sim, continuation={"solver": sol.solver, "t": sim.t, "reference": reference, "key": key})


def simulate_batch(
    robots: list,
    references: list,
    t_end: float,
    *,
    feedforward: str = "rigid",
    dt_out: float = 1e-3,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    method: str | None = None,
    model: str = "flexible-joint",
    z: float = 0.0,
    resume: list | None = None,
    t_ends: list | None = None,
) -> list[ServoSimulation]:
    """Several independent runs of :func:`simulate` integrated together (one vectorised ODE).

    Every run has its own robot (plant) and reference; the references must share
    their start time and sample step (they are held at their end values up to
    ``t_end``).  The same plant code (:class:`ArmPlant`) and reference
    interpolation (:class:`ReferenceTable`) as :func:`simulate`, with the batch on
    the leading axis.  The tolerances are divided by √B for B runs, because solve_ivp
    controls the RMS error over all components; each run then meets about the
    tolerance it would alone (tested; with one run it *is* :func:`simulate`).

    Parameters
    ----------
    robots : list of Scara, length B
    references : list of JointReference, length B
    t_end : float
        Common final time [s].
    feedforward : {"none", "motor", "rigid", "flatness"}
        Feedforward of every run (:func:`feedforward_torque`).
    dt_out : float
        Output step [s].
    rtol, atol : float
        Tolerances per run (see above).
    method : str, optional
        solve_ivp method; default "RK45", or :data:`STIFF_METHOD` when a run needs it
        (:func:`integration_method`).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model of every run (:class:`ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model.
    resume : list of ServoSimulation, optional
        One per run: results of one earlier call with these robots and references among its runs (the
        same objects) and the same options, ending before ``t_end``; their integration is continued
        (RK45), the runs not listed are dropped from it (the tolerances are then those of B runs), and
        their histories are kept.  Anything else runs from the start.
    t_ends : list of float, optional
        One per run: the end of its histories [s] (at most ``t_end``, on the common grid; the batch is
        integrated to ``t_end``); default ``t_end`` for every run.

    Raises
    ------
    ConfigError
        Unknown ``feedforward``, no runs or unequal lengths, references that do
        not share start and step, ``t_end`` not after the start, or a stiff arm
        beyond :data:`MAX_INTEGRATOR_STEPS`.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    nb = len(references)
    if nb == 0 or len(robots) != nb:
        raise ConfigError("simulate_batch: need one robot per reference (at least one run)")
    t0 = float(references[0].t[0])
    dt = float(references[0].t[1] - references[0].t[0])
    for r in references:
        if abs(float(r.t[0]) - t0) > 1e-12 or abs(float(r.t[1] - r.t[0]) - dt) > 1e-12 * max(1.0, dt):
            raise ConfigError("simulate_batch: references must share their start time and sample step")
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    for robot, ref in zip(robots, references):
        check_integration_cost(robot, ref, t_end, model=model, z=z)
    if method is None:
        stiff = any(
            integration_method(r, ref, t_end, model=model, z=z) == STIFF_METHOD for r, ref in zip(robots, references)
        )
        method = STIFF_METHOD if stiff else "RK45"
    data_all = [_reference_rows(robot, ref, feedforward, True) for robot, ref in zip(robots, references)]
    n_grid = max(data.shape[0] for data in data_all)
    rows = np.empty((n_grid, nb, 6))
    for b, data in enumerate(data_all):
        rows[: data.shape[0], b] = data
        rows[data.shape[0] :, b] = data[-1]  # held at the end values
    table = ReferenceTable(t0 + dt * np.arange(n_grid), rows)
    link_table = None
    if feedforward == "flatness":  # the servo's rows hold the motor reference: the links' own, held likewise
        link_rows = np.empty((n_grid, nb, 2))
        for b, ref in enumerate(references):
            link_rows[: ref.t.size, b] = ref.q
            link_rows[ref.t.size :, b] = ref.q[-1]
        link_table = ReferenceTable(table.t0 + dt * np.arange(n_grid), link_rows)
    plant = ArmPlant(robots, model=model, z=z)
    n_out = max(2, int(round((t_end - t0) / dt_out)) + 1)
    t_eval = np.linspace(t0, t_end, n_out)
    lengths = None if t_ends is None else [int(np.searchsorted(t_eval, float(e) + 1e-9, side="right")) for e in t_ends]
    key = (feedforward, dt_out, rtol, atol, method, model, z)
    conts = [None if r is None else r.continuation for r in (resume or [None] * nb)]
    if (
        len(conts) == nb
        and method == "RK45"
        and all(
            c is not None
            and c["key"] == key
            and c["solver"] is conts[0]["solver"]
            and c["whole"]
            and c["reference"] is ref
            and c.get("robot") is rb
            and c["t"][-1] < t_end
            for c, ref, rb in zip(conts, references, robots)
        )
    ):
        # continue the earlier batch's integration of these runs: their state components only
        ns = plant.n_state
        keep = np.concatenate([np.arange(ns) + ns * c["index"] for c in conts])
        sol = _integrate(
            plant,
            table,
            None,
            t0,
            t_end,
            t_eval[conts[0]["t"].size :],
            servo=True,
            energy=False,
            rtol=rtol,
            atol=atol,
            method=method,
            max_step=MAX_STEP_SAMPLES * dt,
            resume=conts[0]["solver"],
            keep=keep,
        )
        start = conts[0]["t"].size
        sims = [
            _joined(old, new)
            for old, new in zip(
                resume,
                _histories(
                    plant,
                    robots,
                    sol,
                    table,
                    True,
                    False,
                    feedforward,
                    rtol,
                    atol,
                    None if lengths is None else [max(m - start, 0) for m in lengths],
                    link_table=link_table,
                ),
            )
        ]
    else:
        sol = _integrate(
            plant,
            table,
            _link_start(plant.rest_state(rows[0]), references, feedforward),
            t0,
            t_end,
            t_eval,
            servo=True,
            energy=False,
            rtol=rtol,
            atol=atol,
            method=method,
            max_step=MAX_STEP_SAMPLES * dt,
        )
        sims = _histories(
            plant, robots, sol, table, True, False, feedforward, rtol, atol, lengths, link_table=link_table
        )
    if sol.solver is None:
        return sims
    # a run whose histories stop before the batch's end cannot be continued (its last samples are not kept)
    return [
        dataclasses.replace(
            sim,
            continuation={
                "solver": sol.solver,
                "t": sim.t,
                "reference": ref,
                "robot": rb,
                "index": b,
                "key": key,
                "whole": sim.t.size == t_eval.size,
            },
        )
        for b, (sim, ref, rb) in enumerate(zip(sims, references, robots))
    ]
