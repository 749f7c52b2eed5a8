"""Resonance check: natural frequencies against excitation frequencies and their harmonics.

Conclusion 2 of [1]: "it is necessary to ensure in the design of the SCARA
robot that the resonant and excitation frequencies are not close to each
other".  For every natural frequency f_n and every excitation h·f_e (a base
rate f_e, e.g. a pick-and-place cycle rate, and its harmonics h = 1..H) the
signed offset is ``(h f_e - f_n) / f_n`` and the separation margin its size,
``margin = |h f_e - f_n| / f_n >= 0`` (:data:`MARGIN_DEFINITION`).  The status is
``"ok"`` when ``margin >= band`` and ``"inside band"`` when ``margin < band``
(default band 20 %): a margin and its status cannot contradict each other.

For a damped system the natural frequencies are those of its oscillatory
poles, |λ| / 2π (the undamped-equivalent frequency of each damped mode;
overdamped modes, real poles, cannot resonate and are left out); for an
undamped one they are the frequencies of K φ = λ M φ, the same numbers.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", conclusion 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaralab.errors import ConfigError
from scaralab.outputs import html_table
from scaralab.outputs.serialize import csv_text, frozen_arrays
from scaralab.models.linear_system import LinearSystem
from scaralab.vibration.modal import modal_analysis, ModalResult
from scaralab.outputs.plottable import Plottable

__all__ = [
    "ResonanceResult",
    "resonance_check",
    "DEFAULT_BAND",
    "MAX_HARMONICS",
    "MARGIN_DEFINITION",
    "STATUS_OK",
    "STATUS_INSIDE",
]

#: Default half-width of the avoidance band around each natural frequency (±20 %).
DEFAULT_BAND = 0.2
#: Most harmonics of an excitation checked (``resonance --harmonics``, a study's ``evaluations.harmonics``).
MAX_HARMONICS = 1000

#: The definition printed with every margin (text and JSON).
MARGIN_DEFINITION = (
    "margin = |h f_e - f_n| / f_n (the separation of the excitation h f_e from the natural frequency "
    "f_n, >= 0); status ok when margin >= band, inside band when margin < band; offset = "
    "(h f_e - f_n) / f_n says on which side (negative: below f_n)"
)
STATUS_OK = "ok"
STATUS_INSIDE = "inside band"


@dataclass(frozen=True)
@frozen_arrays
class ResonanceResult(Plottable):
    """Separation margins of every (mode, excitation, harmonic).

    Attributes
    ----------
    natural_hz : ndarray, shape (n,)
        Natural frequencies [Hz].
    excitation_hz : ndarray, shape (E,)
        Base excitation frequencies [Hz].
    harmonics : ndarray, shape (H,)
        Harmonic orders 1..H.
    band : float
        Relative half-width of the avoidance band.
    offset : ndarray, shape (n, E, H)
        Signed (h f_e - f_n) / f_n (negative: the excitation is below f_n).
    model : str
        Name of the model the natural frequencies belong to.
    frequency_source : str
        Where ``natural_hz`` comes from (the undamped problem or the damped poles).
    """

    natural_hz: np.ndarray
    excitation_hz: np.ndarray
    harmonics: np.ndarray
    band: float
    offset: np.ndarray
    model: str
    frequency_source: str = "natural frequencies given"

    @property
    def margin(self) -> np.ndarray:
        """Separation margin |h f_e - f_n| / f_n >= 0, shape (n, E, H) (:data:`MARGIN_DEFINITION`)."""
        return np.abs(self.offset)

    @property
    def exciting_hz(self) -> np.ndarray:
        """h·f_e [Hz], shape (E, H)."""
        return self.excitation_hz[:, None] * self.harmonics[None, :]

    @property
    def flagged(self) -> np.ndarray:
        """margin < band (status "inside band"), shape (n, E, H)."""
        return self.margin < self.band

    @property
    def ok(self) -> bool:
        """No excitation inside any band."""
        return not bool(self.flagged.any())

    def closest(self) -> list[dict]:
        """For each mode the nearest excitation: its frequency, harmonic and margin.

        Returns
        -------
        list of dict
            One per mode: frequencies [Hz], harmonic, margin and signed offset [-], side and status.
        """
        out = []
        for j, fn in enumerate(self.natural_hz):
            flat = self.margin[j].argmin()
            e, h = np.unravel_index(flat, self.margin[j].shape)
            inside = bool(self.margin[j, e, h] < self.band)
            out.append(
                {
                    "mode": j + 1,
                    "natural_frequency_hz": float(fn),
                    "excitation_hz": float(self.excitation_hz[e]),
                    "harmonic": int(self.harmonics[h]),
                    "exciting_frequency_hz": float(self.exciting_hz[e, h]),
                    "margin": float(self.margin[j, e, h]),
                    "offset": float(self.offset[j, e, h]),
                    "side": "below" if self.offset[j, e, h] < 0 else "above",
                    "inside_band": inside,
                    "status": STATUS_INSIDE if inside else STATUS_OK,
                }
            )
        return out

    def rows(self) -> list[list]:
        """Flagged combinations: mode, f_n [Hz], f_e [Hz], harmonic, h f_e [Hz], margin [%] (>= 0).

        Returns
        -------
        list of list
            One row per flagged (mode, excitation, harmonic).
        """
        out = []
        for j, e, h in zip(*np.nonzero(self.flagged)):
            out.append(
                [
                    int(j + 1),
                    float(self.natural_hz[j]),
                    float(self.excitation_hz[e]),
                    int(self.harmonics[h]),
                    float(self.exciting_hz[e, h]),
                    100.0 * float(self.margin[j, e, h]),
                ]
            )
        return out

    def to_csv(self) -> str:
        """The flagged combinations (:meth:`rows`) as CSV text: ``mode, natural_hz, excitation_hz, harmonic,
        exciting_hz, margin_percent``."""
        return csv_text(
            ["mode", "natural_hz", "excitation_hz", "harmonic", "exciting_hz", "margin_percent"], self.rows()
        )

    def _repr_html_(self) -> str:
        """Notebook view: each mode's nearest excitation and its margin (:func:`scaralab.outputs.html_table`)."""
        rows = [
            [
                c["mode"],
                c["natural_frequency_hz"],
                c["excitation_hz"],
                c["harmonic"],
                c["exciting_frequency_hz"],
                100.0 * c["margin"],
                c["side"],
                c["status"],
            ]
            for c in self.closest()
        ]
        return html_table(
            ["mode", "f_n [Hz]", "f_e [Hz]", "harmonic", "h f_e [Hz]", "margin [%]", "side", "status"],
            rows,
            f"Resonance check of {self.model}: band ±{100 * self.band:g} %",
        )

    def to_dict(self) -> dict:
        """JSON-ready check.

        Returns
        -------
        dict
            Frequencies [Hz], margins and offsets [-], shape (n, E, H), the closest excitations and the flagged ones.
        """
        return {
            "model": self.model,
            "natural_frequencies_hz": self.natural_hz.tolist(),
            "natural_frequencies_source": self.frequency_source,
            "excitation_frequencies_hz": self.excitation_hz.tolist(),
            "harmonics": self.harmonics.tolist(),
            "band_fraction": self.band,
            "margin_definition": MARGIN_DEFINITION,
            "margins": self.margin.tolist(),
            "offsets": self.offset.tolist(),
            "ok": self.ok,
            "closest": self.closest(),
            "flagged": [
                dict(
                    zip(
                        (
                            "mode",
                            "natural_frequency_hz",
                            "excitation_hz",
                            "harmonic",
                            "exciting_frequency_hz",
                            "margin_percent",
                        ),
                        r,
                    )
                )
                for r in self.rows()
            ],
        }


