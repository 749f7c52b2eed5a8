"""Figures of the flexible-link arm: each mode drawn as the arm with its deformed links,
and the Craig–Bampton reduced model converging to the full one.  Each takes a result
object and an optional ``ax`` and returns the :class:`matplotlib.figure.Figure`."""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.plotting.layout import new_axes
from scaralab.plotting.registry import draws

__all__ = ["plot_deformed_modes", "plot_reduction_convergence", "plot_link_lowering"]

_SHORT = {
    "link1_bending": "link 1",
    "link2_bending": "link 2",
    "quill_bending": "quill",
    "joint_torsion": "joints",
    "servo": "servo",
    "rigid-body": "rigid body",
}


@draws("scaralab.models.flexible_link.systems.FlexibleLinkModes")
def plot_deformed_modes(result: Any, ax: Any = None, modes: int | None = None, amplitude: float = 0.15) -> Any:
    """The arm in plan view with its deformed links, one panel per mode.

    Parameters
    ----------
    result : FlexibleLinkModes
        From :func:`scaralab.models.flexible_link.flexible_link_modes`.
    ax : Axes or array of Axes, optional
        Draws the first ``len(ax)`` modes into the given axes (one axes: mode 1).
    modes : int, optional
        Number of modes drawn (default: every converged mode, at most 6).
    amplitude : float
        Largest drawn displacement as a fraction of the reach [-] (shapes have arbitrary scale).

    Returns
    -------
    matplotlib.figure.Figure
    """
    system = result.system
    arm = system.metadata["flexible_arm"]
    q1, q2 = system.metadata["q1_rad"], system.metadata["q2_rad"]
    count = min(result.natural_frequencies_hz.size, 6 if modes is None else int(modes))
    if ax is None:
        ncols = min(count, 3)
        nrows = int(np.ceil(count / ncols))
        fig, axes = new_axes(None, nrows=nrows, ncols=ncols, figsize=(4.0 * ncols, 3.8 * nrows))
        axes = np.atleast_1d(axes).ravel()
    else:
        axes = np.atleast_1d(ax).ravel()
        fig = axes[0].figure
    reach = sum(arm.link_lengths)
    dom = result.dominant()
    for j, a in enumerate(axes[:count]):
        pts = arm.node_displacements(q1, q2, result.mode_shapes[:, j])
        peak = max(float(np.abs(d).max()) for _, d in pts.values())
        scale = amplitude * reach / max(peak, 1e-300)
        for nm, colour in (("link1", "C0"), ("link2", "C2")):
            rest, disp = pts[nm]
            a.plot(
                rest[:, 0], rest[:, 1], "-", color="0.6", lw=3, alpha=0.6, label="undeformed" if nm == "link1" else None
            )
            d = rest + scale * disp
            a.plot(d[:, 0], d[:, 1], "-", color=colour, lw=2, label=f"{nm} deformed")
        rest, disp = pts["quill"]
        tool = rest + scale * disp
        a.plot([d[-1, 0], tool[0, 0]], [d[-1, 1], tool[0, 1]], "-", color="C3", lw=1, alpha=0.7)
        a.plot(tool[:, 0], tool[:, 1], "o", color="C3", ms=6, label="tool point (quill tip)")
        a.plot(0, 0, "ks", ms=7)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        frac = result.participation[j]
        parts = ", ".join(
            f"{_SHORT[n]} {100 * f:.0f}%"
            for n, f in zip(("link1_bending", "link2_bending", "quill_bending", "joint_torsion", "servo"), frac)
            if np.isfinite(f) and f >= 0.05
        )
        a.set_title(
            f"mode {j + 1}: {result.natural_frequencies_hz[j]:.4g} Hz ({_SHORT.get(dom[j], dom[j])})\n{parts}",
            fontsize=9,
        )
        a.grid(True, alpha=0.3)
        if j == 0:
            a.legend(fontsize=7, loc="best")
    for a in axes[count:]:
        a.set_visible(False)
    if ax is None:
        fig.suptitle(f"Modes of the flexible-link arm, plan view (strain-energy shares)\n{system.name}", fontsize=10)
    return fig


@draws("scaralab.models.flexible_link.convergence.ReductionStudy")
def plot_reduction_convergence(study: Any, ax: Any = None) -> Any:
    """Relative error of the reduced model's lowest frequencies against fixed-interface modes per beam.

    Parameters
    ----------
    study : ReductionStudy
        From :func:`scaralab.models.flexible_link.reduction_convergence`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (None: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_axes(ax)
    err = np.abs(study.relative_error)
    floor = 1e-16
    for j in range(err.shape[1]):
        ax.semilogy(
            study.modes, np.maximum(err[:, j], floor), "o-", lw=1.5, label=f"mode {j + 1} ({study.full_hz[j]:.4g} Hz)"
        )
    ax.axhline(1e-3, color="0.3", ls="--", lw=0.9, label="0.1 %")
    ax.set_xlabel("fixed-interface modes per beam (Craig–Bampton)")
    ax.set_ylabel("|f_reduced − f_full| / f_full")
    ax.set_title("Reduced model converging to the full finite-element model")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_link_lowering(q2_deg: Any, rigid_hz: Any, flexible_hz: Any, ax: Any = None, title: str = "") -> Any:
    """Rigid-link (dashed) and flexible-link (solid) frequencies against the elbow angle.

    Parameters
    ----------
    q2_deg : array_like, shape (N,)
        Elbow angles [deg].
    rigid_hz : array_like, shape (N, r)
        Frequencies of the rigid-link model [Hz].
    flexible_hz : array_like, shape (N, k)
        The lowest frequencies of the flexible-link model [Hz].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (None: a new figure).
    title : str, optional
        Axes title (empty: a default title).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_axes(ax)
    rigid_hz = np.asarray(rigid_hz)
    flexible_hz = np.asarray(flexible_hz)
    for j in range(flexible_hz.shape[1]):
        ax.plot(q2_deg, flexible_hz[:, j], "-", color=f"C{j}", lw=1.8, label=f"flexible links, mode {j + 1}")
    for j in range(rigid_hz.shape[1]):
        ax.plot(q2_deg, rigid_hz[:, j], "--", color=f"C{j}", lw=1.2, label=f"rigid links, mode {j + 1}")
    ax.set_xlabel("elbow angle q2 [deg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_yscale("log")
    ax.set_title(title or "Rigid-link and flexible-link modes against the elbow angle")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig
