"""The simulation evaluations of a study: ``settled_residual`` and ``residual_map`` give, variant by variant, the
numbers of the direct library call (``run_move(..., MoveOptions(integrator="rk4"))``, ``residual_map``) and of
``scaralab move`` / ``scaralab residual-map``; the shaper type is a design variable; the same numbers whatever the chunking and on a
2-worker LocalCluster; Pareto marking, zarr, netCDF and the CLI."""

from __future__ import annotations

import json
import math
import pathlib

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.control.moves import MoveOptions, run_move, standard_cycle_reference
from scaralab.control.residual_map import residual_map
from scaralab.robot import load_robot
from scaralab.studies.execution import open_study, run_study
from scaralab.studies.spec import study_from_dict
from scaralab.vibration.sweeps import vary

INDUSTRIAL = pathlib.Path(__file__).resolve().parents[1] / "data" / "industrial-600.toml"
WINDOW = 0.5  # a short settle window keeps the records (and the test) short


def _residual_study(chunk=4, shapers=("none", "zvd")):
    return {
        "study": {"robot": str(INDUSTRIAL), "model": "flexible-joint-4dof", "chunk": chunk},
        "poses": {"q2_deg": [-150.0, 150.0, 7]},
        "variables": {"payload.mass": {"values": [2.0, 3.0]}, "shaper": {"values": list(shapers)}},
        "evaluations": {"list": ["settled_residual"], "settle_window_s": WINDOW},
        "objectives": {"residual_amplitude_mm": "min", "move_time_s": "min"},
    }


@pytest.fixture(scope="module")
def residual_result():
    return run_study(study_from_dict(_residual_study()), scheduler="sync")


def test_settled_residual_equals_the_direct_library_call(residual_result):
    ds = residual_result.dataset
    assert ds["residual_amplitude_mm"].dims == ("payload.mass", "shaper")
    assert ds["shaper"].values.tolist() == ["none", "zvd"]
    units = {
        "residual_amplitude_mm": "mm",
        "settling_time_s": "s",
        "move_time_s": "s",
        "move_settled": "1",
        "shaper_delay_s": "s",
        "residual_resolution_mm": "mm",
    }
    for name, unit in units.items():
        assert ds[name].attrs["units"] == unit
    assert ds["move_settled"].dtype == bool
    robot = load_robot(INDUSTRIAL)
    for i, m in enumerate((2.0, 3.0)):
        for j, kind in enumerate(("none", "zvd")):
            r = vary(robot, "payload.mass", m)
            ref = run_move(
                r, standard_cycle_reference(r), MoveOptions(shaper=kind, settle_window=WINDOW, integrator="rk4")
            )
            assert ds["residual_amplitude_mm"].values[i, j] == ref.residual_amplitude_mm  # bit for bit
            assert ds["move_time_s"].values[i, j] == ref.cycle_time_s
            assert ds["settling_time_s"].values[i, j] == ref.settling_time_s
            assert ds["residual_resolution_mm"].values[i, j] == ref.resolution_mm
            assert ds["shaper_delay_s"].values[i, j] == ref.shaper.duration
            assert bool(ds["move_settled"].values[i, j]) == ref.settled
    # the shaper removes most of the residual, at the price of its delay
    assert np.all(ds["residual_amplitude_mm"].values[:, 1] < 0.01 * ds["residual_amplitude_mm"].values[:, 0])
    assert np.all(ds["shaper_delay_s"].values[:, 1] > 0) and np.all(ds["shaper_delay_s"].values[:, 0] == 0)


def test_settled_residual_agrees_with_the_adaptive_integrator_of_scaralab_move():
    # the RK4 moves against the default RK45 run: within the RK45 run's resolution (its stated bound)
    robot = load_robot(INDUSTRIAL)
    ref = standard_cycle_reference(robot)
    a = run_move(robot, ref, MoveOptions(settle_window=WINDOW))
    b = run_move(robot, ref, MoveOptions(settle_window=WINDOW, integrator="rk4"))
    assert abs(a.residual_amplitude_mm - b.residual_amplitude_mm) <= a.resolution_mm
    assert b.resolution_mm < a.resolution_mm and a.settling_time_s == b.settling_time_s


