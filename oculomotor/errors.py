"""One error hierarchy for the whole project.

Every message says what was expected, what came, and where (file, key, line when known).
"""

from __future__ import annotations

from pathlib import Path


class OculomotorError(Exception):
    """Base of every error the project raises on purpose."""


class ConfigError(OculomotorError):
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
