"""Explicit (piecewise-affine) laws compiled from the project's CasADi LPs, cached on disk.

``compile_lp`` takes a :class:`ParametricLP` (the same object the online solver uses),
extracts its affine data, solves the epsilon-regularised problem multi-parametrically
(:mod:`oculomotor.control.mpqp`) over a parameter box and keeps, per region, only what a law
needs: the half-spaces, the first input's affine law and the LP cost's affine law. Results are
cached keyed by a hash of the problem data, the box, epsilon and the solver version.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import logging
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.spatial

from oculomotor.control.cache import DiskCache, cache_key
from oculomotor.control.fastloc import LANDED, LawPart, LawTable, TreeArrays
from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.lp import OnlineLP, ParametricLP, SolveStatus
from oculomotor.control.mpqp import from_lp_matrices, solve_mpqp
from oculomotor.control.pointloc import (
    TREE_VERSION,
    HyperplaneTree,
    bounding_box,
    hull_rows,
    region_vertices,
)
from oculomotor.control.polytope import Polytope
from oculomotor.errors import ControllerBuildError

log = logging.getLogger(__name__)

SOLVER_VERSION = "mpqp-3"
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
    u_index: int
    boxes: np.ndarray  # (R, 2, d): each region's bounding box
    verts: np.ndarray  # (V, d): the regions' vertices, stacked (for the point locator)
    vstarts: np.ndarray  # (R + 1,): region i's vertices are verts[vstarts[i]:vstarts[i+1]]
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
                "boxes",
                "verts",
                "vstarts",
            )
        }


# qpOASES prints its licence notice each time a solver object is made, whatever its print
# level: once per law built, into the middle of the progress lines.
_QPOASES_BANNER = re.compile(
    r"\n*qpOASES -- An Implementation of the Online Active Set Strategy\..*?"
    r"for more details\.\n*",
    re.DOTALL,
)


@contextlib.contextmanager
def _native_stdout_to_stderr() -> Iterator[None]:
    """Native solvers must not write into our stdout, which may carry JSON. While they run,
    file descriptor 1 goes to a temporary file and ``sys.stdout`` to a buffer (CasADi routes
    some native printing through Python's ``sys.stdout``); what they wrote, less qpOASES's
    licence notice, is passed on to stderr afterwards."""
    py_out = sys.stdout
    buffer = io.StringIO()
    with contextlib.ExitStack() as stack:
        saved = None
        spool = None
        try:
            py_out.flush()
            saved = os.dup(1)
        except (OSError, ValueError, AttributeError):  # no real descriptor 1: Python level only
            pass
        if saved is not None:
            spool = stack.enter_context(tempfile.TemporaryFile())
            os.dup2(spool.fileno(), 1)
        sys.stdout = buffer
        try:
            yield
        finally:
            sys.stdout = py_out
            text = buffer.getvalue()
            if saved is not None and spool is not None:
                _flush_c_stdio()  # printf output still buffered in the C library
                os.dup2(saved, 1)
                os.close(saved)
                spool.seek(0)
                text += spool.read().decode(errors="replace")
            text = _QPOASES_BANNER.sub("", text)
            if text.strip():
                sys.stderr.write(text)
                sys.stderr.flush()


def _flush_c_stdio() -> None:
    # no C library handle (unusual platforms): nothing to flush
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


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
                u_index=u_index,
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
    # the solver's own vertices where it has them (Qhull per region); enumerated here else
    vlist = [r.V if r.V is not None else region_vertices(r.A, r.b, lo, hi) for r in regs]
    boxes = np.array(
        [
            bounding_box(r.A, r.b, lo, hi) if V is None else np.array([V.min(0), V.max(0)])
            for r, V in zip(regs, vlist, strict=True)
        ]
    ).reshape(-1, 2, d)
    verts = np.vstack([V for V in vlist if V is not None] or [np.zeros((0, d))])
    vstarts = np.cumsum([0] + [0 if V is None else V.shape[0] for V in vlist]).astype(np.int64)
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
        u_index=u_index,
        boxes=boxes,
        verts=verts,
        vstarts=vstarts,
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
    hit = cache.load(kind, key) if cache is not None else None
    if hit is not None:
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
            hull = (a["hull_H"], a["hull_h"])
            if hull[0].shape != (hull[1].size, compiled.lower.size):
                raise ValueError("hull rows of the wrong shape")
            return HyperplaneTree(regions, arrays=arrays), hull, None
        except (KeyError, ValueError):
            pass  # an entry that does not fit these regions: rebuilt below
    if announce is not None:
        announce()
    t0 = time.perf_counter()
    vs = compiled.vstarts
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
        hull_rows(compiled.A_all, compiled.b_all, compiled.verts)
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
                "hull_H": hull[0],
                "hull_h": hull[1],
            },
            {"tree": TREE_VERSION},
        )
    return tree, hull, build_s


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
        backstop: OnlineLP | None = None,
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
        self._free = compiled.free
        # the point-location tree (loaded from ``tree_cache``, or built: ``announce`` is
        # called first, ``tree_build_s`` says how long it took; None when loaded)
        self.locator, hull, self.tree_build_s = _tree(compiled, tree_cache, announce)
        self.part = LawPart(
            A=compiled.A_all,
            b=compiled.b_all,
            rptr=np.append(compiled.starts, compiled.b_all.size).astype(np.int64),
            u_gain=compiled.u_gain,
            u_offset=compiled.u_offset,
            cost_gain=compiled.cost_gain,
            cost_offset=compiled.cost_offset,
            tree=self.locator.arrays,
            lower=compiled.lower,
            upper=compiled.upper,
            clip=clip,
            pinned=compiled.free,
            hull_a=hull[0],
            hull_b=hull[1],
        )
        self.table = LawTable([self.part], tol=self.locator.tol)

    def _pin(self, p: np.ndarray) -> np.ndarray:
        """A copy of ``p`` with the parameters the LP ignores set to the box centre (and,
        with ``clip``, projected onto the box)."""
        q = np.array(p, dtype=float)
        if self.clip:
            np.clip(q, self.compiled.lower, self.compiled.upper, out=q)
        if self._free.size:
            q[self._free] = self._mid[self._free]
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
        k, _, u, cost = self.table.evaluate(p)
        if k >= 0:
            return u, LawInfo(LawStatus.OPTIMAL, self.horizon, cost)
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
    fallback. ``p = [x (4), v_bar]`` : (5,), clipped to ``domain`` (see
    :func:`oculomotor.control.saccade.saccade_domain`) first. Same answers as
    :class:`oculomotor.control.saccade.OnlineMinTimeSaccadeLaw`.

    The landing test, the clip and all the locations run in one compiled call over the
    stacked laws (:class:`oculomotor.control.fastloc.LawTable`). Only when a law has an online
    backstop (an incomplete build) does the selection go law by law in Python.
    """

    n_params = 5

    def __init__(
        self,
        t_set: Polytope,
        horizons: Sequence[ExplicitLaw],
        fallback: ExplicitLaw,
        domain: tuple[np.ndarray, np.ndarray],
    ) -> None:
        self.t_set = t_set
        self.horizons = tuple(horizons)
        self.fallback = fallback
        self.domain = domain
        laws = (*self.horizons, fallback)
        self.table: LawTable | None = None
        if all(law.backstop is None for law in laws):
            self.table = LawTable(
                [law.part for law in laws],
                landing=(t_set.H, t_set.h),
                domain=domain,
                tol=fallback.locator.tol,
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
        if self.table is not None:
            k, _, u, cost = self.table.evaluate(p)
            if k >= 0:
                if k < len(self._horizon_of):
                    return u, LawInfo(LawStatus.OPTIMAL, self._horizon_of[k], cost)
                return u, LawInfo(LawStatus.FALLBACK, None, cost)
            if k == LANDED:
                return 0.0, LawInfo(LawStatus.LANDED, 0, 0.0)
            return 0.0, LawInfo(LawStatus.FAILED, None, np.inf)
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
        u, info = self.fallback(p)
        if info.status is LawStatus.OPTIMAL:
            return u, LawInfo(LawStatus.FALLBACK, None, info.cost)
        return 0.0, LawInfo(LawStatus.FAILED, None, np.inf)
