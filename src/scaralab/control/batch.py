"""Many moves at once: the nonlinear servo-driven arm integrated for B moves as one vectorised fixed-step loop.

The model is the one of :func:`scaralab.control.plant.simulate` — the same
:class:`~scaralab.control.plant.ArmPlant` equations (:meth:`ArmPlant.derivative`,
:meth:`ArmPlant.servo_torque`: the continuous PD servo with its feedforward)
and the same :class:`~scaralab.control.plant.ReferenceTable` interpolation of
the references — with the moves on the leading batch axis.  Only the
integrator differs: classical RK4 at a fixed step ``step`` (default 1 ms, the
reference sample step)
instead of adaptive RK45.  solve_ivp on a batch must take the step of the
worst move with its tolerance divided by √B, which made 200 moves take tens of
seconds; the fixed step is the same for every move and costs four right-hand
sides per step for the whole batch.

*Accuracy.*  The fastest closed-loop pole of the Table 1 arm is about 235 rad/s,
so h |λ| ≈ 0.24 at 1 ms, well inside RK4's stability region (2.78), and the
global error is O(h⁴): against :func:`simulate` at rtol = 1e-11 the residual
amplitude of a 300 mm move agrees to about 2e-9 relative at 0.5 ms (tested to
1e-6 at 0.25 ms and at the default step).  :func:`simulate_moves` refuses a step with h |λ| > 1
(:func:`scaralab.control.plant.fastest_pole` at the start and end poses).

*Numerical resolution.*  :func:`batch_resolution` is the Richardson estimate of
the angle error, 16/15 max |q(h) − q(h/2)| on a sample of the moves, mapped to
the tool point as in :mod:`scaralab.control.settling`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.kernels import engine
from scaralab.kernels import servo as servo_law
from scaralab.outputs.serialize import frozen_arrays
from scaralab.control.plant import FEEDFORWARDS, ArmPlant, ReferenceTable, fastest_pole
from scaralab.control.plant.reference import _link_start, _reference_rows
from scaralab.control.settling import tip_resolution
from scaralab.kinematics.closed_form import forward

__all__ = [
    "DEFAULT_BATCH_STEP_S",
    "BatchRun",
    "simulate_moves",
    "rk4_compiled",
    "residual_amplitudes",
    "batch_resolution",
    "batch_resolutions",
    "check_step",
    "record_length",
]

DEFAULT_BATCH_STEP_S = 1e-3  # RK4 step of the batched moves [s] (the reference sample step)
MAX_STEP_POLE = 1.0  # largest h |lambda| accepted (RK4 is stable to 2.78; accuracy asks for less)


@dataclass(frozen=True)
@frozen_arrays
class BatchRun:
    """Histories of B moves on a common output grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times [s].
    state : ndarray, shape (n, B, S)
        The :class:`~scaralab.control.plant.ArmPlant` state per move: (q, θm, q', θm') [rad, rad/s],
        then the bending coordinates and rates, integrators and current-loop torques (S = 8 for a PD
        servo on rigid links).
    step_s : float
        RK4 step [s].
    tau : ndarray, shape (n, B, 2), or None
        Servo torques [N m, link side] at the output samples (``simulate_moves(..., torques=True)``).
    tool_deflection : ndarray, shape (n, B, 2), optional
        Tool-point displacement by the bending of links and quill [m], dynamic and quasi-static bending
        vectors (None: rigid links).
    n_bending : int
        Dynamic bending coordinates per move in the state (0: rigid links, or every vector quasi-static).
    """

    t: np.ndarray
    state: np.ndarray
    step_s: float
    tau: np.ndarray | None = None
    tool_deflection: np.ndarray | None = None
    n_bending: int = 0

    @property
    def q(self) -> np.ndarray:
        """Link angles [rad], shape (n, B, 2)."""
        return self.state[..., 0:2]


def _check_refs(references: list) -> tuple[float, float, int]:
    if not references:
        raise ConfigError("references: at least one move is needed")
    t0 = float(references[0].t[0])
    dt = float(references[0].t[1] - references[0].t[0])
    for r in references:
        if abs(float(r.t[0]) - t0) > 1e-12 or abs(float(r.t[1] - r.t[0]) - dt) > 1e-12 * max(1.0, dt):
            raise ConfigError("references: must share their start time and sample step")
    return t0, dt, max(r.t.size for r in references)


def simulate_moves(
    robots: Any,
    references: list,
    t_end: float,
    *,
    feedforward: str = "rigid",
    step: float = DEFAULT_BATCH_STEP_S,
    dt_out: float | None = None,
    torques: bool = False,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> BatchRun:
    """Integrate B moves of the servo-driven arm together (module docstring).

    Parameters
    ----------
    robots : Scara or list of Scara
        One arm for every move, or one per move (length B).
    references : list of JointReference, length B
        Joint references sharing their start time and sample step; each is held at its end
        values after its last sample.
    t_end : float
        Common final time [s].
    feedforward : {"none", "motor", "rigid", "flatness"}
    step : float
        RK4 step [s]; the output step must be a multiple of it.
    dt_out : float, optional
        Output step [s] (default: the references' sample step).
    torques : bool
        Also return the servo torques at the output samples (``BatchRun.tau``).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model (:class:`~scaralab.control.plant.ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    BatchRun
        Each move's samples are those it has alone: the arithmetic of one move does not depend on the
        others of the batch, nor on ``t_end`` (tested bit for bit).

    Raises
    ------
    ConfigError
        Mismatched references, an unknown feedforward, a step too long for the arm's fastest pole.
    """
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    t0, dt, n_grid = _check_refs(references)
    nb = len(references)
    robots = list(robots) if isinstance(robots, (list, tuple)) else [robots] * nb
    if len(robots) != nb:
        raise ConfigError("robots: need one robot, or one per reference")
    h = float(step)
    dt_out = dt if dt_out is None else float(dt_out)
    ratio = dt_out / h
    if not (math.isfinite(h) and h > 0.0 and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
        raise ConfigError(f"step: must be > 0 s and divide the output step {dt_out:g} s (got {step!r})")
    if not (math.isfinite(t_end) and t_end > t0):
        raise ConfigError(f"t_end: must be > the reference start {t0:g} s (got {t_end:g})")
    check_step(robots, references, h, model=model, z=z)
    cache: dict[tuple[int, int], np.ndarray] = {}  # the rows depend on the arm too (the feedforward)
    data_all = []
    for robot, ref in zip(robots, references):
        data = cache.get((id(robot), id(ref)))
        if data is None:
            data = cache[(id(robot), id(ref))] = _reference_rows(robot, ref, feedforward, True)
        data_all.append(data)
    n_grid = max(n_grid, max(data.shape[0] for data in data_all))  # flatness rows: held samples after
    rows = np.empty((n_grid, nb, 6))
    for b, data in enumerate(data_all):
        rows[: data.shape[0], b] = data
        rows[data.shape[0] :, b] = data[-1]
    table = ReferenceTable(t0 + dt * np.arange(n_grid), rows)
    # a move is held at its own last row from its own end on, exactly as when it runs alone (interpolating
    # between two equal padded rows may differ from them in the last bit)
    last = np.array([data.shape[0] - 1 for data in data_all], dtype=float)
    final = rows[last.astype(int), np.arange(nb)]
    held = bool(np.any(last < n_grid - 1))

    def refs_at(tt: float) -> np.ndarray:
        r = table(tt)
        if held:
            done = (tt - table.t0) / table.dt >= last
            if done.any():
                r = np.where(done[:, None], final, r)
        return r

    plant = ArmPlant(robots, model=model, z=z)
    every = int(round(ratio))
    n_steps = _n_steps(t0, t_end, h, every)
    st = _link_start(plant.rest_state(rows[0]), references, feedforward)
    # one compiled call where the kernels run the plant's law, else the same steps here (the same bits)
    out = rk4_compiled(plant, st, table, last if held else np.full(nb, float(n_grid - 1)), h, n_steps, every)
    if out is None:
        out = np.empty((n_steps // every + 1, nb, plant.n_state))
        out[0] = st

        def f(tt: float, s: np.ndarray) -> np.ndarray:
            return plant.closed_loop(s, refs_at(tt))

        for k in range(n_steps):
            t = t0 + k * h
            k1 = f(t, st)
            k2 = f(t + 0.5 * h, st + 0.5 * h * k1)
            k3 = f(t + 0.5 * h, st + 0.5 * h * k2)
            k4 = f(t + h, st + h * k3)
            st = st + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if (k + 1) % every == 0:
                out[(k + 1) // every] = st
    t_out = t0 + dt_out * np.arange(out.shape[0])
    # the torques the drives apply (the current loop's lagged torque where one is modelled)
    tau = (
        plant.applied_torque(out, plant.servo_torque(out, np.stack([refs_at(float(tt)) for tt in t_out])))
        if torques
        else None
    )
    bend = plant.tool_deflection(out) if (plant.nf or plant.nq) else None
    return BatchRun(t_out, out, h, tau=tau, tool_deflection=bend, n_bending=plant.nf)


def rk4_compiled(
    plant: ArmPlant, st: np.ndarray, table: ReferenceTable, lasts: np.ndarray, h: float, n_steps: int, every: int
) -> np.ndarray | None:
    """:func:`simulate_moves`' fixed-step RK4 in one compiled call, or None where the kernels do not run the plant's
    law (:attr:`scaralab.control.plant.ArmPlant.kernel_law`: the caller steps it itself).

    :func:`scaralab.kernels.servo.rk4_rows`: the operations of the loop in :func:`simulate_moves` in its order
    (the same bits, tested).

    Parameters
    ----------
    plant : ArmPlant
        The B arms.
    st : ndarray, shape (B, n_state)
        State at ``table.t0``.
    table : ReferenceTable
        Reference rows (q_ref [rad], q_ref' [rad/s], τ_ff [N m]), shape (n, B, 6).
    lasts : ndarray, shape (B,)
        Each arm's own last sample (index): from it on its rows are held at that sample's.
    h : float
        Step [s].
    n_steps, every : int
        Steps, and steps between two output states.

    Returns
    -------
    ndarray, shape (n_steps // every + 1, B, n_state), or None
        The states at ``table.t0`` and after every ``every`` steps.
    """
    law = plant.law_arguments(table)  # (rows, t0, dt, last) + the law's sizes, flags and constants
    if law is None or st.shape != (plant.n, plant.n_state):
        return None
    n = st.size
    m = n_steps // every + 1
    out = np.empty(m * n)
    rows, grid = law[0], law[1:4]
    flags = law[4:14] + law[15:]  # without the energy flag (law[14]): the loop integrates the states alone
    scratch = (np.empty((4, n)), np.empty(n), np.empty(n), np.empty(plant.n * 6))
    args = (np.ascontiguousarray(st, dtype=float).reshape(-1), rows, *grid, np.asarray(lasts, dtype=float),
            float(h), int(n_steps), int(every)) + flags + scratch + (out,)  # fmt: skip
    engine.call("rk4_rows", 4 * n_steps * plant.n, args, (len(args) - 1,), servo_law)
    return out.reshape(m, plant.n, plant.n_state)


def _n_steps(t0: float, t_end: float, h: float, every: int) -> int:
    """RK4 steps of a run from ``t0`` to ``t_end`` [s] at step ``h``, a multiple of ``every`` (the output stride)."""
    n = int(math.ceil((t_end - t0) / h - 1e-9))
    return n + (-n) % every


def record_length(t0: float, t_end: float, step: float, dt_out: float) -> int:
    """Output samples of :func:`simulate_moves` from ``t0`` to ``t_end`` (the same count for any batch).

    Parameters
    ----------
    t0, t_end : float
        Start and final time [s].
    step : float
        RK4 step [s].
    dt_out : float
        Output step [s] (a multiple of ``step``).

    Returns
    -------
    int
        Number of output samples (the first at ``t0``).
    """
    every = int(round(dt_out / step))
    return _n_steps(t0, t_end, step, every) // every + 1


def check_step(robots: Any, references: list, step: float, *, model: str = "flexible-joint", z: float = 0.0) -> None:
    """Refuse a step too long for the fastest closed-loop pole of an arm at its moves' start and end poses.

    Parameters
    ----------
    robots : Scara or list of Scara
        One arm for every move, or one per move.
    references : list of JointReference
        The moves.
    step : float
        RK4 step [s].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model (:class:`~scaralab.control.plant.ArmPlant`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    None
        The step is short enough for every arm.

    Raises
    ------
    ConfigError
        When h |λ| > :data:`MAX_STEP_POLE` for some arm (:func:`scaralab.control.plant.fastest_pole`).
    """
    robots = list(robots) if isinstance(robots, (list, tuple)) else [robots] * len(references)
    h = float(step)
    # the fastest pole depends on |q2| only: check each arm on the elbow angles (to 0.05 rad) the moves start and end at
    poses: dict[int, tuple[Any, set]] = {}
    for robot, ref in zip(robots, references):
        entry = poses.setdefault(id(robot), (robot, set()))
        entry[1].update({round(abs(float(ref.q[0, 1])) / 0.05), round(abs(float(ref.q[-1, 1])) / 0.05)})
    for robot, q2s in poses.values():
        lam = max(fastest_pole(robot, 0.0, 0.05 * v, model=model, z=z) for v in q2s)
        if not h * lam <= MAX_STEP_POLE:
            raise ConfigError(
                f"step: {h:g} s is too long for the arm's fastest closed-loop pole {lam:.3g} rad/s "
                f"(h |lambda| must be <= {MAX_STEP_POLE:g})"
            )


def residual_amplitudes(robot: Any, run: BatchRun, targets: Any, reference_end: Any, window: float) -> np.ndarray:
    """Peak tool-point deviation from the target over the window after each move's reference ends [m].

    Parameters
    ----------
    robot : Scara
        The simulated arm (forward kinematics).
    run : BatchRun
    targets : array_like, shape (B, 2)
        Final tool points [m].
    reference_end : array_like, shape (B,)
        Time each (shaped) reference ends [s].
    window : float
        Residual window [s].

    Returns
    -------
    ndarray, shape (B,)
        [m] (NaN where the window has no sample).
    """
    x, y = forward(robot, run.q[..., 0], run.q[..., 1])
    if run.tool_deflection is not None:
        x, y = x + run.tool_deflection[..., 0], y + run.tool_deflection[..., 1]
    tg = np.asarray(targets, dtype=float)
    dev = np.hypot(x - tg[None, :, 0], y - tg[None, :, 1])
    end = np.asarray(reference_end, dtype=float)[None, :]
    inside = (run.t[:, None] >= end - 1e-12) & (run.t[:, None] <= end + window + 1e-12)
    with np.errstate(invalid="ignore"):
        return np.where(inside.any(axis=0), np.where(inside, dev, -np.inf).max(axis=0), np.nan)


def batch_resolution(
    robot: Any,
    references: list,
    t_end: float,
    run: BatchRun,
    sample: int = 8,
    feedforward: str = "rigid",
    model: str = "flexible-joint",
    z: float = 0.0,
) -> float:
    """Numerical resolution of the batched tool-point deviations [m] (Richardson on ``sample`` moves).

    Parameters
    ----------
    robot : Scara
    references : list of JointReference
        The references of ``run``.
    t_end : float
        Its final time [s].
    run : BatchRun
    sample : int
        Moves re-run at half the step (evenly picked).
    feedforward : str
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model of ``run``.
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    float
        (a + b) ε1 + b ε2 [m], ε_j = 16/15 max |q_j(h) − q_j(h/2)| over the sample.
    """
    return batch_resolutions([robot], [references], [t_end], [run], sample, feedforward, model=model, z=z)[0]


def batch_resolutions(
    robots: list,
    references: list,
    t_ends: list,
    runs: list,
    sample: int = 8,
    feedforward: str = "rigid",
    *,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> list[float]:
    """:func:`batch_resolution` of several groups of moves (one arm each), their half-step runs integrated together.

    Each group's value is the one :func:`batch_resolution` gives it alone (a move's arithmetic does not
    depend on the batch).

    Parameters
    ----------
    robots : list of Scara, length G
        The arm of each group.
    references : list of list of JointReference, length G
        The references of each group's run.
    t_ends : list of float, length G
        Each group's final time [s].
    runs : list of BatchRun, length G
        Each group's run (its own record: :func:`record_length` samples).
    sample : int
        Moves of each group re-run at half the step (evenly picked).
    feedforward : str
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model of ``runs``.
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    list of float
        (a + b) ε1 + b ε2 [m] per group, ε_j = 16/15 max |q_j(h) − q_j(h/2)| over its sample.
    """
    picks, fine_robots, fine_refs = [], [], []
    for robot, refs in zip(robots, references):
        idx = np.unique(np.linspace(0, len(refs) - 1, min(sample, len(refs))).round().astype(int))
        picks.append(idx)
        fine_robots += [robot] * idx.size
        fine_refs += [refs[i] for i in idx]
    h = 0.5 * runs[0].step_s
    dt_out = float(runs[0].t[1] - runs[0].t[0])
    fine = simulate_moves(
        fine_robots, fine_refs, max(t_ends), feedforward=feedforward, step=h, dt_out=dt_out, model=model, z=z
    )
    out, lo = [], 0
    for robot, idx, t_end, run in zip(robots, picks, t_ends, runs):
        n_fine = record_length(float(fine.t[0]), t_end, h, dt_out)
        m = min(n_fine, run.t.size)
        err = 16.0 / 15.0 * np.abs(fine.q[:m, lo : lo + idx.size] - run.q[:m, idx]).max(axis=(0, 1))
        out.append(float(tip_resolution(robot, float(err[0]), float(err[1]))))
        lo += idx.size
    return out
