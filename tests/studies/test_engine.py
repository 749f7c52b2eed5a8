"""The study engine: evaluations equal the library analyses variant by variant, dask in process and on a
2-worker LocalCluster give the same numbers, an interrupted zarr study resumes without recomputing
finished blocks, constraints and the Pareto set, netCDF round trip."""

from __future__ import annotations

import pathlib

import itertools
import math

import numpy as np
import pytest

from scaralab.errors import ConfigError
from scaralab.robot import Scara, load_robot
from scaralab.studies import evaluations
from scaralab.studies.execution import open_study, run_study
from scaralab.studies.results import pareto_mask
from scaralab.studies.spec import study_from_dict
from scaralab.vibration.pose_maps import pose_frequencies_hz
from scaralab.vibration.sweeps import vary
from scaralab.vibration.tip_response import pose_tip_compliance

INDUSTRIAL = str(pathlib.Path(__file__).resolve().parents[1] / "data" / "industrial-600.toml")


def _industrial_path():
    from pathlib import Path

    return Path(INDUSTRIAL)  # shipped in tests/data: a missing file fails the test


def _grid_study(robot_file=None, model="flexible-joint", chunk=4):
    study = {"model": model, "chunk": chunk}
    if robot_file:
        study["robot"] = str(robot_file)
    return {
        "study": study,
        "poses": {"q2_deg": [-150.0, 150.0, 31]},
        "variables": {
            "link1.length": {"grid": [0.25, 0.40, 4]},
            "joints.stiffness[0]": {"values": [1.5e4, 2.5e4, 3.5e4]},
        },
        "evaluations": {
            "list": ["modes", "worst_pose", "tip_compliance", "resonance"],
            "excitation_hz": [4.0, 6.0],
            "harmonics": 2,
        },
        "constraints": {"reach_m": {"min": 0.6}},
        "objectives": {"first_frequency_hz": "max", "tip_compliance_max_m_per_n": "min"},
    }


@pytest.mark.parametrize("model", ["flexible-joint", "flexible-joint-4dof"])
def test_outputs_equal_the_library_analyses_of_each_variant(model):
    path = _industrial_path()
    spec = study_from_dict(_grid_study(path, model))
    ds = run_study(spec, scheduler="sync").dataset
    robot = load_robot(path)
    q2 = np.radians(np.linspace(-150.0, 150.0, 31))
    assert ds["first_frequency_hz"].dims == ("link1.length", "joints.stiffness[0]")
    assert ds["first_frequency_hz"].attrs["units"] == "Hz" and ds["link1.length"].attrs["units"] == "m"
    for (i, a), (j, k) in itertools.product(
        enumerate(ds["link1.length"].values), enumerate(ds["joints.stiffness[0]"].values)
    ):
        r = vary(vary(robot, "link1.length", float(a)), "joints.stiffness[0]", float(k))
        f = pose_frequencies_hz(r, q2, model)
        assert ds["first_frequency_hz"].values[i, j] == pytest.approx(f[:, 0].min(), rel=1e-12)
        assert ds["first_frequency_max_hz"].values[i, j] == pytest.approx(f[:, 0].max(), rel=1e-12)
        w = int(np.argmin(f[:, 0]))
        assert ds["worst_q2_deg"].values[i, j] == pytest.approx(math.degrees(q2[w]))
        assert np.allclose(ds["natural_frequencies_hz"].values[i, j], f[w], rtol=1e-12)
        g = pose_tip_compliance(r, 0.0, q2, model).principal.max()
        assert ds["tip_compliance_max_m_per_n"].values[i, j] == pytest.approx(g, rel=1e-12)
        # resonance margin from its definition, pose by pose and harmonic by harmonic
        lo, hi = 4.0, 6.0
        d = [max(h * lo - x, x - h * hi, 0.0) / x for x in f.ravel() for h in (1, 2)]
        assert ds["resonance_margin"].values[i, j] == pytest.approx(min(d), rel=1e-12)
        assert ds["reach_m"].values[i, j] == pytest.approx(a + robot.link2.length)
    assert np.array_equal(ds["feasible"].values, ds["reach_m"].values >= 0.6)


