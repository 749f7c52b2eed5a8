"""Pick-and-place moves of the servo-driven flexible SCARA and their vibration measures.

A move is a tool-point reference (a straight point-to-point move, or the
catalogue "standard cycle": 25 mm up, 300 mm across, 25 mm down and back),
optionally convolved with an input shaper (:mod:`scaralab.shaping`) *in tool
space* (so straight lines stay straight), turned into joint references by
inverse kinematics, and followed either by the PD servo on the nonlinear
flexible-joint model (:mod:`scaralab.servo_sim`) or by the LQ preview
controller on the linearised model at the end pose (:mod:`scaralab.preview`).

Measures (:class:`MoveResult`), all from the tool point computed by forward
kinematics of the simulated *link* angles:

* ``max_tracking_error_mm``: peak |p(t) − p_cmd(t)| during the commanded
  (shaped) reference;
* ``residual_amplitude_mm``: peak |p(t) − p_target| over the window after the
  reference ends (default 1 s);
* ``settling_time_s``: time after the reference ends until |p − p_target|
  stays inside the band (default ±0.02 mm, about a SCARA's repeatability);
  NaN (JSON null) if it does not settle within the simulated window;
* ``cycle_time_s``: reference duration (shaper delay included) plus the settling time;
* ``peak_torque_nm``: peak |τ| per joint (motor torque referred to the link side).

The Z quill moves (25 mm up/down) do not load the planar arm model (quill,
tool and payload are lumped at the end of link 2); they are dwell phases for
the horizontal dynamics and are kept in the tool reference (``z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ConfigError, SingularPoseError
from .kinematics import forward, inverse, joint_accelerations, joint_velocities
from .servo_sim import JointReference, simulate
from .shaping import Shaper, design_shaper, shape_signal

__all__ = [
    "TIME_LAWS",
    "CONTROLLERS",
    "STANDARD_CYCLE_START",
    "ToolReference",
    "MoveResult",
    "time_law",
    "point_to_point_reference",
    "standard_cycle_reference",
    "shape_reference",
    "joint_reference",
    "measure_move",
    "run_move",
]

TIME_LAWS = ("trapezoid", "cubic", "quintic", "s-curve")
CONTROLLERS = ("pd", "preview")
# Standard cycle of the default (Table 1, 1 m + 1 m) arm: starts at (0.85, 1.0) m, moves +x.
STANDARD_CYCLE_START = (0.85, 1.0)


def time_law(law: str, tau: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Normalised rest-to-rest time law s(τ), s'(τ), s''(τ) for τ in [0, 1] (clipped outside).

    ``trapezoid``: velocity trapezoid, acceleration phases 1/3 each;
    ``cubic``: 3τ² − 2τ³; ``quintic``: 10τ³ − 15τ⁴ + 6τ⁵;
    ``s-curve``: the jerk-limited (7-segment) law, a trapezoid of duration 0.8
    averaged over a 0.2 window (each acceleration ramp lasts 0.2).

    Examples
    --------
    >>> [round(float(v), 12) for v in time_law("quintic", 0.5)]
    [0.5, 1.875, 0.0]
    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    if law == "cubic":
        return 3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2, 6 - 12 * tau
    if law == "quintic":
        return (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                60 * tau - 180 * tau**2 + 120 * tau**3)
    if law == "trapezoid":
        s, v, a, _ = _trapezoid(tau, 1.0, 1.0 / 3.0)
        return s, v, a
    if law == "s-curve":
        w, big_t = 0.2, 0.8
        s1, v1, a1, i1 = _trapezoid(tau, big_t, big_t / 3.0)
        s0, v0, a0, i0 = _trapezoid(tau - w, big_t, big_t / 3.0)
        return (i1 - i0) / w, (s1 - s0) / w, (v1 - v0) / w
    raise ConfigError(f"--law: must be one of {', '.join(TIME_LAWS)} (got {law!r})")


def _trapezoid(t: np.ndarray, big_t: float, ta: float) -> tuple[np.ndarray, ...]:
    """Trapezoidal law of duration big_t, accel time ta: s, s', s'' and ∫s (zero before 0, s = 1 after)."""
    v = 1.0 / (big_t - ta)
    acc = v / ta
    tc = np.clip(t, 0.0, big_t)
    t1, t2 = ta, big_t - ta
    s_a = 0.5 * acc * ta**2
    i_a = acc * ta**3 / 6.0
    i_b = i_a + s_a * (t2 - t1) + 0.5 * v * (t2 - t1) ** 2
    s = np.where(tc < t1, 0.5 * acc * tc**2,
                 np.where(tc < t2, s_a + v * (tc - t1), 1.0 - 0.5 * acc * (big_t - tc) ** 2))
    sd = np.where(tc < t1, acc * tc, np.where(tc < t2, v, acc * (big_t - tc)))
    sdd = np.where(tc < t1, acc, np.where(tc < t2, 0.0, -acc))
    sdd = np.where((t < 0) | (t > big_t), 0.0, sdd)
    sd = np.where((t < 0) | (t > big_t), 0.0, sd)
    integ = np.where(tc < t1, acc * tc**3 / 6.0,
                     np.where(tc < t2, i_a + s_a * (tc - t1) + 0.5 * v * (tc - t1) ** 2,
                              i_b + (tc - t2) - acc * (ta**3 - (big_t - tc) ** 3) / 6.0))
    integ = np.where(t < 0, 0.0, integ + np.clip(t - big_t, 0.0, None))
    return s, sd, sdd, integ


