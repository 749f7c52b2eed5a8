"""Tool-point quantities of a linear system with a tip matrix: mode shapes in x-y,
static tip compliance, and the tip FRF to a tool-point force.

Every :class:`~scaralab.models.linear_system.LinearSystem` whose ``tip_matrix`` T maps
the coordinates q to the tool-point deflection (dx, dy) = T q works here; for the
flexible-joint models T is the Jacobian at the pose (:mod:`scaralab.models.flexible_joint`).
A tool-point force F [N] enters as the generalized force Q = T^T F (virtual work).

* tip mode shapes: T phi_j, with their direction in the x-y plane;
* static compliance G = T K^-1 T^T [m/N] (2x2 symmetric), its principal
  compliances and directions (the deflection ellipse), vectorised over poses;
* tip receptance H(w) = T (K - w^2 M + i w C)^-1 T^T [m/N].

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Fig. 12 and
   conclusion 1 (the deflection at the free end under a force there).
"""

from __future__ import annotations

import math  # noqa: F401  (the doctests use it: they run in the module's namespace)
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.models.eigen import eigh_batched, natural_frequencies_hz, sym2_eig
from scaralab.outputs import html_table
from scaralab.outputs.serialize import frozen_arrays
from scaralab.vibration.frf import receptance
from scaralab.vibration.modal import modal_analysis
from scaralab.vibration.pose_maps import pose_matrices, POSE_MODELS, pose_tip_matrix
from scaralab.outputs.plottable import Plottable

__all__ = [
    "pose_tip_frf",
    "TipModes",
    "tip_modes",
    "TipCompliance",
    "tip_compliance",
    "pose_tip_compliance",
    "TipFRF",
    "tip_frf",
]


def _tip(system: Any) -> np.ndarray:
    if system.tip_matrix is None:
        raise InvalidSystemError(f"{system.name}: has no tool point (tip_matrix is None)")
    if system.tip_matrix.shape[0] != 2:
        raise InvalidSystemError(f"{system.name}: tip_matrix must have 2 rows (x, y)")
    return system.tip_matrix


@dataclass(frozen=True)
@frozen_arrays
class TipModes(Plottable):
    """Mode shapes seen at the tool point.

    Attributes
    ----------
    natural_frequencies_hz : ndarray, shape (n,)
        Undamped natural frequencies [Hz], ascending.
    tip_shapes : ndarray, shape (2, n)
        T phi_j of the mass-normalised shapes [m per unit modal coordinate].
    direction_deg : ndarray, shape (n,)
        Direction of the tip motion of each mode in the x-y plane, in (-90, 90] deg.
    mode_shapes : ndarray, shape (n, n)
        Mass-normalised mode shapes as columns (column j: mode j + 1).
    dof_names : tuple of str
        Names of the coordinates (rows of ``mode_shapes``).
    """

    natural_frequencies_hz: np.ndarray
    tip_shapes: np.ndarray
    direction_deg: np.ndarray
    mode_shapes: np.ndarray
    dof_names: tuple[str, ...]

    def to_dict(self) -> dict:
        """JSON-ready data.

        Returns
        -------
        dict
            Frequencies [Hz], tip mode shapes [m], directions [deg] and the mode shapes (mode-major).
        """
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "mode_shapes_layout": "mode-major: mode_shapes[j] is mode j+1 (one value per coordinate of "
            "dof_names, mass-normalised), tip_mode_shapes_m[j] its tip motion (x, y) [m]",
            "tip_mode_shapes_m": np.asarray(self.tip_shapes).T,
            "tip_direction_deg": self.direction_deg,
            "mode_shapes": np.asarray(self.mode_shapes).T,
            "dof_names": list(self.dof_names),
        }


