"""``scaralab shaper``, ``scaralab shaper-schedule`` and ``scaralab residual-map``: the shaper family,
pose-scheduled shaping exported for a controller, and residual vibration over the workspace."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Annotated, Iterator, Optional

import typer

from scaralab.cli.common import (
    ConfigOption,
    PlantModelOption,
    PlantZOption,
    progress,
    JsonOption,
    OutOption,
    RobotOption,
    console,
    emit,
    finite,
    load,
    out_dir,
    parse_pair,
)
import json
import math

__all__ = ["register"]

# library parameter -> option (the library's errors name the parameter, the CLI the flag)
_FLAGS = {
    "type": "--type",
    "freq_hz": "--freq-hz",
    "shaper damping ratio": "--damping-ratio",
    "EI shaper damping ratio": "--damping-ratio",
    "2hump_ei damping ratio": "--damping-ratio",
    "3hump_ei damping ratio": "--damping-ratio",
    "SI damping ratio": "--damping-ratio",
    "SI band": "--band-hz",
    "band_hz": "--band-hz",
    "controller_cycle": "--controller-cycle-ms",
    "regions": "--regions",
    "grid": "--grid",
    "window": "--window",
    "band_mm": "--band-mm",
    "shaper": "--type",
    "duration": "--duration",
}


@contextmanager
def _flags(*options: str) -> Iterator[None]:
    """Re-raise a library error that names a parameter of the running command with its option's name instead.

    Only the command's own ``options`` are named: a design damping ratio derived from the arm's modes is not
    the ``--damping-ratio`` of ``shaper``, and a command without that option must not blame it.
    """
    from scaralab.errors import ScaraError  # local: start-up (the command's numerics load when it runs)

    try:
        yield
    except ScaraError as exc:
        head, sep, rest = str(exc).partition(":")
        if sep and _FLAGS.get(head) in options:
            raise type(exc)(f"{_FLAGS[head]}:{rest}") from None
        raise


CycleMsOption = Annotated[
    float,
    typer.Option("--controller-cycle-ms", help="Controller cycle the exported impulse times are rounded to [ms]."),
]


def _cycle_s(cycle_ms: float) -> float:
    return 1e-3 * finite(cycle_ms, "--controller-cycle-ms", positive=True)


def register(app: typer.Typer) -> None:
    @app.command("shaper")
    def shaper(
        freq_hz: Annotated[
            float,
            typer.Option(
                "--freq-hz", help="Design frequency [Hz] (required; si without --band-hz: a ±20 % band about it)."
            ),
        ],
        kind: Annotated[
            str,
            typer.Option(
                "--type",
                help="zv, mzv, zvd, zvdd, ei, 2hump_ei, 3hump_ei or si (specified insensitivity over --band-hz).",
            ),
        ] = "zvd",
        damping_ratio: Annotated[
            float,
            typer.Option(
                "--damping-ratio",
                help="Design damping ratio [-] (0 <= zeta < 1; EI: <= 0.3, 2hump_ei <= 0.3, 3hump_ei <= 0.2, si: <= 0.75).",
            ),
        ] = 0.0,
        band_hz: Annotated[
            Optional[str], typer.Option("--band-hz", help="SI band LO,HI [Hz] on which the residual stays <= 5 %.")
        ] = None,
        accel: Annotated[
            float, typer.Option("--accel", help="Tool acceleration of the smoothing figure [m/s^2].")
        ] = 10.0,
        cycle_ms: CycleMsOption = 1.0,
        as_json: JsonOption = False,
        out: OutOption = None,
    ) -> None:
        """One shaper of the family: impulses, duration, residual at design, 5 % band, smoothing.

        smoothing_mm is the path deviation 0.5 a sigma^2 the shaper causes on a corner taken at
        acceleration a (sigma^2: variance of the impulse times). With --out: the sensitivity
        figure (shaper.png/svg) and the impulse table for a controller (shaper.json, shaper.csv:
        times rounded to --controller-cycle-ms).

        Example: scaralab shaper --type ei --freq-hz 4 --damping-ratio 0.05 --json
        """
        from scaralab.control.scheduling import quantise  # local: start-up (the command's numerics load when it runs)
        from scaralab.control.shapers import (
            residual_vibration,
            shaper_figures,
            shaper_of_type,
        )  # local: start-up (the command's numerics load when it runs)

        directory = out_dir(out, figures=("shaper",), files=("shaper.json", "shaper.csv"))
        finite(freq_hz, "--freq-hz", positive=True)
        finite(damping_ratio, "--damping-ratio")
        finite(accel, "--accel", positive=True)
        cycle = _cycle_s(cycle_ms)
        band = parse_pair(band_hz, "--band-hz", point=False) if band_hz is not None else None
        if band is not None and kind != "si":
            from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)

            raise ConfigError("--band-hz: only the si shaper is designed for a band")
        with _flags("--type", "--freq-hz", "--damping-ratio", "--band-hz", "--controller-cycle-ms"):
            s = shaper_of_type(kind, freq_hz, damping_ratio, band)
            fig = shaper_figures(s, freq_hz, damping_ratio, accel)
            q, shift = quantise(s, cycle)

        qres = 100.0 * float(residual_vibration(q, 2.0 * math.pi * freq_hz, damping_ratio))
        data = fig.to_dict()
        if band is not None:
            data["si_band_hz"] = list(band)
        data["controller"] = {
            "cycle_s": cycle,
            "times_s": q.times,
            "amplitudes": q.amplitudes,
            "quantisation_s": shift,
            "residual_at_design_percent": qres,
        }
        if directory is not None:
            from scaralab.cli.common import _jsonable  # local: start-up (the command's numerics load when it runs)

            directory.write_text("shaper.json", json.dumps(_jsonable(data), indent=2))
            directory.write_text("shaper.csv", s.to_csv(cycle))
            directory.save_figure(fig.plot(), "shaper")
            directory.commit()
        if as_json:
            emit(data, True)
            return
        lo, hi = fig.band_5pct_hz
        emit(
            {
                "type": kind,
                "times_s": s.times,
                "amplitudes": s.amplitudes,
                "duration_s": s.duration,
                "residual_at_design_percent": f"{fig.residual_at_design_percent:.4g}",
                "band_5pct_hz": f"{lo:.4g} - {hi:.4g}" if math.isfinite(lo) else "none (V > 5 % at the design)",
                "smoothing_mm": f"{fig.smoothing_mm:.4g} at {accel:g} m/s^2",
                "controller_times_s": q.times,
                "controller_amplitudes": q.amplitudes,
                "controller_quantisation_s": f"{shift:.3g} (cycle {cycle:g} s; residual at design {qres:.3g} %)",
            },
            False,
        )

    @app.command("shaper-schedule")
    def shaper_schedule(
        kind: Annotated[
            str, typer.Option("--type", help="Shaper type per mode: zv, mzv, zvd, zvdd, ei, 2hump_ei, 3hump_ei.")
        ] = "zvd",
        regions: Annotated[int, typer.Option("--regions", help="Number of equal |q2| regions of the table.")] = 12,
        cycle_ms: CycleMsOption = 1.0,
        config: ConfigOption = None,
        robot_name: RobotOption = None,
        as_json: JsonOption = False,
        out: OutOption = None,
    ) -> None:
        """The pose-scheduled shaper as a table a motion controller can load: |q2| region -> impulses.

        Every underdamped closed-loop mode is shaped (one shaper per mode, convolved); impulse
        times are rounded to the controller cycle (amplitudes still sum to 1), and each row gives
        the rounding and the residual it leaves at the region's modes. With --out:
        shaper_schedule.json and shaper_schedule.csv.

        Example: scaralab shaper-schedule --type zvd --controller-cycle-ms 1 --out sched
        """
        from scaralab.control.scheduling import (
            shaper_schedule as build,
        )  # local: start-up (the command's numerics load when it runs)

        robot = load(config, robot_name)
        directory = out_dir(out, files=("shaper_schedule.json", "shaper_schedule.csv"))
        cycle = _cycle_s(cycle_ms)
        with _flags("--type", "--regions", "--controller-cycle-ms"):
            sched = build(robot, kind, regions, cycle)
        data = sched.to_dict()
        if directory is not None:
            from scaralab.cli.common import _jsonable  # local: start-up (the command's numerics load when it runs)

            directory.write_text("shaper_schedule.json", json.dumps(_jsonable(data), indent=2))
            directory.write_text("shaper_schedule.csv", sched.to_csv())
            directory.commit()
        if as_json:
            emit(data, True)
            return
        from rich.table import Table  # local: heavy (rich)

        t = Table(title=f"{kind} scheduled on |q2| (controller cycle {cycle:g} s)")
        for h in ("|q2| [rad]", "modes [Hz]", "times [s]", "amplitudes", "rounding [s]", "residual [%]"):
            t.add_column(h, overflow="fold")
        for r in data["regions"]:
            t.add_row(
                f"{r['q2_low_rad']:.3f}-{r['q2_high_rad']:.3f}",
                ", ".join(f"{v:.3g}" for v in r["design_freq_hz"]),
                " ".join(f"{v:.3f}" for v in r["times_s"]),
                " ".join(f"{v:.3f}" for v in r["amplitudes"]),
                f"{r['quantisation_s']:.2g}",
                f"{r['residual_at_design_percent']:.2g}",
            )
        console().print(t)

    @app.command("residual-map")
    def residual_map_cmd(
        grid: Annotated[
            int, typer.Option("--grid", help="Grid points per side over the square around the reachable disc.")
        ] = 9,
        kind: Annotated[
            str,
            typer.Option(
                "--type",
                help="Shaper type of the fixed and scheduled methods (zv, mzv, zvd, zvdd, ei, 2hump_ei, 3hump_ei).",
            ),
        ] = "zvd",
        duration: Annotated[float, typer.Option("--duration", help="Duration of each 300 mm move [s].")] = 0.5,
        window: Annotated[
            float, typer.Option("--window", help="Residual window after the shaped reference [s].")
        ] = 1.0,
        band_mm: Annotated[float, typer.Option("--band-mm", help="Settling band half-width [mm].")] = 0.02,
        branch: Annotated[str, typer.Option("--branch", help="both, elbow-down or elbow-up.")] = "both",
        moves: Annotated[
            str,
            typer.Option(
                "--moves",
                help="grid (a 300 mm move ending at each grid point) or long (the standard cycle and long moves across the workspace, --duration each, elbow-down or --branch).",
            ),
        ] = "grid",
        model: PlantModelOption = "flexible-joint",
        z_m: PlantZOption = 0.0,
        config: ConfigOption = None,
        robot_name: RobotOption = None,
        as_json: JsonOption = False,
        out: OutOption = None,
    ) -> None:
        """Residual vibration after a 300 mm move ending at each grid point, per method, over the workspace.

        Methods: unshaped; fixed shapers designed at the start pose, the end pose and the centre of
        the band the modes sweep along the move; SI covering that band; the pose-scheduled shaper.
        All moves are simulated together (nonlinear arm, batched RK4; --model flexible-link: with the
        bending links and quill, the bending vectors far above the servo band quasi-static so the step is set
        by the dynamic states (stiff, realistic links map in 1 ms steps); the shapers still on the
        flexible-joint modes; flexible-link-full: every vector integrated, refused for stiff links). Prints the worst point and
        the spread per method; --out writes residual_map.csv, residual_map.json and the maps
        (residual_map.png/svg).

        Example: scaralab residual-map --grid 7 --out map
        """
        from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)

        from scaralab.cli.common import quill_z  # local: start-up (the command's numerics load when it runs)
        from scaralab.control.plant import (
            check_plant_model,
        )  # local: start-up (the command's numerics load when it runs)

        robot = load(config, robot_name)
        directory = out_dir(out, figures=("residual_map",), files=("residual_map.csv", "residual_map.json"))
        try:
            check_plant_model(model)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace("model:", "--model:", 1)) from None
        z_m = quill_z(robot, z_m, model)
        if grid < 2 or grid > 41:
            raise ConfigError(f"--grid: must be between 2 and 41 points per side (got {grid})")
        finite(duration, "--duration", positive=True)
        finite(window, "--window", positive=True)
        finite(band_mm, "--band-mm", positive=True)
        branches = {"both": ("elbow-down", "elbow-up"), "elbow-down": ("elbow-down",), "elbow-up": ("elbow-up",)}
        if branch not in branches:
            raise ConfigError(f"--branch: must be one of both, elbow-down, elbow-up (got {branch!r})")
        if moves not in ("grid", "long"):
            raise ConfigError(f"--moves: must be grid or long (got {moves!r})")
        from scaralab.control.residual_map import (
            residual_map,
            schedule_comparison,
        )  # local: start-up (the command's numerics load when it runs)

        bar = progress()
        task = bar.add_task("residual map", total=None)
        started = False

        def say(text: str) -> None:  # the bar appears with the first step of the work, after every check
            nonlocal started
            if not started:
                bar.start()
                started = True
            bar.update(task, description=f"residual-map: {text}")

        try:
            with _flags("--type", "--grid", "--duration", "--window", "--band-mm"):  # checked before the work
                if moves == "grid":
                    rmap = residual_map(
                        robot,
                        grid,
                        kind=kind,
                        duration=duration,
                        window=window,
                        band_mm=band_mm,
                        branches=branches[branch],
                        on_progress=say,
                        model=model,
                        z=z_m,
                    )
                else:
                    rmap = schedule_comparison(
                        robot,
                        kind=kind,
                        duration=duration,
                        window=window,
                        band_mm=band_mm,
                        branch="elbow-down" if branch == "both" else branch,
                        on_progress=say,
                        model=model,
                        z=z_m,
                    )
            if directory is not None:  # while the bar is up: a failed write takes it away with the work's errors
                from scaralab.cli.common import _jsonable  # local: start-up (the command's numerics load when it runs)

                directory.write_text("residual_map.csv", rmap.to_csv())
                directory.write_text("residual_map.json", json.dumps(_jsonable(rmap.to_dict()), indent=2))
                directory.save_figure(rmap.plot(), "residual_map")
                directory.commit()
        except BaseException as exc:  # the bar is taken away, so that the error is the only line on stderr
            if started:
                bar.__exit__(type(exc), exc, exc.__traceback__)
            raise
        if started:
            bar.stop()
        if as_json:
            emit(rmap.to_dict(), True)
            return
        from rich.table import Table  # local: heavy (rich)

        from scaralab.control.settling import (
            format_bounded,
        )  # local: start-up (the command's numerics load when it runs)

        what = (
            f"a 300 mm move ending at each of {rmap.end_xy.shape[0]} points"
            if moves == "grid"
            else f"the standard cycle and {rmap.end_xy.shape[0] - 1} long moves"
        )
        t = Table(title=f"Residual after {what} ({kind}; window {window:g} s; resolution {rmap.resolution_mm:.2g} mm)")
        for h in (
            "method",
            "worst [mm]",
            "worst point [m]",
            "median [mm]",
            "spread [mm]",
            "worst settling [s]",
            "not settled",
        ):
            t.add_column(h)
        for r in rmap.summary():
            t.add_row(
                r["method"],
                format_bounded(r["worst_residual_mm"], rmap.resolution_mm, 4),
                f"({r['worst_point_m'][0]:.3g}, {r['worst_point_m'][1]:.3g}) {r['worst_branch']}",
                format_bounded(r["median_residual_mm"], rmap.resolution_mm, 4),
                f"{r['spread_mm']:.4g}",
                "-" if r["worst_settling_s"] is None else f"{r['worst_settling_s']:.3g}",
                str(r["not_settled_moves"]),
            )
        console().print(t)
