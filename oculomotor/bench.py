"""``oculomotor bench``: latency of each law per backend, side by side, in one run.

The law inputs are the ones a real run produces: a scenario is simulated once with recording
wrappers around the laws, then the recorded parameters are replayed through every backend.
Figures are printed, never asserted (correctness lives in the tests).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.automaton.eye import AxisLaws
from oculomotor.control.law import Law, LawInfo
from oculomotor.sim.config import Scenario
from oculomotor.sim.run import build_head_laws, simulate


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


def run_bench(scenario: Scenario, *, max_calls: int = 400) -> dict[str, Any]:
    laws = build_head_laws(scenario)
    rec = [
        AxisLaws(model=a.model, pursuit=Recording(a.pursuit), saccade=Recording(a.saccade))
        for a in laws
    ]
    ticks: list[float] = []
    last = [time.perf_counter()]

    def progress(k: int, n: int) -> None:
        now = time.perf_counter()
        ticks.append(now - last[0])
        last[0] = now

    simulate(scenario, laws=(rec[0], rec[1]), progress=progress)
    t0 = time.perf_counter()
    result = simulate(scenario, laws=laws)
    wall = time.perf_counter() - t0
    n_ticks = len(result.t) * len(result.eyes)
    rows: list[dict[str, Any]] = []
    for axis, r in zip(("pan", "tilt"), rec, strict=True):
        for kind in ("pursuit", "saccade"):
            wrapper = getattr(r, kind)
            assert isinstance(wrapper, Recording)
            calls = wrapper.calls[:max_calls]
            if not calls:
                continue
            p50, p99 = percentiles_us(time_calls(wrapper.law, calls))
            rows.append(
                {
                    "law": f"{kind}-{axis}",
                    "backend": "online-highs",
                    "calls": len(calls),
                    "p50_us": round(p50, 1),
                    "p99_us": round(p99, 1),
                }
            )
    rows += _explicit_vs_online(scenario, laws[0], rec[0], max_calls)
    t50, t99 = percentiles_us(ticks[1:])
    ratios = []
    by_law: dict[str, dict[str, dict[str, Any]]] = {}
    for row in rows:
        by_law.setdefault(row["law"], {})[row["backend"]] = row
    for name, backends in by_law.items():
        if "explicit" in backends and "online-highs" in backends:
            o, e = backends["online-highs"], backends["explicit"]
            ratios.append(
                {
                    "law": name,
                    "online_over_explicit_p50": round(o["p50_us"] / e["p50_us"], 1),
                    "online_over_explicit_p99": round(o["p99_us"] / e["p99_us"], 1),
                }
            )
    return {
        "scenario": scenario.name,
        "laws": rows,
        "ratios": ratios,
        "tick": {"p50_us": round(t50, 1), "p99_us": round(t99, 1)},
        "sim_ticks_per_s": round(n_ticks / wall, 1),
    }


def _explicit_vs_online(
    scenario: Scenario, axis_laws: AxisLaws, rec: AxisLaws, max_calls: int
) -> list[dict[str, Any]]:
    """The one-step saccade LP (N=1) online and explicit, on the recorded saccade inputs."""
    from oculomotor.control.cache import DiskCache
    from oculomotor.control.explicit import ExplicitLaw, compile_lp
    from oculomotor.control.lp import OnlineLP
    from oculomotor.control.saccade import build_saccades

    model = axis_laws.model
    ax = model.axis
    lp = build_saccades(model, scenario.behavior.saccade, None).horizons[0]
    lower = np.array([ax.angle_min_rad, -ax.max_rate_rad_s, -0.05, -0.3, -0.5])
    upper = np.array([ax.angle_max_rad, ax.max_rate_rad_s, 0.05, 0.3, 0.5])
    compiled = compile_lp(lp, lower, upper, u_index=lp.labels["u"].start, cache=DiskCache())
    explicit = ExplicitLaw(compiled, horizon=1)
    online = OnlineLP(lp)
    wrapper = rec.saccade
    assert isinstance(wrapper, Recording)
    calls = [np.clip(p, lower, upper) for p in wrapper.calls[:max_calls]]
    if not calls:
        return []
    out = []
    e50, e99 = percentiles_us(time_calls(explicit, calls, repeat=3))
    o50, o99 = percentiles_us(time_calls(online.solve, calls))
    for backend, p50, p99 in (("online-highs", o50, o99), ("explicit", e50, e99)):
        out.append(
            {
                "law": "saccade-N1-pan",
                "backend": backend,
                "calls": len(calls),
                "p50_us": round(p50, 1),
                "p99_us": round(p99, 1),
                "regions": compiled.n_regions if backend == "explicit" else None,
            }
        )
    return out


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
        lines.append(
            f"  {q['law']:<16}{'online / explicit':<22}{'':>7}"
            f"{q['online_over_explicit_p50']:>9.1f}x{q['online_over_explicit_p99']:>9.1f}x"
        )
    lines.append(
        f"  full control tick of one eye (measure, IK, estimator, guards, laws, plant):"
        f" p50 {res['tick']['p50_us']:.0f} us, p99 {res['tick']['p99_us']:.0f} us"
    )
    lines.append(f"  simulation throughput: {res['sim_ticks_per_s']:.0f} eye-ticks/s")
    return "\n".join(lines)


def default_scenario_path() -> Path:
    return Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "sinusoid-0.60hz.toml"