def test_default_robot_study_and_announced_defaults():
    spec = study_from_dict({"variables": {"payload.mass": {"values": [0.0, 1.0]}}})
    assert any("Table 1" in n for n in spec.notes) and any("q2" in n for n in spec.notes)
    ds = run_study(spec, scheduler="sync").dataset
    f = [pose_frequencies_hz(Scara.paper().replace_path("payload.mass", m), spec.q2)[:, 0].min() for m in (0.0, 1.0)]
    assert np.allclose(ds["first_frequency_hz"].values, f, rtol=1e-12)


def test_pareto_mask_matches_a_brute_force_dominance_check():
    rng = np.random.default_rng(0)
    f = rng.random((200, 3))
    senses = ("min", "max", "min")
    mask = pareto_mask(f, senses)
    g = f * np.array([1, -1, 1])
    brute = [not any(np.all(g[j] <= g[i]) and np.any(g[j] < g[i]) for j in range(len(g))) for i in range(len(g))]
    assert mask.tolist() == brute
    eligible = np.arange(200) % 2 == 0
    assert not np.any(pareto_mask(f, senses, eligible)[~eligible])


def test_pareto_set_of_the_study_is_feasible_and_non_dominated():
    spec = study_from_dict(_grid_study(_industrial_path()))
    ds = run_study(spec, scheduler="threads", num_workers=2).dataset
    p = ds["pareto"].values
    assert p.any() and np.all(ds["feasible"].values[p])
    f1, c = ds["first_frequency_hz"].values, ds["tip_compliance_max_m_per_n"].values
    feas = ds["feasible"].values
    for idx in np.argwhere(p):
        i = tuple(idx)
        assert not np.any(feas & (f1 >= f1[i]) & (c <= c[i]) & ((f1 > f1[i]) | (c < c[i])))


def test_invalid_combinations_are_flagged_not_fatal():
    # a payload offset valid for the base link 2 but not for the shortened one
    spec = study_from_dict(
        {
            "poses": {"q2_deg": [0, 90, 3]},
            "variables": {"link2.length": {"values": [0.4, 1.0]}, "payload.offset": {"values": [0.2, 0.6]}},
        }
    )
    res = run_study(spec, scheduler="sync")
    valid = res.dataset["valid"].values
    assert valid.tolist() == [[True, False], [True, True]]
    assert np.isnan(res.dataset["first_frequency_hz"].values[0, 1])
    assert res.n_invalid == 1 and "payload.offset" in res.invalid_examples[0]
    assert "1 invalid variants" in res._repr_html_()  # the notebook table (the Pareto set)


def _counting(monkeypatch):
    calls = []
    real = evaluations.evaluate_values

    def counted(settings, values):
        calls.append(len(values))
        return real(settings, values)

    monkeypatch.setattr(evaluations, "evaluate_values", counted)
    return calls


def test_interrupted_zarr_study_resumes_without_recomputing_finished_blocks(tmp_path, monkeypatch):
    from scaralab.studies.variables import blocks

    spec = study_from_dict(_grid_study(chunk=2))  # 4 x 3 variants in blocks (1, 2): 8 blocks of 2 or 1
    chunks, regions = blocks(spec.shape, spec.chunk)
    assert chunks == (1, 2) and len(regions) == 8
    sizes = [int(np.prod([s.stop - s.start for s in r])) for r in regions]
    calls = _counting(monkeypatch)
    store = tmp_path / "study.zarr"

    def stop_after_three(done, total):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(spec, store=store, scheduler="sync", on_progress=stop_after_three)
    assert calls == sizes[:3]
    partial = open_study(store)
    assert int(np.isfinite(partial["first_frequency_hz"].values).sum()) == sum(sizes[:3])
    with pytest.raises(ConfigError, match="already exists"):
        run_study(spec, store=store, scheduler="sync")
    calls.clear()
    res = run_study(spec, store=store, resume=True, scheduler="sync")
    assert calls == sizes[3:]  # only the unfinished blocks
    assert res.computed_blocks == 5 and res.skipped_blocks == 3
    fresh = run_study(spec, scheduler="sync").dataset
    for name in ("first_frequency_hz", "tip_compliance_max_m_per_n", "pareto", "feasible"):
        assert np.array_equal(
            res.dataset[name].values, fresh[name].values, equal_nan=name not in ("pareto", "feasible")
        )
    stored = open_study(store)
    assert np.array_equal(stored["pareto"].values, fresh["pareto"].values)
    # a store of another study is refused
    other = study_from_dict({**_grid_study(chunk=2), "poses": {"q2_deg": [-150.0, 150.0, 11]}})
    with pytest.raises(ConfigError, match="different study"):
        run_study(other, store=store, resume=True, scheduler="sync")


