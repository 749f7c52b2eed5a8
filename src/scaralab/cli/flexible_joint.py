"""``scaralab modal-map``: pose-dependent modes of the flexible-joint arm."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from scaralab.cli.common import (
    MAX_FREQUENCY_HZ,
    ConfigOption,
    RobotOption,
    JsonOption,
    OutOption,
    console,
    emit,
    load,
    out_dir,
    progress,
    quill_z,
)
import math

__all__ = ["register", "parse_floats", "MAX_GRID", "MAX_Q2_POINTS"]

# CLI sizes beyond which the dense outputs (JSON of every map value, meshgrids) exhaust memory;
# the library functions take explicit arrays for larger studies
MAX_GRID = 1001  # 1e6 map points per branch: a few seconds, 0.4 GB with --json
MAX_Q2_POINTS = 100001


def parse_floats(text: str | None, option: str) -> list[float]:
    """Parse ``"a,b,c"`` into finite positive floats (a ConfigError names ``option`` otherwise)."""
    from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)

    if text is None or not text.strip():
        return []
    out = []
    for part in text.split(","):
        try:
            v = float(part)
        except ValueError:
            raise ConfigError(f"{option}: expected comma-separated numbers (got {text!r})") from None
        if not (math.isfinite(v) and 0 < v <= MAX_FREQUENCY_HZ):
            raise ConfigError(
                f"{option}: values must be finite, > 0 and <= {MAX_FREQUENCY_HZ:g} (got {part.strip()!r})"
            )
        out.append(v)
    return out


def register(app: typer.Typer) -> None:
    @app.command("modal-map")
    def modal_map(
        config: ConfigOption = None,
        robot_name: RobotOption = None,
        model: Annotated[
            str,
            typer.Option(
                "--model",
                help="flexible-joint (2 DOF, motors held), "
                "flexible-joint-4dof (two-inertia drives under PD servo), or flexible-link / "
                "flexible-link-4dof (bending links and quill, --z-m).",
            ),
        ] = "flexible-joint",
        q2_points: Annotated[
            int, typer.Option("--q2-points", help="Elbow angles over the q2 joint range, 2 to 100001.")
        ] = 181,
        grid: Annotated[
            int, typer.Option("--grid", help="X-Y map points per axis over [-reach, reach], 2 to 1001.")
        ] = 101,
        branch: Annotated[
            str, typer.Option("--branch", help="IK branch of the map: elbow-down, elbow-up or both.")
        ] = "both",
        excitation_hz: Annotated[
            Optional[str],
            typer.Option("--excitation-hz", help="Excitation frequencies [Hz] drawn on the diagram, e.g. 2,4,6."),
        ] = None,
        track: Annotated[bool, typer.Option("--track/--no-track", help="Track modes by MAC across poses.")] = True,
        z_m: Annotated[
            float,
            typer.Option(
                "--z-m",
                help="Quill position z [m], -quill.stroke <= z <= 0 (flexible-link "
                "models): 0 = top; the quill's free length is -z.",
            ),
        ] = 0.0,
        as_json: JsonOption = False,
        out: OutOption = None,
    ) -> None:
        """Natural frequencies against the elbow angle, the X-Y map of the first frequency, the worst pose.

        The arm on compliant joints in the horizontal plane: its frequencies depend on q2 (and the payload) only, so the map is the q2 curve seen through inverse kinematics.

        Example: scaralab modal-map --model flexible-joint --grid 81 --excitation-hz 2,4 --out out/map
        """
        import numpy as np  # local: start-up (numpy loads when the command runs)

        from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)
        from scaralab.models.registry import (
            ModelOptions,
            build_system,
        )  # local: start-up (the command's numerics load when it runs)
        from scaralab.vibration.damping import damping_of  # local: start-up (the command's numerics load when it runs)
        from scaralab.vibration.modal import (
            UNDAMPED_PROBLEM,
        )  # local: start-up (the command's numerics load when it runs)
        from scaralab.vibration.pose_maps import (
            check_branch,
            check_pose_model,
            first_frequency_map,
            frequencies_vs_q2,
            worst_pose,
        )  # local: start-up (the command's numerics load when it runs)

        check_pose_model(model)
        check_branch(branch)
        robot = load(config, robot_name)
        z_m = quill_z(robot, z_m, model)
        if not 2 <= q2_points <= MAX_Q2_POINTS:
            raise ConfigError(f"--q2-points: must be between 2 and {MAX_Q2_POINTS} (got {q2_points})")
        if not 2 <= grid <= MAX_GRID:
            raise ConfigError(f"--grid: must be between 2 and {MAX_GRID} points per axis (got {grid})")
        exc = parse_floats(excitation_hz, "--excitation-hz")
        directory = out_dir(
            out, figures=("frequency_vs_q2", "modal_map"), files=("frequency_vs_q2.csv", "modal_map.csv")
        )
        with progress() as bar:
            task = bar.add_task("modal map", total=4 if directory else 3)
            sweep = frequencies_vs_q2(robot, model, n=q2_points, track=track, excitation_hz=exc, z=z_m)
            bar.advance(task)
            try:
                fmap = first_frequency_map(robot, model, n=grid, branch=branch, z=z_m)
            except ConfigError as exc:  # "no grid point is reachable": the grid is too coarse
                raise ConfigError(f"--grid {grid}: {str(exc).removeprefix('x, y: ')}") from None
            bar.advance(task)
            worst = worst_pose(robot, model, z=z_m)
            compliance = _principal_compliance(robot, sweep, model, z_m)
            bar.advance(task)
            if directory:
                _write_outputs(directory, sweep, fmap)
                bar.advance(task)
        sd, md = sweep.to_dict(), fmap.to_dict()
        data = {
            "model": model,
            "z_m": z_m,
            "dof_names": sd["dof_names"],
            "q2_deg": sd["q2_deg"],
            "natural_frequencies_hz": sd["natural_frequencies_hz"],
            "sorted_frequencies_hz": sd["sorted_frequencies_hz"],
            "damping_ratios": sd["damping_ratios"],
            "tracked": sd["tracked"],
            "excitation_hz": sd["excitation_hz"],
            "x_m": md["x_m"],
            "y_m": md["y_m"],
            "branches": md["branches"],
            "first_frequency_hz": md["first_frequency_hz"],
            "worst_pose": md["worst_pose"],
            "worst_elbow": worst.to_dict(),
            "tip_compliance_principal_m_per_n": compliance,
            "natural_frequencies_source": UNDAMPED_PROBLEM,
            "damping_ratios_source": "phi^T C phi / (2 omega) of the undamped modes (light-damping approximation)",
            "damping": {**damping_of(build_system(robot, model, ModelOptions())).to_dict(), "used_by_analysis": False},
            "defaults_used": list(robot.defaults_used),
        }
        if as_json:
            emit(data, True)
            return
        from rich.table import Table  # local: heavy (rich)

        t = Table(title=f"modal map: {model} on {robot.name}", header_style="bold")
        t.add_column("mode")
        t.add_column("min [Hz]")
        t.add_column("at q2 [deg]")
        t.add_column("max [Hz]")
        t.add_column("at q2 [deg]")
        f = sweep.natural_frequencies_hz
        q2d = np.degrees(sweep.q2)
        for j in range(f.shape[1]):
            lo, hi = int(np.argmin(f[:, j])), int(np.argmax(f[:, j]))
            t.add_row(str(j + 1), f"{f[lo, j]:.4g}", f"{q2d[lo]:.1f}", f"{f[hi, j]:.4g}", f"{q2d[hi]:.1f}")
        con = console()
        con.print(t)
        con.print(f"frequencies: {UNDAMPED_PROBLEM}; damping: {data['damping']['description']}", soft_wrap=True)
        wp = md["worst_pose"]
        con.print(
            f"lowest first frequency {worst.frequency_hz:.4g} Hz at q2 = {np.degrees(worst.q2):.2f} deg; "
            f"on the map {wp['frequency_hz']:.4g} Hz at (x, y) = ({wp['x_m']:.3f}, {wp['y_m']:.3f}) m "
            f"({wp['branch']})"
        )
        if directory:
            con.print(f"figures and CSV written to {directory}")


def _principal_compliance(robot, sweep, model, z=0.0):
    """Principal static tip compliances [m/N] over the sweep (independent of q1), or None with a rigid-body mode."""
    from scaralab.errors import InvalidSystemError  # local: start-up (the command's numerics load when it runs)
    from scaralab.vibration.tip_response import (
        pose_tip_compliance,
    )  # local: start-up (the command's numerics load when it runs)

    try:
        return pose_tip_compliance(robot, 0.0, sweep.q2, model, z=z).principal
    except InvalidSystemError:
        return None


def _write_outputs(directory, sweep, fmap) -> None:
    """The CSV tables and figures of the map, written atomically into the ``--out`` folder."""
    directory.write_text("frequency_vs_q2.csv", sweep.to_csv())
    directory.write_text("modal_map.csv", fmap.to_csv())
    for name, res in (("frequency_vs_q2", sweep), ("modal_map", fmap)):
        fig = res.plot()
        directory.save_figure(fig, name)
    directory.commit()
