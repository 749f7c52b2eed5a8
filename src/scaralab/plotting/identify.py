"""Figures of identification: stability diagram, measured vs model FRF, frequency vs q2.

Every function returns a :class:`matplotlib.figure.Figure` built directly (no
pyplot state); pass ``ax`` to draw into an existing axes (the stability diagram
and the frequency curve) or a pair of axes (the FRF overlay: magnitude, phase).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from scaralab.errors import ConfigError
from scaralab.plotting.layout import new_axes
from scaralab.plotting.registry import draws

__all__ = ["plot_stability", "plot_frf_overlay", "plot_frequency_vs_q2", "plot_pose_modes", "plot_identification"]


def _figure(
    ax: Any, nrows: int = 1, figsize: tuple[float, float] = (6.4, 4.4), sharex: bool = False
) -> tuple[Any, Any]:
    if ax is not None and isinstance(ax, (list, tuple, np.ndarray)):
        return ax[0].figure, ax
    return new_axes(ax, nrows=nrows, figsize=figsize, sharex=sharex) if ax is None else new_axes(ax)


@draws("scaralab.vibration.identify.estimator.StabilityDiagram")
def plot_stability(diagram: Any, ax: Any = None, selected_hz: Sequence[float] = ()) -> Any:
    """Stability diagram: LSCF poles per model order over the summed FRF magnitude.

    Markers: ``o`` stable in frequency and damping, ``+`` stable in frequency only,
    ``.`` new; vertical lines at the chosen poles ``selected_hz`` [Hz].

    Parameters
    ----------
    diagram : StabilityDiagram
    ax : matplotlib.axes.Axes, optional
    selected_hz : sequence of float

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax)
    for n, f, sf, sd in zip(diagram.orders, diagram.freq_hz, diagram.stable_frequency, diagram.stable_damping):
        new = ~sf
        fonly = sf & ~sd
        ax.plot(f[new], np.full(new.sum(), n), ".", color="0.6", ms=3)
        ax.plot(f[fonly], np.full(fonly.sum(), n), "+", color="tab:blue", ms=5)
        ax.plot(f[sd], np.full(sd.sum(), n), "o", mfc="none", color="tab:red", ms=5)
    for f in selected_hz:
        ax.axvline(float(f), color="k", lw=0.8, ls="--")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("model order")
    ax.set_xlim(*diagram.band_hz)
    ax.set_title(f"stability diagram: {diagram.label}" if diagram.label else "stability diagram", fontsize=10)
    twin = ax.twinx()
    twin.semilogy(diagram.freq_axis_hz, diagram.frf_sum, color="0.3", lw=0.8)
    twin.set_ylabel("sum of normalised |H| [-]")
    from matplotlib.lines import Line2D  # local: heavy (matplotlib)

    ax.legend(
        handles=[
            Line2D([], [], marker="o", mfc="none", color="tab:red", ls="", label="stable f, zeta"),
            Line2D([], [], marker="+", color="tab:blue", ls="", label="stable f"),
            Line2D([], [], marker=".", color="0.6", ls="", label="new"),
            Line2D([], [], color="k", ls="--", label="chosen"),
        ],
        fontsize=8,
        loc="upper left",
    )
    return fig


_UNITS = {"receptance": "m/N", "mobility": "m/(s N)", "accelerance": "m/(s^2 N)"}


