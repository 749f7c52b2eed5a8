"""The flexible-link models through the command line: modal (converged frequencies, participation),
frf, modal-map, --z-m, and the refusals (one line, exit 2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.models import flexible_link as fl
from scaralab.models.registry import ModelOptions, build_system
from scaralab.robot import Scara, load_robot
from scaralab.vibration.modal import modal_analysis
from scaralab.vibration.pose_maps import pose_frequencies_hz

# the example user robot (/work/shared/examples/industrial-600.toml), as copied into the tests
INDUSTRIAL = str(Path(__file__).resolve().parents[1] / "data" / "industrial-600.toml")
# plausible bending stiffness: cast/box-section aluminium links, a 20-25 mm steel spline shaft
BENDING = {"link1": 5.0e4, "link2": 3.0e4, "quill": 2.0e3}


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


@pytest.fixture
def flexible_config(tmp_path):
    """industrial-600.toml with bending_stiffness added to [link1], [link2] and [quill]."""
    lines = []
    table = None
    for line in open(INDUSTRIAL, encoding="utf-8").read().splitlines():
        lines.append(line)
        if line.startswith("["):
            table = line.strip("[] ")
            if table in BENDING:
                lines.append(f"bending_stiffness = {BENDING[table]}")
    path = tmp_path / "industrial-flex.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_modal_json_converged_frequencies_and_participation(flexible_config, capsys):
    code, out, _ = run(
        [
            "modal",
            "--model",
            "flexible-link",
            "--config",
            str(flexible_config),
            "--q2-deg",
            "45",
            "--z-m",
            "-0.15",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    data = json.loads(out)
    f = np.array(data["natural_frequencies_hz"])
    assert f.size == data["converged_modes"] == 2 + 4
    # converged to 0.1 %: against a mesh four times finer (full finite-element model)
    robot = load_robot(flexible_config)
    assert robot.link1.bending_stiffness == BENDING["link1"]
    n_el = data["n_elements_per_beam"]
    fine = fl.frequencies_hz(fl.build_model(robot, "flexible-link", 4 * n_el, z=-0.15), math.radians(45))[: f.size]
    assert f == pytest.approx(fine, rel=1e-3)
    part = data["participation"]
    assert set(part) == set(fl.PARTICIPATION_NAMES)
    total = sum(np.array(v) for v in part.values())
    assert np.allclose(total, 1.0)
    assert data["convergence"]["converged"] and data["convergence"]["cb_modes_per_beam"] is not None
    assert len(data["dominant"]) == f.size and "quill_bending" in data["dominant"]
    assert data["quill_free_length_m"] == pytest.approx(0.15)


def test_modal_text_and_figure(flexible_config, tmp_path, capsys):
    out_dir = tmp_path / "out"
    code, out, _ = run(
        [
            "modal",
            "--model",
            "flexible-link-4dof",
            "--config",
            str(flexible_config),
            "--q2-deg",
            "90",
            "--z-m",
            "-0.2",
            "--out",
            str(out_dir),
        ],
        capsys,
    )
    assert code == 0 and "link1" in out and "servo" in out and "strain-energy shares in %" in out
    for name in ("mode_shapes.png", "mode_shapes.svg", "modes.csv"):
        assert (out_dir / name).stat().st_size > 0


def test_table1_without_bending_data_is_the_flexible_joint_model(capsys):
    code, out, _ = run(["modal", "--model", "flexible-link", "--q2-deg", "60", "--json"], capsys)
    assert code == 0
    got = json.loads(out)["natural_frequencies_hz"]
    ref = modal_analysis(build_system(Scara.paper(), "flexible-joint", ModelOptions(q2=math.radians(60)))).freq_hz
    assert got == pytest.approx(ref, rel=1e-12)


def test_table1_with_bending_lowers_the_frequencies(tmp_path, capsys):
    cfg = tmp_path / "t1.toml"
    cfg.write_text("[link1]\nbending_stiffness = 2.0e3\n[link2]\nbending_stiffness = 2.0e3\n", encoding="utf-8")
    code, out, _ = run(["modal", "--model", "flexible-link", "--config", str(cfg), "--q2-deg", "60", "--json"], capsys)
    assert code == 0
    got = np.array(json.loads(out)["natural_frequencies_hz"])
    rigid = modal_analysis(build_system(Scara.paper(), "flexible-joint", ModelOptions(q2=math.radians(60)))).freq_hz
    assert got.size == 4 and np.all(got[:2] < rigid)


def test_frf_accepts_the_model_and_peaks_at_the_modes(flexible_config, capsys):
    code, out, _ = run(
        [
            "frf",
            "--model",
            "flexible-link",
            "--config",
            str(flexible_config),
            "--q2-deg",
            "60",
            "--z-m",
            "-0.1",
            "--damping-ratio",
            "0.02",
            "--f-max-hz",
            "400",
            "--points",
            "800",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    data = json.loads(out)
    robot = load_robot(flexible_config)
    sys = build_system(robot, "flexible-link", ModelOptions(q2=math.radians(60), z=-0.1))
    fn = modal_analysis(sys).freq_hz
    peaks = np.array(
        data["peaks_hz"]["tip_x"] if "tip_x" in data.get("peaks_hz", {}) else sum(data["peaks_hz"].values(), [])
    )
    low = fn[fn < 400]
    assert low.size >= 2
    for f in low[:2]:
        assert np.min(np.abs(peaks - f)) / f < 0.02


def test_modal_map_accepts_the_model(flexible_config, capsys):
    code, out, _ = run(
        [
            "modal-map",
            "--model",
            "flexible-link",
            "--config",
            str(flexible_config),
            "--grid",
            "7",
            "--q2-points",
            "5",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    data = json.loads(out)
    robot = load_robot(flexible_config)
    expected = pose_frequencies_hz(robot, np.radians(data["q2_deg"]), "flexible-link")
    assert np.allclose(data["sorted_frequencies_hz"], expected, rtol=1e-9)
    # the links lower the first frequency against the rigid-link arm at every elbow angle
    rigid = pose_frequencies_hz(robot, np.radians(data["q2_deg"]), "flexible-joint")
    assert np.all(np.array(data["sorted_frequencies_hz"])[:, 0] < rigid[:, 0])
    assert data["tip_compliance_principal_m_per_n"] is not None


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["modal", "--model", "flexible-joint", "--z-m", "-0.1"], "--z-m"),
        (["modal", "--model", "flexible-link", "--z-m", "-0.5"], "--z-m"),
        (["modal", "--model", "flexible-link", "--z-m", "0.1"], "--z-m"),
        (["modal", "--model", "flexible-link", "--z-m", "nan"], "--z-m"),
        (["export-mjcf", "--model", "flexible-link", "-o", "{tmp}/x.xml"], "--model"),
        (["export-mjcf", "--model", "flexible-link-4dof", "-o", "{tmp}/x.xml"], "--model"),
    ],
)
def test_refusals_are_one_line(argv, needle, tmp_path, capsys):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, _, err = run(argv, capsys)
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err
    assert not (tmp_path / "x.xml").exists()


@pytest.mark.parametrize(
    "text, field",
    [
        ("[link1]\nbending_stiffness = -1.0\n", "link1.bending_stiffness"),
        ("[quill]\nbending_stiffness = 0.0\n", "quill.bending_stiffness"),
        ("[link2]\nbending_stiffness = 1.0e4\ncom = 0.0\n", "link2.com"),
        ("[link1]\nbending_stiffness = 1.0e4\ninertia_zz = 0.0\n", "link1.inertia_zz"),
        ("[quill]\nbending_stiffness = 1.0e3\nmass = 0.0\n", "quill.mass"),
    ],
)
def test_bad_bending_data_refused_by_name(text, field, tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text, encoding="utf-8")
    code, _, err = run(["modal", "--model", "flexible-link", "--config", str(cfg), "--z-m", "-0.1"], capsys)
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_sweep_over_bending_stiffness(flexible_config, capsys):
    code, out, _ = run(
        [
            "sweep",
            "--model",
            "flexible-link",
            "--config",
            str(flexible_config),
            "--param",
            "link1.bending_stiffness",
            "--values",
            "1e4,1e5,1e7",
            "--q2-deg",
            "30",
            "--json",
        ],
        capsys,
    )
    assert code == 0
    f = np.array(json.loads(out)["natural_frequencies_hz"])
    assert np.all(np.diff(f[:, :2], axis=0) > 0)  # stiffer link 1: higher modes
    robot = load_robot(flexible_config).replace_path("link1.bending_stiffness", 1e4)
    sys = build_system(robot, "flexible-link", ModelOptions(q2=math.radians(30)))
    nc = sys.metadata["converged_modes"]
    # one shared mesh and reduction, at least as fine as each value's own: the same converged frequencies
    assert f[0, :nc] == pytest.approx(modal_analysis(sys).freq_hz[:nc], rel=2e-4)


def test_modal_map_table1_without_bending_is_the_flexible_joint_map(capsys):
    code, out, _ = run(["modal-map", "--model", "flexible-link", "--grid", "5", "--q2-points", "5", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    ref = pose_frequencies_hz(Scara.paper(), np.radians(data["q2_deg"]), "flexible-joint")
    assert np.allclose(data["sorted_frequencies_hz"], ref, rtol=1e-12)


def test_modal_map_with_the_quill_extended(flexible_config, capsys):
    args = [
        "modal-map",
        "--model",
        "flexible-link",
        "--config",
        str(flexible_config),
        "--grid",
        "5",
        "--q2-points",
        "5",
        "--json",
    ]
    code, out, _ = run(args + ["--z-m", "-0.2"], capsys)
    assert code == 0
    ext = json.loads(out)
    code, out, _ = run(args, capsys)
    top = json.loads(out)
    assert ext["z_m"] == -0.2 and top["z_m"] == 0.0
    robot = load_robot(flexible_config)
    assert np.allclose(
        ext["sorted_frequencies_hz"],
        pose_frequencies_hz(robot, np.radians(ext["q2_deg"]), "flexible-link", z=-0.2),
        rtol=1e-9,
    )
    # the extended quill adds its bending modes: more coordinates, a softer tool point
    assert np.array(ext["sorted_frequencies_hz"]).shape[1] > np.array(top["sorted_frequencies_hz"]).shape[1]
    assert (
        np.array(ext["tip_compliance_principal_m_per_n"])[2, 1]
        > np.array(top["tip_compliance_principal_m_per_n"])[2, 1]
    )
    code, _, err = run(["modal-map", "--z-m", "-0.1"], capsys)
    assert code == 2 and "--z-m" in err


def test_flexible_link_on_a_robot_without_beam_data_says_every_beam_is_rigid(flexible_config, capsys):
    # the example robot file gives no bending_stiffness: the model runs, and stderr says what stood in
    code, out, err = run(["modal", "--model", "flexible-link", "--config", INDUSTRIAL, "--json"], capsys)
    assert code == 0, err
    json.loads(out)
    assert "no [link1], [link2] or [quill] bending_stiffness" in err and "every beam is rigid" in err
    code, out, err = run(["modal", "--model", "flexible-link", "--config", str(flexible_config), "--json"], capsys)
    assert code == 0, err
    assert "bending_stiffness" not in err
