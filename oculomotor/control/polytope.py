"""Every polyhedral helper of the controllers, in one place: sets ``{x : A x <= b}``.

Three groups, used by every layer of :mod:`oculomotor.control` (which is why this module sits
at its top level, below the problems, the mp-QP solver and the explicit laws):

- :class:`Polytope`, a half-space set with the few operations the problems need (the
  terminal set, the landing set): support, emptiness, redundancy removal;
- the helpers of the mp-QP solver (:mod:`oculomotor.control.mpqp`), on sets with unit-norm rows
  (callers normalise with :func:`normalise`): Chebyshev balls, irredundant rows, hulls,
  restriction to a hyperplane, vertices, polygon clipping. Every LP there goes through
  :class:`Counter` so the solver can report how many it solved;
- the helpers of explicit-law compilation (:mod:`oculomotor.control.explicit`): a region's tight
  bounding box and its vertices inside a parameter box.

It imports nothing from the rest of the package.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import highspy
import numpy as np
import scipy.optimize
import scipy.spatial


@dataclass(frozen=True)
class Polytope:
    """``{x : H x <= h}``. H : (m, n), h : (m,)."""

    H: np.ndarray
    h: np.ndarray

    def __post_init__(self) -> None:
        H = np.atleast_2d(np.asarray(self.H, dtype=float))
        h = np.asarray(self.h, dtype=float).ravel()
        if H.shape[0] != h.shape[0]:
            raise ValueError(f"H has {H.shape[0]} rows but h has {h.shape[0]} entries")
        object.__setattr__(self, "H", H)
        object.__setattr__(self, "h", h)

    @property
    def dim(self) -> int:
        return int(self.H.shape[1])

    @classmethod
    def box(cls, lower: np.ndarray, upper: np.ndarray) -> Polytope:
        lower = np.asarray(lower, dtype=float)
        upper = np.asarray(upper, dtype=float)
        n = lower.size
        eye = np.eye(n)
        rows, rhs = [], []
        for i in range(n):
            if np.isfinite(upper[i]):
                rows.append(eye[i])
                rhs.append(upper[i])
            if np.isfinite(lower[i]):
                rows.append(-eye[i])
                rhs.append(-lower[i])
        return cls(np.array(rows).reshape(-1, n), np.array(rhs))

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        return bool(np.all(self.H @ x <= self.h + tol))

    def support(self, direction: np.ndarray) -> float:
        """``max direction' x`` over the set (``inf`` if unbounded, ``-inf`` if empty)."""
        res = scipy.optimize.linprog(
            -np.asarray(direction, dtype=float),
            A_ub=self.H,
            b_ub=self.h,
            bounds=[(None, None)] * self.dim,
            method="highs",
        )
        if res.status == 3:
            return np.inf
        if res.status == 2:
            return -np.inf
        if res.status != 0:
            raise RuntimeError(f"support LP failed: {res.message}")
        return float(-res.fun)

    def is_empty(self) -> bool:
        return self.support(np.zeros(self.dim)) == -np.inf

    def remove_redundant(self, tol: float = 1e-9) -> Polytope:
        """Drop rows implied by the others (one LP per row)."""
        # Normalise and drop duplicates first.
        norms = np.linalg.norm(self.H, axis=1)
        keep = norms > 1e-14
        H = self.H[keep] / norms[keep, None]
        h = self.h[keep] / norms[keep]
        _, first = np.unique(np.round(np.hstack([H, h[:, None]]), 12), axis=0, return_index=True)
        order = np.sort(first)
        H, h = H[order], h[order]
        active = np.ones(len(h), dtype=bool)
        for i in range(len(h)):
            active[i] = False
            others = Polytope(H[active], h[active] + 0.0)
            relaxed = Polytope(
                np.vstack([others.H, H[i]]), np.concatenate([others.h, [h[i] + 1.0]])
            )
            val = relaxed.support(H[i])
            active[i] = not (val <= h[i] + tol)
        return Polytope(H[active], h[active])

    def box_vertices(self) -> np.ndarray:
        """Vertices of an axis-aligned box (only valid for sets made by :meth:`box`)."""
        n = self.dim
        lo = np.array([-self.support(-np.eye(n)[i]) for i in range(n)])
        hi = np.array([self.support(np.eye(n)[i]) for i in range(n)])
        return np.array(list(itertools.product(*zip(lo, hi, strict=True))))