def tip_modes(system: Any) -> TipModes:
    """Mode shapes at the tool point (x, y) through the tip matrix, T phi_j.

    Parameters
    ----------
    system : LinearSystem
        A model with a 2-row tip matrix T [m/rad], shape (2, n).

    Returns
    -------
    TipModes
        Frequencies [Hz], tip shapes [m per unit modal coordinate] and their
        directions [deg].

    Raises
    ------
    InvalidSystemError
        Without a tip matrix, or with one that does not have 2 rows (x, y).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions, build_system
    >>> tm = tip_modes(build_system(Scara.paper(), "flexible-joint", ModelOptions(q2=math.pi / 2)))
    >>> tm.tip_shapes.shape
    (2, 2)
    """
    t = _tip(system)
    res = modal_analysis(system)
    tip = t @ res.mode_shapes_mass
    ang = np.degrees(np.arctan2(tip[1], tip[0]))
    ang = np.where(ang > 90.0, ang - 180.0, np.where(ang <= -90.0, ang + 180.0, ang))
    return TipModes(res.freq_hz, tip, ang, res.mode_shapes_mass, system.dof_names)


@dataclass(frozen=True)
@frozen_arrays
class TipCompliance(Plottable):
    """Static tool-point compliance G = T K^-1 T^T, batched over poses.

    Attributes
    ----------
    compliance : ndarray, shape (..., 2, 2)
        G = T K^-1 T^T [m/N], symmetric.
    principal : ndarray, shape (..., 2)
        Principal compliances, ascending [m/N].
    directions : ndarray, shape (..., 2, 2)
        Unit principal directions as columns (x, y).
    """

    compliance: np.ndarray
    principal: np.ndarray
    directions: np.ndarray

    @property
    def principal_stiffness(self) -> np.ndarray:
        """1 / principal compliance [N/m], same order (descending stiffness)."""
        with np.errstate(divide="ignore"):
            return 1.0 / self.principal

    def to_dict(self) -> dict:
        """JSON-ready data.

        Returns
        -------
        dict
            Compliance and principal compliances [m/N], directions and principal stiffnesses [N/m].
        """
        return {
            "compliance_m_per_n": self.compliance,
            "principal_compliance_m_per_n": self.principal,
            "principal_directions": self.directions,
            "principal_stiffness_n_per_m": self.principal_stiffness,
        }


def _compliance_from(t: np.ndarray, k: np.ndarray) -> TipCompliance:
    ev = np.linalg.eigvalsh(k)
    if ev.min() <= 1e-12 * max(ev.max(), 1e-300):
        raise InvalidSystemError(
            "stiffness_matrix: singular (a rigid-body mode, e.g. servo kp = 0): the static tip compliance is infinite"
        )
    kinv = np.linalg.inv(k)
    g = t @ kinv @ np.swapaxes(t, -1, -2)
    g = 0.5 * (g + np.swapaxes(g, -1, -2))
    lam, vec = sym2_eig(g[..., 0, 0], g[..., 0, 1], g[..., 1, 1])
    return TipCompliance(g, np.clip(lam, 0.0, None), vec)


def tip_compliance(system: Any) -> TipCompliance:
    """Static tip compliance of one system, G = T K^-1 T^T [m/N].

    Parameters
    ----------
    system : LinearSystem
        A model with K [N m/rad] and a 2-row tip matrix T [m/rad].

    Returns
    -------
    TipCompliance
        G [m/N], shape (2, 2), its principal compliances and directions.

    Raises
    ------
    InvalidSystemError
        Without a tip matrix, or with a singular K (rigid-body mode).
    """
    return _compliance_from(_tip(system), system.stiffness_matrix)


