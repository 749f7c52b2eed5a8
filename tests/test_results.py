"""Results across the wings: their arrays are frozen, the tables are built by the results (``to_csv()``), and the
command line only writes them."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from scaralab import kinematics
from scaralab.control.moves import MoveOptions, run_move, standard_cycle_reference
from scaralab.control.residual_map import residual_map
from scaralab.control.shapers import sensitivity_curves, zvd
from scaralab.models import ModelOptions, build_system
from scaralab.robot import Scara, load_preset
from scaralab.vibration.identify import identify, simulate_test
from scaralab.vibration import (
    apply_damping,
    first_frequency_map,
    frequencies_vs_q2,
    frequency_response,
    free_response,
    modal_analysis,
    parameter_grid,
    parameter_sweep,
    random_response,
    resonance_check,
    tip_compliance,
    white_noise,
)
from scaralab.vibration.frf import frequency_grid

SRC = Path(__file__).resolve().parents[1] / "src" / "scaralab"


def _walk(obj, path, seen):
    """Every (path, ndarray) reachable through dataclass fields, tuples, lists and dicts."""
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        yield path, obj
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            yield from _walk(getattr(obj, f.name), f"{path}.{f.name}", seen)
    elif isinstance(obj, (tuple, list)):
        for i, x in enumerate(obj):
            yield from _walk(x, f"{path}[{i}]", seen)
    elif isinstance(obj, dict):
        for k, x in obj.items():
            yield from _walk(x, f"{path}[{k!r}]", seen)


@pytest.fixture(scope="module")
def results():
    paper = Scara.paper()
    arm = load_preset("scara-400")
    system = build_system(paper, "paper")
    damped = apply_damping(system, damping_ratio=0.02)
    fj = build_system(arm, "flexible-joint-4dof", ModelOptions(q2=1.0))
    f = frequency_grid(system, points=50)
    truth = paper.replace_path("joints.damping", (3.0, 1.0))
    tap_test = simulate_test(truth, [(0.0, math.radians(q)) for q in (45.0, 90.0, 135.0)], noise_db=-40.0, seed=4)
    out = {
        "modal": modal_analysis(system),
        "modal_damped": modal_analysis(damped),
        "modal_4dof": modal_analysis(fj),
        "free": free_response(system, np.linspace(0.0, 1.0, 50), q0=[0.01, 0.0]),
        "frf": frequency_response(system, 2 * np.pi * f, np.array([0.0, 1.0])),
        "sweep": parameter_sweep(paper, "payload.mass", [0.1, 0.5], "paper"),
        "grid": parameter_grid(paper, ("payload.mass", "link1.mass"), [0.1, 0.5], [1.0, 2.0], "paper"),
        "resonance": resonance_check(system, [0.3]),
        "random": random_response(damped, white_noise(1.0), np.array([0.0, 1.0]), points=200),
        "pose_sweep": frequencies_vs_q2(arm, "flexible-joint", n=19),
        "modal_map": first_frequency_map(arm, n=9),
        "tip": tip_compliance(fj),
        "ik": kinematics.inverse(paper, [1.2, 3.0], [0.5, 0.0], "elbow-up"),
        "circle": kinematics.to_joint(paper, kinematics.circle((1.0, 1.0), 0.3, 1.0, 1.0, dt=0.01)),
        "shaper": zvd(10.0, 0.05),
        "curves": sensitivity_curves(10.0, 0.05),
        "move": run_move(arm, standard_cycle_reference(arm), MoveOptions(settle_window=0.3)),
        "move_rk4": run_move(arm, standard_cycle_reference(arm), MoveOptions(settle_window=0.3, integrator="rk4")),
        "map": residual_map(arm, 4, methods=("unshaped",), window=0.3),
        "identified": identify(truth.replace_path("joints.stiffness", (700.0, 1500.0)), tap_test.poses),
        "tap_test": tap_test,
    }
    return out


def test_every_array_of_a_result_is_read_only(results):
    checked = 0
    for name, res in results.items():
        for path, arr in _walk(res, name, set()):
            assert not arr.flags.writeable, path
            with pytest.raises(ValueError):
                arr.flat[0] = 0  # a result cannot be changed after the fact
            checked += 1
    assert checked > 100


def test_freezing_leaves_the_callers_arrays_writable():
    t = np.linspace(0.0, 1.0, 20)
    res = free_response(build_system(Scara.paper(), "paper"), t, q0=[0.01, 0.0])
    assert t.flags.writeable and not res.t.flags.writeable
    t[0] = -1.0  # the caller's array is still the caller's
    assert dataclasses.replace(res, label="again").t.flags.writeable is False


TABLES = (
    "modal",
    "free",
    "frf",
    "sweep",
    "grid",
    "resonance",
    "random",
    "pose_sweep",
    "modal_map",
    "circle",
    "move",
    "map",
)


@pytest.mark.parametrize("name", TABLES)
def test_results_that_hold_a_table_build_their_csv(results, name):
    text = results[name].to_csv()
    lines = text.splitlines()
    assert text.endswith("\n") and len(lines) >= 2
    assert len({line.count(",") for line in lines if '"' not in line}) == 1  # a rectangular table


def test_the_command_line_assembles_no_csv():
    # the library builds every table (to_csv, outputs.csv_text / csv_records); the command line only writes it
    patterns = [r"csv\.writer", r"savetxt", r"einsum", r'",".join', r"'\,'\.join", r"import csv\b"]
    for path in sorted((SRC / "cli").glob("*.py")):
        text = path.read_text()
        for pat in patterns:
            assert not re.search(pat, text), f"{path.name}: {pat}"


def test_the_report_writes_the_results_tables():
    # the report's data files are the results' own to_csv(); the one CSV it writes itself is the errata table
    # of report/kinematics.py (quoted text from the paper, not a result)
    for path in sorted((SRC / "report").glob("*.py")):
        text = path.read_text()
        found = [pat for pat in (r"csv\.writer", r"savetxt", r'",".join\(f"') if re.search(pat, text)]
        assert found == ([r"csv\.writer"] if path.name == "kinematics.py" else []), f"{path.name}: {found}"


def test_a_cli_table_is_the_results_csv(tmp_path, capsys):
    from scaralab.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["modal", "--damping-ratio", "0.02", "--out", str(tmp_path)])
    assert exc.value.code == 0
    capsys.readouterr()
    written = (tmp_path / "modes.csv").read_text()
    assert written.splitlines()[0].startswith("mode,f [Hz],omega [rad/s],phi_theta1")
    assert written.splitlines()[0].endswith("zeta approx.")  # damped: the modal approximation
    res = modal_analysis(build_system(Scara.paper(), "paper"))
    assert written.splitlines()[1].split(",")[1] == res.to_csv().splitlines()[1].split(",")[1]
    assert (tmp_path / "poles.csv").read_text().startswith("pole,kind,")


def test_one_name_per_concept_across_the_modal_results():
    # docs' names table (architecture.md): φ is mode_shapes, its tool-point motion tip_shapes; ωn natural_frequencies
    from scaralab.models.flexible_link import FlexibleLinkModes
    from scaralab.vibration import GridResult, ModalResult, PoseSweepResult, SweepResult, TipModes

    for cls in (ModalResult, PoseSweepResult, SweepResult, GridResult, TipModes, FlexibleLinkModes):
        names = {f.name for f in dataclasses.fields(cls)}
        assert "mode_shapes" in names, cls.__name__
        assert not names & {"shapes", "tip_mode_shapes", "phi", "eigvals", "omega"}, cls.__name__
        assert names & {"natural_frequencies", "natural_frequencies_hz"}, cls.__name__
