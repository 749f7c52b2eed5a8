"""``scaralab study``: JSON with units, the files of --out, --resume, and bad study files (one line, exit 2,
naming the field) refused before any work."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scaralab.cli import main

GRID = """
[study]
name = "payload and stiffness"
model = "flexible-joint"
chunk = 2

[poses]
q2_deg = [-120.0, 120.0, 25]

[variables]
"payload.mass" = { values = [0.0, 0.5, 1.0] }
"joints.stiffness[1]" = { grid = [800.0, 1200.0, 2] }

[evaluations]
list = ["modes", "tip_compliance"]

[constraints]
first_frequency_hz = { min = 2.0 }

[objectives]
first_frequency_hz = "max"
tip_compliance_max_m_per_n = "min"
"""

UQ = """
[study]
robot = "robot.toml"

[poses]
q2_deg = [-150.0, 150.0, 21]

[variables]
"joints.stiffness[0]" = { dist = "lognormal", median = 1000.0, sigma_log = 0.1, bounds = [800.0, 1300.0] }
"payload.mass" = { dist = "normal", mean = 0.5, std = 0.1, bounds = [0.0, 1.0] }

[sampling]
method = "lhs"
n = 40
seed = 3

[evaluations]
list = ["modes", "resonance"]
excitation_hz = [1.0, 1.5]

