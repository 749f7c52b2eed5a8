"""Tier 1: the sympy Lagrangian derivation equals the fast numeric code.

The derivation (scaralab.models.symbolic.flexible_joint) is independent of the numeric code:
it builds the kinetic energy from the positions of the centres of mass and the
full inertia tensors, and forms M, C, K by differentiation.  The numeric code
(scaralab.models.rigid_arm, scaralab.models.flexible_joint) uses the closed-form lumped constants.
"""

import numpy as np
import pytest
import sympy as sp

from scaralab.models import rigid_arm as dynamics

from scaralab.models import flexible_joint as fj
from scaralab.models.symbolic import flexible_joint as fd
from scaralab.robot import Drives, Joints, Link, Payload, Quill, Scara, Tool

# A robot where every tip body and a non-diagonal inertia tensor matter.
TENSOR = ((0.02, 0.003, 0.001), (0.003, 0.05, -0.002), (0.001, -0.002, 0.06))
LOADED = Scara(
    link1=Link(2.0, 0.6, 0.25, TENSOR, "link1"),
    link2=Link(1.2, 0.45, 0.2, ((0.01, 0, 0), (0, 0.02, 0), (0, 0, 0.025)), "link2"),
    quill=Quill(mass=0.4, inertia_zz=1e-4),
    tool=Tool(mass=0.3, inertia_zz=2e-4),
    payload=Payload(mass=0.8, inertia_zz=1e-3, offset=0.07),
    joints=Joints((3000.0, 1500.0), (2.0, 1.0)),
    drives=Drives((2e-4, 8e-5), (80.0, 50.0), (9000.0, 4000.0), (60.0, 20.0)),
)
ROBOTS = [Scara.paper(), LOADED]


def _numeric(expr, subs, args):
    return sp.lambdify(args, expr.subs(subs), "numpy")


@pytest.mark.parametrize("robot", ROBOTS, ids=["table1", "loaded"])
def test_rigid_mass_and_coriolis_equal_derivation(robot):
    der = fd.derive_rigid_arm()
    s = der.symbols
    vals = fd.robot_values(robot)
    args = (s.q[1], s.dq[0], s.dq[1])
    rng = np.random.default_rng(3)
    q2, dq1, dq2 = rng.uniform(-np.pi, np.pi, 50), rng.normal(size=50), rng.normal(size=50)
    m_sym = np.array(
        [
            [np.broadcast_to(_numeric(der.mass_matrix[i, j], vals, args)(q2, dq1, dq2), q2.shape) for j in range(2)]
            for i in range(2)
        ]
    ).transpose(2, 0, 1)
    c_sym = np.array(
        [
            [np.broadcast_to(_numeric(der.coriolis_matrix[i, j], vals, args)(q2, dq1, dq2), q2.shape) for j in range(2)]
            for i in range(2)
        ]
    ).transpose(2, 0, 1)
    # the derivation's M does not depend on q1 (only q2 appears)
    assert s.q[0] not in der.mass_matrix.free_symbols
    assert np.allclose(m_sym, dynamics.mass_matrix(robot, q2), rtol=1e-13, atol=1e-14)
    assert np.allclose(c_sym, dynamics.coriolis_matrix(robot, q2, dq1, dq2), rtol=1e-13, atol=1e-14)
    cv = np.stack([_numeric(der.coriolis_vector[i], vals, args)(q2, dq1, dq2) for i in range(2)], axis=-1)
    assert np.allclose(cv, dynamics.coriolis_vector(robot, q2, dq1, dq2), rtol=1e-13, atol=1e-14)


def test_only_izz_of_the_full_tensor_enters():
    m = fd.derive_rigid_arm().mass_matrix
    names = {str(x) for x in m.free_symbols}
    assert {"I1_zz", "I2_zz"} <= names
    assert not names & {"I1_xx", "I1_xy", "I1_yy", "I2_xz", "I2_yz", "I2_xx"}


def test_textbook_formula_with_lumped_tip_bodies():
    # Spong et al. (2006) §7.4: M11 = I1 + I2 + m1 lc1^2 + m2 (a^2 + lc2^2 + 2 a lc2 cos q2), etc., with
    # each tip body of mass m_k at distance r_k from joint 2 added as a point mass plus its own inertia.
    der = fd.derive_rigid_arm()
    s = der.symbols
    q2 = s.q[1]
    i2 = s.inertia2[2, 2] + s.iq + s.it + s.ip
    tips = [(s.mq, s.b), (s.mt, s.b), (s.mp, s.b + s.e)]
    m11 = (
        s.inertia1[2, 2]
        + s.inertia2[2, 2]
        + s.m1 * s.lc1**2
        + s.m2 * (s.a**2 + s.lc2**2 + 2 * s.a * s.lc2 * sp.cos(q2))
        + s.iq
        + s.it
        + s.ip
        + sum(m * (s.a**2 + r**2 + 2 * s.a * r * sp.cos(q2)) for m, r in tips)
    )
    m12 = i2 + s.m2 * (s.lc2**2 + s.a * s.lc2 * sp.cos(q2)) + sum(m * (r**2 + s.a * r * sp.cos(q2)) for m, r in tips)
    m22 = i2 + s.m2 * s.lc2**2 + sum(m * r**2 for m, r in tips)
    expected = sp.Matrix([[m11, m12], [m12, m22]])
    assert (der.mass_matrix - expected).applyfunc(sp.expand) == sp.zeros(2, 2)


