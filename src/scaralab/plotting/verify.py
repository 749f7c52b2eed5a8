"""Figures of the MuJoCo verification: the counterparts of Figs 9-11 of [1] and the vibration checks.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Figs 9-11.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.plotting.layout import new_axes
from scaralab.plotting.registry import draws

__all__ = ["plot_kinematics", "plot_kinematics_overview", "plot_mass_matrix", "plot_frequencies", "plot_forced"]

_KIN = {
    "position": ("theta_rad", "position_m", "Fig. 9", "link angle", "deg", "tool point", "m"),
    "velocity": ("omega_rad_s", "velocity_m_s", "Fig. 10", "link rate", "deg/s", "tool-point velocity", "m/s"),
    "acceleration": (
        "alpha_rad_s2",
        "acceleration_m_s2",
        "Fig. 11",
        "link acceleration",
        "deg/s²",
        "tool-point acceleration",
        "m/s²",
    ),
}


def _floor(err: np.ndarray) -> np.ndarray:
    """Errors for a log axis: exact zeros drawn at 1e-18."""
    return np.maximum(np.abs(err), 1e-18)


KINEMATICS_TOLERANCE = 1e-9  # relative to the peak magnitude (scaralab.verify.common.TOLERANCES)


def _tolerance_and_limits(ax: Any, peak: float, unit: str, errors: list) -> None:
    """The kinematics tolerance drawn where it applies (1e-9 x the peak of the compared quantity, in
    its unit), and y-limits that never clip an error (a failing comparison stays visible)."""
    tol = KINEMATICS_TOLERANCE * peak
    ax.axhline(tol, color="k", lw=1, ls=":", label=f"tolerance 1e-9 × peak = {tol:.2g} {unit}")
    top = max([1e-6, 10.0 * tol] + [10.0 * float(np.max(_floor(e))) for e in errors])
    ax.set_ylim(1e-19, top)


@draws("scaralab.verify.suite.KinematicsComparison")
def plot_kinematics(result: Any, quantity: str = "velocity", ax: Any = None) -> Any:
    """Derived equations vs MuJoCo along the trajectory, with the error curve.

    Three panels: the link quantity (theta2 against theta1 for ``position``, as in
    Fig. 9 of [1]; omega1, omega2 or alpha1, alpha2 against time for Figs 10-11),
    the tool-point components against time, and |ours - MuJoCo| on a log scale.

    Parameters
    ----------
    result : scaralab.verify.suite.KinematicsComparison
        The derived and MuJoCo histories along the trajectory.
    quantity : {"position", "velocity", "acceleration", "overview"}
        The compared quantity; ``overview`` is :func:`plot_kinematics_overview`.
    ax : matplotlib.axes.Axes, optional
        Draw only the link-quantity panel into these axes.

    Returns
    -------
    matplotlib.figure.Figure
        A new figure, or ``ax.figure``.

    Raises
    ------
    ConfigError
        An unknown ``quantity``, or ``ax`` given with ``overview`` (six panels need a figure of their own).
    """
    if quantity == "overview":
        if ax is not None:
            raise ConfigError(
                "ax: the overview draws six panels into a figure of its own; give no ax, "
                "or quantity position, velocity or acceleration"
            )
        return plot_kinematics_overview(result)
    if quantity not in _KIN:
        raise ConfigError(f"quantity: must be one of {', '.join(_KIN)}, overview (got {quantity!r})")
    link_key, tip_key, fig_no, link_label, link_unit, tip_label, tip_unit = _KIN[quantity]
    if ax is None:
        fig, axes = new_axes(nrows=3, figsize=(7.0, 8.0))
    else:
        fig, axes = ax.figure, [ax, None, None]  # one panel: the link quantity
    t = result.time_s
    ours, mj = result.ours, result.mujoco
    a0 = axes[0]
    if quantity == "position":
        a0.plot(
            np.degrees(ours[link_key][:, 0]), np.degrees(ours[link_key][:, 1]), "-", lw=2, label="derived equations"
        )
        a0.plot(
            np.degrees(mj[link_key][:, 0]),
            np.degrees(mj[link_key][:, 1]),
            "o",
            ms=3,
            mfc="none",
            markevery=max(1, t.size // 40),
            label="MuJoCo",
        )
        a0.set_xlabel("θ1 [deg]")
        a0.set_ylabel("θ2 [deg]")
    else:
        for j in range(2):
            a0.plot(t, np.degrees(ours[link_key][:, j]), "-", lw=2, label=f"{link_label} {j + 1}, derived")
            a0.plot(
                t,
                np.degrees(mj[link_key][:, j]),
                "o",
                ms=3,
                mfc="none",
                markevery=max(1, t.size // 40),
                label=f"{link_label} {j + 1}, MuJoCo",
            )
        a0.set_xlabel("time [s]")
        a0.set_ylabel(f"{link_label} [{link_unit}]")
    a0.set_title(f"Counterpart of {fig_no} of [1]: derived equations vs MuJoCo")
    a0.legend(fontsize=8)
    a0.grid(True, alpha=0.3)
    if axes[1] is not None:
        a1 = axes[1]
        for j, comp in enumerate("xy"):
            a1.plot(t, ours[tip_key][:, j], "-", lw=2, label=f"{comp}, derived")
            a1.plot(
                t, mj[tip_key][:, j], "o", ms=3, mfc="none", markevery=max(1, t.size // 40), label=f"{comp}, MuJoCo"
            )
        a1.set_xlabel("time [s]")
        a1.set_ylabel(f"{tip_label} [{tip_unit}]")
        a1.legend(fontsize=8, ncol=2)
        a1.grid(True, alpha=0.3)
    if axes[2] is not None:
        a2 = axes[2]
        errs = []
        for j, comp in enumerate("xy"):
            errs.append(mj[tip_key][:, j] - ours[tip_key][:, j])
            a2.semilogy(t, _floor(errs[-1]), label=f"tool point {comp} [{tip_unit}]")
        for j in range(2):
            err = mj[link_key][:, j] - ours[link_key][:, j]
            if quantity == "position":
                err = (err + np.pi) % (2 * np.pi) - np.pi
            a2.semilogy(t, _floor(err), "--", label=f"{link_label} {j + 1} [rad-based]")
            errs.append(err)
        _tolerance_and_limits(a2, float(np.max(np.abs(ours[tip_key]))), f"{tip_unit} (tool point)", errs)
        a2.set_xlabel("time [s]")
        a2.set_ylabel("|MuJoCo − derived|")
        a2.legend(fontsize=7, ncol=2)
        a2.grid(True, which="both", alpha=0.3)
    return fig


@draws("scaralab.verify.suite.MassMatrixComparison")
def plot_mass_matrix(result: Any, ax: Any = None) -> Any:
    """|M_MuJoCo − M_ours| [kg m^2] (largest element) against the elbow angle at each random pose.

    Parameters
    ----------
    result : scaralab.verify.suite.MassMatrixComparison
        ``q`` [rad], shape (p, 2), and the arm mass matrices ``ours``, ``rigid``,
        ``flexible`` [kg m^2], shape (p, 2, 2); exact zeros are drawn at 1e-18.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    q2 = np.degrees(result.q[:, 1])
    for name, mj in (("rigid model (arm block)", result.rigid), ("flexible-joint model", result.flexible)):
        err = np.abs(mj - result.ours).reshape(len(q2), -1).max(axis=1)
        ax.semilogy(q2, _floor(err), "o", ms=3, label=name)
    ax.set_xlabel("elbow angle q2 [deg]")
    ax.set_ylabel("max |M_MuJoCo − M_ours| [kg m²]")
    ax.set_title("Mass matrix: dynamics.mass_matrix vs mujoco.mj_fullM")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    return fig


