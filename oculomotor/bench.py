"""``oculomotor bench``: latency of each law per backend, side by side, in one run.

The law inputs are the ones a real run produces: a scenario is simulated once with recording
wrappers around the laws, then the recorded parameters are replayed through every backend.
Figures are printed, never asserted (correctness lives in the tests).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.control.cache import DiskCache
from oculomotor.control.law import AxisLaws, Law, LawInfo
from oculomotor.sim.config import Scenario
from oculomotor.sim.parts import BaseSink, Tick
from oculomotor.sim.run import scenario_laws, simulate


class TickTimer(BaseSink):
    """Wall time between consecutive ticks (the whole loop iteration: every eye's source,
    step and unit, and the other sinks)."""

    def __init__(self) -> None:
        self.intervals: list[float] = []
        self._last: float | None = None

    def on_tick(self, tick: Tick) -> None:
        now = time.perf_counter()
        if self._last is not None:
            self.intervals.append(now - self._last)
        self._last = now


@dataclass
class Recording:
    """A law wrapper that keeps every parameter it is called with."""

    law: Law
    calls: list[np.ndarray] = field(default_factory=list)
    n_params: int = 0

    def __post_init__(self) -> None:
        self.n_params = self.law.n_params

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        self.calls.append(np.array(p, dtype=float))
        return self.law(p)


def percentiles_us(samples: list[float]) -> tuple[float, float]:
    a = np.asarray(samples) * 1e6
    return float(np.percentile(a, 50)), float(np.percentile(a, 99))


def time_calls(
    fn: Callable[[np.ndarray], Any], params: list[np.ndarray], repeat: int = 1
) -> list[float]:
    out = []
    for _ in range(repeat):
        for p in params:
            t0 = time.perf_counter()
            fn(p)
            out.append(time.perf_counter() - t0)
    return out


def run_bench(
    scenario: Scenario,
    *,
    max_calls: int = 400,
    cache: DiskCache | None = None,
    peers: bool = True,
    head_scenario: Scenario | None = None,
) -> dict[str, Any]:
    """Explicit and online laws of ``scenario``'s behaviour side by side (and the do-mpc peer
    for the pursuit when it is installed and ``peers``)."""
    explicit = scenario_laws(scenario, "explicit", cache)
    online = scenario_laws(scenario, "online")
    recorded = explicit.replace_laws(lambda axis, kind, law: Recording(law))
    timer = TickTimer()
    simulate(scenario, laws=recorded, sinks=(timer,))
    ticks = timer.intervals
    throughput = {}
    for name, laws in (("explicit", explicit), ("online-highs", online)):
        t0 = time.perf_counter()
        result = simulate(scenario, laws=laws)
        throughput[name] = len(result.t) * len(result.eyes) / (time.perf_counter() - t0)
    head = _head_bench(head_scenario or default_head_scenario(), cache)
    rows: list[dict[str, Any]] = []
    peer = _peer_pursuit(online.pan) if peers else None
    pairs = zip(("pan", "tilt"), recorded.axes, explicit.axes, online.axes, strict=True)
    for axis, r, e, o in pairs:
        for kind in ("pursuit", "saccade"):
            wrapper = getattr(r, kind)
            assert isinstance(wrapper, Recording)
            calls = wrapper.calls[:max_calls]
            if not calls:
                continue
            backends: list[tuple[str, Callable[[np.ndarray], Any], int]] = [
                ("explicit", getattr(e, kind), 10),
                ("online-highs", getattr(o, kind), 1),
            ]
            if kind == "pursuit" and axis == "pan" and peer is not None:
                backends.append(("do-mpc", peer, 1))
            for backend, fn, repeat in backends:
                some = calls if backend != "do-mpc" else calls[: min(len(calls), 100)]
                p50, p99 = percentiles_us(time_calls(fn, some, repeat))
                rows.append(
                    {
                        "law": f"{kind}-{axis}",
                        "backend": backend,
                        "calls": len(some),
                        "p50_us": round(p50, 1),
                        "p99_us": round(p99, 1),
                    }
                )
    t50, t99 = percentiles_us(ticks)
    ratios = []
    by_law: dict[str, dict[str, dict[str, Any]]] = {}
    for row in rows:
        by_law.setdefault(row["law"], {})[row["backend"]] = row
    for name, backends_ in by_law.items():
        ex = backends_["explicit"]
        for other in ("online-highs", "do-mpc"):
            if other in backends_:
                o_ = backends_[other]
                ratios.append(
                    {
                        "law": name,
                        "versus": other,
                        "p50_ratio": round(o_["p50_us"] / ex["p50_us"], 1),
                        "p99_ratio": round(o_["p99_us"] / ex["p99_us"], 1),
                    }
                )
    return {
        "scenario": scenario.name,
        "laws": rows,
        "ratios": ratios,
        "tick": {"p50_us": round(t50, 1), "p99_us": round(t99, 1)},
        **head,
        "sim_ticks_per_s": round(throughput["explicit"], 1),
        "sim_ticks_per_s_online": round(throughput["online-highs"], 1),
        "peer": "do-mpc" if peer is not None else "not installed (pip install -e '.[bench]')",
    }


def _head_bench(scenario: Scenario, cache: DiskCache | None, runs: int = 5) -> dict[str, Any]:
    """A two-eye head, control only: per-tick p50/p99 of the whole loop, and simulated
    seconds per wall second of ``simulate`` (set-up included). Each figure is the best of
    ``runs`` runs in this process with warm laws (timeit's convention: the machine's noise
    only ever adds time)."""
    laws = scenario_laws(scenario, "explicit", cache)
    simulate(scenario, laws=laws)  # warm-up: compiled kernels and caches loaded
    best_factor, p50, p99 = 0.0, math.inf, math.inf
    for _ in range(runs):
        timer = TickTimer()
        result = simulate(scenario, laws=laws, sinks=(timer,))
        best_factor = max(best_factor, result.sim_time_s / result.wall_time_s)
        q50, q99 = percentiles_us(timer.intervals)
        p50, p99 = min(p50, q50), min(p99, q99)
    return {
        "head_scenario": scenario.name,
        "head_tick": {"eyes": len(scenario.eyes), "p50_us": round(p50, 1), "p99_us": round(p99, 1)},
        "head_realtime_factor": round(best_factor, 1),
    }


def _peer_pursuit(axis_laws: AxisLaws) -> Callable[[np.ndarray], Any] | None:
    """do-mpc's robust multi-stage MPC of the same pursuit problem, if installed."""
    try:
        from oculomotor.peers.do_mpc_pursuit import DoMpcPursuit
    except ImportError:
        return None
    law = axis_laws.pursuit
    problem = getattr(law, "problem", None)
    if problem is None:
        return None
    return DoMpcPursuit(problem)


