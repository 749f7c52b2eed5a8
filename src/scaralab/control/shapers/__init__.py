"""Input shapers (the ZV ... three-hump EI family, SI, multi-mode) designed from the modes of the servo-driven arm.

The package is split by job: :mod:`~scaralab.control.shapers.sequence` (the impulse sequence
:class:`Shaper`, multi-mode convolution, shaping a sampled signal), :mod:`~scaralab.control.shapers.design`
(the closed forms for one mode: ZV, MZV, ZVD, ZVDD, EI, two- and three-hump EI, and :func:`make_shaper` by
name), :mod:`~scaralab.control.shapers.robust` (the SI shaper over a band and its linear-programme
search), :mod:`~scaralab.control.shapers.measures` (the residual vibration V(ω, ζ), the sensitivity curves,
the 5 % band, smoothing and :class:`ShaperFigures`), :mod:`~scaralab.control.shapers.family` (the family
by name in Hz, the ``scaralab shaper`` entry point) and :mod:`~scaralab.control.shapers.modes` (the
closed-loop modes of the servo-driven arm at a pose and :func:`design_shaper` on them).  Every public
name, and the named policy constants beside them, is importable from the package itself.
"""

from __future__ import annotations

from scaralab.control.shapers.sequence import convolve, shape_signal, Shaper
from scaralab.control.shapers.design import (
    EI_MAX_ZETA,
    SCHEDULABLE,
    SHAPERS,
    V_TOL,
    design_damping,
    ei,
    ei2,
    ei3,
    make_shaper,
    mzv,
    zv,
    zvd,
    zvdd,
)
from scaralab.control.shapers.measures import (
    band_below,
    residual_vibration,
    same_instant_residual,
    sensitivity_curves,
    SensitivityCurves,
    shaper_figures,
    ShaperFigures,
    smoothing,
)
from scaralab.control.shapers.robust import SI_MAX_DAMPING, si
from scaralab.control.shapers.family import SHAPER_FAMILY, shaper_of_type
from scaralab.control.shapers.modes import closed_loop_modes, design_shaper, Mode

# the named policy constants beside the public names (importable here, not in __all__)
from scaralab.control.shapers.design import EI2_MAX_ZETA  # noqa: F401
from scaralab.control.shapers.design import EI3_MAX_ZETA  # noqa: F401
from scaralab.control.shapers.measures import CURVE_POINTS  # noqa: F401
from scaralab.control.shapers.measures import CURVE_SPAN  # noqa: F401
from scaralab.control.shapers.measures import DEFAULT_SMOOTHING_ACCEL  # noqa: F401
from scaralab.control.shapers.measures import HUMP_ALLOWANCE  # noqa: F401
from scaralab.control.shapers.robust import SI_MAX_IMPULSES  # noqa: F401
from scaralab.control.shapers.family import SHAPER_FREQ_RANGE_HZ  # noqa: F401

__all__ = [
    "SHAPERS",
    "Shaper",
    "Mode",
    "SensitivityCurves",
    "zv",
    "zvd",
    "ei",
    "make_shaper",
    "convolve",
    "residual_vibration",
    "same_instant_residual",
    "SI_MAX_DAMPING",
    "shape_signal",
    "closed_loop_modes",
    "design_shaper",
    "design_damping",
    "EI_MAX_ZETA",
    "sensitivity_curves",
    "SHAPER_FAMILY",
    "SCHEDULABLE",
    "V_TOL",
    "mzv",
    "zvdd",
    "ei2",
    "ei3",
    "si",
    "shaper_of_type",
    "band_below",
    "smoothing",
    "ShaperFigures",
    "shaper_figures",
]
