"""Residual vibration over the workspace: every suppression method on a move ending at each point of a grid.

**The moves.**  At each point p of an n × n grid over the square [−(a+b), a+b]²
that is reachable on a branch (inside the joint limits, |sin q2| > 0.05 along
the path), a straight rest-to-rest 300 mm move (the standard cycle's
horizontal stroke, :data:`MOVE_LENGTH_M`) ends at p, arriving along the
tangential direction (counter-clockwise about the base; clockwise, then
radially inwards and outwards are tried when that path leaves the workspace
of the branch).  Both branches are mapped where they apply.  Time law and
duration as ``scaralab move`` (quintic, 0.5 s).

**The methods** (:data:`METHODS`), all with the shaper type ``kind`` (ZVD by default):

* ``unshaped``;
* ``start`` / ``end``: a fixed shaper designed at the modes of the start / end pose;
* ``centre``: fixed, at the geometric centre √(ω_lo ω_hi) of the band each mode
  sweeps along the move;
* ``si``: the SI shaper (:func:`scaralab.control.shapers.si`, V <= 5 %) covering that band
  (widened to ±5 % about its centre when narrower), at the mean damping ratio;
* ``scheduled``: the continuously pose-scheduled shaper (:mod:`scaralab.control.scheduling`).

Every method shapes every underdamped closed-loop mode (both on the Table 1
arm and industrial-600: one shaper per mode, convolved; the mode table of
:func:`scaralab.control.scheduling.mode_table`).  The map's frequencies
(``end_freq_hz``, ``band_hz``) are those of the first mode.

**The model.**  The nonlinear servo-driven arm (rigid feedforward), all moves in
one vectorised fixed-step RK4 loop (:mod:`scaralab.control.batch`, the
:class:`~scaralab.control.plant.ArmPlant` equations of ``scaralab move``).
Residual amplitude: the peak |p − p_target| over the window after the shaped
reference ends; settling time: after the reference ends until the deviation
stays inside the band, proved by the modal envelope of the closed loop at the
end pose at the end of the record (:mod:`scaralab.control.settling`); NaN
("not settled within the window") when the record does not prove it — the map
does not extend the record.  Values below the numerical resolution
(:func:`scaralab.control.batch.batch_resolution`) are bounds.

Why one module: the map over the grid and the comparison on the standard cycle and long moves are one
study (the same methods, the same batched simulation and the same result table); about a third of the
module is the docstrings that state its rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError, ScaraError
from scaralab.outputs.serialize import frozen_arrays
from scaralab.outputs.html import csv_html
from scaralab.control import settling as _settle
from scaralab.control.batch import (
    batch_resolutions,
    BatchRun,
    check_step,
    DEFAULT_BATCH_STEP_S,
    MAX_STEP_POLE,
    record_length,
    residual_amplitudes,
    simulate_moves,
)
from scaralab.control.moves import joint_reference, point_to_point_reference, shape_reference, standard_cycle_reference
from scaralab.control.plant import FLEXIBLE_PLANTS, bending_split, check_plant_model, fastest_pole, servo_tail_matrices
from scaralab.control.policy import DEFAULT_CYCLE_DURATION_S
from scaralab.control.scheduling import _check_kind, _elbow_history, mode_table, scheduled_reference
from scaralab.control.shapers import convolve, Shaper, si
from scaralab.kinematics.closed_form import forward
from scaralab.outputs.plottable import Plottable

__all__ = [
    "METHODS",
    "MOVE_LENGTH_M",
    "MapMove",
    "ResidualMap",
    "map_moves",
    "method_references",
    "residual_map",
    "residual_maps",
    "evaluate_moves",
    "evaluate_moves_many",
    "long_moves",
    "schedule_comparison",
]

METHODS = ("unshaped", "start", "end", "centre", "si", "scheduled")
MOVE_LENGTH_M = 0.3  # the standard cycle's horizontal stroke [m]
MIN_SIN_Q2 = 0.05  # paths closer to a singular pose are left out of the map
SI_MIN_HALF_WIDTH = 0.05  # an SI band narrower than +-5 % about its centre is widened to it
BRANCHES = ("elbow-down", "elbow-up")


@dataclass(frozen=True)
class MapMove:
    """One move of the map.

    Attributes
    ----------
    end : (float, float)
        End point (the grid point) [m].
    branch : str
        Inverse-kinematics branch.
    start : (float, float)
        Start point [m].
    ref : ToolReference
        The unshaped tool reference.
    """

    end: tuple[float, float]
    branch: str
    start: tuple[float, float]
    ref: Any


def map_moves(
    robot: Any, grid: int = 9, duration: float = 0.5, branches: tuple[str, ...] = BRANCHES, dt: float = 1e-3
) -> list[MapMove]:
    """The moves of the map (module docstring), one per reachable grid point and branch.

    Parameters
    ----------
    robot : Scara
    grid : int
        Points per side of the square grid (>= 2).
    duration : float
        Move duration [s].
    branches : tuple of str
        IK branches to map.
    dt : float
        Reference sample step [s].

    Returns
    -------
    list of MapMove
    """
    if grid < 2:
        raise ConfigError(f"grid: must be >= 2 points per side (got {grid})")
    for b in branches:
        if b not in BRANCHES:
            raise ConfigError(f"branch: must be one of {', '.join(BRANCHES)} (got {b!r})")
    reach = robot.link1.length + robot.link2.length
    axis = np.linspace(-reach, reach, int(grid))
    moves = []
    for y in axis:
        for x in axis:
            r = math.hypot(x, y)
            if r == 0.0:
                continue
            er, et = (x / r, y / r), (-y / r, x / r)
            dirs = [et, (-et[0], -et[1]), er, (-er[0], -er[1])]
            for branch in branches:
                for d in dirs:
                    start = (float(x - MOVE_LENGTH_M * d[0]), float(y - MOVE_LENGTH_M * d[1]))
                    try:
                        ref = point_to_point_reference(start, (float(x), float(y)), duration, "quintic", dt)
                        joint_reference(robot, ref, branch, MIN_SIN_Q2)
                    except ScaraError:
                        continue
                    moves.append(MapMove((float(x), float(y)), branch, start, ref))
                    break
    if not moves:
        raise ConfigError("grid: no point of the grid has a reachable move (try a finer grid)")
    return moves


def _si_cached(cache: dict, lo: float, hi: float, zeta: float) -> Any:
    """SI for [lo, hi] by time-scaling a shaper designed for the normalised band (cache on ratio and ζ)."""
    key = (round(lo / hi, 3), round(zeta, 3))
    if key not in cache:
        cache[key] = si(key[0], 1.0, key[1], reference="delayed")  # the map simulates what it leaves
    s = cache[key]
    return Shaper(s.amplitudes, s.times / hi, "si", (math.sqrt(lo * hi),), (zeta,))


def method_references(
    robot: Any, move: MapMove, kind: str, table: Any, si_cache: dict | None = None, methods: tuple[str, ...] = METHODS
) -> dict:
    """The shaped tool reference of every method for one move.

    Parameters
    ----------
    robot : Scara
    move : MapMove
    kind : str
        Shaper type of the fixed and scheduled methods.
    table : ModeTable
        The dominant mode over |q2| (:func:`scaralab.control.scheduling.mode_table`).
    si_cache : dict, optional
        Cache of normalised SI shapers (shared across moves).
    methods : tuple of str
        The methods wanted (default all of :data:`METHODS`).

    Returns
    -------
    dict
        Method -> (ToolReference, Shaper in force at the end), for each of ``methods``.
    """
    q2 = _elbow_history(robot, move.ref, move.branch)
    w, z = table.at(q2)  # (n, m)
    lo, hi = w.min(axis=0), w.max(axis=0)
    centre = np.sqrt(lo * hi)
    half = np.maximum(SI_MIN_HALF_WIDTH, 0.5 * np.log(hi / lo))
    z_centre = np.array([np.interp(centre[j], np.sort(w[:, j]), z[np.argsort(w[:, j]), j]) for j in range(w.shape[1])])
    fixed = {"start": (w[0], z[0]), "end": (w[-1], z[-1]), "centre": (centre, z_centre)}
    out = {"unshaped": (move.ref, Shaper.identity())}
    for name, (wi, zi) in fixed.items():
        if name in methods:
            s = table.shaper(kind, wi, zi)
            out[name] = (shape_reference(move.ref, s), s)
    if "si" in methods:
        cache = {} if si_cache is None else si_cache
        parts = [
            _si_cached(cache, centre[j] * math.exp(-half[j]), centre[j] * math.exp(half[j]), float(np.mean(z[:, j])))
            for j in range(w.shape[1])
        ]
        s = convolve(*parts) if len(parts) > 1 else parts[0]
        out["si"] = (shape_reference(move.ref, s), s)
    if "scheduled" in methods:
        cmd = scheduled_reference(robot, move.ref, kind, branch=move.branch, table=table)
        out["scheduled"] = (cmd, cmd.shaper)
    return out


@dataclass(frozen=True)
@frozen_arrays
class ResidualMap(Plottable):
    """Residual amplitude and settling time of every method at every mapped move.

    Attributes
    ----------
    end_xy : ndarray, shape (P, 2)
        End points [m].
    branch : list of str, length P
    start_xy : ndarray, shape (P, 2)
        Start points [m].
    end_freq_hz : ndarray, shape (P,)
        Dominant mode at the end pose [Hz].
    band_hz : ndarray, shape (P, 2)
        Band the dominant mode sweeps along the move [Hz].
    methods : tuple of str
    residual_mm : ndarray, shape (M, P)
        Peak deviation over the window after the shaped reference [mm].
    settling_s : ndarray, shape (M, P)
        Settling time after the shaped reference [s] (NaN: not proved within the window).
    delay_s : ndarray, shape (M, P)
        Shaper delay at the end [s].
    resolution_mm : float
        Numerical resolution of the deviations [mm].
    kind : str
        Shaper type of the fixed and scheduled methods.
    window_s, band_mm, duration_s : float
        Residual window [s], settling band [mm], move duration [s].
    model : str
        The plant simulated, in words (with the bending vectors dynamic and quasi-static).
    bending : BendingSplit or None
        The flexible-link plant's dynamic and quasi-static bending vectors
        (:func:`scaralab.control.plant.bending_split`; None for the flexible-joint model).

    See Also
    --------
    scaralab.plotting.control.plot_residual_map
        ``plot(ax=None, method="scheduled")``: the maps, or one method's map in ``ax``.
    """

    end_xy: np.ndarray
    branch: list
    start_xy: np.ndarray
    end_freq_hz: np.ndarray
    band_hz: np.ndarray
    methods: tuple
    residual_mm: np.ndarray
    settling_s: np.ndarray
    delay_s: np.ndarray
    resolution_mm: float
    kind: str
    window_s: float
    band_mm: float
    duration_s: float
    model: str
    bending: Any = None

    def summary(self) -> list[dict]:
        """Per method: worst residual and its point, median, best, spread (worst − best) [mm], worst settling [s]."""
        rows = []
        for m, name in enumerate(self.methods):
            r = self.residual_mm[m]
            i = int(np.nanargmax(r))
            st = self.settling_s[m]
            rows.append(
                {
                    "method": name,
                    "worst_residual_mm": float(r[i]),
                    "worst_point_m": self.end_xy[i].tolist(),
                    "worst_branch": self.branch[i],
                    "median_residual_mm": float(np.nanmedian(r)),
                    "best_residual_mm": float(np.nanmin(r)),
                    "spread_mm": float(np.nanmax(r) - np.nanmin(r)),
                    "worst_settling_s": float(np.nanmax(st)) if np.any(np.isfinite(st)) else None,
                    "not_settled_moves": int(np.sum(~np.isfinite(st))),
                    "worst_below_resolution": bool(r[i] < self.resolution_mm),
                }
            )
        return rows

    def statistics(self, method: str) -> dict:
        """The residual of one method over the mapped moves: max, mean, 95th percentile [mm], worst settling [s].

        Parameters
        ----------
        method : str
            One of :attr:`methods`.

        Returns
        -------
        dict
            ``residual_max_mm``, ``residual_mean_mm``, ``residual_p95_mm`` (linear interpolation between
            moves, :func:`numpy.nanpercentile`), ``settling_max_s`` (NaN when no move is proved settled),
            ``not_settled_moves`` and ``moves``.

        Raises
        ------
        ConfigError
            For a method that is not in the map.
        """
        if method not in self.methods:
            raise ConfigError(f"method: the map has {', '.join(self.methods)} (got {method!r})")
        m = self.methods.index(method)
        r, st = self.residual_mm[m], self.settling_s[m]
        return {
            "residual_max_mm": float(np.nanmax(r)),
            "residual_mean_mm": float(np.nanmean(r)),
            "residual_p95_mm": float(np.nanpercentile(r, 95.0)),
            "settling_max_s": float(np.nanmax(st)) if np.any(np.isfinite(st)) else math.nan,
            "not_settled_moves": int(np.sum(~np.isfinite(st))),
            "moves": int(r.size),
        }

    def _repr_html_(self) -> str:
        """Notebook view of :meth:`to_csv` (:func:`scaralab.outputs.html.csv_html`)."""
        return csv_html(self.to_csv(), f"Residual vibration over the workspace ({self.model}), per move and method")

    def to_dict(self) -> dict:
        """JSON-ready map: the per-method summary and the per-move table (unit-suffixed keys)."""
        return {
            "model": self.model,
            "bending": None if self.bending is None else self.bending.to_dict(),
            "shaper_type": self.kind,
            "move_length_m": MOVE_LENGTH_M,
            "duration_s": self.duration_s,
            "window_s": self.window_s,
            "band_mm": self.band_mm,
            "resolution_mm": self.resolution_mm,
            "methods": list(self.methods),
            "summary": self.summary(),
            "moves": [
                {
                    "end_m": self.end_xy[p].tolist(),
                    "start_m": self.start_xy[p].tolist(),
                    "branch": self.branch[p],
                    "end_freq_hz": float(self.end_freq_hz[p]),
                    "band_hz": self.band_hz[p].tolist(),
                    "residual_mm": {n: float(self.residual_mm[m, p]) for m, n in enumerate(self.methods)},
                    "settling_time_s": {
                        n: (None if not math.isfinite(self.settling_s[m, p]) else float(self.settling_s[m, p]))
                        for m, n in enumerate(self.methods)
                    },
                }
                for p in range(self.end_xy.shape[0])
            ],
        }

    def to_csv(self) -> str:
        """CSV text: one row per move and method."""
        lines = [
            "x_m,y_m,branch,start_x_m,start_y_m,end_freq_hz,band_low_hz,band_high_hz,method,residual_mm,"
            "settling_time_s,shaper_delay_s"
        ]
        for p in range(self.end_xy.shape[0]):
            for m, name in enumerate(self.methods):
                st = self.settling_s[m, p]
                lines.append(
                    ",".join(
                        [
                            f"{self.end_xy[p, 0]:.6g}",
                            f"{self.end_xy[p, 1]:.6g}",
                            self.branch[p],
                            f"{self.start_xy[p, 0]:.6g}",
                            f"{self.start_xy[p, 1]:.6g}",
                            f"{self.end_freq_hz[p]:.5g}",
                            f"{self.band_hz[p, 0]:.5g}",
                            f"{self.band_hz[p, 1]:.5g}",
                            name,
                            f"{self.residual_mm[m, p]:.6g}",
                            "" if not math.isfinite(st) else f"{st:.4g}",
                            f"{self.delay_s[m, p]:.4g}",
                        ]
                    )
                )
        return "\n".join(lines) + "\n"


def _check_options(kind: str, methods: tuple, window: float, band_mm: float) -> None:
    """Refuse a shaper type, method, window [s] or band [mm] outside its range (naming the parameter)."""
    _check_kind(kind)
    for m in methods:
        if m not in METHODS:
            raise ConfigError(f"methods: must be among {', '.join(METHODS)} (got {m!r})")
    if not (math.isfinite(window) and window > 0):
        raise ConfigError(f"window: must be > 0 s (got {window!r})")
    if not (math.isfinite(band_mm) and band_mm > 0):
        raise ConfigError(f"band_mm: must be > 0 mm (got {band_mm!r})")


def residual_map(
    robot: Any,
    grid: int = 9,
    *,
    kind: str = "zvd",
    duration: float = 0.5,
    window: float = 1.0,
    band_mm: float = 0.02,
    branches: tuple[str, ...] = BRANCHES,
    step: float | None = None,
    methods: tuple[str, ...] = METHODS,
    on_progress: Any = None,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> ResidualMap:
    """Simulate every method on the move ending at each grid point (module docstring).

    Parameters
    ----------
    robot : Scara
    grid : int
        Points per side of the grid.
    kind : str
        Shaper type of the fixed and scheduled methods (:data:`~scaralab.control.shapers.SCHEDULABLE`).
    duration : float
        Move duration [s].
    window : float
        Residual window after the shaped reference [s].
    band_mm : float
        Settling band half-width [mm].
    branches : tuple of str
    step : float, optional
        RK4 step [s] (default :data:`scaralab.control.batch.DEFAULT_BATCH_STEP_S`).
    methods : tuple of str
        Subset of :data:`METHODS`.
    on_progress : callable, optional
        Called with a short text before each stage.
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant simulated (:class:`~scaralab.control.plant.ArmPlant`); the methods' shapers always
        follow the flexible-joint mode table (the controller's model), so a flexible-link plant shows
        what the bending links and quill leave of their suppression.
    z : float
        Quill position [m] of the flexible-link model (free length -z).

    Returns
    -------
    ResidualMap
    """
    check_plant_model(model)
    _check_options(kind, methods, window, band_mm)
    say = on_progress or (lambda _text: None)
    say("moves")
    moves = map_moves(robot, grid, duration, branches)
    return evaluate_moves(
        robot,
        moves,
        kind=kind,
        duration=duration,
        window=window,
        band_mm=band_mm,
        step=step,
        methods=methods,
        on_progress=on_progress,
        model=model,
        z=z,
    )


def evaluate_moves(
    robot: Any,
    moves: list,
    *,
    kind: str = "zvd",
    duration: float = 0.5,
    window: float = 1.0,
    band_mm: float = 0.02,
    step: float | None = None,
    methods: tuple[str, ...] = METHODS,
    on_progress: Any = None,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> ResidualMap:
    """Every method on the given moves, simulated together (the engine of :func:`residual_map`).

    Parameters
    ----------
    robot : Scara
    moves : list of MapMove
    kind, duration, window, band_mm, step, methods, on_progress
        As :func:`residual_map` (``duration`` [s] is recorded only).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant simulated.
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    ResidualMap
        One column per move.
    """
    return evaluate_moves_many(
        [robot],
        [moves],
        kind=kind,
        duration=duration,
        window=window,
        band_mm=band_mm,
        step=step,
        methods=methods,
        on_progress=on_progress,
        model=model,
        z=z,
    )[0]


def residual_maps(
    robots: list,
    grid: int = 9,
    *,
    kinds: Any = "zvd",
    duration: float = 0.5,
    window: float = 1.0,
    band_mm: float = 0.02,
    branches: tuple[str, ...] = BRANCHES,
    step: float | None = None,
    methods: Any = METHODS,
) -> list[ResidualMap]:
    """:func:`residual_map` of several arms, every move of every arm in one batched simulation.

    Each map is the one :func:`residual_map` gives that arm alone, bit for bit (a move's arithmetic
    does not depend on the others in the batch; each arm keeps its own record and resolution).

    Parameters
    ----------
    robots : list of Scara, length R
    grid : int
        Points per side of each map's grid.
    kinds : str or list of str
        Shaper type of the fixed and scheduled methods, one for all or one per arm.
    duration, window, band_mm, branches, step
        As :func:`residual_map` ([s], [s], [mm], -, [s]).
    methods : tuple of str, or list of tuple of str
        Methods, one tuple for all or one per arm.

    Returns
    -------
    list of ResidualMap
        One per arm.
    """
    kinds = [kinds] * len(robots) if isinstance(kinds, str) else list(kinds)
    methods = [tuple(methods)] * len(robots) if methods and isinstance(methods[0], str) else [tuple(m) for m in methods]
    if not (len(kinds) == len(methods) == len(robots) and robots):
        raise ConfigError("robots: need at least one arm, and one shaper type and method tuple for all or per arm")
    for k, m in zip(kinds, methods):
        _check_options(k, m, window, band_mm)
    moves = [map_moves(r, grid, duration, branches) for r in robots]
    return evaluate_moves_many(
        robots, moves, kind=kinds, duration=duration, window=window, band_mm=band_mm, step=step, methods=methods
    )


#: most RK4 steps per millisecond a flexible-link map may take (its cost grows with them; 20 keeps a
#: 9 x 9 map of soft links within minutes)
MAX_STEP_DIVISION = 20


def _map_step(robots: list, step: float | None, model: str, z: float) -> float:
    """RK4 step of a map's batch [s]: ``step``, or 1 ms — divided for a flexible-link plant with dynamic
    bending vectors until h |λ| <= 0.8 x :data:`~scaralab.control.batch.MAX_STEP_POLE` at three elbow angles
    of every arm (the dynamic states' fastest pole: quasi-static vectors do not count)."""
    if step is not None:
        return float(step)
    if model not in FLEXIBLE_PLANTS or all(bending_split(r, z, model).n_dynamic == 0 for r in robots):
        return DEFAULT_BATCH_STEP_S  # (no dynamic bending vector: the flexible-joint arm's states and step)
    lam = max(fastest_pole(r, 0.0, v, model=model, z=z) for r in robots for v in (0.3, 0.5 * math.pi, 2.8))
    divide = max(1, math.ceil(lam * DEFAULT_BATCH_STEP_S / (0.8 * MAX_STEP_POLE)))
    if divide > MAX_STEP_DIVISION:
        raise ConfigError(
            f"bending_stiffness: the links' bending modes (fastest pole {lam:.3g} rad/s) would need "
            f"an RK4 step of {1e6 * DEFAULT_BATCH_STEP_S / divide:.3g} us for every move of the map "
            f"(more than {MAX_STEP_DIVISION} steps per ms): map --model flexible-link (the bending "
            "vectors far above the servo band quasi-static) or the flexible-joint model, and check "
            "single moves with `move --model flexible-link-full`"
        )
    return DEFAULT_BATCH_STEP_S / divide


def _servo_step(robots: list, references: list, h: float, model: str, z: float) -> float:
    """The map's own step ``h`` [s], divided (by the smallest whole number, at most :data:`MAX_STEP_DIVISION`)
    where it is too long for the servo's fastest pole at the moves' poses (:func:`scaralab.control.batch.check_step`):
    stiff servo gains, such as those sized for a robot file without [drives].  The map has no step option, so a step
    it chose itself must not be what its error blames; a step that passes is kept as it is."""
    for divide in range(1, MAX_STEP_DIVISION + 1):
        try:
            check_step(robots, references, h / divide, model=model, z=z)
            return h / divide
        except ConfigError:
            continue
    raise ConfigError(
        f"drives.kp, drives.kd: the servo-driven arm's fastest closed-loop pole would need an RK4 step "
        f"below {1e6 * h / MAX_STEP_DIVISION:.3g} us for every move of the map (more than "
        f"{MAX_STEP_DIVISION} steps per {1e3 * h:g} ms)"
    )


def evaluate_moves_many(
    robots: list,
    moves: list,
    *,
    kind: Any = "zvd",
    duration: float = 0.5,
    window: float = 1.0,
    band_mm: float = 0.02,
    step: float | None = None,
    methods: Any = METHODS,
    on_progress: Any = None,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> list[ResidualMap]:
    """:func:`evaluate_moves` of several arms, each with its moves: one batched simulation for all.

    Parameters
    ----------
    robots : list of Scara, length R
    moves : list of list of MapMove, length R
        The moves of each arm.
    kind : str or list of str
        Shaper type, one for all arms or one per arm.
    duration, window, band_mm, step, on_progress
        As :func:`residual_map` ([s], [s], [mm], [s], -).
    methods : tuple of str, or list of tuple of str
        Methods, one tuple for all arms or one per arm.
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant simulated (one for all arms).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    list of ResidualMap
        One per arm, each equal to :func:`evaluate_moves` of that arm alone.
    """
    n = len(robots)
    kinds = [kind] * n if isinstance(kind, str) else list(kind)
    method_sets = [tuple(methods)] * n if methods and isinstance(methods[0], str) else [tuple(m) for m in methods]
    for k in kinds:
        _check_kind(k)
    say = on_progress or (lambda _text: None)
    say("shapers")
    groups = []  # per arm: (jrefs, ends, delays, meta)
    for robot, mvs, k, meths in zip(robots, moves, kinds, method_sets):
        table = mode_table(robot)
        cache: dict = {}
        jrefs, ends, delays, meta = [], [], [], []
        for mv in mvs:
            refs = method_references(robot, mv, k, table, cache, methods=meths)
            q2 = _elbow_history(robot, mv.ref, mv.branch)
            w, _ = table.at(q2)
            meta.append((float(w[-1, 0]), float(w[:, 0].min()), float(w[:, 0].max())))
            for name in meths:
                cmd, s = refs[name]
                jrefs.append(joint_reference(robot, cmd, mv.branch, MIN_SIN_Q2 * 0.5))
                ends.append(cmd.end_time)
                delays.append(s.duration)
        groups.append((jrefs, ends, delays, meta))
    t_ends = [max(g[1]) + window for g in groups]
    all_refs = [jr for g in groups for jr in g[0]]
    all_robots = [r for r, g in zip(robots, groups) for _ in g[0]]
    say(f"simulating {len(all_refs)} moves")
    h = _map_step(robots, step, model, z)
    if step is None:
        h = _servo_step(all_robots, all_refs, h, model, z)
    run = simulate_moves(all_robots, all_refs, max(t_ends), step=h, model=model, z=z)
    t0, dt_out = float(run.t[0]), float(run.t[1] - run.t[0])
    runs, lo = [], 0
    for g, t_end in zip(groups, t_ends):  # each arm's own record, as if it ran alone
        m = record_length(t0, t_end, h, dt_out)
        bend = None if run.tool_deflection is None else run.tool_deflection[:m, lo : lo + len(g[0])]
        runs.append(
            BatchRun(run.t[:m], run.state[:m, lo : lo + len(g[0])], h, tool_deflection=bend, n_bending=run.n_bending)
        )
        lo += len(g[0])
    say("resolution")
    resolutions = batch_resolutions(list(robots), [g[0] for g in groups], t_ends, runs, model=model, z=z)
    return [
        _map_of(
            robot,
            mvs,
            meths,
            k,
            g,
            r,
            res_m,
            window,
            band_mm,
            duration,
            h,
            _settle,
            forward,
            residual_amplitudes,
            servo_tail_matrices,
            model,
            z,
        )
        for robot, mvs, meths, k, g, r, res_m in zip(robots, moves, method_sets, kinds, groups, runs, resolutions)
    ]


def _map_of(
    robot: Any,
    moves: list,
    methods: tuple,
    kind: str,
    group: tuple,
    run: Any,
    res_m: float,
    window: float,
    band_mm: float,
    duration: float,
    h: float,
    _settle: Any,
    forward: Any,
    residual_amplitudes: Any,
    servo_tail_matrices: Any,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> ResidualMap:
    """The map of one arm from its own record (:func:`evaluate_moves_many`)."""
    jrefs, ends, delays, meta = group
    targets = np.array([mv.ref.target for mv in moves for _ in methods])
    resid = residual_amplitudes(robot, run, targets, ends, window)
    # settling: the last sample outside the band, proved by the modal envelope at the record's end
    x, y = forward(robot, run.q[..., 0], run.q[..., 1])
    if run.tool_deflection is not None:
        x, y = x + run.tool_deflection[..., 0], y + run.tool_deflection[..., 1]
    dev = np.hypot(x - targets[None, :, 0], y - targets[None, :, 1])
    settle = np.full(len(jrefs), math.nan)
    level = 1e-3 * band_mm - res_m
    tail: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for b, jr in enumerate(jrefs):
        q_end = jr.q[-1]
        key = round(float(abs(q_end[1])), 6)
        if key not in tail:
            tail[key] = servo_tail_matrices(robot, 0.0, float(q_end[1]), model=model, z=z)
        a, c = tail[key]
        st = run.state[-1, b]
        nf = run.n_bending
        # the tip matrix at q1 = 0: a rotation of the deviation, whose norm it does not change; the state in
        # the linear model's order (q, θm, η, q', θm', η', servo states)
        state = np.hstack(
            [
                st[0:2] - q_end,
                st[2:4] - q_end,
                st[8 : 8 + nf],
                st[4:6],
                st[6:8],
                st[8 + nf : 8 + 2 * nf],
                st[8 + 2 * nf :],
            ]
        )
        coef, rate = _settle.modal_envelope(a, c, state)
        if not (level > 0 and _settle.time_to_envelope(coef, rate, level) == 0.0):
            continue
        after = run.t >= ends[b] - 1e-12
        outside = np.flatnonzero(after & ~(dev[:, b] <= 1e-3 * band_mm))
        settle[b] = 0.0 if outside.size == 0 else float(run.t[outside[-1] + 1] - ends[b])
    nm, npnt = len(methods), len(moves)
    meta_a = np.array(meta)
    return ResidualMap(
        end_xy=np.array([mv.end for mv in moves]),
        branch=[mv.branch for mv in moves],
        start_xy=np.array([mv.start for mv in moves]),
        end_freq_hz=meta_a[:, 0] / (2 * math.pi),
        band_hz=meta_a[:, 1:3] / (2 * math.pi),
        methods=tuple(methods),
        residual_mm=1e3 * resid.reshape(npnt, nm).T,
        settling_s=settle.reshape(npnt, nm).T,
        delay_s=np.array(delays).reshape(npnt, nm).T,
        resolution_mm=1e3 * res_m,
        kind=kind,
        window_s=float(window),
        band_mm=float(band_mm),
        duration_s=float(duration),
        model=(
            f"nonlinear {model}"
            + (
                f" (reduced bending links and quill, {bending_split(robot, z, model).text()}; "
                "shapers on the flexible-joint modes)"
                if model in FLEXIBLE_PLANTS
                else ""
            )
            + ", PD servo"
            + (" with PI velocity loop" if robot.drives.velocity_integral_time is not None else "")
            + (" and current loop" if robot.drives.current_loop_bandwidth is not None else "")
            + f" + rigid feedforward, batched RK4 (h = {1e3 * h:g} ms)"
        ),
        bending=bending_split(robot, z, model) if model in FLEXIBLE_PLANTS else None,
    )


def long_moves(robot: Any, duration: float = 1.0, branch: str = "elbow-down") -> list[MapMove]:
    """The standard cycle and three long straight moves across the workspace (where the modes change most).

    The long moves run between 0.25 (a + b) and 0.92 (a + b) from the base (folded to nearly
    stretched and back) and across the front of the arm, each in ``duration`` [s].

    Parameters
    ----------
    robot : Scara
    duration : float
        Duration of each long move [s] (the standard cycle keeps its 1.5 s).
    branch : str

    Returns
    -------
    list of MapMove
        Those of the four that are reachable on the branch.
    """
    reach = robot.link1.length + robot.link2.length
    inner, outer = 0.25 * reach, 0.92 * reach
    out = []
    try:
        cyc = standard_cycle_reference(robot, DEFAULT_CYCLE_DURATION_S)
        joint_reference(robot, cyc, branch, MIN_SIN_Q2)
        out.append(MapMove(cyc.target, branch, (float(cyc.tip.x[0]), float(cyc.tip.y[0])), cyc))
    except ScaraError:  # the standard cycle does not fit this arm: the long moves below still compare the methods
        pass
    c45 = math.cos(math.pi / 4)
    pairs = [
        ((inner, 0.0), (outer, 0.0)),
        ((outer, 0.0), (inner * c45, inner * c45)),
        ((outer * c45, -outer * c45), (outer * c45, outer * c45)),
    ]
    for a, b in pairs:
        try:
            ref = point_to_point_reference(a, b, duration, "quintic")
            joint_reference(robot, ref, branch, MIN_SIN_Q2)
        except ScaraError:
            continue
        out.append(MapMove(b, branch, a, ref))
    if not out:
        raise ConfigError("moves: none of the comparison moves is reachable on this arm")
    return out


def schedule_comparison(
    robot: Any,
    *,
    kind: str = "zvd",
    duration: float = 1.0,
    window: float = 1.0,
    band_mm: float = 0.02,
    branch: str = "elbow-down",
    on_progress: Any = None,
    model: str = "flexible-joint",
    z: float = 0.0,
) -> ResidualMap:
    """Every method on the standard cycle and on the long moves of :func:`long_moves`.

    Parameters
    ----------
    robot : Scara
    kind : str
        Shaper type of the fixed and scheduled methods.
    duration : float
        Duration of the long moves [s].
    window : float
        Residual window [s].
    band_mm : float
        Settling band [mm].
    branch : str
    on_progress : callable, optional

    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant simulated (:func:`residual_map`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    ResidualMap
        One column per move (the standard cycle first when reachable).
    """
    check_plant_model(model)
    _check_options(kind, METHODS, window, band_mm)  # before the moves are planned
    return evaluate_moves(
        robot,
        long_moves(robot, duration, branch),
        kind=kind,
        duration=duration,
        window=window,
        band_mm=band_mm,
        on_progress=on_progress,
        model=model,
        z=z,
    )
