"""The pose of a PTU-D46 predicted from the commands sent, checked by position polls, and the
software limit check.

The driver never waits for the unit to say where it is: :class:`MotionModel` follows each
axis with the unit's own motion law (:class:`~oculomotor.hw.d46.AxisMotion`) from the time
each command takes effect. It is a small observer with two hypotheses of how a speed
command acts: a ramp at the unit's acceleration (the manual's unit) or at once (firmware
whose velocity mode changes speed instantly). Both are run from the same commands; each
position poll (interleaved with the commands, see the worker) scores both (a running mean
square of measured minus predicted), the better one is the pose the eye sees, and both are
moved to the measurement (the error is the reply's rounding or the model's, corrected before
it grows). A third unknown is learnt from the same errors: how long after its last byte
arrives a command acts (the port's and the firmware's latency), which leaves an error of
``-delay x speed change`` at the next poll. The errors of the pose seen, poll by poll, are
kept for the run's report. It is a plain object: the driver holds its lock around every call.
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


_SCORE = 0.3  # weight of a new poll in each hypothesis's running mean square error
_INFORMATIVE = 1.5  # steps: a poll scores the hypotheses only where they differ this much
_SWITCH = 0.5  # the other hypothesis is taken when its mean square is under this fraction
_LEARN_DV = 50.0  # steps/s: a speed change between polls large enough to learn the delay from
_DELAY_STEP_S = 0.01  # the most one poll may move the learnt delay ...
_DELAY_GAIN = 0.3  # ... times this gain
_MAX_DELAY_S = 0.05


class MotionModel:
    """Both axes' predicted motion (steps, steps/s, monotonic seconds) and the speed last
    sent to each (``sent``, steps/s; 0 after a halt). ``axes`` is the ramped hypothesis (and
    every position move's), ``instant`` the one of instant speed changes; ``seen`` which one
    each axis's pose is taken from; ``errors`` the pose's error at each poll (steps), and
    ``error_times`` when each poll's query reached the unit (monotonic)."""

    def __init__(self) -> None:
        self.axes: dict[Axis, AxisMotion] = {a: AxisMotion() for a in AXES}
        self.instant: dict[Axis, AxisMotion] = {a: AxisMotion() for a in AXES}
        self.sent: dict[Axis, int] = {a: 0 for a in AXES}
        self.instant_seen: dict[Axis, bool] = {a: False for a in AXES}
        self._score = {a: [0.0, 0.0] for a in AXES}  # (ramped, instant) mean square error
        self.errors: dict[Axis, list[float]] = {a: [] for a in AXES}
        self.error_times: dict[Axis, list[float]] = {a: [] for a in AXES}
        self.delay_s = 0.0  # learnt: from a command's arrival to its effect
        self._v_at_poll = {a: 0.0 for a in AXES}

    def seen(self, a: Axis) -> AxisMotion:
        """The hypothesis axis ``a``'s pose is taken from."""
        return self.instant[a] if self.instant_seen[a] else self.axes[a]

    def at(self, t: float) -> dict[Axis, tuple[float, float]]:
        """Each axis's ``(position, velocity)`` at ``t``."""
        return {a: self.seen(a).at(t) for a in AXES}

    def set_limits(self, info: dict[Axis, AxisInfo]) -> None:
        for a in AXES:
            for m in (self.axes[a], self.instant[a]):
                m.lo, m.hi = info[a].lo, info[a].hi

    def restart(self, a: Axis, position: float, t: float, info: AxisInfo) -> None:
        """Axis ``a`` at rest at ``position`` (read at ``t``), nothing sent."""
        self.axes[a] = AxisMotion(position, 0.0, t, lo=info.lo, hi=info.hi)
        self.instant[a] = AxisMotion(position, 0.0, t, lo=info.lo, hi=info.hi)
        self.sent[a] = 0

    def forget_sent(self) -> None:
        """The unit was halted: no speed is in force."""
        for a in AXES:
            self.sent[a] = 0

    def halted(self, t: float, accel: Mapping[Axis, float]) -> None:
        """A halt took effect at ``t``: each axis brakes at its ``accel`` (or at once)."""
        for a in AXES:
            self.axes[a].halt(t, accel[a])
            self.instant[a].halt(t, 0.0)
            self.sent[a] = 0

    def velocity_sent(self, a: Axis, t: float, v: int, accel: float) -> None:
        """The speed ``v`` reached axis ``a`` at ``t`` (it acts ``delay_s`` later)."""
        t += self.delay_s
        self.axes[a].command_velocity(t, float(v), accel)
        self.instant[a].command_velocity(t, float(v), 0.0)
        self.sent[a] = v

    def _learn_delay(self, a: Axis, t: float, err: float) -> None:
        """A speed change that acts ``d`` later than predicted leaves an error of ``-d dv`` at
        the next poll (``dv`` the speed change since the last one): the residual delay,
        learnt a little at each poll with a large enough change, within [0, _MAX_DELAY_S]."""
        v = self.seen(a).at(t)[1]
        dv, self._v_at_poll[a] = v - self._v_at_poll[a], v
        if abs(dv) >= _LEARN_DV:
            step = max(-_DELAY_STEP_S, min(_DELAY_STEP_S, -err / dv))
            self.delay_s = max(0.0, min(_MAX_DELAY_S, self.delay_s + _DELAY_GAIN * step))

    def explained_by_lag(self, a: Axis, t: float, measured: int, lag_s: float) -> bool:
        """Whether axis ``a``'s reading ``measured``, asked at ``t`` and read up to ``lag_s``
        later (its reply came that much later than the quickest), is off the pose seen by no
        more than the unit's motion over that lag (and ``_INFORMATIVE`` steps, what a poll
        on time may be off by and tell nothing): nothing to correct, since when it was read
        is not known."""
        p, v = self.seen(a).at(t + self.delay_s)
        lo, hi = sorted((0.0, v * lag_s))  # read later: ahead along the motion, up to v x lag
        return lo - _INFORMATIVE <= measured - p <= hi + _INFORMATIVE

    def correct(self, a: Axis, t: float, measured: int) -> float:
        """Axis ``a`` was read at ``measured`` at ``t``: score both hypotheses, take the
        better, and shift each when it is off by more than the reply's rounding. Returns the
        error of the pose that was seen (measured less predicted)."""
        self.error_times[a].append(t)
        t += self.delay_s  # the query too is read that much later
        seen_err = measured - self.seen(a).at(t)[0]
        self.errors[a].append(seen_err)
        self._learn_delay(a, t, seen_err)
        score = self._score[a]
        models = (self.axes[a], self.instant[a])
        errs = [measured - m.at(t)[0] for m in models]
        informative = abs(errs[0] - errs[1]) > _INFORMATIVE  # else it cannot tell them apart
        for i, (m, err) in enumerate(zip(models, errs, strict=True)):
            if informative:
                score[i] += _SCORE * (err * err - score[i])
            if abs(err) > 0.5:
                m.advance(t)
                m.position += err
                if m.end_position is not None:
                    m.end_position += err
        ramped, instant = score
        if self.instant_seen[a] and ramped < _SWITCH * instant:
            self.instant_seen[a] = False
        elif not self.instant_seen[a] and instant < _SWITCH * ramped:
            self.instant_seen[a] = True
        return seen_err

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
        p, v0 = self.seen(a).at(t_eff)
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
