"""The servo-driven arm's mechanical energy: :func:`total_energy` of a robot's coordinates, :func:`plant_energy` of
a plant's states (the energy checks' references)."""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.models.rigid_arm import mass_matrix

__all__ = ["total_energy", "plant_energy"]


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


def plant_energy(plant: Any, st: np.ndarray) -> np.ndarray:
    """Kinetic energy of links (and bending) and rotors plus the joint-spring and bending energy [J] of plant states.

    Parameters
    ----------
    plant : ArmPlant
        The plant (rigid links, or dynamic bending vectors).
    st : ndarray, shape (..., B, n_state)
        States.

    Returns
    -------
    ndarray [J], shape (..., B)
        (Linear joint springs: the stiffness K; a catalogue curve is not integrated here.)
    """
    e = st[..., 2:4] - st[..., 0:2]
    rot = 0.5 * np.sum(plant.b * st[..., 6:8] ** 2 + plant.k * e * e, axis=-1)
    if not plant.nf:
        m = mass_matrix(plant.arm, st[..., 1])
        return 0.5 * np.einsum("...i,...ij,...j->...", st[..., 4:6], m, st[..., 4:6]) + rot
    nf = plant.nf
    x = np.concatenate([st[..., 0:2], st[..., 8 : 8 + nf]], axis=-1)
    v = np.concatenate([st[..., 4:6], st[..., 8 + nf : 8 + 2 * nf]], axis=-1)
    m = np.einsum("...k,...kij->...ij", plant.mass_weights(st[..., 1])[0], plant.m_parts)
    return (
        0.5 * np.einsum("...i,...ij,...j->...", v, m, v)
        + 0.5 * np.einsum("...i,...ij,...j->...", x, plant.k_bend, x)
        + rot
    )