def plot_frf_overlay(result: Any, pose: int = 0, ax: Any = None) -> Any:
    """Measured FRFs at pose ``pose`` against the model before and after updating: magnitude and phase.

    Parameters
    ----------
    result : IdentificationResult
    pose : int
        Index of the pose (0-based).
    ax : pair of Axes, one Axes (the magnitude panel only) or None (a new figure)

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = _figure(ax, nrows=2, figsize=(6.8, 5.6), sharex=True)
    if isinstance(axes, (list, tuple, np.ndarray)):
        mag, ph = axes[0], axes[1]
    else:
        mag, ph = axes, None
    s = result.stage1[pose]
    f = s.freq_axis_hz
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red"]
    dots = slice(None, None, max(1, f.size // 400))  # at most ~400 measured points per curve (light SVG)
    for o, pair in enumerate(s.pairs):
        c = colors[o % len(colors)]
        meas = s.measured[o]
        after = result.model_frfs_after[pose][o]
        before = result.model_frfs_before[pose][o]
        mag.semilogy(f[dots], np.abs(meas[dots]), ".", color=c, ms=2, alpha=0.6, label=f"H{pair} measured")
        mag.semilogy(f, np.abs(after), "-", color=c, lw=1.2, label=f"H{pair} updated model")
        mag.semilogy(f, np.abs(before), ":", color=c, lw=0.9)
        if ph is not None:
            ph.plot(f[dots], np.degrees(np.angle(meas[dots])), ".", color=c, ms=2, alpha=0.6)
            ph.plot(f, np.degrees(np.angle(after)), "-", color=c, lw=1.2)
    mag.set_ylabel(f"|H| [{_UNITS.get(s.quantity, '')}]")
    mag.set_title(f"{s.label}: measured (dots), updated model (lines), start model (dotted)", fontsize=9)
    mag.legend(fontsize=7, ncol=2)
    if ph is None:
        mag.set_xlabel("frequency [Hz]")
        return fig
    ph.set_ylabel("phase [deg]")
    ph.set_xlabel("frequency [Hz]")
    ph.set_ylim(-185, 185)
    return fig


def plot_frequency_vs_q2(result: Any, ax: Any = None) -> Any:
    """Model natural frequencies over the elbow angle, before and after updating, with the measured modes.

    Parameters
    ----------
    result : IdentificationResult
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure(ax)
    q2 = np.degrees(result.curve_q2)
    for j in range(result.curve_after_hz.shape[1]):
        ax.plot(
            q2, result.curve_after_hz[:, j], "-", color="tab:blue", lw=1.2, label="updated model" if j == 0 else None
        )
        ax.plot(q2, result.curve_before_hz[:, j], ":", color="0.5", lw=1.0, label="start model" if j == 0 else None)
    first = True
    for p in result.poses:
        ax.plot(
            np.full(p.measured_freq_hz.size, math.degrees(p.q2)),
            p.measured_freq_hz,
            "o",
            mfc="none",
            color="tab:red",
            label="measured" if first else None,
        )
        first = False
    ax.set_xlabel("q2 [deg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"{result.model}: frequencies over the elbow angle (q1 = 0)", fontsize=10)
    ax.legend(fontsize=8)
    return fig


@draws("scaralab.vibration.identify.stage1.PoseModes")
def plot_pose_modes(result: Any, ax: Any = None) -> Any:
    """The stability diagram of one pose with the chosen poles drawn as vertical lines.

    Parameters
    ----------
    result : scaralab.vibration.identify.stage1.PoseModes
        The poles chosen at one pose (``diagram``, ``freq_hz`` [Hz]).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes (a twin axes is added for the FRF sum); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure`` (:func:`plot_stability`).
    """
    return plot_stability(result.diagram, ax=ax, selected_hz=result.freq_hz)


@draws("scaralab.vibration.identify.updating.IdentificationResult")
def plot_identification(result: Any, ax: Any = None, kind: str = "frequency_vs_q2", pose: int = 0) -> Any:
    """A figure of the fit: frequencies over q2, measured vs model FRF, or the stability diagram of a pose.

    Parameters
    ----------
    result : scaralab.vibration.identify.updating.IdentificationResult
        The finished identification.
    ax : matplotlib.axes.Axes, optional
        Draw into it (the first panel of a multi-panel figure); None: a new figure.
    kind : {"frequency_vs_q2", "frf", "stability"}
        Frequencies over q2 with the measured points (:func:`plot_frequency_vs_q2`); measured vs model FRF,
        magnitude and phase, at pose ``pose`` (:func:`plot_frf_overlay`); the stability diagram of pose
        ``pose`` (:func:`plot_pose_modes`).
    pose : int, optional
        Index of the pose (``kind`` "frf" and "stability").

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.

    Raises
    ------
    ConfigError
        For an unknown ``kind``.
    """
    if kind == "frequency_vs_q2":
        return plot_frequency_vs_q2(result, ax=ax)
    if kind == "frf":
        return plot_frf_overlay(result, pose, ax=ax)
    if kind == "stability":
        return plot_pose_modes(result.stage1[pose], ax=ax)
    raise ConfigError(f"kind: must be frequency_vs_q2, frf or stability (got {kind!r})")
