"""The flexible-link arm reduced for the time domain: the bending model of the servo simulations.

The linear flexible-link analyses (:mod:`scaralab.models.flexible_link`) keep a converged Craig–Bampton
model; a time simulation needs fewer, slower bending coordinates.  :func:`time_model` projects the pose
model's bending coordinates on the few vectors the lowest modes need (:func:`project_bending`) and damps
them (:data:`BENDING_DAMPING_RATIO`); :func:`quasi_static_model` splits those vectors into dynamic ones and
quasi-static ones far above the servo band (:class:`BendingSplit`), which :func:`condensed_model` removes
from the state and :func:`series_compliance` (with :func:`series_spring`,
:func:`series_compliance_correction`) puts back as a compliance in series with the joint springs.  Used by
the plant models of :mod:`scaralab.control.plant`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaralab.models import flexible_joint as fj
from scaralab.models.flexible_link import (
    REFERENCE_Q2,
    FlexibleArmModel,
    frequencies_hz,
    frequency_change,
    pose_model,
    rigid_body_modes,
)
from scaralab.models.registry import ModelOptions

__all__ = [
    "TIME_MODEL_TOL",
    "BENDING_DAMPING_RATIO",
    "project_bending",
    "time_model",
    "QUASI_STATIC_RATIO",
    "LIGHT_DAMPING_RATIO",
    "QUASI_STATIC_TOL",
    "quasi_static_deflection_error",
    "series_compliance",
    "series_compliance_correction",
    "series_spring",
    "BendingSplit",
    "quasi_static_model",
    "condensed_model",
]


#: the lowest N frequencies of the time-simulation model are kept within this of the reduced model's
TIME_MODEL_TOL = 1e-2
#: modal damping ratio of the bending vectors of the time-simulation model (a stated default: welded, cast or
#: box-section aluminium arms measure 0.5-2 %; undamped beams would ring for ever and no move would settle)
BENDING_DAMPING_RATIO = 0.02


def project_bending(arm: FlexibleArmModel, basis: np.ndarray, q2_ref: float = 0.5 * math.pi) -> FlexibleArmModel:
    """The model with its bending coordinates b replaced by b = Ψ p (Ψ: the columns of ``basis``), joints kept.

    The columns are first made the Ritz modes of the bending block with the joints held, (Ψᵀ K_bb Ψ,
    Ψᵀ M_bb(q2_ref) Ψ), each scaled to a unit largest tool-point deflection (the coordinates in m).  The
    basis is body-fixed and pose-independent, so M(q2), K, the tip rows and the servo states transform
    once (a Rayleigh–Ritz reduction: frequencies from above).

    Parameters
    ----------
    arm : FlexibleArmModel
        A reduced (Craig–Bampton) or full model.
    basis : ndarray, shape (n - n_joint, r)
        Independent bending vectors.
    q2_ref : float
        Elbow angle [rad] of the mass matrix of the Ritz step.

    Returns
    -------
    FlexibleArmModel
        Coordinates: the joint ones, then ``bend1``, ``bend2``, ... [m].
    """
    from scipy.linalg import block_diag, eigh  # local: heavy (scipy.linalg)

    nj = arm.n_joint
    psi = np.asarray(basis, dtype=float)
    r = psi.shape[1]
    kb = psi.T @ arm.stiffness_matrix[nj:, nj:] @ psi
    mb = psi.T @ arm.mass_matrix(q2_ref)[nj:, nj:] @ psi
    _, w = eigh(0.5 * (kb + kb.T), 0.5 * (mb + mb.T))
    phi = psi @ w
    tipdef = np.abs(arm.local_tip_matrix(q2_ref)[..., nj:] @ phi).max(axis=0)
    phi = phi / np.where(tipdef > 1e-12 * np.abs(phi).max(axis=0), tipdef, np.abs(phi).max(axis=0))
    t = block_diag(np.eye(nj), phi)

    def tt(a: np.ndarray) -> np.ndarray:
        return t.T @ a @ t

    drawing = {
        nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t} for nm, d in arm.drawing.items()
    }
    names = tuple(arm.dof_names[:nj]) + tuple(f"bend{j + 1}" for j in range(r))
    units = tuple(arm.dof_units[:nj]) + ("m",) * r
    return replace(
        arm,
        dof_names=names,
        dof_units=units,
        mass_parts=np.stack([tt(a) for a in arm.mass_parts]),
        stiffness_matrix=tt(arm.stiffness_matrix),
        damping_matrix=tt(arm.damping_matrix),
        stiffness_parts={k: tt(v) for k, v in arm.stiffness_parts.items()},
        tip_rows=arm.tip_rows @ t,
        joint_torque_matrix=t.T @ arm.joint_torque_matrix,
        drawing=drawing,
        _cb_basis={},
        servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t),
    )


@functools.lru_cache(maxsize=16)
def time_model(robot: Any, z: float = 0.0) -> tuple[FlexibleArmModel, int, float]:
    """The flexible-link model of the time simulations: :func:`~scaralab.models.flexible_link.pose_model` (``flexible-link-4dof``) with its
    bending coordinates reduced to the few vectors the lowest modes need.

    The rule: the bending parts of the lowest N modes (N = joint and motor coordinates + 1 per bending
    direction, the converged ones) of the Craig–Bampton model at its reference elbow angles (0, 90,
    180 deg within the limits) are the candidate vectors; their r leading singular vectors (r = 1, 2,
    ...) are the basis of :func:`project_bending`, and the first r whose lowest N frequencies at
    those angles are within :data:`TIME_MODEL_TOL` (1 %) of the Craig–Bampton model's is kept (the
    joint and servo modes come out far closer, 1e-4 and better; the bending-dominated ones carry the
    error).  A few vectors instead of the mesh's interface and high modes keep the fastest pole, and
    so the explicit step of the servo simulation, near the bending modes that matter.  Each bending
    vector (a Ritz mode with the joints held) gets the modal damping ratio :data:`BENDING_DAMPING_RATIO`
    (2 %, a stated default: the linear flexible-link analyses keep the beams undamped unless a damping
    option is given).  Cached per (robot, z).

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m] (free length -z).

    Returns
    -------
    arm : FlexibleArmModel
        Coordinates (q1_link, q2_link, q1_motor, q2_motor, bend1, ...) (the reduced model itself if no
        beam bends).
    vectors : int
        Bending vectors kept.
    error : float
        Largest relative change of the lowest N frequencies against the Craig–Bampton model.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm, _ = pose_model(robot, "flexible-link-4dof", float(z))
    nj = arm.n_joint
    nb = arm.n - nj
    if nb == 0:
        return arm, 0, 0.0
    lo, hi = robot.limits.q2
    q2 = np.array([q for q in REFERENCE_Q2 if lo <= q <= hi] or [0.5 * (lo + hi)])
    nc = arm.n_check
    ref = frequencies_hz(arm, q2)[..., :nc]
    rigid = rigid_body_modes(arm)
    vecs = []
    for q in q2:
        _, v = eigh(arm.stiffness_matrix, arm.mass_matrix(q), subset_by_index=[0, min(nc, arm.n) - 1])
        vecs.append(v[nj:])
    v = np.hstack(vecs)
    norms = np.linalg.norm(v, axis=0)
    u, sv, _ = np.linalg.svd(v[:, norms > 0] / norms[norms > 0], full_matrices=False)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    for r in range(1, rank + 1):
        red = project_bending(arm, u[:, :r])
        err = frequency_change(frequencies_hz(red, q2)[..., :nc], ref, rigid) if red.n >= nc else math.inf
        if err < TIME_MODEL_TOL or r == rank:
            mb = np.diag(red.mass_matrix(0.5 * math.pi))[nj:]
            kb = np.diag(red.stiffness_matrix)[nj:]
            c = red.damping_matrix.copy()
            c[nj:, nj:] += np.diag(2.0 * BENDING_DAMPING_RATIO * np.sqrt(kb * mb))
            return replace(red, damping_matrix=c), r, float(err)
    raise AssertionError("unreachable")


