"""A PTU-D46 driver on pyserial: one port, one worker thread, a predicted state.

:class:`PtuDriver` opens any :func:`serial.serial_for_url` address (a device path, or
``ptuemu://NAME`` for the in-process emulator), initialises the unit (``ED FT``, resolutions,
limits, speed bound, acceleration, version, control mode) and then serves velocity commands
from the frame loop without ever blocking it: :meth:`PtuDriver.set_velocity` rounds and clamps
the rates, leaves them for the worker (the latest wins when the previous pair is still on the
wire) and returns at once; the worker writes the pair and does not wait for its
acknowledgements (the link's books pay them as they come). The position is *predicted* from
the commands, from the time each takes effect (its bytes' arrival, behind what is still on
the wire), and polled between the commands (``poll_interval_s``, only when the poll ends
before the next command is due); the observer in :mod:`.motion` fuses the two.

Faults (a unit that stops answering, an ``!`` reply, garbage, a limit notice, a reset unit, a
lost port) halt the unit (``H``) and make the driver unhealthy; the worker then recovers by
itself (the whole init again), reopening the port with a bounded exponential back-off after
a disconnect. A relative move is never sent twice: after a timeout its effect is unknown and
the position is re-read.

The driver is this facade over cooperating parts, each with one job:

* :mod:`.link` - the line: one write per batch of commands, one reply each within a deadline
  from the wire time, retries of an idempotent exchange, replies paired by sequence;
* :mod:`.ptu_init` - the settings asked for and the init sequence, and what it reads back;
* :mod:`.motion` - the pose predicted from the commands, and the software limit check;
* :mod:`.worker` - the thread that runs the jobs in turn (requests, the latest velocity pair,
  polls);
* :mod:`.recovery` - what a fault does: halt, the fault state, re-init and reconnect;
* :mod:`.faults` - the typed errors.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Mapping
from concurrent.futures import Future
from dataclasses import replace
from typing import Any, TypeVar

import serial

from oculomotor.errors import PtuDisconnected, PtuError, PtuLimitError, PtuProtocolError, PtuTimeout
from oculomotor.hw.d46 import Axis, Cmd, Resolution, wire_time_s
from oculomotor.hw.link import LinkStats, PtuLink
from oculomotor.hw.motion import safe_speed
from oculomotor.hw.ptu_init import AXES, AxisInfo, Change, unit_settings
from oculomotor.hw.worker import PtuWorker

if "oculomotor.hw" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("oculomotor.hw")

T = TypeVar("T")

__all__ = [
    "AXES",
    "AxisInfo",
    "Change",
    "LinkStats",
    "PtuDisconnected",
    "PtuDriver",
    "PtuError",
    "PtuLimitError",
    "PtuProtocolError",
    "PtuTimeout",
    "safe_speed",
]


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
        self.settings = unit_settings(accel_steps_s2, upper_speed_steps_s)
        self.baudrate = baudrate
        self.mode = mode
        self.reply_timeout_s = reply_timeout_s
        self.poll_interval_s = poll_interval_s
        self.lookahead_s = lookahead_s
        self.limit_margin_steps = limit_margin_steps
        self.backoff_s = backoff_s
        self._cv = threading.Condition(threading.RLock())
        self._stats = LinkStats()
        link = PtuLink(
            self.name, url, baudrate, reply_timeout_s, serial_factory, self._cv, self._stats
        )
        self._worker = PtuWorker(
            link,
            mode=mode,
            settings=self.settings,
            poll_interval_s=poll_interval_s,
            lookahead_s=lookahead_s,
            limit_margin_steps=limit_margin_steps,
            backoff_s=backoff_s,
            lock=self._cv,
            stats=self._stats,
        )
        first = self._worker.start()
        try:
            first.result(timeout=open_timeout_s)
        except BaseException as e:
            self._worker.stop()
            if isinstance(e, PtuError):
                raise
            raise PtuTimeout(f"{self.name}: init did not finish within {open_timeout_s} s") from e

    # ------------------------------------------------------------ state
    @property
    def info(self) -> dict[Axis, AxisInfo]:
        """What the last init read back of each axis."""
        return self._worker.info

    @property
    def version(self) -> str:
        """The unit's version banner, as the last init read it."""
        return self._worker.version

    @property
    def changes(self) -> tuple[Change, ...]:
        """What the last init changed on the unit (the lower speed bound lowered, the plant's
        acceleration and speed bound set), each with the value it had before."""
        return self._worker.changes

    @property
    def last_error(self) -> PtuError | None:
        """The last fault met (kept after recovery)."""
        return self._worker.recovery.last_error

    @property
    def char_s(self) -> float:
        return wire_time_s(1, self.baudrate)

    @property
    def healthy(self) -> bool:
        with self._cv:
            w = self._worker
            return w.recovery.fault is None and w.link.port is not None and not w.closed

    @property
    def fault(self) -> PtuError | None:
        """The fault in force (None once the driver has recovered)."""
        with self._cv:
            return self._worker.recovery.fault

    @property
    def stats(self) -> LinkStats:
        with self._cv:
            return replace(self._stats, errors=list(self._stats.errors))

    def prediction_errors(self) -> dict[Axis, list[float]]:
        """Each axis's pose error (measured less predicted, steps) at every poll so far."""
        with self._cv:
            return {a: list(e) for a, e in self._worker.motion.errors.items()}

    def prediction_error_times(self) -> dict[Axis, list[float]]:
        """When each of :meth:`prediction_errors` was read (its query's arrival, monotonic)."""
        with self._cv:
            return {a: list(t) for a, t in self._worker.motion.error_times.items()}

    def clear_prediction_errors(self) -> None:
        """Forget the errors so far (a run reports its own, not its slew's)."""
        with self._cv:
            motion = self._worker.motion
            for e in (*motion.errors.values(), *motion.error_times.values()):
                e.clear()

    @property
    def instant_seen(self) -> dict[Axis, bool]:
        """Whether each axis's pose follows the hypothesis of instant speed changes."""
        with self._cv:
            return dict(self._worker.motion.instant_seen)

    def resolution(self, axis: Axis) -> Resolution:
        return self.info[axis].resolution

    def predicted(self, t: float | None = None) -> dict[Axis, tuple[float, float]]:
        """Each axis's predicted ``(position, velocity)`` in steps and steps/s at ``t``
        (monotonic; default now)."""
        t = time.monotonic() if t is None else t
        with self._cv:
            return self._worker.motion.at(t)

    def predicted_rad(self, t: float | None = None) -> dict[Axis, tuple[float, float]]:
        steps = self.predicted(t)
        return {
            a: (self.info[a].resolution.to_rad(p), self.info[a].resolution.to_rad(v))
            for a, (p, v) in steps.items()
        }

    # ------------------------------------------------------------ commands
    def set_velocity(self, pan_rad_s: float, tilt_rad_s: float) -> tuple[float, float]:
        """Command signed rates (rad/s, the unit's own frame); never blocks on the wire.
        Returns the rates actually commanded: whole steps/s, within the speed bound and the
        software limits."""
        if self._worker.closed:
            raise PtuDisconnected(f"{self.name}: the driver is closed")
        if self.mode != "velocity":
            raise PtuError(f"{self.name}: set_velocity needs mode 'velocity', got {self.mode!r}")
        pan, tilt = self._worker.offer_velocity(pan_rad_s, tilt_rad_s)
        return (
            self.info[Axis.PAN].resolution.to_rad(pan),
            self.info[Axis.TILT].resolution.to_rad(tilt),
        )

    def halt(self, wait: bool = True, timeout_s: float = 2.0) -> None:
        """Stop both axes (``H``); with ``wait`` raise the typed error if it failed."""
        fut = self._worker.submit(self._worker.do_halt, front=True)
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
        job = self._worker.submit(lambda: self._worker.do_move(cmds, True, wait))
        self._result(job, timeout_s or 30.0)

    def move_by(
        self, pan: int = 0, tilt: int = 0, *, wait: bool = True, timeout_s: float | None = None
    ) -> None:
        """Relative move (steps; ``PO`` / ``TO``; position mode). NEVER retried: after a
        timeout its effect is unknown, so the driver halts and re-reads the position."""
        self._check_position_mode()
        cmds = [(Cmd.OFFSET, a, v) for a, v in zip(AXES, (pan, tilt), strict=True) if v]
        job = self._worker.submit(lambda: self._worker.do_move(cmds, False, wait))
        self._result(job, timeout_s or 30.0)

    def query_position(self, timeout_s: float = 2.0) -> tuple[int, int]:
        """Read both positions (steps); also corrects the prediction."""
        return self._result(self._worker.submit(self._worker.do_poll), timeout_s)

    def request_position(self) -> Future[tuple[int, int] | None]:
        """Read both positions (steps) once, correcting the prediction, without waiting: the
        future's result is None when the reply did not come clean (not a fault: ask again).
        The worker first waits out a value reply still owed (a late one: 1.5 s)."""
        return self._worker.submit(self._worker.do_measure)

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
        if self._worker.closed:
            return
        with contextlib.suppress(Exception):
            if self._worker.link.port is not None:
                self.halt(wait=True, timeout_s=1.0)
        self._worker.stop()

    def __enter__(self) -> PtuDriver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ plumbing
    def _check_position_mode(self) -> None:
        if self.mode != "position":
            raise PtuError(f"{self.name}: moves need mode 'position', got {self.mode!r}")

    def _result(self, fut: Future[T], timeout_s: float) -> T:
        try:
            return fut.result(timeout=timeout_s)
        except TimeoutError:
            raise PtuTimeout(f"{self.name}: no result within {timeout_s} s") from None