def pose_tip_compliance(
    robot: Any, q1: Any, q2: Any, model: str = "flexible-joint", *, z: float = 0.0
) -> TipCompliance:
    """Static tip compliance of a flexible-joint or flexible-link model at many poses (vectorised).

    For 2 DOF, G = J diag(1/k) J^T; for 4 DOF the gear and the servo act in
    series, G = J (Kg^-1 + Kp^-1) J^T (the link block of K^-1).

    Parameters
    ----------
    robot : Scara
        The robot (joint stiffness [N m/rad], servo kp [N m/rad], link lengths [m]).
    q1, q2 : float or array_like [rad], shape (...)
        Poses, broadcast together.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The pose model (for the flexible-link models G includes the bending of the links and quill).
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    TipCompliance
        G [m/N], shape (..., 2, 2), principal compliances and directions.

    Raises
    ------
    ConfigError
        For another model, or a robot the model cannot be built for.
    InvalidSystemError
        If K is singular (a free motor, kp = 0).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> g = pose_tip_compliance(Scara.paper(), 0.0, math.pi / 2)
    >>> g.compliance.round(6).tolist()   # J diag(1/1000) J^T with J = [[-1, -1], [1, 0]]
    [[0.002, -0.001], [-0.001, 0.001]]
    """
    if model not in POSE_MODELS:
        raise ConfigError(f"model: tip compliance over poses needs one of {', '.join(POSE_MODELS)} (got {model!r})")
    _, k, _ = pose_matrices(robot, 0.0, model, z=z)
    return _compliance_from(pose_tip_matrix(robot, q1, q2, model, z=z), k)


@dataclass(frozen=True)
@frozen_arrays
class TipFRF(Plottable):
    """Tool-point receptance to a tool-point force.

    The tool-point counterpart of the FRF of Fig. 12 of [1].

    Attributes
    ----------
    freq_hz : ndarray, shape (F,)
        Excitation frequencies [Hz].
    receptance : ndarray of complex, shape (F, 2, 2)
        H[f, i, j]: tip deflection i (x, y) per unit force j (x, y) [m/N].
    natural_frequencies_hz : ndarray, shape (n,)
        Undamped natural frequencies [Hz].
    name : str
        Name of the system.
    """

    freq_hz: np.ndarray
    receptance: np.ndarray
    natural_frequencies_hz: np.ndarray
    name: str

    @property
    def magnitude(self) -> np.ndarray:
        """|H| [m/N], shape (F, 2, 2)."""
        return np.abs(self.receptance)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of H [deg], shape (F, 2, 2)."""
        return np.degrees(np.angle(self.receptance))

    def peaks_hz(self) -> np.ndarray:
        """Frequencies of the local maxima of the largest singular value of H [Hz].

        Returns
        -------
        ndarray [Hz], shape (k,)
            The peak frequencies, ascending.
        """
        s = np.linalg.svd(self.receptance, compute_uv=False)[:, 0]
        inner = (s[1:-1] > s[:-2]) & (s[1:-1] >= s[2:])
        return self.freq_hz[1:-1][inner]

    def to_dict(self) -> dict:
        """JSON-ready data (magnitude and phase of each input/output pair).

        Returns
        -------
        dict
            Frequencies [Hz], magnitude [m/N] and phase [deg], shape (F, 2, 2), and the peaks [Hz].
        """
        return {
            "name": self.name,
            "freq_hz": self.freq_hz,
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "receptance_magnitude_m_per_n": self.magnitude,
            "receptance_phase_deg": self.phase_deg,
            "io": "[f][output x|y][force x|y]",
            "peaks_hz": self.peaks_hz(),
        }

    def _repr_html_(self) -> str:
        """Notebook view: the four receptances with their peaks (:func:`scaralab.outputs.html_table`)."""
        rows = []
        for i, o in enumerate("xy"):
            for j, r in enumerate("xy"):
                mag = np.where(np.isfinite(self.magnitude[:, i, j]), self.magnitude[:, i, j], -1.0)
                k = int(np.argmax(mag))
                rows.append(
                    [
                        f"H_{o}{r}",
                        float(self.magnitude[k, i, j]),
                        float(self.freq_hz[k]),
                        float(self.magnitude[0, i, j]),
                    ]
                )
        return html_table(
            ["receptance", "peak |H| [m/N]", "at f [Hz]", "|H| at first f [m/N]"],
            rows,
            f"Tool-point receptance of {self.name}; natural frequencies "
            + ", ".join(f"{v:.4g}" for v in self.natural_frequencies_hz)
            + " Hz",
        )


def tip_frf(system: Any, freq_hz: Any) -> TipFRF:
    """Tip receptance H(w) = T (K - w^2 M + i w C)^-1 T^T [m/N] at frequencies ``freq_hz`` [Hz].

    The receptance (K - w^2 M + i w C)^-1 is the shared one of
    :func:`scaralab.vibration.frf.receptance` (vectorised over frequencies);
    at w = 0 the result equals the static compliance :func:`tip_compliance`.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2], K [N m/rad], C [N m s/rad] and a 2-row tip matrix T [m/rad].
    freq_hz : float or array_like [Hz], shape (F,)
        Excitation frequencies, finite and >= 0.

    Returns
    -------
    TipFRF
        H [m/N], shape (F, 2, 2), and the natural frequencies [Hz].

    Raises
    ------
    ConfigError
        For non-finite or negative frequencies.
    InvalidSystemError
        Without a 2-row tip matrix.
    """
    t = _tip(system)
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ConfigError("freq_hz: frequencies must be finite and >= 0 Hz")

    with np.errstate(invalid="ignore"):
        h = t @ receptance(system, 2.0 * np.pi * f) @ t.T
    lam, _ = eigh_batched(system.stiffness_matrix, system.mass_matrix, vectors=False)
    return TipFRF(f, h, natural_frequencies_hz(lam), system.name)


def _adjugate(x: np.ndarray) -> np.ndarray:
    """Adjugate of 2x2 matrices, shape (..., 2, 2)."""
    out = np.empty(np.broadcast_shapes(x.shape))
    out[..., 0, 0] = x[..., 1, 1]
    out[..., 1, 1] = x[..., 0, 0]
    out[..., 0, 1] = -x[..., 0, 1]
    out[..., 1, 0] = -x[..., 1, 0]
    return out


def _det2(x: np.ndarray) -> np.ndarray:
    return x[..., 0, 0] * x[..., 1, 1] - x[..., 0, 1] * x[..., 1, 0]


def _cross2(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The mixed term of det(x + y) for 2x2 matrices: det(x + y) = det x + cross + det y."""
    return (
        x[..., 0, 0] * y[..., 1, 1]
        + y[..., 0, 0] * x[..., 1, 1]
        - x[..., 0, 1] * y[..., 1, 0]
        - y[..., 0, 1] * x[..., 1, 0]
    )


