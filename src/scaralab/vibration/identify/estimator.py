"""Stage 1 of identification: poles and residues of measured FRFs.

* :func:`lscf_poles` — the least-squares complex-frequency-domain (LSCF) estimator
  [1]: one common-denominator rational model per model order, in the discrete
  basis z = exp(i w dt), dt = 1 / (2 f_max), real polynomial coefficients, the
  numerators eliminated by the reduced normal equations.  Its poles at orders
  2, 4, ..., ``max_order`` make the stability diagram.
* :func:`select_poles` — the automatic rule (see :data:`SELECTION_RULE`) or a
  hand-made choice of frequencies (``--poles``).
* :func:`lsfd_residues` — least-squares frequency-domain (LSFD) residues of the
  chosen poles, with real lower and upper residual terms, fitted to the FRF in
  its own kind (receptance, mobility or accelerance).

sdypy-EMA (``pip install sdypy-ema``) implements LSCF/LSFD too; it is not used
(``docs/identification.md``): it imports ``matplotlib.pyplot`` and tkinter at
import, prints warnings and tqdm bars (which would corrupt ``--json`` output),
raises bare ``Exception`` for bad input and selects poles only by hand (GUI) or
near given frequencies, with no automatic rule.

References
----------
.. [1] P. Guillaume, P. Verboven, S. Vanlanduit, H. Van der Auweraer, B. Peeters,
   "A poly-reference implementation of the least-squares complex frequency-domain
   estimator", Proc. IMAC XXI (2003).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from scaralab.outputs.serialize import frozen_arrays

from scaralab.errors import ConfigError
from scaralab.outputs.plottable import Plottable

__all__ = [
    "QUANTITY_POWER",
    "DEFAULT_MAX_ORDER",
    "STABLE_FREQUENCY_TOL",
    "STABLE_DAMPING_TOL",
    "MAX_DAMPING_RATIO",
    "MIN_STABLE_FRACTION",
    "MANUAL_POLE_TOL",
    "SELECTION_RULE",
    "StabilityDiagram",
    "lscf_poles",
    "SelectedPoles",
    "select_poles",
    "Residues",
    "lsfd_residues",
    "pole_frequency_damping",
    "pole_from_frequency_damping",
]

#: power p of (i w) turning a receptance into the FRF kind: H = (i w)^p H_receptance
QUANTITY_POWER = {"receptance": 0, "mobility": 1, "accelerance": 2}
#: highest LSCF model order (number of poles) of the stability diagram
DEFAULT_MAX_ORDER = 32
#: a pole is stable in frequency when the previous order has one within this relative distance
STABLE_FREQUENCY_TOL = 0.01
#: ... and stable in damping when that pole's damping ratio is within this relative distance
STABLE_DAMPING_TOL = 0.05
#: poles with a damping ratio above this are discarded as computational (noise) poles
MAX_DAMPING_RATIO = 0.3
#: a physical mode must be stable (frequency and damping) at this fraction of the computed orders
MIN_STABLE_FRACTION = 0.4
#: a hand-chosen frequency (``--poles``) takes the poles within this relative distance
MANUAL_POLE_TOL = 0.05

SELECTION_RULE = (
    f"LSCF poles at model orders 2..{{max_order}} (step 2); a pole is stable when the previous order has a pole "
    f"within {STABLE_FREQUENCY_TOL:.0%} in frequency and {STABLE_DAMPING_TOL:.0%} in damping ratio "
    f"(0 < zeta < {MAX_DAMPING_RATIO:g}, inside the band); stable poles are grouped by frequency "
    f"(gaps < {STABLE_FREQUENCY_TOL:.0%}); a group holding stable poles at >= {MIN_STABLE_FRACTION:.0%} of the orders "
    "(and at least 3) is a physical mode; its pole is the median frequency and damping ratio of the group."
)


def pole_frequency_damping(poles: Any) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency |s| / 2 pi [Hz] and damping ratio -Re s / |s| of poles s [1/s].

    Parameters
    ----------
    poles : array_like of complex
        [1/s].

    Returns
    -------
    freq_hz, damping_ratio : ndarray
        Same shape as ``poles``.

    Examples
    --------
    >>> f, z = pole_frequency_damping(pole_from_frequency_damping(10.0, 0.02))
    >>> round(float(f), 9), round(float(z), 9)
    (10.0, 0.02)
    """
    s = np.asarray(poles, dtype=complex)
    w = np.abs(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(w > 0, -s.real / np.where(w > 0, w, 1.0), 0.0)
    return w / (2.0 * np.pi), zeta


def pole_from_frequency_damping(freq_hz: Any, zeta: Any) -> np.ndarray:
    """The pole s = -zeta w + i w sqrt(1 - zeta^2), w = 2 pi f [1/s] (upper half plane).

    Parameters
    ----------
    freq_hz : array_like
        Natural frequency |s| / 2 pi [Hz].
    zeta : array_like
        Damping ratio, 0 <= zeta < 1.

    Returns
    -------
    ndarray of complex
    """
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    z = np.asarray(zeta, dtype=float)
    return -z * w + 1j * w * np.sqrt(np.clip(1.0 - z * z, 0.0, None))


def _check_frfs(freq_hz: Any, frfs: Any) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(freq_hz, dtype=float)
    h = np.atleast_2d(np.asarray(frfs, dtype=complex))
    if f.ndim != 1 or f.size < 8:
        raise ConfigError(f"freq_hz: need a 1-D frequency axis with >= 8 points (got shape {f.shape})")
    if h.shape[-1] != f.size:
        raise ConfigError(f"frf: {h.shape[-1]} values for {f.size} frequencies")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
        raise ConfigError("frf: contains NaN or inf")
    if np.any(np.diff(f) <= 0) or f[0] < 0:
        raise ConfigError("freq_hz: must be >= 0 and strictly increasing")
    return f, h


@dataclass(frozen=True)
@frozen_arrays
class StabilityDiagram(Plottable):
    """LSCF poles of every model order: the stability diagram.

    Attributes
    ----------
    orders : ndarray of int, shape (n_orders,)
        Model orders (number of poles of the denominator), 2, 4, ...
    freq_hz, damping_ratio : tuple of ndarray
        Per order, the physical-candidate poles (upper half plane, stable, in band,
        0 < zeta < MAX_DAMPING_RATIO) [Hz], [-].
    stable_frequency, stable_damping : tuple of ndarray of bool
        Per order and pole: stable in frequency / in frequency and damping against the previous order.
    band_hz : (float, float)
        Frequency band of the fit [Hz].
    frf_sum : ndarray, shape (F,)
        Sum of the normalised FRF magnitudes (drawn behind the poles).
    freq_axis_hz : ndarray, shape (F,)
    label : str

    See Also
    --------
    scaralab.plotting.identify.plot_stability
        ``plot(ax=None, selected_hz=())``: the diagram, chosen poles marked.
    """

    orders: np.ndarray
    freq_hz: tuple
    damping_ratio: tuple
    stable_frequency: tuple
    stable_damping: tuple
    band_hz: tuple
    frf_sum: np.ndarray
    freq_axis_hz: np.ndarray
    label: str = ""

    def to_dict(self) -> dict:
        """JSON-ready poles per order."""
        return {
            "label": self.label,
            "orders": self.orders.tolist(),
            "band_hz": list(self.band_hz),
            "poles": [
                {
                    "order": int(n),
                    "frequency_hz": f.tolist(),
                    "damping_ratio": z.tolist(),
                    "stable_frequency": sf.tolist(),
                    "stable_damping": sd.tolist(),
                }
                for n, f, z, sf, sd in zip(
                    self.orders, self.freq_hz, self.damping_ratio, self.stable_frequency, self.stable_damping
                )
            ],
        }


def _stability_flags(
    f: np.ndarray, z: np.ndarray, f_prev: np.ndarray, z_prev: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    if f_prev.size == 0 or f.size == 0:
        return np.zeros(f.size, bool), np.zeros(f.size, bool)
    df = np.abs(f[:, None] - f_prev[None, :]) / f[:, None]
    dz = np.abs(z[:, None] - z_prev[None, :]) / np.maximum(z[:, None], 1e-12)
    okf = df < STABLE_FREQUENCY_TOL
    return okf.any(axis=1), (okf & (dz < STABLE_DAMPING_TOL)).any(axis=1)


def lscf_poles(freq_hz: Any, frfs: Any, max_order: int = DEFAULT_MAX_ORDER, label: str = "") -> StabilityDiagram:
    """LSCF poles of a set of FRFs sharing one denominator, at orders 2, 4, ..., ``max_order``.

    Each FRF H_o is modelled as N_o(z) / D(z) with z_k = exp(i w_k dt),
    dt = 1 / (2 f_max), real coefficients and the highest coefficient of D fixed
    to 1.  The linearised error N_o - H_o D is minimised in least squares; the
    numerators are eliminated (reduced normal equations M = sum_o T_o - S_o^T R^-1 S_o)
    and the roots z_r of D give the poles s_r = ln(z_r) / dt.  Each FRF is scaled
    by its RMS so every FRF weighs the same.

    Parameters
    ----------
    freq_hz : array_like, shape (F,)
        Frequency axis [Hz], increasing (any band; it need not start at 0).
    frfs : array_like, shape (n_frf, F) or (F,)
        Complex FRFs of any kind (the poles do not depend on it).
    max_order : int
        Highest model order (even, 2..200).
    label : str, optional
        Name of the pose or data set, carried into the diagram's title.

    Returns
    -------
    StabilityDiagram

    Examples
    --------
    >>> f = np.linspace(1.0, 20.0, 400)
    >>> s = pole_from_frequency_damping(8.0, 0.02)
    >>> h = 1.0 / (2j * np.pi * f - s) + 1.0 / (2j * np.pi * f - np.conj(s))
    >>> d = lscf_poles(f, h, max_order=4)
    >>> round(float(d.freq_hz[0][0]), 6), round(float(d.damping_ratio[0][0]), 6)
    (8.0, 0.02)
    """
    f, h = _check_frfs(freq_hz, frfs)
    max_order = int(max_order)
    if not 2 <= max_order <= 200 or max_order % 2:
        raise ConfigError(f"max_order: must be an even number in 2..200 (got {max_order})")
    if f.size <= max_order:
        raise ConfigError(f"freq_hz: {f.size} frequencies cannot fit model order {max_order}")
    rms = np.sqrt(np.mean(np.abs(h) ** 2, axis=1))
    if np.any(rms == 0):
        raise ConfigError("frf: an FRF is identically zero")
    h = h / rms[:, None]
    dt = 1.0 / (2.0 * f[-1])
    w = 2.0 * np.pi * f
    # Gamma^H diag(g) Gamma is Toeplitz: entry (j, k) = sum_f g_f exp(i w_f dt (k - j)); one product per FRF
    lags = np.arange(-max_order, max_order + 1)
    basis = np.exp(1j * np.outer(lags, w * dt))  # (2n+1, F)
    idx = np.arange(max_order + 1)
    d = idx[None, :] - idx[:, None] + max_order

    def toeplitz_real(weights: np.ndarray) -> np.ndarray:
        return (basis @ weights).real[d]

    r = toeplitz_real(np.ones(f.size, dtype=complex))
    s_all = [-toeplitz_real(ho) for ho in h]
    t_all = [toeplitz_real((np.abs(ho) ** 2).astype(complex)) for ho in h]
    orders = np.arange(2, max_order + 1, 2)
    fs, zs, sfs, sds = [], [], [], []
    f_prev = z_prev = np.empty(0)
    for n in orders:
        k = n + 1
        rinv = np.linalg.pinv(r[:k, :k])
        m = sum(t[:k, :k] - s[:k, :k].T @ rinv @ s[:k, :k] for s, t in zip(s_all, t_all))
        try:
            alpha = np.linalg.solve(m[:n, :n], -m[:n, n])
        except np.linalg.LinAlgError:
            alpha = np.linalg.lstsq(m[:n, :n], -m[:n, n], rcond=None)[0]
        roots = np.roots(np.append(alpha, 1.0)[::-1])
        roots = roots[np.abs(roots) > 0]
        poles = np.log(roots.astype(complex)) / dt
        fp, zp = pole_frequency_damping(poles)
        keep = (poles.imag > 0) & (poles.real < 0) & (fp >= f[0]) & (fp <= f[-1]) & (zp < MAX_DAMPING_RATIO)
        fp, zp = fp[keep], zp[keep]
        order = np.argsort(fp)
        fp, zp = fp[order], zp[order]
        sf, sd = _stability_flags(fp, zp, f_prev, z_prev)
        fs.append(fp), zs.append(zp), sfs.append(sf), sds.append(sd)
        f_prev, z_prev = fp, zp
    return StabilityDiagram(
        orders,
        tuple(fs),
        tuple(zs),
        tuple(sfs),
        tuple(sds),
        (float(f[0]), float(f[-1])),
        np.sum(np.abs(h), axis=0),
        f,
        label,
    )


@dataclass(frozen=True)
@frozen_arrays
class SelectedPoles:
    """The poles chosen from a stability diagram.

    Attributes
    ----------
    freq_hz, damping_ratio : ndarray, shape (m,)
        [Hz], [-], ascending frequency.
    poles : ndarray of complex, shape (m,)
        s = -zeta w + i w sqrt(1 - zeta^2) [1/s].
    support : ndarray of int, shape (m,)
        How many orders contributed a pole to each choice.
    rule : str
        The rule used (automatic or by hand).
    """

    freq_hz: np.ndarray
    damping_ratio: np.ndarray
    poles: np.ndarray
    support: np.ndarray
    rule: str


def _groups(f: np.ndarray) -> list[np.ndarray]:
    """Indices of ``f`` grouped where consecutive sorted values are within STABLE_FREQUENCY_TOL."""
    if f.size == 0:
        return []
    order = np.argsort(f)
    fs = f[order]
    cuts = np.flatnonzero(np.diff(fs) / fs[1:] >= STABLE_FREQUENCY_TOL) + 1
    return [order[g] for g in np.split(np.arange(f.size), cuts)]


def select_poles(diagram: StabilityDiagram, manual_hz: Sequence[float] | None = None) -> SelectedPoles:
    """Choose the physical poles of a stability diagram.

    Parameters
    ----------
    diagram : StabilityDiagram
    manual_hz : sequence of float, optional
        Approximate frequencies [Hz] chosen by hand (``--poles``): each takes the
        median of the poles stable in frequency (any order) within
        :data:`MANUAL_POLE_TOL` of it.  ``None``: the automatic rule
        :data:`SELECTION_RULE`.

    Returns
    -------
    SelectedPoles
        Possibly empty (no mode found); the caller decides whether that is enough.

    Raises
    ------
    ConfigError
        For a hand-chosen frequency with no pole near it (names ``poles``).
    """
    n_orders = len(diagram.orders)
    f_all = np.concatenate(diagram.freq_hz) if n_orders else np.empty(0)
    z_all = np.concatenate(diagram.damping_ratio) if n_orders else np.empty(0)
    order_idx = np.concatenate([np.full(len(f), i) for i, f in enumerate(diagram.freq_hz)]) if n_orders else np.empty(0)
    freqs, zetas, support = [], [], []
    if manual_hz is not None:
        stable = np.concatenate(diagram.stable_frequency) if n_orders else np.empty(0, bool)
        for target in manual_hz:
            pick = (np.abs(f_all - target) / target <= MANUAL_POLE_TOL) & stable
            if not np.any(pick):
                raise ConfigError(
                    f"poles: no stable pole within {MANUAL_POLE_TOL:.0%} of {target:g} Hz in the stability "
                    f"diagram of {diagram.label or 'the measurement'} (band {diagram.band_hz[0]:.4g}"
                    f"-{diagram.band_hz[1]:.4g} Hz)"
                )
            freqs.append(float(np.median(f_all[pick])))
            zetas.append(float(np.median(z_all[pick])))
            support.append(int(len(np.unique(order_idx[pick]))))
        rule = (
            "chosen by hand near "
            + ", ".join(f"{v:g}" for v in manual_hz)
            + f" Hz (median of the poles stable in frequency within {MANUAL_POLE_TOL:.0%})"
        )
    else:
        stable = np.concatenate(diagram.stable_damping) if n_orders else np.empty(0, bool)
        fs, zs, oi = f_all[stable], z_all[stable], order_idx[stable]
        need = max(3, int(np.ceil(MIN_STABLE_FRACTION * n_orders)))
        for g in _groups(fs):
            count = len(np.unique(oi[g]))
            if count >= need:
                freqs.append(float(np.median(fs[g])))
                zetas.append(float(np.median(zs[g])))
                support.append(count)
        rule = SELECTION_RULE.format(max_order=int(diagram.orders[-1]) if n_orders else 0)
    order = np.argsort(freqs)
    f = np.asarray(freqs, float)[order]
    z = np.asarray(zetas, float)[order]
    return SelectedPoles(f, z, pole_from_frequency_damping(f, z), np.asarray(support, int)[order], rule)


@dataclass(frozen=True)
@frozen_arrays
class Residues:
    """LSFD fit of FRFs with given poles.

    Attributes
    ----------
    residues : ndarray of complex, shape (n_frf, m)
        Receptance residues A_or of H_o(s) = sum_r A_or / (s - s_r) + conj + UR + LR / s^2
        [m/(N s)].
    lower_residual, upper_residual : ndarray, shape (n_frf,)
        LR [m/(N s^2)] and UR [m/N] (receptance form).
    fitted : ndarray of complex, shape (n_frf, F)
        The synthesised FRFs, in the kind of the input.
    """

    residues: np.ndarray
    lower_residual: np.ndarray
    upper_residual: np.ndarray
    fitted: np.ndarray


def lsfd_residues(freq_hz: Any, frfs: Any, poles: Any, quantity: str) -> Residues:
    """Least-squares frequency-domain residues of ``frfs`` for the poles ``poles``.

    The FRF of kind p (receptance 0, mobility 1, accelerance 2) is modelled as
    (i w)^p [sum_r A_r / (i w - s_r) + A_r* / (i w - s_r*) + UR + LR / (i w)^2]
    with complex residues A_r and real residuals, fitted in linear least squares
    (real and imaginary parts stacked).

    Parameters
    ----------
    freq_hz : array_like, shape (F,)
        [Hz], > 0.
    frfs : array_like, shape (n_frf, F)
    poles : array_like of complex, shape (m,)
        Upper-half-plane poles [1/s].
    quantity : {"receptance", "mobility", "accelerance"}

    Returns
    -------
    Residues

    Examples
    --------
    >>> f = np.linspace(1.0, 20.0, 300)
    >>> s = pole_from_frequency_damping(8.0, 0.02)
    >>> h = 0.5j / (2j * np.pi * f - s) - 0.5j / (2j * np.pi * f - np.conj(s))
    >>> r = lsfd_residues(f, h, [s], "receptance")
    >>> a = r.residues[0, 0]
    >>> round(float(a.real), 9) + 0.0, round(float(a.imag), 9)
    (0.0, 0.5)
    """
    f, h = _check_frfs(freq_hz, frfs)
    if quantity not in QUANTITY_POWER:
        raise ConfigError(f"quantity: must be one of {', '.join(QUANTITY_POWER)} (got {quantity!r})")
    if f[0] <= 0:
        raise ConfigError("freq_hz: LSFD needs frequencies > 0 Hz (the lower residual is singular at 0)")
    s = np.atleast_1d(np.asarray(poles, dtype=complex))
    iw = 2j * np.pi * f
    p = QUANTITY_POWER[quantity]
    g = iw**p
    cols = []
    for sr in s:
        cols.append(g * (1.0 / (iw - sr) + 1.0 / (iw - np.conj(sr))))
        cols.append(g * (1j / (iw - sr) - 1j / (iw - np.conj(sr))))
    cols.append(g * np.ones_like(iw))  # upper residual
    cols.append(g / iw**2)  # lower residual
    basis = np.stack(cols, axis=1)  # (F, 2m + 2)
    a = np.vstack([basis.real, basis.imag])
    scale = np.linalg.norm(a, axis=0)
    scale[scale == 0] = 1.0
    y = np.hstack([h.real, h.imag]).T  # (2F, n_frf)
    x = np.linalg.lstsq(a / scale, y, rcond=None)[0] / scale[:, None]
    m = s.size
    res = (x[0 : 2 * m : 2] + 1j * x[1 : 2 * m : 2]).T
    return Residues(res, x[2 * m + 1], x[2 * m], (basis @ x).T)
