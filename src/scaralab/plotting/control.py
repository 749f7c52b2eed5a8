"""Figures of the vibration-suppression study: move histories, overlays, shaper sensitivity."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from scaralab.control.settling import deviation_floors, format_bounded, round_up, stated_resolution
from scaralab.plotting.layout import STACKED_MARGINS_IN, fixed_grid, new_axes
from scaralab.plotting.registry import draws

__all__ = ["plot_move", "plot_overlay", "plot_comparison", "plot_sensitivity"]


def _thin(n: int, max_points: int = 1200) -> slice:
    """Every k-th sample so a line has at most ``max_points`` (1 ms histories are dense)."""
    return slice(None, None, max(1, n // max_points))


def _draw_floors(ax: Any, results: Sequence[Any], bottom: float, floors: list[float]) -> None:
    """One grey line per distinct floor, named in the legend (a numerical resolution, or the plot floor)."""
    lines: dict[tuple[str, float], list[str]] = {}
    for r, f in zip(results, floors):
        res = stated_resolution(r)
        kind = "resolution" if res and res >= bottom else "plot"
        lines.setdefault((kind, float(f"{round_up(f):.2g}") if kind == "resolution" else f), []).append(r.label)
    for (kind, level), labels in lines.items():
        if kind == "plot":
            text = f"plot floor {level:g} mm (smaller deviations drawn on it)"
        else:
            who = f": {', '.join(labels)}" if len(lines) > 1 else ""
            text = f"numerical resolution {level:g} mm (below it not resolved{who})"
        ax.axhline(level, color="grey", ls="-", lw=0.6, alpha=0.6, label=text)
    ax.set_ylim(bottom=bottom)


def _bounded(value: float, resolution: float) -> str:
    return format_bounded(value, resolution, 3)


@draws("scaralab.control.moves.result.MoveResult")
def plot_move(result: Any, ax: Any = None) -> Any:
    """Tool-point deviation from the target [mm] and joint torques [N m] of one move.

    The deviation is drawn on a log axis down to the result's numerical resolution
    (or 1 % of the settling band when it states none), with the settling band and
    the end of the reference.

    Parameters
    ----------
    result : scaralab.control.moves.MoveResult
        The simulated move (``t`` [s], ``deviation_mm`` [mm], ``tau`` [N m], shape (n, 2),
        ``band_mm``, ``reference_end_s``, ``resolution_mm``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw the deviation panel into (the torque panel is then left out);
        None: a new figure with both panels.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    if ax is None:
        fig, axes = new_axes(nrows=2, figsize=(7.0, 5.6), sharex=True, margins_in=STACKED_MARGINS_IN)
        ax_dev, ax_tau = axes
    else:
        fig, ax_dev, ax_tau = ax.figure, ax, None
    k = _thin(result.t.size)
    bottom, (floor,) = deviation_floors([result])
    ax_dev.semilogy(result.t[k], np.maximum(result.deviation_mm[k], floor), label="|p − p_target|")
    ax_dev.axhline(result.band_mm, color="k", ls="--", lw=0.8, label=f"±{result.band_mm:g} mm band")
    ax_dev.axvline(result.reference_end_s, color="grey", ls=":", lw=0.8, label="reference ends")
    _draw_floors(ax_dev, [result], bottom, [floor])
    ax_dev.set_ylabel("tool-point deviation from target [mm]")
    ax_dev.set_title(
        f"{result.label}: residual {_bounded(result.residual_amplitude_mm, stated_resolution(result))} mm "
        f"({result.controller})"
    )
    ax_dev.legend(fontsize=8)
    ax_dev.grid(True, which="both", alpha=0.3)
    if ax_tau is not None:
        ax_tau.plot(result.t[k], result.tau[k, 0], label="joint 1")
        ax_tau.plot(result.t[k], result.tau[k, 1], label="joint 2")
        ax_tau.set_xlabel("time [s]")
        ax_tau.set_ylabel("motor torque, link side [N m]")
        ax_tau.legend(fontsize=8)
        ax_tau.grid(True, alpha=0.3)
    else:
        ax_dev.set_xlabel("time [s]")
    return fig


def plot_overlay(results: Sequence[Any], ax: Any = None, title: str | None = None) -> Any:
    """Tool-point deviation from the final target [mm] of several moves, time after each reference ends.

    Each curve stops at its own numerical resolution; moves simulated on the
    linearised model are drawn dashed.

    Parameters
    ----------
    results : sequence of scaralab.control.moves.MoveResult
        The moves to compare (the first one's settling band is drawn).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    title : str, optional
        Axes title; None: "Residual vibration after the move".

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(11.0, 5.4))
    bottom, floors = deviation_floors(results) if results else (0.0, [])
    for r, floor in zip(results, floors):
        after = np.flatnonzero(r.t >= r.reference_end_s - 1e-12)
        after = after[_thin(after.size)]
        linear = "linearised" in getattr(r, "model", "")
        ax.semilogy(
            r.t[after] - r.reference_end_s,
            np.maximum(r.deviation_mm[after], floor),
            ls="--" if linear else "-",
            lw=1.2,
            label=f"{r.label}{' (linear model)' if linear else ''}: "
            f"{_bounded(r.residual_amplitude_mm, stated_resolution(r))} mm",
        )
    if results:
        ax.axhline(results[0].band_mm, color="k", ls="--", lw=0.8, label=f"±{results[0].band_mm:g} mm band")
        _draw_floors(ax, results, bottom, floors)
    ax.set_xlabel("time after the reference ends [s]")
    ax.set_ylabel("tool-point deviation from target [mm]")
    ax.set_title(title or "Residual vibration after the move")
    # outside the axes: the best methods' curves run along the bottom of the axes, where an inside
    # legend would hide them
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(True, which="both", alpha=0.3)
    return fig


@draws("scaralab.control.comparison.Comparison")
def plot_comparison(comp: Any, ax: Any = None) -> Any:
    """Tool-point deviation [mm] of every stable nominal run of a comparison overlaid (:func:`plot_overlay`).

    A diverged run (``stable`` false) has no residual curve to draw: the table and the JSON say it is unstable.

    Parameters
    ----------
    comp : scaralab.control.comparison.Comparison
        The comparison (``results``: method -> MoveResult, ``description``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    return plot_overlay([r for r in comp.results.values() if r.stable], ax, f"Residual vibration: {comp.description}")


@draws("scaralab.control.shapers.measures.SensitivityCurves")
def plot_sensitivity(curves: Any, ax: Any = None) -> Any:
    """Residual vibration [%] against the ratio of actual to design frequency, one curve per shaper.

    Parameters
    ----------
    curves : scaralab.control.shapers.SensitivityCurves
        ``frequency_ratio`` [-], shape (n,), ``vibration`` (shaper name -> residual
        vibration fraction [-], shape (n,)) and ``zeta`` [-].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(6.8, 4.4))
    for name, v in curves.vibration.items():
        ax.plot(curves.frequency_ratio, 100.0 * v, label=name.upper())
    ax.axhline(5.0, color="k", ls="--", lw=0.8, label="5 % tolerance")
    for r in (0.8, 1.2):
        ax.axvline(r, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("actual / design natural frequency [-]")
    ax.set_ylabel("residual vibration [% of unshaped]")
    ax.set_title(f"Shaper sensitivity curves (ζ = {curves.zeta:.3g}; dotted: ±20 %)")
    ax.set_ylim(0.0, 100.0)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


@draws("scaralab.control.shapers.measures.ShaperFigures")
def plot_shaper(figures: Any, ax: Any = None) -> Any:
    """Sensitivity curve of one shaper: residual vibration [%] against frequency [Hz], with its 5 % band.

    Parameters
    ----------
    figures : scaralab.control.shapers.ShaperFigures
        :func:`scaralab.control.shapers.shaper_figures` (``curve_freq_hz`` [Hz] and ``curve_residual`` [-],
        shape (n,): the curve drawn).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_axes(ax, figsize=(6.8, 4.4))
    f0 = figures.design_freq_hz
    ax.plot(figures.curve_freq_hz, 100.0 * figures.curve_residual, label=figures.shaper.name.upper())
    ax.axhline(5.0, color="k", ls="--", lw=0.8, label="5 %")
    lo, hi = figures.band_5pct_hz
    if np.isfinite(lo):
        ax.axvspan(lo, hi, color="tab:green", alpha=0.15, label=f"5 % band {lo:.3g}-{hi:.3g} Hz")
    ax.axvline(f0, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("plant natural frequency [Hz]")
    ax.set_ylabel("residual vibration [% of unshaped]")
    ax.set_title(
        f"{figures.shaper.name.upper()} at {f0:.3g} Hz, ζ = {figures.damping_ratio:.3g} "
        f"(duration {1e3 * figures.shaper.duration:.1f} ms)"
    )
    ax.set_ylim(0.0, 100.0)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


#: the residual map's layout [inch]: margins left, right (colour bar and its label), bottom, top (title), the gaps
#: between panels (width, height: the two-line panel titles), and the colour bar (offset from the panels, width)
_MAP_LAYOUT_IN = (0.9, 1.45, 0.5, 0.62, 0.14, 0.42, (0.45, 0.14))


@draws("scaralab.control.residual_map.ResidualMap")
def plot_residual_map(rmap: Any, ax: Any = None, method: str = "scheduled") -> Any:
    """Residual amplitude over the workspace, one panel per method (rows: branches), one log colour scale.

    Parameters
    ----------
    rmap : ResidualMap
        :func:`scaralab.control.residual_map.residual_map`.
    ax : matplotlib Axes, optional
        Draw only ``method`` into it (circles elbow-down, triangles elbow-up).
    method : str
        The method of the single-axes map.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import LogNorm  # local: heavy (matplotlib)
    from matplotlib.figure import Figure  # local: heavy (matplotlib)

    if ax is not None:
        m = rmap.methods.index(method)
        vals = np.maximum(rmap.residual_mm[m], max(rmap.resolution_mm, 1e-9))
        norm = LogNorm(vmin=float(np.nanmin(vals)), vmax=max(float(np.nanmax(vals)), float(np.nanmin(vals)) * 1.01))
        sc = None
        for b, marker in (("elbow-down", "o"), ("elbow-up", "^")):
            sel = np.array([br == b for br in rmap.branch])
            if sel.any():
                sc = ax.scatter(
                    rmap.end_xy[sel, 0],
                    rmap.end_xy[sel, 1],
                    c=vals[sel],
                    norm=norm,
                    cmap="viridis",
                    marker=marker,
                    s=28,
                    label=b,
                )
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(
            f"{method}: residual [mm], worst {_bounded(float(rmap.residual_mm[m].max()), rmap.resolution_mm)}",
            fontsize=9,
        )
        ax.legend(fontsize=7)
        if sc is not None:
            ax.figure.colorbar(sc, ax=ax, label="residual amplitude [mm]")
        return ax.figure
    branches = sorted(set(rmap.branch), key=lambda b: b != "elbow-down")
    nm, nb = len(rmap.methods), len(branches)
    # a fixed layout (margins and gaps in inches, _MAP_LAYOUT_IN): the texts around the panels do not depend on
    # the arm (positions within +-1.5 m, fixed labels), and constrained layout cost 0.7 s on these 13 axes
    width, height = 2.6 * nm + 1.0, 2.6 * nb + 0.6
    right, bottom, top, bar = _MAP_LAYOUT_IN[1], _MAP_LAYOUT_IN[2], _MAP_LAYOUT_IN[3], _MAP_LAYOUT_IN[6]
    fig = Figure(figsize=(width, height))
    axes = np.atleast_2d(fixed_grid(fig, nb, nm, _MAP_LAYOUT_IN[:6]).subplots(squeeze=False, sharex=True, sharey=True))
    floor = max(rmap.resolution_mm, 1e-9)
    vals = np.maximum(rmap.residual_mm, floor)
    norm = LogNorm(vmin=float(np.nanmin(vals)), vmax=float(np.nanmax(vals)))
    reach = float(np.abs(rmap.end_xy).max()) * 1.05
    sc = None
    for i, b in enumerate(branches):
        sel = np.array([br == b for br in rmap.branch])
        for m, name in enumerate(rmap.methods):
            ax = axes[i, m]
            pts = rmap.end_xy[sel]
            sc = ax.scatter(pts[:, 0], pts[:, 1], c=vals[m, sel], norm=norm, cmap="viridis", s=28)
            j = int(np.nanargmax(np.where(sel, rmap.residual_mm[m], -np.inf)))
            ax.plot(*rmap.end_xy[j], marker="x", color="red", ms=8)
            ax.set_aspect("equal")
            ax.set_xlim(-reach, reach)
            ax.set_ylim(-reach, reach)
            ax.set_title(f"{name}\nworst {_bounded(float(rmap.residual_mm[m, j]), rmap.resolution_mm)} mm", fontsize=8)
            if m == 0:
                ax.set_ylabel(f"{b}\ny [m]")
            if i == len(branches) - 1:
                ax.set_xlabel("x [m]")
    if sc is not None:  # the colour bar right of the panels, over 80 % of their height
        span = (height - bottom - top) * 0.8
        cax = fig.add_axes(
            (
                (width - right + bar[0]) / width,
                (bottom + 0.1 * (height - bottom - top)) / height,
                bar[1] / width,
                span / height,
            )
        )
        fig.colorbar(sc, cax=cax, label="residual amplitude [mm]")
    fig.suptitle(
        f"Residual after a {1e3 * 0.3:g} mm move ending at each point ({rmap.kind}; red x: worst)",
        fontsize=9,
        y=1.0 - 0.06 / height,
        va="top",
    )
    return fig