def test_pareto_marks_the_shaper_trade_off(residual_result):
    ds = residual_result.dataset
    p = ds["pareto"].values
    res, t = ds["residual_amplitude_mm"].values, ds["move_time_s"].values
    for idx in np.argwhere(p):
        i = tuple(idx)
        assert not np.any((res <= res[i]) & (t <= t[i]) & ((res < res[i]) | (t < t[i])))
    rows = residual_result.pareto_table()
    assert {r["shaper"] for r in rows} == {"none", "zvd"}  # the fastest and the quietest
    csv = residual_result.pareto_csv().splitlines()
    assert csv[0] == "payload.mass,shaper,residual_amplitude_mm,move_time_s" and len(csv) == len(rows) + 1
    assert residual_result.to_dict()["outputs"]["residual_amplitude_mm"]["units"] == "mm"


def test_same_numbers_in_one_task_and_in_two_on_a_local_cluster(residual_result):
    """Tolerance: none — a move's arithmetic does not depend on the other moves of its task."""
    from dask.distributed import Client, LocalCluster

    assert residual_result.computed_blocks == 1
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        far = run_study(study_from_dict(_residual_study(chunk=2)), client)
    assert far.computed_blocks == 2
    for name, var in residual_result.dataset.data_vars.items():
        assert np.array_equal(far.dataset[name].values, var.values, equal_nan=var.dtype.kind == "f"), name


def test_cli_move_prints_the_numbers_of_the_study(residual_result, capsys):
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "move",
                "--config",
                str(INDUSTRIAL),
                "--cycle",
                "standard",
                "--settle-window",
                str(WINDOW),
                "--integrator",
                "rk4",
                "--json",
            ]
        )
    assert exc.value.code == 0
    d = json.loads(capsys.readouterr().out)
    assert load_robot(INDUSTRIAL).payload.mass == 2.0  # the file's payload is the first variant
    ds = residual_result.dataset
    assert d["residual_amplitude_mm"] == ds["residual_amplitude_mm"].values[0, 0]
    assert d["cycle_time_s"] == ds["move_time_s"].values[0, 0]
    assert d["resolution_mm"] == ds["residual_resolution_mm"].values[0, 0]


def test_a_map_grid_without_a_reachable_move_is_refused_naming_the_field():
    from scaralab.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^evaluations.map_grid: 3 points per side give no reachable move"):
        study_from_dict({**_map_study(), "evaluations": {"list": ["residual_map"], "map_grid": 3}})


def _map_study(chunk=4):
    return {
        "study": {"robot": str(INDUSTRIAL), "chunk": chunk},
        "poses": {"q2_deg": [-150.0, 150.0, 7]},
        "variables": {"joints.stiffness[0]": {"values": [5.0e4, 8.0e4]}, "shaper": {"values": ["none", "zvd"]}},
        "evaluations": {"list": ["residual_map"], "map_grid": 4},
        "objectives": {"residual_map_max_mm": "min"},
    }


@pytest.fixture(scope="module")
def map_result():
    return run_study(study_from_dict(_map_study()), scheduler="sync")


def test_residual_map_statistics_equal_the_direct_library_call(map_result):
    ds = map_result.dataset
    assert ds["residual_map_p95_mm"].attrs["units"] == "mm" and ds["residual_map_not_settled"].attrs["units"] == "1"
    robot = load_robot(INDUSTRIAL)
    for i, k in enumerate((5.0e4, 8.0e4)):
        for j, kind in enumerate(("none", "zvd")):
            r = vary(robot, "joints.stiffness[0]", k)
            method = "unshaped" if kind == "none" else "end"
            rmap = residual_map(r, 4, kind="zvd", methods=(method,))
            res = rmap.residual_mm[0]
            assert ds["residual_map_max_mm"].values[i, j] == np.nanmax(res)  # bit for bit
            assert ds["residual_map_mean_mm"].values[i, j] == np.nanmean(res)
            assert ds["residual_map_p95_mm"].values[i, j] == np.nanpercentile(res, 95.0)
            assert ds["residual_map_resolution_mm"].values[i, j] == rmap.resolution_mm
            assert ds["residual_map_not_settled"].values[i, j] == np.sum(~np.isfinite(rmap.settling_s[0]))
    assert np.all(ds["residual_map_max_mm"].values[:, 1] < ds["residual_map_max_mm"].values[:, 0])
    assert ds["pareto"].values[:, 1].any() and not ds["pareto"].values[:, 0].any()


