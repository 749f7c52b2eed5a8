"""The benchmark runner: one process, one run, every row; markdown on stdout, JSON on request."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable

from .harness import machine_info, markdown, to_json_dict

__all__ = ["run", "main"]

SUBPROCESS_ROWS = {"cli_help", "cli_move", "cli_modal_json", "shaper_compare", "report", "workspace"}


def run(
    smoke: bool = False,
    only: list[str] | None = None,
    log: Callable[[str], None] | None = None,
    command: str = "python -m benchmarks",
) -> tuple[dict[str, Any], str]:
    """Run the benchmark rows; returns ``(json_dict, markdown_text)``.

    Parameters
    ----------
    smoke : bool
        Tiny sizes (the CI run); timings are then meaningless, the structure is not.
    only : list of str, optional
        Row keys (``fk``, ``ik``, ...) to run; all by default.
    """
    from scaralab.robot import Scara

    from .cases import CASES, FULL, SMOKE, Context

    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    ctx = Context(robot=Scara.paper(), sizes=SMOKE if smoke else FULL, smoke=smoke, log=log)
    rows = []
    try:
        load_start = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        load_start = None
    t0, cpu0 = time.perf_counter(), time.process_time()
    for case in CASES:
        key = case.__name__.removeprefix("case_")
        if only and key not in only:
            continue
        t, c = time.perf_counter(), time.process_time()
        row = case(ctx)
        row.extra["row_wall_s"] = time.perf_counter() - t
        row.extra["row_cpu_s"] = time.process_time() - c
        log(f"[bench] {row.key}: {row.status} ({row.extra['row_wall_s']:.1f} s)")
        rows.append(row)
    total = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    machine = machine_info()
    machine["load_average_at_start_1_5_15_min"] = load_start
    # CPU time over wall time of the in-process rows: well below 1 means the machine was shared
    # and the wall-clock timings are inflated (the subprocess rows wait on children and are excluded)
    inproc = [r for r in rows if r.key not in SUBPROCESS_ROWS]
    wall = sum(r.extra.get("row_wall_s", 0.0) for r in inproc)
    machine["in_process_cpu_utilisation"] = (
        (sum(r.extra.get("row_cpu_s", 0.0) for r in inproc) / wall) if wall else None
    )
    machine["process_cpu_s"] = cpu
    return to_json_dict(rows, machine, command, smoke, total), markdown(rows, machine, command)


def main(argv: list[str] | None = None) -> int:
    """``python -m benchmarks [--smoke] [--json FILE] [--only fk,ik]``; always exits 0 when the rows ran."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (structure check)")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--markdown", type=Path, metavar="FILE", help="also write the markdown table to FILE")
    parser.add_argument("--only", default="", help="comma-separated row keys, e.g. fk,ik,memory")
    args = parser.parse_args(argv)
    command = (
        "python -m benchmarks" + (" --smoke" if args.smoke else "") + (f" --only {args.only}" if args.only else "")
    )
    only = [k.strip() for k in args.only.split(",") if k.strip()] or None
    data, text = run(smoke=args.smoke, only=only, command=command)
    print(text)
    if args.json:
        args.json.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    if args.markdown:
        args.markdown.write_text(text, encoding="utf-8")
    return 0
