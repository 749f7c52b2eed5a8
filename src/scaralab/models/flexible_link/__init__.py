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

The servo simulations of :mod:`scaralab.control` reduce this model further for the time domain (a few
bending vectors, the stiff ones treated quasi-statically): :mod:`scaralab.control.plant.bending`.

The package is split by job: :mod:`~scaralab.models.flexible_link.beam` (the mass rule, the beam
elements and the assembled :class:`FlexibleArmModel`), :mod:`~scaralab.models.flexible_link.convergence`
(the mesh and reduction rules) and :mod:`~scaralab.models.flexible_link.systems` (the systems about a
pose and their modes); every public name is importable from the package itself.

Limits: inextensible links, bending in the horizontal plane only (no vertical
bending, no torsion of the links), small deflection, Euler–Bernoulli (no shear,
no rotary inertia of the sections), uniform EI per beam.
"""

from __future__ import annotations

from scaralab.models.flexible_link.beam import (
    FLEXIBLE_LINK_MODELS,
    DEFAULT_CB_MODES,
    PARTICIPATION_NAMES,
    BeamMass,
    link_mass_rule,
    quill_free_length,
    FlexibleArmModel,
    build_model,
)
from scaralab.models.flexible_link.convergence import (
    CONVERGENCE_TOL,
    START_ELEMENTS,
    MAX_ELEMENTS,
    frequencies_hz,
    frequency_change,
    ConvergenceRecord,
    converged_elements,
    rigid_body_modes,
    converged_model,
    reduced_converged_model,
    ReductionStudy,
    reduction_convergence,
)
from scaralab.models.flexible_link.systems import (
    REFERENCE_Q2,
    pose_model,
    common_systems,
    flexible_link_system,
    flexible_link_4dof_system,
    FlexibleLinkModes,
    flexible_link_modes,
)

__all__ = [
    "FLEXIBLE_LINK_MODELS",
    "DEFAULT_CB_MODES",
    "PARTICIPATION_NAMES",
    "BeamMass",
    "link_mass_rule",
    "quill_free_length",
    "FlexibleArmModel",
    "build_model",
    "CONVERGENCE_TOL",
    "START_ELEMENTS",
    "MAX_ELEMENTS",
    "frequencies_hz",
    "frequency_change",
    "ConvergenceRecord",
    "converged_elements",
    "rigid_body_modes",
    "converged_model",
    "reduced_converged_model",
    "ReductionStudy",
    "reduction_convergence",
    "REFERENCE_Q2",
    "pose_model",
    "common_systems",
    "flexible_link_system",
    "flexible_link_4dof_system",
    "FlexibleLinkModes",
    "flexible_link_modes",
]
