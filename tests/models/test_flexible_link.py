"""The flexible-link models: analytic beams, limits, energy, the reduction, the mass rule.

Sources of the reference values: the clamped-free Euler–Bernoulli beam, 1 + cos(bL) cosh(bL) = 0
(bL = 1.87510, 4.69409; Blevins, *Formulas for natural frequency and mode shape*, table 8-1), and
the clamped beam with a tip point mass M, 1 + cos l cosh l + l R (cos l sinh l - sin l cosh l) = 0 with
R = M / (mu L) (Blevins table 8-8), solved here with scipy's brentq.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import eigh
from scipy.optimize import brentq

from scaralab.errors import ConfigError
from scaralab.models import flexible_link as fl
from scaralab.models.flexible_joint import flexible_joint_4dof_system, flexible_joint_system
from scaralab.models.registry import ModelOptions, build_system
from scaralab.models.rigid_arm import mass_matrix as rigid_mass_matrix
from scaralab.robot import Link, Quill, Scara, Tool, load_preset, load_robot, preset_names
from scaralab.vibration.modal import modal_analysis

# the example user robot (/work/shared/examples/industrial-600.toml), as copied into the tests
INDUSTRIAL = str(Path(__file__).resolve().parents[1] / "data" / "industrial-600.toml")
STIFF = 1.0e8  # N m/rad: "very stiff" joints (compliance 1e-5 of the beams'; stiffer only widens the spectrum)
TOL = 1e-3  # the analytic checks: 0.1 %


def uniform_link(name, mass=1.0, length=1.0, ei=None):
    izz = mass * length**2 / 12.0
    return Link(mass, length, length / 2, ((izz, 0, 0), (0, 0, 0), (0, 0, izz)), name, ei)


def cantilever_roots(ratio: float, count: int = 2) -> list[float]:
    """Roots l of 1 + cos l cosh l + l R (cos l sinh l - sin l cosh l) = 0 (clamped beam, tip mass ratio R)."""

    def f(lam):
        return (
            1
            + math.cos(lam) * math.cosh(lam)
            + lam * ratio * (math.cos(lam) * math.sinh(lam) - math.sin(lam) * math.cosh(lam))
        ) / math.cosh(lam)

    grid = np.linspace(0.05, 12.0, 2000)
    vals = [f(x) for x in grid]
    roots = [brentq(f, grid[i], grid[i + 1], xtol=1e-14) for i in range(len(grid) - 1) if vals[i] * vals[i + 1] < 0]
    return roots[:count]


def beam_omega(lam, ei, mu, length):
    return lam**2 * math.sqrt(ei / (mu * length**4))


def industrial_flexible(ei1=5.0e4, ei2=3.0e4, eiq=2.0e3):
    robot = load_robot(INDUSTRIAL)
    return (
        robot.replace_path("link1.bending_stiffness", ei1)
        .replace_path("link2.bending_stiffness", ei2)
        .replace_path("quill.bending_stiffness", eiq)
    )


def test_clamped_free_beta_l_reproduced():
    assert cantilever_roots(0.0) == pytest.approx([1.87510, 4.69409], abs=1e-5)


@pytest.mark.parametrize("tool_mass", [0.0, 0.5, 3.0])
def test_cantilevered_link2_reproduces_the_beam(tool_mass):
    ei, mu, length = 2.0e3, 1.0, 1.0
    robot = Scara(link2=uniform_link("link2", mu * length, length, ei), tool=Tool(mass=tool_mass)).replace_path(
        "joints.stiffness", (STIFF, STIFF)
    )
    f = modal_analysis(build_system(robot, "flexible-link", ModelOptions(q2=0.7))).natural_frequencies[:2]
    want = [beam_omega(lam, ei, mu, length) for lam in cantilever_roots(tool_mass / (mu * length))]
    assert f == pytest.approx(want, rel=TOL)


@pytest.mark.parametrize("tool_mass", [0.0, 0.8])
def test_cantilevered_link1_reproduces_the_beam(tool_mass):
    # link 2 a short rigid stub with its mass on joint 2 (com = 0), i.e. exactly at the tip of link 1:
    # link 1 is a cantilever carrying that point mass (its 1e-9 kg m^2 rotary inertia is negligible)
    ei, mu, length = 1.0e3, 2.0, 0.8
    m_tip = max(tool_mass, 1e-4)
    stub = Link(m_tip, 1e-3, 0.0, ((1e-9, 0, 0), (0, 0, 0), (0, 0, 1e-9)), "link2")
    robot = Scara(link1=uniform_link("link1", mu * length, length, ei), link2=stub).replace_path(
        "joints.stiffness", (STIFF, 1e2)
    )
    lam = modal_analysis(build_system(robot, "flexible-link", ModelOptions(q2=1.1))).natural_frequencies
    want = [beam_omega(x, ei, mu, length) for x in cantilever_roots(m_tip / (mu * length))]
    # the stub's own joint mode sits far above; the two lowest are the beam's
    assert lam[:2] == pytest.approx(want, rel=TOL)


def test_quill_alone_reproduces_the_cantilever_with_tip_mass():
    ei, stroke, mass, tool = 1.5e3, 0.5, 1.0, 0.3
    mu = mass / stroke
    # rigid links: the joints can be much stiffer (no link modes above the quill's to couple with);
    # 1e10 N m/rad is the top of the robot file's physical range
    robot = Scara(quill=Quill(stroke=stroke, mass=mass, bending_stiffness=ei), tool=Tool(mass=tool)).replace_path(
        "joints.stiffness", (1e10, 1e10)
    )
    for z in (-0.5, -0.3):
        lq = -z
        omega = modal_analysis(build_system(robot, "flexible-link", ModelOptions(q2=0.4, z=z))).natural_frequencies
        lam = cantilever_roots(tool / (mu * lq))
        # the links are rigid and the joints stiff: the lowest four are the quill's, twice (two directions)
        want = [beam_omega(lam[0], ei, mu, lq)] * 2 + [beam_omega(lam[1], ei, mu, lq)] * 2
        assert omega[:4] == pytest.approx(want, rel=TOL)


@pytest.mark.parametrize(
    "model, reference", [("flexible-link", flexible_joint_system), ("flexible-link-4dof", flexible_joint_4dof_system)]
)
@pytest.mark.parametrize("q2", [0.0, 1.2, 2.6])
def test_very_stiff_links_give_the_flexible_joint_frequencies(model, reference, q2):
    robot = industrial_flexible(1e8, 1e8, None)  # 2000-3000 times the plausible values; quill rigid
    opts = ModelOptions(q1=0.3, q2=q2)
    sys = build_system(robot, model, opts)
    ref = reference(robot, opts)
    k = ref.n
    assert modal_analysis(sys).freq_hz[:k] == pytest.approx(modal_analysis(ref).freq_hz, rel=1e-4)


def test_very_stiff_joints_give_the_clamped_frame():
    robot = industrial_flexible().replace_path("joints.stiffness", (1e10, 1e10))
    opts = ModelOptions(q2=0.9, z=-0.2)
    sys = build_system(robot, "flexible-link", opts)
    # the clamped frame: joints locked, only the bending coordinates move
    free = slice(2, sys.n)
    lam = eigh(sys.stiffness_matrix[free, free], sys.mass_matrix[free, free], eigvals_only=True)
    frame = np.sqrt(lam[:6]) / (2 * np.pi)
    assert modal_analysis(sys).freq_hz[:6] == pytest.approx(frame, rel=1e-4)


def test_absent_bending_stiffness_is_the_flexible_joint_model_exactly():
    for robot in (Scara.paper(), load_robot(INDUSTRIAL)):
        for model, ref in (
            ("flexible-link", flexible_joint_system),
            ("flexible-link-4dof", flexible_joint_4dof_system),
        ):
            opts = ModelOptions(q1=0.4, q2=1.0)
            a, b = build_system(robot, model, opts), ref(robot, opts)
            assert a.dof_names == b.dof_names
            for x, y in (
                (a.mass_matrix, b.mass_matrix),
                (a.stiffness_matrix, b.stiffness_matrix),
                (a.damping_matrix, b.damping_matrix),
                (a.tip_matrix, b.tip_matrix),
            ):
                assert np.allclose(x, y, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("q2", [0.0, 0.8, 2.9])
def test_joint_block_of_the_mass_matrix_is_the_rigid_arm(q2):
    # the mass rule keeps mass, com and inertia: with the bending held, M is the rigid-arm M(q2)
    robot = industrial_flexible()
    arm = fl.build_model(robot, "flexible-link", 4, z=-0.1)
    assert np.allclose(arm.mass_matrix(q2)[:2, :2], rigid_mass_matrix(robot, q2), rtol=1e-12, atol=1e-12)


@given(
    mass=st.floats(0.1, 20.0),
    length=st.floats(0.05, 2.0),
    com_frac=st.floats(0.05, 0.95),
    inertia_frac=st.floats(0.0, 1.0),
)
def test_mass_rule_keeps_mass_com_and_inertia(mass, length, com_frac, inertia_frac):
    c = com_frac * length
    m_hi = min(mass, 2 * mass * c / length, 2 * mass * (length - c) / length)
    i_min = mass * c * (length - c) - m_hi * length**2 / 4
    izz = i_min + 1e-6 * mass * length**2 + inertia_frac * mass * length**2
    link = Link(mass, length, c, ((izz, 0, 0), (0, 0, 0), (0, 0, izz)), "link1", 1.0)
    r = fl.link_mass_rule(link)
    assert r.mass == pytest.approx(mass, rel=1e-12)
    assert r.first_moment == pytest.approx(mass * c, rel=1e-12)
    assert r.inertia_about_hub == pytest.approx(izz + mass * c * c, rel=1e-10)
    assert min(r.beam_mass, r.hub_mass, r.tip_mass, r.mid_mass, r.hub_inertia) >= 0 and r.beam_mass > 0


def test_mass_rule_uniform_link_is_a_uniform_beam():
    r = fl.link_mass_rule(uniform_link("link2", 3.0, 0.5, 1.0))
    assert r.beam_mass == pytest.approx(3.0) and r.hub_mass == r.tip_mass == r.mid_mass == r.hub_inertia == 0.0


def test_mass_rule_table1_inertia_below_the_rod_value_uses_a_mid_mass():
    # Table 1 gives 0.083 kg m^2, slightly below m L^2 / 12 = 0.08333: a 10 g mid-length mass
    r = fl.link_mass_rule(dataclasses.replace(Scara.paper().link1, bending_stiffness=1.0))
    assert r.mid_mass == pytest.approx(12 * (1 / 12 - 0.083)) and r.hub_inertia == 0.0


@pytest.mark.parametrize(
    "com, izz, field",
    [(0.0, 0.1, "link1.com"), (1.0, 0.1, "link1.com"), (0.5, 0.0, "link1.inertia_zz"), (0.3, 0.01, "link1.inertia_zz")],
)
def test_mass_rule_refuses_what_it_cannot_represent(com, izz, field):
    link = Link(1.0, 1.0, com, ((izz, 0, 0), (0, 0, 0), (0, 0, izz)), "link1", 1e3)
    with pytest.raises(ConfigError, match=field):
        fl.link_mass_rule(link)
    with pytest.raises(ConfigError, match=field):
        build_system(Scara(link1=link), "flexible-link")


def test_z_range_and_massless_flexible_quill_refused():
    robot = industrial_flexible()
    with pytest.raises(ConfigError, match="^z:"):
        build_system(robot, "flexible-link", ModelOptions(z=-0.3))
    with pytest.raises(ConfigError, match="^z:"):
        build_system(robot, "flexible-link", ModelOptions(z=0.01))
    with pytest.raises(ConfigError, match="quill.mass"):
        build_system(robot.replace_path("quill.mass", 0.0), "flexible-link", ModelOptions(z=-0.1))
    # z = 0: zero free length, a rigid quill (no quill coordinates)
    sys = build_system(robot, "flexible-link", ModelOptions(z=0.0))
    assert not any(nm.startswith("quill") for nm in sys.dof_names)


def test_convergence_rule_reported_frequencies_within_0p1_percent():
    robot = industrial_flexible()
    opts = ModelOptions(q2=math.radians(60), z=-0.12)
    sys = build_system(robot, "flexible-link", opts)
    rec = sys.metadata["convergence"]
    assert rec.converged and rec.change[-1] < fl.CONVERGENCE_TOL
    n_el, nc = sys.metadata["n_elements"], sys.metadata["converged_modes"]
    assert nc == 2 + 4  # joints + link 1, link 2, the quill's two directions
    fine = fl.frequencies_hz(fl.build_model(robot, "flexible-link", 4 * n_el, z=-0.12), opts.q2)[:nc]
    got = modal_analysis(sys).freq_hz[:nc]
    assert got == pytest.approx(fine, rel=1e-3)
    assert rec.cb_modes is not None and rec.reduction_error < fl.CONVERGENCE_TOL
    assert sys.n < fl.build_model(robot, "flexible-link", n_el, z=-0.12).n  # the reduced model
    # the previous mesh did not yet satisfy the rule
    assert rec.change[-2] >= fl.CONVERGENCE_TOL


def test_tip_matrix_includes_bending():
    robot = industrial_flexible()
    opts = ModelOptions(q1=0.2, q2=1.0, z=-0.2)
    sys = build_system(robot, "flexible-link", opts)
    rigid = flexible_joint_system(robot, opts)
    assert np.allclose(sys.tip_matrix[:, :2], rigid.tip_matrix)  # joint columns: the Jacobian
    # a unit deflection of the quill tip across link 2 moves the tool point by 1 m across link 2
    j = sys.dof_names.index("quill_across_tip_w")
    th = opts.q1 + opts.q2
    assert sys.tip_matrix[:, j] == pytest.approx([-math.sin(th), math.cos(th)])
    # static compliance: flexible links and quill make the tool point softer in every direction
    from scaralab.vibration.tip_response import tip_compliance

    g_flex, g_rigid = tip_compliance(sys).compliance, tip_compliance(rigid).compliance
    assert np.all(np.linalg.eigvalsh(g_flex - g_rigid) > 0)


def test_tip_compliance_of_a_cantilevered_quill_is_l3_over_3ei():
    ei, lq = 1.0e3, 0.2
    robot = Scara(quill=Quill(stroke=0.2, mass=0.5, bending_stiffness=ei)).replace_path(
        "joints.stiffness", (1e10, 1e10)
    )
    from scaralab.vibration.tip_response import tip_compliance

    opts = ModelOptions(q1=0.1, q2=0.5, z=-lq)
    g = tip_compliance(build_system(robot, "flexible-link", opts)).compliance
    # in series: the arm on its joints (rigid links) plus the quill, L^3 / 3EI in every direction
    g_arm = tip_compliance(flexible_joint_system(robot, opts)).compliance
    assert np.allclose(g, g_arm + lq**3 / (3 * ei) * np.eye(2), rtol=1e-9, atol=1e-15)


def test_participation_fractions():
    robot = industrial_flexible()
    sys = build_system(robot, "flexible-link-4dof", ModelOptions(q2=1.0, z=-0.2))
    res = fl.flexible_link_modes(sys)
    assert res.participation.shape == (res.natural_frequencies_hz.size, len(fl.PARTICIPATION_NAMES))
    assert np.allclose(res.participation.sum(axis=1), 1.0)
    # quill modes exist and are dominated by the quill
    assert "quill_bending" in res.dominant() and "joint_torsion" in res.dominant()
    # with a flexible-joint robot (no bending data) every mode is joint (and servo) energy
    rigid = fl.flexible_link_modes(build_system(load_robot(INDUSTRIAL), "flexible-link-4dof", ModelOptions(q2=1.0)))
    assert np.allclose(rigid.participation[:, :3], 0.0)
    with pytest.raises(ConfigError, match="model"):
        fl.flexible_link_modes(flexible_joint_system(robot, ModelOptions()))


def test_reduced_model_energy_is_conserved():
    robot = industrial_flexible()
    arm, _ = fl.converged_model(robot, "flexible-link", 0.8, -0.15)
    red = arm.reduce(2)
    m, k = red.mass_matrix(0.8), red.stiffness_matrix
    n = red.n
    rng = np.random.default_rng(3)
    x0 = rng.normal(size=n) * 1e-4
    v0 = rng.normal(size=n) * 1e-2
    minv_k = np.linalg.solve(m, k)

    def rhs(_, y):
        return np.concatenate([y[n:], -minv_k @ y[:n]])

    sol = solve_ivp(
        rhs, (0.0, 0.05), np.concatenate([x0, v0]), method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True
    )
    y = sol.sol(np.linspace(0.0, 0.05, 200))
    energy = 0.5 * np.einsum("it,ij,jt->t", y[n:], m, y[n:]) + 0.5 * np.einsum("it,ij,jt->t", y[:n], k, y[:n])
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-7


def test_reduced_model_converges_to_the_full_model():
    robot = industrial_flexible()
    study = fl.reduction_convergence(robot, "flexible-link", q2=0.6, z=-0.2, modes=(0, 1, 2, 4, 8, 100))
    err = study.relative_error
    assert np.all(err > -1e-7)  # a Rayleigh-Ritz reduction never softens (to round-off)
    assert np.all(np.diff(err, axis=0) <= 1e-7)  # more modes: never worse
    assert err[0].max() > 1e-4  # static (constraint) modes alone are not enough
    assert np.abs(err[-1]).max() < 1e-7  # every interior mode kept: the full model
    assert err[2].max() < 1e-3  # two modes per beam already within 0.1 %
    fig = study.plot()
    assert fig.axes and len(fig.axes[0].lines) == err.shape[1] + 1


def test_reduced_model_interface_for_simulations():
    robot = industrial_flexible()
    arm, _ = fl.converged_model(robot, "flexible-link-4dof", 0.0, -0.2)
    red = arm.reduce(1)
    assert red.n == 4 + 4 * 3  # joints + (tip w, tip slope, 1 mode) per beam direction
    assert red.joint_torque_matrix.shape == (red.n, 2)
    assert np.array_equal(red.joint_torque_matrix[2:4], np.eye(2))  # motor torques on the motor coordinates
    q2 = np.array([0.0, 0.5, 1.5])
    assert red.mass_matrix(q2).shape == (3, red.n, red.n)
    assert red.tip_matrix(0.1, q2).shape == (3, 2, red.n)
    with pytest.raises(ConfigError, match="modes"):
        red.reduce(1)


def test_deformed_arm_figure():
    from matplotlib.figure import Figure

    sys = build_system(industrial_flexible(), "flexible-link", ModelOptions(q2=1.0, z=-0.2))
    res = fl.flexible_link_modes(sys)
    fig = res.plot()
    assert isinstance(fig, Figure) and len([a for a in fig.axes if a.get_visible()]) == res.natural_frequencies_hz.size
    fig2, ax = Figure(), None
    ax = fig2.subplots()
    assert res.plot(ax=ax) is fig2 and len(ax.lines) > 4


def test_robot_file_bending_stiffness_round_trip(tmp_path):
    from scaralab.robot import robot_from_dict, robot_to_dict, save_robot

    robot = industrial_flexible()
    path = tmp_path / "r.toml"
    save_robot(robot, path)
    back = load_robot(path)
    assert back == robot and back.link1.bending_stiffness == 5.0e4 and back.quill.bending_stiffness == 2.0e3
    d = robot_to_dict(Scara.paper())
    assert "bending_stiffness" not in d["link1"] and "bending_stiffness" not in d["quill"]
    for table, field in (("link2", "link2.bending_stiffness"), ("quill", "quill.bending_stiffness")):
        for bad in (0.0, -1.0, float("nan")):
            with pytest.raises(ConfigError, match=field):
                robot_from_dict({table: {"bending_stiffness": bad}})


def test_pose_maps_batch_the_model_and_agree_with_build_system():
    from scaralab.vibration.pose_maps import pose_frequencies_hz
    from scaralab.vibration.tip_response import pose_tip_compliance, tip_compliance

    robot = industrial_flexible()
    q2 = np.radians([20.0, 70.0, 125.0])  # not the reference poses of the shared mesh
    batched = pose_frequencies_hz(robot, q2, "flexible-link")
    arm, rec = fl.pose_model(robot, "flexible-link")
    for i, q in enumerate(q2):
        sys = build_system(robot, "flexible-link", ModelOptions(q2=q))
        nc = sys.metadata["converged_modes"]
        assert batched[i, :nc] == pytest.approx(modal_analysis(sys).freq_hz[:nc], rel=1e-3)
        g = pose_tip_compliance(robot, 0.4, q, "flexible-link").compliance
        assert np.allclose(
            g,
            tip_compliance(build_system(robot, "flexible-link", ModelOptions(q1=0.4, q2=q))).compliance,
            rtol=1e-3,
            atol=1e-12,
        )
    assert rec.converged and rec.cb_modes is not None


def test_mjcf_refuses_the_flexible_link_models():
    from scaralab.verify.mjcf import layout, robot_to_mjcf

    for model in fl.FLEXIBLE_LINK_MODELS:
        with pytest.raises(ConfigError, match="model.*MuJoCo represents bending links only approximately"):
            layout(model)
        with pytest.raises(ConfigError, match="model"):
            robot_to_mjcf(industrial_flexible(), model)


def test_replacing_link_fields_keeps_the_bending_stiffness():
    robot = industrial_flexible()
    assert robot.replace_path("link1.inertia_zz", 0.08).link1.bending_stiffness == 5.0e4
    assert robot.replace_path("quill.mass", 1.0).quill.bending_stiffness == 2.0e3
    assert robot.replace_path("link2.bending_stiffness", None).link2.bending_stiffness is None


def test_pose_maps_take_the_quill_position():
    from scaralab.vibration.pose_maps import pose_frequencies_hz, pose_matrices

    robot = industrial_flexible()
    top, ext = (pose_frequencies_hz(robot, [0.3, 1.3], "flexible-link", z=z) for z in (0.0, -0.2))
    assert ext.shape[1] > top.shape[1]  # the quill's bending coordinates
    assert np.all(ext[:, 0] < top[:, 0])  # a longer quill softens the first mode
    with pytest.raises(ConfigError, match="^z:"):
        pose_matrices(robot, 0.3, "flexible-joint", z=-0.1)


def test_damping_record_names_the_model_terms():
    from scaralab.vibration.damping import damping_of

    robot = industrial_flexible()
    assert damping_of(build_system(robot, "flexible-link-4dof", ModelOptions(q2=1.0))).model_terms == ("drives.kd",)
    damped = robot.replace_path("joints.damping", (5.0, 2.0))
    rec = damping_of(build_system(damped, "flexible-link", ModelOptions(q2=1.0)))
    assert rec.source == "model" and rec.model_terms == ("joints.damping",)


def test_static_tip_compliance_joint_and_link2_in_series():
    # link 2 flexible on a compliant joint 2 (joint 1 stiff, link 1 rigid): across link 2, b^2/k2 + b^3/(3 EI)
    from scaralab.vibration.tip_response import tip_compliance

    ei, k2, b = 4.0e3, 2.0e3, 0.8
    robot = Scara(link2=uniform_link("link2", 1.5, b, ei)).replace_path("joints.stiffness", (1e10, k2))
    q1, q2 = 0.2, 0.9
    g = tip_compliance(build_system(robot, "flexible-link", ModelOptions(q1=q1, q2=q2))).compliance
    n2 = np.array([-math.sin(q1 + q2), math.cos(q1 + q2)])
    e2 = np.array([math.cos(q1 + q2), math.sin(q1 + q2)])
    assert n2 @ g @ n2 == pytest.approx(b**2 / k2 + b**3 / (3 * ei), rel=1e-6)  # joint 1 at 1e10: 4e-7
    assert abs(e2 @ g @ e2) < 1e-10  # inextensible, joint 1 stiff: no give along link 2


def test_static_tip_compliance_of_link1_bending_by_force_and_moment():
    # link 1 flexible, the rest stiff, q2 = 90 deg: a tool force across link 1 bends it by a force (a^3/3EI),
    # one along link 1 by the moment F b at its tip (tool moves b * slope = a b^2/EI), coupled by b a^2/2EI
    from scaralab.vibration.tip_response import tip_compliance

    ei, a, b = 3.0e3, 0.7, 0.5
    robot = Scara(link1=uniform_link("link1", 2.0, a, ei), link2=uniform_link("link2", 1.0, b)).replace_path(
        "joints.stiffness", (1e10, 1e10)
    )
    opts = ModelOptions(q1=0.3, q2=math.pi / 2)
    g = tip_compliance(build_system(robot, "flexible-link", opts)).compliance
    ref = np.array([[a * b**2 / ei, b * a**2 / (2 * ei)], [b * a**2 / (2 * ei), a**3 / (3 * ei)]])
    # in series with the (stiff) joints of the rigid-link arm; ref is in the (along, across link 1) frame
    e1, n1 = np.array([math.cos(0.3), math.sin(0.3)]), np.array([-math.sin(0.3), math.cos(0.3)])
    frame = np.column_stack([e1, n1])
    g_beam = frame.T @ (g - tip_compliance(flexible_joint_system(robot, opts)).compliance) @ frame
    assert np.abs(g_beam) == pytest.approx(np.abs(ref), rel=1e-8, abs=1e-15)


def _free(robot):
    """The servo removed exactly: both motors free (kp = kd = 0), link 2 and the quill bending."""
    robot = robot.replace_path("link2.bending_stiffness", 2.0e4)
    free = dataclasses.replace(
        robot.drives,
        servo="pd",
        kp=(0.0, 0.0),
        kd=(0.0, 0.0),
        position_gain=None,
        velocity_gain=None,
        velocity_integral_time=None,
        current_loop_bandwidth=None,
    )
    return dataclasses.replace(robot, drives=free)


FREE_ROBOTS = {
    "paper": lambda: Scara.paper(),
    "industrial-600": lambda: load_robot(INDUSTRIAL),
    **{name: (lambda name=name: load_preset(name)) for name in preset_names()},
}


@pytest.mark.parametrize("name", sorted(FREE_ROBOTS))
def test_free_arm_mesh_converges_on_its_elastic_modes(name):
    # the unrestrained arm turns freely about both joints: two rigid-body modes at zero frequency up to
    # rounding, whose relative change between meshes measures the CPU's rounding, not the mesh
    robot = _free(FREE_ROBOTS[name]())
    arm = fl.build_model(robot, "flexible-link-4dof", fl.START_ELEMENTS)
    assert fl.rigid_body_modes(arm) == 2, "two free motors: two rigid-body modes"
    rec = fl.converged_elements(robot, "flexible-link-4dof", q2=1.0)
    assert rec.converged and rec.change[-1] < fl.CONVERGENCE_TOL
    n_el, nc = rec.n_elements[-1], rec.n_check
    fine = fl.frequencies_hz(fl.build_model(robot, "flexible-link-4dof", 4 * n_el), np.array([1.0]))[0, :nc]
    kept = rec.frequencies_hz[-1][0]
    # the elastic frequencies are converged (h^4: a 4x finer mesh moves them far less than 0.1 %)
    np.testing.assert_allclose(kept[2:], fine[2:], rtol=1e-3, err_msg="elastic modes of the kept mesh")
    assert np.all(kept[:2] == 0.0), "the rigid-body modes are deflated: zero frequency exactly"
    # the deflated pencil against LAPACK's generalized solver on the kept mesh (Cholesky of M, accurate
    # to eps lambda_max / lambda relative: far below the rule's 1e-4 on the first elastic modes)
    mesh = fl.build_model(robot, "flexible-link-4dof", n_el)
    lam = eigh(mesh.stiffness_matrix, mesh.mass_matrix(1.0), eigvals_only=True)
    rtol = max(1e-9, 10 * mesh.n * np.finfo(float).eps * lam[-1] / lam[2])  # LAPACK's error, in frequency
    assert rtol < 1e-4, "the reference is accurate enough to check the rule's 1e-4"
    np.testing.assert_allclose(kept[2:], np.sqrt(lam[2:nc]) / (2 * math.pi), rtol=rtol, err_msg="against eigh")


def test_relative_change_ignores_rigid_body_rounding():
    # two meshes whose zero-frequency modes came out at different rounding levels (as on two CPUs)
    prev = np.array([[1.0e-6, 2.0e-6, 10.0, 40.0]])
    new = np.array([[3.6e-4, 1.0e-7, 10.0001, 40.0]])
    assert fl.frequency_change(new, prev) > 100.0, "without the rule: noise reads as a 3.6e4 % change"
    assert fl.frequency_change(new, prev, rigid=2) == pytest.approx(1e-5, rel=1e-9)
    assert fl.frequency_change(new[..., :2], prev[..., :2], rigid=2) == 0.0, "nothing elastic to compare"
