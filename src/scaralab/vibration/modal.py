"""Modal analysis of any :class:`~scaralab.models.linear_system.LinearSystem` (eqs. (28)-(30), Fig. 12 of [1]).

Two routes to the same eigenpairs: the generalized symmetric eigenproblem
``K φ = λ M φ`` (:func:`~scaralab.models.eigen.generalized_eigh`, a Cholesky
reduction in numpy, the primary one) and, as the paper
does, the dynamic matrix ``D = M⁻¹K`` with ``|D - λI| = 0`` (eq. (29)).  Note
that λ = ω² [rad²/s²], not the natural frequency as eq. (29) labels it.  For a
damped system the state-space eigenvalues give damped frequencies and
damping ratios.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (28)-(30), Fig. 12.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from scaralab.vibration.damping import damping_of
from scaralab.models.eigen import fix_mode_signs, generalized_eigh, mode_pivot
from scaralab.models.linear_system import LinearSystem
from scaralab.outputs import html_table
from scaralab.outputs.serialize import csv_text, frozen_arrays
from scaralab.outputs.plottable import Plottable

__all__ = ["ModalResult", "modal_analysis", "generalized_eigh", "unit_first", "UNDAMPED_PROBLEM", "POLES_PROBLEM"]

#: What ``natural_frequencies`` are: the undamped problem, whatever the damping.
UNDAMPED_PROBLEM = "undamped problem K phi = lambda M phi (the damping matrix C ignored)"
#: The layout of every ``mode_shapes`` list in JSON.
MODE_SHAPES_LAYOUT = "mode-major: mode_shapes[j] is mode j+1, one value per coordinate in dof_names order"
#: What the poles are: the damped system's own modes.
POLES_PROBLEM = (
    "state-space eigenvalues lambda of (M, C, K), one row per conjugate pair (Im > 0) or real pole, "
    "ascending |lambda|; damped frequency Im(lambda)/2pi, damping ratio -Re(lambda)/|lambda|, "
    "undamped-equivalent frequency |lambda|/2pi"
)


def unit_first(phi) -> np.ndarray:
    """Mode shapes (columns) scaled so that the first component is 1.

    A mode whose first component vanishes (relative 1e-8) is scaled by its
    largest component instead.

    Parameters
    ----------
    phi : array_like, shape (..., n, m)
        Mode shapes as columns (any scaling).

    Returns
    -------
    ndarray, shape (..., n, m)
        The same shapes, each with its pivot component equal to 1.

    Examples
    --------
    >>> unit_first([[2.0, 0.0], [4.0, 3.0]]).tolist()
    [[1.0, 0.0], [2.0, 1.0]]
    """
    phi = np.asarray(phi, dtype=float)
    piv = mode_pivot(phi)
    return phi / np.take_along_axis(phi, piv[..., None, :], axis=-2)


def _dynamic_matrix_eigen(system: LinearSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's route, eqs. (29)-(30) of [1]: eigenpairs of D = M⁻¹K.

    Parameters
    ----------
    system : LinearSystem
        M [kg m²] and K [N m/rad], shape (n, n).

    Returns
    -------
    dyn : ndarray, shape (n, n)
        D [1/s²].
    lam : ndarray, shape (n,)
        Eigenvalues λ = ω² ascending [rad²/s²] (real: D is similar to a symmetric matrix).
    shapes : ndarray, shape (n, n)
        Eigenvectors as columns, first component 1.
    """
    dyn = np.linalg.solve(system.mass_matrix, system.stiffness_matrix)
    lam, vec = np.linalg.eig(dyn)
    order = np.argsort(lam.real)
    return dyn, lam.real[order], unit_first(vec.real[:, order])


