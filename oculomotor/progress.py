"""Where progress goes (a stream, None for silent, or :data:`STDERR`), and the bars.

On a terminal, bars are tqdm's (it handles throttling and the terminal's width). Off a
terminal (stderr redirected into a file, a CI log, a pipe) a bar is a :class:`LogBar`: plain
lines, the first at once, then at most one every :data:`LOG_INTERVAL_S` seconds and one at the
end, never a ``\r`` (tqdm wrote its redraws into the log: a 36-run sweep left one 4 kB line
of them). :func:`progress_bar` picks which.

:data:`STDERR` means the process's ``sys.stderr`` *when the line is written*. A default of
``sys.stderr`` itself would be bound when the module is imported, so a stderr replaced later
(pytest's capture, a notebook, a caller's redirect) would never see the lines.

:func:`announce_compiles`: numba's kernels are compiled on their first call on a machine
(``cache=True`` keeps them on disk after), which is silent and took 34 s before the first
``oculomotor detect`` printed anything; one line now says so when a compile begins.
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


LOG_INTERVAL_S = 5.0


COMPILE_NOTICE = (
    "  compiling numba kernels ({name}) for their first use on this machine: seconds to a "
    "minute, once (numba's disk cache keeps them)"
)
_compiles: list[Any] = []  # the listener, once registered in this process


def announce_compiles(stream: Stream = STDERR) -> None:
    """Write :data:`COMPILE_NOTICE` on ``stream`` when the first of the package's numba
    kernels is compiled in this process (a kernel loaded from numba's disk cache is no compile:
    nothing is written). Called by the modules that define kernels, after ``import numba``;
    idempotent."""
    if _compiles:
        return
    from numba.core import event

    class _Notice(event.Listener):
        said = False

        def on_start(self, ev: Any) -> None:
            py_func: Any = getattr(ev.data.get("dispatcher"), "py_func", None)
            module = getattr(py_func, "__module__", "") or ""
            if self.said or py_func is None or not module.startswith("oculomotor."):
                return
            self.said = True
            out = resolve(stream)
            if out is not None:
                with contextlib.suppress(OSError, ValueError):
                    out.write(COMPILE_NOTICE.format(name=f"{module}.{py_func.__name__}") + "\n")
                    out.flush()

        def on_end(self, ev: Any) -> None:
            pass

    listener = _Notice()
    event.register("numba:compile", listener)
    _compiles.append(listener)


def is_terminal(stream: Any) -> bool:
    """Whether ``stream`` is an interactive terminal (a redraw in place makes sense)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


UNSIZED_COLUMNS, UNSIZED_ROWS = 80, 24  # a bar's room on a terminal that gives none


def terminal_columns(stream: Any) -> int:
    """The width of the terminal ``stream`` writes to; 0 when it says none (a pty whose
    window size was never set reports 0 x 0) or cannot be asked."""
    import os

    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, ValueError, OSError):
        return 0


class LogBar:
    """A progress bar as plain log lines (the part of tqdm's interface the package uses:
    ``update``, ``n``, ``set_postfix_str``, ``write``, ``close``, a context manager)."""

    def __init__(
        self,
        stream: TextIO,
        desc: str = "",
        total: int | None = None,
        unit: str = " it",
        initial: int = 0,
        interval_s: float = LOG_INTERVAL_S,
        clock: Any = None,
        eta: bool = True,
    ):
        import time

        self.stream = stream
        self.desc = desc.strip()
        self.total = total
        self.unit = unit
        self.n = initial
        self._initial = initial
        self._clock = clock or time.monotonic
        self._t0 = self._clock()
        self._interval = interval_s
        self._last = self._t0
        self._postfix = ""
        self._eta = eta
        self._closed = False
        self._line()

    def _line(self) -> None:
        elapsed = self._clock() - self._t0
        text = f"  {self.desc}: {self.n}"
        if self.total:
            text += f"/{self.total}{self.unit} ({100.0 * self.n / self.total:.0f} %)"
        else:
            text += self.unit
        text += f", {elapsed:.1f} s"
        done = self.n - self._initial
        if self._eta and self.total and done > 0 and self.n < self.total:
            left = elapsed / done * (self.total - self.n)
            text += f", about {left:.0f} s left"
        if self._postfix:
            text += f", {self._postfix}"
        try:
            self.stream.write(text + "\n")
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def update(self, n: int = 1) -> None:
        self.n += n
        now = self._clock()
        if now - self._last >= self._interval:
            self._last = now
            self._line()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        self._postfix = text

    def write(self, text: str, file: Any = None) -> None:
        out = file if file is not None else self.stream
        out.write(text + "\n")
        out.flush()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._line()

    def __enter__(self) -> LogBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _NoBar:
    """A disabled bar (``disable=True``)."""

    n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        pass

    def write(self, text: str, file: Any = None) -> None:
        if file is not None:
            file.write(text + "\n")

    def close(self) -> None:
        pass

    def __enter__(self) -> _NoBar:
        return self

    def __exit__(self, *exc: object) -> None:
        pass


def progress_bar(
    stream: TextIO | None, *, desc: str, disable: bool = False, eta: bool = True, **kwargs: Any
) -> Any:
    """A bar on ``stream``: tqdm's on a terminal, a :class:`LogBar` elsewhere, a silent one
    for None or ``disable``. ``eta``: False where an estimate of the time left from the count
    would mislead. ``kwargs``: tqdm's (``total``, ``unit``, ``initial``, ...; those only a
    redrawn bar has are dropped for a :class:`LogBar`)."""
    if stream is None or disable:
        return _NoBar()
    if is_terminal(stream):
        from tqdm import tqdm

        if not eta:
            kwargs["bar_format"] = "{desc}: {n_fmt}/{total_fmt}{unit} [{elapsed}{postfix}]"
        if terminal_columns(stream) > 0:
            return tqdm(desc=desc, file=stream, dynamic_ncols=True, **kwargs)
        # a pty with no window size (a container's `exec -t`, `script`, some CI runners): tqdm
        # would size its bar to 0 columns, and on sys.stderr take -1 rows, room for no bar:
        # it drew nothing at all (110 s of a first build)
        return tqdm(desc=desc, file=stream, ncols=UNSIZED_COLUMNS, nrows=UNSIZED_ROWS, **kwargs)
    keep = {k: kwargs[k] for k in ("total", "unit", "initial") if k in kwargs}
    return LogBar(stream, desc, eta=eta, **keep)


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
            self._bar = progress_bar(
                self.stream, desc=f"  {self.label}", unit=" regions", mininterval=0.25, leave=False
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