# -- the quasi-static (residual-flexibility) treatment of stiff bending vectors ------------------------

#: a bending vector is quasi-static when its joints-free frequency is above this many times the highest
#: frequency of the link-side motion: its deflection then follows the accelerations with a relative error
#: of about (1/ratio)^2 = 1 % (the response of a 2 %-damped oscillator at a tenth of its frequency)
QUASI_STATIC_RATIO = 10.0
#: closed-loop modes damped below this ratio (1/sqrt 2: the ones with a resonance peak) set the highest
#: frequency of the link-side motion
LIGHT_DAMPING_RATIO = 1.0 / math.sqrt(2.0)


def quasi_static_deflection_error(r: float, zeta: float = BENDING_DAMPING_RATIO) -> float:
    """Relative error of the quasi-static response of a damped oscillator driven at r times its frequency.

    Parameters
    ----------
    r : float
        Frequency ratio f_motion / f_bending [-], 0 <= r < 1.
    zeta : float
        Modal damping ratio [-] (default :data:`BENDING_DAMPING_RATIO`).

    Returns
    -------
    float
        r sqrt(r^2 + 4 zeta^2) / |1 - r^2 + 2 i zeta r| [-], O(r^2).
    """
    return r * math.sqrt(r * r + 4 * zeta * zeta) / abs(complex(1.0 - r * r, 2.0 * zeta * r))


