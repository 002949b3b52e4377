"""Helpers of a pan-tilt unit's driver for its faults. The typed errors themselves
(:class:`~oculomotor.errors.PtuError` and its kinds) live in :mod:`oculomotor.errors`, with
every other error of the project.
"""

from __future__ import annotations

from oculomotor.errors import PtuProtocolError
from oculomotor.hw.d46 import Reply


def reply_int(r: Reply, what: str) -> int:
    """The integer value of the reply ``r`` to the query ``what``; PtuProtocolError if none."""
    if not isinstance(r.value, int):
        raise PtuProtocolError(f"{what}: expected an integer, got {r.message!r}", r)
    return r.value
