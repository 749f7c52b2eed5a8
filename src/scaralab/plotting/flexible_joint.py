"""Figures of the flexible-joint arm: frequencies vs elbow angle, X-Y map, payload study,
tip compliance ellipse and tip FRF.  Each takes a result object and an optional ``ax``
and returns the figure."""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.plotting.layout import new_axes
from scaralab.plotting.registry import draws

__all__ = [
    "plot_frequency_vs_q2",
    "plot_modal_map",
    "plot_payload_study",
    "plot_tip_compliance",
    "plot_tip_frf",
    "plot_tip_modes",
]

_BAND = 0.2  # the resonance check's default +-20 % band
_MAX_CURVES = 8  # modes drawn against q2


@draws("scaralab.vibration.pose_maps.PoseSweepResult")
def plot_frequency_vs_q2(result: Any, ax: Any = None) -> Any:
    """Natural frequencies against the elbow angle (Campbell-like), excitation lines with a ±20 % band.

    The lowest (elastic) frequency over the sweep is marked.

    Parameters
    ----------
    result : scaralab.vibration.pose_maps.PoseSweepResult
        The sweep (``q2`` [rad], shape (n,), ``natural_frequencies_hz`` [Hz], shape (n, m),
        ``excitation_hz`` [Hz]).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    q2_deg = np.degrees(result.q2)
    f = result.natural_frequencies_hz
    label = "tracked mode" if result.tracked else "mode"
    for j in range(min(f.shape[1], _MAX_CURVES)):  # the flexible-link models have many (mostly unconverged) modes
        ax.plot(q2_deg, f[:, j], lw=1.8, label=f"{label} {j + 1}")
    for i, fe in enumerate(result.excitation_hz):
        ax.axhline(fe, color="0.3", ls="--", lw=0.9, label="excitation" if i == 0 else None)
        ax.axhspan(fe * (1 - _BAND), fe * (1 + _BAND), color="0.5", alpha=0.12, lw=0)
    w = result.worst_index
    e = result.first_elastic  # rigid-body (0 Hz) modes of free motors are not the "lowest"
    ax.plot(
        q2_deg[w],
        result.sorted_frequencies_hz[w, e],
        "kv",
        ms=7,
        label=f"lowest{' elastic' if e else ''}: {result.sorted_frequencies_hz[w, e]:.3g} Hz at q2 = {q2_deg[w]:.1f}°",
    )
    ax.set_xlabel("elbow angle q2 [deg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"Natural frequencies against the elbow angle ({result.model})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


@draws("scaralab.vibration.pose_maps.ModalMapResult")
def plot_modal_map(result: Any, ax: Any = None) -> Any:
    """First natural frequency over the X-Y workspace (lowest over the branches mapped).

    Parameters
    ----------
    result : scaralab.vibration.pose_maps.ModalMapResult
        The map (``x``, ``y`` [m], ``combined_hz`` [Hz], shape (ny, nx), NaN outside
        the workspace, and the worst point).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (a colour bar is added next to it); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(6.2, 5.4))
    z = np.ma.masked_invalid(result.combined_hz)
    mesh = ax.pcolormesh(result.x, result.y, z, shading="auto", cmap="viridis", rasterized=True)
    fig.colorbar(mesh, ax=ax, label="first natural frequency [Hz]")
    ax.plot([0.0], [0.0], "k+", ms=10, label="base (joint 1)")
    ax.plot(
        [result.worst_x],
        [result.worst_y],
        "rv",
        ms=8,
        label=f"lowest {result.worst_frequency_hz:.3g} Hz ({result.worst_branch})",
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"First natural frequency over the workspace\n({result.model}; {', '.join(result.branches)})", fontsize=10
    )
    ax.legend(fontsize=8, loc="lower left")
    return fig


