"""``scaralab study``: design and uncertainty studies from a study file, on dask."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from scaralab.cli.common import JsonOption, console, emit, note, out_dir, progress

__all__ = ["register"]


def _scheduler(text: str | None) -> tuple[Any, str]:
    from scaralab.errors import ConfigError  # local: start-up (the command's numerics load when it runs)
    from scaralab.studies.execution import (
        check_address,
        DEFAULT_SCHEDULER,
        SCHEDULERS,
    )  # local: start-up (the command's numerics load when it runs)

    if text is None:
        return None, DEFAULT_SCHEDULER
    if text in SCHEDULERS:
        return None, text
    if "://" in text:  # checked now, contacted once the study file is read
        return check_address(text), DEFAULT_SCHEDULER
    raise ConfigError(f"--scheduler: must be {', '.join(SCHEDULERS)} or an address tcp://HOST:PORT (got {text!r})")


def _remove_empty(created: list[Path]) -> None:
    """Remove the folders this run created (innermost first), each only while it is empty."""
    for d in created:
        try:
            d.rmdir()
        except OSError:  # not empty (someone else's file), or gone: left as it is
            return


def _write_files(directory: Any, result: Any, store: Path) -> None:
    """study.nc, the figures and pareto.csv in --out, next to the finished store."""
    from scaralab.errors import OutputError  # local: start-up (the command's numerics load when it runs)

    directory.write_bytes("study.nc", bytes(result.dataset.to_netcdf(engine="h5netcdf")))
    directory.save_figure(result.plot(), "main_effects")
    if "sobol_first" in result.dataset:
        directory.save_figure(result.plot(kind="sobol"), "sobol")
    table = result.pareto_csv()
    if table:
        directory.write_text("pareto.csv", table)
    try:
        directory.commit()
    except OutputError as exc:  # the finished store stays: --resume writes the other files
        raise OutputError(
            exc.parameter,
            exc.path,
            f"{exc.reason}; the finished study is kept in {store}: free space and continue with --resume",
        ) from None


def _text(result: Any) -> None:
    from rich.table import Table  # local: heavy (rich)

    d = result.to_dict()
    con = console()
    con.print(f"study: {d['study']}  (model {d['model']}, robot {d['robot']})")
    dims = ", ".join(f"{k} {n}" for k, n in d["dims"].items())
    con.print(
        f"{d['variants']} variants ({dims}) x {d['poses_per_variant']} poses; blocks computed "
        f"{d['blocks_computed']}, resumed {d['blocks_skipped']}; invalid {d['invalid_variants']}, "
        f"feasible {d['feasible_variants']}, Pareto {d['pareto_variants']}"
    )
    for ex in d["invalid_examples"]:
        con.print(f"  invalid variant, e.g.: {ex}")
    t = Table(title="outputs over the study", show_header=True, header_style="bold")
    for h in ("output", "unit", "min", "max"):
        t.add_column(h, justify="right" if h in ("min", "max") else "left")
    for name, o in d["outputs"].items():
        t.add_row(name, o["units"], *(f"{o[k]:.6g}" if o[k] is not None else "-" for k in ("min", "max")))
    con.print(t)
    if d["pareto"]:
        keys = list(d["pareto"][0])
        p = Table(
            title="Pareto set" + (" (first 50)" if d["pareto_variants"] > 50 else ""),
            show_header=True,
            header_style="bold",
        )
        for k in keys:
            p.add_column(k, justify="right")
        for row in d["pareto"]:
            p.add_row(*(row[k] if isinstance(row[k], str) else f"{row[k]:.6g}" for k in keys))
        con.print(p)
    for o, entry in d.get("uq", {}).items():
        methods = [m for m in ("mc", "pce", "saltelli") if m in entry]
        u = Table(title=f"uncertainty of {o} [{entry['units']}]", show_header=True, header_style="bold")
        for h in ("method", "mean", "std", "q05", "q95"):
            u.add_column(h, justify="right")
        for m in methods:
            if entry[m].get("mean") is not None:
                u.add_row(
                    m,
                    *(
                        f"{entry[m][k]:.6g}" if entry[m].get(k) is not None else "-"
                        for k in ("mean", "std", "q05", "q95")
                    ),
                )
        con.print(u)
        with_sobol = [m for m in methods if "sobol_first" in entry[m]]
        if with_sobol:
            s = Table(title=f"Sobol indices of {o} (first order / total)", show_header=True, header_style="bold")
            s.add_column("parameter")
            for m in with_sobol:
                s.add_column(m, justify="right")
            for p in entry[with_sobol[0]]["sobol_first"]:
                s.add_row(
                    p, *(f"{entry[m]['sobol_first'][p]:.3f} / {entry[m]['sobol_total'][p]:.3f}" for m in with_sobol)
                )
            con.print(s)
        if "pce_loo_error" in entry:
            loo = entry["pce_loo_error"]
            con.print(
                f"  PCE leave-one-out error {loo:.2e}"
                + (" (above 1e-2: the expansion is poor; raise uq.order or sampling.n)" if loo > 1e-2 else "")
            )


def register(app: typer.Typer) -> None:
    @app.command("study")
    def study(
        study_file: Annotated[Path, typer.Argument(metavar="STUDY.toml", help="The study file (see docs/studies.md).")],
        scheduler: Annotated[
            Optional[str],
            typer.Option(
                "--scheduler",
                help="threads (default: in process), sync (one thread), or the address of a running "
                "dask.distributed scheduler, tcp://HOST:PORT.",
            ),
        ] = None,
        out: Annotated[
            Optional[Path],
            typer.Option(
                "--out", "-o", help="Directory for study.zarr (resumable), study.nc, main-effect figures, pareto.csv."
            ),
        ] = None,
        resume: Annotated[
            bool,
            typer.Option(
                "--resume", help="Continue the study in --out DIR/study.zarr: finished blocks are not recomputed."
            ),
        ] = False,
        as_json: JsonOption = False,
    ) -> None:
        """Design study: sweep or sample robot fields and the shaper type, evaluate modes over poses, tip compliance, resonance margins, cycle time, the settled residual of a move, residual-map statistics; constraints, the Pareto set, uncertainty (Monte Carlo, polynomial chaos, Sobol indices).

        Runs on dask, in this process by default, or on a cluster with --scheduler tcp://HOST:PORT.

        Example: scaralab study docs/studies/link_split.toml --out out/link-split
        """
        from scaralab.errors import (
            ConfigError,
            OutputError,
        )  # local: start-up (the command's numerics load when it runs)
        from scaralab.studies.execution import run_study  # local: start-up (the command's numerics load when it runs)
        from scaralab.studies.spec import load_study  # local: start-up (the command's numerics load when it runs)

        address, local = _scheduler(scheduler)
        if resume and out is None:
            raise ConfigError("--resume: needs --out DIR (the directory of the interrupted study)")
        spec = load_study(study_file)
        directory = None
        created: list[Path] = []
        if out is not None:
            # probed first (writable, a name the file system takes, no foreign file under our names); the store
            # is written block by block
            directory = out_dir(out, figures=("main_effects", "sobol"), files=("study.nc", "pareto.csv"))
            zstore = out / "study.zarr"
            if (zstore.exists() or zstore.is_symlink()) and not resume:
                raise ConfigError(
                    f"--out {out}: already holds study.zarr (continue with --resume, or choose another --out)"
                )
            if resume and not zstore.is_dir():
                raise ConfigError(f"--resume: {zstore} does not exist (nothing to resume)")
            created = [p for p in (out, *out.parents) if not p.exists()]  # innermost first
            try:
                out.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f"--out {out}: cannot create directory ({exc.strerror})") from None
        client = None
        if address is not None:
            from scaralab.studies.execution import connect  # local: start-up (the command's numerics load when it runs)

            try:
                client = connect(address)
            except ConfigError:
                _remove_empty(created)
                raise
        for line in spec.notes:  # printed when the study succeeds: an error stays the only line
            note(f"note: {line}")
        where = ""
        if client is not None:
            note(f"dask scheduler {address}; dashboard: {client.dashboard_link}")
            where = f" on {address}, dashboard {client.dashboard_link}"
        store = out / "study.zarr" if directory is not None else None
        try:
            with progress() as bar:
                task = bar.add_task(f"study ({spec.n_variants} variants){where}", total=None)

                def step(done: int, total: int) -> None:
                    bar.update(task, completed=done, total=total)

                try:
                    result = run_study(spec, client, store=store, resume=resume, scheduler=local, on_progress=step)
                except KeyboardInterrupt:
                    from scaralab.cli import (
                        INTERRUPT_EXIT,
                        interrupt_hint,
                    )  # local: cycle with scaralab.cli (the entry point imports this module)

                    if store is not None:
                        interrupt_hint(f"finished blocks are in {store}; continue with --resume")
                    raise typer.Exit(INTERRUPT_EXIT) from None
                except OutputError as exc:  # a full disk: a store is kept for --resume, else nothing is left
                    if store is not None and store.is_dir():
                        raise OutputError(
                            "--out", exc.path, f"{exc.reason}: free space and continue with --resume"
                        ) from None
                    _remove_empty(created)
                    raise exc.with_parameter("--out") from None
                if directory is not None:  # inside the bar: if a file cannot be written, the error is the only line
                    _write_files(directory, result, store)
        finally:
            if client is not None:
                client.close()
        if as_json:
            emit(result.to_dict(), True)
        else:
            _text(result)
            if directory is not None:
                console().print(
                    f"wrote {out}/study.zarr, study.nc, main_effects.png/svg"
                    + (", sobol.png/svg" if "sobol_first" in result.dataset else "")
                    + (", pareto.csv" if result.pareto_table(1) else "")
                )
