"""Fast point location in a polyhedral partition ``{p : A_i p <= b_i}``
(:class:`HyperplaneTree`).

A k-d tree over the regions' bounding boxes was tried first and dropped: the saccade laws'
regions span the whole camera-angle range, so every axis-aligned cut straddles them and the
4177 fallback regions stayed in one leaf (p50 183 us). Cuts along the regions' own facets
separate them (p50 24 us in Python). The search itself now runs compiled
(:mod:`oculomotor.control.explicit._fastloc`): fallback p50 3 / p99 14 us on uniform samples.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from oculomotor.control.explicit._fastloc import TreeArrays, locate_kernel

TREE_VERSION = "hptree-5"  # bump when the tree's construction changes (cached trees)
# Regions straddling a cut go down both sides. The build stops splitting once the regions it
# has handled (summed over the nodes) reach BUDGET times their number, so a partition that
# does not separate cannot blow the tree up. At 40 the large laws ran out of budget half-way
# and ended in leaves of ~1000 regions (pursuit p99 30 us); at 200 none does.
BUDGET = 200
SPLIT_TOL = 1e-7


def hull_rows(
    A: np.ndarray, b: np.ndarray, verts: np.ndarray, tol: float = SPLIT_TOL
) -> tuple[np.ndarray, np.ndarray]:
    """Region facets that hold for every vertex of every region: ``(H, h)`` with unit rows.

    When the union of the regions is convex (a parametric LP's feasible set is) and ``verts``
    holds all their vertices, these rows describe that union's hull: every facet of the union
    is a facet of some region, and a row valid at all vertices is valid on the whole union. A
    point that violates one clearly lies in no region, which is decided without a search.
    A row counts as valid when no vertex violates it by more than ``tol`` (vertices carry
    rounding errors); the hull test's margin (:data:`oculomotor.control.explicit.HULL_MARGIN`)
    is larger.
    """
    d = A.shape[1]
    if A.shape[0] == 0 or verts.shape[0] == 0:
        return np.zeros((0, d)), np.zeros(0)
    nrm = np.linalg.norm(A, axis=1)
    keep = nrm > 1e-12
    An, bn = A[keep] / nrm[keep, None], b[keep] / nrm[keep]
    _, first = np.unique(np.round(np.hstack([An, bn[:, None]]), 9), axis=0, return_index=True)
    An, bn = An[np.sort(first)], bn[np.sort(first)]
    # a few vertices reject most rows cheaply; the survivors are checked against all of them
    few = verts[:: max(1, verts.shape[0] // 256)]
    alive = np.nonzero((few @ An.T - bn).max(axis=0) <= tol)[0]
    ok = np.zeros(bn.size, dtype=bool)
    for s in range(0, alive.size, 512):
        rows = alive[s : s + 512]
        ok[rows] = (verts @ An[rows].T - bn[rows]).max(axis=0) <= tol
    return np.ascontiguousarray(An[ok]), np.ascontiguousarray(bn[ok])


class HyperplaneTree:
    """Point location by a binary tree over the regions' own facet hyperplanes.

    Offline, each node picks, among a sample of its regions' facets (each also moved to the
    median of the regions' centres, and the axis-aligned median cuts), the hyperplane that
    best halves its regions, judged on their vertices: a region goes to a side when part of it
    lies there (straddlers go to both, so nothing is lost). Leaves hold at most ``leaf_size``
    regions (or stop halving). Online, a query is one dot product per level
    and a test of the leaf's candidates, lowest index first, in compiled code
    (:func:`oculomotor.control.explicit.locate_kernel`, on :attr:`arrays`). Regions without
    vertices (degenerate) are put in every leaf, so the answer always equals
    :meth:`locate_brute` (tested).

    ``arrays``: a tree built before (e.g. loaded from the cache) for these same regions;
    then ``vertices`` are not needed.
    """

    def __init__(
        self,
        regions: Sequence[tuple[np.ndarray, np.ndarray]],
        vertices: Sequence[np.ndarray | None] | None = None,
        *,
        arrays: TreeArrays | None = None,
        leaf_size: int = 6,
        n_candidates: int = 24,
        max_depth: int = 24,
        min_gain: float = 0.85,
        tol: float = 1e-9,
        seed: int = 0,
    ):
        self.tol = tol
        self._A = [np.asarray(A, dtype=float) for A, _ in regions]
        self._b = [np.asarray(b, dtype=float) for _, b in regions]
        d = self._A[0].shape[1] if self._A else 0
        if arrays is None:
            if vertices is None:
                raise ValueError("HyperplaneTree needs the regions' vertices or a built tree")
            arrays = _Builder(
                self._A,
                self._b,
                [None if V is None or len(V) == 0 else np.asarray(V, float) for V in vertices],
                leaf_size,
                n_candidates,
                min_gain,
                tol,
                seed,
            ).build(max_depth, d)
        else:
            _check_fits(arrays, len(self._A), d)
        self.arrays = arrays
        self._rows = (
            np.vstack(self._A) if self._A else np.zeros((0, d)),
            np.concatenate(self._b) if self._b else np.zeros(0),
            np.cumsum([0] + [b.size for b in self._b]).astype(np.int64),
        )

    def locate(self, p: np.ndarray) -> int:
        """The lowest-indexed region holding ``p`` (to ``tol``), or -1 (compiled code)."""
        if not self._A:
            return -1
        t = self.arrays
        A, b, rptr = self._rows
        q = np.ascontiguousarray(p, dtype=np.float64)
        forest = (t.na, t.nb, t.nch, t.lptr, t.lcand, A, b, rptr)
        return int(locate_kernel(q, t.root, forest, self.tol))

    def locate_brute(self, p: np.ndarray) -> int:
        """Reference: the first region (by index) containing ``p``, or -1."""
        for i, (A, b) in enumerate(zip(self._A, self._b, strict=True)):
            if np.all(A @ p <= b + self.tol):
                return i
        return -1

    def depth_stats(self) -> dict[str, float]:
        t = self.arrays
        sizes = np.diff(t.lptr)
        depths: list[int] = []
        stack = [(t.root, 0)]
        while stack:
            n, depth = stack.pop()
            if n < 0:
                depths.append(depth)
            else:
                stack.extend([(int(t.nch[n, 0]), depth + 1), (int(t.nch[n, 1]), depth + 1)])
        return {
            "leaves": int(sizes.size),
            "max_candidates": int(sizes.max(initial=0)),
            "mean_candidates": float(sizes.mean()) if sizes.size else 0.0,
            "max_depth": max(depths, default=0),
        }


def _check_fits(t: TreeArrays, n_regions: int, d: int) -> None:
    """Raise ValueError unless every index in ``t`` is in range: the compiled search does not
    check bounds, so a tree from elsewhere (a cache entry) must fit these regions."""
    n_nodes, n_leaves = t.nb.size, t.lptr.size - 1
    problems = []
    if t.na.shape != (n_nodes, d) or t.nch.shape != (n_nodes, 2):
        problems.append(f"node arrays of shapes {t.na.shape}, {t.nch.shape} for {n_nodes} nodes")
    if n_leaves < 1 or t.lptr[0] != 0 or t.lptr[-1] != t.lcand.size or np.any(np.diff(t.lptr) < 0):
        problems.append("leaf pointers that do not index its candidates")
    children = np.append(t.nch.ravel(), t.root)
    if np.any(children >= n_nodes) or np.any(children < -n_leaves):
        problems.append("a child that is neither one of its nodes nor one of its leaves")
    if t.lcand.size and (int(t.lcand.max()) >= n_regions or int(t.lcand.min()) < 0):
        problems.append(f"region {int(t.lcand.max())} of only {n_regions}")
    if not problems:
        problems.extend(_not_a_tree(t, n_nodes))
    if problems:
        raise ValueError("the tree does not fit these regions: " + "; ".join(problems))


MAX_LOADED_DEPTH = 64  # a loaded tree deeper than this is refused (the builder stops at 24)


def _not_a_tree(t: TreeArrays, n_nodes: int) -> list[str]:
    """What keeps ``t`` from being a tree the compiled search ends in: a node reached twice
    from the root (a cycle, on which the search would loop for ever, or a shared subtree) or
    a path deeper than :data:`MAX_LOADED_DEPTH`. Children are in range (checked first)."""
    seen = np.zeros(n_nodes, dtype=bool)
    stack = [(int(t.root), 0)]
    while stack:
        n, depth = stack.pop()
        if n < 0:
            continue  # a leaf
        if depth >= MAX_LOADED_DEPTH:
            return [f"a path deeper than {MAX_LOADED_DEPTH} nodes"]
        if seen[n]:
            return [f"node {n} reached twice from the root (a cycle or a shared subtree)"]
        seen[n] = True
        stack.extend(((int(t.nch[n, 0]), depth + 1), (int(t.nch[n, 1]), depth + 1)))
    return []


class _Builder:
    """The offline construction of a :class:`HyperplaneTree` (see there)."""

    def __init__(
        self,
        A: list[np.ndarray],
        b: list[np.ndarray],
        V: list[np.ndarray | None],
        leaf_size: int,
        n_candidates: int,
        min_gain: float,
        tol: float,
        seed: int,
    ) -> None:
        self._A, self._b, self._V = A, b, V
        self.leaf_size = leaf_size
        self.n_candidates = n_candidates
        self.min_gain = min_gain
        # a region within SPLIT_TOL of a cut goes down both sides: its vertices carry
        # rounding errors (Qhull in the solver's scaled coordinates: up to ~4e-9 seen)
        self.tol = max(tol, SPLIT_TOL)
        self._rng = np.random.default_rng(seed)
        self._na: list[np.ndarray] = []  # node hyperplanes a'p <= beta -> left
        self._nb: list[float] = []
        self._nl: list[int] = []  # child: >= 0 a node, < 0 the leaf -(k + 1)
        self._nr: list[int] = []
        self._leaves: list[np.ndarray] = []
        n = len(A)
        self._always = np.array([i for i in range(n) if V[i] is None], dtype=int)
        # regions straddling cuts are copied down both sides: cap the total copies so a
        # partition that does not separate well cannot blow the tree up
        self._budget = BUDGET * max(n, 1)

    def build(self, max_depth: int, d: int) -> TreeArrays:
        idx = np.array([i for i, V in enumerate(self._V) if V is not None], dtype=int)
        root = self._build(idx, 0, max_depth)
        return TreeArrays(
            root=root,
            na=np.array(self._na, dtype=float) if self._na else np.zeros((0, d)),
            nb=np.array(self._nb, dtype=float),
            nch=np.array([self._nl, self._nr], dtype=np.int64).T.reshape(-1, 2).copy(),
            lptr=np.cumsum([0] + [leaf.size for leaf in self._leaves]).astype(np.int64),
            lcand=np.concatenate([*self._leaves, np.zeros(0, dtype=np.int64)]),
        )

    def _leaf(self, idx: np.ndarray) -> int:
        # ascending, so the first candidate holding p is the lowest-indexed region holding it
        self._leaves.append(np.unique(np.concatenate([idx, self._always]).astype(np.int64)))
        return -len(self._leaves)

    def _build(self, idx: np.ndarray, depth: int, max_depth: int) -> int:
        self._budget -= idx.size
        if idx.size <= self.leaf_size or depth >= max_depth or self._budget < 0:
            return self._leaf(idx)
        Vs = [self._V[i] for i in idx]
        V = np.vstack([v for v in Vs if v is not None])
        counts = np.array([v.shape[0] for v in Vs if v is not None])
        vst = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
        d = V.shape[1]
        normals = [np.eye(d)[k] for k in range(d)]
        offsets = [float(x) for x in np.median(V, axis=0)]
        pick = self._rng.choice(idx.size, size=min(self.n_candidates, idx.size), replace=False)
        for j in pick:
            A, b = self._A[idx[j]], self._b[idx[j]]
            r = int(self._rng.integers(A.shape[0]))
            normals.append(A[r])
            offsets.append(float(b[r]))
        N = np.array(normals)
        # each region's extent [lo, hi] along every candidate normal (one pass over vertices)
        proj = V @ N.T
        lo = np.minimum.reduceat(proj, vst, axis=0)
        hi = np.maximum.reduceat(proj, vst, axis=0)
        # each sampled facet's normal is also tried at the median of the regions' mid-extents:
        # that halves a family of thin parallel regions (the saccade laws'), where the facet
        # itself, at one region's edge, barely separates anything
        med = np.median(0.5 * (lo[:, d:] + hi[:, d:]), axis=0)
        cols = np.concatenate([np.arange(N.shape[0]), np.arange(d, N.shape[0])])
        C = N[cols]
        beta = np.concatenate([offsets, med])
        left = lo[:, cols] <= beta + self.tol
        right = hi[:, cols] >= beta - self.tol
        score = np.maximum(left.sum(axis=0), right.sum(axis=0))
        k = int(np.argmin(score))
        if score[k] > self.min_gain * idx.size:  # the cut hardly separates: a leaf is cheaper
            return self._leaf(idx)
        node = len(self._nb)
        self._na.append(C[k])
        self._nb.append(float(beta[k]))
        self._nl.append(0)
        self._nr.append(0)
        li = self._build(idx[left[:, k]], depth + 1, max_depth)
        ri = self._build(idx[right[:, k]], depth + 1, max_depth)
        self._nl[node] = li
        self._nr[node] = ri
        return node
