"""Polyhedral helpers of the mp-QP solver (:mod:`oculomotor.control.mpqp`).

All sets are ``{x : A x <= b}`` with unit-norm rows (callers normalise with :func:`normalise`).
Every LP goes through :class:`Counter` so the solver can report how many it solved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.spatial

#: Row norms below this are "no row" (the row is a constant inequality).
ZERO_ROW = 1e-11


@dataclass
class Counter:
    """LP/QP counts and degeneracy events met while building a solution."""

    lps: int = 0
    qps: int = 0

    def lp(
        self,
        c: np.ndarray,
        A_ub: np.ndarray | None,
        b_ub: np.ndarray | None,
        bounds: list[tuple[float | None, float | None]],
        A_eq: np.ndarray | None = None,
        b_eq: np.ndarray | None = None,
    ) -> scipy.optimize.OptimizeResult:
        self.lps += 1
        return scipy.optimize.linprog(
            c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs"
        )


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
    A: np.ndarray, b: np.ndarray, counter: Counter, cap: float = 1.0
) -> tuple[np.ndarray | None, float]:
    """Centre and radius (capped at ``cap``) of the largest ball in ``{A x <= b}``.

    Rows must be unit norm. ``(None, -inf)`` when empty. In zero dimensions the "ball" is the
    point itself (radius ``cap`` when every row holds).
    """
    n = A.shape[1]
    if n == 0:
        return (np.zeros(0), cap) if np.all(b >= -1e-9) else (None, -np.inf)
    if A.shape[0] == 0:
        return np.zeros(n), cap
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
    cand = np.flatnonzero(A @ mid + np.abs(A) @ half > b - 1e-12)
    keep = np.zeros(m, dtype=bool)
    keep[cand] = True
    for i in (int(k) for k in cand):
        keep[i] = False
        Ao = np.vstack([A[keep], A[i]])
        bo = np.concatenate([b[keep], [b[i] + 1.0]])
        res = counter.lp(-A[i], Ao, bo, [(None, None)] * n)
        keep[i] = not (res.status == 0 and -res.fun <= b[i] + 1e-9)
    return np.flatnonzero(keep)


def null_basis(a: np.ndarray) -> np.ndarray:
    """Orthonormal basis (n, n-1) of the hyperplane directions orthogonal to unit ``a``."""
    q, _ = np.linalg.qr(a.reshape(-1, 1), mode="complete")
    return q[:, 1:]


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


def rows_cutting(
    G: np.ndarray,
    g: np.ndarray,
    centre: np.ndarray,
    Gc: np.ndarray,
    gc: np.ndarray,
    counter: Counter,
    tol: float,
) -> np.ndarray:
    """Indices of the rows of ``{Gc y <= gc}`` violated somewhere in ``{G y <= g}`` by more
    than ``tol`` (vertex test, LP per row as a fallback)."""
    if Gc.shape[0] == 0:
        return np.zeros(0, dtype=int)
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
