"""The nonlinear time simulation of the servo-driven arm (:mod:`scaralab.control.plant.arm`)."""

from __future__ import annotations

from scaralab.control.plant.arm import (FEEDFORWARDS, FLEXIBLE_PLANTS, MAX_INTEGRATOR_STEPS, MAX_STEP_SAMPLES,
                                        PLANT_MODELS, STIFF_METHOD, ArmPlant, JointReference, ReferenceTable,
                                        ServoSimulation, _reference_rows, bending_split, check_integration_cost,
                                        check_plant_model, fastest_pole, feedforward_torque, flexible_plant_model,
                                        integration_method, linearised_servo_system, reference_input, servo_forcing,
                                        servo_off, servo_tail_matrices, simulate, simulate_batch, total_energy)
from scaralab.control.plant.arm import __all__  # noqa: F401
