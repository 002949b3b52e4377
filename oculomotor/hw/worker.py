"""The thread that owns a PTU-D46's line: it runs the driver's requests one at a time, sends
the latest velocity pair, and polls the position when the link has time to spare.

Every job runs under :meth:`~oculomotor.hw.recovery.Recovery.guard`, which halts the unit
and schedules a recovery when one fails; the recovery's jobs (reconnect, re-init) come before
anything else the worker would do next. A relative move is never sent twice: after a timeout
its effect is unknown and the position is re-read.

Everything here runs on the worker thread except :meth:`PtuWorker.submit`,
:meth:`PtuWorker.offer_velocity` and :meth:`PtuWorker.stop`, which the driver calls from the
caller's; the state they share is guarded by one lock, ``cv``.
"""

from __future__ import annotations

import functools
import math
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from typing import Any, TypeVar

from oculomotor.errors import PtuDisconnected, PtuLimitError, PtuProtocolError, PtuTimeout
from oculomotor.hw.d46 import Axis, Cmd, wire_time_s
from oculomotor.hw.faults import reply_int
from oculomotor.hw.link import Command, LinkStats, PtuLink
from oculomotor.hw.motion import MotionModel
from oculomotor.hw.ptu_init import AXES, AxisInfo, Change, Setting, init_unit
from oculomotor.hw.recovery import Recovery

T = TypeVar("T")
_POLLS_MISSED = 5  # periodic polls in a row without an answer: the unit has stopped answering
# A poll answered this much later than the recent ones was read at a time not known to
# within it (a busy unit, or a busy machine for an emulator: 3-6 ms late gave 3-5 steps at
# 730 steps/s, and the next poll as much the other way once corrected): where the reading is
# off the pose by no more than the motion over that lag, it corrects nothing and is not
# counted.
POLL_LATE_S = 0.003


