"""Input shapers (the ZV ... three-hump EI family, SI, multi-mode) designed from the modes of the servo-driven arm.

The theory and the sources are in :mod:`scaralab.control.shapers.design`.  The public names, and the named
policy constants beside them, are importable from the package itself.
"""

from __future__ import annotations

from scaralab.control.shapers.design import (EI_MAX_ZETA, SCHEDULABLE, SHAPERS, SHAPER_FAMILY, SI_MAX_DAMPING, V_TOL,
                                             band_below, closed_loop_modes, convolve, design_damping, design_shaper,
                                             ei, ei2, ei3, make_shaper, Mode, mzv, residual_vibration,
                                             same_instant_residual, sensitivity_curves, SensitivityCurves,
                                             shape_signal, Shaper, shaper_figures, shaper_of_type, ShaperFigures, si,
                                             smoothing, zv, zvd, zvdd)
# the named policy constants beside the public names (importable here, not in __all__)
from scaralab.control.shapers.design import CURVE_POINTS, CURVE_SPAN, DEFAULT_SMOOTHING_ACCEL  # noqa: F401
from scaralab.control.shapers.design import EI2_MAX_ZETA, EI3_MAX_ZETA, HUMP_ALLOWANCE  # noqa: F401
from scaralab.control.shapers.design import SHAPER_FREQ_RANGE_HZ, SI_MAX_IMPULSES  # noqa: F401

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
