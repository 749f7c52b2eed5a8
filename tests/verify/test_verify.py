"""Our derived equations against MuJoCo: each comparison agrees within its stated tolerance, and can fail.

Tolerances (justified in ``scaralab.verify.suite``): 1e-9 for kinematics and the mass
matrix (round-off), 1e-5 relative for linearised frequencies (central
differences), 1e-2 for simulated frequencies and forced amplitudes (integration,
FFT interpolation, residual transient).

The golden file ``tests/golden/verify_frequencies.json`` is regenerated with
``make golden`` (``SCARALAB_REGENERATE_GOLDEN=1 pytest tests/test_verify.py -k golden``).
"""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.verify import common as verify_common
from scaralab.errors import ConfigError
from scaralab.models.linear_system import LinearSystem
from scaralab.verify.mjcf import load_model
from scaralab.robot import Joints, Link, Payload, Quill, Scara, Tool
from scaralab.verify.suite import (
    TOLERANCES,
    compare_forced_response,
    compare_frequencies,
    compare_kinematics,
    compare_mass_matrix,
    error_measure,
    linearise,
    run_verification,
)
from scaralab.verify.vibration import _spectral_peak


def _loaded() -> Scara:
    tilted = ((0.05, 0.0, 0.01), (0.0, 0.04, 0.0), (0.01, 0.0, 0.083))
    return dataclasses.replace(
        Scara.paper(),
        link2=Link(1.2, 0.8, 0.3, tilted, "link2"),
        quill=Quill(0.2, 0.4, 5e-4),
        tool=Tool(0.3, 1e-3),
        payload=Payload(0.5, 2e-3, 0.1),
        joints=Joints((2000.0, 800.0), (3.0, 1.0)),
    )


ROBOTS = {"paper": Scara.paper(), "loaded": _loaded()}


# -- tier 1: each comparison agrees -------------------------------------------------------


@pytest.mark.parametrize("name", ROBOTS)
def test_kinematics_agree_to_round_off(name):
    res = compare_kinematics(ROBOTS[name], dt=2e-2)
    for e in res.errors:
        assert e.passed and e.max_rel_error <= 1e-9, e  # tolerance 1e-9 (round-off)
    # MuJoCo's object acceleration includes the gravity offset (+g); after correction a_z is the quill's
    np.testing.assert_allclose(res.mujoco["acceleration_m_s2"][:, 2], res.ours["acceleration_m_s2"][:, 2], atol=1e-12)
    assert res.to_dict()["passed"] is True


def test_default_trajectory_is_the_standard_cycle_with_quill_motion():
    res = compare_kinematics(Scara.paper(), dt=5e-3)
    # 25 mm up and down on the quill (trajectory.STANDARD_CYCLE): z is compared too, and MuJoCo moves it
    assert np.ptp(res.mujoco["position_m"][:, 2]) == pytest.approx(0.025, rel=1e-9)
    assert np.abs(res.mujoco["velocity_m_s"][:, 2]).max() > 0
    assert res.passed


def test_small_arm_without_quill_stroke_runs_a_line_instead():
    small = dataclasses.replace(
        Scara.paper(),
        link1=Link(1.0, 0.1, 0.05, ((1e-3, 0, 0), (0, 0, 0), (0, 0, 1e-3)), "link1"),
        link2=Link(1.0, 0.08, 0.04, ((1e-3, 0, 0), (0, 0, 0), (0, 0, 1e-3)), "link2"),
        quill=Quill(stroke=0.0),
    )
    res = compare_kinematics(small, dt=2e-2)
    assert res.name.startswith("line") and res.passed


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_agrees_with_mj_full_m(name):
    res = compare_mass_matrix(ROBOTS[name], n=40, seed=1)
    for e in res.errors:
        assert e.max_rel_error <= 1e-9, e  # tolerance 1e-9 (round-off and the <= 1e-11 token)
    # the welded model has no token mass: it agrees to round-off itself
    assert res.errors[1].max_rel_error < 1e-14


