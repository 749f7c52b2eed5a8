"""Kinematics figures: workspace (Figs 5-7 of [1]), trajectories (Figs 9-11 of [1]), maps.

Every function takes a result object and an optional ``ax`` and returns the
figure.  Trajectory plots accept ``overlays``: ``(label, data)`` pairs where
``data`` is a mapping or an object with ``to_dict()`` holding the same
unit-suffixed keys (``t_s``, ``theta1_rad``, ``omega1_rad_s``, ``alpha1_rad_s2``,
...), so another engine's run (MuJoCo) can be drawn over the closed form.

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", Figs 5-11.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from scaralab.errors import ConfigError
from scaralab.plotting.layout import equal_aspect_limits, new_axes
from scaralab.plotting.registry import draws
from scaralab.kinematics.closed_form import elbow, forward, link_lengths

__all__ = [
    "plot_tip_path",
    "plot_theta2_vs_theta1",
    "plot_angular_velocities",
    "plot_angular_accelerations",
    "plot_joint_trajectory",
    "plot_workspace_grid",
    "plot_round_trip",
    "plot_reachable_region",
    "plot_dexterity_map",
    "plot_arm_poses",
]

_OVERLAY_STYLE = {"linestyle": "--", "linewidth": 1.6}


def _data(obj: Any) -> Mapping[str, Any]:
    return obj.to_dict() if hasattr(obj, "to_dict") else obj


def _caption(ax: Any, text: str) -> None:
    ax.set_title(text, fontsize=10)


@draws("scaralab.kinematics.trajectory.TipTrajectory")
def plot_tip_path(traj: Any, ax: Any = None, overlays: Sequence[tuple[str, Any]] = ()) -> Any:
    """Tip path in the x-y plane [m].

    Parameters
    ----------
    traj : scaralab.kinematics.trajectory.TipTrajectory or JointTrajectory
        Any result with tip coordinates ``x``, ``y`` [m], shape (n,).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    overlays : sequence of (str, mapping or result)
        ``(label, data)`` pairs drawn dashed over the path; ``data`` holds ``x_m``
        and ``y_m`` [m] (a mapping or an object with ``to_dict()``).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    ax.plot(traj.x, traj.y, label=getattr(traj, "label", "tip path"))
    ax.plot(traj.x[:1], traj.y[:1], "o", color="C0", label="start")
    xs, ys = [np.asarray(traj.x, dtype=float)], [np.asarray(traj.y, dtype=float)]
    for label, data in overlays:
        d = _data(data)
        ax.plot(d["x_m"], d["y_m"], label=label, **_OVERLAY_STYLE)
        xs.append(np.asarray(d["x_m"], dtype=float))
        ys.append(np.asarray(d["y_m"], dtype=float))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    equal_aspect_limits(ax, np.concatenate(xs), np.concatenate(ys))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _caption(ax, "Tip path")
    return fig


