"""Test-session set-up: explicit laws compile into a cache of the test suite's own.

``$OCULOMOTOR_CACHE`` wins when set; otherwise ``<repo>/.oculomotor-test-cache`` (ignored by
git), so a fresh clone compiles each law once per machine and never touches the user cache.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
os.environ.setdefault("OCULOMOTOR_CACHE", str(ROOT / ".oculomotor-test-cache"))