@dataclass(frozen=True)
class ToolReference:
    """A tool-point reference on a uniform grid: positions [m], velocities [m/s], accelerations [m/s^2].

    ``end_time`` is when the commanded motion ends [s]; ``target`` the final tool point [m].
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    end_time: float
    description: str = "move"
    shaper: Shaper = field(default_factory=Shaper.identity)

    @property
    def target(self) -> tuple[float, float]:
        return float(self.x[-1]), float(self.y[-1])


def _check_duration(duration: float, option: str = "--duration") -> float:
    d = float(duration)
    if not (math.isfinite(d) and d > 0.0):
        raise ConfigError(f"{option}: must be a finite duration > 0 s (got {duration!r})")
    return d


def _legs(points: list[tuple[float, float, float]], durations: list[float], law: str, dt: float,
          description: str) -> ToolReference:
    p = np.asarray(points, dtype=float)
    edges = np.concatenate([[0.0], np.cumsum(durations)])
    total = float(edges[-1])
    n = int(math.ceil(total / dt - 1e-9)) + 1
    t = dt * np.arange(n)
    pos = np.repeat(p[:1], n, axis=0)
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    for i, d in enumerate(durations):
        s, sd, sdd = time_law(law, (t - edges[i]) / d)
        delta = p[i + 1] - p[i]
        pos += s[:, None] * delta
        vel += (sd / d)[:, None] * delta
        acc += (sdd / d**2)[:, None] * delta
    return ToolReference(t, pos[:, 0], pos[:, 1], pos[:, 2], vel[:, 0], vel[:, 1], acc[:, 0], acc[:, 1],
                         total, description)


def point_to_point_reference(start: tuple[float, float], end: tuple[float, float], duration: float,
                             law: str = "quintic", dt: float = 1e-3) -> ToolReference:
    """A straight rest-to-rest tool move from ``start`` to ``end`` [m] in ``duration`` [s]."""
    duration = _check_duration(duration)
    if math.dist(start, end) <= 0.0:
        raise ConfigError("--from/--to: the start and end points must differ")
    time_law(law, 0.0)
    return _legs([(*start, 0.0), (*end, 0.0)], [duration], law, dt,
                 f"{law} point-to-point ({start[0]:.3f}, {start[1]:.3f}) -> ({end[0]:.3f}, {end[1]:.3f}) m")


def standard_cycle_reference(duration: float = 1.2, law: str = "quintic",
                             start: tuple[float, float] = STANDARD_CYCLE_START,
                             across: tuple[float, float] = (0.3, 0.0), lift: float = 0.025,
                             dt: float = 1e-3) -> ToolReference:
    """The catalogue standard cycle: up ``lift``, across, down, then back (six legs).

    The total ``duration`` [s] is split over the legs in proportion to the
    square root of their lengths (equal peak acceleration for one time law).
    ``z`` is 0 at the work height and positive up here (a reference only).
    """
    duration = _check_duration(duration)
    time_law(law, 0.0)
    x0, y0 = start
    x1, y1 = x0 + across[0], y0 + across[1]
    pts = [(x0, y0, 0.0), (x0, y0, lift), (x1, y1, lift), (x1, y1, 0.0), (x1, y1, lift), (x0, y0, lift),
           (x0, y0, 0.0)]
    lengths = [math.dist(pts[i], pts[i + 1]) for i in range(6)]
    w = np.sqrt(lengths)
    durations = list(duration * w / w.sum())
    return _legs(pts, durations, law, dt, f"{law} standard cycle {1e3 * lift:.0f} mm up / "
                 f"{1e3 * math.hypot(*across):.0f} mm across / down and back")


def shape_reference(ref: ToolReference, shaper: Shaper) -> ToolReference:
    """Convolve the tool reference with the shaper (positions, rates and accelerations alike)."""
    if shaper.duration == 0.0:
        return ref
    vals = np.stack([ref.x, ref.y, ref.z, ref.vx, ref.vy, ref.ax, ref.ay], axis=-1)
    t, out = shape_signal(ref.t, vals, shaper)
    return ToolReference(t, *out.T, end_time=ref.end_time + shaper.duration,
                         description=f"{ref.description}, {shaper.name} shaped", shaper=shaper)


def joint_reference(robot: Any, ref: ToolReference, branch: str = "elbow-down",
                    min_sin_q2: float = 0.02) -> JointReference:
    """Joint reference through inverse kinematics; refuses unreachable or near-singular paths.

    Raises
    ------
    UnreachableError, JointLimitError
        If a point of the path is outside the workspace or the joint limits.
    SingularPoseError
        If the path passes within ``|sin q2| < min_sin_q2`` of a singular pose
        (arm stretched or folded), where the joint rates blow up.
    """
    sol = inverse(robot, ref.x, ref.y, branch, raise_on_invalid=False)
    if not np.all(sol.valid):
        i = int(np.flatnonzero(~sol.valid)[0])
        inverse(robot, float(ref.x[i]), float(ref.y[i]), branch)  # raises the typed, one-line error
    s2 = np.abs(np.sin(sol.q2))
    if np.any(s2 < min_sin_q2):
        i = int(np.argmin(s2))
        raise SingularPoseError(
            f"path: passes through a near-singular pose at ({ref.x[i]:.4g}, {ref.y[i]:.4g}) m "
            f"(|sin q2| = {s2[i]:.3g} < {min_sin_q2:g}: arm stretched or folded)")
    q1 = np.unwrap(sol.q1)
    dq1, dq2 = joint_velocities(robot, q1, sol.q2, ref.vx, ref.vy)
    ddq1, ddq2 = joint_accelerations(robot, q1, sol.q2, dq1, dq2, ref.ax, ref.ay)
    return JointReference(ref.t, np.stack([q1, sol.q2], -1), np.stack([dq1, dq2], -1), np.stack([ddq1, ddq2], -1))


@dataclass(frozen=True)
class MoveResult:
    """Measures and histories of one simulated move (see the module docstring for definitions).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time [s].
    x, y : ndarray, shape (n,)
        Simulated tool point [m].
    x_cmd, y_cmd : ndarray, shape (n,)
        Commanded (shaped) tool point [m].
    q, q_ref, tau : ndarray, shape (n, 2)
        Link angles [rad], joint reference [rad], joint torques [N m].
    deviation_mm : ndarray, shape (n,)
        |p − p_target| [mm].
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

    def to_dict(self, histories: bool = True) -> dict:
        out = {
            "label": self.label, "controller": self.controller, "model": self.model,
            "residual_amplitude_mm": self.residual_amplitude_mm,
            "settling_time_s": None if math.isnan(self.settling_time_s) else self.settling_time_s,
            "settled": not math.isnan(self.settling_time_s),
            "cycle_time_s": None if math.isnan(self.cycle_time_s) else self.cycle_time_s,
            "reference_duration_s": self.reference_end_s,
            "shaper_delay_s": self.shaper.duration,
            "max_tracking_error_mm": self.max_tracking_error_mm,
            "peak_torque_nm": list(self.peak_torque_nm),
            "band_mm": self.band_mm,
            "target_m": list(self.target),
            "shaper": self.shaper.to_dict(),
        }
        if histories:
            out.update({"t_s": self.t, "x_m": self.x, "y_m": self.y, "x_cmd_m": self.x_cmd, "y_cmd_m": self.y_cmd,
                        "q_rad": self.q, "q_ref_rad": self.q_ref, "tau_nm": self.tau,
                        "deviation_mm": self.deviation_mm})
        return out

    def to_csv(self) -> str:
        """Histories as CSV text (one row per sample)."""
        cols = [self.t, self.x, self.y, self.x_cmd, self.y_cmd, self.q[:, 0], self.q[:, 1], self.q_ref[:, 0],
                self.q_ref[:, 1], self.tau[:, 0], self.tau[:, 1], self.deviation_mm]
        head = "t_s,x_m,y_m,x_cmd_m,y_cmd_m,q1_rad,q2_rad,q1_ref_rad,q2_ref_rad,tau1_nm,tau2_nm,deviation_mm"
        rows = np.column_stack(cols)
        return head + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"

    def plot(self, ax: Any = None) -> Any:
        from .plotting.control import plot_move

        return plot_move(self, ax)


