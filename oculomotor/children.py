"""Worker processes that end with the process that started them.

A law build, a sweep and a report run on process pools. Before this module, ``kill -9`` of
the parent left its workers building for a minute and more (nothing told them), SIGTERM or
Ctrl-C waited for them in the pool's ``shutdown(wait=True)``, and a Ctrl-C in the terminal
(which reaches the whole process group) printed a traceback from every worker.

:func:`worker_pool` is the one way the project starts a pool. Its workers

- ignore SIGINT: the parent alone decides what an interrupt does, and ends them;
- die with the parent: on Linux the kernel sends them SIGTERM when it dies
  (``PR_SET_PDEATHSIG``), and everywhere a watchdog thread polls ``os.getppid()`` every
  :data:`WATCH_S` seconds and exits when the parent is gone (``kill -9`` included);

and a pool left by an exception (KeyboardInterrupt, the SIGTERM of :mod:`oculomotor.cli`, an
error) is ended without waiting: pending work cancelled, workers terminated, then killed
after :data:`GRACE_S` seconds.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor

__all__ = ["GRACE_S", "WATCH_S", "end_pool", "worker_pool"]

WATCH_S = 0.5  # how often a worker looks whether its parent is alive
GRACE_S = 2.0  # how long terminated workers get before they are killed
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """A pool worker's initializer (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # it is born so (_start_all); kept so
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError, TypeError):
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _start_worker(parent: int, init: Callable[..., None] | None, initargs: tuple) -> None:
    """A pool worker's initializer: it dies with its parent, then runs the pool's own."""
    _die_with_parent(parent)
    if init is not None:
        init(*initargs)


@contextlib.contextmanager
def worker_pool(
    workers: int, init: Callable[..., None] | None = None, initargs: tuple = ()
) -> Iterator[ProcessPoolExecutor]:
    """A spawned process pool of ``workers`` (fork under threads, as tqdm and numba start, is
    unsafe) whose workers end with this process; ended at once when the block raises.
    ``init(*initargs)`` runs in each worker as it starts (a queue handed over there, say:
    spawn-context queues pass to workers this way, not as task arguments)."""
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(os.getpid(), init, initargs),
    )
    try:
        _start_all(pool, workers)
        yield pool
    except BaseException:
        end_pool(pool)
        raise
    pool.shutdown(wait=True)


def _start_all(pool: ProcessPoolExecutor, workers: int) -> None:
    """Start every worker now, each born ignoring SIGINT: a spawned worker is a new
    interpreter that takes a second or more to reach its initializer, and a Ctrl-C to the
    process group in that second printed a KeyboardInterrupt traceback from it. An ignored
    signal stays ignored across fork and exec (and Python then installs no handler for it),
    so the workers are spawned while this process ignores SIGINT; it blocks the signal
    meanwhile, so that a Ctrl-C of those milliseconds waits (Linux keeps a blocked signal
    pending whatever its action) and reaches this process's own handler when it is
    restored. Off the main thread, where the action cannot be changed, the workers start
    as they come."""
    main = threading.current_thread() is threading.main_thread()
    if main:
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        old_action = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        for _ in range(workers):  # a pool spawns a worker per submit while none is idle
            pool.submit(int)
    finally:
        if main:
            signal.signal(signal.SIGINT, old_action)
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)


def end_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel ``pool``'s pending work and end its workers now: SIGTERM, then SIGKILL for any
    still alive after :data:`GRACE_S` (the CLI ignores a second Ctrl-C meanwhile)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(OSError, ValueError):
            p.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + GRACE_S
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AssertionError):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)
