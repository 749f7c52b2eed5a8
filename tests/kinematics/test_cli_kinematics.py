"""The kinematics commands: JSON keys with units, files written, and bad input (exit 2, one line)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from scaralab.kinematics import closed_form as kin
from scaralab.cli import main
from scaralab.robot import Scara


def run(capsys, *args):
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def run_json(capsys, *args):
    code, out, err = run(capsys, *args, "--json")
    assert code == 0, err
    return json.loads(out)


def test_fk_json_both_conventions(capsys):
    d = run_json(capsys, "fk", 30, 45)
    x, y = kin.forward(Scara.paper(), math.radians(30), math.radians(45))
    assert d["x_m"] == pytest.approx(float(x)) and d["y_m"] == pytest.approx(float(y))
    assert d["q2_deg"] == pytest.approx(45) and d["theta2_deg"] == pytest.approx(75)
    for k in ("q1_rad", "q2_rad", "theta1_rad", "theta2_rad", "z_m", "yaw_rad", "elbow_x_m", "manipulability_m2"):
        assert k in d
    a = run_json(capsys, "fk", 30, 75, "--absolute", "--z", -0.05, "--q4", 10)
    assert a["x_m"] == pytest.approx(d["x_m"]) and a["q2_deg"] == pytest.approx(45)
    assert a["z_m"] == -0.05 and a["yaw_deg"] == pytest.approx(85)
    neg = run_json(capsys, "fk", -30, -45)  # negative numbers as positional arguments
    assert neg["y_m"] == pytest.approx(-d["y_m"])


def test_ik_both_branches_and_methods(capsys):
    d = run_json(capsys, "ik", 1.2, 0.5)
    assert [s["branch"] for s in d["solutions"]] == ["elbow-down", "elbow-up"]
    for s in d["solutions"]:
        x, y = kin.forward(Scara.paper(), s["q1_rad"], s["q2_rad"])
        assert math.hypot(float(x) - 1.2, float(y) - 0.5) < 1e-12
        assert s["theta2_rad"] == pytest.approx(kin.wrap_angle(s["q1_rad"] + s["q2_rad"]))
        for k in ("q1_deg", "q2_deg", "theta1_deg", "theta2_deg"):
            assert k in s
    p = run_json(capsys, "ik", 1.2, 0.5, "--method", "paper", "--branch", "elbow-up")
    assert len(p["solutions"]) == 1 and p["solutions"][0]["q1_rad"] == pytest.approx(d["solutions"][1]["q1_rad"])
    pr = run_json(capsys, "ik", 1.2, 0.5, "--method", "paper", "--paper-printed", "--branch", "elbow-up")
    assert pr["solutions"][0]["fk_error_m"] == pytest.approx(2.0)  # link 2 reversed: 2b off
    assert pr["solutions"][0]["theta2_rad"] == pytest.approx(kin.wrap_angle(d["solutions"][1]["theta2_rad"] + math.pi))
    neg = run_json(capsys, "ik", -1, 0.5)
    assert len(neg["solutions"]) == 2
    code, out, err = run(capsys, "ik", "--json", "--", -1, -0.5)  # everything after "--" is positional
    assert code == 0 and len(json.loads(out)["solutions"]) == 2, err


@pytest.mark.parametrize(
    "args,match",
    [
        (("ik", 3, 0), "unreachable"),
        (("ik", "--method", "paper", "--", 0, -1e308), "unreachable"),  # x^2 + y^2 overflows: no warning either
        (("ik", "--method", "paper", "--paper-printed", "--", 1e200, 1e200), "unreachable"),
        (("ik", 0, 0), "base axis"),
        (("ik", "nan", 0), "X: must be finite"),
        (("ik", 1, 1, "--branch", "left"), "--branch"),
        (("ik", 1, 1, "--method", "newton"), "--method"),
        (("ik", 1, 1, "--paper-printed"), "--paper-printed"),
        (("ik", 1, 1, "--z", 0.5), "quill stroke"),
        (("fk", 10, "inf"), "Q2: must be finite"),
        (("trajectory", "--path", "line", "--start", "1.5,0", "--end", "2.5,0"), "unreachable"),
        (("trajectory", "--path", "spiral"), "--path"),
        (("trajectory", "--center", "1,2,3"), "--center"),
        (("trajectory", "--dt", 0), "--dt"),
        (("trajectory", "--law", "sine"), "law"),
        (("trajectory", "--path", "line", "--start", "-0.5,0", "--end", "0.5,0", "--dt", 0.25), "base axis"),
        (("workspace", "--n", 1), "n:"),
        (("ik", "abc", 1), "Invalid value"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, args, match):
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0], err
    assert "Traceback" not in err


def test_boundary_and_singular_targets(capsys):
    d = run_json(capsys, "ik", 2.0, 0.0)
    assert all(s["singular"] for s in d["solutions"]) and d["solutions"][0]["q2_rad"] == 0.0
    f = run_json(capsys, "fk", 10, 0)
    assert f["singular"] is True and f["manipulability_m2"] == 0.0


def test_invalid_toml_field(capsys, tmp_path):
    cfg = tmp_path / "robot.toml"
    cfg.write_text("[link1]\nmass = -1.0\n")
    code, _, err = run(capsys, "ik", 1, 1, "--config", cfg)
    assert code == 2 and err.count("\n") == 1 and "link1.mass" in err
    cfg.write_text("[link1]\nmasss = 1.0\n")
    code, _, err = run(capsys, "fk", 1, 1, "--config", cfg)
    assert code == 2 and "link1.masss" in err
    short = tmp_path / "short.toml"
    short.write_text("[link2]\nlength = 0.5\n")
    d = run_json(capsys, "ik", 1.2, 0.3, "--config", short)
    assert len(d["solutions"]) == 2


def test_trajectory_json_and_files(capsys, tmp_path):
    d = run_json(
        capsys,
        "trajectory",
        "--path",
        "circle",
        "--center",
        "1.0,0.0",
        "--radius",
        0.5,
        "--omega",
        2,
        "--duration",
        1.0,
        "--dt",
        0.1,
        "--out",
        tmp_path,
    )
    for k in (
        "t_s",
        "x_m",
        "theta1_rad",
        "theta2_rad",
        "omega1_rad_s",
        "alpha1_rad_s2",
        "q1_rad",
        "dq1_rad_s",
        "ddq1_rad_s2",
    ):
        assert len(d[k]) == 11, k
    assert d["branch"] == "elbow-down" and d["t_s"][-1] == pytest.approx(1.0)
    assert np.allclose(np.hypot(np.subtract(d["x_m"], 1.0), d["y_m"]), 0.5)
    names = {p.name for p in tmp_path.iterdir()}
    for stem in ("fig9_theta2_vs_theta1", "fig10_angular_velocities", "fig11_angular_accelerations"):
        assert {stem + ".png", stem + ".svg"} <= names
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,x_m,y_m,z_m")
    neg = run_json(
        capsys,
        "trajectory",
        "--path",
        "circle",
        "--center",
        "-1.0,0.2",
        "--radius",
        0.3,
        "--omega",
        -1,
        "--duration",
        0.5,
        "--dt",
        0.1,
        "--branch",
        "elbow-up",
    )
    assert neg["branch"] == "elbow-up" and neg["x_m"][0] == pytest.approx(-0.7)
    sc = run_json(capsys, "trajectory", "--path", "standard-cycle", "--dt", 0.01)
    assert max(sc["z_m"]) - min(sc["z_m"]) == pytest.approx(0.025)
    pp = run_json(
        capsys,
        "trajectory",
        "--path",
        "pick-and-place",
        "--start",
        "1.2,-0.1",
        "--end",
        "1.0,0.3",
        "--height",
        0.05,
        "--law",
        "trapezoidal",
        "--cycles",
        2,
        "--dt",
        0.02,
    )
    assert pp["t_s"][-1] == pytest.approx(2.0)
    ln = run_json(capsys, "trajectory", "--path", "line", "--start", "1.5,0", "--end", "2.0,0", "--dt", 0.1)
    assert ln["singular_times_s"] == [pytest.approx(1.0)]  # stretched at the end: reported, not refused


def test_workspace_summary_and_files(capsys, tmp_path):
    d = run_json(capsys, "workspace", "--n", 31, "--pixels", 81, "--out", tmp_path)
    assert d["area_closed_form_m2"] == pytest.approx(4 * math.pi) and abs(d["area_m2"] - 4 * math.pi) < 0.5
    assert d["max_round_trip_position_error_m"] <= 1e-9 and d["reach_m"] == 2.0
    names = {p.name for p in tmp_path.iterdir()}
    assert {
        "fig5_workspace.png",
        "fig5_workspace.svg",
        "fig6_workspace.png",
        "fig7_round_trip.png",
        "grid_fig5.csv",
        "grid_fig6.csv",
        "round_trip.csv",
        "workspace.json",
    } <= names
    assert json.loads((tmp_path / "workspace.json").read_text())["reach_m"] == 2.0


def test_text_output_and_help(capsys):
    code, out, _ = run(capsys, "ik", 1.2, 0.5)
    assert code == 0 and "elbow-down" in out
    for cmd in ("fk", "ik", "workspace", "trajectory"):
        code, out, _ = run(capsys, cmd, "--help")
        assert code == 0 and "Example:" in out and "--config" in out and "--json" in out and "--out" in out
    code, out, _ = run(capsys, "trajectory", "--help")
    assert "radius (m)" in out and "(rad/s)" in out  # units survive rich markup (no [m] brackets)


def test_console_script_one_line_error():
    # the installed entry point as a subprocess: no traceback, exit status 2
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from scaralab.cli import main; main(sys.argv[1:])", "ik", "5", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and proc.stderr.startswith("error:")


def test_ik_joint_limits_from_toml(capsys, tmp_path):
    cfg = tmp_path / "limited.toml"
    cfg.write_text("[limits]\nq1_deg = [-90.0, 90.0]\nq2_deg = [0.0, 150.0]\n")
    d = run_json(capsys, "ik", 1.2, 0.5, "--config", cfg)
    assert [s["branch"] for s in d["solutions"]] == ["elbow-down"]  # elbow-up needs q2 < 0
    code, _, err = run(capsys, "ik", 1.2, 0.5, "--branch", "elbow-up", "--config", cfg)
    assert code == 2 and "outside the joint limits" in err and err.count("\n") == 1
    code, _, err = run(
        capsys, "trajectory", "--path", "circle", "--center", "-1.0,0.0", "--radius", 0.3, "--config", cfg
    )
    assert code == 2 and "limits" in err and err.count("\n") == 1


def test_trajectory_with_paper_equations(capsys, tmp_path):
    d = run_json(
        capsys,
        "trajectory",
        "--path",
        "circle",
        "--center",
        "1.0,0.0",
        "--radius",
        0.5,
        "--omega",
        1,
        "--duration",
        1.0,
        "--dt",
        0.1,
        "--method",
        "paper",
        "--paper-printed",
        "--out",
        tmp_path,
    )
    pe = d["paper_equations"]
    assert "as printed" in pe["label"] and len(pe["omega2_rad_s"]) == len(d["t_s"])
    assert np.allclose(kin.wrap_angle(np.subtract(pe["theta2_rad"], d["theta2_rad"]) - np.pi), 0, atol=1e-9)
    assert (tmp_path / "fig10_angular_velocities.svg").exists()
    code, _, err = run(capsys, "trajectory", "--paper-printed")
    assert code == 2 and "--paper-printed" in err


def test_typer_exit_code_reaches_the_shell():
    # A command that ends with typer.Exit(n) must give exit status n through scaralab.cli.main.
    import subprocess
    import sys

    code = (
        "import sys, typer, scaralab.cli as c\n"
        "@c.app.command('exit-three')\n"
        "def _e():\n"
        "    raise typer.Exit(3)\n"
        "c.main(['exit-three'])\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr


def test_printed_ik_undefined_message_names_the_requested_branch(capsys):
    # (1, 1) with Table 1: the printed eq (4) is 0/0 on the elbow-down branch only.
    code, _, err = run(capsys, "ik", "1", "1", "--method", "paper", "--paper-printed", "--branch", "elbow-down")
    assert code == 2 and "for the elbow-down branch" in err and "every branch" not in err
    assert err.count("\n") == 1


def test_trajectory_figures_of_a_path_that_does_not_move_in_x_warn_nothing(tmp_path, capsys):
    # a full circle at 720 rad/s sampled every 10 ms is its start point twice: the tip-path figure's equal
    # aspect used to meet identical x limits and matplotlib warned from inside savefig
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(SystemExit) as exc:
            main(["trajectory", "-o", str(tmp_path), "--end", "1.199,0.8126", "--omega", "720"])
    assert exc.value.code == 0, capsys.readouterr().err
    assert not [str(w.message) for w in caught]
    assert (tmp_path / "tip_path.png").stat().st_size > 0
    from scaralab.plotting.layout import equal_aspect_limits, new_axes

    _, ax = new_axes()
    equal_aspect_limits(ax, [1.5, 1.5], [0.0, 0.0])
    lo, hi = ax.get_xlim()
    assert hi - lo >= 1e-3 * 1.5 and lo < 1.5 < hi, "a degenerate range gets a span around the data"
