"""The benchmark rows: kinematics, dynamics, memory, modal map, FRF, time response, CLI.

Each case is a function ``(ctx) -> Row``; :data:`CASES` lists them in order.
A row whose scaralab module is not importable is returned skipped, with the
reason.  Targets are those of issue 7.
"""

from __future__ import annotations

import importlib
import math
import tracemalloc
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from . import kernels, peers
from .harness import Check, Peer, Row, fmt_seconds, time_call

__all__ = ["Sizes", "Context", "CASES", "FULL", "SMOKE"]

TARGET_RATIO_BARE = 1.5  # ours / bare numpy
TARGET_SPEEDUP_PEER = 10.0  # fastest peer time per pose / ours
TARGET_ROUND_TRIP_M = 1e-9
TARGET_MEMORY_RATIO = 4.0
TARGET_HELP_S = 0.3
TARGET_REPORT_S = 15.0

# Peer throughputs quoted in issue 7 (another 2-core machine) — context only, never a PASS/MISS.
QUOTED = {
    "fk": "pinocchio 0.9 M/s per call, MuJoCo batch 1.0 M/s (2 threads), roboticstoolbox ets.eval 1.8 M/s",
    "ik": "roboticstoolbox ik_LM 24 k/s (1.4 mm error at its default tolerance)",
    "jacobian": "pinocchio 1.3 M/s",
    "mass_matrix": "pinocchio 1.05 M/s",
    "modal_map": "loop of scipy.linalg.eigh about 24 µs per pose",
}


@dataclass(frozen=True)
class Sizes:
    """Problem sizes and repeat counts of one run."""

    kin: int
    memory: int
    peer_loop: int
    peer_batch: int
    modal: int
    eigh_sample: int
    frf_freqs: int
    frf_poses: int
    response_times: int
    repeats: int
    cli_repeats: int
    report_repeats: int


FULL = Sizes(kin=1_000_000, memory=10_000_000, peer_loop=20_000, peer_batch=200_000, modal=1_000_000,
             eigh_sample=2_000, frf_freqs=10_000, frf_poses=1_000, response_times=10_000, repeats=7,
             cli_repeats=7, report_repeats=2)
SMOKE = Sizes(kin=10_000, memory=100_000, peer_loop=500, peer_batch=2_000, modal=10_000, eigh_sample=100,
              frf_freqs=200, frf_poses=20, response_times=500, repeats=2, cli_repeats=2, report_repeats=1)


@dataclass
class Context:
    """What every case needs: the robot, the sizes, a seeded generator, a log function."""

    robot: Any
    sizes: Sizes
    smoke: bool
    log: Callable[[str], None]

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(20261213)


def _optional(module: str) -> Any:
    """Import a scaralab module that may not have landed yet (None when absent)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == module or module.startswith(exc.name + ".")):
            return None
        raise


def _poses(ctx: Context, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = ctx.rng()
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)


def _targets(ctx: Context, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Reachable targets from elbow-down poses kept 0.05 rad away from the singular q2 = 0, pi."""
    rng = ctx.rng()
    q1 = rng.uniform(-np.pi, np.pi, n)
    q2 = rng.uniform(0.05, np.pi - 0.05, n)
    a, b = ctx.robot.a, ctx.robot.b
    x, y = kernels.fk(a, b, q1, q2)
    return x, y, q1, q2


def _peer_checks(row: Row, key: str) -> None:
    row.checks.append(Check("ours/bare numpy", row.ratio_to_bare, TARGET_RATIO_BARE, "<=", "×"))
    speed = row.speedup_vs_peer
    note = "" if speed is not None else "no peer measured in this run"
    row.checks.append(Check("speedup vs fastest peer", speed, TARGET_SPEEDUP_PEER, ">=", "×", note))
    if key in QUOTED:
        row.notes.append(f"quoted in issue 7 (other machine, context only): {QUOTED[key]}")


