"""The two behaviour studies (``oculomotor study search|acceleration --out DIR``): each is a
sweep of a scenario in ``scenarios/studies/`` (:mod:`oculomotor.research.sweep`), a table
aggregated from its rows, and a PNG. Both are plain sweeps: the README gives the equivalent
``oculomotor sweep`` command, and the Parquet table is in ``DIR`` for other questions.

(a) **search**: chameleon vs human vs owl vs belief scanning on one random-target search task,
on the paper's robot (``search-random.toml``) and on the chameleon head
(``search-chameleon.toml``): per head and policy, time to detection (median, mean, 90 % and
max over the random directions, and how many were found), visual-field coverage per second,
binocular overlap and the forward/backward correlation while both eyes scan.

(b) **acceleration**: the largest constant acceleration tracked without losing the target
(``accel-track.toml``), against the pursuit law's ``v_max`` and the unit's acceleration bound:
"by pursuit alone" (no saccade, the target never leaves the window) and "not lost" (saccades
allowed, the eye never goes back to scanning).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oculomotor.errors import ConfigError
from oculomotor.progress import STDERR, Stream, resolve
from oculomotor.research.sweep import Param, SweepReport, plan_sweep, run_sweep
from oculomotor.scenario.paths import shipped_dir
from oculomotor.viz.study_figures import plot_acceleration, plot_search

__all__ = [
    "ACCELERATIONS_DEG_S2",
    "POLICIES",
    "SEARCH_HEADS",
    "StudyResult",
    "acceleration_study",
    "random_directions",
    "search_study",
]

POLICIES = ("paper-chameleon", "paper-human", "paper-owl", "paper-belief")
# study (a)'s heads: the scenario of each and the behaviours (scan policies) it compares
SEARCH_HEADS: dict[str, tuple[str, tuple[str, ...]]] = {
    "paper": ("search-random.toml", POLICIES),
    "chameleon": (
        "search-chameleon.toml",
        ("chameleon-head", "chameleon-head-human", "chameleon-head-owl", "chameleon-head-belief"),
    ),
}
ACCELERATIONS_DEG_S2 = (20, 40, 50, 60, 70, 80, 90, 120, 160, 200, 250, 300, 400)
V_MAX_DEG_S2 = (10.0, 20.0, 30.0, 45.0)
UNIT_ACCEL_STEPS_S2 = (2000, 3889, 5833)  # ~103, 200, 300 deg/s^2 at 185.1428 arcsec/step
# accel-track.toml: the target starts at -140 deg and accelerates until it moves at 100 deg/s,
# or until it has travelled 260 deg (so it stays inside the unit's +-158.9 deg), whichever
# comes first; the run ends then.
END_SPEED_DEG_S = 100.0
TRAVEL_DEG = 260.0
BASE_DURATION_S = 0.2


def run_duration_s(accel_deg_s2: float) -> float:
    """How long accel-track.toml runs at this acceleration (see the constants)."""
    v_end = min(END_SPEED_DEG_S, math.sqrt(2.0 * accel_deg_s2 * TRAVEL_DEG))
    return round(BASE_DURATION_S + v_end / accel_deg_s2, 4)


@dataclass
class StudyResult:
    """A study's table, figure and rows; a study of several sweeps has them all in
    ``parquets`` and ``reports`` (``parquet`` and ``report`` are the first)."""

    table: list[dict[str, Any]]  # the aggregated rows
    markdown: str
    figure: Path
    parquet: Path
    report: SweepReport
    parquets: tuple[Path, ...] = ()
    reports: tuple[SweepReport, ...] = ()


def _scenario(name: str) -> Path:
    """A study's scenario file, shipped with the package (``scenarios/studies/``)."""
    return Path(str(shipped_dir("scenarios") / "studies" / name))


def random_directions(n: int, seed: int = 2026, lo: float = -150.0, hi: float = 150.0) -> list:
    """``n`` azimuths (deg, rounded to 0.1 deg) in ``[lo, hi]``, stratified: one drawn in the
    middle half of each of ``n`` equal bins, so no two are closer than half a bin (12.5 deg for
    12 over 300 deg; plain uniform draws gave near-duplicates such as -96.8 and -96.3)."""
    rng = np.random.default_rng(seed)
    width = (hi - lo) / n
    centres = lo + width * (np.arange(n) + 0.5)
    return [round(float(a), 1) for a in centres + rng.uniform(-width / 4, width / 4, n)]


