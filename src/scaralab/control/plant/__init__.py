"""Nonlinear time simulation of the servo-driven flexible-joint SCARA.

Two rigid links on compliant joints (the gear as a torsional spring), each
joint driven by a motor whose angle is referred to the link side
(θm = motor angle / N, rotor inertia N² Jm):

* link side   M(q) q'' + C(q, q') q' = K (θm − q) + D (θm' − q')
* motor side  B θm'' = τ − K (θm − q) − D (θm' − q'),   B = diag(N² Jm)
* servo       τ = Kp (q_ref − θm) + Kd (q_ref' − θm') + τ_ff

with M, C from :mod:`scaralab.models.rigid_arm` (quill, tool and payload lumped at the
end of link 2), K, D from ``robot.joints`` and Kp, Kd, N, Jm from
``robot.drives`` (all referred to the link side).  The PD servo acts on the
motor encoder only, as in a catalogue SCARA (the paper's ref. 12 uses PD per
joint).  Feedforward ``τ_ff`` options:

``"none"``    pure PD;
``"motor"``   the motor inertia, B q_ref'';
``"rigid"``   inverse dynamics of the rigid arm plus the motor inertia,
              (M(q_ref) + B) q_ref'' + C(q_ref, q_ref') q_ref';
``"flatness"`` the two-mass drive's flatness-based feedforward: the servo tracks the motor
              reference θm_ref = q_ref + φ (φ the gear wind-up under the joint torque
              f = M(q_ref) q_ref'' + C(q_ref, q_ref') q_ref') and τ_ff = f + B θm_ref''
              (:func:`~scaralab.control.plant.reference.flatness_reference`).

The equations are written once, in :class:`ArmPlant` (vectorised over a
leading batch axis; the link side is
:func:`scaralab.models.rigid_arm.forward_dynamics`), and the reference is
interpolated once, by :class:`ReferenceTable`: :func:`simulate` (one run),
:func:`simulate_batch` (B runs as one ODE) and the sampled-data preview loop
all use them.  The work is bounded before it starts
(:func:`check_integration_cost`, :data:`MAX_INTEGRATOR_STEPS`).
The equations are integrated by RK45 (:class:`scaralab.control._ode.DormandPrince`: scipy's
``solve_ivp`` RK45 re-stated so that a run can be continued; default ``rtol = 1e-8``, ``atol = 1e-10`` on
angles [rad] and rates [rad/s]; the stiff flexible-link runs by solve_ivp's Radau).  Optionally the input work ∫ τᵀ θm' dt and the dissipated
energy ∫ (θm' − q')ᵀ D (θm' − q') dt are integrated with the state, so the
energy balance E(t) − E(0) = W − E_diss can be checked (tests).

:func:`linearised_servo_system` gives the 4-DOF linearisation about a pose at
rest (Coriolis terms vanish to first order), as a
:class:`~scaralab.models.linear_system.LinearSystem`, the model the shapers and the
preview controller are designed on; the linear-limit test checks that small
motions of the nonlinear simulation match it.

The package is split by job: :mod:`~scaralab.control.plant.reference` (the reference and its
interpolation), :mod:`~scaralab.control.plant.bending` (the flexible-link model reduced for the time
domain), :mod:`~scaralab.control.plant.linearised` (the plant models and the linearisation),
:mod:`~scaralab.control.plant.arm` (:class:`ArmPlant`), :mod:`~scaralab.control.plant.integrate` (the
integration budget and the integrator), :mod:`~scaralab.control.plant.simulate` (:func:`simulate`,
:func:`simulate_batch`); the compiled series-spring loop is :mod:`scaralab.kernels.series`.  Every public
name is importable from the package itself.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure" (abstract;
   ref. 12 therein: Das and Dülger, PD control per joint).
.. [2] M. W. Spong, "Modeling and control of elastic joint robots",
   J. Dyn. Sys. Meas. Control 109 (1987) 310-319.
"""

from __future__ import annotations

from scaralab.control.plant.arm import ArmPlant
from scaralab.control.plant.energy import plant_energy, total_energy
from scaralab.control.plant.bending import (
    BENDING_DAMPING_RATIO,
    LIGHT_DAMPING_RATIO,
    QUASI_STATIC_RATIO,
    QUASI_STATIC_TOL,
    TIME_MODEL_TOL,
    BendingSplit,
    condensed_model,
    project_bending,
    quasi_static_deflection_error,
    quasi_static_model,
    series_compliance,
    series_compliance_correction,
    series_spring,
    time_model,
)
from scaralab.control.plant.integrate import (
    MAX_INTEGRATOR_STEPS,
    STIFF_METHOD,
    check_integration_cost,
    fastest_pole,
    integration_method,
)
from scaralab.control.plant.linearised import (
    FLEXIBLE_PLANTS,
    PLANT_MODELS,
    bending_split,
    check_plant_model,
    flexible_plant_model,
    linearised_servo_system,
    reference_input,
    servo_forcing,
    servo_off,
    servo_tail_matrices,
)
from scaralab.control.plant.reference import (
    FEEDFORWARDS,
    JointReference,
    ReferenceTable,
    feedforward_torque,
    flatness_reference,
    motor_reference,
)
from scaralab.control.plant.simulate import ServoSimulation, simulate, simulate_batch

__all__ = [
    "FEEDFORWARDS",
    "JointReference",
    "ServoSimulation",
    "linearised_servo_system",
    "servo_off",
    "reference_input",
    "servo_forcing",
    "feedforward_torque",
    "flatness_reference",
    "motor_reference",
    "simulate",
    "simulate_batch",
    "ArmPlant",
    "ReferenceTable",
    "total_energy",
    "plant_energy",
    "MAX_INTEGRATOR_STEPS",
    "fastest_pole",
    "check_integration_cost",
    "integration_method",
    "STIFF_METHOD",
    "PLANT_MODELS",
    "FLEXIBLE_PLANTS",
    "check_plant_model",
    "flexible_plant_model",
    "bending_split",
    "servo_tail_matrices",
    "TIME_MODEL_TOL",
    "BENDING_DAMPING_RATIO",
    "project_bending",
    "time_model",
    "QUASI_STATIC_RATIO",
    "LIGHT_DAMPING_RATIO",
    "QUASI_STATIC_TOL",
    "quasi_static_deflection_error",
    "series_compliance",
    "series_compliance_correction",
    "series_spring",
    "BendingSplit",
    "quasi_static_model",
    "condensed_model",
]
