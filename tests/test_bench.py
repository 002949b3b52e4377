"""``oculomotor bench --json``: the documented shape, every default law explicit, online (DAQP and
HiGHS through CasADi) and HiGHS direct side by side (and the do-mpc peer for the pursuit), each
checked against HiGHS direct, and clean JSON on stdout even while a native solver prints its
banner during an (uncached) build; the check catches a solver whose answers are off."""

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
        # warm and cold, each checked against HiGHS direct in the same run
        assert {"max_us", "cold_p50_us", "cold_p99_us", "cold_max_us"} <= set(row)
        assert row["max_us"] >= row["p99_us"] and row["cold_max_us"] >= row["cold_p50_us"]
        assert isinstance(row["agrees"], bool) and row["disagreements"] >= 0
        assert row["agrees"] == (row["disagreements"] == 0)
    pairs = {(r["law"], r["backend"]) for r in out["laws"]}
    backends = ("explicit", "online-daqp", "highs-direct", "online-highs")
    for law in ("pursuit-pan", "saccade-pan", "pursuit-tilt"):
        assert {(law, b) for b in backends} <= pairs, law
        for r in out["laws"]:
            if r["law"] == law and r["backend"] != "do-mpc":
                assert r["agrees"], r  # the project's laws and HiGHS agree
    assert ("pursuit-pan", "do-mpc") in pairs
    for q in out["ratios"]:
        assert {"law", "versus", "agrees", "p50_ratio", "cold_p50_ratio", "max_ratio"} <= set(q)
        assert (q["p50_ratio"] is None) == (not q["agrees"]), q
    assert {"p50_us", "p99_us"} <= set(out["tick"]) and out["tick"]["p99_us"] > 0
    # ticks that planned a saccade (onset work) are reported apart
    assert 0 < out["tick"]["without_onset_p99_us"] <= out["tick"]["p99_us"]
    assert out["tick"]["onset_ticks"] >= 1
    assert out["sim_ticks_per_s"] > 0
    head = out["head_tick"]
    assert head["eyes"] == 2 and 0 < head["p50_us"] <= head["p99_us"]
    assert out["head_realtime_factor"] > 0 and out["head_scenario"] == "binocular-sinusoid"
    # heads of 1, 2, 4 and 8 eyes; the two-eye entry is the scenario's own head
    sizes = out["head_ticks"]
    assert [h["eyes"] for h in sizes] == [1, 2, 4, 8]
    for h in sizes:
        assert {"eyes", "p50_us", "p99_us", "realtime_factor"} <= set(h), h
        assert 0 < h["p50_us"] <= h["p99_us"] and h["realtime_factor"] > 0, h
    assert sizes[1]["p50_us"] == head["p50_us"]
    # the ticks that planned a saccade, on their own (the head's synchronous onsets)
    assert head["onset_p99_us"] is not None and 0 < head["onset_p50_us"] <= head["onset_p99_us"]
    assert all({"onset_p50_us", "onset_p99_us"} <= set(h) for h in sizes)
    # the online DAQP laws' calls against DAQP's own share of them
    over = {o["law"]: o for o in out["daqp_overhead"]}
    for law in ("pursuit-pan", "pursuit-tilt", "saccade-pan"):
        o = over[law]
        assert 0 < o["solve_p50_us"] <= o["api_p50_us"] <= o["call_p50_us"], o
        assert o["call_over_api"] >= 1.0, o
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


def test_agreement_check_flags_a_perturbed_solver():
    """The bench's check holds each solver to HiGHS direct: the DAQP pursuit law agrees on
    recorded-like inputs, and the same law with its input moved by 0.01 does not (its cost
    is still the optimum's: only the fixed-input re-solve catches it)."""
    from pathlib import Path

    import numpy as np
    import pytest

    pytest.importorskip("daqp")
    import oculomotor
    from oculomotor.control.laws import LawKind, compile_jobs
    from oculomotor.control.problems import DaqpLP, OnlinePursuitLaw, build_pursuit
    from oculomotor.models.plant import tracking_model
    from oculomotor.peers.compare import Contender, LawLPs, compare
    from oculomotor.peers.highs_direct import HighsLP
    from tests.feasible import sample_feasible

    root = Path(__file__).resolve().parents[1]
    sc = oculomotor.load_scenario(root / "scenarios" / "paper" / "sinusoid-0.60hz.toml")
    b = sc.behavior
    model = tracking_model(sc.plant.pan, sc.plant.camera.period_s,
                           b.pursuit.target_speed_time_constant_s)  # fmt: skip
    problem = build_pursuit(model, b.pursuit)
    job = next(j for j in compile_jobs(sc.plant, b.pursuit, b.saccade)
               if j.kind is LawKind.PURSUIT)  # fmt: skip
    rng = np.random.default_rng(1)
    params = list(sample_feasible(job.lp, job.lower, job.upper, 60, rng))
    params += list(rng.uniform(job.lower, job.upper, (60, 4)))
    daqp_law = OnlinePursuitLaw(problem, solver=DaqpLP)

    def perturbed(p):
        u, info = daqp_law(p)
        return (u + 0.01 if info.feasible else u), info

    reference = OnlinePursuitLaw(problem, solver=HighsLP)
    lps = LawLPs((problem.lp,), (problem.u_index,))
    contenders = [Contender("online-daqp", daqp_law), Contender("perturbed", perturbed)]
    rows = compare("pursuit-pan", contenders, reference, lps, params)
    by = {r["backend"]: r for r in rows}
    assert by["online-daqp"]["agrees"] and by["online-daqp"]["disagreements"] == 0
    bad = by["perturbed"]
    assert not bad["agrees"] and bad["disagreements"] >= 50, bad
    assert "outside the optimal set" in bad["disagreement"]
    for key in ("p50_us", "p99_us", "max_us", "cold_p50_us", "cold_p99_us", "cold_max_us"):
        assert by["online-daqp"][key] > 0, key


def test_head_with_eyes_spreads_the_first_eyes_span():
    """The bench's heads of n eyes: n distinct names, spread evenly between the scenario's
    first and last eye (one eye at their midpoint), each starting as the first does."""
    import numpy as np

    from oculomotor.bench import default_head_scenario, head_with_eyes

    base = default_head_scenario()
    for n in (1, 2, 4, 8):
        sc = head_with_eyes(base, n)
        assert len(sc.eyes) == n and len({e.name for e in sc.eyes}) == n
        assert all(e.start == base.eyes[0].start for e in sc.eyes) and not sc.expectations
        ys = [e.position_m[1] for e in sc.eyes]
        want = [0.0] if n == 1 else np.linspace(0.1, -0.1, n)
        np.testing.assert_allclose(ys, want, atol=1e-12)
