"""The meeting point of every vibration model and every analysis.

A :class:`LinearSystem` is ``M q'' + C q' + K q = B u`` with named degrees of
freedom.  The paper's model, the physical pendulum and the flexible-joint arm
all produce one; modal analysis, time and frequency response, sweeps,
resonance and random vibration all consume one, unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from scaralab.errors import InvalidSystemError
from scaralab.models.eigen import generalized_eigh

__all__ = ["LinearSystem", "ServoStates", "rayleigh_damping", "modal_damping"]


def _matrix(name: str, value: object, n: int | None = None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidSystemError(f"{name}: must be a square matrix of numbers") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise InvalidSystemError(f"{name}: must be a square matrix (got shape {arr.shape})")
    if n is not None and arr.shape[0] != n:
        raise InvalidSystemError(f"{name}: must be {n}x{n} like the mass matrix (got {arr.shape})")
    if not np.all(np.isfinite(arr)):
        raise InvalidSystemError(f"{name}: must be finite (contains NaN or inf)")
    scale = max(np.abs(arr).max(), 1e-300)
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-10 * scale):
        raise InvalidSystemError(f"{name}: must be symmetric (max |A - A^T| = {np.abs(arr - arr.T).max():.3g})")
    arr = 0.5 * (arr + arr.T)
    arr.setflags(write=False)
    return arr


def _rect(name: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise InvalidSystemError(f"{name}: must be a finite {shape[0]}x{shape[1]} matrix (got shape {arr.shape})")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class ServoStates:
    """First-order controller states of a servo-driven model: velocity-loop integrators, current-loop lags.

    With them the closed loop of a :class:`LinearSystem` is::

        M q'' + (C + ΔC) q' + (K + ΔK) q + G ξ = Q
        ξ' = H q + E q' + F ξ

    ``M, K, C`` stay the arm under its PD (P-P cascade) servo with an ideal current loop — the
    undamped modes of every analysis — and the states ξ with the corrections ΔK, ΔC give the true
    closed loop (:meth:`LinearSystem.state_space`, :meth:`LinearSystem.dynamic_stiffness`).

    Parameters
    ----------
    names : tuple of str
        One per state ξ (r of them).
    units : tuple of str
        Unit of each state (``"rad"`` for an integrated velocity error, ``"N m"`` for a torque).
    coupling : array_like, shape (n, r)
        G: the states' generalized force on the coordinates is ``-G ξ`` [N m per state unit].
    position_rows : array_like, shape (r, n)
        H [state unit per coordinate unit / s].
    rate_rows : array_like, shape (r, n)
        E [state unit per (coordinate unit / s) / s].
    state_matrix : array_like, shape (r, r)
        F [1/s].
    stiffness_correction, damping_correction : array_like, shape (n, n)
        ΔK [N m/rad], ΔC [N m s/rad] (e.g. a current loop moves the servo's kp, kd from the
        coordinates into its torque state).
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    coupling: np.ndarray
    position_rows: np.ndarray
    rate_rows: np.ndarray
    state_matrix: np.ndarray
    stiffness_correction: np.ndarray
    damping_correction: np.ndarray

    def __post_init__(self) -> None:
        r = len(self.names)
        g = np.array(self.coupling, dtype=float)
        n = g.shape[0] if g.ndim == 2 else -1
        if len(self.units) != r or n < 1:
            raise InvalidSystemError(f"servo states: need {r} units and an (n, {r}) coupling")
        for nm, shape in (
            ("coupling", (n, r)),
            ("position_rows", (r, n)),
            ("rate_rows", (r, n)),
            ("state_matrix", (r, r)),
            ("stiffness_correction", (n, n)),
            ("damping_correction", (n, n)),
        ):
            object.__setattr__(self, nm, _rect(f"servo states.{nm}", getattr(self, nm), shape))
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "units", tuple(self.units))

    @property
    def r(self) -> int:
        """Number of states."""
        return len(self.names)

    def transformed(self, t: np.ndarray) -> "ServoStates":
        """The same states for the coordinates ``q = T q_new`` (a reduction basis).

        Parameters
        ----------
        t : ndarray, shape (n, n_new)
            Basis T.

        Returns
        -------
        ServoStates
            ``Tᵀ G``, ``H T``, ``E T``, ``Tᵀ ΔK T``, ``Tᵀ ΔC T``.
        """
        return ServoStates(
            self.names,
            self.units,
            t.T @ self.coupling,
            self.position_rows @ t,
            self.rate_rows @ t,
            self.state_matrix,
            t.T @ self.stiffness_correction @ t,
            t.T @ self.damping_correction @ t,
        )