def measure_move(t: np.ndarray, x: np.ndarray, y: np.ndarray, x_cmd: np.ndarray, y_cmd: np.ndarray,
                 tau: np.ndarray, target: tuple[float, float], reference_end: float, band_mm: float = 0.02,
                 window: float | None = None) -> dict:
    """The measures of a move from sampled histories (see the module docstring).

    Examples
    --------
    >>> t = np.linspace(0.0, 2.0, 2001)
    >>> x = 1e-4 * np.exp(-t) * (t > 1.0)
    >>> m = measure_move(t, x, 0 * t, 0 * t, 0 * t, np.zeros((t.size, 2)), (0.0, 0.0), 1.0)
    >>> round(m["residual_amplitude_mm"], 4), round(m["settling_time_s"], 2)
    (0.0368, 0.61)
    """
    if not (math.isfinite(band_mm) and band_mm > 0):
        raise ConfigError(f"--band-mm: must be > 0 mm (got {band_mm!r})")
    dev = 1e3 * np.hypot(x - target[0], y - target[1])
    after = t >= reference_end - 1e-12
    if window is not None:
        after &= t <= reference_end + window + 1e-12
    residual = float(dev[after].max()) if np.any(after) else float("nan")
    outside = np.flatnonzero(after & (dev > band_mm))
    if outside.size == 0:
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