def resonance_check(source, excitation_hz, harmonics: int = 1, band: float = DEFAULT_BAND) -> ResonanceResult:
    """Separation margins between natural frequencies and excitations.

    Parameters
    ----------
    source : LinearSystem, ModalResult or array_like
        A system (its natural frequencies are computed), a modal result, or
        natural frequencies [Hz] directly.  A damped system's frequencies are
        |λ| / 2π of its oscillatory poles.
    excitation_hz : float or array_like
        Base excitation frequencies [Hz], > 0 (e.g. a cycle rate).
    harmonics : int
        Number of harmonics H >= 1 of each base frequency to check.
    band : float
        Relative half-width of the avoidance band, 0 < band < 1.

    Returns
    -------
    ResonanceResult
        Signed offsets and margins [-], shape (n, E, H), and the flagged combinations.

    Raises
    ------
    ConfigError
        For an excitation frequency <= 0 or not finite, ``harmonics`` not a
        positive integer, ``band`` outside (0, 1), or a natural frequency <= 0
        (a rigid-body mode).

    Examples
    --------
    >>> r = resonance_check([10.0], [9.0], harmonics=2)
    >>> r.margin.round(3).tolist(), r.offset.round(3).tolist()
    ([[[0.1, 0.8]]], [[[-0.1, 0.8]]])
    >>> r.ok, r.closest()[0]["status"]
    (False, 'inside band')
    """
    model = "natural frequencies"
    where = "natural frequencies given"
    if isinstance(source, LinearSystem):
        source = modal_analysis(source)
    if isinstance(source, ModalResult):
        model = source.system.name
        if source.system.is_damped:
            osc = np.array([k == "oscillatory" for k in source.pole_kinds], dtype=bool)
            fn = source.pole_natural_frequencies[osc] / (2 * np.pi)
            where = "oscillatory poles of the damped system, |lambda|/2pi (overdamped modes, real poles, left out)"
        else:
            fn = source.freq_hz
            where = "undamped problem K phi = lambda M phi"
    else:
        fn = np.asarray(source, dtype=float).reshape(-1)
    fe = np.asarray(excitation_hz, dtype=float).reshape(-1)
    if fe.size < 1 or not np.all(np.isfinite(fe)) or np.any(fe <= 0):
        raise ConfigError(f"excitation frequencies: need finite values > 0 Hz (got {fe.tolist()})")
    if int(harmonics) != harmonics or harmonics < 1:
        raise ConfigError(f"harmonics: must be an integer >= 1 (got {harmonics})")
    if not (np.isfinite(band) and 0 < band < 1):
        raise ConfigError(f"band: must satisfy 0 < band < 1 (got {band})")
    if np.any(fn <= 0):
        raise ConfigError("natural frequencies: the check needs frequencies > 0 (the system has a rigid-body mode)")
    h = np.arange(1, int(harmonics) + 1)
    offset = (fe[None, :, None] * h[None, None, :] - fn[:, None, None]) / fn[:, None, None]
    return ResonanceResult(fn, fe, h, float(band), offset, model, where)