@dataclass(frozen=True)
class LinearSystem:
    """A linear(ised) vibration system ``M q'' + C q' + K q = Q(t)``.

    Parameters
    ----------
    mass_matrix : array_like, shape (n, n)
        Symmetric positive definite [kg m^2 for angles, kg for lengths].
        Stored symmetrised and read-only, as are the other matrices.
    stiffness_matrix : array_like, shape (n, n)
        Symmetric positive semi-definite [N m/rad].
    damping_matrix : array_like, shape (n, n), optional
        Symmetric positive semi-definite [N m s/rad]; zeros if omitted.
    dof_names : tuple of str
        One name per coordinate, e.g. ``("theta1", "theta2")``.
    dof_units : tuple of str
        Unit of each coordinate, e.g. ``("rad", "rad")``.
    tip_matrix : array_like, shape (2, n), optional
        Linear map from the coordinates to the tool-point deflection (x, y) [m]
        about the equilibrium; its transpose maps a tool-point force [N] to the
        generalized forces.  ``None`` if the model has no tool point.
    name : str
        Human-readable model name.
    metadata : dict
        Model facts for drawing and comparison, not part of equality: e.g.
        ``model``, ``plane``, ``link_lengths_m`` [m], ``link_angle_matrix``
        (absolute link angles = this @ q), ``base_angles_rad`` [rad]; the
        paper's model adds ``printed_generalized_force_per_N`` (eq (27)'s
        printed forcing).
    servo_states : ServoStates, optional
        First-order controller states (velocity-loop integrators, current-loop lags) of a
        servo-driven model; None: none (the closed loop is M, C, K alone).

    Raises
    ------
    InvalidSystemError
        If a matrix is not square, symmetric and finite, M is not positive
        definite, or K or C is indefinite.

    Examples
    --------
    >>> sys = LinearSystem([[2.0, 0.0], [0.0, 1.0]], [[8.0, 0.0], [0.0, 1.0]])
    >>> sys.n
    2
    """

    mass_matrix: np.ndarray
    stiffness_matrix: np.ndarray
    damping_matrix: np.ndarray | None = None
    dof_names: tuple[str, ...] = ()
    dof_units: tuple[str, ...] = ()
    tip_matrix: np.ndarray | None = None
    name: str = "linear system"
    metadata: dict = field(default_factory=dict, compare=False)
    servo_states: ServoStates | None = None

    def __post_init__(self) -> None:
        m = _matrix("mass_matrix", self.mass_matrix)
        n = m.shape[0]
        k = _matrix("stiffness_matrix", self.stiffness_matrix, n)
        c = _matrix("damping_matrix", np.zeros((n, n)) if self.damping_matrix is None else self.damping_matrix, n)
        try:
            np.linalg.cholesky(m)
        except np.linalg.LinAlgError:
            raise InvalidSystemError(
                f"mass_matrix: must be positive definite (eigenvalues {np.linalg.eigvalsh(m)})"
            ) from None
        for nm, arr in (("stiffness_matrix", k), ("damping_matrix", c)):
            ev = np.linalg.eigvalsh(arr)
            if ev.min() < -1e-10 * max(np.abs(ev).max(), 1e-300):
                raise InvalidSystemError(f"{nm}: must be positive semi-definite (eigenvalues {ev})")
        names = tuple(self.dof_names) or tuple(f"q{i + 1}" for i in range(n))
        units = tuple(self.dof_units) or ("rad",) * n
        if len(names) != n or len(units) != n:
            raise InvalidSystemError(f"dof_names/dof_units: need {n} entries (got {len(names)}, {len(units)})")
        tip = None
        if self.tip_matrix is not None:
            tip = np.array(self.tip_matrix, dtype=float)
            if tip.ndim != 2 or tip.shape[1] != n or not np.all(np.isfinite(tip)):
                raise InvalidSystemError(f"tip_matrix: must be a finite (m, {n}) matrix (got shape {tip.shape})")
            tip.setflags(write=False)
        object.__setattr__(self, "mass_matrix", m)
        object.__setattr__(self, "stiffness_matrix", k)
        object.__setattr__(self, "damping_matrix", c)
        object.__setattr__(self, "dof_names", names)
        object.__setattr__(self, "dof_units", units)
        object.__setattr__(self, "tip_matrix", tip)
        if self.servo_states is not None and self.servo_states.coupling.shape[0] != n:
            raise InvalidSystemError(
                f"servo_states: coupling must have {n} rows (got {self.servo_states.coupling.shape})"
            )

    @property
    def n_servo_states(self) -> int:
        """Number of first-order controller states (0 without :class:`ServoStates`)."""
        return 0 if self.servo_states is None else self.servo_states.r

    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return self.mass_matrix.shape[0]

    @property
    def is_damped(self) -> bool:
        """Whether C is non-zero."""
        return bool(np.any(self.damping_matrix != 0.0))

    def with_damping(self, damping_matrix: np.ndarray, record: dict | None = None) -> "LinearSystem":
        """A copy with another damping matrix (validated).

        ``record`` (the fields of :class:`scaralab.vibration.damping.Damping`) says where
        the damping came from; it goes to ``metadata["damping"]`` (the original's
        metadata is not changed).  Without it the copy's damping counts as the
        model's own.

        Parameters
        ----------
        damping_matrix : array_like [N m s/rad], shape (n, n)
            Symmetric positive semi-definite damping matrix C.
        record : dict, optional
            Where the damping came from (the fields of
            :class:`scaralab.vibration.damping.Damping`), stored as
            ``metadata["damping"]``; None drops any earlier record.

        Returns
        -------
        LinearSystem
            The same M, K, names and tip matrix with C replaced and the damping record updated.

        Raises
        ------
        InvalidSystemError
            If C is not an n x n finite symmetric positive semi-definite matrix.
        """
        meta = {k: v for k, v in self.metadata.items() if k != "damping"}
        if record is not None:
            meta["damping"] = dict(record)
        return replace(self, damping_matrix=damping_matrix, metadata=meta)

    def state_space(self) -> tuple[np.ndarray, np.ndarray]:
        """First-order form ``x' = A x + B Q`` with ``x = (q, q', ξ)`` (ξ: the :class:`ServoStates`, if any).

        Returns
        -------
        A : ndarray, shape (2n + r, 2n + r)
            System matrix ``[[0, I, 0], [-M^-1 (K + ΔK), -M^-1 (C + ΔC), -M^-1 G], [H, E, F]]``
            (without servo states: ``[[0, I], [-M^-1 K, -M^-1 C]]``).
        B : ndarray, shape (2n + r, n)
            Input matrix ``[[0], [M^-1], [0]]`` [1/(kg m^2)].
        """
        n = self.n
        r = self.n_servo_states
        minv = np.linalg.inv(self.mass_matrix)
        k, c = self.stiffness_matrix, self.damping_matrix
        if r:
            ss = self.servo_states
            k, c = k + ss.stiffness_correction, c + ss.damping_correction
        a = np.zeros((2 * n + r, 2 * n + r))
        a[:n, n : 2 * n] = np.eye(n)
        a[n : 2 * n, :n] = -minv @ k
        a[n : 2 * n, n : 2 * n] = -minv @ c
        if r:
            a[n : 2 * n, 2 * n :] = -minv @ ss.coupling
            a[2 * n :, :n] = ss.position_rows
            a[2 * n :, n : 2 * n] = ss.rate_rows
            a[2 * n :, 2 * n :] = ss.state_matrix
        b = np.zeros((2 * n + r, n))
        b[n : 2 * n, :] = minv
        return a, b

    def dynamic_stiffness(self, omega: object) -> np.ndarray:
        """Dynamic stiffness Z(Ω) with Z(Ω) q = Q for harmonic motion e^{iΩt}, the servo states eliminated.

        ``Z = K + ΔK − Ω² M + iΩ (C + ΔC) + G (iΩ I − F)^-1 (H + iΩ E)`` (without servo states
        ``K − Ω² M + iΩ C``).  An integrator (F singular) holds its coordinate at Ω = 0: the lag term
        is evaluated at Ω >= 1e-9 rad/s there.

        Parameters
        ----------
        omega : array_like [rad/s], shape (...)
            Excitation frequencies.

        Returns
        -------
        ndarray, complex [N m/rad], shape (..., n, n)
        """
        w = np.asarray(omega, dtype=float)[..., None, None]
        k, c = self.stiffness_matrix, self.damping_matrix
        if self.servo_states is None:
            return k - w**2 * self.mass_matrix + 1j * w * c
        ss = self.servo_states
        z = k + ss.stiffness_correction - w**2 * self.mass_matrix + 1j * w * (c + ss.damping_correction)
        wl = np.maximum(w, 1e-9)
        lag = 1j * wl * np.eye(ss.r) - ss.state_matrix
        rhs = ss.position_rows + 1j * wl * ss.rate_rows
        return z + ss.coupling @ np.linalg.solve(lag, rhs)

    def to_dict(self) -> dict:
        """JSON-ready matrices (the unit in each key, for angle coordinates) with the coordinate names and units."""
        return {
            "name": self.name,
            "dof_names": list(self.dof_names),
            "dof_units": list(self.dof_units),
            "mass_matrix_kg_m2": self.mass_matrix.tolist(),
            "stiffness_matrix_n_m_rad": self.stiffness_matrix.tolist(),
            "damping_matrix_n_m_s_rad": self.damping_matrix.tolist(),
            "tip_matrix_m_per_unit": None if self.tip_matrix is None else self.tip_matrix.tolist(),
        }


