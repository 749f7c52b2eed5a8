"""Figures of the vibration analyses (modes, time response, FRF, parameter sweeps, resonance, random).

Every function takes a result object (see :mod:`scaralab.vibration.modal`,
:mod:`scaralab.vibration.time_response`, ...) and an optional ``ax`` and returns the figure.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Fig. 12.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.plotting.layout import STACKED_MARGINS_IN, new_axes
from scaralab.plotting.registry import draws
from scaralab.plotting.labels import FIELD_UNITS, human_label

__all__ = [
    "arm_points",
    "plot_mode_shapes",
    "plot_time_response",
    "plot_frequency_response",
    "plot_sweep",
    "plot_grid",
    "plot_interference",
    "plot_random",
]


def arm_points(system, q) -> np.ndarray | None:
    """Joint and tip positions (base, elbow, tip) of the arm drawn at coordinates ``q``.

    Uses ``system.metadata``: ``link_lengths_m``, ``link_angle_matrix`` (absolute
    link angles = matrix @ q), ``base_angles_rad`` and ``plane``
    (``"vertical"``: angles from the downward vertical; ``"horizontal"``: from +x).

    Parameters
    ----------
    system : LinearSystem
        The model whose metadata describes the arm.
    q : array_like [rad], shape (n,)
        Generalised coordinates (e.g. a scaled mode shape).

    Returns
    -------
    ndarray [m], shape (n + 1, 2) or None
        Base, joint and tip points in the drawing plane; None when the system does
        not describe an arm.
    """
    meta = system.metadata
    if "link_lengths_m" not in meta:
        return None
    lengths = np.asarray(meta["link_lengths_m"], dtype=float)
    angles = np.asarray(meta.get("base_angles_rad", np.zeros(lengths.size)), dtype=float)
    angles = angles + np.asarray(meta.get("link_angle_matrix", np.eye(lengths.size)), dtype=float) @ np.asarray(q)
    if meta.get("plane", "vertical") == "vertical":
        steps = lengths[:, None] * np.stack([np.sin(angles), -np.cos(angles)], axis=1)
    else:
        steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


@draws("scaralab.vibration.modal.ModalResult")
def plot_mode_shapes(modal, ax=None, amplitude: float = 0.35) -> Any:
    """Fig. 12 of [1]: each mode shape drawn as the deformed arm over the undeformed one.

    Systems without arm geometry get a bar chart of the mode-shape components.

    Parameters
    ----------
    modal : scaralab.vibration.modal.ModalResult
        The modal analysis (eqs (28)-(30) of [1]): ``mode_shapes``, shape (n, n),
        ``freq_hz`` [Hz], shape (n,), and its ``system``.
    ax : matplotlib.axes.Axes or array of Axes, optional
        Axes for the modes (one per mode, extra modes are left out); None: a new
        figure with one panel per mode.
    amplitude : float [rad]
        Largest link rotation drawn (mode shapes have arbitrary scale).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of the given axes.
    """
    system = modal.system
    n = system.n
    if arm_points(system, np.zeros(n)) is None:
        fig, ax = new_axes(ax)
        width = 0.8 / n
        for j in range(n):
            ax.bar(
                np.arange(n) + j * width,
                modal.mode_shapes[:, j],
                width,
                label=f"mode {j + 1}: {modal.freq_hz[j]:.4g} Hz",
            )
        ax.set_xticks(np.arange(n) + 0.4 - width / 2, system.dof_names)
        ax.set_ylabel("mode-shape component (first = 1)")
        ax.set_title(f"Mode shapes\n{system.name}", fontsize=10)
        ax.legend()
        return fig
    if ax is None:
        fig, axes = new_axes(None, ncols=n, figsize=(3.6 * n, 4.4))
        axes = np.atleast_1d(axes)
    else:
        axes = np.atleast_1d(ax).ravel()
        fig = axes[0].figure
    rest = arm_points(system, np.zeros(n))
    label = system.metadata.get("model", system.name) + (" (as printed)" if system.metadata.get("printed") else "")
    label = label if len(label) <= 40 else label[:39] + "…"
    for j, a in enumerate(axes[:n]):
        shape = modal.mode_shapes[:, j]
        link = np.asarray(system.metadata.get("link_angle_matrix", np.eye(2))) @ shape
        scale = amplitude / max(np.abs(link).max(), 1e-12)
        for sign, style, lab in ((1.0, "-", "deformed (+)"), (-1.0, ":", "deformed (−)")):
            p = arm_points(system, sign * scale * shape)
            a.plot(p[:, 0], p[:, 1], style, marker="o", color="C0" if sign > 0 else "C1", lw=2, label=lab)
        a.plot(rest[:, 0], rest[:, 1], "-", marker="o", color="0.6", lw=3, alpha=0.6, label="undeformed")
        a.plot(0, 0, "ks", ms=8)
        a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        comps = ", ".join(f"{c:.3g}" for c in shape)
        a.set_title(f"{label}\nmode {j + 1}: {modal.freq_hz[j]:.4g} Hz, φ = ({comps})", fontsize=9)
        a.grid(True, alpha=0.3)
        if j == 0:
            a.legend(fontsize=7, loc="upper left")
    fig.suptitle("Mode shapes (Fig. 12 of [1]), deformed over undeformed arm", fontsize=11)
    return fig


@draws("scaralab.vibration.time_response.TimeResponse")
def plot_time_response(resp, ax=None) -> Any:
    """Coordinates [deg] and tip deflection [mm] against time (eqs (31)-(36) of [1]).

    Parameters
    ----------
    resp : scaralab.vibration.time_response.TimeResponse
        ``t`` [s], shape (n,), ``q`` [rad], shape (n, dof), and ``tip`` [m],
        shape (n, 2) or None.
    ax : matplotlib.axes.Axes or array of Axes, optional
        Axes for the coordinates (and a second one for the tip deflection); None:
        a new figure with one or two panels.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of the given axes.
    """
    has_tip = resp.tip is not None
    if ax is None:
        fig, axes = new_axes(
            None,
            nrows=2 if has_tip else 1,
            figsize=(7.0, 5.6 if has_tip else 3.6),
            sharex=True,
            margins_in=STACKED_MARGINS_IN,
        )
        axes = np.atleast_1d(axes)
    else:
        fig, axes = ax.figure, np.atleast_1d(ax)
    a = axes[0]
    for i in _angle_coordinates(resp.system):
        a.plot(resp.t, np.degrees(resp.q[:, i]), label=resp.system.dof_names[i])
    a.set_ylabel("angle [deg]")
    a.set_title(f"Time response (eqs. 31-36 of [1]): {resp.label} — {resp.system.name}", fontsize=10)
    a.legend()
    a.grid(True, alpha=0.3)
    if has_tip and len(axes) > 1:
        b = axes[1]
        b.plot(resp.t, 1e3 * resp.tip[:, 0], color="C3", label="tip, horizontal")
        b.set_ylabel("tip deflection [mm]")
        b.legend()
        b.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return fig


def _angle_coordinates(system, limit: int = 4) -> list[int]:
    """Indices of the angle coordinates drawn in degrees: the first ``limit`` with unit rad (the
    flexible-link models add many beam coordinates, in m and rad, seen through the tip curve instead)."""
    return [i for i, u in enumerate(system.dof_units) if u == "rad"][:limit]


@draws("scaralab.vibration.frf.FrequencyResponse")
def plot_frequency_response(frf, ax=None, others: tuple = ()) -> Any:
    """Amplitude (log scale) and phase of each coordinate and the tip against frequency [Hz].

    Coordinates in [deg], the tip in [mm]; dotted lines mark the natural
    frequencies (the curves of Fig. 12 of [1]).

    Parameters
    ----------
    frf : scaralab.vibration.frf.FrequencyResponse
        ``freq_hz`` [Hz], shape (n,), ``amplitude`` [rad] and ``phase`` [rad],
        shape (n, dof), ``tip`` [m], shape (n, 2) or None.
    ax : matplotlib.axes.Axes or array of Axes, optional
        Axes for the amplitude (and a second one for the phase); None: a new
        two-panel figure.
    others : tuple of FrequencyResponse
        Further responses whose tip amplitude is overlaid (dashed).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of the given axes.
    """
    if ax is None:
        fig, axes = new_axes(None, nrows=2, figsize=(7.2, 6.0), sharex=True, margins_in=STACKED_MARGINS_IN)
    else:
        fig, axes = ax.figure, np.atleast_1d(ax)
    f = frf.freq_hz
    a = axes[0]
    shown = _angle_coordinates(frf.system)
    for i in shown:
        a.semilogy(f, np.degrees(frf.amplitude[:, i]), label=f"{frf.system.dof_names[i]} [deg]")
    if frf.tip is not None:
        a.semilogy(f, 1e3 * np.abs(frf.tip[:, 0]), "k", lw=2, label="tip horizontal [mm]")
    for k, o in enumerate(others):
        if o.tip is not None:
            a.semilogy(o.freq_hz, 1e3 * np.abs(o.tip[:, 0]), "--", color=f"C{k + 4}", label=f"tip [mm], {o.label}")
    for fn in frf.natural_frequencies / (2 * np.pi):
        for x in axes:
            x.axvline(fn, color="0.5", ls=":", lw=1)
    a.set_ylabel("amplitude")
    a.set_title(f"Frequency response: {frf.label} — {frf.system.name}", fontsize=10)
    a.legend(fontsize=8)
    a.grid(True, alpha=0.3)
    if len(axes) > 1:
        b = axes[1]
        for i in shown:
            b.plot(f, np.degrees(np.unwrap(frf.phase[:, i])), label=frf.system.dof_names[i])
        if frf.tip is not None:
            b.plot(f, np.degrees(np.unwrap(np.angle(frf.tip[:, 0]))), "k", label="tip")
        b.set_ylabel("phase, unwrapped [deg]")
        b.grid(True, alpha=0.3)
    axes[-1].set_xlabel("excitation frequency [Hz] (dotted: natural frequencies)")
    return fig


_UNITS = FIELD_UNITS  # the one mapping of robot fields to units (scaralab.plotting.labels)


def _unit(path: str) -> str:
    return _UNITS.get(path.split(".")[-1], "SI")


@draws("scaralab.vibration.sweeps.SweepResult")
def plot_sweep(sweep, ax=None) -> Any:
    """Natural frequencies [Hz] against the swept parameter (its unit on the axis).

    Parameters
    ----------
    sweep : scaralab.vibration.sweeps.SweepResult
        ``values`` (SI unit of ``path``), shape (n,), and ``freq_hz`` [Hz], shape (n, m).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    for j in range(sweep.natural_frequencies.shape[1]):
        ax.plot(sweep.values, sweep.freq_hz[:, j], marker="o", ms=3, label=f"mode {j + 1}")
    ax.set_xlabel(
        human_label(sweep.path) if sweep.path.split(".")[-1] in FIELD_UNITS else f"{sweep.path} [{_unit(sweep.path)}]"
    )
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"Parameter study: {sweep.path} ({sweep.model} model)")
    ax.legend()
    ax.grid(True, alpha=0.3)
    return fig


