"""Tier-1 tests of trajectories: chain rule, paths,
IK joint histories (FK round trip, finite differences), presets and bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.kinematics import closed_form as kin
from scaralab.kinematics import trajectory as tr
from scaralab.errors import ConfigError, JointLimitError, SingularPoseError, UnreachableError
from scaralab.robot import JointLimits, Scara

ROBOT = Scara.paper()


def test_segment_chain_rule_by_finite_differences():
    seg = tr.Segment(tr.Arc((1.0, 0.2), 0.3, 0.4, 2.5, z=-0.01), 0.8, tr.TimeLaw("quintic"))
    t = np.linspace(0.01, 0.79, 50)
    h = 1e-6
    p, v, a = seg.evaluate(t)
    pp, vp, _ = seg.evaluate(t + h)
    pm, vm, _ = seg.evaluate(t - h)
    assert np.allclose((pp - pm) / (2 * h), v, atol=1e-7)
    assert np.allclose((vp - vm) / (2 * h), a, atol=1e-5)


def test_circle_geometry_speed_and_centripetal_acceleration():
    c = tr.circle((1.0, 0.3), 0.4, omega=2.0, duration=math.pi, dt=0.01, phase=0.5)
    r = np.hypot(c.x - 1.0, c.y - 0.3)
    assert np.allclose(r, 0.4, atol=1e-14)
    assert np.allclose(np.hypot(c.vx, c.vy), 0.4 * 2.0, atol=1e-12)  # |v| = r omega
    assert np.allclose(np.hypot(c.ax, c.ay), 0.4 * 4.0, atol=1e-12)  # |a| = r omega^2
    assert c.t[-1] == pytest.approx(math.pi) and c.x[0] == pytest.approx(1.0 + 0.4 * math.cos(0.5))
    # a full turn ends where it started
    assert np.allclose(c.position[-1], c.position[0], atol=1e-12)


def test_fitted_step_times_include_the_endpoint():
    t = tr.fitted_step_times(1.0, 0.3)
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) <= 0.3 + 1e-15) and len(t) == 5
    with pytest.raises(ConfigError, match="dt"):
        tr.fitted_step_times(1.0, 0.0)
    with pytest.raises(ConfigError, match="duration"):
        tr.fitted_step_times(float("nan"), 0.1)


def test_joint_history_round_trip_and_finite_differences():
    tip = tr.circle((1.0, 0.3), 0.4, omega=1.5, duration=2.0, dt=1e-3, law="quintic")
    for branch in kin.BRANCHES:
        j = tr.to_joint(ROBOT, tip, branch)
        x, y = kin.forward(ROBOT, j.q1, j.q2)
        assert np.hypot(x - tip.x, y - tip.y).max() <= 1e-12
        assert np.all(np.sign(j.q2) == (1 if branch == "elbow-down" else -1))
        dt = tip.t[1] - tip.t[0]
        # central differences, O(dt^2) ~ 1e-6 relative
        assert np.allclose(np.gradient(j.q1, dt)[1:-1], j.dq1[1:-1], atol=2e-5)
        assert np.allclose(np.gradient(j.q2, dt)[1:-1], j.dq2[1:-1], atol=2e-5)
        assert np.allclose(np.gradient(j.dq1, dt)[2:-2], j.ddq1[2:-2], atol=5e-4)
        assert np.allclose(np.gradient(j.dq2, dt)[2:-2], j.ddq2[2:-2], atol=5e-4)
        # the paper's absolute convention
        assert np.allclose(j.theta2, j.q1 + j.q2) and np.allclose(j.omega2, j.dq1 + j.dq2)
        assert np.allclose(j.alpha2, j.ddq1 + j.ddq2)
        assert not j.singular.any()


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.2, 1.9),
    st.floats(-math.pi, math.pi),
    st.floats(0.2, 1.9),
    st.floats(-math.pi, math.pi),
    st.sampled_from(tr.TIME_LAWS[1:]),
)
def test_line_joint_round_trip_property(r0, p0, r1, p1, law):
    start = (r0 * math.cos(p0), r0 * math.sin(p0))
    end = (r1 * math.cos(p1), r1 * math.sin(p1))
    tip = tr.point_to_point(start, end, 1.0, law, dt=0.02)
    # a chord of the annulus 0 < r <= 2 may pass near the base axis: skip exactly that case
    if np.hypot(tip.x, tip.y).min() < 1e-3:
        return
    j = tr.to_joint(ROBOT, tip, "elbow-up")
    x, y = kin.forward(ROBOT, j.q1, j.q2)
    assert np.hypot(x - tip.x, y - tip.y).max() <= 1e-9
    vx, vy = kin.tip_velocity(ROBOT, j.q1, j.q2, j.dq1, j.dq2)
    ok = ~j.singular
    assert np.allclose(vx[ok], tip.vx[ok], atol=1e-9) and np.allclose(vy[ok], tip.vy[ok], atol=1e-9)


def test_unreachable_refused_with_time_and_singular_crossing_reported():
    with pytest.raises(UnreachableError, match=r"t = 0\.\d+ s .*a\+b = 2 m"):
        tr.to_joint(ROBOT, tr.line((1.5, 0.0), (2.5, 0.0), 1.0, 0.01))
    # a radial line that ends on the outer boundary: the arm is stretched at the end
    j = tr.to_joint(ROBOT, tr.line((1.5, 0.0), (2.0, 0.0), 1.0, 0.01, "quintic"))
    assert j.singular[-1] and not j.singular[0]
    assert j.to_dict()["singular_times_s"][-1] == pytest.approx(1.0)
    with pytest.raises(SingularPoseError, match="base axis"):
        tr.to_joint(ROBOT, tr.line((-0.5, 0.0), (0.5, 0.0), 1.0, 0.25, "cubic"))
    limited = Scara(limits=JointLimits(q1=(-math.radians(45), math.radians(45))))
    with pytest.raises(JointLimitError, match="limits"):
        tr.to_joint(limited, tr.line((1.0, 0.0), (-1.0, 1.0), 1.0, 0.1))
    with pytest.raises(JointLimitError, match="quill stroke"):
        tr.to_joint(ROBOT, tr.line((1.0, 0.0, 0.0), (1.0, 0.0, -0.5), 1.0, 0.1))


def test_standard_cycle_geometry_and_periodicity():
    c = tr.standard_cycle(duration=1.0, dt=1e-3, cycles=2)
    assert c.z.min() == pytest.approx(-0.025) and c.z.max() == pytest.approx(0.0)
    assert np.ptp(c.y) == pytest.approx(0.300) and np.ptp(c.x) == pytest.approx(0.0, abs=1e-12)
    assert c.duration == pytest.approx(2.0)
    assert np.allclose(c.position[0], c.position[-1]) and np.allclose(c.velocity[-1], 0, atol=1e-12)
    n = len(c.t) // 2
    assert np.allclose(c.position[:n], c.position[n : 2 * n], atol=1e-9)  # periodic
    # corners are rest points: the first sample of each leg (within dt of the corner) has |v| <= a_max dt
    bounds = np.flatnonzero(np.diff(c.segment)) + 1
    dt = c.t[1] - c.t[0]
    a_max = np.abs(c.acceleration).max()
    assert np.abs(c.velocity[bounds]).max() <= a_max * dt
    assert np.abs(c.velocity).max() > 20 * a_max * dt
    j = tr.to_joint(ROBOT, c)
    assert not j.singular.any()
    with pytest.raises(ConfigError, match="dwell"):
        tr.pick_and_place((1, 0), (1, 0.3), 0.02, 1.0, dwell=-1)
    with pytest.raises(ConfigError, match="duration"):
        tr.pick_and_place((1, 0), (1, 0.3), 0.02, 1.0, dwell=0.5)


def test_pick_and_place_with_dwell_and_segment_join_check():
    c = tr.pick_and_place((1.2, -0.1), (1.0, 0.3), 0.05, 2.0, dt=5e-3, law="trapezoidal", dwell=0.2)
    assert c.segment.max() == 7
    dw = c.segment == 3
    assert np.allclose(c.position[dw], [1.0, 0.3, -0.05]) and np.allclose(c.velocity[dw], 0)
    with pytest.raises(ConfigError, match=r"segments\[1\]"):
        tr.sample([tr.Segment(tr.Line((0, 0), (1, 0)), 1.0), tr.Segment(tr.Line((0, 1), (1, 1)), 1.0)], 0.1)


def test_to_dict_keys_units_and_csv():
    j = tr.to_joint(ROBOT, tr.circle((1.0, 0.0), 0.5, 2.0, 1.0, 0.1))
    d = j.to_dict()
    for k in (
        "t_s",
        "x_m",
        "y_m",
        "z_m",
        "vx_m_s",
        "ax_m_s2",
        "theta1_rad",
        "theta2_rad",
        "omega1_rad_s",
        "omega2_rad_s",
        "alpha1_rad_s2",
        "alpha2_rad_s2",
        "q1_rad",
        "q2_rad",
        "dq1_rad_s",
        "ddq2_rad_s2",
    ):
        assert len(d[k]) == len(j.t), k
    assert d["branch"] == "elbow-down"
    csv = j.to_csv().splitlines()
    assert csv[0].startswith("t_s,x_m,y_m") and len(csv) == len(j.t) + 1
    with pytest.raises(ValueError):
        j.q1[0] = 1.0  # frozen arrays


def test_plots_accept_overlays():
    j = tr.to_joint(ROBOT, tr.circle((1.0, 0.0), 0.5, 2.0, 1.0, 0.05))
    other = j.to_dict()
    for kind in ("angles", "velocities", "accelerations"):
        fig = j.plot(kind=kind, overlays=[("MuJoCo", other)])
        ax = fig.axes[0]
        assert "Fig. " in ax.get_title() and ax.get_xlabel() and len(ax.get_legend().get_texts()) >= 2
    fig = j.tip.plot()
    assert fig.axes[0].get_xlabel() == "x [m]"
    with pytest.raises(ConfigError, match="kind"):
        j.plot(kind="jerk")


def test_golden_trajectories(golden):
    # Tier 3: regenerate with `SCARALAB_REGENERATE_GOLDEN=1 pytest tests/test_trajectory.py -k golden`
    # (then review the diff of tests/golden/trajectory_table1.json).
    circle = tr.to_joint(ROBOT, tr.circle((1.0, 0.0), 0.5, 1.0, 2 * math.pi, 0.5))
    cycle = tr.to_joint(ROBOT, tr.standard_cycle(duration=1.0, dt=0.1))
    golden(
        "trajectory_table1",
        {
            "circle": {
                k: circle.to_dict()[k]
                for k in (
                    "t_s",
                    "theta1_rad",
                    "theta2_rad",
                    "omega1_rad_s",
                    "omega2_rad_s",
                    "alpha1_rad_s2",
                    "alpha2_rad_s2",
                )
            },
            "standard_cycle": {
                k: cycle.to_dict()[k]
                for k in (
                    "t_s",
                    "x_m",
                    "y_m",
                    "z_m",
                    "q1_rad",
                    "q2_rad",
                    "dq1_rad_s",
                    "dq2_rad_s",
                    "ddq1_rad_s2",
                    "ddq2_rad_s2",
                )
            },
            "time_laws_peak_acceleration": {law: tr.TimeLaw(law).peak_acceleration for law in tr.TIME_LAWS},
        },
        rtol=1e-9,
        atol=1e-9,
    )


def test_paper_history_corrected_equals_closed_form_and_printed_differs():
    tip = tr.circle((1.0, 0.0), 0.5, 1.0, 2 * math.pi, 0.02)
    j = tr.to_joint(ROBOT, tip)
    pc = tr.paper_history(ROBOT, tip)
    for key in ("theta1_rad", "theta2_rad", "omega1_rad_s", "omega2_rad_s", "alpha1_rad_s2", "alpha2_rad_s2"):
        assert np.allclose(pc[key], j.to_dict()[key], atol=1e-9), key
    pp = tr.paper_history(ROBOT, tip, printed=True)
    assert np.allclose(kin.wrap_angle(np.subtract(pp["theta2_rad"], j.theta2) - np.pi), 0, atol=1e-9)
    # eq (5) is invariant under theta2 -> theta2 + pi (tan has period pi): the printed pipeline keeps omega1
    assert np.allclose(pp["omega1_rad_s"], j.omega1, atol=1e-9)
    assert np.nanmax(np.abs(np.subtract(pp["omega2_rad_s"], j.omega2))) > 1.0
    fig = j.plot(kind="accelerations", overlays=[(pp["label"], pp)])
    lo, hi = fig.axes[0].get_ylim()
    assert hi - lo < 10 * (np.ptp(np.r_[j.alpha1, j.alpha2]) + 1e-9)  # printed blow-ups do not squash the plot
