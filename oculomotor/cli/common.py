"""What the ``oculomotor`` commands share: the exit codes, the global options, a command's
record, the executor options of sweeps, the typed argument helpers and the guard on stdout (a
run's summary table, its JSON and its outputs are the run pipeline's,
:mod:`oculomotor.pipeline`; the rule for output paths is :mod:`oculomotor.outputs`).

Every number on the command line is parsed by one of the typed helpers below
(:func:`integer`, :func:`positive_float`, :func:`scheduler_address`), each with its bounds, so
``--workers 0``, ``--baud nan`` or a 400-digit count is refused by argparse (exit 2, naming the
option: "argument --workers: expected an integer from 1 to 1024, got '0'") before any work,
never accepted or carried into an ``OverflowError`` deep inside.

Nothing here imports more than the standard library at import time: ``oculomotor --help``
loads this module and every command's, and must stay fast.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

EXIT_BAD_INPUT = 2
EXIT_SIMULATION = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT)
EXIT_TERMINATED = 143  # SIGTERM (128 + SIGTERM)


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
    p.add_argument("--workers", type=WORKERS, default=None, help="processes (default: all cores)")
    p.add_argument(
        "--scheduler",
        type=scheduler_address,
        default=None,
        metavar="ADDRESS",
        help="run on the Dask scheduler at ADDRESS (tcp://HOST:PORT or HOST:PORT)",
    )
    p.add_argument(
        "--dask-local",
        type=WORKERS,
        default=None,
        metavar="N",
        help="run on a Dask LocalCluster of N",
    )


def add_run_outputs(p: argparse.ArgumentParser) -> None:
    """The files a run writes, by one name wherever a run is made (``run``, ``hw``): the
    figure (``--figure``, ``--png`` its older name, ``--dpi``), the per-tick trace, the rerun
    recording and viewer."""
    p.add_argument(
        "--figure",
        "--png",
        dest="figure",
        type=path_arg,
        default=None,
        metavar="FILE",
        help="write a paper-style figure: PNG, PDF or SVG by the suffix (--png: the same)",
    )
    p.add_argument(
        "--dpi",
        type=positive_float(2400),
        default=150.0,
        help="the figure's dots per inch (default 150; its size is 7 in wide)",
    )
    p.add_argument(
        "--trace",
        type=path_arg,
        default=None,
        metavar="FILE",
        help="write a per-tick trace (Parquet), a row per eye and tick",
    )
    p.add_argument(
        "--rrd", type=path_arg, default=None, metavar="FILE", help="write a rerun recording"
    )
    p.add_argument(
        "--spawn", action="store_true", help="show the run in a rerun viewer (needs a display)"
    )


def run_outputs(args: argparse.Namespace) -> Any:
    """:func:`add_run_outputs`' options as the pipeline's
    :class:`~oculomotor.pipeline.Outputs`."""
    from oculomotor.pipeline import Outputs

    return Outputs(args.trace, args.rrd, args.spawn, args.figure, args.dpi)


def add_cache_option(p: argparse.ArgumentParser) -> None:
    """``--cache``: where explicit laws are kept (one help text everywhere)."""
    p.add_argument(
        "--cache",
        type=path_arg,
        default=None,
        metavar="DIR",
        help="explicit-law cache folder (default: $OCULOMOTOR_CACHE or the user cache)",
    )


BACKEND_HELP = {
    "explicit": "explicit laws (built once, kept in --cache)",
    "online": "the LPs solved online each tick",
    "auto": "explicit for a tuning with many ticks to run, online for few",
}


def add_backend_option(p: argparse.ArgumentParser, choices: tuple[str, ...], default: str) -> None:
    """``--backend``: how the laws are solved (``--online``: ``--backend online``, its older
    spelling)."""
    p.add_argument(
        "--backend",
        choices=choices,
        default=default,
        help="the laws: "
        + "; ".join(f"{c}: {BACKEND_HELP[c]}" for c in choices)
        + f" (default {default})",
    )
    p.add_argument(
        "--online",
        dest="backend",
        action="store_const",
        const="online",
        help="the same as --backend online",
    )


def add_repeat_option(p: argparse.ArgumentParser) -> None:
    """``--repeat``: runs per condition, each with its own derived seed."""
    p.add_argument(
        "--repeat",
        type=integer(1, 100_000),
        default=1,
        help="runs per condition (seeds derived from the scenario's; default 1)",
    )


def add_json_option(p: argparse.ArgumentParser, help: str = "print one JSON object") -> None:
    """``--json``: what the command prints, as JSON (snake_case keys, units in their names)."""
    p.add_argument("--json", action="store_true", help=help)


# --- typed arguments ---------------------------------------------------------------------------

_MAX_DIGITS = 30  # more digits than any bound below: refused unread (no 4300-digit int parsing)


def integer(minimum: int, maximum: int) -> Callable[[str], int]:
    """An argparse type: a whole number from ``minimum`` to ``maximum``."""

    def parse(text: str) -> int:
        expected = f"expected an integer from {minimum} to {maximum}"
        t = text.strip()
        if len(t) > _MAX_DIGITS:
            raise argparse.ArgumentTypeError(f"{expected}, got a number of {len(t)} characters")
        try:
            n = int(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{expected}, got {text!r}") from None
        if not minimum <= n <= maximum:
            raise argparse.ArgumentTypeError(f"{expected}, got {text!r}")
        return n

    parse.__name__ = "integer"
    return parse


def positive_float(maximum: float, *, zero: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number > 0 (``zero``: >= 0) and at most ``maximum``."""

    def parse(text: str) -> float:
        expected = f"expected a number {'>= 0' if zero else '> 0'} and at most {maximum:g}"
        t = text.strip()
        try:
            x = float(t) if len(t) <= _MAX_DIGITS else math.inf
        except ValueError:
            raise argparse.ArgumentTypeError(f"{expected}, got {text!r}") from None
        if not (math.isfinite(x) and (x >= 0 if zero else x > 0) and x <= maximum):
            raise argparse.ArgumentTypeError(f"{expected}, got {text[:40]!r}")
        return x

    parse.__name__ = "number"
    return parse