def _markdown(rows: Sequence[dict[str, Any]], cols: Sequence[tuple[str, str]]) -> str:
    head = "| " + " | ".join(title for _, title in cols) + " |"
    rule = "|" + "|".join("---" for _ in cols) + "|"
    lines = [head, rule]
    for r in rows:
        cells = []
        for key, _ in cols:
            v = r.get(key)
            cells.append("-" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v)))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _out_dir(out: str | os.PathLike[str]) -> Path:
    """``--out``, checked by the one output rule (:mod:`oculomotor.outputs`), created if
    missing (its parent must exist)."""
    from oculomotor.outputs import Output, check_outputs

    check_outputs([Output("--out", out, folder=True)])
    path = Path(out)
    path.mkdir(exist_ok=True)
    return path


def _rows(parquet: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    return pq.read_table(parquet).to_pylist()


def _stat(values: Sequence[float | None], fn: Any) -> float | None:
    got = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return float(fn(got)) if got else None


# ---------------------------------------------------------------- (a) search
def policy_name(behavior: str) -> str:
    """A search behaviour's policy as the table names it (``paper-owl`` -> ``owl``,
    ``chameleon-head`` -> ``chameleon``)."""
    if behavior == "chameleon-head":
        return "chameleon"
    return behavior.removeprefix("paper-").removeprefix("chameleon-head-")


def _search_row(head: str, policy: str, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Study (a)'s row of ``policy`` on ``head``: its runs' detections, coverage and overlap."""
    mine = [r for r in rows if r["head.behavior"] == policy and r["status"] != "error"]
    lat = [r.get("research.detection_latency_s") for r in mine]
    found = sum(v is not None for v in lat)
    return {
        "head": head,
        "policy": policy_name(policy),
        "runs": len(mine),
        "found": found,
        "latency_median_s": _stat(lat, np.median),
        "latency_median_all_s": _median_all(lat),
        "latency_mean_s": _stat(lat, np.mean),
        "latency_p90_s": _stat(lat, lambda x: np.percentile(x, 90)),
        "latency_max_s": _stat(lat, np.max),
        "coverage_per_s": _stat([r.get("research.coverage_per_s_union") for r in mine], np.mean),
        "coverage_cumulative": _stat(
            [r.get("research.coverage_cumulative_union") for r in mine], np.mean
        ),
        "overlap_scan": _stat(
            [r.get("research.binocular_overlap_scan_mean") for r in mine], np.mean
        ),
        "scan_correlation": _stat(
            [r.get("head.scan_forward_backward_correlation") for r in mine], np.mean
        ),
        "_latencies": [v for v in lat if v is not None],
        "_coverage": [v for r in mine if (v := r.get("research.coverage_per_s_union")) is not None],
        "_overlap": [
            v for r in mine if (v := r.get("research.binocular_overlap_scan_mean")) is not None
        ],
    }


def _median_all(values: Sequence[float | None]) -> float | None:
    """The median over every run, a target never found counted as found never (after any
    found one): None when half the runs or more never found it. The median over the found
    runs alone rewards a policy for the targets it misses (the human's 29 of 48 on the paper
    robot have a lower median than the belief's 48 of 48)."""
    if not values:
        return None
    got = np.array([math.inf if v is None else float(v) for v in values])
    med = float(np.median(got))
    return med if math.isfinite(med) else None


SEARCH_COLUMNS = [
    ("head", "head"),
    ("policy", "policy"),
    ("runs", "runs"),
    ("found", "found"),
    ("latency_median_all_s", "median time to detection, all runs (s)"),
    ("latency_median_s", "median, found runs (s)"),
    ("latency_mean_s", "mean (s)"),
    ("latency_p90_s", "90 % (s)"),
    ("latency_max_s", "max (s)"),
    ("coverage_per_s", "field covered per s"),
    ("coverage_cumulative", "covered in the run"),
    ("overlap_scan", "binocular overlap (scanning)"),
    ("scan_correlation", "forward/backward correlation"),
]


def _search_sweep(
    head: str,
    placements: Sequence[float],
    parquet: Path,
    duration_s: float | None,
    repeat: int,
    backend: str,
    cache: str | os.PathLike[str] | None,
    stream: Stream,
    sweep: dict[str, Any],
) -> tuple[list[dict[str, Any]], SweepReport]:
    """One head's sweep of study (a): its policies x ``placements``; its rows and report."""
    scenario, policies = SEARCH_HEADS[head]
    params = [
        Param("head.behavior", policies),
        Param("targets[0].azimuth.center_deg", tuple(placements)),
    ]
    if duration_s is not None:
        params.append(Param("scenario.duration_s", (float(duration_s),)))
    plan = plan_sweep(_scenario(scenario), params, repeat, backend=backend, cache=cache)
    report = run_sweep(plan, parquet, stream=stream, **sweep)
    return _rows(parquet), report


def search_study(
    out: str | os.PathLike[str],
    *,
    directions: int = 48,
    heads: Sequence[str] = tuple(SEARCH_HEADS),
    duration_s: float | None = None,
    belief_figures: bool = True,
    repeat: int = 1,
    backend: str = "explicit",
    cache: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    stream: Stream = STDERR,
) -> StudyResult:
    """Study (a) (see the module): per head of :data:`SEARCH_HEADS`, ``directions`` random
    target azimuths (stratified, no near-duplicates) x its policies x ``repeat`` noise seeds
    (``duration_s``: the runs' length, default the scenarios'). ``belief_figures``: also run
    each head's belief scan once more at the first placement and draw its belief over time
    (``belief-<head>.png``, and ``belief-<head>.rrd`` for rerun)."""
    folder = _out_dir(out)
    if not heads or any(h not in SEARCH_HEADS for h in heads):
        raise ConfigError(f"expected heads among {list(SEARCH_HEADS)}, got {heads}", key="heads")
    sweep = {"workers": workers, "dask_local": dask_local, "scheduler": scheduler}
    table: list[dict[str, Any]] = []
    reports = []
    parquets = []
    for head in heads:
        parquet = folder / f"search-{head}.parquet"
        placements = random_directions(directions)
        rows, report = _search_sweep(head, placements, parquet, duration_s, repeat, backend,
                                     cache, stream, sweep)  # fmt: skip
        reports.append(report)
        parquets.append(parquet)
        table += [_search_row(head, policy, rows) for policy in SEARCH_HEADS[head][1]]
    md = _markdown(table, SEARCH_COLUMNS)
    figure = folder / "search.png"
    plot_search(table, figure)
    for head in heads if belief_figures else ():  # the belief itself, on one placement
        scenario, policies = SEARCH_HEADS[head]
        belief_run(
            _scenario(scenario),
            policies[-1],
            random_directions(directions)[0],
            folder / f"belief-{head}.png",
            folder / f"belief-{head}.rrd",
            backend=backend,
            cache=cache,
        )
    _write(folder / "search.md", md, stream)
    return StudyResult(
        [{k: v for k, v in r.items() if not k.startswith("_")} for r in table],
        md,
        figure,
        parquets[0],
        reports[0],
        tuple(parquets),
        tuple(reports),
    )


def belief_run(
    scenario: str | os.PathLike[str],
    behavior: str,
    azimuth_deg: float,
    figure: str | os.PathLike[str],
    rrd: str | os.PathLike[str] | None = None,
    *,
    duration_s: float = 6.0,
    every_s: float = 0.25,
    backend: str = "explicit",
    cache: str | os.PathLike[str] | None = None,
) -> Any:
    """One search run of ``behavior`` (a belief scan) with the target at ``azimuth_deg``: its
    belief every ``every_s`` seconds of the first ``duration_s`` (the search, and the
    tracking after it: a :class:`~oculomotor.viz.belief_view.BeliefSink`),
    drawn to ``figure`` and, with ``rrd``, recorded with the run as a rerun image layer.
    ``backend`` as the sweep's: ``"auto"`` solves online, as the sweep does for a tuning run
    this few times."""
    from oculomotor.control.cache import DiskCache, default_cache_dir
    from oculomotor.scenario.loader import load_scenario
    from oculomotor.sim.parts import SimClock
    from oculomotor.sim.run import build_rig, run_rig
    from oculomotor.viz.belief_view import BeliefSink, log_belief, plot_belief

    over = {
        "head.behavior": behavior,
        "targets[0].azimuth.center_deg": azimuth_deg,
        "scenario.duration_s": duration_s,
    }
    sc = load_scenario(Path(scenario), over)
    disk = DiskCache(Path(cache) if cache is not None else default_cache_dir())
    backend = "online" if backend == "auto" else backend
    rig = build_rig(sc, backend=backend, cache=disk if backend == "explicit" else None, stream=None)
    shared = getattr(rig.slots[0].eye.scan, "shared", None)
    if shared is None:
        raise ConfigError(
            f"expected a behaviour with policy 'belief', got {behavior!r}", key="head.behavior"
        )
    sink = BeliefSink(shared.belief, tuple(s.mount for s in rig.slots), every_s)
    sinks: list[Any] = [sink]
    rec = None
    if rrd is not None:
        from oculomotor.viz.rerun_sink import RerunSink, recording

        rec = recording(sc.name, tuple(s.name for s in rig.slots), path=str(rrd))
        sinks.append(RerunSink(rec))
    run_rig(rig, SimClock(rig.period_s, rig.n_ticks), sinks)
    if rec is not None:
        log_belief(rec, sink)
        rec.flush()
    title = f"{sc.name}, {behavior}, target at {azimuth_deg:g} deg from t = 1 s"
    plot_belief(sink, Path(figure), title)
    return sink


# ---------------------------------------------------------------- (b) acceleration
def _acceleration_row(vm: float, ua: int, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Study (b)'s row of pursuit bound ``vm`` (deg/s^2) and unit acceleration ``ua``
    (steps/s^2): whether its laws were built, and the largest target accelerations tracked."""
    step_deg = 185.1428 / 3600.0
    mine = [
        r
        for r in rows
        if r["behavior.pursuit.v_max_deg_s2"] == vm and r["plant.axes.pan.max_accel_steps_s2"] == ua
    ]
    errors = [r for r in mine if r["status"] == "error"]
    ok = sorted(
        (r for r in mine if r["status"] != "error"),
        key=lambda r: r["targets[0].azimuth.acceleration_deg_s2"],
    )
    key = "targets[0].azimuth.acceleration_deg_s2"
    # an acceleration is tracked when every repeat of it is; by pursuit alone: no saccade,
    # made or refused at onset (pursuit failed either way), the target always in the window
    not_pursued = {
        r[key]
        for r in ok
        if r["eyes.left.saccades"] != 0
        or (r.get("eyes.left.saccades_refused") or 0) != 0
        or r["eyes.left.in_window_fraction"] < 1.0
    }
    lost = {r[key] for r in ok if r["eyes.left.lost"]}
    pursuit = [r[key] for r in ok if r[key] not in not_pursued]
    kept = [r[key] for r in ok if r[key] not in lost]
    return {
        "v_max_deg_s2": vm,
        "unit_accel_deg_s2": round(ua * step_deg, 1),
        "laws": "built" if ok else ("cannot be built" if errors else "-"),
        "pursuit_alone_max_deg_s2": _largest_prefix(ok, pursuit),
        "not_lost_max_deg_s2": _largest_prefix(ok, kept),
    }


def acceleration_study(
    out: str | os.PathLike[str],
    *,
    accelerations: Sequence[float] = ACCELERATIONS_DEG_S2,
    v_max: Sequence[float] = V_MAX_DEG_S2,
    unit_accel_steps_s2: Sequence[int] = UNIT_ACCEL_STEPS_S2,
    repeat: int = 1,
    backend: str = "auto",
    cache: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    dask_local: int | None = None,
    scheduler: str | None = None,
    stream: Stream = STDERR,
) -> StudyResult:
    """Study (b) (see the module); ``repeat`` noise seeds per condition (a row counts a
    condition tracked when every repeat of it is)."""
    folder = _out_dir(out)
    linked = tuple((float(a), run_duration_s(float(a))) for a in accelerations)
    params = [
        Param("behavior.pursuit.v_max_deg_s2", tuple(float(v) for v in v_max)),
        Param("plant.axes.pan.max_accel_steps_s2", tuple(int(u) for u in unit_accel_steps_s2)),
        Param("targets[0].azimuth.acceleration_deg_s2+scenario.duration_s", linked),
    ]
    plan = plan_sweep(_scenario("accel-track.toml"), params, repeat, backend=backend, cache=cache)
    parquet = folder / "acceleration.parquet"
    report = run_sweep(
        plan, parquet, workers=workers, dask_local=dask_local, scheduler=scheduler, stream=stream
    )
    rows = _rows(parquet)
    table = [
        _acceleration_row(float(vm), int(ua), rows) for vm in v_max for ua in unit_accel_steps_s2
    ]
    md = _markdown(
        table,
        [
            ("v_max_deg_s2", "pursuit v_max (deg/s^2)"),
            ("unit_accel_deg_s2", "unit acceleration bound (deg/s^2)"),
            ("laws", "laws"),
            ("pursuit_alone_max_deg_s2", "largest tracked by pursuit alone (deg/s^2)"),
            ("not_lost_max_deg_s2", "largest tracked without losing it (deg/s^2)"),
        ],
    )
    figure = folder / "acceleration.png"
    plot_acceleration(table, figure)
    _write(folder / "acceleration.md", md, stream)
    return StudyResult(table, md, figure, parquet, report)


def _largest_prefix(ok: Sequence[dict[str, Any]], passed: Sequence[float]) -> float | None:
    """The largest acceleration below which every tested one passed (a failure at a lower
    acceleration caps the answer there, whatever passed above it)."""
    best = None
    good = set(passed)
    for r in ok:
        a = r["targets[0].azimuth.acceleration_deg_s2"]
        if a not in good:
            break
        best = a
    return best


def _write(path: Path, text: str, stream: Stream) -> None:
    path.write_text(text + "\n")
    out = resolve(stream)
    if out is not None:
        print(f"table written to {path}", file=out)