def plot_theta2_vs_theta1(traj: Any, ax: Any = None, overlays: Sequence[tuple[str, Any]] = ()) -> Any:
    """Fig. 9 of [1]: theta2 versus theta1 [deg] (absolute link angles).

    Parameters
    ----------
    traj : scaralab.kinematics.trajectory.JointTrajectory
        The trajectory (``theta1``, ``theta2`` [rad], shape (n,), ``branch``, ``tip``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    overlays : sequence of (str, mapping or result)
        ``(label, data)`` pairs drawn dashed; ``data`` holds ``theta1_rad`` and
        ``theta2_rad`` [rad] (a mapping or an object with ``to_dict()``).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax)
    ax.plot(np.degrees(traj.theta1), np.degrees(traj.theta2), label=f"closed form ({traj.branch})")
    for label, data in overlays:
        d = _data(data)
        ax.plot(np.degrees(d["theta1_rad"]), np.degrees(d["theta2_rad"]), label=label, **_OVERLAY_STYLE)
    ax.set_xlabel(r"$\theta_1$ [deg]")
    ax.set_ylabel(r"$\theta_2$ [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _caption(ax, f"Fig. 9 of [1]: theta2 versus theta1 — {getattr(traj.tip, 'label', '')}")
    return fig


def _time_plot(
    traj: Any,
    ax: Any,
    overlays: Sequence[tuple[str, Any]],
    keys: tuple[str, str],
    symbols: tuple[str, str],
    unit: str,
    title: str,
) -> Any:
    fig, ax = new_axes(ax)
    d0 = traj.to_dict() if hasattr(traj, "to_dict") else traj
    for key, sym, color in zip(keys, symbols, ("C0", "C1")):
        ax.plot(d0["t_s"], d0[key], color=color, label=f"{sym} closed form")
    for label, data in overlays:
        d = _data(data)
        for key, sym, color in zip(keys, symbols, ("C2", "C3")):
            if key in d:
                ax.plot(d["t_s"], d[key], color=color, label=f"{sym} {label}", **_OVERLAY_STYLE)
    # keep the closed-form curves readable when an overlay (e.g. a printed formula) runs far off
    main = np.concatenate([np.asarray(d0[k], dtype=float) for k in keys])
    main = main[np.isfinite(main)]
    if overlays and main.size:
        lo, hi = float(main.min()), float(main.max())
        span = max(hi - lo, 1e-9 * max(1.0, abs(hi)))
        y0, y1 = ax.get_ylim()
        if y1 - y0 > 4.0 * span:
            ax.set_ylim(lo - 1.5 * span, hi + 1.5 * span)
    sing = d0.get("singular_times_s", [])
    if len(sing):
        ax.plot(sing, np.zeros(len(sing)), "x", color="red", label="singular samples")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(unit)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _caption(ax, title)
    return fig


def plot_angular_velocities(traj: Any, ax: Any = None, overlays: Sequence[tuple[str, Any]] = ()) -> Any:
    """Fig. 10 of [1]: angular velocities omega1, omega2 of the links [rad/s] versus time.

    Singular samples of the closed form are marked in red.

    Parameters
    ----------
    traj : scaralab.kinematics.trajectory.JointTrajectory or mapping
        The trajectory, or its ``to_dict()`` (keys ``t_s`` [s], ``omega1_rad_s``,
        ``omega2_rad_s`` [rad/s], optional ``singular_times_s``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    overlays : sequence of (str, mapping or result)
        ``(label, data)`` pairs drawn dashed, with the same keys (e.g. a MuJoCo run).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    return _time_plot(
        traj,
        ax,
        overlays,
        ("omega1_rad_s", "omega2_rad_s"),
        (r"$\omega_1$", r"$\omega_2$"),
        "angular velocity [rad/s]",
        "Fig. 10 of [1]: angular velocities of links 1 and 2",
    )


def plot_angular_accelerations(traj: Any, ax: Any = None, overlays: Sequence[tuple[str, Any]] = ()) -> Any:
    """Fig. 11 of [1]: angular accelerations alpha1, alpha2 [rad/s^2] versus time.

    Parameters
    ----------
    traj : scaralab.kinematics.trajectory.JointTrajectory or mapping
        The trajectory, or its ``to_dict()`` (keys ``t_s`` [s], ``alpha1_rad_s2``,
        ``alpha2_rad_s2`` [rad/s^2], optional ``singular_times_s``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    overlays : sequence of (str, mapping or result)
        ``(label, data)`` pairs drawn dashed, with the same keys.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    return _time_plot(
        traj,
        ax,
        overlays,
        ("alpha1_rad_s2", "alpha2_rad_s2"),
        (r"$\alpha_1$", r"$\alpha_2$"),
        r"angular acceleration [rad/s$^2$]",
        "Fig. 11 of [1]: angular accelerations of links 1 and 2",
    )


@draws("scaralab.kinematics.trajectory.JointTrajectory")
def plot_joint_trajectory(
    traj: Any, ax: Any = None, *, kind: str = "angles", overlays: Sequence[tuple[str, Any]] = ()
) -> Any:
    """Fig 9, 10 or 11 of [1] along a joint trajectory.

    Parameters
    ----------
    traj : scaralab.kinematics.trajectory.JointTrajectory
        The trajectory.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.
    kind : {"angles", "velocities", "accelerations"}
        Fig 9 (theta2 vs theta1 [deg], :func:`plot_theta2_vs_theta1`), Fig 10 (omega [rad/s],
        :func:`plot_angular_velocities`) or Fig 11 (alpha [rad/s^2], :func:`plot_angular_accelerations`).
    overlays : sequence of (str, mapping or result)
        ``(label, data)`` pairs where ``data`` is a mapping (or object with ``to_dict()``) holding the same
        keys (``t_s``, ``theta1_rad``, ``omega1_rad_s``, ...), e.g. a MuJoCo run or
        :func:`scaralab.kinematics.trajectory.paper_history`.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.

    Raises
    ------
    ConfigError
        For an unknown ``kind``.
    """
    fn = {
        "angles": plot_theta2_vs_theta1,
        "velocities": plot_angular_velocities,
        "accelerations": plot_angular_accelerations,
    }.get(kind)
    if fn is None:
        raise ConfigError(f"kind: must be angles, velocities or accelerations (got {kind!r})")
    return fn(traj, ax=ax, overlays=overlays)


@draws("scaralab.kinematics.workspace.WorkspaceGrid")
def plot_workspace_grid(ws: Any, ax: Any = None) -> Any:
    """Figs. 5 / 6 of [1]: tip points of the (theta1, theta2) meshgrid, coloured by theta1 [deg].

    The outer (a + b) and inner (|a - b|) workspace circles [m] are drawn dashed.

    Parameters
    ----------
    ws : scaralab.kinematics.workspace.WorkspaceGrid
        The grid (``x``, ``y`` [m], ``theta1`` [rad], radii [m], ranges [rad]).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (a colour bar is added next to it); None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(6.0, 5.6))
    stride = max(1, int(np.ceil(ws.x.size / 6000)))
    sc = ax.scatter(
        ws.x.ravel()[::stride],
        ws.y.ravel()[::stride],
        c=np.degrees(ws.theta1.ravel()[::stride]),
        s=3,
        cmap="viridis",
        label="tip points of the grid",
        rasterized=True,
    )
    fig.colorbar(sc, ax=ax, label=r"$\theta_1$ [deg]")
    t = np.linspace(0, 2 * np.pi, 361)
    for r, nm in ((ws.outer_radius, "outer radius a+b"), (ws.inner_radius, "inner radius |a-b|")):
        if r > 0:
            ax.plot(r * np.cos(t), r * np.sin(t), "k--", linewidth=0.8, label=f"{nm} = {r:.3g} m")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    fig_no = ws.figure_number
    prefix = f"Fig. {fig_no} of [1]: " if fig_no else ""
    _caption(
        ax,
        f"{prefix}X-Y from forward kinematics, "
        f"{np.degrees(ws.theta1_range[0]):.0f}…{np.degrees(ws.theta1_range[1]):.0f}° × "
        f"{np.degrees(ws.theta2_range[0]):.0f}…{np.degrees(ws.theta2_range[1]):.0f}°",
    )
    return fig


