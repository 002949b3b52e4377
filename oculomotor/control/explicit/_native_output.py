"""Native solvers must not write into our stdout, which may carry JSON.

While they run, file descriptor 1 goes to a temporary file (wurlitzer's ``pipes`` with a file
target: a ``dup2`` and no reader thread, so a solver that prints while holding the GIL cannot
block on a full pipe) and ``sys.stdout`` to a buffer (CasADi routes some native printing
through Python's ``sys.stdout``). What they wrote, less qpOASES's licence notice, is passed on
to stderr afterwards.
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import tempfile
from collections.abc import Iterator

import wurlitzer

# qpOASES prints its licence notice each time a solver object is made, whatever its print
# level: once per law built, into the middle of the progress lines.
_QPOASES_BANNER = re.compile(
    r"\n*qpOASES -- An Implementation of the Online Active Set Strategy\..*?"
    r"for more details\.\n*",
    re.DOTALL,
)


@contextlib.contextmanager
def native_stdout_to_stderr() -> Iterator[None]:
    """Capture native and Python-level stdout while the block runs; pass it to stderr after,
    without qpOASES's licence notice."""
    buffer = io.StringIO()
    with tempfile.TemporaryFile(mode="w+b") as spool:
        try:
            with contextlib.ExitStack() as stack:
                with contextlib.suppress(OSError, ValueError, AttributeError):
                    sys.stdout.flush()
                # no real descriptor 1 (unusual hosts): Python-level capture only
                with contextlib.suppress(OSError, ValueError, AttributeError):
                    stack.enter_context(wurlitzer.pipes(stdout=spool, stderr=None))
                stack.enter_context(contextlib.redirect_stdout(buffer))
                yield
        finally:
            spool.seek(0)
            text = buffer.getvalue() + spool.read().decode(errors="replace")
            text = _QPOASES_BANNER.sub("", text)
            if text.strip():
                sys.stderr.write(text)
                sys.stderr.flush()
