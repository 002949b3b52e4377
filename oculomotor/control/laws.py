"""The one way to get the laws of a pan-tilt unit: :func:`build_laws`.

Per axis (pan and tilt share a law when their LPs agree, e.g. the pursuit): the smooth-pursuit
law over ``[psi, psi_dot, e, e_dot]``, the minimum-time saccade laws for ``N = 1..n_max`` over
``[psi, psi_dot, e, e_dot, v_bar]`` and the saccade fallback, combined into the minimum-time
selection, and beyond ``K_nmax`` the minimum-time plan of
:class:`~oculomotor.control.planner.PlannedSaccadeLaw` (whole range). Two backends answer
the same ``law(p) -> (u, info)`` contract:

* :attr:`Backend.EXPLICIT` (the default): piecewise-affine laws, compiled by the project's own
  multi-parametric solver from the same CasADi LPs and cached on disk. Each law is compiled
  over the bounding box of its LP's feasible parameters (found by LPs,
  :func:`~oculomotor.control.explicit.feasible_box`), so the explicit feasible set ``K_N`` is
  the LP's whole feasible set, not a guessed box's share of it. The fallback is feasible
  everywhere; it is compiled over a cap box and its parameter clipped to it.
* :attr:`Backend.ONLINE`: the LPs solved at every call by DAQP, a dual active-set solver set
  up once per LP (:class:`~oculomotor.control.problems.DaqpLP`): it agrees with HiGHS (cost
  within 1e-6, same feasibility; ``oculomotor bench`` checks it on a run's inputs) at ~30x
  less time a call. Without the ``daqp`` package (the ``bench`` and ``test`` extras) the LPs
  go to HiGHS, as :attr:`Backend.ONLINE_HIGHS` does.
* :attr:`Backend.ONLINE_HIGHS`: the LPs solved by HiGHS through CasADi at every call (the
  reference the bench and the tests hold the others against).

:func:`compile_explicit` fills the cache ahead of time (``oculomotor compile``, the test
suite's session fixture) through the same per-law path, so each build is paid once. Which axis
a law belongs to is passed explicitly (``"pan"``/``"tilt"``), never recovered by identity.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import functools
import logging
import math
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from oculomotor.arguments import expect_instance, expect_stream
from oculomotor.control.build_eta import BuildEstimate
from oculomotor.control.cache import DiskCache
from oculomotor.control.explicit import (
    CompiledLP,
    ExplicitLaw,
    ExplicitMinTimeSaccadeLaw,
    compile_lp,
    feasible_box,
)
from oculomotor.control.law import AxisLaws, UnitLaws
from oculomotor.control.planner import MinTimePlanner, PlannedSaccadeLaw
from oculomotor.control.problems import (
    DaqpLP,
    LPSolverFactory,
    OnlineLP,
    OnlineMinTimeSaccadeLaw,
    OnlinePursuitLaw,
    ParametricLP,
    PursuitProblem,
    SaccadeProblems,
    build_pursuit,
    build_saccades,
    daqp_available,
    landing_set,
    saccade_domain,
)
from oculomotor.control.tuning import PursuitTuning, SaccadeTuning
from oculomotor.errors import ConfigError, ControllerBuildError
from oculomotor.models.head import EyePlant
from oculomotor.models.plant import AxisPlant, tracking_model
from oculomotor.progress import STDERR, Stream, build_bar, resolve

log = logging.getLogger(__name__)

AXES = ("pan", "tilt")
# The pursuit's compile cap (its feasible set must lie strictly inside, checked): radians, rad/s.
CAP_ERROR_RAD = 1.0
CAP_ERROR_RATE_RAD_S = 4.0


class Backend(enum.Enum):
    EXPLICIT = "explicit"  # piecewise-affine laws, compiled once and cached
    ONLINE = "online"  # the LPs solved at every call, by DAQP (HiGHS without it)
    ONLINE_HIGHS = "online-highs"  # the LPs solved by HiGHS (through CasADi) at every call

    @classmethod
    def parse(cls, value: Backend | str, key: str = "backend") -> Backend:
        if isinstance(value, Backend):
            return value
        try:
            return cls(value)
        except ValueError:
            raise ConfigError(
                f"expected one of {[b.value for b in cls]}, got {value!r}", key=key
            ) from None


class LawKind(enum.Enum):
    PURSUIT = "pursuit"
    SACCADE = "saccade"  # one horizon N of the minimum-time selection
    FALLBACK = "fallback"


# What an eye uses: the pursuit and the saccade horizons (beyond K_nmax the minimum-time plan
# of oculomotor.control.planner._mintime takes over, so the paper's fallback LP is not needed;
# it can still be compiled on request, ``oculomotor compile --laws fallback``).
EYE_KINDS = (LawKind.PURSUIT, LawKind.SACCADE)
ALL_KINDS = (LawKind.PURSUIT, LawKind.SACCADE, LawKind.FALLBACK)


@dataclass(frozen=True)
class CompileJob:
    """One explicit law to compile: an LP over a parameter box."""

    label: str  # e.g. "saccade-N2-pan"
    axis_name: str
    kind: LawKind
    horizon: int | None
    lp: ParametricLP
    lower: np.ndarray
    upper: np.ndarray
    u_index: int

    @functools.cached_property
    def digest(self) -> str:
        """Identity of the law (LP data and box): computed once, it is looked up often."""
        return self.lp.matrices().digest() + self.lower.tobytes().hex() + self.upper.tobytes().hex()


@dataclass(frozen=True)
class LawReport:
    """What building (or loading) one explicit law did, for ``oculomotor compile``."""

    label: str
    regions: int
    build_time_s: float
    tree_time_s: float | None  # None: the tree came from the cache
    from_cache: bool
    complete: bool
    path: Path | None


@functools.lru_cache(maxsize=128)
def _axis_jobs(
    axis_name: str,
    axis: AxisPlant,
    period_s: float,
    pursuit_tuning: PursuitTuning,
    saccade_tuning: SaccadeTuning,
    *,
    max_n: int | None = None,
    kinds: tuple[LawKind, ...] = EYE_KINDS,
) -> tuple[CompileJob, ...]:
    """The explicit laws of one axis, built once per process and configuration: building
    the CasADi problems and their feasible boxes takes ~0.5 s, and a session runs many
    scenarios of one tuning."""
    model = tracking_model(axis, period_s, pursuit_tuning.target_speed_time_constant_s)
    pursuit = build_pursuit(model, pursuit_tuning)
    sacc = build_saccades(model, saccade_tuning, pursuit)
    jobs: list[CompileJob] = []
    if LawKind.PURSUIT in kinds:
        jobs.append(_pursuit_job(axis_name, axis, pursuit))
    dom_lo, dom_hi = saccade_domain(axis)
    if LawKind.SACCADE in kinds:
        jobs += _saccade_jobs(axis_name, sacc, dom_lo, dom_hi, max_n)
    if LawKind.FALLBACK in kinds:
        lp = sacc.fallback
        jobs.append(
            CompileJob(
                f"fallback-{axis_name}",
                axis_name,
                LawKind.FALLBACK,
                None,
                lp,
                dom_lo,
                dom_hi,
                lp.labels["u"].start,
            )
        )
    return tuple(jobs)


def _pursuit_job(axis_name: str, axis: AxisPlant, pursuit: PursuitProblem) -> CompileJob:
    """The pursuit law of an axis, over its LP's feasible box within a cap."""
    r = axis.max_rate_rad_s
    # psi plays no part in the pursuit LP (pinned): a canonical cap, so both axes share it
    cap_lo = np.array([-1.0, -r, -CAP_ERROR_RAD, -CAP_ERROR_RATE_RAD_S])
    lo, hi = _checked_box(pursuit.lp, cap_lo, -cap_lo, free_ok=(0, 1))
    return CompileJob(
        f"pursuit-{axis_name}",
        axis_name,
        LawKind.PURSUIT,
        None,
        pursuit.lp,
        lo,
        hi,
        pursuit.u_index,
    )


