"""What a study computes for each variant, vectorised over a block of variants and the poses.

Each evaluation names its outputs (name, unit, extra dimensions).  A block of variants is
evaluated at once: the mass matrices of all variants at all elbow angles are assembled by
:mod:`scaralab.models.flexible_joint` from stacked lumped inertias, and their eigenvalues are
solved together (:func:`scaralab.models.eigen.eigh_batched`: the closed form for 2 DOF), so a
task does variants x poses of vectorised work.

Evaluations
-----------
``modes``
    ``first_frequency_hz`` (the lowest first elastic frequency over the poses: the worst pose of
    the grid), ``first_frequency_max_hz``, ``first_frequency_spread`` ((max - min) / min over the
    poses) — :func:`scaralab.vibration.pose_maps.pose_frequencies_hz`.
``worst_pose``
    ``worst_q2_deg`` (the grid pose of the lowest first frequency; the grid resolution bounds it)
    and ``natural_frequencies_hz`` (every mode there, dimension ``mode``).
``tip_compliance``
    ``tip_compliance_max_m_per_n``: the largest principal static tool-point compliance over the
    poses (:func:`scaralab.vibration.tip_response.pose_tip_compliance`), and its inverse
    ``tip_stiffness_min_n_per_m``.
``resonance``
    ``resonance_margin``: the smallest relative distance of an elastic natural frequency, at any
    pose, from the excitation band [f_lo, f_hi] and its harmonics h = 1..H, |f - h f_e| / f over
    f_e in the band (0 inside it; the separation margin of :mod:`scaralab.vibration.resonance`),
    and ``resonance_ok`` (margin >= the band, default ±20 %).

Every variant also gets ``reach_m`` (a + b), ``moving_mass_kg`` (links, quill, tool, payload) and
``valid`` (False where the combination of values makes no valid robot; its outputs are NaN).

``cycle_time``
    ``cycle_time_s``: the shortest standard cycle within the drives' limits with the variant's shaper
    (:func:`scaralab.control.cycle_time.cycle_time`, a simulation search per variant on the coarser grid
    :data:`STUDY_CYCLE_GRID`; NaN and not feasible where the variant has no motor data or no feasible cycle).
``settled_residual``
    The standard cycle (or the move ``move_from`` -> ``move_to``) with the variant's shaper designed at
    the end pose, on the nonlinear servo-driven arm: ``residual_amplitude_mm``, ``settling_time_s``
    (NaN: not proved settled), ``move_time_s`` (the reference with the shaper's delay plus the settling
    time: :attr:`MoveResult.cycle_time_s`), ``move_settled``, ``shaper_delay_s`` and
    ``residual_resolution_mm`` — :func:`scaralab.control.moves.run_moves_fixed_step`, every move of the
    block in one RK4 loop; each number is the one ``scaralab move --integrator rk4`` prints.
``residual_map``
    The 300 mm moves ending at each point of a ``map_grid`` x ``map_grid`` grid over the workspace, with
    the variant's shaper (method ``map_method``, default the fixed shaper at the end pose; ``none``:
    unshaped): ``residual_map_max_mm``, ``residual_map_mean_mm``, ``residual_map_p95_mm``,
    ``residual_map_settling_max_s``, ``residual_map_not_settled`` and ``residual_map_resolution_mm`` —
    :func:`scaralab.control.residual_map.residual_maps` (every move of every variant of the block in one
    batched simulation; each map the one ``scaralab residual-map`` computes) and
    :meth:`~scaralab.control.residual_map.ResidualMap.statistics`.

The shaper type is a design variable (``shaper = { values = ["none", "zvd", "ei"] }``, a dimension of
labels) or the study-wide ``evaluations.shaper`` (default none).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaralab.errors import ConfigError, ScaraError
from scaralab.control.batch import check_step, DEFAULT_BATCH_STEP_S
from scaralab.control.moves import (
    MoveOptions,
    check_endpoint,
    joint_reference,
    plan_move,
    point_to_point_reference,
    run_moves_fixed_step,
    standard_cycle_reference,
)
from scaralab.control.residual_map import BRANCHES, evaluate_moves_many, map_moves, MIN_SIN_Q2
from scaralab.models import flexible_joint as fj
from scaralab.models.rigid_arm import lumped_arm, LumpedArm
from scaralab.studies.variables import variant_robots
from scaralab.models.eigen import eigh_batched, natural_frequencies_hz
from scaralab.vibration.pose_maps import rigid_body_modes
from scaralab.vibration.tip_response import pose_tip_compliance

__all__ = [
    "EVALUATIONS",
    "STUDY_CYCLE_GRID",
    "STUDY_CYCLE_REFINE_STEPS",
    "ALWAYS",
    "BOOL_OUTPUTS",
    "LONG_NAMES",
    "SHAPER_VARIABLE",
    "SHAPER_EVALUATIONS",
    "VARIANTS_PER_TASK",
    "MOVE_OPTIONS",
    "MAP_OPTIONS",
    "MAP_METHODS",
    "DEFAULT_MAP_GRID",
    "check_evaluations",
    "output_names",
    "EvalSettings",
    "evaluate_values",
    "evaluate_robots",
]

#: Outputs of every study: name -> (unit, extra dimensions).
ALWAYS = {"valid": ("1", ()), "reach_m": ("m", ()), "moving_mass_kg": ("kg", ())}

#: Evaluation name -> its outputs, name -> (unit, extra dimensions).
EVALUATIONS = {
    "modes": {
        "first_frequency_hz": ("Hz", ()),
        "first_frequency_max_hz": ("Hz", ()),
        "first_frequency_spread": ("1", ()),
    },
    "worst_pose": {"worst_q2_deg": ("deg", ()), "natural_frequencies_hz": ("Hz", ("mode",))},
    "tip_compliance": {"tip_compliance_max_m_per_n": ("m/N", ()), "tip_stiffness_min_n_per_m": ("N/m", ())},
    "resonance": {"resonance_margin": ("1", ()), "resonance_ok": ("1", ())},
    "cycle_time": {"cycle_time_s": ("s", ()), "cycle_time_feasible": ("1", ())},
    "settled_residual": {
        "residual_amplitude_mm": ("mm", ()),
        "settling_time_s": ("s", ()),
        "move_time_s": ("s", ()),
        "move_settled": ("1", ()),
        "shaper_delay_s": ("s", ()),
        "residual_resolution_mm": ("mm", ()),
    },
    "residual_map": {
        "residual_map_max_mm": ("mm", ()),
        "residual_map_mean_mm": ("mm", ()),
        "residual_map_p95_mm": ("mm", ()),
        "residual_map_settling_max_s": ("s", ()),
        "residual_map_not_settled": ("1", ()),
        "residual_map_resolution_mm": ("mm", ()),
    },
}

#: What an output means where its name does not say it all (the ``long_name`` attribute of the Dataset).
LONG_NAMES = {
    "residual_amplitude_mm": "peak tool deviation over the settle window after the move (a value below "
    "residual_resolution_mm is a bound: numerical noise)",
    "settling_time_s": "after the reference ends until the tool stays in the band (NaN: not proved settled)",
    "move_time_s": "reference duration (shaper delay included) plus settling time",
    "residual_map_max_mm": "largest residual over the map's moves (below residual_map_resolution_mm: a bound)",
    "residual_map_mean_mm": "mean residual over the map's moves",
    "residual_map_p95_mm": "95th percentile of the residual over the map's moves",
    "residual_map_not_settled": "moves of the map not proved settled within the window",
}

#: Boolean outputs (False for an invalid variant; the others are NaN there).
BOOL_OUTPUTS = frozenset({"valid", "resonance_ok", "cycle_time_feasible", "move_settled"})

#: the cycle-time search of a study: a coarser grid than ``scaralab cycle-time`` (each variant is a simulation
#: search; its resolution is a few per cent of the acceleration override)
STUDY_CYCLE_GRID = (0.1, 0.25, 0.5, 0.8, 1.2)
STUDY_CYCLE_REFINE_STEPS = 3

#: The design variable that is not a robot field: the shaper type (a list of names).
SHAPER_VARIABLE = "shaper"
#: Evaluations that use the shaper type, and the types each accepts.
SHAPER_EVALUATIONS = {
    "settled_residual": ("none", "zv", "zvd", "ei"),
    "cycle_time": ("none", "zv", "zvd", "ei"),
    "residual_map": ("none", "zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei"),
}
#: Default variants per task of the simulation evaluations (a task is then seconds of batched simulation).
VARIANTS_PER_TASK = {"settled_residual": 32, "residual_map": 8, "cycle_time": 4}
#: Options of the settled_residual evaluation (``[evaluations]`` keys).
MOVE_OPTIONS = ("move_from", "move_to", "move_duration_s", "law", "settle_window_s", "band_mm", "branch")
#: Options of the residual_map evaluation (``band_mm`` is shared with settled_residual).
MAP_OPTIONS = ("map_grid", "map_method", "map_duration_s", "map_window_s", "band_mm")
#: The residual map's methods a shaped variant may take (``none`` is always the unshaped method).
MAP_METHODS = ("start", "end", "centre", "si", "scheduled")
#: Points per side of a study's residual map (``scaralab residual-map`` has 9: a study evaluates many maps).
DEFAULT_MAP_GRID = 5


def check_evaluations(names: tuple) -> tuple:
    """``names`` if every one is an evaluation, else a :class:`ConfigError` naming ``evaluations.list``.

    Parameters
    ----------
    names : tuple of str
        Evaluation names from the study file.

    Returns
    -------
    tuple of str

    Raises
    ------
    ConfigError
        For an unknown or repeated evaluation.
    """
    for n in names:
        if n not in EVALUATIONS:
            raise ConfigError(f"evaluations.list: unknown evaluation {n!r} (available: {', '.join(EVALUATIONS)})")
    if len(set(names)) != len(names):
        raise ConfigError("evaluations.list: an evaluation is named twice")
    return tuple(names)


def output_names(evaluations: tuple, model: str) -> dict:
    """Every output of the evaluations: name -> (unit, extra dimensions).

    Parameters
    ----------
    evaluations : tuple of str
        Evaluation names (:func:`check_evaluations`).
    model : str
        The study's model (the outputs do not depend on it at present).

    Returns
    -------
    dict
        Output name -> (unit, tuple of extra dimension names), the outputs every
        study has included.
    """
    out = dict(ALWAYS)
    for e in evaluations:
        out.update(EVALUATIONS[e])
    return out


def n_modes(model: str) -> int:
    """Modes of the model (2 or 4).

    Parameters
    ----------
    model : str
        ``"flexible-joint"`` (2 modes), else the 4-DOF model (4 modes).

    Returns
    -------
    int
    """
    return 2 if model == "flexible-joint" else 4


@dataclass(frozen=True)
class EvalSettings:
    """Everything a task needs besides its block of values (sent once to every worker).

    Attributes
    ----------
    robot : Scara
        The base robot.
    paths : tuple of str
        Variable paths, the columns of the values.
    model : str
    q2 : ndarray, shape (P,)
        Elbow angles [rad].
    evaluations : tuple of str
    excitation_hz : (float, float) or None
    harmonics : int
    band : float
    options : dict
        The move and map options of the simulation evaluations (:func:`scaralab.studies.spec.study_from_dict`
        fills in the defaults).
    choices : dict
        Label variables (the shaper type): path -> labels; their column holds the label's index.
    """

    robot: Any
    paths: tuple
    model: str
    q2: np.ndarray
    evaluations: tuple
    excitation_hz: tuple | None
    harmonics: int
    band: float
    options: dict = field(default_factory=dict)
    choices: dict = field(default_factory=dict)

    @classmethod
    def from_spec(cls, spec: Any) -> "EvalSettings":
        """The settings of a :class:`~scaralab.studies.spec.StudySpec`.

        Parameters
        ----------
        spec : StudySpec
            A validated study.

        Returns
        -------
        EvalSettings
        """
        return cls(
            spec.robot,
            tuple(v.path for v in spec.variables),
            spec.model,
            np.asarray(spec.q2),
            spec.evaluations,
            spec.excitation_hz,
            spec.harmonics,
            spec.band,
            dict(spec.options),
            {v.path: tuple(v.values) for v in spec.variables if v.labels},
        )


def _stacked_matrices(robots: list, q2: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """M (V, P, n, n) and K (V, 1, n, n) of checked variants (:func:`fj.check_robot`; one library call per variant for K)."""
    arms = [lumped_arm(r) for r in robots]
    fields = {f: np.array([getattr(a, f) for a in arms])[:, None] for f in ("a", "j1", "m2", "s2", "j2")}
    arm = LumpedArm(**fields)
    q2b = np.broadcast_to(q2, (len(robots), q2.size))
    build = fj.matrices_2dof if model == "flexible-joint" else fj.matrices_4dof
    m = build(robots[0], q2b, arm)[0]
    per = [build(r, 0.0) for r in robots]
    k = np.stack([p[1] for p in per])[:, None]
    if model != "flexible-joint":  # the motor block of each variant (rotor inertia, gear ratio)
        m = m.copy()
        m[..., 2:, 2:] = np.stack([p[0][2:, 2:] for p in per])[:, None]
    return m, k


def _resonance_margin(f: np.ndarray, band_hz: tuple, harmonics: int) -> np.ndarray:
    """Smallest |f - h f_e| / f over f_e in the band, harmonics h and the trailing axes; f shape (V, ...).

    The distance max(h lo - f, f - h hi, 0) is convex in h, zero on [f / hi, f / lo]: its smallest value over
    the integers 1..H is at floor(f / hi) or ceil(f / hi), clipped to 1..H.  Two candidates per frequency, not
    H, so the memory does not grow with the harmonics.
    """
    lo, hi = band_hz
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x = f / hi
        h = np.clip(np.stack([np.floor(x), np.ceil(x)], axis=-1), 1.0, float(harmonics))
        ff = f[..., None]
        d = np.maximum(np.maximum(h * lo - ff, ff - h * hi), 0.0) / ff
    return d.reshape(d.shape[0], -1).min(axis=1)


def evaluate_robots(settings: EvalSettings, robots: list, shapers: list | None = None) -> dict:
    """Outputs of every evaluation for a list of variants (``None`` = invalid variant).

    Parameters
    ----------
    settings : EvalSettings
    robots : list of Scara or None, length V
    shapers : list of str, length V, optional
        Shaper type per variant (default ``settings.options["shaper"]``, else none).

    Returns
    -------
    dict
        Output name -> ndarray with leading axis V (NaN / False for invalid variants).
    """
    v = len(robots)
    names = output_names(settings.evaluations, settings.model)
    nm = n_modes(settings.model)
    out: dict[str, np.ndarray] = {}
    for name, (_, dims) in names.items():
        shape = (v,) + tuple(nm for _ in dims)
        out[name] = np.zeros(shape, dtype=bool) if name in BOOL_OUTPUTS else np.full(shape, np.nan)
    ok = [i for i, r in enumerate(robots) if r is not None]
    # a variant whose mass matrix would be singular is invalid as well

    good = []
    for i in ok:
        try:
            fj.check_robot(robots[i])
        except ScaraError:
            continue
        good.append(i)
    if not good:
        return out
    rs = [robots[i] for i in good]
    idx = np.array(good)
    if shapers is None:
        shapers = [settings.options.get("shaper", "none")] * v
    kinds = [shapers[i] for i in good]
    out["valid"][idx] = True
    out["reach_m"][idx] = [r.reach for r in rs]
    out["moving_mass_kg"][idx] = [r.link1.mass + r.link2.mass + r.tip_mass for r in rs]
    need_modes = any(e in settings.evaluations for e in ("modes", "worst_pose", "resonance"))
    if need_modes:
        q2 = np.asarray(settings.q2, dtype=float)
        m, k = _stacked_matrices(rs, q2, settings.model)
        lam, _ = eigh_batched(k, m, vectors=False)
        f = natural_frequencies_hz(lam)  # (V, P, n)
        rigid = np.array([rigid_body_modes(r, settings.model) for r in rs])
        f1 = np.take_along_axis(f, rigid[:, None, None], axis=2)[..., 0]  # (V, P) first elastic mode
        worst = np.argmin(f1, axis=1)
        lo = f1[np.arange(len(rs)), worst]
        hi = f1.max(axis=1)
        if "modes" in settings.evaluations:
            out["first_frequency_hz"][idx] = lo
            out["first_frequency_max_hz"][idx] = hi
            with np.errstate(divide="ignore", invalid="ignore"):
                out["first_frequency_spread"][idx] = (hi - lo) / lo
        if "worst_pose" in settings.evaluations:
            out["worst_q2_deg"][idx] = np.degrees(q2[worst])
            out["natural_frequencies_hz"][idx] = f[np.arange(len(rs)), worst]
        if "resonance" in settings.evaluations:
            elastic = np.arange(f.shape[-1])[None, :] >= rigid[:, None]  # (V, n)
            fe = np.where(elastic[:, None, :], f, np.inf)
            margin = _resonance_margin(fe, settings.excitation_hz, settings.harmonics)
            out["resonance_margin"][idx] = margin
            out["resonance_ok"][idx] = margin >= settings.band
    if "cycle_time" in settings.evaluations:
        from scaralab.control.cycle_time import cycle_time  # local: heavy (ruckig)

        for j, r, kind in zip(idx, rs, kinds):
            try:  # the standard cycle with the variant's shaper, continuous duty, default band
                res = cycle_time(r, shaper=kind, grid=STUDY_CYCLE_GRID, refine_steps=STUDY_CYCLE_REFINE_STEPS)
            except ScaraError:  # no motor data, the cycle does not fit the arm: no cycle time
                continue
            out["cycle_time_feasible"][j] = res.settled
            out["cycle_time_s"][j] = res.cycle_time_s
    if "settled_residual" in settings.evaluations:
        _settled_residual(settings.options, idx, rs, kinds, out)
    if "residual_map" in settings.evaluations:
        _residual_map(settings.options, idx, rs, kinds, out)
    if "tip_compliance" in settings.evaluations:
        q2 = np.asarray(settings.q2, dtype=float)
        for j, r in zip(idx, rs):
            try:
                g = pose_tip_compliance(r, 0.0, q2, settings.model)
            except ScaraError:  # a free motor (kp = 0): infinite compliance
                out["tip_compliance_max_m_per_n"][j] = math.inf
                out["tip_stiffness_min_n_per_m"][j] = 0.0
                continue
            gmax = float(g.principal.max())
            out["tip_compliance_max_m_per_n"][j] = gmax
            out["tip_stiffness_min_n_per_m"][j] = 1.0 / gmax if gmax > 0 else math.inf
    return out


def study_move(robot: Any, options: dict) -> Any:
    """The tool reference of the settled_residual evaluation: the standard cycle, or ``move_from`` -> ``move_to``.

    The move ``scaralab move`` makes of the same options (``--cycle standard`` or ``--from/--to``,
    ``--duration``, ``--law``).

    Parameters
    ----------
    robot : Scara
        The variant.
    options : dict
        ``move_from``, ``move_to`` ((x, y) [m] or None), ``move_duration_s`` [s], ``law``.

    Returns
    -------
    ToolReference

    Raises
    ------
    ScaraError
        When the move does not fit the variant (an unreachable end point, a cycle outside the arm).
    """
    if options.get("move_from") is not None:
        p0 = check_endpoint(robot, options["move_from"], "start")
        p1 = check_endpoint(robot, options["move_to"], "end")
        return point_to_point_reference(p0, p1, options["move_duration_s"], options["law"])
    return standard_cycle_reference(robot, options["move_duration_s"], options["law"])


def _settled_residual(options: dict, idx: np.ndarray, robots: list, kinds: list, out: dict) -> None:
    """The settled_residual outputs of the valid variants ``idx``: every move in one RK4 loop."""
    plans, where = [], []
    for j, r, kind in zip(idx, robots, kinds):
        try:  # a move that does not fit the variant, no mode to shape, a step too long for its poles: NaN
            move = MoveOptions(
                shaper=kind,
                settle_window=options["settle_window_s"],
                band_mm=options["band_mm"],
                branch=options["branch"],
                integrator="rk4",
            )
            plan = plan_move(r, study_move(r, options), move)
            check_step(r, [plan.jref], DEFAULT_BATCH_STEP_S)
        except ScaraError:
            continue
        plans.append(plan)
        where.append(j)
    if not plans:
        return
    for j, m in zip(where, run_moves_fixed_step(plans)):
        out["residual_amplitude_mm"][j] = m.residual_amplitude_mm
        out["settling_time_s"][j] = m.settling_time_s
        out["move_time_s"][j] = m.cycle_time_s
        out["move_settled"][j] = m.settled
        out["shaper_delay_s"][j] = m.shaper.duration
        out["residual_resolution_mm"][j] = m.resolution_mm


def _residual_map(options: dict, idx: np.ndarray, robots: list, kinds: list, out: dict) -> None:
    """The residual_map outputs of the valid variants ``idx``: every move of every map in one batched run."""
    arms, moves, shaper_kinds, methods, where = [], [], [], [], []
    for j, r, kind in zip(idx, robots, kinds):
        try:  # no reachable grid point, a step too long for the arm's poles: NaN
            mv = map_moves(r, options["map_grid"], options["map_duration_s"], BRANCHES)
            check_step(r, [joint_reference(r, m.ref, m.branch, MIN_SIN_Q2) for m in mv], DEFAULT_BATCH_STEP_S)
        except ScaraError:
            continue
        arms.append(r)
        moves.append(mv)
        shaper_kinds.append("zvd" if kind == "none" else kind)  # unshaped: the type is not used
        methods.append(("unshaped",) if kind == "none" else (options["map_method"],))
        where.append(j)
    if not arms:
        return
    maps = evaluate_moves_many(
        arms,
        moves,
        kind=shaper_kinds,
        duration=options["map_duration_s"],
        window=options["map_window_s"],
        band_mm=options["band_mm"],
        methods=methods,
    )
    for j, rmap, meth in zip(where, maps, methods):
        st = rmap.statistics(meth[0])
        out["residual_map_max_mm"][j] = st["residual_max_mm"]
        out["residual_map_mean_mm"][j] = st["residual_mean_mm"]
        out["residual_map_p95_mm"][j] = st["residual_p95_mm"]
        out["residual_map_settling_max_s"][j] = st["settling_max_s"]
        out["residual_map_not_settled"][j] = st["not_settled_moves"]
        out["residual_map_resolution_mm"][j] = rmap.resolution_mm


def evaluate_values(settings: EvalSettings, values: np.ndarray) -> dict:
    """Outputs for a block of variable values, shape (V, d) (the task function of a study).

    Parameters
    ----------
    settings : EvalSettings
        Base robot, variable paths, model, poses and evaluations.
    values : ndarray, shape (V, d)
        Variable values [SI] per variant, columns in ``settings.paths`` order.

    Returns
    -------
    dict
        Output name -> ndarray with leading axis V, plus ``"_invalid"``: the reasons of the invalid
        variants (a list of str).
    """
    values = np.asarray(values, dtype=float)
    cols = [i for i, p in enumerate(settings.paths) if p not in settings.choices]
    robots, reasons = variant_robots(settings.robot, tuple(settings.paths[i] for i in cols), values[:, cols])
    shapers = None
    if SHAPER_VARIABLE in settings.choices:
        labels = settings.choices[SHAPER_VARIABLE]
        shapers = [labels[int(k)] for k in values[:, settings.paths.index(SHAPER_VARIABLE)]]
    out = evaluate_robots(settings, robots, shapers)
    out["_invalid"] = reasons
    return out
