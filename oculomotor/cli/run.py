"""``oculomotor run``: run a scenario in simulation, check its ``[expect]`` table, print the
summary (a table or one JSON object); optionally a figure, a rerun recording and a per-tick
trace."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from oculomotor.cli.common import Command, json_default, recorder, summary_table
from oculomotor.errors import ConfigError


def add_arguments(r: argparse.ArgumentParser) -> None:
    r.add_argument("scenario", type=Path)
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--png", type=Path, default=None, help="write a paper-style figure (PNG)")
    r.add_argument(
        "--online",
        action="store_true",
        help="solve the LPs online (HiGHS) instead of the explicit laws (the default)",
    )
    r.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    r.add_argument(
        "--rrd", type=Path, default=None, help="write a rerun recording (.rrd) of the run"
    )
    r.add_argument(
        "--spawn", action="store_true", help="show the run in a rerun viewer (needs a display)"
    )
    r.add_argument(
        "--trace", type=Path, default=None, help="write a per-tick trace (Parquet), a row per eye"
    )


def cmd_run(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.scenario import load_scenario
    from oculomotor.sim.metrics import check_expectations, summary
    from oculomotor.sim.run import scenario_laws, simulate
    from oculomotor.sim.sinks import ProgressSink

    scenario = load_scenario(args.scenario)
    quiet = args.json
    backend = "online" if args.online else "explicit"
    cache = DiskCache(args.cache)
    if not quiet:
        where = "solved online" if args.online else f"explicit, cache {cache.folder}"
        print(
            f"building laws for {scenario.plant.name} / {scenario.behavior.name} ({where}) ...",
            file=sys.stderr,
        )
    laws = scenario_laws(scenario, backend, cache)
    sinks: list = [] if quiet else [ProgressSink()]
    trace = None
    if args.trace is not None:
        from oculomotor.sim.sinks import ParquetTraceSink

        if not Path(args.trace).parent.is_dir():
            raise ConfigError(
                f"expected an existing folder for the trace, got {str(Path(args.trace).parent)!r}",
                key="--trace",
            )
        trace = ParquetTraceSink(args.trace)
        sinks.append(trace)
    with recorder(args, scenario) as rec:
        if rec is not None:
            sinks.append(rec)
        try:
            result = simulate(scenario, laws=laws, sinks=sinks)
        except BaseException:
            if trace is not None:
                trace.abort()
            raise
    if trace is not None and not quiet:
        print(f"trace written to {args.trace}", file=sys.stderr)
    if args.rrd is not None and not quiet:
        print(f"recording written to {args.rrd}", file=sys.stderr)
    checks = check_expectations(scenario, result)
    summ = summary(scenario, result, checks)
    if args.rrd is not None:
        summ["recording"] = str(args.rrd)
    if trace is not None:
        summ["trace"] = str(args.trace)
    if args.png is not None:
        from oculomotor.viz.figures import plot_run

        summ["figure"] = str(plot_run(result, args.png))
        if not quiet:
            print(f"figure written to {args.png}", file=sys.stderr)
    if args.json:
        print(json.dumps(summ, default=json_default))
    else:
        print(summary_table(summ, checks))
    return 0 if summ["passed"] else 1


COMMAND = Command("run", "run a scenario, check its [expect] table", add_arguments, cmd_run)