def _saccade_jobs(
    axis_name: str,
    sacc: SaccadeProblems,
    dom_lo: np.ndarray,
    dom_hi: np.ndarray,
    max_n: int | None,
) -> list[CompileJob]:
    """The saccade laws of an axis, ``N = 1..n`` (all horizons, or the first ``max_n``), each
    over its LP's feasible box within the saccade domain."""
    n = len(sacc.horizons) if max_n is None else min(max_n, len(sacc.horizons))
    jobs = []
    for N, lp in enumerate(sacc.horizons[:n], start=1):
        lo, hi = feasible_box(lp, dom_lo, dom_hi)
        jobs.append(
            CompileJob(
                f"saccade-N{N}-{axis_name}",
                axis_name,
                LawKind.SACCADE,
                N,
                lp,
                lo,
                hi,
                lp.labels["u"].start,
            )
        )
    return jobs


def _checked_box(
    lp: ParametricLP, cap_lo: np.ndarray, cap_hi: np.ndarray, free_ok: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """The feasible box; a side that stays on the cap (other than for the parameters in
    ``free_ok``, whose caps are physical limits) means the cap cuts the feasible set."""
    lo, hi = feasible_box(lp, cap_lo, cap_hi)
    for i in range(lo.size):
        if i in free_ok:
            continue
        if lo[i] <= cap_lo[i] or hi[i] >= cap_hi[i]:
            raise ControllerBuildError(
                f"{lp.name}: its feasible set reaches the compile cap on parameter {i} "
                f"([{cap_lo[i]:.4g}, {cap_hi[i]:.4g}]); the explicit law would miss part of it"
            )
    return lo, hi


def compile_jobs(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    *,
    max_n: int | None = None,
    kinds: Iterable[LawKind] = EYE_KINDS,
) -> list[CompileJob]:
    """The distinct explicit laws of both axes (a law both axes share is listed once)."""
    kinds = tuple(kinds)
    jobs: list[CompileJob] = []
    seen: set[str] = set()
    for name in AXES:
        axis = getattr(plant, name)
        for job in _axis_jobs(
            name, axis, plant.camera.period_s, pursuit, saccade, max_n=max_n, kinds=kinds
        ):
            if job.digest not in seen:
                seen.add(job.digest)
                jobs.append(job)
    return jobs


# Laws loaded in this process, by cache folder and law identity: a sweep or a test session
# that runs many scenarios of one tuning loads each law (and its tree) once.
_LOADED: dict[tuple[str, str], tuple[ExplicitLaw, LawReport]] = {}
_LOADED_MAX = 64


def _explicit(
    job: CompileJob,
    cache: DiskCache,
    stream: Stream,
    max_regions: int | None = None,
    on_regions: Callable[[int, int], None] | None = None,
) -> tuple[ExplicitLaw, LawReport]:
    """One law ready to evaluate: compiled (or loaded) with a progress bar, with its
    point-location tree (built, or loaded). An incomplete build gets an online backstop.
    ``on_regions(regions, pending)``: the build's progress, for a caller in another process."""
    memo_key = (str(cache.folder), job.digest)
    if max_regions is None and memo_key in _LOADED:
        law, report = _LOADED[memo_key]  # loaded before in this process: a cache hit
        return law, dataclasses.replace(report, from_cache=True, tree_time_s=None)
    out = resolve(stream)
    with build_bar(out, job.label) as bar:
        compiled: CompiledLP = compile_lp(
            job.lp,
            job.lower,
            job.upper,
            u_index=job.u_index,
            cache=cache,
            progress=bar.regions if on_regions is None else _both(bar.regions, on_regions),
            max_regions=max_regions,
        )
        bar.done(compiled.n_regions, compiled.build_time_s, compiled.complete, compiled.from_cache)
    backstop = None if compiled.complete else _backstop(job)
    with build_bar(out, f"{job.label} tree") as tree_bar:
        law = ExplicitLaw(
            compiled,
            job.horizon,
            clip=job.kind is LawKind.FALLBACK,
            backstop=backstop,
            tree_cache=cache,
            announce=tree_bar.start,
        )
        if law.tree_build_s is not None:
            tree_bar.finish(f"point-location tree in {law.tree_build_s:.1f} s")
    report = LawReport(
        label=job.label,
        regions=compiled.n_regions,
        build_time_s=compiled.build_time_s,
        tree_time_s=law.tree_build_s,
        from_cache=compiled.from_cache,
        complete=compiled.complete,
        path=compiled.path,
    )
    if max_regions is None:
        if len(_LOADED) >= _LOADED_MAX:
            _LOADED.pop(next(iter(_LOADED)))
        _LOADED[memo_key] = (law, report)
    return law, report


def _backstop(job: CompileJob) -> Any:
    """The online solver of an incomplete explicit law's holes: the fastest that agrees, cold
    each call (the explicit law keeps no state a run could reset, so a hole's answer must be
    a function of p alone)."""
    log.warning(
        "%s: the explicit build left facet pieces unresolved; parameters in no region are "
        "solved online",
        job.label,
    )
    solver = online_solver()
    return DaqpLP(job.lp, warm=False) if solver is DaqpLP else solver(job.lp)


def _is_cached(job: CompileJob, cache: DiskCache) -> bool:
    """Whether ``job``'s compiled law is in ``cache`` (its tree, a fraction of the build, is
    not checked)."""
    from oculomotor.control.cache import cache_key
    from oculomotor.control.explicit._compiled import DEFAULT_EPS, SOLVER_VERSION, _cached

    M = job.lp.matrices()
    key = cache_key(SOLVER_VERSION, M.digest(), job.lower, job.upper, DEFAULT_EPS, job.u_index)
    return _cached(cache, job.lp.name, key, job.lower, job.upper, job.u_index, M) is not None


def _both(a: Callable[[int, int], None], b: Callable[[int, int], None]) -> Any:
    def call(n: int, pending: int) -> None:
        a(n, pending)
        b(n, pending)

    return call


_REGIONS: Any = None  # a pool worker's queue for its regions found (set as it starts)


def _set_regions_queue(queue: Any) -> None:
    global _REGIONS
    _REGIONS = queue


def _build_in_worker(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    label: str,
    folder: str,
    regions: Any = None,
) -> str:
    """A worker process: build one law (and its tree) into the cache folder; what it does
    goes to the ``regions`` queue (default: the pool's) as ``(label, stage, regions)``: its
    first region at once (the solver has begun: the set-up before it is no measure of the
    law), the regions found so far at most twice a second, and ``("tree", n)`` when its ``n``
    regions are all found (:class:`~oculomotor.control.build_eta.BuildEstimate` reads them)."""
    jobs = {j.label: j for j in compile_jobs(plant, pursuit, saccade)}
    last = [-math.inf]
    regions = _REGIONS if regions is None else regions

    def report(n: int, pending: int) -> None:
        now = time.monotonic()
        if regions is not None and (now - last[0] >= 0.5 or pending == 0):
            last[0] = now
            regions.put((label, "tree" if pending == 0 else "regions", n))

    _explicit(jobs[label], DiskCache(Path(folder)), None, on_regions=report)
    return label


def prebuild_parallel(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    cache: DiskCache,
    *,
    workers: int | None = None,
    stream: Stream = STDERR,
) -> list[str]:
    """Build the laws missing from ``cache`` in parallel processes (independent laws, one
    per process; default: one process per core, at most one per missing law). Returns the
    labels built. With one missing law, or one core, nothing is done here (the caller builds
    it in-process, with its region-by-region progress)."""
    import os

    jobs = compile_jobs(plant, pursuit, saccade)
    missing = [j for j in jobs if not _is_cached(j, cache)]
    n = min(workers or os.cpu_count() or 1, len(missing))
    if n < 2:
        return []
    missing.sort(key=functools.partial(_build_order, n_max=saccade.n_max))
    out = resolve(stream)
    t0 = time.perf_counter()
    bar = _pool_bar(out, len(missing), n)
    try:
        with _one_blas_thread():
            done = _build_in_pool(plant, pursuit, saccade, cache, missing, n, bar)
    finally:
        if bar is not None:
            bar.close()
    if out is not None:
        out.write(
            f"  built {len(done)} laws on {n} processes in {time.perf_counter() - t0:.1f} s\n"
        )
        out.flush()
    return done


def _build_order(j: CompileJob, n_max: int) -> tuple[int, int]:
    """Sort key: the longest builds first, so the processes end together: the largest saccade
    horizons, then the pursuit, then the shorter horizons."""
    if j.kind is LawKind.SACCADE:
        return (0 if j.horizon == n_max else 2, -(j.horizon or 0))
    return (1, 0)


def _pool_bar(out: TextIO | None, n_laws: int, n: int) -> Any:
    """A bar counting the laws built on ``n`` processes on ``out`` (None: silent, no bar)."""
    if out is None:
        return None
    from oculomotor.progress import progress_bar

    # no estimate from the count of laws (they differ 100-fold in cost: one from the laws done
    # was 12x off a quarter of the way); the postfix has build_eta's, from the regions
    return progress_bar(
        out,
        total=n_laws,
        desc=f"  building {n_laws} laws on {n} processes",
        unit=" laws",
        leave=False,
        eta=False,
    )


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    """One BLAS thread per process: the processes already fill the cores, and numpy's threads
    on top of them oversubscribe (59.7 s -> 46.8 s for the default tuning on 2 cores).
    Spawned processes copy the environment when they start; a user's setting is kept."""
    import os

    single = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    added = [k for k in single if k not in os.environ]
    for k in added:
        os.environ[k] = "1"
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def _build_in_pool(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    cache: DiskCache,
    missing: list[CompileJob],
    n: int,
    bar: Any,
) -> list[str]:
    """Build ``missing`` on ``n`` spawned processes (each rebuilds its job from the tunings,
    which pickle, unlike the CasADi problems); the labels built, in order of completion."""
    import concurrent.futures
    import multiprocessing
    import queue as queues

    from oculomotor.children import worker_pool

    done: list[str] = []
    horizons = {LawKind.PURSUIT: pursuit.horizon, LawKind.FALLBACK: saccade.fallback_n}
    estimate = BuildEstimate(
        [(j.label, j.kind.value, j.horizon or horizons[j.kind]) for j in missing],
        n,
        time.monotonic,
    )
    queue = multiprocessing.get_context("spawn").Queue()
    # its builders end with this process; each reports its regions on the queue
    with worker_pool(n, _set_regions_queue, (queue,)) as pool:
        futures = [
            pool.submit(_build_in_worker, plant, pursuit, saccade, j.label, str(cache.folder))
            for j in missing
        ]
        pending = set(futures)
        while pending:
            # a second at most between looks: a bar off a terminal then says it is still at
            # work (a law can take half a minute) at most every few seconds
            ready, pending = concurrent.futures.wait(
                pending, timeout=1.0, return_when=concurrent.futures.FIRST_COMPLETED
            )
            with contextlib.suppress(queues.Empty):
                while True:
                    estimate.report(*queue.get_nowait())
            for f in ready:
                done.append(f.result())
                estimate.ended(done[-1])
            if bar is not None:
                bar.set_postfix_str(_estimate_text(estimate), refresh=False)
                bar.update(len(ready))
    return done


def _estimate_text(estimate: BuildEstimate) -> str:
    """The bar's postfix: the regions found of those expected, and the time left."""
    left = estimate.seconds_left()
    text = f"{estimate.regions_found} of about {estimate.regions_expected} regions"
    return text if left is None else f"{text}, about {left:.0f} s left"


def compile_explicit(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    *,
    cache: DiskCache | None = None,
    stream: Stream = STDERR,
    max_n: int | None = None,
    kinds: Iterable[LawKind] = EYE_KINDS,
    max_regions: int | None = None,
    workers: int | None = None,
) -> list[LawReport]:
    """Build (or load) and cache a unit's explicit laws ahead of time, one progress bar per
    law and tree on ``stream`` (None: silent); ``max_regions`` caps each build (it is then
    reported incomplete). What an eye uses is built on ``workers`` processes (default: one
    per core) when several laws are missing."""
    cache = DiskCache() if cache is None else cache
    cache.ensure_usable()  # a folder that cannot hold the laws fails before any work
    kinds = tuple(kinds)
    if max_regions is None and max_n is None and set(kinds) == set(EYE_KINDS):
        prebuild_parallel(plant, pursuit, saccade, cache, workers=workers, stream=stream)
    jobs = compile_jobs(plant, pursuit, saccade, max_n=max_n, kinds=kinds)
    return [_explicit(job, cache, stream, max_regions)[1] for job in jobs]


def build_laws(
    plant: EyePlant,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    *,
    backend: Backend | str = Backend.EXPLICIT,
    cache: DiskCache | None = None,
    stream: Stream = STDERR,
) -> UnitLaws:
    """The laws of both axes of ``plant`` for these tunings.

    ``backend="explicit"`` (the default): piecewise-affine laws from the disk cache (``cache``,
    default the user cache, see :class:`~oculomotor.control.cache.DiskCache`), compiled with a
    progress bar on ``stream`` where missing; ``"online"``: the same LPs solved at every call
    (by DAQP, or HiGHS without it); ``"online-highs"``: by HiGHS.
    """
    _check_build_arguments(plant, pursuit, saccade, cache, stream)
    backend = Backend.parse(backend)
    if backend is Backend.ONLINE or backend is Backend.ONLINE_HIGHS:
        solver = online_solver(backend)
        return UnitLaws(*(_online_axis(plant, name, pursuit, saccade, solver) for name in AXES))
    check_explicit_size(pursuit, saccade)
    cache = DiskCache() if cache is None else cache
    cache.ensure_usable()  # a folder that cannot hold the laws fails before any work
    prebuild_parallel(plant, pursuit, saccade, cache, stream=stream)
    return UnitLaws(
        *(_explicit_axis(plant, name, pursuit, saccade, cache, stream) for name in AXES)
    )


# The largest tunings whose explicit laws a build finishes uncapped: the saccade laws grow
# about 7x per horizon (28, 348, 2294 regions for N = 1, 2, 3; ~15,000 at 4) and the pursuit
# law 2^N scenario leaves deep (N = 3: 34,908 regions in 151 s, reported incomplete). Larger
# ones run on the online backend, or compile with --max-regions.
MAX_EXPLICIT_N_MAX = 4
MAX_EXPLICIT_PURSUIT_HORIZON = 3


def check_explicit_size(pursuit: PursuitTuning, saccade: SaccadeTuning) -> None:
    """Refuse, before any work, tunings whose explicit build would not end (ConfigError naming
    the behaviour's key)."""
    if saccade.n_max > MAX_EXPLICIT_N_MAX:
        raise ConfigError(
            f"expected at most {MAX_EXPLICIT_N_MAX} saccade horizons for explicit laws (they "
            f"grow about 7x per horizon: 28, 348, 2294 regions for N = 1, 2, 3; N = "
            f"{saccade.n_max} would not finish building), got {saccade.n_max}; run it with "
            "--backend online",
            key="saccade.n_max",
        )
    if pursuit.horizon > MAX_EXPLICIT_PURSUIT_HORIZON:
        raise ConfigError(
            f"expected a pursuit horizon of at most {MAX_EXPLICIT_PURSUIT_HORIZON} for explicit "
            f"laws (2^N scenario leaves: N = 3 already gives ~35,000 regions), got "
            f"{pursuit.horizon}; run it with --backend online",
            key="pursuit.horizon",
        )


def _check_build_arguments(
    plant: object, pursuit: object, saccade: object, cache: object, stream: object
) -> None:
    """:func:`build_laws`' arguments of their types, each error naming its argument (the two
    tunings handed in swapped are said to be)."""
    expect_instance(plant, EyePlant, "plant", "an EyePlant (see oculomotor.load_plant)")
    if isinstance(pursuit, SaccadeTuning) and isinstance(saccade, PursuitTuning):
        raise ConfigError(
            "expected a PursuitTuning then a SaccadeTuning, got them swapped", key="pursuit"
        )
    expect_instance(pursuit, PursuitTuning, "pursuit", "a PursuitTuning (Behavior.pursuit)")
    expect_instance(saccade, SaccadeTuning, "saccade", "a SaccadeTuning (Behavior.saccade)")
    if cache is not None:
        expect_instance(cache, DiskCache, "cache", "None or a DiskCache")
    expect_stream(stream)


def online_solver(backend: Backend | str = Backend.ONLINE) -> LPSolverFactory:
    """The LP solver of an online backend: DAQP for :attr:`Backend.ONLINE` when installed,
    else (and for :attr:`Backend.ONLINE_HIGHS`) HiGHS through CasADi."""
    backend = Backend.parse(backend)
    if backend is Backend.ONLINE and daqp_available():
        return DaqpLP
    if backend is Backend.ONLINE:
        log.info("daqp is not installed: the online laws are solved by HiGHS")
    return OnlineLP


def _online_axis(
    plant: EyePlant,
    name: str,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    solver: LPSolverFactory,
) -> AxisLaws:
    """The laws of axis ``name`` as LPs solved by ``solver`` at every call."""
    axis = getattr(plant, name)
    model = tracking_model(axis, plant.camera.period_s, pursuit.target_speed_time_constant_s)
    problem = build_pursuit(model, pursuit)
    saccades = build_saccades(model, saccade, problem)
    return AxisLaws(
        axis_name=name,
        model=model,
        pursuit=OnlinePursuitLaw(problem, solver=solver),
        saccade=PlannedSaccadeLaw(
            OnlineMinTimeSaccadeLaw(saccades, fallback=False, solver=solver),
            MinTimePlanner(model, saccade),
        ),
    )


def _explicit_axis(
    plant: EyePlant,
    name: str,
    pursuit: PursuitTuning,
    saccade: SaccadeTuning,
    cache: DiskCache,
    stream: Stream,
) -> AxisLaws:
    """The explicit laws of axis ``name``, loaded from ``cache`` (compiled where missing)."""
    axis = getattr(plant, name)
    period = plant.camera.period_s
    model = tracking_model(axis, period, pursuit.target_speed_time_constant_s)
    jobs = list(_axis_jobs(name, axis, period, pursuit, saccade))
    laws = [_explicit(job, cache, stream)[0] for job in jobs]
    by_kind = {j.kind: law for j, law in zip(jobs, laws, strict=True)}
    horizons: Sequence[ExplicitLaw] = [
        law for j, law in zip(jobs, laws, strict=True) if j.kind is LawKind.SACCADE
    ]
    return AxisLaws(
        axis_name=name,
        model=model,
        pursuit=by_kind[LawKind.PURSUIT],
        saccade=PlannedSaccadeLaw(
            ExplicitMinTimeSaccadeLaw(landing_set(saccade), horizons, None, saccade_domain(axis)),
            MinTimePlanner(model, saccade),
        ),
    )


def format_reports(reports: Sequence[LawReport]) -> str:
    """The table ``oculomotor compile`` prints."""
    lines = [
        f"  {'law':<18}{'regions':>9}{'build s':>10}{'tree s':>8}  {'cache':<5}  "
        f"{'complete':<8}  path"
    ]
    for r in reports:
        tree = "hit" if r.tree_time_s is None else f"{r.tree_time_s:.1f}"
        lines.append(
            f"  {r.label:<18}{r.regions:>9}{r.build_time_s:>10.1f}{tree:>8}  "
            f"{'hit' if r.from_cache else 'new':<5}  {'yes' if r.complete else 'NO':<8}"
            f"  {r.path}"
        )
    return "\n".join(lines)
