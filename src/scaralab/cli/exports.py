"""``scaralab export-ss`` and ``scaralab export-urdf``: the model handed to controller-design and robotics tools.

``export-ss`` writes the state space (A, B, C, D with named states, inputs and outputs)
of any ``--model`` at a pose, open or closed loop (:mod:`scaralab.models.state_space`);
``export-urdf`` the robot as URDF with its inertias (:mod:`scaralab.verify.urdf`).  Both
follow ``export-mjcf``: ``-o/--output FILE`` (an existing file only if scaralab wrote it)
or ``--out DIR``; everything is checked before any work.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from scaralab.cli.common import ConfigOption, JsonOption, ModelOption, PrintedOption, RobotOption, emit, load
from scaralab.cli.vibration import (
    BranchOption,
    DampingModeOption,
    PoseOption,
    Q1Option,
    Q2Option,
    RayleighOption,
    ZetaOption,
    ZOption,
)

__all__ = ["register"]

OutputFileOption = Annotated[
    Optional[Path],
    typer.Option(
        "--output",
        "-o",
        help="File to write, the format by its suffix (atomically; an existing file only if scaralab "
        "wrote it; its folder must exist).",
    ),
]


def _target(output: Path | None, out: Path | None, default_names: list[str], suffixes: tuple[str, ...]):
    """(OutputDir, [paths]) for ``-o FILE`` or ``--out DIR``, checked before any work."""
    from scaralab.cli.common import export_target  # local: start-up (the command's numerics load when it runs)
    from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)
    from scaralab.outputs import OutputDir  # local: start-up (the command's numerics load when it runs)

    if (output is None) == (out is None):
        raise ConfigError("-o/--output, --out: give either the file (-o FILE) or a folder (--out DIR)")
    if output is not None:
        return export_target(output, "--output", suffixes), [output]
    return OutputDir(out, "--out", names=default_names), [out / n for n in default_names]


def register(app: typer.Typer) -> None:
    @app.command("export-ss")
    def export_ss(
        output: OutputFileOption = None,
        out: Annotated[
            Optional[Path],
            typer.Option(
                "--out", help="Folder to write state_space_MODEL.npz, .mat and .json into instead (created if missing)."
            ),
        ] = None,
        config: ConfigOption = None,
        robot_name: RobotOption = None,
        model: ModelOption = "flexible-joint-4dof",
        paper_printed: PrintedOption = False,
        q1_deg: Q1Option = 0.0,
        q2_deg: Q2Option = 0.0,
        pose: PoseOption = None,
        branch: BranchOption = "elbow-down",
        z_m: ZOption = 0.0,
        damping_ratio: ZetaOption = None,
        rayleigh: RayleighOption = None,
        damping_mode: DampingModeOption = None,
        closed_loop: Annotated[
            bool,
            typer.Option(
                "--closed-loop",
                help="Close the servo loop (flexible-joint-4dof, flexible-link-4dof): the inputs are the "
                "joint references q_ref [rad], their rates [rad/s] and feedforward torques [N m]. Default: open loop, the "
                "servo removed, the inputs the generalized forces [N m] (motor torques on the motor angles).",
            ),
        ] = False,
        as_json: JsonOption = False,
    ) -> None:
        """Write the state space x' = A x + B u, y = C x + D u of a model at a pose (.npz, .mat or .json).

        States: the coordinates and their rates; outputs: the coordinates and the tool-point deflection
        tool_x, tool_y [m]; inputs: generalized forces (open loop) or servo references (--closed-loop), and
        the tool-point force F_x, F_y [N]. Names and units travel with the matrices; in Python,
        StateSpaceModel.to_control() gives a python-control StateSpace.

        Example: scaralab export-ss --model flexible-joint-4dof --q2-deg 90 --closed-loop -o arm.mat

        Example: scaralab export-ss --robot scara-600 --model flexible-joint --damping-ratio 0.02 --out ss --json
        """
        from scaralab.cli.common import quill_z  # local: start-up (the command's numerics load when it runs)
        from scaralab.cli.vibration import (
            _pose_deg,
            _system,
        )  # local: start-up (the command's numerics load when it runs)
        from scaralab.vibration.damping import damping_of  # local: start-up (the command's numerics load when it runs)
        from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)
        from scaralab.models.registry import ModelOptions  # local: start-up (the command's numerics load when it runs)
        from scaralab.models.state_space import (
            SERVO_MODELS,
            SS_SUFFIXES,
            model_state_space,
        )  # local: start-up (the command's numerics load when it runs)

        names = [f"state_space_{model}{s}" for s in SS_SUFFIXES]
        target, paths = _target(output, out, names, tuple(SS_SUFFIXES))
        if closed_loop and model not in SERVO_MODELS:
            raise ConfigError(
                f"--closed-loop: only the models with servo drives ({', '.join(SERVO_MODELS)}) have a "
                f"loop to close (got --model {model})"
            )
        robot = load(config, robot_name)
        if pose is not None:
            q1_deg, q2_deg = _pose_deg(robot, pose, branch, q1_deg, q2_deg)
        _, system = _system(
            config, model, paper_printed, q1_deg, q2_deg, damping_ratio, rayleigh, damping_mode, robot=robot, z_m=z_m
        )
        options = ModelOptions(
            printed=paper_printed, q1=math.radians(q1_deg), q2=math.radians(q2_deg), z=quill_z(robot, z_m, model)
        )
        ss = model_state_space(robot, model, options, closed_loop=closed_loop, system=system)
        for p in paths:
            target.write_bytes(p.name, ss.file_bytes(p.suffix))
        target.commit()
        poles = ss.poles()
        data = {
            "paths": [str(p) for p in paths],
            "model": model,
            "closed_loop": closed_loop,
            "q1_deg": q1_deg,
            "q2_deg": q2_deg,
            "states": list(ss.states),
            "state_units": list(ss.state_units),
            "inputs": list(ss.inputs),
            "input_units": list(ss.input_units),
            "outputs": list(ss.outputs),
            "output_units": list(ss.output_units),
            "poles_rad_s": {"real": poles.real.tolist(), "imag": poles.imag.tolist()},
            "damping": damping_of(system).to_dict(),
            "defaults_used": list(robot.defaults_used),
        }
        loop = "closed loop (servo)" if closed_loop else "open loop"
        emit(
            data,
            as_json,
            table=(
                f"State space of {system.name} ({loop}: {len(ss.states)} states, "
                f"{len(ss.inputs)} inputs, {len(ss.outputs)} outputs) written: " + ", ".join(str(p) for p in paths)
            ),
        )

    @app.command("export-urdf")
    def export_urdf(
        output: OutputFileOption = None,
        out: Annotated[
            Optional[Path], typer.Option("--out", help="Folder to write robot.urdf into instead (created if missing).")
        ] = None,
        config: ConfigOption = None,
        robot_name: RobotOption = None,
        as_json: JsonOption = False,
    ) -> None:
        """Write the robot as URDF (links with mass, centre of mass and inertia tensor; joint axes and limits).

        The horizontal arm of export-mjcf --model rigid: shoulder, elbow, quill (prismatic) and wrist, the
        payload fixed to the tool. Loads with yourdfpy, Pinocchio, ROS and other URDF tools.

        Example: scaralab export-urdf --robot scara-600 -o scara600.urdf
        """
        from scaralab.verify.urdf import (
            URDF_JOINTS,
            robot_to_urdf,
        )  # local: start-up (the command's numerics load when it runs)

        target, paths = _target(output, out, ["robot.urdf"], (".urdf",))
        robot = load(config, robot_name)
        target.write_text(paths[0].name, robot_to_urdf(robot))
        target.commit()
        emit(
            {
                "path": str(paths[0]),
                "robot": robot.name,
                "joints": list(URDF_JOINTS),
                "defaults_used": list(robot.defaults_used),
            },
            as_json,
            table=f"URDF written: {paths[0]}",
        )
