"""What the ``oculomotor`` commands share: the exit codes, the global options, a command's
record and the executor options of sweeps (a run's summary table, its JSON and its outputs are
the run pipeline's, :mod:`oculomotor.pipeline`).

Nothing here imports more than the standard library at import time: ``oculomotor --help``
loads this module and every command's, and must stay fast.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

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
