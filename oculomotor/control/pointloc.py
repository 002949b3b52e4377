"""Fast point location in a polyhedral partition ``{p : A_i p <= b_i}``
(:class:`HyperplaneTree`), and the polyhedral helpers it needs.

A k-d tree over the regions' bounding boxes was tried first and dropped: the saccade laws'
regions span the whole camera-angle range, so every axis-aligned cut straddles them and the
4177 fallback regions stayed in one leaf (p50 183 us). Cuts along the regions' own facets
separate them (p50 24 us).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.optimize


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
    import scipy.spatial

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


class HyperplaneTree:
    """Point location by a binary tree over the regions' own facet hyperplanes.

    Offline, each node picks, among a sample of its regions' facets (and the axis-aligned median
    cuts), the hyperplane that best halves its regions, judged on their vertices: a region goes
    to a side when part of it lies there (straddlers go to both, so nothing is lost). Leaves hold
    at most ``leaf_size`` regions (or stop halving). Online, a query is one dot product per level
    (plain Python: a handful of numbers is faster that way than through numpy) and one small
    matrix-vector product at the leaf. Regions without vertices (degenerate) are put in every
    leaf, so the answer always equals :meth:`locate_brute` (tested).
    """

    def __init__(
        self,
        regions: Sequence[tuple[np.ndarray, np.ndarray]],
        vertices: Sequence[np.ndarray | None],
        *,
        leaf_size: int = 6,
        n_candidates: int = 24,
        max_depth: int = 24,
        min_gain: float = 0.85,
        tol: float = 1e-9,
        seed: int = 0,
    ):
        self.tol = tol
        self.min_gain = min_gain
        self._A = [np.asarray(A, dtype=float) for A, _ in regions]
        self._b = [np.asarray(b, dtype=float) for _, b in regions]
        self._V = list(vertices)
        self._rng = np.random.default_rng(seed)
        self.leaf_size = leaf_size
        self.n_candidates = n_candidates
        self._na: list[list[float]] = []  # node hyperplanes a'p <= beta -> left
        self._nb: list[float] = []
        self._nl: list[int] = []  # child: >= 0 a node, < 0 the leaf -(k + 1)
        self._nr: list[int] = []
        self._leaves: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        n = len(self._A)
        always = np.array([i for i in range(n) if self._V[i] is None], dtype=int)
        self._always = always
        idx = np.array([i for i in range(n) if self._V[i] is not None], dtype=int)
        # regions straddling cuts are copied down both sides: cap the total copies so a
        # partition that does not separate well cannot blow the tree up
        self._budget = 40 * max(n, 1)
        self._root = self._build(idx, 0, max_depth)

    def _leaf(self, idx: np.ndarray) -> int:
        idx = np.concatenate([idx, self._always]).astype(int)
        d = self._A[0].shape[1] if self._A else 0
        if idx.size == 0:
            self._leaves.append((idx, np.zeros((0, d)), np.zeros(0), np.zeros(0, dtype=np.intp)))
        else:
            H = np.vstack([self._A[i] for i in idx])
            h = np.concatenate([self._b[i] for i in idx])
            sizes = np.array([self._b[i].size for i in idx])
            starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
            self._leaves.append((idx, H, h, starts))
        return -len(self._leaves)

    def _build(self, idx: np.ndarray, depth: int, max_depth: int) -> int:
        self._budget -= idx.size
        if idx.size <= self.leaf_size or depth >= max_depth or self._budget < 0:
            return self._leaf(idx)
        V = np.vstack([self._V[i] for i in idx])
        counts = np.array([self._V[i].shape[0] for i in idx])
        vst = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        d = V.shape[1]
        cands_a = [np.eye(d)[k] for k in range(d)]
        cands_b = [float(np.median(V[:, k])) for k in range(d)]
        pick = self._rng.choice(idx.size, size=min(self.n_candidates, idx.size), replace=False)
        for j in pick:
            A, b = self._A[idx[j]], self._b[idx[j]]
            r = int(self._rng.integers(A.shape[0]))
            cands_a.append(A[r])
            cands_b.append(float(b[r]))
        C = np.array(cands_a)
        beta = np.array(cands_b)
        vals = V @ C.T - beta[None, :]
        vmin = np.minimum.reduceat(vals, vst, axis=0)
        vmax = np.maximum.reduceat(vals, vst, axis=0)
        left = vmin <= self.tol
        right = vmax >= -self.tol
        score = np.maximum(left.sum(axis=0), right.sum(axis=0))
        k = int(np.argmin(score))
        if score[k] > self.min_gain * idx.size:  # the cut hardly separates: a leaf is cheaper
            return self._leaf(idx)
        node = len(self._nb)
        self._na.append([float(x) for x in C[k]])
        self._nb.append(float(beta[k]))
        self._nl.append(0)
        self._nr.append(0)
        li = self._build(idx[left[:, k]], depth + 1, max_depth)
        ri = self._build(idx[right[:, k]], depth + 1, max_depth)
        self._nl[node] = li
        self._nr[node] = ri
        return node

    def locate(self, p: np.ndarray) -> int:
        """Index of a region holding ``p`` (to ``tol``), or -1."""
        n = self._root
        if n >= 0:
            pl = p.tolist()
            na, nb, nl, nr = self._na, self._nb, self._nl, self._nr
            while n >= 0:
                s = 0.0
                for ai, pi in zip(na[n], pl, strict=True):
                    s += ai * pi
                n = nl[n] if s <= nb[n] else nr[n]
        idx, H, h, starts = self._leaves[-n - 1]
        if idx.size == 0:
            return -1
        viol = np.maximum.reduceat(H @ p - h, starts)
        k = int(np.argmin(viol))
        return int(idx[k]) if viol[k] <= self.tol else -1

    def locate_brute(self, p: np.ndarray) -> int:
        """Reference: the first region (by index) containing ``p``, or -1."""
        for i, (A, b) in enumerate(zip(self._A, self._b, strict=True)):
            if np.all(A @ p <= b + self.tol):
                return i
        return -1

    def depth_stats(self) -> dict[str, float]:
        sizes = [leaf[0].size for leaf in self._leaves]
        depths: list[int] = []

        def walk(n: int, depth: int) -> None:
            if n < 0:
                depths.append(depth)
                return
            walk(self._nl[n], depth + 1)
            walk(self._nr[n], depth + 1)

        walk(self._root, 0)
        return {
            "leaves": len(sizes),
            "max_candidates": max(sizes, default=0),
            "mean_candidates": float(np.mean(sizes)) if sizes else 0.0,
            "max_depth": max(depths, default=0),
        }