[uq]
methods = ["mc", "pce"]
order = 2
outputs = ["first_frequency_hz", "resonance_margin"]
"""


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def _file(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_study_json_and_out_files_then_resume(tmp_path, capsys):
    from scaralab.robot import Scara
    from scaralab.vibration.pose_maps import pose_frequencies_hz

    study = _file(tmp_path, GRID)
    out = tmp_path / "out"
    code, text, err = run(["study", str(study), "--json", "--out", str(out)], capsys)
    assert code == 0, err
    data = json.loads(text)
    assert data["dims"] == {"payload.mass": 3, "joints.stiffness[1]": 2} and data["variants"] == 6
    assert data["outputs"]["first_frequency_hz"]["units"] == "Hz"
    assert data["blocks_computed"] == 3 and data["blocks_skipped"] == 0
    assert "note: study.robot not given" in err  # the default robot is announced
    q2 = np.radians(np.linspace(-120, 120, 25))
    lowest = pose_frequencies_hz(
        Scara.paper().replace_path("payload.mass", 1.0).replace_path("joints.stiffness[1]", 800.0), q2
    )[:, 0].min()
    assert data["outputs"]["first_frequency_hz"]["min"] == pytest.approx(lowest, rel=1e-12)
    assert data["pareto_variants"] == len(data["pareto"]) >= 1
    for name in ("study.zarr", "study.nc", "main_effects.png", "main_effects.svg", "pareto.csv"):
        assert (out / name).exists(), name
    assert (out / "pareto.csv").read_text().splitlines()[
        0
    ] == "payload.mass,joints.stiffness[1],first_frequency_hz,tip_compliance_max_m_per_n"
    # the store is never overwritten: a second run needs --resume, which recomputes nothing
    code, _, err = run(["study", str(study), "--out", str(out)], capsys)
    assert code == 2 and err.count("\n") == 1 and "--resume" in err
    code, text, err = run(["study", str(study), "--out", str(out), "--resume", "--json"], capsys)
    assert code == 0, err
    again = json.loads(text)
    assert again["blocks_computed"] == 0 and again["blocks_skipped"] == 3
    assert again["outputs"] == data["outputs"]


def test_uq_study_plain_text_and_sobol_figure(tmp_path, capsys):
    (tmp_path / "robot.toml").write_text("[joints]\nstiffness = [1000.0, 600.0]\n[payload]\nmass = 0.5\n")
    study = _file(tmp_path, UQ)
    out = tmp_path / "uq"
    code, text, err = run(["study", str(study), "--out", str(out)], capsys)
    assert code == 0, err
    assert "note: study.robot robot.toml: Table 1 defaults stand in for" in err and "drives.kp" in err
    assert "uncertainty of first_frequency_hz [Hz]" in text and "Sobol indices of first_frequency_hz" in text
    assert "joints.stiffness[0]" in text and "PCE leave-one-out error" in text
    assert (out / "sobol.png").exists() and (out / "main_effects.png").exists()
    import xarray as xr

    ds = xr.open_dataset(out / "study.nc", engine="h5netcdf").load()
    assert ds["sobol_total"].dims == ("uq_method", "output", "parameter")
    assert ds["payload.mass"].values.min() >= 0.0 and ds["payload.mass"].values.max() <= 1.0


BAD = [
    ('[variables]\n"link1.colour" = { values = [1.0] }\n', "link1.colour"),
    ('[variables]\n"joints.stiffness[2]" = { values = [1.0] }\n', "joints.stiffness[2]"),
    ('[variables]\n"link1.mass" = { values = [1.0, -2.0] }\n', "link1.mass"),
    ('[variables]\n"link1.mass" = { grid = [1.0, 2.0] }\n', "variables.link1.mass.grid"),
    ('[variables]\n"link1.mass" = { dist = "normal", mean = 1.0 }\n', "variables.link1.mass.std"),
    ('[variables]\n"link1.mass" = { dist = "normal", mean = 1.0, std = 0.5 }\n', "give it bounds"),
    ('[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["residual_mapp"]\n', "evaluations.list"),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["residual_map"]\nmap_grid = 1\n',
        "evaluations.map_grid",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["residual_map"]\nmap_grid = 3.5\n',
        "evaluations.map_grid",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["residual_map"]\nmap_method = "unshaped"\n',
        "evaluations.map_method",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["residual_map"]\nmap_window_s = 0.0\n',
        "evaluations.map_window_s",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["modes"]\nmap_grid = 5\n',
        "evaluations.map_grid: only the residual_map",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nlaw = "linear"\n',
        "evaluations.law",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nmove_from = [0.3, 0.1]\n',
        "evaluations.move_from",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nmove_from = [0.3, 0.1]\nmove_to = [9.0, 9.0]\n',
        "evaluations.move_from",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nmove_duration_s = -1.0\n',
        "evaluations.move_duration_s",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nsettle_window_s = 100.0\n',
        "evaluations.settle_window_s",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nband_mm = 0.0\n',
        "evaluations.band_mm",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nbranch = "up"\n',
        "evaluations.branch",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["settled_residual"]\nshaper = "mzv"\n',
        "evaluations.shaper",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n"shaper" = { values = ["none", "mzv"] }\n[evaluations]\nlist = ["settled_residual", "residual_map"]\n',
        "variables.shaper.values[1]",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n"shaper" = { values = ["zvd", "zvd"] }\n[evaluations]\nlist = ["residual_map"]\n',
        "variables.shaper",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n"shaper" = { values = [1.0] }\n[evaluations]\nlist = ["residual_map"]\n',
        "variables.shaper.values",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n"shaper" = { values = ["zvd"] }\n[evaluations]\nlist = ["modes"]\n',
        "variables.shaper",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n"shaper" = { values = ["zvd"] }\n[evaluations]\nlist = ["cycle_time"]\nshaper = "zv"\n',
        "evaluations.shaper",
    ),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[evaluations]\nlist = ["resonance"]\n',
        "evaluations.excitation_hz",
    ),
    ('[variables]\n"link1.mass" = { values = [1.0] }\n[objectives]\ncycle_time_s = "min"\n', "objectives.cycle_time_s"),
    (
        '[variables]\n"link1.mass" = { values = [1.0] }\n[constraints]\nreach_m = { at_least = 0.6 }\n',
        "constraints.reach_m",
    ),
    ('[variables]\n"link1.mass" = { values = [1.0] }\n[uq]\nmethods = ["mc"]\n', "[uq]"),
    ('[study]\nmodel = "paper"\n[variables]\n"link1.mass" = { values = [1.0] }\n', "study.model"),
    ('[study]\nrobot = "missing.toml"\n[variables]\n"link1.mass" = { values = [1.0] }\n', "study.robot"),
    ('[studdy]\nname = "x"\n', "[studdy]"),
    ("[variables]\n", "[variables]"),
    ("[variables\n", "malformed TOML"),
    (
        '[variables]\n"link1.mass" = { dist = "normal", mean = 1.0, std = 0.1, bounds = [0.5, 1.5] }\n'
        "[sampling]\nn = 1\n",
        "sampling.n",
    ),
]


@pytest.mark.parametrize("text, field", BAD, ids=[f for _, f in BAD])
def test_bad_study_files_one_line_exit_2_naming_the_field(tmp_path, capsys, text, field):
    study = _file(tmp_path, text)
    out = tmp_path / "never"
    code, stdout, err = run(["study", str(study), "--out", str(out)], capsys)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("error: ") and field in err, err
    assert "Traceback" not in err and not out.exists()  # refused before any work


def test_bad_flags(tmp_path, capsys):
    study = _file(tmp_path, GRID)
    code, _, err = run(["study", str(study), "--resume"], capsys)
    assert code == 2 and "--resume" in err and err.count("\n") == 1
    code, _, err = run(["study", str(study), "--scheduler", "fast"], capsys)
    assert code == 2 and "--scheduler" in err and err.count("\n") == 1
    code, _, err = run(["study", str(tmp_path / "nope.toml")], capsys)
    assert code == 2 and "nope.toml" in err and err.count("\n") == 1
    code, _, err = run(["study", str(study), "--out", str(tmp_path / "o"), "--resume"], capsys)
    assert code == 2 and "nothing to resume" in err


def test_help_has_an_example(capsys):
    code, text, _ = run(["study", "--help"], capsys)
    assert code == 0 and "Example: scaralab study" in text and "--scheduler" in text and "--resume" in text
