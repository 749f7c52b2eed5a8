"""The flexible-link arm in the time simulations: the reduced bending model through the one
:class:`ArmPlant` equation of motion; ``move``, ``cycle-time`` and ``residual-map`` with ``--model flexible-link``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scaralab.cli import main
from scaralab.control.cycle_time import cycle_time
from scaralab.control.moves import MoveOptions, joint_reference, point_to_point_reference, run_move
from scaralab.control.plant import ArmPlant, bending_split, linearised_servo_system, plant_energy, simulate
from scaralab.control.plant.bending import (
    BENDING_DAMPING_RATIO,
    QUASI_STATIC_RATIO,
    QUASI_STATIC_TOL,
    TIME_MODEL_TOL,
    quasi_static_deflection_error,
    quasi_static_model,
    time_model,
)
from scaralab.errors import ConfigError
from scaralab.models.flexible_link import frequencies_hz, pose_model
from scaralab.robot import Scara, load_preset, robot_from_dict


def _soft(scale=1.0):
    """Table 1 with bending links, soft enough that the explicit simulation stays a few seconds (sized drives)."""
    return robot_from_dict(
        {"link1": {"bending_stiffness": 500.0 * scale}, "link2": {"bending_stiffness": 250.0 * scale}}
    )


def _write(tmp_path, scale=1.0):
    # Table 1 with its own (toy) drives and bending links
    path = tmp_path / "flex.toml"
    path.write_text(
        f"[link1]\nbending_stiffness = {500.0 * scale}\n[link2]\nbending_stiffness = {250.0 * scale}\n"
        "[drives]\nrotor_inertia = [1e-4, 5e-5]\ngear_ratio = [50, 50]\nkp = [4000.0, 2000.0]\n"
        "kd = [80.0, 40.0]\n"
    )
    return path


def _plant_jacobian(plant, st0, ref, h):
    """Central-difference Jacobian of the plant's closed loop at state st0 on reference rows ref (step h)."""
    return np.column_stack(
        [
            (
                plant.closed_loop((st0 + h * e)[None], ref[None])[0]
                - plant.closed_loop((st0 - h * e)[None], ref[None])[0]
            )
            / (2 * h)
            for e in np.eye(st0.size)
        ]
    )


def test_rigid_links_flexible_link_plant_equals_flexible_joint():
    # no bending data: the flexible-link plant's generic Lagrangian link side (M(q2) parts, Christoffel terms)
    # is the rigid arm's closed form, to round-off, at random states (scara-600: catalogue springs, cascade)
    robot = load_preset("scara-600")
    a, b = ArmPlant([robot]), ArmPlant([robot], model="flexible-link")
    assert b.nf == 0 and b.n_state == a.n_state == 8
    rng = np.random.default_rng(3)
    st = rng.normal(size=(5, 8)) * [0.5, 1.0, 0.5, 1.0, 2.0, 2.0, 2.0, 2.0]
    u = rng.normal(size=(5, 2)) * 50.0
    a5, b5 = ArmPlant([robot] * 5), ArmPlant([robot] * 5, model="flexible-link")
    np.testing.assert_allclose(b5.derivative(st, u), a5.derivative(st, u), rtol=1e-9, atol=1e-9)


def test_flexible_plant_linearises_to_the_time_model():
    # with bending: the closed-loop Jacobian of the plant at rest equals the state matrix of the flexible-link
    # linear model (time_model, with the servo's integrator states)
    robot = _soft()
    assert robot.drives.velocity_integral_time is not None  # sized drives: the rule's PI velocity loop
    plant = ArmPlant([robot], model="flexible-link")
    assert plant.nf > 0
    ref = np.array([0.2, 1.3, 0, 0, 0, 0.0])
    st0 = plant.rest_state(ref)
    h = 1e-7
    jac = _plant_jacobian(plant, st0, ref, h)
    system = linearised_servo_system(robot, 0.2, 1.3, model="flexible-link")
    a, _ = system.state_space()
    n = system.n
    perm = (
        list(range(4))
        + list(range(n, n + 4))
        + list(range(4, n))
        + list(range(n + 4, 2 * n))
        + list(range(2 * n, a.shape[0]))
    )
    assert np.abs(jac - a[np.ix_(perm, perm)]).max() < 1e-7 * np.abs(a).max()


