"""Mesh convergence and the converged models of the flexible-link arm.

:func:`converged_elements` doubles the elements per beam until the lowest N frequencies settle
(:data:`CONVERGENCE_TOL`); rigid-body modes (:func:`rigid_body_modes`) take no part.  The frequencies
come from :func:`frequencies_hz`, which deflates the rigid-body modes and inverts the pencil so the low
frequencies of a fine mesh keep their full relative precision.  :func:`converged_model` is the converged
mesh, :func:`reduced_converged_model` its smallest Craig–Bampton model within the tolerance, and
:func:`reduction_convergence` the reduced models converging to the full one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.flexible_link.beam import FlexibleArmModel, build_model
from scaralab.outputs.serialize import frozen_arrays
from scaralab.outputs.plottable import Plottable

__all__ = [
    "CONVERGENCE_TOL",
    "START_ELEMENTS",
    "MAX_ELEMENTS",
    "frequencies_hz",
    "frequency_change",
    "ConvergenceRecord",
    "converged_elements",
    "rigid_body_modes",
    "converged_model",
    "reduced_converged_model",
    "ReductionStudy",
    "reduction_convergence",
]

CONVERGENCE_TOL = 1.0e-4  # relative change of the lowest N frequencies between meshes
START_ELEMENTS = 2  # per flexible beam; doubled (always even: a node at mid-length)
MAX_ELEMENTS = 128


def frequencies_hz(arm: FlexibleArmModel, q2: Any) -> np.ndarray:
    """Ascending frequencies [Hz] at q2, shape q2.shape + (n,), the lowest ones to full relative precision.

    A fine mesh spreads the eigenvalues over 1e12 and more, and the usual route
    (Cholesky of M) resolves each only to eps * lambda_max.  With K positive definite
    the inverted pencil M phi = mu K phi (mu = 1/lambda, Cholesky of K) resolves the
    largest mu, i.e. the lowest frequencies, to eps * mu_max: full relative precision
    where it matters.  A singular K (free motors) has r rigid-body modes R (the null
    space of K, :func:`rigid_body_modes`) at zero frequency; its elastic modes are
    M-orthogonal to them, so they span the complement T of span(M R), and the pencil
    (T^T K T, T^T M T) -- positive definite stiffness, exactly the elastic spectrum --
    takes the inverted route too.  (The Cholesky-of-M route loses the low frequencies
    of a fine free mesh altogether: on the free 800 mm arm it moved the first elastic
    mode from 77 Hz to 18 Hz between meshes.)

    Parameters
    ----------
    arm : FlexibleArmModel
        Any mesh, full or reduced.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.

    Returns
    -------
    ndarray, shape q2.shape + (n,)
        Natural frequencies [Hz], ascending; the r rigid-body modes first, as exact zeros.

    Examples
    --------
    >>> from scaralab.robot import load_preset
    >>> arm = build_model(load_preset("scara-600").replace_path("link2.bending_stiffness", 2e4), "flexible-link", 2)
    >>> f = frequencies_hz(arm, [0.0, 1.0])
    >>> f.shape == (2, arm.n) and bool((f[:, 1:] >= f[:, :-1]).all())
    True
    """
    m = arm.mass_matrix(q2)
    k = np.asarray(arm.stiffness_matrix)
    null = _null_space(k)
    r = null.shape[-1]
    if r:
        q, _ = np.linalg.qr(np.broadcast_to(m @ null, m.shape[:-1] + (r,)), mode="complete")
        t = q[..., r:]
        tt = np.swapaxes(t, -1, -2)
        k, m = tt @ k @ t, tt @ m @ t
        k = 0.5 * (k + np.swapaxes(k, -1, -2))
    linv = np.linalg.inv(np.linalg.cholesky(k))
    a = linv @ m @ np.swapaxes(linv, -1, -2)
    mu = np.linalg.eigvalsh(0.5 * (a + np.swapaxes(a, -1, -2)))[..., ::-1]
    f = np.sqrt(1.0 / np.maximum(mu, 1e-300)) / (2.0 * np.pi)
    return np.concatenate([np.zeros(f.shape[:-1] + (r,)), f], axis=-1) if r else f


def _null_space(k: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of the symmetric stiffness ``k``, shape (n, r).

    The rank decision is numpy's ``matrix_rank`` tolerance, sigma_max n eps.
    """
    w, v = np.linalg.eigh(k)
    tol = np.abs(w).max(initial=0.0) * k.shape[-1] * np.finfo(float).eps
    return v[:, np.abs(w) <= tol]


