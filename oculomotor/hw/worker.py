"""The thread that owns a PTU-D46's line: it runs the driver's requests one at a time, sends
the latest velocity pair, polls when the link has time to spare, and handles faults.

Faults (a timeout, an ``!`` reply, garbage, a limit notice, a lost port) halt the unit (``H``)
and make the driver unhealthy (:attr:`PtuWorker.fault`); the worker then recovers by itself
(the whole init again), reopening the port with a bounded exponential back-off after a
disconnect. A relative move is never sent twice: after a timeout its effect is unknown and
the position is re-read.

Everything here runs on the worker thread except :meth:`PtuWorker.submit`,
:meth:`PtuWorker.offer_velocity` and :meth:`PtuWorker.stop`, which the driver calls from the
caller's; the state they share is guarded by one lock, ``cv``.
"""

from __future__ import annotations

import functools
import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from typing import Any, TypeVar

import serial

from oculomotor.hw.d46 import Axis, Cmd, wire_time_s
from oculomotor.hw.faults import PtuDisconnected, PtuError, PtuLimitError, reply_int
from oculomotor.hw.link import Command, LinkStats, PtuLink
from oculomotor.hw.motion import MotionModel
from oculomotor.hw.ptu_init import AXES, AxisInfo, Setting, init_unit

log = logging.getLogger("oculomotor.hw")
T = TypeVar("T")


