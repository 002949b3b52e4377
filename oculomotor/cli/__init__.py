"""The ``oculomotor`` command.

Exit codes, one meaning each: 0 passed; 1 an expectation failed (or, for ``compile``, a build
stopped incomplete); 2 bad input (a file, an argument, an output path or a stdout that cannot
be written, a cache folder, controllers that cannot be built from the given tuning); 3 the
simulation could not go on (e.g. a Zeno loop); 4 an internal error (a bug: one line, the
traceback with ``--debug``); 130 interrupted (Ctrl-C: one line, nothing half-written is
presented as complete, what was written complete is named); 143 terminated (SIGTERM, the
same way). Worker processes end with the command (:mod:`oculomotor.children`).

One module per command (its arguments, its handler, its :class:`~.common.Command` record);
what they share is in :mod:`.common`. Every command imports its heavy libraries (CasADi,
numba, OpenCV, HiGHS, matplotlib, rerun) inside its handler, so ``oculomotor --help`` and a
command's ``--help`` load none of them.
"""

from __future__ import annotations

# first of all: a Ctrl-C during the imports below is 130 without a traceback
from oculomotor.cli import _early  # noqa: F401  # isort: skip

# isort: split
import argparse
import contextlib
import logging
import os
import signal
import sys
import threading
import traceback
from collections.abc import Sequence
from typing import Any

from oculomotor import __version__
from oculomotor.cli import (
    bench,
    chart,
    check,
    compile,
    detect,
    emulate_ptu,
    hw,
    report,
    run,
    study,
    sweep,
)
from oculomotor.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_SIMULATION,
    EXIT_TERMINATED,
    Command,
    GuardedStream,
    StdoutError,
    add_global_options,
)
from oculomotor.errors import ConfigError, ControllerBuildError, SimulationError
from oculomotor.outputs import written

__all__ = [
    "COMMANDS",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_SIMULATION",
    "EXIT_TERMINATED",
    "build_parser",
    "main",
    "options_table",
]

# the order ``oculomotor --help`` lists them in
COMMANDS: tuple[Command, ...] = (
    run.COMMAND,
    check.COMMAND,
    compile.COMMAND,
    report.COMMAND,
    detect.COMMAND,
    chart.COMMAND,
    sweep.COMMAND,
    study.COMMAND,
    hw.COMMAND,
    emulate_ptu.COMMAND,
    bench.COMMAND,
)


# ``oculomotor --help`` is read in a terminal: plain text, never the module's reStructuredText
DESCRIPTION = (
    "Simulate, check and run a robotic chameleon head: two pan-tilt cameras, MPC pursuit and "
    "minimum-time saccades, in simulation or on PTU-D46 units. Global options (-v, --debug) "
    "go before or after the command."
)
EPILOG = (
    "exit codes: 0 passed; 1 an expectation failed (compile: a build stopped incomplete); "
    "2 bad input (a file, an argument, an output path, a display, a cache folder); 3 the "
    "simulation or the hardware run could not go on; 4 an internal error (a bug: run with "
    "--debug for the traceback); 130 interrupted."
)


def build_parser(commands: Sequence[Command] = COMMANDS) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="oculomotor", description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    add_global_options(p, in_subcommand=False)
    sub = p.add_subparsers(dest="command", required=True)
    for command in commands:
        c = sub.add_parser(
            command.name, help=command.help, description=command.description or command.help
        )
        command.add_arguments(c)
        add_global_options(c, in_subcommand=True)
        c.set_defaults(func=command.handler)
    return p


def options_table(commands: Sequence[Command] = COMMANDS) -> str:
    """Every option of every command as a Markdown table (the README's, kept equal to this by
    ``tests/test_cli_grammar.py``): command, option (with its other names), value, help."""
    parser = build_parser(commands)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    lines = ["| command | option | value | what it does |", "|---|---|---|---|"]
    for name, p in sub.choices.items():
        for action in p._actions:
            if isinstance(action, argparse._HelpAction) or action.dest in ("verbose", "debug"):
                continue
            if not action.option_strings:
                continue
            value = "" if action.nargs == 0 else (action.metavar or action.dest.upper())
            if action.choices is not None:
                value = "|".join(str(c) for c in action.choices)
            names = ", ".join(f"`{o}`" for o in action.option_strings)
            text = (action.help or "").replace("|", "/")
            lines.append(f"| {name} | {names} | {str(value).replace('|', ' / ')} | {text} |")
    lines.append("| (any) | `-v`, `--verbose`; `--debug` | | log debug messages; show the "
                 "traceback of an internal error (before or after the command) |")  # fmt: skip
    lines.append("| (none) | `--version` | | print the package version |")
    return "\n".join(lines)