#: a quasi-static error estimate above this is flagged in the results.  Set on principle, not from
#: results: the deflection error of a vector exactly at the cut (ratio :data:`QUASI_STATIC_RATIO`, 2 % damping),
#: 1.1 %; the mode shift of the series-compliance model is of the same order, O(r^2)
QUASI_STATIC_TOL = quasi_static_deflection_error(1.0 / QUASI_STATIC_RATIO)
_SPLIT_POSES = 7  # elbow angles over the limits where the servo band and the bending frequencies are taken


@dataclass(frozen=True)
class BendingSplit:
    """Which bending vectors of the time model are integrated (dynamic) and which are quasi-static.

    Attributes
    ----------
    n_dynamic, n_quasi_static : int
        Bending vectors in the state, and evaluated from the accelerations.
    ratio : float
        The cut: quasi-static above ``ratio`` x ``motion_hz`` (:data:`QUASI_STATIC_RATIO`).
    vector_hz : tuple of float
        Joints-free frequencies of the bending modes, each the lowest over the poses [Hz], ascending (the
        dynamic ones first; the plant's vectors themselves when the split is partial).
    servo_hz : float
        Highest natural frequency of the lightly damped closed-loop modes of the servo-driven
        flexible-joint arm over the poses [Hz].
    motion_hz : float
        The link-side motion's highest frequency: ``servo_hz`` or the highest dynamic bending vector's [Hz].
    deflection_error : float
        Relative error of the quasi-static deflection at ``motion_hz`` (the lowest quasi-static frequency).
    mode_shift : float
        Largest relative change of the quasi-static model's linearised undamped frequencies (the condensed
        model with the series compliance of the quasi-static vectors in the joint springs,
        :func:`series_compliance_correction`) against the model with every vector dynamic, over the poses.
    tolerance : float
        :data:`QUASI_STATIC_TOL`.
    """

    n_dynamic: int
    n_quasi_static: int
    ratio: float = QUASI_STATIC_RATIO
    vector_hz: tuple = ()
    servo_hz: float = 0.0
    motion_hz: float = 0.0
    deflection_error: float = 0.0
    mode_shift: float = 0.0
    tolerance: float = QUASI_STATIC_TOL

    @property
    def error(self) -> float:
        """The quasi-static error estimate: the larger of ``deflection_error`` and ``mode_shift``."""
        return max(self.deflection_error, self.mode_shift)

    @property
    def valid(self) -> bool:
        """True when the error estimate is within the tolerance (always with no quasi-static vector)."""
        return self.n_quasi_static == 0 or self.error <= self.tolerance

    def text(self) -> str:
        """One line: the vectors dynamic and quasi-static, the cut and the error estimate (flagged if over)."""
        n = self.n_dynamic + self.n_quasi_static
        out = f"{n} bending vectors: {self.n_dynamic} dynamic, {self.n_quasi_static} quasi-static"
        if self.n_quasi_static:
            out += (
                f" (joints-free >= {min(self.vector_hz[self.n_dynamic :]):.4g} Hz, above {self.ratio:g} x "
                f"{self.motion_hz:.4g} Hz; error estimate {100 * self.error:.2g} %"
            )
            out += ")" if self.valid else f", OVER the {100 * self.tolerance:.2g} % tolerance)"
        return out

    def to_dict(self) -> dict:
        """JSON-ready (unit-suffixed keys)."""
        return {
            "bending_vectors_dynamic": self.n_dynamic,
            "bending_vectors_quasi_static": self.n_quasi_static,
            "quasi_static_ratio": self.ratio,
            "bending_vector_frequencies_hz": list(self.vector_hz),
            "servo_band_hz": self.servo_hz,
            "motion_band_hz": self.motion_hz,
            "quasi_static_deflection_error": self.deflection_error,
            "quasi_static_mode_shift": self.mode_shift,
            "quasi_static_tolerance": self.tolerance,
            "quasi_static_valid": self.valid,
        }