def test_residual_map_study_in_two_tasks_on_threads(map_result):
    ones = run_study(study_from_dict(_map_study(chunk=2)), scheduler="threads", num_workers=2)
    assert ones.computed_blocks == 2 and map_result.computed_blocks == 1
    for name, var in map_result.dataset.data_vars.items():
        assert np.array_equal(ones.dataset[name].values, var.values, equal_nan=var.dtype.kind == "f"), name


def test_cli_residual_map_prints_the_worst_point_of_the_study(map_result, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["residual-map", "--config", str(INDUSTRIAL), "--grid", "4", "--json"])
    assert exc.value.code == 0
    d = json.loads(capsys.readouterr().out)
    worst = {row["method"]: row["worst_residual_mm"] for row in d["summary"]}
    assert load_robot(INDUSTRIAL).joints.stiffness[0] == 5.0e4  # the file's gear is the first variant
    ds = map_result.dataset
    assert worst["unshaped"] == ds["residual_map_max_mm"].values[0, 0]
    assert worst["end"] == ds["residual_map_max_mm"].values[0, 1]


STUDY = """
[study]
name = "shaper and payload"
robot = "{robot}"
model = "flexible-joint-4dof"

[poses]
q2_deg = [-150.0, 150.0, 7]

[variables]
"payload.mass" = {{ values = [2.0, 3.0] }}
shaper = {{ values = ["none", "zvd"] }}

[evaluations]
list = ["modes", "settled_residual"]
settle_window_s = {window}

[objectives]
residual_amplitude_mm = "min"
move_time_s = "min"
"""


def test_cli_study_with_the_simulation_evaluations(tmp_path, capsys, residual_result):
    import xarray as xr

    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(robot=INDUSTRIAL, window=WINDOW))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["study", str(study), "--out", str(out)])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "residual_amplitude_mm" in text and " zvd │" in text and "Pareto set" in text
    lines = (out / "pareto.csv").read_text().splitlines()
    assert lines[0] == "payload.mass,shaper,residual_amplitude_mm,move_time_s"
    assert {ln.split(",")[1] for ln in lines[1:]} == {"none", "zvd"}
    stored = open_study(out / "study.zarr")
    nc = xr.open_dataset(out / "study.nc", engine="h5netcdf").load()
    for back in (stored, nc):
        assert back["shaper"].values.tolist() == ["none", "zvd"]
        assert np.array_equal(
            back["residual_amplitude_mm"].values, residual_result.dataset["residual_amplitude_mm"].values
        )
        assert back["move_time_s"].attrs["units"] == "s"
    with pytest.raises(SystemExit) as exc:
        main(["study", str(study), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["dims"] == {"payload.mass": 2, "shaper": 2}
    assert {r["shaper"] for r in d["pareto"]} == {"none", "zvd"}


def test_default_task_size_of_the_simulation_evaluations():
    from scaralab.studies.evaluations import VARIANTS_PER_TASK

    spec = study_from_dict({k: v for k, v in _residual_study().items()} | {"study": {"robot": str(INDUSTRIAL)}})
    assert spec.chunk == VARIANTS_PER_TASK["settled_residual"]
    modes = study_from_dict(
        {
            "study": {"robot": str(INDUSTRIAL)},
            "poses": {"q2_deg": [-150.0, 150.0, 7]},
            "variables": {"payload.mass": {"values": [1.0]}},
        }
    )
    assert modes.chunk > 1000 and not modes.options  # the pose evaluations keep their task size and digest
    assert math.isfinite(spec.options["move_duration_s"]) and spec.options["law"] == "quintic"
