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
    report_quick: bool


FULL = Sizes(kin=1_000_000, memory=10_000_000, peer_loop=20_000, peer_batch=200_000, modal=1_000_000,
             eigh_sample=2_000, frf_freqs=10_000, frf_poses=1_000, response_times=10_000, repeats=7,
             cli_repeats=7, report_repeats=2, report_quick=False)
SMOKE = Sizes(kin=10_000, memory=100_000, peer_loop=500, peer_batch=2_000, modal=10_000, eigh_sample=100,
              frf_freqs=200, frf_poses=20, response_times=500, repeats=2, cli_repeats=2, report_repeats=1,
              report_quick=True)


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


def _run_times(cmd: list[str], env: dict[str, str], repeats: int, warmup: int = 1) -> list[float]:
    import subprocess
    import time

    times = []
    for i in range(warmup + repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if i >= warmup:
            times.append(time.perf_counter() - t0)
    return times


def case_cli_help(ctx: Context) -> Row:
    import subprocess
    import sys

    cmd, env = _scaralab_command()
    row = Row("cli_help", "`scaralab --help` start-up", "1 process", 1, bare_label="`python -c pass`")
    times = _run_times(cmd + ["--help"], env, ctx.sizes.cli_repeats)
    row.ours_s = float(np.median(times))
    row.bare_s = float(np.median(_run_times([sys.executable, "-c", "pass"], env, ctx.sizes.cli_repeats)))
    row.extra["times_s"] = times
    probe = ("import sys\nfrom scaralab.cli import app\n"
             "print(','.join(m for m in ('matplotlib', 'sympy', 'scipy', 'mujoco', 'numpy') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", probe], env=env, check=True, capture_output=True, text=True).stdout.strip()
    heavy = [m for m in loaded.split(",") if m and m != "numpy"]
    row.extra["heavy_modules_at_startup"] = heavy
    row.extra["numpy_at_startup"] = "numpy" in loaded.split(",")
    row.checks.append(Check("median start-up", row.ours_s, TARGET_HELP_S, "<=", " s", f"median of {len(times)} runs"))
    row.checks.append(Check("heavy modules imported", float(len(heavy)), 0.0, "<=", "",
                            ", ".join(heavy) if heavy else "no matplotlib, sympy, scipy or mujoco"))
    row.notes.append(f"subprocess `{' '.join(cmd[-1:])} --help`, {ctx.sizes.cli_repeats} runs after 1 warm-up; "
                     f"baseline is the bare interpreter start-up; numpy imported at start-up: {row.extra['numpy_at_startup']}")
    return row


def case_report(ctx: Context) -> Row:
    import tempfile
    from pathlib import Path

    cmd, env = _scaralab_command()
    quick = ["--quick"] if ctx.sizes.report_quick else []
    row = Row("report", "`scaralab report` end to end" + (" (--quick)" if quick else ""), "default robot", 1,
              bare_label="—")
    with tempfile.TemporaryDirectory(prefix="scaralab-bench-") as tmp:
        out = Path(tmp) / "report"
        times = _run_times(cmd + ["report", "--out", str(out)] + quick, env, ctx.sizes.report_repeats,
                           warmup=0 if ctx.smoke else 1)
        files = sorted(p.name for p in out.rglob("*") if p.is_file())
    row.ours_s = float(np.median(times))
    row.bare_s = None
    row.extra["times_s"] = times
    row.extra["files_written"] = len(files)
    row.checks.append(Check("median wall time", row.ours_s, TARGET_REPORT_S, "<=", " s",
                            f"median of {len(times)} runs" + ("" if ctx.smoke else " after 1 warm-up")))
    row.notes.append(f"subprocess `scaralab report --out TMP{' --quick' if quick else ''}`; {len(files)} files written; "
                     "the report grows as sections land, so this row tracks main")
    return row


CASES.extend([case_cli_help, case_report])
