"""Design studies: parameter sweeps and uncertainty over many robot variants, on dask.

Modules: spec (the study file), variables (design variables by robot path), evaluations (what is
computed per variant, vectorised over variants and poses), execution (dask: in process or on a
dask.distributed cluster; zarr stores that resume), results (the xarray Dataset, constraints,
the Pareto set) and uq (distributions, sampling, Monte Carlo, polynomial chaos, Sobol indices).

dask, xarray, zarr, chaospy and SALib are imported only inside these modules' functions; the
names below are resolved on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "StudySpec": "spec",
    "load_study": "spec",
    "study_from_dict": "spec",
    "Variable": "spec",
    "EVALUATIONS": "evaluations",
    "run_study": "execution",
    "open_study": "execution",
    "StudyResult": "results",
    "pareto_mask": "results",
    "Distribution": "uq",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
