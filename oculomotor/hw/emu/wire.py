"""The serial wire of the emulated unit: each byte takes ``10 / baud`` s, in each direction.

Bytes a client writes queue with their arrival times (one character time after the previous
one, or after the write); bytes the unit sends queue with the times they are on the wire. Kept
apart from the unit because it is the transport's timing only: the unit decides what to send
and when, the wire only when each byte gets there."""

from __future__ import annotations

import math
from collections import deque

from oculomotor.hw.d46 import BITS_PER_CHAR


class Wire:
    """Both directions of the line at ``baud``; times in emulated seconds."""

    def __init__(self, baud: float):
        self.baud = float(baud)
        self.incoming: deque[tuple[float, int]] = deque()  # (arrival, byte), client to unit
        self.outgoing: deque[tuple[float, int]] = deque()  # (on the wire at, byte)
        self._in_free = -math.inf
        self._out_free = -math.inf

    @property
    def char_s(self) -> float:
        """Emulated seconds per character on the wire."""
        return BITS_PER_CHAR / self.baud

    def arrive(self, data: bytes, t: float) -> None:
        """Bytes a client wrote at ``t``: each arrives a character time after the previous."""
        c = self.char_s
        for b in data:
            self._in_free = max(self._in_free, t) + c
            self.incoming.append((self._in_free, b))

    def send(self, data: bytes, t: float) -> None:
        """Bytes the unit sends from ``t``: each leaves a character time after the previous."""
        c = self.char_s
        for b in data:
            self._out_free = max(self._out_free, t) + c
            self.outgoing.append((self._out_free, b))

    def take(self, now: float, max_bytes: int | None = None) -> bytes:
        """The output bytes on the wire by ``now`` (at most ``max_bytes``), removed."""
        out = bytearray()
        while (
            self.outgoing
            and self.outgoing[0][0] <= now
            and (max_bytes is None or len(out) < max_bytes)
        ):
            out.append(self.outgoing.popleft()[1])
        return bytes(out)

    def ready(self, now: float) -> int:
        """How many output bytes are on the wire by ``now``."""
        return sum(1 for t, _ in self.outgoing if t <= now)

    def discard_ready(self, now: float) -> None:
        """Drop the output bytes on the wire by ``now``."""
        while self.outgoing and self.outgoing[0][0] <= now:
            self.outgoing.popleft()

    def clear(self) -> None:
        """Both directions emptied (what is in flight is lost)."""
        self.incoming.clear()
        self.outgoing.clear()

    def idle(self) -> None:
        """Forget the timing of past bytes: the next byte is not held behind them."""
        self._in_free = self._out_free = -math.inf
