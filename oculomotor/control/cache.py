"""An on-disk cache for offline results (explicit laws), keyed by a hash of the problem data.

The key hashes the numeric problem data (``LPMatrices.digest()``), whatever else decides the
result (domain, regularisation) and the solver's version, so a changed tuning is a miss and a
new solver invalidates old entries. Entries are ``.npz`` files (arrays only, loaded with
``allow_pickle=False``) written atomically (temporary file, then rename), so an interrupted
build never leaves a half-written entry behind.

Nothing on disk can break a run: an entry that cannot be read (truncated, empty, garbled,
missing arrays) is a miss, rebuilt and replaced; the caller checks what it loads further
(:func:`oculomotor.control.explicit.compile_lp` refuses arrays of inconsistent shapes the
same way). Temporary files older than :data:`STALE_TMP_S` (an interrupted writer's) are
removed. Builders of one entry take a lock file (``fcntl.flock``) so that two processes on an
empty cache build it once, the second loading what the first stored. A folder that cannot
hold a cache is a :class:`~oculomotor.errors.ConfigError` when the user chose it
(``--cache``, ``$OCULOMOTOR_CACHE``); the default folder falls back to a temporary one, with a
warning.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import tempfile
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.errors import ConfigError

log = logging.getLogger(__name__)

ENV_VAR = "OCULOMOTOR_CACHE"
TMP_SUFFIX = ".tmp.npz"
STALE_TMP_S = 600.0  # a writer renames its temporary file within a second of creating it

try:  # POSIX; elsewhere builders do not wait for one another (each builds, both valid)
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]


def default_cache_dir() -> Path:
    """``$OCULOMOTOR_CACHE``, else ``$XDG_CACHE_HOME/oculomotor``, else ``~/.cache/oculomotor``."""
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "oculomotor"


def cache_key(*parts: str | bytes | float | int | np.ndarray) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(np.ascontiguousarray(part, dtype=np.float64).tobytes())
        elif isinstance(part, bytes):
            h.update(part)
        else:
            h.update(repr(part).encode())
        h.update(b"\x00")
    return h.hexdigest()


def content_digest(arrays: Mapping[str, np.ndarray]) -> str:
    """The digest of an entry's arrays (names, dtypes, shapes, bytes), written in its meta
    record by :meth:`DiskCache.store` and checked by :meth:`DiskCache.load`: an entry whose
    arrays changed since (a crafted file with the right key and shapes, bytes changed in
    place) is a miss, rebuilt. An entry without one (written before digests) is returned,
    and its ``meta`` has no ``"digest"``: the caller must verify it before trusting it."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class DiskCache:
    """Arrays plus a JSON meta record per key, under one folder.

    ``folder`` None: the default (:func:`default_cache_dir`); ``$OCULOMOTOR_CACHE`` or a
    folder given here count as the user's choice (an unusable one is an error, not a
    fallback).
    """

    def __init__(self, folder: str | Path | None = None):
        chosen = folder is not None or bool(os.environ.get(ENV_VAR))
        self.chosen = chosen
        self.folder = Path(folder) if folder is not None else default_cache_dir()
        self._checked = False

    def path(self, kind: str, key: str) -> Path:
        return self.folder / f"{kind}-{key[:32]}.npz"

    # ------------------------------------------------------------------ the folder
    def ensure_usable(self) -> None:
        """Make sure the folder exists and takes files; else a ConfigError naming it (a folder
        the user chose) or a switch to a fresh temporary folder with a warning (the default).
        Also removes stale temporary files. Idempotent."""
        if self._checked:
            return
        problem = _unusable(self.folder)
        if problem is not None:
            if self.chosen:
                raise ConfigError(
                    f"expected a folder the explicit-law cache can write to, got "
                    f"{str(self.folder)!r}: {problem}",
                    key="cache",
                )
            fallback = Path(tempfile.mkdtemp(prefix="oculomotor-cache-"))
            log.warning(
                "the default cache folder %s is unusable (%s); using %s for this run",
                self.folder,
                problem,
                fallback,
            )
            self.folder = fallback
        self._remove_stale_tmp()
        self._checked = True

    def _remove_stale_tmp(self) -> None:
        now = time.time()
        with contextlib.suppress(OSError):
            for p in self.folder.glob(f"*{TMP_SUFFIX}"):
                with contextlib.suppress(OSError):
                    if now - p.stat().st_mtime > STALE_TMP_S:
                        p.unlink()

    # ------------------------------------------------------------------ entries
    def load(self, kind: str, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
        """The entry, or None when absent or unreadable in any way (then rebuilt)."""
        p = self.path(kind, key)
        if not p.is_file():
            return None
        try:
            with np.load(p, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k]) for k in data.files if k != "__meta__"}
                meta = json.loads(bytes(data["__meta__"]).decode())
            if not isinstance(meta, dict):
                raise ValueError("meta record is not a table")
        except Exception as exc:  # any damage to a file is a miss (zip, zlib, EOF, JSON, ...)
            why = f"{type(exc).__name__}: {exc}"
            log.warning("cache entry %s is unreadable (%s); rebuilding", p, why)
            return None
        if meta.get("key") != key:
            return None
        digest = meta.get("digest")
        if digest is not None and digest != content_digest(arrays):
            log.warning(
                "cache entry %s does not match the digest written with it (changed since it "
                "was stored); rebuilding",
                p,
            )
            return None
        return arrays, meta

    def store(
        self, kind: str, key: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]
    ) -> Path:
        self.ensure_usable()
        p = self.path(kind, key)
        record = dict(meta, key=key, digest=content_digest(arrays))
        payload = dict(arrays)
        payload["__meta__"] = np.frombuffer(json.dumps(record).encode(), dtype=np.uint8)
        try:
            fd, tmp = tempfile.mkstemp(dir=self.folder, suffix=TMP_SUFFIX)
            os.close(fd)
            try:
                save: Any = np.savez_compressed  # numpy's stub types **kwds as allow_pickle
                save(tmp, **payload)
                os.replace(tmp, p)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)  # nothing half-written is left (the cache stays as it was)
        except OSError as exc:  # disk full, a file size limit, the folder gone or read-only
            raise ConfigError(
                f"cannot write the cache entry {p.name} into {str(self.folder)!r}: "
                f"{exc.strerror or exc}",
                key="cache",
            ) from exc
        return p

    @contextlib.contextmanager
    def lock(self, kind: str, key: str) -> Iterator[None]:
        """Hold the entry's lock file while building it: a second builder of the same entry
        waits here, then finds the entry stored. Lock files are left in place (tiny).

        The holder writes its process id in the file. A waiter says once whom it waits for
        (a warning), and waits at most :data:`LOCK_WAIT_S` (then a ConfigError naming the
        holder); a lock whose recorded holder is no longer alive (the lock kept by a process
        that inherited it) is broken: the file is replaced and locked afresh."""
        self.ensure_usable()
        if fcntl is None:  # pragma: no cover
            yield
            return
        path = self.folder / f"{kind}-{key[:32]}.lock"
        with _held(path, f"{kind}-{key[:12]}"):
            yield


