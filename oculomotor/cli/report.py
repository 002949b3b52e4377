"""``oculomotor report``: run a scenario or a folder of them on all cores and write a report
(figures, recordings, a summary); exit 2 if a scenario could not run, 1 if one failed its
``[expect]``."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from oculomotor.cli.common import EXIT_BAD_INPUT, WORKERS, Command, path_arg


def add_arguments(rp: argparse.ArgumentParser) -> None:
    rp.add_argument("target", type=path_arg, help="a scenario file or a folder of them")
    rp.add_argument("--out", type=path_arg, required=True, help="folder for the report")
    rp.add_argument("--workers", type=WORKERS, default=None, help="processes (default: all cores)")
    rp.add_argument("--cache", type=path_arg, default=None, help="explicit-law cache folder")


def cmd_report(args: argparse.Namespace) -> int:
    from oculomotor.research.report import run_report

    def progress(k: int, n: int, row: Any) -> None:
        print(
            f"  [{k}/{n}] {row.scenario}: {row.status} ({row.wall_time_s:.1f} s)", file=sys.stderr
        )

    rows, path = run_report(args.target, args.out, workers=args.workers, cache=args.cache,
                            progress=progress)  # fmt: skip
    print(f"report written to {path}")
    if any(r.status.startswith("error") for r in rows):
        return EXIT_BAD_INPUT
    return 0 if all(r.status == "passed" for r in rows) else 1


COMMAND = Command(
    "report",
    "run scenarios on all cores; figures, recordings, summary",
    add_arguments,
    cmd_report,
)