def _transform_bending(arm: FlexibleArmModel, phi: np.ndarray) -> FlexibleArmModel:
    """The model in the bending basis b = Φ p (joints kept), damping and servo states transformed."""
    from scipy.linalg import block_diag  # local: heavy (scipy.linalg)

    nj = arm.n_joint
    t = block_diag(np.eye(nj), phi)

    def tt(a: np.ndarray) -> np.ndarray:
        return t.T @ a @ t

    drawing = {
        nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t} for nm, d in arm.drawing.items()
    }
    names = tuple(arm.dof_names[:nj]) + tuple(f"bend{j + 1}" for j in range(phi.shape[1]))
    return replace(
        arm,
        dof_names=names,
        dof_units=tuple(arm.dof_units[:nj]) + ("m",) * phi.shape[1],
        mass_parts=np.stack([tt(a) for a in arm.mass_parts]),
        stiffness_matrix=tt(arm.stiffness_matrix),
        damping_matrix=tt(arm.damping_matrix),
        stiffness_parts={k: tt(v) for k, v in arm.stiffness_parts.items()},
        tip_rows=arm.tip_rows @ t,
        joint_torque_matrix=t.T @ arm.joint_torque_matrix,
        drawing=drawing,
        _cb_basis={},
        servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t),
    )


def _free_mass(m: np.ndarray, nj: int) -> np.ndarray:
    """The bending block's mass with the joint coordinates free (Schur complement), shape (..., nb, nb)."""
    mjj, mjb, mbb = m[..., :nj, :nj], m[..., :nj, nj:], m[..., nj:, nj:]
    return mbb - np.swapaxes(mjb, -1, -2) @ np.linalg.solve(mjj, mjb)


def condensed_model(arm: FlexibleArmModel, n_dynamic: int) -> FlexibleArmModel:
    """The model of the motion: the joint coordinates and the first ``n_dynamic`` bending vectors.

    The quasi-static vectors leave the coordinates (their deflection is an output, evaluated from the
    accelerations; to leading order they do not act back on the motion).

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (dynamic vectors first).
    n_dynamic : int
        Bending vectors kept.

    Returns
    -------
    FlexibleArmModel
        Coordinates (joint ones, bend1 .. bend<n_dynamic>).
    """
    keep = arm.n_joint + int(n_dynamic)
    if keep == arm.n:
        return arm
    t = np.eye(arm.n)[:, :keep]
    sl = slice(0, keep)
    drawing = {
        nm: {"x": d["x"], "axial": d["axial"][..., sl], "transverse": d["transverse"][..., sl]}
        for nm, d in arm.drawing.items()
    }
    return replace(
        arm,
        dof_names=arm.dof_names[:keep],
        dof_units=arm.dof_units[:keep],
        mass_parts=arm.mass_parts[:, sl, sl],
        stiffness_matrix=arm.stiffness_matrix[sl, sl],
        damping_matrix=arm.damping_matrix[sl, sl],
        stiffness_parts={k: v[sl, sl] for k, v in arm.stiffness_parts.items()},
        tip_rows=arm.tip_rows[..., sl],
        joint_torque_matrix=arm.joint_torque_matrix[sl],
        drawing=drawing,
        _cb_basis={},
        servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t),
    )


