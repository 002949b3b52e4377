"""The typed errors of a pan-tilt unit's driver, shared by its line, its init and its worker.

Every fault the driver meets ends in one of these, so a caller can tell a unit that refused
(:class:`PtuProtocolError`, :class:`PtuLimitError`) from one that did not answer in time
(:class:`PtuTimeout`) or a port that is gone (:class:`PtuDisconnected`).
"""

from __future__ import annotations

from oculomotor.errors import OculomotorError
from oculomotor.hw.d46 import Reply


class PtuError(OculomotorError):
    """Anything that went wrong talking to a pan-tilt unit."""


class PtuTimeout(PtuError):  # noqa: N818 - the name the project asked for
    """No (complete) reply within the bounded time."""


class PtuProtocolError(PtuError):
    """An ``!`` reply, garbage, or a reply that does not match its command (``reply`` is the
    parsed ``!`` reply, None for garbage)."""

    def __init__(self, message: str, reply: Reply | None = None):
        super().__init__(message)
        self.reply = reply


class PtuLimitError(PtuProtocolError):
    """A position limit: the unit refused a position, or stopped an axis at a limit."""


class PtuDisconnected(PtuError):  # noqa: N818 - the name the project asked for
    """The port is gone (cannot be opened, or its I/O failed) or the driver is closed."""


def reply_int(r: Reply, what: str) -> int:
    """The integer value of the reply ``r`` to the query ``what``; PtuProtocolError if none."""
    if not isinstance(r.value, int):
        raise PtuProtocolError(f"{what}: expected an integer, got {r.message!r}", r)
    return r.value
