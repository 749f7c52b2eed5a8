"""Steady-state frequency response of any linear system (Fig. 12 text and conclusion 1 of [1]).

For Q(t) = F sin(Ωt) the steady state is ``q = Im(X e^{iΩt})`` with
``X(Ω) = H(Ω) F``, ``H = (K - Ω²M + iΩC)⁻¹`` the receptance; the tip
deflection ("accumulated deflection at the free end") is ``T X``.  Evaluated
for all frequencies at once (batched linear algebra, no loops).  At Ω → 0 it
is the static solution K⁻¹F.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", §5 and conclusion 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.vibration.damping import damping_of
from scaralab.models.linear_system import LinearSystem
from scaralab.outputs import html_table
from scaralab.outputs.serialize import csv_text, frozen_arrays
from scaralab.models.eigen import generalized_eigh
from scaralab.vibration.time_response import is_classically_damped
from scaralab.vibration.validity import linear_validity
from scaralab.outputs.plottable import Plottable

__all__ = [
    "FrequencyResponse",
    "receptance",
    "frequency_response",
    "frequency_grid",
    "RIGID_BODY_RELATIVE",
    "require_restoring_stiffness",
]

#: A mode whose λ = ω² [rad²/s²] is at most this fraction of the largest one is a rigid-body mode: K has no
#: stiffness in that direction up to the rounding of its entries (K's eigenvalues carry about n·eps·|K|)
RIGID_BODY_RELATIVE = 1e-12


def require_restoring_stiffness(system: LinearSystem, field: str) -> None:
    """Refuse a system without stiffness in some direction: it has no steady state there.

    A harmonic force on a coordinate with no restoring force (a rigid-body mode, ω = 0) drives a motion that
    drifts by the force's mean and the initial velocity; the steady-state amplitude is infinite at 0 Hz and
    depends on the start everywhere else.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2] and K [N m/rad], shape (n, n).
    field : str
        The robot field that gives the model its stiffness, named in the error (e.g. ``"gravity"``).

    Raises
    ------
    InvalidSystemError
        If the smallest λ of K φ = λ M φ is at most :data:`RIGID_BODY_RELATIVE` times the largest.

    Examples
    --------
    >>> require_restoring_stiffness(LinearSystem([[1.0]], [[0.0]]), "gravity")
    Traceback (most recent call last):
    ...
    scaralab.errors.InvalidSystemError: gravity: the model has no stiffness in a direction (a 0 Hz rigid-body mode), so no steady-state response exists there; give a restoring stiffness (gravity > 0)
    """
    lam, _ = generalized_eigh(system.stiffness_matrix, system.mass_matrix)
    if not lam.min() > RIGID_BODY_RELATIVE * max(float(lam.max()), 0.0):
        raise InvalidSystemError(
            f"{field}: the model has no stiffness in a direction (a 0 Hz rigid-body mode), "
            "so no steady-state response exists there; give a restoring stiffness "
            f"({field} > 0)"
        )


#: an undamped mode is hit when |λ - Ω²| <= RESONANCE_RESOLUTION · n · eps · max|λ| (a few units of the
#: eigenvalues' rounding; λ = ω² [rad²/s²] of the n modes)
RESONANCE_RESOLUTION = 4.0


def receptance(system: LinearSystem, omega) -> np.ndarray:
    """Receptance H(Ω) = (K - Ω²M + iΩC)⁻¹ [rad/(N m)] at every excitation frequency.

    The harmonic steady state of eq. (31) of [1] is X = H(Ω) F.  Classically damped
    systems use the modal sum Σ φφᵀ/(ω² - Ω² + 2iζωΩ), which is infinite (not an
    error) at an undamped natural frequency: within :data:`RESONANCE_RESOLUTION` units of
    the eigenvalues' rounding of it.

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2], K [N m/rad] and C [N m s/rad], shape (n, n).
    omega : float or array_like [rad/s], shape (...)
        Excitation frequencies Ω, finite and >= 0.

    Returns
    -------
    ndarray, complex [rad/(N m)], shape (..., n, n)
        H(Ω) for each Ω.

    Raises
    ------
    ConfigError
        If a frequency is negative or not finite.
    """
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ConfigError("frequencies: must be finite and >= 0")
    m, k, c = system.mass_matrix, system.stiffness_matrix, system.damping_matrix
    if system.servo_states is None and is_classically_damped(system):
        lam, phi = generalized_eigh(k, m)
        cm = np.diag(phi.T @ c @ phi)
        den = lam - w[..., None] ** 2 + 1j * w[..., None] * cm
        # at an undamped natural frequency: the eigenvalues are known to n*eps*max|lambda| (the symmetric
        # eigensolver's backward error), so an excitation within that of a mode is the mode, infinite on
        # every CPU rather than a huge finite number on one BLAS kernel and inf on another
        zero = np.abs(den) <= RESONANCE_RESOLUTION * lam.size * np.finfo(float).eps * np.abs(lam).max(initial=0.0)
        # an extreme system (huge stiffness against tiny masses) may overflow to inf: returned as such, and the
        # CLI flags non-finite results (strict JSON: null + non_finite) instead of warning
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv = np.where(zero, np.inf, 1.0 / np.where(zero, 1.0, den))
            return np.einsum("ij,...j,kj->...ik", phi, inv, phi)
    dyn = system.dynamic_stiffness(w)
    try:
        return np.linalg.inv(dyn)
    except np.linalg.LinAlgError:
        # a singular dynamic stiffness (a rigid-body mode at 0 Hz, e.g. free motors with kp = 0):
        # the response there is infinite, as at an undamped resonance above; the others are solved
        out = np.full(dyn.shape, np.inf + 0j)
        for idx in np.ndindex(dyn.shape[:-2]):
            try:
                out[idx] = np.linalg.inv(dyn[idx])
            except np.linalg.LinAlgError:
                pass
        return out


def frequency_grid(
    system: LinearSystem, points: int = 1200, f_max_hz: float | None = None, f_min_hz: float = 0.0
) -> np.ndarray:
    """Excitation frequencies [rad/s] from f_min to f_max (default 1.6 × the highest natural frequency).

    The grid is refined around each natural frequency (±3 %, never exactly on
    it) so that resonance peaks are resolved.

    Parameters
    ----------
    system : LinearSystem
        The model whose natural frequencies set the default range and the refinement.
    points : int
        Number of evenly spaced base points, >= 3 (the refinement adds 60 per mode).
    f_max_hz : float [Hz], optional
        Highest frequency; None: 1.6 × the highest natural frequency.
    f_min_hz : float [Hz]
        Lowest frequency, 0 <= f_min_hz < f_max_hz.

    Returns
    -------
    ndarray [rad/s], shape (F,)
        Increasing, unique excitation frequencies.

    Raises
    ------
    ConfigError
        If the range is empty or negative, not finite, or ``points`` < 3.
    """
    lam, _ = generalized_eigh(system.stiffness_matrix, system.mass_matrix)
    wn = np.sqrt(np.clip(lam, 0.0, None))
    top = 2 * np.pi * f_max_hz if f_max_hz is not None else 1.6 * max(wn.max(), 1e-3)
    low = 2 * np.pi * f_min_hz
    if points < 3:
        raise ConfigError(f"points: need >= 3 frequencies (got {points})")
    if not (np.isfinite(low) and low >= 0):
        raise ConfigError(f"f_min_hz: must be finite and >= 0 Hz (got {f_min_hz})")
    if not (np.isfinite(top) and low < top):
        what = "f_max_hz" if f_max_hz is not None else "the default f_max_hz (1.6 x the highest natural frequency)"
        raise ConfigError(f"f_min_hz: must be < {what} = {top / (2 * np.pi):.6g} Hz (got {f_min_hz})")
    base = np.linspace(low, top, points)
    fine = (wn[:, None] * (1.0 + np.linspace(-0.03, 0.03, 60))[None, :]).ravel()
    grid = np.unique(np.concatenate([base, fine[(fine >= low) & (fine <= top)]]))
    return grid


def _find_peaks(omega: np.ndarray, amplitude: np.ndarray, natural=None, exact: bool = False) -> list[np.ndarray]:
    """Frequencies [rad/s] of the local maxima of each column of ``amplitude`` (shape (F, k)).

    Parameters
    ----------
    omega : ndarray, shape (F,)
        Increasing frequencies [rad/s].
    amplitude : ndarray, shape (F, k)
        Amplitudes (any unit) of k curves sampled at ``omega``.
    natural : array_like, optional
        Natural frequencies [rad/s].  When given, only resonance peaks are kept:
        the highest point of each "hill" (the stretch between two neighbouring
        local minima, or a grid end) that contains a natural frequency.  A hill
        without one -- the rise after an anti-resonance above the last mode, for
        instance -- is a local maximum of the amplitude but no resonance.
    exact : bool
        With ``natural``: report the natural frequency of the hill (the one nearest
        its highest point) instead of the grid point.  For an undamped system, whose
        amplitude is infinite exactly at the natural frequency.

    Returns
    -------
    list of ndarray [rad/s]
        One array of peak frequencies per column of ``amplitude``.
    """
    a = np.asarray(amplitude, dtype=float)
    w = np.asarray(omega, dtype=float)
    a = np.where(np.isfinite(a), a, np.finfo(float).max)
    inner = (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])
    if natural is None:
        return [w[1:-1][inner[:, j]] for j in range(a.shape[1])]
    wn = np.sort(np.asarray(natural, dtype=float).reshape(-1))
    minima = (a[1:-1] < a[:-2]) & (a[1:-1] <= a[2:])
    out = []
    for j in range(a.shape[1]):
        tops = np.flatnonzero(inner[:, j]) + 1
        bounds = np.concatenate([[0], np.flatnonzero(minima[:, j]) + 1, [w.size - 1]])
        hill = np.searchsorted(bounds, tops, side="right") - 1  # hill k spans bounds[k]..bounds[k + 1]
        peaks = []
        for k in np.unique(hill):
            lo, hi = w[bounds[k]], w[bounds[min(k + 1, bounds.size - 1)]]
            inside = wn[(wn >= lo) & (wn <= hi)]
            if inside.size == 0:
                continue
            top = tops[hill == k][np.argmax(a[tops[hill == k], j])]
            peaks.append(inside[np.argmin(np.abs(inside - w[top]))] if exact else w[top])
        out.append(np.asarray(peaks, dtype=float))
    return out


@dataclass(frozen=True)
@frozen_arrays
class FrequencyResponse(Plottable):
    """Steady-state complex amplitudes against excitation frequency.

    The harmonic steady state of eq. (31) of [1] at each excitation frequency.

    Attributes
    ----------
    system : LinearSystem
        The model the response was computed for.
    omega : ndarray, shape (F,)
        Excitation frequencies [rad/s].
    force : ndarray, shape (n,)
        Generalized force amplitude [N m].
    response : ndarray, shape (F, n), complex
        X(Ω) [rad]; q(t) = |X| sin(Ωt + arg X).
    tip : ndarray, shape (F, m), complex, or None
        Tip deflection amplitude [m].
    static : ndarray, shape (n,)
        K⁻¹F (least squares if K is singular) [rad].
    natural_frequencies : ndarray, shape (n,)
        Undamped natural frequencies [rad/s].
    label : str
        Description of the load.
    """

    system: LinearSystem
    omega: np.ndarray
    force: np.ndarray
    response: np.ndarray
    tip: np.ndarray | None
    static: np.ndarray
    natural_frequencies: np.ndarray
    label: str

    @property
    def freq_hz(self) -> np.ndarray:
        """Excitation frequencies [Hz]."""
        return self.omega / (2 * np.pi)

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """Natural frequencies of the undamped problem [Hz] (``natural_frequencies`` in rad/s)."""
        return self.natural_frequencies / (2 * np.pi)

    @property
    def amplitude(self) -> np.ndarray:
        """|X| [rad], shape (F, n)."""
        return np.abs(self.response)

    @property
    def phase(self) -> np.ndarray:
        """arg X [rad], shape (F, n) (response lags the force when negative)."""
        return np.angle(self.response)

    def table(self) -> tuple[list[str], list[list[float]]]:
        """The amplitudes as a table: ``freq_hz``, ``amplitude_<name>_<unit>`` per coordinate, ``amplitude_tip_x_m``.

        Returns
        -------
        header : list of str
        rows : list of list of float
            One row per frequency.
        """
        s = self.system
        header = ["freq_hz", *[f"amplitude_{nm}_{u}" for nm, u in zip(s.dof_names, s.dof_units)]] + (
            ["amplitude_tip_x_m"] if self.tip is not None else []
        )
        cols = [self.freq_hz, *self.amplitude.T] + ([np.abs(self.tip[:, 0])] if self.tip is not None else [])
        return header, [[float(x) for x in r] for r in np.column_stack(cols)]

    def to_csv(self) -> str:
        """:meth:`table` as CSV text (:func:`scaralab.outputs.serialize.csv_text`)."""
        return csv_text(*self.table())

    def peaks_hz(self) -> dict[str, list[float]]:
        """Resonance peaks of each coordinate's and the tip's amplitude [Hz].

        Only maxima on a resonance "hill" (one containing a natural frequency) count
        (:func:`_find_peaks`); undamped, a peak is the natural frequency itself.

        Returns
        -------
        dict of str to list of float
            Peak frequencies [Hz] per coordinate name (and ``tip_x``).
        """
        cols = [self.amplitude]
        names = list(self.system.dof_names)
        if self.tip is not None:
            cols.append(np.abs(self.tip[:, :1]))
            names.append("tip_x")
        undamped = not np.any(self.system.damping_matrix)
        peaks = _find_peaks(self.omega, np.concatenate(cols, axis=1), self.natural_frequencies, exact=undamped)
        return {nm: (p / (2 * np.pi)).tolist() for nm, p in zip(names, peaks)}

    def to_dict(self) -> dict:
        """JSON-ready amplitudes [rad, m] and phases [deg] per frequency [Hz].

        Returns
        -------
        dict
            Frequencies, amplitudes, phases, static response, peaks, damping and linear validity.
        """
        s = self.system
        out = {
            "model": s.name,
            "label": self.label,
            "freq_hz": self.freq_hz.tolist(),
            "omega_rad_s": self.omega.tolist(),
            "generalized_force_n_m": self.force.tolist(),
            "natural_frequencies_hz": (self.natural_frequencies / (2 * np.pi)).tolist(),
        }
        for i, (nm, unit) in enumerate(zip(s.dof_names, s.dof_units)):
            out[f"amplitude_{nm}_{unit}"] = self.amplitude[:, i].tolist()
            out[f"phase_{nm}_deg"] = np.degrees(self.phase[:, i]).tolist()
            out[f"static_{nm}_{unit}"] = float(self.static[i])
        if self.tip is not None:
            out["amplitude_tip_x_m"] = np.abs(self.tip[:, 0]).tolist()
            out["phase_tip_x_deg"] = np.degrees(np.angle(self.tip[:, 0])).tolist()
        out["peaks_hz"] = self.peaks_hz()
        out["damping"] = damping_of(s).to_dict()
        out["linear_validity"] = self.linear_validity.to_dict()
        return out

    @property
    def linear_validity(self):
        """:class:`~scaralab.vibration.validity.LinearValidity` of the largest steady-state amplitude over the grid."""
        return linear_validity(self.system, self.amplitude.max(axis=0, initial=0.0), "peak steady-state amplitude")

    def _repr_html_(self) -> str:
        """Notebook view: each response's peak frequencies, largest amplitude and static value."""
        s = self.system
        peaks = self.peaks_hz()
        rows = [
            [
                nm,
                u,
                ", ".join(f"{p:.5g}" for p in peaks[nm]),
                float(self.amplitude[:, i].max(initial=0.0)),
                float(self.static[i]),
            ]
            for i, (nm, u) in enumerate(zip(s.dof_names, s.dof_units))
        ]
        if self.tip is not None:
            tip = np.abs(self.tip[:, 0])
            rows.append(
                [
                    "tip_x",
                    "m",
                    ", ".join(f"{p:.5g}" for p in peaks["tip_x"]),
                    float(tip.max(initial=0.0)),
                    float((s.tip_matrix @ self.static)[0]),
                ]
            )
        return html_table(
            ["response", "unit", "peaks [Hz]", "largest amplitude [unit]", "static [unit]"],
            rows,
            f"Frequency response of {s.name} ({self.label}), {self.omega.size} frequencies "
            f"{self.freq_hz[0]:.4g}-{self.freq_hz[-1]:.4g} Hz",
        )


