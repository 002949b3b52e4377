"""The one rule for every file or folder a command writes, checked before any work.

Why this module: each command used to check its own output option its own way, and most did
not. ``--png`` created missing folders while ``--trace`` refused them; a folder named as
``--trace`` ended in an internal error after the whole run; ``run s.toml --trace s.toml``
overwrote the scenario; ``--trace`` and ``--rrd`` naming one file could not both be written; a
``FILE.partial`` left as a folder made the final rename fail after the work was done. Now
every output option (``run --trace/--rrd/--png``, ``hw --rrd``, ``sweep --out``, ``study
--out``, ``report --out``, ``chart --out``) is described by an :class:`Output` and checked by
:func:`check_outputs`, which raises :class:`~oculomotor.errors.ConfigError` naming the option
(exit 2) when:

- the path is empty, or its name does not end in one of the option's suffixes (a Parquet
  table into ``x.csv``; a figure not ``.png``, ``.pdf`` or ``.svg``);
- the folder it goes in does not exist (it is never created: one rule, refuse), or is not a
  folder;
- a file output names an existing folder or special file (a device such as ``/dev/full``, a
  FIFO), or a sibling it writes on the way (``FILE.partial``) is a folder; a folder output
  names an existing file;
- nothing can be created where it goes (a read-only folder, ``/proc``): tried by creating and
  removing a probe file, so the reason is the system's own;
- it is an input file of the same run, or two outputs (or the partial files they write on the
  way) share a path.

Standard library only: the CLI calls it before importing anything heavy.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from oculomotor.errors import ConfigError

__all__ = ["FIGURE_SUFFIXES", "Output", "check_outputs", "completed", "kind_of", "written"]

# The files this process has written complete (renamed into place), in order: what an
# interrupted command reports as written, so its message is true (oculomotor.cli).
_COMPLETED: list[str] = []


def completed(path: str | os.PathLike[str]) -> None:
    """Record that ``path`` is now written complete (call it right after the rename)."""
    _COMPLETED.append(str(path))


def written() -> tuple[str, ...]:
    """The files this process has written complete so far (:func:`completed`)."""
    return tuple(_COMPLETED)


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")  # what matplotlib writes from the name alone


@dataclass(frozen=True)
class Output:
    """One output option: its name on the command line (``--trace``), the path given (None:
    not written), the suffixes its name may end in (empty: any), whether it is a folder
    (created if missing, in an existing parent), and the sibling names written on the way
    (``(".partial",)``: ``FILE.partial`` renamed onto ``FILE``)."""

    option: str
    path: str | os.PathLike[str] | None
    suffixes: tuple[str, ...] = ()
    folder: bool = False
    siblings: tuple[str, ...] = (".partial",)


def check_outputs(
    outputs: Sequence[Output], inputs: Iterable[str | os.PathLike[str] | None] = ()
) -> None:
    """Refuse (ConfigError naming the option) any of ``outputs`` that cannot be written as the
    module says, before any work; ``inputs`` are the files the same run reads."""
    claimed: dict[str, str] = {}  # real path -> the option writing it
    read = {_real(p): str(p) for p in inputs if p is not None and str(p)}
    for out in outputs:
        if out.path is None:
            continue
        path = _check_one(out)
        names = [path] if out.folder else [path, *(_sibling(path, s) for s in out.siblings)]
        for name in names:
            real = _real(name)
            if real in read or _same_file(name, read):
                raise ConfigError(
                    f"expected an output path, got the input file {str(path)!r} of the same "
                    "run (it would be overwritten)",
                    key=out.option,
                )
            if real in claimed:
                raise ConfigError(
                    f"expected a path of its own, got {str(path)!r}, which {claimed[real]} "
                    "also writes",
                    key=out.option,
                )
        claimed.update((_real(name), out.option) for name in names)


def _check_one(out: Output) -> Path:
    text = os.fspath(out.path)  # type: ignore[arg-type]
    if not text:
        raise ConfigError("expected a file name, got ''", key=out.option)
    path = Path(text)
    parent = path.parent
    if not parent.is_dir():
        what = "a file" if parent.exists() else "nothing"
        raise ConfigError(
            f"expected an existing folder for {text!r}, got {what} at {str(parent)!r} "
            "(folders are not created)",
            key=out.option,
        )
    kind = _kind(path)
    if out.folder:
        if kind not in (None, "a folder"):
            raise ConfigError(f"expected a folder, got {kind} at {text!r}", key=out.option)
    else:
        if kind not in (None, "a file"):
            raise ConfigError(f"expected a file, got {kind} at {text!r}", key=out.option)
        for suffix in out.siblings:
            side = _sibling(path, suffix)
            if _kind(side) not in (None, "a file"):
                raise ConfigError(
                    f"expected to write {str(side)!r} on the way to {text!r}, got "
                    f"{_kind(side)} there; move it away",
                    key=out.option,
                )
    if out.suffixes and path.suffix.lower() not in out.suffixes:
        raise ConfigError(
            f"expected a name ending in {' or '.join(out.suffixes)}, got {text!r}",
            key=out.option,
        )
    _probe(path if out.folder and kind else parent, out.option)
    return path


def _kind(path: Path) -> str | None:
    """What is at ``path`` (None: nothing), in words."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"a path that cannot be examined ({exc.strerror or exc})"
    return kind_of(mode)


def kind_of(mode: int) -> str:
    """A file's kind in words, from its ``st_mode`` (the inputs' reader names it too)."""
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    return "a special file"


def _probe(folder: Path, option: str) -> None:
    """Create and remove a file in ``folder``: the system says whether it can be written."""
    try:
        fd, name = tempfile.mkstemp(prefix=".oculomotor-probe-", dir=folder)
    except OSError as exc:
        raise ConfigError(
            f"cannot write in {str(folder)!r}: {exc.strerror or exc}", key=option
        ) from None
    os.close(fd)
    os.unlink(name)


def _sibling(path: Path, suffix: str) -> Path:
    return path.with_name(path.name + suffix)


def _real(path: str | os.PathLike[str]) -> str:
    return os.path.realpath(path)


def _same_file(path: Path, read: dict[str, str]) -> bool:
    """Whether ``path`` is one of the inputs under another name (a hard link)."""
    for other in read:
        try:
            if os.path.samefile(path, other):
                return True
        except OSError:
            continue
    return False