def test_uq_study_statistics_and_netcdf_round_trip(tmp_path):
    import xarray as xr

    spec = study_from_dict(
        {
            "poses": {"q2_deg": [-150.0, 150.0, 31]},
            "variables": {
                "joints.stiffness[0]": {"dist": "lognormal", "median": 1000.0, "sigma_log": 0.1},
                "payload.mass": {"dist": "uniform", "lower": 0.0, "upper": 1.0},
            },
            "sampling": {"method": "lhs", "n": 80, "seed": 2},
            "evaluations": {"list": ["modes"]},
            "uq": {"methods": ["mc", "pce"], "order": 3, "outputs": ["first_frequency_hz"]},
        }
    )
    ds = run_study(spec, scheduler="sync").dataset
    assert ds["first_frequency_hz"].dims == ("sample",) and ds["payload.mass"].dims == ("sample",)
    y = ds["first_frequency_hz"].values
    mc = ds["uq_mean"].sel(uq_method="mc", output="first_frequency_hz").item()
    assert mc == pytest.approx(y.mean(), rel=1e-12)
    pce = ds["uq_mean"].sel(uq_method="pce", output="first_frequency_hz").item()
    assert pce == pytest.approx(mc, rel=0.01)
    s1 = ds["sobol_first"].sel(uq_method="pce", output="first_frequency_hz").values
    st = ds["sobol_total"].sel(uq_method="pce", output="first_frequency_hz").values
    assert np.all(s1 <= st + 1e-12) and s1.sum() <= 1 + 1e-9 and np.all(s1 > 0.01)
    nc = tmp_path / "s.nc"
    ds.to_netcdf(nc, engine="h5netcdf")
    back = xr.open_dataset(nc, engine="h5netcdf").load()
    assert np.array_equal(back["first_frequency_hz"].values, y)
    assert back["first_frequency_hz"].attrs["units"] == "Hz"


def test_same_numbers_in_process_and_on_a_two_worker_local_cluster():
    """Tolerance: none — the same blocks run the same numpy code, so the results are bit-for-bit equal."""
    from dask.distributed import Client, LocalCluster

    spec = study_from_dict(
        {
            **_grid_study(model="flexible-joint-4dof", chunk=3),
            "variables": {
                "link1.length": {"grid": [0.25, 0.40, 4]},
                "payload.mass": {"dist": "normal", "mean": 0.5, "std": 0.1, "bounds": [0.0, 1.0]},
            },
            "sampling": {"method": "lhs", "n": 6, "seed": 1},
        }
    )
    local = run_study(spec, scheduler="threads", num_workers=2).dataset
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        res = run_study(spec, client)
        workers = len(client.scheduler_info()["workers"])
    assert workers == 2 and res.computed_blocks == 8
    for name, var in local.data_vars.items():
        assert np.array_equal(res.dataset[name].values, var.values, equal_nan=var.dtype.kind == "f"), name


def test_cycle_time_evaluation_matches_the_library():
    # the study's cycle_time evaluation is control.cycle_time.cycle_time on the study grid, per variant
    from scaralab.control.cycle_time import cycle_time
    from scaralab.robot import Scara, robot_from_dict
    from scaralab.studies.evaluations import STUDY_CYCLE_GRID, STUDY_CYCLE_REFINE_STEPS, EvalSettings, evaluate_robots

    arm = robot_from_dict(
        {
            "link1": {"mass": 8.0, "length": 0.325, "com": 0.16, "inertia_zz": 0.0704},
            "link2": {"mass": 4.0, "length": 0.275, "com": 0.12, "inertia_zz": 0.0252},
            "payload": {"mass": 2.0},
            "joints": {"stiffness": [5e4, 5e4]},
        }
    )  # drives sized
    settings = EvalSettings(arm, (), "flexible-joint", np.linspace(0.0, 3.0, 5), ("cycle_time",), None, 1, 0.1)
    out = evaluate_robots(settings, [arm, Scara.paper()])
    ref = cycle_time(arm, grid=STUDY_CYCLE_GRID, refine_steps=STUDY_CYCLE_REFINE_STEPS)
    assert out["cycle_time_feasible"][0] and out["cycle_time_s"][0] == ref.cycle_time_s
    assert not out["cycle_time_feasible"][1] and np.isnan(out["cycle_time_s"][1])  # Table 1: no motor data
