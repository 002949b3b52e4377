"""Real-time scheduling for a hardware run, where the operating system grants it.

A frame is 33 ms, and a unit's speed command must leave within a few of them. On a machine
whose cores are busy with other work, an ordinary thread waits its turn: a frame's command
then reaches the unit late, the unit is no longer where the laws' model puts it, and a
saccade planned on the model misses (measured: the two-unit scenario on two factory-like
units with two busy processes on the two cores failed 4 runs of 6; under ``SCHED_FIFO``,
6 of 6 passed and the longest frame fell from 10 to 3 ms). Real units are hardware, which the
host's load does not slow; their emulators, child processes of the run, inherit the
priority, so they too keep time as a unit would.

:func:`realtime_priority` asks for ``SCHED_FIFO`` (root, ``CAP_SYS_NICE`` or an ``rtprio``
limit), else a lower nice value, else runs as it is, and says which it got. Linux's default
real-time throttling (``sched_rt_runtime_us``) leaves 5 % of each second to ordinary
threads, so a runaway loop cannot lock the machine. On exit the calling thread's policy is
put back, and so is that of every thread started meanwhile that is still alive (a solver's
thread pool, say): a run started from a long-lived process (a test session, a notebook) does
not leave it, or any of its threads, at real-time priority.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator

FIFO_PRIORITY = 10  # of 1-99: above every ordinary thread, below the kernel's own (50+)
NICE = -10  # the fallback: about 9 times an ordinary thread's share of a busy core


@contextlib.contextmanager
def realtime_priority(priority: int = FIFO_PRIORITY, nice: int = NICE) -> Iterator[str]:
    """The calling thread (and the threads and processes it starts meanwhile) at real-time
    priority while the block runs. Yields what was granted: ``"SCHED_FIFO 10"``,
    ``"nice -10"`` or ``"normal (...why...)"``."""
    restore = _fifo(priority)
    if restore is not None:
        try:
            yield f"SCHED_FIFO {priority}"
        finally:
            restore()
        return
    restore, why = _nice(nice)
    if restore is not None:
        try:
            yield f"nice {nice}"
        finally:
            restore()
        return
    yield f"normal ({why})"


def _fifo(priority: int) -> Callable[[], None] | None:
    setter = getattr(os, "sched_setscheduler", None)
    if setter is None:
        return None
    try:
        old_policy = os.sched_getscheduler(0)
        old_param = os.sched_getparam(0)
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError):
        return None

    before = _threads()

    def restore() -> None:
        with contextlib.suppress(OSError):
            setter(0, old_policy, old_param)
        # threads started meanwhile that outlive the block (a solver's pool, a library's
        # worker) inherited the policy: they go back to the caller's too
        for tid in _threads() - before:
            with contextlib.suppress(OSError):
                if os.sched_getscheduler(tid) == os.SCHED_FIFO:
                    setter(tid, old_policy, old_param)

    return restore


def _threads() -> set[int]:
    """This process's thread ids (Linux; empty where /proc has none)."""
    try:
        return {int(t) for t in os.listdir("/proc/self/task")}
    except OSError:
        return set()


def _nice(nice: int) -> tuple[Callable[[], None] | None, str]:
    getter, setter = getattr(os, "getpriority", None), getattr(os, "setpriority", None)
    if getter is None or setter is None:
        return None, "this system has no scheduling priorities"
    try:
        old = getter(os.PRIO_PROCESS, 0)
        if old <= nice:
            return None, f"already at nice {old}"
        setter(os.PRIO_PROCESS, 0, nice)
    except OSError as exc:
        return None, f"neither SCHED_FIFO nor nice {nice} permitted: {exc.strerror}"

    def restore() -> None:
        with contextlib.suppress(OSError):
            setter(os.PRIO_PROCESS, 0, old)

    return restore, ""
