"""Random vibration: response spectra and RMS values from a force PSD (conclusion 3 of [1]).

A stationary random force f(t) with one-sided power spectral density G_FF(f)
[N²/Hz] acting through the generalized-force vector b (Q = b f) gives the
response PSD matrix ``S_qq(f) = H(2πf) b G_FF(f) bᵀ H(2πf)ᴴ`` [rad²/Hz] and the
mean squares ``σ² = ∫₀^∞ S(f) df`` (Simpson's rule on a grid refined at every
resonance).  For white noise the covariance also solves the Lyapunov equation ``A P + P Aᵀ + B (G0/2) b bᵀ Bᵀ = 0``
(one-sided G0 ↔ correlation (G0/2) δ(τ)), an independent check.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", conclusion 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.vibration.damping import damping_of
from scaralab.models.linear_system import LinearSystem
from scaralab.outputs import html_table
from scaralab.outputs.serialize import csv_text, frozen_arrays
from scaralab.vibration.frf import receptance
from scaralab.vibration.modal import modal_analysis
from scaralab.vibration.validity import linear_validity, RMS_PEAK_FACTOR
from scaralab.outputs.plottable import Plottable

__all__ = [
    "ForcePSD",
    "white_noise",
    "band_limited",
    "psd_table",
    "RandomResponse",
    "random_response",
    "LYAPUNOV_ACCURACY_FACTOR",
]


@dataclass(frozen=True)
class ForcePSD:
    """A one-sided force PSD G_FF(f) [N²/Hz].

    Attributes
    ----------
    kind : str
        ``"white"``, ``"band"`` or ``"table"``.
    level : float
        Constant level of white and band-limited spectra [N²/Hz].
    f_lo, f_hi : float
        Band edges [Hz] (band-limited; table range for tables).
    table_hz, table_psd : ndarray
        Tabulated spectrum (linear interpolation, zero outside).
    """

    kind: str
    level: float = 0.0
    f_lo: float = 0.0
    f_hi: float = np.inf
    table_hz: np.ndarray | None = None
    table_psd: np.ndarray | None = None

    def __call__(self, freq_hz) -> np.ndarray:
        """G_FF at ``freq_hz`` [N²/Hz]."""
        f = np.asarray(freq_hz, dtype=float)
        if self.kind == "table":
            return np.interp(f, self.table_hz, self.table_psd, left=0.0, right=0.0)
        inside = (f >= self.f_lo) & (f <= self.f_hi)
        return np.where(inside, self.level, 0.0)

    def describe(self) -> str:
        """One line for titles and reports.

        Returns
        -------
        str
            Kind, level [N²/Hz] and band [Hz] of the spectrum.
        """
        if self.kind == "white":
            return f"white noise {self.level:g} N²/Hz"
        if self.kind == "band":
            return f"band-limited {self.level:g} N²/Hz, {self.f_lo:g}-{self.f_hi:g} Hz"
        return f"tabulated PSD, {self.f_lo:g}-{self.f_hi:g} Hz"


def white_noise(level: float) -> ForcePSD:
    """White one-sided force PSD G0 [N²/Hz].

    Parameters
    ----------
    level : float [N²/Hz]
        The constant level G0, finite and > 0.

    Returns
    -------
    ForcePSD
        ``kind = "white"``.

    Raises
    ------
    ConfigError
        If ``level`` is not finite and > 0.
    """
    if not (np.isfinite(level) and level > 0):
        raise ConfigError(f"psd level: must be finite and > 0 N^2/Hz (got {level})")
    return ForcePSD("white", float(level))


def band_limited(level: float, f_lo: float, f_hi: float) -> ForcePSD:
    """Constant force PSD G0 [N²/Hz] between f_lo and f_hi [Hz], zero elsewhere.

    Parameters
    ----------
    level : float [N²/Hz]
        The level G0 inside the band, finite and > 0.
    f_lo : float [Hz]
        Lower band edge, >= 0.
    f_hi : float [Hz]
        Upper band edge, > f_lo.

    Returns
    -------
    ForcePSD
        ``kind = "band"``.

    Raises
    ------
    ConfigError
        If the level is not > 0 or the band is empty, negative or not finite.
    """
    white_noise(level)
    if not (np.isfinite(f_lo) and np.isfinite(f_hi) and 0 <= f_lo < f_hi):
        raise ConfigError(f"psd band: need 0 <= f_lo < f_hi Hz (got {f_lo}, {f_hi})")
    return ForcePSD("band", float(level), float(f_lo), float(f_hi))


def psd_table(freq_hz, psd) -> ForcePSD:
    """A tabulated force PSD, linearly interpolated and zero outside its range.

    Parameters
    ----------
    freq_hz : array_like [Hz], shape (k,)
        Increasing frequencies from >= 0, k >= 2.
    psd : array_like [N²/Hz], shape (k,)
        Levels G_FF at ``freq_hz``, >= 0.

    Returns
    -------
    ForcePSD
        ``kind = "table"``.

    Raises
    ------
    ConfigError
        For fewer than 2 rows, mismatched or non-finite values, frequencies that do
        not increase from >= 0, or a negative level.
    """
    f = np.asarray(freq_hz, dtype=float).reshape(-1)
    g = np.asarray(psd, dtype=float).reshape(-1)
    if f.size < 2 or f.size != g.size or not np.all(np.isfinite(f)) or not np.all(np.isfinite(g)):
        raise ConfigError("psd table: need >= 2 finite (frequency, level) rows")
    if np.any(np.diff(f) <= 0) or f[0] < 0 or np.any(g < 0):
        raise ConfigError("psd table: frequencies must increase from >= 0 Hz and levels be >= 0 N^2/Hz")
    return ForcePSD("table", 0.0, float(f[0]), float(f[-1]), f, g)


def _grid(system: LinearSystem, psd: ForcePSD, points: int) -> np.ndarray:
    modal = modal_analysis(system)
    fn = modal.freq_hz
    top = max(fn.max(), 1e-3)
    lo = psd.f_lo
    hi = psd.f_hi if np.isfinite(psd.f_hi) else 200.0 * top
    zeta = np.clip(modal.modal_damping_ratios, 1e-4, 1.0)
    base = (
        np.concatenate([np.linspace(lo, hi, points), np.geomspace(max(lo, 1e-4 * top), hi, points)])
        if lo < hi
        else np.array([lo])
    )
    # f = f_n + γ tan(φ), γ = ζ f_n the half-power half-width: uniform in φ resolves each peak
    gam = (zeta * fn)[:, None]
    span_hi = np.minimum(hi, 10.0 * fn)[:, None]
    u = np.linspace(0.0, 1.0, 1001)[None, :]
    phi_lo = np.arctan((lo - fn[:, None]) / gam)
    phi_hi = np.arctan((span_hi - fn[:, None]) / gam)
    fine = (fn[:, None] + gam * np.tan(phi_lo + (phi_hi - phi_lo) * u)).ravel()
    edges = [lo, hi] if psd.kind != "table" else psd.table_hz.tolist()
    grid = np.unique(np.concatenate([base, fine, edges]))
    return grid[(grid >= lo) & (grid <= hi)]


#: The Lyapunov solve's relative error is about eps |A| / min |λi + λj| (Bartels-Stewart on the Schur form); a
#: system whose smallest eigenvalue-pair sum is below this many times eps |A| is refused: its answer would carry
#: less than three significant digits (LAPACK perturbs such a system and solves a different one)
LYAPUNOV_ACCURACY_FACTOR = 1e3


def _lyapunov_covariance(system: LinearSystem, force_vector, level: float) -> np.ndarray:
    """Stationary state covariance P under a one-sided white force PSD ``level`` [N²/Hz].

    Solves ``A P + P Aᵀ + B (G0/2) b bᵀ Bᵀ = 0`` with
    :func:`scipy.linalg.solve_continuous_lyapunov` (one-sided G0 corresponds to
    the correlation (G0/2) δ(τ)).

    Parameters
    ----------
    system : LinearSystem
        Must be asymptotically stable (damped in every mode).
    force_vector : array_like [N m/N], shape (n,)
        Generalized force per newton of the random force (b).
    level : float [N²/Hz]
        One-sided white-noise level G0.

    Returns
    -------
    ndarray, shape (2n, 2n)
        Covariance of x = (q, q') [rad², rad²/s, rad²/s²].

    Raises
    ------
    InvalidSystemError
        If a mode is undamped (no stationary response), or damped too little to be resolved next to the
        fastest pole (see :data:`LYAPUNOV_ACCURACY_FACTOR`).
    """
    from scipy.linalg import solve_continuous_lyapunov  # local: heavy (scipy.linalg)

    a, bmat = system.state_space()
    if np.max(np.linalg.eigvals(a).real) >= -1e-12:
        raise InvalidSystemError(
            "random vibration: the system must be damped in every mode (asymptotically stable) "
            f"for a stationary response (damping used: {damping_of(system).describe()}); "
            "give a damping ratio > 0 or Rayleigh coefficients (with --damping-mode add on a "
            "model with its own damping)"
        )
    ev = np.linalg.eigvals(a)
    separation = float(np.min(np.abs(ev[:, None] + ev[None, :])))
    scale = float(np.linalg.norm(a))
    if separation < LYAPUNOV_ACCURACY_FACTOR * np.finfo(float).eps * scale:
        rates = np.abs(ev.real)
        terms = damping_of(system).model_terms
        raise InvalidSystemError(
            f"random vibration: the poles' decay rates span {rates.min():.3g} to {rates.max():.3g} 1/s, more than "
            f"double precision resolves (the smallest eigenvalue-pair sum must be >= {LYAPUNOV_ACCURACY_FACTOR:g} x "
            f"eps x |A| = {LYAPUNOV_ACCURACY_FACTOR * np.finfo(float).eps * scale:.3g} 1/s for three significant "
            f"digits; got {separation:.3g} 1/s)"
            + (
                f"; damping from {', '.join(terms)}: a servo gain drives.kd this large makes the motor's pole "
                "kd / (rotor_inertia gear_ratio^2) fast and its position pole kp / kd slow"
                if "drives.kd" in terms
                else ""
            )
        )
    bb = bmat @ np.asarray(force_vector, dtype=float)
    return solve_continuous_lyapunov(a, -0.5 * level * np.outer(bb, bb))


@dataclass(frozen=True)
@frozen_arrays
class RandomResponse(Plottable):
    """Stationary random response.

    Attributes
    ----------
    system : LinearSystem
        The (damped) model.
    psd : ForcePSD
        The input force spectrum.
    force_vector : ndarray, shape (n,)
        Generalized force per newton of the random force [N m/N].
    freq_hz : ndarray, shape (F,)
        Integration grid [Hz] (refined around each resonance).
    input_psd : ndarray, shape (F,)
        G_FF [N²/Hz].
    response_psd : ndarray, shape (F, n, n), complex
        S_qq [rad²/Hz].
    tip_psd : ndarray, shape (F, m) or None
        Auto-spectra of the tip deflection [m²/Hz].
    rms : ndarray, shape (n,)
        RMS of each coordinate [rad].
    tip_rms : ndarray, shape (m,) or None
        RMS of the tip deflection [m].
    lyapunov_rms, lyapunov_tip_rms : ndarray or None
        The same from the Lyapunov equation (white noise only).
    """

    system: LinearSystem
    psd: ForcePSD
    force_vector: np.ndarray
    freq_hz: np.ndarray
    input_psd: np.ndarray
    response_psd: np.ndarray
    tip_psd: np.ndarray | None
    rms: np.ndarray
    tip_rms: np.ndarray | None
    lyapunov_rms: np.ndarray | None
    lyapunov_tip_rms: np.ndarray | None

    def _repr_html_(self) -> str:
        """Notebook view: the RMS of each coordinate and of the tip (:func:`scaralab.outputs.html_table`)."""
        s = self.system
        rows = [
            [nm, u, float(self.rms[i]), None if self.lyapunov_rms is None else float(self.lyapunov_rms[i])]
            for i, (nm, u) in enumerate(zip(s.dof_names, s.dof_units))
        ]
        if self.tip_rms is not None:
            rows.append(
                [
                    "tip_x",
                    "m",
                    float(self.tip_rms[0]),
                    None if self.lyapunov_tip_rms is None else float(self.lyapunov_tip_rms[0]),
                ]
            )
        return html_table(
            ["response", "unit", "RMS [unit]", "RMS, Lyapunov [unit]"],
            rows,
            f"Random response of {s.name} to {self.psd.describe()}",
        )

    def to_dict(self, spectra: bool = True) -> dict:
        """JSON-ready RMS values (and the spectra unless ``spectra=False``), unit-suffixed keys.

        Parameters
        ----------
        spectra : bool
            Include the frequency grid [Hz], the input PSD [N²/Hz] and the response
            auto-spectra [rad²/Hz, m²/Hz].

        Returns
        -------
        dict
            RMS of each coordinate [rad] and the tip [m] (with the Lyapunov check for
            white noise), the damping used and the linear validity.
        """
        s = self.system
        out = {
            "model": s.name,
            "input_psd": self.psd.describe(),
            "generalized_force_per_n": self.force_vector.tolist(),
            "damping": damping_of(s).to_dict(),
            "linear_validity": self.linear_validity.to_dict(),
        }
        for i, (nm, unit) in enumerate(zip(s.dof_names, s.dof_units)):
            out[f"rms_{nm}_{unit}"] = float(self.rms[i])
            if self.lyapunov_rms is not None:
                out[f"lyapunov_rms_{nm}_{unit}"] = float(self.lyapunov_rms[i])
        if self.tip_rms is not None:
            out["rms_tip_x_m"] = float(self.tip_rms[0])
            if self.lyapunov_tip_rms is not None:
                out["lyapunov_rms_tip_x_m"] = float(self.lyapunov_tip_rms[0])
        if spectra:
            out["freq_hz"] = self.freq_hz.tolist()
            out["input_psd_n2_per_hz"] = self.input_psd.tolist()
            for i, (nm, unit) in enumerate(zip(s.dof_names, s.dof_units)):
                out[f"psd_{nm}_{unit}2_per_hz"] = self.response_psd[:, i, i].real.tolist()
            if self.tip_psd is not None:
                out["psd_tip_x_m2_per_hz"] = self.tip_psd[:, 0].tolist()
        return out

    @property
    def linear_validity(self):
        """:class:`~scaralab.vibration.validity.LinearValidity` of 3 × RMS (:data:`~scaralab.vibration.validity.RMS_PEAK_FACTOR`)."""
        return linear_validity(self.system, RMS_PEAK_FACTOR * self.rms, f"{RMS_PEAK_FACTOR:g} x RMS")

    def table(self) -> tuple[list[str], np.ndarray]:
        """The spectra as a table: frequency, input PSD, the auto-PSD of each coordinate and of the tip x.

        Returns
        -------
        header : list of str
            Column names with units (``freq_hz``, ``input_psd_n2_per_hz``, ``psd_<dof>_<unit>2_per_hz``, ...).
        rows : ndarray, shape (F, columns)
            Real values.
        """
        s = self.system
        names = [f"psd_{nm}_{u}2_per_hz" for nm, u in zip(s.dof_names, s.dof_units)]
        header = ["freq_hz", "input_psd_n2_per_hz", *names] + (
            ["psd_tip_x_m2_per_hz"] if self.tip_psd is not None else []
        )
        cols = [self.freq_hz, self.input_psd, *np.diagonal(self.response_psd, axis1=1, axis2=2).real.T]
        if self.tip_psd is not None:
            cols.append(self.tip_psd[:, 0])
        return header, np.column_stack(cols)

    def to_csv(self) -> str:
        """:meth:`table` as CSV text (:func:`scaralab.outputs.serialize.csv_text`)."""
        header, rows = self.table()
        return csv_text(header, [[float(x) for x in r] for r in rows])


def random_response(system: LinearSystem, psd: ForcePSD, force_vector, points: int = 4000) -> RandomResponse:
    """Response PSD matrix and RMS values of ``system`` under the random force ``psd``.

    Parameters
    ----------
    system : LinearSystem
        Must be damped in every mode (otherwise the response is unbounded).
    psd : ForcePSD
        One-sided force PSD (:func:`white_noise`, :func:`band_limited`, :func:`psd_table`).
    force_vector : array_like, shape (n,)
        Generalized force per newton [N m/N] (e.g. ``generalized_force(system, 1.0)``).
    points : int
        Base size of the integration grid (refined around each resonance).

    Returns
    -------
    RandomResponse
        Spectra S_qq [rad²/Hz], tip spectra [m²/Hz] and RMS values [rad, m].

    Raises
    ------
    ConfigError
        If ``force_vector`` is not n finite values.
    InvalidSystemError
        If a mode is undamped.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> s = LinearSystem([[1.0]], [[100.0]], [[2.0]])
    >>> r = random_response(s, white_noise(1.0), [1.0])
    >>> bool(abs(r.rms[0] / r.lyapunov_rms[0] - 1) < 1e-3)
    True
    """
    from scipy.integrate import simpson  # local: heavy (scipy.integrate)

    b = np.asarray(force_vector, dtype=float).reshape(-1)
    if b.size != system.n or not np.all(np.isfinite(b)):
        raise ConfigError(f"force vector: need {system.n} finite values")
    cov = _lyapunov_covariance(system, b, psd.level if psd.kind == "white" else 1.0)
    f = _grid(system, psd, points)
    g = psd(f)
    hb = receptance(system, 2 * np.pi * f) @ b.astype(complex)  # (F, n)
    s_qq = g[:, None, None] * hb[:, :, None] * hb[:, None, :].conj()
    rms = np.sqrt(simpson(np.einsum("fii->fi", s_qq).real, f, axis=0))
    tip_psd = tip_rms = lyap_tip = None
    n = system.n
    lyap = np.sqrt(np.clip(np.diag(cov)[:n], 0, None)) if psd.kind == "white" else None
    if system.tip_matrix is not None:
        tm = system.tip_matrix
        tip_psd = np.einsum("ai,fij,aj->fa", tm, s_qq, tm).real
        tip_rms = np.sqrt(simpson(tip_psd, f, axis=0))
        if psd.kind == "white":
            lyap_tip = np.sqrt(np.clip(np.diag(tm @ cov[:n, :n] @ tm.T), 0, None))
    return RandomResponse(system, psd, b, f, g, s_qq, tip_psd, rms, tip_rms, lyap, lyap_tip)
