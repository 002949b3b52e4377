"""Where progress goes (a stream, None for silent, or :data:`STDERR`), and the bars.

Bars are tqdm's (it already handles throttling, terminal width and non-terminals, which
the hand-written ``\r`` lines did not).

:data:`STDERR` means the process's ``sys.stderr`` *when the line is written*. A default of
``sys.stderr`` itself would be bound when the module is imported, so a stderr replaced later
(pytest's capture, a notebook, a caller's redirect) would never see the lines.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from typing import Any, TextIO


class _Stderr:
    def __repr__(self) -> str:
        return "STDERR"


STDERR = _Stderr()
Stream = TextIO | None | _Stderr


def resolve(stream: Stream) -> TextIO | None:
    """The stream to write to now (None: silent)."""
    return sys.stderr if isinstance(stream, _Stderr) else stream


class BuildBar:
    """Progress of one explicit-law build: a tqdm bar of regions found (with the facet pieces
    still pending) while the solver runs, then one summary line. Silent on a cache hit or
    when ``stream`` is None."""

    def __init__(self, stream: TextIO | None, label: str):
        self.stream = stream
        self.label = label
        self._bar: Any = None

    def regions(self, n_regions: int, pending: int) -> None:
        """The solver's progress callback."""
        if self.stream is None:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                desc=f"  {self.label}",
                unit=" regions",
                file=self.stream,
                mininterval=0.25,
                leave=False,
                dynamic_ncols=True,
            )
        self._bar.set_postfix_str(f"{pending} facet pieces pending", refresh=False)
        self._bar.update(n_regions - self._bar.n)

    def done(self, n_regions: int, seconds: float, complete: bool, from_cache: bool) -> None:
        self.close()
        if self.stream is None or from_cache:
            return
        flag = "" if complete else " (INCOMPLETE)"
        self.stream.write(f"  {self.label:<18} {n_regions:7d} regions in {seconds:.1f} s{flag}\n")
        self.stream.flush()

    def start(self) -> None:
        """A step without a measure of its own (a tree build) begins."""
        if self.stream is not None:
            self.stream.write(f"  {self.label} ...")
            self.stream.flush()

    def finish(self, text: str) -> None:
        if self.stream is not None:
            self.stream.write(f" {text}\n")
            self.stream.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


@contextlib.contextmanager
def build_bar(stream: TextIO | None, label: str) -> Iterator[BuildBar]:
    bar = BuildBar(stream, label)
    try:
        yield bar
    finally:
        bar.close()
