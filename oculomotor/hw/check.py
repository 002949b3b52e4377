"""``oculomotor hw --check PORT``: the first command an engineer runs on a unit.

It opens the port, brings the unit up as a run would (the whole configuration read, the lower
speed bound lowered where the unit lets it, velocity control), makes a small move (pan at
10 deg/s one way for 0.4 s and back, about 4 degrees, polled as it goes: fast enough that
ramped and instant speed changes differ by a few steps), and prints what it found: the
version, each axis's resolution, limits, speed bounds, base speed and acceleration, what the
init changed, whether the unit's speed changes ramp or are instant (the observer's verdict
from the polls), how far the pan axis moved and how far the pose the driver predicts was
from the polls. A unit that cannot be brought up is a :class:`HardwareError` naming why.
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

from oculomotor.errors import HardwareError, PtuError
from oculomotor.hw.d46 import Axis

MOVE_S = 0.4  # each way
MOVE_DEG_S = 10.0  # fast enough that ramped and instant speed changes differ by ~3 steps (0.2 deg)


def check_unit(port: str, baud: int = 9600) -> dict[str, Any]:
    """Probe the unit at ``port`` (a serial address, or ``emulate[:PROFILE]``); what it
    found, as plain data (see the module)."""
    from oculomotor.hw.driver import PtuDriver
    from oculomotor.hw.emulated import is_emulated
    from oculomotor.hw.realtime import _emulators

    finals: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        url = port
        if is_emulated(port):
            url = stack.enter_context(_emulators({"unit": port}, baud, finals))["unit"]
        try:
            driver = PtuDriver(url, baudrate=baud, name=port, poll_interval_s=0.1)
        except PtuError as exc:
            raise HardwareError(f"cannot bring up the unit at {port!r}: {exc}") from exc
        stack.callback(driver.close)
        return _probe(driver, port, baud)
    raise AssertionError("unreachable")


def _probe(driver: Any, port: str, baud: int) -> dict[str, Any]:
    start = driver.query_position()
    rate = math.radians(MOVE_DEG_S)
    lower = driver.info[Axis.PAN].resolution.to_rad(driver.info[Axis.PAN].lower_speed)
    rate = max(rate, 1.2 * lower)  # never in the lower bound's dead band
    for sign in (1.0, -1.0):
        end = time.monotonic() + MOVE_S
        while time.monotonic() < end:
            driver.set_velocity(sign * rate, 0.0)
            time.sleep(1 / 30)
        if sign > 0:
            far = driver.query_position()
    driver.halt()
    time.sleep(0.2)
    back = driver.query_position()
    if not driver.healthy:
        raise HardwareError(f"the unit at {port!r} failed during the move: {driver.fault}")
    res = driver.info[Axis.PAN].resolution
    errors = driver.prediction_errors()
    return {
        "port": port,
        "baud": baud,
        "version": driver.version,
        "axes": {
            a.label.lower(): {
                "arcsec_per_step": i.resolution.arcsec_per_step,
                "limits_steps": [i.lo, i.hi],
                "speed_bounds_steps_s": [i.lower_speed, i.upper_speed],
                "base_speed_steps_s": i.base_speed,
                "accel_steps_s2": i.accel,
            }
            for a, i in driver.info.items()
        },
        "changed": [str(c) for c in driver.changes],
        "speed_changes": {
            a.label.lower(): "instant" if v else "ramped" for a, v in driver.instant_seen.items()
        },
        "move": {
            "pan_steps": [start[0], far[0], back[0]],
            "moved_deg": round(math.degrees(res.to_rad(far[0] - start[0])), 3),
        },
        "prediction_error_max_deg": {
            a.label.lower(): round(
                max((abs(e) for e in errs), default=0.0)
                * math.degrees(driver.resolution(a).to_rad(1)),
                4,
            )
            for a, errs in errors.items()
        },
        "link": {
            "timeouts": driver.stats.timeouts,
            "late_replies": driver.stats.late_replies,
            "faults": driver.stats.faults,
        },
    }


def format_check(found: dict[str, Any]) -> str:
    """What :func:`check_unit` found, as lines for a person."""
    lines = [f"unit at {found['port']} ({found['baud']} baud): {found['version']}"]
    for name, a in found["axes"].items():
        lines.append(
            f"  {name}: {a['arcsec_per_step']} arcsec/step, limits {a['limits_steps']} steps, "
            f"speed {a['speed_bounds_steps_s'][0]}..{a['speed_bounds_steps_s'][1]} steps/s, "
            f"base {a['base_speed_steps_s']}, accel {a['accel_steps_s2']} steps/s^2, speed "
            f"changes {found['speed_changes'][name]}"
        )
    lines.append("  init changed: " + ("; ".join(found["changed"]) or "nothing"))
    m = found["move"]
    lines.append(
        f"  move: pan {m['pan_steps'][0]} -> {m['pan_steps'][1]} -> {m['pan_steps'][2]} steps "
        f"({m['moved_deg']} deg out); pose predicted within "
        f"{found['prediction_error_max_deg']['pan']} deg of the polls"
    )
    link = found["link"]
    lines.append(
        f"  link: {link['timeouts']} timeouts, {link['late_replies']} late replies, "
        f"{link['faults']} faults"
    )
    return "\n".join(lines)