def test_mass_matrix_of_mj_make_m_equals_mj_forward():
    r = _loaded()
    m = load_model(r, "rigid")
    d = mujoco.MjData(m)
    d.qpos[:2] = [0.4, -1.3]
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    res = compare_mass_matrix(r, n=1, seed=3)
    d.qpos[:2] = res.q[0]
    mujoco.mj_forward(m, d)
    mujoco.mj_fullM(m, d, full)
    np.testing.assert_allclose(res.rigid[0], full[:2, :2], rtol=0, atol=1e-15)


def test_linearise_single_pendulum_closed_form():
    # a point-like mass m = 2 kg at l = 0.5 m on a hinge: K = m g l, M = m l^2 + I
    xml = """<mujoco><compiler inertiafromgeom="false" angle="radian"/><option gravity="0 0 -9.81"/>
    <worldbody><body><joint axis="0 1 0" damping="0.3"/><inertial pos="0 0 -0.5" mass="2" diaginertia="1e-3 1e-3 1e-3"/>
    </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    mm, kk, cc = linearise(m, np.zeros(1))
    np.testing.assert_allclose(mm, [[2 * 0.25 + 1e-3]], rtol=1e-14)
    np.testing.assert_allclose(kk, [[2 * 9.81 * 0.5]], rtol=1e-5)  # tolerance 1e-5 (central differences)
    np.testing.assert_allclose(cc, [[0.3]], rtol=1e-5)


def test_spectral_peak_of_a_known_sinusoid():
    dt = 1e-3
    t = np.arange(4000) * dt
    assert abs(_spectral_peak(np.sin(2 * np.pi * 7.3 * t + 0.4), dt) - 7.3) / 7.3 < 1e-3


@pytest.mark.parametrize("name", ROBOTS)
def test_flexible_joint_frequencies_linearised_and_simulated(name):
    res = compare_frequencies(
        ROBOTS[name], "flexible-joint", poses=np.radians([[0.0, 30.0], [10.0, 120.0]]), periods=12.0
    )
    rows = {e.quantity.split(": ", 1)[1]: e for e in res.errors}
    assert rows["natural frequencies, linearised"].max_rel_error <= 1e-5  # tolerance 1e-5
    assert rows["stiffness matrix, linearised"].max_rel_error <= 1e-5
    assert rows["mass matrix, linearised"].max_rel_error <= 1e-5
    assert rows["frequencies, free-vibration FFT"].max_rel_error <= 1e-2  # tolerance 1 %
    if name == "loaded":
        assert rows["damping matrix, linearised"].max_rel_error <= 1e-5
    assert res.passed


@pytest.mark.parametrize("name", ROBOTS)
def test_four_dof_model_linearised(name):
    res = compare_frequencies(ROBOTS[name], "flexible-joint-4dof", poses=[[0.0, 0.5], [1.0, 2.0]], periods=12.0)
    assert res.ours_hz.shape == (2, 4)
    assert [e.quantity.split(": ")[1] for e in res.errors] == [
        "natural frequencies, linearised",
        "mass matrix, linearised",
        "stiffness matrix, linearised",
        "damping matrix, linearised",
        "frequencies, free-vibration FFT",
    ]
    for e in res.errors[:-1]:
        assert e.max_rel_error <= 1e-5, e  # tolerance 1e-5 (central differences)
    assert res.errors[-1].max_rel_error <= 1e-2  # tolerance 1 % (simulation, dampers removed)


def test_four_dof_model_with_free_motors_has_rigid_body_modes_and_passes():
    # drives.kp = 0 is a valid robot (a free motor): its 4-DOF model has a 0 Hz mode per free joint;
    # the comparison used to divide by that zero frequency (NaN error: a spurious failure) and to
    # size a free-vibration run by it (ZeroDivisionError traceback)
    free = Scara.paper().replace_path("drives.kp", (0.0, 0.0)).replace_path("drives.kd", (0.0, 0.0))
    res = compare_frequencies(free, "flexible-joint-4dof", poses=[[0.0, 0.5], [1.0, 2.0]], periods=12.0)
    assert np.all(res.ours_hz[:, :2] < 1e-6) and np.all(res.ours_hz[:, 2:] > 5.0)
    assert np.all(np.isnan(res.simulated_hz[:, :2])) and np.all(np.isfinite(res.simulated_hz[:, 2:]))
    rows = {e.quantity.split(": ")[1]: e for e in res.errors}
    assert "rigid-body modes (0 Hz), linearised" in rows
    assert res.passed, [e for e in res.errors if not e.passed]
    assert rows["rigid-body modes (0 Hz), linearised"].max_abs_error < 1e-3  # Hz, central differences
    assert res.plot() is not None


@pytest.mark.parametrize("model", ["paper", "pendulum"])
def test_pendulum_models_frequencies(model):
    res = compare_frequencies(Scara.paper(), model, periods=12.0)
    assert res.passed, res.errors
    assert res.errors[0].max_rel_error <= 1e-5  # linearised, tolerance 1e-5
    assert res.errors[-1].max_rel_error <= 1e-2  # FFT, tolerance 1 %


def test_pendulum_with_tip_bodies():
    # the loaded robot's quill, tool and payload hang on link 2 in both the MJCF and pendulum_system
    res = compare_frequencies(_loaded(), "pendulum", periods=12.0)
    assert res.passed, res.errors
    bare = compare_frequencies(
        dataclasses.replace(_loaded(), quill=Quill(), tool=Tool(), payload=Payload()), "pendulum", simulate=False
    )
    assert np.abs(bare.linearised_hz - res.linearised_hz).max() > 1e-3  # the tip bodies matter


def test_without_gravity_the_pendulums_are_left_out():
    robot = dataclasses.replace(Scara.paper(), gravity=0.0)
    with pytest.raises(ConfigError, match="^gravity: the paper model"):
        compare_frequencies(robot, "paper")
    rep = run_verification(robot, quick=True)
    assert [f.model for f in rep.frequencies] == ["flexible-joint", "flexible-joint-4dof"] and rep.passed
    assert [f.model for f in rep.forced] == ["flexible-joint"]


def test_paper_model_matches_eq27_for_table1():
    """Eq (27) of [1] (M22 corrected to 5/4 m2 L2^2) with Table 1 and g = 9.81 m/s^2:
    M = [[9/4, 1/2], [1/2, 5/4]], K = diag(3/2 g, 1/2 g); frequencies 0.29985 and 0.44834 Hz
    (generalized eigenvalues, independently of MuJoCo), tolerance 1e-5 relative."""
    res = compare_frequencies(Scara.paper(), "paper", simulate=False)
    np.testing.assert_allclose(res.linearised_hz[0], [0.29985015, 0.44833609], rtol=1e-5)


def test_forced_response_near_and_off_resonance():
    res = compare_forced_response(Scara.paper(), quick=True)
    assert res.model == "flexible-joint"
    assert res.errors[0].max_rel_error <= 1e-2, res.errors  # tolerance 1 %
    # one excitation sits at the first natural frequency (near resonance)
    assert np.isclose(res.freq_hz, res.natural_frequencies_hz[0]).any()
    # and the damped response there is larger than at half that frequency
    amp = np.linalg.norm(res.simulated_m, axis=-1)
    assert amp[1] > 1.5 * amp[0]
    assert {"amplitude_ours_m", "amplitude_simulated_m", "freq_hz", "phase_ours_deg"} <= set(res.to_dict())


@pytest.mark.parametrize("model", ["paper", "pendulum"])
def test_forced_response_of_the_hanging_pendulums(model):
    # F0 horizontal at the free end of link 2 (the load of Fig 12 of [1]), hinge damping added on both sides
    res = compare_forced_response(Scara.paper(), model, quick=True)
    assert res.errors[0].max_rel_error <= 1e-2, res.errors  # tolerance 1 %
    assert np.abs(res.ours_m[:, 1]).max() == 0.0  # no vertical deflection to first order
    assert np.abs(res.simulated_m[:, 1]).max() < 1e-2 * np.abs(res.simulated_m[:, 0]).max()


# -- the comparisons can fail ----------------------------------------------------------------


def test_a_wrong_model_is_detected(monkeypatch):
    real = verify_common.our_system

    def stiffer(robot, model, q1=0.0, q2=0.0):
        s = real(robot, model, q1, q2)
        return dataclasses.replace(s, stiffness_matrix=1.02 * s.stiffness_matrix)

    monkeypatch.setattr("scaralab.verify.vibration.our_system", stiffer)
    res = compare_frequencies(Scara.paper(), "flexible-joint", poses=[[0.0, 1.0]], periods=12.0)
    rows = {e.quantity.split(": ", 1)[1]: e for e in res.errors}
    # sqrt(1.02) - 1 = 0.995 %: far outside 1e-5, and the 2 % stiffness error is seen directly
    assert not rows["natural frequencies, linearised"].passed
    assert not rows["stiffness matrix, linearised"].passed
    assert not res.passed


def test_a_wrong_mass_matrix_is_detected(monkeypatch):
    from scaralab.models.rigid_arm import mass_matrix

    # an error of 1e-6 kg m^2 (4e-7 relative) is far above the 1e-9 tolerance
    monkeypatch.setattr("scaralab.verify.suite.mass_matrix", lambda robot, q2: mass_matrix(robot, q2) + 1e-6)
    res = compare_mass_matrix(Scara.paper(), n=5)
    assert not res.passed and np.isclose(res.errors[0].max_abs_error, 1e-6, rtol=1e-6)


def test_error_measure_relative_definitions():
    e = error_measure("f", "Hz", [1.0, 100.0], [1.1, 100.0], "linearised", elementwise=True)
    assert np.isclose(e.max_rel_error, 0.1) and not e.passed
    e = error_measure("x", "m", [1.0, 100.0], [1.1, 100.0], "kinematics")
    assert np.isclose(e.max_rel_error, 0.1 / 100.0)
    assert e.tolerance == TOLERANCES["kinematics"] == 1e-9


# -- all together ---------------------------------------------------------------------------


def test_run_verification_quick_passes_and_serialises():
    import json

    seen = []
    rep = run_verification(Scara.paper(), quick=True, on_step=seen.append)
    assert rep.passed, [r for r in rep.rows if not r.passed]
    assert len(seen) == 8
    assert [f.model for f in rep.forced] == ["flexible-joint", "paper"]
    data = rep.to_dict()
    assert {"passed", "rows", "kinematics", "mass_matrix", "frequencies", "forced_response"} <= set(data)
    assert {"quantity", "unit", "max_abs_error", "max_rel_error", "tolerance", "passed"} <= set(data["rows"][0])
    json.dumps([r.to_dict() for r in rep.rows])


def test_golden_linearised_frequencies(golden):
    """Tier 3: MuJoCo-linearised frequencies of the Table 1 robot, rtol 1e-6 (well above the FD error)."""
    out = {}
    for model in ("flexible-joint", "paper", "pendulum"):
        res = compare_frequencies(Scara.paper(), model, simulate=False)
        out[model] = {"poses_rad": res.poses, "natural_frequencies_hz": res.linearised_hz}
    golden("verify_frequencies", out, rtol=1e-6, atol=1e-12)


def test_systems_compared_are_linear_systems():
    assert isinstance(verify_common.our_system(Scara.paper(), "flexible-joint", 0.0, 1.0), LinearSystem)


def test_report_section_has_figures_table_and_conclusion_5():
    from scaralab.report import ReportOptions
    from scaralab.report.verification import verification_section

    sec = verification_section(Scara.paper(), ReportOptions(quick=True))
    assert sec.title == "Derived equations vs multibody engine"
    assert set(sec.figures) == {"verify_kinematics", "verify_frequencies", "verify_forced"}
    for name in sec.figures:
        assert "{{figure:" + name + "}}" in sec.html
    assert "Conclusion 5" in sec.html and "max rel error" in sec.html
    assert json.loads(sec.data["verification.json"])["passed"] is True
    assert sec.data["verification.csv"].startswith("quantity,unit,max_abs_error")


@given(st.lists(st.floats(-10.0, 10.0), min_size=6, max_size=6), st.floats(-0.2, 0.0))
@settings(max_examples=50)
def test_kinematics_agree_at_random_states(v, z):
    """Property: closed-form tool-point kinematics equal MuJoCo's at any state (1e-9 of the scale)."""
    from scaralab.verify.suite import _closed_form_kinematics, _mujoco_kinematics

    r = _loaded()
    q, dq, ddq = np.array([v[0:2]]), np.array([v[2:4]]), np.array([v[4:6]])
    quill = np.array([[z, 0.3, -2.0]])
    ours = _closed_form_kinematics(r, q, dq, ddq, quill)
    theirs = _mujoco_kinematics(r, q, dq, ddq, z, 0.3, -2.0)
    for key in ("position_m", "velocity_m_s", "acceleration_m_s2", "omega_rad_s", "alpha_rad_s2"):
        scale = 1.0 + np.abs(ours[key]).max()
        np.testing.assert_allclose(theirs[key], ours[key], rtol=0, atol=1e-9 * scale, err_msg=key)


