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

The package, by job: :mod:`~scaralab.control.moves.reference` (tool references, shaping, inverse kinematics),
:mod:`~scaralab.control.moves.result` (the measures), :mod:`~scaralab.control.moves.options` (the options of a
move, checked once), :mod:`~scaralab.control.moves.plan` (planning a move) and
:mod:`~scaralab.control.moves.run` (simulating until settling is proved).
"""

from __future__ import annotations

from scaralab.control.moves.options import CONTROLLERS, INTEGRATORS, MoveOptions
from scaralab.control.moves.plan import MovePlan, plan_move
from scaralab.control.moves.reference import (
    MAX_DURATION,  # noqa: F401  (public: re-exported by name)
    MIN_SAMPLES,  # noqa: F401
    SINGULAR_MARGIN,
    TIME_LAWS,  # noqa: F401
    ToolReference,
    check_endpoint,
    joint_reference,
    point_to_point_reference,
    shape_reference,
    standard_cycle_reference,
)
from scaralab.control.moves.result import MoveResult, measure_move
from scaralab.control.moves.run import run_move, run_moves, run_moves_fixed_step, servo_tail_state  # noqa: F401
from scaralab.control.policy import (
    DEFAULT_ATOL,
    DEFAULT_BAND_MM,
    DEFAULT_CYCLE_DURATION_S,
    DEFAULT_POINT_TO_POINT_DURATION_S,
    DEFAULT_PREVIEW_HORIZON,
    DEFAULT_RTOL,
    DEFAULT_SETTLE_WINDOW_S,
    MAX_SETTLE_WINDOW,
    SETTLE_LIMIT_S,
)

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
    "MoveOptions",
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
