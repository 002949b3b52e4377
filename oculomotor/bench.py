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
from oculomotor.control.law import AxisLaws, Law, LawInfo, StatefulLaw, UnitLaws
from oculomotor.peers.compare import Contender, LawLPs, compare
from oculomotor.peers.compare import ratios as peer_ratios
from oculomotor.scenario.model import Scenario
from oculomotor.sim.parts import BaseSink, Tick
from oculomotor.sim.run import scenario_laws, simulate


class TickTimer(BaseSink):
    """Wall time between consecutive ticks (the whole loop iteration: every eye's source,
    step and unit, and the other sinks). With ``laws`` (saccade laws that count their plans),
    each interval is also marked by whether a saccade was planned in it (onset work)."""

    def __init__(self, laws: tuple[Any, ...] = ()) -> None:
        self.intervals: list[float] = []
        self.planned: list[bool] = []
        # only the laws that count their plans (the timer's own work is inside the interval
        # it measures: no attribute misses, no generator)
        self._laws = tuple(
            w for w in laws if hasattr(w, "plans_made") and hasattr(w, "unreachable")
        )
        self._last: float | None = None
        self._count = self._plans()

    def _plans(self) -> int:
        n = 0
        for w in self._laws:
            n += w.plans_made + w.unreachable
        return n

    def on_tick(self, tick: Tick) -> None:
        now = time.perf_counter()
        count = self._plans()
        if self._last is not None:
            self.intervals.append(now - self._last)
            self.planned.append(count != self._count)
        self._count = count
        self._last = now

    def frame_intervals(self) -> list[float]:
        """The intervals in which no saccade was planned."""
        return [t for t, p in zip(self.intervals, self.planned, strict=True) if not p]

    def onset_intervals(self) -> list[float]:
        """The intervals in which a saccade was planned (in a synchronous head, every
        pursuing eye's plan on the same tick)."""
        return [t for t, p in zip(self.intervals, self.planned, strict=True) if p]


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


def _law_contenders(
    kind: str, axis: str, laws: dict[str, AxisLaws], peer: Callable[[np.ndarray], Any] | None
) -> tuple[list[Contender], Any, LawLPs]:
    """The contenders for one law (``kind`` of ``axis``), the reference, and the LPs its
    answers are checked with. For the saccade, the minimum-time selection over the horizons
    (``K_1 .. K_nmax``; the plan beyond is timed apart, see :func:`_saccade_bench`)."""
    from oculomotor.control.problems import OnlineMinTimeSaccadeLaw, OnlinePursuitLaw
    from oculomotor.peers.highs_direct import HighsLP

    def law_of(backend: str) -> Any:
        a = laws[backend]
        return a.pursuit if kind == "pursuit" else getattr(a.saccade, "near", a.saccade)

    highs = law_of("online-highs")
    if kind == "pursuit":
        reference: Any = OnlinePursuitLaw(highs.problem, solver=HighsLP)
        lps = LawLPs((highs.problem.lp,), (highs.problem.u_index,))
    else:
        reference = OnlineMinTimeSaccadeLaw(highs.problems, fallback=False, solver=HighsLP)
        horizons = highs.problems.horizons
        lps = LawLPs(horizons, tuple(lp.labels["u"].start for lp in horizons), highs.domain)
    contenders = [Contender(b, law_of(b)) for b in ("explicit", "online-daqp", "online-highs")]
    contenders.insert(2, Contender("highs-direct", reference))
    if kind == "pursuit" and axis == "pan" and peer is not None:
        contenders.append(Contender("do-mpc", peer, max_calls=100))
    return contenders, reference, lps


# Warm calls per input: the explicit law's are short enough to want more samples.
WARM_REPEAT = {"explicit": 10, "online-daqp": 3}


