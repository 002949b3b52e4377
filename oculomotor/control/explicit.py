"""Explicit (piecewise-affine) laws compiled from the project's CasADi LPs, cached on disk.

``compile_lp`` takes a :class:`ParametricLP` (the same object the online solver uses),
extracts its affine data, solves the epsilon-regularised problem multi-parametrically
(:mod:`oculomotor.control.mpqp`) over a parameter box and keeps, per region, only what a law
needs: the half-spaces, the first input's affine law and the LP cost's affine law. Results are
cached keyed by a hash of the problem data, the box, epsilon and the solver version.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from oculomotor.control.cache import DiskCache, cache_key
from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.lp import ParametricLP
from oculomotor.control.mpqp import from_lp_matrices, solve_mpqp
from oculomotor.control.pointloc import PointLocator

log = logging.getLogger(__name__)

SOLVER_VERSION = "mpqp-1"
DEFAULT_EPS = 1e-6


@dataclass(frozen=True)
class CompiledLP:
    """A compiled LP: regions and the affine laws of the first input and of the cost.

    A_all : (M, d), b_all : (M,), starts : (R,) row offsets; u_gain : (R, d),
    u_offset : (R,); cost_gain : (R, d), cost_offset : (R,). ``free`` lists parameters the LP
    does not depend on (they are set to the box centre before location).
    """

    name: str
    key: str
    lower: np.ndarray
    upper: np.ndarray
    A_all: np.ndarray
    b_all: np.ndarray
    starts: np.ndarray
    u_gain: np.ndarray
    u_offset: np.ndarray
    cost_gain: np.ndarray
    cost_offset: np.ndarray
    free: np.ndarray
    build_time_s: float
    from_cache: bool
    path: Path | None
    complete: bool = True  # False: the solver left facet pieces unresolved (holes possible)

    @property
    def n_regions(self) -> int:
        return int(self.starts.size)

    def region(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        s = int(self.starts[i])
        e = int(self.starts[i + 1]) if i + 1 < self.starts.size else self.b_all.size
        return self.A_all[s:e], self.b_all[s:e]

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            k: getattr(self, k)
            for k in (
                "lower",
                "upper",
                "A_all",
                "b_all",
                "starts",
                "u_gain",
                "u_offset",
                "cost_gain",
                "cost_offset",
                "free",
            )
        }


@contextlib.contextmanager
def _native_stdout_to_stderr() -> Iterator[None]:
    """Native solvers (qpOASES prints a licence banner) must not write into our stdout, which
    may carry JSON: point file descriptor 1 at 2 while they run."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):  # no real stdout (e.g. captured): nothing to protect
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def compile_lp(
    lp: ParametricLP,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    u_index: int,
    eps: float = DEFAULT_EPS,
    cache: DiskCache | None = None,
    progress: Callable[[int, int], None] | None = None,
    max_regions: int | None = None,
) -> CompiledLP:
    """Build (or load from ``cache``) the explicit solution of ``lp`` over the box."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    M = lp.matrices()
    key = cache_key(SOLVER_VERSION, M.digest(), lower, upper, eps, u_index)
    if cache is not None:
        hit = cache.load(lp.name, key)
        if hit is not None:
            arrays, meta = hit
            return CompiledLP(
                name=lp.name,
                key=key,
                build_time_s=float(meta["build_time_s"]),
                from_cache=True,
                path=cache.path(lp.name, key),
                complete=bool(meta.get("complete", False)),
                **arrays,
            )
    t0 = time.perf_counter()
    free = np.nonzero(~np.any(M.Gp != 0.0, axis=0) & (M.d == 0.0))[0]
    lo, hi = lower.copy(), upper.copy()
    mid = 0.5 * (lower + upper)
    # a parameter the LP ignores is pinned to a thin slab: the partition is a cylinder along it
    lo[free] = mid[free] - 1e-3
    hi[free] = mid[free] + 1e-3
    with _native_stdout_to_stderr():
        sol = solve_mpqp(
            from_lp_matrices(M, eps), lo, hi, progress=progress, max_regions=max_regions
        )
    regs = sol.regions
    d = lower.size
    A_all = np.vstack([r.A for r in regs]) if regs else np.zeros((0, d))
    b_all = np.concatenate([r.b for r in regs]) if regs else np.zeros(0)
    starts = np.cumsum([0] + [r.A.shape[0] for r in regs])[:-1].astype(np.int64)
    u_gain = np.array([r.F[u_index] for r in regs]).reshape(-1, d)
    u_offset = np.array([r.f[u_index] for r in regs])
    cost_gain = np.array([M.c @ r.F + M.d for r in regs]).reshape(-1, d)
    cost_offset = np.array([M.c @ r.f for r in regs])
    build = time.perf_counter() - t0
    out = CompiledLP(
        name=lp.name,
        key=key,
        lower=lower,
        upper=upper,
        A_all=A_all,
        b_all=b_all,
        starts=starts,
        u_gain=u_gain,
        u_offset=u_offset,
        cost_gain=cost_gain,
        cost_offset=cost_offset,
        free=free.astype(np.int64),
        build_time_s=build,
        from_cache=False,
        complete=bool(sol.stats.get("complete", False)),
        path=None,
    )
    if cache is not None:
        path = cache.store(
            lp.name,
            key,
            out.arrays(),
            {
                "build_time_s": build,
                "regions": out.n_regions,
                "solver": SOLVER_VERSION,
                "complete": out.complete,
            },
        )
        out = CompiledLP(**{**out.__dict__, "path": path})
    log.info("%s: %d regions in %.1f s", lp.name, out.n_regions, build)
    return out


class ExplicitLaw:
    """``law(p) -> (u, info)`` by point location in a :class:`CompiledLP`."""

    def __init__(self, compiled: CompiledLP, horizon: int | None):
        self.compiled = compiled
        self.n_params = int(compiled.lower.size)
        self.horizon = horizon
        self._mid = 0.5 * (compiled.lower + compiled.upper)
        self._free = compiled.free
        self.locator = PointLocator(
            [compiled.region(i) for i in range(compiled.n_regions)],
            compiled.lower,
            compiled.upper,
        )

    def _pin(self, p: np.ndarray) -> np.ndarray:
        """A copy of ``p`` with the parameters the LP ignores set to the box centre."""
        q = np.array(p, dtype=float)
        if self._free.size:
            q[self._free] = self._mid[self._free]
        return q

    def _locate_pinned(self, q: np.ndarray) -> int:
        if np.any(q < self.compiled.lower) or np.any(q > self.compiled.upper):
            return -1
        return self.locator.locate(q)

    def locate(self, p: np.ndarray) -> int:
        """Region index holding ``p``, or -1 (infeasible or outside the compiled box)."""
        return self._locate_pinned(self._pin(p))

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        q = self._pin(p)
        i = self._locate_pinned(q)
        if i < 0:
            return 0.0, LawInfo(LawStatus.INFEASIBLE, self.horizon, np.inf)
        c = self.compiled
        u = float(c.u_gain[i] @ q + c.u_offset[i])
        cost = float(c.cost_gain[i] @ q + c.cost_offset[i])
        return u, LawInfo(LawStatus.OPTIMAL, self.horizon, cost)
