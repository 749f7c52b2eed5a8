"""Symbolic derivation (sympy) of the horizontal SCARA arm on compliant joints.

Run by the tests only (never at analysis time): it proves that the fast numeric
code of :mod:`scaralab.models.rigid_arm` and :mod:`scaralab.models.flexible_joint` equals the
Lagrangian mechanics of the model.

The model
---------
Two rigid links turn about vertical axes in the horizontal plane (gravity is
along the joint axes and does no work).  Link i has mass m_i, centre of mass at
lc_i along the link and a full inertia tensor I_i about its centre of mass in the
link frame (z along the joint axis).  At the end of link 2 (distance b from
joint 2) sit the quill (mass m_q, inertia I_q about its axis) and the wrist/tool
(m_t, I_t), and the payload (m_p, I_p about its own centre of mass) at a radial
offset e along link 2, i.e. at b + e from joint 2.  The wrist is held, so every
tip body turns with link 2.  Joint angles q1, q2 (q2 relative to link 1).

* **rigid arm**: kinetic energy T(q, q') = 1/2 q'^T M(q) q'; M from the Hessian
  of T, the Coriolis/centrifugal matrix from the Christoffel symbols [1]_.
* **flexible joint, motors held (2 DOF)**: the joint compliance is a torsional
  spring k_i and a viscous damper c_i between the held motor (at the commanded
  angle q0_i) and the link: V = 1/2 sum k_i (q_i - q0_i)^2, Rayleigh function
  D = 1/2 sum c_i q_i'^2.
* **two-inertia drives (4 DOF)**: Spong's flexible-joint model [2]_: motor angle
  theta_i referred to the link side (motor shaft angle N_i theta_i), rotor inertia
  referred to the link side N_i^2 J_m,i, the gear as the spring k_i (theta_i - q_i)
  with damping c_i (theta_i' - q_i'), and a PD position servo on theta_i whose
  gains (link side) act as a spring kp_i (theta_i - theta_ref,i) to ground and a
  damper kd_i theta_i'.  As in [2] the rotor's kinetic energy is that of its own
  spin only (the gyroscopic coupling J_m,2 N_2 q1' theta2' of rotor 2 carried by
  link 1 is neglected; it is of order 1/N_2 of the reflected inertia).

Linearised about a pose at rest, the Coriolis terms (quadratic in the rates) and
the variation of M(q) (multiplied by accelerations that vanish at rest) drop out:
M = M(q0), K and C are the constant spring and damper matrices.

References
----------
.. [1] M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and Control*,
   Wiley 2006, §7.3-7.4 (Christoffel symbols, two-link planar arm).
.. [2] M. W. Spong, "Modeling and control of elastic joint robots", *ASME J.
   Dyn. Syst. Meas. Control* 109 (1987) 310-319.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import sympy as sp

__all__ = [
    "ArmSymbols",
    "arm_symbols",
    "kinetic_energy",
    "RigidArmDerivation",
    "derive_rigid_arm",
    "FlexibleDerivation",
    "derive_flexible_joint",
    "derive_flexible_joint_4dof",
    "lagrange_equations",
    "robot_values",
]


@dataclass(frozen=True)
class ArmSymbols:
    """The sympy symbols of the model (names as in the module docstring).

    Attributes
    ----------
    q, dq : tuple of sympy.Symbol
        Joint angles (q1, q2) [rad] (q2 relative to link 1) and rates (dq1, dq2) [rad/s].
    a, b : sympy.Symbol
        Link lengths [m], positive.
    m1, m2 : sympy.Symbol
        Link masses [kg], positive.
    lc1, lc2 : sympy.Symbol
        Centre-of-mass distance of each link from its joint [m], >= 0.
    inertia1, inertia2 : sympy.Matrix, shape (3, 3)
        Symmetric inertia tensor of each link about its centre of mass in the
        link frame [kg m^2], entries ``I1_xx``, ``I1_xy``, ...
    mq, iq : sympy.Symbol
        Quill mass [kg] and inertia about its axis [kg m^2] (at b on link 2).
    mt, it : sympy.Symbol
        Wrist/tool mass [kg] and inertia [kg m^2] (at b on link 2).
    mp, ip : sympy.Symbol
        Payload mass [kg] and inertia about its centre of mass [kg m^2].
    e : sympy.Symbol
        Radial payload offset along link 2 beyond b [m].
    """

    q: tuple[sp.Symbol, sp.Symbol]
    dq: tuple[sp.Symbol, sp.Symbol]
    a: sp.Symbol
    b: sp.Symbol
    m1: sp.Symbol
    lc1: sp.Symbol
    inertia1: sp.Matrix
    m2: sp.Symbol
    lc2: sp.Symbol
    inertia2: sp.Matrix
    mq: sp.Symbol
    iq: sp.Symbol
    mt: sp.Symbol
    it: sp.Symbol
    mp: sp.Symbol
    ip: sp.Symbol
    e: sp.Symbol

    def parameters(self) -> dict[str, Any]:
        """Name -> symbol of every robot parameter (full tensors flattened as ``I1_xy``)."""
        out: dict[str, Any] = {
            nm: getattr(self, nm)
            for nm in ("a", "b", "m1", "lc1", "m2", "lc2", "mq", "iq", "mt", "it", "mp", "ip", "e")
        }
        for k, tensor in ((1, self.inertia1), (2, self.inertia2)):
            for s in tensor.free_symbols:
                out[s.name] = s
        return out


def _tensor(name: str) -> sp.Matrix:
    ax = "xyz"
    sym = {}
    for i in range(3):
        for j in range(i, 3):
            sym[(i, j)] = sym[(j, i)] = sp.Symbol(f"{name}_{ax[i]}{ax[j]}", real=True)
    return sp.Matrix(3, 3, lambda i, j: sym[(i, j)])


@lru_cache(maxsize=None)
def arm_symbols() -> ArmSymbols:
    """The symbols of the two-link arm with its lumped tip bodies."""
    pos = {"positive": True}
    nn = {"nonnegative": True}
    q = sp.symbols("q1 q2", real=True)
    dq = sp.symbols("dq1 dq2", real=True)
    return ArmSymbols(
        q=q,
        dq=dq,
        a=sp.Symbol("a", **pos),
        b=sp.Symbol("b", **pos),
        m1=sp.Symbol("m1", **pos),
        lc1=sp.Symbol("lc1", **nn),
        inertia1=_tensor("I1"),
        m2=sp.Symbol("m2", **pos),
        lc2=sp.Symbol("lc2", **nn),
        inertia2=_tensor("I2"),
        mq=sp.Symbol("m_q", **nn),
        iq=sp.Symbol("I_q", **nn),
        mt=sp.Symbol("m_t", **nn),
        it=sp.Symbol("I_t", **nn),
        mp=sp.Symbol("m_p", **nn),
        ip=sp.Symbol("I_p", **nn),
        e=sp.Symbol("e", **nn),
    )


def _point(radius_chain: list[tuple[Any, Any]]) -> sp.Matrix:
    """Position sum r_k (cos phi_k, sin phi_k, 0) of a chain of (radius, angle)."""
    return sp.Matrix([sum(r * sp.cos(p) for r, p in radius_chain), sum(r * sp.sin(p) for r, p in radius_chain), 0])


@lru_cache(maxsize=None)
def kinetic_energy() -> sp.Expr:
    """Kinetic energy T(q, q') [J] of the rigid arm with its tip bodies.

    Translational energy of each centre of mass from the time derivative of its
    position (chain rule on the symbols q, q'), rotational energy 1/2 w^T I w with
    the full tensor about the centre of mass and w = (0, 0, absolute angle rate)
    in the link frame (only I_zz survives in planar motion).
    """
    s = arm_symbols()
    q1, q2 = s.q
    dq1, dq2 = s.dq
    th2 = q1 + q2

    def rate(p: sp.Matrix) -> sp.Matrix:
        return p.diff(q1) * dq1 + p.diff(q2) * dq2

    w1 = sp.Matrix([0, 0, dq1])
    w2 = sp.Matrix([0, 0, dq1 + dq2])
    bodies = [  # (mass, position of the centre of mass, rotational energy)
        (s.m1, _point([(s.lc1, q1)]), (w1.T * s.inertia1 * w1)[0] / 2),
        (s.m2, _point([(s.a, q1), (s.lc2, th2)]), (w2.T * s.inertia2 * w2)[0] / 2),
        (s.mq, _point([(s.a, q1), (s.b, th2)]), s.iq * (dq1 + dq2) ** 2 / 2),
        (s.mt, _point([(s.a, q1), (s.b, th2)]), s.it * (dq1 + dq2) ** 2 / 2),
        (s.mp, _point([(s.a, q1), (s.b + s.e, th2)]), s.ip * (dq1 + dq2) ** 2 / 2),
    ]
    t = 0
    for m, p, rot in bodies:
        v = rate(p)
        t += m * (v.T * v)[0] / 2 + rot
    return _trig_reduce(t, q1, q2)


def _trig_reduce(expr: sp.Expr, q1: sp.Symbol, q2: sp.Symbol) -> sp.Expr:
    """Exact reduction of a polynomial in sin/cos of q1, q1 + q2: expand the sums of
    angles, then eliminate sin^2 = 1 - cos^2 (much faster than ``sp.simplify``)."""
    expr = sp.expand(sp.expand_trig(expr))
    for q in (q1, q2):
        expr = sp.expand(expr.subs(sp.sin(q) ** 2, 1 - sp.cos(q) ** 2))
    return sp.collect(expr, [sp.cos(q2)])


@dataclass(frozen=True)
class RigidArmDerivation:
    """The rigid arm's equations M(q) q'' + C(q, q') q' = tau.

    Attributes
    ----------
    mass_matrix : sympy.Matrix (2, 2)
        M(q) [kg m^2], the Hessian of T in q'.
    coriolis_matrix : sympy.Matrix (2, 2)
        C(q, q') from the Christoffel symbols of the first kind.
    coriolis_vector : sympy.Matrix (2, 1)
        C(q, q') q' [N m].
    symbols : ArmSymbols
    """

    mass_matrix: sp.Matrix
    coriolis_matrix: sp.Matrix
    coriolis_vector: sp.Matrix
    symbols: ArmSymbols


def _christoffel(m: sp.Matrix, q: tuple, dq: tuple) -> sp.Matrix:
    n = m.shape[0]
    c = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            c[i, j] = sp.expand(
                sum((m[i, j].diff(q[k]) + m[i, k].diff(q[j]) - m[j, k].diff(q[i])) * dq[k] / 2 for k in range(n))
            )
    return c


@lru_cache(maxsize=None)
def derive_rigid_arm() -> RigidArmDerivation:
    """Derive M(q) and C(q, q') of the rigid horizontal arm (cached)."""
    s = arm_symbols()
    t = kinetic_energy()
    m = sp.hessian(t, s.dq).applyfunc(sp.expand)
    c = _christoffel(m, s.q, s.dq)
    cv = (c * sp.Matrix(s.dq)).applyfunc(sp.expand)
    return RigidArmDerivation(mass_matrix=m, coriolis_matrix=c, coriolis_vector=cv, symbols=s)


def lagrange_equations(t: sp.Expr, v: sp.Expr, d: sp.Expr, q: tuple, dq: tuple, ddq: tuple) -> sp.Matrix:
    """Left-hand sides d/dt dL/dq' - dL/dq + dD/dq' of Lagrange's equations (eq. (24) of the paper).

    With L = T - V; the total time derivative uses q' = ``dq`` and q'' = ``ddq``.

    Parameters
    ----------
    t : sympy.Expr
        Kinetic energy T [J], a function of the plain symbols ``q``, ``dq``.
    v : sympy.Expr
        Potential energy V [J], a function of ``q``.
    d : sympy.Expr
        Rayleigh dissipation function D [W], a function of ``dq``.
    q, dq, ddq : tuple of sympy.Symbol, length n
        Coordinates [rad], their rates [rad/s] and accelerations [rad/s^2].

    Returns
    -------
    sympy.Matrix, shape (n, 1)
        The generalized forces [N m] needed to move along (q, q', q''), expanded;
        = 0 for free motion.
    """
    lag = t - v
    out = []
    for qi, dqi in zip(q, dq):
        p = lag.diff(dqi)
        dpdt = sum(p.diff(qk) * dqk + p.diff(dqk) * ddqk for qk, dqk, ddqk in zip(q, dq, ddq))
        out.append(sp.expand(dpdt - lag.diff(qi) + d.diff(dqi)))
    return sp.Matrix(out)


@dataclass(frozen=True)
class FlexibleDerivation:
    """Equations of motion of a flexible-joint model and their linearisation.

    Attributes
    ----------
    coordinates : tuple of sympy.Symbol
        (q1, q2) or (q1, q2, theta1, theta2) [rad].
    rates : tuple of sympy.Symbol
        Their time derivatives [rad/s].
    accelerations : tuple of sympy.Symbol
        Their second time derivatives [rad/s^2].
    equations : sympy.Matrix (n, 1)
        Nonlinear left-hand sides of Lagrange's equations (= 0 without input).
    mass_matrix, stiffness_matrix, damping_matrix : sympy.Matrix (n, n)
        Linearised about the pose q = q0 (and theta = q0) at rest: [kg m^2],
        [N m/rad], [N m s/rad].
    pose : tuple of sympy.Symbol
        (q01, q02), the pose linearised about.
    parameters : dict
        Name -> symbol of the joint and drive parameters (k1, c1, N1, Jm1, kp1, kd1, ...).
    """

    coordinates: tuple
    rates: tuple
    accelerations: tuple
    equations: sp.Matrix
    mass_matrix: sp.Matrix
    stiffness_matrix: sp.Matrix
    damping_matrix: sp.Matrix
    pose: tuple
    parameters: dict


def _linearise(eqs: sp.Matrix, coords: tuple, rates: tuple, accs: tuple, at: dict) -> tuple[sp.Matrix, ...]:
    m = eqs.jacobian(sp.Matrix(accs)).subs(at).applyfunc(sp.expand)
    c = eqs.jacobian(sp.Matrix(rates)).subs(at).applyfunc(sp.expand)
    k = eqs.jacobian(sp.Matrix(coords)).subs(at).applyfunc(sp.expand)
    return m, k, c


@lru_cache(maxsize=None)
def derive_flexible_joint() -> FlexibleDerivation:
    """The 2-DOF model with the motors held: links on joint springs k_i and dampers c_i."""
    s = arm_symbols()
    k = sp.symbols("k1 k2", positive=True)
    c = sp.symbols("c1 c2", nonnegative=True)
    q0 = sp.symbols("q01 q02", real=True)
    ddq = sp.symbols("ddq1 ddq2", real=True)
    t = kinetic_energy()
    v = sum(k[i] * (s.q[i] - q0[i]) ** 2 / 2 for i in range(2))
    d = sum(c[i] * s.dq[i] ** 2 / 2 for i in range(2))
    eqs = lagrange_equations(t, v, d, s.q, s.dq, ddq)
    at = {s.q[0]: q0[0], s.q[1]: q0[1], s.dq[0]: 0, s.dq[1]: 0, ddq[0]: 0, ddq[1]: 0}
    m, kk, cc = _linearise(eqs, s.q, s.dq, ddq, at)
    return FlexibleDerivation(s.q, s.dq, ddq, eqs, m, kk, cc, q0, {"k1": k[0], "k2": k[1], "c1": c[0], "c2": c[1]})


@lru_cache(maxsize=None)
def derive_flexible_joint_4dof() -> FlexibleDerivation:
    """The 4-DOF two-inertia model (Spong [2]) with a PD servo on each motor."""
    s = arm_symbols()
    k = sp.symbols("k1 k2", positive=True)
    c = sp.symbols("c1 c2", nonnegative=True)
    n = sp.symbols("N1 N2", positive=True)
    jm = sp.symbols("Jm1 Jm2", positive=True)
    kp = sp.symbols("kp1 kp2", nonnegative=True)
    kd = sp.symbols("kd1 kd2", nonnegative=True)
    th = sp.symbols("theta1 theta2", real=True)
    dth = sp.symbols("dtheta1 dtheta2", real=True)
    q0 = sp.symbols("q01 q02", real=True)
    ddq = sp.symbols("ddq1 ddq2 ddtheta1 ddtheta2", real=True)
    coords = tuple(s.q) + th
    rates = tuple(s.dq) + dth
    t = kinetic_energy() + sum(n[i] ** 2 * jm[i] * dth[i] ** 2 / 2 for i in range(2))
    v = sum(k[i] * (th[i] - s.q[i]) ** 2 / 2 + kp[i] * (th[i] - q0[i]) ** 2 / 2 for i in range(2))
    d = sum(c[i] * (dth[i] - s.dq[i]) ** 2 / 2 + kd[i] * dth[i] ** 2 / 2 for i in range(2))
    eqs = lagrange_equations(t, v, d, coords, rates, ddq)
    at = {coords[0]: q0[0], coords[1]: q0[1], coords[2]: q0[0], coords[3]: q0[1]}
    at.update({r: 0 for r in rates})
    at.update({a: 0 for a in ddq})
    m, kk, cc = _linearise(eqs, coords, rates, ddq, at)
    params = {}
    for nm, pair in (("k", k), ("c", c), ("N", n), ("Jm", jm), ("kp", kp), ("kd", kd)):
        params[f"{nm}1"], params[f"{nm}2"] = pair
    return FlexibleDerivation(coords, rates, ddq, eqs, m, kk, cc, q0, params)


def robot_values(robot: Any, derivation: FlexibleDerivation | None = None) -> dict:
    """Symbol -> value of a :class:`~scaralab.robot.Scara`, for ``expr.subs``.

    Parameters
    ----------
    robot : Scara
        Links (every inertia tensor entry), tip bodies, joints and drives (SI).
    derivation : FlexibleDerivation, optional
        If given, its joint and drive parameters (k [N m/rad], c [N m s/rad],
        N [-], Jm [kg m^2], kp [N m/rad], kd [N m s/rad]) get values too.

    Returns
    -------
    dict of sympy.Symbol to float
        Values in SI units.
    """
    s = arm_symbols()
    vals: dict = {
        s.a: robot.link1.length,
        s.b: robot.link2.length,
        s.m1: robot.link1.mass,
        s.lc1: robot.link1.com,
        s.m2: robot.link2.mass,
        s.lc2: robot.link2.com,
        s.mq: robot.quill.mass,
        s.iq: robot.quill.inertia_zz,
        s.mt: robot.tool.mass,
        s.it: robot.tool.inertia_zz,
        s.mp: robot.payload.mass,
        s.ip: robot.payload.inertia_zz,
        s.e: robot.payload.offset,
    }
    for tensor, link in ((s.inertia1, robot.link1), (s.inertia2, robot.link2)):
        for i in range(3):
            for j in range(3):
                vals[tensor[i, j]] = link.inertia[i][j]
    if derivation is not None:
        j, d = robot.joints, robot.drives
        table = {"k": j.stiffness, "c": j.damping, "N": d.gear_ratio, "Jm": d.rotor_inertia, "kp": d.kp, "kd": d.kd}
        for name, sym in derivation.parameters.items():
            vals[sym] = table[name[:-1]][int(name[-1]) - 1]
    return vals