@dataclass(frozen=True)
@frozen_arrays
class ConvergenceRecord:
    """How the mesh and the reduced model were chosen.

    Attributes
    ----------
    n_elements : tuple of int
        The meshes tried (elements per flexible beam); the last one is kept.
    frequencies_hz : tuple of ndarray
        The lowest N frequencies of each mesh (at each reference pose, shape (P, N)).
    change : tuple of float
        Largest relative change of those frequencies from the previous mesh.
    converged : bool
        Whether the last change is below ``tolerance``.
    tolerance : float
    n_check : int
        N.
    cb_modes : int or None
        Fixed-interface modes per beam of the Craig–Bampton model kept (None: not reduced).
    reduction_error : float or None
        Largest relative difference of its lowest N frequencies from the full mesh's.
    """

    n_elements: tuple[int, ...]
    frequencies_hz: tuple[np.ndarray, ...]
    change: tuple[float, ...]
    converged: bool
    tolerance: float
    n_check: int
    cb_modes: int | None = None
    reduction_error: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready data."""
        rule = (
            f"elements per beam doubled from {START_ELEMENTS} until the lowest {self.n_check} frequencies change "
            f"by < {self.tolerance:g} (relative)"
        )
        if self.cb_modes is not None:
            rule += (
                f"; then the fewest Craig-Bampton modes per beam whose lowest {self.n_check} frequencies are "
                f"within {self.tolerance:g} of that mesh's"
            )
        return {
            "n_elements": list(self.n_elements),
            "max_relative_change": list(self.change),
            "converged": self.converged,
            "tolerance": self.tolerance,
            "converged_modes": self.n_check,
            "cb_modes_per_beam": self.cb_modes,
            "reduction_max_relative_error": self.reduction_error,
            "rule": rule,
        }


def converged_elements(
    robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0, tol: float = CONVERGENCE_TOL
) -> ConvergenceRecord:
    """The element count per beam by the convergence rule (module docstring), at elbow angle(s) ``q2`` [rad].

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the frequencies must converge (every one of them).
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).
    tol : float
        Relative frequency tolerance: the largest relative change of the lowest N frequencies
        between two successive meshes (default :data:`CONVERGENCE_TOL`).

    Returns
    -------
    ConvergenceRecord
        The meshes tried, their lowest N frequencies and changes; the last mesh is the converged one
        (``(0,)`` if no beam is flexible).

    Raises
    ------
    ConfigError
        If :data:`MAX_ELEMENTS` does not reach the tolerance (not expected for Hermite elements).
    """
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    n_el = START_ELEMENTS
    arm = build_model(robot, model, n_el, z)
    if arm.n_elements == 0:
        f = frequencies_hz(arm, q2)
        return ConvergenceRecord((0,), (f,), (0.0,), True, tol, arm.n)
    nc = arm.n_check
    rigid = rigid_body_modes(arm)
    prev = frequencies_hz(arm, q2)[..., :nc]
    tried, freqs, changes = [n_el], [prev], [math.inf]
    while n_el < MAX_ELEMENTS:
        n_el *= 2
        f = frequencies_hz(build_model(robot, model, n_el, z), q2)[..., :nc]
        ch = frequency_change(f, prev, rigid)
        tried.append(n_el)
        freqs.append(f)
        changes.append(ch)
        if ch < tol:
            return ConvergenceRecord(tuple(tried), tuple(freqs), tuple(changes), True, tol, nc)
        prev = f
    raise ConfigError(
        f"n_elements: {MAX_ELEMENTS} elements per beam do not converge the lowest {nc} frequencies "
        f"to {tol:g} (last change {changes[-1]:.3g}); check the beam data"
    )


def rigid_body_modes(arm: FlexibleArmModel) -> int:
    """The number of rigid-body (zero-frequency) modes of ``arm``: the nullity of its stiffness matrix.

    A free coordinate (a motor without servo, ``drives.kp = 0``) lets the arm turn about its joint
    without strain.  Such a mode's frequency is zero, and its relative change between two meshes
    would measure rounding, not the mesh: the convergence rule leaves it out.  The rank decision is
    numpy's ``matrix_rank`` tolerance (sigma_max n eps); the count does not depend on the mesh,
    since the beams are clamped at their roots.

    Parameters
    ----------
    arm : FlexibleArmModel
        Any mesh (the count is the same for every mesh of one robot and model).

    Returns
    -------
    int
        Zero-frequency modes, 0 <= r <= arm.n.

    Examples
    --------
    >>> from scaralab.robot import load_preset
    >>> rigid_body_modes(build_model(load_preset("scara-600").replace_path("link2.bending_stiffness", 2e4),
    ...                              "flexible-link", 2))
    0
    """
    return int(_null_space(np.asarray(arm.stiffness_matrix)).shape[-1])


def frequency_change(f: np.ndarray, ref: np.ndarray, rigid: int = 0) -> float:
    """Largest relative change of the elastic frequencies ``f`` from ``ref`` [Hz], shape (..., N).

    The lowest ``rigid`` frequencies are rigid-body modes (:func:`rigid_body_modes`) and take no part.

    Parameters
    ----------
    f, ref : ndarray [Hz], shape (..., N)
        The frequencies compared and the reference ones, broadcast together.
    rigid : int, optional
        Rigid-body modes leading each row (left out).

    Returns
    -------
    float
        max |f - ref| / |ref| over the elastic frequencies (0 if there are none); a reference below
        1e-9 of the largest counts as 1e-9 of the largest.

    Examples
    --------
    >>> frequency_change(np.array([0.0, 10.1, 20.0]), np.array([0.0, 10.0, 20.0]), rigid=1)  # doctest: +ELLIPSIS
    0.0099...
    """
    f, ref = f[..., rigid:], ref[..., rigid:]
    if ref.size == 0:
        return 0.0
    scale = np.maximum(np.abs(ref), 1e-9 * np.abs(ref).max())
    return float(np.max(np.abs(f - ref) / scale))


def converged_model(
    robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0
) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The full finite-element model on the converged mesh at elbow angle(s) ``q2`` [rad], with its record.

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the mesh must converge.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The full (unreduced) model on the converged mesh.
    record : ConvergenceRecord
        From :func:`converged_elements`.
    """
    rec = converged_elements(robot, model, q2, z)
    return build_model(robot, model, max(rec.n_elements[-1], START_ELEMENTS), z), rec


