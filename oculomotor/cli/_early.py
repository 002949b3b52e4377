"""Ctrl-C and SIGTERM while the command's own modules are still being imported.

:func:`oculomotor.cli.main` handles both from its first line; before it, a Ctrl-C in the first
half second (``oculomotor run ...`` pressed and regretted) printed a traceback from whichever
import it fell in. Imported first by :mod:`oculomotor.cli`, this module sets a handler that
prints the same one line and ends with the same code, only when this process is the command
itself (``python -m oculomotor.cli`` or the ``oculomotor`` script): a program that imports
the package keeps its own handlers. Python's own start (before any of this runs) is not
covered."""

import os
import signal
import sys


def _early(signum: int, frame: object) -> None:  # pragma: no cover - a matter of timing
    terminated = signum == signal.SIGTERM
    os.write(2, b"terminated; " if terminated else b"interrupted; ")
    os.write(2, b"nothing was written as complete\n")
    os._exit(143 if terminated else 130)


def _is_the_command() -> bool:
    argv0 = sys.argv[0] if sys.argv else ""
    return argv0 == "-m" or os.path.basename(argv0) == "oculomotor"


if _is_the_command():
    signal.signal(signal.SIGINT, _early)
    signal.signal(signal.SIGTERM, _early)
