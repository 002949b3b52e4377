"""pyserial URL handler ``ptuemu://NAME[?baud=9600&banner=1&time_scale=1&profile=manual]``:
an in-process emulated PTU-D46 (:class:`oculomotor.hw.emulator.Emulator`).

``NAME`` picks the emulator in :func:`oculomotor.hw.emulator.emulator_for`'s registry (created
from the query parameters on first use, reused after, so a test can fetch it, inspect it and
inject faults). pyserial finds this module once ``"oculomotor.hw"`` is in
``serial.protocol_handler_packages`` (importing :mod:`oculomotor.hw.driver` puts it there).
"""

from __future__ import annotations

import time
import urllib.parse
from typing import Any

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from oculomotor.hw.emu.profile import profile_named
from oculomotor.hw.emulator import Emulator, emulator_for

_TRUE = {"1", "true", "yes", "on"}


def parse_url(url: str) -> tuple[str, dict[str, Any]]:
    """``(name, emulator keywords)`` of a ``ptuemu://`` URL; SerialException when wrong."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "ptuemu":
        raise SerialException(f"expected a URL 'ptuemu://NAME?baud=..&banner=..', got {url!r}")
    name = (parts.netloc + parts.path).strip("/") or "default"
    kw: dict[str, Any] = {}
    for key, values in urllib.parse.parse_qs(parts.query, keep_blank_values=True).items():
        v = values[-1]
        try:
            if key == "baud":
                kw["baud"] = float(v)
            elif key == "time_scale":
                kw["time_scale"] = float(v)
            elif key == "banner":
                kw["banner"] = v.lower() in _TRUE or v == ""
            elif key == "profile":
                kw["profile"] = profile_named(v)
            else:
                raise ValueError(
                    f"unknown option {key!r} (expected baud, banner, time_scale, profile)"
                )
        except ValueError as e:
            raise SerialException(f"{url!r}: {e}") from None
    return name, kw


class Serial(SerialBase):
    """A pyserial port onto an in-process emulator."""

    def __init__(self, *args: Any, **kwargs: Any):
        self.emulator: Emulator | None = None
        self.is_open: bool = False
        super().__init__(*args, **kwargs)

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        name, kw = parse_url(str(self._port))
        kw.setdefault("baud", self._baudrate)
        emu = emulator_for(name, **kw)
        if emu.vanished:
            raise SerialException(f"could not open port {self._port}: no such device (unplugged)")
        self.emulator = emu
        self.is_open = True

    def close(self) -> None:
        self.is_open = False
        self.emulator = None

    def _reconfigure_port(self) -> None:  # nothing to configure on an emulated line
        pass

    def from_url(self, url: str) -> str:
        parse_url(url)
        return url

    def _emu(self) -> Emulator:
        if not self.is_open or self.emulator is None:
            raise PortNotOpenError()
        if self.emulator.vanished:
            raise SerialException(
                "device reports readiness to read but returned no data (device disconnected?)"
            )
        return self.emulator

    @property
    def in_waiting(self) -> int:
        return self._emu().in_waiting()

    @property
    def out_waiting(self) -> int:
        self._emu()
        return 0

    def read(self, size: int = 1) -> bytes:
        emu = self._emu()
        timeout = self._timeout
        deadline = None if timeout is None else time.monotonic() + timeout
        data = bytearray()
        while len(data) < size:
            data += emu.take(size - len(data))
            if len(data) >= size:
                break
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                break
            wait = min(0.005, emu.next_event_real() - now)
            if deadline is not None:
                wait = min(wait, deadline - now)
            if wait > 0:
                emu.wait(wait)
            emu = self._emu()
        return bytes(data)

    def write(self, data: bytes | bytearray | memoryview) -> int:
        emu = self._emu()
        b = bytes(data)
        emu.receive(b, time.monotonic())
        return len(b)

    def flush(self) -> None:
        self._emu()

    def reset_input_buffer(self) -> None:
        self._emu().discard_ready()

    def reset_output_buffer(self) -> None:
        self._emu()

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True
