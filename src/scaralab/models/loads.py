"""Generalized forces of a load on any :class:`~scaralab.models.linear_system.LinearSystem`.

A force F [N] at the tool point does virtual work ``δW = Fᵀ δx_tip = Fᵀ T δq``
with the system's ``tip_matrix`` T, so its generalized force is ``Q = Tᵀ F``
[N m for an angle] -- derived, never assumed.  Joint torques add directly.
The paper's printed forcing (eq. (27) of [1]: F0 [N] as the generalized force
of θ2) is available as ``printed=True`` for systems that record it.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (23), (27).
"""

from __future__ import annotations

import numpy as np

from scaralab.errors import ConfigError

__all__ = ["generalized_force"]


def generalized_force(system, tip_force=None, torque=None, printed: bool = False) -> np.ndarray:
    """Generalized force vector Q [N m] of a tip force and/or joint torques.

    Parameters
    ----------
    system : LinearSystem
        The system loaded: its ``n`` coordinates, ``tip_matrix`` T [m per unit
        coordinate] and ``metadata``.
    tip_force : float or array_like, optional
        Tool-point force [N]: a scalar is horizontal (x); a sequence gives
        (Fx, Fy, ...) matching the rows of ``system.tip_matrix``.
    torque : array_like, shape (n,), optional
        Generalized torques added directly [N m].
    printed : bool
        Eq. (27) of [1] as printed: Q = F0 · ``metadata["printed_generalized_force_per_N"]``
        (paper model only; F0 is the x component).

    Returns
    -------
    ndarray, shape (n,)
        Q = Tᵀ F + torque [N m for an angle, N for a length].

    Raises
    ------
    ConfigError
        If a tip force is given for a system without a tip matrix, sizes do not
        match, or the printed forcing is not defined for the system.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> s = LinearSystem([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]], tip_matrix=[[2.0, 1.0], [0.0, 0.0]])
    >>> generalized_force(s, 1.0).tolist()
    [2.0, 1.0]
    """
    q = np.zeros(system.n)
    if tip_force is not None:
        f = np.atleast_1d(np.asarray(tip_force, dtype=float))
        if not np.all(np.isfinite(f)):
            raise ConfigError(f"tip force: must be finite (got {f.tolist()})")
        if printed:
            per_n = system.metadata.get("printed_generalized_force_per_N")
            if per_n is None:
                raise ConfigError(f"printed forcing: only defined for the paper model (system {system.name!r})")
            q = q + f[0] * np.asarray(per_n, dtype=float)
        else:
            if system.tip_matrix is None:
                raise ConfigError(f"tip force: system {system.name!r} has no tip point (tip_matrix)")
            rows = system.tip_matrix.shape[0]
            if f.size > rows:
                raise ConfigError(f"tip force: at most {rows} components for this system (got {f.size})")
            full = np.zeros(rows)
            full[: f.size] = f
            q = q + system.tip_matrix.T @ full
    if torque is not None:
        tau = np.asarray(torque, dtype=float).reshape(-1)
        if tau.size != system.n or not np.all(np.isfinite(tau)):
            raise ConfigError(
                f"torque: need {system.n} finite values, one per coordinate "
                f"{', '.join(system.dof_names)} (got {tau.tolist()})"
            )
        q = q + tau
    return q
