"""The pose-dependent arm model as Stage 2 sees it: damped poles, tool-point residues and FRFs.

For the flexible-joint models of :mod:`scaralab.models.flexible_joint` at a pose
(q1, q2), with coordinates q, tip matrix T (the Jacobian: tool-point (x, y) =
T q) and D(s) = M s^2 + C s + K, the tool-point receptance is

    T D(s)^-1 T^T = sum_r  T psi_r psi_r^T T^T / (a_r (s - s_r)),   a_r = psi_r^T (2 s_r M + C) psi_r,

over the 2n state-space eigenvalues s_r with eigenvectors psi_r (exact for any
symmetric M, C, K).  The upper-half-plane terms give the model's poles and its
tool-point residues, compared with the LSFD residues of the measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.outputs.serialize import frozen_arrays

from scaralab.errors import ConfigError
from scaralab.models.registry import build_system, ModelOptions
from scaralab.vibration.tip_response import pose_tip_frf

__all__ = ["IDENTIFY_MODELS", "ModelModes", "model_modes", "model_tip_frf", "mode_mac", "pair_modes"]

#: the models Stage 2 can update
IDENTIFY_MODELS = ("flexible-joint", "flexible-joint-4dof")


@dataclass(frozen=True)
@frozen_arrays
class ModelModes:
    """Damped modes of the model at one pose.

    Attributes
    ----------
    freq_hz : ndarray, shape (m,)
        |s_r| / 2 pi [Hz], ascending (oscillatory modes only).
    damping_ratio : ndarray, shape (m,)
    poles : ndarray of complex, shape (m,)
        [1/s], Im > 0.
    tip_residues : ndarray of complex, shape (m, 2, 2)
        Receptance residues at the tool point [m/(N s)], [response x|y, force x|y].
    tip_shapes : ndarray of complex, shape (m, 2)
        T psi_r (tool-point mode shape, arbitrary scale).
    """

    freq_hz: np.ndarray
    damping_ratio: np.ndarray
    poles: np.ndarray
    tip_residues: np.ndarray
    tip_shapes: np.ndarray


def _check_model(model: str) -> None:
    if model not in IDENTIFY_MODELS:
        raise ConfigError(f"model: identification updates {' or '.join(IDENTIFY_MODELS)} (got {model!r})")


def model_modes(robot: Any, model: str, q1: float, q2: float) -> ModelModes:
    """Damped poles and tool-point residues of ``model`` for ``robot`` at the pose (q1, q2) [rad].

    Parameters
    ----------
    robot : Scara
    model : {"flexible-joint", "flexible-joint-4dof"}
    q1, q2 : float
        Joint angles of the pose [rad].

    Returns
    -------
    ModelModes
        The oscillatory modes, ascending |s|.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> r = Scara.paper().replace_path("joints.damping", (2.0, 1.0))
    >>> mm = model_modes(r, "flexible-joint", 0.0, np.pi / 2)
    >>> mm.freq_hz.round(4).tolist(), mm.tip_residues.shape
    ([3.8105, 9.9774], (2, 2, 2))
    """
    from scipy.linalg import eig  # local: heavy (scipy.linalg)

    _check_model(model)
    sys = build_system(robot, model, ModelOptions(q1=float(q1), q2=float(q2)))
    m, c, t = sys.mass_matrix, sys.damping_matrix, sys.tip_matrix
    a, _ = sys.state_space()
    lam, vec = eig(a)
    n = sys.n
    keep = lam.imag > 1e-9 * max(1.0, np.abs(lam).max())
    lam, psi = lam[keep], vec[:n, keep]
    order = np.argsort(np.abs(lam))
    lam, psi = lam[order], psi[:, order]
    ar = np.array([psi[:, r] @ ((2.0 * lam[r]) * m + c) @ psi[:, r] for r in range(lam.size)])
    tip = t @ psi  # (2, m)
    res = np.einsum("ir,jr->rij", tip, tip) / ar[:, None, None]
    w = np.abs(lam)
    return ModelModes(w / (2.0 * np.pi), -lam.real / w, lam, res, tip.T)


def model_tip_frf(robot: Any, model: str, q1: float, q2: float, freq_hz: Any, quantity: str) -> np.ndarray:
    """Tool-point FRF of the model, kind ``quantity``: (i w)^p T D(i w)^-1 T^T.

    Uses :func:`scaralab.vibration.tip_response.pose_tip_frf` (the batched tip receptance).

    Parameters
    ----------
    robot : Scara
    model : {"flexible-joint", "flexible-joint-4dof"}
    q1, q2 : float
        Pose [rad].
    freq_hz : array_like, shape (F,)
        [Hz], >= 0.
    quantity : {"receptance", "mobility", "accelerance"}

    Returns
    -------
    ndarray of complex, shape (F, 2, 2)
        [response x|y, force x|y] in [m/N], [m/(s N)] or [m/(s^2 N)].
    """
    from scaralab.vibration.identify.estimator import QUANTITY_POWER  # local: cycle with scaralab.vibration.identify

    _check_model(model)
    f = np.asarray(freq_hz, dtype=float)
    h = pose_tip_frf(robot, q1, q2, f, model)
    return h * ((2j * np.pi * f) ** QUANTITY_POWER[quantity])[:, None, None]


def mode_mac(a: Any, b: Any) -> float:
    """Complex MAC |a^H b|^2 / ((a^H a)(b^H b)) on the components where ``a`` is known (not NaN).

    NaN when fewer than two components are known (a one-component shape is always parallel).

    Parameters
    ----------
    a : array_like of complex, shape (k,)
        Measured shape (NaN: not measured).
    b : array_like of complex, shape (k,)
        Model shape.

    Returns
    -------
    float
        In [0, 1], or NaN.

    Examples
    --------
    >>> mode_mac([1.0, 2.0], [2.0, 4.0]), round(mode_mac([1.0, 0.0], [0.0, 1.0]), 6)
    (1.0, 0.0)
    """
    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    known = np.isfinite(a)
    if known.sum() < 2:
        return float("nan")
    a, b = a[known], b[known]
    den = np.vdot(a, a).real * np.vdot(b, b).real
    return float(abs(np.vdot(a, b)) ** 2 / den) if den > 0 else float("nan")


def pair_modes(meas_freq: Any, meas_shapes: Any, model_freq: Any, model_shapes: Any) -> list[tuple[int, int, float]]:
    """Pair measured with model modes: the assignment minimising sum (1 - MAC) + |ln(f_model / f_measured)|.

    MAC of the tool-point shapes (``mode_mac``; counted as 0.5 when undefined).

    Parameters
    ----------
    meas_freq : array_like, shape (m,)
        Measured natural frequencies [Hz].
    meas_shapes : array_like of complex, shape (m, 2)
        Measured tool-point shapes (NaN: not measured).
    model_freq : array_like, shape (n,)
        Model natural frequencies [Hz].
    model_shapes : array_like of complex, shape (n, 2)

    Returns
    -------
    list of (measured index, model index, MAC)
        One per measured mode when there are enough model modes.
    """
    from scipy.optimize import linear_sum_assignment  # local: heavy (scipy.optimize)

    fe, fm = np.asarray(meas_freq, float), np.asarray(model_freq, float)
    if fe.size == 0 or fm.size == 0:
        return []
    macs = np.array([[mode_mac(se, sm) for sm in model_shapes] for se in meas_shapes]).reshape(fe.size, fm.size)
    cost = (1.0 - np.where(np.isfinite(macs), macs, 0.5)) + np.abs(np.log(fm[None, :] / fe[:, None]))
    rows, cols = linear_sum_assignment(cost)
    return [(int(i), int(j), float(macs[i, j])) for i, j in zip(rows, cols)]
