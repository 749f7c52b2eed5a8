"""The catalogue-based drive-sizing rule: profiles, torques against hand calculations, the choice, errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from scaralab.catalogue import load_catalogue
from scaralab.catalogue.parts import Catalogue, find_motor, find_reducer
from scaralab.errors import ConfigError
from scaralab.models import drive_selection as ds
from scaralab.models.drive_selection import CONSTRAINTS, GEAR_EFFICIENCY, select_drives
from scaralab.models.sizing_motion import (
    TARGET_ACCELERATION_RANGE_RAD_S2,
    TARGET_SPEED_RANGE_RAD_S,
    SizingTarget,
    default_target,
    joint_torques,
    ptp_profile,
    sizing_motion,
)
from scaralab.models.rigid_arm import mass_matrix
from scaralab.robot import Payload, load_preset

#: relative rounding of the closed-form profiles: a few eps times the ratio of the largest intermediate
#: (v T / Tj, ~1e2 rad/s) to the result (~1 rad/s^2 .. 1e2): 1e-10 leaves orders of magnitude of room
REL = 1e-10


def _hand_link2(robot):
    """J2' (inertia of link 2 and its tip bodies about joint 2) and s (first moment), from the raw parameters."""
    l2, b = robot.link2, robot.link2.length
    mq, mt, mp, e = robot.quill.mass, robot.tool.mass, robot.payload.mass, robot.payload.offset
    j2 = (
        l2.inertia_zz
        + l2.mass * l2.com**2
        + robot.quill.inertia_zz
        + robot.tool.inertia_zz
        + robot.payload.inertia_zz
        + (mq + mt) * b**2
        + mp * (b + e) ** 2
    )
    s = l2.mass * l2.com + (mq + mt) * b + mp * (b + e)
    return j2, s


# -- the profile -------------------------------------------------------------------------------------------


def test_trapezoid_profile_reaches_the_distance_within_the_limits_and_joints_finish_together():
    t, q, dq, ddq, total = ptp_profile([1.0, -0.2], [2.0, 3.0], [10.0, 40.0], 0.0)
    # joint 1 is the slower: D/v + v/a = 0.5 + 0.2
    assert total == pytest.approx(0.7, rel=REL)
    np.testing.assert_allclose(q[:, -1], [1.0, -0.2], rtol=REL, atol=1e-12)
    assert np.abs(dq[0]).max() == pytest.approx(2.0, rel=REL)
    assert np.abs(ddq).max(axis=1) == pytest.approx([10.0, 40.0], rel=REL)
    # joint 2 is stretched to the same duration: it cruises below its limit
    assert np.abs(dq[1]).max() < 3.0
    np.testing.assert_allclose(dq[:, -1], 0.0, atol=1e-12)


def test_jerk_limited_profile_keeps_the_peak_acceleration_and_bounds_the_jerk():
    tj = 0.02
    t, q, dq, ddq, total = ptp_profile([1.0], [2.0], [10.0], tj)
    assert total == pytest.approx(0.7 + tj, rel=REL)
    assert q[0, -1] == pytest.approx(1.0, rel=REL)
    assert np.abs(ddq).max() == pytest.approx(10.0, rel=REL)
    jerk = np.diff(ddq[0]) / np.diff(t)
    # piecewise-linear acceleration sampled at its breakpoints: the finite differences are the exact slopes
    assert np.abs(jerk).max() == pytest.approx(10.0 / tj, rel=1e-8)
    # velocity = d position/dt: the trapezoidal rule on a C1 velocity, error O(dt^2 * jerk) = 2.5e-7 * 500
    np.testing.assert_allclose(
        np.concatenate([[0.0], np.cumsum(0.5 * (dq[0, 1:] + dq[0, :-1]) * np.diff(t))]), q[0], atol=2e-4
    )


