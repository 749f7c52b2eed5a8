"""MJCF export: every model of every preset loads in MuJoCo and carries the robot's parameters."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from scaralab.errors import ConfigError
from scaralab.verify.mjcf import (
    _MJCF_MODELS,
    _TOKEN_MASS,
    layout,
    load_model,
    _representable_inertia,
    robot_to_mjcf,
    write_mjcf,
)
from scaralab.models.registry import ModelOptions
from scaralab.robot import Joints, Link, Payload, Quill, Scara, Tool


def _loaded() -> Scara:
    """Table 1 with a quill, a tool, an offset payload, damping and a tilted inertia tensor."""
    r = Scara.paper()
    tilted = ((0.05, 0.0, 0.01), (0.0, 0.04, 0.0), (0.01, 0.0, 0.083))
    return dataclasses.replace(
        r,
        link2=Link(1.2, 0.8, 0.3, tilted, "link2"),
        quill=Quill(0.2, 0.4, 5e-4),
        tool=Tool(0.3, 1e-3),
        payload=Payload(0.5, 2e-3, 0.1),
        joints=Joints((2000.0, 800.0), (3.0, 1.0)),
    )


PRESETS = {"paper": Scara.paper(), "loaded": _loaded()}


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("model", _MJCF_MODELS)
def test_every_model_of_every_preset_loads_from_file(tmp_path, preset, model):
    path = write_mjcf(PRESETS[preset], tmp_path / f"{model}.xml", model, ModelOptions(q1=0.3, q2=1.1))
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.nq == len(layout(model).joints)
    assert [m.joint(i).name for i in range(m.njnt)] == list(layout(model).joints)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool") >= 0
    assert not list(tmp_path.glob("*.tmp"))  # the atomic write leaves no temporary file


def test_link_parameters_are_carried_exactly():
    r = _loaded()
    m = load_model(r, "rigid")
    for name, lk in (("link1", r.link1), ("link2", r.link2)):
        b = _body(m, name)
        assert m.body_mass[b] == lk.mass
        # MuJoCo stores the inertia in its principal frame: rotate back and compare the full tensor
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.body_iquat[b])
        rot = rot.reshape(3, 3)
        tensor = rot @ np.diag(m.body_inertia[b]) @ rot.T
        # equal up to the token (<= 2e-12 kg m^2, on Table 1's zero moment about the link's long axis) ...
        np.testing.assert_allclose(tensor, np.asarray(lk.inertia), rtol=0, atol=2.1e-12)
        # ... and I_zz, the only moment the horizontal arm feels, to round-off
        assert abs(tensor[2, 2] - lk.inertia_zz) <= 1e-15
        np.testing.assert_allclose(m.body_ipos[b], [lk.com, 0, 0], atol=1e-15)
    assert m.body_mass[_body(m, "payload")] == r.payload.mass
    np.testing.assert_allclose(m.body_pos[_body(m, "payload")], [r.payload.offset, 0, 0])
    np.testing.assert_allclose(m.opt.gravity, [0, 0, -r.gravity])
    np.testing.assert_array_equal(m.jnt_axis[:2], [[0, 0, 1], [0, 0, 1]])
    assert m.jnt_type[2] == mujoco.mjtJoint.mjJNT_SLIDE
    np.testing.assert_allclose(m.jnt_range[2], [-r.quill.stroke, 0.0])


def test_flexible_joint_springs_damping_and_pose():
    r = _loaded()
    m = load_model(r, "flexible-joint", ModelOptions(q1=0.3, q2=1.1))
    np.testing.assert_array_equal(m.jnt_stiffness, r.joints.stiffness)
    np.testing.assert_array_equal(m.dof_damping, r.joints.damping)
    np.testing.assert_array_equal(m.qpos_spring, [0.3, 1.1])  # radians, not MuJoCo's default degrees
    np.testing.assert_array_equal(m.key_qpos[0], [0.3, 1.1])
    assert m.nv == 2  # Z and wrist braked: the tip bodies are welded to link 2


def test_two_inertia_drives_as_rotors_tendons_and_servo_springs():
    r = _loaded()
    m = load_model(r, "flexible-joint-4dof", ModelOptions(q1=0.3, q2=1.1))
    assert m.nv == 4 and m.ntendon == 2
    np.testing.assert_array_equal(m.jnt_stiffness, [0.0, 0.0, *r.drives.kp])  # PD servo on the motors
    np.testing.assert_array_equal(m.dof_damping, [0.0, 0.0, *r.drives.kd])
    np.testing.assert_array_equal(m.tendon_stiffness, r.joints.stiffness)  # the gear springs link - motor
    np.testing.assert_array_equal(m.tendon_damping, r.joints.damping)
    np.testing.assert_array_equal(m.qpos_spring[2:], [0.3, 1.1])
    for i in range(2):
        b = _body(m, f"motor{i + 1}")
        assert m.body_inertia[b].max() == pytest.approx(r.drives.reflected_inertia[i], rel=1e-15)
        np.testing.assert_array_equal(m.body_ipos[b], [0, 0, 0])  # on its axis: its mass enters nothing


def test_token_regularisation_of_table1_tensor_leaves_izz_exact():
    # Table 1: [0.083 0 0; 0 0 0; 0 0 0.083] has a zero principal moment, which MuJoCo refuses
    t = _representable_inertia("link1.inertia", [[0.083, 0, 0], [0, 0, 0], [0, 0, 0.083]])
    assert t[2, 2] == 0.083 and t[0, 0] == 0.083
    assert 0 < t[1, 1] <= 2e-12  # the token, 1e-12 kg m^2
    with pytest.raises(ValueError, match="positive eigenvalues"):
        mujoco.MjModel.from_xml_string(
            '<mujoco><compiler inertiafromgeom="false"/><worldbody><body><joint axis="0 0 1"/>'
            '<inertial pos="0.5 0 0" mass="1" fullinertia="0.083 0 0.083 0 0 0"/></body></worldbody></mujoco>'
        )


def test_massless_quill_and_tool_get_the_token_mass_only_in_the_rigid_model():
    m = load_model(Scara.paper(), "rigid")
    assert m.body_mass[_body(m, "quill")] == _TOKEN_MASS
    assert m.body_mass[_body(m, "tool")] == _TOKEN_MASS
    f = load_model(Scara.paper(), "flexible-joint")
    assert f.body_mass[_body(f, "quill")] == 0.0


def test_config_mujoco_cannot_represent_is_refused_naming_the_field():
    # principal moments (0.04, 0.043 - 5e-11, 0.083): within the robot's 1e-9 relative tolerance of the
    # triangle inequality, but MuJoCo enforces I_a + I_b >= I_c exactly
    bad = ((0.04, 0.0, 0.0), (0.0, 0.043 - 5e-11, 0.0), (0.0, 0.0, 0.083))
    robot = dataclasses.replace(Scara.paper(), link1=Link(1.0, 1.0, 0.5, bad, "link1"))
    for model in ("rigid", "flexible-joint"):
        with pytest.raises(ConfigError, match=r"^link1\.inertia: MuJoCo requires .*I_a \+ I_b >= I_c"):
            robot_to_mjcf(robot, model)


def test_unknown_model_and_bad_timestep_are_refused():
    with pytest.raises(ConfigError, match="^model:"):
        robot_to_mjcf(Scara.paper(), "flexible-joint-8dof")
    with pytest.raises(ConfigError, match="timestep"):
        robot_to_mjcf(Scara.paper(), "rigid", timestep=0.0)


def test_printed_paper_model_has_no_mjcf():
    with pytest.raises(ConfigError, match="^paper_printed:"):
        robot_to_mjcf(Scara.paper(), "paper", ModelOptions(printed=True))


def test_writing_onto_a_directory_is_a_config_error(tmp_path):
    # -o DIR used to end in an IsADirectoryError traceback from os.replace
    with pytest.raises(ConfigError, match="is a directory"):
        write_mjcf(Scara.paper(), tmp_path)
    assert list(tmp_path.iterdir()) == []  # no temporary file left behind


def test_write_into_missing_directory_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match=r"^path .*missing: no such folder"):
        write_mjcf(Scara.paper(), tmp_path / "missing" / "robot.xml")
    assert list(tmp_path.iterdir()) == []


def test_paper_model_is_the_system_of_eqs_13_to_16():
    """Mass matrix of the MJCF at the hanging pose, in absolute angles, equals eq (27) of [1] with M22 corrected.

    Table 1 (m = 1 kg, L = 1 m): M = [[5/4 + 1, 1/2], [1/2, 5/4]] kg m^2 (exact up to round-off, 1e-12).
    """
    m = load_model(Scara.paper(), "paper")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    full = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, full)
    tinv = np.linalg.inv(layout("paper").to_ours)
    np.testing.assert_allclose(tinv.T @ full @ tinv, [[2.25, 0.5], [0.5, 1.25]], atol=1e-12)
    # the free end of link 2 hangs at z = -(L1 + L2)
    np.testing.assert_allclose(d.site_xpos[0], [0, 0, -2.0], atol=1e-15)


def _tensor(p, angles):
    c, s = np.cos(angles), np.sin(angles)
    rx = np.array([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]])
    rz = np.array([[c[1], -s[1], 0], [s[1], c[1], 0], [0, 0, 1]])
    rot = rz @ rx
    return rot @ np.diag(p) @ rot.T


@given(
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
    st.sampled_from([0.0, 0.5, 1.0]),
    st.floats(1e-6, 1e3),
    st.floats(-math.pi, math.pi),
    st.floats(-math.pi, math.pi),
)
def test_representable_inertia_always_loads_and_moves_the_tensor_by_at_most_the_token(u, v, w, scale, ax, az):
    # principal moments satisfying the triangle inequality: a, b, and c in [|a-b|, a+b] (w = 1: a lamina)
    a, b = u, v
    c = abs(a - b) + (a + b - abs(a - b)) * w
    if max(a, b, c) == 0.0:
        a = b = c = 1.0
    tensor = scale * _tensor([a, b, c], np.array([ax, az]))
    reg = _representable_inertia("link1.inertia", tensor)
    token = max(1e-12 * scale * max(a, b, c), 1e-12)
    assert np.abs(reg - tensor).max() <= 3 * token
    fi = " ".join(repr(float(reg[i, j])) for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))
    mujoco.MjModel.from_xml_string(
        '<mujoco><compiler inertiafromgeom="false"/><worldbody><body><joint axis="0 0 1"/>'
        f'<inertial pos="0 0 0" mass="1" fullinertia="{fi}"/></body></worldbody></mujoco>'
    )