def case_fk(ctx: Context) -> Row:
    from scaralab import kinematics

    n = ctx.sizes.kin
    robot, a, b = ctx.robot, ctx.robot.a, ctx.robot.b
    q1, q2 = _poses(ctx, n)
    row = Row("fk", "forward kinematics", f"{n:.0e} poses", n)
    row.ours_s = time_call(lambda: kinematics.forward(robot, q1, q2), ctx.sizes.repeats).median_s
    row.bare_s = time_call(lambda: kernels.fk(a, b, q1, q2), ctx.sizes.repeats).median_s
    x, y = kinematics.forward(robot, q1, q2)
    xb, yb = kernels.fk(a, b, q1, q2)
    row.extra["max_abs_diff_vs_bare_m"] = float(max(np.abs(x - xb).max(), np.abs(y - yb).max()))
    qs = np.stack([q1, q2], axis=-1)
    mj, pos = peers.mujoco_fk(robot, qs[: ctx.sizes.peer_batch], ctx.sizes.peer_loop, max(2, ctx.sizes.repeats // 2))
    row.peers += mj
    m = len(pos)
    row.extra["mujoco_max_abs_diff_m"] = float(np.abs(pos - np.stack([x[:m], y[:m]], axis=-1)).max())
    row.peers += peers.pinocchio_peers(robot, qs[: ctx.sizes.peer_loop], "fk", 3)
    row.peers += peers.rtb_peers(robot, qs[: ctx.sizes.peer_loop], "fk", 3)
    _peer_checks(row, "fk")
    row.notes.append(f"agreement: |ours - bare| <= {row.extra['max_abs_diff_vs_bare_m']:.1e} m, "
                     f"|ours - MuJoCo| <= {row.extra['mujoco_max_abs_diff_m']:.1e} m")
    return row


def case_fk_float32(ctx: Context) -> Row:
    """Informational: the float32 option weighed for FK (speed and accuracy of the bare kernel)."""
    n = ctx.sizes.kin
    a, b = ctx.robot.a, ctx.robot.b
    q1, q2 = _poses(ctx, n)
    f1, f2 = q1.astype(np.float32), q2.astype(np.float32)
    row = Row("fk_float32", "FK, float32 bare kernel (option weighed)", f"{n:.0e} poses", n,
              bare_label="bare numpy float64")
    row.ours_s = time_call(lambda: kernels.fk_float32(a, b, f1, f2), ctx.sizes.repeats).median_s
    row.bare_s = time_call(lambda: kernels.fk(a, b, q1, q2), ctx.sizes.repeats).median_s
    x, y = kernels.fk(a, b, q1, q2)
    x32, y32 = kernels.fk_float32(a, b, f1, f2)
    err = float(np.hypot(x32 - x, y32 - y).max())
    row.extra["max_position_error_m"] = err
    row.notes.append(f"float32 max tip-position error {err:.2e} m (inputs rounded to float32 included) vs float64; "
                     "the scaralab column is the float32 kernel here")
    return row


def case_ik(ctx: Context) -> Row:
    from scaralab import kinematics

    n = ctx.sizes.kin
    robot, a, b = ctx.robot, ctx.robot.a, ctx.robot.b
    x, y, _, _ = _targets(ctx, n)
    row = Row("ik", "inverse kinematics (elbow-down, status masks)", f"{n:.0e} targets", n)
    row.ours_s = time_call(lambda: kinematics.inverse(robot, x, y), ctx.sizes.repeats).median_s
    row.bare_s = time_call(lambda: kernels.ik(a, b, x, y), ctx.sizes.repeats).median_s
    sol = kinematics.inverse(robot, x, y)
    xr, yr = kinematics.forward(robot, sol.q1, sol.q2)
    err = float(np.hypot(xr - x, yr - y).max())
    row.extra["max_round_trip_error_m"] = err
    row.extra["valid_fraction"] = float(np.mean(sol.valid))
    bq1, bq2 = kernels.ik(a, b, x, y)
    dq = np.abs(np.angle(np.exp(1j * (bq1 - sol.q1))))
    row.extra["max_abs_diff_vs_bare_rad"] = float(max(dq.max(), np.abs(bq2 - sol.q2).max()))
    # the cheaper textbook formula, for context
    text_s = time_call(lambda: kernels.ik_textbook(a, b, x, y), ctx.sizes.repeats).median_s
    row.extra["textbook_kernel_s"] = text_s
    row.extra["ratio_to_textbook_kernel"] = row.ours_s / text_s
    row.checks.append(Check("max round-trip error", err, TARGET_ROUND_TRIP_M, "<=", " m"))
    row.peers.append(Peer("mujoco", "no API", note="MuJoCo has no inverse-kinematics solver"))
    row.peers.append(Peer("pinocchio", "no API" if peers.installed("pinocchio") else "not installed",
                          note="no closed-form IK; its CLIK loop is a user recipe, not timed"))
    qs = np.stack([x, y], axis=-1)[: max(10, ctx.sizes.peer_loop // 100)]
    row.peers += peers.rtb_peers(robot, qs, "ik", 1, targets=qs)
    _peer_checks(row, "ik")
    row.notes.append(f"baseline = the same formula bare (hypot, factored sin q2, no status/limits/wrap); "
                     f"scaralab also classifies every target (status, joint limits) and wraps q1 to [-pi, pi); "
                     f"|ours - bare| <= {row.extra['max_abs_diff_vs_bare_rad']:.1e} rad; valid {row.extra['valid_fraction']:.0%}")
    row.notes.append(f"the cheaper textbook kernel (cos q2 from x²+y², sin q2 = sqrt(1 - cos²), no hypot) takes "
                     f"{fmt_seconds(text_s)}: ours/textbook {row.extra['ratio_to_textbook_kernel']:.2f}× — scaralab keeps hypot "
                     f"and the factored form for accuracy at the workspace boundary")
    return row


def case_jacobian(ctx: Context) -> Row:
    from scaralab import kinematics

    n = ctx.sizes.kin
    robot, a, b = ctx.robot, ctx.robot.a, ctx.robot.b
    q1, q2 = _poses(ctx, n)
    row = Row("jacobian", "Jacobian (..., 2, 2)", f"{n:.0e} poses", n)
    row.ours_s = time_call(lambda: kinematics.jacobian(robot, q1, q2), ctx.sizes.repeats).median_s
    row.bare_s = time_call(lambda: kernels.jacobian(a, b, q1, q2), ctx.sizes.repeats).median_s
    jac = kinematics.jacobian(robot, q1, q2)
    qs = np.stack([q1, q2], axis=-1)[: ctx.sizes.peer_loop]
    peer, mj = peers.mujoco_jacobian(robot, qs, 3)
    row.peers.append(peer)
    row.extra["mujoco_max_abs_diff_m_per_rad"] = float(np.abs(mj - jac[: len(qs)]).max())
    row.peers += peers.pinocchio_peers(robot, qs, "jacobian", 3)
    row.peers += peers.rtb_peers(robot, qs, "jacobian", 3)
    _peer_checks(row, "jacobian")
    row.notes.append(f"agreement: |ours - MuJoCo| <= {row.extra['mujoco_max_abs_diff_m_per_rad']:.1e} m/rad")
    return row


def case_mass_matrix(ctx: Context) -> Row:
    n = ctx.sizes.kin
    row = Row("mass_matrix", "rigid-arm mass matrix M(q2)", f"{n:.0e} poses", n)
    dynamics = _optional("scaralab.dynamics")
    if dynamics is None:
        row.skipped = "scaralab.dynamics is not on this branch yet (merge main when it lands)"
        return row
    robot = ctx.robot
    q1, q2 = _poses(ctx, n)
    consts = kernels.mass_matrix_constants(dynamics.mass_matrix(robot, 0.0), dynamics.mass_matrix(robot, np.pi / 2))
    row.ours_s = time_call(lambda: dynamics.mass_matrix(robot, q2), ctx.sizes.repeats).median_s
    row.bare_s = time_call(lambda: kernels.mass_matrix(*consts, q2), ctx.sizes.repeats).median_s
    mm = dynamics.mass_matrix(robot, q2)
    row.extra["max_abs_diff_vs_bare_kg_m2"] = float(np.abs(mm - kernels.mass_matrix(*consts, q2)).max())
    qs = np.stack([q1, q2], axis=-1)[: ctx.sizes.peer_loop]
    peer, mj = peers.mujoco_mass_matrix(robot, qs, 3)
    row.peers.append(peer)
    row.extra["mujoco_max_abs_diff_kg_m2"] = float(np.abs(mj - mm[: len(qs)]).max())
    row.peers += peers.pinocchio_peers(robot, qs, "mass_matrix", 3)
    row.peers.append(Peer("roboticstoolbox", "no API" if peers.installed("roboticstoolbox") else "not installed",
                          note="ETS kinematic chains carry no inertia"))
    _peer_checks(row, "mass_matrix")
    row.notes.append(f"agreement: |ours - MuJoCo| <= {row.extra['mujoco_max_abs_diff_kg_m2']:.1e} kg m² "
                     f"(MuJoCo link x/y inertias raised to {peers._MIN_INERTIA:g}, which the planar M ignores)")
    return row


def _peak_ratio(fn: Callable[[], Any], in_bytes: int) -> tuple[float, int, int]:
    """(inputs + peak of new allocations) / (inputs + outputs), with the peak and the output bytes."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        out = fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    arrays = out if isinstance(out, tuple) else (out,)
    out_bytes = sum(a.nbytes for a in arrays)
    return (in_bytes + peak) / (in_bytes + out_bytes), peak, out_bytes


def case_memory(ctx: Context) -> Row:
    from scaralab import kinematics

    n = ctx.sizes.memory
    robot = ctx.robot
    q1, q2 = _poses(ctx, n)
    x, y = kernels.fk(robot.a, robot.b, q1, q2)
    row = Row("memory", "peak memory / (inputs + outputs)", f"{n:.0e} poses", n)
    items: list[tuple[str, Callable[[], Any], int]] = [
        ("forward", lambda: kinematics.forward(robot, q1, q2), q1.nbytes + q2.nbytes),
        ("inverse", lambda: (lambda s: (s.q1, s.q2, s.status))(kinematics.inverse(robot, x, y)), x.nbytes + y.nbytes),
        ("jacobian", lambda: kinematics.jacobian(robot, q1, q2), q1.nbytes + q2.nbytes),
    ]
    dynamics = _optional("scaralab.dynamics")
    if dynamics is not None:
        items.append(("mass_matrix", lambda: dynamics.mass_matrix(robot, q2), q2.nbytes))
    pose_modal = _optional("scaralab.pose_modal")
    if pose_modal is not None:
        items.append(("modal_map", lambda: pose_modal.pose_frequencies_hz(robot, q2), q2.nbytes))
    for name, fn, in_bytes in items:
        ratio, peak, out_bytes = _peak_ratio(fn, in_bytes)
        row.extra[f"{name}_ratio"] = ratio
        row.extra[f"{name}_peak_new_bytes"] = peak
        row.extra[f"{name}_output_bytes"] = out_bytes
        row.checks.append(Check(f"{name} peak/(in+out)", ratio, TARGET_MEMORY_RATIO, "<=", "×"))
    row.notes.append("peak of new allocations from tracemalloc (numpy reports its buffers to it), "
                     "inputs allocated before tracing")
    return row


CASES: list[Callable[[Context], Row]] = [case_fk, case_ik, case_jacobian, case_mass_matrix, case_memory, case_fk_float32]


def _scaralab_command() -> tuple[list[str], dict[str, str]]:
    """The ``scaralab`` console script beside this interpreter (else ``python -c``), and an environment
    whose PYTHONPATH puts the imported scaralab package first (so a worktree's source is the one timed)."""
    import os
    import sys
    from pathlib import Path

    import scaralab

    env = dict(os.environ)
    src = str(Path(scaralab.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("MPLBACKEND", "Agg")
    script = Path(sys.executable).with_name("scaralab")
    if script.exists():
        return [str(script)], env
    return [sys.executable, "-c", "import sys; from scaralab.cli import main; sys.exit(main())"], env


def _run_times(cmd: list[str], env: dict[str, str], repeats: int, warmup: int = 1,
               cpu: list[float] | None = None) -> list[float]:
    """Wall times [s] of ``repeats`` runs of ``cmd`` after ``warmup`` runs; the children's CPU times
    (user + system, less sensitive than wall time to other load on the machine) go to ``cpu``."""
    import resource
    import subprocess
    import time

    times = []
    for i in range(warmup + repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if i >= warmup:
            times.append(wall)
            if cpu is not None:
                cpu.append((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return times


def case_cli_help(ctx: Context) -> Row:
    import subprocess
    import sys

    cmd, env = _scaralab_command()
    row = Row("cli_help", "`scaralab --help` start-up", "1 process", 1, bare_label="`python -c pass`")
    cpu: list[float] = []
    times = _run_times(cmd + ["--help"], env, ctx.sizes.cli_repeats, cpu=cpu)
    row.ours_s = float(np.median(times))
    row.extra["cpu_s"] = cpu
    row.extra["median_cpu_s"] = float(np.median(cpu))
    row.bare_s = float(np.median(_run_times([sys.executable, "-c", "pass"], env, ctx.sizes.cli_repeats)))
    row.extra["times_s"] = times
    probe = ("import sys\nfrom scaralab.cli import app\n"
             "print(','.join(m for m in ('matplotlib', 'sympy', 'scipy', 'mujoco', 'numpy') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", probe], env=env, check=True, capture_output=True, text=True).stdout.strip()
    heavy = [m for m in loaded.split(",") if m and m != "numpy"]
    row.extra["heavy_modules_at_startup"] = heavy
    row.extra["numpy_at_startup"] = "numpy" in loaded.split(",")
    # the floor under the start-up: the interpreter with numpy, with typer, with both
    for name, code in (("numpy", "import numpy"), ("typer", "import typer"), ("numpy_typer", "import numpy, typer")):
        row.extra[f"python_import_{name}_s"] = float(np.median(_run_times([sys.executable, "-c", code], env,
                                                                         ctx.sizes.cli_repeats)))
    row.checks.append(Check("median start-up", row.ours_s, TARGET_HELP_S, "<=", " s",
                            f"median of {len(times)} runs; CPU time (user + sys) {row.extra['median_cpu_s']:.3g} s"))
    row.checks.append(Check("heavy modules imported", float(len(heavy)), 0.0, "<=", "",
                            ", ".join(heavy) if heavy else "no matplotlib, sympy, scipy or mujoco"))
    row.notes.append(f"subprocess `{' '.join(cmd[-1:])} --help`, {ctx.sizes.cli_repeats} runs after 1 warm-up; "
                     f"baseline is the bare interpreter start-up; numpy imported at start-up: {row.extra['numpy_at_startup']}; "
                     f"`python -c 'import numpy'` {fmt_seconds(row.extra['python_import_numpy_s'])}, 'import typer' "
                     f"{fmt_seconds(row.extra['python_import_typer_s'])}, both {fmt_seconds(row.extra['python_import_numpy_typer_s'])}")
    return row


def case_report(ctx: Context) -> Row:
    import tempfile
    from pathlib import Path

    cmd, env = _scaralab_command()
    if ctx.smoke:
        # the report itself takes many seconds and is exercised by the report tests: the smoke run
        # only checks that the command starts (the 15 s target is evaluated by the full run)
        row = Row("report", "`scaralab report` (smoke: --help only)", "default robot", 1, bare_label="—")
        times = _run_times(cmd + ["report", "--help"], env, 1, warmup=0)
        row.ours_s = float(np.median(times))
        row.checks.append(Check("median wall time", None, TARGET_REPORT_S, "<=", " s", "not run in --smoke"))
        row.notes.append("smoke: `scaralab report --help` only; run `python -m benchmarks --only report` for the report")
        return row
    row = Row("report", "`scaralab report` end to end", "default robot", 1, bare_label="—")
    with tempfile.TemporaryDirectory(prefix="scaralab-bench-") as tmp:
        out = Path(tmp) / "report"
        cpu: list[float] = []
        times = _run_times(cmd + ["report", "--out", str(out)], env, ctx.sizes.report_repeats, warmup=1, cpu=cpu)
        files = sorted(p.name for p in out.rglob("*") if p.is_file())
    row.ours_s = float(np.median(times))
    row.extra["times_s"] = times
    row.extra["cpu_s"] = cpu
    row.extra["median_cpu_s"] = float(np.median(cpu))
    row.extra["files_written"] = len(files)
    row.checks.append(Check("median wall time", row.ours_s, TARGET_REPORT_S, "<=", " s",
                            f"median of {len(times)} runs after 1 warm-up; CPU time (user + sys) "
                            f"{row.extra['median_cpu_s']:.3g} s"))
    row.notes.append(f"subprocess `scaralab report --out TMP`; {len(files)} files written; "
                     "the report grows as sections land, so this row tracks main")
    sections = _section_times(env)
    row.extra["section_build_s"] = sections
    top = sorted(sections.items(), key=lambda kv: -kv[1])[:4]
    row.notes.append("section build times in one process (figures not yet encoded): total "
                     f"{sum(sections.values()):.3g} s; slowest " + ", ".join(f"{k} {v:.2g} s" for k, v in top))
    return row


_SECTION_PROBE = """
import json, sys, time
from scaralab.report import SECTIONS, ReportOptions, build_sections
from scaralab.robot import load_robot
robot, times, t = load_robot(None), {}, [time.perf_counter()]
def done(spec):
    now = time.perf_counter(); times[spec.split(':')[-1]] = now - t[0]; t[0] = now
build_sections(robot, ReportOptions(), on_section=done)
print(json.dumps(times))
"""


def _section_times(env: dict[str, str]) -> dict[str, float]:
    """Build time [s] of each report section, in one child process (imports counted in the first)."""
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _SECTION_PROBE], env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


CASES.extend([case_cli_help, case_report])


TARGET_MODAL_S = 0.2
TARGET_MODAL_SPEEDUP = 100.0
TARGET_FRF_S = 2.0


def case_modal_map(ctx: Context) -> Row:
    n = ctx.sizes.modal
    row = Row("modal_map", "modal map, 2-DOF flexible joint", f"{n:.0e} poses", n)
    pose_modal = _optional("scaralab.pose_modal")
    if pose_modal is None:
        row.skipped = "scaralab.pose_modal (flexible-joint branch) is not on this branch yet"
        return row
    import scipy.linalg

    from scaralab import dynamics, flexible_joint

    robot = ctx.robot
    _, q2 = _poses(ctx, n)
    row.ours_s = time_call(lambda: pose_modal.pose_frequencies_hz(robot, q2), ctx.sizes.repeats).median_s
    fr = pose_modal.pose_frequencies_hz(robot, q2)
    k = flexible_joint.joint_matrices(robot)[0]
    consts = kernels.mass_matrix_constants(dynamics.mass_matrix(robot, 0.0), dynamics.mass_matrix(robot, np.pi / 2))
    kk = np.broadcast_to(k, (n, 2, 2))

    def bare() -> np.ndarray:
        return np.sqrt(kernels.generalized_eigvals_2x2(kernels.mass_matrix(*consts, q2), kk)) / (2.0 * np.pi)

    row.bare_s = time_call(bare, ctx.sizes.repeats).median_s
    # the loop of scipy.linalg.eigh the issue measures, on a sample, extrapolated per pose
    m = ctx.sizes.eigh_sample
    ms = dynamics.mass_matrix(robot, q2[:m])

    def loop() -> np.ndarray:
        return np.array([scipy.linalg.eigh(k, ms[i], eigvals_only=True) for i in range(m)])

    t_loop = time_call(loop, max(2, ctx.sizes.repeats // 2)).median_s / m
    row.peers.append(Peer("scipy.linalg.eigh loop", "measured", t_loop, "Python loop of eigh(K, M_i, eigvals_only=True)",
                          f"timed on {m} poses, extrapolated per pose"))
    row.peers.append(Peer("mujoco", "no API", note="no eigen-analysis of a linearised model"))
    loop_hz = np.sqrt(loop()) / (2.0 * np.pi)
    rel = float(np.abs(loop_hz - fr[:m]).max() / np.abs(loop_hz).max())
    row.extra["max_rel_diff_vs_eigh_loop"] = rel
    row.extra["eigh_loop_s_per_pose"] = t_loop
    row.extra["eigh_loop_extrapolated_s"] = t_loop * n
    if hasattr(pose_modal, "eigh_batched") or _optional("scaralab.modal_batch") is not None:
        modal_batch = _optional("scaralab.modal_batch")
        mm = dynamics.mass_matrix(robot, q2)
        row.extra["with_mode_shapes_s"] = time_call(lambda: modal_batch.eigh_batched(k, mm, vectors=True),
                                                    max(2, ctx.sizes.repeats // 2)).median_s
    row.checks.append(Check(f"time for {n:.0e} poses", row.ours_s * 1e6 / n if ctx.smoke else row.ours_s,
                            TARGET_MODAL_S, "<=", " s", "smoke: scaled to 1e6 poses" if ctx.smoke else ""))
    row.checks.append(Check("speedup vs eigh loop", t_loop * n / row.ours_s, TARGET_MODAL_SPEEDUP, ">=", "×",
                            "loop extrapolated from the sample"))
    row.notes.append(f"pose_frequencies_hz (M(q2) built + closed-form 2×2 eigenvalues); baseline = the same two steps bare; "
                     f"|ours - eigh loop| / max <= {rel:.1e}"
                     + (f"; with mass-normalised mode shapes (eigh_batched) {fmt_seconds(row.extra['with_mode_shapes_s'])}"
                        if "with_mode_shapes_s" in row.extra else ""))
    row.notes.append(f"quoted in issue 7 (other machine, context only): {QUOTED['modal_map']}")
    return row


def _flexible_systems(ctx: Context, q2: np.ndarray) -> list[Any]:
    from scaralab.models import ModelOptions, build_system

    return [build_system(ctx.robot, "flexible-joint", ModelOptions(q1=0.0, q2=float(v))) for v in q2]


def case_frf(ctx: Context) -> Row:
    nf, npose = ctx.sizes.frf_freqs, ctx.sizes.frf_poses
    row = Row("frf", "FRF sweep, tip receptance", f"{nf:.0e} freq × {npose:.0e} poses", nf * npose,
              bare_label="bare numpy fused closed form")
    tip_response = _optional("scaralab.tip_response")
    models = _optional("scaralab.models")
    if tip_response is None or models is None or "flexible-joint" not in models.MODELS:
        row.skipped = "scaralab.tip_response and the flexible-joint model (flexible branch) are not on this branch yet"
        return row
    frequency_response = _optional("scaralab.frequency_response")
    robot = ctx.robot
    q2 = np.linspace(0.1, np.pi - 0.1, npose)
    systems = _flexible_systems(ctx, q2)
    freq_hz = np.linspace(0.0, 100.0, nf)
    omega = 2.0 * np.pi * freq_hz
    reps = 1 if not ctx.smoke else ctx.sizes.repeats
    m = np.stack([s.mass_matrix for s in systems])
    k = np.stack([s.stiffness_matrix for s in systems])
    c = np.stack([s.damping_matrix for s in systems])
    t = np.stack([s.tip_matrix for s in systems])

    def ours() -> None:
        for s in systems:
            tip_response.tip_frf(s, freq_hz)

    def solve() -> np.ndarray:  # tip_frf's formula, batched over poses too: T solve(D, Tᵀ)
        w = omega[None, :, None, None]
        dyn = k[:, None] - w * w * m[:, None] + 1j * w * c[:, None]
        rhs = np.broadcast_to(np.swapaxes(t, -1, -2)[:, None], dyn.shape).astype(complex)
        return t[:, None] @ np.linalg.solve(dyn, rhs)

    with np.errstate(all="ignore"):
        row.ours_s = time_call(ours, reps, warmup=0 if not ctx.smoke else 1).median_s
        row.bare_s = time_call(lambda: kernels.frf_tip_rational(m, c, k, t, omega), max(2, reps)).median_s
        row.extra["batched_solve_s"] = time_call(solve, 1, warmup=0).median_s
        i = npose // 2
        ref = tip_response.tip_frf(systems[i], freq_hz)
        ref = np.asarray(getattr(ref, "receptance", getattr(ref, "h", ref)))
        fused = kernels.frf_tip_rational(m[i:i + 1], c[i:i + 1], k[i:i + 1], t[i:i + 1], omega)[0]
    if ref.shape == fused.shape:
        ok = np.isfinite(ref).all(axis=(-2, -1)) & np.isfinite(fused).all(axis=(-2, -1))
        err = float(np.abs(ref[ok] - fused[ok]).max() / np.abs(ref[ok]).max())
        row.extra["max_rel_diff_fused_vs_ours"] = err
        row.notes.append(f"|fused - tip_frf| / max <= {err:.1e} at q2 = {q2[i]:.3f} rad")
    row.notes.append("scaralab: a Python loop over poses of tip_frf (vectorised over frequencies: one batched complex "
                     "np.linalg.solve); no pose-batched FRF exists. Baseline: the same T D⁻¹ Tᵀ fused into one rational "
                     "function per entry (adjugate, det D as a polynomial in jω), all poses at once in cache-sized blocks; "
                     f"tip_frf's own method batched over poses (np.linalg.solve) takes {fmt_seconds(row.extra['batched_solve_s'])}; "
                     "systems are built outside the timing")
    if frequency_response is not None:
        def joint() -> None:
            for s in systems:
                frequency_response.receptance(s, omega)

        with np.errstate(all="ignore"):
            row.extra["receptance_loop_s"] = time_call(joint, reps, warmup=0 if not ctx.smoke else 1).median_s
        row.notes.append(f"joint-space receptance (frequency_response.receptance, modal sum) looped over the poses: "
                         f"{fmt_seconds(row.extra['receptance_loop_s'])}")
    scale = 1e7 / (nf * npose)
    row.checks.append(Check("time for 1e4 × 1e3", row.ours_s * scale, TARGET_FRF_S, "<=", " s",
                            "smoke: scaled to 1e7 pose-frequencies" if ctx.smoke else ""))
    return row


def case_response(ctx: Context) -> Row:
    nt = ctx.sizes.response_times
    row = Row("response", "harmonic time response, closed form", f"{nt:.0e} times", nt,
              bare_label="solve_ivp (DOP853, rtol 1e-10)")
    response = _optional("scaralab.response")
    models = _optional("scaralab.models")
    if response is None or models is None:
        row.skipped = "scaralab.response (vibration branch) is not on this branch yet"
        return row
    from scaralab.models import ModelOptions, build_system

    model = "flexible-joint" if "flexible-joint" in models.MODELS else "paper"
    system = build_system(ctx.robot, model, ModelOptions(q2=np.pi / 2))
    t = np.linspace(0.0, 2.0, nt)
    force = np.array([1.0, 0.5])
    big = 2.0 * np.pi * 5.0

    def closed() -> Any:
        return response.harmonic_response(system, t, force, big)

    def ivp() -> Any:
        return response.reference_response(system, t, force=lambda tau: force * np.sin(big * tau), rtol=1e-10, atol=1e-12)

    row.ours_s = time_call(closed, ctx.sizes.repeats).median_s
    row.bare_s = time_call(ivp, max(1, ctx.sizes.repeats // 3), warmup=0).median_s
    qc, qi = closed().q, ivp().q
    err = float(np.abs(qc - qi).max() / np.abs(qc).max())
    row.extra["max_rel_diff_vs_solve_ivp"] = err
    row.extra["speedup_vs_solve_ivp"] = row.bare_s / row.ours_s
    row.extra["model"] = model
    row.notes.append(f"{model} model at q2 = 90°, Q = [1, 0.5] sin(2π·5 Hz t) N m over 2 s; "
                     f"solve_ivp / closed form = {row.bare_s / row.ours_s:.3g}×; |closed - solve_ivp| / max = {err:.1e}")
    return row


CASES[CASES.index(case_memory) + 1:CASES.index(case_memory) + 1] = [case_modal_map, case_frf, case_response]
