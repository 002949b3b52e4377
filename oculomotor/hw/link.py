"""The line to one PTU-D46: its port, the framing of replies, their timeouts and retries.

:class:`PtuLink` writes a batch of commands in one write and reads one reply per command
within a deadline from the wire time at the line's rate, so no exchange can block for longer
than its bytes take plus ``reply_timeout_s``. It knows nothing of axes' state: what a command
does to the predicted pose is the caller's, through ``on_write``, run right after the write.

Replies are paired with their commands by sequence, not by guess. The PTU-D46's replies
carry no sequence number, but they are of two forms that identify their kind: a bare ``*``
acknowledges a command, ``* <value>`` answers a query. The link keeps the books: every
command written is owed one reply line, every reply line pays one. An exchange that gives up
(a timeout, garbage, a notice) leaves the replies it did not get *owed* with their kind and
write time; a line that later comes (at once, or 1.5 s late, before or after the replies of
commands written since) pays the oldest owed reply of its own kind, so it is never taken for
another command's: an acknowledgement may stand for another acknowledgement (they say the
same), but no value query is written while a value reply is owed (:meth:`PtuLink.exchange`
first waits for it or for its horizon), so a value is always its own query's; a refusal
(``! ...``, of no kind) read where a query's value is due pays the oldest reply an exchange
gave up on (a command's refusal is the command's). A line with
nothing owed of its kind is stale (counted, dropped). An owed reply older than
``horizon_s`` is lost (counted); a reply later than that would be stale, never misread.

The link is used by one thread at a time (the driver's worker); its counters live in the
driver's :class:`LinkStats`, updated under the driver's lock.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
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
HORIZON_S = 2.0  # an owed reply later than this is taken as lost (a late one is <= 1.5 s)
SILENT_S = 0.4  # replies owed this long without a line since: the unit has stopped answering


@dataclass(frozen=True)
class _Owed:
    """A reply an exchange gave up on: whether it is a value's, when its command left."""

    value: bool
    t: float
    given_up: bool = True  # by an exchange that gave up (else written without waiting)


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
    polls_missed: int = 0
    polls_untimed: int = 0  # answered late: when the unit read its position is not known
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
    late_replies: int = 0
    bytes_out: int = 0
    bytes_in: int = 0
    lost_replies: int = 0
    max_poll_error_steps: float = 0.0
    errors: list[str] = field(default_factory=list)

    def record_tick(self, dt: float) -> None:
        self.ticks += 1
        self.last_link_s = dt
        self.max_link_s = max(self.max_link_s, dt)
        self.mean_link_s += (dt - self.mean_link_s) / self.ticks


