"""The pose of a PTU-D46 predicted from the commands sent, and the software limit check.

The driver never waits for the unit to say where it is: :class:`MotionModel` follows each
axis with the unit's own motion law (:class:`~oculomotor.hw.d46.AxisMotion`) from the time
each command takes effect, and is corrected by the occasional position poll. It is a plain
object: the driver holds its lock around every call.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

from oculomotor.hw.d46 import Axis, AxisMotion
from oculomotor.hw.ptu_init import AXES, AxisInfo


def safe_speed(distance: float, v0: float, accel: float, lookahead_s: float, v_max: float) -> float:
    """The largest speed toward a limit ``distance`` steps away that can still stop before it:
    ramp from ``v0`` (toward the limit positive) at ``accel``, hold for ``lookahead_s`` (until a
    later command can take effect), then brake at ``accel``. 0 when even that cannot stop."""

    def travel(vc: float) -> float:
        m = AxisMotion(0.0, v0, 0.0, enforce=False)
        m.command_velocity(0.0, vc, accel)
        _, v_T = m.at(lookahead_s)
        m.command_velocity(lookahead_s, 0.0, accel)
        return m.at(lookahead_s + abs(v_T) / accel + abs(v0) / accel + 1e-3)[0]

    if distance <= 0 or travel(0.0) > distance:
        return 0.0
    if travel(v_max) <= distance:
        return v_max
    lo, hi = 0.0, v_max
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if travel(mid) <= distance:
            lo = mid
        else:
            hi = mid
    return lo


class MotionModel:
    """Both axes' predicted motion (steps, steps/s, monotonic seconds) and the speed last
    sent to each (``sent``, steps/s; 0 after a halt)."""

    def __init__(self) -> None:
        self.axes: dict[Axis, AxisMotion] = {a: AxisMotion() for a in AXES}
        self.sent: dict[Axis, int] = {a: 0 for a in AXES}

    def at(self, t: float) -> dict[Axis, tuple[float, float]]:
        """Each axis's ``(position, velocity)`` at ``t``."""
        return {a: self.axes[a].at(t) for a in AXES}

    def set_limits(self, info: dict[Axis, AxisInfo]) -> None:
        for a in AXES:
            self.axes[a].lo, self.axes[a].hi = info[a].lo, info[a].hi

    def restart(self, a: Axis, position: float, t: float, info: AxisInfo) -> None:
        """Axis ``a`` at rest at ``position`` (read at ``t``), nothing sent."""
        self.axes[a] = AxisMotion(position, 0.0, t, lo=info.lo, hi=info.hi)
        self.sent[a] = 0

    def forget_sent(self) -> None:
        """The unit was halted: no speed is in force."""
        for a in AXES:
            self.sent[a] = 0

    def halted(self, t: float, accel: Mapping[Axis, float]) -> None:
        """A halt took effect at ``t``: each axis brakes at its ``accel``."""
        for a in AXES:
            self.axes[a].halt(t, accel[a])
            self.sent[a] = 0

    def velocity_sent(self, a: Axis, t: float, v: int, accel: float) -> None:
        """The speed ``v`` took effect on axis ``a`` at ``t``."""
        self.axes[a].command_velocity(t, float(v), accel)
        self.sent[a] = v

    def correct(self, a: Axis, t: float, measured: int) -> float:
        """Axis ``a`` was read at ``measured`` at ``t``: shift the prediction when it is off
        by more than the reply's rounding. Returns the error (measured less predicted)."""
        m = self.axes[a]
        p, _ = m.at(t)
        err = measured - p
        if abs(err) > 1.0:
            m.advance(t)
            m.position += err
            if m.end_position is not None:
                m.end_position += err
        return err

    def target(self, a: Axis) -> int:
        """Where axis ``a`` is headed: the end of its move, or where it is now."""
        m = self.axes[a]
        return round(m.end_position if m.end_position is not None else m.at(time.monotonic())[0])

    def settle_time(self) -> float:
        """When both axes will have come to rest."""
        return max(self.axes[a].settle_time() for a in AXES)

    def clamp(
        self, a: Axis, info: AxisInfo, rate: float, t_eff: float, margin: int, lookahead_s: float
    ) -> tuple[int, bool]:
        """The rate ``rate`` (rad/s) of axis ``a`` as whole steps/s within the speed bounds
        (:func:`below_bound`) and the software limits (``margin`` steps inside the unit's),
        for a command taking effect at ``t_eff``; and whether it was cut by the limits or the
        upper bound (a rate in the lower bound's dead band is not counted)."""
        if not math.isfinite(rate):
            raise ValueError(f"{a.label} rate: expected a finite number (rad/s), got {rate!r}")
        v = info.resolution.to_steps(rate)
        v_in = v
        v = max(-info.upper_speed, min(info.upper_speed, v))
        p, v0 = self.axes[a].at(t_eff)
        lo = info.lo + margin
        hi = info.hi - margin
        if v == 0:
            return 0, v != v_in
        sign = 1 if v > 0 else -1
        room = hi - p if v > 0 else p - lo
        s = math.floor(safe_speed(room, sign * v0, info.accel, lookahead_s, info.upper_speed))
        v = sign * min(abs(v), s)
        return below_bound(v, info.lower_speed, s), v != v_in


def below_bound(v: int, lower: int, allowed: float = math.inf) -> int:
    """The speed ``v`` (steps/s) as the unit accepts it: no ``0 < |v| < lower``. A speed in
    the dead band goes to the nearer of 0 and the bound (``lower / 2`` and up: the bound, if
    the limits allow ``allowed``; under it: 0, a halt of the axis)."""
    if v == 0 or abs(v) >= lower:
        return v
    if 2 * abs(v) >= lower and lower <= allowed:
        return lower if v > 0 else -lower
    return 0
