"""The residual map over the workspace (library and CLI) and the shaping commands."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.control.residual_map import METHODS, map_moves, residual_map, residual_maps
from scaralab.errors import ConfigError
from scaralab.robot import Scara, load_preset

INDUSTRIAL = Path(__file__).resolve().parent.parent / "data" / "industrial-600.toml"


def run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


@pytest.fixture(scope="module")
def small_map():
    return residual_map(Scara.paper(), 4, branches=("elbow-down",), window=0.6)


def test_map_moves_are_300_mm_and_end_on_the_grid():
    robot = Scara.paper()
    moves = map_moves(robot, 5)
    assert moves and {m.branch for m in moves} == {"elbow-down", "elbow-up"}
    for m in moves:
        assert math.dist(m.start, m.end) == pytest.approx(0.3, abs=1e-12)
        assert m.ref.target == pytest.approx(m.end, abs=1e-12)


def test_map_every_method_and_summary(small_map):
    m = small_map
    shown = m._repr_html_()  # the notebook table: a row per move and method, shortened
    assert "residual [mm]" in shown and "end freq [Hz]" in shown
    assert shown.count("<tr>") == 1 + min(m.residual_mm.size, 41)
    assert m.methods == METHODS and m.residual_mm.shape == (len(METHODS), m.end_xy.shape[0])
    assert np.all(np.isfinite(m.residual_mm))
    unshaped = m.residual_mm[0]
    for i in range(1, len(METHODS)):  # every shaper removes most of the residual
        assert np.all(m.residual_mm[i] < 0.2 * unshaped)
    rows = {r["method"]: r for r in m.summary()}
    for name, r in rows.items():
        i = METHODS.index(name)
        assert r["worst_residual_mm"] == pytest.approx(m.residual_mm[i].max())
        assert r["spread_mm"] == pytest.approx(m.residual_mm[i].max() - m.residual_mm[i].min())
    # the scheduled method ends with the end-pose shaper: the same delay as the fixed end-pose method
    assert np.allclose(m.delay_s[METHODS.index("scheduled")], m.delay_s[METHODS.index("end")], atol=1e-9)
    assert m.resolution_mm < 1e-3 * unshaped.min()
    csv = m.to_csv().splitlines()
    assert csv[0].startswith("x_m,y_m,branch") and len(csv) == 1 + len(METHODS) * m.end_xy.shape[0]
    d = m.to_dict()
    assert d["moves"][0]["residual_mm"].keys() == set(METHODS)


def test_map_refuses_bad_inputs():
    with pytest.raises(ConfigError, match="^grid"):
        residual_map(Scara.paper(), 1)
    with pytest.raises(ConfigError, match="^shaper"):
        residual_map(Scara.paper(), 4, kind="si")


def test_cli_residual_map_files_and_json(tmp_path, capsys):
    code, out, err = run(
        ["residual-map", "--grid", "4", "--branch", "elbow-up", "--window", "0.5", "--json", "--out", str(tmp_path)],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out)
    assert [r["method"] for r in data["summary"]] == list(METHODS)
    for name in ("residual_map.csv", "residual_map.json", "residual_map.png", "residual_map.svg"):
        assert (tmp_path / name).stat().st_size > 0
    assert {mv["branch"] for mv in data["moves"]} == {"elbow-up"}


def test_cli_residual_map_refuses_before_work(capsys):
    code, _, err = run(["residual-map", "--grid", "1"], capsys)
    assert code == 2 and err.startswith("error: --grid")
    code, _, err = run(["residual-map", "--branch", "sideways"], capsys)
    assert code == 2 and err.startswith("error: --branch")
    code, _, err = run(["residual-map", "--type", "si"], capsys)
    assert code == 2 and err.startswith("error: --type")


def test_schedule_comparison_refuses_a_shaper_type_before_planning_moves(capsys, monkeypatch):
    # the long moves' check lives in the library (the command line calls no private check of its own)
    import scaralab.control.residual_map as rm

    def planned(*args, **kwargs):
        raise AssertionError("the moves were planned before the shaper type was checked")

    monkeypatch.setattr(rm, "long_moves", planned)
    with pytest.raises(ConfigError, match=r"^shaper: a scheduled shaper must be one of"):
        rm.schedule_comparison(Scara.paper(), kind="si")
    with pytest.raises(ConfigError, match=r"^window:"):
        rm.schedule_comparison(Scara.paper(), window=-1.0)
    code, _, err = run(["residual-map", "--moves", "long", "--type", "si"], capsys)
    assert code == 2 and err.startswith("error: --type") and "Traceback" not in err


def test_cli_shaper_json(capsys):
    code, out, _ = run(["shaper", "--type", "zvdd", "--freq-hz", "4", "--damping-ratio", "0.05", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert abs(sum(d["amplitudes"]) - 1) <= 1e-12 and len(d["times_s"]) == 4
    assert d["duration_s"] == pytest.approx(1.5 / (4 * math.sqrt(1 - 0.05**2)))
    lo, hi = d["band_5pct_hz"]
    assert lo < 4 < hi and d["residual_at_design_percent"] <= 1e-9 and d["smoothing_mm"] > 0


def test_cli_si_band_and_figure(tmp_path, capsys):
    code, out, _ = run(
        ["shaper", "--type", "si", "--freq-hz", "4", "--band-hz", "3,5", "--json", "--out", str(tmp_path)], capsys
    )
    assert code == 0
    d = json.loads(out)
    lo, hi = d["band_5pct_hz"]
    assert lo <= 3.0 + 1e-6 and hi >= 5.0 - 1e-6  # SI meets its band
    for name in ("shaper.png", "shaper.svg", "shaper.json", "shaper.csv"):
        assert (tmp_path / name).stat().st_size > 0
    rows = (tmp_path / "shaper.csv").read_text().splitlines()
    assert rows[0] == "impulse,time_s,amplitude,time_quantised_s,controller_cycles" and len(rows) == 1 + len(
        d["times_s"]
    )


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--type", "xx"], "--type"),
        (["--freq-hz", "-1"], "--freq-hz"),
        (["--band-hz", "3,4"], "--band-hz"),
        (["--type", "ei", "--damping-ratio", "0.5"], "--damping-ratio"),
        (["--controller-cycle-ms", "0"], "--controller-cycle-ms"),
        (["--type", "si", "--band-hz", "5,3"], "--band-hz"),
    ],
)
def test_cli_shaper_refuses(args, flag, capsys):
    base = [] if "--freq-hz" in args else ["--freq-hz", "5"]
    code, _, err = run(["shaper", *base, *args], capsys)
    assert code == 2 and err.startswith(f"error: {flag}") and len(err.strip().splitlines()) == 1


def test_cli_shaper_needs_the_frequency(capsys):
    code, _, err = run(["shaper", "--type", "zv"], capsys)
    assert code == 2 and "--freq-hz" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("config", [None, INDUSTRIAL])
def test_cli_shaper_schedule_export(config, tmp_path, capsys):
    extra = [] if config is None else ["--config", str(config)]
    code, out, _ = run(
        ["shaper-schedule", "--regions", "4", "--controller-cycle-ms", "2", "--json", "--out", str(tmp_path), *extra],
        capsys,
    )
    assert code == 0
    d = json.loads(out)
    assert d["controller_cycle_s"] == 0.002 and len(d["regions"]) == 4
    for r in d["regions"]:
        assert all(abs(t / 0.002 - round(t / 0.002)) <= 1e-9 for t in r["times_s"])
    assert (tmp_path / "shaper_schedule.csv").read_text().count("\n") == 5


def test_cli_long_moves_comparison(capsys):
    code, out, err = run(["residual-map", "--moves", "long", "--duration", "0.8", "--window", "0.4", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert len(d["moves"]) >= 2 and [r["method"] for r in d["summary"]] == list(METHODS)
    code, _, err = run(["residual-map", "--moves", "some"], capsys)
    assert code == 2 and err.startswith("error: --moves")


def test_maps_of_several_arms_in_one_run_equal_each_arm_alone():
    # one batched simulation for every move of every arm: each map is bit for bit the arm's own
    arms = [load_preset("scara-400"), load_preset("scara-400").replace_path("payload.mass", 3.0)]
    kinds, methods = ["zv", "zvd"], [("unshaped", "end"), ("start",)]
    together = residual_maps(arms, 4, kinds=kinds, methods=methods, window=0.5)
    for arm, kind, meths, rmap in zip(arms, kinds, methods, together):
        alone = residual_map(arm, 4, kind=kind, methods=meths, window=0.5)
        for name in ("residual_mm", "settling_s", "delay_s", "end_xy", "band_hz"):
            assert np.array_equal(getattr(rmap, name), getattr(alone, name), equal_nan=True), name
        assert rmap.resolution_mm == alone.resolution_mm and rmap.methods == meths
    st = together[0].statistics("end")
    r = together[0].residual_mm[1]
    assert st["residual_max_mm"] == np.nanmax(r) and st["residual_p95_mm"] == np.nanpercentile(r, 95.0)
    assert st["residual_mean_mm"] <= st["residual_p95_mm"] <= st["residual_max_mm"]
    with pytest.raises(ConfigError, match="^method: "):
        together[1].statistics("end")
