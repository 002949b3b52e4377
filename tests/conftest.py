"""Test-session set-up: explicit laws compile into a cache of the test suite's own.

``$OCULOMOTOR_CACHE`` wins when set; otherwise ``<repo>/.oculomotor-test-cache`` (ignored by
git), so a fresh clone compiles each law once per machine and never touches the user cache.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("OCULOMOTOR_CACHE", str(ROOT / ".oculomotor-test-cache"))


@pytest.fixture(scope="session")
def default_law_cache() -> Path:
    """The default tuning's explicit laws and their trees, built once into the shared cache
    (tests that copy the cache need it full, or each copy would build them all again)."""
    import oculomotor
    from oculomotor.control.cache import DiskCache
    from oculomotor.control.laws import compile_explicit

    sc = oculomotor.load_scenario(ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
    cache = DiskCache()
    b = sc.behavior
    compile_explicit(sc.plant, b.pursuit, b.saccade, cache=cache, stream=None)
    return cache.folder
