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

from oculomotor.cli.common import Command, add_json_option, integer, positive_float

FAULTS = ("no-reply", "partial", "garbage", "late", "unplug", "lost", "garbled", "delayed")
_RATES = ("lost", "garbled", "delayed")  # NAME=P: each reply's probability
_FAULT_VALUE = positive_float(3600.0, zero=True)  # late=SECONDS
_RATE = positive_float(1.0, zero=True)


def _fault(text: str) -> tuple[str, float]:
    name, _, value = text.partition("=")
    if name not in FAULTS:
        raise argparse.ArgumentTypeError(
            f"expected one of {', '.join(FAULTS)} (late=SECONDS), got {text!r}"
        )
    try:
        if name in _RATES:
            return name, _RATE(value) if value else 0.01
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
        help=f"inject a fault: {', '.join(FAULTS)} (late=SECONDS: every reply that late; "
        "lost=P, garbled=P, delayed=P: each reply lost, garbled or 1.5 s late with probability "
        "P); repeatable",
    )
    p.add_argument(
        "--seed",
        type=integer(0, 2**32 - 1),
        default=None,
        help="seed of the drawn faults (default: unseeded)",
    )
    p.add_argument(
        "--replug-at",
        type=positive_float(1e6),
        default=None,
        metavar="SECONDS",
        help="unplug the unit this long after start, and plug it back in (as from power-up, "
        "no homing) --replug-after later",
    )
    p.add_argument(
        "--replug-after",
        type=positive_float(60.0),
        default=0.5,
        metavar="SECONDS",
        help="how long the cable stays out (default 0.5)",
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
        elif name == "lost":
            emu.faults.lost = value
        elif name == "garbled":
            emu.faults.garbled = value
        elif name == "delayed":
            emu.faults.late = value
    emu.faults.reseed(args.seed)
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
    replug = _Replug(emu, args.replug_at, args.replug_after)
    try:
        while not stop.wait(0.02):
            replug.poll()
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        # the unit's state as it was left, for whoever drove it (one JSON line)
        print(json.dumps(final_state(emu)), flush=True)
    return 0


class _Replug:
    """The unit unplugged at ``at_s`` after start and plugged back in ``after_s`` later on the
    same path: nothing passes while it is out, and it comes back as from power-up (factory
    settings, echo on, verbose, its banner if it prints one; no homing cycle, as a unit set
    not to home at power-up), its axes where they were."""

    def __init__(self, emu: Any, at_s: float | None, after_s: float):
        import time

        self._time = time.monotonic
        self.emu = emu
        t0 = self._time()
        self.out_at = None if at_s is None else t0 + at_s
        self.in_at = None if at_s is None else t0 + at_s + after_s

    def poll(self) -> None:
        now = self._time()
        if self.out_at is not None and now >= self.out_at:
            self.out_at = None
            print("emulate-ptu: unplugged", file=sys.stderr, flush=True)
            self.emu.unplug()
        elif self.out_at is None and self.in_at is not None and now >= self.in_at:
            self.in_at = None
            print("emulate-ptu: plugged back in", file=sys.stderr, flush=True)
            self.emu.power_cycle(home=False)
            self.emu.replug()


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