def run_move(robot: Any, ref: ToolReference, *, shaper: str | Shaper = "none", n_modes: int = 1,
             controller: str = "pd", feedforward: str = "rigid", settle_window: float = 1.0,
             band_mm: float = 0.02, branch: str = "elbow-down", frequency_scale: float = 1.0,
             preview_horizon: int = 150, linear: bool = False, plant: Any = None, rtol: float = 1e-6, atol: float = 1e-8, label: str | None = None) -> MoveResult:
    """Shape, plan and simulate a move; return its measures.

    Parameters
    ----------
    ref : ToolReference
        The unshaped tool reference (:func:`point_to_point_reference`,
        :func:`standard_cycle_reference`).
    shaper : {"none", "zv", "zvd", "ei"} or Shaper
        A name designs the shaper from the modes at the end pose
        (:func:`scaralab.shaping.design_shaper`, ``n_modes`` modes, design
        frequencies times ``frequency_scale``).
    controller : {"pd", "preview"}
        ``pd``: the joint PD servo (with ``feedforward``) on the nonlinear
        flexible-joint model; ``preview``: the LQ preview controller on the
        linearised model at the end pose (:mod:`scaralab.preview`).
    plant : Scara, optional
        The arm actually simulated when it differs from the model ``robot`` the
        shaper or preview controller is designed on (robustness studies).
    linear : bool
        Run the PD servo on the linearised model at the end pose (as the
        preview controller always is) instead of the nonlinear arm.
    rtol, atol : float
        Integration tolerances of the nonlinear model (angles [rad]); 1e-6 / 1e-8
        change the measures of the default move by < 1e-3 relative against
        1e-8 / 1e-10 (tolerance study in tests/test_moves.py).
    settle_window : float
        Time simulated after the reference ends [s]; the residual amplitude is the
        peak over this window.
    """
    if controller not in CONTROLLERS:
        raise ConfigError(f"--controller: must be one of {', '.join(CONTROLLERS)} (got {controller!r})")
    if not (math.isfinite(settle_window) and settle_window > 0):
        raise ConfigError(f"--settle-window: must be > 0 s (got {settle_window!r})")
    target_pose = inverse(robot, ref.target[0], ref.target[1], branch)
    if isinstance(shaper, str):
        shaper = design_shaper(robot, float(target_pose.q1), float(target_pose.q2), shaper, n_modes, frequency_scale)
    plant = robot if plant is None else plant
    cmd = shape_reference(ref, shaper)
    jref = joint_reference(robot, cmd, branch)
    t_end = cmd.end_time + settle_window
    dt = float(cmd.t[1] - cmd.t[0])
    t_out = cmd.t[0] + dt * np.arange(int(round((t_end - cmd.t[0]) / dt)) + 1)
    t_end = float(t_out[-1])
    if controller == "pd" and linear:
        from .preview import simulate_linear_pd

        lin = simulate_linear_pd(plant, jref, t_end, dt=dt, feedforward=feedforward)
        t, q, tau = lin.t, lin.q, lin.tau
        x, y = forward(robot, q[:, 0], q[:, 1])
        model = f"linearised flexible-joint at the end pose, PD servo + {feedforward} feedforward"
    elif controller == "pd":
        sim = simulate(plant, jref, t_end, feedforward=feedforward, t_eval=t_out, rtol=rtol, atol=atol)
        t, q, tau, x, y = sim.t, sim.q, sim.tau, sim.x, sim.y
        model = "nonlinear flexible-joint, PD servo" + (f" + {feedforward} feedforward" if feedforward != "none" else "")
    else:
        from .preview import simulate_preview

        lin = simulate_preview(robot, jref, t_end, horizon=preview_horizon, dt=dt, plant=plant)
        t, q, tau = lin.t, lin.q, lin.tau
        x, y = forward(robot, q[:, 0], q[:, 1])
        model = f"linearised flexible-joint at the end pose, LQ preview (N = {preview_horizon})"
    x_cmd = np.interp(t, cmd.t, cmd.x)
    y_cmd = np.interp(t, cmd.t, cmd.y)
    q_ref = np.stack([np.interp(t, jref.t, jref.q[:, j]) for j in range(2)], -1)
    m = measure_move(t, x, y, x_cmd, y_cmd, tau, ref.target, cmd.end_time, band_mm)
    return MoveResult(
        t=t, x=x, y=y, x_cmd=x_cmd, y_cmd=y_cmd, q=q, q_ref=q_ref, tau=tau, deviation_mm=m["deviation_mm"],
        target=ref.target, reference_end_s=cmd.end_time, residual_amplitude_mm=m["residual_amplitude_mm"],
        settling_time_s=m["settling_time_s"], cycle_time_s=m["cycle_time_s"],
        max_tracking_error_mm=m["max_tracking_error_mm"], peak_torque_nm=m["peak_torque_nm"], band_mm=band_mm,
        shaper=shaper, label=label or (shaper.name if shaper.duration > 0 else "unshaped"), controller=controller,
        model=model,
    )