@draws("scaralab.vibration.pose_maps.PayloadStudyResult")
def plot_payload_study(result: Any, ax: Any = None) -> Any:
    """Natural frequencies against payload mass, one line style per elbow angle.

    Parameters
    ----------
    result : scaralab.vibration.pose_maps.PayloadStudyResult
        The study (``payload_mass`` [kg], shape (n,), ``q2`` [rad], shape (p,),
        ``natural_frequencies_hz`` [Hz], shape (n, p, m)).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    styles = ["-", "--", ":", "-."]
    f = result.natural_frequencies_hz
    for iq, q2 in enumerate(result.q2):
        for j in range(f.shape[2]):
            ax.plot(
                result.payload_mass,
                f[:, iq, j],
                styles[iq % len(styles)],
                color=f"C{j}",
                label=f"mode {j + 1}, q2 = {np.degrees(q2):.0f}°",
            )
    ax.set_xlabel("payload mass [kg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"Natural frequencies against payload ({result.model})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return fig


@draws("scaralab.vibration.tip_response.TipCompliance")
def plot_tip_compliance(result: Any, ax: Any = None) -> Any:
    """The static deflection ellipse [mm] of a unit tool-point force (first pose of a batch).

    Parameters
    ----------
    result : scaralab.vibration.tip_response.TipCompliance
        ``compliance`` [m/N], shape (..., 2, 2), ``principal`` [m/N], shape (..., 2)
        and ``directions``, shape (..., 2, 2); only the first pose is drawn.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(5.2, 5.0))
    g = np.asarray(result.compliance).reshape(-1, 2, 2)[0]
    t = np.linspace(0.0, 2.0 * np.pi, 181)
    force = np.stack([np.cos(t), np.sin(t)])
    defl = g @ force * 1e3
    ax.plot(defl[0], defl[1], lw=1.8, label="deflection of a 1 N force, all directions")
    lam = np.asarray(result.principal).reshape(-1, 2)[0]
    vec = np.asarray(result.directions).reshape(-1, 2, 2)[0]
    for j in range(2):
        d = vec[:, j] * lam[j] * 1e3
        ax.plot([-d[0], d[0]], [-d[1], d[1]], "--", color=f"C{j + 1}", label=f"principal {lam[j] * 1e3:.3g} mm/N")
    ax.set_aspect("equal")
    ax.set_xlabel("tip deflection x [mm]")
    ax.set_ylabel("tip deflection y [mm]")
    ax.set_title("Static tool-point compliance")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig


@draws("scaralab.vibration.tip_response.TipFRF")
def plot_tip_frf(result: Any, ax: Any = None) -> Any:
    """Magnitude of the direct tip receptances H_xx, H_yy [m/N] and the largest singular value.

    The tool-point counterpart of the paper's Fig. 12 FRF.

    Parameters
    ----------
    result : scaralab.vibration.tip_response.TipFRF
        ``freq_hz`` [Hz], shape (n,), ``receptance`` [m/N], shape (n, 2, 2), and
        ``natural_frequencies_hz`` [Hz] (drawn as dashed lines).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    mag = result.magnitude
    sv = np.linalg.svd(result.receptance, compute_uv=False)[:, 0]
    ax.semilogy(result.freq_hz, mag[:, 0, 0], label="|H_xx| (x force → x deflection)")
    ax.semilogy(result.freq_hz, mag[:, 1, 1], label="|H_yy|")
    ax.semilogy(result.freq_hz, sv, "k:", lw=1, label="largest singular value")
    for i, fn in enumerate(result.natural_frequencies_hz):
        ax.axvline(fn, color="0.5", lw=0.8, ls="--", label="natural frequencies" if i == 0 else None)
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel("tip receptance [m/N]")
    ax.set_title("Tool-point FRF to a tool-point force (cf. Fig. 12 text of [1])")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


@draws("scaralab.vibration.tip_response.TipModes")
def plot_tip_modes(result: Any, ax: Any = None) -> Any:
    """Tool-point motion of each mode: a segment along its x-y direction, length relative to the largest.

    Parameters
    ----------
    result : scaralab.vibration.tip_response.TipModes
        ``tip_shapes`` (J phi), shape (2, m), ``natural_frequencies_hz`` [Hz] and
        ``direction_deg`` [deg], shape (m,).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(5.2, 5.0))
    tip = np.asarray(result.tip_shapes)
    size = np.hypot(tip[0], tip[1])
    scale = size.max() if size.max() > 0 else 1.0
    for j in range(tip.shape[1]):
        d = tip[:, j] / scale
        ax.plot(
            [-d[0], d[0]],
            [-d[1], d[1]],
            lw=2.0,
            color=f"C{j}",
            label=f"mode {j + 1}: {result.natural_frequencies_hz[j]:.3g} Hz, {result.direction_deg[j]:.0f}°",
        )
    ax.plot([0.0], [0.0], "k+", ms=10)
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_aspect("equal")
    ax.set_xlabel("tool-point motion x [relative]")
    ax.set_ylabel("tool-point motion y [relative]")
    ax.set_title("Mode shapes at the tool point (J φ)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return fig
