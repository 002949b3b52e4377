"""``oculomotor sweep``: run a scenario over the Cartesian product of parameter values, one
Parquet row per run (resumable: runs already in the file are skipped); exit 1 if a run
errored."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from oculomotor.cli.common import (
    Command,
    add_backend_option,
    add_cache_option,
    add_executor_options,
    add_json_option,
    add_repeat_option,
    path_arg,
)


def add_arguments(sw: argparse.ArgumentParser) -> None:
    sw.add_argument("scenario", type=path_arg)
    sw.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a dotted key of the scenario file (targets[0].azimuth.frequency_hz), or of its "
        "behavior./plant. file (behavior.pursuit.v_max_deg_s2), and its values; repeatable",
    )
    add_repeat_option(sw)
    sw.add_argument(
        "--unique-seeds",
        action="store_true",
        help="a different seed for every run (default: the same seeds across combinations)",
    )
    sw.add_argument(
        "--out", type=path_arg, default=None, help="Parquet file (default: NAME-sweep.parquet)"
    )
    add_executor_options(sw)
    add_backend_option(sw, ("explicit", "online", "auto"), "auto")
    add_cache_option(sw)
    sw.add_argument(
        "--expect",
        action="append",
        default=[],
        metavar="base|none|VALUES=FILE",
        help="whose [expect] judges each condition: base (the swept file's, the default), none "
        "(no checks), or one VALUES=FILE per condition (VALUES its swept values joined by ':', "
        "FILE a scenario whose [expect] applies); repeatable",
    )
    add_json_option(sw)


def cmd_sweep(args: argparse.Namespace) -> int:
    from oculomotor.outputs import check_outputs
    from oculomotor.research.sweep import parse_param, plan_sweep, run_sweep, sweep_output

    out = args.out or Path(f"{Path(args.scenario).stem}-sweep.parquet")
    check_outputs([sweep_output(out)], [args.scenario])
    plan = plan_sweep(
        args.scenario,
        [parse_param(text) for text in args.param],
        args.repeat,
        backend=args.backend,
        cache=args.cache,
        unique_seeds=args.unique_seeds,
        expect=args.expect,
    )
    print(plan.describe(), file=sys.stderr)
    report = run_sweep(
        plan, out, workers=args.workers, scheduler=args.scheduler, dask_local=args.dask_local
    )
    summary = report.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:<24}{v}")
    return 0 if report.errors == 0 else 1  # an error row anywhere in the table


COMMAND = Command(
    "sweep",
    "run a scenario over the Cartesian product of parameter values (Parquet)",
    add_arguments,
    cmd_sweep,
)
