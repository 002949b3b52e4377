"""``oculomotor bench``: law latencies per backend, the control tick and throughput, on a
scenario (the shipped benchmark scenario by default)."""

from __future__ import annotations

import argparse
import json
import sys

from oculomotor.cli.common import Command, add_cache_option, integer, path_arg


def add_arguments(b: argparse.ArgumentParser) -> None:
    b.add_argument("scenario", type=path_arg, nargs="?", default=None)
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.add_argument(
        "--calls", type=integer(1, 1_000_000), default=400, help="recorded law calls replayed"
    )
    add_cache_option(b)


def cmd_bench(args: argparse.Namespace) -> int:
    from oculomotor.bench import default_scenario_path, format_bench, run_bench
    from oculomotor.scenario import load_scenario

    scenario = load_scenario(args.scenario or default_scenario_path())
    if not args.json:
        print(f"benchmarking on {scenario.name} (laws are built first) ...", file=sys.stderr)
    from oculomotor.control.cache import DiskCache

    res = run_bench(scenario, max_calls=args.calls, cache=DiskCache(args.cache))
    print(json.dumps(res) if args.json else format_bench(res))
    return 0


COMMAND = Command(
    "bench", "law latencies per backend, control tick, throughput", add_arguments, cmd_bench
)