@draws("scaralab.vibration.sweeps.GridResult")
def plot_grid(grid, ax=None) -> Any:
    """Filled contours of each natural frequency [Hz] over the two-parameter grid.

    Parameters
    ----------
    grid : scaralab.vibration.sweeps.GridResult
        ``values`` (two axes in the SI units of ``paths``), ``freq_hz`` [Hz],
        shape (n1, n2, m).
    ax : matplotlib.axes.Axes or array of Axes, optional
        One axes per mode (extra modes are left out); None: a new figure with one
        panel per mode.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of the given axes.
    """
    n = grid.natural_frequencies.shape[-1]
    if ax is None:
        fig, axes = new_axes(None, ncols=n, figsize=(4.2 * n, 3.8))
        axes = np.atleast_1d(axes)
    else:
        fig, axes = ax.figure, np.atleast_1d(ax)
    x, y = grid.values
    for j, a in enumerate(axes[:n]):
        cs = a.contourf(x, y, grid.freq_hz[:, :, j].T, levels=12, cmap="viridis")
        fig.colorbar(cs, ax=a, label=f"f{j + 1} [Hz]")
        a.set_xlabel(f"{grid.paths[0]} [{_unit(grid.paths[0])}]")
        a.set_ylabel(f"{grid.paths[1]} [{_unit(grid.paths[1])}]")
        a.set_title(f"Mode {j + 1} ({grid.model} model)")
    return fig


