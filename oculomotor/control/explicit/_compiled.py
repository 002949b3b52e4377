"""Compiled LPs: the record of an explicit law's partition, how it is built and cached.

``compile_lp`` takes a :class:`ParametricLP` (the same object the online solver uses),
extracts its affine data, solves the epsilon-regularised problem multi-parametrically
(:mod:`oculomotor.control.mpqp`) over a parameter box and keeps, per region, only what a law
needs: the half-spaces, the first input's affine law and the LP cost's affine law. Results are
cached keyed by a hash of the problem data, the box, epsilon and the solver version.

Array names are the same here, in the law table of
:mod:`oculomotor.control.explicit._fastloc` and in its kernel: ``A``, ``b`` (all regions' rows)
with ``rptr`` (region ``i`` is rows
``rptr[i]:rptr[i+1]``), ``u_gain``/``u_offset``, ``cost_gain``/``cost_offset``, ``pinned``
(parameters the LP ignores), ``verts`` with ``vptr``.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize

from oculomotor.control.cache import DiskCache, cache_key
from oculomotor.control.explicit._native_output import native_stdout_to_stderr
from oculomotor.control.mpqp import Region, from_lp_matrices, solve_mpqp
from oculomotor.control.polytope import bounding_box, region_vertices
from oculomotor.control.problems import LPMatrices, ParametricLP
from oculomotor.errors import ConfigError, ControllerBuildError

log = logging.getLogger(__name__)

SOLVER_VERSION = "mpqp-4"  # bump when the solver or the record's arrays change
DEFAULT_EPS = 1e-6


# The arrays of a compiled law, as stored in the cache.
_ARRAYS = (
    "lower",
    "upper",
    "A",
    "b",
    "rptr",
    "u_gain",
    "u_offset",
    "cost_gain",
    "cost_offset",
    "pinned",
    "boxes",
    "verts",
    "vptr",
)


@dataclass(frozen=True)
class CompiledLP:
    """A compiled LP: regions and the affine laws of the first input and of the cost.

    A : (M, d), b : (M,), rptr : (R + 1,) row offsets; u_gain : (R, d), u_offset : (R,);
    cost_gain : (R, d), cost_offset : (R,). ``pinned`` lists parameters the LP does not depend
    on (they are set to the box centre before location).
    """

    name: str
    key: str
    lower: np.ndarray
    upper: np.ndarray
    A: np.ndarray
    b: np.ndarray
    rptr: np.ndarray
    u_gain: np.ndarray
    u_offset: np.ndarray
    cost_gain: np.ndarray
    cost_offset: np.ndarray
    pinned: np.ndarray
    u_index: int
    boxes: np.ndarray  # (R, 2, d): each region's bounding box
    verts: np.ndarray  # (V, d): the regions' vertices, stacked (for the point locator)
    vptr: np.ndarray  # (R + 1,): region i's vertices are verts[vptr[i]:vptr[i+1]]
    build_time_s: float
    from_cache: bool
    path: Path | None
    complete: bool = True  # False: the solver left facet pieces unresolved (holes possible)

    @property
    def n_regions(self) -> int:
        return int(self.rptr.size - 1)

    def region(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        s, e = int(self.rptr[i]), int(self.rptr[i + 1])
        return self.A[s:e], self.b[s:e]

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in _ARRAYS}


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
        capped = max_regions is not None
        found = _cached(cache, lp.name, key, lower, upper, u_index, M, capped=capped)
        if found is not None:
            return found
        with cache.lock(lp.name, key):
            # another process may have built it while this one waited for the lock
            found = _cached(cache, lp.name, key, lower, upper, u_index, M, capped=capped)
            if found is not None:
                return found
            return _build(lp, M, key, lower, upper, u_index, eps, cache, progress, max_regions)
    return _build(lp, M, key, lower, upper, u_index, eps, None, progress, max_regions)


def _cached(
    cache: DiskCache,
    name: str,
    key: str,
    lower: np.ndarray,
    upper: np.ndarray,
    u_index: int,
    M: LPMatrices,
    *,
    capped: bool = False,
) -> CompiledLP | None:
    """The cached law, or None when absent, not a consistent record of this law, or not to
    be trusted: an entry without a content digest (written before digests) is checked
    against the LP (:func:`_disagrees`) and stored again with one; an entry a capped build
    left incomplete (``--max-regions``) is a law only for a build that is capped too
    (``capped``), never taken for the whole law."""
    hit = cache.load(name, key)
    if hit is None:
        return None
    arrays, meta = hit
    if not capped and meta.get("max_regions", 0) is not None and not meta.get("complete"):
        # (an entry from before the cap was recorded has no "max_regions": taken as capped)
        log.warning(
            "cache entry %s is a build stopped at a region cap; building the whole law",
            cache.path(name, key),
        )
        return None
    problem = _inconsistent(arrays, lower, upper)
    if problem is None and "digest" not in meta:
        problem = _disagrees(arrays, M, u_index)
        if problem is None:
            with contextlib.suppress(ConfigError):  # verified: stored with its digest now
                cache.store(name, key, arrays, {k: v for k, v in meta.items() if k != "key"})
    if problem is None:
        try:
            return CompiledLP(
                name=name,
                key=key,
                u_index=u_index,
                build_time_s=float(meta["build_time_s"]),
                from_cache=True,
                path=cache.path(name, key),
                complete=bool(meta.get("complete", False)),
                **{k: arrays[k] for k in _ARRAYS},
            )
        except (KeyError, TypeError, ValueError) as exc:
            problem = f"{type(exc).__name__}: {exc}"
    log.warning("cache entry %s is inconsistent (%s); rebuilding", cache.path(name, key), problem)
    return None


_VERIFY_REGIONS = 8  # regions of an undigested entry checked against the LP on load


def _disagrees(a: dict[str, np.ndarray], M: LPMatrices, u_index: int) -> str | None:
    """How a record's laws disagree with the LP they claim to solve (None: they agree), at a
    point inside each of up to :data:`_VERIFY_REGIONS` regions spread over the partition
    (its vertices' mean): the cost law must be the LP's optimum there, and the input law's
    value must be the first input of an optimal solution (the LP re-solved with that input
    fixed reaches the optimum). A record of negated gains fails both."""
    R = int(a["rptr"].size - 1)
    vptr, verts = a["vptr"], a["verts"]
    for i in sorted({int(k) for k in np.linspace(0, R - 1, min(R, _VERIFY_REGIONS))}):
        if vptr[i + 1] <= vptr[i]:
            continue  # a region without vertices: no point known inside it
        p = verts[vptr[i] : vptr[i + 1]].mean(axis=0)
        u = float(a["u_gain"][i] @ p + a["u_offset"][i])
        cost = float(a["cost_gain"][i] @ p + a["cost_offset"][i])
        best = _lp_optimum(M, p)
        tol = 1e-6 * (1.0 + abs(best)) if best is not None else 0.0
        if best is None or abs(cost - best) > tol:
            return f"region {i}: its cost law gives {cost:.9g}, the LP {best}"
        fixed = _lp_optimum(M, p, (u_index, u))
        if fixed is None or fixed > best + tol:
            return f"region {i}: its input law's {u:.9g} is not an optimal first input"
    return None


def _lp_optimum(M: LPMatrices, p: np.ndarray, fix: tuple[int, float] | None = None) -> float | None:
    """The LP's optimal cost at ``p`` (``fix``: with one variable held at a value), or None
    when it has no solution (HiGHS through SciPy: independent of the laws' solvers)."""
    lo, hi = M.lbg - M.Gp @ p - M.g0, M.ubg - M.Gp @ p - M.g0
    eq = np.isfinite(lo) & np.isfinite(hi) & (np.abs(hi - lo) <= 1e-12)
    up, dn = np.isfinite(hi) & ~eq, np.isfinite(lo) & ~eq
    bounds = [
        (lb if np.isfinite(lb) else None, ub if np.isfinite(ub) else None)
        for lb, ub in zip(M.lbx, M.ubx, strict=True)
    ]
    if fix is not None:
        bounds[fix[0]] = (fix[1], fix[1])
    res = scipy.optimize.linprog(
        M.c,
        A_ub=np.vstack([M.Gz[up], -M.Gz[dn]]),
        b_ub=np.concatenate([hi[up], -lo[dn]]),
        A_eq=M.Gz[eq] if eq.any() else None,
        b_eq=lo[eq] if eq.any() else None,
        bounds=bounds,
        method="highs",
    )
    return float(res.fun + M.d @ p) if res.status == 0 else None


def _inconsistent(a: dict[str, np.ndarray], lower: np.ndarray, upper: np.ndarray) -> str | None:
    """What is wrong with a cached record's arrays (None: a consistent record of this box)."""
    missing = [k for k in _ARRAYS if k not in a]
    if missing:
        return f"missing arrays {missing}"
    d = lower.size
    rptr, vptr = a["rptr"], a["vptr"]
    if rptr.ndim != 1 or rptr.size < 1 or rptr.dtype.kind not in "iu":
        return "region pointers of the wrong shape"
    R = rptr.size - 1
    M = int(a["b"].size)
    V = int(a["verts"].shape[0]) if a["verts"].ndim == 2 else -1
    shapes = {
        "lower": (d,),
        "upper": (d,),
        "A": (M, d),
        "b": (M,),
        "u_gain": (R, d),
        "u_offset": (R,),
        "cost_gain": (R, d),
        "cost_offset": (R,),
        "boxes": (R, 2, d),
        "verts": (V, d),
        "vptr": (R + 1,),
    }
    for k, shape in shapes.items():
        if a[k].shape != shape or a[k].dtype.kind not in "fiu":
            return f"{k} of shape {a[k].shape}, expected {shape}"
    if rptr[0] != 0 or rptr[-1] != M or np.any(np.diff(rptr) < 0):
        return "region pointers out of order"
    if vptr.dtype.kind not in "iu" or vptr[0] != 0 or vptr[-1] != V or np.any(np.diff(vptr) < 0):
        return "vertex pointers out of order"
    pinned = a["pinned"]
    if pinned.ndim != 1 or pinned.dtype.kind not in "iu" or np.any((pinned < 0) | (pinned >= d)):
        return "pinned parameters out of range"
    if not (np.array_equal(a["lower"], lower) and np.array_equal(a["upper"], upper)):
        return "compiled over another box"
    for k in ("A", "b", "u_gain", "u_offset", "cost_gain", "cost_offset"):
        if not np.all(np.isfinite(a[k])):
            return f"{k} is not finite"
    return None


def _build(
    lp: ParametricLP,
    M: LPMatrices,
    key: str,
    lower: np.ndarray,
    upper: np.ndarray,
    u_index: int,
    eps: float,
    cache: DiskCache | None,
    progress: Callable[[int, int], None] | None,
    max_regions: int | None,
) -> CompiledLP:
    """Solve ``lp`` (its matrices ``M``) over the box, keep the record, store it in ``cache``."""
    t0 = time.perf_counter()
    free = np.nonzero(~np.any(M.Gp != 0.0, axis=0) & (M.d == 0.0))[0]
    lo, hi = lower.copy(), upper.copy()
    mid = 0.5 * (lower + upper)
    # a parameter the LP ignores is pinned to a thin slab: the partition is a cylinder along it
    lo[free] = mid[free] - 1e-3
    hi[free] = mid[free] + 1e-3
    with native_stdout_to_stderr():
        sol = solve_mpqp(
            from_lp_matrices(M, eps), lo, hi, progress=progress, max_regions=max_regions
        )
    arrays = _record_arrays(sol.regions, M, u_index, lo, hi)
    build = time.perf_counter() - t0
    out = CompiledLP(
        name=lp.name,
        key=key,
        lower=lower,
        upper=upper,
        **arrays,
        pinned=free.astype(np.int64),
        u_index=u_index,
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
                "max_regions": max_regions,  # None: uncapped (incomplete only by the solver)
            },
        )
        out = CompiledLP(**{**out.__dict__, "path": path})
    log.info("%s: %d regions in %.1f s", lp.name, out.n_regions, build)
    return out


def _record_arrays(
    regs: tuple[Region, ...], M: LPMatrices, u_index: int, lo: np.ndarray, hi: np.ndarray
) -> dict[str, np.ndarray]:
    """What a law keeps of the solver's regions (solved over the box ``lo``, ``hi``): their
    rows, the affine laws of input ``u_index`` and of the LP cost, their vertices (the
    solver's, from its Qhull call per region, else enumerated here) and bounding boxes."""
    d = lo.size
    A = np.vstack([r.A for r in regs]) if regs else np.zeros((0, d))
    b = np.concatenate([r.b for r in regs]) if regs else np.zeros(0)
    rptr = np.cumsum([0] + [r.A.shape[0] for r in regs]).astype(np.int64)
    u_gain = np.array([r.F[u_index] for r in regs]).reshape(-1, d)
    u_offset = np.array([r.f[u_index] for r in regs])
    cost_gain = np.array([M.c @ r.F + M.d for r in regs]).reshape(-1, d)
    cost_offset = np.array([M.c @ r.f for r in regs])
    vlist = [r.V if r.V is not None else region_vertices(r.A, r.b, lo, hi) for r in regs]
    boxes = np.array(
        [
            bounding_box(r.A, r.b, lo, hi) if V is None else np.array([V.min(0), V.max(0)])
            for r, V in zip(regs, vlist, strict=True)
        ]
    ).reshape(-1, 2, d)
    verts = np.vstack([V for V in vlist if V is not None] or [np.zeros((0, d))])
    vptr = np.cumsum([0] + [0 if V is None else V.shape[0] for V in vlist]).astype(np.int64)
    return {
        "A": A,
        "b": b,
        "rptr": rptr,
        "u_gain": u_gain,
        "u_offset": u_offset,
        "cost_gain": cost_gain,
        "cost_offset": cost_offset,
        "boxes": boxes,
        "verts": verts,
        "vptr": vptr,
    }


def feasible_box(
    lp: ParametricLP, cap_lower: np.ndarray, cap_upper: np.ndarray, margin: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of the LP's feasible parameters ``{p : some z is feasible}`` within the cap
    box (2 d LPs in ``(z, p)``), widened by ``margin`` (relative) but never beyond the cap.

    Compiling over this box rather than a guessed one means the explicit law's feasible set is
    the LP's whole feasible set (within the cap): no feasible parameter lies outside it.
    Raises :class:`ControllerBuildError` when no parameter in the cap is feasible.
    """
    M = lp.matrices()
    lo_c = np.asarray(cap_lower, dtype=float)
    hi_c = np.asarray(cap_upper, dtype=float)
    nz, d = M.Gz.shape[1], M.Gp.shape[1]
    G = np.hstack([M.Gz, M.Gp])
    up = np.isfinite(M.ubg)
    dn = np.isfinite(M.lbg)
    A_ub = np.vstack([G[up], -G[dn]])
    b_ub = np.concatenate([M.ubg[up] - M.g0[up], M.g0[dn] - M.lbg[dn]])
    bounds = [
        (None if not np.isfinite(a) else a, None if not np.isfinite(b) else b)
        for a, b in zip(M.lbx, M.ubx, strict=True)
    ] + list(zip(lo_c, hi_c, strict=True))
    lo, hi = lo_c.copy(), hi_c.copy()
    for i in range(d):
        for sign in (1.0, -1.0):
            c = np.zeros(nz + d)
            c[nz + i] = sign
            res = scipy.optimize.linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
            if res.status == 2:
                raise ControllerBuildError(
                    f"{lp.name}: no parameter in the box {lo_c.tolist()} .. {hi_c.tolist()} "
                    "is feasible"
                )
            if res.status != 0:
                continue  # keep the cap on this side
            v = float(res.x[nz + i])
            if sign > 0:
                lo[i] = v
            else:
                hi[i] = v
    pad = margin * np.maximum(hi - lo, 1e-9)
    lo = np.maximum(lo - pad, lo_c)
    hi = np.minimum(hi + pad, hi_c)
    # a parameter the LP ignores keeps the cap (it is pinned at compile time)
    free = ~np.any(M.Gp != 0.0, axis=0) & (M.d == 0.0)
    lo[free], hi[free] = lo_c[free], hi_c[free]
    return lo, hi
