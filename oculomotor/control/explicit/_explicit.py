"""Explicit (piecewise-affine) laws: ``law(p) -> (u, info)`` by point location in a
:class:`~oculomotor.control.explicit.CompiledLP`, and the minimum-time selection over them.

The regions come from :mod:`oculomotor.control.explicit._compiled` (built and cached there); this
module adds each law's point-location tree and hull rows (cached beside the law) and
evaluates laws through the compiled kernel of :mod:`oculomotor.control.explicit._fastloc`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from oculomotor.control.cache import DiskCache, cache_key
from oculomotor.control.explicit._compiled import CompiledLP
from oculomotor.control.explicit._fastloc import (
    _F64,
    LANDED,
    LawPart,
    LawTable,
    TreeArrays,
    evaluate_flat,
)
from oculomotor.control.explicit._pointloc import TREE_VERSION, HyperplaneTree, hull_rows
from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.polytope import Polytope
from oculomotor.control.problems import LPSolver, SolveStatus


def _tree(
    compiled: CompiledLP,
    cache: DiskCache | None,
    announce: Callable[[], None] | None = None,
) -> tuple[HyperplaneTree, tuple[np.ndarray, np.ndarray], float | None]:
    """The law's point-location tree and hull rows (:func:`hull_rows`; none when a region
    has no vertices, as the rows are only known valid at vertices): from ``cache`` when it
    holds them for these regions, else built (2-10 s for a few thousand regions; ``announce``
    is called first) and stored. The third item is the build time, None when loaded."""
    regions = [compiled.region(i) for i in range(compiled.n_regions)]
    kind, key = f"{compiled.name}-tree", cache_key(TREE_VERSION, compiled.key)
    found = _cached_tree(cache, kind, key, regions, compiled) if cache is not None else None
    if found is not None:
        return found
    if cache is None:
        return _build_tree(compiled, regions, None, kind, key, announce)
    with cache.lock(kind, key):
        found = _cached_tree(cache, kind, key, regions, compiled)
        if found is not None:
            return found
        return _build_tree(compiled, regions, cache, kind, key, announce)


def _cached_tree(
    cache: DiskCache,
    kind: str,
    key: str,
    regions: list[tuple[np.ndarray, np.ndarray]],
    compiled: CompiledLP,
) -> tuple[HyperplaneTree, tuple[np.ndarray, np.ndarray], float | None] | None:
    hit = cache.load(kind, key)
    if hit is None:
        return None
    a = hit[0]
    try:
        arrays = TreeArrays(
            root=int(a["root"]),
            na=a["na"],
            nb=a["nb"],
            nch=a["nch"],
            lptr=a["lptr"],
            lcand=a["lcand"],
        )
        hull = (a["hull_a"], a["hull_b"])
        if hull[0].shape != (hull[1].size, compiled.lower.size):
            raise ValueError("hull rows of the wrong shape")
        return HyperplaneTree(regions, arrays=arrays), hull, None
    except (KeyError, ValueError, TypeError, IndexError):
        return None  # an entry that does not fit these regions: rebuilt


def _build_tree(
    compiled: CompiledLP,
    regions: list[tuple[np.ndarray, np.ndarray]],
    cache: DiskCache | None,
    kind: str,
    key: str,
    announce: Callable[[], None] | None,
) -> tuple[HyperplaneTree, tuple[np.ndarray, np.ndarray], float | None]:
    if announce is not None:
        announce()
    t0 = time.perf_counter()
    vs = compiled.vptr
    tree = HyperplaneTree(
        regions,
        [
            compiled.verts[vs[i] : vs[i + 1]] if vs[i + 1] > vs[i] else None
            for i in range(compiled.n_regions)
        ],
    )
    d = compiled.lower.size
    every_region_has_vertices = bool(np.all(np.diff(vs) > 0))
    hull = (
        hull_rows(compiled.A, compiled.b, compiled.verts)
        if every_region_has_vertices
        else (np.zeros((0, d)), np.zeros(0))
    )
    build_s = time.perf_counter() - t0
    if cache is not None:
        t = tree.arrays
        cache.store(
            kind,
            key,
            {
                "root": np.array(t.root),
                "na": t.na,
                "nb": t.nb,
                "nch": t.nch,
                "lptr": t.lptr,
                "lcand": t.lcand,
                "hull_a": hull[0],
                "hull_b": hull[1],
            },
            {"tree": TREE_VERSION},
        )
    return tree, hull, build_s


_OPTIMAL = LawStatus.OPTIMAL


class ExplicitLaw:
    """``law(p) -> (u, info)`` by point location in a :class:`CompiledLP`.

    With ``clip`` the parameter is first projected onto the compiled box (for a law that is
    feasible everywhere, such as the saccade fallback, whose box is a cap, not its feasible
    set); without, a parameter outside the box is infeasible (the box then contains the LP's
    feasible set, see :func:`feasible_box`).
    """

    def __init__(
        self,
        compiled: CompiledLP,
        horizon: int | None,
        *,
        clip: bool = False,
        backstop: LPSolver | None = None,
        tree_cache: DiskCache | None = None,
        announce: Callable[[], None] | None = None,
    ):
        self.compiled = compiled
        self.n_params = int(compiled.lower.size)
        self.horizon = horizon
        self.clip = clip
        # An incomplete build (facet pieces left unresolved) may have holes: a parameter in
        # no region is then solved online by ``backstop`` rather than reported infeasible.
        self.backstop = backstop
        self.backstop_calls = 0
        self._iu = int(compiled.u_index) if backstop is not None else -1
        self._mid = 0.5 * (compiled.lower + compiled.upper)
        self._pinned = compiled.pinned
        # the point-location tree (loaded from ``tree_cache``, or built: ``announce`` is
        # called first, ``tree_build_s`` says how long it took; None when loaded)
        self.locator, hull, self.tree_build_s = _tree(compiled, tree_cache, announce)
        self.part = LawPart(
            A=compiled.A,
            b=compiled.b,
            rptr=compiled.rptr,
            u_gain=compiled.u_gain,
            u_offset=compiled.u_offset,
            cost_gain=compiled.cost_gain,
            cost_offset=compiled.cost_offset,
            tree=self.locator.arrays,
            lower=compiled.lower,
            upper=compiled.upper,
            clip=clip,
            pinned=compiled.pinned,
            hull_a=hull[0],
            hull_b=hull[1],
        )
        self.table = LawTable([self.part], tol=self.locator.tol)
        self._fast = self.table.kernel_call
        self._kernel_args = self.table.kernel_args

    def _pin(self, p: np.ndarray) -> np.ndarray:
        """A copy of ``p`` with the parameters the LP ignores set to the box centre (and,
        with ``clip``, projected onto the box)."""
        q = np.array(p, dtype=float)
        if self.clip:
            np.clip(q, self.compiled.lower, self.compiled.upper, out=q)
        if self._pinned.size:
            q[self._pinned] = self._mid[self._pinned]
        return q

    def _in_box(self, q: np.ndarray) -> bool:
        return not (np.any(q < self.compiled.lower) or np.any(q > self.compiled.upper))

    def locate(self, p: np.ndarray) -> int:
        """Region index holding ``p``, or -1 (infeasible or outside the compiled box; with a
        backstop, possibly a hole of an incomplete build)."""
        k, r, _, _ = self.table.evaluate(p)
        return r if k >= 0 else -1

    def feasible(self, p: np.ndarray) -> bool:
        """Whether ``p`` is in the law's feasible set (the backstop decides in holes)."""
        return self(p)[1].status is LawStatus.OPTIMAL

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        # the table's kernel_call written in: a frame less on the per-tick path
        F, J, shape = self._kernel_args
        if type(p) is np.ndarray and p.dtype is _F64 and p.shape == shape:
            k, _, u, cost = evaluate_flat(p, F, J)
        else:
            k, u, cost = self._fast(p)
        if k >= 0:
            return u, LawInfo(_OPTIMAL, self.horizon, cost)
        if self.backstop is not None:
            q = self._pin(p)
            if not np.any(np.isnan(q)) and self._in_box(q):
                self.backstop_calls += 1
                sol = self.backstop.solve(q)
                if sol.status is SolveStatus.OPTIMAL:
                    return float(sol.z[self._iu]), LawInfo(
                        LawStatus.OPTIMAL, self.horizon, sol.cost
                    )
        return 0.0, LawInfo(LawStatus.INFEASIBLE, self.horizon, np.inf)


