"""What a PTU-D46 is set to and read back at init: the settings asked for, the init sequence,
and :class:`AxisInfo`, the record of each axis the rest of the driver works from.

The init is one function of a :class:`~oculomotor.hw.link.PtuLink`, run at the first connect
and again after every fault (a power-cycled unit is back to echo on and verbose), so the
order of its commands, and what it reads, is stated here once.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from oculomotor.errors import PtuProtocolError
from oculomotor.hw.d46 import Axis, Cmd, Reply, Resolution
from oculomotor.hw.faults import reply_int
from oculomotor.hw.link import PtuLink

AXES = (Axis.PAN, Axis.TILT)
Setting = tuple[Cmd, Axis, int]  # an absolute setting sent at every init: command, axis, value
_SETTLE_MAX_S = 5.0  # the longest the first halt may take to come to rest (speeds unknown)


@dataclass(frozen=True)
class AxisInfo:
    """What init read back of one axis."""

    resolution: Resolution
    lo: int
    hi: int
    upper_speed: int
    accel: int
    move_speed: int = 0


@dataclass(frozen=True)
class UnitConfig:
    """What init read back of the unit: each axis's :class:`AxisInfo` and the version."""

    info: dict[Axis, AxisInfo]
    version: str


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
    """Bring the unit on ``link`` to a known state and read it back.

    Echo and verbose (the factory defaults) off, tolerating the echo of these first commands
    and any banner still arriving; halt and wait for rest (``on_halt`` runs once the halt is
    acknowledged); limits enforced, immediate execution; ``settings``; then the resolutions,
    limits, speed bounds and accelerations read back; the control mode for ``mode``
    (``"velocity"`` or ``"position"``); the move speeds (position mode) and the version.
    """
    link.quiet(link.quiet_s(), 2.0, notices=False)
    link.exchange_retry([(Cmd.ECHO_OFF, None, None)], tolerant=True)
    link.exchange_retry([(Cmd.TERSE, None, None)], tolerant=True)
    link.exchange_retry([(Cmd.HALT, None, None)])
    on_halt()
    link.exchange_retry([(Cmd.AWAIT, None, None)], extra_timeout_s=_SETTLE_MAX_S + 0.2)
    link.exchange_retry([(Cmd.LIMITS_ENABLE, None, None), (Cmd.IMMEDIATE, None, None)])
    if settings:
        # absolute settings: retrying one is safe
        link.exchange_retry([(c, a, v) for c, a, v in settings])
    return _read_config(link, mode)


def _read_config(link: PtuLink, mode: str) -> UnitConfig:
    r, _ = link.query(
        [
            (Cmd.RESOLUTION, Axis.PAN),
            (Cmd.RESOLUTION, Axis.TILT),
            (Cmd.MIN_POSITION, Axis.PAN),
            (Cmd.MAX_POSITION, Axis.PAN),
            (Cmd.MIN_POSITION, Axis.TILT),
            (Cmd.MAX_POSITION, Axis.TILT),
        ]
    )
    r2, _ = link.query(
        [
            (Cmd.UPPER_SPEED, Axis.PAN),
            (Cmd.UPPER_SPEED, Axis.TILT),
            (Cmd.ACCEL, Axis.PAN),
            (Cmd.ACCEL, Axis.TILT),
        ]
    )
    control = Cmd.CONTROL_VELOCITY if mode == "velocity" else Cmd.CONTROL_INDEPENDENT
    link.exchange_retry([(control, None, None)])
    speeds = [0, 0]
    if mode == "position":
        r3, _ = link.query([(Cmd.SPEED, Axis.PAN), (Cmd.SPEED, Axis.TILT)])
        speeds = [reply_int(x, "PS/TS") for x in r3]
    rv, _ = link.query([(Cmd.VERSION, None)])
    info = {a: _axis_info(link.name, r, r2, i, speeds[i]) for i, a in enumerate(AXES)}
    return UnitConfig(info, str(rv[0].message))


def _axis_info(name: str, r: list[Reply], r2: list[Reply], i: int, speed: int) -> AxisInfo:
    """Axis ``i``'s record from the replies to the resolution and limit queries (``r``) and
    the speed bound and acceleration queries (``r2``)."""
    res = r[i].value
    if isinstance(res, str) or res is None:
        raise PtuProtocolError(f"{name}: resolution: expected a number, got {r[i].message!r}")
    return AxisInfo(
        Resolution(float(res)),
        reply_int(r[2 + 2 * i], "min"),
        reply_int(r[3 + 2 * i], "max"),
        reply_int(r2[i], "PU/TU"),
        max(1, reply_int(r2[2 + i], "PA/TA")),
        speed,
    )
