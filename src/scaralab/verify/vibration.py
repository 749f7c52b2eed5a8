"""Vibration comparisons against MuJoCo: linearised and simulated frequencies, forced response.

Part of the verification of :mod:`scaralab.verify.suite` (which explains the
tolerances): our linear models (:mod:`scaralab.models.registry`) against MuJoCo's
continuous-time linearisation of the MJCF of :mod:`scaralab.verify.mjcf`, its free
vibration (FFT peak) and its response to a harmonic tool-point force.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs (13)-(30), Fig 12.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.vibration.frf import frequency_response
from scaralab.models.linear_system import LinearSystem
from scaralab.models.loads import generalized_force
from scaralab.models.eigen import generalized_eigh
from scaralab.verify.mjcf import layout, load_model
from scaralab.models.registry import ModelOptions
from scaralab.robot import Joints
from scaralab.verify.common import (
    Checked,
    JUSTIFY,
    TOLERANCES,
    ErrorMeasure,
    error_measure,
    full_mass_matrix,
    our_system,
)
from scaralab.outputs.serialize import frozen_arrays
from scaralab.outputs.plottable import Plottable

__all__ = [
    "linearise",
    "free_vibration_frequency",
    "FrequencyComparison",
    "compare_frequencies",
    "ForcedResponseComparison",
    "compare_forced_response",
]


# -- 3. natural frequencies ----------------------------------------------------------------

# a mode below this fraction of the pose's highest frequency is a rigid-body mode (K singular,
# e.g. the 4-DOF model with kp = 0): compared in absolute terms, not simulated
RIGID_BODY_FRACTION = 1e-6


def linearise(m: Any, qpos0: Any, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous-time linearisation of a MuJoCo model about (qpos0, qvel = 0).

    Central differences of ``qacc`` (from ``mj_forward``) with respect to qpos and
    qvel give A = dqacc/dq, B = dqacc/dq'; with the mass matrix M from
    ``mj_fullM`` the stiffness and damping matrices are K = -M A, C = -M B.
    (``mjd_transitionFD`` is not used: it linearises the discrete-time map, whose
    frequencies shift with the time step.)

    Parameters
    ----------
    m : mujoco.MjModel
        The compiled model (controls are held at zero).
    qpos0 : array_like, shape (nq,)
        The equilibrium positions [rad for hinges, m for slides].
    h : float
        Central-difference step [rad, rad/s].

    Returns
    -------
    M, K, C : ndarray, shape (nv, nv)
        In MuJoCo's coordinates [kg m^2, N m/rad, N m s/rad].
    """
    import mujoco  # local: heavy (mujoco)

    d = mujoco.MjData(m)
    q0 = np.asarray(qpos0, dtype=float)

    def qacc(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        d.qpos[:], d.qvel[:] = qpos, qvel
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    nv = m.nv
    a = np.empty((nv, nv))
    b = np.empty((nv, nv))
    zero = np.zeros(nv)
    for j in range(nv):
        e = np.zeros(nv)
        e[j] = h
        a[:, j] = (qacc(q0 + e, zero) - qacc(q0 - e, zero)) / (2 * h)
        b[:, j] = (qacc(q0, e) - qacc(q0, -e)) / (2 * h)
    qacc(q0, zero)
    mm = full_mass_matrix(m, d)
    return mm, -mm @ a, -mm @ b


def _spectral_peak(signal: np.ndarray, dt: float, pad: int = 16) -> float:
    """Frequency [Hz] of the largest FFT peak: Hann window, zero-padding, parabolic fit of log |X|."""
    x = (signal - signal.mean()) * np.hanning(signal.size)
    nfft = pad * signal.size
    mag = np.abs(np.fft.rfft(x, nfft))
    k = int(np.argmax(mag[1:-1])) + 1
    la, lb, lc = np.log(mag[k - 1 : k + 2] + 1e-300)
    delta = 0.5 * (la - lc) / (la - 2 * lb + lc)
    return (k + delta) / (nfft * dt)


# RK4 steps per period of the model's highest mode at least: omega_max dt = 2 pi / 20 = 0.31, well
# inside RK4's stability limit (2.83) and accurate; round-off always excites the highest mode a little
MIN_STEPS_HIGHEST_MODE = 20
# Largest MuJoCo run of one comparison [steps]: a robot whose modes (or decay times) are spread so
# widely that one run needs more is refused by name instead of running for minutes or hours
MAX_SIMULATION_STEPS = 2_000_000
# RK4's stability limit on the negative real axis is |lambda| dt = 2.78; keep a margin
RK4_STABLE = 2.5


def free_vibration_frequency(
    m: Any,
    qpos0: np.ndarray,
    shape: np.ndarray,
    freq_hz: float,
    *,
    periods: float = 20.0,
    steps_per_period: int = 200,
    amplitude: float = 1e-4,
    max_freq_hz: float | None = None,
) -> float:
    """FFT-peak frequency [Hz] of MuJoCo's free vibration from qpos0 + amplitude * shape.

    The model is stepped with its own integrator (RK4 from :mod:`scaralab.verify.mjcf`) at
    dt = 1 / (steps_per_period * freq_hz) for ``periods`` periods of ``freq_hz``
    (the expected frequency, used only to size the run; ``m.opt.timestep`` is set
    to dt); the coordinate with the largest |shape| component is analysed.  With
    ``max_freq_hz`` (the model's highest natural frequency [Hz]) dt is also at most
    1 / (MIN_STEPS_HIGHEST_MODE * max_freq_hz): a low mode's step would otherwise make
    RK4 unstable on the stiff modes (widely spread modes, e.g. a heavy payload on
    servo drives).

    Parameters
    ----------
    m : mujoco.MjModel
        The compiled model; its ``opt.timestep`` is overwritten with dt.
    qpos0 : ndarray, shape (nq,)
        Equilibrium positions [rad] in MuJoCo's coordinates.
    shape : ndarray, shape (nq,)
        Initial displacement direction (a mode shape in MuJoCo's coordinates),
        scaled so that its largest component is ``amplitude``.
    freq_hz : float [Hz]
        Expected frequency of the mode, > 0.
    periods : float
        Length of the run in periods of ``freq_hz``.
    steps_per_period : int
        Integrator steps per period of ``freq_hz``.
    amplitude : float [rad]
        Largest initial displacement (small: linear motion).
    max_freq_hz : float [Hz], optional
        Highest natural frequency of the model, bounding dt.

    Returns
    -------
    float [Hz]
        Peak of the Hann-windowed, 16x zero-padded spectrum, refined by a
        parabolic fit of log |X|.
    """
    import mujoco  # local: heavy (mujoco)

    dt = 1.0 / (steps_per_period * freq_hz)
    if max_freq_hz is not None and max_freq_hz > freq_hz:
        dt = min(dt, 1.0 / (MIN_STEPS_HIGHEST_MODE * max_freq_hz))
    n = int(round(periods / (freq_hz * dt)))
    if n > MAX_SIMULATION_STEPS:
        top = max_freq_hz or freq_hz
        raise ConfigError(
            f"joints.stiffness: the modes of this robot span {freq_hz:.4g} to {top:.4g} Hz "
            f"({top / freq_hz:.3g}:1); their MuJoCo simulation needs {n:.3g} steps "
            f"(> {MAX_SIMULATION_STEPS:.0e}): verify cannot check it (stiffness, masses or inertias "
            "too far apart)"
        )
    m.opt.timestep = dt
    d = mujoco.MjData(m)
    shape = np.asarray(shape, dtype=float)
    d.qpos[:] = qpos0 + amplitude * shape / np.max(np.abs(shape))
    d.qvel[:] = 0.0
    j = int(np.argmax(np.abs(shape)))
    trace = np.empty(n)
    for i in range(n):
        trace[i] = d.qpos[j]
        mujoco.mj_step(m, d)
    return _spectral_peak(trace, dt)


@dataclass(frozen=True)
@frozen_arrays
class FrequencyComparison(Checked, Plottable):
    """Natural frequencies of one of our linear models vs MuJoCo.

    Attributes
    ----------
    model : str
        ``flexible-joint``, ``flexible-joint-4dof``, ``paper`` or ``pendulum``.
    poses : ndarray, shape (p, 2)
        Joint angles of the linearisation [rad] (zeros for the hanging pendulums).
    ours_hz, linearised_hz, simulated_hz : ndarray, shape (p, n)
        Undamped natural frequencies [Hz]: ours (:func:`scaralab.models.eigen.generalized_eigh`);
        MuJoCo's linearisation (generalized eigenvalues of its K, M); the FFT peak of
        MuJoCo's free vibration with its dampers removed (NaN when not simulated) -
        the damping itself is checked by the linearised C and the forced response.
    errors : tuple of ErrorMeasure
        One row per compared quantity (max abs and rel error, tolerance).
    """

    model: str
    poses: np.ndarray
    ours_hz: np.ndarray
    linearised_hz: np.ndarray
    simulated_hz: np.ndarray
    errors: tuple[ErrorMeasure, ...]

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {
            "model": self.model,
            "poses_rad": self.poses,
            "natural_frequencies_ours_hz": self.ours_hz,
            "natural_frequencies_linearised_hz": self.linearised_hz,
            "natural_frequencies_simulated_hz": self.simulated_hz,
            **self.verdict(),
        }


def _generalized_hz(k: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Natural frequencies [Hz] of K phi = lambda M phi (symmetric parts), by :func:`scaralab.models.eigen.generalized_eigh`."""
    lam, _ = generalized_eigh(0.5 * (k + k.T), 0.5 * (m + m.T))
    return np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)


def compare_frequencies(
    robot: Any,
    model: str = "flexible-joint",
    poses: Any = None,
    *,
    simulate: bool = True,
    periods: float = 20.0,
    steps_per_period: int = 200,
) -> FrequencyComparison:
    """Our natural frequencies vs MuJoCo's linearisation and free vibration.

    Parameters
    ----------
    robot : Scara
        The robot.
    model : {"flexible-joint", "flexible-joint-4dof", "paper", "pendulum"}
        Our linear model and its MJCF counterpart.
    poses : array_like, shape (p, 2), optional
        Joint angles [rad] of the flexible-joint models (default (q1, q2) = (0, 30),
        (20, 90), (-40, 150) deg); the pendulums are linearised about the hanging
        equilibrium.
    simulate : bool
        Also run the free-vibration simulations: one per mode and pose, started along
        our mode shape, on MuJoCo's model with its joint and tendon dampers set to zero
        (the undamped natural frequency is what an FFT peak measures cleanly; the
        4-DOF servo modes are overdamped with the default gains).
    periods : float
        Length of each simulation in periods of the mode.
    steps_per_period : int
        RK4 steps per period of the mode.

    Returns
    -------
    FrequencyComparison
        Rows for the linearised frequencies, M and K (and C when damped, and the
        rigid-body modes if any), tolerance 1e-5; the simulated frequencies, 1e-2.

    Raises
    ------
    ConfigError
        For an unsupported model, or a pendulum model without gravity.
    """
    horizontal = model in ("flexible-joint", "flexible-joint-4dof")
    if not horizontal and model not in ("paper", "pendulum"):
        raise ConfigError(
            f"model: frequency verification supports flexible-joint, flexible-joint-4dof, paper, "
            f"pendulum (got {model!r})"
        )
    if not horizontal and not robot.gravity > 0:
        raise ConfigError(
            f"gravity: the {model} model vibrates only under gravity, must be > 0 m/s^2 (got {robot.gravity:g})"
        )
    if horizontal:
        poses = np.radians([[0.0, 30.0], [20.0, 90.0], [-40.0, 150.0]]) if poses is None else np.atleast_2d(poses)
    else:
        poses = np.zeros((1, 2))
    lay = layout(model)
    t = lay.to_ours
    tinv = np.linalg.inv(t)
    ours, lin, sim = [], [], []
    m_err, k_err, c_err = [], [], []
    for q1, q2 in poses:
        system = our_system(robot, model, float(q1), float(q2))
        mj = load_model(robot, model, ModelOptions(q1=float(q1), q2=float(q2)))
        qpos0 = np.zeros(mj.nq)
        if horizontal:
            qpos0[:] = np.resize([q1, q2], mj.nq)  # links (and motors) at the pose
        mm, kk, cc = linearise(mj, qpos0)
        # to our coordinates: ours = T mujoco, so M_ours = T^-T M T^-1
        mm, kk, cc = (tinv.T @ x @ tinv for x in (mm, kk, cc))
        m_err.append((system.mass_matrix, mm))
        k_err.append((system.stiffness_matrix, kk))
        c_err.append((system.damping_matrix, cc))
        ours.append(_generalized_hz(system.stiffness_matrix, system.mass_matrix))
        lin.append(_generalized_hz(kk, mm))
        if simulate:
            mj.dof_damping[:] = 0.0
            mj.tendon_damping[:] = 0.0
            _, phi = generalized_eigh(system.stiffness_matrix, system.mass_matrix)
            elastic = ours[-1] > RIGID_BODY_FRACTION * ours[-1].max()
            # a rigid-body mode (e.g. kp = 0: a free motor) has no period to simulate (NaN)
            sim.append(
                [
                    free_vibration_frequency(
                        mj,
                        qpos0,
                        tinv @ phi[:, i],
                        float(ours[-1][i]),
                        periods=periods,
                        steps_per_period=steps_per_period,
                        max_freq_hz=float(ours[-1].max()),
                    )
                    if elastic[i]
                    else np.nan
                    for i in range(system.n)
                ]
            )
    ours, lin = np.array(ours), np.array(lin)
    sim = np.array(sim) if simulate else np.full_like(ours, np.nan)
    rigid = ours <= RIGID_BODY_FRACTION * ours.max(axis=1, keepdims=True)

    def stack(pairs: list) -> tuple[np.ndarray, np.ndarray]:
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    errors = [
        error_measure(
            f"{model}: natural frequencies, linearised", "Hz", ours[~rigid], lin[~rigid], "linearised", elementwise=True
        ),
        error_measure(f"{model}: mass matrix, linearised", "kg m^2", *stack(m_err), "linearised"),
        error_measure(f"{model}: stiffness matrix, linearised", "N m/rad", *stack(k_err), "linearised"),
    ]
    if np.any(rigid):
        # rigid-body modes: no relative error of a zero frequency; their residual frequency
        # relative to the highest one of the pose
        abs_err = float(np.max(np.abs(lin - ours)[rigid]))
        peak = float(np.max(ours[np.any(rigid, axis=1)]))
        errors.append(
            ErrorMeasure(
                f"{model}: rigid-body modes (0 Hz), linearised",
                "Hz",
                abs_err,
                abs_err / peak,
                TOLERANCES["linearised"],
                JUSTIFY["linearised"] + "; relative to the highest mode",
            )
        )
    cs = stack(c_err)
    if np.any(cs[0] != 0):
        errors.append(error_measure(f"{model}: damping matrix, linearised", "N m s/rad", *cs, "linearised"))
    if simulate:
        errors.append(
            error_measure(
                f"{model}: frequencies, free-vibration FFT",
                "Hz",
                ours[~rigid],
                sim[~rigid],
                "simulated",
                elementwise=True,
            )
        )
    return FrequencyComparison(model, poses, ours, lin, sim, tuple(errors))


# -- 4. forced response --------------------------------------------------------------------


@dataclass(frozen=True)
@frozen_arrays
class ForcedResponseComparison(Checked, Plottable):
    """Steady-state tool-point response to F0 sin(w t) at the tool point: our FRF vs MuJoCo.

    Attributes
    ----------
    model : str
        ``flexible-joint``, ``paper`` or ``pendulum``.
    pose : ndarray, shape (2,)
        Joint angles [rad] of the flexible-joint model (zeros for the hanging pendulums).
    force_n : ndarray, shape (2,)
        Force amplitude vector [N] along the system's tip directions (x, y for the
        horizontal arm; horizontal, vertical for the pendulums).
    freq_hz : ndarray, shape (k,)
        Excitation frequencies of the simulations [Hz].
    ours_m, simulated_m : ndarray of complex, shape (k, 2)
        Complex tool-point amplitudes X [m] along the same directions, x(t) = Im(X e^{i w t}).
    curve_hz, curve_m : ndarray, shape (g,)
        Our FRF |X| [m] on a dense grid, for the figure.
    natural_frequencies_hz : ndarray, shape (2,)
        Undamped natural frequencies of the damped system compared.
    damping : ndarray, shape (2,)
        Joint damping used in MuJoCo's joints [N m s/rad].
    errors : tuple of ErrorMeasure
        One row per compared quantity (max abs and rel error, tolerance).
    """

    model: str
    pose: np.ndarray
    force_n: np.ndarray
    freq_hz: np.ndarray
    ours_m: np.ndarray
    simulated_m: np.ndarray
    curve_hz: np.ndarray
    curve_m: np.ndarray
    natural_frequencies_hz: np.ndarray
    damping: np.ndarray
    errors: tuple[ErrorMeasure, ...]

    def to_dict(self) -> dict:
        """JSON-ready data (amplitudes [m], phases [deg])."""
        return {
            "model": self.model,
            "pose_rad": self.pose,
            "force_n": self.force_n,
            "freq_hz": self.freq_hz,
            "amplitude_ours_m": np.abs(self.ours_m),
            "phase_ours_deg": np.degrees(np.angle(self.ours_m)),
            "amplitude_simulated_m": np.abs(self.simulated_m),
            "phase_simulated_deg": np.degrees(np.angle(self.simulated_m)),
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "joint_damping_n_m_s_rad": self.damping,
            **self.verdict(),
        }


def _tip_frf(system: LinearSystem, freq_hz: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Complex tool-point amplitudes [m], shape (F, 2), of a tool-point force ``force`` sin(w t) [N]:
    :func:`scaralab.vibration.frf.frequency_response` with Q = T^T F (:func:`scaralab.models.loads.generalized_force`)."""
    q = generalized_force(system, tip_force=force)
    return frequency_response(system, 2 * np.pi * np.asarray(freq_hz, dtype=float), q).tip


def _simulate_forced(
    m: Any,
    qpos0: np.ndarray,
    force: np.ndarray,
    axes: tuple[int, int],
    freq_hz: float,
    settle_s: float,
    fit_periods: int,
    steps_per_period: int,
) -> np.ndarray:
    """Complex steady-state amplitude [m] of the tool site along world ``axes`` under force sin(w t)."""
    import mujoco  # local: heavy (mujoco)

    w = 2 * np.pi * freq_hz
    dt = 1.0 / (steps_per_period * max(freq_hz, 1e-300))
    m.opt.timestep = dt
    d = mujoco.MjData(m)
    d.qpos[:] = qpos0
    mujoco.mj_kinematics(m, d)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    body = int(m.site_bodyid[site])
    ax = list(axes)
    rest = d.site_xpos[site, ax].copy()
    n_settle = int(np.ceil(settle_s / dt))
    n_fit = fit_periods * steps_per_period
    f3 = np.zeros(3)
    torque = np.zeros(3)
    times = np.empty(n_fit)
    tips = np.empty((n_fit, 2))
    for i in range(n_settle + n_fit):
        if i >= n_settle:
            times[i - n_settle] = d.time
            tips[i - n_settle] = d.site_xpos[site, ax] - rest
        # force held over the step at its mid-step value (centred zero-order hold)
        f3[ax] = force * np.sin(w * (d.time + 0.5 * dt))
        d.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(m, d, f3, torque, d.site_xpos[site].copy(), body, d.qfrc_applied)
        mujoco.mj_step(m, d)
        mujoco.mj_kinematics(m, d)
    basis = np.stack([np.sin(w * times), np.cos(w * times), np.ones_like(times)], -1)
    coef, *_ = np.linalg.lstsq(basis, tips, rcond=None)
    return coef[0] + 1j * coef[1]


def _damped_pair(robot: Any, model: str, q1: float, q2: float, zeta: float) -> tuple[Any, LinearSystem, np.ndarray]:
    """(compiled MuJoCo model, our system, MuJoCo joint damping) with the same damping on both sides.

    flexible-joint: the robot's joint damping, or if it is zero c = beta k with beta = 2 zeta / w1
    (stiffness-proportional: mode 1 gets the ratio zeta). Pendulums (undamped in [1]): hinge damping
    c_i = 2 zeta w1 M_ii in MuJoCo's relative angles, C = T^-T diag(c) T^-1 in ours.
    """
    system = our_system(robot, model, q1, q2)
    w1 = 2 * np.pi * _generalized_hz(system.stiffness_matrix, system.mass_matrix)[0]
    if model == "flexible-joint":
        if not np.any(np.asarray(robot.joints.damping) > 0):
            beta = 2 * zeta / w1
            robot = replace(
                robot, joints=Joints(robot.joints.stiffness, tuple(beta * k for k in robot.joints.stiffness))
            )
            system = our_system(robot, model, q1, q2)
        return load_model(robot, model, ModelOptions(q1=q1, q2=q2)), system, np.asarray(robot.joints.damping)
    t = layout(model).to_ours
    tinv = np.linalg.inv(t)
    c = 2 * zeta * w1 * np.diag(t.T @ system.mass_matrix @ t)
    mj = load_model(robot, model)
    mj.dof_damping[:] = c
    return mj, system.with_damping(tinv.T @ np.diag(c) @ tinv), c


def compare_forced_response(
    robot: Any,
    model: str = "flexible-joint",
    pose: Any = (0.0, np.pi / 2),
    *,
    force_n: Any = None,
    freq_hz: Any = None,
    zeta: float = 0.1,
    quick: bool = False,
) -> ForcedResponseComparison:
    """Steady-state tool-point amplitude: our FRF vs MuJoCo driven by F0 sin(w t) at the tool site.

    The force is applied with ``mj_applyFT`` at the tool site (qfrc = J^T F); ours is
    :func:`scaralab.vibration.frf.frequency_response` with Q = T^T F.  Damping as in
    :func:`_damped_pair` (diagonal in MuJoCo's joints, so MuJoCo represents it exactly).
    Default force: (0.1, 0.1) N in x, y on the horizontal arm at ``pose``; 0.01 N
    horizontal at the free end of link 2 for the hanging pendulums (the load of Fig 12
    of [1]); both small, so that the motion stays linear (tip amplitudes <= 25 mm).
    Default frequencies: 0.5 f1, the resonance f1 and 2 f1.  Each simulation settles
    for 8 decay times of the slowest mode (6 with ``quick``; the transient decays below
    e^-6) and the amplitude is a least-squares sine fit over 4 forcing periods.

    Parameters
    ----------
    robot : Scara
        The robot.
    model : {"flexible-joint", "paper", "pendulum"}
        Our linear model and its MJCF counterpart.
    pose : (float, float) [rad]
        Joint angles (q1, q2) of the flexible-joint model (ignored by the
        pendulums, linearised about the hanging equilibrium).
    force_n : array_like [N], shape (2,), optional
        Force amplitude along the tip directions (x, y; or horizontal, vertical
        for the pendulums); default above.
    freq_hz : float or array_like [Hz], shape (k,), optional
        Excitation frequencies; default 0.5 f1, f1, 2 f1.
    zeta : float [-]
        Damping ratio of mode 1 given to an undamped system on both sides.
    quick : bool
        Settle for 6 instead of 8 decay times.

    Returns
    -------
    ForcedResponseComparison
        One row, the complex amplitude error, tolerance 1e-2 relative.

    Raises
    ------
    ConfigError
        For an unsupported model, or a pendulum model without gravity.
    """
    if model not in ("flexible-joint", "paper", "pendulum"):
        raise ConfigError(
            f"model: forced-response verification supports flexible-joint, paper, pendulum (got {model!r})"
        )
    if model == "flexible-joint":
        q1, q2 = (float(v) for v in pose)
        qpos0, axes, default_force = np.array([q1, q2]), (0, 1), (0.1, 0.1)
    else:
        if not robot.gravity > 0:
            raise ConfigError(f"gravity: the {model} model vibrates only under gravity, must be > 0 m/s^2")
        q1 = q2 = 0.0
        qpos0, axes, default_force = np.zeros(2), (0, 2), (0.01, 0.0)
    mj, system, damping = _damped_pair(robot, model, q1, q2, zeta)
    fn = _generalized_hz(system.stiffness_matrix, system.mass_matrix)
    force = np.asarray(default_force if force_n is None else force_n, dtype=float)
    freq = np.array([0.5, 1.0, 2.0]) * fn[0] if freq_hz is None else np.atleast_1d(np.asarray(freq_hz, dtype=float))
    ours = _tip_frf(system, freq, force)
    a, _ = system.state_space()
    poles = np.linalg.eigvals(a)
    decay = float(np.min(-poles.real))
    settle = (6.0 if quick else 8.0) / decay
    steps = settle * 200 * float(np.max(freq)) + 4 * 200
    fastest = float(np.max(np.abs(poles)))
    if not steps <= MAX_SIMULATION_STEPS or fastest / (200 * float(np.min(freq))) > RK4_STABLE:
        raise ConfigError(
            f"joints.damping: this damping gives decay times from {1 / fastest:.3g} s to {1 / decay:.3g} s; "
            f"their forced-response simulation in MuJoCo would need {max(steps, 1.0):.3g} steps "
            f"(limit {MAX_SIMULATION_STEPS:.0e}) or be unstable (RK4 needs |pole| dt < {RK4_STABLE:g}): "
            "verify cannot check it"
        )
    sim = np.array([_simulate_forced(mj, qpos0, force, axes, f, settle, 4, 200) for f in freq])
    err = np.linalg.norm(sim - ours, axis=-1)
    rel = err / np.linalg.norm(ours, axis=-1)
    measure = ErrorMeasure(
        f"{model}: forced tool-point amplitude (complex)",
        "m",
        float(err.max()),
        float(rel.max()),
        TOLERANCES["simulated"],
        JUSTIFY["simulated"],
    )
    grid = np.linspace(0.0, 1.5 * fn[-1], 400)[1:]
    curve = np.linalg.norm(_tip_frf(system, grid, force), axis=-1)
    return ForcedResponseComparison(
        model, np.array([q1, q2]), force, freq, ours, sim, grid, curve, fn, np.asarray(damping, dtype=float), (measure,)
    )
