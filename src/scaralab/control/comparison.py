"""Every vibration-suppression method on one move, side by side (``scaralab shaper-compare``).

Methods (all on the same tool path and nominal duration):

* ``unshaped``   — the chosen time law, PD servo + rigid feedforward, nonlinear model;
* ``s-curve``    — the jerk-limited time law instead (the industrial baseline);
* ``zv``, ``zvd``, ``ei`` — the shaper for the dominant mode at the end pose;
* ``zvd-2mode``  — ZVD shapers for both underdamped modes, convolved;
* ``pd-linear``  — the PD servo on the linearised model (like-for-like with preview);
* ``preview``    — the LQ preview controller on the linearised model, full state measured;
* ``preview-nonlinear`` — the same controller as a sampled-data loop on the nonlinear arm;
* ``preview-observer`` — the same with the state estimated from the motor
  encoders by a Kalman predictor designed on the nominal model.

Robustness at ±20 %: the methods are designed on the nominal robot and run on
arms whose joint stiffnesses are scaled so that the dominant closed-loop
mode at the end pose moves by exactly −20 % and +20 % (the scale factor is
found by a root search; the servo stiffens the mode, so it is not simply
1.2²); model-free methods (unshaped, S-curve) are run on the same arms.  The
robustness runs use a shorter window (``robustness_window``), since only
their residual amplitude is reported.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable


from scaralab.errors import ConfigError
from scaralab.control import settling as _settle
from scaralab.control.moves import MoveOptions, MovePlan, ToolReference, plan_move, run_moves
from scaralab.control.shapers import SensitivityCurves, closed_loop_modes, sensitivity_curves
from scaralab.outputs import html_table
from scaralab.outputs.serialize import frozen_arrays

__all__ = [
    "METHODS",
    "RobustnessUnavailable",
    "Comparison",
    "compare_methods",
    "mode_sensitivity",
    "dominant_mode",
    "DEFAULT_ROBUSTNESS_WINDOW_S",
    "ROBUSTNESS_RATIOS",
    "REPORT_SETTLE_WINDOW_S",
    "REPORT_QUICK_SETTLE_WINDOW_S",
    "REPORT_ROBUSTNESS_WINDOW_S",
]

METHODS = (
    "unshaped",
    "s-curve",
    "zv",
    "zvd",
    "ei",
    "zvd-2mode",
    "pd-linear",
    "preview",
    "preview-nonlinear",
    "preview-observer",
)
# joint-stiffness frequency factors searched by _frequency_error_arm (stiffness x 0.04 .. 25)
STIFFNESS_FREQUENCY_FACTORS = (0.2, 5.0)
from scaralab.control.policy import (
    DEFAULT_ROBUSTNESS_WINDOW_S,
    DIVERGED_MM,  # noqa: E402
    REPORT_QUICK_SETTLE_WINDOW_S,
    REPORT_ROBUSTNESS_WINDOW_S,
    REPORT_SETTLE_WINDOW_S,
    ROBUSTNESS_RATIOS,
)

# residuals above this are reported as a diverging (unstable) closed loop (the runs' own divergence bound)
_UNSTABLE_MM = DIVERGED_MM
from scaralab.control.plant import linearised_servo_system, reference_input
from scaralab.kinematics.closed_form import inverse
from scaralab.outputs.plottable import Plottable


def _scaled_stiffness(robot: Any, frequency_factor: float) -> Any:
    """The robot with its joint stiffness times ``frequency_factor``² (link modes move by about that factor).

    Where the reducers define the stiffness (their catalogue curve or one value, and a belt in
    series) the whole curve is scaled, so the joint stiffness follows it.

    Parameters
    ----------
    robot : Scara
        The arm.
    frequency_factor : float
        Factor on the joint-spring frequencies (> 0).

    Returns
    -------
    Scara
    """
    f2 = frequency_factor**2
    red = robot.drives.reducer
    if red is not None and red.has_stiffness:
        changes = {
            nm: tuple(f2 * v for v in getattr(red, nm))
            for nm in ("stiffness", "k1", "k2", "k3", "belt_stiffness")
            if getattr(red, nm) is not None
        }
        for nm in ("t1", "t2"):  # the breakpoints stay where they are in torque
            if getattr(red, nm) is not None:
                changes[nm] = getattr(red, nm)
        return robot.replace_path("drives.reducer", dataclasses.replace(red, **changes))
    return robot.replace_path("joints.stiffness", tuple(f2 * v for v in robot.joints.stiffness))


def _scaled_gains(robot: Any, frequency_factor: float) -> Any:
    """The robot with its servo gains scaled so the rigid servo mode moves by ``frequency_factor``.

    kp × factor² and kd × factor (for a cascade servo: position and velocity gains × factor each),
    which keeps the servo mode's damping ratio.

    Parameters
    ----------
    robot : Scara
        The arm.
    frequency_factor : float
        Factor on the servo-mode frequency (> 0).

    Returns
    -------
    Scara
    """
    d = robot.drives
    f = frequency_factor
    if d.servo == "cascade":
        return robot.replace_path(
            "drives",
            dataclasses.replace(
                d,
                position_gain=tuple(f * v for v in d.position_gain),
                velocity_gain=tuple(f * v for v in d.velocity_gain),
            ),
        )
    return robot.replace_path(
        "drives", dataclasses.replace(d, kp=tuple(f * f * v for v in d.kp), kd=tuple(f * v for v in d.kd))
    )


def _with_payload(robot: Any, mass: float) -> Any:
    """The robot carrying ``mass`` [kg] of payload (at its payload offset and inertia).

    Parameters
    ----------
    robot : Scara
        The arm.
    mass : float
        Payload mass [kg], >= 0.

    Returns
    -------
    Scara
    """
    return robot.replace_path("payload.mass", float(mass))


#: what the robustness study can vary, in the order it tries them: each moves the dominant mode
#: by its own mechanism (joint springs, servo, inertia)
_ROBUSTNESS_PARAMETERS = ("joint stiffness", "servo gains", "payload")
_SCALERS = {"joint stiffness": _scaled_stiffness, "servo gains": _scaled_gains}


class RobustnessUnavailable(ConfigError):
    """No parameter within its searched range moves the dominant mode by the requested ratio."""


def mode_sensitivity(robot: Any, q1: float, q2: float, change: float = 0.2) -> dict[str, tuple[float, float]]:
    """How far each robustness parameter moves the dominant closed-loop mode at a pose.

    Parameters
    ----------
    robot : Scara
        The arm (its ``payload.mass`` is taken as the rated payload).
    q1, q2 : float
        The pose [rad].
    change : float, optional
        Relative change of the joint stiffness and of the servo gains (their frequencies scaled by
        sqrt(1 ± change)).

    Returns
    -------
    dict
        Parameter -> (ratio at the low end, ratio at the high end) of the dominant mode's frequency to
        the nominal one: stiffness and gains × (1 − change) and × (1 + change); payload 0 and the rated
        payload (the nominal, ratio 1) — e.g. ``{"payload": (1.08, 1.0)}`` for an arm whose mode drops 8 %
        with its payload.
    """
    w0 = dominant_mode(robot, q1, q2).omega
    out = {}
    for name, scale in _SCALERS.items():
        lo = dominant_mode(scale(robot, math.sqrt(1.0 - change)), q1, q2).omega / w0
        hi = dominant_mode(scale(robot, math.sqrt(1.0 + change)), q1, q2).omega / w0
        out[name] = (lo, hi)
    out["payload"] = (dominant_mode(_with_payload(robot, 0.0), q1, q2).omega / w0, 1.0)
    return out


def _frequency_error_arm(robot: Any, q1: float, q2: float, ratio: float) -> tuple[Any, float, str]:
    """An arm whose dominant mode at (q1, q2) is ``ratio`` times the nominal one.

    Tries the joint stiffness first (scale × 0.04 .. 25), then the servo gains (the same range), then the
    payload (0 .. 10 × the rated payload, or 0 .. 10 kg without one): the first that reaches the ratio is
    used, so a servo-dominated arm (stiff joints) gets its frequency error from its gains.

    Parameters
    ----------
    robot : Scara
        The nominal arm.
    q1, q2 : float
        The pose [rad].
    ratio : float
        Wanted ratio of the dominant mode's frequency.

    Returns
    -------
    arm : Scara
        The modified arm.
    scale : float
        Stiffness or gain scale (kp scale for the gains), or the payload mass [kg].
    parameter : str
        Which of :data:`_ROBUSTNESS_PARAMETERS` was varied.

    Raises
    ------
    RobustnessUnavailable
        When none of them reaches ``ratio`` within its range.
    """
    w0 = dominant_mode(robot, q1, q2).omega
    reached = []
    lo, hi = STIFFNESS_FREQUENCY_FACTORS
    for name, scale in _SCALERS.items():

        def err(f: float, scale: Any = scale) -> float:
            return dominant_mode(scale(robot, f), q1, q2).omega / w0 - ratio

        e_lo, e_hi = err(lo), err(hi)
        if e_lo * e_hi < 0.0:
            f = _bisect(err, lo, hi, e_lo)
            return scale(robot, f), f * f, name
        reached.append(
            f"{name} x{lo * lo:g}..{hi * hi:g}: {min(e_lo, e_hi) + ratio:.3g}..{max(e_lo, e_hi) + ratio:.3g}"
        )
    m_hi = 10.0 * robot.payload.mass if robot.payload.mass > 0 else 10.0

    def err_m(m: float) -> float:
        return dominant_mode(_with_payload(robot, m), q1, q2).omega / w0 - ratio

    e0, e1 = err_m(0.0), err_m(m_hi)
    if e0 * e1 < 0.0:
        m = _bisect(err_m, 0.0, m_hi, e0)
        return _with_payload(robot, m), m, "payload"
    reached.append(f"payload 0..{m_hi:g} kg: {min(e0, e1) + ratio:.3g}..{max(e0, e1) + ratio:.3g}")
    raise RobustnessUnavailable(
        f"robustness: no parameter moves the dominant mode ({w0 / (2 * math.pi):.3g} Hz) to {ratio:g} times its "
        f"value ({'; '.join(reached)}) (use --no-robustness)"
    )


ROOT_XTOL = 1e-9  #: absolute tolerance of the robustness arms' root search (scale factor, or payload [kg])


def _bisect(fun: Callable[[float], float], lo: float, hi: float, f_lo: float, xtol: float = ROOT_XTOL) -> float:
    """A root of ``fun`` in [lo, hi] (``f_lo = fun(lo)``, of the opposite sign to fun(hi)) to within ``xtol``.

    Bisection: about 32 evaluations of the dominant mode (1 ms each) for the searched ranges, where
    ``scipy.optimize.brentq`` would take ~8 but its import costs 0.2-0.4 s of CPU (scipy.optimize loads
    scipy.sparse, scipy.spatial and scipy.special), a fifth of a ``shaper-compare``."""
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        f_mid = fun(mid)
        if f_mid == 0.0:
            return mid
        if (f_mid < 0.0) == (f_lo < 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def dominant_mode(robot: Any, q1: float, q2: float) -> Any:
    """The closed-loop mode with the largest tool-point participation at the pose.

    Parameters
    ----------
    robot : Scara
        The robot (with its servo gains).
    q1, q2 : float
        Joint angles of the pose [rad].

    Returns
    -------
    Mode
        ω [rad/s], ζ and participation of the dominant underdamped mode.

    Raises
    ------
    ConfigError
        When the servo-driven arm has no underdamped mode at the pose.
    """
    system = linearised_servo_system(robot, q1, q2)
    inp = reference_input(robot, system)
    modes = closed_loop_modes(system, inp)
    if not modes:
        raise ConfigError(
            "joints.damping / drives.kd: the servo-driven arm has no underdamped mode at the end pose "
            "(nothing to shape or to compare)"
        )
    return max(modes, key=lambda m: m.participation)


@dataclass(frozen=True)
@frozen_arrays
class Comparison(Plottable):
    """Result of :func:`compare_methods`.

    Attributes
    ----------
    rows : list of dict
        One per method: ``method``, ``residual_amplitude_mm``, ``settling_time_s`` (NaN: not
        proved settled within ``settling_checked_s``), ``cycle_time_s``, ``cycle_time_penalty_s``
        (reference duration minus the unshaped one), ``residual_minus20_mm``, ``residual_plus20_mm``,
        ``max_tracking_error_mm``, ``peak_torque_nm``, ``model``, ``resolution_mm`` (and
        ``resolution_minus20_mm``, ``resolution_plus20_mm`` of the robustness runs), raw floats;
        ``stable`` (every run of the method) and ``stable_nominal``, ``stable_minus20``,
        ``stable_plus20`` (each run: False when it diverged, its residual then inf, JSON null, and
        "unstable" in the table); :meth:`to_dict` and :meth:`table` give the values below the
        resolution as bounds.
    results : dict
        Method -> nominal :class:`~scaralab.control.moves.MoveResult`.
    sensitivity : SensitivityCurves
        V(ω/ω_design) of the shapers at the dominant mode.
    frequency_ratios : tuple
        Actual dominant-frequency ratios of the −20 % and +20 % arms.
    description : str
        The move.
    settle_window_s : float
        Residual window [s].
    stiffness_scales : tuple
        Scale (stiffness, kp) or payload [kg] of the −20 % and +20 % arms.
    robustness_parameters : tuple
        Which parameter made each of those arms (:data:`_ROBUSTNESS_PARAMETERS`).
    mode_sensitivity : dict
        :func:`mode_sensitivity` at the end pose.
    """

    rows: list
    results: dict
    sensitivity: SensitivityCurves
    frequency_ratios: tuple
    description: str
    settle_window_s: float
    stiffness_scales: tuple = ()
    robustness_parameters: tuple = ()
    mode_sensitivity: dict = dataclasses.field(default_factory=dict)

    def dominant_parameter(self) -> str | None:
        """The robustness parameter that moves the dominant mode most (see :func:`mode_sensitivity`)."""
        if not self.mode_sensitivity:
            return None
        return max(self.mode_sensitivity, key=lambda k: max(abs(r - 1.0) for r in self.mode_sensitivity[k]))

    def _repr_html_(self) -> str:
        """Notebook view of :meth:`table` (:func:`scaralab.outputs.html_table`)."""
        head, rows = self.table()
        return html_table(head, rows, f"Vibration suppression compared: {self.description}")

    def to_dict(self) -> dict:
        """JSON-ready: NaN as null; deviations below their resolution as null with
        ``..._below_resolution: true`` and ``..._bound_mm`` (percentages: ``..._bound_percent``)."""

        def clean(v: Any) -> Any:
            return None if isinstance(v, float) and math.isnan(v) else v

        methods = []
        for r in self.rows:
            d = {k: clean(v) for k, v in r.items()}
            for key, stem, res in _BOUNDED:
                d.update(_settle.bounded_entries(key, stem, r[key], r.get(res, 0.0)))
            for k in [k for k in r if k.endswith("_percent_of_unshaped")]:
                below = bool(r.get(k + "_is_bound", False))
                d[k] = None if below or math.isnan(r[k]) else r[k]
                d[k.replace("_percent_of_unshaped", "_below_resolution_percent_of_unshaped")] = below
                d[k.replace("_percent_of_unshaped", "_bound_percent_of_unshaped")] = r[k] if below else None
                d.pop(k + "_is_bound", None)
            methods.append(d)
        return {
            "move": self.description,
            "settle_window_s": self.settle_window_s,
            "robustness_frequency_ratios": list(self.frequency_ratios),
            "robustness_stiffness_scales": list(self.stiffness_scales),
            "robustness_parameters": list(self.robustness_parameters),
            "mode_sensitivity": {k: {"low_ratio": v[0], "high_ratio": v[1]} for k, v in self.mode_sensitivity.items()},
            "dominant_parameter": self.dominant_parameter(),
            "methods": methods,
            "sensitivity": self.sensitivity.to_dict(),
        }

    def table(self) -> tuple[list[str], list[list[Any]]]:
        """Header and rows for printing (not proved settled: 'not settled within N s'; values
        below the numerical resolution: '< r')."""
        head = [
            "method",
            "residual [mm]",
            "settling [s]",
            "cycle time [s]",
            "time penalty [s]",
            "residual -20 % [mm]",
            "residual +20 % [mm]",
            "max tracking error [mm]",
            "peak torque [N m]",
        ]
        out = []
        for r in self.rows:
            st = r["settling_time_s"]
            nominal_ok = r.get("stable_nominal", True)
            settle = (
                f"{st:.3f}"
                if not math.isnan(st)
                else "unstable"
                if not nominal_ok
                else f"not settled within {r['settling_checked_s']:g} s"
            )
            out.append(
                [
                    r["method"],
                    _fmt(r["residual_amplitude_mm"], r["resolution_mm"], nominal_ok),
                    settle,
                    "-" if math.isnan(r["cycle_time_s"]) else f"{r['cycle_time_s']:.3f}",
                    f"{r['cycle_time_penalty_s']:.3f}",
                    _fmt(r["residual_minus20_mm"], r.get("resolution_minus20_mm", 0.0), r.get("stable_minus20", True)),
                    _fmt(r["residual_plus20_mm"], r.get("resolution_plus20_mm", 0.0), r.get("stable_plus20", True)),
                    _fmt(r["max_tracking_error_mm"], r["resolution_mm"], nominal_ok),
                    "/".join(f"{v:.3g}" for v in r["peak_torque_nm"]) if nominal_ok else "-",
                ]
            )
        return head, out

    def to_csv(self) -> str:
        """One row per method; deviations below their resolution as '<r' (the resolution in its own column)."""
        keys = [
            "method",
            "residual_amplitude_mm",
            "settling_time_s",
            "cycle_time_s",
            "cycle_time_penalty_s",
            "residual_minus20_mm",
            "residual_plus20_mm",
            "max_tracking_error_mm",
        ]
        res_of = {key: res for key, _, res in _BOUNDED}
        # the run each column comes from (a diverged run's cells say "unstable")
        run_of = {"residual_minus20_mm": "minus20", "residual_plus20_mm": "plus20"}
        lines = [",".join(keys + ["resolution_mm", "peak_torque1_nm", "peak_torque2_nm", "model"])]
        for r in self.rows:
            vals = [r["method"]]
            for k in keys[1:]:
                res = r.get(res_of[k], 0.0) if k in res_of else 0.0
                if not r.get(f"stable_{run_of.get(k, 'nominal')}", True) and k in res_of:
                    vals.append("unstable")
                    continue
                vals.append(
                    f"<{_settle.round_up(res, 3):.3g}" if _settle.below_resolution(r[k], res) else f"{r[k]:.6g}"
                )
            vals.append(f"{r['resolution_mm']:.3g}")
            lines.append(",".join(vals + [f"{v:.6g}" for v in r["peak_torque_nm"]] + [f'"{r["model"]}"']))
        return "\n".join(lines) + "\n"


# (key, JSON stem, key of its resolution) of the deviations in a row
_BOUNDED = (
    ("residual_amplitude_mm", "residual", "resolution_mm"),
    ("max_tracking_error_mm", "tracking_error", "resolution_mm"),
    ("residual_minus20_mm", "residual_minus20", "resolution_minus20_mm"),
    ("residual_plus20_mm", "residual_plus20", "resolution_plus20_mm"),
)


def _fmt(v: float, resolution: float = 0.0, stable: bool = True) -> str:
    if not stable:
        return "unstable"
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return "unstable" if v > _UNSTABLE_MM else _settle.format_bounded(v, resolution, 4)


def compare_methods(
    robot: Any,
    make_reference: Callable[[str], ToolReference],
    options: MoveOptions | None = None,
    *,
    law: str = "quintic",
    methods: tuple[str, ...] = METHODS,
    robustness: bool = True,
    robustness_window: float = DEFAULT_ROBUSTNESS_WINDOW_S,
    on_run: Callable[[str], None] | None = None,
) -> Comparison:
    """Run every method on the move ``make_reference(law)`` and tabulate the measures.

    Parameters
    ----------
    robot : Scara
        The nominal robot (every method is designed on it).
    make_reference : callable
        ``law -> ToolReference`` (so the S-curve method can rebuild the move with its law).
    options : MoveOptions, optional
        The nominal runs' residual window (``settle_window`` [s]), band (``band_mm``), longest record
        (``settle_limit`` [s], extended to prove settling; default
        :data:`scaralab.control.policy.SETTLE_LIMIT_S`), preview horizon, feedforward, branch, plant model
        and integration tolerances (``rtol``, ``atol``: 1e-6 / 1e-8 rad change the measures by < 1e-3
        relative against 1e-8 / 1e-10 on the default move); default ``MoveOptions()``.  Each method sets
        its own ``shaper``, ``n_modes``, ``controller``, ``linear`` and ``observer``; every run is
        integrated by :func:`scaralab.control.moves.run_moves` (adaptive RK45).
    law : str
        Time law of the move (one of :data:`scaralab.control.moves.TIME_LAWS`).
    methods : tuple of str
        Methods to run (a subset of :data:`METHODS`).
    robustness : bool
        Also run each method on the ±20 % arms (three runs per method).
    robustness_window : float
        Window after the move for the robustness runs [s] (their residual peak only; their
        records are not extended to prove settling).
    on_run : callable, optional
        Called with a label after every simulation (progress bars).

    Returns
    -------
    Comparison
        One row per method, the nominal results and the shapers' sensitivity curves.

    Raises
    ------
    ConfigError
        A bad option (from :func:`scaralab.control.moves.plan_move`), no underdamped mode
        at the end pose, or (:class:`RobustnessUnavailable`) no robustness parameter reaching ±20 %.
    """
    opts = MoveOptions() if options is None else options
    base = opts.replace(shaper="none", n_modes=1, controller="pd", linear=None, observer=False, integrator="rk45")
    base_ref = make_reference(law)
    tgt = inverse(robot, *base_ref.target)
    q_end = (float(tgt.q1), float(tgt.q2))
    arms = {"nominal": robot}
    scales: list[float] = []
    varied: list[str] = []
    if robustness:
        for name, ratio in ROBUSTNESS_RATIOS:
            arms[name], scale, parameter = _frequency_error_arm(robot, *q_end, ratio)
            scales.append(scale)
            varied.append(parameter)
    sens = mode_sensitivity(robot, *q_end)
    w0 = dominant_mode(robot, *q_end)
    ratios = tuple(dominant_mode(arms[k], *q_end).omega / w0.omega for k in ("minus20", "plus20") if k in arms)

    # each method's shaped command and joint reference, computed once: the robustness runs and the methods
    # without a shaper (the controllers, pd-linear) share them (plan_move's reuse)
    designed: dict[tuple, MovePlan] = {}
    designed_refs: dict[str, ToolReference] = {}

    def plan(method: str, plant: Any) -> MovePlan:
        # only the residual of the robustness runs is reported: their records are not extended
        run = base if plant is robot else base.replace(settle_window=robustness_window, settle_limit=robustness_window)
        ref = base_ref
        if method == "s-curve":
            if "s-curve" not in designed_refs:
                designed_refs["s-curve"] = make_reference("s-curve")
            ref = designed_refs["s-curve"]
        elif method in ("zv", "zvd", "ei"):
            run = run.replace(shaper=method)
        elif method == "zvd-2mode":
            run = run.replace(shaper="zvd", n_modes=2)
        elif method == "pd-linear":
            run = run.replace(linear=True)
        elif method == "preview":
            run = run.replace(controller="preview")
        elif method == "preview-nonlinear":
            run = run.replace(controller="preview", linear=False)
        elif method == "preview-observer":
            run = run.replace(controller="preview", observer=True)
        design = (id(ref), run.shaper, run.n_modes)
        p = plan_move(robot, ref, run, plant=plant, label=method, reuse=designed.get(design))
        designed.setdefault(design, p)
        return p

    keys = [(m, a) for m in methods for a in arms]
    plans = [plan(m, arms[a]) for m, a in keys]
    done = run_moves(plans, base.rtol, base.atol, on_done=None if on_run is None else (lambda i: on_run(keys[i][0])))
    out_all = {key: res for key, res in zip(keys, done)}

    rows, results = [], {}
    unshaped_on: dict[str, float] = {}
    for method in methods:
        out = {a: out_all[(method, a)] for a in arms}
        nom = out["nominal"]
        results[method] = nom
        if method == "unshaped":
            unshaped_on = {k: (v.residual_amplitude_mm, v.resolution_mm) for k, v in out.items()}
        rows.append(
            {
                "method": method,
                "residual_amplitude_mm": nom.residual_amplitude_mm,
                "settling_time_s": nom.settling_time_s,
                "cycle_time_s": nom.cycle_time_s,
                "cycle_time_penalty_s": nom.reference_end_s - base_ref.end_time,
                "residual_minus20_mm": out["minus20"].residual_amplitude_mm if "minus20" in out else float("nan"),
                "residual_plus20_mm": out["plus20"].residual_amplitude_mm if "plus20" in out else float("nan"),
                "max_tracking_error_mm": nom.max_tracking_error_mm,
                "peak_torque_nm": list(nom.peak_torque_nm),
                "model": nom.model,
                "stable": all(r.stable for r in out.values()),
                **{f"stable_{k}": r.stable for k, r in out.items()},
                "resolution_mm": nom.resolution_mm,
                "settled": nom.settled,
                "settling_checked_s": nom.settling_checked_s,
            }
        )
        for k in ("minus20", "plus20"):
            if k in out:
                rows[-1][f"resolution_{k}_mm"] = out[k].resolution_mm
        for k in out:
            if k in unshaped_on and not out[k].stable:  # a diverged run has no percentage (its row says unstable)
                rows[-1][f"residual_{k}_percent_of_unshaped"] = math.nan
                rows[-1][f"residual_{k}_percent_of_unshaped_is_bound"] = False
            elif k in unshaped_on:
                pct, is_bound = _settle.percent_of(out[k].residual_amplitude_mm, out[k].resolution_mm, *unshaped_on[k])
                rows[-1][f"residual_{k}_percent_of_unshaped"] = pct
                rows[-1][f"residual_{k}_percent_of_unshaped_is_bound"] = is_bound
    sens_curves = sensitivity_curves(w0.omega, w0.zeta)
    return Comparison(
        rows, results, sens_curves, ratios, base_ref.description, base.settle_window, tuple(scales), tuple(varied), sens
    )
