"""Faults an emulated unit can be made to show, and the log of what it read.

Tests and ``oculomotor emulate-ptu --fault`` switch :class:`Faults` at run time; the unit asks
them how each reply leaves (:meth:`Faults.shape`, :attr:`Faults.reply_delay_s`) and whether a
command runs at all. Kept apart from the command set, which says what a reply is, not how the
line spoils it."""

from __future__ import annotations

from dataclasses import dataclass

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
    """

    no_reply: bool = False
    partial: bool = False
    garbage: bool = False
    reply_delay_s: float = 0.0

    def shape(self, text: str) -> str:
        """What goes on the line for the reply ``text`` (without its line end)."""
        if self.garbage:
            return GARBAGE.decode("latin-1")
        if self.partial:
            return text[: max(1, len(text) // 2)]
        return text + "\r\n"
