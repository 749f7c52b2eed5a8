"""The realistic robots shipped with scaralab (issue 12): they load, round-trip, carry full drive data,
follow their documented rules (docs/robots.md) and give a stable, well-damped closed loop."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from scaralab.control.plant import linearised_servo_system
from scaralab.errors import ConfigError
from scaralab.models.registry import ModelOptions, build_system
from scaralab.models.rigid_arm import mass_matrix
from scaralab.robot import (
    load_preset,
    load_robot,
    preset_info,
    preset_names,
    robot_from_dict,
    robot_to_dict,
    save_robot,
)
from scaralab.vibration.modal import modal_analysis

NAMES = preset_names()
#: the industrial classes the presets stand for (issue 12): reach [m], max payload [kg]
CLASSES = {"scara-400": (0.4, 3.0), "scara-600": (0.6, 6.0), "scara-800": (0.8, 10.0)}
#: plausible first mode of an industrial SCARA, motors held, stretched arm [Hz]: the 10-30 Hz band the
#: issue-12 brief gives (docs/robots.md; no vendor modal data was found, so it is an assumed band)
FIRST_MODE_BAND_HZ = (10.0, 30.0)
POSES_Q2 = (0.0, 0.6, 1.5, 2.4)  # rad: stretched to folded, inside every preset's q2 range


def test_the_three_classes_are_shipped():
    assert set(NAMES) == set(CLASSES)
    for name, (reach, max_payload) in CLASSES.items():
        r = load_preset(name)
        assert r.reach == pytest.approx(reach) and r.name == name
        info = preset_info(name)
        assert info.max_payload_kg == max_payload
        assert 0.0 < r.payload.mass <= info.max_payload_kg  # payload.mass is the rated payload
        assert info.source_doc == f"docs/robots.md#{name}"
        assert load_preset(name) == r


def test_unknown_name_is_refused_with_the_list():
    with pytest.raises(ConfigError) as err:
        load_preset("scara-9000")
    msg = str(err.value)
    assert msg.startswith("robot:") and all(n in msg for n in NAMES)


def test_preset_files_are_package_data():
    folder = resources.files("scaralab").joinpath("presets")
    for name in NAMES:
        assert folder.joinpath(preset_info(name).file).is_file()


@pytest.mark.parametrize("name", NAMES)
def test_round_trip_through_save_and_load(name, tmp_path):
    r = load_preset(name)
    assert robot_from_dict(robot_to_dict(r)) == r
    save_robot(r, tmp_path / "r.toml")
    assert load_robot(tmp_path / "r.toml") == r


@pytest.mark.parametrize("name", NAMES)
def test_full_drive_data(name):
    d = load_preset(name).drives
    assert d.servo == "cascade" and d.motor is not None and d.reducer is not None
    assert d.reducer.has_curve and d.reducer.rated_torque is not None
    for i in range(2):
        k = (d.reducer.k1[i], d.reducer.k2[i], d.reducer.k3[i])
        assert k[0] < k[1] <= k[2]  # strain-wave gears stiffen with torque
        assert d.motor.peak_torque[i] > d.motor.rated_torque[i]


@pytest.mark.parametrize("name", NAMES)
def test_documented_sizing_rules_hold(name):
    """docs/robots.md: inertia ratio <= 15 (HG-KN recommendation), the gear carries the motor's peak
    torque, and the servo gains are the drive_sizing rule applied to the preset's own arm."""
    r = load_preset(name)
    d = r.drives
    m0 = mass_matrix(r, 0.0)
    load = np.array([m0[0, 0], m0[1, 1]])
    n = np.array(d.gear_ratio)
    jm = np.array(d.rotor_inertia)
    assert np.all(load / (n**2 * jm) <= 15.0)
    assert np.all(np.array(d.reducer.peak_torque) >= np.array(d.peak_torque_link))
    jt = load + n**2 * jm
    ws = np.sqrt(np.array(r.joints.stiffness) / load) / 3.0
    np.testing.assert_allclose(d.kp, jt * ws**2, rtol=2e-3)
    np.testing.assert_allclose(d.kd, 1.4 * jt * ws, rtol=2e-3)
    # the joint stiffness is the catalogue curve's K1 (an arm at rest carries no torque)
    assert r.joints.stiffness == d.reducer.k1


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("q2", POSES_Q2)
def test_closed_loop_is_stable_and_damped(name, q2):
    a, _ = linearised_servo_system(load_preset(name), 0.0, q2).state_space()
    ev = np.linalg.eigvals(a)
    assert ev.real.max() < 0.0
    zeta = -ev.real / np.abs(ev)
    assert zeta.min() > 0.05  # every pole damped; the servo poles near 0.7 by the sizing rule


@pytest.mark.parametrize("name", NAMES)
def test_first_mode_in_the_industrial_band(name):
    f = modal_analysis(build_system(load_preset(name), "flexible-joint", ModelOptions(q2=0.0))).freq_hz[0]
    assert FIRST_MODE_BAND_HZ[0] <= f <= FIRST_MODE_BAND_HZ[1]


@pytest.mark.parametrize("name", NAMES)
def test_limits_are_datasheet_ranges(name):
    lim = load_preset(name).limits
    for q in (lim.q1, lim.q2):
        assert q[0] == -q[1] and math.radians(130) <= q[1] < math.pi  # vendor ranges: +-130..160 deg


def _numbers(table, prefix=""):
    for key, value in table.items():
        if isinstance(value, dict):
            yield from _numbers(value, f"{prefix}{key}.")
        elif isinstance(value, list):
            for v in value:
                yield f"{prefix}{key}", v
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            yield f"{prefix}{key}", value


@pytest.mark.parametrize("name", NAMES)
def test_docs_cite_every_number_of_the_file(name):
    """docs/robots.md has a section per preset whose table holds every number of the file (issue 12)."""
    import tomllib
    from pathlib import Path

    doc = (Path(__file__).parents[1] / "docs" / "robots.md").read_text(encoding="utf-8")
    assert f"## {name}\n" in doc
    section = doc.split(f"## {name}\n", 1)[1].split("\n## ", 1)[0]
    text = resources.files("scaralab").joinpath("presets", preset_info(name).file).read_text(encoding="utf-8")
    for field, value in _numbers(tomllib.loads(text)):
        if field in ("gravity",) or value == 0:
            continue
        shown = f"{abs(value):.6g}"
        assert shown in section, f"{name}: {field} = {value} not in docs/robots.md"