def test_kinematics_error_figures_never_hide_a_failure_and_draw_the_tolerance_where_it_applies():
    # the error panels were clipped at 1e-6 (a failing comparison vanished off the top) and drew the
    # relative 1e-9 tolerance as an absolute 1e-9 line whatever the quantity's magnitude
    from scaralab.plotting.verify import plot_kinematics, plot_kinematics_overview

    res = compare_kinematics(Scara.paper(), dt=2e-2)
    broken = dict(res.mujoco)
    broken["acceleration_m_s2"] = broken["acceleration_m_s2"] + 1e-3  # a 1e-3 m/s^2 disagreement
    bad = dataclasses.replace(res, mujoco=broken)
    peak = float(np.max(np.abs(res.ours["acceleration_m_s2"])))
    fig = plot_kinematics_overview(bad)
    ax = fig.axes[5]  # acceleration errors
    assert ax.get_ylim()[1] >= 1e-3
    tol_lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("tolerance")]
    assert len(tol_lines) == 1 and tol_lines[0].get_ydata()[0] == pytest.approx(1e-9 * peak)
    fig = plot_kinematics(bad, "acceleration")
    assert fig.axes[2].get_ylim()[1] >= 1e-3


def test_free_vibration_of_widely_spread_modes_stays_stable():
    # a 100 kg payload on the servo-driven arm: modes from 0.2 Hz to 24.7 Hz. The free-vibration run
    # of the 0.2 Hz mode used dt = 1/(100 x 0.2 Hz) = 50 ms, where RK4 is unstable on the 24.7 Hz mode
    # (omega dt = 7.8 > 2.83): MuJoCo diverged and verify reported a spurious 89x frequency error
    heavy = Scara.paper().replace_path("payload.mass", 100.0)
    res = compare_frequencies(heavy, "flexible-joint-4dof", poses=[[0.0, 0.0]], periods=10.0, steps_per_period=100)
    assert res.ours_hz[0, 0] < 0.3 and res.ours_hz[0, -1] > 20.0
    fft = res.errors[-1]
    assert fft.quantity.endswith("free-vibration FFT") and fft.max_rel_error <= 1e-2, fft  # tolerance 1 %


def test_report_agreement_sentences_follow_the_numbers():
    # the report used to state "the errors sit at round-off (1e-16-1e-14), far below the 1e-9 tolerance"
    # and "M(q) equals mj_fullM" whatever the comparison found
    from scaralab.report.verification import _agreement
    from scaralab.verify.common import ErrorMeasure

    ok = [ErrorMeasure("tool-point position", "m", 1e-16, 3e-16, 1e-9), ErrorMeasure("v", "m/s", 1e-15, 2e-15, 1e-9)]
    text = _agreement(ok, "The curves coincide")
    assert text.startswith("The curves coincide: the largest relative error is 2e-15 (v), within the 1e-09")
    bad = ok + [ErrorMeasure("tool-point acceleration", "m/s^2", 1e-3, 2e-5, 1e-9)]
    text = _agreement(bad, "The curves coincide")
    assert "They disagree" in text and "tool-point acceleration" in text and "2e-05" in text
    assert "coincide" not in text
