"""docs/studies.md agrees with the code: its study files parse, and the worked design study's numbers are
what ``scaralab study`` computes today."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from scaralab.studies.execution import run_study
from scaralab.studies.spec import load_study

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_the_documented_study_files_parse_and_are_shown_as_shipped():
    text = (DOCS / "studies.md").read_text()
    for name in ("link_split.toml", "tolerances.toml"):
        spec = load_study(DOCS / "studies" / name)
        assert spec.robot.name == "industrial 600 mm SCARA"
    shipped = (DOCS / "studies" / "link_split.toml").read_text()
    assert shipped[shipped.index("[study]") :].strip() in text  # the file as it is, in the worked example


def test_the_worked_design_study_numbers():
    text = (DOCS / "studies.md").read_text()
    res = run_study(load_study(DOCS / "studies" / "link_split.toml"), scheduler="sync")
    d = res.to_dict()
    assert f"invalid {d['invalid_variants']}, feasible {d['feasible_variants']}, Pareto {d['pareto_variants']}" in text
    f = d["outputs"]["first_frequency_hz"]
    assert re.search(rf"first_frequency_hz\s+│ Hz\s+│\s+{f['min']:.6g} │\s+{f['max']:.6g}", text)
    rows = res.pareto_table()
    best = max(rows, key=lambda r: r["first_frequency_hz"])
    assert (best["link1.length"], best["link2.length"]) == (0.4, 0.2)
    assert f"{best['first_frequency_hz']:.6g}" in text
    assert np.all(res.dataset["worst_q2_deg"].values == 0.0)  # "always at the stretched arm"


def test_the_worked_study_of_moves_is_shown_as_shipped_and_its_cycle_numbers_hold():
    text = (DOCS / "studies.md").read_text()
    shipped = (DOCS / "studies" / "shaper_gear.toml").read_text()
    assert shipped[shipped.index("[study]") :].strip() in text
    spec = load_study(DOCS / "studies" / "shaper_gear.toml")
    assert spec.options["band_mm"] == 0.01 and spec.options["map_grid"] == 5
    # the cycle part of the study (the maps are checked against residual_map in test_simulation_evaluations)
    cycle = dataclasses.replace(spec, evaluations=("settled_residual",), objectives=(("move_time_s", "min"),))
    ds = run_study(cycle, scheduler="sync").dataset
    assert np.all(ds["settling_time_s"].values == 0.0) and ds["residual_amplitude_mm"].values.max() < 1e-3
    for k, kind in ((5.0e4, "zv"), (5.0e4, "zvd"), (8.0e4, "zv"), (8.0e4, "zvd")):
        t = float(ds["move_time_s"].sel({"joints.stiffness[0]": k, "shaper": kind}))
        assert re.search(rf"│\s+{k:g} │\s+{kind} │\s+{t:.6g} │", text), (k, kind, t)
