"""The horizontal SCARA with flexible links and quill on compliant joints: linear systems about a pose.

Two models, registered in :data:`scaralab.models.registry.MODELS`:

``flexible-link``
    the ``flexible-joint`` arm (motors held, joint springs k1, k2) whose links
    bend: coordinates q1, q2 (the joint rotations at the hubs, q2 relative to
    the tangent of the deformed end of link 1) and the bending coordinates of
    each flexible link and of the quill.
``flexible-link-4dof``
    the same with the two-inertia drives under PD servo (motor angles q1_motor,
    q2_motor referred to the link side), as ``flexible-joint-4dof`` is to
    ``flexible-joint``.

The structure
-------------
* Each link with ``bending_stiffness`` EI [N m^2] in the robot file is an
  Euler–Bernoulli beam bending in the horizontal plane, inextensible, clamped
  into its joint hub; without it the link is rigid.  Link 2's hub sits on the
  deformed end of link 1 (it follows its transverse deflection and slope).
* The quill (``[quill] bending_stiffness``) is a vertical cantilever clamped
  below the end of link 2 (no tilt of its top: the links do not twist), bending
  in both horizontal directions, with the tool and the payload at its tip.  Its
  free length is ``-z`` [m]: ``z`` (:class:`~scaralab.models.registry.ModelOptions`,
  ``--z-m``) runs from 0 (top, the quill retracted: zero free length, a rigid
  quill) to ``-quill.stroke`` (fully extended: free length = stroke).  The shaft
  is uniform with mass per length ``quill.mass / quill.stroke``; its part above
  the spline nut (``stroke + z``) moves rigidly with the end of link 2.
* Tool and payload are point masses at the quill tip (rotating about z with the
  end section of link 2; the payload ``offset`` along link 2 as in
  :mod:`scaralab.models.rigid_arm`); quill, tool and payload ``inertia_zz`` turn
  with the end section of link 2.

The mass rule (a link that is not a uniform beam)
-------------------------------------------------
A flexible link of mass m, length L, centre of mass c and inertia I (about its
centre of mass) becomes a uniform beam of mass m_b plus lumped masses at the hub
(m_0), at the tip (m_L) and at mid-length (m_mid), and a rotary inertia J_0 at the
hub (it turns rigidly with the joint), with m_b as large as the ends allow::

    m_hi = min(m, 2 m c / L, 2 m (L - c) / L)
    I_a  = m c (L - c) - m_hi L^2 / 6            (beam m_hi + end masses, about the com)
    I >= I_a:  m_b = m_hi, m_mid = 0, J_0 = I - I_a
    I <  I_a:  m_mid = 12 (I_a - I) / L^2, m_b = m_hi - m_mid, J_0 = 0
    m_L = m c / L - m_hi / 2,   m_0 = m - m_hi - m_L

which keeps m, m c and I + m c^2 exactly (:func:`link_mass_rule`; tested).  A
uniform link (c = L/2, I = m L^2/12) is a uniform beam.  Data the rule cannot
represent (the centre of mass at an end, or I <= m c (L - c) - m_hi L^2 / 4, where
the beam would have no mass) is refused with a :class:`ConfigError` naming the field.

Discretisation and convergence
------------------------------
Hermite-cubic beam elements (consistent mass), the same number per flexible
beam.  :func:`converged_elements` starts at :data:`START_ELEMENTS` and doubles
until the lowest N frequencies change by less than :data:`CONVERGENCE_TOL`
(1e-4 relative) from the previous mesh; N = number of joint (and motor)
coordinates + 1 per bending direction (link 1, link 2, the quill counts two).
Rigid-body modes (a motor without servo: zero frequency up to rounding) take no
part in the change: their count is the nullity of K (:func:`rigid_body_modes`),
and their relative change would measure the CPU's rounding, not the mesh.
The finer mesh is kept and these N frequencies are the ones reported as
converged (Hermite elements converge as h^4, so the kept mesh is well inside
0.1 %).  The linear system :func:`flexible_link_system` returns is the
Craig–Bampton model (below) of that mesh with the fewest fixed-interface modes per
beam (0, 1, 2, 3, 4, 6, 8, ...) whose lowest N frequencies are within
:data:`CONVERGENCE_TOL` of the mesh's: a few coordinates instead of hundreds,
and no spurious high mesh modes, whose spread (1e12 and more) would cost the low
frequencies their precision.  The full mesh is :func:`converged_model`.

Linearisation
-------------
About a pose at rest the horizontal arm has no geometric stiffness (gravity acts
along the joint axes), so K (joint springs, servo gains, beam stiffness) is
constant and M(q2) = Σ_b R_b(q2)^T M_b R_b(q2), with each body's local
kinematics R_b linear in (1, cos q2, sin q2): M(q2) = A_00 + cos q2 A_c + sin q2 A_s
+ cos^2 q2 A_cc + sin^2 q2 A_ss + sin q2 cos q2 A_cs, six constant matrices,
which makes the pose maps batched (no loop over poses).  Damping: the joint and
servo dampers only (the beams are undamped; add ``--damping-ratio``).

Reduced model (Craig–Bampton) and the interface for time simulations
--------------------------------------------------------------------
:meth:`FlexibleArmModel.reduce` applies a Craig–Bampton reduction per beam
component: the hub is clamped into the joint (its rigid motion is q), the
interface is the beam tip (transverse deflection and slope, where the next body
attaches), kept as physical coordinates with their static constraint modes, and
``modes`` fixed-interface (clamped–clamped) modes per beam are added (a
Rayleigh–Ritz reduction: its frequencies only approach the full model's from
above, :func:`reduction_convergence`).  The basis is body-fixed and
pose-independent, so a later servo move simulation can use
:class:`FlexibleArmModel` (:func:`reduced_converged_model` or
``converged_model(...)[0].reduce(modes)``) as its plant directly:

* coordinates ``dof_names`` (q1_link, q2_link, [q1_motor, q2_motor], then the beam
  coordinates), ``joint_torque_matrix`` B (n, 2): joint torques (2 DOF) or motor
  torques referred to the link side (4 DOF) to generalized forces;
* ``mass_matrix(q2)`` batched over poses, constant ``stiffness_matrix`` and
  ``damping_matrix``, ``tip_matrix(q1, q2)`` (tool-point deflection, bending included);
* a linear-time-varying simulation integrates M(q2(t)) x'' + C x' + K x = B tau about
  the reference path (the quadratic velocity terms of the large rotation are not
  in this linear model).

Limits: inextensible links, bending in the horizontal plane only (no vertical
bending, no torsion of the links), small deflection, Euler–Bernoulli (no shear,
no rotary inertia of the sections), uniform EI per beam.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from scaralab.errors import ConfigError
from scaralab.models.linear_system import LinearSystem
from scaralab.outputs import csv_text, frozen_arrays
from scaralab.models import flexible_joint as fj
from scaralab.models.flexible_joint import pose_angles
from scaralab.models.registry import ModelOptions

__all__ = [
    "FLEXIBLE_LINK_MODELS",
    "CONVERGENCE_TOL",
    "START_ELEMENTS",
    "MAX_ELEMENTS",
    "DEFAULT_CB_MODES",
    "PARTICIPATION_NAMES",
    "BeamMass",
    "link_mass_rule",
    "quill_free_length",
    "FlexibleArmModel",
    "build_model",
    "ConvergenceRecord",
    "converged_elements",
    "rigid_body_modes",
    "converged_model",
    "reduced_converged_model",
    "pose_model",
    "common_systems",
    "flexible_link_system",
    "flexible_link_4dof_system",
    "FlexibleLinkModes",
    "flexible_link_modes",
    "ReductionStudy",
    "reduction_convergence",
    "TIME_MODEL_TOL",
    "BENDING_DAMPING_RATIO",
    "project_bending",
    "time_model",
    "QUASI_STATIC_RATIO",
    "LIGHT_DAMPING_RATIO",
    "QUASI_STATIC_TOL",
    "quasi_static_deflection_error",
    "series_compliance",
    "series_compliance_correction",
    "series_spring",
    "BendingSplit",
    "quasi_static_model",
    "condensed_model",
]

FLEXIBLE_LINK_MODELS = ("flexible-link", "flexible-link-4dof")
CONVERGENCE_TOL = 1.0e-4  # relative change of the lowest N frequencies between meshes
START_ELEMENTS = 2  # per flexible beam; doubled (always even: a node at mid-length)
MAX_ELEMENTS = 128
DEFAULT_CB_MODES = 2  # fixed-interface modes per beam of the reduced model
PARTICIPATION_NAMES = ("link1_bending", "link2_bending", "quill_bending", "joint_torsion", "servo")
#: Short names of the parts in tables.
_SHORT_NAMES = {"link1_bending": "link 1", "link2_bending": "link 2", "quill_bending": "quill",
                "joint_torsion": "joints", "servo": "servo", "rigid-body": "rigid body"}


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
        return {"name": self.name, "length_m": self.length, "beam_mass_kg": self.beam_mass,
                "hub_mass_kg": self.hub_mass, "tip_mass_kg": self.tip_mass, "mid_mass_kg": self.mid_mass,
                "hub_inertia_kg_m2": self.hub_inertia}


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
        raise ConfigError(f"{name}.com: a flexible link (bending_stiffness given) needs 0 < com < length = "
                          f"{L:g} m, so that part of its mass is a beam (got {c:g})")
    m_hi = min(m, 2.0 * m * c / L, 2.0 * m * (L - c) / L)
    i_a = m * c * (L - c) - m_hi * L * L / 6.0
    i_min = m * c * (L - c) - m_hi * L * L / 4.0
    if inertia >= i_a:
        m_b, m_mid, j0 = m_hi, 0.0, inertia - i_a
    else:
        if not inertia > i_min * (1.0 + 1e-9):
            raise ConfigError(
                f"{name}.inertia_zz: must be > {i_min:.6g} kg m^2 for a flexible link with this mass and com "
                f"(the mass rule, a uniform beam plus end and mid-length masses, cannot hold less; got {inertia:g})")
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
        raise ConfigError(f"z: quill position must satisfy -quill.stroke = {-stroke:g} <= z <= 0 m "
                          f"(0 = top, the quill retracted; got {z:g})")
    return min(-z, stroke) if z < 0.0 else 0.0


# -- beam finite elements -------------------------------------------------------------


def _element(h: float, mu: float, ei: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite-cubic beam element (w1, theta1, w2, theta2): consistent mass and stiffness."""
    k = ei / h**3 * np.array([[12.0, 6 * h, -12.0, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                              [-12.0, -6 * h, 12.0, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    m = mu * h / 420.0 * np.array([[156.0, 22 * h, 54.0, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                   [54.0, 13 * h, 156.0, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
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
        return _Rows(self.a[:, sl, :] if not isinstance(sl, int) else self.a[:, sl:sl + 1, :])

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
    return (parts[0] + c * parts[1] + s * parts[2] + c * c * parts[3] + s * s * parts[4] + s * c * parts[5])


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
        dirs = int(self.flexible.get("link1", False)) + int(self.flexible.get("link2", False)) \
            + 2 * int(self.flexible.get("quill", False))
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
        local = _Rows(self.tip_rows).at(q2)  # (..., 2, n): along, across link 2
        th = q1 + q2
        c, s = np.cos(th)[..., None], np.sin(th)[..., None]
        return np.stack([c * local[..., 0, :] - s * local[..., 1, :], s * local[..., 0, :] + c * local[..., 1, :]],
                        axis=-2)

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
        kind = "reduced (Craig-Bampton, %d modes per beam)" % self.cb_modes if self.cb_modes is not None else \
            f"{self.n_elements} Hermite elements per beam" if self.n_elements else "no flexible beam"
        meta = {"model": self.model, "q1_rad": float(q1), "q2_rad": float(q2), "x_m": float(x), "y_m": float(y),
                "plane": "horizontal", "link_lengths_m": list(self.link_lengths),
                "link_angle_matrix": angle_map.tolist(), "base_angles_rad": [float(q1), float(q1 + q2)],
                "flexible_arm": self, "stiffness_parts": self.stiffness_parts, "n_elements": self.n_elements,
                "cb_modes": self.cb_modes, "converged_modes": self.n_check, "quill_free_length_m": self.quill_length}
        title = "flexible-link arm" + (" with servo drives" if self.n_joint == 4 else " (motors held)")
        return LinearSystem(self.mass_matrix(q2), self.stiffness_matrix, self.damping_matrix, self.dof_names,
                            self.dof_units, self.tip_matrix(q1, q2),
                            name=f"{title} at q2 = {math.degrees(q2):.4g} deg ({kind})", metadata=meta,
                            servo_states=self.servo_states)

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
        names = list(self.dof_names[:self.n_joint])
        units = list(self.dof_units[:self.n_joint])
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
        drawing = {nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t}
                   for nm, d in self.drawing.items()}
        return replace(self, dof_names=tuple(names), dof_units=tuple(units),
                       mass_parts=np.stack([tt(a) for a in self.mass_parts]),
                       stiffness_matrix=tt(self.stiffness_matrix), damping_matrix=tt(self.damping_matrix),
                       stiffness_parts={k: tt(v) for k, v in self.stiffness_parts.items()},
                       tip_rows=self.tip_rows @ t, joint_torque_matrix=t.T @ self.joint_torque_matrix,
                       drawing=drawing, cb_modes=modes, _cb_basis={},
                       servo_states=None if self.servo_states is None else self.servo_states.transformed(t))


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
    flex = {"link1": robot.link1.bending_stiffness is not None, "link2": robot.link2.bending_stiffness is not None,
            "quill": quill.bending_stiffness is not None and lq > 0.0}
    if flex["quill"] and quill.mass <= 0.0:
        raise ConfigError("quill.mass: must be > 0 kg for a flexible quill (quill.bending_stiffness is given "
                          "and the quill hangs free below link 2); remove bending_stiffness for a rigid quill")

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
            beams[nm] = _beam(nm, link.length, r.beam_mass / link.length, link.bending_stiffness, n_el,
                              [(0, r.hub_mass, r.hub_inertia), (n_el // 2, r.mid_mass, 0.0), (n_el, r.tip_mass, 0.0)])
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
        drawing["link1"] = {"x": np.array([0.0, robot.link1.length]), "axial": _Rows.zeros(n, 2).a,
                            "transverse": _Rows.zeros(n).stack(v1a).a}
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
        drawing["link2"] = {"x": np.array([0.0, robot.link2.length]), "axial": u2.outer(np.ones(2)).a,
                            "transverse": v2.stack(v2b).a}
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
    bodies = [(m_above, quill.inertia_zz, u2, v2b), (robot.tool.mass, robot.tool.inertia_zz, tip_a, tip_c),
              (robot.payload.mass, robot.payload.inertia_zz, tip_a, tip_c + p2b.scale(e))]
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
    return FlexibleArmModel(model=model, dof_names=tuple(names), dof_units=tuple(units), mass_parts=mass_parts,
                            stiffness_matrix=k, damping_matrix=c, stiffness_parts=parts, tip_rows=tip_rows,
                            joint_torque_matrix=bmat, n_elements=n_el if blocks else 0, flexible=flex,
                            quill_length=lq if flex["quill"] else 0.0, drawing=drawing,
                            link_lengths=(robot.link1.length, robot.link2.length), mass_rule=tuple(rules),
                            _cb_basis=cb, servo_states=fj.servo_states(robot, n) if nj == 4 else None)


def _frequencies_hz(arm: FlexibleArmModel, q2: Any) -> np.ndarray:
    """Ascending frequencies [Hz] at q2, shape q2.shape + (n,), the lowest ones to full relative precision.

    A fine mesh spreads the eigenvalues over 1e12 and more, and the usual route
    (Cholesky of M) resolves each only to eps * lambda_max.  With K positive definite
    the inverted pencil M phi = mu K phi (mu = 1/lambda, Cholesky of K) resolves the
    largest mu, i.e. the lowest frequencies, to eps * mu_max: full relative precision
    where it matters.  A singular K (free motors) has r rigid-body modes R (the null
    space of K, :func:`rigid_body_modes`) at zero frequency; its elastic modes are
    M-orthogonal to them, so they span the complement T of span(M R), and the pencil
    (T^T K T, T^T M T) -- positive definite stiffness, exactly the elastic spectrum --
    takes the inverted route too.  (The Cholesky-of-M route loses the low frequencies
    of a fine free mesh altogether: on the free 800 mm arm it moved the first elastic
    mode from 77 Hz to 18 Hz between meshes.)
    """
    m = arm.mass_matrix(q2)
    k = np.asarray(arm.stiffness_matrix)
    null = _null_space(k)
    r = null.shape[-1]
    if r:
        q, _ = np.linalg.qr(np.broadcast_to(m @ null, m.shape[:-1] + (r,)), mode="complete")
        t = q[..., r:]
        tt = np.swapaxes(t, -1, -2)
        k, m = tt @ k @ t, tt @ m @ t
        k = 0.5 * (k + np.swapaxes(k, -1, -2))
    linv = np.linalg.inv(np.linalg.cholesky(k))
    a = linv @ m @ np.swapaxes(linv, -1, -2)
    mu = np.linalg.eigvalsh(0.5 * (a + np.swapaxes(a, -1, -2)))[..., ::-1]
    f = np.sqrt(1.0 / np.maximum(mu, 1e-300)) / (2.0 * np.pi)
    return np.concatenate([np.zeros(f.shape[:-1] + (r,)), f], axis=-1) if r else f


def _null_space(k: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of the symmetric stiffness ``k``, shape (n, r).

    The rank decision is numpy's ``matrix_rank`` tolerance, sigma_max n eps.
    """
    w, v = np.linalg.eigh(k)
    tol = np.abs(w).max(initial=0.0) * k.shape[-1] * np.finfo(float).eps
    return v[:, np.abs(w) <= tol]


@dataclass(frozen=True)
@frozen_arrays
class ConvergenceRecord:
    """How the mesh and the reduced model were chosen.

    Attributes
    ----------
    n_elements : tuple of int
        The meshes tried (elements per flexible beam); the last one is kept.
    frequencies_hz : tuple of ndarray
        The lowest N frequencies of each mesh (at each reference pose, shape (P, N)).
    change : tuple of float
        Largest relative change of those frequencies from the previous mesh.
    converged : bool
        Whether the last change is below ``tolerance``.
    tolerance : float
    n_check : int
        N.
    cb_modes : int or None
        Fixed-interface modes per beam of the Craig–Bampton model kept (None: not reduced).
    reduction_error : float or None
        Largest relative difference of its lowest N frequencies from the full mesh's.
    """

    n_elements: tuple[int, ...]
    frequencies_hz: tuple[np.ndarray, ...]
    change: tuple[float, ...]
    converged: bool
    tolerance: float
    n_check: int
    cb_modes: int | None = None
    reduction_error: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready data."""
        rule = (f"elements per beam doubled from {START_ELEMENTS} until the lowest {self.n_check} frequencies change "
                f"by < {self.tolerance:g} (relative)")
        if self.cb_modes is not None:
            rule += (f"; then the fewest Craig-Bampton modes per beam whose lowest {self.n_check} frequencies are "
                     f"within {self.tolerance:g} of that mesh's")
        return {"n_elements": list(self.n_elements), "max_relative_change": list(self.change),
                "converged": self.converged, "tolerance": self.tolerance, "converged_modes": self.n_check,
                "cb_modes_per_beam": self.cb_modes, "reduction_max_relative_error": self.reduction_error,
                "rule": rule}


def converged_elements(robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0,
                       tol: float = CONVERGENCE_TOL) -> ConvergenceRecord:
    """The element count per beam by the convergence rule (module docstring), at elbow angle(s) ``q2`` [rad].

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the frequencies must converge (every one of them).
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).
    tol : float
        Relative frequency tolerance: the largest relative change of the lowest N frequencies
        between two successive meshes (default :data:`CONVERGENCE_TOL`).

    Returns
    -------
    ConvergenceRecord
        The meshes tried, their lowest N frequencies and changes; the last mesh is the converged one
        (``(0,)`` if no beam is flexible).

    Raises
    ------
    ConfigError
        If :data:`MAX_ELEMENTS` does not reach the tolerance (not expected for Hermite elements).
    """
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    n_el = START_ELEMENTS
    arm = build_model(robot, model, n_el, z)
    if arm.n_elements == 0:
        f = _frequencies_hz(arm, q2)
        return ConvergenceRecord((0,), (f,), (0.0,), True, tol, arm.n)
    nc = arm.n_check
    rigid = rigid_body_modes(arm)
    prev = _frequencies_hz(arm, q2)[..., :nc]
    tried, freqs, changes = [n_el], [prev], [math.inf]
    while n_el < MAX_ELEMENTS:
        n_el *= 2
        f = _frequencies_hz(build_model(robot, model, n_el, z), q2)[..., :nc]
        ch = _relative_change(f, prev, rigid)
        tried.append(n_el)
        freqs.append(f)
        changes.append(ch)
        if ch < tol:
            return ConvergenceRecord(tuple(tried), tuple(freqs), tuple(changes), True, tol, nc)
        prev = f
    raise ConfigError(f"n_elements: {MAX_ELEMENTS} elements per beam do not converge the lowest {nc} frequencies "
                      f"to {tol:g} (last change {changes[-1]:.3g}); check the beam data")


def rigid_body_modes(arm: FlexibleArmModel) -> int:
    """The number of rigid-body (zero-frequency) modes of ``arm``: the nullity of its stiffness matrix.

    A free coordinate (a motor without servo, ``drives.kp = 0``) lets the arm turn about its joint
    without strain.  Such a mode's frequency is zero, and its relative change between two meshes
    would measure rounding, not the mesh: the convergence rule leaves it out.  The rank decision is
    numpy's ``matrix_rank`` tolerance (sigma_max n eps); the count does not depend on the mesh,
    since the beams are clamped at their roots.

    Parameters
    ----------
    arm : FlexibleArmModel
        Any mesh (the count is the same for every mesh of one robot and model).

    Returns
    -------
    int
        Zero-frequency modes, 0 <= r <= arm.n.

    Examples
    --------
    >>> from scaralab.robot import load_preset
    >>> rigid_body_modes(build_model(load_preset("scara-600").replace_path("link2.bending_stiffness", 2e4),
    ...                              "flexible-link", 2))
    0
    """
    return int(_null_space(np.asarray(arm.stiffness_matrix)).shape[-1])


def _relative_change(f: np.ndarray, ref: np.ndarray, rigid: int = 0) -> float:
    """Largest relative change of the elastic frequencies ``f`` from ``ref`` [Hz], shape (..., N).

    The lowest ``rigid`` frequencies are rigid-body modes (:func:`rigid_body_modes`) and take no part.
    """
    f, ref = f[..., rigid:], ref[..., rigid:]
    if ref.size == 0:
        return 0.0
    scale = np.maximum(np.abs(ref), 1e-9 * np.abs(ref).max())
    return float(np.max(np.abs(f - ref) / scale))


def converged_model(robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0
                    ) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The full finite-element model on the converged mesh at elbow angle(s) ``q2`` [rad], with its record.

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the mesh must converge.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The full (unreduced) model on the converged mesh.
    record : ConvergenceRecord
        From :func:`converged_elements`.
    """
    rec = converged_elements(robot, model, q2, z)
    return build_model(robot, model, max(rec.n_elements[-1], START_ELEMENTS), z), rec


_CB_CANDIDATES = (0, 1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64)


def reduced_converged_model(robot: Any, model: str = "flexible-link", q2: Any = 0.0, z: float = 0.0
                            ) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The Craig–Bampton model of the converged mesh with the fewest modes per beam that keep its lowest
    N frequencies within :data:`CONVERGENCE_TOL`, at elbow angle(s) ``q2`` [rad].

    This is the model :func:`flexible_link_system` returns: few coordinates (fast pose maps) and no
    spurious high mesh modes (a narrow spectrum, so the low frequencies keep their precision).

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float or array_like [rad], shape (P,)
        Elbow angle(s) at which the mesh and the reduction must converge.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The Craig–Bampton reduced model (the full model if no beam is flexible).
    record : ConvergenceRecord
        The mesh record with ``cb_modes`` and ``reduction_error`` filled in.
    """
    full, rec = converged_model(robot, model, q2, z)
    if full.n_elements == 0:
        return full, rec
    q2 = np.atleast_1d(np.asarray(q2, dtype=float))
    nc = rec.n_check
    ref = _frequencies_hz(full, q2)[..., :nc]
    rigid = rigid_body_modes(full)
    interior = 2 * full.n_elements - 2
    for r in sorted({min(r, interior) for r in _CB_CANDIDATES} | {interior}):
        red = full.reduce(r)
        err = _relative_change(_frequencies_hz(red, q2)[..., :nc], ref, rigid)
        if err < rec.tolerance or r == interior:
            return red, replace(rec, cb_modes=r, reduction_error=err)
    raise AssertionError("unreachable: the last candidate keeps every interior mode")


_REFERENCE_Q2 = (0.0, 0.5 * math.pi, math.pi)  # stretched, right angle, folded


@functools.lru_cache(maxsize=16)
def _pose_model_cached(robot: Any, model: str, z: float) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    lo, hi = robot.limits.q2
    ref = [q for q in _REFERENCE_Q2 if lo <= q <= hi] or [0.5 * (lo + hi)]
    return reduced_converged_model(robot, model, np.array(ref), z)


def pose_model(robot: Any, model: str = "flexible-link", z: float = 0.0) -> tuple[FlexibleArmModel, ConvergenceRecord]:
    """The model used over many poses: one mesh and one reduction, converged at q2 = 0, 90 and 180 deg
    (those within the limits).  Cached per (robot, model, z): the pose maps call it repeatedly.

    Parameters
    ----------
    robot : Scara
        Links (``bending_stiffness`` [N m^2] or None), quill, tool, payload, joints, drives, limits.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).

    Returns
    -------
    arm : FlexibleArmModel
        The reduced model (:func:`reduced_converged_model` at the reference elbow angles).
    record : ConvergenceRecord
        Its convergence record.

    Raises
    ------
    ConfigError
        For a model that is not a flexible-link one, or data the model cannot represent.
    """
    _check_model(model)
    return _pose_model_cached(robot, model, float(z))


def _options(options: Any) -> tuple[float, float, float]:
    q1, q2 = pose_angles(options)
    z = float(getattr(options, "z", 0.0))
    return q1, q2, z


def flexible_link_system(robot: Any, options: Any) -> LinearSystem:
    """The flexible-link arm (motors held) linearised about the pose of ``options``, on the converged mesh.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    options : ModelOptions
        ``q1``, ``q2`` [rad] and ``z`` [m] (quill position, free length -z).

    Returns
    -------
    LinearSystem
        The Craig–Bampton model of the converged mesh (:func:`reduced_converged_model`):
        coordinates q1_link, q2_link, then per flexible beam (link1, link2, quill_along,
        quill_across) its tip deflection [m] and slope [rad] and its fixed-interface modal
        coordinates eta [m]; ``tip_matrix`` (2, n) includes the bending of links and quill;
        ``metadata``: ``convergence`` (the :class:`ConvergenceRecord`), ``converged_modes``
        (N: only the lowest N frequencies are converged), ``flexible_arm``, ``stiffness_parts``.

    Examples
    --------
    >>> from scaralab.robot import Scara
    >>> from scaralab.models.registry import ModelOptions
    >>> sys = flexible_link_system(Scara.paper(), ModelOptions(q2=0.5))   # no bending data: rigid links
    >>> sys.dof_names
    ('q1_link', 'q2_link')
    """
    return _system(robot, options, "flexible-link")


def flexible_link_4dof_system(robot: Any, options: Any) -> LinearSystem:
    """The flexible-link arm with two-inertia drives under PD servo about the pose of ``options``.

    As :func:`flexible_link_system` with the motor coordinates q1_motor, q2_motor
    (third and fourth), as ``flexible-joint-4dof`` is to ``flexible-joint``.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend, and ``drives``
        (rotor inertia, servo gains kp, kd).
    options : ModelOptions
        ``q1``, ``q2`` [rad] and ``z`` [m] (quill position, free length -z).

    Returns
    -------
    LinearSystem
        As :func:`flexible_link_system`, coordinates q1_link, q2_link, q1_motor, q2_motor, then the
        beam coordinates; ``joint_torque_matrix`` maps the link-side motor torques.
    """
    return _system(robot, options, "flexible-link-4dof")


def _system(robot: Any, options: Any, model: str) -> LinearSystem:
    q1, q2, z = _options(options)
    arm, rec = reduced_converged_model(robot, model, q2, z)
    sys = arm.system(q1, q2)
    sys.metadata["convergence"] = rec
    return sys


def common_systems(robots: list, model: str, options: Any) -> list[LinearSystem]:
    """The systems of several robots (a parameter study) on one mesh and one reduction, so that their
    coordinates line up: the finest mesh and the most modes per beam any of them needs by the rules
    (finer and more only tighten the convergence of each).

    Parameters
    ----------
    robots : list of Scara
        With the same flexible links and quill (a study varies values, not which parts bend).
    model : {"flexible-link", "flexible-link-4dof"}
    options : ModelOptions
        The pose q1, q2 [rad] and z [m].

    Raises
    ------
    ConfigError
        If the robots do not bend the same parts (their coordinates differ).
    """
    q1, q2, z = _options(options)
    recs = [reduced_converged_model(r, model, q2, z)[1] for r in robots]
    n_el = max(max(rec.n_elements[-1] for rec in recs), START_ELEMENTS)
    cb = max(rec.cb_modes or 0 for rec in recs)
    out = []
    for robot, rec in zip(robots, recs):
        arm = build_model(robot, model, n_el, z)
        if arm.n_elements:
            arm = arm.reduce(min(cb, 2 * n_el - 2))
        sys = arm.system(q1, q2)
        sys.metadata["convergence"] = replace(rec, cb_modes=arm.cb_modes)
        out.append(sys)
    if len({s.dof_names for s in out}) > 1:
        raise ConfigError("bending_stiffness: a parameter study needs the same links and quill flexible at every "
                          "value (the coordinates differ)")
    return out


# -- participation and results --------------------------------------------------------------


def _participation(parts: dict, phi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Strain-energy fractions per mode, shape (..., n_modes, len(PARTICIPATION_NAMES)); NaN for rigid modes."""
    e = np.stack([np.einsum("...im,ij,...jm->...m", phi, parts[nm], phi) for nm in PARTICIPATION_NAMES], axis=-1)
    tot = e.sum(axis=-1, keepdims=True)
    rigid = (lam <= 1e-12 * max(float(np.max(lam)), 1e-300))[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(rigid | ~(tot > 0), np.nan, e / np.where(tot > 0, tot, 1.0))
    return np.clip(out, 0.0, 1.0)


@dataclass(frozen=True)
@frozen_arrays
class FlexibleLinkModes:
    """The converged modes of a flexible-link system with their energy participation.

    Attributes
    ----------
    natural_frequencies_hz : ndarray, shape (N,)
        The lowest N frequencies, converged by the rule (module docstring).
    all_frequencies_hz : ndarray, shape (n,)
        Every frequency of the finite-element model (the higher ones not converged).
    participation : ndarray, shape (N, 5)
        Strain-energy fractions per mode, columns :data:`PARTICIPATION_NAMES` (sum 1; NaN for a rigid-body mode).
    mode_shapes : ndarray, shape (n, N)
        Mass-normalised mode shapes (columns, one per mode).
    tip_shapes : ndarray, shape (2, N)
        Tool-point motion of each shape [m].
    convergence : ConvergenceRecord or None
    system : LinearSystem
    """

    natural_frequencies_hz: np.ndarray
    all_frequencies_hz: np.ndarray
    participation: np.ndarray
    mode_shapes: np.ndarray
    tip_shapes: np.ndarray
    convergence: Any
    system: LinearSystem

    def dominant(self) -> list[str]:
        """The largest participation of each mode, by name."""
        out = []
        for row in self.participation:
            out.append("rigid-body" if not np.all(np.isfinite(row)) else PARTICIPATION_NAMES[int(np.argmax(row))])
        return out

    def table(self) -> tuple[list[str], list[list]]:
        """The converged modes as a table: mode, f [Hz], the participation [%] of each part, the dominant part.

        Returns
        -------
        header : list of str
            ``mode``, ``f [Hz]``, ``link1``, ``link2``, ``quill``, ``joints`` (and ``servo`` for the 4-DOF
            model), ``dominant``.
        rows : list of list
            One row per converged mode; participations as text to 0.1 %.
        """
        cols = [nm for nm in PARTICIPATION_NAMES if nm != "servo" or self.system.metadata["model"].endswith("4dof")]
        header = ["mode", "f [Hz]", *[_SHORT_NAMES[nm].replace(" ", "") for nm in cols], "dominant"]
        dom = [_SHORT_NAMES[d] for d in self.dominant()]
        rows = [[j + 1, float(self.natural_frequencies_hz[j]),
                 *[f"{100 * self.participation[j, PARTICIPATION_NAMES.index(nm)]:.1f}" for nm in cols], dom[j]]
                for j in range(self.natural_frequencies_hz.size)]
        return header, rows

    def to_csv(self) -> str:
        """:meth:`table` as CSV text (:func:`scaralab.outputs.csv_text`)."""
        return csv_text(*self.table())

    def to_dict(self) -> dict:
        """JSON-ready data (fractions keyed by participation name)."""
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz,
            "converged_modes": int(self.natural_frequencies_hz.size),
            "fe_natural_frequencies_hz": self.all_frequencies_hz,
            "participation": {nm: self.participation[:, i] for i, nm in enumerate(PARTICIPATION_NAMES)},
            "dominant": self.dominant(),
            "tip_mode_shapes_m": self.tip_shapes,
            "convergence": None if self.convergence is None else self.convergence.to_dict(),
            "n_elements_per_beam": self.system.metadata.get("n_elements"),
            "quill_free_length_m": self.system.metadata.get("quill_free_length_m"),
        }

    def plot(self, ax: Any = None, modes: int | None = None) -> Any:
        """The arm drawn with its deformed links for each mode (see :func:`scaralab.plotting.flexible_link.plot_deformed_modes`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes or array of Axes, optional
            Axes to draw into (the first ``len(ax)`` modes); None: a new figure, one panel per mode.
        modes : int, optional
            Number of modes drawn (default: every converged mode, at most 6).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from scaralab.plotting.flexible_link import plot_deformed_modes  # local: heavy (matplotlib; a layer above)

        return plot_deformed_modes(self, ax=ax, modes=modes)


def flexible_link_modes(system: LinearSystem, n_modes: int | None = None) -> FlexibleLinkModes:
    """Converged modes and their link / quill / joint participation of a flexible-link system.

    Parameters
    ----------
    system : LinearSystem
        Built by :func:`flexible_link_system` (or ``FlexibleArmModel.system``).
    n_modes : int, optional
        How many modes (default: the N the convergence rule checked).

    Raises
    ------
    ConfigError
        For a system that is not a flexible-link one.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm = system.metadata.get("flexible_arm")
    if arm is None:
        raise ConfigError(f"model: participation needs a flexible-link system (got {system.name!r})")
    nm = arm.n_check if n_modes is None else int(n_modes)
    nm = max(1, min(nm, system.n))
    lam, phi = eigh(system.stiffness_matrix, system.mass_matrix)
    lam = np.where(np.abs(lam) < 1e-12 * max(1.0, np.abs(lam).max()), 0.0, lam)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    part = _participation(arm.stiffness_parts, phi[:, :nm], lam[:nm])
    tip = system.tip_matrix @ phi[:, :nm]
    return FlexibleLinkModes(f[:nm], f, part, phi[:, :nm], tip, system.metadata.get("convergence"), system)


# -- the reduced model converging to the full one ------------------------------------------------


@dataclass(frozen=True)
@frozen_arrays
class ReductionStudy:
    """Lowest frequencies of Craig–Bampton reduced models against the full model.

    Attributes
    ----------
    modes : ndarray of int, shape (R,)
        Fixed-interface modes per beam.
    frequencies_hz : ndarray, shape (R, N)
        Lowest N frequencies of each reduced model.
    full_hz : ndarray, shape (N,)
        Those of the full (converged) model.
    q2 : float
        Elbow angle [rad].
    """

    modes: np.ndarray
    frequencies_hz: np.ndarray
    full_hz: np.ndarray
    q2: float

    @property
    def relative_error(self) -> np.ndarray:
        """(reduced - full) / full, shape (R, N) (>= 0: a reduction only stiffens)."""
        return (self.frequencies_hz - self.full_hz) / self.full_hz

    def to_dict(self) -> dict:
        """JSON-ready data."""
        return {"modes_per_beam": self.modes, "frequencies_hz": self.frequencies_hz, "full_hz": self.full_hz,
                "relative_error": self.relative_error, "q2_deg": math.degrees(self.q2)}

    def plot(self, ax: Any = None) -> Any:
        """Relative error of each frequency against modes per beam (see :mod:`scaralab.plotting.flexible_link`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw into (None: a new figure).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from scaralab.plotting.flexible_link import plot_reduction_convergence  # local: heavy (matplotlib; a layer above)

        return plot_reduction_convergence(self, ax=ax)


def reduction_convergence(robot: Any, model: str = "flexible-link", q2: float = 0.0, z: float = 0.0,
                          modes: Any = (0, 1, 2, 3, 4, 6)) -> ReductionStudy:
    """Lowest N frequencies of the Craig–Bampton model with each count of ``modes`` per beam, and of the full model.

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on at least one link or the quill.
    model : {"flexible-link", "flexible-link-4dof"}
        Motors held (2 DOF joints) or two-inertia drives under PD servo.
    q2 : float
        Elbow angle [rad].
    z : float
        Quill position [m], -quill.stroke <= z <= 0 (free length -z, 0 = top).
    modes : sequence of int
        Fixed-interface modes per beam of each reduced model, each >= 0.

    Returns
    -------
    ReductionStudy
        The reduced models' lowest N frequencies against those of the full converged model.

    Raises
    ------
    ConfigError
        If no link or quill is flexible (nothing to reduce).
    """
    arm, _ = converged_model(robot, model, q2, z)
    if arm.n_elements == 0:
        raise ConfigError("bending_stiffness: no link or quill is flexible (nothing to reduce)")
    nc = arm.n_check
    full = _frequencies_hz(arm, q2)[:nc]
    modes = np.asarray(modes, dtype=int)
    out = np.array([_frequencies_hz(arm.reduce(int(r)), q2)[:nc] for r in modes])
    return ReductionStudy(modes, out, full, float(q2))


#: the lowest N frequencies of the time-simulation model are kept within this of the reduced model's
TIME_MODEL_TOL = 1e-2
#: modal damping ratio of the bending vectors of the time-simulation model (a stated default: welded, cast or
#: box-section aluminium arms measure 0.5-2 %; undamped beams would ring for ever and no move would settle)
BENDING_DAMPING_RATIO = 0.02


def project_bending(arm: FlexibleArmModel, basis: np.ndarray, q2_ref: float = 0.5 * math.pi) -> FlexibleArmModel:
    """The model with its bending coordinates b replaced by b = Ψ p (Ψ: the columns of ``basis``), joints kept.

    The columns are first made the Ritz modes of the bending block with the joints held, (Ψᵀ K_bb Ψ,
    Ψᵀ M_bb(q2_ref) Ψ), each scaled to a unit largest tool-point deflection (the coordinates in m).  The
    basis is body-fixed and pose-independent, so M(q2), K, the tip rows and the servo states transform
    once (a Rayleigh–Ritz reduction: frequencies from above).

    Parameters
    ----------
    arm : FlexibleArmModel
        A reduced (Craig–Bampton) or full model.
    basis : ndarray, shape (n - n_joint, r)
        Independent bending vectors.
    q2_ref : float
        Elbow angle [rad] of the mass matrix of the Ritz step.

    Returns
    -------
    FlexibleArmModel
        Coordinates: the joint ones, then ``bend1``, ``bend2``, ... [m].
    """
    from scipy.linalg import block_diag, eigh  # local: heavy (scipy.linalg)

    nj = arm.n_joint
    psi = np.asarray(basis, dtype=float)
    r = psi.shape[1]
    kb = psi.T @ arm.stiffness_matrix[nj:, nj:] @ psi
    mb = psi.T @ arm.mass_matrix(q2_ref)[nj:, nj:] @ psi
    _, w = eigh(0.5 * (kb + kb.T), 0.5 * (mb + mb.T))
    phi = psi @ w
    tipdef = np.abs(_Rows(arm.tip_rows[..., nj:]).at(q2_ref) @ phi).max(axis=0)
    phi = phi / np.where(tipdef > 1e-12 * np.abs(phi).max(axis=0), tipdef, np.abs(phi).max(axis=0))
    t = block_diag(np.eye(nj), phi)

    def tt(a: np.ndarray) -> np.ndarray:
        return t.T @ a @ t

    drawing = {nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t}
               for nm, d in arm.drawing.items()}
    names = tuple(arm.dof_names[:nj]) + tuple(f"bend{j + 1}" for j in range(r))
    units = tuple(arm.dof_units[:nj]) + ("m",) * r
    return replace(arm, dof_names=names, dof_units=units, mass_parts=np.stack([tt(a) for a in arm.mass_parts]),
                   stiffness_matrix=tt(arm.stiffness_matrix), damping_matrix=tt(arm.damping_matrix),
                   stiffness_parts={k: tt(v) for k, v in arm.stiffness_parts.items()},
                   tip_rows=arm.tip_rows @ t, joint_torque_matrix=t.T @ arm.joint_torque_matrix, drawing=drawing,
                   _cb_basis={}, servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t))


@functools.lru_cache(maxsize=16)
def time_model(robot: Any, z: float = 0.0) -> tuple[FlexibleArmModel, int, float]:
    """The flexible-link model of the time simulations: :func:`pose_model` (``flexible-link-4dof``) with its
    bending coordinates reduced to the few vectors the lowest modes need.

    The rule: the bending parts of the lowest N modes (N = joint and motor coordinates + 1 per bending
    direction, the converged ones) of the Craig–Bampton model at its reference elbow angles (0, 90,
    180 deg within the limits) are the candidate vectors; their r leading singular vectors (r = 1, 2,
    ...) are the basis of :func:`project_bending`, and the first r whose lowest N frequencies at
    those angles are within :data:`TIME_MODEL_TOL` (1 %) of the Craig–Bampton model's is kept (the
    joint and servo modes come out far closer, 1e-4 and better; the bending-dominated ones carry the
    error).  A few vectors instead of the mesh's interface and high modes keep the fastest pole, and
    so the explicit step of the servo simulation, near the bending modes that matter.  Each bending
    vector (a Ritz mode with the joints held) gets the modal damping ratio :data:`BENDING_DAMPING_RATIO`
    (2 %, a stated default: the linear flexible-link analyses keep the beams undamped unless a damping
    option is given).  Cached per (robot, z).

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m] (free length -z).

    Returns
    -------
    arm : FlexibleArmModel
        Coordinates (q1_link, q2_link, q1_motor, q2_motor, bend1, ...) (the reduced model itself if no
        beam bends).
    vectors : int
        Bending vectors kept.
    error : float
        Largest relative change of the lowest N frequencies against the Craig–Bampton model.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm, _ = pose_model(robot, "flexible-link-4dof", float(z))
    nj = arm.n_joint
    nb = arm.n - nj
    if nb == 0:
        return arm, 0, 0.0
    lo, hi = robot.limits.q2
    q2 = np.array([q for q in _REFERENCE_Q2 if lo <= q <= hi] or [0.5 * (lo + hi)])
    nc = arm.n_check
    ref = _frequencies_hz(arm, q2)[..., :nc]
    rigid = rigid_body_modes(arm)
    vecs = []
    for q in q2:
        _, v = eigh(arm.stiffness_matrix, arm.mass_matrix(q), subset_by_index=[0, min(nc, arm.n) - 1])
        vecs.append(v[nj:])
    v = np.hstack(vecs)
    norms = np.linalg.norm(v, axis=0)
    u, sv, _ = np.linalg.svd(v[:, norms > 0] / norms[norms > 0], full_matrices=False)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    for r in range(1, rank + 1):
        red = project_bending(arm, u[:, :r])
        err = _relative_change(_frequencies_hz(red, q2)[..., :nc], ref, rigid) if red.n >= nc else math.inf
        if err < TIME_MODEL_TOL or r == rank:
            mb = np.diag(red.mass_matrix(0.5 * math.pi))[nj:]
            kb = np.diag(red.stiffness_matrix)[nj:]
            c = red.damping_matrix.copy()
            c[nj:, nj:] += np.diag(2.0 * BENDING_DAMPING_RATIO * np.sqrt(kb * mb))
            return replace(red, damping_matrix=c), r, float(err)
    raise AssertionError("unreachable")


# -- the quasi-static (residual-flexibility) treatment of stiff bending vectors ------------------------

#: a bending vector is quasi-static when its joints-free frequency is above this many times the highest
#: frequency of the link-side motion: its deflection then follows the accelerations with a relative error
#: of about (1/ratio)^2 = 1 % (the response of a 2 %-damped oscillator at a tenth of its frequency)
QUASI_STATIC_RATIO = 10.0
#: closed-loop modes damped below this ratio (1/sqrt 2: the ones with a resonance peak) set the highest
#: frequency of the link-side motion
LIGHT_DAMPING_RATIO = 1.0 / math.sqrt(2.0)


def quasi_static_deflection_error(r: float, zeta: float = BENDING_DAMPING_RATIO) -> float:
    """Relative error of the quasi-static response of a damped oscillator driven at r times its frequency.

    Parameters
    ----------
    r : float
        Frequency ratio f_motion / f_bending [-], 0 <= r < 1.
    zeta : float
        Modal damping ratio [-] (default :data:`BENDING_DAMPING_RATIO`).

    Returns
    -------
    float
        r sqrt(r^2 + 4 zeta^2) / |1 - r^2 + 2 i zeta r| [-], O(r^2).
    """
    return r * math.sqrt(r * r + 4 * zeta * zeta) / abs(complex(1.0 - r * r, 2.0 * zeta * r))


#: a quasi-static error estimate above this is flagged in the results.  Set on principle, not from
#: results: the deflection error of a vector exactly at the cut (ratio :data:`QUASI_STATIC_RATIO`, 2 % damping),
#: 1.1 %; the mode shift of the series-compliance model is of the same order, O(r^2)
QUASI_STATIC_TOL = quasi_static_deflection_error(1.0 / QUASI_STATIC_RATIO)
_SPLIT_POSES = 7  # elbow angles over the limits where the servo band and the bending frequencies are taken


@dataclass(frozen=True)
class BendingSplit:
    """Which bending vectors of the time model are integrated (dynamic) and which are quasi-static.

    Attributes
    ----------
    n_dynamic, n_quasi_static : int
        Bending vectors in the state, and evaluated from the accelerations.
    ratio : float
        The cut: quasi-static above ``ratio`` x ``motion_hz`` (:data:`QUASI_STATIC_RATIO`).
    vector_hz : tuple of float
        Joints-free frequencies of the bending modes, each the lowest over the poses [Hz], ascending (the
        dynamic ones first; the plant's vectors themselves when the split is partial).
    servo_hz : float
        Highest natural frequency of the lightly damped closed-loop modes of the servo-driven
        flexible-joint arm over the poses [Hz].
    motion_hz : float
        The link-side motion's highest frequency: ``servo_hz`` or the highest dynamic bending vector's [Hz].
    deflection_error : float
        Relative error of the quasi-static deflection at ``motion_hz`` (the lowest quasi-static frequency).
    mode_shift : float
        Largest relative change of the quasi-static model's linearised undamped frequencies (the condensed
        model with the series compliance of the quasi-static vectors in the joint springs,
        :func:`series_compliance_correction`) against the model with every vector dynamic, over the poses.
    tolerance : float
        :data:`QUASI_STATIC_TOL`.
    """

    n_dynamic: int
    n_quasi_static: int
    ratio: float = QUASI_STATIC_RATIO
    vector_hz: tuple = ()
    servo_hz: float = 0.0
    motion_hz: float = 0.0
    deflection_error: float = 0.0
    mode_shift: float = 0.0
    tolerance: float = QUASI_STATIC_TOL

    @property
    def error(self) -> float:
        """The quasi-static error estimate: the larger of ``deflection_error`` and ``mode_shift``."""
        return max(self.deflection_error, self.mode_shift)

    @property
    def valid(self) -> bool:
        """True when the error estimate is within the tolerance (always with no quasi-static vector)."""
        return self.n_quasi_static == 0 or self.error <= self.tolerance

    def text(self) -> str:
        """One line: the vectors dynamic and quasi-static, the cut and the error estimate (flagged if over)."""
        n = self.n_dynamic + self.n_quasi_static
        out = f"{n} bending vectors: {self.n_dynamic} dynamic, {self.n_quasi_static} quasi-static"
        if self.n_quasi_static:
            out += (f" (joints-free >= {min(self.vector_hz[self.n_dynamic:]):.4g} Hz, above {self.ratio:g} x "
                    f"{self.motion_hz:.4g} Hz; error estimate {100 * self.error:.2g} %")
            out += ")" if self.valid else f", OVER the {100 * self.tolerance:.2g} % tolerance)"
        return out

    def to_dict(self) -> dict:
        """JSON-ready (unit-suffixed keys)."""
        return {"bending_vectors_dynamic": self.n_dynamic, "bending_vectors_quasi_static": self.n_quasi_static,
                "quasi_static_ratio": self.ratio, "bending_vector_frequencies_hz": list(self.vector_hz),
                "servo_band_hz": self.servo_hz, "motion_band_hz": self.motion_hz,
                "quasi_static_deflection_error": self.deflection_error,
                "quasi_static_mode_shift": self.mode_shift, "quasi_static_tolerance": self.tolerance,
                "quasi_static_valid": self.valid}


def _transform_bending(arm: FlexibleArmModel, phi: np.ndarray) -> FlexibleArmModel:
    """The model in the bending basis b = Φ p (joints kept), damping and servo states transformed."""
    from scipy.linalg import block_diag  # local: heavy (scipy.linalg)

    nj = arm.n_joint
    t = block_diag(np.eye(nj), phi)

    def tt(a: np.ndarray) -> np.ndarray:
        return t.T @ a @ t

    drawing = {nm: {"x": d["x"], "axial": d["axial"] @ t, "transverse": d["transverse"] @ t}
               for nm, d in arm.drawing.items()}
    names = tuple(arm.dof_names[:nj]) + tuple(f"bend{j + 1}" for j in range(phi.shape[1]))
    return replace(arm, dof_names=names, dof_units=tuple(arm.dof_units[:nj]) + ("m",) * phi.shape[1],
                   mass_parts=np.stack([tt(a) for a in arm.mass_parts]), stiffness_matrix=tt(arm.stiffness_matrix),
                   damping_matrix=tt(arm.damping_matrix),
                   stiffness_parts={k: tt(v) for k, v in arm.stiffness_parts.items()},
                   tip_rows=arm.tip_rows @ t, joint_torque_matrix=t.T @ arm.joint_torque_matrix, drawing=drawing,
                   _cb_basis={}, servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t))


def _free_mass(m: np.ndarray, nj: int) -> np.ndarray:
    """The bending block's mass with the joint coordinates free (Schur complement), shape (..., nb, nb)."""
    mjj, mjb, mbb = m[..., :nj, :nj], m[..., :nj, nj:], m[..., nj:, nj:]
    return mbb - np.swapaxes(mjb, -1, -2) @ np.linalg.solve(mjj, mjb)


def condensed_model(arm: FlexibleArmModel, n_dynamic: int) -> FlexibleArmModel:
    """The model of the motion: the joint coordinates and the first ``n_dynamic`` bending vectors.

    The quasi-static vectors leave the coordinates (their deflection is an output, evaluated from the
    accelerations; to leading order they do not act back on the motion).

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (dynamic vectors first).
    n_dynamic : int
        Bending vectors kept.

    Returns
    -------
    FlexibleArmModel
        Coordinates (joint ones, bend1 .. bend<n_dynamic>).
    """
    keep = arm.n_joint + int(n_dynamic)
    if keep == arm.n:
        return arm
    t = np.eye(arm.n)[:, :keep]
    sl = slice(0, keep)
    drawing = {nm: {"x": d["x"], "axial": d["axial"][..., sl], "transverse": d["transverse"][..., sl]}
               for nm, d in arm.drawing.items()}
    return replace(arm, dof_names=arm.dof_names[:keep], dof_units=arm.dof_units[:keep],
                   mass_parts=arm.mass_parts[:, sl, sl], stiffness_matrix=arm.stiffness_matrix[sl, sl],
                   damping_matrix=arm.damping_matrix[sl, sl],
                   stiffness_parts={k: v[sl, sl] for k, v in arm.stiffness_parts.items()},
                   tip_rows=arm.tip_rows[..., sl], joint_torque_matrix=arm.joint_torque_matrix[sl], drawing=drawing,
                   _cb_basis={}, servo_states=None if arm.servo_states is None else arm.servo_states.transformed(t))


def series_compliance(arm: FlexibleArmModel, n_dynamic: int, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """The inertia-relief compliance of the quasi-static bending vectors, in series with the joint springs.

    With x = (q, η_d) the link and dynamic bending coordinates and η_s the quasi-static ones, A =
    M_xx⁻¹ M_xs (the joints-and-dynamic-vectors-free shapes of the η_s, (−A φ, φ)).  The coordinates of
    the motion are y = x + A η_s; eliminating x'' from the η_s rows and dropping the η_s'' term (the
    joints-free modal inertia, O(r^2)) gives η_s = −K_ss⁻¹ (Aᵀ B f + ...), so the hub angles are
    q = y_q + G f + ..., G = A_q K_ss⁻¹ A_qᵀ (docs/models.md, "quasi-static").

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (dynamic vectors first; link, motor, then bending coordinates).
    n_dynamic : int
        Dynamic bending vectors.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.

    Returns
    -------
    a : ndarray, shape q2.shape + (2 + n_dynamic, nq)
        A = M_xx⁻¹ M_xs [rad/m for the link rows, - for the bending rows].
    g : ndarray [rad/(N m)], shape q2.shape + (2, 2)
        G, symmetric positive semi-definite.
    """
    nd = int(n_dynamic)
    keep = np.r_[0:2, arm.n_joint:arm.n_joint + nd]
    s = np.r_[arm.n_joint + nd:arm.n]
    m = arm.mass_matrix(q2)
    a = np.linalg.solve(m[..., keep[:, None], keep], m[..., keep[:, None], s])
    kinv = np.linalg.inv(arm.stiffness_matrix[np.ix_(s, s)])
    aq = a[..., :2, :]
    return a, aq @ kinv @ np.swapaxes(aq, -1, -2)


def series_spring(k: np.ndarray, d: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint spring and damper K, D in series with the compliance G: K_eff = (I + K G)⁻¹ K and
    D_eff = (I + K G)⁻¹ D (I + G K)⁻¹ (the impedance (I + (K + D s) G)⁻¹ (K + D s) to first order in D).

    Parameters
    ----------
    k, d : ndarray, shape (..., 2, 2)
        Joint stiffness [N m/rad] and damping [N m s/rad] (diagonal).
    g : ndarray [rad/(N m)], shape (..., 2, 2)
        :func:`series_compliance`'s G.

    Returns
    -------
    k_eff, d_eff : ndarray, shape (..., 2, 2)
        [N m/rad], [N m s/rad], symmetric.
    """
    eye = np.eye(2)
    p = np.linalg.inv(eye + k @ g)
    return p @ k, p @ d @ np.swapaxes(p, -1, -2)


def series_compliance_correction(arm: FlexibleArmModel, n_dynamic: int, q2: Any) -> tuple[np.ndarray, np.ndarray]:
    """ΔK, ΔC of the condensed model (:func:`condensed_model`) for the series compliance at the poses.

    The joint spring block [[K, −K], [−K, K]] on (q, θm) becomes [[K_eff, −K_eff], [−K_eff, K_eff]]
    (:func:`series_spring`), likewise the damper; the linearisation at rest of the quasi-static plant.

    Parameters
    ----------
    arm : FlexibleArmModel
        From :func:`quasi_static_model` (a 4-DOF model: link and motor coordinates).
    n_dynamic : int
        Dynamic bending vectors.
    q2 : float or array_like [rad], shape (...)
        Elbow angles.

    Returns
    -------
    dk, dc : ndarray, shape q2.shape + (4 + n_dynamic, 4 + n_dynamic)
        [N m/rad], [N m s/rad] to add to the condensed model's stiffness and damping.
    """
    nd = int(n_dynamic)
    keep = arm.n_joint + nd
    kj = arm.stiffness_parts["joint_torsion"][:2, :2]
    dj = arm.damping_matrix[:2, :2]
    _, g = series_compliance(arm, nd, q2)
    ke, de = series_spring(kj, dj, g)
    out = []
    for eff, base in ((ke, kj), (de, dj)):
        delta = eff - base
        blk = np.zeros(delta.shape[:-2] + (keep, keep))
        blk[..., :2, :2] = delta
        blk[..., 2:4, 2:4] = delta
        blk[..., :2, 2:4] = -delta
        blk[..., 2:4, :2] = -delta
        out.append(blk)
    return out[0], out[1]


def _servo_band_hz(robot: Any, q2: np.ndarray) -> float:
    """Highest natural frequency of the lightly damped closed-loop modes of the flexible-joint servo arm [Hz]."""
    top = 0.0
    for q in q2:
        a, _ = fj.flexible_joint_4dof_system(robot, ModelOptions(q1=0.0, q2=float(q))).state_space()
        lam = np.linalg.eigvals(a)
        wn = np.abs(lam)
        light = (lam.imag > 0) & (-lam.real < LIGHT_DAMPING_RATIO * wn)
        if light.any():
            top = max(top, float(wn[light].max()))
    return top / (2.0 * math.pi)


@functools.lru_cache(maxsize=16)
def quasi_static_model(robot: Any, z: float = 0.0,
                       ratio: float = QUASI_STATIC_RATIO) -> tuple[FlexibleArmModel, BendingSplit]:
    """The time model with its bending vectors split into dynamic and quasi-static ones.

    Each bending vector's frequency is taken with the joints *free* (the bending block's mass with the
    joint coordinates condensed out, the Schur complement M_bb - M_bj M_jj^-1 M_jb; the joint springs and
    the rotors left out): the joint springs are far softer than the beams, so at bending frequencies the
    hubs swing freely and the arm's bending modes sit there (scara-600 with EI 1e5 / 5e4 N m^2: 1646 and
    2239 Hz joints free, 1661 and 2306 Hz in the full model, but 101 and 260 Hz with the joints held).
    The link-side motion's highest frequency is the highest natural frequency of the servo-driven
    flexible-joint arm's lightly damped closed-loop modes (damping ratio below
    :data:`LIGHT_DAMPING_RATIO`) over :data:`_SPLIT_POSES` elbow angles within the limits, raised by each
    dynamic vector.  Walking up the vectors (lowest joints-free frequency over the poses first), one
    above ``ratio`` times that frequency and all above it are quasi-static.  If some but not all are,
    the bending basis is first made the joints-free modes at q2 = 90 deg (each with a unit largest tool
    deflection), so the split is one of modes; otherwise the time model's vectors are kept as they are.

    Error estimates (docs/models.md): the quasi-static deflection of a 2 %-damped vector of frequency f
    driven at f_m has the relative error r sqrt(r^2 + 4 zeta^2) / |1 - r^2 + 2 i zeta r|, r = f_m / f,
    O(r^2); leaving the vectors out of the motion shifts the undamped frequencies of the model by
    ``mode_shift`` (computed over the poses).

    Parameters
    ----------
    robot : Scara
        With ``bending_stiffness`` [N m^2] on the links and quill that bend.
    z : float
        Quill position [m] (free length -z).
    ratio : float
        The cut (default :data:`QUASI_STATIC_RATIO`).

    Returns
    -------
    arm : FlexibleArmModel
        All bending vectors, the dynamic ones first (:func:`time_model`'s own model when none, or all,
        are quasi-static).
    split : BendingSplit
        The counts, frequencies and error estimates.
    """
    from scipy.linalg import eigh  # local: heavy (scipy.linalg)

    arm, _, _ = time_model(robot, float(z))
    nj = arm.n_joint
    nb = arm.n - nj
    if nb == 0:
        return arm, BendingSplit(0, 0, float(ratio))
    lo, hi = robot.limits.q2
    q2 = np.linspace(lo, hi, _SPLIT_POSES)
    servo = _servo_band_hz(robot, q2)
    kbb = arm.stiffness_matrix[nj:, nj:]
    mf = _free_mass(arm.mass_matrix(q2), nj)  # (P, nb, nb)
    _, phi = eigh(kbb, _free_mass(arm.mass_matrix(0.5 * math.pi), nj))
    kd = np.einsum("ij,ik,kj->j", phi, kbb, phi)
    md = np.einsum("ij,pik,kj->pj", phi, mf, phi)
    f_lo = np.sqrt(kd / md.max(axis=0)) / (2.0 * math.pi)
    f_hi = np.sqrt(kd / md.min(axis=0)) / (2.0 * math.pi)
    order = np.argsort(f_lo)
    motion, nd = servo, 0
    for j in order:
        if f_lo[j] > ratio * motion:
            break
        nd += 1
        motion = max(motion, float(f_hi[j]))
    nq = nb - nd
    if 0 < nd < nb:
        phi = phi[:, order]
        tip = np.abs(_Rows(arm.tip_rows[..., nj:]).at(0.5 * math.pi) @ phi).max(axis=0)
        phi = phi / np.where(tip > 1e-12 * np.abs(phi).max(axis=0), tip, np.abs(phi).max(axis=0))
        arm = _transform_bending(arm, phi)
        vec_hz = tuple(float(v) for v in f_lo[order])
    else:
        vec_hz = tuple(float(v) for v in np.sort(f_lo))
    if nq == 0:
        return arm, BendingSplit(nd, 0, float(ratio), vec_hz, servo, motion)
    # the quasi-static block's lowest joints-free frequency over the poses, and the deflection error there
    ks = arm.stiffness_matrix[nj + nd:, nj + nd:]
    ms = _free_mass(arm.mass_matrix(q2), nj)[:, nd:, nd:]
    f_qs = min(math.sqrt(eigh(ks, m, eigvals_only=True)[0]) for m in ms) / (2.0 * math.pi)
    defl = quasi_static_deflection_error(motion / f_qs)
    keep = nj + nd
    full = _frequencies_hz(arm, q2)[:, :keep]
    cond = condensed_model(arm, nd)
    dk, _ = series_compliance_correction(arm, nd, q2)
    dyn = np.array([_frequencies_hz(replace(cond, stiffness_matrix=cond.stiffness_matrix + d), q)[:keep]
                    for q, d in zip(q2, dk)])
    shift = float(np.abs(dyn / full - 1.0).max())
    return arm, BendingSplit(nd, nq, float(ratio), vec_hz, servo, motion, float(defl), shift)