def frequency_response(system: LinearSystem, omega, force, label: str = "") -> FrequencyResponse:
    """Steady-state response to ``force · sin(Ωt)`` at every Ω (eq. (31) of [1], Fig. 12 text).

    Parameters
    ----------
    system : LinearSystem
        M [kg m^2], K [N m/rad], C [N m s/rad] and the tip matrix T [m/rad].
    omega : array_like, shape (F,)
        Excitation frequencies [rad/s], >= 0 (see :func:`frequency_grid`).
    force : array_like, shape (n,)
        Generalized force amplitude [N m] (:func:`scaralab.models.loads.generalized_force`).
    label : str
        Description of the load.

    Returns
    -------
    FrequencyResponse
        Complex amplitudes X = H(Ω) F [rad], the tip T X [m] and the static K⁻¹F.

    Raises
    ------
    ConfigError
        If ``force`` is not n finite numbers or a frequency is negative.

    Examples
    --------
    >>> from scaralab.models.linear_system import LinearSystem
    >>> s = LinearSystem([[1.0]], [[4.0]])
    >>> frequency_response(s, [0.0, 1.0], [1.0]).amplitude[:, 0].round(4).tolist()
    [0.25, 0.3333]
    """
    w = np.asarray(omega, dtype=float).reshape(-1)
    f = np.asarray(force, dtype=float).reshape(-1)
    if f.size != system.n or not np.all(np.isfinite(f)):
        raise ConfigError(f"force: need {system.n} finite generalized forces (got {f.tolist()})")
    with np.errstate(invalid="ignore", over="ignore"):
        x = receptance(system, w) @ f.astype(complex)
    tip = None if system.tip_matrix is None else x @ system.tip_matrix.T
    static = np.linalg.lstsq(system.stiffness_matrix, f, rcond=None)[0]
    lam, _ = generalized_eigh(system.stiffness_matrix, system.mass_matrix)
    for arr in (w, x, static):
        arr.setflags(write=False)
    return FrequencyResponse(system, w, f, x, tip, static, np.sqrt(np.clip(lam, 0, None)), label)
