"""A move planned before any simulation: the shaper designed, the reference shaped, the inverse kinematics
solved and every option checked (:class:`MovePlan`, :func:`plan_move`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from scaralab.control.moves.reference import ToolReference, joint_reference, shape_reference
from scaralab.control.plant import JointReference, check_integration_cost, check_plant_model
from scaralab.control.policy import (DEFAULT_BAND_MM, DEFAULT_PREVIEW_HORIZON, DEFAULT_SETTLE_WINDOW_S,
                                     MAX_SETTLE_WINDOW, SETTLE_LIMIT_S)
from scaralab.control.shapers import Shaper, design_shaper
from scaralab.errors import ConfigError
from scaralab.kinematics.closed_form import inverse

__all__ = ["CONTROLLERS", "MovePlan", "plan_move"]

CONTROLLERS = ("pd", "preview")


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