WORKERS = integer(1, 1024)  # processes: --workers, --dask-local

_SCHEMES = ("tcp", "tls", "ws", "wss", "inproc", "ucx")
_HOST_PORT = re.compile(r"^\[?[A-Za-z0-9.:_-]+\]?:(\d{1,5})$")


def scheduler_address(text: str) -> str:
    """An argparse type: a Dask scheduler's address, ``SCHEME://HOST:PORT`` (tcp, tls, ws, wss,
    inproc, ucx) or ``HOST:PORT``; checked here, so a typo is not a ten-second connect
    timeout."""
    expected = "expected a scheduler address such as tcp://HOST:PORT or HOST:PORT"
    scheme, sep, rest = text.partition("://")
    if sep and scheme not in _SCHEMES:
        raise argparse.ArgumentTypeError(
            f"{expected}, got the scheme {scheme!r} (known: {', '.join(_SCHEMES)})"
        )
    address = rest if sep else text
    if scheme == "inproc" and sep and address and not any(c.isspace() for c in address):
        return text
    m = _HOST_PORT.match(address)
    if m is None or not 1 <= int(m.group(1)) <= 65535:
        raise argparse.ArgumentTypeError(f"{expected}, got {text!r}")
    return text


def path_arg(text: str) -> Path:
    """An argparse type: a path, not empty (``Path('')`` would be the current folder)."""
    if not text:
        raise argparse.ArgumentTypeError("expected a path, got ''")
    return Path(text)


class StdoutError(Exception):
    """Printing to stdout failed (a full device, a closed stream): the command's output is
    lost, which is the user's setup, not a bug; ``reason`` says why."""

    def __init__(self, reason: str, *, pipe: bool = False):
        super().__init__(reason)
        self.reason = reason
        self.pipe = pipe  # the reader went away (``| head``): nothing to say


class GuardedStream:
    """``sys.stdout`` (or its ``buffer``) while a command runs: a write or flush that fails
    raises :class:`StdoutError` instead of an ``OSError`` that cannot be told from a file's;
    ``None`` (Python's stdout when the process started with it closed, where ``print`` would
    drop the text silently) fails at the first write."""

    def __init__(self, stream: Any):
        self._stream = stream

    def _call(self, name: str, *args: Any) -> Any:
        if self._stream is None:
            raise StdoutError("stdout is closed")
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError as exc:
            raise StdoutError(exc.strerror or str(exc), pipe=True) from None
        except (OSError, ValueError) as exc:  # ValueError: "I/O operation on closed file"
            raise StdoutError(getattr(exc, "strerror", None) or str(exc)) from None

    def write(self, data: Any) -> Any:
        return self._call("write", data)

    def flush(self) -> None:
        if self._stream is not None:
            self._call("flush")

    @property
    def buffer(self) -> GuardedStream:
        return GuardedStream(getattr(self._stream, "buffer", None))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)
