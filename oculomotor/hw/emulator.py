"""An emulated PTU-D46-17.5: the protocol, the motion, the wire timing and injectable faults.

:class:`Emulator` is one unit. It is transport-free: :meth:`Emulator.receive` takes the bytes a
client wrote, :meth:`Emulator.take` gives the bytes the unit has put on the wire by now. Time is
the emulator's own monotonic clock (``time_scale`` emulated seconds per real second; 1 by
default): a received byte arrives ``10 / baud`` s after the previous one, a command runs when its
delimiter arrives, each reply byte leaves ``10 / baud`` s after the previous one. The motion is
:class:`oculomotor.hw.d46.AxisMotion`, integrated exactly, so a client can predict it.

Two ways to reach it: :func:`serve_pty` (a pseudo-terminal served by a background thread) and the
``ptuemu://NAME?baud=..&banner=..&time_scale=..`` pyserial handler (:mod:`.protocol_ptuemu`),
whose emulators are kept in a registry (:func:`emulator_for`) so tests can inspect them and
inject faults.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import select
import threading
import time
import tty
from collections import deque
from dataclasses import dataclass

from oculomotor.hw.d46 import (
    AXIS_COMMANDS,
    BITS_PER_CHAR,
    UNIT_COMMANDS,
    Axis,
    AxisMotion,
    Cmd,
    parse_number,
    plan_move,
)

VERSION = "Pan-Tilt Controller v2.14.0(C3/E), (C)1988-2024 Directed Perception (emulated)"
BANNER = VERSION + "\r\nInitializing...\r\n"
HARDWARE_MAX_SPEED = 10_000  # steps/s: the largest upper speed bound PU accepts
GARBAGE = b"\x00\xfe#@%\x7f~\xff\r\n"


@dataclass(frozen=True)
class Factory:
    """The unit's factory settings (what a power cycle restores)."""

    speed: int = 1000  # desired speed for position moves (steps/s)
    accel: int = 2000  # steps/s^2
    base: int = 0  # start-up speed (stored, not modelled)
    upper: int = 2902  # upper speed bound
    lower: int = 0  # lower speed bound
    echo: bool = True
    verbose: bool = True


@dataclass
class LogEntry:
    """One command the unit read: its emulated time, its text, whether it ran."""

    t: float
    text: str
    executed: bool


@dataclass
class Faults:
    """The faults in force (tests switch them at run time).

    ``no_reply``: commands are swallowed (logged, not run, no reply); ``partial``: each reply is
    cut to its first half, no line end; ``garbage``: each reply is replaced by garbage bytes;
    ``reply_delay_s``: each reply leaves this much later.
    """

    no_reply: bool = False
    partial: bool = False
    garbage: bool = False
    reply_delay_s: float = 0.0


class _Axis:
    def __init__(self, axis: Axis, lo: int, hi: int, arcsec: float, factory: Factory):
        self.axis = axis
        self.lo, self.hi, self.arcsec = lo, hi, arcsec
        self.motion = AxisMotion(lo=lo, hi=hi)
        self.factory(factory)

    def factory(self, f: Factory) -> None:
        self.move_speed = f.speed
        self.vel_cmd = 0
        self.accel = f.accel
        self.base = f.base
        self.upper = f.upper
        self.lower = f.lower
        self.slaved_target: int | None = None

    def target(self) -> int:
        m = self.motion
        if m.end_position is not None:
            return round(m.end_position)
        return round(m.position)