@draws("scaralab.kinematics.workspace.RoundTrip")
def plot_round_trip(rt: Any, ax: Any = None) -> Any:
    """Fig. 7 of [1]: angles recovered by inverse kinematics versus the forward-kinematics inputs.

    A new figure has a second panel: the log10 position error [m] of FK(IK(x)) over
    the (theta1, theta2) grid.

    Parameters
    ----------
    rt : scaralab.kinematics.workspace.RoundTrip
        The round trip (angles given and recovered [rad], position errors [m]).
    ax : matplotlib.axes.Axes, optional
        Axes for the angle panel only; None: a new two-panel figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, axes = new_axes(ax, ncols=2, figsize=(10.0, 4.2)) if ax is None else (ax.figure, [ax, None])
    a0 = axes[0]
    stride = max(1, int(np.ceil(rt.theta1.size / 4000)))
    for key, lab, mk in (("theta1", r"$\theta_1$", "o"), ("theta2", r"$\theta_2$", "s")):
        g = np.mod(getattr(rt, key).ravel()[::stride], 2 * np.pi)
        diff = np.mod(getattr(rt, key + "_ik").ravel()[::stride] - g + np.pi, 2 * np.pi) - np.pi
        given, got = np.degrees(g), np.degrees(g + diff)  # the recovered angle nearest to the given one
        a0.plot(given, got, mk, markersize=2, linestyle="none", label=f"{lab} ({rt.method})", rasterized=True)
    a0.plot([0, 360], [0, 360], "k-", linewidth=0.7, label="identity")
    a0.set_xlabel("angle given to forward kinematics [deg]")
    a0.set_ylabel("angle from inverse kinematics [deg]")
    a0.grid(True, alpha=0.3)
    a0.legend(loc="best", fontsize=8)
    _caption(a0, f"Fig. 7 of [1]: IK round trip, max angle error {np.degrees(rt.max_angle_error):.2e}°")
    if axes[1] is not None:
        a1 = axes[1]
        err = np.where(np.isfinite(rt.position_error), rt.position_error, np.nan)
        t1d, t2d = np.degrees(rt.theta1), np.degrees(rt.theta2)
        im = a1.imshow(
            np.log10(np.maximum(err, 1e-17)),
            origin="lower",
            aspect="auto",
            cmap="magma",
            extent=(t1d.min(), t1d.max(), t2d.min(), t2d.max()),
            interpolation="nearest",
        )
        fig.colorbar(im, ax=a1, label="log10 position error [m]")
        a1.set_xlabel(r"$\theta_1$ [deg]")
        a1.set_ylabel(r"$\theta_2$ [deg]")
        _caption(a1, f"FK∘IK position error (max {rt.max_position_error:.2e} m)")
    return fig


@draws("scaralab.kinematics.workspace.ReachableRegion")
def plot_reachable_region(region: Any, ax: Any = None) -> Any:
    """Reachable region of the tip with joint limits: occupancy and boundary [m].

    Parameters
    ----------
    region : scaralab.kinematics.workspace.ReachableRegion
        Occupancy grid with its ``x_edges``, ``y_edges`` [m], boundary pixels [m]
        and areas [m^2].
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(6.0, 5.6))
    ax.imshow(
        region.occupancy.T.astype(float),
        origin="lower",
        cmap="Blues",
        vmin=0,
        vmax=1.5,
        extent=(region.x_edges[0], region.x_edges[-1], region.y_edges[0], region.y_edges[-1]),
        interpolation="nearest",
    )
    ax.plot(region.boundary_x, region.boundary_y, "k.", markersize=1.5, label="boundary pixels")
    ax.plot([], [], "s", color="#6fa8dc", label=f"reachable, area {region.area:.4g} m²")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    _caption(ax, f"Reachable region with joint limits (closed-form area {region.area_closed_form:.4g} m²)")
    return fig


