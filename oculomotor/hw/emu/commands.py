"""The command set of the emulated unit: a command's text in, the unit changed and its reply out.

:class:`CommandSet` parses a token (``PP100``, ``TS?`` is ``TS``, ``A``), runs it on the
:class:`~oculomotor.hw.emu.axes.Axes` and the unit's :class:`Modes`, and hands the reply to the
unit (which sends it through the faults in force). The reply texts are tables
(:data:`VERBOSE_QUERIES`, and the ``!`` texts in the checks), and the unit commands a table of
handlers: what a profile of another unit's firmware would change (its verbose texts, its ``R``
reply, silent clamping at a limit) has one place each. Kept apart from the unit's clock and
wire, which say when bytes move, not what they mean."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from oculomotor.hw.d46 import AXIS_COMMANDS, UNIT_COMMANDS, Axis, Cmd, parse_number
from oculomotor.hw.emu.axes import Axes, EmuAxis, Factory
from oculomotor.hw.emu.profile import MANUAL, VERBOSE_TEXTS, LimitBehaviour, Profile, ResetReply

VERSION = "Pan-Tilt Controller v2.14.0(C3/E), (C)1988-2024 Directed Perception (emulated)"
HARDWARE_MAX_SPEED = 10_000  # steps/s: the largest upper speed bound PU accepts

# The verbose form of each axis query of the manual's firmware (a profile may pick another's).
VERBOSE_QUERIES = {Cmd[k]: v for k, v in VERBOSE_TEXTS["v2"].items()}


@dataclass
class Modes:
    """The unit's modes: echo, verbose replies, velocity control, slaved moves (``S``, run
    by ``A``), position limits. A power-up restores them (echo and verbose from the factory)."""

    echo: bool = True
    verbose: bool = True
    velocity: bool = False
    slaved: bool = False
    limits: bool = True


class CommandSet:
    """Runs commands on ``axes``. ``reply(text, t)`` sends a reply at ``t``; ``hold(t)``
    keeps the unit from reading further commands before ``t`` (``A``, ``R``)."""

    def __init__(
        self,
        axes: Axes,
        reply: Callable[[str, float], None],
        hold: Callable[[float], None],
        profile: Profile = MANUAL,
    ):
        self.axes = axes
        self.profile = profile
        self._texts = {Cmd[k]: v for k, v in VERBOSE_TEXTS[profile.verbose].items()}
        self._reply = reply
        self._hold = hold
        self.modes = Modes()
        self._unit: dict[Cmd, Callable[[Cmd, float], str | None]] = {
            Cmd.LIMITS: self._limits,
            Cmd.LIMITS_ENABLE: self._limits,
            Cmd.LIMITS_DISABLE: self._limits,
            Cmd.IMMEDIATE: self._immediate,
            Cmd.SLAVED: self._immediate,
            Cmd.AWAIT: self._await,
            Cmd.HALT: self._halt_all,
            Cmd.RESET: self._reset,
            Cmd.CONTROL_INDEPENDENT: self._control,
            Cmd.CONTROL_VELOCITY: self._control,
            Cmd.ECHO_ON: self._format,
            Cmd.ECHO_OFF: self._format,
            Cmd.TERSE: self._format,
            Cmd.VERBOSE: self._format,
            Cmd.VERSION: lambda cmd, t: f"* {VERSION}",
        }

    def power_up(self, f: Factory) -> None:
        """The modes a power-up leaves: echo and verbose from the factory, the others off
        (limits on)."""
        self.modes = dataclasses.replace(Modes(), echo=f.echo, verbose=f.verbose)

    def run(self, token: str, t: float) -> None:
        """Run the command ``token`` read at ``t`` and reply."""
        tok = token.upper()
        if tok[0] in "PT" and len(tok) >= 2 and tok[1] in AXIS_COMMANDS:
            ax = self.axes[Axis(tok[0])]
            cmd = AXIS_COMMANDS[tok[1]]
            rest = tok[2:]
            if rest == "":
                value = None
            else:
                n = parse_number(rest)
                if not isinstance(n, int):
                    bad_position = cmd in (Cmd.POSITION, Cmd.OFFSET)
                    self._reply(
                        self.profile.position_error if bad_position else "! Illegal argument", t
                    )
                    return
                value = n
            self._reply(self._axis_command(ax, cmd, value, t), t)
            return
        if tok in ("HP", "HT"):
            self.axes.halt(self.axes[Axis(tok[1])], t, self.modes.velocity)
            self._reply("*", t)
            return
        ucmd = UNIT_COMMANDS.get(tok)
        handler = None if ucmd is None else self._unit.get(ucmd)
        if ucmd is None or handler is None:
            self._reply("! Illegal Command", t)
            return
        text = handler(ucmd, t)
        if text is not None:
            self._reply(text, t)

    def _value(self, terse: object, sentence: str) -> str:
        """A query's reply: the terse value, or the sentence when verbose."""
        return f"* {terse}" if not self.modes.verbose else f"* {sentence}"

    def _move(self, ax: EmuAxis, target: int, t: float) -> None:
        self.axes.move(ax, target, t, self.modes.velocity)

    # ------------------------------------------------------------ axis commands
    def _axis_command(self, ax: EmuAxis, cmd: Cmd, value: int | None, t: float) -> str:
        """An axis command: a query (no value), a move, or a setting."""
        if value is None:
            return self._axis_query(ax, cmd, t)
        if cmd in (Cmd.POSITION, Cmd.OFFSET):
            return self._position(ax, cmd, value, t)
        if cmd is Cmd.SPEED:
            return self._axis_speed(ax, value, t)
        return self._setting(ax, cmd, value)

    def _position(self, ax: EmuAxis, cmd: Cmd, value: int, t: float) -> str:
        """``PP``/``PO`` (and tilt): a move to ``value`` or by ``value`` (from the slaved
        target, else from where the axis is going), refused beyond a limit when limits are
        on; in slaved mode only the target is kept."""
        name = ax.axis.label
        if cmd is Cmd.POSITION:
            target = value
        else:
            target = (ax.slaved_target if ax.slaved_target is not None else ax.target()) + value
        if self.modes.limits and self.profile.limits is LimitBehaviour.CLAMP:
            target = max(ax.lo, min(ax.hi, target))  # silently, as an older firmware does
        if self.modes.limits and target > ax.hi:
            return f"! Maximum allowable {name} position is {ax.hi}"
        if self.modes.limits and target < ax.lo:
            return f"! Minimum allowable {name} position is {ax.lo}"
        if self.modes.slaved:
            ax.slaved_target = target
        else:
            self._move(ax, target, t)
        return "*"

    def _setting(self, ax: EmuAxis, cmd: Cmd, value: int) -> str:
        """Acceleration, base speed, upper and lower speed bounds, each checked."""
        name = ax.axis.label
        if cmd is Cmd.ACCEL:
            if value < 1:
                return "! Illegal argument"
            ax.accel = value
            return "*"
        if cmd is Cmd.BASE_SPEED:
            if value > ax.upper:
                return f"! Maximum allowable {name} base speed is {ax.upper}"
            ax.base = value
            return "*"
        if cmd is Cmd.UPPER_SPEED:
            if value > HARDWARE_MAX_SPEED:
                return f"! Maximum allowable {name} speed bound is {HARDWARE_MAX_SPEED}"
            if value < ax.lower or value < 1:
                return "! Illegal argument"
            ax.upper = value
            return "*"
        if cmd is Cmd.LOWER_SPEED:
            if value < self.profile.lower_floor:
                return self._too_slow(self.profile.lower_floor)
            if value > ax.upper:
                return "! Illegal argument"
            ax.lower = value
            return "*"
        return "! Illegal argument"  # a query-only command given a value

    def _axis_speed(self, ax: EmuAxis, value: int, t: float) -> str:
        """``PS``/``TS`` with a value: the velocity (velocity mode) or the move speed."""
        name = ax.axis.label
        m = ax.motion
        if self.modes.velocity:
            if abs(value) > ax.upper:
                return f"! Maximum allowable {name} speed is {ax.upper}"
            if 0 < abs(value) < ax.lower:
                return self._too_slow(ax.lower)
            ax.vel_cmd = value
            self.axes.velocity(ax, t, value)
            return "*"
        if value < 0:
            return "! Illegal argument"
        if value > ax.upper:
            return f"! Maximum allowable {name} speed is {ax.upper}"
        if value < ax.lower:
            return f"! Minimum allowable {name} speed is {ax.lower}"
        ax.move_speed = value
        m.advance(t)
        if m.end_position is not None:  # a move under way takes the new speed
            self._move(ax, round(m.end_position), t)
        return "*"

    @staticmethod
    def _too_slow(bound: int) -> str:
        """The manual's refusal of a speed (or a lower bound) under the unit's floor."""
        return f"! Motor speed cannot be less than {bound} pos/sec"

    def _axis_query(self, ax: EmuAxis, cmd: Cmd, t: float) -> str:
        """An axis query's reply, terse or verbose (the profile's texts)."""
        p, v = ax.motion.at(t)
        values: dict[Cmd, object] = {
            Cmd.POSITION: round(p),
            Cmd.SPEED: ax.vel_cmd if self.modes.velocity else ax.move_speed,
            Cmd.ACCEL: ax.accel,
            Cmd.BASE_SPEED: ax.base,
            Cmd.UPPER_SPEED: ax.upper,
            Cmd.LOWER_SPEED: ax.lower,
            Cmd.MIN_POSITION: ax.lo,
            Cmd.MAX_POSITION: ax.hi,
            Cmd.RESOLUTION: ax.arcsec,
            Cmd.CURRENT_SPEED: round(v),
        }
        if cmd not in values:
            return "! Illegal argument"  # OFFSET has no query form
        value = values[cmd]
        return self._value(value, self._texts[cmd].format(name=ax.axis.label, value=value))

    # ------------------------------------------------------------ unit commands
    def _limits(self, cmd: Cmd, t: float) -> str:
        """``L`` (query), ``LE``/``LD``: position limits."""
        if cmd is Cmd.LIMITS:
            on = "ENABLED" if self.modes.limits else "DISABLED"
            return self._value("LE" if self.modes.limits else "LD", f"Limit bounds are {on}")
        self.modes.limits = cmd is Cmd.LIMITS_ENABLE
        self.axes.enforce_limits(self.modes.limits, t)
        return "*"

    def _immediate(self, cmd: Cmd, t: float) -> str:
        """``I``: moves run as commanded (slaved targets dropped); ``S``: moves wait for ``A``."""
        if cmd is Cmd.SLAVED:
            self.modes.slaved = True
            return "*"
        self.modes.slaved = False
        for ax in self.axes:
            ax.slaved_target = None
        return "*"

    def _await(self, cmd: Cmd, t: float) -> None:
        """``A``: run the slaved targets, then reply when both axes are at rest (the unit
        reads nothing before)."""
        for ax in self.axes:
            if ax.slaved_target is not None:
                self._move(ax, ax.slaved_target, t)
                ax.slaved_target = None
        end = self.axes.settled(t)
        self._hold(end)
        self._reply("*", end)

    def _halt_all(self, cmd: Cmd, t: float) -> str:
        """``H``: both axes halt."""
        for ax in self.axes:
            self.axes.halt(ax, t, self.modes.velocity)
        return "*"

    def _reset(self, cmd: Cmd, t: float) -> None:
        """``R``: the homing cycle; the reply when it ends, or (an older firmware) the limits
        it will touch and ``*`` at once (the unit reads nothing before it ends, either way)."""
        end = self.axes.start_homing(t)
        self._hold(end)
        if self.profile.reset_reply is ResetReply.NOTICES:
            self._reply("!T!T!P!P*", t)
        else:
            self._reply("*", end)

    def _control(self, cmd: Cmd, t: float) -> str:
        """``CI``/``CV``: position or velocity control; a change halts both axes."""
        want = cmd is Cmd.CONTROL_VELOCITY
        if want != self.modes.velocity:
            for ax in self.axes:
                self.axes.halt(ax, t, self.modes.velocity)
            self.modes.velocity = want
        return "*"

    def _format(self, cmd: Cmd, t: float) -> str:
        """``EE``/``ED``: echo on or off; ``FT``/``FV``: terse or verbose replies."""
        if cmd in (Cmd.ECHO_ON, Cmd.ECHO_OFF):
            self.modes.echo = cmd is Cmd.ECHO_ON
        else:
            self.modes.verbose = cmd is Cmd.VERBOSE
        return "*"
