"""What a PTU-D46 driver does about faults: halt, tell, and come back.

A fault (a timeout, an ``!`` reply, garbage, a limit notice) halts the unit (``H``, written
without waiting for its reply), is recorded as :attr:`Recovery.fault` (the driver is
unhealthy until it is cleared) and asks for a recovery: the whole init again. A lost port is
closed and reopened with a bounded exponential back-off; three failed recoveries in a row
count as a lost port. :meth:`Recovery.guard` runs every job of the worker and turns what it
raises into these reactions.

The worker that owns the unit's state is a :class:`Unit` to this module: it initialises the
unit, brakes its predicted motion after a halt, and drops the velocity pair it has not sent.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Protocol, TypeVar

import serial

from oculomotor.errors import PtuDisconnected, PtuError, PtuProtocolError
from oculomotor.hw.d46 import wire_time_s
from oculomotor.hw.link import LinkStats, PtuLink

log = logging.getLogger("oculomotor.hw")
T = TypeVar("T")
_FIRST_INITS = 3  # tries of the first init


class Unit(Protocol):
    """The part of the worker a recovery acts on (each called with the lock held, except
    :meth:`init`)."""

    def init(self) -> None:
        """Bring the unit to a known state and restart the prediction (on the line)."""

    def halt_written(self, t: float) -> None:
        """A halt was written; it takes effect at ``t``."""

    def drop_pending(self) -> None:
        """Forget the velocity pair not yet sent."""


class Recovery:
    """The fault state of one unit's driver and the reactions to faults.

    ``backoff_s`` is the (first, largest) reconnect delay; ``lock`` and ``stats`` are the
    driver's.
    """

    def __init__(
        self,
        link: PtuLink,
        unit: Unit,
        *,
        backoff_s: tuple[float, float],
        lock: threading.Condition,
        stats: LinkStats,
    ):
        self.link = link
        self.unit = unit
        self.name = link.name
        self.backoff_s = backoff_s
        self.cv = lock
        self.stats = stats
        self.fault: PtuError | None = None  # in force: the driver is unhealthy
        self.last_error: PtuError | None = None
        self.need_recover = False
        self.connected_once = False  # False until the first init has succeeded
        self.next_connect = 0.0  # monotonic time of the next attempt to reopen the port
        self._recover_failures = 0
        self._backoff = backoff_s[0]

    def guard(self, fn: Callable[[], T]) -> T:
        """``fn()``, reacting to what it raises (which is raised on, typed)."""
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

    # ------------------------------------------------------------ the jobs of a recovery
    def connect(self) -> None:
        """Open the port (unless open) and initialise the unit: the first time, up to
        ``_FIRST_INITS`` times (on a line that loses replies an init of some fifty may lose
        more than its exchanges' retries take; a unit that refuses a setting refuses it
        every time, and says so)."""
        self.link.open()
        tries = 1 if self.connected_once else _FIRST_INITS
        for attempt in range(tries):
            try:
                self.unit.init()
                break
            except PtuDisconnected:
                raise
            except PtuProtocolError as e:
                if e.reply is not None or attempt == tries - 1:
                    raise
                log.warning("%s: init failed, again: %s", self.name, e)
            except PtuError as e:
                if attempt == tries - 1:
                    raise
                log.warning("%s: init failed, again: %s", self.name, e)
        with self.cv:
            if self.connected_once:
                self.stats.reconnects += 1
            self.connected_once = True
            self._backoff = self.backoff_s[0]
            self.need_recover = False
            self._recover_failures = 0
            self.fault = None

    def recover(self) -> None:
        """After a fault: the whole init again (a power-cycled unit is back to echo on and
        verbose), which halts, waits for rest and re-reads the position."""
        try:
            self.unit.init()
        except PtuDisconnected:
            raise
        except PtuError:
            with self.cv:
                self._recover_failures += 1
                failures = self._recover_failures
            if failures >= 3:  # the link is dead: reopen it (with back-off)
                raise PtuDisconnected(f"{self.name}: {failures} recoveries failed") from None
            raise
        with self.cv:
            self.need_recover = False
            self._recover_failures = 0
            self.stats.recoveries += 1
            self.fault = None

    # ------------------------------------------------------------ reactions
    def _note_error(self, e: PtuError) -> None:
        with self.cv:
            self.fault = e
            self.last_error = e
            self.stats.faults += 1
            self.stats.errors = [*self.stats.errors[-19:], f"{type(e).__name__}: {e}"]
        log.warning("%s: %s: %s", self.name, type(e).__name__, e)

    def _on_fault(self, e: PtuError) -> None:
        if self.link.port is not None:  # halt first, then tell
            self._send_halt_best_effort()
        self._note_error(e)
        with self.cv:
            self.need_recover = True
            self.unit.drop_pending()

    def _on_disconnect(self, e: PtuError) -> None:
        if self.link.port is not None:
            self._send_halt_best_effort()
        self.link.close()
        self._note_error(e)
        with self.cv:
            self.need_recover = True
            self.unit.drop_pending()
            self.next_connect = time.monotonic() + self._backoff
            self._backoff = min(self._backoff * 2, self.backoff_s[1])

    def _send_halt_best_effort(self) -> None:
        try:
            self.link.write_halt()
            with self.cv:
                self.stats.halts_sent += 1
                self.stats.commands_sent += 1
                self.unit.halt_written(time.monotonic() + wire_time_s(2, self.link.baudrate))
        except Exception as e:  # the port may be the fault
            log.debug("%s: halt after a fault failed: %s", self.name, e)