def pose_tip_frf(
    robot: Any, q1: Any, q2: Any, freq_hz: Any, model: str = "flexible-joint", block: int = 1 << 16, *, z: float = 0.0
) -> np.ndarray:
    """Tool-point receptance of a flexible-joint or flexible-link model at many poses and frequencies at once.

    H(q, w) = T(q) (K - w^2 M(q) + i w C)^-1 T(q)^T [m/N], the batched form of
    :func:`tip_frf`.  For the 2-DOF model it is evaluated as one rational function
    per entry: with s = i w and D(s) = K + s C + s^2 M, the 2x2 adjugate is linear,
    so T D^-1 T^T = (T adj K T^T + s T adj C T^T + s^2 T adj M T^T) / det D(s), and
    det D(s) is a quartic in s with real per-pose coefficients (exact for any
    damping).  Poses are processed in blocks of about ``block`` pose-frequencies
    so the temporaries stay small.  The 4-DOF model uses batched linear solves.

    Parameters
    ----------
    robot : Scara
        The robot.
    q1, q2 : array_like
        Poses [rad], broadcastable, shape (...).
    freq_hz : array_like, shape (F,)
        Frequencies [Hz], finite and >= 0.
    model : {"flexible-joint", "flexible-joint-4dof", "flexible-link", "flexible-link-4dof"}
        The flexible-joint or flexible-link model.
    block : int
        Pose-frequency pairs evaluated per block (bounds the temporaries).
    z : float, optional
        Quill position [m] of the flexible-link models (free length -z, 0 = top); a non-zero z with
        another model is refused.

    Returns
    -------
    ndarray of complex, shape (..., F, 2, 2)
        H[..., f, i, j]: tip deflection i (x, y) per unit tip force j (x, y) [m/N];
        infinite exactly at an undamped natural frequency.

    Raises
    ------
    ConfigError
        For another model, non-finite or negative frequencies, non-finite
        poses, or (4 DOF) a frequency exactly at an undamped natural frequency.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> h = pose_tip_frf(Scara.paper(), 0.0, [0.5, 1.5], [0.0, 2.0])
    >>> h.shape
    (2, 2, 2, 2)
    >>> bool(np.allclose(h[1, 0].real, pose_tip_compliance(Scara.paper(), 0.0, 1.5).compliance))
    True
    """
    if model not in POSE_MODELS:
        raise ConfigError(f"model: the pose-batched tip FRF needs one of {', '.join(POSE_MODELS)} (got {model!r})")
    pose_matrices(robot, 0.0, model, z=z)  # validates the robot for the model
    f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    if f.ndim != 1 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ConfigError("freq_hz: frequencies must be finite and >= 0 Hz")
    q1, q2 = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
    if not (np.all(np.isfinite(q1)) and np.all(np.isfinite(q2))):
        raise ConfigError("q1, q2: pose angles must be finite")
    shape = q1.shape
    q1, q2 = q1.ravel(), q2.ravel()
    w = 2.0 * np.pi * f
    m, k, c = pose_matrices(robot, q2, model, z=z)
    n = k.shape[-1]
    t = pose_tip_matrix(robot, q1, q2, model, z=z)
    tt = np.swapaxes(t, -1, -2)
    out = np.empty((q1.size, f.size, 2, 2), dtype=complex)
    step = max(1, block // max(1, f.size))
    if n == 2:
        e0, e1 = _det2(k), _cross2(k, c)
        e2, e3, e4 = _cross2(k, m) + _det2(c), _cross2(c, m), _det2(m)
        nk, nc, nm = (t @ _adjugate(x) @ tt for x in (np.broadcast_to(k, m.shape), np.broadcast_to(c, m.shape), m))
        e0, e1 = np.broadcast_to(e0, e4.shape), np.broadcast_to(e1, e4.shape)
        w1 = w[None, :]
        w2 = w1 * w1
        with np.errstate(divide="ignore", invalid="ignore"):
            for lo in range(0, q1.size, step):
                p = slice(lo, lo + step)
                # s = i w: s^2 = -w^2, s^3 = -i w^3, s^4 = w^4
                den = (e0[p, None] - e2[p, None] * w2 + e4[p, None] * (w2 * w2)) + 1j * (
                    w1 * (e1[p, None] - e3[p, None] * w2)
                )
                inv = 1.0 / den
                zero = den == 0  # exactly at an undamped natural frequency: infinite, not NaN
                if zero.any():
                    inv[zero] = np.inf
                for a, b in ((0, 0), (0, 1), (1, 1)):
                    num = (nk[p, None, a, b] - nm[p, None, a, b] * w2) + 1j * (nc[p, None, a, b] * w1)
                    num *= inv
                    out[p, :, a, b] = num
                out[p, :, 1, 0] = out[p, :, 0, 1]
    else:
        for lo in range(0, q1.size, step):
            p = slice(lo, lo + step)
            ww = w[None, :, None, None]
            dyn = k - ww * ww * m[p, None] + 1j * ww * c
            rhs = np.broadcast_to(tt[p, None], dyn.shape[:-1] + (2,)).astype(complex)
            try:
                out[p] = t[p, None] @ np.linalg.solve(dyn, rhs)
            except np.linalg.LinAlgError:
                raise ConfigError(
                    "freq_hz: a frequency coincides with an undamped natural frequency "
                    "(the receptance is infinite there); add damping or move the grid"
                ) from None
    return out.reshape(shape + (f.size, 2, 2))