@draws("scaralab.kinematics.workspace.DexterityMap")
def plot_dexterity_map(dm: Any, ax: Any = None, quantity: str = "manipulability") -> Any:
    """Manipulability |det J| [m^2/rad^2] or inverse condition number 1/κ of J over the workspace (x-y).

    Parameters
    ----------
    dm : scaralab.kinematics.workspace.DexterityMap
        The map (``x``, ``y`` [m], ``manipulability``, ``condition_number``, shape (n, n)).
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (a colour bar is added next to it); None: a new figure.
    quantity : {"manipulability", "condition_number"}
        What to draw; ``"condition_number"`` draws its inverse 1/κ [-] (0 at singularities).

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(6.0, 5.6))
    if quantity == "manipulability":
        values, label = dm.manipulability, "manipulability |det J| [m²/rad²]"
    else:
        with np.errstate(divide="ignore"):
            values, label = 1.0 / dm.condition_number, r"inverse condition number $1/\kappa(J)$ [-]"
    im = ax.imshow(
        np.ma.masked_invalid(values),
        origin="lower",
        cmap="viridis",
        interpolation="nearest",
        extent=(dm.x.min(), dm.x.max(), dm.y.min(), dm.y.max()),
    )
    fig.colorbar(im, ax=ax, label=label)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    _caption(ax, f"{quantity.replace('_', ' ')} over the workspace ({dm.branch})")
    return fig


def plot_arm_poses(
    robot: Any, poses: Sequence[tuple[str, float, float]], target: tuple[float, float] | None = None, ax: Any = None
) -> Any:
    """The arm drawn as two links for each ``(label, q1, q2)`` [rad], with the workspace circles [m].

    Parameters
    ----------
    robot : Scara
        The robot (link lengths a, b [m]).
    poses : sequence of (str, float, float)
        ``(label, q1, q2)`` with the joint angles [rad].
    target : tuple of float, optional
        Tool-point target ``(x, y)`` [m] marked with a cross.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; None: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or ``ax.figure``.
    """
    fig, ax = new_axes(ax, figsize=(5.6, 5.4))
    a, b = link_lengths(robot)
    t = np.linspace(0, 2 * np.pi, 361)
    for r in (a + b, abs(a - b)):
        if r > 0:
            ax.plot(r * np.cos(t), r * np.sin(t), "k:", linewidth=0.7)
    for i, (label, q1, q2) in enumerate(poses):
        ex, ey = elbow(robot, q1)
        tx, ty = forward(robot, q1, q2)
        ax.plot(
            [0, float(ex), float(tx)],
            [0, float(ey), float(ty)],
            "-o",
            color=f"C{i}",
            linewidth=2.5,
            label=f"{label}: q1 = {np.degrees(q1):.2f}°, q2 = {np.degrees(q2):.2f}°",
        )
    if target is not None:
        ax.plot(*target, "kx", markersize=10, label="target")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _caption(ax, "Arm pose (links 1 and 2 seen from above)")
    return fig
