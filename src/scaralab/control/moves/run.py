"""Pick-and-place moves of the servo-driven flexible SCARA and their vibration measures.

A move is a tool-point reference (a straight point-to-point move, or the
catalogue "standard cycle": 25 mm up, 300 mm across, 25 mm down and back),
optionally convolved with an input shaper (:mod:`scaralab.control.shapers`) *in tool
space* (so straight lines stay straight), turned into joint references by
inverse kinematics, and followed either by the PD servo on the nonlinear
flexible-joint model (:mod:`scaralab.control.plant`) or by the LQ preview
controller on the linearised model at the end pose (:mod:`scaralab.control.preview`).

Measures (:class:`MoveResult`), all from the tool point computed by forward
kinematics of the simulated *link* angles:

* ``max_tracking_error_mm``: peak |p(t) − p_cmd(t)| during the commanded
  (shaped) reference;
* ``residual_amplitude_mm``: peak |p(t) − p_target| over the settle window after the
  reference ends (default :data:`DEFAULT_SETTLE_WINDOW_S`);
* ``settling_time_s``: time after the reference ends until |p − p_target|
  stays inside the band (default :data:`DEFAULT_BAND_MM`, about a SCARA's
  repeatability) *for good*: the modal envelope of the closed loop at the end of
  the record proves it stays there (:mod:`scaralab.control.settling`), the
  simulation being extended as needed up to :data:`SETTLE_LIMIT_S` after the
  reference ends; NaN (JSON null, ``settled: false``) if it cannot be proved
  within that time (``settling_checked_s``), so the value does not depend on the
  settle window;
* ``cycle_time_s``: reference duration (shaper delay included) plus the settling time;
* ``peak_torque_nm``: peak |τ| per joint (motor torque referred to the link side);
* ``resolution_mm``: the numerical resolution of the deviations
  (:mod:`scaralab.control.settling`); deviations below it are given as bounds.

Paths, time laws and the inverse kinematics come from :mod:`scaralab.kinematics.trajectory`.
The Z quill moves (25 mm up/down) do not load the planar arm model (quill,
tool and payload are lumped at the end of link 2); they are dwell phases for
the horizontal dynamics and are kept in the tool reference (``z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scaralab.kinematics import trajectory as _traj
from scaralab.control.limits import LimitUsage, limit_usage
from scaralab.errors import ConfigError, SingularPoseError, UnreachableError
from scaralab.kinematics.closed_form import forward, inverse
from scaralab.control import settling as _settle
from scaralab.control.plant import (FLEXIBLE_PLANTS, JointReference, bending_split, check_integration_cost,
                                    check_plant_model, servo_tail_matrices, simulate,
                                    simulate_batch)
from scaralab.control.shapers import Shaper, design_shaper, shape_signal
from scaralab.outputs import frozen_arrays

__all__ = [
    "TIME_LAWS",
    "CONTROLLERS",
    "ToolReference",
    "MoveResult",
    "point_to_point_reference",
    "standard_cycle_reference",
    "shape_reference",
    "joint_reference",
    "measure_move",
    "MovePlan",
    "plan_move",
    "run_moves",
    "run_moves_fixed_step",
    "run_move",
    "INTEGRATORS",
    "check_endpoint",
    "SINGULAR_MARGIN",
    "DEFAULT_BAND_MM",
    "DEFAULT_SETTLE_WINDOW_S",
    "SETTLE_LIMIT_S",
    "DEFAULT_POINT_TO_POINT_DURATION_S",
    "DEFAULT_CYCLE_DURATION_S",
    "DEFAULT_PREVIEW_HORIZON",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "MAX_SETTLE_WINDOW",
]

from scaralab.control.policy import (DEFAULT_ATOL, DEFAULT_BAND_MM, DEFAULT_CYCLE_DURATION_S,  # noqa: E402
                                     DEFAULT_POINT_TO_POINT_DURATION_S, DEFAULT_PREVIEW_HORIZON, DEFAULT_RTOL,
                                     DEFAULT_SETTLE_WINDOW_S, DIVERGED_MM, MAX_EXTENSIONS, MAX_SETTLE_WINDOW,
                                     SETTLE_LIMIT_S)
import dataclasses
from scaralab.control.preview import design_preview, simulate_linear_pd, simulate_preview, simulate_preview_nonlinear
from scaralab.outputs import html_table, human_header
from scaralab.control.batch import DEFAULT_BATCH_STEP_S, record_length, simulate_moves
from scaralab.outputs.plottable import Plottable

# rest-to-rest time laws of scaralab.kinematics.trajectory ("constant" is not rest-to-rest)
TIME_LAWS = tuple(law for law in _traj.TIME_LAWS if law != "constant")
CONTROLLERS = ("pd", "preview")
#: Integrators of the nonlinear PD runs: adaptive RK45 (scipy's, control._ode; the default) or fixed-step RK4, many moves in
#: one vectorised loop (:mod:`scaralab.control.batch`: the residual map's and the design studies' integrator).
INTEGRATORS = ("rk45", "rk4")


@dataclass(frozen=True)
@frozen_arrays
class ToolReference:
    """A commanded tool-point move: a :class:`~scaralab.kinematics.trajectory.TipTrajectory` (uniform grid,
    positions [m], velocities [m/s], accelerations [m/s^2]) with the time its motion ends [s]
    and the shaper it was convolved with.

    Attributes
    ----------
    tip : TipTrajectory
        The sampled tool-point path (time [s], position [m], velocity [m/s],
        acceleration [m/s^2]).
    end_time : float
        Time the commanded motion ends [s] (the unshaped end plus the shaper's duration).
    description : str
        Human-readable description of the move.
    shaper : Shaper
        The shaper the path was convolved with (identity: unshaped).
    """

    tip: _traj.TipTrajectory
    end_time: float
    description: str = "move"
    shaper: Shaper = field(default_factory=Shaper.identity)

    t = property(lambda self: self.tip.t, doc="time [s]")
    x = property(lambda self: self.tip.x, doc="x [m]")
    y = property(lambda self: self.tip.y, doc="y [m]")

    @property
    def target(self) -> tuple[float, float]:
        """Final tool point (x, y) [m]."""
        return float(self.tip.x[-1]), float(self.tip.y[-1])

    @classmethod
    def from_tip(cls, tip: _traj.TipTrajectory) -> "ToolReference":
        """An unshaped reference ending with the trajectory's last sample.

        Parameters
        ----------
        tip : TipTrajectory
            A uniform-grid tool-point path (its ``label`` becomes the description).

        Returns
        -------
        ToolReference
        """
        return cls(tip, float(tip.t[-1]), tip.label)


def _law(law: str) -> Any:
    if law not in TIME_LAWS:
        raise ConfigError(f"law: must be one of {', '.join(TIME_LAWS)} (got {law!r})")
    return _traj.time_law(law)


MIN_SAMPLES = 10  # shortest move, in reference samples (a time law needs a few samples to exist)
MAX_DURATION = 60.0  # [s]: longest move or cycle (6e4 reference samples of 1 ms)


def _check_duration(duration: float, dt: float = 1e-3, option: str = "duration") -> float:
    d = float(duration)
    if not (math.isfinite(d) and d > 0.0):
        raise ConfigError(f"{option}: must be a finite duration > 0 s (got {duration!r})")
    if d > MAX_DURATION:
        raise ConfigError(f"{option}: must be <= {MAX_DURATION:g} s, a move and not a soak test (got {duration!r})")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ConfigError(f"dt: must be a finite sample time > 0 s (got {dt!r})")
    if d < MIN_SAMPLES * dt * (1.0 - 1e-9):
        # shorter moves are sampled on a grid of step `duration` (trajectory.time_grid), so the
        # settling window would be simulated on billions of samples
        raise ConfigError(f"{option}: must be >= {MIN_SAMPLES} samples of {dt:g} s, i.e. >= {MIN_SAMPLES * dt:g} s "
                          f"(got {duration!r})")
    return d


def point_to_point_reference(start: tuple[float, float], end: tuple[float, float], duration: float,
                             law: str = "quintic", dt: float = 1e-3) -> ToolReference:
    """A straight rest-to-rest tool move from ``start`` to ``end`` [m] in ``duration`` [s]
    (:func:`scaralab.kinematics.trajectory.point_to_point`); ``duration`` must span at least
    ``MIN_SAMPLES`` samples of ``dt`` [s].

    Parameters
    ----------
    start, end : tuple of float
        Tool points (x, y) [m], finite, within 1e6 m, different.
    duration : float
        Move time [s], >= ``MIN_SAMPLES`` dt.
    law : str
        Time law (one of :data:`TIME_LAWS`).
    dt : float
        Sample step [s], > 0.

    Returns
    -------
    ToolReference

    Raises
    ------
    ConfigError
        Bad ``duration``, ``dt``, ``law`` or end points (named in the message).
    """
    duration = _check_duration(duration, dt)
    for name, p in (("start", start), ("end", end)):
        if len(p) != 2 or not all(math.isfinite(float(v)) and abs(float(v)) < 1e6 for v in p):
            raise ConfigError(f"{name}: must be two finite coordinates X, Y within 1e6 m (got {tuple(p)!r})")
    if math.dist(start, end) <= 0.0:
        raise ConfigError(f"end: must differ from the start point (both {tuple(float(v) for v in end)!r})")
    tip = _traj.point_to_point(start, end, duration, _law(law), dt)
    return ToolReference(tip, float(tip.t[-1]),
                         f"{law} point-to-point ({start[0]:.3f}, {start[1]:.3f}) -> ({end[0]:.3f}, {end[1]:.3f}) m, "
                         f"{duration:g} s")


def standard_cycle_reference(robot: Any, duration: float = DEFAULT_CYCLE_DURATION_S, law: str = "quintic", dt: float = 1e-3,
                             **kwargs: Any) -> ToolReference:
    """The catalogue standard cycle (25 mm up, 300 mm across, 25 mm down and back) of
    :func:`scaralab.kinematics.trajectory.standard_cycle` (centre 0.7 (a + b) on +x, moving across the arm);
    ``duration`` must span at least ``MIN_SAMPLES`` samples of ``dt`` [s].

    Parameters
    ----------
    robot : Scara
        Sets the default centre 0.7 (a + b) [m].
    duration : float
        Cycle time [s], >= ``MIN_SAMPLES`` dt.
    law : str
        Time law (one of :data:`TIME_LAWS`).
    dt : float
        Sample step [s], > 0.
    **kwargs
        ``center``, ``direction``, ``cycles``, ``dwell`` of
        :func:`scaralab.kinematics.trajectory.standard_cycle`.

    Returns
    -------
    ToolReference

    Raises
    ------
    ConfigError
        Bad ``duration``, ``dt`` or ``law`` (named in the message).
    """
    duration = _check_duration(duration, dt)
    tip = _traj.standard_cycle(robot, duration=duration, dt=dt, law=_law(law), **kwargs)
    return ToolReference(tip, float(tip.t[-1]), f"{law} {tip.label}")


#: a move's path may not come within |sin q2| <= this of a singular pose (arm stretched or folded), where the
#: joint rates blow up (:func:`joint_reference`'s default margin; :func:`check_endpoint` refuses an end point there)
SINGULAR_MARGIN = 0.02


def check_endpoint(robot: Any, point: Any, name: str = "end", min_sin_q2: float = SINGULAR_MARGIN) -> tuple[float, float]:
    """Refuse a move end point [m] that is not finite, outside the arm's annulus or at a singular pose, before any work.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths a, b [m]).
    point : sequence of 2 float
        (x, y) [m].
    name : str
        The parameter named in the error ("start", "end").
    min_sin_q2 : float
        Refuse a point where the arm's ``|sin q2|`` is at or below this (the singular-pose margin of
        :func:`joint_reference`): a path from or to it passes a near-singular pose.

    Returns
    -------
    tuple of float
        (x, y) [m] as floats.

    Raises
    ------
    UnreachableError
        Outside |a − b| <= r <= a + b (or not finite).
    SingularPoseError
        Within the singular-pose margin (the arm stretched or folded at the point).
    """
    x, y = (float(v) for v in point)
    r = math.hypot(x, y) if math.isfinite(x) and math.isfinite(y) else math.inf
    lo, hi = abs(robot.link1.length - robot.link2.length), robot.link1.length + robot.link2.length
    if not lo - 1e-12 <= r <= hi + 1e-12:
        raise UnreachableError(f"{name}: ({x:g}, {y:g}) m is unreachable: the radius must satisfy "
                               f"|a-b| = {lo:g} m <= r <= a+b = {hi:g} m")
    a, b = robot.link1.length, robot.link2.length
    cos_q2 = min(1.0, max(-1.0, (r * r - a * a - b * b) / (2.0 * a * b)))
    sin_q2 = math.sqrt(1.0 - cos_q2 * cos_q2)
    if sin_q2 <= min_sin_q2:
        raise SingularPoseError(f"{name}: ({x:g}, {y:g}) m is a near-singular pose (|sin q2| = {sin_q2:.3g} <= "
                                f"{min_sin_q2:g}: the arm stretched or folded, where the joint rates blow up)")
    return x, y


def shape_reference(ref: ToolReference, shaper: Shaper) -> ToolReference:
    """Convolve the tool reference with the shaper (positions, rates and accelerations alike).

    Parameters
    ----------
    ref : ToolReference
        The unshaped reference.
    shaper : Shaper
        Impulse amplitudes and times [s].

    Returns
    -------
    ToolReference
        Longer by the shaper's duration [s]; ``ref`` itself for the identity shaper.
    """
    if shaper.duration == 0.0:
        return ref
    tip = ref.tip
    vals = np.concatenate([tip.position, tip.velocity, tip.acceleration], axis=-1)
    t, out = shape_signal(tip.t, vals, shaper)
    seg = np.full(t.shape, int(tip.segment[-1]), dtype=np.int64)
    seg[: tip.segment.size] = tip.segment
    shaped = _traj.TipTrajectory(t, out[:, 0:3], out[:, 3:6], out[:, 6:9], seg, f"{tip.label}, {shaper.name} shaped")
    return ToolReference(shaped, ref.end_time + shaper.duration, f"{ref.description}, {shaper.name} shaped", shaper)


def joint_reference(robot: Any, ref: ToolReference, branch: str = "elbow-down",
                    min_sin_q2: float = SINGULAR_MARGIN) -> JointReference:
    """Joint reference through inverse kinematics (:func:`scaralab.kinematics.trajectory.to_joint`);
    refuses unreachable or near-singular paths.

    Parameters
    ----------
    robot : Scara
        The robot (link lengths, joint limits).
    ref : ToolReference
        The (shaped) tool reference.
    branch : {"elbow-down", "elbow-up"}
        Inverse-kinematics branch.
    min_sin_q2 : float
        Refuse poses with ``|sin q2|`` at or below this (singular-pose margin).

    Returns
    -------
    JointReference
        q [rad], q' [rad/s], q'' [rad/s^2] on the reference's time grid, shape (n, 2).

    Raises
    ------
    UnreachableError, JointLimitError
        If a point of the path is outside the workspace or the joint limits.
    SingularPoseError
        If the path passes within ``|sin q2| <= min_sin_q2`` of a singular pose
        (arm stretched or folded), where the joint rates blow up.
    """
    jt = _traj.to_joint(robot, ref.tip, branch, singular_tolerance=min_sin_q2)
    if np.any(jt.singular):
        i = int(np.flatnonzero(jt.singular)[0])
        raise SingularPoseError(
            f"path: passes through a near-singular pose at t = {jt.t[i]:.4g} s, ({ref.x[i]:.4g}, {ref.y[i]:.4g}) m "
            f"(|sin q2| = {abs(math.sin(jt.q2[i])):.3g} <= {min_sin_q2:g}: arm stretched or folded)")
    return JointReference(jt.t, np.stack([jt.q1, jt.q2], -1), np.stack([jt.dq1, jt.dq2], -1),
                          np.stack([jt.ddq1, jt.ddq2], -1))


@dataclass(frozen=True)
@frozen_arrays
class MoveResult(Plottable):
    """Measures and histories of one simulated move (see the module docstring for definitions).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s] (the whole record: the settle window, extended when settling had to be proved).
    x, y : ndarray, shape (n,)
        Simulated tool point [m].
    x_cmd, y_cmd : ndarray, shape (n,)
        Commanded (shaped) tool point [m].
    q, q_ref, tau : ndarray, shape (n, 2)
        Link angles [rad], joint reference [rad], joint torques [N m].
    deviation_mm : ndarray, shape (n,)
        |p − p_target| [mm].
    residual_amplitude_mm, max_tracking_error_mm : float
        [mm]; meaningful down to ``resolution_mm`` only.
    settling_time_s : float
        [s] after the reference ends; NaN when not proved settled within ``settling_checked_s``.
    resolution_mm : float
        Numerical resolution of the deviations [mm] (:mod:`scaralab.control.settling`).
    settling_checked_s : float
        Length of the record after the reference ends [s] (the N of "not settled within N s").
    settle_window_s : float
        The window of the residual amplitude [s].
    limits : LimitUsage or None
        Peak and RMS torque, speed and reducer torque as fractions of the drives' limits
        (:mod:`scaralab.control.limits`); None for a run without motor states.
    target : tuple of float
        Target tool point (x, y) [m].
    reference_end_s : float
        Time the (shaped) reference ends [s].
    cycle_time_s : float
        Reference end plus settling time [s]; NaN when not settled.
    peak_torque_nm : tuple of float
        Peak |τ| per joint [N m].
    band_mm : float
        Settling band half-width [mm].
    shaper : Shaper
        The shaper applied.
    label : str
        Name of the run (e.g. the shaper's).
    controller : str
        Description of the controller.
    model : str
        Description of the simulated model.
    motor_speed, deflection : ndarray, shape (n, 2), or None
        Motor speeds (link side) [rad/s] and joint torsion θm − q [rad].
    bending : BendingSplit or None
        A flexible-link plant's dynamic and quasi-static bending vectors
        (:func:`scaralab.control.plant.bending_split`); None for the flexible-joint model.
    stable : bool
        False when the run diverged: its closed loop at the target has a growing mode
        (:func:`scaralab.control.settling.has_growing_mode`) or its tool point left the target by more
        than :data:`~scaralab.control.policy.DIVERGED_MM`.  The record then stops at that sample (the
        histories stay finite), the residual amplitude is inf and nothing is settled.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    x_cmd: np.ndarray
    y_cmd: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    deviation_mm: np.ndarray
    target: tuple[float, float]
    reference_end_s: float
    residual_amplitude_mm: float
    settling_time_s: float
    cycle_time_s: float
    max_tracking_error_mm: float
    peak_torque_nm: tuple[float, float]
    band_mm: float
    shaper: Shaper
    label: str
    controller: str
    model: str
    resolution_mm: float = 0.0
    settling_checked_s: float = math.nan
    settle_window_s: float = math.nan
    limits: LimitUsage | None = None
    motor_speed: np.ndarray | None = None
    deflection: np.ndarray | None = None
    bending: Any = None
    stable: bool = True

    @property
    def settled(self) -> bool:
        """True when the settling time is proved (see the module docstring)."""
        return not math.isnan(self.settling_time_s)

    def settling_text(self) -> str:
        """The settling time for printing: '1.234' [s] or 'not settled within N s'."""
        if self.settled:
            return f"{self.settling_time_s:.3f}"
        if not self.stable:
            return "unstable (diverges)"
        return f"not settled within {self.settling_checked_s:g} s"

    def to_dict(self, histories: bool = True) -> dict:
        """JSON-ready measures with unit-suffixed keys (bounds below the resolution).

        Parameters
        ----------
        histories : bool
            Include the sampled histories (``t_s``, ``x_m``, ..., ``deviation_mm``).

        Returns
        -------
        dict
        """
        res = self.resolution_mm
        out = {
            "label": self.label, "controller": self.controller, "model": self.model, "stable": self.stable,
            **_settle.bounded_entries("residual_amplitude_mm", "residual", self.residual_amplitude_mm, res),
            "resolution_mm": res,
            "settling_time_s": None if math.isnan(self.settling_time_s) else self.settling_time_s,
            "settled": self.settled,
            "settling_checked_s": self.settling_checked_s,
            "settle_window_s": self.settle_window_s,
            "cycle_time_s": None if math.isnan(self.cycle_time_s) else self.cycle_time_s,
            "reference_duration_s": self.reference_end_s,
            "shaper_delay_s": self.shaper.duration,
            **_settle.bounded_entries("max_tracking_error_mm", "tracking_error", self.max_tracking_error_mm, res),
            "peak_torque_nm": list(self.peak_torque_nm),
            "band_mm": self.band_mm,
            "target_m": list(self.target),
            "shaper": self.shaper.to_dict(),
        }
        if self.bending is not None:
            out["bending"] = self.bending.to_dict()
        if self.limits is not None:
            lim = self.limits.to_dict()
            out["limits"] = lim
            out["peak_torque_fraction"] = lim["peak_torque_fraction"]
            out["rms_torque_fraction"] = lim["rms_torque_fraction"]
            out["peak_speed_fraction"] = lim["peak_speed_fraction"]
            out["limits_violated"] = lim["violations"]
        if histories:
            out.update({"t_s": self.t, "x_m": self.x, "y_m": self.y, "x_cmd_m": self.x_cmd, "y_cmd_m": self.y_cmd,
                        "q_rad": self.q, "q_ref_rad": self.q_ref, "tau_nm": self.tau,
                        "deviation_mm": self.deviation_mm})
        return out

    def _repr_html_(self) -> str:
        """Notebook view: the move's measures (residual, settling, cycle time, tracking, torque)."""
        d = self.to_dict(histories=False)
        keys = [k for k in ("residual_amplitude_mm", "settling_time_s", "cycle_time_s", "max_tracking_error_mm")
                if k in d]
        rows = [[k, d[k]] for k in keys] + [["peak_torque_n_m", " / ".join(f"{v:.4g}" for v in d["peak_torque_nm"])]]
        return html_table(["measure", "value"], [[human_header(k), v] for k, v in rows],
                          f"Move: {self.label} ({self.controller}, {self.model})")

    def to_csv(self) -> str:
        """Histories as CSV text (one row per sample)."""
        cols = [self.t, self.x, self.y, self.x_cmd, self.y_cmd, self.q[:, 0], self.q[:, 1], self.q_ref[:, 0],
                self.q_ref[:, 1], self.tau[:, 0], self.tau[:, 1], self.deviation_mm]
        head = "t_s,x_m,y_m,x_cmd_m,y_cmd_m,q1_rad,q2_rad,q1_ref_rad,q2_ref_rad,tau1_nm,tau2_nm,deviation_mm"
        rows = np.column_stack(cols)
        return head + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"


def measure_move(t: np.ndarray, x: np.ndarray, y: np.ndarray, x_cmd: np.ndarray, y_cmd: np.ndarray,
                 tau: np.ndarray, target: tuple[float, float], reference_end: float, band_mm: float = DEFAULT_BAND_MM,
                 window: float | None = None, stays_in_band: bool = True) -> dict:
    """The measures of a move from sampled histories (see the module docstring).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x, y, x_cmd, y_cmd : ndarray, shape (n,)
        Tool point and command [m].
    tau : ndarray, shape (n, 2)
        Joint torques [N m].
    target : (float, float)
        Final tool point [m].
    reference_end : float
        Time the reference ends [s].
    band_mm : float
        Settling band half-width [mm].
    window : float, optional
        Residual window after the reference end [s] (default: the whole record).
    stays_in_band : bool
        Whether the response is known to stay in the band after the record (the
        modal-envelope proof of :func:`run_moves`); False: not settled (NaN).

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 2001)
    >>> x = 1e-4 * np.exp(-t) * (t > 1.0)
    >>> m = measure_move(t, x, 0 * t, 0 * t, 0 * t, np.zeros((t.size, 2)), (0.0, 0.0), 1.0)
    >>> round(m["residual_amplitude_mm"], 4), round(m["settling_time_s"], 2)
    (0.0368, 0.61)
    """
    if not (math.isfinite(band_mm) and band_mm > 0):
        raise ConfigError(f"band_mm: must be > 0 mm (got {band_mm!r})")
    dev = 1e3 * np.hypot(x - target[0], y - target[1])
    after = t >= reference_end - 1e-12
    in_window = after if window is None else after & (t <= reference_end + window + 1e-12)
    residual = float(dev[in_window].max()) if np.any(in_window) else float("nan")
    outside = np.flatnonzero(after & ~(dev <= band_mm))
    if not stays_in_band:
        settling = float("nan")
    elif outside.size == 0:
        settling = 0.0
    elif outside[-1] == t.size - 1:
        settling = float("nan")
    else:
        settling = float(t[outside[-1] + 1] - reference_end)
    during = t <= reference_end + 1e-12
    track = 1e3 * np.hypot(x - x_cmd, y - y_cmd)
    return {
        "deviation_mm": dev,
        "residual_amplitude_mm": residual,
        "settling_time_s": settling,
        "cycle_time_s": reference_end + settling,
        "max_tracking_error_mm": float(track[during].max()),
        "peak_torque_nm": tuple(float(v) for v in np.abs(tau).max(axis=0)),
    }


@dataclass(frozen=True)
class MovePlan:
    """A move ready to simulate: the shaped command, its joint reference and the run options.

    ``t_end`` [s] is the end of the record; ``settle_window`` [s] the residual window after the
    reference; ``settle_limit`` [s] how long after the reference the record may be extended to
    prove settling (= ``settle_window``: never extended).

    Attributes
    ----------
    robot : Scara
        The model the shaper / controller is designed on.
    plant : Scara
        The arm simulated.
    ref : ToolReference
        The unshaped reference.
    cmd : ToolReference
        The shaped command.
    jref : JointReference
        Joint reference of ``cmd`` [rad, rad/s, rad/s^2].
    shaper : Shaper
        The shaper applied.
    t_end : float
        End of the record [s].
    controller : {"pd", "preview"}
        Controller.
    feedforward : {"none", "motor", "rigid"}
        Feedforward of the PD servo.
    linear : bool
        Simulate the linearised model.
    preview_horizon : int
        Preview samples N.
    band_mm : float
        Settling band half-width [mm].
    label : str
        Name of the run.
    observer : bool
        Preview controller with the Kalman predictor.
    settle_window : float
        Residual window after the reference [s].
    settle_limit : float
        Longest record after the reference [s].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model simulated (:data:`scaralab.control.plant.PLANT_MODELS`).
    z : float
        Quill position [m] of the flexible-link model (free length -z), held during the move.
    """

    robot: Any
    plant: Any
    ref: ToolReference
    cmd: ToolReference
    jref: JointReference
    shaper: Shaper
    t_end: float
    controller: str
    feedforward: str
    linear: bool
    preview_horizon: int
    band_mm: float
    label: str
    observer: bool = False
    settle_window: float = DEFAULT_SETTLE_WINDOW_S
    settle_limit: float = SETTLE_LIMIT_S
    model: str = "flexible-joint"
    z: float = 0.0

    @property
    def batchable(self) -> bool:
        """True for the nonlinear PD runs (integrated together by :func:`run_moves`)."""
        return self.controller == "pd" and not self.linear

    @property
    def dt(self) -> float:
        """Reference sample step [s]."""
        return float(self.jref.t[1] - self.jref.t[0])

    def with_record(self, after_reference: float) -> "MovePlan":
        """The same plan with the record ending ``after_reference`` [s] after the reference (on the grid).

        Parameters
        ----------
        after_reference : float
            Record length after the command ends [s] (rounded to the reference grid).

        Returns
        -------
        MovePlan
        """
        cmd, dt = self.cmd, self.dt
        t_end = float(cmd.t[0] + dt * round((cmd.end_time + after_reference - cmd.t[0]) / dt))
        return dataclasses.replace(self, t_end=t_end)


def plan_move(robot: Any, ref: ToolReference, *, shaper: str | Shaper = "none", n_modes: int = 1,
              controller: str = "pd", feedforward: str = "rigid", settle_window: float = DEFAULT_SETTLE_WINDOW_S,
              band_mm: float = DEFAULT_BAND_MM, branch: str = "elbow-down", frequency_scale: float = 1.0,
              preview_horizon: int = DEFAULT_PREVIEW_HORIZON, linear: bool | None = None, plant: Any = None,
              label: str | None = None, observer: bool = False, settle_limit: float | None = None,
              model: str = "flexible-joint", z: float = 0.0, reuse: MovePlan | None = None) -> MovePlan:
    """Design the shaper, shape the reference and solve the inverse kinematics (see :func:`run_move`).

    ``settle_limit`` [s]: how long after the reference the record may be extended to prove
    settling (default ``max(SETTLE_LIMIT_S, settle_window)``; ``settle_window`` never extends).

    Parameters
    ----------
    robot : Scara
        The model the shaper (or preview controller) is designed on, and the
        inverse kinematics solved with.
    ref : ToolReference
        The unshaped tool reference (:func:`point_to_point_reference`,
        :func:`standard_cycle_reference`).
    shaper : str or Shaper
        A name (one of :data:`scaralab.control.shapers.SHAPERS`) designs the shaper from the modes at the end pose
        (:func:`scaralab.control.shapers.design_shaper`, ``n_modes`` modes, design
        frequencies times ``frequency_scale``).
    n_modes : int
        Number of closed-loop modes the shaper cancels (>= 1).
    controller : {"pd", "preview"}
        ``pd``: the joint PD servo (with ``feedforward``); ``preview``: the LQ
        preview controller designed on the model linearised at the end pose
        (:mod:`scaralab.control.preview`).
    feedforward : {"none", "motor", "rigid"}
        Feedforward torque of the PD servo (:func:`scaralab.control.plant.feedforward_torque`).
    settle_window : float
        Window after the reference ends [s] of the residual amplitude (the peak over it);
        the settling time does not depend on it (the record is extended to prove it).
    band_mm : float
        Settling band half-width [mm], > 0.
    branch : {"elbow-down", "elbow-up"}
        Inverse-kinematics branch of the whole path.
    frequency_scale : float
        Factor on the shaper's design frequencies (robustness studies; 1: as computed).
    preview_horizon : int
        Preview samples N of the preview controller.
    linear : bool, optional
        Simulate the linearised model at the end pose instead of the nonlinear
        arm; default: nonlinear for ``pd``, linear for ``preview`` (``False``
        runs the preview controller as a sampled-data loop on the nonlinear arm).
    plant : Scara, optional
        The arm actually simulated when it differs from the model ``robot`` the
        shaper or preview controller is designed on (robustness studies).
    label : str, optional
        Name of the run (default the shaper's name, or "unshaped").
    observer : bool
        Preview controller with the state estimated from the motor encoders.
    settle_limit : float, optional
        Longest record after the reference [s].
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model: rigid links, or the reduced bending links and quill
        (:class:`scaralab.control.plant.ArmPlant`); the shaper is designed on the same model.
    z : float
        Quill position [m] of the flexible-link model (free length -z), held during the move.
    reuse : MovePlan, optional
        A plan of the same ``robot``, ``ref``, branch and shaper design (``shaper``, ``n_modes``,
        ``frequency_scale``, ``model``, ``z``) whose shaper, shaped command and joint reference are taken
        instead of being computed again (the same method on other plants: robustness runs); its
        ``robot`` and ``ref`` must be these objects.

    Returns
    -------
    MovePlan

    Raises
    ------
    ConfigError
        A parameter outside its range, a ``reuse`` plan of another robot or reference, or a stiff arm
        whose simulation would exceed :data:`scaralab.control.plant.MAX_INTEGRATOR_STEPS` (refused before
        any work).
    """
    if controller not in CONTROLLERS:
        raise ConfigError(f"controller: must be one of {', '.join(CONTROLLERS)} (got {controller!r})")
    check_plant_model(model)
    if model != "flexible-joint" and (controller != "pd" or linear):
        raise ConfigError(f"model: {model} is simulated with the nonlinear servo (controller pd, not linear); "
                          "the preview controller and the linear runs use the flexible-joint model")
    if not (math.isfinite(settle_window) and 0 < settle_window <= MAX_SETTLE_WINDOW):
        raise ConfigError(f"settle_window: must be > 0 s and <= {MAX_SETTLE_WINDOW:g} s (got {settle_window!r})")
    if feedforward not in ("none", "motor", "rigid"):
        raise ConfigError(f"feedforward: must be one of none, motor, rigid (got {feedforward!r})")
    if not (math.isfinite(band_mm) and band_mm > 0):
        raise ConfigError(f"band_mm: must be > 0 mm (got {band_mm!r})")
    limit = max(SETTLE_LIMIT_S, settle_window) if settle_limit is None else max(float(settle_limit), settle_window)
    if reuse is not None:
        if reuse.robot is not robot or reuse.ref is not ref:
            raise ConfigError("reuse: must be a plan of the same robot and reference")
        shaper, cmd, jref = reuse.shaper, reuse.cmd, reuse.jref
    else:
        target_pose = inverse(robot, ref.target[0], ref.target[1], branch)
        if isinstance(shaper, str):
            shaper = design_shaper(robot, float(target_pose.q1), float(target_pose.q2), shaper, n_modes,
                                   frequency_scale, model=model, z=z)
        cmd = shape_reference(ref, shaper)
        jref = joint_reference(robot, cmd, branch)
    if linear is None:
        linear = controller == "preview"
    sim_robot = robot if plant is None else plant
    plan = MovePlan(robot, sim_robot, ref, cmd, jref, shaper, 0.0, controller, feedforward,
                    bool(linear), int(preview_horizon), float(band_mm),
                    label or (shaper.name if shaper.duration > 0 else "unshaped"), bool(observer),
                    float(settle_window), float(limit), model, float(z)).with_record(settle_window)
    if plan.batchable:  # bound the work before it starts: the longest record it may need
        check_integration_cost(sim_robot, jref, plan.with_record(limit).t_end, model=model, z=z)
    return plan


def _tail_bound(plan: MovePlan, matrix: np.ndarray, output: np.ndarray, state: np.ndarray, dt: float | None,
                resolution_m: float, after: float) -> tuple[bool, float | None]:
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


def _finish(plan: MovePlan, t: np.ndarray, q: np.ndarray, tau: np.ndarray, model: str, *,
            state: np.ndarray, closed_loop: np.ndarray, output: np.ndarray, dt: float | None,
            angle_resolution: np.ndarray, bend: np.ndarray | None = None,
            drive: tuple[np.ndarray, np.ndarray] | None = None,
            tool: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[MoveResult, float | None]:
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
        m = measure_move(t, x, y, x_cmd, y_cmd, tau, plan.ref.target, cmd.end_time, plan.band_mm,
                         window=plan.settle_window, stays_in_band=proved)
    if not stable:
        m.update(residual_amplitude_mm=math.inf, settling_time_s=math.nan, cycle_time_s=math.nan)
        nxt = None
    result = MoveResult(
        t=t, x=x, y=y, x_cmd=x_cmd, y_cmd=y_cmd, q=q, q_ref=q_ref, tau=tau, deviation_mm=m["deviation_mm"],
        target=plan.ref.target, reference_end_s=cmd.end_time, residual_amplitude_mm=m["residual_amplitude_mm"],
        settling_time_s=m["settling_time_s"], cycle_time_s=m["cycle_time_s"],
        max_tracking_error_mm=m["max_tracking_error_mm"], peak_torque_nm=m["peak_torque_nm"], band_mm=plan.band_mm,
        shaper=plan.shaper, label=plan.label, controller=plan.controller, model=model,
        resolution_mm=1e3 * resolution_m, settling_checked_s=round(after, 9), settle_window_s=plan.settle_window,
        limits=limit_usage(plan.plant, t, tau, speed, torsion),
        motor_speed=speed, deflection=torsion,
        bending=bending_split(plan.plant, plan.z, plan.model) if plan.model in FLEXIBLE_PLANTS else None,
        stable=stable,
    )
    return result, nxt


def _model_name(plan: MovePlan) -> str:
    if plan.controller == "preview":
        meas = "motor encoders + Kalman observer" if plan.observer else "full state"
        where = "linearised flexible-joint at the end pose" if plan.linear else "nonlinear flexible-joint (sampled-data)"
        return f"{where}, LQ preview designed at the end pose (N = {plan.preview_horizon}, {meas})"
    ff = f" + {plan.feedforward} feedforward" if plan.feedforward != "none" else ""
    d = plan.plant.drives
    servo = "PD servo" + (" with PI velocity loop" if d.velocity_integral_time is not None else "") + \
        (" and current loop" if d.current_loop_bandwidth is not None else "")
    if plan.model in FLEXIBLE_PLANTS:
        split = bending_split(plan.plant, plan.z, plan.model)
        return f"nonlinear {plan.model} (reduced bending links and quill: {split.text()}), {servo}" + ff
    return (f"linearised flexible-joint at the end pose, {servo}" if plan.linear
            else f"nonlinear flexible-joint, {servo}") + ff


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
    return np.hstack([sim.q - q_end, sim.theta - q_end, ex[:, :nf], sim.dq, sim.dtheta, ex[:, nf:2 * nf],
                      ex[:, 2 * nf:]])


def _finish_servo(plan: MovePlan, sim: Any, rtol: float, atol: float) -> tuple[MoveResult, float | None]:
    q_end = plan.jref.q[-1]
    state = servo_tail_state(sim, q_end)
    a, c = _pd_tail(plan)
    keep = sim.t <= plan.t_end + 1e-9
    return _finish(plan, sim.t, sim.q, sim.tau, _model_name(plan), state=state, closed_loop=a, output=c, dt=None,
                   angle_resolution=_settle.ode_angle_resolution(sim.q[keep], rtol, atol), bend=sim.tool_deflection,
                   drive=(sim.dtheta, sim.theta - sim.q), tool=(sim.x, sim.y))


def _finish_sampled(plan: MovePlan, sim: Any) -> tuple[MoveResult, float | None]:
    return _finish(plan, sim.t, sim.q, sim.tau, _model_name(plan), state=sim.state, closed_loop=sim.closed_loop,
                   output=sim.closed_loop_output, dt=sim.dt, angle_resolution=sim.angle_resolution)


def _run_pass(plans: list[MovePlan], rtol: float, atol: float, ids: list[int] | None = None,
              previous: dict | None = None) -> list[tuple[MoveResult, float | None]]:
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
            designs[key] = design_preview(p.robot, float(q_end[0]), float(q_end[1]), p.preview_horizon, p.dt,
                                          observer=p.observer)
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
        sims = simulate_preview_nonlinear(p0.robot, p0.jref, max(plans[i].t_end for i in idx), design=design(p0),
                                          plant=[plans[i].plant for i in idx])
        for i, sim in zip(idx, sims):
            results[i] = _finish_sampled(plans[i], sim)
    for (ff, model, z), idx in groups.items():
        t_end = max(plans[i].t_end for i in idx)
        before = None if previous is None else [previous.get(ids[i]) for i in idx]
        # the histories of a run never extended end at its record; the others reach the batch's end, so
        # that an extension can continue them
        batch = simulate_batch([plans[i].plant for i in idx], [plans[i].jref for i in idx], t_end, feedforward=ff,
                               dt_out=plans[idx[0]].dt, rtol=rtol, atol=atol, model=model, z=z,
                               resume=before if before and all(b is not None for b in before) else None,
                               t_ends=[plans[i].t_end if plans[i].settle_limit <= plans[i].settle_window else t_end
                                       for i in idx])
        for i, sim in zip(idx, batch):
            results[i] = _finish_servo(plans[i], sim, rtol, atol)
            if previous is not None:
                previous[ids[i]] = sim
    return results


def run_moves(plans: list[MovePlan], rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
              on_done: Any = None) -> list[MoveResult]:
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
        From :func:`plan_move`.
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
        run = simulate_moves(robots, refs, t_end, feedforward=ff, step=step, dt_out=dt, torques=True, model=model,
                             z=z)
        fine = simulate_moves(robots, refs, t_end, feedforward=ff, step=0.5 * step, dt_out=dt, model=model, z=z)
        nf = run.n_bending
        for b, i in enumerate(idx):
            p = plans[i]
            m = record_length(t0, p.t_end, step, dt)
            mf = min(m, record_length(t0, p.t_end, 0.5 * step, dt))
            st = run.state[:m, b]
            q_end = p.jref.q[-1]
            # the order of the linearised closed loop (servo_tail_state): q, θm, η, their rates, servo states
            state = np.hstack([st[:, 0:2] - q_end, st[:, 2:4] - q_end, st[:, 8:8 + nf], st[:, 4:6], st[:, 6:8],
                               st[:, 8 + nf:8 + 2 * nf], st[:, 8 + 2 * nf:]])
            keep = run.t[:mf] <= p.t_end + 1e-9
            err = 16.0 / 15.0 * np.abs(fine.state[:mf, b, 0:2] - st[:mf, 0:2])[keep].max(axis=0)
            a, c = _pd_tail(p)
            bend = None if run.tool_deflection is None else run.tool_deflection[:m, b]
            results[i] = _finish(p, run.t[:m], st[:, 0:2], run.tau[:m, b],
                                 f"{_model_name(p)}, fixed-step RK4 (h = {1e3 * step:g} ms)", state=state,
                                 closed_loop=a, output=c, dt=None, angle_resolution=err, bend=bend,
                                 drive=(st[:, 6:8], st[:, 2:4] - st[:, 0:2]))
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
        From :func:`plan_move`, every one a nonlinear PD run (``batchable``).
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
            raise ConfigError("integrator: rk4 integrates the nonlinear PD servo only (not the preview controller "
                              "nor the linearised model)")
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


def run_move(robot: Any, ref: ToolReference, *, shaper: str | Shaper = "none", n_modes: int = 1,
             controller: str = "pd", feedforward: str = "rigid", settle_window: float = DEFAULT_SETTLE_WINDOW_S,
             band_mm: float = DEFAULT_BAND_MM, branch: str = "elbow-down", frequency_scale: float = 1.0,
             preview_horizon: int = DEFAULT_PREVIEW_HORIZON, linear: bool | None = None, plant: Any = None,
             rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, label: str | None = None,
             observer: bool = False, settle_limit: float | None = None, integrator: str = "rk45",
             model: str = "flexible-joint", z: float = 0.0) -> MoveResult:
    """Shape, plan and simulate a move; return its measures.

    Parameters
    ----------
    robot : Scara
        The model the shaper (or preview controller) is designed on, and the
        inverse kinematics solved with.
    ref : ToolReference
        The unshaped tool reference (:func:`point_to_point_reference`,
        :func:`standard_cycle_reference`).
    shaper : str or Shaper
        A name (one of :data:`scaralab.control.shapers.SHAPERS`) designs the shaper from the modes at the end pose
        (:func:`scaralab.control.shapers.design_shaper`, ``n_modes`` modes, design
        frequencies times ``frequency_scale``).
    n_modes : int
        Number of closed-loop modes the shaper cancels (>= 1).
    controller : {"pd", "preview"}
        ``pd``: the joint PD servo (with ``feedforward``); ``preview``: the LQ
        preview controller designed on the model linearised at the end pose
        (:mod:`scaralab.control.preview`).
    feedforward : {"none", "motor", "rigid"}
        Feedforward torque of the PD servo (:func:`scaralab.control.plant.feedforward_torque`).
    branch : {"elbow-down", "elbow-up"}
        Inverse-kinematics branch of the whole path.
    frequency_scale : float
        Factor on the shaper's design frequencies (robustness studies; 1: as computed).
    preview_horizon : int
        Preview samples N of the preview controller.
    label : str, optional
        Name of the run (default the shaper's name, or "unshaped").
    plant : Scara, optional
        The arm actually simulated when it differs from the model ``robot`` the
        shaper or preview controller is designed on (robustness studies).
    linear : bool, optional
        Simulate the linearised model at the end pose instead of the nonlinear
        arm; default: nonlinear for ``pd``, linear for ``preview`` (``False``
        runs the preview controller as a sampled-data loop on the nonlinear arm).
    observer : bool
        Preview controller with the state estimated from the motor encoders
        (Kalman predictor) instead of full state feedback.
    rtol, atol : float
        Integration tolerances of the nonlinear model (angles [rad]); 1e-6 / 1e-8
        change the measures of the default move by < 1e-3 relative against
        1e-8 / 1e-10 (tested in tests/control/test_moves.py).
    settle_window : float
        Window after the reference ends [s] of the residual amplitude (the peak over it);
        the settling time does not depend on it (the record is extended to prove it).
    band_mm : float
        Settling band half-width [mm].
    settle_limit : float, optional
        Longest record after the reference [s] (default :data:`SETTLE_LIMIT_S`).
    integrator : {"rk45", "rk4"}
        The nonlinear PD run's integrator: adaptive RK45 at ``rtol``/``atol``, or fixed-step RK4 at 1 ms
        (:func:`run_moves_fixed_step`: what the design studies and the residual map integrate).
    model : {"flexible-joint", "flexible-link", "flexible-link-full"}
        The plant model (:func:`plan_move`).
    z : float
        Quill position [m] of the flexible-link model.

    Returns
    -------
    MoveResult
        Measures and histories of the move.

    Raises
    ------
    ConfigError, UnreachableError, JointLimitError, SingularPoseError
        From :func:`plan_move` (before any simulation).
    """
    if integrator not in INTEGRATORS:
        raise ConfigError(f"integrator: must be one of {', '.join(INTEGRATORS)} (got {integrator!r})")
    plan = plan_move(robot, ref, shaper=shaper, n_modes=n_modes, controller=controller, feedforward=feedforward,
                     settle_window=settle_window, band_mm=band_mm, branch=branch, frequency_scale=frequency_scale,
                     preview_horizon=preview_horizon, linear=linear, plant=plant, label=label, observer=observer,
                     settle_limit=settle_limit, model=model, z=z)
    if integrator == "rk4":
        return run_moves_fixed_step([plan])[0]
    if not plan.batchable:
        return run_moves([plan], rtol, atol)[0]
    sim = None
    for attempt in range(MAX_EXTENSIONS + 1):
        # an extended record continues the integration of the shorter one (simulate's resume)
        sim = simulate(plan.plant, plan.jref, plan.t_end, feedforward=feedforward, dt_out=plan.dt, rtol=rtol,
                       atol=atol, model=plan.model, z=plan.z, resume=sim)
        result, nxt = _finish_servo(plan, sim, rtol, atol)
        if nxt is None or attempt == MAX_EXTENSIONS:
            return result
        plan = plan.with_record(nxt)
    raise AssertionError("unreachable")
