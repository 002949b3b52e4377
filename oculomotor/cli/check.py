"""``oculomotor check``: validate plant, behaviour or scenario files, one line per file (exit 2
if any is bad, after checking them all).

A scenario is checked as far as a run checks it before building its laws (the same
:func:`oculomotor.sim.run.preflight`: the head, the scan policies bound to the eyes, the
starts), so ``check`` refuses exactly what ``run`` refuses and accepts what it runs."""

from __future__ import annotations

import argparse
import json
import sys

from oculomotor.cli.common import Command, add_json_option, path_arg
from oculomotor.errors import ConfigError


def add_arguments(c: argparse.ArgumentParser) -> None:
    c.add_argument("files", nargs="+", type=path_arg)
    add_json_option(c)


def cmd_check(args: argparse.Namespace) -> int:
    from oculomotor.scenario import check_file
    from oculomotor.scenario.model import Scenario
    from oculomotor.sim.run import preflight

    bad = 0
    files = []
    for f in args.files:
        try:
            obj = check_file(f)
            if isinstance(obj, Scenario):
                preflight(obj)  # what a run refuses before its laws are built
        except ConfigError as exc:
            if not args.json:
                print(f"error: {exc}", file=sys.stderr)
            files.append({"file": str(f), "ok": False, "kind": None, "error": str(exc)})
            bad += 1
            continue
        kind = type(obj).__name__.lower()
        files.append({"file": str(f), "ok": True, "kind": kind, "error": None})
        if not args.json:
            print(f"ok: {f} ({kind})")
    if args.json:
        print(json.dumps({"passed": not bad, "files": files}))
    return 2 if bad else 0


COMMAND = Command("check", "validate plant, behavior or scenario files", add_arguments, cmd_check)