class PtuWorker:
    """The worker of one :class:`~oculomotor.hw.driver.PtuDriver` (see the driver for the
    parameters); :meth:`start` starts its thread with the first connect and init, whose
    future it returns."""

    def __init__(
        self,
        link: PtuLink,
        *,
        mode: str,
        settings: list[Setting],
        poll_interval_s: float | None,
        lookahead_s: float,
        limit_margin_steps: int,
        backoff_s: tuple[float, float],
        lock: threading.Condition,
        stats: LinkStats,
    ):
        self.link = link
        self.name = link.name
        self.mode = mode
        self.settings = settings
        self.poll_interval_s = poll_interval_s
        self.lookahead_s = lookahead_s
        self.limit_margin_steps = limit_margin_steps
        self.backoff_s = backoff_s
        self.cv = lock
        self.stats = stats
        self.motion = MotionModel()
        self.info: dict[Axis, AxisInfo] = {}
        self.version = ""
        self.fault: PtuError | None = None
        self.last_error: PtuError | None = None
        self.closed = False
        self._need_recover = False
        self._recover_failures = 0
        self._backoff = backoff_s[0]
        self._next_connect = 0.0
        self._stopping = False
        self._requests: deque[tuple[Callable[[], Any], Future[Any]]] = deque()
        self._pending: tuple[int, int] | None = None
        self._last_apply = 0.0
        self._apply_period = 1.0 / 30.0
        self._next_poll = math.inf
        self._connected_once = False
        self._thread = threading.Thread(target=self._run, name=f"ptu-{self.name}", daemon=True)

    # ------------------------------------------------------------ called by the driver
    def start(self) -> Future[None]:
        first: Future[None] = Future()
        self._requests.append((self._connect, first))
        self._thread.start()
        return first

    def submit(self, fn: Callable[[], T], front: bool = False) -> Future[T]:
        """Queue ``fn`` for the worker thread (``front``: before all queued)."""
        fut: Future[T] = Future()
        with self.cv:
            if self.closed:
                fut.set_exception(PtuDisconnected(f"{self.name}: the driver is closed"))
                return fut
            if front:
                self._requests.appendleft((fn, fut))
            else:
                self._requests.append((fn, fut))
            self.cv.notify_all()
        return fut

    def offer_velocity(self, pan_rad_s: float, tilt_rad_s: float) -> tuple[int, int]:
        """Leave the pair of rates for the worker (the latest wins when the previous pair is
        still on the wire); returns it as sent: whole steps/s, clamped."""
        now = time.monotonic()
        out: list[int] = []
        with self.cv:
            if self._last_apply:
                dt = now - self._last_apply
                if 0 < dt < 1.0:
                    self._apply_period += 0.2 * (dt - self._apply_period)
            self._last_apply = now
            t_eff = now + max(self.stats.mean_link_s, wire_time_s(15, self.link.baudrate))
            clamped = False
            for axis, rate in zip(AXES, (pan_rad_s, tilt_rad_s), strict=True):
                v, c = self.motion.clamp(
                    axis, self.info[axis], rate, t_eff, self.limit_margin_steps, self.lookahead_s
                )
                clamped |= c
                out.append(v)
            if clamped:
                self.stats.clamps += 1
            pair = (out[0], out[1])
            sent = self.motion.sent
            if pair != (sent[Axis.PAN], sent[Axis.TILT]) or self._pending:
                if self._pending is not None and self._pending != pair:
                    self.stats.superseded += 1
                self._pending = pair
                self.cv.notify_all()
        return pair

    def stop(self) -> None:
        """Stop the thread, close the port, fail what is still queued."""
        with self.cv:
            self._stopping = True
            self.closed = True
            self.cv.notify_all()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self.link.close()
        with self.cv:
            for _, fut in self._requests:
                if not fut.done():
                    fut.set_exception(PtuDisconnected(f"{self.name}: the driver is closed"))
            self._requests.clear()

    # ------------------------------------------------------------ the thread
    def _run(self) -> None:
        while True:
            with self.cv:
                if self._stopping:
                    return
                job = self._next_job()
                if job is None:
                    continue
            fn, fut = job
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(self._guard(fn))
            except BaseException as e:
                fut.set_exception(e)

    def _next_job(self) -> tuple[Callable[[], Any], Future[Any]] | None:
        """What to do next (the lock held): a request, a reconnect, a recovery, the pending
        velocity pair or a poll, in that order; None after waiting a little for one."""
        if self._requests:
            return self._requests.popleft()
        if self.link.port is None:
            if not self._connected_once:  # the constructor's init failed
                self.cv.wait(0.05)
                return None
            delay = self._next_connect - time.monotonic()
            if delay > 0:
                self.cv.wait(min(delay, 0.05))
                return None
            return (self._connect, Future())
        if self._need_recover:
            return (self._recover, Future())
        if self._pending is not None:
            pair, self._pending = self._pending, None
            return (functools.partial(self.do_velocity, pair), Future())
        if self._poll_allowed():
            return (self.do_poll, Future())
        self.cv.wait(0.01)
        return None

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

    # ------------------------------------------------------------ faults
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
            self._need_recover = True
            self._pending = None

    def _on_disconnect(self, e: PtuError) -> None:
        if self.link.port is not None:
            self._send_halt_best_effort()
        self.link.close()
        self._note_error(e)
        with self.cv:
            self._need_recover = True
            self._pending = None
            self._next_connect = time.monotonic() + self._backoff
            self._backoff = min(self._backoff * 2, self.backoff_s[1])

    def _send_halt_best_effort(self) -> None:
        try:
            self.link.write_halt()
            with self.cv:
                self.stats.halts_sent += 1
                self.stats.commands_sent += 1
                t = time.monotonic() + wire_time_s(2, self.link.baudrate)
                accel = {a: self.info[a].accel if self.info else 2000 for a in AXES}
                self.motion.halted(t, accel)
        except Exception as e:  # the port may be the fault
            log.debug("%s: halt after a fault failed: %s", self.name, e)

    # ------------------------------------------------------------ connect, init, recover
    def _connect(self) -> None:
        self.link.open()
        self._init()
        with self.cv:
            if self._connected_once:
                self.stats.reconnects += 1
            self._connected_once = True
            self._backoff = self.backoff_s[0]
            self._need_recover = False
            self._recover_failures = 0
            self.fault = None

    def _init(self) -> None:
        config = init_unit(self.link, self.mode, self.settings, self._halted_at_init)
        with self.cv:
            self.info = config.info
            self.version = config.version
            self.motion.set_limits(config.info)
        self._resync()
        if self.poll_interval_s is not None:
            self._next_poll = time.monotonic() + self.poll_interval_s

    def _halted_at_init(self) -> None:
        with self.cv:
            self.stats.halts_sent += 1
            self.motion.forget_sent()

    def _resync(self) -> None:
        """Read both positions with the unit at rest and restart the prediction from them."""
        r, eff = self.link.query([(Cmd.POSITION, Axis.PAN), (Cmd.POSITION, Axis.TILT)])
        with self.cv:
            self.stats.resyncs += 1
            for i, a in enumerate(AXES):
                self.motion.restart(a, float(reply_int(r[i], "PP/TP")), eff[i], self.info[a])

    def _recover(self) -> None:
        """After a fault: the whole init again (a power-cycled unit is back to echo on and
        verbose), which halts, waits for rest and re-reads the position."""
        try:
            self._init()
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
            self._need_recover = False
            self._recover_failures = 0
            self.stats.recoveries += 1
            self.fault = None

    # ------------------------------------------------------------ jobs
    def do_halt(self) -> None:
        if self.link.port is None:
            raise PtuDisconnected(f"{self.name}: not connected")

        def model(eff: list[float]) -> None:
            with self.cv:
                self._pending = None
                self.motion.halted(eff[0], {a: self.info[a].accel for a in AXES})

        self.link.exchange_retry([(Cmd.HALT, None, None)], on_write=model)
        with self.cv:
            self.stats.halts_sent += 1

    def do_velocity(self, pair: tuple[int, int]) -> None:
        sent = self.motion.sent
        cmds = [(Cmd.SPEED, a, v) for a, v in zip(AXES, pair, strict=True) if v != sent[a]]
        if not cmds:
            return

        def model(eff: list[float]) -> None:
            with self.cv:
                for (_, a, v), t in zip(cmds, eff, strict=True):
                    self.motion.velocity_sent(a, t, v, self.info[a].accel)

        t0 = time.monotonic()
        retries = self.stats.retries
        self.link.exchange_retry(cmds, on_write=model)
        dt = time.monotonic() - t0
        with self.cv:
            self.stats.record_tick(dt)
            if self.stats.retries != retries:  # did the first try take effect? look
                self._next_poll = time.monotonic()

    def _poll_allowed(self) -> bool:
        now = time.monotonic()
        if now < self._next_poll or self.link.port is None or self.fault is not None:
            return False
        cost = wire_time_s(6 + 2 * 9, self.link.baudrate) + 0.005
        if self._last_apply and now - self._last_apply < 1.0:
            next_cmd = self._last_apply + self._apply_period
            return now + cost < next_cmd - 0.002
        return True

    def do_poll(self) -> tuple[int, int]:
        t0 = time.monotonic()
        r, eff = self.link.query([(Cmd.POSITION, Axis.PAN), (Cmd.POSITION, Axis.TILT)])
        out = (reply_int(r[0], "PP"), reply_int(r[1], "TP"))
        with self.cv:
            self.stats.polls += 1
            self.stats.last_poll_s = time.monotonic() - t0
            for i, a in enumerate(AXES):
                err = self.motion.correct(a, eff[i], out[i])
                self.stats.max_poll_error_steps = max(self.stats.max_poll_error_steps, abs(err))
            if self.poll_interval_s is not None:
                self._next_poll = time.monotonic() + self.poll_interval_s
        return out

    def do_move(self, cmds: Sequence[Command], idempotent: bool, wait: bool) -> None:
        if not cmds:
            return
        for c, a, v in cmds:
            assert a is not None and v is not None
            target = v if c is Cmd.POSITION else self.motion.target(a) + v
            info = self.info[a]
            if not info.lo <= target <= info.hi:
                raise PtuLimitError(
                    f"{self.name}: {a.label} target {target} outside the "
                    f"unit's range [{info.lo}, {info.hi}]"
                )

        def model(eff: list[float]) -> None:
            with self.cv:
                for (c, a, v), t in zip(cmds, eff, strict=True):
                    assert a is not None and v is not None
                    target = v if c is Cmd.POSITION else self.motion.target(a) + v
                    info = self.info[a]
                    self.motion.axes[a].command_position(
                        t, float(target), info.move_speed, info.accel
                    )

        if idempotent:
            self.link.exchange_retry(cmds, on_write=model)
        else:
            self.link.exchange(cmds, on_write=model)  # never twice: a timeout leaves it unknown
        if wait:
            end = self.motion.settle_time()
            self.link.exchange(
                [(Cmd.AWAIT, None, None)], extra_timeout_s=max(0.0, end - time.monotonic()) + 0.2
            )