def rayleigh_damping(system: LinearSystem, alpha: float, beta: float) -> LinearSystem:
    """Proportional (Rayleigh) damping C = alpha M + beta K.

    The damping ratio of mode j is ``zeta_j = alpha / (2 omega_j) + beta omega_j / 2``.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2] and K [N m/rad], shape (n, n); its C is replaced.
    alpha : float
        Mass-proportional coefficient [1/s], >= 0.
    beta : float
        Stiffness-proportional coefficient [s], >= 0.

    Returns
    -------
    LinearSystem
        A copy of ``system`` with the new damping matrix [N m s/rad].

    Raises
    ------
    InvalidSystemError
        If alpha or beta is negative or not finite.
    """
    if not (np.isfinite(alpha) and np.isfinite(beta)) or alpha < 0 or beta < 0:
        raise InvalidSystemError(f"rayleigh damping: alpha and beta must be finite and >= 0 (got {alpha}, {beta})")
    return system.with_damping(
        alpha * system.mass_matrix + beta * system.stiffness_matrix,
        {"source": "rayleigh", "rayleigh_alpha_1_s": float(alpha), "rayleigh_beta_s": float(beta)},
    )


def modal_damping(system: LinearSystem, ratios: float | np.ndarray) -> LinearSystem:
    """Damping matrix giving each undamped mode the damping ratio ``ratios[j]``.

    C = M Φ diag(2 ζ_j ω_j) Φᵀ M with mass-normalised Φ (Φᵀ M Φ = I).

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2] and K [N m/rad], shape (n, n); its C is replaced.
    ratios : float or array_like [-], shape (n,)
        Damping ratio of each mode (a scalar applies to all), 0 <= ζ < 1.

    Returns
    -------
    LinearSystem
        A copy of ``system`` with the new damping matrix [N m s/rad]; its modes
        are the undamped ones, ω_j [rad/s] ascending.

    Raises
    ------
    InvalidSystemError
        If a ratio is negative, >= 1 or not finite.
    """
    zeta = np.broadcast_to(np.asarray(ratios, dtype=float), (system.n,))
    if not np.all(np.isfinite(zeta)) or np.any(zeta < 0) or np.any(zeta >= 1):
        raise InvalidSystemError(f"modal damping ratios: must satisfy 0 <= zeta < 1 (got {zeta})")
    lam, phi = generalized_eigh(system.stiffness_matrix, system.mass_matrix)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    mphi = system.mass_matrix @ phi
    ratio = float(zeta[0]) if np.all(zeta == zeta[0]) else tuple(float(z) for z in zeta)
    return system.with_damping(mphi @ np.diag(2.0 * zeta * omega) @ mphi.T, {"source": "modal", "damping_ratio": ratio})