class ExplicitMinTimeSaccadeLaw:
    """Minimum-time selection over explicit laws (paper II-C): the smallest ``N`` whose
    feasible set ``K_N`` holds ``p`` (a point location per horizon, smallest first), else the
    fallback (when one is given; else the answer is ``INFEASIBLE``: outside ``K_nmax``,
    which :class:`~oculomotor.control.planner.PlannedSaccadeLaw` plans for).
    ``p = [x (4), v_bar]`` : (5,), clipped to ``domain`` (see
    :func:`oculomotor.control.problems.saccade_domain`) first. Same answers as
    :class:`oculomotor.control.problems.OnlineMinTimeSaccadeLaw`.

    The landing test, the clip and all the locations run in one compiled call over the
    stacked laws (:class:`oculomotor.control.explicit.LawTable`). Only when a law has an online
    backstop (an incomplete build) does the selection go law by law in Python.
    """

    n_params = 5

    def __init__(
        self,
        t_set: Polytope,
        horizons: Sequence[ExplicitLaw],
        fallback: ExplicitLaw | None,
        domain: tuple[np.ndarray, np.ndarray],
    ) -> None:
        self.t_set = t_set
        self.horizons = tuple(horizons)
        self.fallback = fallback
        self.domain = domain
        laws = (*self.horizons, *(() if fallback is None else (fallback,)))
        self.table: LawTable | None = None
        if all(law.backstop is None for law in laws):
            self.table = LawTable(
                [law.part for law in laws],
                landing=(t_set.H, t_set.h),
                domain=domain,
                tol=laws[-1].locator.tol,
            )
        self._horizon_of = [law.horizon for law in self.horizons]

    def horizon_at(self, p: np.ndarray) -> int | None:
        """The smallest ``N`` with ``p`` in ``K_N`` (0 when landed), or None."""
        p = np.asarray(p, dtype=float)
        if self.table is not None:
            k = self.table.evaluate(p)[0]
            if k == LANDED:
                return 0
            return k + 1 if 0 <= k < len(self.horizons) else None
        if self.t_set.contains(p[:4]):
            return 0
        p = np.clip(p, *self.domain)
        for N, law in enumerate(self.horizons, start=1):
            if law.feasible(p):
                return N
        return None

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        table = self.table
        if table is not None:
            F, J, shape = table.kernel_args
            if type(p) is np.ndarray and p.dtype is _F64 and p.shape == shape:
                k, _, u, cost = evaluate_flat(p, F, J)
            else:
                k, u, cost = table.kernel_call(p)
            if k >= 0:
                if k < len(self._horizon_of):
                    return u, LawInfo(LawStatus.OPTIMAL, self._horizon_of[k], cost)
                return u, LawInfo(LawStatus.FALLBACK, None, cost)
            if k == LANDED:
                return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
            return 0.0, LawInfo(LawStatus.INFEASIBLE, None, np.inf)  # outside K_nmax
        return self._call_by_law(p)

    def _call_by_law(self, p: np.ndarray) -> tuple[float, LawInfo]:
        """The selection law by law (used when a law has an online backstop)."""
        p = np.asarray(p, dtype=float)
        if self.t_set.contains(p[:4]):
            return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
        p = np.clip(p, *self.domain)
        for law in self.horizons:
            u, info = law(p)
            if info.status is LawStatus.OPTIMAL:
                return u, info
        if self.fallback is not None:
            u, info = self.fallback(p)
            if info.status is LawStatus.OPTIMAL:
                return u, LawInfo(LawStatus.FALLBACK, None, info.cost)
        return 0.0, LawInfo(LawStatus.INFEASIBLE, None, np.inf)
