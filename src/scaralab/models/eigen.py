"""Batched generalized eigenproblems K phi = lambda M phi and MAC mode tracking.

Pure, vectorised numerics for many poses at once (no Python loop over poses):

* :func:`eig2` — the 2x2 problem in closed form, numerically stable: the pencil is
  reduced to the symmetric standard form A = L^-1 K L^-T with the closed-form
  Cholesky factor L of M; the larger root is lambda_2 = p + r with
  p = (A11 + A22)/2 >= 0 and r = hypot((A11 - A22)/2, A12) (a sum of
  non-negative terms, no cancellation even where the roots come close), the
  smaller one lambda_1 = det K / (det M lambda_2) (Vieta, no subtraction);
  eigenvectors from the rotation angle 1/2 atan2(2 A12, A11 - A22).
  This equals the roots of det(K - lambda M) = 0,
  det M lambda^2 - (k11 m22 + k22 m11 - 2 k12 m12) lambda + det K = 0.
* :func:`generalized_eigh` — any n, batched Cholesky reduction; like every solver here
  it takes ``(stiffness, mass)``, the order of :func:`scipy.linalg.eigh` ``(a, b)``.
* :func:`eigh_batched` — any n: :func:`eig2` for n = 2, else the batched
  Cholesky + ``numpy.linalg.eigh`` of :func:`generalized_eigh`.
* :func:`mac` and :func:`track_modes` — the modal assurance criterion between
  consecutive poses and a loop-free relabelling: the best permutation at each
  step (over all n! permutations, vectorised) composed along the path by a
  parallel prefix scan (log2 N numpy steps), and signs made continuous by a
  cumulative product.

References
----------
.. [1] G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed., §8.7
   (symmetric-definite pencils), §8.5 (2x2 symmetric Schur decomposition).
.. [2] R. J. Allemang, "The modal assurance criterion - twenty years of use and
   abuse", *Sound and Vibration* 37 (2003) 14-23.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = [
    "generalized_eigh",
    "eig2",
    "sym2_eig",
    "eigh_batched",
    "natural_frequencies_hz",
    "modal_damping_ratios",
    "mac",
    "track_modes",
    "mode_pivot",
    "fix_mode_signs",
]


def sym2_eig(a11: np.ndarray, a12: np.ndarray, a22: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigen-decomposition of symmetric 2x2 matrices [[a11, a12], [a12, a22]], batched.

    Parameters
    ----------
    a11, a12, a22 : float or array_like, shape (...)
        The entries of the symmetric matrices (any one unit, broadcast together).

    Returns
    -------
    lam : ndarray, shape (..., 2)
        Ascending eigenvalues (unit of the entries); the larger as p + r, the
        smaller as det / (p + r) when the matrix is semi-definite (stable), else p - r.
    vec : ndarray, shape (..., 2, 2)
        Orthonormal eigenvectors as columns.

    Examples
    --------
    >>> lam, vec = sym2_eig(np.array(2.0), np.array(0.0), np.array(1.0))
    >>> lam.tolist(), vec[:, 1].tolist()
    ([1.0, 2.0], [1.0, 0.0])
    """
    a11, a12, a22 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a11, a12, a22)))
    p = 0.5 * (a11 + a22)
    r = np.hypot(0.5 * (a11 - a22), a12)
    hi = p + r
    det = a11 * a22 - a12 * a12
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where((p >= 0) & (hi > 0), det / np.where(hi > 0, hi, 1.0), p - r)
    ang = 0.5 * np.arctan2(2.0 * a12, a11 - a22)
    c, s = np.cos(ang), np.sin(ang)
    lam = np.stack([lo, hi], axis=-1)
    vec = np.empty(a11.shape + (2, 2))
    vec[..., 0, 0], vec[..., 1, 0] = -s, c
    vec[..., 0, 1], vec[..., 1, 1] = c, s
    return lam, vec


