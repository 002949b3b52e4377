"""``oculomotor hw``: run a scenario in real time on PTU-D46 units (serial devices, pyserial
URLs or emulated units), with cameras or the scenario's simulated target; the run's summary
and the hardware's (frames, late ticks, link times, faults). A run the hardware ends (a unit
that cannot be brought up, a fault mid-run) exits 3 with one line saying why, as a simulation
that cannot go on does: never 1 (a failed ``[expect]``) nor 4 (a bug)."""

from __future__ import annotations

import argparse
import sys

from oculomotor.cli.common import (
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
    hw.add_argument("scenario", type=path_arg)
    hw.add_argument(
        "--ptu",
        required=True,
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


COMMAND = Command(
    "hw", "run a scenario in real time on PTU-D46 units (or emulated ones)", add_arguments, cmd_hw
)
