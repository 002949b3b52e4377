"""An on-disk cache for offline results (explicit laws), keyed by a hash of the problem data.

The key hashes the numeric problem data (``LPMatrices.digest()``), whatever else decides the
result (domain, regularisation) and the solver's version, so a changed tuning is a miss and a
new solver invalidates old entries. Entries are ``.npz`` files (arrays only, loaded with
``allow_pickle=False``) written atomically (temporary file, then rename), so an interrupted
build never leaves a half-written entry behind.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

ENV_VAR = "OCULOMOTOR_CACHE"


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


class DiskCache:
    """Arrays plus a JSON meta record per key, under one folder."""

    def __init__(self, folder: str | Path | None = None):
        self.folder = Path(folder) if folder is not None else default_cache_dir()

    def path(self, kind: str, key: str) -> Path:
        return self.folder / f"{kind}-{key[:32]}.npz"

    def load(self, kind: str, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
        p = self.path(kind, key)
        if not p.exists():
            return None
        try:
            with np.load(p, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files if k != "__meta__"}
                meta = json.loads(bytes(data["__meta__"]).decode())
        except (OSError, ValueError, KeyError, json.JSONDecodeError):
            return None  # unreadable entry: treated as a miss and rebuilt
        if meta.get("key") != key:
            return None
        return arrays, meta

    def store(
        self, kind: str, key: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]
    ) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        p = self.path(kind, key)
        record = dict(meta, key=key)
        payload = dict(arrays)
        payload["__meta__"] = np.frombuffer(json.dumps(record).encode(), dtype=np.uint8)
        fd, tmp = tempfile.mkstemp(dir=self.folder, suffix=".tmp.npz")
        os.close(fd)
        try:
            save: Any = np.savez_compressed  # numpy's stub types **kwds as allow_pickle
            save(tmp, **payload)
            os.replace(tmp, p)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return p
