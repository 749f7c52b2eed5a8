"""``scaralab modal-map``: JSON keys with units, figures and CSV, bad input -> exit 2 with one line."""

import json
import math

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.vibration.pose_maps import pose_frequencies_hz
from scaralab.models.drive_sizing import size_drives
from scaralab.robot import Scara, load_robot


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_modal_map_json_keys_and_values(capsys):
    code, out, _ = run(["modal-map", "--json", "--grid", "9", "--q2-points", "7"], capsys)
    assert code == 0
    data = json.loads(out)
    assert {
        "q2_deg",
        "natural_frequencies_hz",
        "damping_ratios",
        "x_m",
        "y_m",
        "first_frequency_hz",
        "worst_pose",
        "worst_elbow",
        "branches",
        "dof_names",
    } <= set(data)
    assert len(data["q2_deg"]) == 7 and np.array(data["natural_frequencies_hz"]).shape == (7, 2)
    assert np.array(data["first_frequency_hz"], dtype=float).shape == (2, 9, 9)
    expected = pose_frequencies_hz(Scara.paper(), np.radians(data["q2_deg"]))
    assert np.allclose(data["natural_frequencies_hz"], expected, rtol=1e-12)
    assert {"x_m", "y_m", "q1_deg", "q2_deg", "frequency_hz", "branch"} <= set(data["worst_pose"])
    assert data["worst_elbow"]["frequency_hz"] == pytest.approx(pose_frequencies_hz(Scara.paper(), 0.0)[0])
    # principal tip compliances: at q2 = 0 (stretched) J = [[0, 0], [2, 1]] at q1 = 0 -> 0 and 5/k
    assert np.allclose(data["tip_compliance_principal_m_per_n"][3], [0.0, 5.0 / 1000.0], atol=1e-15)


def test_modal_map_4dof_with_config_and_outputs(tmp_path, capsys):
    cfg = tmp_path / "robot.toml"
    cfg.write_text("[joints]\nstiffness = [2000.0, 800.0]\n[payload]\nmass = 0.5\n")
    out_dir = tmp_path / "out"
    code, out, _ = run(
        [
            "modal-map",
            "--config",
            str(cfg),
            "--model",
            "flexible-joint-4dof",
            "--grid",
            "11",
            "--q2-points",
            "13",
            "--branch",
            "elbow-up",
            "--excitation-hz",
            "2,4.5",
            "--out",
            str(out_dir),
        ],
        capsys,
    )
    assert code == 0 and "lowest first frequency" in out
    for name in (
        "frequency_vs_q2.png",
        "frequency_vs_q2.svg",
        "modal_map.png",
        "modal_map.svg",
        "frequency_vs_q2.csv",
        "modal_map.csv",
    ):
        assert (out_dir / name).stat().st_size > 0
    table = np.loadtxt(out_dir / "frequency_vs_q2.csv", delimiter=",", skiprows=1)
    assert table.shape == (13, 5)
    # a file without [drives] gets drives sized from its arm (models.drive_sizing), not the Table 1 ones
    robot = load_robot(cfg)
    assert robot.drives == size_drives(robot)
    assert np.allclose(
        np.sort(table[:, 1:], axis=1),
        pose_frequencies_hz(robot, np.radians(table[:, 0]), "flexible-joint-4dof"),
        rtol=1e-8,
    )


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["modal-map", "--branch", "left"], "--branch"),
        (["modal-map", "--model", "paper"], "--model"),
        (["modal-map", "--excitation-hz", "2,x"], "--excitation-hz"),
        (["modal-map", "--excitation-hz", "-3"], "--excitation-hz"),
        (["modal-map", "--grid", "1"], "--grid"),
        (["modal-map", "--q2-points", "0"], "--q2-points"),
        (["modal-map", "--grid", "many"], "--grid"),
        (["modal-map", "--grid", "100000"], "--grid"),  # used to die allocating a 75 GiB meshgrid
        (["modal-map", "--q2-points", "100000000"], "--q2-points"),  # used to die with MemoryError
    ],
)
def test_bad_input_exit_2_with_one_line(argv, needle, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]


def test_bad_config_exit_2(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[joints]\nstiffness = [0.0, 1000.0]\n")
    code, _, err = run(["modal-map", "--config", str(cfg)], capsys)
    assert code == 2 and err.strip().splitlines() == ["error: joints.stiffness[0]: must be > 0 N m/rad (got 0)"]


def test_help_has_an_example(capsys):
    code, out, _ = run(["modal-map", "--help"], capsys)
    assert code == 0 and "Example: scaralab modal-map" in out


def test_options_at_tool_point_round_trip():
    from scaralab.kinematics import closed_form as kinematics
    from scaralab.errors import UnreachableError
    from scaralab.models.flexible_joint import options_at_tool_point

    robot = Scara.paper()
    for branch in ("elbow-down", "elbow-up"):
        opts = options_at_tool_point(robot, 0.8, -1.1, branch)
        assert np.allclose(kinematics.forward(robot, opts.q1, opts.q2), (0.8, -1.1), atol=1e-12)
        assert (opts.q2 > 0) == (branch == "elbow-down")
    with pytest.raises(UnreachableError):
        options_at_tool_point(robot, 3.0, 0.0)
    assert math.isfinite(options_at_tool_point(robot, 1.0, 1.0).q2)


def test_modal_pose_option_uses_inverse_kinematics(capsys):
    from scaralab.kinematics import closed_form as kinematics

    code, out, _ = run(
        ["modal", "--model", "flexible-joint", "--pose", "1.2,0.5", "--branch", "elbow-up", "--json"], capsys
    )
    assert code == 0
    data = json.loads(out)
    sol = kinematics.inverse(Scara.paper(), 1.2, 0.5, "elbow-up")
    assert np.allclose(data["natural_frequencies_hz"], pose_frequencies_hz(Scara.paper(), float(sol.q2)), rtol=1e-10)
    code, out, _ = run(["modal", "--model", "flexible-joint", "--q2-deg", "90", "--json"], capsys)
    assert np.allclose(json.loads(out)["natural_frequencies_hz"], pose_frequencies_hz(Scara.paper(), math.pi / 2))


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["modal", "--model", "flexible-joint", "--pose", "3,0"], "--pose: target"),
        (["modal", "--model", "flexible-joint", "--pose", "1"], "--pose"),
        (["modal", "--model", "flexible-joint", "--pose", "1,1", "--q2-deg", "10"], "not both"),
        (["modal", "--model", "flexible-joint", "--pose", "1,1", "--branch", "both"], "--branch"),
    ],
)
def test_modal_pose_bad_input(argv, needle, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and needle in err