# long: the jobs of the one thread that owns a unit's line, over the state they share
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
        self.cv = lock
        self.stats = stats
        self.motion = MotionModel()
        self.info: dict[Axis, AxisInfo] = {}
        self.version = ""
        self.changes: tuple[Change, ...] = ()
        self.recovery = Recovery(link, self, backoff_s=backoff_s, lock=lock, stats=stats)
        self.closed = False
        self._stopping = False
        self._requests: deque[tuple[Callable[[], Any], Future[Any]]] = deque()
        self._pending: tuple[int, int] | None = None
        self._last_apply = 0.0
        self._apply_period = 1.0 / 30.0
        self._next_poll = math.inf
        self.polls_missed = 0
        self._poll_lags: deque[float] = deque(maxlen=15)
        self._last_listen = 0.0
        self._thread = threading.Thread(target=self._run, name=f"ptu-{self.name}", daemon=True)

    # ------------------------------------------------------------ called by the driver
    def start(self) -> Future[None]:
        first: Future[None] = Future()
        self._requests.append((self.recovery.connect, first))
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
                fut.set_result(self.recovery.guard(fn))
            except BaseException as e:
                fut.set_exception(e)

    def _next_job(self) -> tuple[Callable[[], Any], Future[Any]] | None:
        """What to do next (the lock held): a request, a reconnect, a recovery, the pending
        velocity pair or a poll, in that order; None after waiting a little for one."""
        if self._requests:
            return self._requests.popleft()
        rec = self.recovery
        if self.link.port is None:
            if not rec.connected_once:  # the constructor's init failed
                self.cv.wait(0.05)
                return None
            delay = rec.next_connect - time.monotonic()
            if delay > 0:
                self.cv.wait(min(delay, 0.05))
                return None
            return (rec.connect, Future())
        if rec.need_recover:
            return (rec.recover, Future())
        if self._pending is not None:
            pair, self._pending = self._pending, None
            return (functools.partial(self.do_velocity, pair), Future())
        if self._poll_allowed():
            return (self.do_periodic_poll, Future())
        listen = self.link.owed or self.link.unanswered_since is not None
        if listen and time.monotonic() - self._last_listen > 0.01:
            self._last_listen = time.monotonic()
            return (self.link.listen, Future())
        self.cv.wait(0.01)
        return None

    # ------------------------------------------------------------ the unit, to its recovery
    def init(self) -> None:
        """The init sequence (:func:`~oculomotor.hw.ptu_init.init_unit`), then the
        prediction restarted from the position read at rest."""
        config = init_unit(self.link, self.mode, self.settings, self._halted_at_init)
        with self.cv:
            self.info = config.info
            self.version = config.version
            self.changes = config.changes
            self.motion.set_limits(config.info)
        self._resync()
        if self.poll_interval_s is not None:
            self._next_poll = time.monotonic() + self.poll_interval_s

    def halt_written(self, t: float) -> None:
        """A halt takes effect at ``t``: the axes brake (at 2000 steps/s^2 before an init)."""
        accel = {a: self.info[a].accel if self.info else 2000 for a in AXES}
        self.motion.halted(t, accel)

    def drop_pending(self) -> None:
        """Forget the velocity pair not yet sent (after a fault)."""
        self._pending = None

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
        todo = [(a, v) for a, v in zip(AXES, pair, strict=True) if v != sent[a]]
        if not todo:
            return
        # a unit with a lower speed bound may refuse even PS0: stop such an axis with HP / HT
        cmds: list[Command] = [
            (Cmd.HALT_AXIS, a, None)
            if v == 0 and self.info[a].lower_speed > 0
            else (Cmd.SPEED, a, v)
            for a, v in todo
        ]

        def model(eff: list[float]) -> None:
            with self.cv:
                for (a, v), t in zip(todo, eff, strict=True):
                    self.motion.velocity_sent(a, t, v, self.info[a].accel)

        t0 = time.monotonic()
        self.link.send(cmds, on_write=model)  # acknowledgements paid as they come
        dt = time.monotonic() - t0
        with self.cv:
            self.stats.record_tick(dt)

    def _poll_allowed(self) -> bool:
        now = time.monotonic()
        if now < self._next_poll or self.link.port is None or self.recovery.fault is not None:
            return False
        if self.link.value_owed:  # its late reply would be taken for this poll's: not yet
            return False
        cost = wire_time_s(6 + 2 * 9, self.link.baudrate) + 0.005
        if self._last_apply and now - self._last_apply < 1.0:
            next_cmd = self._last_apply + self._apply_period
            return now + cost < next_cmd - 0.002
        return True

    def do_periodic_poll(self) -> tuple[int, int] | None:
        """A poll the prediction can do without: one that gets no clean answer is owed and
        skipped (the next comes at its time), unless ``_POLLS_MISSED`` in a row are (then the
        unit has stopped answering: the fault is raised)."""
        try:
            out = self._poll(tries=1, until=self._next_command())
        except (PtuTimeout, PtuProtocolError) as e:
            if isinstance(e, PtuProtocolError) and e.reply is not None:
                raise
            with self.cv:
                self.polls_missed += 1
                self.stats.polls_missed += 1
                if self.poll_interval_s is not None:
                    self._next_poll = time.monotonic() + self.poll_interval_s
                if self.polls_missed < _POLLS_MISSED:
                    return None
            raise
        with self.cv:
            self.polls_missed = 0
        return out

    def do_poll(self) -> tuple[int, int]:
        return self._poll(tries=3)

    def do_measure(self) -> tuple[int, int] | None:
        """One poll that may go unanswered (None: a reply lost, late or garbled; its late
        reply is owed as any other's), for a caller that tries again at its own pace."""
        try:
            return self._poll(tries=1)
        except (PtuTimeout, PtuProtocolError) as e:
            if isinstance(e, PtuProtocolError) and e.reply is not None:
                raise
            with self.cv:
                self.stats.polls_missed += 1
            return None

    def _next_command(self) -> float | None:
        """When the frames' next velocity pair is due (None: no frames are running). A
        periodic poll waits no longer for its reply: one 1.5 s late held the worker for the
        reply timeout (113 ms at 9600 baud), three frames whose pairs waited behind it, and a
        saccade that went on at its old rate for them overshot (10 % late replies: an eye
        lost in half the runs)."""
        with self.cv:
            if not self._last_apply or time.monotonic() - self._last_apply > 1.0:
                return None
            return self._last_apply + self._apply_period + 0.005

    def _poll(self, tries: int, until: float | None = None) -> tuple[int, int]:
        t0 = time.monotonic()
        r, eff = self.link.exchange_retry(
            [(Cmd.POSITION, Axis.PAN, None), (Cmd.POSITION, Axis.TILT, None)],
            tries=tries,
            until=until,
        )
        # from the last query's arrival to its reply's end, over the recent polls' median
        # (what the learnt delay is made of): how much later than usual the unit may have
        # read its position
        lag = time.monotonic() - eff[-1]
        self._poll_lags.append(lag)
        late = lag - statistics.median(self._poll_lags)
        out = (reply_int(r[0], "PP"), reply_int(r[1], "TP"))
        with self.cv:
            self.stats.polls += 1
            self.stats.last_poll_s = time.monotonic() - t0
            m = self.motion
            untimed = late > POLL_LATE_S and all(
                m.explained_by_lag(a, eff[i], out[i], late) for i, a in enumerate(AXES)
            )
            self.stats.polls_untimed += untimed
            for i, a in enumerate(() if untimed else AXES):
                err = m.correct(a, eff[i], out[i])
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
                    for m in (self.motion.axes[a], self.motion.instant[a]):  # moves ramp
                        m.command_position(t, float(target), info.move_speed, info.accel)

        if idempotent:
            self.link.exchange_retry(cmds, on_write=model)
        else:
            self.link.exchange(cmds, on_write=model)  # never twice: a timeout leaves it unknown
        if wait:
            end = self.motion.settle_time()
            self.link.exchange(
                [(Cmd.AWAIT, None, None)], extra_timeout_s=max(0.0, end - time.monotonic()) + 0.2
            )
