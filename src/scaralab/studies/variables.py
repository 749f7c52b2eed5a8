"""Design variables: the variants of a study, block by block.

A variant is the base robot with every variable set (:func:`vary`, the one variant maker of every
parameter study, :mod:`scaralab.vibration.sweeps`).  The result has one axis per grid variable
and one ``sample`` axis for the variables with a distribution; a *block* is a rectangular region
of it (a tuple of slices), evaluated by one task.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from scaralab.errors import ScaraError
from scaralab.vibration.sweeps import vary
from scaralab.studies.uq import unit_samples

__all__ = ["vary", "sample_table", "block_values", "variant_robots", "blocks"]


def sample_table(spec: Any) -> tuple[np.ndarray, np.ndarray]:
    """Unit coordinates and values of the sampled variables.

    Parameters
    ----------
    spec : StudySpec
        The study (its sampled variables and ``sampling`` n, method, seed).

    Returns
    -------
    u : ndarray, shape (N, ds)
        Unit-hypercube coordinates (seeded: the same study file gives the same samples).
    x : ndarray, shape (N, ds)
        Values [SI] through each variable's inverse CDF.
    """
    sv = spec.sampled_variables
    if not sv:
        return np.zeros((0, 0)), np.zeros((0, 0))
    u = unit_samples(spec.sampling["n"], len(sv), spec.sampling["method"], spec.sampling["seed"])
    x = np.column_stack([v.distribution.inv(u[:, i]) for i, v in enumerate(sv)])
    return u, x


def block_values(spec: Any, region: tuple, samples: np.ndarray) -> np.ndarray:
    """Variable values of every variant in ``region``, shape (Vb, d), in C order of the region.

    Columns follow ``spec.variables`` (file order).

    Parameters
    ----------
    spec : StudySpec
        The study (grid and sampled variables).
    region : tuple of slice
        The block: one slice per grid axis, then one over the samples (:func:`blocks`).
    samples : ndarray, shape (N, ds)
        Values of the sampled variables [SI] (:func:`sample_table`).

    Returns
    -------
    ndarray, shape (Vb, d)
        Values [SI] of every variable for every variant of the block (the label's index for a label
        variable such as the shaper type).
    """
    grid = spec.grid_variables
    # a label variable (the shaper type) gives the index of its label
    axes = [
        (np.arange(len(v.values), dtype=float) if v.labels else np.asarray(v.values))[region[i]]
        for i, v in enumerate(grid)
    ]
    if spec.sampled_variables:
        axes.append(np.arange(spec.n_samples)[region[len(grid)]])
    mesh = np.meshgrid(*axes, indexing="ij") if axes else []
    flat = [m.ravel() for m in mesh]
    n = flat[0].size if flat else 1
    cols = {}
    for i, v in enumerate(grid):
        cols[v.path] = flat[i]
    if spec.sampled_variables:
        idx = flat[len(grid)].astype(int)
        for j, v in enumerate(spec.sampled_variables):
            cols[v.path] = samples[idx, j]
    return np.column_stack([cols[v.path] for v in spec.variables]) if spec.variables else np.zeros((n, 0))


def variant_robots(robot: Any, paths: tuple, values: np.ndarray) -> tuple[list, list]:
    """The robot of each row of ``values``; a combination that no valid robot has gives ``None``.

    Parameters
    ----------
    robot : Scara
        The base robot.
    paths : tuple of str
        Field paths of the columns (:meth:`scaralab.robot.Scara.replace_path`).
    values : ndarray, shape (Vb, d)
        Values [SI] per variant and path.

    Returns
    -------
    robots : list of Scara or None, length Vb
    reasons : list of str
        The first error of each invalid combination (e.g. a payload offset beyond a shortened link 2).
    """
    robots, reasons = [], []
    for row in values:
        r = robot
        try:
            for path, x in zip(paths, row):
                r = vary(r, path, float(x))
        except ScaraError as exc:
            robots.append(None)
            reasons.append(str(exc))
            continue
        robots.append(r)
    return robots, reasons


def blocks(shape: tuple, chunk: int) -> tuple[tuple, list]:
    """Split ``shape`` into blocks of at most about ``chunk`` variants (trailing axes filled first).

    Parameters
    ----------
    shape : tuple of int
        Variants per axis of the study.
    chunk : int
        Wanted variants per block (>= 1).

    Returns
    -------
    chunks : tuple of int
        Block size per axis (the zarr chunk shape).
    regions : list of tuple of slice
        Every block, in C order; its index is the block number kept in the store.
    """
    if not shape:
        return (), [()]
    sizes = []
    left = max(1, int(chunk))
    for n in reversed(shape):
        c = max(1, min(n, left))
        sizes.append(c)
        left = max(1, left // c)
    sizes = tuple(reversed(sizes))
    ranges = [[slice(lo, min(lo + c, n)) for lo in range(0, n, c)] for n, c in zip(shape, sizes)]
    return sizes, [tuple(r) for r in itertools.product(*ranges)]
