"""``oculomotor run``: run a scenario in simulation, check its ``[expect]`` table, print the
summary (a table or one JSON object); optionally a figure, a rerun recording and a per-tick
trace."""

from __future__ import annotations

import argparse

from oculomotor.cli.common import (
    Command,
    add_backend_option,
    add_cache_option,
    add_json_option,
    add_run_outputs,
    path_arg,
    run_outputs,
)


def add_arguments(r: argparse.ArgumentParser) -> None:
    r.add_argument("scenario", type=path_arg)
    add_json_option(r)
    add_backend_option(r, ("explicit", "online"), "explicit")
    add_cache_option(r)
    add_run_outputs(r)


def cmd_run(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.pipeline import RunPlan
    from oculomotor.progress import STDERR
    from oculomotor.scenario import load_scenario

    plan = RunPlan(
        load_scenario(args.scenario),
        backend=args.backend,
        cache=DiskCache(args.cache),
        outputs=run_outputs(args),
        notes=None if args.json else STDERR,
    )
    report = plan.run()
    print(report.json() if args.json else report.table())
    return report.exit_code


COMMAND = Command("run", "run a scenario, check its [expect] table", add_arguments, cmd_run)