class Emulator:
    """One emulated PTU-D46 (thread-safe).

    Parameters: ``baud`` (wire timing), ``banner`` (a start-up banner at power-up),
    ``time_scale`` (emulated seconds per real second), the axis ranges (steps) and resolution
    (arc-seconds per step), ``factory`` settings, ``home_on_start`` (run the homing cycle at
    power-up; off by default so a fresh emulator answers at once).
    """

    def __init__(
        self,
        *,
        baud: float = 9600,
        banner: bool = False,
        time_scale: float = 1.0,
        pan_range: tuple[int, int] = (-3090, 3090),
        tilt_range: tuple[int, int] = (-907, 604),
        arcsec_per_step: float = 185.1428,
        factory: Factory | None = None,
        home_on_start: bool = False,
        name: str = "",
    ):
        if not (baud > 0 and time_scale > 0):
            raise ValueError(f"expected baud > 0 and time_scale > 0, got {baud}, {time_scale}")
        self.name = name
        self.baud = float(baud)
        self.banner = banner
        self.time_scale = float(time_scale)
        self.factory_settings = factory or Factory()
        self._cond = threading.Condition(threading.RLock())
        self._t0 = time.monotonic()
        self.axes = {
            Axis.PAN: _Axis(Axis.PAN, *pan_range, arcsec_per_step, self.factory_settings),
            Axis.TILT: _Axis(Axis.TILT, *tilt_range, arcsec_per_step, self.factory_settings),
        }
        self.faults = Faults()
        self.log: list[LogEntry] = []
        self.unplugged = False
        self.vanished = False  # the port itself is gone (in-process handler: I/O raises)
        self._in: deque[tuple[float, int]] = deque()
        self._out: deque[tuple[float, int]] = deque()
        self._in_free = -math.inf
        self._out_free = -math.inf
        self._token = bytearray()
        self._busy_until = -math.inf
        self._pending_replies: list[tuple[float, str]] = []  # (time, text) not yet due
        self._power_up(self.now(), home=home_on_start)

    # ------------------------------------------------------------ time
    @property
    def char_s(self) -> float:
        """Emulated seconds per character on the wire."""
        return BITS_PER_CHAR / self.baud

    def now(self) -> float:
        """The emulator's time (s)."""
        return (time.monotonic() - self._t0) * self.time_scale

    def to_emu(self, t_real: float) -> float:
        return (t_real - self._t0) * self.time_scale

    def to_real(self, t_emu: float) -> float:
        return self._t0 + t_emu / self.time_scale

    # ------------------------------------------------------------ transport side
    def receive(self, data: bytes, t_real: float | None = None) -> None:
        """Bytes a client wrote at ``t_real`` (monotonic; default now). Lost when unplugged."""
        with self._cond:
            t = self.now() if t_real is None else self.to_emu(t_real)
            if self.unplugged or self.vanished:
                return
            c = self.char_s
            for b in data:
                self._in_free = max(self._in_free, t) + c
                self._in.append((self._in_free, b))
            self._pump(self.now())
            self._cond.notify_all()

    def take(self, max_bytes: int | None = None) -> bytes:
        """The output bytes on the wire by now (at most ``max_bytes``)."""
        with self._cond:
            now = self.now()
            self._pump(now)
            out = bytearray()
            while (
                self._out and self._out[0][0] <= now and (max_bytes is None or len(out) < max_bytes)
            ):
                out.append(self._out.popleft()[1])
            return bytes(out)

    def in_waiting(self) -> int:
        with self._cond:
            now = self.now()
            self._pump(now)
            return sum(1 for t, _ in self._out if t <= now)

    def discard_ready(self) -> None:
        """Drop the output bytes already on the wire (a client's reset_input_buffer)."""
        with self._cond:
            now = self.now()
            self._pump(now)
            while self._out and self._out[0][0] <= now:
                self._out.popleft()

    def next_event_real(self) -> float:
        """The real (monotonic) time of the next output byte or queued input, or inf."""
        with self._cond:
            ts = []
            if self._out:
                ts.append(self._out[0][0])
            if self._in:
                ts.append(max(self._in[0][0], self._busy_until))
            if self._pending_replies:
                ts.append(min(t for t, _ in self._pending_replies))
            return self.to_real(min(ts)) if ts else math.inf

    def wait(self, timeout_s: float) -> None:
        """Sleep up to ``timeout_s`` real seconds or until a client writes."""
        with self._cond:
            self._cond.wait(max(0.0, timeout_s))

    # ------------------------------------------------------------ faults
    def unplug(self, vanish: bool = False) -> None:
        """Pull the cable: writes vanish, nothing comes back (the unit keeps moving).
        ``vanish`` also makes the in-process port's I/O (and opening it) raise, as a USB
        adapter that disappears does."""
        with self._cond:
            self.unplugged = True
            self.vanished = vanish
            self._in.clear()
            self._out.clear()
            self._pending_replies.clear()
            self._token.clear()
            self._cond.notify_all()

    def replug(self) -> None:
        with self._cond:
            self.unplugged = False
            self.vanished = False
            self._in_free = self._out_free = -math.inf
            self._cond.notify_all()

    def inject_notice(self, axis: Axis = Axis.PAN) -> None:
        """An unsolicited ``!P`` / ``!T`` now."""
        with self._cond:
            self._send(f"!{axis.value}\r\n", self.now())

    def emit_banner(self) -> None:
        with self._cond:
            self._send(BANNER, self.now())

    def power_cycle(self) -> None:
        """Power off and on: queues lost, factory settings (echo on, verbose), the banner if
        enabled, then the homing cycle (the unit answers again when it ends)."""
        with self._cond:
            t = self.now()
            for ax in self.axes.values():
                ax.motion.advance(t)
            self._in.clear()
            self._out.clear()
            self._pending_replies.clear()
            self._token.clear()
            self._in_free = self._out_free = -math.inf
            self._power_up(t, home=True)
            self._cond.notify_all()

    def homing_time_s(self) -> float:
        """How long the homing cycle of :meth:`power_cycle` / ``R`` takes from rest at 0."""
        m = [AxisMotion(), AxisMotion()]
        for mm, ax in zip(m, self.axes.values(), strict=True):
            mm.plan = self._homing_plan(ax, 0.0, 0.0)
        return max(sum(d for d, _ in mm.plan) for mm in m)

    # ------------------------------------------------------------ state (for tests)
    def position(self, axis: Axis) -> float:
        """The exact (unrounded) position of ``axis`` now (steps)."""
        with self._cond:
            now = self.now()
            self._pump(now)
            return self.axes[axis].motion.at(now)[0]

    def velocity(self, axis: Axis) -> float:
        with self._cond:
            now = self.now()
            self._pump(now)
            return self.axes[axis].motion.at(now)[1]

    def commands(self, executed_only: bool = False) -> list[str]:
        with self._cond:
            return [e.text for e in self.log if e.executed or not executed_only]

    @property
    def echo(self) -> bool:
        return self._echo

    @property
    def verbose(self) -> bool:
        return self._verbose

    @property
    def velocity_mode(self) -> bool:
        return self._velocity_mode

    # ------------------------------------------------------------ internals
    def _power_up(self, t: float, home: bool) -> None:
        f = self.factory_settings
        self._echo, self._verbose = f.echo, f.verbose
        self._velocity_mode = False
        self._slaved = False
        self._limits = True
        for ax in self.axes.values():
            ax.factory(f)
            ax.motion.enforce = True
        if self.banner:
            self._send(BANNER, t)
        if home:
            self._start_homing(t)

    def _homing_plan(self, ax: _Axis, p: float, v: float) -> list[tuple[float, float]]:
        speed, accel = ax.upper, ax.accel
        plan = plan_move(p, v, ax.hi, speed, accel)
        plan += plan_move(ax.hi, 0.0, ax.lo, speed, accel)
        plan += plan_move(ax.lo, 0.0, 0.0, speed, accel)
        return plan

    def _start_homing(self, t: float) -> float:
        end = t
        for ax in self.axes.values():
            m = ax.motion
            m.advance(t)
            m.plan = self._homing_plan(ax, m.position, m.velocity)
            m.end_position = 0.0
            end = max(end, m.settle_time())
        self._busy_until = max(self._busy_until, end)
        return end

    def _advance(self, t: float) -> None:
        for ax in self.axes.values():
            hit = ax.motion.advance(t)
            if hit is not None:
                ax.vel_cmd = 0
                self._send(f"!{ax.axis.value}\r\n", hit)

    def _pump(self, now: float) -> None:
        """Run everything due by ``now``: arrived commands (in order, not before the unit is
        free), late replies, limit stops."""
        while self._in:
            arrival, b = self._in[0]
            t = max(arrival, self._busy_until)
            if t > now:
                break
            self._in.popleft()
            self._advance(t)
            self._byte(b, t)
        due = [r for r in self._pending_replies if r[0] <= now]
        if due:
            self._pending_replies = [r for r in self._pending_replies if r[0] > now]
            for t, text in sorted(due):
                self._send(text, t)
        self._advance(now)

    def _send(self, text: str | bytes, t: float) -> None:
        if self.unplugged:
            return
        data = text.encode("latin-1") if isinstance(text, str) else text
        c = self.char_s
        for b in data:
            self._out_free = max(self._out_free, t) + c
            self._out.append((self._out_free, b))

    def _byte(self, b: int, t: float) -> None:
        if self._echo:
            self._send(bytes([b]), t)
        if b in (0x20, 0x0D, 0x0A, 0x09):
            token = self._token.decode("latin-1").strip()
            self._token.clear()
            if token:
                self._command(token, t)
        else:
            self._token.append(b)
            if len(self._token) > 64:
                self._token.clear()
                self._reply("! Illegal Command", t)

    def _reply(self, text: str, t: float) -> None:
        f = self.faults
        data = text + "\r\n"
        if f.garbage:
            data = GARBAGE.decode("latin-1")
        elif f.partial:
            data = text[: max(1, len(text) // 2)]
        if f.reply_delay_s > 0:
            self._pending_replies.append((t + f.reply_delay_s, data))
        else:
            self._send(data, t)

    # ------------------------------------------------------------ the command set
    def _command(self, token: str, t: float) -> None:
        executed = not self.faults.no_reply
        self.log.append(LogEntry(t, token, executed))
        if not executed:
            return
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
                    self._reply("! Illegal argument", t)
                    return
                value = n
            self._reply(self._axis_command(ax, cmd, value, t), t)
            return
        if tok in ("HP", "HT"):
            ax = self.axes[Axis(tok[1])]
            self._halt(ax, t)
            self._reply("*", t)
            return
        ucmd = UNIT_COMMANDS.get(tok)
        if ucmd is None:
            self._reply("! Illegal Command", t)
            return
        text = self._unit_command(ucmd, t)
        if text is not None:
            self._reply(text, t)

    def _value(self, terse: object, sentence: str) -> str:
        return f"* {terse}" if not self._verbose else f"* {sentence}"

    def _halt(self, ax: _Axis, t: float) -> None:
        ax.motion.halt(t, ax.accel)
        ax.slaved_target = None
        if self._velocity_mode:
            ax.vel_cmd = 0

    def _move(self, ax: _Axis, target: int, t: float) -> None:
        speed = ax.move_speed if not self._velocity_mode else ax.upper
        ax.motion.command_position(t, target, speed, ax.accel)

    def _axis_command(self, ax: _Axis, cmd: Cmd, value: int | None, t: float) -> str:
        name = ax.axis.label
        if value is None:
            return self._axis_query(ax, cmd, t)
        if cmd in (Cmd.POSITION, Cmd.OFFSET):
            target = (
                value
                if cmd is Cmd.POSITION
                else ((ax.slaved_target if ax.slaved_target is not None else ax.target()) + value)
            )
            if self._limits and target > ax.hi:
                return f"! Maximum allowable {name} position is {ax.hi}"
            if self._limits and target < ax.lo:
                return f"! Minimum allowable {name} position is {ax.lo}"
            if self._slaved:
                ax.slaved_target = target
            else:
                self._move(ax, target, t)
            return "*"
        if cmd is Cmd.SPEED:
            return self._axis_speed(ax, value, t)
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
            if value > ax.upper:
                return "! Illegal argument"
            ax.lower = value
            return "*"
        return "! Illegal argument"  # a query-only command given a value

    def _axis_speed(self, ax: _Axis, value: int, t: float) -> str:
        """``PS``/``TS`` with a value: the velocity (velocity mode) or the move speed."""
        name = ax.axis.label
        m = ax.motion
        if self._velocity_mode:
            if abs(value) > ax.upper:
                return f"! Maximum allowable {name} speed is {ax.upper}"
            ax.vel_cmd = value
            m.command_velocity(t, float(value), ax.accel)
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

    def _axis_query(self, ax: _Axis, cmd: Cmd, t: float) -> str:
        name = ax.axis.label
        m = ax.motion
        p, v = m.at(t)
        if cmd is Cmd.POSITION:
            return self._value(round(p), f"Current {name} position is {round(p)}")
        if cmd is Cmd.SPEED:
            s = ax.vel_cmd if self._velocity_mode else ax.move_speed
            return self._value(s, f"Target {name} speed is {s} positions/sec")
        if cmd is Cmd.ACCEL:
            return self._value(ax.accel, f"{name} acceleration is {ax.accel} positions/sec^2")
        if cmd is Cmd.BASE_SPEED:
            return self._value(ax.base, f"{name} base speed is {ax.base} positions/sec")
        if cmd is Cmd.UPPER_SPEED:
            return self._value(ax.upper, f"Maximum {name} speed is {ax.upper} positions/sec")
        if cmd is Cmd.LOWER_SPEED:
            return self._value(ax.lower, f"Minimum {name} speed is {ax.lower} positions/sec")
        if cmd is Cmd.MIN_POSITION:
            return self._value(ax.lo, f"Minimum {name} position is {ax.lo}")
        if cmd is Cmd.MAX_POSITION:
            return self._value(ax.hi, f"Maximum {name} position is {ax.hi}")
        if cmd is Cmd.RESOLUTION:
            return self._value(
                ax.arcsec, f"{name} resolution is {ax.arcsec} seconds arc per position"
            )
        if cmd is Cmd.CURRENT_SPEED:
            return self._value(round(v), f"Current {name} speed is {round(v)} positions/sec")
        return "! Illegal argument"  # OFFSET has no query form

    def _unit_command(self, cmd: Cmd, t: float) -> str | None:
        if cmd is Cmd.LIMITS:
            on = "ENABLED" if self._limits else "DISABLED"
            return self._value("LE" if self._limits else "LD", f"Limit bounds are {on}")
        if cmd in (Cmd.LIMITS_ENABLE, Cmd.LIMITS_DISABLE):
            self._limits = cmd is Cmd.LIMITS_ENABLE
            for ax in self.axes.values():
                ax.motion.advance(t)
                ax.motion.enforce = self._limits
            return "*"
        if cmd is Cmd.IMMEDIATE:
            self._slaved = False
            for ax in self.axes.values():
                ax.slaved_target = None
            return "*"
        if cmd is Cmd.SLAVED:
            self._slaved = True
            return "*"
        if cmd is Cmd.AWAIT:
            for ax in self.axes.values():
                if ax.slaved_target is not None:
                    self._move(ax, ax.slaved_target, t)
                    ax.slaved_target = None
            end = t
            for ax in self.axes.values():
                s = ax.motion.settle_time()
                if math.isfinite(s):
                    end = max(end, s)
            self._busy_until = max(self._busy_until, end)
            self._reply("*", end)
            return None
        if cmd is Cmd.HALT:
            for ax in self.axes.values():
                self._halt(ax, t)
            return "*"
        if cmd is Cmd.RESET:
            end = self._start_homing(t)
            self._reply("*", end)
            return None
        if cmd in (Cmd.CONTROL_INDEPENDENT, Cmd.CONTROL_VELOCITY):
            want = cmd is Cmd.CONTROL_VELOCITY
            if want != self._velocity_mode:
                for ax in self.axes.values():
                    self._halt(ax, t)
                self._velocity_mode = want
            return "*"
        if cmd in (Cmd.ECHO_ON, Cmd.ECHO_OFF):
            self._echo = cmd is Cmd.ECHO_ON
            return "*"
        if cmd in (Cmd.TERSE, Cmd.VERBOSE):
            self._verbose = cmd is Cmd.VERBOSE
            return "*"
        if cmd is Cmd.VERSION:
            return f"* {VERSION}"
        return "! Illegal Command"


# ---------------------------------------------------------------- registry (ptuemu://)
_REGISTRY: dict[str, Emulator] = {}
_REGISTRY_LOCK = threading.Lock()


def register(name: str, emulator: Emulator) -> Emulator:
    """Put ``emulator`` behind ``ptuemu://name`` (replacing any there)."""
    with _REGISTRY_LOCK:
        emulator.name = name
        _REGISTRY[name] = emulator
    return emulator


def emulator_for(name: str, **create: object) -> Emulator:
    """The emulator behind ``ptuemu://name``; created with ``create`` keywords (``baud``,
    ``banner``, ``time_scale``) when there is none yet."""
    with _REGISTRY_LOCK:
        emu = _REGISTRY.get(name)
        if emu is None:
            emu = Emulator(name=name, **create)  # type: ignore[arg-type]
            _REGISTRY[name] = emu
        return emu


def forget(name: str) -> None:
    with _REGISTRY_LOCK:
        _REGISTRY.pop(name, None)


# ---------------------------------------------------------------- pseudo-terminal
class PtyServer:
    """An emulator served on a pseudo-terminal by a background thread.

    ``device_path`` is the slave's path (open it with pyserial); the slave is in raw mode
    before anything is written, and the server keeps its own slave descriptor open so a
    client may close and reopen the path (reads of the master would raise EIO otherwise,
    which the thread takes as "no client" and waits).
    """

    def __init__(self, emulator: Emulator, poll_s: float = 0.002):
        self.emulator = emulator
        self._poll_s = poll_s
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.device_path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self.bytes_in = 0
        self.bytes_out = 0
        self._thread = threading.Thread(
            target=self._run, name=f"ptuemu-pty-{self.device_path}", daemon=True
        )
        self._thread.start()

    def _run(self) -> None:
        emu = self.emulator
        while not self._stop.is_set():
            wait = min(self._poll_s, max(0.0, emu.next_event_real() - time.monotonic()))
            try:
                r, _, _ = select.select([self._master], [], [], wait)
            except (OSError, ValueError):
                return
            if r:
                try:
                    data = os.read(self._master, 4096)
                except OSError as e:
                    if e.errno == errno.EIO:  # no slave open: nobody plugged in
                        time.sleep(0.01)
                        continue
                    return
                t = time.monotonic()
                if data:
                    self.bytes_in += len(data)
                    emu.receive(data, t)
            out = emu.take()
            if out:
                self.bytes_out += len(out)
                try:
                    os.write(self._master, out)
                except OSError:
                    time.sleep(0.01)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        for fd in (self._slave, self._master):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> PtyServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def serve_pty(emulator: Emulator | None = None, **create: object) -> PtyServer:
    """Serve ``emulator`` (or a new one from ``create`` keywords) on a pseudo-terminal."""
    emu = emulator if emulator is not None else Emulator(**create)  # type: ignore[arg-type]
    return PtyServer(emu)
