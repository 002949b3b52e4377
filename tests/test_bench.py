"""``oculomotor bench --json``: the documented shape, every default law explicit and online side
by side (and the do-mpc peer for the pursuit), and clean JSON on stdout even while a native
solver prints its banner during an (uncached) build."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys


def test_bench_json_shape_and_clean_stdout(tmp_path, default_law_cache):
    # the suite's cache minus the smallest law, so one build (with its banner) happens here
    shared = default_law_cache
    cache = tmp_path / "cache"
    cache.mkdir()
    for f in shared.glob("*"):
        if not f.name.startswith("saccade_N1-"):
            shutil.copy(f, cache / f.name)
    env = dict(os.environ, OCULOMOTOR_CACHE=str(cache))
    proc = subprocess.run(
        [sys.executable, "-m", "oculomotor.cli", "bench", "--json", "--calls", "30"],
        capture_output=True, text=True, env=env, timeout=900, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"laws", "tick", "sim_ticks_per_s"} <= set(out)
    for row in out["laws"]:
        assert {"law", "backend", "p50_us", "p99_us"} <= set(row)
        assert isinstance(row["law"], str) and isinstance(row["backend"], str)
        assert row["p50_us"] > 0 and row["p99_us"] >= row["p50_us"] * 0.999
    pairs = {(r["law"], r["backend"]) for r in out["laws"]}
    for law in ("pursuit-pan", "saccade-pan", "pursuit-tilt"):
        assert {(law, "explicit"), (law, "online-highs")} <= pairs, law
    assert ("pursuit-pan", "do-mpc") in pairs
    assert {"p50_us", "p99_us"} <= set(out["tick"]) and out["tick"]["p99_us"] > 0
    # ticks that planned a saccade (onset work) are reported apart
    assert 0 < out["tick"]["without_onset_p99_us"] <= out["tick"]["p99_us"]
    assert out["tick"]["onset_ticks"] >= 1
    assert out["sim_ticks_per_s"] > 0
    head = out["head_tick"]
    assert head["eyes"] == 2 and 0 < head["p50_us"] <= head["p99_us"]
    assert out["head_realtime_factor"] > 0 and out["head_scenario"] == "binocular-sinusoid"
    assert list(cache.glob("saccade_N1-*.npz"))  # the missing law was built and cached
    # saccades of every size: the per-frame call, and the onset plans on their own
    frame = out["saccade_frame"]
    assert frame["calls"] > 100 and 0 < frame["p50_us"] <= frame["p99_us"]
    for key in ("saccade_onset", "saccade_onset_warm"):
        o = out[key]
        assert o["plans"] >= 5 and 0 < o["p50_ms"] <= o["p99_ms"] <= o["max_ms"], key
    # vision: the detector alone at two frame sizes, and a rendered run beside its ideal twin
    for size in ("640x480", "1024x768"):
        d = out["detection"][size]
        assert d["frames_per_s"] > 0 and d["rms_px"] < 0.25, size
    r = out["rendered_run"]
    assert r["frames_processed"] > 100 and r["ideal_wall_s"] > 0 and r["ratio"] > 0
