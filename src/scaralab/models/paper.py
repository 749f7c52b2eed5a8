"""The paper's vibration model, eq. (27) of [1], and the physically consistent pendulum: numeric.

Coordinates are the absolute link angles θ1, θ2 [rad], measured from the
downward vertical, small angles.  The paper's energies (eqs. (13)-(16))
describe a double pendulum hanging in a *vertical* plane -- a SCARA turned on
its side -- with link i a point mass at L_i/2 carrying a rotary inertia
m_i L_i^2 about that point (see ``docs/models.md``).  The matrices below are
the closed forms derived symbolically in :mod:`scaralab.models.symbolic.paper` (the
tests prove equality); no sympy runs here.

=============  =============================================================
``paper``      eqs. (13)-(16) as written, algebra corrected (M22 = 5/4 m2 L2²);
               ``printed=True``: eq. (27) exactly as printed (M22 = 5/4 m2 L1²,
               generalized force [0, F0])
``pendulum``   the same hanging arm with Table 1's real inertias: centres of
               mass ``link.com``, inertias ``link.inertia_zz``, plus the quill,
               tool and payload carried at the end of link 2
=============  =============================================================

Both systems carry a ``tip_matrix`` [[L1, L2], [0, 0]] m/rad: the horizontal
and vertical deflection of the free end of link 2 per radian; its transpose
maps a tip force [N] to the generalized forces [N m] (virtual work).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (13)-(27), Table 1.
"""

from __future__ import annotations

import numpy as np

from scaralab.errors import InvalidSystemError
from scaralab.models.linear_system import LinearSystem

__all__ = [
    "paper_system",
    "pendulum_system",
    "tip_matrix",
]

#: Eq. (27) of [1] as printed: the force F0 [N] enters as the generalized force of θ2.
_PRINTED_FORCE_PER_NEWTON = (0.0, 1.0)


def _paper_matrices(m1, m2, l1, l2, g, printed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """M and K of eq. (27) in [1] (broadcast over array arguments).

    Parameters
    ----------
    m1, m2 : float or array_like
        Link masses [kg].
    l1, l2 : float or array_like
        Link lengths [m].
    g : float or array_like
        Gravity [m/s^2].
    printed : bool
        Use M22 = 5/4 m2 L1² as printed instead of the derived 5/4 m2 L2².

    Returns
    -------
    M : ndarray, shape (..., 2, 2)
        [kg m^2].
    K : ndarray, shape (..., 2, 2)
        [N m/rad].

    Examples
    --------
    >>> m, k = _paper_matrices(1.0, 1.0, 1.0, 1.0, 9.81)
    >>> m.tolist()
    [[2.25, 0.5], [0.5, 1.25]]
    """
    m1, m2, l1, l2, g = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (m1, m2, l1, l2, g)))
    mass = np.empty(m1.shape + (2, 2))
    mass[..., 0, 0] = (1.25 * m1 + m2) * l1**2
    mass[..., 0, 1] = mass[..., 1, 0] = 0.5 * m2 * l1 * l2
    mass[..., 1, 1] = 1.25 * m2 * (l1 if printed else l2) ** 2
    stiff = np.zeros(m1.shape + (2, 2))
    stiff[..., 0, 0] = (0.5 * m1 + m2) * g * l1
    stiff[..., 1, 1] = 0.5 * m2 * g * l2
    return mass, stiff


def _pendulum_matrices(
    m1, m2, l1, lc1, lc2, i1, i2, g, tip_masses=(), tip_inertia=0.0
) -> tuple[np.ndarray, np.ndarray]:
    """M and K of the hanging double physical pendulum (small angles, absolute angles).

    Parameters
    ----------
    m1, m2 : float
        Link masses [kg].
    l1 : float
        Length of link 1 [m].
    lc1, lc2 : float
        Centre-of-mass distances from each link's joint [m].
    i1, i2 : float
        Link inertias about their centres of mass, about the joint axis [kg m^2].
    g : float
        Gravity [m/s^2].
    tip_masses : sequence of (mass [kg], distance from joint 2 [m])
        Point masses carried by link 2 (quill, tool at L2; payload at L2 + offset).
    tip_inertia : float
        Rotary inertia carried by link 2 besides the link itself [kg m^2].

    Returns
    -------
    M, K : ndarray, shape (2, 2)
        ``M = [[m1 lc1² + I1 + m2' L1², L1 s2], [L1 s2, J2]]``,
        ``K = diag((m1 lc1 + m2' L1) g, s2 g)`` with link 2's total mass m2',
        first moment s2 and inertia about joint 2 J2 (see ``docs/models.md``).
    """
    mass2 = m2 + sum(m for m, _ in tip_masses)
    first2 = m2 * lc2 + sum(m * r for m, r in tip_masses)
    joint2 = i2 + m2 * lc2**2 + sum(m * r * r for m, r in tip_masses) + tip_inertia
    mass = np.array([[m1 * lc1**2 + i1 + mass2 * l1**2, l1 * first2], [l1 * first2, joint2]])
    stiff = np.diag([(m1 * lc1 + mass2 * l1) * g, first2 * g])
    return mass, stiff


def tip_matrix(l1: float, l2: float) -> np.ndarray:
    """d(x_tip, y_tip)/d(θ1, θ2) at the hanging equilibrium: [[L1, L2], [0, 0]].

    x is horizontal, y vertical (up); the vertical deflection is of second order.
    Its transpose maps a tip force [N] to the generalized forces [N m] (virtual
    work), the corrected reading of eq. (27)'s forcing.

    Parameters
    ----------
    l1, l2 : float [m]
        Link lengths L1, L2.

    Returns
    -------
    ndarray [m/rad], shape (2, 2)
        Rows: horizontal and vertical deflection; columns: θ1, θ2.
    """
    return np.array([[l1, l2], [0.0, 0.0]])


