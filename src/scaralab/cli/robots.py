"""``scaralab robots``: the realistic robots shipped with scaralab (``--robot NAME`` on every command)."""

from __future__ import annotations

from typing import Annotated

import typer

from scaralab.outputs.serialize import strict_dumps
from scaralab.cli.common import JsonOption, console

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    @app.command("robots")
    def robots(
        modes: Annotated[
            bool,
            typer.Option(
                "--modes/--no-modes",
                help="Also the first mode [Hz] of each arm with "
                "its motors held (flexible-joint model, stretched arm, rated payload).",
            ),
        ] = True,
        as_json: JsonOption = False,
    ) -> None:
        """The robots shipped with scaralab: name, reach, rated and maximum payload (sources: docs/robots.md).

        Use one with --robot NAME on any command that takes --config.

        Example: scaralab robots --json
        """
        from rich.table import Table  # local: heavy (rich)

        from scaralab.robot import (
            load_preset,
            preset_info,
            preset_names,
        )  # local: start-up (the command's numerics load when it runs)

        rows = []
        for name in preset_names():
            info = preset_info(name)
            robot = load_preset(name)
            row = {
                "name": name,
                "reach_m": robot.reach,
                "payload_kg": robot.payload.mass,
                "max_payload_kg": info.max_payload_kg,
                "description": info.description,
                "source_doc": info.source_doc,
            }
            if modes:
                from scaralab.models.registry import (
                    ModelOptions,
                    build_system,
                )  # local: start-up (the command's numerics load when it runs)
                from scaralab.vibration.modal import (
                    modal_analysis,
                )  # local: start-up (the command's numerics load when it runs)

                system = build_system(robot, "flexible-joint", ModelOptions(q2=0.0))
                row["first_mode_hz"] = float(modal_analysis(system).freq_hz[0])
            rows.append(row)
        if as_json:
            typer.echo(strict_dumps(rows))  # a list, one object per robot
            return
        t = Table(
            title="Robots shipped with scaralab (use: --robot NAME; sources: docs/robots.md)",
            caption="first mode: motors held, stretched arm, rated payload (flexible-joint model)" if modes else None,
        )
        for h in (
            "name",
            "reach [mm]",
            "rated payload [kg]",
            "max payload [kg]",
            *(["first mode [Hz]"] if modes else []),
        ):
            t.add_column(h)
        for r in rows:
            t.add_row(
                r["name"],
                f"{1000 * r['reach_m']:.0f}",
                f"{r['payload_kg']:g}",
                f"{r['max_payload_kg']:g}",
                *([f"{r['first_mode_hz']:.1f}"] if modes else []),
            )
        console().print(t)
