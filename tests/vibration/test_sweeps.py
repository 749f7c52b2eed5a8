"""Parameter studies: sweeps and grids equal individual modal analyses; scaling laws."""

import numpy as np
import pytest

from scaralab.errors import ConfigError
from scaralab.vibration.modal import modal_analysis
from scaralab.models.registry import build_system
from scaralab.robot import Scara
from scaralab.vibration.sweeps import parameter_grid, parameter_sweep


def test_sweep_equals_individual_modal_analyses():
    robot = Scara.paper()
    values = [0.5, 1.0, 2.5]
    r = parameter_sweep(robot, "link2.mass", values, "pendulum")
    for i, v in enumerate(values):
        m = modal_analysis(build_system(robot.replace_path("link2.mass", v), "pendulum"))
        np.testing.assert_allclose(r.natural_frequencies[i], m.natural_frequencies, rtol=1e-12)
        np.testing.assert_allclose(r.mode_shapes[i], m.mode_shapes, rtol=1e-10)


def test_length_scaling_law():
    # paper model: M ~ L^2, K ~ L (both lengths scaled by s) -> w ~ 1/sqrt(s) (closed form)
    robot = Scara.paper()
    g = parameter_grid(robot, ("link1.length", "link2.length"), [0.5, 1.0, 2.0], [0.5, 1.0, 2.0])
    base = g.natural_frequencies[1, 1]
    for i, s in enumerate([0.5, 1.0, 2.0]):
        np.testing.assert_allclose(g.natural_frequencies[i, i], base / np.sqrt(s), rtol=1e-12)
    # a sweep keeps the link's centre of mass at mid-link, so short links stay valid for the pendulum
    r = parameter_sweep(robot, "link1.length", [0.3, 0.6], "pendulum")
    m = modal_analysis(
        build_system(robot.replace_path("link1.com", 0.15).replace_path("link1.length", 0.3), "pendulum")
    )
    np.testing.assert_allclose(r.natural_frequencies[0], m.natural_frequencies, rtol=1e-12)


def test_grid_equals_sweep_along_a_row():
    robot = Scara.paper()
    g = parameter_grid(robot, ("link1.mass", "link2.mass"), [1.0, 2.0], [0.5, 1.5, 3.0])
    s = parameter_sweep(robot.replace_path("link1.mass", 2.0), "link2.mass", [0.5, 1.5, 3.0])
    np.testing.assert_allclose(g.natural_frequencies[1], s.natural_frequencies, rtol=1e-12)
    assert g.freq_hz.shape == (2, 3, 2)
    assert g.to_csv().splitlines()[0] == "link1.mass,link2.mass,f1_hz,f2_hz"
    assert len(g.to_csv().splitlines()) == 7


def test_payload_lowers_the_pendulum_frequencies_and_table():
    r = parameter_sweep(Scara.paper(), "payload.mass", [0.0, 0.5, 1.0], "pendulum")
    assert np.all(np.diff(r.natural_frequencies[:, 0]) < 0)
    assert r.header() == ["payload.mass", "f1_hz", "f2_hz", "mode1_theta2", "mode2_theta2"]
    assert len(r.rows()) == 3 and r.rows()[0][0] == 0.0
    d = r.to_dict()
    assert d["parameter"] == "payload.mass" and len(d["natural_frequencies_hz"]) == 3


def test_bad_parameters():
    with pytest.raises(ConfigError, match="unknown field"):
        parameter_sweep(Scara.paper(), "link1.colour", [1.0])
    with pytest.raises(ConfigError, match="link1.mass: must be > 0"):
        parameter_sweep(Scara.paper(), "link1.mass", [1.0, -1.0])
    with pytest.raises(ConfigError, match="at least one finite"):
        parameter_sweep(Scara.paper(), "link1.mass", [np.nan])


def test_plots():
    r = parameter_sweep(Scara.paper(), "link2.mass", [0.5, 1.0, 2.0])
    assert r.plot().axes[0].get_xlabel() == "link 2 mass [kg]"  # a human label with its unit, not the key
    g = parameter_grid(Scara.paper(), ("link1.mass", "link2.mass"), [1.0, 2.0], [1.0, 2.0])
    assert len(g.plot().axes) == 4  # two panels + two colour bars


def test_grid_of_one_field_against_itself_is_refused():
    # review1: the second value used to overwrite the first silently, so the "grid" was a sweep of
    # the second field mislabelled as a two-parameter study
    with pytest.raises(ConfigError, match="two different"):
        parameter_grid(Scara.paper(), ("link1.mass", "link1.mass"), [1.0, 2.0], [1.0, 3.0])


def test_a_path_below_a_number_is_a_config_error():
    # review1: "link1.mass.x" (a field of a float) used to end in a TypeError traceback from dataclasses
    with pytest.raises(ConfigError, match=r"link1\.mass\.x: 'mass' holds no number a study varies"):
        parameter_sweep(Scara.paper(), "link1.mass.x", [1.0])
