"""Jerk-limited point-to-point motion (Ruckig) against the closed-form rest-to-rest time; sampling checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from scaralab.control.motion import MotionLimits, plan_point_to_point, rest_to_rest_time
from scaralab.errors import ConfigError

pos = st.floats(0.05, 20.0)


@given(d=st.floats(-5.0, 5.0).filter(lambda x: abs(x) > 1e-6), v=pos, a=pos, j=st.floats(0.5, 5000.0))
def test_ruckig_time_equals_the_closed_form(d, v, a, j):
    # tier 1: the seven-phase rest-to-rest profile, closed form (bang-bang in jerk) vs the solver
    lim = MotionLimits(velocity=[v], acceleration=[a], jerk=[j])
    assert plan_point_to_point([0.0], [d], lim).duration_s == pytest.approx(
        float(rest_to_rest_time(d, v, a, j)), rel=1e-9
    )


def test_closed_form_branches_by_hand():
    # cruise reached: T = v/a + a/j + d/v
    assert float(rest_to_rest_time(10.0, 1.0, 2.0, 20.0)) == pytest.approx(0.5 + 0.1 + 10.0)
    # no cruise, acceleration limit reached (d = 1, v 10, a 5, j 50: peak speed 2, T = 2 (2/5 + 1/10))
    assert float(rest_to_rest_time(1.0, 10.0, 5.0, 50.0)) == pytest.approx(1.0)
    # neither limit reached: pure jerk profile, T = 4 (d / (2 j))^(1/3)
    assert float(rest_to_rest_time(1e-3, 10.0, 50.0, 10.0)) == pytest.approx(4 * (1e-3 / 20.0) ** (1 / 3))
    assert float(rest_to_rest_time(0.0, 1.0, 1.0, 1.0)) == 0.0


def test_sampled_profile_is_consistent_and_within_limits():
    lim = MotionLimits(velocity=[2.0, 3.0], acceleration=[10.0, 10.0], jerk=[100.0, 100.0])
    prof = plan_point_to_point([0.0, 0.0], [1.0, -0.5], lim)
    t = np.linspace(0.0, prof.duration_s, 4001)
    p, v, a, j = prof.sample(t)
    assert p.shape == (4001, 2)
    np.testing.assert_allclose(p[0], [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(p[-1], [1.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-12)
    assert np.all(np.abs(v) <= lim.velocity * (1 + 1e-12))
    assert np.all(np.abs(a) <= lim.acceleration * (1 + 1e-12))
    # derivatives by finite differences (central, second order): v = p', a = v'
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(p, dt, axis=0)[1:-1], v[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(v, dt, axis=0)[2:-2], a[2:-2], atol=0.05)
    # synchronised: both axes end together; peaks exact at phase boundaries
    np.testing.assert_allclose(prof.phase_durations_s.sum(axis=1), prof.duration_s, rtol=1e-12)
    np.testing.assert_allclose(prof.peaks()["velocity"], np.abs(v).max(axis=0), rtol=1e-6)


def test_scaled_limits_divide_the_duration():
    lim = MotionLimits(velocity=[2.0], acceleration=[10.0], jerk=[100.0])
    t1 = plan_point_to_point([0.0], [1.0], lim).duration_s
    t2 = plan_point_to_point([0.0], [1.0], lim.scaled(2.0)).duration_s
    assert t2 == pytest.approx(t1 / 2.0, rel=1e-12)


def test_chained_segment_keeps_its_velocity():
    lim = MotionLimits(velocity=[2.0], acceleration=[10.0], jerk=[100.0])
    prof = plan_point_to_point([0.0], [1.0], lim, end_velocity=[1.0])
    _, v, _, _ = prof.sample([prof.duration_s, prof.duration_s + 0.5])
    np.testing.assert_allclose(v[:, 0], 1.0, rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(velocity=[0.0], acceleration=[1.0], jerk=[1.0]), "velocity"),
        (dict(velocity=[1.0], acceleration=[np.nan], jerk=[1.0]), "acceleration"),
        (dict(velocity=[1.0, 2.0], acceleration=[1.0, 1.0, 1.0], jerk=[1.0]), "acceleration"),
    ],
)
def test_bad_limits_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=f"^{field}:"):
        MotionLimits(**kwargs)


def test_start_velocity_beyond_the_limit_is_refused():
    lim = MotionLimits(velocity=[1.0], acceleration=[1.0], jerk=[1.0])
    with pytest.raises(ConfigError, match="^start_velocity:"):
        plan_point_to_point([0.0], [1.0], lim, start_velocity=[2.0])
