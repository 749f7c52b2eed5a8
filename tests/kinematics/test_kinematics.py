"""Tier-1 tests of the closed-form kinematics: sympy derivation, finite differences, round trips."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.kinematics import closed_form as kin
from scaralab.errors import JointLimitError, SingularPoseError, UnreachableError
from scaralab.robot import JointLimits, Scara

ROBOT = Scara.paper()
UNEQUAL = Scara.paper().replace_path("link2.length", 0.6)


def test_forward_matches_loop_closure_symbolically():
    a, b, q1, q2 = sp.symbols("a b q1 q2", real=True)
    tip = a * sp.exp(sp.I * q1) + b * sp.exp(sp.I * (q1 + q2))
    x_sym, y_sym = sp.re(sp.expand_complex(tip)), sp.im(sp.expand_complex(tip))
    jac_sym = sp.Matrix([x_sym, y_sym]).jacobian([q1, q2])
    f = sp.lambdify((a, b, q1, q2), (x_sym, y_sym, jac_sym), "numpy")
    rng = np.random.default_rng(0)
    for qa, qb in rng.uniform(-np.pi, np.pi, (20, 2)):
        xs, ys, js = f(0.7, 0.4, qa, qb)
        x, y = kin.forward((0.7, 0.4), qa, qb)
        assert x == pytest.approx(float(xs), abs=1e-15) and y == pytest.approx(float(ys), abs=1e-15)
        assert np.allclose(kin.jacobian((0.7, 0.4), qa, qb), np.array(js, dtype=float), atol=1e-15)


def test_jacobian_and_its_derivative_by_finite_differences():
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, (50, 2))
    dq = rng.uniform(-2, 2, (50, 2))
    h = 1e-6
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        xp = np.stack(kin.forward(UNEQUAL, q[:, 0] + e[0], q[:, 1] + e[1]), -1)
        xm = np.stack(kin.forward(UNEQUAL, q[:, 0] - e[0], q[:, 1] - e[1]), -1)
        assert np.allclose((xp - xm) / (2 * h), kin.jacobian(UNEQUAL, q[:, 0], q[:, 1])[..., i], atol=1e-8)
    jp = kin.jacobian(UNEQUAL, q[:, 0] + h * dq[:, 0], q[:, 1] + h * dq[:, 1])
    jm = kin.jacobian(UNEQUAL, q[:, 0] - h * dq[:, 0], q[:, 1] - h * dq[:, 1])
    assert np.allclose(
        (jp - jm) / (2 * h), kin._jacobian_derivative(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1]), atol=1e-8
    )


def test_ik_branches_signs_and_docs_example():
    for branch, sign in (("elbow-down", 1), ("elbow-up", -1)):
        sol = kin.inverse(ROBOT, 1.2, 0.5, branch)
        assert np.sign(sol.q2) == sign
        x, y = kin.forward(ROBOT, sol.q1, sol.q2)
        assert (x, y) == pytest.approx((1.2, 0.5), abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(
    a=st.floats(0.1, 2.0),
    b=st.floats(0.1, 2.0),
    q1=st.floats(-math.pi, math.pi),
    q2=st.floats(-math.pi, math.pi),
)
def test_fk_ik_round_trip_property(a, b, q1, q2):
    # FK∘IK = identity on positions, to 1e-9 m, everywhere including near the boundary.
    x, y = kin.forward((a, b), q1, q2)
    branch = "elbow-down" if q2 >= 0 else "elbow-up"
    if math.hypot(x, y) < 1e-6 * (a + b):
        return  # the base axis with a = b: q1 indeterminate, tested separately
    sol = kin.inverse((a, b), x, y, branch)
    xr, yr = kin.forward((a, b), sol.q1, sol.q2)
    assert math.hypot(xr - x, yr - y) <= 1e-9


def test_round_trip_on_grid_near_boundary_vectorised():
    q1, q2 = np.meshgrid(
        np.linspace(-np.pi, np.pi, 201), np.concatenate([np.linspace(1e-9, 1e-3, 50), np.linspace(1e-3, np.pi, 151)])
    )
    x, y = kin.forward(UNEQUAL, q1, q2)
    sol = kin.inverse(UNEQUAL, x, y, "elbow-down")
    assert sol.valid.all() and sol.q1.shape == q1.shape
    xr, yr = kin.forward(UNEQUAL, sol.q1, sol.q2)
    assert np.hypot(xr - x, yr - y).max() <= 1e-9


def test_vectorised_equals_scalar():
    xs = np.array([[0.3, 1.0], [1.5, -0.2]])
    ys = np.array([[0.4, -1.0], [0.1, 0.9]])
    sol = kin.inverse(ROBOT, xs, ys, "elbow-up")
    for idx in np.ndindex(xs.shape):
        s = kin.inverse(ROBOT, float(xs[idx]), float(ys[idx]), "elbow-up")
        assert float(s.q1) == sol.q1[idx] and float(s.q2) == sol.q2[idx]


def test_bad_targets_scalar_errors_and_array_masks():
    with pytest.raises(UnreachableError, match=r"\|a-b\|"):
        kin.inverse(ROBOT, 2.5, 0.0)
    with pytest.raises(UnreachableError):
        kin.inverse(UNEQUAL, 0.1, 0.0)  # inside the inner radius 0.4 m
    with pytest.raises(SingularPoseError, match="base axis"):
        kin.inverse(ROBOT, 0.0, 0.0)
    with pytest.raises(kin.ScaraError, match="finite"):
        kin.inverse(ROBOT, float("nan"), 0.0)
    boundary = kin.inverse(ROBOT, 2.0, 0.0)
    assert boundary.singular and float(boundary.q2) == 0.0
    sol = kin.inverse(ROBOT, np.array([2.5, 0.0, 1.0, np.nan, 2.0]), np.array([0.0, 0.0, 1.0, 0.0, 0.0]))
    assert sol.status.tolist() == [
        kin.IKStatus.UNREACHABLE,
        kin.IKStatus.ORIGIN,
        kin.IKStatus.OK,
        kin.IKStatus.NOT_FINITE,
        kin.IKStatus.BOUNDARY,
    ]
    assert sol.valid.tolist() == [False, False, True, False, True]
    assert np.isnan(sol.q1[~sol.valid]).all()


def test_joint_limits():
    limited = Scara(
        limits=JointLimits(q1=(-math.radians(90), math.radians(90)), q2=(-math.radians(150), math.radians(150)))
    )
    with pytest.raises(JointLimitError, match="elbow-down"):
        kin.inverse(limited, -1.0, 0.2)  # needs q1 ~ 170 deg
    assert not kin.within_limits(limited, 0.0, math.radians(160))
    assert kin.within_limits(limited, 0.0, math.radians(149))


def test_velocity_and_acceleration_inverse_round_trip():
    rng = np.random.default_rng(3)
    q = rng.uniform(0.2, 2.9, (100, 2))
    dq = rng.normal(size=(100, 2))
    ddq = rng.normal(size=(100, 2))
    vx, vy = kin.tip_velocity(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1])
    r1, r2 = kin.joint_velocities(UNEQUAL, q[:, 0], q[:, 1], vx, vy)
    assert np.allclose(r1, dq[:, 0], atol=1e-12) and np.allclose(r2, dq[:, 1], atol=1e-12)
    ax, ay = kin.tip_acceleration(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], ddq[:, 0], ddq[:, 1])
    a1, a2 = kin.joint_accelerations(UNEQUAL, q[:, 0], q[:, 1], dq[:, 0], dq[:, 1], ax, ay)
    assert np.allclose(a1, ddq[:, 0], atol=1e-10) and np.allclose(a2, ddq[:, 1], atol=1e-10)
    # the tip acceleration is the second time derivative of FK along q(t) = q + dq t + ddq t^2/2
    h = 1e-4

    def pos(t):
        return np.stack(
            kin.forward(
                UNEQUAL,
                q[:, 0] + dq[:, 0] * t + 0.5 * ddq[:, 0] * t * t,
                q[:, 1] + dq[:, 1] * t + 0.5 * ddq[:, 1] * t * t,
            ),
            -1,
        )

    fd = (pos(h) - 2 * pos(0.0) + pos(-h)) / h**2
    assert np.allclose(fd, np.stack([ax, ay], -1), atol=1e-5)


def test_singular_poses():
    with pytest.raises(SingularPoseError, match="det J"):
        kin.joint_velocities(ROBOT, 0.3, 0.0, 0.1, 0.0)
    d1, _ = kin.joint_velocities(ROBOT, np.array([0.3, 0.3]), np.array([0.0, 1.0]), 0.1, 0.0)
    assert np.isnan(d1[0]) and np.isfinite(d1[1])
    assert kin.manipulability(ROBOT, 0.0, np.pi / 2) == pytest.approx(1.0)
    assert np.isinf(kin.condition_number(ROBOT, 0.0, 0.0))
    q1, q2 = 0.4, 1.1
    assert kin.condition_number(UNEQUAL, q1, q2) == pytest.approx(
        np.linalg.cond(kin.jacobian(UNEQUAL, q1, q2)), rel=1e-12
    )


def test_conventions_and_tool_pose():
    t1, t2 = kin.joint_to_absolute(0.3, 0.5)
    assert (t1, t2) == pytest.approx((0.3, 0.8))
    assert kin.absolute_to_joint(t1, t2) == pytest.approx((0.3, 0.5))
    x, y, z, yaw = kin.tool_pose(ROBOT, 0.3, 0.5, -0.1, 0.2)
    assert float(yaw) == pytest.approx(1.0) and float(z) == -0.1
    sol, zz, q4 = kin.inverse_pose(ROBOT, x, y, -0.1, 1.0, "elbow-down")
    assert float(q4) == pytest.approx(0.2) and float(sol.q2) == pytest.approx(0.5)
    with pytest.raises(JointLimitError, match="quill stroke"):
        kin.inverse_pose(ROBOT, x, y, -5.0, 0.0)


def test_ik_angles_reported_within_asymmetric_limits():
    # limits [0, 340] deg on q1: a solution at q1 = -30 deg is the pose q1 = 330 deg, reported so
    limited = Scara(limits=JointLimits(q1=(0.0, math.radians(340))))
    x, y = kin.forward(limited, math.radians(-30), 1.0)
    sol = kin.inverse(limited, x, y, "elbow-down")
    assert float(sol.q1) == pytest.approx(math.radians(330)) and float(sol.q2) == pytest.approx(1.0)
    assert bool(kin.within_limits(limited, sol.q1, sol.q2))
    # the default limits keep the documented ranges, including the fold q2 = pi
    folded = kin.inverse(UNEQUAL, 0.4, 0.0, "elbow-down")
    assert float(folded.q2) == pytest.approx(math.pi)
