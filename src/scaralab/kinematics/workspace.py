"""Workspace of the SCARA arm: angle grids (Figs 5-6 of [1]), reachable region with joint
limits, dexterity maps, and the inverse-kinematics round trip of Fig 7 of [1].

References
----------
.. [1] "Vibration and kinematic analysis of SCARA robot structure", §5, Figs 5-7.
.. [2] T. Yoshikawa, "Manipulability of robotic mechanisms", Int. J. Robotics Research 4(2), 1985.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scaralab.kinematics import closed_form as kin
from scaralab.kinematics import paper as pk
from scaralab.errors import ConfigError
from scaralab.outputs.serialize import frozen_arrays
from scaralab.outputs.plottable import Plottable

__all__ = [
    "WorkspaceGrid",
    "ReachableRegion",
    "DexterityMap",
    "RoundTrip",
    "WorkspaceAnalysis",
    "angle_grid",
    "reachable_region",
    "dexterity_map",
    "round_trip",
    "analyse",
]

# The paper's meshgrid ranges [rad]: Fig 5 is 0..180 deg x 0..180 deg, Fig 6 0..360 x 0..360.
_PAPER_RANGES = {5: ((0.0, math.pi), (0.0, math.pi)), 6: ((0.0, 2 * math.pi), (0.0, 2 * math.pi))}
CONVENTIONS = ("absolute", "joint")


# Poses per block of the round trip: the temporaries of IK, FK and the errors of a block stay in cache and are
# reused, so time and memory grow linearly with the grid.
BLOCK = 1 << 14


def _frozen(a: Any) -> np.ndarray:
    arr = np.array(a)
    arr.setflags(write=False)
    return arr


def _owned(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only in place (for arrays created here and handed over: no copy)."""
    a.setflags(write=False)
    return a


def _csv(cols: dict[str, np.ndarray]) -> str:
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    np.savetxt(buf, np.column_stack([np.ravel(v).astype(float) for v in cols.values()]), delimiter=",", fmt="%.12g")
    return buf.getvalue()


def _range(name: str, r: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in r)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be two numbers [rad] (got {r!r})") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(f"{name}: must be finite with lower < upper (got [{lo:g}, {hi:g}] rad)")
    return lo, hi


def _count(name: str, n: Any, minimum: int = 2, maximum: int = 4001) -> int:
    if int(n) != n or not minimum <= n <= maximum:
        raise ConfigError(f"{name}: must be an integer in [{minimum}, {maximum}] (got {n!r})")
    return int(n)


