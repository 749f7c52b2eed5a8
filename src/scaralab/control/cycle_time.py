"""The cycle-time study: the shortest standard cycle an arm can do, settled, within its limits.

SCARA vendors rate their arms by the *standard cycle time*: 25 mm up, 300 mm across, 25 mm down and
back, with a stated payload.  This module answers the question for any arm and any suppression method:
how short can the cycle be so that each leg is done (the controller's in-position window, or the tool
settled within a band), no drive limit is reached, and what does a shaper buy.

The cycle, as a controller runs it (:mod:`scaralab.control.cycles`)
    an arch per leg: the quill rises, the joints make a time-optimal jerk-limited point-to-point move
    (Ruckig, :mod:`scaralab.control.motion`), the quill comes down; the horizontal move starts when the
    quill has risen the depart height ``blend`` × the lift and ends when the descending quill is the
    approach height (the same) above the target (:data:`~scaralab.control.policy.DEFAULT_BLEND`).  With a
    shaper the joint reference is convolved with it (it lasts the shaper's duration longer).  J4 may turn
    during the horizontal move (``yaw``); the Z and J4 drives (``drives.z``, ``drives.yaw``) give the
    quill's limits, else a class estimate (:data:`QUILL_LIMITS`, announced).

What a leg costs (:mod:`scaralab.control.cycle_measures`)
    ``T_leg = max(end of the descent, end of the horizontal move + the time the leg is done)``, the leg
    done by ``criterion``: ``"in-position"`` (the default, what catalogue cycle times mean) when the
    encoder-seen tool error enters the in-position window, ``"band"`` when the tool is proved settled
    within ``band_mm`` (the modal envelope of :func:`scaralab.control.moves.run_moves`); both are
    reported.  The cycle time is the sum of the two legs, a *burst* (peak limits only, as catalogues
    measure it); the *continuous* cycle is the shortest period the motors sustain thermally.

Motion limits and the search
    The base joint limits come from the drives (:func:`joint_motion_limits`): velocity the joint's
    maximum speed (motor maximum / N) × :data:`SPEED_MARGIN`, acceleration N × the motor's peak
    torque over the joint's largest inertia (link side, rotor included), jerk that acceleration over
    :data:`JERK_TIME_S`.  The search scales acceleration and jerk together by a factor ``s`` (a
    controller's acceleration override) and simulates both legs of the cycle on the nonlinear
    servo-driven flexible-joint arm with torque saturation and speed limiting: a candidate is
    *feasible* when both legs are done and no peak limit is reached (peak torque, speed, reducer peak
    torque; the rated torque is the continuous cycle's, found by its own search on the same grid).
    Method: the cycle times of a log-spaced grid of ``s`` (:data:`SEARCH_GRID`) are simulated in one
    batch; then a golden-section search on the bracket around the best feasible grid point
    (:data:`REFINE_STEPS` steps; an infeasible point counts as +inf), which also finds the feasibility
    boundary when a limit binds.  The result is the best candidate evaluated.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from scaralab.control.cycle_measures import continuous_period, cycle_usage, in_position_time
from scaralab.control.cycle_result import CycleTimeComparison, CycleTimeResult
from scaralab.control.cycles import DEFAULT_BLEND, plan_arch_cycle
from scaralab.control.limits import LimitUsage
from scaralab.control.motion import MotionLimits, MotionProfile, plan_point_to_point
from scaralab.control.moves import MovePlan, ToolReference, run_moves
from scaralab.control.plant import (
    FEEDFORWARDS,
    FLEXIBLE_PLANTS,
    STIFF_METHOD,
    JointReference,
    bending_split,
    check_integration_cost,
    check_plant_model,
    integration_method,
)
from scaralab.control.policy import (
    CYCLE_BAND_MM,
    CYCLE_CRITERIA,
    DEFAULT_PREVIEW_HORIZON,
    IN_POSITION_MM,
    SHAPER_METHODS,
)
from scaralab.control.quill import QUILL_CLASS_LIMITS, QuillLimits, quill_limits, quill_usage, yaw_limits
from scaralab.control.shapers import Shaper, design_shaper, shape_signal
from scaralab.errors import ConfigError
from scaralab.kinematics import closed_form as kin
from scaralab.kinematics.trajectory import STANDARD_CYCLE, TipTrajectory
from scaralab.models.rigid_arm import mass_matrix

__all__ = [
    "CYCLE_BAND_MM",
    "CYCLE_CRITERIA",
    "IN_POSITION_MM",
    "JERK_TIME_S",
    "QUILL_LIMITS",
    "SEARCH_GRID",
    "REFINE_STEPS",
    "SPEED_MARGIN",
    "CYCLE_SETTLE_WINDOW_S",
    "STIFF_BACKOFF",
    "CycleTimeResult",
    "CycleTimeComparison",
    "joint_motion_limits",
    "cycle_time",
    "compare_cycle_times",
    "SHAPER_METHODS",
]

#: ramp time of the jerk limit: jerk = acceleration / JERK_TIME_S [s]
JERK_TIME_S = 0.02
#: the planned speed stays this fraction of the joint's maximum speed (room for the servo's corrections)
SPEED_MARGIN = 0.95
#: Z axis (quill) limits without a ``[drives.z]``: a class estimate (:data:`scaralab.control.quill.QUILL_CLASS_LIMITS`)
QUILL_LIMITS = QUILL_CLASS_LIMITS
#: the acceleration-override factors of the first, batched pass of the search
SEARCH_GRID = tuple(float(x) for x in np.geomspace(0.05, 2.0, 9))
#: golden-section steps after the grid
REFINE_STEPS = 6
#: residual window after each horizontal move [s] (the record is extended to prove settling)
CYCLE_SETTLE_WINDOW_S = 0.6
#: a cycle searched on the flexible-joint plant (stiff bending links) and infeasible on the bending links
#: (a peak limit at its edge: the bending adds a little torque) is replaced by the next gentler feasible
#: candidate of the search, at most this many of them (each is an implicit simulation of seconds)
STIFF_BACKOFF = 3
_DT = 1e-3  # reference sample step [s]
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def joint_motion_limits(robot: Any) -> MotionLimits:
    """Base velocity, acceleration and jerk limits of joints 1 and 2 from the drives.

    Parameters
    ----------
    robot : Scara
        Needs ``drives.motor`` (peak torque, maximum speed).

    Returns
    -------
    MotionLimits
        velocity = max joint speed × :data:`SPEED_MARGIN` [rad/s]; acceleration = N × peak motor torque
        over the largest inertia the joint sees (M11 of the stretched arm or M22, plus N² J_m) [rad/s²];
        jerk = acceleration / :data:`JERK_TIME_S` [rad/s³].

    Raises
    ------
    ConfigError
        ``drives.motor`` missing: no torque or speed limit is known.
    """
    d = robot.drives
    if d.motor is None:
        raise ConfigError(
            "drives.motor: the cycle time needs the motors' peak torque and maximum speed "
            "([drives.motor] rated_torque, peak_torque, max_speed_rpm)"
        )
    m0 = mass_matrix(robot, 0.0)
    inertia = np.array([m0[0, 0], m0[1, 1]]) + np.array(d.reflected_inertia)
    acc = np.array(d.peak_torque_link) / inertia
    return MotionLimits(velocity=SPEED_MARGIN * np.array(d.max_joint_speed), acceleration=acc, jerk=acc / JERK_TIME_S)


def _accel_override(limits: MotionLimits, s: float) -> MotionLimits:
    return MotionLimits(velocity=limits.velocity, acceleration=limits.acceleration * s, jerk=limits.jerk * s)


@dataclass(frozen=True)
class _Leg:
    """One horizontal move of the cycle and its timeline offsets [s]."""

    plan: MovePlan
    profile: MotionProfile
    start_offset_s: float  # horizontal start after the leg starts (the quill rise to the blend height)
    descent_end_s: float  # end of the descent after the leg starts
    z_segments: tuple = ()  # (start [s] after the leg starts, quill profile): the rise and the descent
    yaw_profile: MotionProfile | None = None  # the J4 rotation, started with the horizontal move


def _joint_reference(profile: MotionProfile, shaper: Shaper) -> JointReference:
    n = int(math.ceil(profile.duration_s / _DT - 1e-9)) + 1
    t = _DT * np.arange(max(n, 2))
    q, dq, ddq, _ = profile.sample(t)
    if shaper.duration > 0.0:
        t, stacked = shape_signal(t, np.stack([q, dq, ddq], axis=1), shaper)
        q, dq, ddq = stacked[:, 0], stacked[:, 1], stacked[:, 2]
    return JointReference(t, q, dq, ddq)


def _tool_reference(robot: Any, jref: JointReference, end_time: float, label: str, shaper: Shaper) -> ToolReference:
    x, y = kin.forward(robot, jref.q[:, 0], jref.q[:, 1])
    jac = kin.jacobian(robot, jref.q[:, 0], jref.q[:, 1])
    v = np.einsum("nij,nj->ni", jac, jref.dq)
    pos = np.column_stack([x, y, np.zeros_like(x)])
    vel = np.column_stack([v, np.zeros(len(x))])
    acc = np.gradient(vel, jref.t, axis=0)
    tip = TipTrajectory(jref.t, pos, vel, acc, np.zeros(len(x), dtype=int), label)
    return ToolReference(tip, float(end_time), label, shaper)


def _legs(
    robot: Any,
    q_from: np.ndarray,
    q_to: np.ndarray,
    limits: MotionLimits,
    shaper_kind: str,
    *,
    lift_m: float,
    blend: float,
    band_mm: float,
    branch: str,
    quill: QuillLimits,
    yaw_rad: float = 0.0,
    in_position_mm: float = IN_POSITION_MM,
    criterion: str = "in-position",
    model: str = "flexible-joint",
    z: float = 0.0,
    stiff_ok: bool = False,
    design_model: str | None = None,
    feedforward: str = "rigid",
) -> list[_Leg]:
    """Both legs (there and back) of a cycle at the given joint limits, ready to simulate (``stiff_ok``: a
    flexible-link plant whose bending links need the implicit integrator is accepted, not refused;
    ``design_model``: the model the shapers are designed on, default ``model``)."""
    legs = []
    if lift_m > 0.0:
        zl = quill.z
        up, down, t_bu = _rise(float(lift_m), float(blend), tuple(zl.velocity), tuple(zl.acceleration), tuple(zl.jerk))
        t_z = up.duration_s
    else:
        t_bu = t_z = 0.0
    for k, (a, b) in enumerate(((q_from, q_to), (q_to, q_from))):
        prof = plan_point_to_point(a, b, limits)
        yaw_prof = None
        if yaw_rad != 0.0:  # J4 turns there and back again, starting with the horizontal move
            ends = (0.0, yaw_rad) if k == 0 else (yaw_rad, 0.0)
            yaw_prof = plan_point_to_point([ends[0]], [ends[1]], quill.yaw)
        shaper = (
            Shaper.identity()
            if shaper_kind == "none"
            else design_shaper(robot, float(b[0]), float(b[1]), shaper_kind, model=design_model or model, z=z)
        )
        jref = _joint_reference(prof, shaper)
        motion_end = prof.duration_s + shaper.duration
        if yaw_prof is not None:  # the part is placed when J4 has turned too
            motion_end = max(motion_end, yaw_prof.duration_s)
        cmd = _tool_reference(robot, jref, motion_end, f"cycle leg, {shaper_kind}", shaper)
        base = _tool_reference(
            robot, _joint_reference(prof, Shaper.identity()), prof.duration_s, "cycle leg", Shaper.identity()
        )
        plan = MovePlan(
            robot,
            robot,
            base,
            cmd,
            jref,
            shaper,
            0.0,
            "pd",
            feedforward,
            False,
            DEFAULT_PREVIEW_HORIZON,
            float(band_mm),
            shaper_kind,
            False,
            CYCLE_SETTLE_WINDOW_S,
            10.0,
            model,
            float(z),
        ).with_record(CYCLE_SETTLE_WINDOW_S)
        t_sim = plan.with_record(plan.settle_limit).t_end
        check_integration_cost(robot, jref, t_sim, model=model, z=z)
        if not stiff_ok and integration_method(robot, jref, t_sim, model=model, z=z) == STIFF_METHOD:
            raise ConfigError(
                "bending_stiffness: the links' bending modes make every simulation of this arm stiff "
                "(the implicit integrator takes seconds per move, and the cycle search simulates "
                "dozens): search the cycle with --model flexible-link (stiff bending quasi-static) "
                "and check it with `move --model flexible-link-full`"
            )
        if lift_m > 0.0:
            t_bd = t_z - t_bu  # the descent passes the blend height this long before it ends (mirror of the rise)
            t_down = max(t_z, t_bu + motion_end - t_bd)
            descent_end = t_down + t_z
            z_segments = ((0.0, up), (t_down, down))
        else:
            descent_end = motion_end
            z_segments = ()
        legs.append(_Leg(plan, prof, t_bu, descent_end, z_segments, yaw_prof))
    return legs


@functools.lru_cache(maxsize=64)
def _rise(
    lift_m: float, blend: float, velocity: tuple, acceleration: tuple, jerk: tuple
) -> tuple[MotionProfile, MotionProfile, float]:
    """The quill's rise and descent by ``lift_m`` [m] at its limits and the time [s] the rise passes the blend
    height; the same for every candidate of a search (its legs differ in the horizontal move): computed once."""
    limits = MotionLimits(velocity, acceleration, jerk)
    up = plan_point_to_point([0.0], [lift_m], limits)
    down = plan_point_to_point([lift_m], [0.0], limits)
    return up, down, _first_time_above(up, blend * lift_m)


def _first_time_above(profile: MotionProfile, level: float) -> float:
    lo, hi = 0.0, profile.duration_s
    if level >= profile.end[0]:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if profile.sample(mid)[0][0] >= level:
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True)
class _Candidate:
    scale: float
    cycle_time_s: float  # by the search's criterion, burst (peak limits only); NaN when not feasible
    feasible: bool
    reason: str
    legs: tuple
    results: tuple
    leg_times_s: tuple
    usage: LimitUsage | None
    in_position_s: tuple = (math.nan, math.nan)  # per leg, after its reference ends
    band_leg_times_s: tuple = (math.nan, math.nan)  # per leg, ended by the band (NaN: not settled)
    inpos_leg_times_s: tuple = (math.nan, math.nan)  # per leg, ended by the in-position window
    continuous_period_s: float = math.nan  # shortest repeat period the motors sustain (thermal), NaN: infeasible
    continuous_binding: tuple = ()
    quill: dict = field(default_factory=dict)


def _quill_records(robot: Any, legs: tuple, times: list[float]) -> tuple[np.ndarray, ...] | None:
    """Z (and J4) rates and accelerations over the cycle: the legs' quill profiles up to each leg's end."""
    if robot.drives.z is None:
        return None
    ts, dzs, ddzs, dys, ddys = [], [], [], [], []
    offset = 0.0
    for leg, t_leg in zip(legs, times):
        span = t_leg if math.isfinite(t_leg) else leg.descent_end_s
        t = np.arange(0.0, span + 0.5 * _DT, _DT)
        dz = np.zeros_like(t)
        ddz = np.zeros_like(t)
        for t0, prof in leg.z_segments:
            inside = (t >= t0) & (t <= t0 + prof.duration_s)
            _, v, a, _ = prof.sample(t[inside] - t0)
            dz[inside] = v[:, 0]
            ddz[inside] = a[:, 0]
        dy = np.zeros_like(t)
        ddy = np.zeros_like(t)
        if leg.yaw_profile is not None:
            inside = (t >= leg.start_offset_s) & (t <= leg.start_offset_s + leg.yaw_profile.duration_s)
            _, v, a, _ = leg.yaw_profile.sample(t[inside] - leg.start_offset_s)
            dy[inside] = v[:, 0]
            ddy[inside] = a[:, 0]
        ts.append(t + offset)
        dzs.append(dz)
        ddzs.append(ddz)
        dys.append(dy)
        ddys.append(ddy)
        offset = ts[-1][-1] + _DT
    return tuple(np.concatenate(v) for v in (ts, dzs, ddzs, dys, ddys))


def _evaluate(
    robot: Any,
    q_from: np.ndarray,
    q_to: np.ndarray,
    base: MotionLimits,
    scales: list[float],
    shaper_kind: str,
    opts: dict,
) -> list[_Candidate]:
    """Simulate both legs at every acceleration scale in one batch; cycle times and feasibility.

    Each leg ends when the part may be placed: the descent is over and the move is done by the search's
    criterion (``opts["criterion"]``: the controller's in-position window, or the tool settled in the band).
    A candidate is feasible when both legs end and no peak limit is reached (a burst); its continuous period
    is the shortest repeat period the motors sustain thermally (:func:`scaralab.models.thermal`).
    """
    leg_opts = {k: v for k, v in opts.items() if k not in ("band_mm",)}
    legs_by_scale = [
        _legs(robot, q_from, q_to, _accel_override(base, s), shaper_kind, band_mm=opts["band_mm"], **leg_opts)
        for s in scales
    ]
    plans = [leg.plan for legs in legs_by_scale for leg in legs]
    results = run_moves(plans)
    out = []
    lifted = opts["lift_m"] > 0
    for i, (s, legs) in enumerate(zip(scales, legs_by_scale)):
        res = results[2 * i : 2 * i + 2]
        band_times, inpos_times, inpos, reasons = [], [], [], []
        for leg, r in zip(legs, res):
            t_in = in_position_time(robot, r, opts["in_position_mm"])
            inpos.append(t_in)
            for criterion, after, store in (
                ("band", r.settling_time_s if r.settled else math.nan, band_times),
                ("in-position", t_in, inpos_times),
            ):
                if math.isnan(after):
                    store.append(math.nan)
                    continue
                end_abs = (leg.start_offset_s if lifted else 0.0) + r.reference_end_s + after
                store.append(max(leg.descent_end_s, end_abs) if lifted else end_abs)
            if opts["criterion"] == "band":
                if not r.settled and r.resolution_mm >= opts["band_mm"]:
                    reasons.append(
                        f"the band ±{opts['band_mm']:g} mm is below the simulation's resolution "
                        f"±{r.resolution_mm:.2g} mm: settling within it cannot be shown"
                    )
                elif not r.settled:
                    reasons.append(
                        "unstable (diverges)" if not r.stable else f"not settled within {r.settling_checked_s:g} s"
                    )
            elif math.isnan(t_in):
                reasons.append(
                    "unstable (diverges)"
                    if not r.stable
                    else f"not in position (±{opts['in_position_mm']:g} mm) within {r.settling_checked_s:g} s"
                )
        times = band_times if opts["criterion"] == "band" else inpos_times
        usage = cycle_usage(robot, res, times)
        if usage is not None and usage.violations(rms=False):
            reasons.append("limit reached: " + ", ".join(usage.violations(rms=False)))
        quill = {}
        records = _quill_records(robot, tuple(legs), times) if not reasons else None
        if records is not None:
            tq, dz, ddz, dy, ddy = records
            quill = quill_usage(robot, tq, ddz, dz, dy, ddy)
            over = [k for k, v in quill.items() if "peak" in k and v > 1.0 + 1e-9]
            if over:
                reasons.append("limit reached: " + ", ".join(k.replace("_fraction", "") for k in over))
        total = float(sum(times)) if not reasons else math.nan
        period, binding = (math.nan, ())
        if not reasons:
            period, binding = continuous_period(robot, res, times, total, records)
        out.append(
            _Candidate(
                float(s),
                total,
                not reasons,
                "; ".join(dict.fromkeys(reasons)),
                tuple(legs),
                tuple(res),
                tuple(times),
                usage,
                tuple(inpos),
                tuple(band_times),
                tuple(inpos_times),
                period,
                binding,
                quill,
            )
        )
    return out


def cycle_time(
    robot: Any,
    *,
    shaper: str = "none",
    band_mm: float = CYCLE_BAND_MM,
    start: Any = None,
    end: Any = None,
    lift_m: float = STANDARD_CYCLE["height_m"],
    blend: float = DEFAULT_BLEND,
    branch: str = "elbow-down",
    q_start: Any = None,
    q_end: Any = None,
    grid: Any = SEARCH_GRID,
    refine_steps: int = REFINE_STEPS,
    model: str = "flexible-joint",
    z: float = 0.0,
    full_check: bool = True,
    in_position_mm: float = IN_POSITION_MM,
    criterion: str = "in-position",
    yaw: float = 0.0,
    feedforward: str = "rigid",
) -> CycleTimeResult:
    """Shortest standard cycle (or a given move there and back) that settles within limits.

    Parameters
    ----------
    robot : Scara
        The arm, with motor data (``drives.motor``).
    shaper : str, optional
        Suppression method: ``"none"``, ``"zv"``, ``"zvd"`` or ``"ei"`` (designed at each leg's end pose).
    band_mm : float, optional
        Settling band half-width [mm].
    start, end : (float, float), optional
        Tool points of the horizontal move [m] (default: the standard cycle's 300 mm across the arm).
    lift_m : float, optional
        Arch height [m] (0: a plain point-to-point move there and back, no quill motion).
    blend : float, optional
        Arch blending fraction in (0, 1].
    branch : str, optional
        IK branch.
    q_start, q_end : (float, float), optional
        Joint angles [rad] of the two ends instead of tool points (a joint move).
    grid : sequence of float, optional
        Acceleration-override factors of the first, batched pass (> 0).
    refine_steps : int, optional
        Golden-section steps after the grid (>= 0).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}, optional
        The plant simulated (:class:`scaralab.control.plant.ArmPlant`; the shapers are designed on it).
        ``flexible-link``: the search runs on the plant with the bending vectors far above the servo band
        quasi-static, and if there are such vectors the cycle found is simulated once more on
        ``flexible-link-full`` (every vector dynamic, Radau; ``full_check``).  A flexible-link plant that
        would still need the implicit integrator is searched on the flexible-joint plant and only the cycle
        found is simulated on it (``search`` says so).
    full_check : bool, optional
        Check the cycle found on ``flexible-link-full`` when the search had quasi-static bending vectors
        (default True; it costs one simulation of the cycle with every bending mode resolved, about 25 s
        for scara-600 with EI 1e5 / 5e4 N m^2).
    z : float, optional
        Quill position [m] of the flexible-link model (free length -z), held during the cycle.
    in_position_mm : float, optional
        In-position window at the tool [mm] (:data:`IN_POSITION_MM`), > 0.
    criterion : {"in-position", "band"}, optional
        What ends a leg in the search: the controller's in-position window (the default; what catalogue
        cycle times mean) or the tool settled within ``band_mm``.  Both are reported.
    yaw : float, optional
        J4 rotation during each horizontal move, there and back [rad] (0: none; needs ``drives.yaw``).
    feedforward : {"none", "motor", "rigid", "flatness"}, optional
        The servo's feedforward (:func:`scaralab.control.plant.feedforward_torque`; default ``"rigid"``;
        ``"flatness"``: the motor leads the link by the gear's wind-up).

    Returns
    -------
    CycleTimeResult

    Raises
    ------
    ConfigError
        No motor data, an unreachable point, a band or blend outside its range.
    """
    if not (math.isfinite(band_mm) and band_mm > 0.0):
        raise ConfigError(f"band_mm: must be > 0 mm (got {band_mm!r})")
    if shaper not in SHAPER_METHODS:
        raise ConfigError(f"shaper: must be one of {', '.join(SHAPER_METHODS)} (got {shaper!r})")
    if feedforward not in FEEDFORWARDS:
        raise ConfigError(f"feedforward: must be one of {', '.join(FEEDFORWARDS)} (got {feedforward!r})")
    lift = float(lift_m)
    if not (math.isfinite(lift) and lift >= 0.0):
        raise ConfigError(f"lift_m: must be >= 0 m (got {lift_m!r})")
    if not (isinstance(in_position_mm, (int, float)) and math.isfinite(in_position_mm) and in_position_mm > 0.0):
        raise ConfigError(f"in_position_mm: must be > 0 mm (got {in_position_mm!r})")
    if criterion not in CYCLE_CRITERIA:
        raise ConfigError(f"criterion: must be one of {', '.join(CYCLE_CRITERIA)} (got {criterion!r})")
    if not (isinstance(yaw, (int, float)) and math.isfinite(yaw) and abs(yaw) <= 2.0 * math.pi):
        raise ConfigError(f"yaw: must be a finite angle within one turn [rad] (got {yaw!r})")
    base = joint_motion_limits(robot)
    qlim = quill_limits(robot)
    if yaw != 0.0:
        yaw_limits(robot)  # refused here, before any work, without a wrist drive
    if q_start is not None and q_end is not None:
        q0 = np.array(q_start, dtype=float)
        q1 = np.array(q_end, dtype=float)
        x0, y0 = kin.forward(robot, q0[0], q0[1])
        x1, y1 = kin.forward(robot, q1[0], q1[1])
        start, end = (float(x0), float(y0)), (float(x1), float(y1))
    else:
        plan0 = plan_arch_cycle(
            robot, base, qlim.z, start=start, end=end, lift_m=max(lift, 1e-3), blend=blend, branch=branch
        )
        q0, q1, start, end = plan0.q_start, plan0.q_end, plan0.start, plan0.end
    opts = {
        "lift_m": lift,
        "blend": float(blend),
        "band_mm": float(band_mm),
        "branch": branch,
        "model": check_plant_model(model),
        "z": float(z),
        "quill": qlim,
        "yaw_rad": float(yaw),
        "in_position_mm": float(in_position_mm),
        "criterion": criterion,
        "feedforward": feedforward,
    }
    grid = sorted(float(g) for g in grid)
    if not grid or not all(math.isfinite(g) and g > 0 for g in grid):
        raise ConfigError(f"grid: must be positive acceleration-override factors (got {grid!r})")
    if not (isinstance(refine_steps, int) and 0 <= refine_steps <= 40):
        raise ConfigError(f"refine_steps: must be a whole number in 0..40 (got {refine_steps!r})")
    # stiff bending links that stay dynamic (kHz modes: every simulation implicit, seconds each): the search
    # runs on the flexible-joint plant and only its pick is simulated on the flexible-link plant
    stiff = opts["model"] in FLEXIBLE_PLANTS and any(
        integration_method(
            robot, leg.plan.jref, leg.plan.with_record(leg.plan.settle_limit).t_end, model=model, z=float(z)
        )
        == STIFF_METHOD
        for leg in _legs(robot, q0, q1, _accel_override(base, grid[-1]), shaper, **opts, stiff_ok=True)
    )
    search_opts = dict(opts, model="flexible-joint", z=0.0) if stiff else opts
    evaluated = _evaluate(robot, q0, q1, base, grid, shaper, search_opts)
    best = _refine(robot, q0, q1, base, shaper, search_opts, evaluated, refine_steps)
    # the continuous cycle: the acceleration whose thermally sustainable period is shortest (its own golden
    # section when the burst's best is not it: a gentler cycle may need no dwell)
    cont = min(
        (c for c in evaluated if c.feasible and math.isfinite(c.continuous_period_s)),
        key=lambda c: c.continuous_period_s,
        default=None,
    )
    if cont is not None and best is not None and cont.continuous_period_s > best.cycle_time_s * (1.0 + 1e-9):
        cont = _refine(robot, q0, q1, base, shaper, search_opts, evaluated, refine_steps, "continuous_period_s")
    # no feasible candidate: report the gentlest one evaluated (its reasons say what failed)
    pick = best if best is not None else min(evaluated, key=lambda c: c.scale)
    backed_off = ""
    if stiff:  # the cycle found, simulated on the bending links (its own settling, limits and feasibility)
        gentler = sorted((c for c in evaluated if c.feasible and c.scale < pick.scale), key=lambda c: -c.scale)
        first = None
        for cand in [pick, *gentler[:STIFF_BACKOFF]] if pick.feasible else [pick]:
            redo = _evaluate(robot, q0, q1, base, [cand.scale], shaper, dict(opts, stiff_ok=True))[0]
            first = redo if first is None else first
            if redo.feasible:
                break
        if redo.feasible and redo is not first:
            backed_off = (
                f"; the search's best (s = {first.scale:.4g}) is infeasible on the flexible-link plant "
                f"({first.reason}): the next gentler candidate feasible on it (s = {redo.scale:.4g}) is reported"
            )
        pick = redo if redo.feasible else first
    split = bending_split(robot, float(z), model) if opts["model"] in FLEXIBLE_PLANTS else None
    check = None
    if split is not None and split.n_quasi_static and full_check:
        # the cycle found (the same commanded motion and shaper), on the plant with every bending vector dynamic
        started = time.perf_counter()
        full = _evaluate(
            robot,
            q0,
            q1,
            base,
            [pick.scale],
            shaper,
            dict(opts, model="flexible-link-full", stiff_ok=True, design_model=model),
        )[0]
        method = integration_method(
            robot, full.legs[0].plan.jref, full.legs[0].plan.t_end, model="flexible-link-full", z=float(z)
        )
        check = {
            "model": "flexible-link-full",
            "integration": method,
            "cycle_time_s": full.cycle_time_s if full.feasible else None,
            "settled": full.feasible,
            "leg_times_s": [None if math.isnan(t) else t for t in full.leg_times_s],
            "settling_time_s": [r.settling_time_s for r in full.results],
            "reason": full.reason,
            "runtime_s": time.perf_counter() - started,
        }
    settle = tuple(r.settling_time_s for r in pick.results)
    return CycleTimeResult(
        method=shaper,
        cycle_time_s=pick.cycle_time_s if pick.feasible else math.nan,
        settled=pick.feasible,
        leg_times_s=pick.leg_times_s,
        settling_time_s=settle,
        band_mm=float(band_mm),
        acceleration_scale=pick.scale,
        joint_limits=_accel_override(base, pick.scale),
        usage=pick.usage,
        limits_binding=[b for b in pick.usage.binding() if "rated" not in b] if pick.usage is not None else [],
        candidates=tuple((c.scale, c.cycle_time_s, c.feasible, c.reason) for c in evaluated),
        legs=pick.results,
        start=tuple(start),
        end=tuple(end),
        lift_m=lift,
        blend=float(blend),
        criterion=criterion,
        in_position_mm=float(in_position_mm),
        in_position_time_s=pick.in_position_s,
        band_cycle_time_s=float(sum(pick.band_leg_times_s)) if pick.feasible else math.nan,
        continuous_cycle_time_s=cont.continuous_period_s if cont is not None else math.nan,
        continuous_acceleration_scale=cont.scale if cont is not None else math.nan,
        continuous_limits_binding=(
            (cont.continuous_binding or tuple(cont.usage.binding() if cont.usage is not None else ()))
            if cont is not None
            else ()
        ),
        quill=qlim,
        quill_limits=qlim.z,
        quill_usage=pick.quill,
        yaw_rad=float(yaw),
        search=(
            f"acceleration override s on a {len(grid)}-point grid in [{grid[0]:g}, {grid[-1]:g}], then "
            f"{refine_steps} golden-section steps around the best feasible point"
            + (
                "; searched on the flexible-joint plant (the links' bending modes make every flexible-link "
                "simulation implicit), the cycle found simulated on the flexible-link plant (Radau)"
                if stiff
                else ""
            )
            + backed_off
            + (f"; {split.text()}" if split is not None else "")
            + (
                "; the cycle found checked on flexible-link-full (every bending vector dynamic, "
                f"{check['integration']}): {_check_text(check)}"
                if check is not None
                else ""
            )
        ),
        model=model,
        z_m=float(z),
        bending=split,
        full_check=check,
        feedforward=feedforward,
    )


def _check_text(check: dict) -> str:
    if not check["settled"]:
        return f"not feasible ({check['reason']})"
    return f"{check['cycle_time_s']:.4f} s"


def _refine(
    robot: Any,
    q0: np.ndarray,
    q1: np.ndarray,
    base: MotionLimits,
    shaper: str,
    opts: dict,
    evaluated: list[_Candidate],
    steps: int,
    objective: str = "cycle_time_s",
) -> _Candidate | None:
    """Golden-section search around the best feasible grid point of ``objective`` (a candidate's
    ``cycle_time_s`` or ``continuous_period_s``); appends to ``evaluated``."""

    def cost(c: _Candidate) -> float:
        v = getattr(c, objective)
        return v if c.feasible and math.isfinite(v) else math.inf

    grid = sorted(evaluated, key=lambda c: c.scale)
    feas = [i for i, c in enumerate(grid) if math.isfinite(cost(c))]
    if not feas:
        return None
    i = min(feas, key=lambda k: cost(grid[k]))
    lo = grid[max(i - 1, 0)].scale
    hi = grid[min(i + 1, len(grid) - 1)].scale

    cache = {c.scale: c for c in evaluated}

    def at(s: float) -> _Candidate:
        if s not in cache:
            c = _evaluate(robot, q0, q1, base, [s], shaper, opts)[0]
            cache[s] = c
            evaluated.append(c)
        return cache[s]

    a, b = lo, hi
    x1 = b - _GOLDEN * (b - a)
    x2 = a + _GOLDEN * (b - a)
    for _ in range(steps):
        if cost(at(x1)) <= cost(at(x2)):
            b, x2 = x2, x1
            x1 = b - _GOLDEN * (b - a)
        else:
            a, x1 = x1, x2
            x2 = a + _GOLDEN * (b - a)
    return min((c for c in evaluated if math.isfinite(cost(c))), key=cost)


def compare_cycle_times(
    robot: Any, methods: tuple = SHAPER_METHODS, on_done: Callable[[str], None] | None = None, **kwargs: Any
) -> CycleTimeComparison:
    """:func:`cycle_time` for each suppression method.

    Parameters
    ----------
    robot : Scara
        The arm.
    methods : tuple of str, optional
        Shaper types.
    on_done : callable, optional
        Called with each method's name when it finishes (a progress bar).
    **kwargs
        Passed to :func:`cycle_time`; with several methods and ``full_check`` (default True) only the best
        method's cycle is checked on ``flexible-link-full`` (its ``full_check``; the others' are None).

    Returns
    -------
    CycleTimeComparison
    """
    check = bool(kwargs.pop("full_check", True))
    several = len(methods) > 1
    results = []
    for m in methods:
        results.append(cycle_time(robot, shaper=m, full_check=check and not several, **kwargs))
        if on_done is not None:
            on_done(m)
    comp = CycleTimeComparison(tuple(results), robot.name)
    best = comp.best()
    if check and several and best is not None and best.bending is not None and best.bending.n_quasi_static:
        # the full-model check (tens of seconds for stiff links) of the best method's cycle only: the same
        # cycle (its acceleration override, shaper and options) evaluated once more with the check
        opts = {k: v for k, v in kwargs.items() if k not in ("grid", "refine_steps")}
        redo = cycle_time(
            robot, shaper=best.method, grid=[best.acceleration_scale], refine_steps=0, full_check=True, **opts
        )
        done = dataclasses.replace(
            best,
            full_check=redo.full_check,
            search=best.search + f"; the cycle found checked on flexible-link-full (every "
            f"bending vector dynamic, {redo.full_check['integration']}): "
            f"{_check_text(redo.full_check)} (the best method's only)",
        )
        comp = CycleTimeComparison(tuple(done if r is best else r for r in results), robot.name)
    return comp
