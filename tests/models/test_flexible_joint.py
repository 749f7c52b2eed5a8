"""The flexible-joint linear systems: textbook mass matrix, independent 2x2 frequencies,
4-DOF -> 2-DOF limit, tip matrix, validation of bad parameters."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from scaralab.models import flexible_joint as fj
from scaralab.kinematics import closed_form as kinematics
from scaralab.errors import ConfigError, InvalidSystemError
from scaralab.models.registry import MODELS, ModelOptions, build_system
from scaralab.robot import Drives, Joints, Link, Payload, Quill, Scara, Tool

LOADED = Scara(
    link1=Link(2.0, 0.6, 0.25, ((0.02, 0, 0), (0, 0.05, 0), (0, 0, 0.06)), "link1"),
    link2=Link(1.2, 0.45, 0.2, ((0.01, 0, 0), (0, 0.02, 0), (0, 0, 0.025)), "link2"),
    quill=Quill(mass=0.4, inertia_zz=1e-4),
    tool=Tool(mass=0.3, inertia_zz=2e-4),
    payload=Payload(mass=0.8, inertia_zz=1e-3, offset=0.07),
    joints=Joints((3000.0, 1500.0), (2.0, 1.0)),
)


def textbook_mass_matrix(robot, q2):
    """Spong, Hutchinson, Vidyasagar (2006) §7.4, written out independently: each tip body
    (quill, tool at b; payload at b + e) is a point mass on link 2 plus its own inertia."""
    l1, l2 = robot.link1, robot.link2
    a, lc1, lc2, i1, i2 = l1.length, l1.com, l2.com, l1.inertia[2][2], l2.inertia[2][2]
    m1, m2 = l1.mass, l2.mass
    c = math.cos(q2)
    m11 = i1 + i2 + m1 * lc1**2 + m2 * (a**2 + lc2**2 + 2 * a * lc2 * c)
    m12 = i2 + m2 * (lc2**2 + a * lc2 * c)
    m22 = i2 + m2 * lc2**2
    tips = [
        (robot.quill.mass, robot.quill.inertia_zz, l2.length),
        (robot.tool.mass, robot.tool.inertia_zz, l2.length),
        (robot.payload.mass, robot.payload.inertia_zz, l2.length + robot.payload.offset),
    ]
    for m, j, r in tips:
        m11 += j + m * (a**2 + r**2 + 2 * a * r * c)
        m12 += j + m * (r**2 + a * r * c)
        m22 += j + m * r**2
    return np.array([[m11, m12], [m12, m22]])


def roots_frequencies_hz(m, k):
    """Independent 2x2 solution: the characteristic polynomial det(K - lam M) by numpy.roots."""
    poly = [
        m[0, 0] * m[1, 1] - m[0, 1] ** 2,
        -(k[0, 0] * m[1, 1] + k[1, 1] * m[0, 0] - 2 * k[0, 1] * m[0, 1]),
        k[0, 0] * k[1, 1] - k[0, 1] ** 2,
    ]
    lam = np.sort(np.roots(poly).real)
    return np.sqrt(lam) / (2 * np.pi)


def test_models_registered_and_built():
    assert MODELS["flexible-joint"] == "scaralab.models.flexible_joint:flexible_joint_system"
    assert MODELS["flexible-joint-4dof"] == "scaralab.models.flexible_joint:flexible_joint_4dof_system"
    s2 = build_system(LOADED, "flexible-joint", ModelOptions(q1=0.3, q2=1.0))
    s4 = build_system(LOADED, "flexible-joint-4dof", ModelOptions(q1=0.3, q2=1.0))
    assert s2.dof_names == ("q1_link", "q2_link") and s4.dof_names == ("q1_link", "q2_link", "q1_motor", "q2_motor")
    assert np.array_equal(s2.stiffness_matrix, np.diag([3000.0, 1500.0]))
    assert np.array_equal(s2.damping_matrix, np.diag([2.0, 1.0]))
    assert s4.tip_matrix.shape == (2, 4) and np.all(s4.tip_matrix[:, 2:] == 0)
    assert s2.metadata["q2_rad"] == 1.0


@pytest.mark.parametrize("robot", [Scara.paper(), LOADED], ids=["table1", "loaded"])
@pytest.mark.parametrize("q2", [0.0, 0.4, math.pi / 2, 2.5, -2.0, math.pi])
def test_mass_matrix_equals_textbook(robot, q2):
    s = fj.flexible_joint_system(robot, ModelOptions(q2=q2))
    assert np.allclose(s.mass_matrix, textbook_mass_matrix(robot, q2), rtol=1e-14, atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(
    m1=st.floats(0.1, 20),
    m2=st.floats(0.1, 20),
    a=st.floats(0.1, 2),
    b=st.floats(0.1, 2),
    f1=st.floats(0, 1),
    f2=st.floats(0, 1),
    izz=st.floats(0.0, 0.5),
    mp=st.floats(0, 10),
    e=st.floats(0, 1),
    q2=st.floats(-math.pi, math.pi),
)
@example(m1=1.0, m2=1.0, a=1.0, b=1.0, f1=0.0, f2=0.0, izz=0.0, mp=1.1580846183250433e-42, e=0.0, q2=0.0)
def test_mass_matrix_spd_property(m1, m2, a, b, f1, f2, izz, mp, e, q2):
    tensor = ((izz, 0, 0), (0, 0, 0), (0, 0, izz))
    com1 = max(f1 * a, 0.05 * a)  # keep each link's inertia about its joint > 0
    robot = Scara(
        link1=Link(m1, a, com1, tensor, "link1"),
        link2=Link(m2, b, f2 * b, tensor, "link2"),
        payload=Payload(mass=mp, offset=e * b),
    )
    # link 2's inertia about its joint at or below 1e-12 of the arm's scale (f2 = izz = 0 and a payload of
    # 1e-42 kg, say) makes M singular to double precision: refused by name, as the model states
    from scaralab.models.rigid_arm import lumped_arm

    arm = lumped_arm(robot)
    if not arm.j2 > 1e-12 * max(arm.m2 * b**2, m1 * a**2):
        with pytest.raises(ConfigError, match="link2"):
            fj.flexible_joint_system(robot, ModelOptions(q2=q2))
        return
    s = fj.flexible_joint_system(robot, ModelOptions(q2=q2))
    assert np.allclose(s.mass_matrix, s.mass_matrix.T)
    assert np.linalg.eigvalsh(s.mass_matrix).min() > 0


@pytest.mark.parametrize("robot", [Scara.paper(), LOADED], ids=["table1", "loaded"])
@pytest.mark.parametrize("q2_deg", [0.0, 90.0])
def test_frequencies_equal_independent_closed_form(robot, q2_deg):
    from scaralab.vibration.pose_maps import pose_frequencies_hz

    q2 = math.radians(q2_deg)
    m = textbook_mass_matrix(robot, q2)
    k = np.diag(robot.joints.stiffness)
    expected = roots_frequencies_hz(m, k)
    assert np.allclose(pose_frequencies_hz(robot, q2), expected, rtol=1e-12)
    # and scipy on the built system
    from scipy.linalg import eigh

    s = fj.flexible_joint_system(robot, ModelOptions(q2=q2))
    assert np.allclose(
        np.sqrt(eigh(s.stiffness_matrix, s.mass_matrix, eigvals_only=True)) / (2 * np.pi), expected, rtol=1e-12
    )


def test_table1_frequencies_by_hand():
    # Table 1 robot, k = 1000 N m/rad, q2 = 0: M = [[8/3 + 0.166, 0.833], [0.833, 0.333]] (J1 = J2 = 0.333,
    # a s2 = 0.5); hand values from the characteristic polynomial, rtol 1e-9.
    j = 0.083 + 0.25
    m = np.array([[2 * j + 1 + 1.0, j + 0.5], [j + 0.5, j]])
    f = roots_frequencies_hz(m, np.diag([1000.0, 1000.0]))
    from scaralab.vibration.pose_maps import pose_frequencies_hz

    assert np.allclose(pose_frequencies_hz(Scara.paper(), 0.0), f, rtol=1e-12)
    assert f[0] == pytest.approx(2.9388, abs=1e-4) and f[1] == pytest.approx(19.5745, abs=1e-4)


def test_4dof_tends_to_2dof_as_gains_and_motor_inertia_grow():
    from scaralab.models.eigen import eigh_batched, mac

    q2 = 0.8
    s2 = fj.flexible_joint_system(LOADED, ModelOptions(q2=q2))
    lam2, phi2 = eigh_batched(s2.stiffness_matrix, s2.mass_matrix)
    errors = []
    for scale in (1.0, 1e2, 1e4, 1e6):
        d = LOADED.drives
        robot = dataclasses.replace(
            LOADED,
            drives=Drives(
                rotor_inertia=tuple(scale * j for j in d.rotor_inertia),
                gear_ratio=d.gear_ratio,
                kp=tuple(scale * k for k in d.kp),
                kd=tuple(scale * k for k in d.kd),
            ),
        )
        s4 = fj.flexible_joint_4dof_system(robot, ModelOptions(q2=q2))
        lam4, phi4 = eigh_batched(s4.stiffness_matrix, s4.mass_matrix)
        # the two link modes: most of their kinetic energy (mass-normalised: phi^T M phi = 1) in the links
        link_energy = np.einsum("ij,ik,kj->j", phi4[:2], s4.mass_matrix[:2, :2], phi4[:2])
        pick = np.sort(np.argsort(link_energy)[-2:])
        assert np.all(np.diag(mac(phi2, phi4[:2, pick])) > 0.99)
        errors.append(np.abs(np.sqrt(lam4[pick] / lam2) - 1).max())
    assert errors[-1] < 1e-5
    assert all(b < a for a, b in zip(errors, errors[1:]))


def test_4dof_servo_gain_alone_holds_the_motors():
    # kp -> infinity with the rotor inertia unchanged: the two lowest modes become the 2-DOF ones.
    s2 = fj.flexible_joint_system(LOADED, ModelOptions(q2=1.7))
    f2 = np.sqrt(np.linalg.eigvals(np.linalg.solve(s2.mass_matrix, s2.stiffness_matrix)).real)
    robot = dataclasses.replace(LOADED, drives=Drives(kp=(1e12, 1e12), kd=(0.0, 0.0)))
    s4 = fj.flexible_joint_4dof_system(robot, ModelOptions(q2=1.7))
    from scipy.linalg import eigh

    f4 = np.sqrt(eigh(s4.stiffness_matrix, s4.mass_matrix, eigvals_only=True))
    assert np.allclose(f4[:2], np.sort(f2), rtol=1e-6)


def test_4dof_without_servo_has_a_rigid_body_mode():
    robot = dataclasses.replace(Scara.paper(), drives=Drives(kp=(0.0, 0.0), kd=(0.0, 0.0)))
    s4 = fj.flexible_joint_4dof_system(robot, ModelOptions(q2=0.5))
    from scipy.linalg import eigh

    lam = eigh(s4.stiffness_matrix, s4.mass_matrix, eigvals_only=True)
    assert abs(lam[0]) < 1e-9 * lam[-1] and abs(lam[1]) < 1e-9 * lam[-1]


@pytest.mark.parametrize("q1, q2", [(0.0, 0.5), (1.2, -2.0), (-2.5, 3.0)])
def test_tip_matrix_is_the_jacobian_by_finite_differences(q1, q2):
    s = fj.flexible_joint_4dof_system(LOADED, ModelOptions(q1=q1, q2=q2))
    h = 1e-6
    cols = []
    for dq in ((h, 0.0), (0.0, h)):
        xp = np.array(kinematics.forward(LOADED, q1 + dq[0], q2 + dq[1]))
        xm = np.array(kinematics.forward(LOADED, q1 - dq[0], q2 - dq[1]))
        cols.append((xp - xm) / (2 * h))
    assert np.allclose(s.tip_matrix[:, :2], np.array(cols).T, atol=1e-8)


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda r: dataclasses.replace(r, joints=Joints((0.0, 1000.0))), "joints.stiffness[0]"),
        (lambda r: dataclasses.replace(r, joints=Joints((1000.0, -5.0))), "joints.stiffness[1]"),
        (lambda r: dataclasses.replace(r, joints=Joints((1000.0, 1000.0), (-1.0, 0.0))), "joints.damping[0]"),
        (lambda r: r.replace_path("link1.inertia_zz", -0.1), "link1.inertia_zz"),
        (lambda r: r.replace_path("payload.inertia_zz", -1e-3), "payload.inertia_zz"),
        (lambda r: r.replace_path("tool.inertia_zz", -1e-3), "tool.inertia_zz"),
        (lambda r: r.replace_path("payload.offset", 1.5), "payload.offset"),
        (lambda r: r.replace_path("payload.offset", -0.1), "payload.offset"),
        (lambda r: r.replace_path("drives.rotor_inertia", (0.0, 1e-4)), "drives.rotor_inertia[0]"),
        (lambda r: r.replace_path("drives.kp", (-1.0, 1.0)), "drives.kp[0]"),
    ],
)
def test_bad_parameters_rejected_naming_the_field(change, field):
    with pytest.raises(ConfigError) as exc:
        change(Scara.paper())
    assert str(exc.value).startswith(field) and "\n" not in str(exc.value)


def test_massless_link_inertia_rejected_by_the_model():
    robot = Scara(link2=Link(1.0, 1.0, 0.0, ((0, 0, 0), (0, 0, 0), (0, 0, 0)), "link2"))
    for model in ("flexible-joint", "flexible-joint-4dof"):
        with pytest.raises(ConfigError, match=r"^link2: inertia about its joint must be > 0"):
            build_system(robot, model, ModelOptions())


@pytest.mark.parametrize("opts", [ModelOptions(q2=float("nan")), ModelOptions(q1=float("inf"))])
def test_non_finite_pose_rejected(opts):
    with pytest.raises(ConfigError, match="must be finite"):
        build_system(Scara.paper(), "flexible-joint", opts)


def test_systems_are_valid_linear_systems():
    # the LinearSystem contract accepts them (SPD M, PSD K and C); an indefinite K would be refused
    s = fj.flexible_joint_4dof_system(LOADED, ModelOptions(q2=2.0))
    assert np.linalg.eigvalsh(s.stiffness_matrix).min() > 0 and np.linalg.eigvalsh(s.damping_matrix).min() >= 0
    with pytest.raises(InvalidSystemError):
        dataclasses.replace(s, stiffness_matrix=-s.stiffness_matrix)


@pytest.mark.parametrize("model", ["flexible-joint", "flexible-joint-4dof"])
def test_shared_analyses_work_unchanged_on_the_flexible_systems(model):
    # The analyses of the vibration issue take these systems as they are (the LinearSystem contract).
    from scaralab.vibration.frf import frequency_response
    from scaralab.models.linear_system import rayleigh_damping
    from scaralab.models.loads import generalized_force
    from scaralab.vibration.modal import modal_analysis
    from scaralab.vibration.pose_maps import pose_frequencies_hz
    from scaralab.vibration.random_vibration import random_response, white_noise
    from scaralab.vibration.resonance import resonance_check
    from scaralab.vibration.time_response import free_response, reference_response
    from scaralab.vibration.sweeps import parameter_sweep
    from scaralab.vibration.tip_response import tip_compliance

    opts = ModelOptions(q1=0.3, q2=1.2)
    system = build_system(LOADED, model, opts)
    modal = modal_analysis(system)
    assert np.allclose(modal.freq_hz, pose_frequencies_hz(LOADED, 1.2, model), rtol=1e-10)
    assert modal.orthogonality_mass < 1e-10 and modal.tip_shapes.shape == (2, system.n)
    # a tool-point force: Q = J^T F; the FRF at 0 Hz is the static tip compliance times F
    force = np.array([1.0, -0.5])
    q = generalized_force(system, force)
    assert np.allclose(q, system.tip_matrix.T @ force)
    fr = frequency_response(system, [0.0, 2 * np.pi * 3.0], q)
    assert np.allclose(fr.tip[0].real, tip_compliance(system).compliance @ force, rtol=1e-10)
    # time response: closed form against solve_ivp
    t = np.linspace(0.0, 0.5, 51)
    q0 = np.full(system.n, 1e-3)
    closed = free_response(system, t, q0=q0)
    ref = reference_response(system, t, q0=q0)
    assert np.abs(closed.q - ref.q).max() < 1e-8 * np.abs(q0).max() * 10
    # random vibration of the damped system: white-noise RMS equals the Lyapunov result
    damped = rayleigh_damping(system, 0.5, 1e-3)
    rnd = random_response(damped, white_noise(1.0), q)
    assert np.allclose(rnd.rms, rnd.lyapunov_rms, rtol=2e-2)
    # resonance check and a parameter sweep over payload mass
    # a damped system is checked at its oscillatory poles |lambda| / 2 pi
    osc = np.array([k == "oscillatory" for k in modal.pole_kinds])
    f1 = (np.abs(modal.pole_values[osc]) / (2 * np.pi))[0] if system.is_damped else modal.freq_hz[0]
    res = resonance_check(system, [f1], harmonics=2)
    assert res.margin.shape == (res.natural_hz.size, 1, 2) and abs(res.margin[0, 0, 0]) < 1e-12  # excited at f1
    sweep = parameter_sweep(LOADED, "payload.mass", [0.0, 1.0, 2.0], model, opts)
    assert np.all(np.diff(sweep.natural_frequencies[:, 0]) < 0)


@pytest.mark.parametrize("servo", [True, False])
def test_servo_simulation_linearisation_equals_the_4dof_model(servo):
    # scaralab.control.plant (control issue) builds the same 4-DOF linearisation for its designs; keep them equal.
    from scaralab.control.plant import linearised_servo_system

    robot = LOADED if servo else dataclasses.replace(LOADED, drives=Drives(kp=(0.0, 0.0), kd=(0.0, 0.0)))
    theirs = linearised_servo_system(LOADED, 0.4, 1.9, servo=servo)
    ours = fj.flexible_joint_4dof_system(robot, ModelOptions(q1=0.4, q2=1.9))
    for name in ("mass_matrix", "stiffness_matrix", "damping_matrix", "tip_matrix"):
        assert np.allclose(getattr(theirs, name), getattr(ours, name), rtol=1e-14, atol=0), name


def test_flexible_systems_carry_the_arm_drawing_contract():
    # plotting.vibration.arm_points must reproduce forward kinematics at the pose, and a
    # motor coordinate must not move the links (docs/models.md, drawing contract).
    import numpy as np

    from scaralab.kinematics import closed_form as kinematics
    from scaralab.models.registry import ModelOptions, build_system
    from scaralab.plotting.vibration import arm_points
    from scaralab.robot import Scara

    robot = Scara.paper()
    for model, n in (("flexible-joint", 2), ("flexible-joint-4dof", 4)):
        s = build_system(robot, model, ModelOptions(q1=0.3, q2=1.1))
        pts = arm_points(s, np.zeros(n))
        np.testing.assert_allclose(pts[-1], np.array(kinematics.forward(robot, 0.3, 1.1)), atol=1e-14)
        if n == 4:
            np.testing.assert_allclose(arm_points(s, [0, 0, 0.5, 0.5]), pts, atol=1e-15)
