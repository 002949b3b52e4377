"""An emulated unit served on a pseudo-terminal by a background thread: the I/O loop between
the pty's master side and :class:`oculomotor.hw.emulator.Emulator` (``oculomotor emulate-ptu``
and :func:`oculomotor.hw.emulator.serve_pty`). Kept apart from the unit because it is the one
part that touches file descriptors."""

from __future__ import annotations

import contextlib
import errno
import os
import select
import threading
import time
import tty
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from oculomotor.hw.emulator import Emulator


class PtyServer:
    """An emulator served on a pseudo-terminal by a background thread.

    ``device_path`` is the slave's path (open it with pyserial); the slave is in raw mode
    before anything is written, and the server keeps its own slave descriptor open so a
    client may close and reopen the path (reads of the master would raise EIO otherwise,
    which the thread takes as "no client" and waits).
    """

    def __init__(self, emulator: Emulator, poll_s: float = 0.002):
        self.emulator = emulator
        self._poll_s = poll_s
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.device_path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self.bytes_in = 0
        self.bytes_out = 0
        self._thread = threading.Thread(
            target=self._run, name=f"ptuemu-pty-{self.device_path}", daemon=True
        )
        self._thread.start()

    def _run(self) -> None:
        emu = self.emulator
        while not self._stop.is_set():
            wait = min(self._poll_s, max(0.0, emu.next_event_real() - time.monotonic()))
            try:
                r, _, _ = select.select([self._master], [], [], wait)
            except (OSError, ValueError):
                return
            if r:
                try:
                    data = os.read(self._master, 4096)
                except OSError as e:
                    if e.errno == errno.EIO:  # no slave open: nobody plugged in
                        time.sleep(0.01)
                        continue
                    return
                t = time.monotonic()
                if data:
                    self.bytes_in += len(data)
                    emu.receive(data, t)
            out = emu.take()
            if out:
                self.bytes_out += len(out)
                try:
                    os.write(self._master, out)
                except OSError:
                    time.sleep(0.01)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        for fd in (self._slave, self._master):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> PtyServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
