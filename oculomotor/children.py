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
    signal.signal(signal.SIGINT, signal.SIG_IGN)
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
        yield pool
    except BaseException:
        end_pool(pool)
        raise
    pool.shutdown(wait=True)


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
