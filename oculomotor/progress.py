"""Where progress lines go: a stream, None (silent) or :data:`STDERR`.

:data:`STDERR` means the process's ``sys.stderr`` *when the line is written*. A default of
``sys.stderr`` itself would be bound when the module is imported, so a stderr replaced later
(pytest's capture, a notebook, a caller's redirect) would never see the lines.
"""

from __future__ import annotations

import sys
from typing import TextIO


class _Stderr:
    def __repr__(self) -> str:
        return "STDERR"


STDERR = _Stderr()
Stream = TextIO | None | _Stderr


def resolve(stream: Stream) -> TextIO | None:
    """The stream to write to now (None: silent)."""
    return sys.stderr if isinstance(stream, _Stderr) else stream
