"""``oculomotor hw``: run a scenario in real time on PTU-D46 units (serial devices, pyserial
URLs or emulated units), with cameras or the scenario's simulated target; the run's summary
and the hardware's (frames, late ticks, link times, faults)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from oculomotor.cli.common import Command, json_default, recorder, summary_table


def add_arguments(hw: argparse.ArgumentParser) -> None:
    hw.add_argument("scenario", type=Path)
    hw.add_argument(
        "--ptu",
        required=True,
        metavar="EYE=PORT[,EYE=PORT]",
        help="each eye's unit: a serial device (/dev/ttyUSB0), any pyserial URL, or 'emulate' "
        "(an emulated unit on a pseudo-terminal)",
    )
    hw.add_argument(
        "--camera",
        default=None,
        metavar="EYE=SOURCE[,...]",
        help="an eye's camera: device index, /dev/videoN or a video file (default: the "
        "scenario's simulated target, measured ideally: hardware in the loop)",
    )
    hw.add_argument("--baud", type=int, default=9600, help="serial rate (default 9600)")
    hw.add_argument(
        "--duration", type=float, default=None, help="seconds (default: the scenario's)"
    )
    hw.add_argument("--cache", type=Path, default=None, help="explicit-law cache folder")
    hw.add_argument("--json", action="store_true", help="print one JSON object")
    hw.add_argument("--rrd", type=Path, default=None, help="write a rerun recording (.rrd)")
    hw.add_argument("--spawn", action="store_true", help="show the run in a rerun viewer")


def cmd_hw(args: argparse.Namespace) -> int:
    from oculomotor.control.cache import DiskCache
    from oculomotor.hw.realtime import parse_assignments, run_hw
    from oculomotor.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    eyes = [e.name for e in scenario.eyes]
    ptus = parse_assignments(args.ptu, "--ptu", eyes)
    cameras = parse_assignments(args.camera, "--camera", eyes)
    with recorder(args, scenario) as rec:
        run = run_hw(
            scenario,
            ptus,
            cameras,
            baud=args.baud,
            cache=DiskCache(args.cache),
            duration_s=args.duration,
            sinks=[] if rec is None else [rec],
        )
    summ = run.summary
    if args.rrd is not None:
        summ["recording"] = str(args.rrd)
    if args.json:
        print(json.dumps(summ, default=json_default))
    else:
        print(summary_table(summ, run.checks))
        hw = summ["hardware"]
        print(
            f"ended: {hw['ended']}; {hw['ticks']} frames, {hw['late_ticks']} late, "
            f"{hw['dropped_frames']} dropped, longest "
            f"tick {hw['max_tick_ms']} ms; halted: {hw['halted']}"
        )
        for name, st in hw["units"].items():
            print(
                f"  unit {name} ({st['url']}): link {st['link_mean_ms']} ms mean, "
                f"{st['link_max_ms']} ms max per frame; {st['commands_sent']} commands, "
                f"{st['timeouts']} timeouts, {st['faults']} faults"
            )
    return 0 if summ["passed"] else 1


COMMAND = Command(
    "hw", "run a scenario in real time on PTU-D46 units (or emulated ones)", add_arguments, cmd_hw
)
