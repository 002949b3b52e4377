"""What a PTU-D46 is set to and read back at init: the settings asked for, the init sequence,
and :class:`AxisInfo`, the record of each axis the rest of the driver works from.

The init is one function of a :class:`~oculomotor.hw.link.PtuLink`, run at the first connect
and again after every fault (a power-cycled unit is back to echo on and verbose), so the
order of its commands, and what it reads, is stated here once.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

from oculomotor.errors import PtuLimitError, PtuProtocolError, PtuTimeout
from oculomotor.hw.d46 import Axis, Cmd, Reply, Resolution
from oculomotor.hw.faults import reply_int
from oculomotor.hw.link import PtuLink

log = logging.getLogger("oculomotor.hw")
AXES = (Axis.PAN, Axis.TILT)
Setting = tuple[Cmd, Axis, int]  # an absolute setting sent at every init: command, axis, value
_SINGLE_TRIES = 5  # a single query of the configuration, on a line that failed its batch
_SETTLE_MAX_S = 5.0  # the longest the first halt may take to come to rest (speeds unknown)


@dataclass(frozen=True)
class AxisInfo:
    """What init read back of one axis (steps, steps/s, steps/s^2): the resolution, the
    position limits, the upper and lower speed bounds, the acceleration, the move speed
    (position mode) and the base (start-up) speed. No speed ``0 < |v| < lower_speed`` is ever
    sent (the unit refuses it)."""

    resolution: Resolution
    lo: int
    hi: int
    upper_speed: int
    accel: int
    move_speed: int = 0
    lower_speed: int = 0
    base_speed: int = 0


@dataclass(frozen=True)
class Change:
    """One setting init changed on the unit: the command (``PL``, ``TU``), the value the unit
    had before, the value asked for and the value read back after."""

    setting: str
    before: int
    asked: int
    after: int

    def __str__(self) -> str:
        note = "" if self.after == self.asked else f" (refused: the unit took {self.after})"
        return f"{self.setting} {self.before} -> {self.asked}{note}"


@dataclass(frozen=True)
class UnitConfig:
    """What init read back of the unit: each axis's :class:`AxisInfo`, the version, and
    what init changed (not restored: the unit's settings are volatile, a power cycle brings
    the factory values back; the driver never saves them with ``DS``)."""

    info: dict[Axis, AxisInfo]
    version: str
    changes: tuple[Change, ...] = ()


def unit_settings(
    accel_steps_s2: Mapping[Axis, int] | None, upper_speed_steps_s: Mapping[Axis, int] | None
) -> list[Setting]:
    """The settings to send at every init (``PA``/``TA``, ``PU``/``TU``), checked: ValueError
    naming the argument on a key that is no :class:`Axis` or a value that is no integer > 0."""
    settings: list[Setting] = []
    for what, cmd, given in (
        ("accel_steps_s2", Cmd.ACCEL, accel_steps_s2),
        ("upper_speed_steps_s", Cmd.UPPER_SPEED, upper_speed_steps_s),
    ):
        for axis, value in (given or {}).items():
            if (
                not isinstance(axis, Axis)
                or isinstance(value, bool)
                or not (isinstance(value, int) and value > 0)
            ):
                raise ValueError(f"{what}: expected {{Axis: integer > 0}}, got {axis!r}: {value!r}")
            settings.append((cmd, axis, value))
    return settings


def init_unit(
    link: PtuLink, mode: str, settings: list[Setting], on_halt: Callable[[], None]
) -> UnitConfig:
    """Bring the unit on ``link`` to a known state, taking it as it is, and read it back.

    Echo and verbose (the factory defaults) off, tolerating the echo of these first commands
    and any banner still arriving; halt and wait for rest (``on_halt`` runs once the halt is
    acknowledged); limits enforced, immediate execution. Then the whole configuration is read
    (:func:`read_axes`); the lower speed bound is lowered to 0 where the unit allows it (a
    refusal is kept: the driver then never sends a speed under it); ``settings`` are checked
    against the bounds read and sent, and read back (a value the unit did not take is an
    error naming it); the control mode for ``mode`` (``"velocity"`` or ``"position"``) and
    the version last.
    """
    link.quiet(link.quiet_s(), 2.0, notices=False)
    link.exchange_retry([(Cmd.ECHO_OFF, None, None)], tolerant=True)
    link.exchange_retry([(Cmd.TERSE, None, None)], tolerant=True)
    link.exchange_retry([(Cmd.HALT, None, None)])
    on_halt()
    link.exchange_retry([(Cmd.AWAIT, None, None)], extra_timeout_s=_SETTLE_MAX_S + 0.2)
    link.exchange_retry([(Cmd.LIMITS_ENABLE, None, None), (Cmd.IMMEDIATE, None, None)])
    before = read_axes(link)
    asked: list[Setting] = [(Cmd.LOWER_SPEED, a, 0) for a in AXES if before[a].lower_speed > 0]
    for _, axis, _ in asked:
        _try_lower_bound(link, axis, before[axis].lower_speed)
    lowered = read_axes(link) if asked else before
    for cmd, axis, value in settings:
        _check_setting(link.name, cmd, axis, value, lowered[axis])
    if settings:
        # absolute settings: retrying one is safe
        link.exchange_retry([(c, a, v) for c, a, v in settings])
    asked += settings
    after = read_axes(link) if settings else lowered
    changes = [_change(c, a, v, before[a], after[a]) for c, a, v in asked]
    for ch, (cmd, _, _) in zip(changes, asked, strict=True):
        if ch.after != ch.asked and cmd is not Cmd.LOWER_SPEED:
            raise PtuProtocolError(f"{link.name}: set {ch.setting}{ch.asked}, read back {ch.after}")
    control = Cmd.CONTROL_VELOCITY if mode == "velocity" else Cmd.CONTROL_INDEPENDENT
    link.exchange_retry([(control, None, None)])
    info = after
    if mode == "position":
        r3, _ = link.query([(Cmd.SPEED, Axis.PAN), (Cmd.SPEED, Axis.TILT)])
        info = {
            a: replace(info[a], move_speed=reply_int(r3[i], "PS/TS")) for i, a in enumerate(AXES)
        }
    rv, _ = link.query([(Cmd.VERSION, None)])
    return UnitConfig(info, str(rv[0].message), tuple(c for c in changes if c.before != c.asked))


_VALUE = {
    Cmd.ACCEL: "accel",
    Cmd.UPPER_SPEED: "upper_speed",
    Cmd.LOWER_SPEED: "lower_speed",
}


def _change(cmd: Cmd, axis: Axis, value: int, before: AxisInfo, after: AxisInfo) -> Change:
    field = _VALUE[cmd]
    return Change(cmd.spelled(axis), getattr(before, field), value, getattr(after, field))


def _try_lower_bound(link: PtuLink, axis: Axis, lower: int) -> None:
    """``PL0`` / ``TL0``; refused with the unit's floor (``! Motor speed cannot be less than
    10 pos/sec``), the floor itself when it is under the bound ``lower`` in force. A refusal
    is logged and the bound kept; anything else is raised."""
    value = 0
    for _ in range(2):
        try:
            link.exchange_retry([(Cmd.LOWER_SPEED, axis, value)])
            return
        except PtuProtocolError as e:
            if e.reply is None or isinstance(e, PtuLimitError):
                raise
            log.info("%s: the unit refused %sL%d: %s", link.name, axis.value, value, e)
            floor = e.reply.value
            if not (isinstance(floor, int) and value < floor < lower):
                return
            value = floor


def _check_setting(name: str, cmd: Cmd, axis: Axis, value: int, info: AxisInfo) -> None:
    """A setting the laws need, against what the unit says it accepts: an upper speed bound
    not under the lower one (which could not be lowered), an acceleration > 0."""
    what = cmd.spelled(axis) + str(value)
    if cmd is Cmd.UPPER_SPEED and value < max(1, info.lower_speed):
        raise PtuProtocolError(
            f"{name}: the plant's speed bound {what!r} is under the unit's lower speed bound "
            f"{info.lower_speed} steps/s, which it would not lower"
        )
    if cmd is Cmd.ACCEL and value < 1:
        raise PtuProtocolError(f"{name}: expected an acceleration >= 1, got {what!r}")


def read_axes(link: PtuLink) -> dict[Axis, AxisInfo]:
    """Both axes' configuration as the unit reports it: resolution, position limits, upper
    and lower speed bounds, base speed, acceleration (the step modes are not read: the
    manual's command set has no query of them on every firmware)."""
    per_axis = (
        Cmd.RESOLUTION,
        Cmd.MIN_POSITION,
        Cmd.MAX_POSITION,
        Cmd.UPPER_SPEED,
        Cmd.LOWER_SPEED,
        Cmd.BASE_SPEED,
        Cmd.ACCEL,
    )
    out = {}
    for a in AXES:  # one batch per axis: 7 short replies, well within a frame's line time
        try:
            r, _ = link.query([(c, a) for c in per_axis], tries=1)
        except (PtuTimeout, PtuProtocolError) as e:
            if isinstance(e, PtuProtocolError) and e.reply is not None:
                raise
            # a line that loses or delays replies fails a batch of seven often: one by one,
            # each with its own tries
            r = [link.query([(c, a)], tries=_SINGLE_TRIES)[0][0] for c in per_axis]
        out[a] = _axis_info(link.name, a, r)
    return out


def _axis_info(name: str, axis: Axis, r: list[Reply]) -> AxisInfo:
    """Axis ``axis``'s record from the replies to its :func:`read_axes` queries."""
    res = r[0].value
    if isinstance(res, str) or res is None:
        raise PtuProtocolError(
            f"{name}: {axis.value}R: expected a resolution (a number), got {r[0].message!r}"
        )
    p = axis.value
    return AxisInfo(
        Resolution(float(res)),
        lo=reply_int(r[1], p + "N"),
        hi=reply_int(r[2], p + "X"),
        upper_speed=reply_int(r[3], p + "U"),
        lower_speed=reply_int(r[4], p + "L"),
        base_speed=reply_int(r[5], p + "B"),
        accel=max(1, reply_int(r[6], p + "A")),
    )