LOCK_WAIT_S = 3600.0  # the longest a builder waits for another's build of the same entry
_LOCK_POLL_S = 0.2


@contextlib.contextmanager
def _held(path: Path, label: str) -> Iterator[None]:
    """``path`` locked (``flock``) by this process for the block; see :meth:`DiskCache.lock`."""
    t0 = time.monotonic()
    told = False
    while True:
        fh = open(path, "a+b")  # noqa: SIM115 -- closed below or when the block ends
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fh)
            fh.close()
            if holder is not None and not _alive(holder):
                log.warning("breaking the lock of %s: its process %d is gone", label, holder)
                with contextlib.suppress(OSError):
                    path.unlink()
                continue
            waited = time.monotonic() - t0
            if waited > LOCK_WAIT_S:
                raise ConfigError(
                    f"expected the lock {path} to be released within {LOCK_WAIT_S:g} s, but "
                    f"process {holder} still holds it; end it, or remove the file if no such "
                    "process builds this law",
                    key="cache",
                ) from None
            if not told:
                log.warning(
                    "waiting for process %s, which is building %s in this cache (at most %g s)",
                    holder,
                    label,
                    LOCK_WAIT_S,
                )
                told = True
            time.sleep(_LOCK_POLL_S)
            continue
        if not os.path.exists(path) or os.stat(path).st_ino != os.fstat(fh.fileno()).st_ino:
            fh.close()  # the file was broken and replaced while this one locked it
            continue
        try:
            fh.seek(0)
            fh.truncate()
            fh.write(str(os.getpid()).encode())
            fh.flush()
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
            fh.close()
        return


def _holder(fh: Any) -> int | None:
    """The process id a lock file records, or None."""
    try:
        fh.seek(0)
        text = fh.read(32).decode().strip()
        return int(text) if text.isdigit() else None
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's: alive
    return True


def _unusable(folder: Path) -> str | None:
    """Why ``folder`` cannot hold a cache, or None."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "it is a file, not a folder"
    except NotADirectoryError:
        return "a part of the path is a file"
    except OSError as exc:
        return exc.strerror or str(exc)
    if not folder.is_dir():
        return "it is not a folder"
    try:
        fd, probe = tempfile.mkstemp(dir=folder, suffix=TMP_SUFFIX)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"cannot write there ({exc.strerror or exc})"
    return None