def test_sizing_target_refuses_bad_values_naming_them():
    with pytest.raises(ConfigError, match=r"target\.speed\[1\]"):
        SizingTarget(speed=(1.0, -1.0), acceleration=(1.0, 1.0))
    with pytest.raises(ConfigError, match=r"target\.acceleration\[0\]"):
        SizingTarget(speed=(1.0, 1.0), acceleration=(math.nan, 1.0))
    # bounded so that the sampled moves stay short and finite (a speed of 1e-300 rad/s would last for ever)
    lo, hi = TARGET_SPEED_RANGE_RAD_S
    for bad in (0.5 * lo, 2.0 * hi):
        with pytest.raises(ConfigError, match=r"^target\.speed\[0\]: must be in \[0\.1, 200\] rad/s"):
            SizingTarget(speed=(bad, 1.0), acceleration=(1.0, 1.0))
    lo, hi = TARGET_ACCELERATION_RANGE_RAD_S2
    for bad in (0.5 * lo, 2.0 * hi):
        with pytest.raises(ConfigError, match=r"^target\.acceleration\[1\]: must be in \[0\.1, 100000\] rad/s\^2"):
            SizingTarget(speed=(1.0, 1.0), acceleration=(1.0, bad))
    assert SizingTarget(speed=TARGET_SPEED_RANGE_RAD_S, acceleration=TARGET_ACCELERATION_RANGE_RAD_S2).speed[1] == 200.0
    with pytest.raises(ConfigError, match=r"target\.jerk_time_s"):
        SizingTarget(speed=(1.0, 1.0), acceleration=(1.0, 1.0), jerk_time_s=-0.1)


# -- torques against hand calculations ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["scara-400", "scara-600", "scara-800"])
def test_joint2_coupling_torque_on_a_joint1_move_matches_the_hand_calculation(name):
    """J1 alone on the stretched arm (q2 = 0): tau2 = (I2' + m2 a c2 cos q2 ...) q1'' + m2 a c2 sin q2 q1'^2.

    With the quill, tool and payload lumped at the wrist, I2' + a s cos q2 multiplies q1'' and a s sin q2
    multiplies q1'^2; at q2 = 0 the velocity term vanishes and the peak is (I2' + a s) times the plateau
    acceleration (the jerk ramp, 0.02 s, is shorter than the acceleration phase, so the plateau is reached).
    """
    robot = load_preset(name)
    target = default_target(robot)
    j2, s = _hand_link2(robot)
    a = robot.link1.length
    hand = (j2 + a * s) * target.acceleration[0]
    motion = sizing_motion(robot, target)
    k = motion.names.index("joint 1 alone, stretched arm")
    assert np.abs(motion.tau[k][:, 1]).max() == pytest.approx(hand, rel=REL)
    assert np.abs(motion.coupling[k]).max() == pytest.approx(hand, rel=REL)
    # the rule's announced coupling torque is this worst case (the standard cycle's is smaller)
    assert select_drives(robot, target, require_reducer_ratings=False).joints[1].coupling_torque == pytest.approx(
        hand, rel=REL
    )


def test_coupling_torque_with_the_velocity_term_matches_the_hand_calculation():
    """At q2 = 60 deg the centripetal part a s sin(q2) q1'^2 adds; checked where q1'' = a and q1' = v - a Tj / 2."""
    robot = load_preset("scara-600")
    j2, s = _hand_link2(robot)
    a_len = robot.link1.length
    acc, v, tj, q2 = 80.0, 6.0, 0.02, math.radians(60.0)
    t, p, w, al, _ = ptp_profile([1.5], [v], [acc], tj)
    n = t.size
    q = np.column_stack([p[0], np.full(n, q2)])
    dq = np.column_stack([w[0], np.zeros(n)])
    ddq = np.column_stack([al[0], np.zeros(n)])
    tau, coupling = joint_torques(robot, q, dq, ddq)
    ta = v / acc  # end of the plateau of the smoothed profile: q1'' = acc, q1' = v - acc tj / 2
    i = int(np.argmin(np.abs(t - ta)))
    assert t[i] == pytest.approx(ta, abs=1e-15)
    hand = (j2 + a_len * s * math.cos(q2)) * acc + a_len * s * math.sin(q2) * (v - 0.5 * acc * tj) ** 2
    assert tau[i, 1] == pytest.approx(hand, rel=REL)
    assert coupling[i] == pytest.approx(hand, rel=REL)  # joint 2 does not move: its torque is all coupling


