"""Frequency response: static limit K^-1 F, agreement with direct solves and with the time response,
resonance peaks, the paper's printed forcing against the corrected one."""

import numpy as np
import pytest

from scaralab.errors import ConfigError
from scaralab.frequency_response import find_peaks, frequency_grid, frequency_response, receptance
from scaralab.linear_system import LinearSystem, modal_damping
from scaralab.loads import generalized_force
from scaralab.modal import modal_analysis
from scaralab.models import ModelOptions, build_system
from scaralab.response import harmonic_response
from scaralab.robot import Scara


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    from scaralab.plotting import pyplot

    pyplot().close("all")


def _paper(**kw):
    return build_system(Scara.paper().replace_path("link1.length", 1.3), "paper", ModelOptions(**kw))


def test_static_limit():
    # issue 3 "Done when": FRF at w -> 0 equals K^-1 F
    s = _paper()
    f = generalized_force(s, 1.0)
    r = frequency_response(s, [0.0, 1e-6], f)
    np.testing.assert_allclose(r.response[0].real, np.linalg.solve(s.stiffness_matrix, f), rtol=1e-14)
    np.testing.assert_allclose(r.response[1].real, r.static, rtol=1e-10)
    np.testing.assert_allclose(r.tip[0].real, s.tip_matrix @ r.static, rtol=1e-14)


@pytest.mark.parametrize("damping", ["none", "modal", "nonclassical"])
def test_vectorised_equals_direct_solve(damping):
    s = _paper()
    if damping == "modal":
        s = modal_damping(s, 0.03)
    elif damping == "nonclassical":
        s = s.with_damping([[0.3, 0.05], [0.05, 0.02]])
    w = np.linspace(0.1, 5.0, 37)
    f = generalized_force(s, 1.0)
    r = frequency_response(s, w, f)
    for i, wi in enumerate(w):  # the reference: one solve per frequency
        x = np.linalg.solve(s.stiffness_matrix - wi**2 * s.mass_matrix + 1j * wi * s.damping_matrix, f)
        np.testing.assert_allclose(r.response[i], x, rtol=1e-10)
    assert receptance(s, w).shape == (37, 2, 2)


def test_steady_state_matches_time_response():
    # starting on the particular solution, the complete solution stays the steady state |X| sin(wt + arg X)
    s = modal_damping(_paper(), 0.05)
    f = generalized_force(s, 1.0)
    w = 2.2
    x = frequency_response(s, [w], f).response[0]
    t = np.linspace(0.0, 10.0, 301)
    r = harmonic_response(s, t, f, w, q0=x.imag, v0=w * x.real)
    np.testing.assert_allclose(r.q, np.abs(x) * np.sin(w * t[:, None] + np.angle(x)), atol=1e-12)


def test_peaks_at_natural_frequencies():
    s = modal_damping(_paper(), 0.01)
    r = frequency_response(s, frequency_grid(s, 2000), generalized_force(s, 1.0))
    fn = modal_analysis(s).freq_hz
    tip_peaks = np.array(r.peaks_hz()["tip_x"])
    assert tip_peaks.size >= 1
    # light damping: the resonance peak of the tip sits within 0.1 % of a natural frequency
    assert np.min(np.abs(tip_peaks[0] - fn) / fn) < 1e-3
    assert np.abs(r.peaks_hz()["theta1"][0] / fn[0] - 1) < 1e-3


def test_undamped_exactly_at_resonance_is_infinite_without_error():
    s = _paper()
    w1 = modal_analysis(s).omega[0]
    r = frequency_response(s, [w1], generalized_force(s, 1.0))
    # 1/(w1^2 - w^2) with w = w1 to rounding: infinite or astronomically large, and no warning raised
    assert np.all(~np.isfinite(r.response) | (np.abs(r.response) > 1e8 * np.abs(r.static).max()))


def test_printed_against_corrected_forcing():
    s = _paper()
    printed = generalized_force(s, 2.0, printed=True)
    corrected = generalized_force(s, 2.0)
    np.testing.assert_allclose(printed, [0.0, 2.0])  # eq (27): [0, F0], F0 in N
    np.testing.assert_allclose(corrected, [2.0 * 1.3, 2.0 * 1.0])  # virtual work: [F0 L1, F0 L2] in N m
    w = np.linspace(0.1, 4.0, 50)
    a = frequency_response(s, w, printed)
    b = frequency_response(s, w, corrected)
    assert np.abs(a.response - b.response).max() > 0.1 * np.abs(b.response).max()


def test_torque_input_and_any_system():
    s = LinearSystem(np.diag([1.0, 2.0, 3.0]), np.diag([4.0, 8.0, 27.0]))
    f = generalized_force(s, torque=[1.0, 0.0, 0.0])
    r = frequency_response(s, [0.0, 1.0], f)
    np.testing.assert_allclose(r.amplitude[:, 0], [0.25, 1.0 / 3.0])
    assert r.tip is None
    d = r.to_dict()
    assert "amplitude_q1_rad" in d and "phase_q1_deg" in d


def test_find_peaks_and_bad_input():
    w = np.linspace(0, 10, 101)
    amp = np.stack([1 / (1 + (w - 3) ** 2), np.exp(-w)], axis=1)
    peaks = find_peaks(w, amp)
    np.testing.assert_allclose(peaks[0], [3.0])
    assert peaks[1].size == 0
    s = _paper()
    with pytest.raises(ConfigError, match="frequencies"):
        frequency_response(s, [-1.0], [1.0, 0.0])
    with pytest.raises(ConfigError, match="force"):
        frequency_response(s, [1.0], [1.0])
    with pytest.raises(ConfigError, match="printed forcing"):
        generalized_force(build_system(Scara.paper(), "pendulum"), 1.0, printed=True)


def test_plot():
    s = modal_damping(_paper(), 0.02)
    r = frequency_response(s, frequency_grid(s, 200), generalized_force(s, 1.0), "tip force")
    fig = r.plot()
    assert len(fig.axes) == 2
    assert "frequency [Hz]" in fig.axes[1].get_xlabel()
