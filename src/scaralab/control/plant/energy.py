"""The servo-driven arm's mechanical energy from its coordinates: :func:`total_energy` (the energy checks' reference)."""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.models.rigid_arm import mass_matrix

__all__ = ["total_energy"]


def total_energy(robot: Any, q: Any, dq: Any, theta: Any, dtheta: Any) -> np.ndarray:
    """Kinetic energy of links and rotors plus the spring energy [J], shape (...).

    E = ½ q'ᵀ M(q) q' + ½ θm'ᵀ B θm' + ½ (θm − q)ᵀ K (θm − q).

    Parameters
    ----------
    robot : Scara
        The robot (mass matrix, rotor inertias, joint stiffness).
    q : array_like [rad], shape (..., 2)
        Link angles.
    dq : array_like [rad/s], shape (..., 2)
        Link rates.
    theta : array_like [rad], shape (..., 2)
        Motor angles referred to the link side.
    dtheta : array_like [rad/s], shape (..., 2)
        Motor rates referred to the link side.

    Returns
    -------
    ndarray [J], shape (...)
        Total mechanical energy.
    """
    q, dq, theta, dtheta = (np.asarray(v, dtype=float) for v in (q, dq, theta, dtheta))
    m = mass_matrix(robot, q[..., 1])
    e = theta - q
    return (
        0.5 * np.einsum("...i,...ij,...j->...", dq, m, dq)
        + 0.5 * np.sum(np.asarray(robot.drives.reflected_inertia) * dtheta**2, axis=-1)
        + 0.5 * np.sum(np.asarray(robot.joints.stiffness) * e**2, axis=-1)
    )
