"""``oculomotor check``: validate plant, behaviour or scenario files, one line per file (exit 2
if any is bad, after checking them all).

A scenario is checked as far as a run checks it before building its laws (the same
:func:`oculomotor.sim.run.preflight`: the head, the scan policies bound to the eyes, the
starts), so ``check`` refuses exactly what ``run`` refuses and accepts what it runs."""

from __future__ import annotations

import argparse
import sys

from oculomotor.cli.common import Command, path_arg
from oculomotor.errors import ConfigError


def add_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("files", nargs="+", type=path_arg)


def cmd_check(args: argparse.Namespace) -> int:
    from oculomotor.scenario import check_file
    from oculomotor.scenario.model import Scenario
    from oculomotor.sim.run import preflight

    bad = 0
    for f in args.files:
        try:
            obj = check_file(f)
            if isinstance(obj, Scenario):
                preflight(obj)  # what a run refuses before its laws are built
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            bad += 1
            continue
        print(f"ok: {f} ({type(obj).__name__.lower()})")
    return 2 if bad else 0


COMMAND = Command("check", "validate plant, behavior or scenario files", add_arguments, cmd_check)
