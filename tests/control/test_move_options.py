"""MoveOptions: the options of a move, checked when made (a bad field names itself), and the same move
whichever way the options are built."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scaralab.cli import main
from scaralab.control import policy
from scaralab.control.moves import MoveOptions, plan_move, point_to_point_reference, run_move, run_moves
from scaralab.control.moves.options import SHAPER_NAMES
from scaralab.control.shapers import zvd
from scaralab.errors import ConfigError
from scaralab.robot import Scara

ROBOT = Scara.paper()
START, END = (0.9, 1.0), (1.1, 1.0)

#: (field, a value it refuses)
BAD = [
    ("shaper", "wobble"),
    ("shaper", 3),
    ("n_modes", 0),
    ("n_modes", 1.5),
    ("n_modes", True),
    ("controller", "fuzzy"),
    ("feedforward", "magic"),
    ("linear", "yes"),
    ("observer", 1),
    ("preview_horizon", -1),
    ("preview_horizon", 10**6),
    ("preview_horizon", 2.5),
    ("frequency_scale", 0.0),
    ("frequency_scale", math.nan),
    ("frequency_scale", "1"),
    ("branch", "both"),
    ("settle_window", 0.0),
    ("settle_window", 1e7),
    ("settle_window", math.inf),
    ("band_mm", 0.0),
    ("band_mm", -1.0),
    ("band_mm", math.nan),
    ("settle_limit", -1.0),
    ("settle_limit", math.inf),
    ("model", "rigid"),
    ("model", None),
    ("z", math.nan),
    ("integrator", "euler"),
    ("rtol", 0.0),
    ("rtol", 1.0),
    ("atol", 0.0),
    ("atol", -1e-8),
    ("atol", None),
]


def test_defaults_are_the_policy_constants():
    o = MoveOptions()
    assert (o.settle_window, o.band_mm, o.preview_horizon, o.rtol, o.atol) == (
        policy.DEFAULT_SETTLE_WINDOW_S,
        policy.DEFAULT_BAND_MM,
        policy.DEFAULT_PREVIEW_HORIZON,
        policy.DEFAULT_RTOL,
        policy.DEFAULT_ATOL,
    )
    assert (o.shaper, o.controller, o.feedforward, o.integrator, o.model) == (
        "none",
        "pd",
        "rigid",
        "rk45",
        "flexible-joint",
    )


@pytest.mark.parametrize("field,value", BAD)
def test_a_bad_field_is_refused_naming_it(field, value):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        MoveOptions(**{field: value})
    with pytest.raises(ConfigError, match=f"^{field}: "):  # replace checks the changed copy too
        MoveOptions().replace(**{field: value})
    with pytest.raises(ConfigError, match=f"^{field}: "):
        dataclasses.replace(MoveOptions(), **{field: value})


@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(model="flexible-link", controller="preview"), "model"),
        (dict(model="flexible-link", linear=True), "model"),
        (dict(controller="preview", integrator="rk4"), "integrator"),
        (dict(linear=True, integrator="rk4"), "integrator"),
    ],
)
def test_combinations_no_run_can_do_are_refused(kw, field):
    with pytest.raises(ConfigError, match=f"^{field}: "):
        MoveOptions(**kw)


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        MoveOptions().band_mm = 1.0  # type: ignore[misc]


VALID = {
    "shaper": st.sampled_from(SHAPER_NAMES),
    "n_modes": st.integers(1, 4),
    "feedforward": st.sampled_from(("none", "motor", "rigid")),
    "observer": st.booleans(),
    "preview_horizon": st.integers(0, 10_000),
    "frequency_scale": st.floats(1e-3, 1e3),
    "branch": st.sampled_from(("elbow-down", "elbow-up")),
    "settle_window": st.floats(1e-3, policy.MAX_SETTLE_WINDOW),
    "band_mm": st.floats(1e-6, 1e3),
    "settle_limit": st.none() | st.floats(0.0, 1e3),
    "z": st.floats(-1.0, 0.0),
    "rtol": st.floats(1e-12, 0.5),
    "atol": st.floats(1e-15, 1.0),
}


@settings(max_examples=200, deadline=None)
@given(st.fixed_dictionaries({}, optional=VALID))
def test_valid_options_are_kept_and_equal_however_built(kw):
    o = MoveOptions(**kw)
    for k, v in kw.items():
        assert getattr(o, k) == v
    assert o == MoveOptions().replace(**kw) == dataclasses.replace(MoveOptions(), **kw)
    assert o.replace() == o
    json.dumps(o.to_dict(), allow_nan=False)  # JSON-ready
    assert o.to_dict()["settle_window_s"] == o.settle_window and o.to_dict()["band_mm"] == o.band_mm


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(BAD), st.fixed_dictionaries({}, optional=VALID))
def test_any_bad_field_among_good_ones_is_named(bad, good):
    field, value = bad
    with pytest.raises(ConfigError, match=f"^{field}: "):
        MoveOptions(**{**good, field: value})


def test_numbers_are_stored_as_numbers():
    o = MoveOptions(n_modes=np.int64(2), band_mm=1, settle_window=np.float32(0.5), observer=np.bool_(True))
    assert type(o.n_modes) is int and type(o.band_mm) is float and type(o.settle_window) is float
    assert o.observer is True


def test_a_shaper_object_is_taken_as_it_is():
    s = zvd(20.0, 0.05)
    o = MoveOptions(shaper=s)
    assert o.shaper is s and o.to_dict()["shaper"] == s.to_dict()
    plan = plan_move(ROBOT, point_to_point_reference(START, END, 0.3), o)
    assert plan.shaper is s


def test_options_not_an_options_object_is_a_programming_error():
    with pytest.raises(TypeError, match="MoveOptions"):
        plan_move(ROBOT, point_to_point_reference(START, END, 0.3), {"shaper": "zvd"})  # type: ignore[arg-type]


def test_the_plan_holds_the_options():
    ref = point_to_point_reference(START, END, 0.3)
    o = MoveOptions(
        shaper="zv",
        feedforward="motor",
        band_mm=0.05,
        settle_window=0.4,
        settle_limit=2.0,
        controller="preview",
        preview_horizon=80,
        observer=True,
    )
    p = plan_move(ROBOT, ref, o, label="run")
    assert (
        p.controller,
        p.feedforward,
        p.band_mm,
        p.settle_window,
        p.settle_limit,
        p.preview_horizon,
        p.observer,
        p.linear,
        p.label,
    ) == ("preview", "motor", 0.05, 0.4, 2.0, 80, True, True, "run")
    # settle_limit shorter than the window is raised to it; None is the policy's limit
    assert plan_move(ROBOT, ref, o.replace(settle_limit=0.0)).settle_limit == 0.4
    assert plan_move(ROBOT, ref, o.replace(settle_limit=None)).settle_limit == policy.SETTLE_LIMIT_S


def test_run_move_equals_its_plan_run_by_run_moves():
    # run_move integrates one plan by simulate (resumed extensions), run_moves by simulate_batch: the same
    # equations at rtol 1e-6 / atol 1e-8 rad, so the measures agree to the integration tolerance
    # (1e-3 relative; tests/control/test_moves.py::test_batch_equals_single_runs)
    ref = point_to_point_reference(START, END, 0.3)
    o = MoveOptions(shaper="zvd", settle_window=0.6, settle_limit=0.6, band_mm=0.05)
    single = run_move(ROBOT, ref, o, label="zvd run")
    (planned,) = run_moves([plan_move(ROBOT, ref, o, label="zvd run")], o.rtol, o.atol)
    assert single.label == planned.label == "zvd run" and single.band_mm == planned.band_mm == 0.05
    assert single.settle_window_s == planned.settle_window_s == 0.6
    assert single.residual_amplitude_mm == pytest.approx(planned.residual_amplitude_mm, rel=1e-3)
    np.testing.assert_allclose(single.q, planned.q, atol=2e-6, err_msg="link angles [rad] within the ODE tolerance")


def test_cli_a_bad_option_is_one_line_naming_the_flag_before_any_work(monkeypatch, capsys):
    import scaralab.control.moves.run as run

    def forbidden(*_a, **_k):
        raise AssertionError("planned a move with a refused option")

    monkeypatch.setattr(run, "plan_move", forbidden)
    with pytest.raises(SystemExit) as exc:
        main(["move", "--from", "0.9,1", "--to", "1.1,1", "--duration", "0.3", "--horizon", "-1"])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and err.startswith("error: --horizon: "), err
