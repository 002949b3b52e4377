"""What the ``oculomotor`` commands share: the exit codes, the global options, a command's
record, the summary table of a run, the JSON encoding of a summary, the executor options of
sweeps, and the rerun recorder of ``--rrd`` / ``--spawn`` (``run`` and ``hw``).

Nothing here imports more than the standard library at import time: ``oculomotor --help``
loads this module and every command's, and must stay fast.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from oculomotor.errors import ConfigError

EXIT_BAD_INPUT = 2
EXIT_SIMULATION = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130


@dataclass(frozen=True)
class Command:
    """One subcommand: its name and one-line help, the function adding its arguments to its
    subparser, and its handler (the parsed arguments in, an exit code out)."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    handler: Callable[[argparse.Namespace], int]
    description: str | None = None


def add_global_options(p: argparse.ArgumentParser, *, in_subcommand: bool) -> None:
    """``--verbose`` and ``--debug``, on the main parser and again on every subcommand's, so
    they are accepted before or after the subcommand. A subcommand's copy defaults to
    ``SUPPRESS``: argparse copies a subparser's namespace over the main one, and a default
    there would reset ``oculomotor --debug run ...`` to no debug."""
    default: Any = argparse.SUPPRESS if in_subcommand else False
    p.add_argument(
        "-v", "--verbose", action="store_true", default=default, help="log debug messages"
    )
    p.add_argument(
        "--debug",
        action="store_true",
        default=default,
        help="show the traceback of an internal error",
    )


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """Where the runs of a sweep go: a process pool, or Dask (one of the three)."""
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="run on the Dask scheduler at ADDRESS")
    p.add_argument(
        "--dask-local", type=int, default=None, metavar="N", help="run on a Dask LocalCluster of N"
    )


def summary_table(summary: dict, checks: list) -> str:
    """A run's summary (``sim.metrics.summary``) and its checks as the text table ``run`` and
    ``hw`` print."""
    lines = [
        f"scenario {summary['scenario']}  ({summary['source']})",
        f"  simulated {summary['sim_time_s']:.2f} s in {summary['wall_time_s']:.2f} s wall",
    ]
    lines.append(f"  {'eye':<8}{'saccades':>9}{'in window':>11}{'lost':>6}  time in mode (s)")
    for name, e in summary["eyes"].items():
        modes = ", ".join(f"{k} {v:.2f}" for k, v in e["time_in_mode_s"].items())
        lines.append(
            f"  {name:<8}{e['saccades']:>9}{e['in_window_fraction']:>11.3f}"
            f"{'yes' if e['lost'] else 'no':>6}  {modes}"
        )
    if checks:
        lines.append(f"  {'expectation':<36}{'eye':<8}{'value':>15}{'limit':>15}  result")
        for c in checks:
            lines.append(
                f"  {c.check:<36}{c.eye:<8}{c.value!s:>15}{c.limit!s:>15}  "
                f"{'ok' if c.passed else 'FAILED'}"
            )
    lines.append("PASSED" if summary["passed"] else "FAILED")
    return "\n".join(lines)


def json_default(obj: object) -> object:
    """``json.dumps``' fallback for a summary: infinity as ``"inf"``, numpy scalars as numbers,
    anything else as its string."""
    if isinstance(obj, float) and math.isinf(obj):
        return "inf"
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
    except ImportError:  # pragma: no cover
        pass
    return str(obj)


@contextlib.contextmanager
def recorder(args: argparse.Namespace, scenario: Any) -> Iterator[Any]:
    """A rerun sink for ``--rrd FILE`` / ``--spawn`` (None without them). The recording is
    written to ``FILE.partial`` and renamed only when the run completes, so an interrupted or
    failed run never leaves a file that looks complete."""
    if args.rrd is None and not args.spawn:
        yield None
        return
    from oculomotor.viz.rerun_sink import RerunSink, recording

    final = Path(args.rrd) if args.rrd is not None else None
    partial = final.with_name(final.name + ".partial") if final is not None else None
    if final is not None and not final.parent.is_dir():
        raise ConfigError(
            f"expected an existing folder for the recording, got {str(final.parent)!r}",
            key="--rrd",
        )
    eyes = tuple(e.name for e in scenario.eyes)
    try:
        rec = recording(
            scenario.name, eyes, path=None if partial is None else str(partial), spawn=args.spawn
        )
    except Exception as exc:  # the viewer binary, a display or the file: the user's setup
        raise ConfigError(f"cannot start the recording: {exc}", key="--spawn") from exc
    ok = False
    try:
        yield RerunSink(rec)
        ok = True
    finally:
        rec.flush()
        rec.disconnect()
        if partial is not None and final is not None:
            if ok:
                os.replace(partial, final)
            else:
                with contextlib.suppress(OSError):
                    partial.unlink()
