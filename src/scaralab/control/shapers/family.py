"""The shaper family by name, for a design frequency in Hz: the ``scaralab shaper`` entry point.

:func:`shaper_of_type` checks the design frequency and the band against :data:`SHAPER_FREQ_RANGE_HZ`
and builds one of :data:`SHAPER_FAMILY`: a closed form (:func:`scaralab.control.shapers.design.make_shaper`)
or the SI shaper over a band (:func:`scaralab.control.shapers.robust.si`).
"""

from __future__ import annotations

import math

from scaralab.errors import ConfigError
from scaralab.control.shapers.design import make_shaper
from scaralab.control.shapers.robust import si
from scaralab.control.shapers.sequence import Shaper

__all__ = [
    "SHAPER_FAMILY",
    "shaper_of_type",
]


#: the whole family of `scaralab shaper --type`; all but "si" have closed forms and can be scheduled
SHAPER_FAMILY = ("zv", "mzv", "zvd", "zvdd", "ei", "2hump_ei", "3hump_ei", "si")


#: Design frequencies a shaper is made for [Hz]: a robot's modes lie far inside 1 mHz .. 100 kHz; outside it
#: the impulse times are meaningless (and 2 pi f overflows to inf near 1e308 Hz).
SHAPER_FREQ_RANGE_HZ: tuple[float, float] = (1e-3, 1e5)


def shaper_of_type(
    kind: str, freq_hz: float, damping_ratio: float = 0.0, band_hz: tuple[float, float] | None = None
) -> Shaper:
    """A shaper of the family by name, for a design frequency in Hz (the ``scaralab shaper`` entry point).

    Parameters
    ----------
    kind : str
        One of :data:`SHAPER_FAMILY`.
    freq_hz : float
        Design frequency [Hz], within :data:`SHAPER_FREQ_RANGE_HZ` (for ``si`` without ``band_hz``: the
        centre of a ±20 % band).
    damping_ratio : float
        Design damping ratio, 0 <= ζ < 1 (EI family: within its curve fit's range).
    band_hz : (float, float), optional
        The SI band [Hz], within :data:`SHAPER_FREQ_RANGE_HZ`; only for ``si``.

    Returns
    -------
    Shaper
    """
    if kind not in SHAPER_FAMILY:
        raise ConfigError(f"type: must be one of {', '.join(SHAPER_FAMILY)} (got {kind!r})")
    f = float(freq_hz)
    f_lo, f_hi = SHAPER_FREQ_RANGE_HZ
    if not (math.isfinite(f) and f_lo <= f <= f_hi):
        raise ConfigError(f"freq_hz: must be between {f_lo:g} and {f_hi:g} Hz (got {freq_hz!r})")
    if band_hz is not None and not all(f_lo <= float(b) <= f_hi for b in band_hz):
        raise ConfigError(f"band_hz: must lie between {f_lo:g} and {f_hi:g} Hz (got {band_hz!r})")
    if kind == "si":
        lo, hi = band_hz if band_hz is not None else (f / 1.2, f * 1.2)
        return si(2.0 * math.pi * lo, 2.0 * math.pi * hi, damping_ratio)
    if band_hz is not None:
        raise ConfigError("band_hz: only the si shaper is designed for a band")
    return make_shaper(kind, 2.0 * math.pi * f, damping_ratio)