_CB_CANDIDATES = (0, 1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)


def reduced_converged_model(
    robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0
) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The Craig–Bampton model of the converged mesh with the fewest modes per beam that keep its lowest
    N frequencies within :data:`CONVERGENCE_TOL`, at elbow angle(s) ``q2`` [rad].

    This is the model :func:`flexible_link_system` returns: few coordinates (fast pose maps) and no
    spurious high mesh modes (a narrow spectrum, so the low frequencies keep their precision).

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the mesh and the reduction must converge.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The Craig–Bampton reduced model (the full model if no beam is flexible).
    record : ConvergenceRecord
        The mesh record with ``cb_modes`` and ``reduction_error`` filled in.
    """
    full, rec = converged_model(robot, model, q2, z)
    if full.n_elements == 0:
        return full, rec
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    nc = rec.n_check
    ref = frequencies_hz(full, q2)[..., :nc]
    rigid = rigid_body_modes(full)
    interior = 2 * full.n_elements - 2
    for r in sorted({min(r, interior) for r in _CB_CANDIDATES} | {interior}):
        red = full.reduce(r)
        err = frequency_change(frequencies_hz(red, q2)[..., :nc], ref, rigid)
        if err < rec.tolerance or r == interior:
            return red, replace(rec, cb_modes=r, reduction_error=err)
    raise AssertionError("unreachable: the last candidate keeps every interior mode")


# -- the reduced model converging to the full one ------------------------------------------------


@dataclass(frozen=True)
@frozen_arrays
class ReductionStudy(Plottable):
    """Lowest frequencies of Craig–Bampton reduced models against the full model.

    Attributes
    ----------
    modes : ndarray of int, shape (R,)
        Fixed-interface modes per beam.
    frequencies_hz : ndarray, shape (R, N)
        Lowest N frequencies of each reduced model.
    full_hz : ndarray, shape (N,)
        Those of the full (converged) model.
    q2 : float
        Elbow angle [rad].
    """

    modes: np.ndarray
    frequencies_hz: np.ndarray
    full_hz: np.ndarray
    q2: float

    @property
    def relative_error(self) -> np.ndarray:
        """(reduced - full) / full, shape (R, N) (>= 0: a reduction only stiffens)."""
        return (self.frequencies_hz - self.full_hz) / self.full_hz

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {
            "modes_per_beam": self.modes,
            "frequencies_hz": self.frequencies_hz,
            "full_hz": self.full_hz,
            "relative_error": self.relative_error,
            "q2_deg": math.degrees(self.q2),
        }


def reduction_convergence(
    robot: Any, model: str = "flexible-link", q2: float = 0.0, z: float = 0.0, modes: Any = (0, 1, 2, 3, 4, 6)
) -> ReductionStudy:
    """Lowest N frequencies of the Craig–Bampton model with each count of ``modes`` per beam, and of the full model.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on at least one link or the quill.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float
        Elbow angle [rad].
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).
    modes : sequence of int
        Fixed-interface modes per beam of each reduced model, each >= 0.

    Returns
    -------
    ReductionStudy
        The reduced models' lowest N frequencies against those of the full converged model.

    Raises
    ------
    ConfigError
        If no link or quill is flexible (nothing to reduce).
    """
    arm, _ = converged_model(robot, model, q2, z)
    if arm.n_elements == 0:
        raise ConfigError("bending_stiffness: no link or quill is flexible (nothing to reduce)")
    nc = arm.n_check
    full = frequencies_hz(arm, q2)[:nc]
    modes = np.asarray(modes, dtype=int)
    out = np.array([frequencies_hz(arm.reduce(int(r)), q2)[:nc] for r in modes])
    return ReductionStudy(modes, out, full, float(q2))
