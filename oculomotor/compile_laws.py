"""Explicit laws of a head and behaviour: what to compile, compiling with progress, the laws.

Per axis (pan and tilt share a law when their LPs agree, e.g. the pursuit): the smooth-pursuit
law over ``[psi, psi_dot, e, e_dot]``, the minimum-time saccade laws for ``N = 1..n_max`` over
``[psi, psi_dot, e, e_dot, v_bar]`` and the saccade fallback. Each law is compiled over the
bounding box of its LP's feasible parameters (found by LPs, :func:`feasible_box`), so the
explicit feasible set ``K_N`` is the LP's whole feasible set, not a guessed box's share of it.
The fallback is feasible everywhere; it is compiled over a cap box and its parameter clipped
to it (beyond the cap the target is far outside the image anyway).

``oculomotor compile`` and ``simulate(..., backend="explicit")`` (the default) share this:
builds show a progress bar and land in the disk cache, so each is paid once.
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO

import numpy as np

from oculomotor.automaton.config import Behavior
from oculomotor.automaton.eye import AxisLaws
from oculomotor.control.cache import DiskCache
from oculomotor.control.explicit import (
    CompiledLP,
    ExplicitLaw,
    ExplicitMinTimeSaccadeLaw,
    compile_lp,
    feasible_box,
)
from oculomotor.control.lp import OnlineLP, ParametricLP
from oculomotor.control.pursuit import build_pursuit
from oculomotor.control.saccade import build_saccades, landing_set, saccade_domain
from oculomotor.errors import ControllerBuildError
from oculomotor.models.head import HeadPlant
from oculomotor.models.plant import AxisPlant, TrackingModel, tracking_model
from oculomotor.progress import STDERR, Stream, resolve
from oculomotor.sim.config import Scenario

log = logging.getLogger(__name__)

# The pursuit's compile cap (its feasible set must lie strictly inside, checked): radians, rad/s.
CAP_ERROR_RAD = 1.0
CAP_ERROR_RATE_RAD_S = 4.0


@dataclass(frozen=True)
class CompileJob:
    label: str
    kind: str  # "pursuit" | "saccade" | "fallback"
    horizon: int | None
    lp: ParametricLP
    lower: np.ndarray
    upper: np.ndarray
    u_index: int

    @functools.cached_property
    def digest(self) -> str:
        """Identity of the law (LP data and box): computed once, it is looked up often."""
        return self.lp.matrices().digest() + self.lower.tobytes().hex() + self.upper.tobytes().hex()


def axis_jobs(
    name: str,
    axis: AxisPlant,
    head: HeadPlant,
    behavior: Behavior,
    *,
    max_n: int | None = None,
    kinds: tuple[str, ...] = ("pursuit", "saccade", "fallback"),
) -> tuple[TrackingModel, list[CompileJob]]:
    """The compile jobs of one axis (``max_n`` limits the saccade horizons)."""
    model = tracking_model(
        axis, head.camera.period_s, behavior.pursuit.target_speed_time_constant_s
    )
    pursuit = build_pursuit(model, behavior.pursuit)
    sacc = build_saccades(model, behavior.saccade, pursuit)
    r = axis.max_rate_rad_s
    jobs: list[CompileJob] = []
    if "pursuit" in kinds:
        # psi plays no part in the pursuit LP (pinned): a canonical cap, so both axes share it
        cap_lo = np.array([-1.0, -r, -CAP_ERROR_RAD, -CAP_ERROR_RATE_RAD_S])
        lo, hi = _checked_box(pursuit.lp, cap_lo, -cap_lo, free_ok=(0, 1))
        jobs.append(
            CompileJob(f"pursuit-{name}", "pursuit", None, pursuit.lp, lo, hi, pursuit.u_index)
        )
    dom_lo, dom_hi = saccade_domain(axis)
    if "saccade" in kinds:
        n = len(sacc.horizons) if max_n is None else min(max_n, len(sacc.horizons))
        for N, lp in enumerate(sacc.horizons[:n], start=1):
            lo, hi = feasible_box(lp, dom_lo, dom_hi)
            jobs.append(
                CompileJob(f"saccade-N{N}-{name}", "saccade", N, lp, lo, hi, lp.labels["u"].start)
            )
    if "fallback" in kinds:
        lp = sacc.fallback
        jobs.append(
            CompileJob(
                f"fallback-{name}", "fallback", None, lp, dom_lo, dom_hi, lp.labels["u"].start
            )
        )
    return model, jobs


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


def jobs_for(
    head: HeadPlant,
    behavior: Behavior,
    max_n: int | None = None,
    *,
    kinds: tuple[str, ...] = ("pursuit", "saccade", "fallback"),
) -> list[CompileJob]:
    """The distinct compile jobs of both axes."""
    jobs: list[CompileJob] = []
    seen: set[str] = set()
    for name, axis in (("pan", head.pan), ("tilt", head.tilt)):
        _, js = axis_jobs(name, axis, head, behavior, max_n=max_n, kinds=kinds)
        for job in js:
            if job.digest not in seen:
                seen.add(job.digest)
                jobs.append(job)
    return jobs


def _bar(stream: TextIO, label: str) -> Callable[[int, int], None]:
    t0 = time.perf_counter()
    last = [0.0]

    def cb(n_regions: int, pending: int) -> None:
        now = time.perf_counter()
        if now - last[0] > 0.25:
            last[0] = now
            stream.write(
                f"\r  {label:<18} {n_regions:7d} regions, {pending:6d} facet pieces "
                f"pending, {now - t0:6.1f} s"
            )
            stream.flush()

    return cb


def compile_job(
    job: CompileJob,
    cache: DiskCache | None,
    stream: Stream = STDERR,
    max_regions: int | None = None,
) -> CompiledLP:
    """One law, from the cache or built with a progress line on ``stream`` (None: silent)."""
    stream = resolve(stream)
    compiled = compile_lp(
        job.lp,
        job.lower,
        job.upper,
        u_index=job.u_index,
        cache=cache,
        progress=None if stream is None else _bar(stream, job.label),
        max_regions=max_regions,
    )
    if stream is not None and not compiled.from_cache:
        stream.write("\r" + " " * 90 + "\r")
        stream.write(
            f"  {job.label:<18} {compiled.n_regions:7d} regions in {compiled.build_time_s:.1f} s"
            f"{'' if compiled.complete else ' (INCOMPLETE)'}\n"
        )
        stream.flush()
    return compiled


def explicit_law(
    job: CompileJob,
    cache: DiskCache,
    stream: Stream = STDERR,
    max_regions: int | None = None,
) -> ExplicitLaw:
    """One law ready to evaluate: compiled (or loaded), with its point-location tree (built
    with a progress line, or loaded). An incomplete build gets an online backstop."""
    stream = resolve(stream)
    c = compile_job(job, cache, stream, max_regions)
    backstop = None
    if not c.complete:
        log.warning(
            "%s: the explicit build left facet pieces unresolved; parameters in no "
            "region are solved online",
            job.label,
        )
        backstop = OnlineLP(job.lp)

    def announce() -> None:
        if stream is not None:
            stream.write(f"  {job.label:<18} point-location tree ...")
            stream.flush()

    law = ExplicitLaw(
        c,
        job.horizon,
        clip=job.kind == "fallback",
        backstop=backstop,
        tree_cache=cache,
        announce=announce,
    )
    if stream is not None and law.tree_build_s is not None:
        stream.write(f" {law.tree_build_s:.1f} s\n")
        stream.flush()
    return law


def compile_all(
    jobs: list[CompileJob],
    cache: DiskCache,
    stream: Stream = STDERR,
    max_regions: int | None = None,
) -> list[tuple[CompileJob, ExplicitLaw]]:
    return [(job, explicit_law(job, cache, stream, max_regions)) for job in jobs]


def format_table(results: list[tuple[CompileJob, ExplicitLaw]]) -> str:
    lines = [
        f"  {'law':<18}{'regions':>9}{'build s':>10}{'tree s':>8}  {'cache':<5}  "
        f"{'complete':<8}  path"
    ]
    for job, law in results:
        c = law.compiled
        tree = "hit" if law.tree_build_s is None else f"{law.tree_build_s:.1f}"
        lines.append(
            f"  {job.label:<18}{c.n_regions:>9}{c.build_time_s:>10.1f}{tree:>8}  "
            f"{'hit' if c.from_cache else 'new':<5}  {'yes' if c.complete else 'NO':<8}"
            f"  {c.path}"
        )
    return "\n".join(lines)


def explicit_laws(
    cache: DiskCache | None = None, stream: Stream = STDERR
) -> Callable[[AxisPlant, Scenario], AxisLaws]:
    """A factory of one axis's explicit laws: compiled (or loaded from ``cache``, default the
    user cache) with progress on ``stream``. An incomplete build gets an online backstop
    (and a warning)."""
    cache = DiskCache() if cache is None else cache
    memo: dict[str, ExplicitLaw] = {}

    def law_for(job: CompileJob) -> ExplicitLaw:
        if job.digest not in memo:
            memo[job.digest] = explicit_law(job, cache, stream)
        return memo[job.digest]

    def factory(axis: AxisPlant, scenario: Scenario) -> AxisLaws:
        head, behavior = scenario.head, scenario.behavior
        name = "pan" if axis is head.pan else "tilt"
        model, jobs = axis_jobs(name, axis, head, behavior)
        laws = [law_for(j) for j in jobs]
        by_kind = {j.kind: law for j, law in zip(jobs, laws, strict=True)}
        horizons = [law for j, law in zip(jobs, laws, strict=True) if j.kind == "saccade"]
        return AxisLaws(
            model=model,
            pursuit=by_kind["pursuit"],
            saccade=ExplicitMinTimeSaccadeLaw(
                landing_set(behavior.saccade), horizons, by_kind["fallback"], saccade_domain(axis)
            ),
        )

    return factory
