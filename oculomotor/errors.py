"""One error hierarchy for the whole project, and the only module that defines errors.

Every message says what was expected, what came, and where (file, key, line when known). As in
python-control's ``exception.py``, an error that is a kind of builtin error also subclasses it
(a :class:`ConfigError` is a ``ValueError``), so ``except ValueError`` around a call keeps
working, and ``except OculomotorError`` catches everything the project raises on purpose.

::

    OculomotorError
    +-- ConfigError (ValueError)            a file, key, argument or object is wrong
    |   +-- EncodeError                     a PTU command cannot be encoded
    +-- ReplyError (ValueError)             a line is not a reply of a PTU
    +-- ControllerBuildError                a controller cannot be built
    +-- SimulationError                     the hybrid simulation cannot continue
    +-- PtuError                            talking to a pan-tilt unit failed
    |   +-- PtuTimeout, PtuDisconnected
    |   +-- PtuProtocolError
    |       +-- PtuLimitError
    +-- HardwareError                       a unit failed during a real-time run
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from oculomotor.hw.d46 import Reply


class OculomotorError(Exception):
    """Base of every error the project raises on purpose."""


class ConfigError(OculomotorError, ValueError):
    """A configuration file or object is wrong.

    Parameters
    ----------
    message : what is wrong, including what was expected and what came.
    file : the file the value came from, if any.
    key : dotted key path inside the file, e.g. ``targets[0].azimuth.kind``.
    """

    def __init__(self, message: str, *, file: str | Path | None = None, key: str | None = None):
        self.file = str(file) if file is not None else None
        self.key = key
        self.detail = message
        where = []
        if self.file is not None:
            where.append(self.file)
        if key is not None:
            where.append(f"key '{key}'")
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class ControllerBuildError(OculomotorError):
    """A controller cannot be built from its configuration (empty set, failed check, ...)."""


class SimulationError(OculomotorError):
    """The hybrid simulation cannot continue (e.g. a Zeno loop of transitions)."""


# --- hardware (oculomotor.hw) ----------------------------------------------------------------


class EncodeError(ConfigError):
    """A command cannot be encoded: an argument is missing, extra, or of the wrong kind."""


class ReplyError(OculomotorError, ValueError):
    """A line is not a reply of the unit (no ``*`` / ``!`` marker)."""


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


class HardwareError(OculomotorError):
    """A unit failed during a real-time run (the run stopped; every unit was halted)."""
