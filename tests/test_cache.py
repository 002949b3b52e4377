"""The on-disk cache: round trip, misses, corrupt entries, atomic writes."""

from __future__ import annotations

import numpy as np

from oculomotor.control.cache import DiskCache, cache_key, default_cache_dir


def test_round_trip_and_miss(tmp_path):
    cache = DiskCache(tmp_path)
    key = cache_key("law", np.arange(3.0), 1e-6)
    assert cache.load("law", key) is None
    arrays = {"A": np.arange(12.0).reshape(3, 4), "n": np.array([3])}
    path = cache.store("law", key, arrays, {"regions": 3, "build_s": 0.5})
    assert path.exists() and not list(tmp_path.glob("*.tmp*"))
    loaded = cache.load("law", key)
    assert loaded is not None
    got, meta = loaded
    np.testing.assert_array_equal(got["A"], arrays["A"])
    assert meta["regions"] == 3 and meta["key"] == key
    other = cache_key("law", np.arange(3.0), 2e-6)
    assert other != key and cache.load("law", other) is None


def test_corrupt_entry_is_a_miss(tmp_path):
    cache = DiskCache(tmp_path)
    key = cache_key("x")
    cache.store("law", key, {"a": np.zeros(2)}, {})
    cache.path("law", key).write_bytes(b"not an npz")
    assert cache.load("law", key) is None


def test_default_dir_follows_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("OCULOMOTOR_CACHE", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c"
    monkeypatch.delenv("OCULOMOTOR_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert default_cache_dir() == tmp_path / "x" / "oculomotor"
