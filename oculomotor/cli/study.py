"""``oculomotor study``: a behaviour study (a sweep, a Markdown table and a PNG): search
(chameleon vs human vs owl scanning), acceleration (the largest acceleration tracked) or
envelope (where a sinusoid is kept, against the physical limits, and under camera noise and
latency)."""

from __future__ import annotations

import argparse
import json
import sys

from oculomotor.cli.common import (
    Command,
    add_backend_option,
    add_cache_option,
    add_executor_options,
    add_json_option,
    add_repeat_option,
    integer,
    path_arg,
)


def add_arguments(st: argparse.ArgumentParser) -> None:
    st.add_argument(
        "study",
        choices=("search", "acceleration", "envelope"),
        help="search: chameleon vs human vs owl vs belief scanning on two heads; "
        "acceleration: the largest acceleration tracked vs v_max and the unit's acceleration "
        "bound; envelope: time in window over a sinusoid's frequency x amplitude and the "
        "camera's noise x latency",
    )
    st.add_argument("--out", type=path_arg, required=True, help="folder for the table, PNG, rows")
    st.add_argument(
        "--directions",
        type=integer(1, 10_000),
        default=48,
        help="search: random target directions (stratified: no two closer than half a bin)",
    )
    add_repeat_option(st)
    add_backend_option(st, ("explicit", "online", "auto"), "auto")
    add_cache_option(st)
    add_executor_options(st)
    add_json_option(st)


def cmd_study(args: argparse.Namespace) -> int:
    from oculomotor.outputs import Output, check_outputs

    check_outputs([Output("--out", args.out, folder=True)])
    from oculomotor.research import studies

    kw = {
        "workers": args.workers,
        "dask_local": args.dask_local,
        "scheduler": args.scheduler,
        "repeat": args.repeat,
        "backend": args.backend,
        "cache": args.cache,
    }
    if args.study == "search":
        res = studies.search_study(args.out, directions=args.directions, **kw)
    elif args.study == "acceleration":
        res = studies.acceleration_study(args.out, **kw)
    else:
        return _envelope(args, kw)
    if args.json:
        print(json.dumps({"study": args.study, "rows": res.table, "figure": str(res.figure),
                          "parquet": str(res.parquet), "sweep": res.report.summary()}))  # fmt: skip
    else:
        print(res.markdown)
    reports = res.reports or (res.report,)
    rows = ", ".join(str(p) for p in (res.parquets or (res.parquet,)))
    ran = sum(r.ran for r in reports)
    took = sum(r.wall_time_s for r in reports)
    done = sum(r.skipped for r in reports)
    print(
        f"\nfigure {res.figure}, rows {rows} ({ran} runs in {took:.1f} s, {done} already done)",
        file=sys.stderr,
    )
    return 0


def _envelope(args: argparse.Namespace, kw: dict) -> int:
    from oculomotor.research.envelope import envelope_study

    env = envelope_study(args.out, **kw)
    if args.json:
        print(json.dumps({"study": "envelope", "motion": env.motion, "sensor": env.sensor,
                          "figure": str(env.figure), "parquet": [str(p) for p in env.parquets],
                          "sweeps": [r.summary() for r in env.reports]}))  # fmt: skip
    else:
        print(env.markdown)
    ran = sum(r.ran for r in env.reports)
    took = sum(r.wall_time_s for r in env.reports)
    done = sum(r.skipped for r in env.reports)
    rows = ", ".join(str(p) for p in env.parquets)
    print(
        f"\nfigure {env.figure}, rows {rows} ({ran} runs in {took:.1f} s, {done} already done)",
        file=sys.stderr,
    )
    return 0


COMMAND = Command(
    "study", "a behaviour study: a sweep, a table and a PNG", add_arguments, cmd_study
)