def _law_rows(
    recorded: UnitLaws,
    laws: dict[str, UnitLaws],
    peer: Callable[[np.ndarray], Any] | None,
    max_calls: int,
) -> list[dict[str, Any]]:
    """One row per law and backend: each law's contenders on (up to ``max_calls`` of) the
    parameters it was called with in the recorded run, checked against HiGHS direct."""
    rows: list[dict[str, Any]] = []
    for i, axis in enumerate(("pan", "tilt")):
        for kind in ("pursuit", "saccade"):
            wrapper = getattr(recorded.axes[i], kind)
            assert isinstance(wrapper, Recording)
            calls = wrapper.calls[:max_calls]
            if not calls:
                continue
            by_backend = {b: u.axes[i] for b, u in laws.items()}
            contenders, reference, lps = _law_contenders(kind, axis, by_backend, peer)
            rows += compare(
                f"{kind}-{axis}",
                contenders,
                reference,
                lps,
                calls,
                warm_repeat=lambda b: WARM_REPEAT.get(b, 1),
            )
    return rows


class _TimedModel:
    """DAQP's model inside a :class:`~oculomotor.control.problems.DaqpLP`, its calls timed:
    ``update`` + ``solve`` through DAQP's own Python interface (``api_s``) and the solve
    inside DAQP as it reports it (``solve_s``)."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self.api_s = 0.0
        self.solve_s = 0.0
        self._t0 = 0.0

    def update(self, **kw: Any) -> Any:
        self._t0 = time.perf_counter()
        return self.model.update(**kw)

    def solve(self) -> Any:
        out = self.model.solve()
        self.api_s += time.perf_counter() - self._t0
        self.solve_s += out[3]["solve_time"]
        return out


def _time_daqp_law(law: Any, daqps: list[Any], calls: list[np.ndarray]) -> dict[str, float]:
    """p50 (us) of ``law``'s calls on ``calls`` in order (after a reset, as in a run), of
    DAQP's ``update`` + ``solve`` within them, and of DAQP's solve as it reports it."""
    timed = [_TimedModel(s._model) for s in daqps]
    for s, t in zip(daqps, timed, strict=True):
        s._model = t
    law.reset()
    whole, api, own = [], [], []
    try:
        for p in calls:
            a0, s0 = sum(t.api_s for t in timed), sum(t.solve_s for t in timed)
            t0 = time.perf_counter()
            law(p)
            whole.append(time.perf_counter() - t0)
            api.append(sum(t.api_s for t in timed) - a0)
            own.append(sum(t.solve_s for t in timed) - s0)
    finally:
        for s, t in zip(daqps, timed, strict=True):
            s._model = t.model
        law.reset()
    return {
        k: float(np.percentile(np.asarray(x) * 1e6, 50))
        for k, x in (("call", whole), ("api", api), ("solve", own))
    }


def _daqp_overhead(recorded: UnitLaws, online: UnitLaws, max_calls: int) -> list[dict[str, Any]]:
    """For each online DAQP law, on the recorded inputs: the law's call against DAQP's own
    share of it, p50 (us): ``call_p50_us`` the whole call, ``api_p50_us`` DAQP's ``update`` +
    ``solve`` calls within it, ``solve_p50_us`` DAQP's solve as it reports it. The glue is
    the rest."""
    from oculomotor.control.problems import DaqpLP

    rows = []
    for i, axis in enumerate(("pan", "tilt")):
        for kind in ("pursuit", "saccade"):
            wrapper = getattr(recorded.axes[i], kind)
            law = getattr(online.axes[i], kind)
            law = getattr(law, "near", law)
            daqps = [s for s in getattr(law, "solvers", ()) if isinstance(s, DaqpLP)]
            calls = wrapper.calls[:max_calls]
            if not daqps or not calls:
                continue
            t = _time_daqp_law(law, daqps, calls)
            rows.append(
                {
                    "law": f"{kind}-{axis}",
                    "calls": len(calls),
                    "call_p50_us": round(t["call"], 1),
                    "api_p50_us": round(t["api"], 1),
                    "solve_p50_us": round(t["solve"], 1),
                    "call_over_api": round(t["call"] / t["api"], 2) if t["api"] > 0 else None,
                }
            )
    return rows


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
    online = scenario_laws(scenario, "online")  # DAQP
    online_highs = scenario_laws(scenario, "online-highs")
    recorded = explicit.replace_laws(lambda axis, kind, law: Recording(law))
    timer = TickTimer(tuple(a.saccade for a in explicit.axes))
    simulate(scenario, laws=recorded, sinks=(timer,))
    ticks = timer.intervals
    frame_ticks = timer.frame_intervals()
    throughput = {}
    for name, laws in (("explicit", explicit), ("online-daqp", online)):
        t0 = time.perf_counter()
        result = simulate(scenario, laws=laws)
        throughput[name] = len(result.t) * len(result.eyes) / (time.perf_counter() - t0)
    head = _head_bench(head_scenario or default_head_scenario(), cache)
    saccades = _saccade_bench(cache)
    peer = _peer_pursuit(online_highs.pan) if peers else None
    by_backend = {"explicit": explicit, "online-daqp": online, "online-highs": online_highs}
    rows = _law_rows(recorded, by_backend, peer, max_calls)
    t50, t99 = percentiles_us(ticks)
    f50, f99 = percentiles_us(frame_ticks or ticks)
    ratios = peer_ratios(rows)
    overhead = _daqp_overhead(recorded, online, max_calls)
    vision = _vision_bench(scenario, cache)
    return {
        "scenario": scenario.name,
        "laws": rows,
        "ratios": ratios,
        "daqp_overhead": overhead,
        "tick": {
            "p50_us": round(t50, 1),
            "p99_us": round(t99, 1),
            "without_onset_p50_us": round(f50, 1),
            "without_onset_p99_us": round(f99, 1),
            "onset_ticks": len(ticks) - len(frame_ticks),
        },
        **head,
        **saccades,
        **vision,
        "sim_ticks_per_s": round(throughput["explicit"], 1),
        "sim_ticks_per_s_online": round(throughput["online-daqp"], 1),
        "peer": "do-mpc" if peer is not None else "not installed (pip install -e '.[bench]')",
    }


class _TimedSaccade:
    """A saccade-law wrapper that times every call and tells calls that made a plan (the
    onset work of :class:`~oculomotor.control.planner.PlannedSaccadeLaw`) from the rest."""

    def __init__(self, law: Law) -> None:
        self.law = law
        self.n_params = law.n_params
        self.frame_s: list[float] = []
        self.onset_s: list[float] = []
        self.onset_params: list[np.ndarray] = []

    def reset(self) -> None:
        if isinstance(self.law, StatefulLaw):
            self.law.reset()

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        before = getattr(self.law, "plans_made", 0) + getattr(self.law, "unreachable", 0)
        t0 = time.perf_counter()
        out = self.law(p)
        dt = time.perf_counter() - t0
        after = getattr(self.law, "plans_made", 0) + getattr(self.law, "unreachable", 0)
        if after != before:
            self.onset_s.append(dt)
            self.onset_params.append(np.array(p, dtype=float))
        else:
            self.frame_s.append(dt)
        return out


def _saccade_bench(cache: DiskCache | None) -> dict[str, Any]:
    """Saccades of every size (``scenarios/saccades/main-sequence.toml``, 3-70 deg): the
    per-frame saccade call over the run, and the onset work (a plan) on its own, as it
    happens in the run (each run starts its solvers afresh, so a horizon's first plan is a
    cold start) and replayed on the warm solvers afterwards."""
    from oculomotor.scenario import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "saccades" / "main-sequence.toml"
    sc = load_scenario(path)
    laws = scenario_laws(sc, "explicit", cache)
    simulate(sc, laws=laws, stream=None)  # warm-up: kernels compiled, caches loaded
    timed = laws.replace_laws(
        lambda axis, kind, law: _TimedSaccade(law) if kind == "saccade" else law
    )
    simulate(sc, laws=timed, stream=None)
    frame: list[float] = []
    onset: list[float] = []
    warm: list[float] = []
    for a in timed.axes:
        w = a.saccade
        assert isinstance(w, _TimedSaccade)
        frame += w.frame_s
        onset += w.onset_s
        planner = getattr(w.law, "planner", None)
        for p in w.onset_params:
            if planner is not None:
                t0 = time.perf_counter()
                planner.plan(p)
                warm.append(time.perf_counter() - t0)
    f50, f99 = percentiles_us(frame)
    out: dict[str, Any] = {
        "saccade_scenario": sc.name,
        "saccade_frame": {"calls": len(frame), "p50_us": round(f50, 1), "p99_us": round(f99, 1)},
    }
    for key, vals in (("saccade_onset", onset), ("saccade_onset_warm", warm)):
        if vals:
            o50, o99 = percentiles_us(vals)
            out[key] = {
                "plans": len(vals),
                "p50_ms": round(o50 / 1e3, 2),
                "p99_ms": round(o99 / 1e3, 2),
                "max_ms": round(max(vals) * 1e3, 2),
            }
    return out


# The head sizes the bench times (eyes): the per-eye cost of a tick should stay about constant.
HEAD_SIZES = (1, 2, 4, 8)


def _point(v: np.ndarray) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def head_with_eyes(scenario: Scenario, n: int) -> Scenario:
    """``scenario`` with ``n`` forward-facing eyes spread evenly over the first two eyes'
    span (one eye: at their midpoint), each starting as the first does; no expectations."""
    import dataclasses

    first, last = scenario.eyes[0], scenario.eyes[-1]
    a, b = np.asarray(first.position_m), np.asarray(last.position_m)
    where = [0.5] if n == 1 else list(np.linspace(0.0, 1.0, n))
    eyes = tuple(
        dataclasses.replace(first, name=f"eye{i + 1}", position_m=_point(a + w * (b - a)))
        for i, w in enumerate(where)
    )
    return dataclasses.replace(scenario, eyes=eyes, expectations=())


def _head_runs(scenario: Scenario, laws: UnitLaws, runs: int) -> dict[str, float]:
    """Per-tick p50/p99 (all ticks, without those that planned a saccade, and of those
    alone: ``o50``/``o99``, NaN without any) and simulated seconds per wall second, each the
    best of ``runs`` runs (timeit's convention: the machine's noise only ever adds time)."""
    simulate(scenario, laws=laws)  # warm-up: compiled kernels and caches loaded
    best = {"factor": 0.0, "p50": math.inf, "p99": math.inf, "w50": math.inf, "w99": math.inf}
    best |= {"o50": math.inf, "o99": math.inf}
    for _ in range(runs):
        timer = TickTimer(tuple(a.saccade for a in laws.axes))
        result = simulate(scenario, laws=laws, sinks=(timer,))
        best["factor"] = max(best["factor"], result.sim_time_s / result.wall_time_s)
        q50, q99 = percentiles_us(timer.intervals)
        r50, r99 = percentiles_us(timer.frame_intervals() or timer.intervals)
        onsets = timer.onset_intervals()
        o50, o99 = percentiles_us(onsets) if onsets else (math.nan, math.nan)
        pairs = (("p50", q50), ("p99", q99), ("w50", r50), ("w99", r99), ("o50", o50))
        for key, value in (*pairs, ("o99", o99)):
            best[key] = min(best[key], value)  # NaN never wins (min keeps the first)
    for key in ("o50", "o99"):
        if math.isinf(best[key]):
            best[key] = math.nan
    return best


def _us(value: float) -> float | None:
    """A figure in microseconds for the JSON (None: nothing was timed)."""
    return None if math.isnan(value) else round(value, 1)


def _head_bench(scenario: Scenario, cache: DiskCache | None, runs: int = 5) -> dict[str, Any]:
    """The head, control only: per-tick p50/p99 of the whole loop and simulated seconds per
    wall second of ``simulate`` (set-up included), for the scenario's own eyes
    (``head_tick``) and for :data:`HEAD_SIZES` eyes (``head_ticks``), warm laws."""
    laws = scenario_laws(scenario, "explicit", cache)
    own = _head_runs(scenario, laws, runs)
    sizes = []
    for n in HEAD_SIZES:
        b = own if n == len(scenario.eyes) else _head_runs(head_with_eyes(scenario, n), laws, runs)
        sizes.append(
            {
                "eyes": n,
                "p50_us": round(b["p50"], 1),
                "p99_us": round(b["p99"], 1),
                "without_onset_p99_us": round(b["w99"], 1),
                "onset_p50_us": _us(b["o50"]),
                "onset_p99_us": _us(b["o99"]),
                "realtime_factor": round(b["factor"], 1),
            }
        )
    return {
        "head_scenario": scenario.name,
        "head_tick": {
            "eyes": len(scenario.eyes),
            "p50_us": round(own["p50"], 1),
            "p99_us": round(own["p99"], 1),
            "without_onset_p50_us": round(own["w50"], 1),
            "without_onset_p99_us": round(own["w99"], 1),
            "onset_p50_us": _us(own["o50"]),
            "onset_p99_us": _us(own["o99"]),
        },
        "head_realtime_factor": round(own["factor"], 1),
        "head_ticks": sizes,
    }


def _vision_bench(scenario: Scenario, cache: DiskCache | None, runs: int = 3) -> dict[str, Any]:
    """The detector alone (frames/s at 640x480 and 1024x768, rendering excluded), and the
    wall time of a paper scenario run on rendered frames against its ideal twin (best of
    ``runs`` each, warm laws)."""
    import dataclasses

    from oculomotor.scenario.model import CameraKind
    from oculomotor.vision.detect import bench_detection

    det = bench_detection(frames=300)
    laws = scenario_laws(scenario, "explicit", cache)
    ideal = dataclasses.replace(
        scenario, camera=dataclasses.replace(scenario.camera, kind=CameraKind.IDEAL)
    )
    rendered = dataclasses.replace(
        scenario, camera=dataclasses.replace(scenario.camera, kind=CameraKind.RENDERED)
    )
    simulate(ideal, laws=laws)  # warm-up
    walls = {}
    frames = 0
    for name, sc in (("ideal", ideal), ("rendered", rendered)):
        best = math.inf
        for _ in range(runs):
            res = simulate(sc, laws=laws)
            best = min(best, res.wall_time_s)
            frames = sum(sum(v.values()) for v in res.frames_processed.values())
        walls[name] = best
    return {
        "detection": {
            size: {"frames_per_s": round(v["frames_per_s"], 1), "rms_px": round(v["rms_px"], 4)}
            for size, v in det.items()
        },
        "rendered_run": {
            "scenario": scenario.name,
            "ideal_wall_s": round(walls["ideal"], 3),
            "rendered_wall_s": round(walls["rendered"], 3),
            "ratio": round(walls["rendered"] / walls["ideal"], 2),
            "frames_processed": frames,
        },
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


def _format_extras(res: dict[str, Any]) -> list[str]:
    """The lines of the parts of a bench that may be missing: detection, the rendered run,
    the saccade law per frame and its onsets."""
    lines: list[str] = []
    d = res.get("detection")
    if d:
        lines.append(
            "  target detection (OpenCV, render excluded): "
            + ", ".join(
                f"{k} {v['frames_per_s']:.0f} frames/s ({v['rms_px']:.3f} px RMS)"
                for k, v in d.items()
            )
        )
    r = res.get("rendered_run")
    if r:
        lines.append(
            f"  {r['scenario']} on rendered frames: {r['rendered_wall_s']:.2f} s wall against "
            f"{r['ideal_wall_s']:.2f} s ideal ({r['ratio']:.2f}x; {r['frames_processed']} frames "
            "rendered and searched)"
        )
    f = res.get("saccade_frame")
    if f:
        lines.append(
            f"  saccade law per frame over {res['saccade_scenario']} (3-70 deg moves): "
            f"{f['calls']} calls, p50 {f['p50_us']:.1f} us, p99 {f['p99_us']:.1f} us"
        )
    for key, label in (
        ("saccade_onset", "as run (a horizon's first plan starts its solver cold)"),
        ("saccade_onset_warm", "replayed on the warm solvers"),
    ):
        o = res.get(key)
        if o:
            lines.append(
                f"  saccade onset (one minimum-time plan), {label}: {o['plans']} plans, "
                f"p50 {o['p50_ms']:.2f} ms, p99 {o['p99_ms']:.2f} ms, max {o['max_ms']:.2f} ms"
            )
    return lines


def _format_laws(res: dict[str, Any]) -> list[str]:
    """The law table (warm, then cold, p50/p99/max; whether the answers agree with HiGHS
    direct) and the ratios of every agreeing backend to the explicit law."""
    q = ("p50", "p99", "max")
    head = "".join(f"{k + ' us':>9}" for k in q)
    lines = [
        f"  {'law':<14}{'backend':<14}{'calls':>6}{head}  | cold{head}  agrees with HiGHS direct"
    ]
    for r in res["laws"]:
        warm = "".join(f"{r[k + '_us']:>9.1f}" for k in q)
        cold = "".join(f"{r['cold_' + k + '_us']:>9.1f}" for k in q)
        agrees = "yes" if r["agrees"] else f"NO ({r['disagreements']}: {r['disagreement']})"
        lines.append(
            f"  {r['law']:<14}{r['backend']:<14}{r['calls']:>6}{warm}  |     {cold}  {agrees}"
        )
    lines.append("  ratios to the explicit law (warm p50/p99/max | cold p50/p99/max):")
    for x in res["ratios"]:
        keys = ("p50_ratio", "p99_ratio", "max_ratio", "cold_p50_ratio", "cold_p99_ratio")
        if not x["agrees"]:
            text = "disagrees with the reference: not timed as a win"
        else:
            v = [x[k] for k in (*keys, "cold_max_ratio")]
            text = " / ".join(f"{a:.1f}x" for a in v[:3]) + " | "
            text += " / ".join(f"{a:.1f}x" for a in v[3:])
        lines.append(f"    {x['law']:<14}{x['versus']:<14}{text}")
    return lines


def _onset_text(h: dict[str, Any]) -> str:
    """``"; ticks that planned p50 .. us, p99 .. us"`` of a head entry (empty without any)."""
    if h.get("onset_p99_us") is None:
        return ""
    return f"; ticks that planned p50 {h['onset_p50_us']:.0f} us, p99 {h['onset_p99_us']:.0f} us"


def format_bench(res: dict[str, Any]) -> str:
    lines = [f"bench on scenario {res['scenario']}", *_format_laws(res)]
    for o in res.get("daqp_overhead", ()):
        if o["call_over_api"] is None:
            lines.append(f"  online DAQP {o['law']}: no LP solved on these inputs (landed)")
            continue
        lines.append(
            f"  online DAQP {o['law']}: a call p50 {o['call_p50_us']:.1f} us, of it DAQP's "
            f"update + solve {o['api_p50_us']:.1f} us ({o['call_over_api']}x), its solve "
            f"{o['solve_p50_us']:.1f} us"
        )
    t = res["tick"]
    lines.append(
        f"  full control tick of one eye, explicit laws (measure, IK, estimator, guards, laws,"
        f" plant): p50 {t['p50_us']:.0f} us, p99 {t['p99_us']:.0f} us; without the "
        f"{t['onset_ticks']} ticks that planned a saccade: p50 {t['without_onset_p50_us']:.0f}"
        f" us, p99 {t['without_onset_p99_us']:.0f} us"
    )
    lines.append(
        f"  simulation throughput: {res['sim_ticks_per_s']:.0f} eye-ticks/s explicit,"
        f" {res['sim_ticks_per_s_online']:.0f} online; peer: {res['peer']}"
    )
    h = res["head_tick"]
    lines.append(
        f"  head tick, {h['eyes']} eyes ({res['head_scenario']}, control only): p50 "
        f"{h['p50_us']:.0f} us, p99 {h['p99_us']:.0f} us (without onsets p99 "
        f"{h['without_onset_p99_us']:.0f} us{_onset_text(h)}); "
        f"{res['head_realtime_factor']:.0f}x real time"
    )
    one = next((h for h in res.get("head_ticks", ()) if h["eyes"] == 1), None)
    for h in res.get("head_ticks", ()):
        per_eye = f", {h['p50_us'] / one['p50_us']:.2f}x one eye's p50" if one else ""
        lines.append(
            f"    {h['eyes']} eyes: p50 {h['p50_us']:.0f} us, p99 {h['p99_us']:.0f} us (without "
            f"onsets {h['without_onset_p99_us']:.0f} us{_onset_text(h)}), "
            f"{h['realtime_factor']:.0f}x real time" + per_eye
        )
    lines += _format_extras(res)
    return "\n".join(lines)


def default_scenario_path() -> Path:
    return Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "sinusoid-0.60hz.toml"


def default_head_scenario() -> Scenario:
    from oculomotor.scenario import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "head" / "binocular-sinusoid.toml"
    return load_scenario(path)
