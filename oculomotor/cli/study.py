"""``oculomotor study``: a behaviour study (a sweep, a Markdown table and a PNG): search
(chameleon vs human vs owl scanning) or acceleration (the largest acceleration tracked)."""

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
        choices=("search", "acceleration"),
        help="search: chameleon vs human vs owl scanning; acceleration: the largest "
        "acceleration tracked vs v_max and the unit's acceleration bound",
    )
    st.add_argument("--out", type=path_arg, required=True, help="folder for the table, PNG, rows")
    st.add_argument(
        "--directions", type=integer(1, 10_000), default=12, help="search: random target directions"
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
    else:
        res = studies.acceleration_study(args.out, **kw)
    if args.json:
        print(json.dumps({"study": args.study, "rows": res.table, "figure": str(res.figure),
                          "parquet": str(res.parquet), "sweep": res.report.summary()}))  # fmt: skip
    else:
        print(res.markdown)
    print(
        f"\nfigure {res.figure}, rows {res.parquet} ({res.report.ran} runs in "
        f"{res.report.wall_time_s:.1f} s, {res.report.skipped} already done)",
        file=sys.stderr,
    )
    return 0


COMMAND = Command(
    "study", "a behaviour study: a sweep, a table and a PNG", add_arguments, cmd_study
)