def test_time_model_keeps_the_lowest_frequencies():
    # the time model's lowest N frequencies are within TIME_MODEL_TOL of the Craig-Bampton model's at 0, 90,
    # 180 deg (its undamped K, M), with far fewer bending coordinates

    robot = _soft()
    cb, _ = pose_model(robot, "flexible-link-4dof")
    tm, vectors, err = time_model(robot)
    assert tm.n < cb.n and vectors == tm.n - 4 and err < TIME_MODEL_TOL
    q2 = np.array([0.0, 0.5 * math.pi, math.pi])
    nc = cb.n_check
    f_cb, f_tm = frequencies_hz(cb, q2)[:, :nc], frequencies_hz(tm, q2)[:, :nc]
    assert np.abs(f_tm / f_cb - 1).max() < TIME_MODEL_TOL
    assert np.abs(f_tm[:, :4] / f_cb[:, :4] - 1).max() < 1e-3  # the joint and servo modes closer still


def test_undamped_free_vibration_conserves_energy():
    # servo off, joint dampers and the bending damping removed: the energy of the flexible plant (links,
    # bending, rotors, springs) is constant over a free vibration with large rotations, to 1e-6 relative
    robot = _soft().replace_path("joints.damping", (0.0, 0.0))
    plant = ArmPlant([robot], servo=False, model="flexible-link")
    plant.c_bend = np.zeros_like(plant.c_bend)
    nf = plant.nf
    st = np.zeros(plant.n_state)
    st[:8] = [0.2, 1.4, 0.25, 1.35, 2.0, -1.5, 1.0, 0.5]
    st[8 : 8 + nf] = 1e-3
    from scipy.integrate import solve_ivp

    sol = solve_ivp(
        lambda t, y: plant.derivative(y[None], np.zeros((1, 2)))[0],
        (0, 0.3),
        st,
        rtol=1e-11,
        atol=1e-13,
        t_eval=np.linspace(0, 0.3, 31),
        method="DOP853",
    )
    e = plant_energy(plant, sol.y.T[:, None, :])[:, 0]
    assert e[0] > 1.0
    assert np.abs(e - e[0]).max() < 1e-6 * e[0]
    bend = 0.5 * np.einsum("ni,ij,nj->n", sol.y.T[:, 8 : 8 + nf], plant.k_bend[0][2:, 2:], sol.y.T[:, 8 : 8 + nf])
    assert bend.max() - bend.min() > 1e-4 * e[0]  # the beams exchange energy with the rotation


def test_stiff_links_approach_the_flexible_joint_move():
    # a short move: the tool-point histories of the flexible-link plant approach the flexible-joint ones as the
    # links get stiffer (the deflection falls with 1/EI), and the bending adds a visible deviation when soft
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3)
    rigid = run_move(_soft(), ref, MoveOptions(settle_window=0.3, settle_limit=0.3))
    diffs = []
    for scale in (1.0, 4.0):
        res = run_move(_soft(scale), ref, MoveOptions(settle_window=0.3, settle_limit=0.3, model="flexible-link"))
        n = min(res.t.size, rigid.t.size)
        diffs.append(np.hypot(res.x[:n] - rigid.x[:n], res.y[:n] - rigid.y[:n]).max())
        assert "flexible-link" in res.model and "flexible-joint" in rigid.model
    assert diffs[0] > 1e-5  # more than 10 um of bending at the tool
    assert diffs[1] < 0.45 * diffs[0]  # 4x the stiffness: about a quarter of the deviation


def test_flexible_link_cycle_time_runs_and_costs_time():
    # one candidate of the cycle search on the bending arm: it settles, and its cycle is not shorter than the
    # rigid-link one (the bending adds vibration to wait for); its JSON records the model
    robot = _soft()
    rigid = cycle_time(robot, shaper="none", grid=[1.0], refine_steps=0)
    flex = cycle_time(robot, shaper="none", grid=[1.0], refine_steps=0, model="flexible-link")
    assert flex.settled and rigid.settled
    assert flex.cycle_time_s >= rigid.cycle_time_s - 1e-9
    assert flex.to_dict()["model"] == "flexible-link"


def test_bad_model_is_refused():
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3)
    with pytest.raises(ConfigError, match="model"):
        run_move(Scara.paper(), ref, MoveOptions(model="flexible-link-4dof"))
    with pytest.raises(ConfigError, match="model"):
        run_move(_soft(), ref, MoveOptions(model="flexible-link", controller="preview"))
    assert BENDING_DAMPING_RATIO == pytest.approx(0.02)