def test_joint2_does_not_move_on_the_standard_cycle_yet_carries_torque():
    motion = sizing_motion(load_preset("scara-600"))
    assert motion.q_start[1] == pytest.approx(motion.q_end[1], abs=1e-12)  # symmetric about the x axis
    assert np.abs(motion.tau[0][:, 1]).max() > 10.0


@settings(max_examples=25, deadline=None)
@given(mass=st.floats(0.0, 10.0), offset=st.floats(0.0, 0.1))
def test_required_torques_scale_with_the_payload_as_the_lumped_inertia_says(mass, offset):
    """The motion does not depend on the payload; M is affine in its mass: on J1 alone at q2 = 0 the peaks grow
    by m (a + b + e)^2 q1'' (joint 1) and m (b + e)(a + b + e) q1'' (joint 2); every sample is affine in m."""
    base = load_preset("scara-400")
    target = default_target(base)

    def with_payload(m):
        return dataclasses.replace(base, payload=Payload(mass=m, inertia_zz=base.payload.inertia_zz, offset=offset))

    m0, m1, mx = (sizing_motion(with_payload(m), target) for m in (0.0, 1.0, mass))
    a, b = base.link1.length, base.link2.length
    k = m0.names.index("joint 1 alone, stretched arm")
    acc = target.acceleration[0]
    scale = np.abs(m1.tau[k]).max()  # N m, the size of the torques the rounding is relative to
    assert np.abs(mx.tau[k][:, 0]).max() == pytest.approx(
        np.abs(m0.tau[k][:, 0]).max() + mass * (a + b + offset) ** 2 * acc, rel=REL, abs=REL * scale
    )
    assert np.abs(mx.coupling[k]).max() == pytest.approx(
        np.abs(m0.coupling[k]).max() + mass * (b + offset) * (a + b + offset) * acc, rel=REL, abs=REL * scale
    )
    for t0, t1, tx in zip(m0.tau, m1.tau, mx.tau):
        np.testing.assert_allclose(tx, t0 + mass * (t1 - t0), rtol=0, atol=REL * scale * (1 + mass))


# -- the choice --------------------------------------------------------------------------------------------


def _brute_force(robot, target, catalogue):
    """Every motor x rated reducer evaluated one by one with loops: the smallest feasible by the stated key."""
    motion = sizing_motion(robot, target)
    cyc = [i for i, c in enumerate(motion.in_cycle) if c]
    m0 = mass_matrix(robot, 0.0)
    load = (m0[0, 0], m0[1, 1])
    out = []
    for j in range(2):
        best = None
        for mo in catalogue.motors:
            for re in catalogue.reducers:
                if re.rated_torque is None or re.peak_torque is None:
                    continue
                n = re.ratio
                jm = mo.rotor_inertia + (re.input_inertia or 0.0)
                peak = max(
                    np.abs(tau[:, j] / GEAR_EFFICIENCY + n * n * jm * ddq[:, j]).max()
                    for tau, ddq in zip(motion.tau, motion.ddq)
                )
                sq = sum(
                    np.trapezoid(
                        ((motion.tau[i][:, j] / GEAR_EFFICIENCY + n * n * jm * motion.ddq[i][:, j]) / n) ** 2,
                        motion.t[i],
                    )
                    for i in cyc
                )
                rms = math.sqrt(sq / motion.cycle_time_s)
                tpeak = max(np.abs(tau[:, j]).max() for tau in motion.tau)
                cube = sum(np.trapezoid(np.abs(motion.tau[i][:, j]) ** 3, motion.t[i]) for i in cyc)
                average = (cube / motion.cycle_time_s) ** (1 / 3)
                speed = target.speed[j] * n
                ok = (
                    mo.peak_torque * n >= peak
                    and rms <= mo.rated_torque
                    and speed <= mo.max_speed
                    and (re.max_input_speed is None or speed <= re.max_input_speed)
                    and tpeak <= re.peak_torque
                    and average <= re.rated_torque
                )
                if ok:
                    key = (mo.rated_power, re.peak_torque, re.size, load[j] / (n * n * jm), mo.name, re.name)
                    best = key if best is None or key < best else best
        out.append(best)
    return out