def _metadata(robot, model: str, printed: bool) -> dict:
    meta = {
        "model": model,
        "printed": printed,
        "plane": "vertical",  # link angles measured from the downward vertical
        "link_lengths_m": [robot.link1.length, robot.link2.length],
        "link_angle_matrix": [[1.0, 0.0], [0.0, 1.0]],  # absolute link angles = this @ q
        "base_angles_rad": [0.0, 0.0],
        "tip_directions": ["horizontal", "vertical"],
    }
    if model == "paper":  # eq (27)'s printed right-hand side, for comparison (loads.generalized_force(printed=True))
        meta["printed_generalized_force_per_N"] = list(_PRINTED_FORCE_PER_NEWTON)
    return meta


def paper_system(robot, options) -> "LinearSystem":
    """The paper's model, eq. (27) of [1], for ``robot`` (only m1, m2, L1, L2 and g enter).

    Parameters
    ----------
    robot : Scara
        Link masses m1, m2 [kg], lengths L1, L2 [m] and ``gravity`` [m/s^2].
    options : ModelOptions
        ``options.printed``: eq. (27) as printed (M22 = 5/4 m2 L1²), which
        is indefinite -- an :class:`InvalidSystemError` -- when
        (L2/L1)² >= (25 m1 + 20 m2)/(4 m2).  The
        printed forcing [0, F0] is recorded in ``metadata`` either way, for
        :func:`scaralab.models.loads.generalized_force` with ``printed=True``.

    Returns
    -------
    LinearSystem
        Coordinates ``("theta1", "theta2")`` [rad] from the downward vertical;
        M [kg m^2] and K [N m/rad] of eq. (27), shape (2, 2), undamped;
        tip_matrix [[L1, L2], [0, 0]] [m/rad].

    Raises
    ------
    InvalidSystemError
        With ``options.printed``, when the printed mass matrix is not positive definite.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> paper_system(Scara.paper(), ModelOptions()).stiffness_matrix.diagonal().round(4).tolist()
    [14.715, 4.905]
    """
    printed = bool(getattr(options, "printed", False))
    l1, l2 = robot.link1.length, robot.link2.length
    mass, stiff = _paper_matrices(robot.link1.mass, robot.link2.mass, l1, l2, robot.gravity, printed)
    if printed and np.linalg.det(mass) <= 0.0:
        m1, m2 = robot.link1.mass, robot.link2.mass
        raise InvalidSystemError(
            f"--paper-printed: the mass matrix of eq. (27) as printed is not positive definite for "
            f"(L2/L1)^2 = {(l2 / l1) ** 2:.4g} >= (25 m1 + 20 m2)/(4 m2) = {(25 * m1 + 20 * m2) / (4 * m2):.4g} "
            f"(erratum: M22 uses L1); use the corrected model"
        )
    return LinearSystem(
        mass,
        stiff,
        None,
        ("theta1", "theta2"),
        ("rad", "rad"),
        tip_matrix(l1, l2),
        "paper eq (27) as printed" if printed else "paper eqs (13)-(16), corrected",
        _metadata(robot, "paper", printed),
    )


def pendulum_system(robot, options) -> "LinearSystem":
    """The physically consistent version of the paper's system: a hanging double physical pendulum.

    Uses each link's centre of mass ``com`` and inertia ``inertia_zz`` (Table 1:
    L/2 and 0.083 kg m^2), and the quill and tool (at L2) and payload (at
    L2 + offset) carried at the end of link 2 with their own inertias.
    ``options`` is accepted for the common model signature and not used.

    Parameters
    ----------
    robot : Scara
        Links (mass [kg], length, ``com`` [m], ``inertia_zz`` [kg m^2]), quill,
        tool and payload (mass, offset, inertia) and ``gravity`` [m/s^2].
    options : ModelOptions
        Not used.

    Returns
    -------
    LinearSystem
        Coordinates ``("theta1", "theta2")`` [rad] from the downward vertical;
        M [kg m^2] and K [N m/rad] of :func:`_pendulum_matrices`, shape (2, 2),
        undamped; tip_matrix [[L1, L2], [0, 0]] [m/rad].

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> pendulum_system(Scara.paper(), ModelOptions()).mass_matrix.round(3).tolist()
    [[1.333, 0.5], [0.5, 0.333]]
    """
    l1, l2 = robot.link1.length, robot.link2.length
    tips = [(robot.quill.mass + robot.tool.mass, l2), (robot.payload.mass, l2 + robot.payload.offset)]
    inertia = robot.quill.inertia_zz + robot.tool.inertia_zz + robot.payload.inertia_zz
    mass, stiff = _pendulum_matrices(
        robot.link1.mass,
        robot.link2.mass,
        l1,
        robot.link1.com,
        robot.link2.com,
        robot.link1.inertia_zz,
        robot.link2.inertia_zz,
        robot.gravity,
        tips,
        inertia,
    )
    return LinearSystem(
        mass,
        stiff,
        None,
        ("theta1", "theta2"),
        ("rad", "rad"),
        tip_matrix(l1, l2),
        "physical double pendulum (Table 1 inertias)",
        _metadata(robot, "pendulum", False),
    )
