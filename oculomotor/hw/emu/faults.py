"""Faults an emulated unit can be made to show, and the log of what it read.

Tests and ``oculomotor emulate-ptu --fault`` switch :class:`Faults` at run time; the unit asks
them how each reply leaves (:meth:`Faults.shape`, :attr:`Faults.reply_delay_s`) and whether a
command runs at all. Kept apart from the command set, which says what a reply is, not how the
line spoils it."""

from __future__ import annotations

import random
from dataclasses import dataclass, field

GARBAGE = b"\x00\xfe#@%\x7f~\xff\r\n"


@dataclass
class LogEntry:
    """One command the unit read: its emulated time, its text, whether it ran."""

    t: float
    text: str
    executed: bool


@dataclass
class Faults:
    """The faults in force (tests switch them at run time).

    ``no_reply``: commands are swallowed (logged, not run, no reply); ``partial``: each reply is
    cut to its first half, no line end; ``garbage``: each reply is replaced by garbage bytes;
    ``reply_delay_s``: each reply leaves this much later.

    A line's faults, each reply drawn on its own (``seed`` makes the draws repeatable; the
    command itself always runs): ``lost`` the probability that a reply never comes,
    ``garbled`` that it comes as garbage, ``late`` that it leaves ``late_s`` later than it
    would (the replies after it do not wait for it).
    """

    no_reply: bool = False
    partial: bool = False
    garbage: bool = False
    reply_delay_s: float = 0.0
    lost: float = 0.0
    garbled: float = 0.0
    late: float = 0.0
    late_s: float = 1.5
    seed: int | None = None
    rng: random.Random = field(default_factory=random.Random, repr=False)

    def __post_init__(self) -> None:
        self.reseed(self.seed)

    def reseed(self, seed: int | None) -> None:
        self.seed = seed
        self.rng = random.Random(seed)

    def shape(self, text: str) -> str:
        """What goes on the line for the reply ``text`` (without its line end)."""
        if self.garbage:
            return GARBAGE.decode("latin-1")
        if self.partial:
            return text[: max(1, len(text) // 2)]
        return text + "\r\n"

    def draw(self, text: str) -> tuple[str | None, float]:
        """The reply ``text`` as the line's drawn faults let it leave: what goes on the line
        (None: lost) and how much later than due."""
        data = self.shape(text)
        delay = self.reply_delay_s
        if self.lost or self.garbled or self.late:
            x = self.rng.random()
            if x < self.lost:
                return None, delay
            if x < self.lost + self.garbled:
                data = GARBAGE.decode("latin-1")
            elif x < self.lost + self.garbled + self.late:
                delay += self.late_s
        return data, delay
