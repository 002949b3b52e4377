"""``oculomotor bench --json``: the documented shape, and clean JSON on stdout even while a
native solver prints its banner during a first (uncached) build."""

from __future__ import annotations

import json
import os
import subprocess
import sys


def test_bench_json_shape_and_clean_stdout(tmp_path):
    env = dict(os.environ, OCULOMOTOR_CACHE=str(tmp_path / "cache"))
    proc = subprocess.run(
        [sys.executable, "-m", "oculomotor.cli", "bench", "--json", "--calls", "20"],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"laws", "tick", "sim_ticks_per_s"} <= set(out)
    for row in out["laws"]:
        assert {"law", "backend", "p50_us", "p99_us"} <= set(row)
        assert row["p50_us"] > 0 and row["p99_us"] >= row["p50_us"] * 0.999
    backends = {r["backend"] for r in out["laws"] if r["law"] == "saccade-N1-pan"}
    assert {"online-highs", "explicit"} <= backends
    assert out["tick"]["p99_us"] > 0 and out["sim_ticks_per_s"] > 0
    assert list((tmp_path / "cache").glob("saccade_N1-*.npz"))