@draws("scaralab.verify.vibration.FrequencyComparison")
def plot_frequencies(result: Any, ax: Any = None) -> Any:
    """Natural frequencies [Hz] per pose and mode: ours, MuJoCo linearised, MuJoCo free-vibration FFT.

    Parameters
    ----------
    result : scaralab.verify.vibration.FrequencyComparison
        ``ours_hz``, ``linearised_hz``, ``simulated_hz`` [Hz], shape (p, n) (NaN:
        not simulated), ``poses`` [rad] and ``model``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    p, n = result.ours_hz.shape
    x = np.arange(p * n)
    labels = []
    for i in range(p):
        for j in range(n):
            pose = np.degrees(result.poses[i])
            labels.append(
                f"mode {j + 1}\nq=({pose[0]:.0f}°, {pose[1]:.0f}°)"
                if result.model.startswith("flexible-joint")
                else f"mode {j + 1}"
            )
    ax.bar(x - 0.25, result.ours_hz.ravel(), 0.25, label="ours (eigh(K, M))")
    ax.bar(x, result.linearised_hz.ravel(), 0.25, label="MuJoCo linearised")
    if np.any(np.isfinite(result.simulated_hz)):  # NaN: not simulated (rigid-body modes)
        ax.bar(x + 0.25, result.simulated_hz.ravel(), 0.25, label="MuJoCo free vibration (FFT)")
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(f"{result.model} model: natural frequencies, ours vs MuJoCo")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    return fig


@draws("scaralab.verify.vibration.ForcedResponseComparison")
def plot_forced(result: Any, ax: Any = None) -> Any:
    """Our tool-point FRF |X| [mm] against frequency, with MuJoCo's simulated steady-state amplitudes.

    Parameters
    ----------
    result : scaralab.verify.vibration.ForcedResponseComparison
        ``curve_hz`` [Hz] and ``curve_m`` [m] (our receptance times the force),
        ``freq_hz`` [Hz] and ``simulated_m`` [m], complex, shape (k, 2), the simulated points,
        ``force_n`` [N], ``pose`` [rad] and ``natural_frequencies_hz`` [Hz].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    ax.semilogy(result.curve_hz, result.curve_m * 1e3, "-", label="ours: |J H(ω) Jᵀ F0|")
    ax.semilogy(
        result.freq_hz,
        np.linalg.norm(result.simulated_m, axis=-1) * 1e3,
        "o",
        ms=7,
        mfc="none",
        label="MuJoCo: F0 sin(ωt) at the tool site, steady state",
    )
    for f in result.natural_frequencies_hz:
        ax.axvline(f, color="0.6", ls=":", lw=1)
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel("tool-point amplitude [mm]")
    where = (
        f"q = ({np.degrees(result.pose[0]):.0f}°, {np.degrees(result.pose[1]):.0f}°)"
        if result.model == "flexible-joint"
        else "the hanging equilibrium"
    )
    fig_no = "" if result.model == "flexible-joint" else " (the load of Fig. 12 of [1])"
    ax.set_title(f"{result.model} model at {where}: |F0| = {np.linalg.norm(result.force_n):.3g} N{fig_no}", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return fig


#: the kinematics overview's margins left, right, bottom, top (title and panel titles) and gaps between panels [inch]
_OVERVIEW_LAYOUT_IN = (0.9, 0.12, 0.5, 0.62, 0.98, 0.66)


def plot_kinematics_overview(result: Any) -> Any:
    """Figs 9-11 of [1] side by side (derived vs MuJoCo), the tool-point errors below.

    Six panels in a figure of its own: theta2 against theta1 [deg], omega [deg/s]
    and alpha [deg/s^2] against time, and below each the absolute tool-point
    error on a log axis with the tolerance.

    Parameters
    ----------
    result : scaralab.verify.suite.KinematicsComparison
        ``time_s`` [s], shape (n,), and the ``ours`` / ``mujoco`` mappings of
        link angles, rates and tool-point quantities, shape (n, 2) or (n, 3).

    Returns
    -------
    matplotlib.figure.Figure
        A new figure.
    """
    # fixed margins (constrained layout cost 0.5 s on these six panels): room for five-character tick labels
    fig, axes = new_axes(nrows=2, ncols=3, figsize=(12.0, 6.4), margins_in=_OVERVIEW_LAYOUT_IN)
    t = result.time_s
    ours, mj = result.ours, result.mujoco
    every = max(1, t.size // 30)
    for col, quantity in enumerate(("position", "velocity", "acceleration")):
        link_key, tip_key, fig_no, link_label, link_unit, tip_label, tip_unit = _KIN[quantity]
        top, bottom = axes[0, col], axes[1, col]
        if quantity == "position":
            top.plot(np.degrees(ours[link_key][:, 0]), np.degrees(ours[link_key][:, 1]), "-", lw=2, label="derived")
            top.plot(
                np.degrees(mj[link_key][:, 0]),
                np.degrees(mj[link_key][:, 1]),
                "o",
                ms=3,
                mfc="none",
                markevery=every,
                label="MuJoCo",
            )
            top.set_xlabel("θ1 [deg]")
            top.set_ylabel("θ2 [deg]")
            top.set_title(f"{fig_no} of [1]: θ2 vs θ1")
        else:
            for j in range(2):
                top.plot(t, np.degrees(ours[link_key][:, j]), "-", lw=2, label=f"link {j + 1}, derived")
                top.plot(
                    t,
                    np.degrees(mj[link_key][:, j]),
                    "o",
                    ms=3,
                    mfc="none",
                    markevery=every,
                    label=f"link {j + 1}, MuJoCo",
                )
            top.set_xlabel("time [s]")
            top.set_ylabel(f"{link_label} [{link_unit}]")
            top.set_title(f"{fig_no} of [1]: {link_label}s")
        top.legend(fontsize=7)
        top.grid(True, alpha=0.3)
        errs = [mj[tip_key][:, j] - ours[tip_key][:, j] for j in range(3)]
        for err, comp in zip(errs, "xyz"):
            bottom.semilogy(t, _floor(err), label=f"{comp}")
        _tolerance_and_limits(bottom, float(np.max(np.abs(ours[tip_key]))), tip_unit, errs)
        bottom.set_xlabel("time [s]")
        bottom.set_ylabel(f"|Δ {tip_label}| [{tip_unit}]")
        bottom.legend(fontsize=7)
        bottom.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"Derived equations vs MuJoCo along the {result.name} (counterparts of Figs 9-11 of [1])")
    return fig