def format_bench(res: dict[str, Any]) -> str:
    lines = [
        f"bench on scenario {res['scenario']}",
        f"  {'law':<16}{'backend':<22}{'calls':>7}{'p50 us':>10}{'p99 us':>10}",
    ]
    for r in res["laws"]:
        lines.append(
            f"  {r['law']:<16}{r['backend']:<22}{r['calls']:>7}"
            f"{r['p50_us']:>10.1f}{r['p99_us']:>10.1f}"
        )
    for q in res["ratios"]:
        label = f"{q['versus']} / explicit"
        lines.append(
            f"  {q['law']:<16}{label:<22}{'':>7}{q['p50_ratio']:>9.1f}x{q['p99_ratio']:>9.1f}x"
        )
    lines.append(
        f"  full control tick of one eye, explicit laws (measure, IK, estimator, guards, laws,"
        f" plant): p50 {res['tick']['p50_us']:.0f} us, p99 {res['tick']['p99_us']:.0f} us"
    )
    lines.append(
        f"  simulation throughput: {res['sim_ticks_per_s']:.0f} eye-ticks/s explicit,"
        f" {res['sim_ticks_per_s_online']:.0f} online; peer: {res['peer']}"
    )
    h = res["head_tick"]
    lines.append(
        f"  head tick, {h['eyes']} eyes ({res['head_scenario']}, control only): p50 "
        f"{h['p50_us']:.0f} us, p99 {h['p99_us']:.0f} us; {res['head_realtime_factor']:.0f}x "
        "real time"
    )
    return "\n".join(lines)


def default_scenario_path() -> Path:
    return Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "sinusoid-0.60hz.toml"


def default_head_scenario() -> Scenario:
    from oculomotor.scenario import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "head" / "binocular-sinusoid.toml"
    return load_scenario(path)
