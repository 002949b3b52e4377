"""``oculomotor check``: validate plant, behaviour or scenario files, one line per file (exit 2
if any is bad, after checking them all)."""

from __future__ import annotations

import argparse
import sys

from oculomotor.cli.common import Command, path_arg
from oculomotor.errors import ConfigError


def add_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("files", nargs="+", type=path_arg)


def cmd_check(args: argparse.Namespace) -> int:
    from oculomotor.scenario import check_file

    bad = 0
    for f in args.files:
        try:
            obj = check_file(f)
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            bad += 1
            continue
        print(f"ok: {f} ({type(obj).__name__.lower()})")
    return 2 if bad else 0


COMMAND = Command("check", "validate plant, behavior or scenario files", add_arguments, cmd_check)
