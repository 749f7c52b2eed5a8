"""Parameter sweeps: natural frequencies and mode shapes over sweeps and grids (conclusion 1 of [1]).

Any robot field can be varied by its path (``"link1.mass"``, ``"link2.length"``,
``"payload.mass"``, ``"joints.stiffness"`` ...) through
:func:`vary` (:meth:`scaralab.robot.Scara.replace_path`), for any registered model.  Studies of
many variants over poses, with constraints, objectives and uncertainty, run on dask in
:mod:`scaralab.studies`, which makes its variants with the same :func:`vary`.  The
systems are built one per parameter value (robot construction validates each
one); the eigenproblems are then solved all at once (batched Cholesky
reduction).  Varying a link length keeps that link's centre of mass at the
same fraction of its length (mid-link for Table 1).

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", conclusion 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scaralab.errors import ConfigError
from scaralab.outputs.serialize import frozen_arrays
from scaralab.outputs.html import csv_html
from scaralab.robot.scara import check_numeric_path
import dataclasses
from scaralab.models.flexible_link import common_systems
from scaralab.models.registry import build_system, ModelOptions
from scaralab.models.eigen import generalized_eigh
from scaralab.vibration.modal import unit_first
from scaralab.outputs.plottable import Plottable

__all__ = ["SweepResult", "GridResult", "parameter_sweep", "parameter_grid", "vary"]


def _values(name: str, values) -> np.ndarray:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size < 1 or not np.all(np.isfinite(v)):
        raise ConfigError(f"{name}: need at least one finite value")
    return v


def _systems(robot, model, options, combos: list[list[tuple[str, float]]]):
    options = options or ModelOptions()
    robots = []
    for combo in combos:
        r = robot
        for path, val in combo:
            r = vary(r, path, float(val))
        robots.append(r)
    if model.startswith("flexible-link"):
        # one mesh and one reduction for every value, so the coordinates (and shapes) line up

        return common_systems(robots, model, options)
    return [build_system(r, model, options) for r in robots]


def vary(robot, path: str, value: float):
    """``robot.replace_path(path, value)``, except that a link length keeps the link's com/length ratio.

    The one way every parameter study (this module's sweeps, :mod:`scaralab.studies`) makes a
    variant of a robot: ``"link1.length"`` scales the centre of mass with the length (Table 1:
    mid-link); every other path, indexed ones such as ``"joints.stiffness[0]"`` included, is
    :meth:`scaralab.robot.Scara.replace_path`.

    Parameters
    ----------
    robot : Scara
    path : str
    value : float
        [SI unit of the field].

    Raises
    ------
    ConfigError
        For an unknown path or an invalid value (naming the field).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> vary(Scara.paper(), "link1.length", 0.5).link1.com
    0.25
    """
    check_numeric_path(path)  # a number of the robot: not its name, its bookkeeping or a joint range
    parts = path.split(".")
    if len(parts) == 2 and parts[0] in ("link1", "link2") and parts[1] == "length":
        link = getattr(robot, parts[0])
        if not (np.isfinite(value) and value > 0):
            raise ConfigError(f"{path}: must be > 0 m (got {value:g})")
        return robot.replace_path(parts[0], dataclasses.replace(link, length=value, com=link.com / link.length * value))
    return robot.replace_path(path, value)


def _solve(systems):
    m = np.stack([s.mass_matrix for s in systems])
    k = np.stack([s.stiffness_matrix for s in systems])
    lam, phi = generalized_eigh(k, m)
    return np.sqrt(np.clip(lam, 0.0, None)), unit_first(phi)


@dataclass(frozen=True)
@frozen_arrays
class SweepResult(Plottable):
    """Natural frequencies over a one-parameter sweep.

    Attributes
    ----------
    path : str
        Robot field varied.
    values : ndarray, shape (V,)
        Its values [SI].
    natural_frequencies : ndarray, shape (V, n)
        Natural frequencies [rad/s], ascending per value.
    mode_shapes : ndarray, shape (V, n, n)
        Mode shapes (columns, first component 1).
    model : str
        Registered model name.
    dof_names : tuple of str
        Names of the coordinates (rows of the mode shapes).
    """

    path: str
    values: np.ndarray
    natural_frequencies: np.ndarray
    mode_shapes: np.ndarray
    model: str
    dof_names: tuple

    @property
    def freq_hz(self) -> np.ndarray:
        """Natural frequencies [Hz], shape (V, n)."""
        return self.natural_frequencies / (2 * np.pi)

    def rows(self) -> list[list[float]]:
        """Table rows: value, f1..fn [Hz], then the mode-shape components 2..n of every mode.

        Returns
        -------
        list of list of float
            One row per value of the parameter.
        """
        out = []
        for i, v in enumerate(self.values):
            out.append([float(v), *self.freq_hz[i].tolist(), *self.mode_shapes[i, 1:, :].T.ravel().tolist()])
        return out

    def header(self) -> list[str]:
        """Column names of :meth:`rows`.

        Returns
        -------
        list of str
            The parameter path, ``f1_hz`` ... ``fn_hz``, then ``mode<j>_<coordinate>``.
        """
        n = self.natural_frequencies.shape[1]
        shapes = [f"mode{j + 1}_{nm}" for j in range(n) for nm in self.dof_names[1:]]
        return [self.path, *[f"f{j + 1}_hz" for j in range(n)], *shapes]

    def to_csv(self) -> str:
        """The table as CSV text.

        Returns
        -------
        str
            The :meth:`header` line and one line per :meth:`rows` entry.
        """
        lines = [",".join(self.header())]
        lines += [",".join(f"{x:.10g}" for x in r) for r in self.rows()]
        return "\n".join(lines) + "\n"

    def _repr_html_(self) -> str:
        """Notebook view of :meth:`to_csv` (:func:`scaralab.outputs.html.csv_html`)."""
        return csv_html(self.to_csv(), f"Natural frequencies of {self.model} against {self.path}")

    def to_dict(self) -> dict:
        """JSON-ready sweep.

        Returns
        -------
        dict
            Parameter and values, natural frequencies [rad/s, Hz] and mode shapes (mode-major).
        """
        return {
            "model": self.model,
            "parameter": self.path,
            "values": self.values.tolist(),
            "natural_frequencies_rad_s": self.natural_frequencies.tolist(),
            "natural_frequencies_hz": self.freq_hz.tolist(),
            "mode_shapes_layout": "mode-major per value: mode_shapes[v][j] is mode j+1 at values[v], one value "
            "per coordinate of dof_names (first component 1)",
            "mode_shapes": np.swapaxes(self.mode_shapes, -1, -2).tolist(),
            "dof_names": list(self.dof_names),
        }


@dataclass(frozen=True)
@frozen_arrays
class GridResult(Plottable):
    """Natural frequencies over a two-parameter grid.

    Attributes
    ----------
    paths : (str, str)
        The two robot fields varied.
    values : (ndarray (V1,), ndarray (V2,))
        Their values [SI unit of each field].
    natural_frequencies : ndarray, shape (V1, V2, n)
        Natural frequencies [rad/s], ascending per grid point.
    mode_shapes : ndarray, shape (V1, V2, n, n)
        Mode shapes (columns, first component 1).
    model : str
        Registered model name.
    dof_names : tuple of str
        Names of the coordinates (rows of the mode shapes).
    """

    paths: tuple
    values: tuple
    natural_frequencies: np.ndarray
    mode_shapes: np.ndarray
    model: str
    dof_names: tuple

    @property
    def freq_hz(self) -> np.ndarray:
        """[Hz], shape (V1, V2, n)."""
        return self.natural_frequencies / (2 * np.pi)

    def to_csv(self) -> str:
        """Long-format CSV: value1, value2, f1..fn [Hz].

        Returns
        -------
        str
            A header line and one line per grid point.
        """
        n = self.natural_frequencies.shape[-1]
        lines = [",".join([*self.paths, *[f"f{j + 1}_hz" for j in range(n)]])]
        for i, a in enumerate(self.values[0]):
            for k, b in enumerate(self.values[1]):
                lines.append(",".join(f"{x:.10g}" for x in (a, b, *self.freq_hz[i, k])))
        return "\n".join(lines) + "\n"

    def _repr_html_(self) -> str:
        """Notebook view of :meth:`to_csv` (:func:`scaralab.outputs.html.csv_html`)."""
        return csv_html(self.to_csv(), f"Natural frequencies of {self.model} over {' x '.join(self.paths)}")

    def to_dict(self) -> dict:
        """JSON-ready grid.

        Returns
        -------
        dict
            Parameter paths and values, natural frequencies [rad/s, Hz], shape (V1, V2, n).
        """
        return {
            "model": self.model,
            "parameters": list(self.paths),
            "values": [v.tolist() for v in self.values],
            "natural_frequencies_rad_s": self.natural_frequencies.tolist(),
            "natural_frequencies_hz": self.freq_hz.tolist(),
            "dof_names": list(self.dof_names),
        }


def parameter_sweep(robot, path: str, values, model: str = "paper", options=None) -> SweepResult:
    """Natural frequencies and mode shapes while one robot field takes ``values``.

    Parameters
    ----------
    robot : Scara
        The robot varied (the other fields keep their values).
    path : str
        Field path for :meth:`Scara.replace_path`, e.g. ``"link1.mass"``.
    values : array_like, shape (V,)
        Values in SI units.
    model : str
        Registered model name (:data:`scaralab.models.registry.MODELS`).
    options : ModelOptions, optional
        Pose and model options passed to :func:`scaralab.models.registry.build_system`.

    Returns
    -------
    SweepResult
        Natural frequencies [rad/s] and mode shapes per value.

    Raises
    ------
    ConfigError
        For an unknown path or an invalid value (naming the field).

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> r = parameter_sweep(Scara.paper(), "link2.mass", [1.0, 2.0])
    >>> r.freq_hz.shape
    (2, 2)
    """
    v = _values(path, values)
    systems = _systems(robot, model, options, [[(path, x)] for x in v])
    omega, shapes = _solve(systems)
    return SweepResult(path, v, omega, shapes, model, systems[0].dof_names)


def parameter_grid(robot, paths: tuple[str, str], values1, values2, model: str = "paper", options=None) -> GridResult:
    """Natural frequencies and mode shapes over the grid ``values1 × values2`` of two robot fields.

    Parameters
    ----------
    robot : Scara
        The robot varied.
    paths : tuple of (str, str)
        Two different field paths for :meth:`Scara.replace_path`.
    values1 : array_like, shape (V1,)
        Values of the first field [SI].
    values2 : array_like, shape (V2,)
        Values of the second field [SI].
    model : str
        Registered model name (:data:`scaralab.models.registry.MODELS`).
    options : ModelOptions, optional
        Pose and model options passed to :func:`scaralab.models.registry.build_system`.

    Returns
    -------
    GridResult
        Natural frequencies [rad/s], shape (V1, V2, n), and mode shapes.

    Raises
    ------
    ConfigError
        For not exactly two different paths, an unknown path or an invalid value.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> g = parameter_grid(Scara.paper(), ("link1.mass", "link2.mass"), [1.0, 2.0], [1.0, 2.0, 3.0])
    >>> g.natural_frequencies.shape
    (2, 3, 2)
    """
    if len(paths) != 2:
        raise ConfigError("parameter grid: need exactly two parameter paths")
    if paths[0] == paths[1]:
        raise ConfigError(f"parameter grid: need two different parameters (got {paths[0]!r} twice)")
    a = _values(paths[0], values1)
    b = _values(paths[1], values2)
    combos = [[(paths[0], x), (paths[1], y)] for x in a for y in b]
    systems = _systems(robot, model, options, combos)
    omega, shapes = _solve(systems)
    n = omega.shape[-1]
    return GridResult(
        tuple(paths),
        (a, b),
        omega.reshape(a.size, b.size, n),
        shapes.reshape(a.size, b.size, n, n),
        model,
        systems[0].dof_names,
    )
