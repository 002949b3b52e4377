"""``oculomotor hw``: run a scenario in real time on PTU-D46 units (serial devices, pyserial
URLs or emulated units), with cameras or the scenario's simulated target; the run's summary
and the hardware's (frames, late ticks, link times, faults). A run the hardware ends (a unit
that cannot be brought up, a fault mid-run) exits 3 with one line saying why, as a simulation
that cannot go on does: never 1 (a failed ``[expect]``) nor 4 (a bug). ``--check PORT``
probes one unit instead (:mod:`oculomotor.hw.check`): the first command to run on a unit."""

from __future__ import annotations

import argparse
import sys

from oculomotor.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_SIMULATION,
    Command,
    add_cache_option,
    add_json_option,
    add_run_outputs,
    integer,
    path_arg,
    positive_float,
    run_outputs,
)


def add_arguments(hw: argparse.ArgumentParser) -> None:
    hw.add_argument("scenario", type=path_arg, nargs="?", default=None)
    hw.add_argument(
        "--check",
        default=None,
        metavar="PORT",
        help="probe one unit instead of running a scenario: open PORT (a serial device, a "
        "pyserial URL or 'emulate[:PROFILE]'), read its configuration, make a small move, "
        "and print what it found",
    )
    hw.add_argument(
        "--ptu",
        default=None,
        metavar="EYE=PORT[,EYE=PORT]",
        help="each eye's unit: a serial device (/dev/ttyUSB0), any pyserial URL, or 'emulate' "
        "(an emulated unit on a pseudo-terminal; 'emulate:PROFILE' a kind of unit of "
        "'oculomotor emulate-ptu --profile')",
    )
    hw.add_argument(
        "--camera",
        default=None,
        metavar="EYE=SOURCE[,...]",
        help="an eye's camera: device index, /dev/videoN or a video file (default: the "
        "scenario's simulated target, measured ideally: hardware in the loop)",
    )
    hw.add_argument(
        "--baud", type=integer(1, 10_000_000), default=9600, help="serial rate (default 9600)"
    )
    hw.add_argument(
        "--duration",
        type=positive_float(1e6),
        default=None,
        help="seconds (default: the scenario's)",
    )
    add_cache_option(hw)
    add_json_option(hw)
    add_run_outputs(hw)


def cmd_hw(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.errors import HardwareError, PtuError
    from oculomotor.hw.realtime import parse_assignments, run_hw
    from oculomotor.scenario import load_scenario

    if args.check is not None:
        return _check(args)
    if args.scenario is None or args.ptu is None:
        print("error: hw: expected a SCENARIO and --ptu (or --check PORT)", file=sys.stderr)
        return EXIT_BAD_INPUT
    scenario = load_scenario(args.scenario)
    outputs = run_outputs(args)
    outputs.check(scenario)  # before a port is opened or a law built
    eyes = [e.name for e in scenario.eyes]
    try:
        run = run_hw(
            scenario,
            parse_assignments(args.ptu, "--ptu", eyes),
            parse_assignments(args.camera, "--camera", eyes),
            baud=args.baud,
            cache=DiskCache(args.cache),
            duration_s=args.duration,
            outputs=outputs,
        )
    except (HardwareError, PtuError) as exc:  # the units could not run the scenario
        print(f"error: the hardware run cannot go on: {exc}", file=sys.stderr)
        return EXIT_SIMULATION
    print(run.report.json() if args.json else run.table())
    if run.ended.startswith("fault"):  # a run a unit's fault ended: not a failed [expect]
        print(f"error: the hardware run cannot go on: {run.ended}", file=sys.stderr)
        return EXIT_SIMULATION
    return run.report.exit_code


def _check(args: argparse.Namespace) -> int:
    import json

    from oculomotor.errors import HardwareError, PtuError
    from oculomotor.hw.check import check_unit, format_check

    if args.scenario is not None:
        print("error: hw: --check takes no SCENARIO", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        found = check_unit(args.check, args.baud)
    except (HardwareError, PtuError) as exc:
        print(f"error: the unit check cannot go on: {exc}", file=sys.stderr)
        return EXIT_SIMULATION
    print(json.dumps(found) if args.json else format_check(found))
    return 0


COMMAND = Command(
    "hw", "run a scenario in real time on PTU-D46 units (or emulated ones)", add_arguments, cmd_hw
)
