"""Compiled (numba) evaluation of explicit laws: tree descent, region test, affine law.

One kernel serves a single law and the minimum-time selection alike. A :class:`LawTable`
stacks ``K`` laws (their hyperplane trees, regions and affine laws) into flat arrays; the
kernel tries them in order and returns the first that holds the parameter. For the minimum-
time saccade the laws are ``N = 1..n_max`` then the fallback, so "the first that holds ``p``"
is the smallest ``N`` with ``p`` in ``K_N`` (paper II-C), in one call.

Why compiled code: in Python every small numpy call costs about a microsecond, and a law call
is a few dozen of them (copy, clip, box test, descent, leaf test, two dot products); the
minimum-time selection repeats that per horizon. The p99 of 50 us per call could not be met
that way (58 us pursuit, 199 us selection). Compiled, a call is dominated by the dispatch
itself. ``cache=True`` keeps the machine code on disk, so only the first process pays the
compile (about a second; loading it later takes 0.15 s).

The kernels are plain loops over numpy arrays. The tests check them against references that
share none of their code: a brute-force region search and the online LPs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

# What the kernel says besides a law index k >= 0 (the law that holds p).
NONE = -1  # no law holds p
LANDED = -2  # p[:n_landing] is in the landing set (checked before any law)
# A point is outside a law's hull only beyond this distance: far above the region test's
# tolerance and the hull rows' own (1e-7), so the hull never rejects a point that some
# region would hold.
HULL_MARGIN = 1e-6


@numba.njit(cache=True, nogil=True)
def _holds(H: np.ndarray, h: np.ndarray, start: int, stop: int, q: np.ndarray, tol: float) -> bool:
    """Whether rows ``start..stop`` of ``H q <= h + tol`` all hold (stops at the first that
    does not)."""
    n = H.shape[1]
    for row in range(start, stop):
        s = 0.0
        for j in range(n):
            s += H[row, j] * q[j]
        if s > h[row] + tol:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def locate_kernel(q: np.ndarray, root: int, forest: tuple, tol: float) -> int:
    """The lowest-indexed region of the tree at ``root`` holding ``q`` (to ``tol``), or -1.

    ``forest = (na, nb, nch, lptr, lcand, A, b, rptr)``: nodes ``na[n] . q <= nb[n]`` go to
    ``nch[n, 0]``, else ``nch[n, 1]``; a child ``< 0`` is leaf ``-(child + 1)``, whose
    candidates ``lcand[lptr[l]:lptr[l + 1]]`` are ascending region indices; region ``r`` is
    ``A[rptr[r]:rptr[r + 1]] q <= b[...]``.
    """
    na, nb, nch, lptr, lcand, A, b, rptr = forest
    d = q.shape[0]
    n = root
    while n >= 0:
        s = 0.0
        for j in range(d):
            s += na[n, j] * q[j]
        n = nch[n, 0] if s <= nb[n] else nch[n, 1]
    leaf = -n - 1
    for c in range(lptr[leaf], lptr[leaf + 1]):
        r = lcand[c]
        if _holds(A, b, rptr[r], rptr[r + 1], q, tol):
            return r
    return -1


@numba.njit(cache=True, nogil=True)
def evaluate_kernel(
    p: np.ndarray,
    land_H: np.ndarray,
    land_h: np.ndarray,
    dom_lo: np.ndarray,
    dom_hi: np.ndarray,
    root: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    clip: np.ndarray,
    pin: np.ndarray,
    mid: np.ndarray,
    hptr: np.ndarray,
    hH: np.ndarray,
    hh: np.ndarray,
    forest: tuple,
    ug: np.ndarray,
    uo: np.ndarray,
    cg: np.ndarray,
    co: np.ndarray,
    tol: float,
) -> tuple[int, int, float, float]:
    """``(k, region, u, cost)``: the first law ``k`` whose region holds ``p``, or ``k`` =
    :data:`NONE` / :data:`LANDED` (then region -1 and u = 0).

    First ``p[:land_H.shape[1]]`` is tested against the landing set ``land_H x <= land_h +
    1e-9`` (no rows: never landed), then ``p`` is clipped to ``[dom_lo, dom_hi]``. Per law
    ``k``: parameters with ``pin[k]`` are set to ``mid[k]``, with ``clip[k]`` the parameter is
    projected onto the law's box ``[lo[k], hi[k]]``, else outside that box the law does not
    hold it; nor does it when ``q`` is clearly outside the law's hull ``hH[hptr[k]:hptr[k+1]]``
    (unit rows, see :func:`oculomotor.control.pointloc.hull_rows`), which saves searching
    for a region that is not there. A parameter with a NaN entry is held by no law.
    """
    d = p.shape[0]
    q = np.empty(d)  # per call: one law object may serve several axes or threads
    for j in range(d):
        if p[j] != p[j]:  # NaN would slip through every comparison below
            return NONE, -1, 0.0, 0.0
    # the landing set is over the first land_H.shape[1] entries of p
    if land_H.shape[0] > 0 and _holds(land_H, land_h, 0, land_H.shape[0], p, 1e-9):
        return LANDED, -1, 0.0, 0.0
    for k in range(root.shape[0]):
        outside = False
        for j in range(d):
            v = min(max(p[j], dom_lo[j]), dom_hi[j])
            if pin[k, j]:
                v = mid[k, j]
            if clip[k]:
                v = min(max(v, lo[k, j]), hi[k, j])
            elif v < lo[k, j] or v > hi[k, j]:
                outside = True
            q[j] = v
        if outside:
            continue
        if not _holds(hH, hh, hptr[k], hptr[k + 1], q, HULL_MARGIN):
            continue  # clearly outside the law's hull: no search
        r = locate_kernel(q, root[k], forest, tol)
        if r >= 0:
            u = uo[r]
            cost = co[r]
            for j in range(d):
                u += ug[r, j] * q[j]
                cost += cg[r, j] * q[j]
            return k, r, u, cost
    return NONE, -1, 0.0, 0.0


@dataclass(frozen=True)
class TreeArrays:
    """A hyperplane tree as flat arrays (see :func:`locate_kernel`); node and leaf indices are
    local to the tree, region indices local to its partition."""

    root: int
    na: np.ndarray  # (n_nodes, d)
    nb: np.ndarray  # (n_nodes,)
    nch: np.ndarray  # (n_nodes, 2) int64
    lptr: np.ndarray  # (n_leaves + 1,) int64
    lcand: np.ndarray  # (n_candidates,) int64


@dataclass(frozen=True)
class LawPart:
    """One law of a :class:`LawTable`: its partition, affine laws, tree and parameter box."""

    A: np.ndarray  # (M, d) all regions' rows
    b: np.ndarray  # (M,)
    rptr: np.ndarray  # (R + 1,) int64
    u_gain: np.ndarray  # (R, d)
    u_offset: np.ndarray  # (R,)
    cost_gain: np.ndarray  # (R, d)
    cost_offset: np.ndarray  # (R,)
    tree: TreeArrays
    lower: np.ndarray  # (d,)
    upper: np.ndarray  # (d,)
    clip: bool
    pinned: np.ndarray  # indices set to the box centre before location
    hull_a: np.ndarray  # (m, d) unit rows valid on every region (m = 0: no hull test)
    hull_b: np.ndarray  # (m,)


class LawTable:
    """``K`` laws stacked for :func:`evaluate_kernel`; ``evaluate(p)`` tries them in order.

    ``landing``: ``(H, h)`` of a set over ``p[:H.shape[1]]`` tested first; ``domain``:
    ``(lower, upper)`` that ``p`` is clipped to first.
    """

    def __init__(
        self,
        parts: Sequence[LawPart],
        *,
        landing: tuple[np.ndarray, np.ndarray] | None = None,
        domain: tuple[np.ndarray, np.ndarray] | None = None,
        tol: float = 1e-9,
    ) -> None:
        if not parts:
            raise ValueError("a LawTable needs at least one law")
        d = int(parts[0].lower.size)
        self.n_params = d
        self.n_laws = len(parts)
        self.region_base = np.zeros(len(parts) + 1, dtype=np.int64)
        na, nb, nch, lptr, lcand = [], [], [], [np.zeros(1, dtype=np.int64)], []
        A, b, rptr, ug, uo, cg, co = [], [], [np.zeros(1, dtype=np.int64)], [], [], [], []
        roots = np.zeros(len(parts), dtype=np.int64)
        node0 = leaf0 = cand0 = row0 = reg0 = 0
        for k, part in enumerate(parts):
            t = part.tree
            n_nodes, n_leaves = t.nb.size, t.lptr.size - 1
            ch = t.nch.astype(np.int64).reshape(-1, 2)
            # shift nodes by node0 and leaves by leaf0 (leaf l is stored as -(l + 1))
            ch = np.where(ch >= 0, ch + node0, ch - leaf0)
            roots[k] = t.root + node0 if t.root >= 0 else t.root - leaf0
            na.append(np.asarray(t.na, dtype=float).reshape(n_nodes, d))
            nb.append(np.asarray(t.nb, dtype=float))
            nch.append(ch)
            lptr.append(t.lptr[1:].astype(np.int64) + cand0)
            lcand.append(t.lcand.astype(np.int64) + reg0)
            A.append(np.asarray(part.A, dtype=float).reshape(-1, d))
            b.append(np.asarray(part.b, dtype=float))
            rptr.append(part.rptr[1:].astype(np.int64) + row0)
            ug.append(np.asarray(part.u_gain, dtype=float).reshape(-1, d))
            uo.append(np.asarray(part.u_offset, dtype=float))
            cg.append(np.asarray(part.cost_gain, dtype=float).reshape(-1, d))
            co.append(np.asarray(part.cost_offset, dtype=float))
            node0 += n_nodes
            leaf0 += n_leaves
            cand0 += t.lcand.size
            row0 += part.b.size
            reg0 += part.rptr.size - 1
            self.region_base[k + 1] = reg0
        if landing is None:
            land_H, land_h = np.zeros((0, d)), np.zeros(0)
        else:
            land_H = np.ascontiguousarray(landing[0], dtype=float)
            land_h = np.ascontiguousarray(landing[1], dtype=float)
        if domain is None:
            dom = (np.full(d, -np.inf), np.full(d, np.inf))
        else:
            dom = (np.asarray(domain[0], dtype=float), np.asarray(domain[1], dtype=float))
        pin = np.zeros((len(parts), d), dtype=np.bool_)
        for k, part in enumerate(parts):
            pin[k, np.asarray(part.pinned, dtype=np.int64)] = True
        hptr = np.cumsum([0] + [p.hull_b.size for p in parts]).astype(np.int64)
        hH = np.vstack([np.asarray(p.hull_a, dtype=float).reshape(-1, d) for p in parts])
        hh = np.concatenate([np.asarray(p.hull_b, dtype=float) for p in parts])
        lo = np.array([p.lower for p in parts], dtype=float)
        hi = np.array([p.upper for p in parts], dtype=float)

        def c(x: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(x)

        self._args = (
            land_H,
            land_h,
            c(dom[0]),
            c(dom[1]),
            roots,
            c(lo),
            c(hi),
            np.array([p.clip for p in parts], dtype=np.bool_),
            pin,
            c(0.5 * (lo + hi)),
            hptr,
            c(hH),
            c(hh),
            (
                c(np.vstack(na) if node0 else np.zeros((0, d))),
                c(np.concatenate(nb)),
                c(np.vstack(nch) if node0 else np.zeros((0, 2), dtype=np.int64)),
                c(np.concatenate(lptr)),
                c(np.concatenate(lcand)),
                c(np.vstack(A)),
                c(np.concatenate(b)),
                c(np.concatenate(rptr)),
            ),
            c(np.vstack(ug)),
            c(np.concatenate(uo)),
            c(np.vstack(cg)),
            c(np.concatenate(co)),
            float(tol),
        )

    def evaluate(self, p: np.ndarray) -> tuple[int, int, float, float]:
        """``(k, region, u, cost)``; ``region`` is local to law ``k``. ``p`` : (d,) floats."""
        p = np.asarray(p, dtype=np.float64)
        if p.shape != (self.n_params,):
            raise ValueError(f"expected a parameter of shape ({self.n_params},), got {p.shape}")
        k, r, u, cost = evaluate_kernel(p, *self._args)
        if k >= 0:
            r -= int(self.region_base[k])
        return int(k), int(r), float(u), float(cost)