@pytest.mark.parametrize("name", ["scara-400", "scara-600"])
def test_the_choice_is_the_smallest_feasible_pair_by_brute_force(name):
    robot = load_preset(name)
    target = default_target(robot)
    sel = select_drives(robot, target)
    expect = _brute_force(robot, target, load_catalogue())
    assert [(c.motor, c.reducer) for c in sel.joints] == [(k[4], k[5]) for k in expect]
    for c in sel.joints:
        assert all(c.available[k] >= c.required[k] for k in CONSTRAINTS)
        assert c.binding == min(c.margins, key=c.margins.get)
        assert c.margins[c.binding] >= 0.0
    # a smaller target never asks for a larger motor
    slow = SizingTarget(speed=target.speed, acceleration=tuple(0.5 * a for a in target.acceleration))
    small = select_drives(robot, slow)
    cat = {m.name: m for m in load_catalogue().motors}
    for c0, c1 in zip(sel.joints, small.joints):
        assert cat[c1.motor].rated_power <= cat[c0.motor].rated_power


def test_the_result_carries_drives_an_explanation_and_the_skipped_parts():
    robot = load_preset("scara-600")
    sel = select_drives(robot)
    d = sel.drives
    assert d.gear_ratio == tuple(c.ratio for c in sel.joints)
    assert d.motor.peak_torque == tuple(find_motor(c.motor).peak_torque for c in sel.joints)
    assert d.rotor_inertia == pytest.approx([c.rotor_inertia for c in sel.joints])
    assert all(name.startswith("CHA") for name in sel.skipped)  # the CHA entries publish no torque rating
    text = sel.explanation
    for c in sel.joints:
        assert c.motor in text and c.reducer in text
    assert "drive_selection" in text
    data = sel.to_dict()
    assert data["joints"][1]["coupling_torque_nm"] == pytest.approx(sel.joints[1].coupling_torque)
    assert "Default target" in data["rule"]


def test_strain_wave_gears_without_ratings_give_their_stiffness_curve_when_allowed():
    full = load_catalogue()
    cha = find_reducer("CHA-32A-50")
    cat = Catalogue(motors=full.motors, reducers=(cha,), screws=full.screws)
    sel = select_drives(load_preset("scara-400"), catalogue=cat, require_reducer_ratings=False)
    red = sel.drives.reducer
    assert red.k1 == (cha.k1, cha.k1) and red.t2 == (cha.t2, cha.t2)
    assert red.rated_torque is None  # no rating to carry
    assert math.isinf(sel.joints[0].margins["reducer repeated peak torque"])


def test_a_single_stiffness_joins_a_curve_as_a_flat_curve():
    red = ds._reducer_of((find_reducer("CHA-32A-100"), find_reducer("TP010-MF-10")))
    k = find_reducer("TP010-MF-10").stiffness
    assert red.k1 == (67000.0, k) and red.k3 == (120000.0, k)
    # the flat curve is the linear spring: the same torque at any torsion
    np.testing.assert_allclose(red.spring_torque(np.array([[0.0, 0.01], [0.0, -0.003]]))[:, 1], [0.01 * k, -0.003 * k])


def test_a_target_beyond_the_catalogue_names_the_parameter_and_the_largest_torque():
    robot = load_preset("scara-600")
    base = default_target(robot)
    with pytest.raises(ConfigError, match=r"^target\.acceleration\[0\]: .*largest peak torque available is") as err:
        select_drives(
            robot, SizingTarget(speed=base.speed, acceleration=(50 * base.acceleration[0], base.acceleration[1]))
        )
    assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match=r"^target\.speed\[1\]: .*fastest"):
        select_drives(robot, SizingTarget(speed=(base.speed[0], 200.0), acceleration=base.acceleration))
    with pytest.raises(ConfigError, match=r"^payload_kg"):
        select_drives(robot, payload_kg=-1.0)
