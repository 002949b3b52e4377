"""The line to one PTU-D46: its port, the framing of replies, their timeouts and one retry.

:class:`PtuLink` writes a batch of commands in one write and reads one reply per command
within a deadline from the wire time at the line's rate, so no exchange can block for longer
than its bytes take plus ``reply_timeout_s``. Before each exchange it drains what came
unasked (a limit notice raises; anything else is a stale line), so a late reply is never
taken for the next command's. It knows nothing of axes' state: what a command does to the
predicted pose is the caller's, through ``on_write``, run right after the write.

The link is used by one thread at a time (the driver's worker); its counters live in the
driver's :class:`LinkStats`, updated under the driver's lock.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import serial

from oculomotor.errors import PtuDisconnected, PtuLimitError, PtuProtocolError, PtuTimeout
from oculomotor.hw.d46 import (
    Axis,
    Cmd,
    Kind,
    LineSplitter,
    Reply,
    ReplyError,
    encode,
    is_limit_error,
    parse_reply,
    wire_time_s,
)

Command = tuple[Cmd, Axis | None, int | None]  # a command, its axis and its value
_LONGEST_LINE = 80  # characters: the longest error or verbose sentence a reply may be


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


class PtuLink:
    """The port of one unit and the exchanges on it.

    Parameters
    ----------
    name : the unit's name in messages.
    url, baudrate : what :meth:`open` opens (the wire-time model and the deadlines use the rate).
    reply_timeout_s : added to the wire time of every exchange to bound its reply.
    factory : opens the port (:func:`serial.serial_for_url` or a stand-in).
    lock : the driver's lock, held while the shared ``stats`` are counted.
    stats : the driver's counters.
    """

    def __init__(
        self,
        name: str,
        url: str,
        baudrate: int,
        reply_timeout_s: float,
        factory: Callable[..., Any],
        lock: threading.Condition,
        stats: LinkStats,
    ):
        self.name = name
        self.url = url
        self.baudrate = baudrate
        self.reply_timeout_s = reply_timeout_s
        self._factory = factory
        self._cv = lock
        self._stats = stats
        self.port: Any = None  # None: not open
        self._splitter = LineSplitter()

    @property
    def char_s(self) -> float:
        return wire_time_s(1, self.baudrate)

    def open(self) -> None:
        """Open the port unless it is open; PtuDisconnected when it cannot be."""
        if self.port is None:
            try:
                self.port = self._factory(
                    self.url, baudrate=self.baudrate, timeout=0.02, write_timeout=1.0
                )
            except (serial.SerialException, OSError, ValueError) as e:
                raise PtuDisconnected(f"{self.name}: cannot open {self.url!r}: {e}") from e

    def close(self) -> None:
        """Close the port (best effort)."""
        port, self.port = self.port, None
        if port is not None:
            with contextlib.suppress(Exception):
                port.close()

    def write_halt(self) -> None:
        """Write ``H`` without waiting for its reply (after a fault; the port may be it)."""
        self.port.write(encode(Cmd.HALT))

    # ------------------------------------------------------------ reading what came unasked
    def drain(self) -> None:
        """Take what has arrived unasked (limit notices count; the rest is stale) and clear
        the input buffer, so a late reply is never taken for the next command's."""
        port = self.port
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

    def quiet(self, quiet_s: float, max_s: float, notices: bool = True) -> None:
        """Read and drop what comes until the line has been silent for ``quiet_s`` (at most
        ``max_s``): a banner still printing, the late replies of a timed-out command."""
        port = self.port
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

    def quiet_s(self) -> float:
        """How long a silent line means no more late replies are coming."""
        return max(0.02, wire_time_s(20, self.baudrate))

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

    # ------------------------------------------------------------ exchanges
    def exchange(
        self,
        cmds: Sequence[Command],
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
        port = self.port
        if port is None:
            raise PtuDisconnected(f"{self.name}: not connected")
        try:
            self.drain()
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
            replies = self._read_replies(len(cmds), data, t_w, deadline, tolerant)
            for (cmd, axis, value), r in zip(cmds, replies, strict=True):
                self._check_reply(cmd, axis, value, r)
            return replies, effect
        except serial.SerialException as e:
            raise PtuDisconnected(f"{self.name}: port I/O failed: {e}") from e

    def _read_replies(
        self, count: int, data: bytes, t_w: float, deadline: float, tolerant: bool
    ) -> list[Reply]:
        """``count`` replies to ``data`` (written at ``t_w``) by ``deadline``, in order."""
        port = self.port
        replies: list[Reply] = []
        extended = False
        while len(replies) < count:
            now = time.monotonic()
            if now >= deadline and not extended and self._splitter.pending:
                # a line under way (an error's sentence is longer than the reply expected):
                # the time of one more long line to finish it
                extended = True
                deadline = now + wire_time_s(_LONGEST_LINE, self.baudrate) + 0.005
            if now >= deadline:
                partial = self._splitter.pending
                with self._cv:
                    self._stats.timeouts += 1
                what = f"; partial line {partial!r}" if partial else ""
                raise PtuTimeout(
                    f"{self.name}: {len(replies)} of {count} replies to "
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
        return replies

    def _check_reply(self, cmd: Cmd, axis: Axis | None, value: int | None, r: Reply) -> None:
        what = cmd.spelled(axis) + ("" if value is None else str(value))
        if r.kind is Kind.ERROR:
            with self._cv:
                self._stats.protocol_errors += 1
            err = PtuLimitError if is_limit_error(r.message) else PtuProtocolError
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

    def exchange_retry(self, cmds: Sequence[Command], **kw: Any) -> tuple[list[Reply], list[float]]:
        """An idempotent exchange, retried once after a timeout or garbage."""
        try:
            return self.exchange(cmds, **kw)
        except (PtuTimeout, PtuProtocolError) as e:
            if isinstance(e, PtuProtocolError) and e.reply is not None:
                raise  # a definite answer: retrying would get it again
            if isinstance(e, PtuLimitError):
                raise
            with self._cv:
                self._stats.retries += 1
            self.quiet(self.quiet_s(), 0.5)  # let the first try's late reply pass
            return self.exchange(cmds, **kw)

    def query(
        self, cmds: Sequence[tuple[Cmd, Axis | None]], **kw: Any
    ) -> tuple[list[Reply], list[float]]:
        """Queries (idempotent: retried once)."""
        return self.exchange_retry([(c, a, None) for c, a in cmds], **kw)