#: Row norms below this are "no row" (the row is a constant inequality).
ZERO_ROW = 1e-11


@dataclass
class LPResult:
    """What :meth:`Counter.lp` returns (the fields of scipy's ``linprog`` result it needs).

    status : 0 optimal, 1 iteration or time limit, 2 infeasible, 3 unbounded, 4 other failure;
    x : (n,) the optimiser (nan unless optimal); fun : the optimal cost (nan unless optimal).
    """

    status: int
    x: np.ndarray
    fun: float


_STATUS = {
    highspy.HighsModelStatus.kOptimal: 0,
    highspy.HighsModelStatus.kIterationLimit: 1,
    highspy.HighsModelStatus.kTimeLimit: 1,
    highspy.HighsModelStatus.kInfeasible: 2,
    highspy.HighsModelStatus.kUnbounded: 3,
}


@dataclass
class Counter:
    """LP/QP counts met while building a solution, and the LP solver.

    LPs go straight to one reused HiGHS instance (dual simplex, presolve off: these LPs are
    small and dense, and scipy's ``linprog`` wrapper costs several times the solve itself).
    """

    lps: int = 0
    qps: int = 0
    _highs: Any = field(default=None, init=False, repr=False, compare=False)

    def _solver(self) -> Any:
        if self._highs is None:
            # the bare pybind class: no Python callback layer (nor its banner on stdout)
            h = highspy._core._Highs()
            h.setOptionValue("output_flag", False)
            h.setOptionValue("presolve", "off")
            self._highs = h
        return self._highs

    def lp(
        self,
        c: np.ndarray,
        A_ub: np.ndarray | None,
        b_ub: np.ndarray | None,
        bounds: Sequence[tuple[float | None, float | None]] | np.ndarray,
        A_eq: np.ndarray | None = None,
        b_eq: np.ndarray | None = None,
    ) -> LPResult:
        """``min c'x s.t. A_ub x <= b_ub, A_eq x = b_eq, bounds`` (pairs, None = infinite, or
        an (n, 2) array with infinities), like ``scipy.optimize.linprog``."""
        self.lps += 1
        c = np.asarray(c, dtype=float)
        n = c.size
        B = np.array(bounds, dtype=float).reshape(n, 2)  # None -> nan
        lo = np.where(np.isnan(B[:, 0]), -np.inf, B[:, 0])
        hi = np.where(np.isnan(B[:, 1]), np.inf, B[:, 1])
        mats = []
        rlo = []
        rhi = []
        if A_ub is not None and np.size(A_ub):
            mats.append(np.asarray(A_ub, dtype=float).reshape(-1, n))
            bu = np.asarray(b_ub, dtype=float).ravel()
            rlo.append(np.full(bu.size, -np.inf))
            rhi.append(bu)
        if A_eq is not None and np.size(A_eq):
            mats.append(np.asarray(A_eq, dtype=float).reshape(-1, n))
            be = np.asarray(b_eq, dtype=float).ravel()
            rlo.append(be)
            rhi.append(be)
        if mats:
            A = mats[0] if len(mats) == 1 else np.vstack(mats)
            row_lo = rlo[0] if len(rlo) == 1 else np.concatenate(rlo)
            row_hi = rhi[0] if len(rhi) == 1 else np.concatenate(rhi)
        else:
            A = np.zeros((0, n))
            row_lo = row_hi = np.zeros(0)
        m = A.shape[0]
        r, k = np.nonzero(A)
        start = np.zeros(m + 1, dtype=np.int32)
        np.cumsum(np.bincount(r, minlength=m), out=start[1:])
        h = self._solver()
        # rowwise matrix (format 2), minimise (sense 1), all columns continuous
        h.passModel(
            n, m, r.size, 2, 1, 0.0, c, lo, hi, row_lo, row_hi,
            start, k.astype(np.int32), A[r, k], np.zeros(n, dtype=np.int32),
        )  # fmt: skip
        h.run()
        ms = h.getModelStatus()
        if ms == highspy.HighsModelStatus.kUnboundedOrInfeasible:
            # tell them apart with a feasibility problem (zero cost)
            h.changeColsCost(n, np.arange(n, dtype=np.int32), np.zeros(n))
            h.run()
            feas = h.getModelStatus() == highspy.HighsModelStatus.kOptimal
            return LPResult(3 if feas else 2, np.full(n, np.nan), np.nan)
        status = _STATUS.get(ms, 4)
        if status != 0:
            return LPResult(status, np.full(n, np.nan), np.nan)
        x = np.asarray(h.getSolution().col_value, dtype=float)
        return LPResult(0, x, float(c @ x))