# Split, each part would reach into the others: every read feeds the splitter, pays the books
# long: one line's state (port, splitter, owed replies, silence) that every read updates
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
        self.horizon_s = HORIZON_S
        self.silent_s = SILENT_S
        self.unanswered_since: float | None = None  # the first write since the last reply
        self._tx_free = 0.0  # when the bytes written so far have all left
        self._probed: float | None = None  # when a silence was last probed
        self._garbled = 0  # lines that were no reply since the last reply
        self._owed: deque[_Owed] = deque()  # replies given up on, oldest first

    @property
    def char_s(self) -> float:
        return wire_time_s(1, self.baudrate)

    def open(self) -> None:
        """Open the port unless it is open; PtuDisconnected when it cannot be."""
        if self.port is None:
            self.forget_owed()  # what the old port owed will not come on the new one
            self.unanswered_since = None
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

    def _effects(self, chunks: Sequence[bytes], t_w: float) -> list[float]:
        """When each command written at ``t_w`` reaches the unit: its delimiter's arrival,
        behind the bytes of earlier writes still on the wire (a poll written just after a
        speed pair waits for the pair's last byte)."""
        t = max(t_w, self._tx_free)
        out = []
        for ch in chunks:
            t += len(ch) * self.char_s
            out.append(t)
        self._tx_free = t
        return out

    def _read(self, n: int) -> bytes:
        data: bytes = self.port.read(n)
        if data:
            with self._cv:
                self._stats.bytes_in += len(data)
        return data

    def _write(self, data: bytes) -> None:
        self.port.write(data)
        with self._cv:
            self._stats.bytes_out += len(data)

    def write_halt(self) -> None:
        """Write ``H`` without waiting for its reply (after a fault; the port may be it)."""
        self._write(encode(Cmd.HALT))

    # ------------------------------------------------------------ the books
    @property
    def owed(self) -> int:
        """How many replies exchanges gave up on are still to come (or to expire)."""
        return len(self._owed)

    @property
    def value_owed(self) -> bool:
        """Whether a value reply is owed (after expiring those past the horizon): no value
        query may be written until none is."""
        self._expire()
        return any(o.value for o in self._owed)

    def forget_owed(self) -> None:
        """A new port (a replug) or a power-cycled unit: nothing owed any more."""
        self._owed.clear()

    def _expire(self) -> None:
        end = time.monotonic() - self.horizon_s
        n = 0
        while self._owed and self._owed[0].t < end:
            self._owed.popleft()
            n += 1
        if n:
            with self._cv:
                self._stats.lost_replies += n

    def _give_up(self, wanted: Sequence[bool], t_w: float) -> None:
        """The replies of kinds ``wanted`` an exchange did not get are owed from now on."""
        self._owed.extend(_Owed(v, t_w) for v in wanted)

    def _pay(self, value: bool | None) -> _Owed | None:
        """A reply line of kind ``value`` (None: unreadable or an error, any kind; an
        exchange that gave up first, as a speed is never sent where it could be refused)
        pays the oldest owed reply of its kind, which it returns; None when none is owed."""
        if value is None:
            given_up = [i for i, o in enumerate(self._owed) if o.given_up]
            if given_up:
                o = self._owed[given_up[0]]
                del self._owed[given_up[0]]
                with self._cv:
                    self._stats.late_replies += 1
                return o
        # of its kind, one not given up first: a reply on time is an unwaited command's (the
        # replies given up on come later, out of order); taken by an acknowledgement, a
        # given-up command's entry would leave its refusal, when it came, to an unwaited
        # speed's, and a speed's refusal is raised
        owed = sorted(enumerate(self._owed), key=lambda io: io[1].given_up)
        for i, o in owed:
            if value is None or o.value == value:
                del self._owed[i]
                if o.given_up:
                    with self._cv:
                        self._stats.late_replies += 1
                return o
        return None

    # ------------------------------------------------------------ reading what came unasked
    def drain(self) -> None:
        """Take what has arrived unasked: limit notices count, a late reply pays what is
        owed, the rest is stale; so a late reply is never taken for the next command's."""
        port = self.port
        n = port.in_waiting
        if n:
            for line in self._splitter.feed(self._read(n)):
                self._unasked(line)
            end = time.monotonic() + wire_time_s(_LONGEST_LINE, self.baudrate) + 0.002
            while self._splitter.pending and time.monotonic() < end:  # finish the line
                port.timeout = max(0.001, end - time.monotonic())
                for line in self._splitter.feed(self._read(max(1, port.in_waiting))):
                    self._unasked(line)
            if self._splitter.pending:  # a line cut short (no line end): one line all the same
                line = self._splitter.pending.decode("latin-1")
                self._splitter.clear()
                self._unasked(line, ended=False)

    def quiet(self, quiet_s: float, max_s: float, notices: bool = True) -> None:
        """Read what comes until the line has been silent for ``quiet_s`` (at most
        ``max_s``): a banner still printing, late replies (which pay what is owed)."""
        port = self.port
        end = time.monotonic() + max_s
        last = time.monotonic()
        while True:
            now = time.monotonic()
            if now - last >= quiet_s or now >= end:
                break
            port.timeout = max(0.001, min(quiet_s - (now - last), end - now))
            data = self._read(max(1, port.in_waiting))
            if data:
                last = time.monotonic()
                for line in self._splitter.feed(data):
                    self._unasked(line, notices)
        self._splitter.clear()

    def quiet_s(self) -> float:
        """How long a silent line means no more late replies are coming."""
        return max(0.02, wire_time_s(20, self.baudrate))

    def _unasked(self, line: str, notices: bool = True, ended: bool = True) -> None:
        try:
            r = parse_reply(line)
        except ReplyError:
            r = None
        if r is not None and r.echo and notices:
            self._reset(line)
        if r is not None and ended:  # a reply, whole: the unit answers
            self._answered()
        elif ended:  # a line cut short is a reply that did not come; this one came garbled
            self._garbled += 1
        if r is not None and r.kind is Kind.NOTICE:
            if notices:
                self._notice(r)
            return
        kind = None if r is None or r.kind is Kind.ERROR else r.value is not None
        paid = self._pay(kind)
        unwaited = paid is not None and not paid.given_up
        if r is not None and r.kind is Kind.ERROR and unwaited and notices:
            with self._cv:
                self._stats.protocol_errors += 1
            # a command sent without waiting (a speed) was refused: said, not dropped
            raise PtuProtocolError(f"{self.name}: the unit refused a command: '! {r.message}'", r)
        if paid is None:
            with self._cv:
                self._stats.stale_lines += 1

    # ------------------------------------------------------------ commands not waited for
    def send(
        self, cmds: Sequence[Command], on_write: Callable[[list[float]], None] | None = None
    ) -> list[float]:
        """Write commands whose replies are bare acknowledgements without waiting for them
        (a speed pair: the frame's line time is not spent waiting, and a lost reply stalls
        nothing): each is owed from the write, and paid by the acknowledgement that comes;
        a refusal raises when it is read. Returns each command's effect time."""
        port = self.port
        if port is None:
            raise PtuDisconnected(f"{self.name}: not connected")
        try:
            self.drain()
            self.check_answering()
            chunks = [encode(c, a, v) for c, a, v in cmds]
            t_w = time.monotonic()
            self._write(b"".join(chunks))
            self._written(t_w)
        except serial.SerialException as e:
            raise PtuDisconnected(f"{self.name}: port I/O failed: {e}") from e
        effect = self._effects(chunks, t_w)
        with self._cv:
            self._stats.commands_sent += len(cmds)
        self._owed.extend(_Owed(False, t_w, given_up=False) for _ in cmds)
        if on_write is not None:
            on_write(effect)
        return effect

    def listen(self) -> None:
        """Read what has come (acknowledgements of what was sent) and check that the unit
        still answers (:meth:`check_answering`)."""
        if self.port is None:
            raise PtuDisconnected(f"{self.name}: not connected")
        try:
            self.drain()
        except serial.SerialException as e:
            raise PtuDisconnected(f"{self.name}: port I/O failed: {e}") from e
        self.check_answering()

    def check_answering(self) -> None:
        """PtuTimeout when a command was written more than ``silent_s`` ago, not a
        well-formed reply has come since, and a probe (``LE``, harmless, answered at once)
        written then has gone unanswered for ``silent_s`` too: the unit has stopped
        answering (a lost, garbled or late reply is followed by good ones, or by the probe's;
        a hang is told within ``2 x silent_s``)."""
        since = self.unanswered_since
        now = time.monotonic()
        if since is None or now - since <= self.silent_s:
            return
        if self._probed is None or self._probed < since:
            # the last replies may only be late: ask something harmless, answered at once
            self._probed = now
            self.send([(Cmd.LIMITS_ENABLE, None, None)])
            return
        if now - self._probed > self.silent_s:
            if self._garbled:
                with self._cv:
                    self._stats.protocol_errors += 1
                raise PtuProtocolError(
                    f"{self.name}: {self._garbled} garbled lines and no reply for "
                    f"{now - since:.2f} s"
                )
            with self._cv:
                self._stats.timeouts += 1
            raise PtuTimeout(
                f"{self.name}: no reply for {now - since:.2f} s, nor to a probe "
                f"{now - self._probed:.2f} s ago"
            )

    def _answered(self) -> None:
        self.unanswered_since = None
        self._garbled = 0

    def _written(self, t: float) -> None:
        if self.unanswered_since is None:
            self.unanswered_since = t

    def _settle(self) -> None:
        """Wait (reading) until no value reply is owed: it came, or passed the horizon."""
        port = self.port
        while self.value_owed:
            port.timeout = 0.02
            for line in self._splitter.feed(self._read(max(1, port.in_waiting))):
                self._unasked(line)

    def _reset(self, line: str) -> None:
        """A reply with an echo, after the init turned the echo off: the unit was reset (a
        replug, a power cycle) and is back at its factory settings; it is initialised again.
        Nothing owed will come: the reset emptied its queues."""
        self.forget_owed()
        with self._cv:
            self._stats.protocol_errors += 1
        raise PtuProtocolError(
            f"{self.name}: the unit echoes again ({line.strip()!r}): it was reset, "
            "initialising it again"
        )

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
        until: float | None = None,
    ) -> tuple[list[Reply], list[float]]:
        """Send ``cmds`` in one write, read one reply per command.

        Returns the replies and each command's effect time (its delimiter's arrival at the
        unit). ``tolerant`` skips lines that are no reply (echo, banner) instead of calling them
        garbage. ``on_write(effect_times)`` runs right after the write (model updates).
        ``until`` (monotonic) gives up sooner than the reply timeout, though never before the
        bytes' own wire time: a poll between frames waits no longer than the next frame's
        command (what it does not get is owed, as after any timeout).
        """
        port = self.port
        if port is None:
            raise PtuDisconnected(f"{self.name}: not connected")
        wanted = [v is None and c.queryable for c, _, v in cmds]
        try:
            self.drain()
            if any(wanted):
                self._settle()  # a value reply still owed would be taken for this one's
            chunks = [encode(c, a, v) for c, a, v in cmds]
            data = b"".join(chunks)
            c = self.char_s
            n_reply = sum(
                100 if c_ is Cmd.VERSION else 3 if v is not None or not c_.queryable else 14
                for c_, _, v in cmds
            )
            t_w = time.monotonic()
            self._write(data)
            self._written(t_w)
            effect = self._effects(chunks, t_w)
            with self._cv:
                self._stats.commands_sent += len(cmds)
            if on_write is not None:
                on_write(effect)
            deadline = (
                t_w + (len(data) + n_reply) * c * 1.5 + self.reply_timeout_s + extra_timeout_s
            )
            if until is not None:
                deadline = min(deadline, max(until, t_w + (len(data) + n_reply) * c + 0.003))
            replies = self._read_replies(wanted, data, t_w, deadline, tolerant)
            for (cmd, axis, value), r in zip(cmds, replies, strict=True):
                self._check_reply(cmd, axis, value, r)
            return replies, effect
        except serial.SerialException as e:
            raise PtuDisconnected(f"{self.name}: port I/O failed: {e}") from e

    def _read_replies(  # long: the books' rules, line by line, in one place
        self, wanted: list[bool], data: bytes, t_w: float, deadline: float, tolerant: bool
    ) -> list[Reply]:
        """One reply per entry of ``wanted`` (whether it is a value's) to ``data`` (written
        at ``t_w``) by ``deadline``, in order; what is not got is owed when this raises."""
        port = self.port
        count = len(wanted)
        replies: list[Reply] = []
        extended = False

        def give_up() -> None:
            self._give_up(wanted[len(replies) :], t_w)

        while len(replies) < count:
            now = time.monotonic()
            if now >= deadline and not extended and self._splitter.pending:
                # a line under way (an error's sentence is longer than the reply expected):
                # the time of one more long line to finish it
                extended = True
                deadline = now + wire_time_s(_LONGEST_LINE, self.baudrate) + 0.005
            if now >= deadline:
                partial = self._splitter.pending
                self._splitter.clear()
                with self._cv:
                    self._stats.timeouts += 1
                give_up()
                what = f"; partial line {partial!r}" if partial else ""
                raise PtuTimeout(
                    f"{self.name}: {len(replies)} of {count} replies to "
                    f"{data.decode().strip()!r} within {deadline - t_w:.3f} s{what}"
                )
            port.timeout = min(0.02, deadline - now)
            chunk = self._read(max(1, port.in_waiting))
            for line in self._splitter.feed(chunk):
                if len(replies) == count:  # a line after the last one wanted: a late one
                    self._unasked(line)
                    continue
                try:
                    r = parse_reply(line)
                except ReplyError:
                    if tolerant:
                        continue
                    self._garbled += 1
                    if self._owed:  # an earlier command's reply, garbled (the line is FIFO)
                        self._pay(None)
                        continue
                    with self._cv:
                        self._stats.protocol_errors += 1
                    replies.append(Reply(Kind.ERROR, None, "garbage"))  # paid: one line
                    give_up()
                    raise PtuProtocolError(
                        f"{self.name}: garbage {line!r} in reply to {data.decode().strip()!r}"
                    ) from None
                self._answered()
                if r.echo and not tolerant:
                    self._reset(line)
                if r.kind is Kind.NOTICE:
                    give_up()
                    self._notice(r)
                due_value = wanted[len(replies)]
                if r.kind is Kind.ERROR and due_value and any(o.given_up for o in self._owed):
                    # a refusal where a query's value is due: a command's whose exchange gave
                    # up, late, never the query's (a command's own refusal is its, even when
                    # an earlier try's is still to come: a late reply overtakes nothing)
                    self._pay(None)
                    continue
                is_value = r.value is not None
                other_kind = r.kind is Kind.SUCCESS and is_value != wanted[len(replies)]
                if other_kind and self._pay(is_value) is not None:  # owed by another
                    continue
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

    def exchange_retry(
        self, cmds: Sequence[Command], tries: int = 3, **kw: Any
    ) -> tuple[list[Reply], list[float]]:
        """An idempotent exchange, tried up to ``tries`` times after a timeout or garbage
        (at once: what the first try did not get is owed, so its late reply pays that)."""
        for attempt in range(tries):
            try:
                return self.exchange(cmds, **kw)
            except (PtuTimeout, PtuProtocolError) as e:
                if isinstance(e, PtuProtocolError) and e.reply is not None:
                    raise  # a definite answer: retrying would get it again
                if isinstance(e, PtuLimitError) or attempt == tries - 1:
                    raise
                with self._cv:
                    self._stats.retries += 1
        raise AssertionError("unreachable")

    def query(
        self, cmds: Sequence[tuple[Cmd, Axis | None]], **kw: Any
    ) -> tuple[list[Reply], list[float]]:
        """Queries (idempotent: retried once)."""
        return self.exchange_retry([(c, a, None) for c, a in cmds], **kw)
