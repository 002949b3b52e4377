"""``oculomotor report``: run a scenario or a folder of them on all cores and write a report
(figures, recordings, a summary); exit 2 if a scenario could not run, 1 if one failed its
``[expect]``."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from oculomotor.cli.common import (
    EXIT_BAD_INPUT,
    Command,
    add_cache_option,
    add_executor_options,
    add_json_option,
    path_arg,
)


def add_arguments(rp: argparse.ArgumentParser) -> None:
    rp.add_argument("target", type=path_arg, help="a scenario file or a folder of them")
    rp.add_argument("--out", type=path_arg, required=True, help="folder for the report")
    add_executor_options(rp)
    add_cache_option(rp)
    add_json_option(rp)


def cmd_report(args: argparse.Namespace) -> int:
    from oculomotor.research.report import fit_text, run_report

    def progress(k: int, n: int, row: Any) -> None:
        print(
            f"  [{k}/{n}] {row.scenario}: {row.status} ({row.wall_time_s:.1f} s)", file=sys.stderr
        )

    rows, path = run_report(args.target, args.out, workers=args.workers, cache=args.cache,
                            progress=progress, scheduler=args.scheduler,
                            dask_local=args.dask_local)  # fmt: skip
    if args.json:
        print(json.dumps({
            "report": str(path),
            "scenarios": len(rows),
            "passed": sum(r.status == "passed" for r in rows),
            "errors": sum(r.status.startswith("error") for r in rows),
            "rows": [{"scenario": r.scenario, "source": r.source, "status": r.status,
                      "failed_checks": r.failed_checks, "figure": r.figure,
                      "wall_time_s": round(r.wall_time_s, 3)} for r in rows],
        }))  # fmt: skip
    else:
        print(f"report written to {path}")
        if any(r.saccades for r in rows):
            print(f"main sequence: {fit_text(rows)}")
    if any(r.status.startswith("error") for r in rows):
        return EXIT_BAD_INPUT
    return 0 if all(r.status == "passed" for r in rows) else 1


COMMAND = Command(
    "report",
    "run scenarios on all cores; figures, recordings, summary",
    add_arguments,
    cmd_report,
)