def series_compliance(arm: FlexibleArmModel, n_dynamic: int, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """The inertia-relief compliance of the quasi-static bending vectors, in series with the joint springs.

    With x = (q, η_d) the link and dynamic bending coordinates and η_s the quasi-static ones, A =
    M_xx⁻¹ M_xs (the joints-and-dynamic-vectors-free shapes of the η_s, (−A φ, φ)).  The coordinates of
    the motion are y = x + A η_s; eliminating x'' from the η_s rows and dropping the η_s'' term (the
    joints-free modal inertia, O(r^2)) gives η_s = −K_ss⁻¹ (Aᵀ B f + ...), so the hub angles are
    q = y_q + G f + ..., G = A_q K_ss⁻¹ A_qᵀ (docs/models.md, "quasi-static").

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (dynamic vectors first; link, motor, then bending coordinates).
    n_dynamic : int
        Dynamic bending vectors.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.

    Returns
    -------
    a : ndarray, shape q2.shape + (2 + n_dynamic, nq)
        A = M_xx⁻¹ M_xs [rad/m for the link rows, - for the bending rows].
    g : ndarray [rad/(N m)], shape q2.shape + (2, 2)
        G, symmetric positive semi-definite.
    """
    nd = int(n_dynamic)
    keep = np.r_[0:2, arm.n_joint : arm.n_joint + nd]
    s = np.r_[arm.n_joint + nd : arm.n]
    m = arm.mass_matrix(q2)
    a = np.linalg.solve(m[..., keep[:, None], keep], m[..., keep[:, None], s])
    kinv = np.linalg.inv(arm.stiffness_matrix[np.ix_(s, s)])
    aq = a[..., :2, :]
    return a, aq @ kinv @ np.swapaxes(aq, -1, -2)


def series_spring(k: np.ndarray, d: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint spring and damper K, D in series with the compliance G: K_eff = (I + K G)⁻¹ K and
    D_eff = (I + K G)⁻¹ D (I + G K)⁻¹ (the impedance (I + (K + D s) G)⁻¹ (K + D s) to first order in D).

    Parameters
    ----------
    k, d : ndarray, shape (..., 2, 2)
        Joint stiffness [N m/rad] and damping [N m s/rad] (diagonal).
    g : ndarray [rad/(N m)], shape (..., 2, 2)
        :func:`series_compliance`'s G.

    Returns
    -------
    k_eff, d_eff : ndarray, shape (..., 2, 2)
        [N m/rad], [N m s/rad], symmetric.
    """
    eye = np.eye(2)
    p = np.linalg.inv(eye + k @ g)
    return p @ k, p @ d @ np.swapaxes(p, -1, -2)


def series_compliance_correction(arm: FlexibleArmModel, n_dynamic: int, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """ΔK, ΔC of the condensed model (:func:`condensed_model`) for the series compliance at the poses.

    The joint spring block [[K, −K], [−K, K]] on (q, θm) becomes [[K_eff, −K_eff], [−K_eff, K_eff]]
    (:func:`series_spring`), likewise the damper; the linearisation at rest of the quasi-static plant.

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (a 4-DOF model: link and motor coordinates).
    n_dynamic : int
        Dynamic bending vectors.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.

    Returns
    -------
    dk, dc : ndarray, shape q2.shape + (4 + n_dynamic, 4 + n_dynamic)
        [N m/rad], [N m s/rad] to add to the condensed model's stiffness and damping.
    """
    nd = int(n_dynamic)
    keep = arm.n_joint + nd
    kj = arm.stiffness_parts["joint_torsion"][:2, :2]
    dj = arm.damping_matrix[:2, :2]
    _, g = series_compliance(arm, nd, q2)
    ke, de = series_spring(kj, dj, g)
    out = []
    for eff, base in ((ke, kj), (de, dj)):
        delta = eff - base
        blk = np.zeros(delta.shape[:-2] + (keep, keep))
        blk[..., :2, :2] = delta
        blk[..., 2:4, 2:4] = delta
        blk[..., :2, 2:4] = -delta
        blk[..., 2:4, :2] = -delta
        out.append(blk)
    return out[0], out[1]


def _servo_band_hz(robot: Any, q2: np.ndarray) -> float:
    """Highest natural frequency of the lightly damped closed-loop modes of the flexible-joint servo arm [Hz]."""
    top = 0.0
    for q in q2:
        a, _ = fj.flexible_joint_4dof_system(robot, ModelOptions(q1=0.0, q2=float(q))).state_space()
        lam = np.linalg.eigvals(a)
        wn = np.abs(lam)
        light = (lam.imag > 0) & (-lam.real < LIGHT_DAMPING_RATIO * wn)
        if light.any():
            top = max(top, float(wn[light].max()))
    return top / (2.0 * math.pi)


@functools.lru_cache(maxsize=16)
def quasi_static_model(
    robot: Any, z: float = 0.0, ratio: float = QUASI_STATIC_RATIO
) -> tuple[FlexibleArmModel, BendingSplit]:
    """The time model with its bending vectors split into dynamic and quasi-static ones.

    Each bending vector's frequency is taken with the joints *free* (the bending block's mass with the
    joint coordinates condensed out, the Schur complement M_bb - M_bj M_jj^-1 M_jb; the joint springs and
    the rotors left out): the joint springs are far softer than the beams, so at bending frequencies the
    hubs swing freely and the arm's bending modes sit there (scara-600 with EI 1e5 / 5e4 N m^2: 1646 and
    2239 Hz joints free, 1661 and 2306 Hz in the full model, but 101 and 260 Hz with the joints held).
    The link-side motion's highest frequency is the highest natural frequency of the servo-driven
    flexible-joint arm's lightly damped closed-loop modes (damping ratio below
    :data:`LIGHT_DAMPING_RATIO`) over :data:`_SPLIT_POSES` elbow angles within the limits, raised by each
    dynamic vector.  Walking up the vectors (lowest joints-free frequency over the poses first), one
    above ``ratio`` times that frequency and all above it are quasi-static.  If some but not all are,
    the bending basis is first made the joints-free modes at q2 = 90 deg (each with a unit largest tool
    deflection), so the split is one of modes; otherwise the time model's vectors are kept as they are.

    Error estimates (docs/models.md): the quasi-static deflection of a 2 %-damped vector of frequency f
    driven at f_m has the relative error r sqrt(r^2 + 4 zeta^2) / |1 - r^2 + 2 i zeta r|, r = f_m / f,
    O(r^2); leaving the vectors out of the motion shifts the undamped frequencies of the model by
    ``mode_shift`` (computed over the poses).

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m] (free length -z).
    ratio : float
        The cut (default :data:`QUASI_STATIC_RATIO`).

    Returns
    -------
    arm : FlexibleArmModel
        All bending vectors, the dynamic ones first (:func:`time_model`'s own model when none, or all,
        are quasi-static).
    split : BendingSplit
        The counts, frequencies and error estimates.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm, _, _ = time_model(robot, float(z))
    nj = arm.n_joint
    nb = arm.n - nj
    if nb == 0:
        return arm, BendingSplit(0, 0, float(ratio))
    lo, hi = robot.limits.q2
    q2 = np.linspace(lo, hi, _SPLIT_POSES)
    servo = _servo_band_hz(robot, q2)
    kbb = arm.stiffness_matrix[nj:, nj:]
    mf = _free_mass(arm.mass_matrix(q2), nj)  # (P, nb, nb)
    _, phi = eigh(kbb, _free_mass(arm.mass_matrix(0.5 * math.pi), nj))
    kd = np.einsum("ij,ik,kj->j", phi, kbb, phi)
    md = np.einsum("ij,pik,kj->pj", phi, mf, phi)
    f_lo = np.sqrt(kd / md.max(axis=0)) / (2.0 * math.pi)
    f_hi = np.sqrt(kd / md.min(axis=0)) / (2.0 * math.pi)
    order = np.argsort(f_lo)
    motion, nd = servo, 0
    for j in order:
        if f_lo[j] > ratio * motion:
            break
        nd += 1
        motion = max(motion, float(f_hi[j]))
    nq = nb - nd
    if 0 < nd < nb:
        phi = phi[:, order]
        tip = np.abs(arm.local_tip_matrix(0.5 * math.pi)[..., nj:] @ phi).max(axis=0)
        phi = phi / np.where(tip > 1e-12 * np.abs(phi).max(axis=0), tip, np.abs(phi).max(axis=0))
        arm = _transform_bending(arm, phi)
        vec_hz = tuple(float(v) for v in f_lo[order])
    else:
        vec_hz = tuple(float(v) for v in np.sort(f_lo))
    if nq == 0:
        return arm, BendingSplit(nd, 0, float(ratio), vec_hz, servo, motion)
    # the quasi-static block's lowest joints-free frequency over the poses, and the deflection error there
    ks = arm.stiffness_matrix[nj + nd :, nj + nd :]
    ms = _free_mass(arm.mass_matrix(q2), nj)[:, nd:, nd:]
    f_qs = min(math.sqrt(eigh(ks, m, eigvals_only=True)[0]) for m in ms) / (2.0 * math.pi)
    defl = quasi_static_deflection_error(motion / f_qs)
    keep = nj + nd
    full = frequencies_hz(arm, q2)[:, :keep]
    cond = condensed_model(arm, nd)
    dk, _ = series_compliance_correction(arm, nd, q2)
    dyn = np.array(
        [frequencies_hz(replace(cond, stiffness_matrix=cond.stiffness_matrix + d), q)[:keep] for q, d in zip(q2, dk)]
    )
    shift = float(np.abs(dyn / full - 1.0).max())
    return arm, BendingSplit(nd, nq, float(ratio), vec_hz, servo, motion, float(defl), shift)
