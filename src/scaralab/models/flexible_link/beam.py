"""Beam finite elements and the assembled flexible-link arm (:class:`FlexibleArmModel`, :func:`build_model`).

The mass rule of a link that is not a uniform beam (:func:`link_mass_rule`), the quill's free length
(:func:`quill_free_length`), the Hermite-cubic beam element, the rows linear in (1, cos q2, sin q2) that
give M(q2) as six constant matrices, and the Craig–Bampton reduction (:meth:`FlexibleArmModel.reduce`).
The structure, the mass rule and the reduction are described in :mod:`scaralab.models.flexible_link`.

Why one module: the element, its assembly and the arm model built from them share the element's
private beam and row records (``_Beam``, ``_Rows``); about a third of the module is docstrings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models import flexible_joint as fj
from scaralab.models.linear_system import LinearSystem

__all__ = [
    "FLEXIBLE_LINK_MODELS",
    "DEFAULT_CB_MODES",
    "PARTICIPATION_NAMES",
    "BeamMass",
    "link_mass_rule",
    "quill_free_length",
    "FlexibleArmModel",
    "build_model",
]

FLEXIBLE_LINK_MODELS = ("flexible-link", "flexible-link-4dof")
DEFAULT_CB_MODES = 2  # fixed-interface modes per beam of the reduced model
PARTICIPATION_NAMES = ("link1_bending", "link2_bending", "quill_bending", "joint_torsion", "servo")


# -- the mass rule --------------------------------------------------------------------


@dataclass(frozen=True)
class BeamMass:
    """A link as a uniform beam plus lumped masses (the mass rule of the module docstring).

    Attributes
    ----------
    name : str
        ``"link1"`` or ``"link2"``.
    length : float
        [m].
    beam_mass : float
        Mass of the uniform beam [kg], > 0.
    hub_mass, tip_mass, mid_mass : float
        Point masses at x = 0, L, L/2 [kg], >= 0.
    hub_inertia : float
        Rotary inertia at the hub [kg m^2], >= 0.
    """

    name: str
    length: float
    beam_mass: float
    hub_mass: float
    tip_mass: float
    mid_mass: float
    hub_inertia: float

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self.beam_mass + self.hub_mass + self.tip_mass + self.mid_mass

    @property
    def first_moment(self) -> float:
        """First moment about the hub [kg m]."""
        L = self.length
        return (0.5 * self.beam_mass + 0.5 * self.mid_mass + self.tip_mass) * L

    @property
    def inertia_about_hub(self) -> float:
        """Moment of inertia about the joint axis [kg m^2]."""
        L = self.length
        return self.beam_mass * L * L / 3.0 + self.tip_mass * L * L + 0.25 * self.mid_mass * L * L + self.hub_inertia

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {
            "name": self.name,
            "length_m": self.length,
            "beam_mass_kg": self.beam_mass,
            "hub_mass_kg": self.hub_mass,
            "tip_mass_kg": self.tip_mass,
            "mid_mass_kg": self.mid_mass,
            "hub_inertia_kg_m2": self.hub_inertia,
        }


def link_mass_rule(link: Any) -> BeamMass:
    """The uniform beam and lumped masses that keep a link's mass, centre of mass and inertia.

    Parameters
    ----------
    link : Link
        ``mass`` [kg], ``length`` L [m], ``com`` c [m], ``inertia_zz`` I [kg m^2].

    Returns
    -------
    BeamMass
        With ``mass == link.mass``, ``first_moment == mass * com`` and
        ``inertia_about_hub == I + m c^2`` (to rounding).

    Raises
    ------
    ConfigError
        ``<link>.com`` at an end of the link, or ``<link>.inertia_zz`` too small
        for a beam with end masses (mass concentrated near the centre of mass).

    Examples
    --------
    >>> from scaralab.robot import Link
    >>> i = 1 / 12   # a uniform rod, m L^2 / 12
    >>> r = link_mass_rule(Link(1.0, 1.0, 0.5, ((i, 0, 0), (0, 0, 0), (0, 0, i)), "link1"))
    >>> round(r.beam_mass, 12), round(r.tip_mass, 12), round(r.hub_inertia, 12)
    (1.0, 0.0, 0.0)
    """
    m, L, c, inertia = float(link.mass), float(link.length), float(link.com), float(link.inertia_zz)
    name = link.name
    if not 0.0 < c < L:
        raise ConfigError(
            f"{name}.com: a flexible link (bending_stiffness given) needs 0 < com < length = "
            f"{L:g} m, so that part of its mass is a beam (got {c:g})"
        )
    m_hi = min(m, 2.0 * m * c / L, 2.0 * m * (L - c) / L)
    i_a = m * c * (L - c) - m_hi * L * L / 6.0
    i_min = m * c * (L - c) - m_hi * L * L / 4.0
    if inertia >= i_a:
        m_b, m_mid, j0 = m_hi, 0.0, inertia - i_a
    else:
        if not inertia > i_min * (1.0 + 1e-9):
            raise ConfigError(
                f"{name}.inertia_zz: must be > {i_min:.6g} kg m^2 for a flexible link with this mass and com "
                f"(the mass rule, a uniform beam plus end and mid-length masses, cannot hold less; got {inertia:g})"
            )
        m_mid = 12.0 * (i_a - inertia) / (L * L)
        m_b, j0 = m_hi - m_mid, 0.0
    m_tip = max(m * c / L - 0.5 * m_hi, 0.0)
    m_hub = max(m - m_hi - m_tip, 0.0)
    return BeamMass(name, L, m_b, m_hub, m_tip, m_mid, max(j0, 0.0))


def quill_free_length(robot: Any, z: float) -> float:
    """Free (bending) length of the quill below the end of link 2, -z [m].

    Parameters
    ----------
    robot : Scara
        Its ``quill.stroke`` [m] bounds ``z``.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (0 = top, the quill retracted).

    Returns
    -------
    float
        The free length -z [m] (0 at the top: a rigid quill), at most ``quill.stroke``.

    Raises
    ------
    ConfigError
        ``z`` not finite or outside [-quill.stroke, 0].
    """
    z = float(z)
    stroke = robot.quill.stroke
    if not math.isfinite(z) or z > 0.0 or z < -stroke - 1e-12:
        raise ConfigError(
            f"z: quill position must satisfy -quill.stroke = {-stroke:g} <= z <= 0 m "
            f"(0 = top, the quill retracted; got {z:g})"
        )
    return min(-z, stroke) if z < 0.0 else 0.0


# -- beam finite elements -------------------------------------------------------------


def _element(h: float, mu: float, ei: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite-cubic beam element (w1, theta1, w2, theta2): consistent mass and stiffness."""
    k = (
        ei
        / h**3
        * np.array(
            [
                [12.0, 6 * h, -12.0, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12.0, -6 * h, 12.0, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    m = (
        mu
        * h
        / 420.0
        * np.array(
            [
                [156.0, 22 * h, 54.0, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54.0, 13 * h, 156.0, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    return m, k


@dataclass(frozen=True)
class _Beam:
    """A clamped-free beam in its own frame: nodal (w, theta) of every node, node 0 at the clamp."""

    name: str
    x: np.ndarray  # node positions [m]
    mass: np.ndarray  # full consistent mass with lumps, (2N, 2N)
    stiffness: np.ndarray  # (2N, 2N)

    @property
    def n_free(self) -> int:
        return self.mass.shape[0] - 2

    @property
    def rigid_translation(self) -> np.ndarray:
        v = np.zeros(self.mass.shape[0])
        v[0::2] = 1.0
        return v

    @property
    def rigid_rotation(self) -> np.ndarray:
        v = np.zeros(self.mass.shape[0])
        v[0::2] = self.x
        v[1::2] = 1.0
        return v


def _beam(name: str, length: float, mu: float, ei: float, n_el: int, lumps: list[tuple[int, float, float]]) -> _Beam:
    h = length / n_el
    nn = n_el + 1
    m = np.zeros((2 * nn, 2 * nn))
    k = np.zeros((2 * nn, 2 * nn))
    me, ke = _element(h, mu, ei)
    for e in range(n_el):
        s = slice(2 * e, 2 * e + 4)
        m[s, s] += me
        k[s, s] += ke
    for node, mass, rot in lumps:
        m[2 * node, 2 * node] += mass
        m[2 * node + 1, 2 * node + 1] += rot
    return _Beam(name, np.linspace(0.0, length, nn), m, k)


# -- linear rows in (1, cos q2, sin q2) --------------------------------------------------


class _Rows:
    """Rows r = r0 + cos(q2) rc + sin(q2) rs over the generalized coordinates, shape (3, k, n)."""

    def __init__(self, arr: np.ndarray):
        self.a = arr

    @classmethod
    def unit(cls, n: int, i: int | list[int]) -> "_Rows":
        idx = [i] if isinstance(i, int) else list(i)
        a = np.zeros((3, len(idx), n))
        a[0, np.arange(len(idx)), idx] = 1.0
        return cls(a)

    @classmethod
    def zeros(cls, n: int, k: int = 1) -> "_Rows":
        return cls(np.zeros((3, k, n)))

    def __add__(self, other: "_Rows") -> "_Rows":
        return _Rows(self.a + other.a)

    def scale(self, v: float) -> "_Rows":
        return _Rows(self.a * v)

    def times_cos(self) -> "_Rows":
        assert not np.any(self.a[1:]), "rows are linear in (1, cos, sin)"
        out = np.zeros_like(self.a)
        out[1] = self.a[0]
        return _Rows(out)

    def times_sin(self) -> "_Rows":
        assert not np.any(self.a[1:]), "rows are linear in (1, cos, sin)"
        out = np.zeros_like(self.a)
        out[2] = self.a[0]
        return _Rows(out)

    def outer(self, vec: np.ndarray) -> "_Rows":
        """The (k*len(vec), n) rows vec[i] * self (self must be one row)."""
        return _Rows(np.einsum("i,tn->tin", np.asarray(vec, dtype=float), self.a[:, 0, :]))

    def __getitem__(self, sl: Any) -> "_Rows":
        return _Rows(self.a[:, sl, :] if not isinstance(sl, int) else self.a[:, sl : sl + 1, :])

    def stack(self, *others: "_Rows") -> "_Rows":
        return _Rows(np.concatenate([self.a] + [o.a for o in others], axis=1))

    def at(self, q2: Any) -> np.ndarray:
        """Evaluated at elbow angles q2 [rad]: shape q2.shape + (k, n)."""
        q2 = np.asarray(q2, dtype=float)
        c, s = np.cos(q2)[..., None, None], np.sin(q2)[..., None, None]
        return self.a[0] + c * self.a[1] + s * self.a[2]

    def transform(self, t: np.ndarray) -> "_Rows":
        return _Rows(self.a @ t)


def _quadratic(rows: _Rows, mb: np.ndarray) -> np.ndarray:
    """The six matrices (A00, A0c, A0s, Acc, Ass, Acs) of R(q2)^T Mb R(q2), shape (6, n, n)."""
    r0, rc, rs = rows.a

    def sym(a, b):
        x = a.T @ mb @ b
        return x + x.T

    return np.stack([r0.T @ mb @ r0, sym(r0, rc), sym(r0, rs), rc.T @ mb @ rc, rs.T @ mb @ rs, sym(rc, rs)])


def _evaluate(parts: np.ndarray, q2: Any) -> np.ndarray:
    q2 = np.asarray(q2, dtype=float)
    c, s = np.cos(q2)[..., None, None], np.sin(q2)[..., None, None]
    return parts[0] + c * parts[1] + s * parts[2] + c * c * parts[3] + s * s * parts[4] + s * c * parts[5]


# -- the assembled arm ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FlexibleArmModel:
    """The linearised flexible-link arm, pose-independent parts (see the module docstring).

    Attributes
    ----------
    model : str
        ``"flexible-link"`` or ``"flexible-link-4dof"``.
    dof_names, dof_units : tuple of str
        One per coordinate (n).
    mass_parts : ndarray, shape (6, n, n)
        A_00, A_c, A_s, A_cc, A_ss, A_cs of M(q2) [kg m^2, kg m, kg].
    stiffness_matrix, damping_matrix : ndarray, shape (n, n)
    stiffness_parts : dict of str -> ndarray (n, n)
        The parts of K by :data:`PARTICIPATION_NAMES` (they sum to K).
    tip_rows : ndarray, shape (3, 2, n)
        Tool-point deflection along / across link 2, linear in (1, cos q2, sin q2).
    joint_torque_matrix : ndarray, shape (n, 2)
        Joint torques (2 DOF) or link-side motor torques (4 DOF) to generalized forces.
    n_elements : int
        Elements per flexible beam (0 if none is flexible).
    cb_modes : int or None
        Fixed-interface modes per beam of a Craig–Bampton reduced model; None: the full model.
    flexible : dict of str -> bool
        Which of link1, link2, quill bend.
    quill_length : float
        Free length of the quill [m] (0: rigid quill).
    drawing : dict
        Rows for the deformed-arm drawing (node positions and displacement rows per link).
    link_lengths : tuple of float
        Lengths of link 1 and link 2 [m].
    mass_rule : tuple of BeamMass
        The mass rule of each flexible link (:func:`link_mass_rule`).
    servo_states : ServoStates or None
        The servo's integrator and current-loop states of a 4-DOF model
        (:func:`scaralab.models.flexible_joint.servo_states`), None without them.
    _cb_basis : dict
        Internal cache (not part of the API): the beam blocks (coordinate ranges) and their
        interior mass and stiffness matrices, kept by :func:`build_model` for :meth:`reduce`;
        empty in a reduced model.
    """

    model: str
    dof_names: tuple[str, ...]
    dof_units: tuple[str, ...]
    mass_parts: np.ndarray
    stiffness_matrix: np.ndarray
    damping_matrix: np.ndarray
    stiffness_parts: dict
    tip_rows: np.ndarray
    joint_torque_matrix: np.ndarray
    n_elements: int
    flexible: dict
    quill_length: float
    drawing: dict = field(repr=False)
    link_lengths: tuple[float, float] = (1.0, 1.0)
    mass_rule: tuple = ()
    cb_modes: int | None = None
    servo_states: Any = None
    _cb_basis: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.stiffness_matrix.shape[0]

    @property
    def n_joint(self) -> int:
        """Joint (and motor) coordinates, the first ones."""
        return 4 if self.model.endswith("4dof") else 2

    @property
    def n_check(self) -> int:
        """N: the lowest frequencies the convergence rule checks (joint coordinates + 1 per bending direction)."""
        dirs = (
            int(self.flexible.get("link1", False))
            + int(self.flexible.get("link2", False))
            + 2 * int(self.flexible.get("quill", False))
        )
        return min(self.n, self.n_joint + dirs)

    def mass_matrix(self, q2: Any) -> np.ndarray:
        """M(q2) [mixed units], shape q2.shape + (n, n), batched over elbow angles [rad].

        Parameters
        ----------
        q2 : float or array_like [rad], shape (...)
            Elbow angles.

        Returns
        -------
        ndarray, shape q2.shape + (n, n)
            The mass matrix at each elbow angle [kg m^2, kg m, kg by coordinate units].
        """
        return _evaluate(self.mass_parts, q2)

    def local_tip_matrix(self, q2: Any) -> np.ndarray:
        """Tool-point deflection along and across link 2 per coordinate [m per unit], shape (..., 2, n).

        Parameters
        ----------
        q2 : float or array_like [rad], shape (...)
            Elbow angles.

        Returns
        -------
        ndarray, shape q2.shape + (2, n)
            The rows ``tip_rows`` evaluated at each elbow angle: displacement along (row 0) and across
            (row 1) link 2 [m] per unit of each coordinate, in link 2's frame.
        """
        return _Rows(self.tip_rows).at(q2)

    def tip_matrix(self, q1: Any, q2: Any) -> np.ndarray:
        """Tool-point deflection (x, y) per coordinate [m per unit], shape (..., 2, n), bending included.

        Parameters
        ----------
        q1, q2 : float or array_like [rad], shape (...)
            Joint angles (shoulder, elbow), broadcast together.

        Returns
        -------
        ndarray, shape (..., 2, n)
            Base-frame tool-point displacement (x, y) [m] per unit of each coordinate.
        """
        q1, q2 = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
        local = self.local_tip_matrix(q2)  # (..., 2, n): along, across link 2
        th = q1 + q2
        c, s = np.cos(th)[..., None], np.sin(th)[..., None]
        return np.stack(
            [c * local[..., 0, :] - s * local[..., 1, :], s * local[..., 0, :] + c * local[..., 1, :]], axis=-2
        )

    def system(self, q1: float, q2: float) -> LinearSystem:
        """The :class:`LinearSystem` at the pose (q1, q2) [rad].

        Parameters
        ----------
        q1, q2 : float
            Joint angles (shoulder, elbow) [rad].

        Returns
        -------
        LinearSystem
            M(q2), K, C, the coordinates of this model and ``tip_matrix`` (2, n) at the pose;
            ``metadata`` includes the pose, ``flexible_arm`` (this model), ``stiffness_parts``,
            ``n_elements``, ``cb_modes``, ``converged_modes`` and ``quill_free_length_m``.
        """
        a, b = self.link_lengths
        x, y = a * math.cos(q1) + b * math.cos(q1 + q2), a * math.sin(q1) + b * math.sin(q1 + q2)
        n = self.n
        angle_map = np.zeros((2, n))
        angle_map[0, 0] = 1.0
        angle_map[1, :2] = 1.0
        kind = (
            "reduced (Craig-Bampton, %d modes per beam)" % self.cb_modes
            if self.cb_modes is not None
            else f"{self.n_elements} Hermite elements per beam"
            if self.n_elements
            else "no flexible beam"
        )
        meta = {
            "model": self.model,
            "q1_rad": float(q1),
            "q2_rad": float(q2),
            "x_m": float(x),
            "y_m": float(y),
            "plane": "horizontal",
            "link_lengths_m": list(self.link_lengths),
            "link_angle_matrix": angle_map.tolist(),
            "base_angles_rad": [float(q1), float(q1 + q2)],
            "flexible_arm": self,
            "stiffness_parts": self.stiffness_parts,
            "n_elements": self.n_elements,
            "cb_modes": self.cb_modes,
            "converged_modes": self.n_check,
            "quill_free_length_m": self.quill_length,
        }
        title = "flexible-link arm" + (" with servo drives" if self.n_joint == 4 else " (motors held)")
        return LinearSystem(
            self.mass_matrix(q2),
            self.stiffness_matrix,
            self.damping_matrix,
            self.dof_names,
            self.dof_units,
            self.tip_matrix(q1, q2),
            name=f"{title} at q2 = {math.degrees(q2):.4g} deg ({kind})",
            metadata=meta,
            servo_states=self.servo_states,
        )

    def node_displacements(self, q1: float, q2: float, x: np.ndarray) -> dict:
        """Global (dx, dy) [m] of the drawing nodes for coordinates ``x`` (n,) at the pose.

        Parameters
        ----------
        q1, q2 : float
            Joint angles (shoulder, elbow) [rad] of the pose.
        x : ndarray, shape (n,)
            Generalized coordinates (e.g. a mode shape) in the units of ``dof_units``.

        Returns
        -------
        dict
            ``link1``, ``link2`` -> (rest (k, 2), displacement (k, 2)) [m] of the drawing nodes and
            ``quill`` -> (rest (1, 2), displacement (1, 2)) [m] of the tool point.
        """
        out = {}
        th = {"link1": q1, "link2": q1 + q2}
        origin = {"link1": np.zeros(2), "link2": self.link_lengths[0] * np.array([math.cos(q1), math.sin(q1)])}
        for nm in ("link1", "link2"):
            d = self.drawing[nm]
            e = np.array([math.cos(th[nm]), math.sin(th[nm])])
            nrm = np.array([-e[1], e[0]])
            rest = origin[nm] + d["x"][:, None] * e
            ax = _Rows(d["axial"]).at(q2) @ x
            tr = _Rows(d["transverse"]).at(q2) @ x
            out[nm] = (rest, ax[:, None] * e + tr[:, None] * nrm)
        tip = origin["link2"] + self.link_lengths[1] * np.array([math.cos(th["link2"]), math.sin(th["link2"])])
        out["quill"] = (tip[None, :], (self.tip_matrix(q1, q2) @ x)[None, :])
        return out

    def reduce(self, modes: int = DEFAULT_CB_MODES) -> "FlexibleArmModel":
        """The Craig–Bampton reduced model with ``modes`` fixed-interface modes per beam.

        Each flexible beam keeps its tip deflection and slope (interface, static
        constraint modes) and its lowest ``modes`` clamped–clamped modes; the joint
        coordinates are kept.  ``modes`` >= the interior coordinates of a beam gives
        the full model back (exactly).

        Parameters
        ----------
        modes : int, optional
            Fixed-interface modes per beam, >= 0 (default :data:`DEFAULT_CB_MODES`); capped at each
            beam's interior coordinates.

        Returns
        -------
        FlexibleArmModel
            The reduced model (``cb_modes == modes``), coordinates the joint ones then per beam
            ``<beam>_tip_w`` [m], ``<beam>_tip_slope`` [rad], ``<beam>_eta<j>`` [m].

        Raises
        ------
        ConfigError
            ``modes`` negative, or the model already reduced.
        """
        if self.cb_modes is not None:
            raise ConfigError("modes: the model is already reduced")
        if int(modes) != modes or modes < 0:
            raise ConfigError(f"modes: must be an integer >= 0 (got {modes})")
        modes = int(modes)
        blocks = [np.eye(self.n_joint)]
        names = list(self.dof_names[: self.n_joint])
        units = list(self.dof_units[: self.n_joint])
        for key, (lo, hi) in self._cb_basis["blocks"].items():
            m = self._cb_basis["mass"][key]
            k = self._cb_basis["stiffness"][key]
            nb = hi - lo
            ii = np.arange(nb - 2)
            bb = np.array([nb - 2, nb - 1])
            psi = -np.linalg.solve(k[np.ix_(ii, ii)], k[np.ix_(ii, bb)]) if nb > 2 else np.zeros((0, 2))
            r = min(modes, nb - 2)
            if r:
                from scipy.linalg import eigh  # local: heavy (scipy.linalg)

                _, phi = eigh(k[np.ix_(ii, ii)], m[np.ix_(ii, ii)], subset_by_index=[0, r - 1])
                phi = phi / np.abs(phi[0::2]).max(axis=0)  # unit largest deflection: eta in m
            else:
                phi = np.zeros((nb - 2, 0))
            t = np.zeros((nb, 2 + r))
            t[ii[:, None], np.arange(2)] = psi
            t[ii[:, None], 2 + np.arange(r)] = phi
            t[bb, [0, 1]] = 1.0
            blocks.append(t)
            names += [f"{key}_tip_w", f"{key}_tip_slope"] + [f"{key}_eta{j + 1}" for j in range(r)]
            units += ["m", "rad"] + ["m"] * r
        from scipy.linalg import block_diag  # local: heavy (scipy.linalg)

        t = block_diag(*blocks)

        def tt(a):
            return t.T @ a @ t

        drawing = {
            nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t}
            for nm, d in self.drawing.items()
        }
        return replace(
            self,
            dof_names=tuple(names),
            dof_units=tuple(units),
            mass_parts=np.stack([tt(a) for a in self.mass_parts]),
            stiffness_matrix=tt(self.stiffness_matrix),
            damping_matrix=tt(self.damping_matrix),
            stiffness_parts={k: tt(v) for k, v in self.stiffness_parts.items()},
            tip_rows=self.tip_rows @ t,
            joint_torque_matrix=t.T @ self.joint_torque_matrix,
            drawing=drawing,
            cb_modes=modes,
            _cb_basis={},
            servo_states=None if self.servo_states is None else self.servo_states.transformed(t),
        )


def _check_model(model: str) -> int:
    if model not in FLEXIBLE_LINK_MODELS:
        raise ConfigError(f"model: must be one of {', '.join(FLEXIBLE_LINK_MODELS)} (got {model!r})")
    return 4 if model.endswith("4dof") else 2


def build_model(robot: Any, model: str = "flexible-link", n_elements: int = 8, z: float = 0.0) -> FlexibleArmModel:
    """Assemble the full finite-element :class:`FlexibleArmModel` with ``n_elements`` per flexible beam.

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
    n_elements : int
        Hermite elements per flexible beam, even and >= 2.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z).

    Raises
    ------
    ConfigError
        For data the model cannot represent (naming the field).
    """
    nj = _check_model(model)
    fj.check_robot(robot)
    if int(n_elements) != n_elements or n_elements < 2 or n_elements % 2:
        raise ConfigError(f"n_elements: must be an even integer >= 2 (got {n_elements})")
    n_el = int(n_elements)
    lq = quill_free_length(robot, z)
    quill = robot.quill
    flex = {
        "link1": robot.link1.bending_stiffness is not None,
        "link2": robot.link2.bending_stiffness is not None,
        "quill": quill.bending_stiffness is not None and lq > 0.0,
    }
    if flex["quill"] and quill.mass <= 0.0:
        raise ConfigError(
            "quill.mass: must be > 0 kg for a flexible quill (quill.bending_stiffness is given "
            "and the quill hangs free below link 2); remove bending_stiffness for a rigid quill"
        )

    # coordinates
    names = ["q1_link", "q2_link"] + (["q1_motor", "q2_motor"] if nj == 4 else [])
    units = ["rad"] * nj
    beams: dict[str, _Beam] = {}
    rules = []
    for nm in ("link1", "link2"):
        link = getattr(robot, nm)
        if flex[nm]:
            r = link_mass_rule(link)
            rules.append(r)
            beams[nm] = _beam(
                nm,
                link.length,
                r.beam_mass / link.length,
                link.bending_stiffness,
                n_el,
                [(0, r.hub_mass, r.hub_inertia), (n_el // 2, r.mid_mass, 0.0), (n_el, r.tip_mass, 0.0)],
            )
    if flex["quill"]:
        mu_q = quill.mass / quill.stroke
        beams["quill"] = _beam("quill", lq, mu_q, quill.bending_stiffness, n_el, [])
    blocks: dict[str, tuple[int, int]] = {}
    pos = nj
    for key in ("link1", "link2", "quill_along", "quill_across"):
        b = beams.get(key.split("_")[0])
        if b is None:
            continue
        blocks[key] = (pos, pos + b.n_free)
        for i in range(1, len(b.x)):
            names += [f"{key}_w{i}", f"{key}_slope{i}"]
            units += ["m", "rad"]
        pos += b.n_free
    n = pos

    def unit(i):
        return _Rows.unit(n, i)

    terms: list[tuple[_Rows, np.ndarray]] = []

    def beam_rows(key: str, b: _Beam, v: _Rows | None, th: _Rows | None) -> _Rows:
        """Absolute transverse nodal rows (2N, n) of a beam whose frame moves by (V, Theta)."""
        lo, hi = blocks[key]
        rows = _Rows.zeros(n, len(b.x) * 2)
        rows.a[0, 2:, lo:hi] = np.eye(hi - lo)
        if v is not None:
            rows = rows + v.outer(b.rigid_translation)
        if th is not None:
            rows = rows + th.outer(b.rigid_rotation)
        return rows

    def rigid_link(link, v: _Rows | None, th: _Rows):
        vv = v if v is not None else _Rows.zeros(n)
        mb = np.array([[link.mass, link.mass * link.com], [link.mass * link.com, link.inertia_about_joint]])
        terms.append((vv.stack(th), mb))
        return vv + th.scale(link.length), th

    drawing: dict[str, dict] = {}
    # link 1: frame fixed at joint 1, rotation q1
    th1 = unit(0)
    if flex["link1"]:
        b = beams["link1"]
        rows1 = beam_rows("link1", b, None, th1)
        terms.append((rows1, b.mass))
        v1a, p1a = rows1[2 * len(b.x) - 2], rows1[2 * len(b.x) - 1]
        drawing["link1"] = {"x": b.x, "axial": _Rows.zeros(n, len(b.x)).a, "transverse": rows1.a[:, 0::2, :]}
    else:
        v1a, p1a = rigid_link(robot.link1, None, th1)
        drawing["link1"] = {
            "x": np.array([0.0, robot.link1.length]),
            "axial": _Rows.zeros(n, 2).a,
            "transverse": _Rows.zeros(n).stack(v1a).a,
        }
    # link 2: frame at the end of link 1, axial u2 = sin(q2) v1a, transverse v2 = cos(q2) v1a
    u2, v2, th2 = v1a.times_sin(), v1a.times_cos(), p1a + unit(1)
    terms.append((u2, np.array([[robot.link2.mass]])))
    if flex["link2"]:
        b = beams["link2"]
        rows2 = beam_rows("link2", b, v2, th2)
        terms.append((rows2, b.mass))
        v2b, p2b = rows2[2 * len(b.x) - 2], rows2[2 * len(b.x) - 1]
        drawing["link2"] = {"x": b.x, "axial": u2.outer(np.ones(len(b.x))).a, "transverse": rows2.a[:, 0::2, :]}
    else:
        v2b, p2b = rigid_link(robot.link2, v2, th2)
        drawing["link2"] = {
            "x": np.array([0.0, robot.link2.length]),
            "axial": u2.outer(np.ones(2)).a,
            "transverse": v2.stack(v2b).a,
        }
    # quill: top follows the end of link 2 (along: u2, across: v2b), no tilt
    if flex["quill"]:
        b = beams["quill"]
        rows_a = beam_rows("quill_along", b, u2, None)
        rows_c = beam_rows("quill_across", b, v2b, None)
        terms += [(rows_a, b.mass), (rows_c, b.mass)]
        tip_a, tip_c = rows_a[2 * len(b.x) - 2], rows_c[2 * len(b.x) - 2]
        m_above = max(quill.mass - quill.mass / quill.stroke * lq, 0.0)
    else:
        tip_a, tip_c = u2, v2b
        m_above = quill.mass
    # point bodies: (mass, inertia_zz, along, across, rotation)
    e = robot.payload.offset
    bodies = [
        (m_above, quill.inertia_zz, u2, v2b),
        (robot.tool.mass, robot.tool.inertia_zz, tip_a, tip_c),
        (robot.payload.mass, robot.payload.inertia_zz, tip_a, tip_c + p2b.scale(e)),
    ]
    for mass, izz, ra, rc in bodies:
        if mass > 0.0 or izz > 0.0:
            terms.append((ra.stack(rc, p2b), np.diag([mass, mass, izz])))
    # drives: rotor inertia on the motor coordinates
    kg, cg = np.diag(robot.joints.stiffness), np.diag(robot.joints.damping)
    k = np.zeros((n, n))
    c = np.zeros((n, n))
    parts = {nm: np.zeros((n, n)) for nm in PARTICIPATION_NAMES}
    if nj == 4:
        d = robot.drives
        terms.append((unit([2, 3]), np.diag(d.reflected_inertia)))
        parts["joint_torsion"][:4, :4] = np.block([[kg, -kg], [-kg, kg]])
        parts["servo"][2:4, 2:4] = np.diag(d.kp)
        c[:4, :4] = np.block([[cg, -cg], [-cg, cg + np.diag(d.kd)]])
        bmat = np.zeros((n, 2))
        bmat[2, 0] = bmat[3, 1] = 1.0
    else:
        parts["joint_torsion"][:2, :2] = kg
        c[:2, :2] = cg
        bmat = np.zeros((n, 2))
        bmat[0, 0] = bmat[1, 1] = 1.0
    cb = {"blocks": {}, "mass": {}, "stiffness": {}}
    for key, (lo, hi) in blocks.items():
        b = beams[key.split("_")[0]]
        kb = b.stiffness[2:, 2:]
        part = "quill_bending" if key.startswith("quill") else f"{key}_bending"
        parts[part][lo:hi, lo:hi] += kb
        cb["blocks"][key] = (lo, hi)
        cb["mass"][key] = b.mass[2:, 2:]
        cb["stiffness"][key] = kb
    for p in parts.values():
        k += p
    mass_parts = sum(_quadratic(r, mb) for r, mb in terms)
    tip_rows = tip_a.stack(tip_c).a
    for nm in ("link1", "link2"):
        drawing[nm] = {kk: np.asarray(v) for kk, v in drawing[nm].items()}
    return FlexibleArmModel(
        model=model,
        dof_names=tuple(names),
        dof_units=tuple(units),
        mass_parts=mass_parts,
        stiffness_matrix=k,
        damping_matrix=c,
        stiffness_parts=parts,
        tip_rows=tip_rows,
        joint_torque_matrix=bmat,
        n_elements=n_el if blocks else 0,
        flexible=flex,
        quill_length=lq if flex["quill"] else 0.0,
        drawing=drawing,
        link_lengths=(robot.link1.length, robot.link2.length),
        mass_rule=tuple(rules),
        _cb_basis=cb,
        servo_states=fj.servo_states(robot, n) if nj == 4 else None,
    )
