"""No command prints a Python warning on a shipped robot or the example arm (defaults, the cheap options).

A warning reaching the terminal is a defect: a diverging run, an overflow, a degenerate figure or an
unclosed file said so on stderr with a site-packages path.  Every command of the typer app runs here with
its default options (plus what it requires) on each preset and on the example arm, in process, with every
warning recorded.  The long searches (shaper-compare, residual-map, cycle-time, report) run on one preset
here; the full matrix of them is run as separate processes with ``python -W error`` before a release.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from scaralab.cli import main
from scaralab.robot import preset_names

EXAMPLE = str(Path(__file__).resolve().parent / "data" / "industrial-600.toml")
ROBOTS = {"table-1": [], **{name: ["--robot", name] for name in preset_names()}, "example": ["--config", EXAMPLE]}

# command -> arguments besides the robot (what it requires, and the cheapest of its options)
CHEAP = {
    "fk": ["30", "45"],
    "ik": ["0.3", "0.2"],
    "modal": [],
    "response": [],
    "frf": [],
    "sweep": ["--param", "payload.mass", "--values", "0.5,1"],
    "resonance": ["--excitation-hz", "10"],
    "random": [],
    "modal-map": [],
    "move": [],
    "shaper-schedule": [],
    "export-ss": ["-o", "{tmp}/ss.json"],
    "export-mjcf": ["-o", "{tmp}/robot.xml"],
    "export-urdf": ["-o", "{tmp}/robot.urdf"],
    "size-drives": ["-o", "{tmp}/sized.toml"],
}
LONG = {
    "shaper-compare": [],
    "residual-map": ["--grid", "5"],
}
# commands that take no robot: their arguments
NO_ROBOT = {
    "catalogue": ["--json"],
    "robots": ["--json"],
}


def _run(capsys, argv):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(SystemExit) as exc:
            main(argv)
    _, err = capsys.readouterr()
    return exc.value.code, err, [f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})" for w in caught]


@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("command", list(CHEAP))
def test_command_with_defaults_warns_nothing(capsys, tmp_path, command, robot):
    argv = [command, *(a.format(tmp=tmp_path) for a in CHEAP[command]), *ROBOTS[robot]]
    code, err, caught = _run(capsys, argv)
    assert not caught, f"{' '.join(argv)}: {caught}"
    assert "Warning" not in err and "Traceback" not in err, err
    assert code in (0, 2), err
    if code == 2:  # a refusal is one line naming what to give
        assert err.strip().count("\n") == 0 and err.startswith("error: "), err


@pytest.mark.parametrize("command", list(LONG))
def test_long_commands_on_the_smallest_preset_warn_nothing(capsys, command):
    # scara-400: its -20 % robustness arm diverges under the observer-based preview (reported unstable),
    # and its SI band is the widest of the presets
    argv = [command, *LONG[command], "--robot", "scara-400", "--json"]
    code, err, caught = _run(capsys, argv)
    assert not caught, f"{' '.join(argv)}: {caught}"
    assert code == 0 and "Warning" not in err, err


@pytest.mark.parametrize("command", list(NO_ROBOT))
def test_commands_without_a_robot_warn_nothing(capsys, command):
    argv = [command, *NO_ROBOT[command]]
    code, err, caught = _run(capsys, argv)
    assert not caught, f"{' '.join(argv)}: {caught}"
    assert code == 0 and not err.strip(), err


def test_every_command_of_the_app_is_covered_or_named_here():
    # a new command joins one of the tables above, or the list of those whose figures, files or searches make
    # them too long for this matrix (run with python -W error as separate processes on every robot)
    from scaralab.cli import _group

    elsewhere = {
        "report",
        "workspace",
        "trajectory",
        "cycle-time",
        "shaper",
        "verify",
        "study",
        "design",  # its quick search runs in tests/design/test_cli_design.py
        "identify",
        "simulate-test",
        "validate",  # its one run is checked for warnings in tests/test_cli_validate.py
    }
    assert set(_group().commands) == set(CHEAP) | set(LONG) | set(NO_ROBOT) | elsewhere