# -- angle grids --------------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class WorkspaceGrid(Plottable):
    """Tip points of a (theta1, theta2) meshgrid (Figs 5-6 of [1]).

    Attributes
    ----------
    theta1, theta2 : ndarray, shape (n2, n1)
        Absolute link angles [rad] (``meshgrid`` layout: theta1 varies along axis 1).
    q1, q2 : ndarray
        The same poses as joint angles [rad].
    x, y : ndarray
        Tip coordinates [m].
    convention : str
        How the grid ranges were read: ``"absolute"`` (theta2 from +x, the
        paper's symbols) or ``"joint"`` (the second range is q2, relative).
    theta1_range, theta2_range : (float, float)
        The ranges as given [rad].
    outer_radius : float
        Reach a + b [m] (the annulus drawn with the grid).
    inner_radius : float
        |a − b| [m].
    figure_number : int or None
        5 or 6 when the ranges are the paper's.
    """

    theta1: np.ndarray
    theta2: np.ndarray
    q1: np.ndarray
    q2: np.ndarray
    x: np.ndarray
    y: np.ndarray
    convention: str
    theta1_range: tuple[float, float]
    theta2_range: tuple[float, float]
    outer_radius: float
    inner_radius: float
    figure_number: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON summary of the grid, keyed with units.

        Returns
        -------
        dict
            Convention, figure number, angle ranges [deg], shape, x/y/radius ranges [m], outer and inner radius [m].
        """
        r = np.hypot(self.x, self.y)
        return {
            "convention": self.convention,
            "figure_number": self.figure_number,
            "theta1_range_deg": np.degrees(self.theta1_range).tolist(),
            "theta2_range_deg": np.degrees(self.theta2_range).tolist(),
            "shape": list(self.x.shape),
            "x_range_m": [float(self.x.min()), float(self.x.max())],
            "y_range_m": [float(self.y.min()), float(self.y.max())],
            "radius_range_m": [float(r.min()), float(r.max())],
            "outer_radius_m": self.outer_radius,
            "inner_radius_m": self.inner_radius,
        }

    def to_csv(self) -> str:
        """The grid as CSV text.

        Returns
        -------
        str
            Header and one row per grid point: theta1_rad, theta2_rad, q1_rad, q2_rad, x_m, y_m.
        """
        return _csv(
            {
                "theta1_rad": self.theta1,
                "theta2_rad": self.theta2,
                "q1_rad": self.q1,
                "q2_rad": self.q2,
                "x_m": self.x,
                "y_m": self.y,
            }
        )


def angle_grid(
    robot: Any,
    theta1_range: Any = (0.0, math.pi),
    theta2_range: Any = (0.0, math.pi),
    n: int | tuple[int, int] = 91,
    convention: str = "absolute",
) -> WorkspaceGrid:
    """Forward kinematics over a meshgrid of angles (the paper's MATLAB ``meshgrid`` procedure, §5 of [1]).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    theta1_range, theta2_range : (lo, hi)
        Ranges [rad], inclusive.
    n : int or (n1, n2)
        Points per range (2 .. 4001).
    convention : {"absolute", "joint"}
        Whether the second range is theta2 (absolute, as the symbols of eqs
        (1)-(12)) or q2 (relative to link 1, as robot controllers and the
        common MATLAB two-link recipe use).

    Returns
    -------
    WorkspaceGrid
        Angles [rad] and tip points [m], shape (n2, n1), read-only.

    Raises
    ------
    ConfigError
        For a bad range, count or convention.

    Examples
    --------
    >>> g = angle_grid((1.0, 1.0), n=3)
    >>> g.x.shape, float(g.x[0, 0]), float(g.x[-1, -1])
    ((3, 3), 2.0, -2.0)
    """
    if convention not in CONVENTIONS:
        raise ConfigError(f"convention: must be absolute or joint (got {convention!r})")
    r1, r2 = _range("theta1_range", theta1_range), _range("theta2_range", theta2_range)
    n1, n2 = (n, n) if np.ndim(n) == 0 else tuple(n)
    n1, n2 = _count("n", n1), _count("n", n2)
    t1, s2 = np.meshgrid(np.linspace(*r1, n1), np.linspace(*r2, n2))
    if convention == "absolute":
        t2 = s2
        q1, q2 = kin.absolute_to_joint(t1, t2)
    else:
        q1, q2 = t1, s2
        _, t2 = kin.joint_to_absolute(q1, q2)
    x, y = kin.forward(robot, q1, q2)
    a, b = kin.link_lengths(robot)
    fig = next(
        (
            k
            for k, (ra, rb) in _PAPER_RANGES.items()
            if np.allclose(ra, r1, atol=1e-12) and np.allclose(rb, r2, atol=1e-12)
        ),
        None,
    )
    return WorkspaceGrid(*(_owned(v) for v in (t1, t2, q1, q2, x, y)), convention, r1, r2, a + b, abs(a - b), fig)


def _paper_grid(robot: Any, figure: int = 5, n: int = 91, convention: str = "absolute") -> WorkspaceGrid:
    """The grid of Fig. 5 (0..180 deg x 0..180 deg) or Fig. 6 (0..360 x 0..360) of [1].

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    figure : {5, 6}
        Which figure's ranges.
    n : int
        Points per range.
    convention : {"absolute", "joint"}
        How the second range is read (:func:`angle_grid`).

    Returns
    -------
    WorkspaceGrid
        Angles [rad] and tip points [m], shape (n, n).
    """
    if figure not in _PAPER_RANGES:
        raise ConfigError(f"figure: must be 5 or 6 (got {figure!r})")
    return angle_grid(robot, *_PAPER_RANGES[figure], n=n, convention=convention)


# -- reachable region ---------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class ReachableRegion(Plottable):
    """Reachable tip region with joint limits, by exact IK membership on a pixel grid.

    Attributes
    ----------
    x_edges, y_edges : ndarray
        Pixel edges [m], shapes (nx + 1,), (ny + 1,).
    occupancy : ndarray of bool, shape (nx, ny)
        Pixel centre reachable by at least one branch within the limits.
    area : float
        Pixel count x pixel area [m^2].
    area_closed_form : float
        Exact area where a closed form exists (see :func:`_closed_form_area`), else NaN.
    boundary_x, boundary_y : ndarray
        Centres of occupied pixels with an unoccupied neighbour [m].
    pixel : float
        Pixel size [m]; the numeric area is within about perimeter x pixel of the truth.
    reach : float
        Outer radius a + b [m].
    inner_radius : float
        Inner radius |a − b| [m] of the annulus without limits.
    """

    x_edges: np.ndarray
    y_edges: np.ndarray
    occupancy: np.ndarray
    area: float
    area_closed_form: float
    boundary_x: np.ndarray
    boundary_y: np.ndarray
    pixel: float
    reach: float
    inner_radius: float

    def to_dict(self) -> dict[str, Any]:
        """JSON summary of the region, keyed with units.

        Returns
        -------
        dict
            Areas [m^2] (numeric and closed form), pixel size [m], pixel count, reach and inner radius [m], x extent [m].
        """
        xc = 0.5 * (self.x_edges[1:] + self.x_edges[:-1])
        occ_x = xc[self.occupancy.any(axis=1)]
        return {
            "area_m2": self.area,
            "area_closed_form_m2": self.area_closed_form if math.isfinite(self.area_closed_form) else None,
            "pixel_m": self.pixel,
            "pixels": int(self.occupancy.sum()),
            "reach_m": self.reach,
            "inner_radius_m": self.inner_radius,
            "x_extent_m": [float(occ_x.min()), float(occ_x.max())] if occ_x.size else None,
        }


def _closed_form_area(robot: Any) -> float:
    """Exact area [m^2] of the reachable region, where a closed form exists, else NaN.

    The area element of the tip map is ``|det J| dq1 dq2 = a b |sin q2| dq1 dq2``
    and the map is one-to-one on one branch (q2 of one sign) with q1 spanning at
    most a turn, so:

    * q2 range on one side of 0: ``A = (q1_hi - q1_lo) a b |cos q2_lo - cos q2_hi|``;
    * q1 unlimited (a full turn), any q2 range: the region is an annulus union
      over the radii ``r(|q2|)``; with |q2| covering ``[u_lo, u_hi]``,
      ``A = 2 pi a b (cos u_lo - cos u_hi)``.  No limits: ``4 pi a b``
      = ``pi ((a+b)^2 - (a-b)^2)``.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (its joint limits), or the link lengths [m] (no limits).

    Returns
    -------
    float
        The area [m^2], or NaN where no closed form applies.
    """
    a, b = kin.link_lengths(robot)
    lim = getattr(robot, "limits", None)
    (l1, h1) = lim.q1 if lim is not None else (-math.pi, math.pi)
    (l2, h2) = lim.q2 if lim is not None else (-math.pi, math.pi)
    l2c, h2c = max(l2, -math.pi), min(h2, math.pi)
    if l2c >= 0.0 or h2c <= 0.0:
        return (h1 - l1) * a * b * abs(math.cos(l2c) - math.cos(h2c))
    if h1 - l1 >= 2.0 * math.pi - 1e-12:
        u_hi = max(-l2c, h2c)
        return 2.0 * math.pi * a * b * (1.0 - math.cos(u_hi))
    return float("nan")


def reachable_region(robot: Any, pixels: int = 401) -> ReachableRegion:
    """Reachable region on a ``pixels x pixels`` grid over the square of side 2 (a + b).

    A pixel centre is reachable when the closed-form IK of either branch gives
    a solution within the joint limits (exact membership, no sampling of the
    joint space; the base axis of an a = b arm counts when q2 = ±pi is allowed);
    the area is the pixel count times the pixel area.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm (its joint limits), or the link lengths [m].
    pixels : int
        Pixels per side (11 .. 4001).

    Returns
    -------
    ReachableRegion
        Occupancy (pixels, pixels), areas [m^2] and boundary points [m].
    """
    npx = _count("pixels", pixels, 11, 4001)
    a, b = kin.link_lengths(robot)
    reach = a + b
    edges = np.linspace(-reach, reach, npx + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    X, Y = np.meshgrid(centres, centres, indexing="ij")
    occ = np.zeros(X.shape, dtype=bool)
    for branch in kin.BRANCHES:
        sol = kin.inverse(robot, X, Y, branch, raise_on_invalid=False)
        occ |= sol.valid
    # the base axis of an a = b arm is reached folded (q2 = ±pi) at any q1: reachable if the limits allow it
    at_origin = sol.status == kin.IKStatus.ORIGIN
    if at_origin.any():
        q1_any = getattr(getattr(robot, "limits", None), "q1", (0.0, 0.0))[0]
        if bool(kin.within_limits(robot, q1_any, math.pi)) or bool(kin.within_limits(robot, q1_any, -math.pi)):
            occ |= at_origin
    h = edges[1] - edges[0]
    pad = np.pad(occ, 1)
    interior = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    edge = occ & ~interior
    return ReachableRegion(
        _frozen(edges),
        _frozen(edges),
        _frozen(occ),
        float(occ.sum() * h * h),
        _closed_form_area(robot),
        _frozen(X[edge]),
        _frozen(Y[edge]),
        float(h),
        reach,
        abs(a - b),
    )


# -- dexterity ----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class DexterityMap(Plottable):
    """Manipulability |det J| [m^2/rad^2] and condition number of J over an x-y grid (NaN outside).

    Attributes
    ----------
    x, y : ndarray, shape (n, n)
        Grid points [m] (``meshgrid`` layout).
    manipulability : ndarray, shape (n, n)
        |det J| [m^2/rad^2] on the branch; NaN where unreachable.
    condition_number : ndarray, shape (n, n)
        Condition number of J [-]; NaN where unreachable.
    branch : str
        Inverse-kinematics branch ("elbow-down" or "elbow-up").

    See Also
    --------
    scaralab.plotting.kinematics.plot_dexterity_map
        ``plot(ax=None, quantity="manipulability")``: the map of one measure.
    """

    x: np.ndarray
    y: np.ndarray
    manipulability: np.ndarray
    condition_number: np.ndarray
    branch: str

    def to_dict(self) -> dict[str, Any]:
        """JSON summary of the map, keyed with units.

        Returns
        -------
        dict
            Branch, maximum manipulability [m^2], minimum condition number, shape.
        """
        m = self.manipulability
        ok = np.isfinite(m)
        return {
            "branch": self.branch,
            "max_manipulability_m2": float(np.max(m[ok])) if ok.any() else None,
            "min_condition_number": float(np.min(self.condition_number[ok])) if ok.any() else None,
            "shape": list(m.shape),
        }


def dexterity_map(robot: Any, n: int = 201, branch: str = "elbow-down") -> DexterityMap:
    """Manipulability and condition number on an ``n x n`` x-y grid over the workspace.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    n : int
        Points per side of the square of side 2 (a + b) (3 .. 4001).
    branch : {"elbow-down", "elbow-up"}
        The IK branch whose joints the map is taken at.

    Returns
    -------
    DexterityMap
        x, y [m] and the maps [m^2/rad^2] and [-], shape (n, n), NaN where unreachable.
    """
    n = _count("n", n, 3, 4001)
    reach = sum(kin.link_lengths(robot))
    xs = np.linspace(-reach, reach, n)
    X, Y = np.meshgrid(xs, xs)
    sol = kin.inverse(robot, X, Y, branch, raise_on_invalid=False)
    q1 = np.where(sol.valid, sol.q1, 0.0)
    q2 = np.where(sol.valid, sol.q2, 0.0)
    m = np.where(sol.valid, kin.manipulability(robot, q1, q2), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(sol.valid, kin.condition_number(robot, q1, q2), np.nan)
    return DexterityMap(_frozen(X), _frozen(Y), _frozen(m), _frozen(k), branch)


# -- Fig 7: IK round trip -----------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class RoundTrip(Plottable):
    """FK -> IK round trip over a grid (Fig 7 of [1]).

    Attributes
    ----------
    theta1, theta2 : ndarray
        Angles given to forward kinematics [rad].
    theta1_ik, theta2_ik : ndarray
        Angles recovered by inverse kinematics with the matching branch (sign of q2) [rad].
    angle_error : ndarray
        max(|wrap(theta1_ik - theta1)|, |wrap(theta2_ik - theta2)|) [rad]; NaN where undefined.
    position_error : ndarray
        |FK(IK(x, y)) - (x, y)| [m], worst of both branches; NaN where IK is undefined.
    position_error_by_branch : dict
        Branch name -> |FK(IK(x, y)) - (x, y)| [m] of that branch (same shape).
    method : str
        ``"closed-form"``, ``"paper"`` or ``"paper-printed"``.
    undefined : int
        Grid points where IK has no unique answer (the base axis with a = b).
    """

    theta1: np.ndarray
    theta2: np.ndarray
    theta1_ik: np.ndarray
    theta2_ik: np.ndarray
    angle_error: np.ndarray
    position_error: np.ndarray
    position_error_by_branch: dict
    method: str
    undefined: int

    @property
    def max_angle_error(self) -> float:
        """Maximum angle error over the grid [rad] (NaN when undefined everywhere).

        Returns
        -------
        float
            The maximum [rad].
        """
        return float(np.nanmax(self.angle_error)) if np.isfinite(self.angle_error).any() else float("nan")

    @property
    def max_position_error(self) -> float:
        """Maximum position error over the grid and both branches [m] (NaN when undefined everywhere).

        Returns
        -------
        float
            The maximum [m].
        """
        return float(np.nanmax(self.position_error)) if np.isfinite(self.position_error).any() else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON summary of the round trip, keyed with units.

        Returns
        -------
        dict
            Method, point counts, maximum angle error [rad] and [deg], maximum position error [m] (per branch too).
        """
        return {
            "method": self.method,
            "points": int(self.theta1.size),
            "undefined_points": self.undefined,
            "max_angle_error_rad": self.max_angle_error,
            "max_angle_error_deg": math.degrees(self.max_angle_error),
            "max_position_error_m": self.max_position_error,
            "max_position_error_by_branch_m": {
                k: float(np.nanmax(v)) if np.isfinite(v).any() else None
                for k, v in self.position_error_by_branch.items()
            },
        }

    def to_csv(self) -> str:
        """The round trip as CSV text.

        Returns
        -------
        str
            Header and per grid point: given and recovered angles [rad], angle error [rad], position error [m].
        """
        return _csv(
            {
                "theta1_rad": self.theta1,
                "theta2_rad": self.theta2,
                "theta1_ik_rad": self.theta1_ik,
                "theta2_ik_rad": self.theta2_ik,
                "angle_error_rad": self.angle_error,
                "position_error_m": self.position_error,
            }
        )


METHODS = ("closed-form", "paper", "paper-printed")


def round_trip(robot: Any, grid: WorkspaceGrid, method: str = "closed-form", block: int = BLOCK) -> RoundTrip:
    """Feed the grid's tip points back through IK and compare (Fig 7 of [1]).

    Joint limits are not applied (the paper's grids span full turns).  The
    branch that should recover the given angles is the sign of q2 (both branches
    coincide at q2 = 0 and ±pi).  The grid is processed in blocks of ``block``
    poses written into the result arrays, so time and memory are linear in the
    number of poses (the values do not depend on the block size).

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    grid : WorkspaceGrid
        Poses and their tip points (:func:`angle_grid`), n1 x n2 points.
    method : {"closed-form", "paper", "paper-printed"}
        The inverse kinematics: :func:`scaralab.kinematics.closed_form.inverse`, or the paper's
        half-angle formulas eqs (1)-(4) of [1] as corrected or as printed.
    block : int
        Poses per block (>= 1).

    Returns
    -------
    RoundTrip
        Recovered angles [rad], angle errors [rad] and position errors [m], each of the grid's shape.
    """
    if method not in METHODS:
        raise ConfigError(f"method: must be one of {', '.join(METHODS)} (got {method!r})")
    if int(block) != block or block < 1:
        raise ConfigError(f"block: must be a positive integer (got {block!r})")

    def solve(branch: str, x: np.ndarray, y: np.ndarray) -> kin.IKSolution:
        if method == "closed-form":
            return kin.inverse(robot, x, y, branch, check_limits=False, raise_on_invalid=False)
        return pk.inverse(
            robot, x, y, branch, printed=method == "paper-printed", check_limits=False, raise_on_invalid=False
        )

    shape = grid.x.shape
    gx, gy = grid.x.reshape(-1), grid.y.reshape(-1)
    g1, g2, gq2 = grid.theta1.reshape(-1), grid.theta2.reshape(-1), grid.q2.reshape(-1)
    n = gx.size
    t1, t2, err, worst = (np.empty(n) for _ in range(4))
    pos_err = {br: np.empty(n) for br in kin.BRANCHES}
    undefined = 0
    for lo in range(0, n, int(block)):
        p = slice(lo, lo + int(block))
        sols = {br: solve(br, gx[p], gy[p]) for br in kin.BRANCHES}
        for br, s in sols.items():
            xr, yr = kin.forward(robot, s.q1, s.q2)
            pos_err[br][p] = np.where(s.valid, np.hypot(xr - gx[p], yr - gy[p]), np.nan)
        down = kin.wrap_angle(gq2[p]) >= 0.0
        t1[p] = np.where(down, sols["elbow-down"].theta1, sols["elbow-up"].theta1)
        t2[p] = np.where(down, sols["elbow-down"].theta2, sols["elbow-up"].theta2)
        e = np.maximum(np.abs(kin.wrap_angle(t1[p] - g1[p])), np.abs(kin.wrap_angle(t2[p] - g2[p])))
        valid = sols["elbow-down"].valid & sols["elbow-up"].valid
        err[p] = np.where(valid, e, np.nan)
        worst[p] = np.fmax(pos_err["elbow-down"][p], pos_err["elbow-up"][p])
        undefined += int((~valid).sum())
    pos_err = {br: _owned(v.reshape(shape)) for br, v in pos_err.items()}
    return RoundTrip(
        grid.theta1,
        grid.theta2,
        _owned(t1.reshape(shape)),
        _owned(t2.reshape(shape)),
        _owned(err.reshape(shape)),
        _owned(worst.reshape(shape)),
        pos_err,
        method,
        undefined,
    )


# -- everything at once -------------------------------------------------------------


@dataclass(frozen=True, eq=False)  # holds arrays: identity equality
@frozen_arrays
class WorkspaceAnalysis:
    """Figs 5-7 of [1] and the reachable region, for the CLI and the report.

    Attributes
    ----------
    fig5, fig6 : WorkspaceGrid
        The tip grids of Figs 5 and 6 of [1].
    round_trips : dict
        Method ("closed-form", "paper", "paper-printed") -> :class:`RoundTrip` (Fig 7).
    region : ReachableRegion
        Reachable region with the joint limits.
    dexterity : DexterityMap
        Manipulability and condition number over the workspace.
    """

    fig5: WorkspaceGrid
    fig6: WorkspaceGrid
    round_trips: dict
    region: ReachableRegion
    dexterity: DexterityMap

    def to_dict(self) -> dict[str, Any]:
        """JSON summary, keyed with units.

        Returns
        -------
        dict
            Area [m^2], reach and inner radius [m], maximum round-trip errors per method [m], [rad], and the
            summaries of the grids, the dexterity map and the region.
        """
        rt = {k: v.to_dict() for k, v in self.round_trips.items()}
        return {
            "area_m2": self.region.area,
            "area_closed_form_m2": self.region.to_dict()["area_closed_form_m2"],
            "reach_m": self.region.reach,
            "inner_radius_m": self.region.inner_radius,
            "max_round_trip_position_error_m": rt["closed-form"]["max_position_error_m"],
            "max_round_trip_angle_error_rad": rt["closed-form"]["max_angle_error_rad"],
            "round_trip": rt,
            "fig5": self.fig5.to_dict(),
            "fig6": self.fig6.to_dict(),
            "dexterity": self.dexterity.to_dict(),
            "region": self.region.to_dict(),
        }


def analyse(robot: Any, n: int = 91, pixels: int = 401, convention: str = "absolute") -> WorkspaceAnalysis:
    """Figs 5 and 6 grids, Fig 7 round trips (closed form, paper corrected, paper printed) on the
    Fig 6 grid, the reachable region and the manipulability map.

    Parameters
    ----------
    robot : Scara or (a, b)
        The arm, or the link lengths [m].
    n : int
        Grid points per angle range of Figs 5-7 (time and memory linear in n^2).
    pixels : int
        Pixels per side of the reachable region (the dexterity map takes pixels // 2).
    convention : {"absolute", "joint"}
        How the grids' second range is read (:func:`angle_grid`).

    Returns
    -------
    WorkspaceAnalysis
        Everything above.
    """
    f5 = _paper_grid(robot, 5, n, convention)
    f6 = _paper_grid(robot, 6, n, convention)
    rts = {m: round_trip(robot, f6, m) for m in METHODS}
    return WorkspaceAnalysis(f5, f6, rts, reachable_region(robot, pixels), dexterity_map(robot, max(3, pixels // 2)))
