"""The report's sections built side by side in worker processes, their figures encoded there.

The sections are independent (each is a function ``(robot, options) -> Section`` of its own inputs), so
:func:`built_sections` can run them in a pool of :func:`report_workers` processes
(``SCARALAB_REPORT_WORKERS=2``; forked after the heavy modules are imported, so they share them) and hand
them back in report order.  A worker renders each figure to the files the report writes (PNG at
:data:`REPORT_PNG_DPI`, SVG with ``options.svg``) and returns a :class:`scaralab.outputs.RenderedFigure` in
its place, so no Figure crosses the process boundary; any other callable a section holds (e.g. a figure
drawn on request) is evaluated in the worker too.  By default, on a platform without ``fork``, or with
``SCARALAB_REPORT_WORKERS=1``, the sections run in this process, one after the other: on the shared 2-core
machine of the measurements two workers were slower (:func:`report_workers`).  The files are the same
either way (tested).
"""

from __future__ import annotations

import functools
import importlib
import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, Iterator

from scaralab.outputs import RenderedFigure

__all__ = ["REPORT_PNG_DPI", "WORKERS_ENV", "report_workers", "built_sections"]

REPORT_PNG_DPI = 110  # resolution of the report's PNG figures [dots per inch]
WORKERS_ENV = "SCARALAB_REPORT_WORKERS"  # environment variable: worker processes of the report (1: none)
MAX_WORKERS = 8  # SCARALAB_REPORT_WORKERS is capped here
DEFAULT_WORKERS = 1  # in one process unless SCARALAB_REPORT_WORKERS asks for more (see report_workers)
#: relative build time of the slow sections on the Table 1 robot: submitted first, so the pool stays busy
_COST = {"residual_map_section": 6.0, "control_section": 4.0, "verification_section": 3.0,
         "kinematics_section": 3.0, "vibration_section": 3.0, "flexible_section": 1.5}


#: the heavy modules every section uses, imported before the workers fork (each would import them again)
_PRELOAD = ("matplotlib.figure", "matplotlib.backends.backend_agg", "scipy.linalg", "scipy.integrate", "scipy.optimize",
            "scipy.interpolate", "scipy.signal", "sympy", "mujoco", "plotly.graph_objects", "numba")


def report_workers(n_sections: int) -> int:
    """How many worker processes build the report's sections.

    Parameters
    ----------
    n_sections : int
        Sections to build.

    Returns
    -------
    int
        ``SCARALAB_REPORT_WORKERS`` when set (>= 1; at most the sections), else 1: measured on a shared 2-core
        machine, two workers took more wall time than one process (each loads numba's kernels and encodes
        and pickles its figures, and the cores were busy anyway: docs/performance.md); 1 where processes
        cannot be forked.
    """
    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    env = os.environ.get(WORKERS_ENV, "").strip()
    try:
        wanted = max(1, int(env)) if env else DEFAULT_WORKERS
    except ValueError:
        wanted = 1
    return max(1, min(wanted, MAX_WORKERS, n_sections))


def _returns(value: Any) -> Any:
    return value


def _portable(section: Any, svg: bool) -> Any:
    """The section with its figures rendered and every other callable evaluated (so it pickles)."""
    formats: tuple = (("png", REPORT_PNG_DPI),) + ((("svg", None),) if svg else ())
    section.figures = {name: RenderedFigure.of(fig, formats) for name, fig in section.figures.items()}
    for key, value in vars(section).items():
        if isinstance(value, dict) and any(callable(v) for v in value.values()):
            setattr(section, key, {k: functools.partial(_returns, v()) if callable(v) else v
                                   for k, v in value.items()})
    return section


def _section_function(spec: str) -> Any:
    module, name = spec.split(":")
    return getattr(importlib.import_module(module), name)


def _build(spec: str, robot: Any, options: Any) -> Any:
    return _portable(_section_function(spec)(robot, options), bool(getattr(options, "svg", False)))


def built_sections(robot: Any, options: Any, specs: list[str], workers: int | None = None) -> Iterator[tuple[str, Any]]:
    """``(spec, Section)`` of every section, in the order of ``specs``, built by worker processes.

    Parameters
    ----------
    robot : Scara
        The robot of the report.
    options : ReportOptions
        Shared options.
    specs : list of str
        ``"module:function"`` of each section.
    workers : int, optional
        Worker processes (default :func:`report_workers`); 1 builds them here, one after the other.

    Yields
    ------
    tuple of (str, Section)
        Each section as soon as it and those before it are built; with workers, its figures are
        :class:`~scaralab.outputs.RenderedFigure` objects.
    """
    n = report_workers(len(specs)) if workers is None else max(1, int(workers))
    if n <= 1 or len(specs) <= 1:
        for spec in specs:
            yield spec, _section_function(spec)(robot, options)
        return
    for name in _PRELOAD:  # imported once here, so the forked workers share them instead of importing each
        try:
            importlib.import_module(name)
        except ImportError:  # a preload only saves the workers an import; a missing module is imported (and
            pass             # fails with its own error) in the section that needs it
    pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork"))
    finished = False
    try:
        order = sorted(range(len(specs)), key=lambda i: -_COST.get(specs[i].split(":")[-1], 1.0))
        futures: dict[int, Future] = {i: pool.submit(_build, specs[i], robot, options) for i in order}
        for i, spec in enumerate(specs):
            yield spec, futures[i].result()
        finished = True
    finally:
        if not finished:  # an error or an interruption: the other sections are not waited for
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
        pool.shutdown(wait=finished, cancel_futures=True)
