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

The unit's parts, one job each, are in :mod:`oculomotor.hw.emu`: the wire's timing, the axes and
their motion, the command set and its replies, the faults, the pseudo-terminal. This module
holds the clock, the lock and the order in which they act: a byte arrives, is echoed, ends a
command token, the command runs, its reply goes through the faults onto the wire.
"""

from __future__ import annotations

import math
import threading
import time

from oculomotor.hw.d46 import Axis
from oculomotor.hw.emu.axes import Axes, Factory
from oculomotor.hw.emu.commands import HARDWARE_MAX_SPEED, VERSION, CommandSet
from oculomotor.hw.emu.faults import GARBAGE, Faults, LogEntry
from oculomotor.hw.emu.profile import MANUAL, PROFILES, Echo, LimitBehaviour, Profile, profile_named
from oculomotor.hw.emu.pty import PtyServer
from oculomotor.hw.emu.wire import Wire

__all__ = [
    "BANNER",
    "GARBAGE",
    "HARDWARE_MAX_SPEED",
    "PROFILES",
    "VERSION",
    "Emulator",
    "Factory",
    "Faults",
    "LogEntry",
    "Profile",
    "PtyServer",
    "emulator_for",
    "forget",
    "register",
    "serve_pty",
]

BANNER = VERSION + "\r\nInitializing...\r\n"
TOKEN_ENDS = (0x20, 0x0D, 0x0A, 0x09)  # space, CR, LF, tab end a command
MAX_TOKEN = 64  # a longer token is dropped with "! Illegal Command"


class Emulator:
    """One emulated PTU-D46 (thread-safe).

    Parameters: ``baud`` (wire timing), ``banner`` (a start-up banner at power-up),
    ``time_scale`` (emulated seconds per real second), the axis ranges (steps) and resolution
    (arc-seconds per step), ``factory`` settings, ``home_on_start`` (run the homing cycle at
    power-up; off by default so a fresh emulator answers at once), ``profile`` the kind of unit
    (:mod:`oculomotor.hw.emu.profile`, a name or a :class:`Profile`; ``factory`` given
    overrides the profile's).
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
        profile: Profile | str = MANUAL,
    ):
        if not (baud > 0 and time_scale > 0):
            raise ValueError(f"expected baud > 0 and time_scale > 0, got {baud}, {time_scale}")
        self.name = name
        self.banner = banner
        self.time_scale = float(time_scale)
        self.profile = profile_named(profile) if isinstance(profile, str) else profile
        self.factory_settings = factory or self.profile.factory
        self._cond = threading.Condition(threading.RLock())
        self._t0 = time.monotonic()
        self.axes = Axes(
            pan_range, tilt_range, arcsec_per_step, self.factory_settings, self.profile.ramps
        )
        self.faults = Faults()
        self.log: list[LogEntry] = []
        self.unplugged = False
        self.vanished = False  # the port itself is gone (in-process handler: I/O raises)
        self._wire = Wire(float(baud))
        self._token = bytearray()
        self._busy_until = -math.inf
        self._pending_replies: list[tuple[float, str]] = []  # (time, text) not yet due
        self._protocol = CommandSet(self.axes, self._reply, self._hold, self.profile)
        self._power_up(self.now(), home=home_on_start)

    # ------------------------------------------------------------ time
    @property
    def baud(self) -> float:
        """The wire's rate (bits per second)."""
        return self._wire.baud

    @property
    def char_s(self) -> float:
        """Emulated seconds per character on the wire."""
        return self._wire.char_s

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
            self._wire.arrive(data, t)
            self._pump(self.now())
            self._cond.notify_all()

    def take(self, max_bytes: int | None = None) -> bytes:
        """The output bytes on the wire by now (at most ``max_bytes``)."""
        with self._cond:
            now = self.now()
            self._pump(now)
            return self._wire.take(now, max_bytes)

    def in_waiting(self) -> int:
        with self._cond:
            now = self.now()
            self._pump(now)
            return self._wire.ready(now)

    def discard_ready(self) -> None:
        """Drop the output bytes already on the wire (a client's reset_input_buffer)."""
        with self._cond:
            now = self.now()
            self._pump(now)
            self._wire.discard_ready(now)

    def next_event_real(self) -> float:
        """The real (monotonic) time of the next output byte or queued input, or inf."""
        with self._cond:
            ts = []
            if self._wire.outgoing:
                ts.append(self._wire.outgoing[0][0])
            if self._wire.incoming:
                ts.append(max(self._wire.incoming[0][0], self._busy_until))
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
            self._wire.clear()
            self._pending_replies.clear()
            self._token.clear()
            self._cond.notify_all()

    def replug(self) -> None:
        with self._cond:
            self.unplugged = False
            self.vanished = False
            self._wire.idle()
            self._cond.notify_all()

    def inject_notice(self, axis: Axis = Axis.PAN) -> None:
        """An unsolicited ``!P`` / ``!T`` now."""
        with self._cond:
            self._send(f"!{axis.value}\r\n", self.now())

    def emit_banner(self) -> None:
        with self._cond:
            self._send(self._banner(), self.now())

    def _banner(self) -> str:
        """The start-up banner (with its ``*`` prompt line on a profile that prints one)."""
        return BANNER + ("*\r\n" if self.profile.banner_prompt else "")

    def power_cycle(self, home: bool = True) -> None:
        """Power off and on: queues lost, factory settings (echo on, verbose), the banner if
        enabled, then (``home``) the homing cycle (the unit answers again when it ends)."""
        with self._cond:
            t = self.now()
            for ax in self.axes:
                ax.motion.advance(t)
            self._wire.clear()
            self._pending_replies.clear()
            self._token.clear()
            self._wire.idle()
            self._power_up(t, home=home)
            self._cond.notify_all()

    def homing_time_s(self) -> float:
        """How long the homing cycle of :meth:`power_cycle` / ``R`` takes from rest at 0."""
        return self.axes.homing_time_s()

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
        return self._protocol.modes.echo

    @property
    def verbose(self) -> bool:
        return self._protocol.modes.verbose

    @property
    def velocity_mode(self) -> bool:
        return self._protocol.modes.velocity

    # ------------------------------------------------------------ internals
    def _power_up(self, t: float, home: bool) -> None:
        """Factory settings and modes; the banner if enabled; the homing cycle if ``home``."""
        f = self.factory_settings
        self._protocol.power_up(f)
        self.axes.power_up(f)
        if self.banner:
            self._send(self._banner(), t)
        if home:
            self._hold(self.axes.start_homing(t))

    def _hold(self, t: float) -> None:
        """Read no command before ``t`` (the unit is busy until then)."""
        self._busy_until = max(self._busy_until, t)

    def _advance(self, t: float) -> None:
        """The motion run to ``t``; a ``!P`` / ``!T`` notice for each limit stop on the way."""
        for ax, hit in self.axes.advance(t):
            if self.profile.limits is LimitBehaviour.REFUSE:  # else the stop is silent
                self._send(f"!{ax.axis.value}\r\n", hit)

    def _pump(self, now: float) -> None:
        """Run everything due by ``now``: arrived commands (in order, not before the unit is
        free), late replies, limit stops."""
        incoming = self._wire.incoming
        while incoming:
            arrival, b = incoming[0]
            t = max(arrival, self._busy_until)
            if t > now:
                break
            incoming.popleft()
            self._advance(t)
            self._byte(b, t)
        due = [r for r in self._pending_replies if r[0] <= now]
        if due:
            self._pending_replies = [r for r in self._pending_replies if r[0] > now]
            for t, text in sorted(due):
                self._send(text, t)
        self._advance(now)

    def _send(self, text: str | bytes, t: float) -> None:
        """Put ``text`` on the wire from ``t`` (nothing when unplugged)."""
        if self.unplugged:
            return
        data = text.encode("latin-1") if isinstance(text, str) else text
        self._wire.send(data, t)

    def _byte(self, b: int, t: float) -> None:
        """One byte read at ``t``: echoed (echo on; at once, or with its whole command when the
        delimiter arrives), and a command run when it ends a token."""
        per_byte = self.profile.echo is Echo.PER_BYTE
        if self._protocol.modes.echo and per_byte:
            self._send(bytes([b]), t)
        if b in TOKEN_ENDS:
            token = self._token.decode("latin-1").strip()
            self._token.clear()
            if token and self._protocol.modes.echo and not per_byte:
                self._send(token.encode("latin-1") + bytes([b]), t)
            if token:
                self._command(token, t)
        else:
            self._token.append(b)
            if len(self._token) > MAX_TOKEN:
                self._token.clear()
                self._reply("! Illegal Command", t)

    def _reply(self, text: str, t: float) -> None:
        """The reply ``text`` at ``t``, as the faults in force let it leave."""
        data, delay = self.faults.draw(text)
        if data is None:
            return
        if delay > 0:
            self._pending_replies.append((t + delay, data))
        else:
            self._send(data, t)

    def _command(self, token: str, t: float) -> None:
        """A command read at ``t``: logged, then run (unless swallowed by ``no_reply``)."""
        executed = not self.faults.no_reply
        self.log.append(LogEntry(t, token, executed))
        if executed:
            self._protocol.run(token, t)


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


def serve_pty(emulator: Emulator | None = None, **create: object) -> PtyServer:
    """Serve ``emulator`` (or a new one from ``create`` keywords) on a pseudo-terminal."""
    emu = emulator if emulator is not None else Emulator(**create)  # type: ignore[arg-type]
    return PtyServer(emu)