@dataclass(frozen=True, kw_only=True)
@frozen_arrays
class ModalResult(Plottable):
    """Eigenpairs of a linear system (built by keyword; every array is read-only).

    Attributes
    ----------
    system : LinearSystem
        The analysed model.
    eigenvalues : ndarray, shape (n,)
        λ = ω² [rad²/s²], ascending.
    natural_frequencies : ndarray, shape (n,)
        Undamped natural frequencies ωn [rad/s] of K φ = λ M φ (``freq_hz`` in Hz).
    mode_shapes : ndarray, shape (n, n)
        Mode shapes as columns (``mode_shapes[:, j]`` is mode j + 1), first component 1.
    mode_shapes_mass : ndarray, shape (n, n)
        Mass-normalised mode shapes (Φᵀ M Φ = I).
    modal_mass, modal_stiffness : ndarray, shape (n,)
        ψᵀMψ, ψᵀKψ of the first-component-1 shapes ψ.
    orthogonality_mass, orthogonality_stiffness : float
        max |ΦᵀMΦ - I| and max |ΦᵀKΦ - Λ| / max(1, max λ) (mass-normalised Φ).
    dynamic_matrix : ndarray, shape (n, n)
        D = M⁻¹K of eq. (29) of [1].
    eigenvalues_dynamic : ndarray, shape (n,)
        Eigenvalues of D (the paper's route).
    mode_shapes_dynamic : ndarray, shape (n, n)
        Eigenvectors of D, first component 1.
    modal_damping_ratios : ndarray, shape (n,)
        φᵀCφ / (2ω) of the mass-normalised shapes (exact for classical damping; 0 if undamped).
    poles : ndarray, shape (2n,)
        State-space eigenvalues λ [1/s] (±iω for an undamped system), ascending |λ|.
    pole_values : ndarray, shape (k,), complex
        One pole per row of the damped modal table: each conjugate pair once
        (Im λ > 0) and each real (overdamped) pole once, ascending |λ|
        (ties: ascending Im λ); k = n when every mode oscillates.
    damping_ratios : ndarray, shape (k,)
        ζ = -Re λ / |λ| of those poles (1 for a real pole; NaN for λ = 0).
    damped_natural_frequencies : ndarray, shape (k,)
        Im λ [rad/s] (0 for a real pole).
    pole_natural_frequencies : ndarray, shape (k,)
        |λ| [rad/s], the undamped-equivalent natural frequency of each pole.
    pole_kinds : tuple of str, shape (k,)
        ``"oscillatory"`` or ``"real"`` (an overdamped mode contributes two real poles).
    tip_shapes : ndarray, shape (m, n) or None
        Tip deflection of each first-component-1 shape [m per unit of the first coordinate] (column j: mode j + 1).
    """

    system: LinearSystem
    eigenvalues: np.ndarray
    natural_frequencies: np.ndarray
    mode_shapes: np.ndarray
    mode_shapes_mass: np.ndarray
    modal_mass: np.ndarray
    modal_stiffness: np.ndarray
    orthogonality_mass: float
    orthogonality_stiffness: float
    dynamic_matrix: np.ndarray
    eigenvalues_dynamic: np.ndarray
    mode_shapes_dynamic: np.ndarray
    modal_damping_ratios: np.ndarray
    poles: np.ndarray
    pole_values: np.ndarray
    damping_ratios: np.ndarray
    damped_natural_frequencies: np.ndarray
    pole_natural_frequencies: np.ndarray
    pole_kinds: tuple
    tip_shapes: np.ndarray | None

    def modes_table(self) -> tuple[list[str], list[list]]:
        """The undamped modes as a table: mode, f [Hz], ω [rad/s], the mode-shape components, modal mass, ζ.

        Returns
        -------
        header : list of str
            Column names (``zeta approx.`` for a damped system: the modal approximation of ζ).
        rows : list of list
            One row per mode, mode 1 first.
        """
        names = list(self.system.dof_names)
        header = [
            "mode",
            "f [Hz]",
            "omega [rad/s]",
            *[f"phi_{nm}" for nm in names],
            "modal mass",
            "zeta approx." if self.system.is_damped else "zeta",
        ]
        zeta = list(self.modal_damping_ratios)
        rows = [
            [
                j + 1,
                float(self.freq_hz[j]),
                float(self.natural_frequencies[j]),
                *[float(x) for x in self.mode_shapes[:, j]],
                float(self.modal_mass[j]),
                float(zeta[j]),
            ]
            for j in range(self.system.n)
        ]
        return header, rows

    def poles_table(self) -> tuple[list[str], list[list]]:
        """The state-space poles as a table (:meth:`pole_table`): pole, kind, f_d [Hz], ζ, |λ|/2π [Hz], Re [1/s].

        Returns
        -------
        header : list of str
        rows : list of list
            One row per pole, ascending |λ|.
        """
        header = ["pole", "kind", "f_d = Im/2pi [Hz]", "zeta = -Re/|lambda|", "|lambda|/2pi [Hz]", "Re [1/s]"]
        rows = [
            [
                p["pole"],
                p["kind"],
                p["damped_frequency_hz"],
                p["damping_ratio"],
                p["undamped_frequency_hz"],
                p["real_part_1_s"],
            ]
            for p in self.pole_table()
        ]
        return header, rows

    def to_csv(self) -> str:
        """:meth:`modes_table` as CSV text (:func:`scaralab.outputs.serialize.csv_text`)."""
        return csv_text(*self.modes_table())

    def poles_csv(self) -> str:
        """:meth:`poles_table` as CSV text."""
        return csv_text(*self.poles_table())

    def pole_table(self) -> list[dict]:
        """The damped modal table, one dict per pole row (see ``pole_values``), in order.

        Keys: ``pole`` (1-based row), ``kind``, ``real_part_1_s`` (Re λ), ``damped_frequency_hz``
        (Im λ / 2π), ``damping_ratio`` (-Re λ / |λ|), ``undamped_frequency_hz`` (|λ| / 2π) and
        ``time_constant_s`` (-1 / Re λ, None if Re λ = 0).

        Returns
        -------
        list of dict
            One row per entry of ``pole_values`` with the keys above.
        """
        rows = []
        for j, lam in enumerate(self.pole_values):
            rows.append(
                {
                    "pole": j + 1,
                    "kind": self.pole_kinds[j],
                    "real_part_1_s": float(lam.real),
                    "damped_frequency_hz": float(self.damped_natural_frequencies[j] / (2 * np.pi)),
                    "damping_ratio": float(self.damping_ratios[j]),
                    "undamped_frequency_hz": float(self.pole_natural_frequencies[j] / (2 * np.pi)),
                    "time_constant_s": float(-1.0 / lam.real) if lam.real < 0 else None,
                }
            )
        return rows

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.copy()
                v.setflags(write=False)
                object.__setattr__(self, f.name, v)

    @property
    def freq_hz(self) -> np.ndarray:
        """Natural frequencies [Hz] of the undamped problem."""
        return self.natural_frequencies / (2.0 * np.pi)

    def to_dict(self) -> dict:
        """JSON-ready results with unit-suffixed keys.

        Mode shapes are mode-major (``mode_shapes[j]`` is mode j + 1, one entry per
        coordinate of ``dof_names``; first component 1); matrices carry their unit in the key.

        Returns
        -------
        dict
            Eigenvalues [rad²/s²], frequencies [rad/s, Hz], mode shapes, poles, damping and the matrices.
        """
        s = self.system
        return {
            "model": s.name,
            "dof_names": list(s.dof_names),
            "dof_units": list(s.dof_units),
            "eigenvalues_rad2_s2": self.eigenvalues.tolist(),
            "natural_frequencies_rad_s": self.natural_frequencies.tolist(),
            "natural_frequencies_hz": self.freq_hz.tolist(),
            "mode_shapes_layout": MODE_SHAPES_LAYOUT,
            "mode_shapes": self.mode_shapes.T.tolist(),
            "mode_shapes_mass_normalised": self.mode_shapes_mass.T.tolist(),
            "modal_masses_kg_m2": self.modal_mass.tolist(),
            "modal_stiffnesses_n_m_per_rad": self.modal_stiffness.tolist(),
            "orthogonality_residual_mass": self.orthogonality_mass,
            "orthogonality_residual_stiffness": self.orthogonality_stiffness,
            "dynamic_matrix_1_s2": self.dynamic_matrix.tolist(),
            "dynamic_matrix_eigenvalues_rad2_s2": self.eigenvalues_dynamic.tolist(),
            "dynamic_matrix_mode_shapes": self.mode_shapes_dynamic.T.tolist(),
            "natural_frequencies_source": UNDAMPED_PROBLEM,
            "damped": s.is_damped,
            "damping": damping_of(s).to_dict(),
            "poles_source": POLES_PROBLEM,
            "poles": self.pole_table(),
            "pole_kinds": list(self.pole_kinds),
            "damping_ratios": self.damping_ratios.tolist(),
            "modal_damping_ratios": self.modal_damping_ratios.tolist(),
            "damped_natural_frequencies_rad_s": self.damped_natural_frequencies.tolist(),
            "damped_natural_frequencies_hz": (self.damped_natural_frequencies / (2 * np.pi)).tolist(),
            "pole_natural_frequencies_hz": (self.pole_natural_frequencies / (2 * np.pi)).tolist(),
            "tip_mode_shapes_m": None if self.tip_shapes is None else self.tip_shapes.T.tolist(),
            "mass_matrix_kg_m2": s.mass_matrix.tolist(),
            "stiffness_matrix_n_m_rad": s.stiffness_matrix.tolist(),
            "damping_matrix_n_m_s_rad": s.damping_matrix.tolist(),
        }

    def _repr_html_(self) -> str:
        """Notebook view: one row per mode, frequencies, modal mass, damping and shape (:func:`scaralab.outputs.html_table`)."""
        s = self.system
        head = [
            "mode",
            "f [Hz]",
            "ω [rad/s]",
            "modal mass [-, shape 1st comp. = 1]",
            "modal damping ratio [-]",
            *[f"φ {nm} [{u}/{s.dof_units[0]}]" for nm, u in zip(s.dof_names, s.dof_units)],
        ]
        rows = [
            [
                j + 1,
                float(self.freq_hz[j]),
                float(self.natural_frequencies[j]),
                float(self.modal_mass[j]),
                float(self.modal_damping_ratios[j]),
                *[float(v) for v in self.mode_shapes[:, j]],
            ]
            for j in range(s.n)
        ]
        return html_table(head, rows, f"Modes of {s.name} (undamped problem K φ = λ M φ)")