def normalise(
    A: np.ndarray, b: np.ndarray, zero_tol: float = ZERO_ROW
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Unit-norm rows of ``A x <= b``, constant rows dropped.

    Returns ``(A, b, kept, ok)``: ``kept`` indexes the rows kept; ``ok`` is False when a dropped
    constant row is violated (``0 <= b_i`` fails), i.e. the set is empty.
    """
    norms = np.linalg.norm(A, axis=1) if A.size else np.zeros(A.shape[0])
    const = norms <= zero_tol
    ok = bool(np.all(b[const] >= -1e-9))
    kept = np.flatnonzero(~const)
    return A[kept] / norms[kept, None], b[kept] / norms[kept], kept, ok


def chebyshev(
    A: np.ndarray,
    b: np.ndarray,
    counter: Counter,
    cap: float = 1.0,
    hint: np.ndarray | None = None,
) -> tuple[np.ndarray | None, float]:
    """Centre and radius (capped at ``cap``) of the largest ball in ``{A x <= b}``.

    Rows must be unit norm. ``(None, -inf)`` when empty. In zero dimensions the "ball" is the
    point itself (radius ``cap`` when every row holds). With many rows and a ``hint`` (a
    point in or near the set), the LP is solved on the rows nearest the hint, adding the rows
    the ball crosses until it crosses none (the same optimum, from smaller LPs).
    """
    m, n = A.shape
    if n == 0:
        return (np.zeros(0), cap) if np.all(b >= -1e-9) else (None, -np.inf)
    if m == 0:
        return np.zeros(n), cap
    if hint is None or m <= 8 * (n + 1):
        return _chebyshev_lp(A, b, counter, cap)
    k = 4 * (n + 1)
    work = np.zeros(m, dtype=bool)
    work[np.argpartition(b - A @ hint, k)[:k]] = True
    for _ in range(10):
        c, r = _chebyshev_lp(A[work], b[work], counter, cap)
        if c is None:
            break
        cross = (A @ c + r - b > 1e-9) & ~work
        if not np.any(cross):
            return c, r
        idx = np.flatnonzero(cross)
        if idx.size > k:
            idx = idx[np.argpartition(-(A[idx] @ c + r - b[idx]), k)[:k]]
        work[idx] = True
    return _chebyshev_lp(A, b, counter, cap)


def _chebyshev_lp(
    A: np.ndarray, b: np.ndarray, counter: Counter, cap: float
) -> tuple[np.ndarray | None, float]:
    n = A.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    Aub = np.hstack([A, np.ones((A.shape[0], 1))])
    res = counter.lp(c, Aub, b, [(-1e3, 1e3)] * n + [(None, cap)])
    if res.status != 0:
        return None, -np.inf
    return np.asarray(res.x[:n]), float(res.x[n])


def irredundant(A: np.ndarray, b: np.ndarray, centre: np.ndarray, counter: Counter) -> np.ndarray:
    """Indices of the rows of a bounded ``{A x <= b}`` (unit rows, no duplicates) that are not
    implied by the others; ``centre`` is an interior point.

    Uses polarity: with ``s_i = b_i - a_i' centre > 0`` a row is irredundant exactly when
    ``a_i / s_i`` is a vertex of the convex hull of all these points (one Qhull call). Falls
    back to one LP per row when Qhull cannot handle the points.
    """
    m, n = A.shape
    if m <= n + 1:
        return np.arange(m)
    if n == 1:
        a = A[:, 0]
        up = np.flatnonzero(a > 0)
        lo = np.flatnonzero(a < 0)
        keep1: list[int] = []
        if up.size:
            keep1.append(int(up[np.argmin(b[up] / a[up])]))
        if lo.size:
            keep1.append(int(lo[np.argmin(b[lo] / -a[lo])]))
        return np.array(sorted(keep1), dtype=int)
    s = b - A @ centre
    if float(np.min(s)) >= 1e-4:  # well inside: Qhull on the polar points is accurate
        try:
            hull = scipy.spatial.ConvexHull(A / s[:, None])
            # the kept rows bound the set iff the origin is inside the polar hull
            if np.all(hull.equations[:, -1] < -1e-9):
                return np.sort(np.asarray(hull.vertices, dtype=int))
        except (scipy.spatial.QhullError, ValueError):
            pass
    # thin set (or Qhull trouble): bounding box first, then one LP per row that may bind
    blo = np.empty(n)
    bhi = np.empty(n)
    for j in range(n):
        for sign, out in ((1.0, bhi), (-1.0, blo)):
            cost = np.zeros(n)
            cost[j] = -sign
            res = counter.lp(cost, A, b, [(None, None)] * n)
            out[j] = sign * -res.fun if res.status == 0 else sign * np.inf
    mid = (bhi + blo) / 2.0
    half = (bhi - blo) / 2.0
    cand = np.flatnonzero(A @ mid + np.abs(A) @ half > b - 1e-9)
    keep = np.zeros(m, dtype=bool)
    keep[cand] = True
    for i in (int(k) for k in cand):
        keep[i] = False
        Ao = np.vstack([A[keep], A[i]])
        bo = np.concatenate([b[keep], [b[i] + 1.0]])
        res = counter.lp(-A[i], Ao, bo, [(None, None)] * n)
        keep[i] = not (res.status == 0 and -res.fun <= b[i] + 1e-9)
    return np.flatnonzero(keep)


def hull(
    A: np.ndarray, b: np.ndarray, centre: np.ndarray, tol: float = 1e-9
) -> tuple[np.ndarray, np.ndarray] | None:
    """Irredundant rows and vertices of the bounded ``{A x <= b}`` (unit rows, no duplicates,
    ``n >= 2``) from one Qhull halfspace intersection at the interior point ``centre``.

    Returns ``(keep, V)``: ``keep`` indexes the rows Qhull finds irredundant, ``V`` (k, n) the
    vertices. None when Qhull fails or its answer does not check out: a vertex violates a row
    by more than ``tol`` (which also catches a needed row taken for redundant: the vertices
    of the kept rows would leave the set) or lies on fewer than ``n`` rows.
    """
    n = A.shape[1]
    try:
        hs = scipy.spatial.HalfspaceIntersection(np.hstack([A, -b[:, None]]), centre)
    except (scipy.spatial.QhullError, ValueError):
        return None
    V = np.asarray(hs.intersections)
    if V.shape[0] <= n or not np.all(np.isfinite(V)):
        return None
    slack = b[:, None] - A @ V.T  # (m, k)
    if float(np.min(slack)) < -tol or np.any(np.sum(slack <= tol, axis=0) < n):
        return None
    # the halfspaces on the facets of the dual hull (scipy's dual_vertices fails on
    # non-simplicial facets)
    keep = np.unique(np.concatenate([np.asarray(f, dtype=int) for f in hs.dual_facets]))
    return keep, V


def null_basis(a: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, n-1) of the hyperplane directions orthogonal to unit ``a``: the
    last columns of the Householder reflection that maps ``a`` to a multiple of ``e_0``."""
    v = np.array(a, dtype=float)
    v[0] += 1.0 if v[0] >= 0.0 else -1.0
    H = np.eye(v.size) - (2.0 / float(v @ v)) * np.outer(v, v)
    return H[:, 1:]


def restrict(
    A: np.ndarray,
    b: np.ndarray,
    origin: np.ndarray,
    Q: np.ndarray,
    tol: float = 1e-9,
    unit: bool = True,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """``{A x <= b}`` on the hyperplane ``x = origin + Q y``, in ``y``.

    Rows parallel to the hyperplane are dropped; ``ok`` is False when one of them excludes it
    (by more than ``tol``). With ``unit`` the rows are rescaled to unit norm in ``y``; without,
    they keep the scale of ``A`` (so violations stay distances in ``x`` for unit rows of ``A``,
    which is the robust measure for rows nearly parallel to the hyperplane).
    """
    G = A @ Q
    g = b - A @ origin
    norms = np.linalg.norm(G, axis=1) if G.size else np.zeros(G.shape[0])
    const = norms <= 1e-9
    ok = bool(np.all(g[const] >= -tol))
    keep = ~const
    if not unit:
        return G[keep], g[keep], ok
    return G[keep] / norms[keep, None], g[keep] / norms[keep], ok


def vertices(G: np.ndarray, g: np.ndarray, centre: np.ndarray) -> np.ndarray | None:
    """Vertices (k, n) of the bounded ``{G y <= g}`` with interior point ``centre``, or None."""
    n = G.shape[1]
    if n == 0:
        return np.zeros((1, 0))
    if n == 1:
        a = G[:, 0]
        with np.errstate(divide="ignore"):
            hi = np.min(g[a > 0] / a[a > 0]) if np.any(a > 0) else np.inf
            lo = np.max(g[a < 0] / a[a < 0]) if np.any(a < 0) else -np.inf
        if not (np.isfinite(hi) and np.isfinite(lo)):
            return None
        return np.array([[lo], [hi]])
    try:
        hs = scipy.spatial.HalfspaceIntersection(np.hstack([G, -g[:, None]]), centre)
    except (scipy.spatial.QhullError, ValueError):
        return None
    V = np.asarray(hs.intersections)
    if not np.all(np.isfinite(V)):
        return None
    return V


def ccw(V: np.ndarray) -> np.ndarray:
    """The vertices (k, 2) of a convex polygon in counter-clockwise order."""
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def clip(P: np.ndarray, a: np.ndarray, beta: float) -> np.ndarray:
    """The convex polygon ``P`` (k, 2), counter-clockwise, cut to ``a'y <= beta``
    (Sutherland-Hodgman); (0, 2) when nothing is left."""
    s = P @ a - beta
    out = []
    k = P.shape[0]
    for i in range(k):
        j = (i + 1) % k
        if s[i] <= 0.0:
            out.append(P[i])
        if (s[i] < 0.0 < s[j]) or (s[j] < 0.0 < s[i]):
            out.append(P[i] + s[i] / (s[i] - s[j]) * (P[j] - P[i]))
    return np.array(out).reshape(-1, 2)


def rows_cutting(
    G: np.ndarray,
    g: np.ndarray,
    centre: np.ndarray,
    Gc: np.ndarray,
    gc: np.ndarray,
    counter: Counter,
    tol: float,
    V: np.ndarray | None = None,
) -> np.ndarray:
    """Indices of the rows of ``{Gc y <= gc}`` violated somewhere in ``{G y <= g}`` by more
    than ``tol`` (vertex test, LP per row as a fallback); ``V``: its vertices if known."""
    if Gc.shape[0] == 0:
        return np.zeros(0, dtype=int)
    if V is None:
        V = vertices(G, g, centre)
    if V is not None:
        viol = np.max(V @ Gc.T - gc[None, :], axis=0)
        return np.flatnonzero(viol > tol)
    out = []
    n = G.shape[1]
    for k in range(Gc.shape[0]):
        res = counter.lp(-Gc[k], G, g, [(None, None)] * n)
        if res.status != 0 or -res.fun - gc[k] > tol:
            out.append(k)
    return np.array(out, dtype=int)


def bounding_box(A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Tight box of ``{A p <= b} ∩ [lo, hi]`` by 2 d LPs. -> (2, d); NaN rows if empty."""
    d = A.shape[1]
    out = np.empty((2, d))
    bounds = list(zip(lo, hi, strict=True))
    for i in range(d):
        for s, row in ((1.0, 0), (-1.0, 1)):
            c = np.zeros(d)
            c[i] = s
            res = scipy.optimize.linprog(c, A_ub=A, b_ub=b, bounds=bounds, method="highs")
            if res.status != 0:
                return np.full((2, d), np.nan)
            out[row, i] = res.x[i]
    return out


def region_vertices(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray | None:
    """Vertices (k, d) of the bounded ``{A p <= b} ∩ [lo, hi]`` (Qhull from the Chebyshev
    centre), or None when it has no interior."""
    d = A.shape[1]
    Ab = np.vstack([A, np.eye(d), -np.eye(d)])
    bb = np.concatenate([b, hi, -lo])
    nrm = np.linalg.norm(Ab, axis=1)
    c = np.zeros(d + 1)
    c[-1] = -1.0
    res = scipy.optimize.linprog(
        c,
        A_ub=np.hstack([Ab, nrm[:, None]]),
        b_ub=bb,
        bounds=[(None, None)] * d + [(0.0, None)],
        method="highs",
    )
    if res.status != 0 or res.x[-1] <= 1e-12:
        return None
    try:
        hs = scipy.spatial.HalfspaceIntersection(np.hstack([Ab, -bb[:, None]]), res.x[:d])
    except (scipy.spatial.QhullError, ValueError):
        return None
    V = np.asarray(hs.intersections)
    return V if np.all(np.isfinite(V)) else None
