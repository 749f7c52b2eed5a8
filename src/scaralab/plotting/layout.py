"""The axes of a figure: new figures and panel grids without pyplot, and equal-aspect limits.

Shared by every topic module of :mod:`scaralab.plotting` (and the report's composite figures).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["STACKED_MARGINS_IN", "fixed_grid", "new_axes", "equal_aspect_limits"]

#: margins left, right, bottom, top and gaps between panels [inch] of panels stacked over one shared x axis (time,
#: frequency) with a title on top: room for six-character tick labels and a one-line axis label on the left
STACKED_MARGINS_IN = (0.9, 0.12, 0.5, 0.32, 0.0, 0.15)


def fixed_grid(fig: Any, nrows: int, ncols: int, margins_in: tuple[float, float, float, float, float, float]) -> Any:
    """A grid of panels at fixed margins and gaps, for a figure without a layout engine.

    Constrained layout measures every text around every panel twice before the figure is drawn (on a figure
    of many panels, most of its drawing time); a figure whose surrounding texts do not depend on the data can
    place its panels at fixed distances instead.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure without a layout engine.
    nrows, ncols : int
        Panels per column and per row.
    margins_in : tuple of float
        ``(left, right, bottom, top, width_gap, height_gap)`` [inch]: the figure's margins and the gaps
        between panels.

    Returns
    -------
    matplotlib.gridspec.GridSpec
        The grid (``grid.subplots(...)`` makes the panels).
    """
    width, height = fig.get_size_inches()
    left, right, bottom, top, wgap, hgap = margins_in
    cell_w = (width - left - right - (ncols - 1) * wgap) / ncols
    cell_h = (height - bottom - top - (nrows - 1) * hgap) / nrows
    return fig.add_gridspec(
        nrows,
        ncols,
        left=left / width,
        right=1.0 - right / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        wspace=wgap / cell_w,
        hspace=hgap / cell_h,
    )


def new_axes(
    ax: Any = None,
    *,
    nrows: int = 1,
    ncols: int = 1,
    figsize: tuple[float, float] = (6.4, 4.4),
    margins_in: tuple[float, float, float, float, float, float] | None = None,
    **kw: Any,
) -> tuple[Any, Any]:
    """The figure and axes to draw into.

    Parameters
    ----------
    ax : matplotlib.axes.Axes or None
        Axes given by the caller: drawn into as they are, their figure returned.
    nrows, ncols : int
        Grid of a new figure's axes (only when ``ax`` is None).
    figsize : tuple of float
        Size of a new figure [inch].
    margins_in : tuple of float, optional
        ``(left, right, bottom, top, width_gap, height_gap)`` [inch]: a new figure's panels at these fixed
        margins and gaps (:func:`fixed_grid`), for a figure whose surrounding texts do not depend on the data;
        default: constrained layout.
    **kw
        Passed to :meth:`matplotlib.figure.Figure.subplots` (e.g. ``sharex``).

    Returns
    -------
    fig : matplotlib.figure.Figure
        ``ax.figure`` when ``ax`` is given, else a new Figure (constrained layout unless ``margins_in``,
        not known to pyplot).
    axes : Axes or ndarray of Axes
        ``ax`` itself, or the new figure's axes as :meth:`Figure.subplots` returns them.
    """
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure  # local: heavy (matplotlib)

    if margins_in is not None:
        fig = Figure(figsize=figsize)
        return fig, fixed_grid(fig, nrows, ncols, margins_in).subplots(**kw)
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, **kw)
    return fig, axes


#: the smallest span an axis is given, relative to the largest magnitude drawn on it (and at least this much of
#: one unit): a path that does not move in x (a full circle sampled at its start and end) still gets an axis
_MIN_SPAN_RELATIVE = 1e-3


def equal_aspect_limits(ax: Any, x: Any, y: Any) -> None:
    """Equal-aspect axes around the points (x, y), never with a degenerate range.

    Matplotlib's ``set_aspect("equal", adjustable="datalim")`` warns ("identical low and high
    xlims") when the data do not extend in x or in y; then both axes are set to one square
    around the data, its side the larger span, at least :data:`_MIN_SPAN_RELATIVE` of the
    largest |coordinate| (and of one unit).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    x, y : array_like, shape (n,)
        Every point drawn (non-finite ones ignored), in the axes' data unit.
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size == 0:
        return
    floor = _MIN_SPAN_RELATIVE * max(1.0, float(np.max(np.abs(x))), float(np.max(np.abs(y))))
    sx, sy = float(np.ptp(x)), float(np.ptp(y))
    if sx > floor and sy > floor:
        ax.set_aspect("equal", adjustable="datalim")
        return
    half = 0.55 * max(sx, sy, floor)
    cx, cy = 0.5 * (float(x.min()) + float(x.max())), 0.5 * (float(y.min()) + float(y.max()))
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal", adjustable="box")
    ax.locator_params(nbins=4)  # offset tick labels of a small span stay apart