def _run(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


SHORT = ["--from", "0.35,0.2", "--to", "0.45,0.2", "--duration", "0.3", "--settle-window", "0.3"]


def test_cli_preset_without_bending_data_gives_the_flexible_joint_numbers(capsys):
    # scara-600 gives no bending_stiffness: --model flexible-link is the flexible-joint arm (the same numbers)
    code, out_j, err = _run(["move", *SHORT, "--robot", "scara-600", "--json"], capsys)
    assert code == 0, err
    code, out_l, err = _run(["move", *SHORT, "--robot", "scara-600", "--model", "flexible-link", "--json"], capsys)
    assert code == 0, err
    a, b = json.loads(out_j), json.loads(out_l)
    for key in ("residual_amplitude_mm", "settling_time_s", "max_tracking_error_mm"):
        assert b[key] == pytest.approx(a[key], rel=1e-6, abs=1e-9)
    code, out, err = _run(
        [
            "cycle-time",
            "--shaper",
            "none",
            "--lift-m",
            "0",
            "--from",
            "0.35,0.2",
            "--to",
            "0.45,0.2",
            "--robot",
            "scara-600",
            "--model",
            "flexible-link",
            "--json",
        ],
        capsys,
    )
    assert code == 0, err
    c = json.loads(out)
    c = c["methods"][0] if "methods" in c else c
    assert c["model"] == "flexible-link" and c["settled"]
    rigid = cycle_time(load_preset("scara-600"), shaper="none", lift_m=0.0, start=(0.35, 0.2), end=(0.45, 0.2))
    assert c["cycle_time_s"] == pytest.approx(rigid.cycle_time_s, rel=1e-6)


def test_cli_move_and_residual_map_with_bending_links(tmp_path, capsys):
    path = _write(tmp_path)
    code, out, err = _run(
        [
            "move",
            "--config",
            str(path),
            "--from",
            "0.9,1.0",
            "--to",
            "1.1,1.0",
            "--duration",
            "0.3",
            "--settle-window",
            "0.3",
            "--model",
            "flexible-link",
            "--json",
        ],
        capsys,
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["model"].startswith("nonlinear flexible-link") and data["settled"] in (True, False)
    code, out, err = _run(
        [
            "residual-map",
            "--config",
            str(path),
            "--moves",
            "long",
            "--duration",
            "0.4",
            "--window",
            "0.3",
            "--model",
            "flexible-link",
            "--json",
        ],
        capsys,
    )
    assert code == 0, err
    rmap = json.loads(out)
    assert "flexible-link" in rmap["model"]
    # refusals: an unknown plant model, a quill position with the flexible-joint model, both one line, exit 2
    code, _, err = _run(["move", "--config", str(path), "--model", "pendulum"], capsys)
    assert code == 2 and "--model" in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(["cycle-time", "--config", str(path), "--z-m", "-0.1"], capsys)
    assert code == 2 and "--z-m" in err


def test_flexible_move_reports_the_motor_speeds_and_torsions():
    # the limit usage of a bending-arm move reads the motor speeds and joint torsions (not the bending states)
    ref = point_to_point_reference((0.9, 1.0), (1.1, 1.0), 0.3)
    res = run_move(_soft(), ref, MoveOptions(settle_window=0.3, settle_limit=0.3, model="flexible-link"))
    robot = _soft()
    sim = simulate(
        robot, joint_reference(robot, ref), res.t[-1], model="flexible-link", rtol=1e-6, atol=1e-8, dt_out=1e-3
    )
    n = min(sim.t.size, res.t.size)
    np.testing.assert_allclose(res.motor_speed[:n], sim.dtheta[:n], rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(res.deflection[:n], (sim.theta - sim.q)[:n], rtol=1e-4, atol=1e-8)


def test_cli_move_start_on_the_base_axis_names_the_option(capsys):
    # found by the CLI fuzz test: a start point on the base axis (q1 indeterminate) used to blame "trajectory"
    code, _, err = _run(
        ["move", "--from=1e-320,1e-320", "--to=1.2,0.05", "--duration=0.1", "--settle-window=0.1"], capsys
    )
    assert code == 2 and err.startswith("error: --from:") and len(err.strip().splitlines()) == 1


def _stiff_600():
    # scara-600 with realistic aluminium box-section links (EI 1e5 / 5e4 N m^2): bending modes of 1.7-2.3 kHz,
    # which an explicit integrator resolves only with ~1e6 steps
    return (
        load_preset("scara-600")
        .replace_path("link1.bending_stiffness", 1e5)
        .replace_path("link2.bending_stiffness", 5e4)
    )


def test_stiff_bending_links_are_integrated_implicitly_and_agree_with_an_independent_method():
    from scaralab.control.plant import STIFF_METHOD, integration_method

    robot = _stiff_600()
    jref = joint_reference(robot, point_to_point_reference((0.35, 0.2), (0.45, 0.25), 0.3), "elbow-down", 0.01)
    # 2 s of simulation (a move and its settling record) would need > MAX_INTEGRATOR_STEPS explicit steps
    assert integration_method(robot, jref, 2.0, model="flexible-link-full") == STIFF_METHOD == "Radau"
    assert integration_method(robot, jref, 2.0, model="flexible-joint") == "RK45"
    # the quasi-static plant has no kHz state left: explicit
    assert integration_method(robot, jref, 2.0, model="flexible-link") == "RK45"
    radau = simulate(robot, jref, 0.5, model="flexible-link-full", rtol=1e-7, atol=1e-9, method=STIFF_METHOD)
    lsoda = simulate(robot, jref, 0.5, model="flexible-link-full", rtol=1e-7, atol=1e-9, method="LSODA")
    rigid = simulate(robot, jref, 0.5, model="flexible-joint", rtol=1e-7, atol=1e-9)
    # each method holds its local error to rtol |q| + atol = 1.6e-7 rad per step at |q| = 1.6 rad; their global
    # errors (a few local errors on the contracting closed loop) may differ by several of those: 1e-6 rad
    np.testing.assert_allclose(radau.q, lsoda.q, rtol=0, atol=1e-6)
    np.testing.assert_allclose(radau.tool_deflection, lsoda.tool_deflection, atol=1e-8)
    bend = np.abs(radau.tool_deflection).max()
    assert 1e-7 < bend < 1e-3  # the links bend under the move's inertia loads, by micrometres
    # stiff links: the joint motion is the rigid-link one to within a small fraction of the deflection, measured
    # where it shows, at the tool (the hub angles' difference through the forward kinematics)
    from scaralab.kinematics.closed_form import forward

    hubs = np.subtract(forward(robot, radau.q[:, 0], radau.q[:, 1]), forward(robot, rigid.q[:, 0], rigid.q[:, 1]))
    assert np.abs(hubs).max() < 0.2 * bend + 1e-6

    # the quasi-static plant (every bending vector quasi-static here) against the full one.  Its link angles
    # are y = q + A eta_s (the hubs plus the links' mean rotation), so the comparison is of what does not
    # depend on the coordinates: the tool path (kinematics plus deflection) within the error estimate
    # (deflection error O((f_motion/f_bend)^2) plus the mode shift, both O(r^2)) of the largest deflection,
    # the motor angles within the error estimate of what the bending changes in them (against the
    # flexible-joint arm) plus the integration tolerance (Radau and LSODA agree to 1e-6 rad above)
    split = bending_split(robot, model="flexible-link")
    assert split.n_dynamic == 0 and split.n_quasi_static == 4 and split.valid
    assert split.mode_shift < 1e-3  # the series compliance of the links in the joint springs (docs/models.md)
    qs = simulate(robot, jref, 0.5, model="flexible-link", rtol=1e-7, atol=1e-9)
    assert qs.n_bending == 0 and qs.extra.shape[1] == radau.extra.shape[1] - 8
    tool = np.c_[qs.x - radau.x, qs.y - radau.y]
    assert np.abs(tool).max() < split.error * bend
    assert np.abs(np.c_[rigid.x - radau.x, rigid.y - radau.y]).max() > 0.5 * bend  # what the bending does
    effect = np.abs(rigid.theta - radau.theta).max()
    assert effect > 1e-6
    assert np.abs(qs.theta - radau.theta).max() < split.error * effect + 2e-7
    # the joint torques (the motion's load) likewise, within a tenth of the flexible-joint arm's difference
    assert np.abs(qs.tau - radau.tau).max() < 0.1 * np.abs(rigid.tau - radau.tau).max()


def test_cycle_time_of_stiff_links_searches_on_the_quasi_static_plant_and_checks_on_the_full_one():
    from scaralab.control.cycle_time import compare_cycle_times

    robot = _stiff_600()
    kw = dict(grid=(0.5, 1.0), refine_steps=0)
    comp = compare_cycle_times(robot, ("none", "zv"), model="flexible-link", **kw)
    flex = comp.best()
    other = next(r for r in comp.results if r is not flex)
    assert other.full_check is None and other.bending.n_quasi_static == 4  # the best method's cycle checked only
    joint = cycle_time(robot, model="flexible-joint", shaper=flex.method, **kw)
    # the search ran on the flexible-link plant itself (no interim flexible-joint search), announced
    assert "searched on the flexible-joint plant" not in flex.search
    assert "4 bending vectors: 0 dynamic, 4 quasi-static" in flex.search
    assert flex.bending.n_quasi_static == 4 and flex.to_dict()["bending"]["bending_vectors_quasi_static"] == 4
    assert flex.model == "flexible-link" and flex.settled and joint.settled
    # the deflection adds to the tool point: the same motion settles as late or later
    assert all(f >= j - 1e-9 for f, j in zip(flex.settling_time_s, joint.settling_time_s))
    # the check of the cycle found with every bending vector dynamic: settled, within 1 % of the search's
    check = flex.full_check
    assert check["model"] == "flexible-link-full" and check["settled"]
    # within one 1 ms settling sample (the tool paths agree to 0.4 % of the micrometre deflection); without the
    # series compliance the joint-mode shift made it 3 ms
    assert check["cycle_time_s"] == pytest.approx(flex.cycle_time_s, abs=1.5e-3)
    assert "checked on flexible-link-full" in flex.search
    assert flex.to_dict()["full_check"]["cycle_time_s"] == check["cycle_time_s"]


def test_cli_stiff_links_move_map_and_cycle_time_run_quasi_static_and_the_full_map_refuses(tmp_path, capsys):
    robot = _stiff_600()
    from scaralab.robot import save_robot

    path = tmp_path / "stiff.toml"
    save_robot(robot, path)
    code, out, err = _run(["move", "--model", "flexible-link", "--config", str(path), *SHORT, "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["settled"] is True
    assert data["bending"]["bending_vectors_dynamic"] == 0 and data["bending"]["bending_vectors_quasi_static"] == 4
    assert "0 dynamic, 4 quasi-static" in data["model"]
    # the map runs on the stiff arm (the quasi-static plant: the RK4 step of the dynamic states, 1 ms)
    code, out, err = _run(
        ["residual-map", "--grid", "4", "--model", "flexible-link", "--config", str(path), "--json"], capsys
    )
    assert code == 0, err
    rmap = json.loads(out)
    assert rmap["bending"]["bending_vectors_quasi_static"] == 4 and "h = 1 ms" in rmap["model"]
    assert all(row["worst_residual_mm"] > 0 for row in rmap["summary"])
    # the same map with every bending vector dynamic is refused before the work, by field
    code, _, err = _run(
        ["residual-map", "--grid", "4", "--model", "flexible-link-full", "--config", str(path), "--json"], capsys
    )
    assert code == 2 and err.strip().splitlines()[-1].startswith("error: bending_stiffness: the links' bending")
    # cycle-time searches on the quasi-static plant (the full check left out here: it is the slow part)
    code, out, err = _run(
        [
            "cycle-time",
            "--shaper",
            "none",
            "--lift-m",
            "0",
            "--from",
            "0.35,0.2",
            "--to",
            "0.45,0.2",
            "--model",
            "flexible-link",
            "--no-full-check",
            "--config",
            str(path),
            "--json",
        ],
        capsys,
    )
    assert code == 0, err
    c = json.loads(out)
    assert c["bending"]["bending_vectors_quasi_static"] == 4 and c["full_check"] is None
    assert "0 dynamic, 4 quasi-static" in c["search"]


def test_residual_map_of_stiff_links_is_the_flexible_joint_map_plus_the_quasi_static_deflection():
    from scaralab.control.residual_map import residual_map

    robot = _stiff_600()
    qs = residual_map(robot, 4, methods=("unshaped",), model="flexible-link")
    fj = residual_map(robot, 4, methods=("unshaped",), model="flexible-joint")
    assert qs.bending.n_quasi_static == 4 and fj.bending is None
    # the deflection under the moves' accelerations adds micrometres to the residual, no more
    diff = np.abs(qs.residual_mm - fj.residual_mm)
    assert np.nanmax(diff) < 0.01 and np.nanmax(diff) > 0


def test_quasi_static_split_soft_links_stay_dynamic_and_the_flag():
    # Table 1 with EI 2e4 / 1e4 N m^2 (docs/models.md's example): every bending vector below 10 x the servo band,
    # all dynamic, and the plant is the full one bit for bit
    soft = robot_from_dict({"link1": {"bending_stiffness": 2e4}, "link2": {"bending_stiffness": 1e4}})
    split = bending_split(soft)
    assert split.n_quasi_static == 0 and split.n_dynamic == time_model(soft)[1] and split.valid
    a, b = ArmPlant([soft], model="flexible-link"), ArmPlant([soft], model="flexible-link-full")
    assert a.nq == 0 and a.nf == b.nf and a.n_state == b.n_state
    rng = np.random.default_rng(5)
    st = rng.normal(size=(3, a.n_state)) * 1e-2
    u = rng.normal(size=(3, 2))
    np.testing.assert_array_equal(a.derivative(st, u), b.derivative(st, u))
    np.testing.assert_array_equal(a.tool_deflection(st), b.tool_deflection(st))
    # the cut: the lowest quasi-static vector is above ratio x the motion band; lowering the ratio makes some
    # quasi-static (the basis becomes the joints-free modes), and the error estimate is then flagged
    stiff = bending_split(_stiff_600())
    assert min(stiff.vector_hz) > QUASI_STATIC_RATIO * stiff.motion_hz and stiff.servo_hz > 50.0
    # the stiff arm passes the tolerance, with the joint modes of the series-compliance model within 0.1 %
    # of the full model's (the leading-order hub-relative model's were 4.1 % high)
    assert stiff.valid and stiff.mode_shift < 1e-3 and stiff.deflection_error <= QUASI_STATIC_TOL
    arm, low = quasi_static_model(_soft(), 0.0, 1.6)  # EI 500 / 250: 39, 39, 174, 249 Hz joints free
    assert 0 < low.n_dynamic < low.n_dynamic + low.n_quasi_static == arm.n - 4
    assert low.deflection_error > QUASI_STATIC_TOL and not low.valid

    q2 = np.array([0.3, 1.5, 2.7])  # the joints-free basis is a change of basis only: the same frequencies
    np.testing.assert_allclose(frequencies_hz(arm, q2), frequencies_hz(time_model(_soft())[0], q2), rtol=1e-9)
    assert "OVER the 1.1 % tolerance" in low.text() and low.to_dict()["quasi_static_valid"] is False


def test_quasi_static_deflection_is_the_static_one_under_a_constant_acceleration():
    # an arm at rest with its joints twisted: the links accelerate (constant to leading order), and the
    # quasi-static deflection is the static one of the converged Craig-Bampton model under the d'Alembert
    # load of that acceleration, eta = -K_bb^-1 M_bq y'', seen from the state's link angles y = q + A eta
    # (A = M_qq^-1 M_qb, the hubs turn back by A eta): (T_b - T_q A) eta (the time model's few vectors
    # reproduce it)
    robot = _stiff_600()
    plant = ArmPlant([robot], model="flexible-link")
    cb, _ = pose_model(robot, "flexible-link-4dof")
    for q2 in (0.4, 1.3, 2.2):
        st = np.zeros((1, plant.n_state))
        st[0, :4] = [0.3, q2, 0.3 + 2e-3, q2 - 1e-3]
        acc = plant.link_dynamics(st, plant.spring(st))[0, :2]
        m = cb.mass_matrix(q2)
        eta = -np.linalg.solve(cb.stiffness_matrix[4:, 4:], m[4:, :2] @ acc)
        tip = cb.tip_matrix(0.3, q2)
        hub_relative = tip[:, 4:] @ eta
        static = hub_relative - tip[:, :2] @ np.linalg.solve(m[:2, :2], m[:2, 4:]) @ eta
        assert np.abs(hub_relative).max() > 1e-5 and np.abs(static).max() > 1e-8  # the tool end carries y
        # the difference of two near-equal parts: to 1e-4 of the hub-relative deflection
        np.testing.assert_allclose(plant.tool_deflection(st)[0], static, rtol=0, atol=1e-4 * np.abs(hub_relative).max())


def test_quasi_static_plant_linearises_to_the_condensed_model_and_its_tail_output():
    # all-quasi-static Table 1 links (EI 2e5 / 1e5: joints-free 0.77 kHz, servo band 25 Hz; linear springs):
    # the closed-loop Jacobian is the condensed model's state matrix, and the tail output matrix C gives the
    # plant's deflection (quasi-static part included) for small states
    from scaralab.control.plant import servo_tail_matrices

    robot = _soft(400.0)
    plant = ArmPlant([robot], model="flexible-link")
    assert plant.nf == 0 and plant.nq > 0 and not plant.curved
    ref = np.array([0.2, 1.3, 0, 0, 0, 0.0])
    st0 = plant.rest_state(ref)
    h = 1e-7
    jac = _plant_jacobian(plant, st0, ref, h)
    a, c = servo_tail_matrices(robot, 0.2, 1.3, model="flexible-link")
    assert np.abs(jac - a).max() < 1e-7 * np.abs(a).max()
    rng = np.random.default_rng(2)
    dx = rng.normal(size=st0.size) * 1e-6
    dx[:2] = 0.0  # C maps the link angles by the kinematics too; the motors and rates load the links
    defl = plant.tool_deflection((st0 + dx)[None])[0]
    np.testing.assert_allclose(c @ dx, defl, rtol=1e-5, atol=1e-6 * np.abs(defl).max())
    assert np.abs(c @ dx).max() > 0


def test_partial_split_plant_linearises_to_its_condensed_model(monkeypatch):
    # a cut low enough that some vectors stay dynamic and some are quasi-static (the joints-free basis):
    # the plant's Jacobian is the condensed model's state matrix, its deflection (dynamic + quasi-static)
    # the tail output's, and the settling tail's state order holds the dynamic vectors only
    import scaralab.control.plant.arm as arm_mod
    import scaralab.control.plant.linearised as linearised_mod
    from scaralab.control.plant import servo_tail_matrices

    real = arm_mod.quasi_static_model
    for mod in (arm_mod, linearised_mod):  # the plant and its linearisation use the same split
        monkeypatch.setattr(mod, "quasi_static_model", lambda robot, z=0.0: real(robot, z, 1.6))
    robot = _soft()
    plant = ArmPlant([robot], model="flexible-link")
    split = bending_split(robot)
    assert plant.nf == split.n_dynamic > 0 and plant.nq == split.n_quasi_static > 0
    ref = np.array([0.2, 1.3, 0, 0, 0, 0.0])
    st0 = plant.rest_state(ref)
    h = 1e-7
    jac = _plant_jacobian(plant, st0, ref, h)
    a, c = servo_tail_matrices(robot, 0.2, 1.3, model="flexible-link")
    n = 4 + plant.nf
    perm = (
        list(range(4))
        + list(range(n, n + 4))
        + list(range(4, n))
        + list(range(n + 4, 2 * n))
        + list(range(2 * n, a.shape[0]))
    )
    assert np.abs(jac - a[np.ix_(perm, perm)]).max() < 1e-7 * np.abs(a).max()
    rng = np.random.default_rng(4)
    dx = rng.normal(size=st0.size) * 1e-6
    dx[:2] = 0.0  # C maps the link angles by the kinematics too
    defl = plant.tool_deflection((st0 + dx)[None])[0]
    x = np.empty_like(dx)
    x[perm] = dx  # plant order -> the linear model's order
    np.testing.assert_allclose(c @ x, defl, rtol=1e-5, atol=1e-6 * np.abs(defl).max())
    assert np.abs(plant.quasi_static_bending((st0 + dx)[None])).max() > 0


def test_quasi_static_tolerance_is_the_deflection_error_at_the_cut():
    # QUASI_STATIC_TOL is fixed by the cut, not by results: the deflection error of a vector exactly at
    # QUASI_STATIC_RATIO times the motion band with the bending damping

    r, z = 1.0 / QUASI_STATIC_RATIO, BENDING_DAMPING_RATIO
    assert QUASI_STATIC_TOL == quasi_static_deflection_error(r)
    assert QUASI_STATIC_TOL == pytest.approx(r * math.hypot(r, 2 * z) / abs(complex(1 - r * r, 2 * z * r)))
    assert 0.01 < QUASI_STATIC_TOL < 0.012


def test_series_spring_solves_the_implicit_joint_law_with_the_catalogue_curve():
    # the stiff scara-600 (catalogue-curve reducers): at rest-rate states with torsions across the curve's
    # breakpoints the joint torques satisfy f = curve(theta_m - q) at the hubs q = y + G f, G the links'
    # series compliance (positive definite, a few per cent of the spring's compliance)
    from scaralab.robot.drives import curve_torque

    robot = _stiff_600()
    plant = ArmPlant([robot] * 3, model="flexible-link")
    assert plant.curved and plant.nq == 4 and plant.nf == 0
    st = np.zeros((3, plant.n_state))
    st[:, :2] = [[0.3, 0.4], [0.1, 1.3], [-0.2, 2.2]]
    t1 = plant.t_seg[..., 0] / plant.k_seg[..., 0]  # the first breakpoint's torsion (B, 2)
    st[:, 2:4] = st[:, :2] + t1 * np.array([[0.5, -0.8], [1.5, 3.0], [-6.0, 12.0]])
    f = plant.spring(st)
    _, g = plant._relief(st)
    hub = st[:, :2] + np.einsum("bij,bj->bi", g, f)
    np.testing.assert_allclose(
        f, curve_torque(st[:, 2:4] - hub, plant.k_seg, plant.t_seg), rtol=1e-12, atol=1e-12 * np.abs(f).max()
    )
    assert np.all(np.linalg.eigvalsh(g) > 0)
    ratio = np.einsum("bii->bi", g) * plant.k  # G K on the diagonal
    assert np.all(ratio > 1e-3) and np.all(ratio < 0.2)
    # the same arm with linear springs: (I + K G) f = K (theta_m - y)
    lin = ArmPlant([robot.replace_path("drives.reducer", None)] * 3, model="flexible-link")
    assert not lin.curved
    fl = lin.spring(st)
    np.testing.assert_allclose(
        fl + np.einsum("bi,bij,bj->bi", lin.k, g, fl), lin.k * (st[:, 2:4] - st[:, :2]), rtol=1e-10
    )


def test_stiff_quasi_static_plant_linearises_to_the_series_compliance_model():
    # the stiff scara-600 (catalogue curves: small torsions on the first segment): the plant's Jacobian at
    # rest is linearised_servo_system's state matrix, whose joint springs are the series ones K_eff
    robot = _stiff_600()
    plant = ArmPlant([robot], model="flexible-link")
    ref = np.array([0.2, 1.3, 0, 0, 0, 0.0])
    st0 = plant.rest_state(ref)
    h = 1e-8
    jac = _plant_jacobian(plant, st0, ref, h)
    system = linearised_servo_system(robot, 0.2, 1.3, model="flexible-link")
    a, _ = system.state_space()
    assert np.abs(jac - a).max() < 1e-6 * np.abs(a).max()
    # and the joint block is not the bare spring's
    k = system.stiffness_matrix
    assert np.all(np.diag(k)[:2] < 0.99 * np.array(robot.joints.stiffness))


def test_compiled_series_spring_is_the_array_version():
    # the compiled loop of the series springs (no dynamic vector) against the array expressions, at states
    # with rates (the velocity-product terms) and torsions across the catalogue curve's breakpoints, over a
    # batch with leading axes (the output samples)
    robot = _stiff_600()
    for r in (robot, robot.replace_path("drives.reducer", None)):
        plant = ArmPlant([r, r], model="flexible-link")
        rng = np.random.default_rng(7)
        st = rng.normal(size=(5, 2, plant.n_state)) * [0.5, 1.0, 0.5, 1.0, 3.0, 3.0, 3.0, 3.0]
        t1 = plant.t_seg[..., 0] / plant.k_seg[..., 0] if plant.curved else np.full((2, 2), 1e-3)
        st[..., 2:4] = st[..., 0:2] + t1 * rng.normal(size=(5, 2, 2)) * 4.0
        fast = plant.spring(st)
        plant.compiled_series = False
        ref = plant.spring(st)
        np.testing.assert_allclose(fast, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
        assert np.abs(ref).max() > 0


def test_a_pick_infeasible_on_the_bending_links_backs_off_to_a_gentler_feasible_candidate(monkeypatch):
    # stiff links that stay dynamic: the search runs on the flexible-joint plant and its pick is simulated on the
    # bending links, where a pick at a peak limit's edge may exceed it (the bending adds torque).  The back-off
    # is forced here (the pick's re-simulation is made infeasible), so what is tested does not hang on how
    # close to the edge one CPU's rounding puts the pick
    import dataclasses
    from pathlib import Path

    import scaralab.control.cycle_time as ct
    from scaralab.robot.files import load_robot

    robot = load_robot(Path(__file__).parents[1] / "data" / "stiff-links-800.toml")
    real = ct._evaluate
    resimulated = {}  # scale -> the real candidate simulated on the bending links

    def over_its_peak(candidate):  # as if the bending had pushed a torque over its peak
        return dataclasses.replace(candidate, feasible=False, reason="limit reached: joint 1 peak torque")

    def evaluate(robot, q0, q1, base, scales, shaper, opts):
        if not (opts.get("stiff_ok") and opts["model"] == "flexible-link"):
            return real(robot, q0, q1, base, scales, shaper, opts)
        out = real(robot, q0, q1, base, scales, shaper, opts)
        resimulated[scales[0]] = out[0]
        return [over_its_peak(out[0])] if len(resimulated) == 1 else out

    monkeypatch.setattr(ct, "_evaluate", evaluate)
    kw = dict(model="flexible-link", shaper="none", grid=(0.3, 0.6), refine_steps=0, full_check=False)
    res = ct.cycle_time(robot, **kw)
    assert "searched on the flexible-joint plant" in res.search
    assert list(resimulated) == [0.6, 0.3]  # the best, then the next gentler feasible candidate
    assert resimulated[0.3].feasible
    assert res.settled and res.acceleration_scale == 0.3 and res.cycle_time_s == resimulated[0.3].cycle_time_s
    assert "the search's best (s = 0.6) is infeasible on the flexible-link plant (limit reached" in res.search
    assert "(s = 0.3) is reported" in res.search

    # nothing gentler passes (the stored re-simulations, made infeasible): the best's own result is reported,
    # not settled
    def none_passes(robot, q0, q1, base, scales, shaper, opts):
        if opts.get("stiff_ok") and opts["model"] == "flexible-link":
            return [over_its_peak(resimulated[scales[0]])]
        return real(robot, q0, q1, base, scales, shaper, opts)

    monkeypatch.setattr(ct, "_evaluate", none_passes)
    res = ct.cycle_time(robot, **kw)
    assert not res.settled and math.isnan(res.cycle_time_s) and res.acceleration_scale == 0.6
    assert "next gentler" not in res.search
