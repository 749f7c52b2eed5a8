"""Figures of design studies: main effects of an output against each variable, Sobol indices."""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.plotting.layout import new_axes
from scaralab.plotting.registry import draws

__all__ = ["plot_main_effects", "plot_sobol", "plot_study"]


def _label(result: Any, name: str) -> str:
    unit = result.dataset[name].attrs.get("units", "1")
    return f"{name} [{unit}]" if unit not in ("1", "") else name


def plot_main_effects(result: Any, ax: Any = None, *, output: str | None = None, variable: str | None = None) -> Any:
    """Mean of ``output`` against each design variable, averaged over all the others.

    Parameters
    ----------
    result : StudyResult
    ax : matplotlib.axes.Axes, optional
        Draw the effect of one variable (``variable``, default the first) into it.  Without it a
        new figure has one panel per variable, sharing the output axis.
    output : str, optional
        Default: :meth:`StudyResult.default_output`.
    variable : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    output = output or result.default_output()
    paths = [v.path for v in result.spec.variables]
    names = [variable or paths[0]] if ax is not None else paths
    if ax is not None:
        fig, axes = new_axes(ax)
        axes = [axes]
    else:
        n = len(names)
        fig, axes = new_axes(None, ncols=n, figsize=(max(4.0, 3.4 * n), 3.6), sharey=True, squeeze=False)
        axes = list(axes[0])
    units = {v.path: v.unit for v in result.spec.variables}
    sampled = {v.path for v in result.spec.sampled_variables}
    labels = {v.path for v in result.spec.variables if v.labels}
    for a, name in zip(axes, names):
        x, y = result.main_effect(output, name)
        # a label variable (the shaper type): one marker per label, no line between them
        a.plot(
            x,
            y,
            "o" if name in labels else "o-" if name not in sampled else "s--",
            lw=1.6,
            ms=6 if name in labels else 4,
        )
        unit = units.get(name, "1")
        a.set_xlabel(name if name in labels else f"{name} [{unit}]" + (" (binned samples)" if name in sampled else ""))
        a.grid(True, alpha=0.3)
    axes[0].set_ylabel(f"mean {_label(result, output)}")
    if ax is None:
        fig.suptitle(f"Main effects on {output}: {result.spec.name}")
    else:
        axes[0].set_title(f"Main effect of {names[0]} on {output}")
    return fig


def plot_sobol(result: Any, ax: Any = None, *, output: str | None = None) -> Any:
    """First-order and total Sobol indices of ``output`` per parameter (bars, one pair per parameter).

    Uses the polynomial chaos indices when present, else the Saltelli (SALib) estimates; a study
    without them draws the main effects instead.

    Parameters
    ----------
    result : StudyResult
        A finished study.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new figure.
    output : str, optional
        The output whose indices are drawn (default the first UQ output).

    Returns
    -------
    matplotlib.figure.Figure
    """
    ds = result.dataset
    if "sobol_first" not in ds:
        return plot_main_effects(result, ax=ax, output=output)
    output = output or ds["output"].values.tolist()[0]
    methods = ds["uq_method"].values.tolist()
    method = "pce" if "pce" in methods else ("saltelli" if "saltelli" in methods else methods[0])
    s1 = ds["sobol_first"].sel(uq_method=method, output=output).values
    st = ds["sobol_total"].sel(uq_method=method, output=output).values
    params = ds["parameter"].values.tolist()
    fig, ax = new_axes(ax, figsize=(max(5.0, 1.3 * len(params) + 2.5), 3.8))
    x = np.arange(len(params))
    ax.bar(x - 0.2, np.nan_to_num(s1), 0.4, label="first order")
    ax.bar(x + 0.2, np.nan_to_num(st), 0.4, label="total")
    ax.set_xticks(x, params, rotation=20, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("Sobol index [-]")
    ax.set_title(f"Sobol indices of {output} ({method})")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    return fig


@draws("scaralab.studies.results.StudyResult")
def plot_study(
    result: Any, ax: Any = None, *, kind: str = "effects", output: str | None = None, variable: str | None = None
) -> Any:
    """Main effects of ``output`` against each variable, or (``kind="sobol"``) the Sobol indices.

    Parameters
    ----------
    result : scaralab.studies.results.StudyResult
        The finished study.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new figure.
    kind : {"effects", "sobol"}
        Main effects (:func:`plot_main_effects`) or Sobol indices (:func:`plot_sobol`).
    output : str, optional
        The output drawn (default :meth:`~scaralab.studies.results.StudyResult.default_output`).
    variable : str, optional
        The variable drawn into ``ax`` (main effects; default the first).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    if kind == "sobol":
        return plot_sobol(result, ax=ax, output=output)
    return plot_main_effects(result, ax=ax, output=output, variable=variable)