def modal_analysis(system: LinearSystem) -> ModalResult:
    """Undamped natural frequencies and mode shapes of a linear system (eqs. (28)-(30) of [1]).

    Solves ``K φ = λ M φ`` with :func:`~scaralab.models.eigen.generalized_eigh`, repeats the
    paper's dynamic-matrix route ``D = M⁻¹K``, and for a damped system adds
    the state-space poles.

    Parameters
    ----------
    system : LinearSystem
        M [kg m²], K [N m/rad], C, shape (n, n).

    Returns
    -------
    ModalResult
        Eigenvalues, frequencies, mode shapes (both routes), modal masses and,
        for a damped system, the poles and damping ratios.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> r = modal_analysis(LinearSystem([[1.0, 0.0], [0.0, 1.0]], [[4.0, 0.0], [0.0, 9.0]]))
    >>> r.natural_frequencies.round(6).tolist()
    [2.0, 3.0]

    References
    ----------
    .. [1] "Vibration and kinematic analysis of SCARA robot structure", eqs. (28)-(30).
    """
    m, k, c = system.mass_matrix, system.stiffness_matrix, system.damping_matrix
    lam, phi = generalized_eigh(k, m)
    lam = np.where(np.abs(lam) < 1e-12 * max(1.0, np.abs(lam).max()), 0.0, lam)
    phi = fix_mode_signs(phi)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    psi = unit_first(phi)
    modal_mass = np.einsum("ij,ik,kj->j", psi, m, psi)
    modal_stiff = np.einsum("ij,ik,kj->j", psi, k, psi)
    n = system.n
    orth_m = float(np.abs(phi.T @ m @ phi - np.eye(n)).max())
    orth_k = float(np.abs(phi.T @ k @ phi - np.diag(lam)).max() / max(1.0, np.abs(lam).max()))
    dyn, lam_d, shapes_d = _dynamic_matrix_eigen(system)
    cmodal = np.einsum("ij,ik,kj->j", phi, c, phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta_modal = np.where(omega > 0, cmodal / (2.0 * np.where(omega > 0, omega, 1.0)), 0.0)
    a, _ = system.state_space()
    poles = np.linalg.eigvals(a)
    poles = poles[np.lexsort((poles.imag, np.abs(poles)))]
    rows, kinds = _pole_rows(poles)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(np.abs(rows) > 0, -rows.real / np.where(np.abs(rows) > 0, np.abs(rows), 1.0), np.nan)
    tip = None if system.tip_matrix is None else system.tip_matrix @ psi
    return ModalResult(
        system=system,
        eigenvalues=lam,
        natural_frequencies=omega,
        mode_shapes=psi,
        mode_shapes_mass=phi,
        modal_mass=modal_mass,
        modal_stiffness=modal_stiff,
        orthogonality_mass=orth_m,
        orthogonality_stiffness=orth_k,
        dynamic_matrix=dyn,
        eigenvalues_dynamic=lam_d,
        mode_shapes_dynamic=shapes_d,
        modal_damping_ratios=zeta_modal,
        poles=poles,
        pole_values=rows,
        damping_ratios=zeta,
        damped_natural_frequencies=rows.imag.copy(),
        pole_natural_frequencies=np.abs(rows),
        pole_kinds=kinds,
        tip_shapes=tip,
    )


def _pole_rows(poles) -> tuple[np.ndarray, tuple[str, ...]]:
    """The rows of a damped modal table from the 2n state-space eigenvalues.

    Parameters
    ----------
    poles : array_like, shape (2n,), complex
        Eigenvalues λ [1/s] of the state matrix A (conjugate pairs and real values).

    Returns
    -------
    rows : ndarray, shape (k,), complex
        Each conjugate pair once (the member with Im λ > 0) and each real pole
        once, ascending |λ| (ties: ascending Im λ).
    kinds : tuple of str, shape (k,)
        ``"oscillatory"`` or ``"real"``.

    Examples
    --------
    >>> rows, kinds = _pole_rows([-1 + 2j, -1 - 2j, -5.0, -0.5])
    >>> rows.tolist(), kinds
    ([(-0.5+0j), (-1+2j), (-5+0j)], ('real', 'oscillatory', 'real'))
    """
    p = np.asarray(poles, dtype=complex).reshape(-1)
    tol = 1e-9 * max(1.0, float(np.abs(p).max()) if p.size else 1.0)
    real = np.abs(p.imag) <= tol
    keep = np.concatenate([p[~real & (p.imag > 0)], p[real].real.astype(complex)])
    order = np.lexsort((keep.imag, np.abs(keep)))
    keep = keep[order]
    kinds = tuple("real" if abs(v.imag) == 0.0 else "oscillatory" for v in keep)
    return keep, kinds
