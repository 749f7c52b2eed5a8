"""Stage 1 for one pose: stability diagram, pole choice, residues, tool-point shapes."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from scaralab.outputs.serialize import frozen_arrays

from scaralab.vibration.identify.estimator import (
    DEFAULT_MAX_ORDER,
    StabilityDiagram,
    lscf_poles,
    lsfd_residues,
    pole_frequency_damping,
    select_poles,
)
from scaralab.outputs.plottable import Plottable

__all__ = ["PoseModes", "identify_pose", "residue_matrix", "tip_shape_from_residues"]

_INDEX = {"x": 0, "y": 1}


def residue_matrix(pairs: Sequence[str], residues: np.ndarray) -> np.ndarray:
    """The 2x2 tool-point residue matrix of each mode from the measured pairs, NaN where unmeasured.

    A missing cross term is filled from its reciprocal (H_xy = H_yx); two measured
    reciprocal terms are averaged.

    Parameters
    ----------
    pairs : sequence of str
        ``"xy"`` = response x per force y, one per FRF.
    residues : ndarray of complex, shape (n_frf, m)

    Returns
    -------
    ndarray of complex, shape (m, 2, 2)
    """
    m = residues.shape[1]
    out = np.full((m, 2, 2), np.nan + 0j)
    count = np.zeros((2, 2))
    acc = np.zeros((m, 2, 2), complex)
    for o, p in enumerate(pairs):
        i, j = _INDEX[p[0]], _INDEX[p[1]]
        acc[:, i, j] += residues[o]
        count[i, j] += 1
    for i in range(2):
        for j in range(2):
            if count[i, j]:
                out[:, i, j] = acc[:, i, j] / count[i, j]
    for i, j in ((0, 1), (1, 0)):
        if count[i, j] and count[j, i]:
            out[:, i, j] = out[:, j, i] = 0.5 * (out[:, i, j] + out[:, j, i])
        elif count[i, j]:
            out[:, j, i] = out[:, i, j]
    return out


def tip_shape_from_residues(rmat: np.ndarray) -> np.ndarray:
    """Tool-point shape of each mode, shape (m, 2): the residue column of the larger driving point.

    Column j of the residue matrix T psi psi^T T^T / a is T psi times a number; NaN
    entries stay NaN (unmeasured components).

    Parameters
    ----------
    rmat : ndarray of complex, shape (m, 2, 2)
        From :func:`residue_matrix`.

    Returns
    -------
    ndarray of complex, shape (m, 2)
    """
    out = np.full(rmat.shape[:2], np.nan + 0j)
    for r in range(rmat.shape[0]):
        diag = np.array(
            [
                abs(rmat[r, 0, 0]) if np.isfinite(rmat[r, 0, 0]) else -1.0,
                abs(rmat[r, 1, 1]) if np.isfinite(rmat[r, 1, 1]) else -1.0,
            ]
        )
        j = int(np.argmax(diag)) if diag.max() >= 0 else int(np.argmax(np.isfinite(rmat[r]).sum(axis=0)))
        out[r] = rmat[r, :, j]
    return out


@dataclass(frozen=True)
@frozen_arrays
class PoseModes(Plottable):
    """Modal parameters identified at one pose (Stage 1).

    Attributes
    ----------
    label : str
    q1, q2 : float
        Pose [rad].
    freq_hz, damping_ratio : ndarray, shape (m,)
        Natural frequency |s| / 2 pi [Hz] and damping ratio of each chosen pole
        (corrected for an exponential window).
    poles : ndarray of complex, shape (m,)
        [1/s].
    support : ndarray of int, shape (m,)
        Orders of the stability diagram behind each pole.
    pairs : tuple of str
        The FRFs (``"xy"`` = response x per force y).
    quantity : str
    residues : ndarray of complex, shape (n_frf, m)
        LSFD receptance residues [m/(N s)].
    residue_matrix : ndarray of complex, shape (m, 2, 2)
    tip_shapes : ndarray of complex, shape (m, 2)
    freq_axis_hz : ndarray, shape (F,)
    measured : ndarray of complex, shape (n_frf, F)
    synthesised : ndarray of complex, shape (n_frf, F)
        The LSFD reconstruction.
    diagram : StabilityDiagram
    rule : str
    coherence : ndarray, shape (n_frf, F)
        Coherence of each FRF (1 where the FRF has none): the weights of the FRF objective.
    """

    label: str
    q1: float
    q2: float
    freq_hz: np.ndarray
    damping_ratio: np.ndarray
    poles: np.ndarray
    support: np.ndarray
    pairs: tuple
    quantity: str
    residues: np.ndarray
    residue_matrix: np.ndarray
    tip_shapes: np.ndarray
    freq_axis_hz: np.ndarray
    measured: np.ndarray
    synthesised: np.ndarray
    diagram: StabilityDiagram
    rule: str
    coherence: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        """Number of chosen modes."""
        return int(self.freq_hz.size)

    def to_dict(self) -> dict:
        """JSON-ready modal parameters (residues as [re, im])."""
        return {
            "label": self.label,
            "q1_deg": math.degrees(self.q1),
            "q2_deg": math.degrees(self.q2),
            "quantity": self.quantity,
            "frfs": list(self.pairs),
            "modes": [
                {
                    "frequency_hz": float(f),
                    "damping_ratio": float(z),
                    "support_orders": int(s),
                    "residues_m_n_s": {
                        p: [float(self.residues[o, r].real), float(self.residues[o, r].imag)]
                        for o, p in enumerate(self.pairs)
                    },
                }
                for r, (f, z, s) in enumerate(zip(self.freq_hz, self.damping_ratio, self.support))
            ],
            "pole_selection": self.rule,
        }


def identify_pose(pose: Any, manual_hz: Sequence[float] | None = None, max_order: int = DEFAULT_MAX_ORDER) -> PoseModes:
    """Stage 1 at one pose: LSCF stability diagram, pole choice, LSFD residues.

    Parameters
    ----------
    pose : PoseMeasurement
    manual_hz : sequence of float, optional
        Frequencies chosen by hand [Hz]; default the pose's ``poles_hz``, else the automatic rule.
    max_order : int
        Highest LSCF order.

    Returns
    -------
    PoseModes
        Possibly with no modes; Stage 2 checks there are enough.
    """
    f = pose.freq_hz
    if f[0] == 0:
        pose = pose.band(f[1], f[-1])
        f = pose.freq_hz
    h = pose.matrix()
    diagram = lscf_poles(f, h, max_order=max_order, label=pose.label)
    chosen = select_poles(diagram, manual_hz if manual_hz is not None else pose.poles_hz)
    decay = pose.window_decay_1_s
    pairs = tuple(r.pair for r in pose.frfs)
    if chosen.freq_hz.size:
        res = lsfd_residues(f, h, chosen.poles, pose.quantity)
        residues, fitted = res.residues, res.fitted
    else:
        residues, fitted = np.zeros((h.shape[0], 0), complex), np.zeros_like(h)
    poles = chosen.poles + decay  # undo the exponential window: every pole moved left by 1/tau
    fz, zz = pole_frequency_damping(poles)
    rmat = residue_matrix(pairs, residues)
    rule = chosen.rule + (f"; poles moved right by the exponential window's 1/tau = {decay:.4g} 1/s" if decay else "")
    coherence = np.stack([np.ones(f.size) if r.coherence is None else r.coherence for r in pose.frfs])
    return PoseModes(
        pose.label,
        pose.q1,
        pose.q2,
        fz,
        zz,
        poles,
        chosen.support,
        pairs,
        pose.quantity,
        residues,
        rmat,
        tip_shape_from_residues(rmat),
        f,
        h,
        fitted,
        diagram,
        rule,
        coherence,
    )
