"""How one emulated PTU-D46 differs from another: the profiles of real units and firmware.

A driver written against one emulator learns that emulator, not the unit: the manual's own
example unit refuses any speed below its lower speed bound (31 pos/s from the factory), and
firmware versions differ in how they echo, what their banner ends with, what ``R`` replies,
what their verbose sentences say and what a move beyond a limit does. A :class:`Profile`
names each of these choices once, so the driver can be tested against every unit it may meet
(``oculomotor emulate-ptu --profile NAME``, ``ptuemu://NAME?profile=NAME``,
``Emulator(profile=...)``). The emulator's parts read their choice from it: the axes the
ramps and the floor, the command set the texts and the limit behaviour, the unit the echo
and the banner.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field

from oculomotor.errors import ConfigError
from oculomotor.hw.emu.axes import Factory


class Echo(enum.Enum):
    """When the unit echoes what it reads (echo on): each byte as it arrives, or the whole
    command (and its delimiter) once the delimiter arrives."""

    PER_BYTE = "per-byte"
    AFTER_COMMAND = "after-command"


class ResetReply(enum.Enum):
    """``R``: a bare ``*`` once the homing cycle ends, or ``!T!T!P!P*`` at once (each limit
    the homing will touch, then the acknowledgement, in one line)."""

    AT_END = "at-end"
    NOTICES = "notices"


class LimitBehaviour(enum.Enum):
    """At a position limit: a move beyond it is refused (``! Maximum allowable ...``) and a
    velocity-mode stop at it says ``!P`` / ``!T``; or the move is clamped to the limit and the
    stop is silent."""

    REFUSE = "refuse"
    CLAMP = "clamp"


# The verbose form of each axis query, by firmware ({name}: "Pan" / "Tilt"; {value}: the terse
# answer). "v2" is the manual's; "v1" an older firmware's: the number first, after a colon or
# an equals sign, followed by a full stop or by another number.
VERBOSE_TEXTS: dict[str, dict[str, str]] = {
    "v2": {
        "POSITION": "Current {name} position is {value}",
        "SPEED": "Target {name} speed is {value} positions/sec",
        "ACCEL": "{name} acceleration is {value} positions/sec^2",
        "BASE_SPEED": "{name} base speed is {value} positions/sec",
        "UPPER_SPEED": "Maximum {name} speed is {value} positions/sec",
        "LOWER_SPEED": "Minimum {name} speed is {value} positions/sec",
        "MIN_POSITION": "Minimum {name} position is {value}",
        "MAX_POSITION": "Maximum {name} position is {value}",
        "RESOLUTION": "{name} resolution is {value} seconds arc per position",
        "CURRENT_SPEED": "Current {name} speed is {value} positions/sec",
    },
    "v1": {
        "POSITION": "{name} position: {value}",
        "SPEED": "{value} pos/sec is the {name} target speed",
        "ACCEL": "{name} accel = {value} (pos/sec/sec)",
        "BASE_SPEED": "{name} base speed: {value}.",
        "UPPER_SPEED": "{name} upper speed limit is {value} pos/sec (1 to 10000)",
        "LOWER_SPEED": "{name} lower speed limit is {value} pos/sec (0 to 10000)",
        "MIN_POSITION": "{name} minimum position: {value}",
        "MAX_POSITION": "{name} maximum position: {value}",
        "RESOLUTION": "{value} seconds arc per {name} position",
        "CURRENT_SPEED": "{name} current speed: {value} pos/sec",
    },
}


@dataclass(frozen=True)
class Profile:
    """One kind of unit: its factory settings and the firmware's ways.

    ``lower_floor`` is the least lower speed bound ``PL``/``TL`` accepts (a request below it
    is refused with ``! Motor speed cannot be less than {floor} pos/sec``); ``ramps`` False
    makes velocity-mode speed changes and halts instant (position moves keep their
    trapezoid); ``banner_prompt`` ends the banner with a ``*`` line; ``verbose`` picks a
    :data:`VERBOSE_TEXTS` table; ``position_error`` is the text of a bad argument to a
    position command (the manual's firmware says ``! Illegal argument``, an older one names
    the position).
    """

    name: str
    description: str
    factory: Factory = field(default_factory=Factory)
    lower_floor: int = 0
    ramps: bool = True
    echo: Echo = Echo.PER_BYTE
    banner_prompt: bool = False
    reset_reply: ResetReply = ResetReply.AT_END
    verbose: str = "v2"
    position_error: str = "! Illegal argument"
    limits: LimitBehaviour = LimitBehaviour.REFUSE

    def __post_init__(self) -> None:
        if self.verbose not in VERBOSE_TEXTS:
            raise ConfigError(
                f"profile {self.name!r}: expected verbose in {sorted(VERBOSE_TEXTS)}, "
                f"got {self.verbose!r}",
                key="verbose",
            )
        f = self.factory
        if not (0 <= self.lower_floor <= f.lower <= f.upper):
            raise ConfigError(
                f"profile {self.name!r}: expected 0 <= lower_floor <= factory lower <= factory "
                f"upper, got {self.lower_floor}, {f.lower}, {f.upper}",
                key="lower_floor",
            )

    def replace(self, **changes: object) -> Profile:
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


MANUAL = Profile("manual", "the manual's unit as this project first emulated it (no lower bound)")

PROFILES: dict[str, Profile] = {
    p.name: p
    for p in (
        MANUAL,
        Profile(
            "factory-d46",
            "a PTU-D46 as shipped: lower speed bound 31 that cannot be lowered, instant speed "
            "changes, echo after the command, banner ending with a '*' prompt",
            factory=dataclasses.replace(Factory(), lower=31),
            lower_floor=31,
            ramps=False,
            echo=Echo.AFTER_COMMAND,
            banner_prompt=True,
        ),
        Profile(
            "old-firmware",
            "an older firmware: lower bound 31 that can be lowered, 'R' replying '!T!T!P!P*' at "
            "once, other verbose texts, an error naming the position that is no limit error, "
            "moves clamped silently at a limit",
            factory=dataclasses.replace(Factory(), lower=31),
            lower_floor=0,
            echo=Echo.AFTER_COMMAND,
            reset_reply=ResetReply.NOTICES,
            verbose="v1",
            position_error="! Illegal position argument",
            limits=LimitBehaviour.CLAMP,
        ),
    )
}


def profile_named(name: str) -> Profile:
    """The profile ``name``; ConfigError naming the known ones otherwise."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ConfigError(
            f"expected an emulator profile in {sorted(PROFILES)}, got {name!r}", key="profile"
        ) from None