@draws("scaralab.vibration.resonance.ResonanceResult")
def plot_interference(res, ax=None) -> Any:
    """Interference diagram: harmonic lines h·f_e against bands ±band around each natural frequency.

    Parameters
    ----------
    res : scaralab.vibration.resonance.ResonanceResult
        ``natural_hz`` [Hz], ``excitation_hz`` [Hz], ``harmonics``, ``exciting_hz``
        [Hz], shape (e, h), ``flagged``, shape (m, e, h), and ``band`` [-].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(7.0, 4.6))
    top_e = 1.3 * res.excitation_hz.max()
    xs = np.linspace(0.0, top_e, 200)
    top_f = 1.25 * max(res.natural_hz.max(), res.exciting_hz.max())
    for j, fn in enumerate(res.natural_hz):
        ax.axhspan(fn * (1 - res.band), fn * (1 + res.band), color=f"C{j}", alpha=0.15)
        ax.axhline(fn, color=f"C{j}", lw=1.5, label=f"mode {j + 1}: {fn:.4g} Hz (±{100 * res.band:.0f} %)")
    for h in res.harmonics:
        ax.plot(xs, h * xs, color="0.4", lw=0.8)
        if h * top_e < top_f:
            ax.annotate(f"{h}×", (top_e, h * top_e), fontsize=7, color="0.3")
    for fe in res.excitation_hz:
        ax.axvline(fe, color="k", ls="--", lw=1)
    hit = res.flagged.any(axis=0)
    e_idx, h_idx = np.meshgrid(np.arange(res.excitation_hz.size), np.arange(res.harmonics.size), indexing="ij")
    pts_x = res.excitation_hz[e_idx]
    pts_y = res.exciting_hz
    ax.plot(pts_x[~hit], pts_y[~hit], "o", color="C2", ms=5, label="excitation clear")
    ax.plot(pts_x[hit], pts_y[hit], "X", color="C3", ms=9, label="excitation inside a band")
    ax.set_xlim(0, top_e)
    ax.set_ylim(0, top_f)
    ax.set_xlabel("base excitation frequency f_e [Hz] (dashed: given rates)")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"Interference diagram (conclusion 2 of [1]) — {res.model}", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, alpha=0.3)
    return fig


@draws("scaralab.vibration.random_vibration.RandomResponse")
def plot_random(rv, ax=None) -> Any:
    """Input force PSD and response PSDs (log-log) with the RMS values.

    Parameters
    ----------
    rv : scaralab.vibration.random_vibration.RandomResponse
        ``freq_hz`` [Hz], ``input_psd`` [N^2/Hz], ``response_psd`` [rad^2/Hz],
        shape (n, dof, dof), ``rms`` [rad], ``tip_psd`` [m^2/Hz] or None.
    ax : matplotlib.axes.Axes, optional
        Draw only the response PSDs into these axes (the force PSD has other units).

    Returns
    -------
    matplotlib.figure.Figure
        A new two-panel figure, or ``ax.figure``.
    """
    if ax is None:
        fig, axes = new_axes(None, nrows=2, figsize=(7.0, 6.0), sharex=True, margins_in=STACKED_MARGINS_IN)
    else:
        fig, axes = ax.figure, np.atleast_1d(ax)
    f = rv.freq_hz
    peak = f[np.argmax(np.abs(rv.response_psd[:, 0, 0]))]
    pos = f >= max(f[f > 0].min(initial=peak), 1e-2 * peak)
    if pos.sum() > 3000:  # thin the (resonance-refined) integration grid for drawing
        keep = np.zeros_like(pos)
        keep[np.flatnonzero(pos)[:: int(np.ceil(pos.sum() / 3000))]] = True
        pos = keep
    a, b = axes[0], axes[-1]  # one given axes: the response panel only (never two units on one axis)
    if a is not b:
        a.loglog(f[pos], np.where(rv.input_psd[pos] > 0, rv.input_psd[pos], np.nan), "k")
        a.set_ylabel("force PSD [N²/Hz]")
        a.grid(True, alpha=0.3)
    a.set_title(f"Random vibration: {rv.psd.describe()} — {rv.system.name}", fontsize=10)
    for i, nm in enumerate(rv.system.dof_names):
        y = np.degrees(np.sqrt(np.abs(rv.response_psd[pos, i, i].real))) ** 2
        b.loglog(f[pos], np.where(y > 0, y, np.nan), label=f"{nm}: RMS {np.degrees(rv.rms[i]):.3g} deg [deg²/Hz]")
    if rv.tip_psd is not None:
        y = 1e6 * rv.tip_psd[pos, 0]
        b.loglog(f[pos], np.where(y > 0, y, np.nan), "k", lw=2, label=f"tip: RMS {1e3 * rv.tip_rms[0]:.3g} mm [mm²/Hz]")
    b.set_xlabel("frequency [Hz]")
    b.set_ylabel("response PSD")
    b.legend(fontsize=8)
    b.grid(True, alpha=0.3)
    return fig
