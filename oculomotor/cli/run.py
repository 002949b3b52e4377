"""``oculomotor run``: run a scenario in simulation, check its ``[expect]`` table, print the
summary (a table or one JSON object); optionally a figure, a rerun recording and a per-tick
trace."""

from __future__ import annotations

import argparse

from oculomotor.cli.common import Command, path_arg


def add_arguments(r: argparse.ArgumentParser) -> None:
    r.add_argument("scenario", type=path_arg)
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--png", type=path_arg, default=None, help="write a paper-style figure (PNG)")
    r.add_argument(
        "--online",
        action="store_true",
        help="solve the LPs online (HiGHS) instead of the explicit laws (the default)",
    )
    r.add_argument("--cache", type=path_arg, default=None, help="explicit-law cache folder")
    r.add_argument(
        "--rrd", type=path_arg, default=None, help="write a rerun recording (.rrd) of the run"
    )
    r.add_argument(
        "--spawn", action="store_true", help="show the run in a rerun viewer (needs a display)"
    )
    r.add_argument(
        "--trace",
        type=path_arg,
        default=None,
        help="write a per-tick trace (Parquet), a row per eye",
    )


def cmd_run(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.pipeline import Outputs, RunPlan
    from oculomotor.progress import STDERR
    from oculomotor.scenario import load_scenario

    plan = RunPlan(
        load_scenario(args.scenario),
        backend="online" if args.online else "explicit",
        cache=DiskCache(args.cache),
        outputs=Outputs(args.trace, args.rrd, args.spawn, args.png),
        notes=None if args.json else STDERR,
    )
    report = plan.run()
    print(report.json() if args.json else report.table())
    return report.exit_code


COMMAND = Command("run", "run a scenario, check its [expect] table", add_arguments, cmd_run)