def eig2(stiffness: np.ndarray, mass: np.ndarray, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Closed-form generalized eigenpairs of 2x2 symmetric K and SPD M, batched.

    Parameters
    ----------
    stiffness : array_like, shape (..., 2, 2)
        K [N m/rad], symmetric positive semi-definite.
    mass : array_like, shape (..., 2, 2)
        M [kg m^2], symmetric positive definite.
    vectors : bool
        Also return the mode shapes.

    Returns
    -------
    lam : ndarray, shape (..., 2)
        Ascending eigenvalues lambda = omega^2 [rad^2/s^2].
    phi : ndarray, shape (..., 2, 2)
        Mass-normalised mode shapes as columns (phi^T M phi = I); ``None`` if not ``vectors``.

    Examples
    --------
    >>> lam, phi = eig2(np.diag([4.0, 1.0]), np.eye(2))
    >>> lam.tolist()
    [1.0, 4.0]
    """
    k = np.asarray(stiffness, dtype=float)
    m = np.asarray(mass, dtype=float)
    k, m = np.broadcast_arrays(k, m)
    m11, m12, m22 = m[..., 0, 0], m[..., 0, 1], m[..., 1, 1]
    k11, k12, k22 = k[..., 0, 0], k[..., 0, 1], k[..., 1, 1]
    # closed-form Cholesky M = L L^T and its inverse [[u, 0], [w, v]]
    l11 = np.sqrt(m11)
    det_m = m11 * m22 - m12 * m12
    l22 = np.sqrt(det_m / m11)
    u, v = 1.0 / l11, 1.0 / l22
    w = -m12 / (m11 * l22)
    a11 = u * u * k11
    a12 = u * (w * k11 + v * k12)
    a22 = w * w * k11 + 2.0 * w * v * k12 + v * v * k22
    p = 0.5 * (a11 + a22)
    r = np.hypot(0.5 * (a11 - a22), a12)
    hi = p + r
    det_a = (k11 * k22 - k12 * k12) / det_m
    lo = np.where(hi > 0, det_a / np.where(hi > 0, hi, 1.0), 0.0)
    lo = np.clip(lo, None, hi)
    lam = np.stack([lo, hi], axis=-1)
    if not vectors:
        return lam, None
    ang = 0.5 * np.arctan2(2.0 * a12, a11 - a22)
    c, s = np.cos(ang), np.sin(ang)
    phi = np.empty(lam.shape[:-1] + (2, 2))
    # phi = L^-T y with y_hi = (c, s), y_lo = (-s, c);  L^-T = [[u, w], [0, v]]
    phi[..., 0, 0] = -u * s + w * c
    phi[..., 1, 0] = v * c
    phi[..., 0, 1] = u * c + w * s
    phi[..., 1, 1] = v * s
    return lam, phi


def eigh_batched(stiffness: np.ndarray, mass: np.ndarray, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Generalized symmetric eigenpairs of batched (..., n, n) K and M, ascending, mass-normalised.

    n = 2 uses the closed form :func:`eig2`; otherwise the batched Cholesky
    reduction A = L^-1 K L^-T with ``numpy.linalg.eigh`` of
    :func:`generalized_eigh` (phi = L^-T y).  This is the modal problem of eq. (28)
    of the paper, det(K - omega^2 M) = 0, for many poses at once.

    Parameters
    ----------
    stiffness : array_like, shape (..., n, n)
        K [N m/rad] (first, as :func:`scipy.linalg.eigh`).
    mass : array_like, shape (..., n, n)
        M [kg m^2].
    vectors : bool
        Also return the mode shapes (else ``None``).

    Returns
    -------
    lam : ndarray [rad^2/s^2], shape (..., n)
        Ascending eigenvalues lambda = omega^2.
    phi : ndarray, shape (..., n, n) or None
        Mass-normalised mode shapes as columns (phi^T M phi = I); ``None`` if not ``vectors``.

    Examples
    --------
    >>> lam, phi = eigh_batched(np.diag([1.0, 2.0, 3.0]), np.eye(3))
    >>> lam.round(12).tolist()
    [1.0, 2.0, 3.0]
    """
    k = np.asarray(stiffness, dtype=float)
    m = np.asarray(mass, dtype=float)
    if k.shape[-1] == 2:
        return eig2(k, m, vectors)
    k, m = np.broadcast_arrays(k, m)
    return generalized_eigh(k, m, vectors=vectors)


def generalized_eigh(stiffness, mass, *, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Batched ``K φ = λ M φ`` for symmetric K and SPD M, by Cholesky reduction.

    The argument order is scipy's :func:`scipy.linalg.eigh` ``(a, b)``: the
    stiffness first, then the mass, as every eigen solver of scaralab.

    Parameters
    ----------
    stiffness : array_like, shape (..., n, n)
        K [N m/rad], symmetric positive semi-definite.
    mass : array_like, shape (..., n, n)
        M [kg m²], symmetric positive definite.
    vectors : bool
        Also return the mode shapes (else ``None``).

    Returns
    -------
    lam : ndarray, shape (..., n)
        Eigenvalues λ = ω² ascending [rad²/s²].
    phi : ndarray, shape (..., n, n) or None
        Mass-normalised columns (φᵀ M φ = I), each with its first non-negligible
        component positive.

    Examples
    --------
    >>> lam, phi = generalized_eigh(stiffness=[[8.0, 0.0], [0.0, 1.0]], mass=[[2.0, 0.0], [0.0, 1.0]])
    >>> lam.round(6).tolist()
    [1.0, 4.0]
    """
    m = np.asarray(mass, dtype=float)
    k = np.asarray(stiffness, dtype=float)
    chol = np.linalg.cholesky(m)
    linv = np.linalg.inv(chol)
    a = linv @ k @ np.swapaxes(linv, -1, -2)
    lam, y = np.linalg.eigh(0.5 * (a + np.swapaxes(a, -1, -2)))
    if not vectors:
        return lam, None
    phi = np.swapaxes(linv, -1, -2) @ y
    return lam, fix_mode_signs(phi)


def mode_pivot(phi: np.ndarray) -> np.ndarray:
    """Index per column of the component used to normalise: the first one unless it is negligible.

    Parameters
    ----------
    phi : ndarray, shape (..., n, m)
        Mode shapes as columns (any unit).

    Returns
    -------
    ndarray of int, shape (..., m)
        Per column, 0 if its first component exceeds 1e-8 of its largest, else the index of the largest.

    Examples
    --------
    >>> mode_pivot(np.array([[1.0, 0.0], [0.5, -2.0]])).tolist()
    [0, 1]
    """
    mag = np.abs(phi)
    first_ok = mag[..., 0, :] > 1e-8 * mag.max(axis=-2)
    return np.where(first_ok, 0, mag.argmax(axis=-2))


def fix_mode_signs(phi: np.ndarray) -> np.ndarray:
    """The mode shapes with each column's sign fixed: its :func:`mode_pivot` component positive.

    Parameters
    ----------
    phi : ndarray, shape (..., n, m)
        Mode shapes as columns (any unit).

    Returns
    -------
    ndarray, shape (..., n, m)
        ``phi`` with the columns whose pivot component is negative negated.

    Examples
    --------
    >>> fix_mode_signs(np.array([[-1.0, 0.0], [0.5, -2.0]])).tolist()
    [[1.0, -0.0], [-0.5, 2.0]]
    """
    piv = mode_pivot(phi)
    ref = np.take_along_axis(phi, piv[..., None, :], axis=-2)
    return phi * np.where(ref < 0, -1.0, 1.0)


def natural_frequencies_hz(lam: np.ndarray) -> np.ndarray:
    """Natural frequencies f = sqrt(max(lambda, 0)) / (2 pi) [Hz] of eigenvalues lambda = omega^2.

    Round-off negatives of rigid-body modes are clipped to 0 Hz.

    Parameters
    ----------
    lam : array_like [rad^2/s^2], shape (...)
        Eigenvalues of K phi = lambda M phi.

    Returns
    -------
    ndarray [Hz], shape (...)
        The natural frequencies.

    Examples
    --------
    >>> natural_frequencies_hz(np.array([(2 * np.pi) ** 2, -1e-14])).round(12).tolist()
    [1.0, 0.0]
    """
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)


def modal_damping_ratios(phi: np.ndarray, c: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Damping ratios zeta_j = phi_j^T C phi_j / (2 omega_j) of mass-normalised modes.

    Exact for proportional (e.g. Rayleigh) damping; for the diagonal joint dampers
    the usual light-damping approximation (the off-diagonal modal damping neglected).
    NaN for a rigid-body mode (omega = 0).

    Parameters
    ----------
    phi : array_like, shape (..., n, n)
        Mass-normalised mode shapes as columns (phi^T M phi = I).
    c : array_like [N m s/rad], shape (..., n, n)
        Damping matrix C.
    lam : array_like [rad^2/s^2], shape (..., n)
        Eigenvalues omega^2 of the modes.

    Returns
    -------
    ndarray [-], shape (..., n)
        Modal damping ratio of each mode (NaN for rigid-body modes).
    """
    cjj = np.einsum("...ij,...ik,...kj->...j", phi, np.asarray(c, dtype=float), phi)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(omega > 0, cjj / (2.0 * np.where(omega > 0, omega, 1.0)), np.nan)


def mac(phi_a: np.ndarray, phi_b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between the columns of two mode-shape sets.

    MAC[i, j] = (a_i . b_j)^2 / ((a_i . a_i)(b_j . b_j)) in [0, 1]; 1 for parallel shapes [2].

    Parameters
    ----------
    phi_a, phi_b : array_like, shape (..., n, m)
        Two sets of mode shapes as columns (any scaling).

    Returns
    -------
    ndarray [-], shape (..., m, m)
        MAC[i, j] between column i of ``phi_a`` and column j of ``phi_b``.

    Examples
    --------
    >>> mac(np.eye(2), np.array([[0.0, 1.0], [1.0, 0.0]])).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    phi_a = np.asarray(phi_a, dtype=float)
    phi_b = np.asarray(phi_b, dtype=float)
    cross = np.einsum("...ki,...kj->...ij", phi_a, phi_b)
    na = np.einsum("...ki,...ki->...i", phi_a, phi_a)
    nb = np.einsum("...kj,...kj->...j", phi_b, phi_b)
    return cross * cross / (na[..., :, None] * nb[..., None, :])


def _compose(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    """(f o g)[l] = f[g[l]] for batched permutation arrays (..., n)."""
    return np.take_along_axis(f, g, axis=-1)


_MAX_PERMUTED = 6  # coordinates up to which track_modes enumerates the n! permutations


def track_modes(lam: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Relabel modes along a path of poses (axis 0) so that each label keeps its shape.

    Parameters
    ----------
    lam : ndarray, shape (N, n)
        Eigenvalues (or frequencies) per pose, any order (usually ascending).
    phi : ndarray, shape (N, m, n)
        Mode shapes as columns.

    Returns
    -------
    lam_tracked : ndarray, shape (N, n)
        ``lam_tracked[s, l]`` belongs to mode label l (labels = the ascending order at s = 0).
    phi_tracked : ndarray, shape (N, m, n)
        The shapes in the same order, signs made continuous (phi_s . phi_{s+1} >= 0).
    order : ndarray of int, shape (N, n)
        ``order[s, l]``: the index in the input at pose s of label l.

    Notes
    -----
    At each step the permutation maximising the summed MAC of consecutive shapes
    is chosen among all n! permutations (vectorised over steps); the permutations
    are composed by a Hillis-Steele prefix scan, so the cost is O(N n! n) numpy
    work plus log2 N passes, with no Python loop over poses.  Beyond
    :data:`_MAX_PERMUTED` coordinates (the flexible-link models) the same
    maximum-summed-MAC permutation is found per step as a linear assignment
    (:func:`scipy.optimize.linear_sum_assignment`, a loop over steps).
    """
    lam = np.asarray(lam, dtype=float)
    phi = np.asarray(phi, dtype=float)
    n_pose, n = lam.shape
    if n_pose < 2:
        order = np.broadcast_to(np.arange(n), (n_pose, n)).copy()
        return lam.copy(), phi.copy(), order
    step_mac = mac(phi[:-1], phi[1:])  # (N-1, n, n): mode i at s vs j at s+1
    if n <= _MAX_PERMUTED:
        perms = np.array(list(itertools.permutations(range(n))))  # (P, n)
        score = step_mac[:, np.arange(n)[None, :], perms].sum(axis=-1)  # (N-1, P)
        sigma = perms[np.argmax(score, axis=-1)]  # (N-1, n): i at s -> sigma[i] at s+1
    else:
        from scipy.optimize import linear_sum_assignment  # local: heavy (scipy.optimize)

        sigma = np.array([linear_sum_assignment(m, maximize=True)[1] for m in step_mac], dtype=int).reshape(-1, n)
    prefix = np.empty((n_pose, n), dtype=int)
    prefix[0] = np.arange(n)
    prefix[1:] = sigma
    d = 1
    while d < n_pose:  # log2(N) passes, not a loop over poses
        new = prefix.copy()
        new[d:] = _compose(prefix[d:], prefix[:-d])
        prefix = new
        d *= 2
    order = prefix
    lam_t = np.take_along_axis(lam, order, axis=-1)
    phi_t = np.take_along_axis(phi, order[:, None, :], axis=-1)
    dots = np.einsum("smn,smn->sn", phi_t[:-1], phi_t[1:])
    signs = np.ones((n_pose, n))
    signs[1:] = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    return lam_t, phi_t * signs[:, None, :], order
