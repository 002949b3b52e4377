"""A PTU-D46 driver on pyserial: one port, one worker thread, a predicted state.

:class:`PtuDriver` opens any :func:`serial.serial_for_url` address (a device path, or
``ptuemu://NAME`` for the in-process emulator), initialises the unit (``ED FT``, resolutions,
limits, speed bound, acceleration, version, control mode) and then serves velocity commands
from the frame loop without ever blocking it: :meth:`PtuDriver.set_velocity` rounds and clamps
the rates, leaves them for the worker (the latest wins when the previous pair is still on the
wire) and returns at once. The position is *predicted* from the commands - the same ramp at the
unit's acceleration that the unit follows, from the time each command takes effect (its write
time plus its wire time) - and polled only occasionally, when the link has time to spare.

Faults (a timeout, an ``!`` reply, garbage, a limit notice, a lost port) halt the unit (``H``)
and make the driver unhealthy; the worker then recovers by itself (halt, await, position
query), reopening the port with a bounded exponential back-off after a disconnect. A relative
move is never sent twice: after a timeout its effect is unknown and the position is re-read.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

import serial

from oculomotor.errors import (
    PtuDisconnected,
    PtuError,
    PtuLimitError,
    PtuProtocolError,
    PtuTimeout,
    ReplyError,
)
from oculomotor.hw.d46 import (
    Axis,
    AxisMotion,
    Cmd,
    Kind,
    LineSplitter,
    Reply,
    Resolution,
    encode,
    parse_reply,
    wire_time_s,
)

if "oculomotor.hw" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("oculomotor.hw")

log = logging.getLogger("oculomotor.hw")
T = TypeVar("T")
AXES = (Axis.PAN, Axis.TILT)


# ---------------------------------------------------------------- records
@dataclass(frozen=True)
class AxisInfo:
    """What init read back of one axis."""

    resolution: Resolution
    lo: int
    hi: int
    upper_speed: int
    accel: int
    move_speed: int = 0


@dataclass
class LinkStats:
    """Link accounting. ``*_link_s``: time from writing a tick's velocity command(s) to the
    last reply byte; ``ticks`` such exchanges; ``commands_sent`` every command written."""

    last_link_s: float = 0.0
    mean_link_s: float = 0.0
    max_link_s: float = 0.0
    ticks: int = 0
    commands_sent: int = 0
    timeouts: int = 0
    retries: int = 0
    protocol_errors: int = 0
    polls: int = 0
    last_poll_s: float = 0.0
    resyncs: int = 0
    clamps: int = 0
    superseded: int = 0
    notices: int = 0
    faults: int = 0
    halts_sent: int = 0
    reconnects: int = 0
    recoveries: int = 0
    stale_lines: int = 0
    max_poll_error_steps: float = 0.0
    errors: list[str] = field(default_factory=list)

    def record_tick(self, dt: float) -> None:
        self.ticks += 1
        self.last_link_s = dt
        self.max_link_s = max(self.max_link_s, dt)
        self.mean_link_s += (dt - self.mean_link_s) / self.ticks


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


# ---------------------------------------------------------------- the driver
class PtuDriver:
    """One PTU-D46 on one port, served by one worker thread.

    Parameters
    ----------
    url : a device path or any :func:`serial.serial_for_url` address (``ptuemu://NAME``).
    baudrate : the line's rate (the wire-time model and the timeouts use it).
    mode : ``"velocity"`` (``CV``: :meth:`set_velocity`) or ``"position"`` (``CI``:
        :meth:`move_to`, :meth:`move_by`).
    reply_timeout_s : added to the wire time of every exchange to bound its reply.
    poll_interval_s : the occasional position poll (None: never), sent only when the link has
        time to spare before the next expected command.
    lookahead_s : how long a commanded speed may last before a later command can stop it (the
        software limit check).
    limit_margin_steps : the software limits sit this far inside the unit's.
    backoff_s : (first, largest) reconnect delay; the delay doubles after each failure.
    open_timeout_s : how long the constructor waits for the first init.
    accel_steps_s2, upper_speed_steps_s : ``{Axis: steps}`` set on the unit (``PA``/``TA``,
        ``PU``/``TU``) at every init, before they are read back, so the unit moves as the
        plant file the laws were built for says (a power cycle restores the factory values;
        the re-init after it sets these again). None: keep the unit's own.
    """

    def __init__(
        self,
        url: str,
        *,
        baudrate: int = 9600,
        mode: str = "velocity",
        reply_timeout_s: float = 0.06,
        poll_interval_s: float | None = 1.0,
        lookahead_s: float = 0.1,
        limit_margin_steps: int = 2,
        backoff_s: tuple[float, float] = (0.05, 1.0),
        open_timeout_s: float = 10.0,
        name: str | None = None,
        serial_factory: Callable[..., Any] = serial.serial_for_url,
        accel_steps_s2: Mapping[Axis, int] | None = None,
        upper_speed_steps_s: Mapping[Axis, int] | None = None,
    ):
        if mode not in ("velocity", "position"):
            raise ValueError(f"mode: expected 'velocity' or 'position', got {mode!r}")
        self.url = url
        self.name = name or url
        self.settings: list[tuple[Cmd, Axis, int]] = []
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
                    raise ValueError(
                        f"{what}: expected {{Axis: integer > 0}}, got {axis!r}: {value!r}"
                    )
                self.settings.append((cmd, axis, value))
        self.baudrate = baudrate
        self.mode = mode
        self.reply_timeout_s = reply_timeout_s
        self.poll_interval_s = poll_interval_s
        self.lookahead_s = lookahead_s
        self.limit_margin_steps = limit_margin_steps
        self.backoff_s = backoff_s
        self._factory = serial_factory
        self._cv = threading.Condition(threading.RLock())
        self._port: Any = None
        self._splitter = LineSplitter()
        self._stats = LinkStats()
        self._fault: PtuError | None = None
        self.last_error: PtuError | None = None
        self._need_recover = False
        self._recover_failures = 0
        self._backoff = backoff_s[0]
        self._next_connect = 0.0
        self._stopping = False
        self._closed = False
        self._requests: deque[tuple[Callable[[], Any], Future[Any]]] = deque()
        self._pending: tuple[int, int] | None = None
        self._sent: dict[Axis, int] = {a: 0 for a in AXES}
        self._model: dict[Axis, AxisMotion] = {a: AxisMotion() for a in AXES}
        self.info: dict[Axis, AxisInfo] = {}
        self.version = ""
        self._last_apply = 0.0
        self._apply_period = 1.0 / 30.0
        self._next_poll = math.inf
        self._connected_once = False
        self._thread = threading.Thread(target=self._run, name=f"ptu-{self.name}", daemon=True)
        first: Future[None] = Future()
        self._requests.append((self._connect, first))
        self._thread.start()
        try:
            first.result(timeout=open_timeout_s)
        except BaseException as e:
            self._stop_worker()
            if isinstance(e, PtuError):
                raise
            raise PtuTimeout(f"{self.name}: init did not finish within {open_timeout_s} s") from e

    # ------------------------------------------------------------ public API
    @property
    def char_s(self) -> float:
        return wire_time_s(1, self.baudrate)

    @property
    def healthy(self) -> bool:
        with self._cv:
            return self._fault is None and self._port is not None and not self._closed

    @property
    def fault(self) -> PtuError | None:
        """The fault in force (None once the driver has recovered)."""
        with self._cv:
            return self._fault

    @property
    def stats(self) -> LinkStats:
        with self._cv:
            return replace(self._stats, errors=list(self._stats.errors))

    def resolution(self, axis: Axis) -> Resolution:
        return self.info[axis].resolution

    def predicted(self, t: float | None = None) -> dict[Axis, tuple[float, float]]:
        """Each axis's predicted ``(position, velocity)`` in steps and steps/s at ``t``
        (monotonic; default now)."""
        t = time.monotonic() if t is None else t
        with self._cv:
            return {a: self._model[a].at(t) for a in AXES}

    def predicted_rad(self, t: float | None = None) -> dict[Axis, tuple[float, float]]:
        steps = self.predicted(t)
        return {
            a: (self.info[a].resolution.to_rad(p), self.info[a].resolution.to_rad(v))
            for a, (p, v) in steps.items()
        }

    def set_velocity(self, pan_rad_s: float, tilt_rad_s: float) -> tuple[float, float]:
        """Command signed rates (rad/s, the unit's own frame); never blocks on the wire.
        Returns the rates actually commanded: whole steps/s, within the speed bound and the
        software limits."""
        if self._closed:
            raise PtuDisconnected(f"{self.name}: the driver is closed")
        if self.mode != "velocity":
            raise PtuError(f"{self.name}: set_velocity needs mode 'velocity', got {self.mode!r}")
        now = time.monotonic()
        out: list[int] = []
        with self._cv:
            if self._last_apply:
                dt = now - self._last_apply
                if 0 < dt < 1.0:
                    self._apply_period += 0.2 * (dt - self._apply_period)
            self._last_apply = now
            t_eff = now + max(self._stats.mean_link_s, wire_time_s(15, self.baudrate))
            clamped = False
            for axis, rate in zip(AXES, (pan_rad_s, tilt_rad_s), strict=True):
                v, c = self._clamp(axis, rate, t_eff)
                clamped |= c
                out.append(v)
            if clamped:
                self._stats.clamps += 1
            pair = (out[0], out[1])
            if pair != (self._sent[Axis.PAN], self._sent[Axis.TILT]) or self._pending:
                if self._pending is not None and self._pending != pair:
                    self._stats.superseded += 1
                self._pending = pair
                self._cv.notify_all()
        return (
            self.info[Axis.PAN].resolution.to_rad(out[0]),
            self.info[Axis.TILT].resolution.to_rad(out[1]),
        )

    def halt(self, wait: bool = True, timeout_s: float = 2.0) -> None:
        """Stop both axes (``H``); with ``wait`` raise the typed error if it failed."""
        fut = self._submit(self._do_halt, front=True)
        if wait:
            self._result(fut, timeout_s)

    def move_to(
        self,
        pan: int | None = None,
        tilt: int | None = None,
        *,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> None:
        """Absolute move (steps; ``PP`` / ``TP``; position mode). Retried once on a timeout;
        with ``wait`` returns when the motion ends (``A``)."""
        self._check_position_mode()
        cmds = [
            (Cmd.POSITION, a, v) for a, v in zip(AXES, (pan, tilt), strict=True) if v is not None
        ]
        self._result(self._submit(lambda: self._do_move(cmds, True, wait)), timeout_s or 30.0)

    def move_by(
        self, pan: int = 0, tilt: int = 0, *, wait: bool = True, timeout_s: float | None = None
    ) -> None:
        """Relative move (steps; ``PO`` / ``TO``; position mode). NEVER retried: after a
        timeout its effect is unknown, so the driver halts and re-reads the position."""
        self._check_position_mode()
        cmds = [(Cmd.OFFSET, a, v) for a, v in zip(AXES, (pan, tilt), strict=True) if v]
        self._result(self._submit(lambda: self._do_move(cmds, False, wait)), timeout_s or 30.0)

    def query_position(self, timeout_s: float = 2.0) -> tuple[int, int]:
        """Read both positions (steps); also corrects the prediction."""
        return self._result(self._submit(self._do_poll), timeout_s)

    def wait_healthy(self, timeout_s: float) -> bool:
        """Wait until the driver is healthy (recovered); False on timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if self.healthy:
                return True
            time.sleep(0.01)
        return self.healthy

    def close(self) -> None:
        """Halt the unit (best effort), stop the worker, close the port."""
        if self._closed:
            return
        with contextlib.suppress(Exception):
            if self._port is not None:
                self.halt(wait=True, timeout_s=1.0)
        self._stop_worker()

    def __enter__(self) -> PtuDriver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ plumbing
    def _check_position_mode(self) -> None:
        if self.mode != "position":
            raise PtuError(f"{self.name}: moves need mode 'position', got {self.mode!r}")

    def _submit(self, fn: Callable[[], T], front: bool = False) -> Future[T]:
        fut: Future[T] = Future()
        with self._cv:
            if self._closed:
                fut.set_exception(PtuDisconnected(f"{self.name}: the driver is closed"))
                return fut
            if front:
                self._requests.appendleft((fn, fut))
            else:
                self._requests.append((fn, fut))
            self._cv.notify_all()
        return fut

    def _result(self, fut: Future[T], timeout_s: float) -> T:
        try:
            return fut.result(timeout=timeout_s)
        except TimeoutError:
            raise PtuTimeout(f"{self.name}: no result within {timeout_s} s") from None

    def _stop_worker(self) -> None:
        with self._cv:
            self._stopping = True
            self._closed = True
            self._cv.notify_all()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self._close_port()
        with self._cv:
            for _, fut in self._requests:
                if not fut.done():
                    fut.set_exception(PtuDisconnected(f"{self.name}: the driver is closed"))
            self._requests.clear()

    def _close_port(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            with contextlib.suppress(Exception):
                port.close()

    def _clamp(self, axis: Axis, rate: float, t_eff: float) -> tuple[int, bool]:
        info = self.info[axis]
        if not math.isfinite(rate):
            raise ValueError(f"{axis.label} rate: expected a finite number (rad/s), got {rate!r}")
        v = info.resolution.to_steps(rate)
        v_in = v
        v = max(-info.upper_speed, min(info.upper_speed, v))
        p, v0 = self._model[axis].at(t_eff)
        lo = info.lo + self.limit_margin_steps
        hi = info.hi - self.limit_margin_steps
        if v > 0:
            s = safe_speed(hi - p, v0, info.accel, self.lookahead_s, info.upper_speed)
            v = min(v, math.floor(s))
        elif v < 0:
            s = safe_speed(p - lo, -v0, info.accel, self.lookahead_s, info.upper_speed)
            v = max(v, -math.floor(s))
        return v, v != v_in

    # ------------------------------------------------------------ the worker
    def _run(self) -> None:
        while True:
            with self._cv:
                if self._stopping:
                    return
                job: tuple[Callable[[], Any], Future[Any]] | None = None
                if self._requests:
                    job = self._requests.popleft()
                elif self._port is None:
                    if not self._connected_once:  # the constructor's init failed
                        self._cv.wait(0.05)
                        continue
                    delay = self._next_connect - time.monotonic()
                    if delay > 0:
                        self._cv.wait(min(delay, 0.05))
                        continue
                    job = (self._connect, Future())
                elif self._need_recover:
                    job = (self._recover, Future())
                elif self._pending is not None:
                    pair, self._pending = self._pending, None
                    job = (functools.partial(self._do_velocity, pair), Future())
                elif self._poll_allowed():
                    job = (self._do_poll, Future())
                else:
                    self._cv.wait(0.01)
                    continue
            fn, fut = job
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(self._guard(fn))
            except BaseException as e:
                fut.set_exception(e)

    def _guard(self, fn: Callable[[], T]) -> T:
        try:
            return fn()
        except PtuDisconnected as e:
            self._on_disconnect(e)
            raise
        except PtuError as e:
            self._on_fault(e)
            raise
        except (serial.SerialException, OSError) as e:
            err = PtuDisconnected(f"{self.name}: port I/O failed: {e}")
            self._on_disconnect(err)
            raise err from e

    def _note_error(self, e: PtuError) -> None:
        with self._cv:
            self._fault = e
            self.last_error = e
            self._stats.faults += 1
            self._stats.errors = [*self._stats.errors[-19:], f"{type(e).__name__}: {e}"]
        log.warning("%s: %s: %s", self.name, type(e).__name__, e)

    def _on_fault(self, e: PtuError) -> None:
        if self._port is not None:  # halt first, then tell
            self._send_halt_best_effort()
        self._note_error(e)
        with self._cv:
            self._need_recover = True
            self._pending = None

    def _on_disconnect(self, e: PtuError) -> None:
        if self._port is not None:
            self._send_halt_best_effort()
        self._close_port()
        self._note_error(e)
        with self._cv:
            self._need_recover = True
            self._pending = None
            self._next_connect = time.monotonic() + self._backoff
            self._backoff = min(self._backoff * 2, self.backoff_s[1])

    def _send_halt_best_effort(self) -> None:
        try:
            self._port.write(encode(Cmd.HALT))
            with self._cv:
                self._stats.halts_sent += 1
                self._stats.commands_sent += 1
                t = time.monotonic() + wire_time_s(2, self.baudrate)
                for a in AXES:
                    self._model[a].halt(t, self.info[a].accel if self.info else 2000)
                    self._sent[a] = 0
        except Exception as e:  # the port may be the fault
            log.debug("%s: halt after a fault failed: %s", self.name, e)

    # ------------------------------------------------------------ exchanges
    def _drain(self) -> None:
        """Take what has arrived unasked (limit notices count; the rest is stale) and clear
        the input buffer, so a late reply is never taken for the next command's."""
        port = self._port
        n = port.in_waiting
        if n:
            for line in self._splitter.feed(port.read(n)):
                self._stale(line)
            end = time.monotonic() + wire_time_s(8, self.baudrate) + 0.002
            while self._splitter.pending and time.monotonic() < end:  # finish a notice
                port.timeout = max(0.001, end - time.monotonic())
                for line in self._splitter.feed(port.read(1)):
                    self._stale(line)
        port.reset_input_buffer()
        self._splitter.clear()

    def _quiet(self, quiet_s: float, max_s: float, notices: bool = True) -> None:
        """Read and drop what comes until the line has been silent for ``quiet_s`` (at most
        ``max_s``): a banner still printing, the late replies of a timed-out command."""
        port = self._port
        end = time.monotonic() + max_s
        last = time.monotonic()
        while True:
            now = time.monotonic()
            if now - last >= quiet_s or now >= end:
                break
            port.timeout = max(0.001, min(quiet_s - (now - last), end - now))
            data = port.read(max(1, port.in_waiting))
            if data:
                last = time.monotonic()
                for line in self._splitter.feed(data):
                    if notices:
                        self._stale(line)
        self._splitter.clear()

    def _stale(self, line: str) -> None:
        try:
            r = parse_reply(line)
        except ReplyError:
            r = None
        if r is not None and r.kind is Kind.NOTICE:
            self._notice(r)
        else:
            with self._cv:
                self._stats.stale_lines += 1

    def _notice(self, r: Reply) -> None:
        with self._cv:
            self._stats.notices += 1
        raise PtuLimitError(
            f"{self.name}: the unit stopped {r.message.lower()} (unsolicited '!{r.value}')", r
        )

    def _exchange(
        self,
        cmds: Sequence[tuple[Cmd, Axis | None, int | None]],
        *,
        tolerant: bool = False,
        extra_timeout_s: float = 0.0,
        on_write: Callable[[list[float]], None] | None = None,
    ) -> tuple[list[Reply], list[float]]:
        """Send ``cmds`` in one write, read one reply per command.

        Returns the replies and each command's effect time (its delimiter's arrival at the
        unit). ``tolerant`` skips lines that are no reply (echo, banner) instead of calling them
        garbage. ``on_write(effect_times)`` runs right after the write (model updates).
        """
        port = self._port
        if port is None:
            raise PtuDisconnected(f"{self.name}: not connected")
        try:
            self._drain()
            chunks = [encode(c, a, v) for c, a, v in cmds]
            data = b"".join(chunks)
            c = self.char_s
            n_reply = sum(
                100 if c_ is Cmd.VERSION else 3 if v is not None or not c_.queryable else 14
                for c_, _, v in cmds
            )
            t_w = time.monotonic()
            port.write(data)
            effect, n = [], 0
            for ch in chunks:
                n += len(ch)
                effect.append(t_w + n * c)
            with self._cv:
                self._stats.commands_sent += len(cmds)
            if on_write is not None:
                on_write(effect)
            deadline = (
                t_w + (len(data) + n_reply) * c * 1.5 + self.reply_timeout_s + extra_timeout_s
            )
            replies: list[Reply] = []
            while len(replies) < len(cmds):
                now = time.monotonic()
                if now >= deadline:
                    partial = self._splitter.pending
                    with self._cv:
                        self._stats.timeouts += 1
                    what = f"; partial line {partial!r}" if partial else ""
                    raise PtuTimeout(
                        f"{self.name}: {len(replies)} of {len(cmds)} replies to "
                        f"{data.decode().strip()!r} within {deadline - t_w:.3f} s{what}"
                    )
                port.timeout = min(0.02, deadline - now)
                chunk = port.read(max(1, port.in_waiting))
                for line in self._splitter.feed(chunk):
                    try:
                        r = parse_reply(line)
                    except ReplyError:
                        if tolerant:
                            continue
                        with self._cv:
                            self._stats.protocol_errors += 1
                        raise PtuProtocolError(
                            f"{self.name}: garbage {line!r} in reply to {data.decode().strip()!r}"
                        ) from None
                    if r.kind is Kind.NOTICE:
                        self._notice(r)
                    replies.append(r)
            for (cmd, axis, value), r in zip(cmds, replies, strict=True):
                self._check_reply(cmd, axis, value, r)
            return replies, effect
        except serial.SerialException as e:
            raise PtuDisconnected(f"{self.name}: port I/O failed: {e}") from e

    def _check_reply(self, cmd: Cmd, axis: Axis | None, value: int | None, r: Reply) -> None:
        what = cmd.spelled(axis) + ("" if value is None else str(value))
        if r.kind is Kind.ERROR:
            with self._cv:
                self._stats.protocol_errors += 1
            err = PtuLimitError if "position" in r.message.lower() else PtuProtocolError
            raise err(f"{self.name}: the unit refused {what!r}: '! {r.message}'", r)
        wants_value = value is None and cmd.queryable
        if wants_value != (r.value is not None):
            with self._cv:
                self._stats.protocol_errors += 1
            raise PtuProtocolError(
                f"{self.name}: reply '* {r.message}' does not match {what!r} "
                f"(expected {'a value' if wants_value else 'a bare *'})",
                r,
            )

    def _exchange_retry(
        self, cmds: Sequence[tuple[Cmd, Axis | None, int | None]], **kw: Any
    ) -> tuple[list[Reply], list[float]]:
        """An idempotent exchange, retried once after a timeout or garbage."""
        try:
            return self._exchange(cmds, **kw)
        except (PtuTimeout, PtuProtocolError) as e:
            if isinstance(e, PtuProtocolError) and e.reply is not None:
                raise  # a definite answer: retrying would get it again
            if isinstance(e, PtuLimitError):
                raise
            with self._cv:
                self._stats.retries += 1
            self._quiet(self._quiet_s(), 0.5)  # let the first try's late reply pass
            return self._exchange(cmds, **kw)

    def _quiet_s(self) -> float:
        return max(0.02, wire_time_s(20, self.baudrate))

    def _query(
        self, cmds: Sequence[tuple[Cmd, Axis | None]], **kw: Any
    ) -> tuple[list[Reply], list[float]]:
        return self._exchange_retry([(c, a, None) for c, a in cmds], **kw)

    # ------------------------------------------------------------ jobs (worker thread)
    def _connect(self) -> None:
        if self._port is None:
            try:
                self._port = self._factory(
                    self.url, baudrate=self.baudrate, timeout=0.02, write_timeout=1.0
                )
            except (serial.SerialException, OSError, ValueError) as e:
                raise PtuDisconnected(f"{self.name}: cannot open {self.url!r}: {e}") from e
        self._init()
        with self._cv:
            if self._connected_once:
                self._stats.reconnects += 1
            self._connected_once = True
            self._backoff = self.backoff_s[0]
            self._need_recover = False
            self._recover_failures = 0
            self._fault = None

    def _init(self) -> None:
        # echo and verbose are the factory defaults: switch them off, tolerating the echo
        # of these first commands and any banner still arriving
        self._quiet(self._quiet_s(), 2.0, notices=False)
        self._exchange_retry([(Cmd.ECHO_OFF, None, None)], tolerant=True)
        self._exchange_retry([(Cmd.TERSE, None, None)], tolerant=True)
        self._halt_and_settle(upper=10_000, accel=1)
        self._exchange_retry([(Cmd.LIMITS_ENABLE, None, None), (Cmd.IMMEDIATE, None, None)])
        if self.settings:
            # absolute settings: retrying one is safe
            self._exchange_retry([(c, a, v) for c, a, v in self.settings])
        r, _ = self._query(
            [
                (Cmd.RESOLUTION, Axis.PAN),
                (Cmd.RESOLUTION, Axis.TILT),
                (Cmd.MIN_POSITION, Axis.PAN),
                (Cmd.MAX_POSITION, Axis.PAN),
                (Cmd.MIN_POSITION, Axis.TILT),
                (Cmd.MAX_POSITION, Axis.TILT),
            ]
        )
        r2, _ = self._query(
            [
                (Cmd.UPPER_SPEED, Axis.PAN),
                (Cmd.UPPER_SPEED, Axis.TILT),
                (Cmd.ACCEL, Axis.PAN),
                (Cmd.ACCEL, Axis.TILT),
            ]
        )
        mode = Cmd.CONTROL_VELOCITY if self.mode == "velocity" else Cmd.CONTROL_INDEPENDENT
        self._exchange_retry([(mode, None, None)])
        speeds = [0, 0]
        if self.mode == "position":
            r3, _ = self._query([(Cmd.SPEED, Axis.PAN), (Cmd.SPEED, Axis.TILT)])
            speeds = [self._int(x, "PS/TS") for x in r3]
        rv, _ = self._query([(Cmd.VERSION, None)])
        info = {}
        for i, a in enumerate(AXES):
            res = r[i].value
            if isinstance(res, str) or res is None:
                raise PtuProtocolError(
                    f"{self.name}: resolution: expected a number, got {r[i].message!r}"
                )
            info[a] = AxisInfo(
                Resolution(float(res)),
                self._int(r[2 + 2 * i], "min"),
                self._int(r[3 + 2 * i], "max"),
                self._int(r2[i], "PU/TU"),
                max(1, self._int(r2[2 + i], "PA/TA")),
                speeds[i],
            )
        with self._cv:
            self.info = info
            self.version = str(rv[0].message)
            for a in AXES:
                self._model[a].lo, self._model[a].hi = info[a].lo, info[a].hi
        self._resync()
        if self.poll_interval_s is not None:
            self._next_poll = time.monotonic() + self.poll_interval_s

    @staticmethod
    def _int(r: Reply, what: str) -> int:
        if not isinstance(r.value, int):
            raise PtuProtocolError(f"{what}: expected an integer, got {r.message!r}", r)
        return r.value

    def _halt_and_settle(self, upper: int | None = None, accel: int | None = None) -> None:
        """``H`` then ``A`` (reply when the motion has ended)."""
        if upper is None:
            upper = max((i.upper_speed for i in self.info.values()), default=10_000)
            accel = min((i.accel for i in self.info.values()), default=1)
        settle = min(5.0, upper / max(1, accel or 1))
        self._exchange_retry([(Cmd.HALT, None, None)])
        with self._cv:
            self._stats.halts_sent += 1
            for a in AXES:
                self._sent[a] = 0
        self._exchange_retry([(Cmd.AWAIT, None, None)], extra_timeout_s=settle + 0.2)

    def _resync(self) -> None:
        """Read both positions with the unit at rest and restart the prediction from them."""
        r, eff = self._query([(Cmd.POSITION, Axis.PAN), (Cmd.POSITION, Axis.TILT)])
        with self._cv:
            self._stats.resyncs += 1
            for i, a in enumerate(AXES):
                info = self.info[a]
                self._model[a] = AxisMotion(
                    float(self._int(r[i], "PP/TP")), 0.0, eff[i], lo=info.lo, hi=info.hi
                )
                self._sent[a] = 0

    def _recover(self) -> None:
        """After a fault: the whole init again (a power-cycled unit is back to echo on and
        verbose), which halts, waits for rest and re-reads the position."""
        try:
            self._init()
        except PtuDisconnected:
            raise
        except PtuError:
            with self._cv:
                self._recover_failures += 1
                failures = self._recover_failures
            if failures >= 3:  # the link is dead: reopen it (with back-off)
                raise PtuDisconnected(f"{self.name}: {failures} recoveries failed") from None
            raise
        with self._cv:
            self._need_recover = False
            self._recover_failures = 0
            self._stats.recoveries += 1
            self._fault = None

    def _do_halt(self) -> None:
        if self._port is None:
            raise PtuDisconnected(f"{self.name}: not connected")

        def model(eff: list[float]) -> None:
            with self._cv:
                self._pending = None
                for a in AXES:
                    self._model[a].halt(eff[0], self.info[a].accel)
                    self._sent[a] = 0

        self._exchange_retry([(Cmd.HALT, None, None)], on_write=model)
        with self._cv:
            self._stats.halts_sent += 1

    def _do_velocity(self, pair: tuple[int, int]) -> None:
        cmds = [(Cmd.SPEED, a, v) for a, v in zip(AXES, pair, strict=True) if v != self._sent[a]]
        if not cmds:
            return

        def model(eff: list[float]) -> None:
            with self._cv:
                for (_, a, v), t in zip(cmds, eff, strict=True):
                    assert a is not None and v is not None
                    self._model[a].command_velocity(t, float(v), self.info[a].accel)
                    self._sent[a] = v

        t0 = time.monotonic()
        retries = self._stats.retries
        self._exchange_retry(cmds, on_write=model)
        dt = time.monotonic() - t0
        with self._cv:
            self._stats.record_tick(dt)
            if self._stats.retries != retries:  # did the first try take effect? look
                self._next_poll = time.monotonic()

    def _poll_allowed(self) -> bool:
        now = time.monotonic()
        if now < self._next_poll or self._port is None or self._fault is not None:
            return False
        cost = wire_time_s(6 + 2 * 9, self.baudrate) + 0.005
        if self._last_apply and now - self._last_apply < 1.0:
            next_cmd = self._last_apply + self._apply_period
            return now + cost < next_cmd - 0.002
        return True

    def _do_poll(self) -> tuple[int, int]:
        t0 = time.monotonic()
        r, eff = self._query([(Cmd.POSITION, Axis.PAN), (Cmd.POSITION, Axis.TILT)])
        out = (self._int(r[0], "PP"), self._int(r[1], "TP"))
        with self._cv:
            self._stats.polls += 1
            self._stats.last_poll_s = time.monotonic() - t0
            for i, a in enumerate(AXES):
                m = self._model[a]
                p, _ = m.at(eff[i])
                err = out[i] - p
                self._stats.max_poll_error_steps = max(self._stats.max_poll_error_steps, abs(err))
                if abs(err) > 1.0:  # off by more than the reply's rounding: shift
                    m.advance(eff[i])
                    m.position += err
                    if m.end_position is not None:
                        m.end_position += err
            if self.poll_interval_s is not None:
                self._next_poll = time.monotonic() + self.poll_interval_s
        return out

    def _do_move(
        self, cmds: Sequence[tuple[Cmd, Axis | None, int | None]], idempotent: bool, wait: bool
    ) -> None:
        if not cmds:
            return
        for c, a, v in cmds:
            assert a is not None and v is not None
            target = v if c is Cmd.POSITION else self._target(a) + v
            info = self.info[a]
            if not info.lo <= target <= info.hi:
                raise PtuLimitError(
                    f"{self.name}: {a.label} target {target} outside the "
                    f"unit's range [{info.lo}, {info.hi}]"
                )

        def model(eff: list[float]) -> None:
            with self._cv:
                for (c, a, v), t in zip(cmds, eff, strict=True):
                    assert a is not None and v is not None
                    target = v if c is Cmd.POSITION else self._target(a) + v
                    info = self.info[a]
                    self._model[a].command_position(t, float(target), info.move_speed, info.accel)

        if idempotent:
            self._exchange_retry(cmds, on_write=model)
        else:
            self._exchange(cmds, on_write=model)  # never twice: a timeout leaves it unknown
        if wait:
            end = max(self._model[a].settle_time() for a in AXES)
            self._exchange(
                [(Cmd.AWAIT, None, None)], extra_timeout_s=max(0.0, end - time.monotonic()) + 0.2
            )

    def _target(self, a: Axis) -> int:
        m = self._model[a]
        return round(m.end_position if m.end_position is not None else m.at(time.monotonic())[0])
