"""``oculomotor compile``: build the explicit laws of a scenario (or of a behaviour on a plant)
into the cache ahead of a run, with progress and a report per law (exit 1 if a build stopped
incomplete)."""

from __future__ import annotations

import argparse
import json
import sys

from oculomotor.cli.common import (
    WORKERS,
    Command,
    add_cache_option,
    add_json_option,
    integer,
    path_arg,
)
from oculomotor.errors import ConfigError

MAX_N_UNCAPPED = 4  # saccade horizons a build may reach without --max-regions (~15,000 regions)


def add_arguments(k: argparse.ArgumentParser) -> None:
    k.add_argument("file", type=path_arg, help="a scenario, or a behavior (with --plant)")
    k.add_argument("--plant", default="ptu-d46-17.5-lab", help="plant for a behavior file")
    k.add_argument(
        "--max-n", type=integer(0, 60), default=None, help="saccade horizons 1..N (default n_max)"
    )
    add_cache_option(k)
    add_json_option(k)
    k.add_argument(
        "--laws",
        choices=("all", "pursuit", "saccade", "fallback"),
        default="all",
        help="which laws: all (what an eye uses: pursuit and saccade horizons), or one kind "
        "(fallback: the paper's fallback LP, which the eye no longer needs)",
    )
    k.add_argument(
        "--workers",
        type=WORKERS,
        default=None,
        help="processes building missing laws at once (default: one per core)",
    )
    k.add_argument(
        "--max-regions",
        type=integer(1, 10**9),
        default=None,
        help="stop a build at this many regions (it is then reported incomplete)",
    )


def cmd_compile(args: argparse.Namespace) -> int:
    from oculomotor.automaton.config import Behavior
    from oculomotor.control.cache import DiskCache
    from oculomotor.control.laws import EYE_KINDS, LawKind, compile_explicit, format_reports
    from oculomotor.scenario import check_file, load_plant, resolve_reference
    from oculomotor.scenario.model import Scenario

    obj = check_file(args.file)
    if isinstance(obj, Scenario):
        head, behavior = obj.plant, obj.behavior
    elif isinstance(obj, Behavior):
        plant = resolve_reference("plants", args.plant, args.file)
        head, behavior = load_plant(plant), obj
    else:
        raise ConfigError(
            f"expected a scenario or behavior file, got a {type(obj).__name__} file",
            file=args.file,
        )
    max_n = behavior.saccade.n_max if args.max_n is None else args.max_n
    if args.max_regions is None and args.max_n is None:  # the behaviour's own horizons
        from oculomotor.control.laws import check_explicit_size

        check_explicit_size(behavior.pursuit, behavior.saccade)
    if args.max_n is not None and args.max_n > MAX_N_UNCAPPED and args.max_regions is None:
        raise ConfigError(
            f"expected at most {MAX_N_UNCAPPED} horizons without --max-regions (the laws grow "
            f"about 7x per horizon: 28, 348, 2294 regions for N = 1, 2, 3; N = {args.max_n} "
            f"would not end), got {args.max_n}; add --max-regions to cap each build",
            key="--max-n",
        )
    cache = DiskCache(args.cache)
    kinds = EYE_KINDS if args.laws == "all" else (LawKind(args.laws),)
    print(
        f"compiling the explicit laws of {head.name} / {behavior.name} into {cache.folder}",
        file=sys.stderr,
    )
    reports = compile_explicit(
        head,
        behavior.pursuit,
        behavior.saccade,
        cache=cache,
        max_n=None if args.max_n is None else max_n,
        kinds=kinds,
        max_regions=args.max_regions,
        workers=args.workers,
    )
    if args.json:
        print(json.dumps({"complete": all(r.complete for r in reports), "laws": [
            {"law": r.label, "regions": r.regions, "build_time_s": round(r.build_time_s, 3),
             "tree_time_s": None if r.tree_time_s is None else round(r.tree_time_s, 3),
             "from_cache": r.from_cache, "complete": r.complete,
             "path": None if r.path is None else str(r.path)} for r in reports]}))  # fmt: skip
    else:
        print(format_reports(reports))
    return 0 if all(r.complete for r in reports) else 1


COMMAND = Command(
    "compile", "build and cache explicit laws, with progress", add_arguments, cmd_compile
)