def test_lagrange_equations_are_m_qdd_plus_c_qd():
    der = fd.derive_flexible_joint()
    rig = fd.derive_rigid_arm()
    s = rig.symbols
    ddq = sp.Matrix(der.accelerations)
    k = sp.diag(der.parameters["k1"], der.parameters["k2"])
    c = sp.diag(der.parameters["c1"], der.parameters["c2"])
    dq = sp.Matrix(s.dq)
    spring = k * (sp.Matrix(s.q) - sp.Matrix(der.pose))
    expected = rig.mass_matrix * ddq + rig.coriolis_vector + c * dq + spring
    assert (der.equations - expected).applyfunc(sp.expand) == sp.zeros(2, 1)


@pytest.mark.parametrize("robot", ROBOTS, ids=["table1", "loaded"])
def test_linearised_2dof_equals_numeric(robot):
    der = fd.derive_flexible_joint()
    vals = fd.robot_values(robot, der)
    for q2 in (0.0, 0.7, np.pi / 2, 2.9, -1.3):
        vals[der.pose[0]], vals[der.pose[1]] = 0.3, q2
        sysm = fj.flexible_joint_system(robot, _opts(0.3, q2))
        for sym, num in (
            (der.mass_matrix, sysm.mass_matrix),
            (der.stiffness_matrix, sysm.stiffness_matrix),
            (der.damping_matrix, sysm.damping_matrix),
        ):
            assert np.allclose(np.array(sym.subs(vals), dtype=float), num, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("robot", ROBOTS, ids=["table1", "loaded"])
def test_linearised_4dof_equals_numeric(robot):
    der = fd.derive_flexible_joint_4dof()
    vals = fd.robot_values(robot, der)
    for q2 in (0.0, 1.1, -2.5):
        vals[der.pose[0]], vals[der.pose[1]] = -0.4, q2
        sysm = fj.flexible_joint_4dof_system(robot, _opts(-0.4, q2))
        for sym, num in (
            (der.mass_matrix, sysm.mass_matrix),
            (der.stiffness_matrix, sysm.stiffness_matrix),
            (der.damping_matrix, sysm.damping_matrix),
        ):
            assert np.allclose(np.array(sym.subs(vals), dtype=float), num, rtol=1e-13, atol=1e-13)


def test_4dof_equilibrium_is_the_commanded_pose():
    # at q = theta = q0 and rest, the nonlinear equations are satisfied (no static deflection without load)
    der = fd.derive_flexible_joint_4dof()
    at = {c: p for c, p in zip(der.coordinates, der.pose * 2)}
    at.update({r: 0 for r in der.rates})
    at.update({a: 0 for a in der.accelerations})
    assert der.equations.subs(at).applyfunc(sp.expand) == sp.zeros(4, 1)


def _opts(q1, q2):
    from scaralab.models.registry import ModelOptions

    return ModelOptions(q1=q1, q2=q2)


def test_4dof_lagrange_equations_are_spong_form():
    # link side  M q'' + C q' + K (q - theta) + D (q' - theta') = 0
    # motor side B theta'' + K (theta - q) + D (theta' - q') + Kp (theta - q0) + Kd theta' = 0
    # (the form integrated by scaralab.control.plant with the servo reference q_ref = q0)
    der = fd.derive_flexible_joint_4dof()
    rig = fd.derive_rigid_arm()
    p = der.parameters
    q, th = sp.Matrix(der.coordinates[:2]), sp.Matrix(der.coordinates[2:])
    dq, dth = sp.Matrix(der.rates[:2]), sp.Matrix(der.rates[2:])
    ddq, ddth = sp.Matrix(der.accelerations[:2]), sp.Matrix(der.accelerations[2:])
    k = sp.diag(p["k1"], p["k2"])
    d = sp.diag(p["c1"], p["c2"])
    b = sp.diag(p["N1"] ** 2 * p["Jm1"], p["N2"] ** 2 * p["Jm2"])
    kp = sp.diag(p["kp1"], p["kp2"])
    kd = sp.diag(p["kd1"], p["kd2"])
    link = rig.mass_matrix * ddq + rig.coriolis_vector + k * (q - th) + d * (dq - dth)
    motor = b * ddth + k * (th - q) + d * (dth - dq) + kp * (th - sp.Matrix(der.pose)) + kd * dth
    assert (der.equations - link.col_join(motor)).applyfunc(sp.expand) == sp.zeros(4, 1)
