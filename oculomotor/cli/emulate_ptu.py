"""``oculomotor emulate-ptu``: an emulated PTU-D46 on a pseudo-terminal, until Ctrl-C or
SIGTERM; then the unit's final state as one JSON line. ``hw.realtime.EmulatorProcess`` runs it
in a child process, so the emulator's timing does not share a GIL with the loop it serves."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from types import FrameType
from typing import Any

from oculomotor.cli.common import Command, add_json_option, positive_float

FAULTS = ("no-reply", "partial", "garbage", "late", "unplug")
_FAULT_VALUE = positive_float(3600.0, zero=True)  # late=SECONDS


def _fault(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    if name not in FAULTS:
        raise argparse.ArgumentTypeError(
            f"expected one of {', '.join(FAULTS)} (late=SECONDS), got {text!r}"
        )
    try:
        v = _FAULT_VALUE(value) if value else 0.5
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{name}: {exc}") from None
    return name, v


def _profiles_help() -> str:
    from oculomotor.hw.emu.profile import PROFILES

    return "; ".join(f"'{p.name}': {p.description}" for p in PROFILES.values())


def add_arguments(p: argparse.ArgumentParser) -> None:
    from oculomotor.hw.emu.profile import PROFILES

    p.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="manual",
        help=f"the kind of unit emulated (default manual): {_profiles_help()}",
    )
    p.add_argument(
        "--baud",
        type=positive_float(10_000_000),
        default=9600,
        help="wire rate emulated (default 9600)",
    )
    p.add_argument("--banner", action="store_true", help="print the start-up banner")
    add_json_option(p, 'print the device path as one JSON object ({"device_path": ...}), not bare')
    p.add_argument(
        "--time-scale",
        type=positive_float(1e6),
        default=1.0,
        help="emulated seconds per real second (default 1)",
    )
    p.add_argument(
        "--fault",
        type=_fault,
        action="append",
        default=[],
        metavar="NAME[=VALUE]",
        help=f"inject a fault: {', '.join(FAULTS)} (late=SECONDS); repeatable",
    )


def run_emulate(args: argparse.Namespace, stop: threading.Event | None = None) -> int:
    from oculomotor.hw.emulator import Emulator, serve_pty

    if args.baud <= 0 or args.time_scale <= 0:
        print("emulate-ptu: --baud and --time-scale must be > 0", file=sys.stderr)
        return 2
    emu = Emulator(
        baud=args.baud, banner=args.banner, time_scale=args.time_scale, profile=args.profile
    )
    for name, value in args.fault:
        if name == "no-reply":
            emu.faults.no_reply = True
        elif name == "partial":
            emu.faults.partial = True
        elif name == "garbage":
            emu.faults.garbage = True
        elif name == "late":
            emu.faults.reply_delay_s = value
        elif name == "unplug":
            emu.unplug()
    stop = stop or threading.Event()
    server = serve_pty(emu)

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, on_signal)
    if getattr(args, "json", False):
        print(json.dumps({"device_path": server.device_path}), flush=True)
    else:
        print(server.device_path, flush=True)
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        # the unit's state as it was left, for whoever drove it (one JSON line)
        print(json.dumps(final_state(emu)), flush=True)
    return 0


def final_state(emu: Any) -> dict[str, Any]:
    """Where an emulated unit is left: positions and speeds (steps, steps/s), the commands
    it executed (count and the last few), how many halts it took."""
    from oculomotor.hw.d46 import Axis

    done = emu.commands(executed_only=True)
    return {
        "pan_steps": round(emu.position(Axis.PAN), 3),
        "tilt_steps": round(emu.position(Axis.TILT), 3),
        "pan_speed_steps_s": round(emu.velocity(Axis.PAN), 3),
        "tilt_speed_steps_s": round(emu.velocity(Axis.TILT), 3),
        "commands": len(done),
        "halts": sum(c.strip().upper() in ("H", "HP", "HT") for c in done),
        "last_commands": done[-4:],
    }


COMMAND = Command(
    "emulate-ptu",
    "serve an emulated PTU-D46 pan-tilt unit on a pseudo-terminal",
    add_arguments,
    run_emulate,
    description="Serve an emulated PTU-D46 on a pseudo-terminal: prints the device path, "
    "runs until Ctrl-C or SIGTERM.",
)