class Terminated(BaseException):
    """SIGTERM arrived: raised in the main thread, so the run unwinds as for Ctrl-C (pools
    ended, partial files removed) and the command exits 143."""


def _on_signal(signum: int, frame: object) -> None:
    """The first Ctrl-C or SIGTERM: further ones are ignored from this instant (a second one
    while the first unwinds would cut its clean-up short), then the run unwinds."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """The command: its exit code (the module docstring lists them). An interrupt is
    handled wherever it comes, from the first line here to the last: Ctrl-C is 130 and
    SIGTERM 143, each one line saying what was written complete before it, and a second
    one while the first is being handled changes nothing."""
    previous = _install(_on_signal)
    before = len(written())  # files this command writes come after these
    try:
        code = _main(argv)
    except (KeyboardInterrupt, Terminated) as exc:
        try:
            code = _interrupted(exc, written()[before:])
        except (KeyboardInterrupt, Terminated):  # a second one, during the first's message
            code = EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
        if argv is None:  # run as the program: end here, with this code
            _exit_now(code)
    _install(previous)
    return code


def _exit_now(code: int) -> None:
    """End the process with ``code`` after an interrupt, skipping the interpreter's exit.
    CPython remembers a KeyboardInterrupt raised inside code it ran through ``PyRun_*`` (as
    some libraries' imports do) even when it was caught, and then ends the process by SIGINT
    at exit (-2 instead of 130, measured on a Ctrl-C during the first second); its exit
    would also join the pools' threads again. The pools are ended and the files closed by
    now; only the standard streams are left to flush."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)


def _install(handlers: Any) -> Any:
    """Set the SIGINT and SIGTERM handlers (one function for both, or the pair a previous
    call returned); returns the pair they replace. Outside the main thread (a command run
    from a thread, as tests may) nothing is set."""
    if threading.current_thread() is not threading.main_thread():
        return None
    if handlers is None:
        return None
    pair = handlers if isinstance(handlers, tuple) else (handlers, handlers)
    # (a handler not set from Python reads as None: it is restored as the default)
    return (
        signal.signal(signal.SIGINT, pair[0] if pair[0] is not None else signal.SIG_DFL),
        signal.signal(signal.SIGTERM, pair[1] if pair[1] is not None else signal.SIG_DFL),
    )


def _interrupted(exc: BaseException, done: Sequence[str]) -> int:
    """The line an interrupted command prints (``done``: the files it wrote complete), with
    further interrupts ignored meanwhile."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    what = "terminated" if isinstance(exc, Terminated) else "interrupted"
    if done:
        text = f"{what}; written complete before it: {', '.join(done)}; nothing else was"
    else:
        text = f"{what}; nothing was written as complete"
    with contextlib.suppress(OSError, ValueError):
        print(text, file=sys.stderr)
    return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad arguments, 0 on --help / --version
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    stdout = sys.stdout
    sys.stdout = GuardedStream(stdout)
    try:
        code = int(args.func(args))
        sys.stdout.flush()
        return code
    except StdoutError as exc:
        _drop_stdout(stdout)
        if exc.pipe:  # stdout closed early (e.g. piped into head): not an error of ours
            return 0
        print(f"error: cannot print the output: {exc.reason}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ControllerBuildError as exc:
        print(f"error: cannot build the controllers: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"error: the simulation cannot go on: {exc}", file=sys.stderr)
        return EXIT_SIMULATION
    except Exception as exc:
        if args.debug:
            traceback.print_exc()
        print(
            f"internal error: {type(exc).__name__}: {exc} (a bug; run with --debug for the "
            "traceback and report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        sys.stdout = stdout


def _drop_stdout(stdout: object) -> None:
    """After stdout failed: point its descriptor at /dev/null, so the interpreter's own flush
    at exit does not fail again with a traceback."""
    try:
        fd = stdout.fileno()  # type: ignore[attr-defined]
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        os.close(null)
    except (AttributeError, OSError, ValueError):
        pass
