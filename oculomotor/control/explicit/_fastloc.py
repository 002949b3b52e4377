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

from oculomotor.progress import announce_compiles

announce_compiles()  # one line on stderr when a kernel below is compiled, not loaded

_F64 = np.dtype(np.float64)
# What the kernel says besides a law index k >= 0 (the law that holds p).
NONE = -1  # no law holds p
LANDED = -2  # p[:n_landing] is in the landing set (checked before any law)
# A point is outside a law's hull only beyond this distance: far above the region test's
# tolerance and the hull rows' own (1e-7), so the hull never rejects a point that some
# region would hold.
HULL_MARGIN = 1e-6
# The float arrays of a LawTable (see evaluate_flat) and the entries of their offsets, which
# open the int buffer.
N_FLOAT_ARRAYS = 17
N_FLOAT_OFFSETS = 3 * N_FLOAT_ARRAYS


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


# The per-tick kernel, one compiled loop over the flat buffers its docstring lays out: its
# steps (landing, clip, box, hull, descent, leaf test, affine law) share a dozen offsets into
# the buffers and the working point q, which helpers would each take as arguments.
# long: the per-tick compiled kernel, its steps sharing the buffer offsets (see above)
@numba.njit(cache=True, nogil=True)
def evaluate_flat(p: np.ndarray, F: np.ndarray, J: np.ndarray) -> tuple[int, int, float, float]:
    """``(k, region, u, cost)``: the first law ``k`` of a :class:`LawTable` whose region holds
    ``p``, or ``k`` = :data:`NONE` / :data:`LANDED` (then region -1 and u = 0).

    First ``p`` is tested against the landing set (rows over its first entries, tolerance
    1e-9; no rows: never landed), then clipped to the domain. Per law ``k``: pinned parameters
    are set to the law's box centre; a clipped law projects ``q`` onto its box, any other law
    does not hold a ``q`` outside its box, nor one clearly outside its hull (unit rows, see
    :func:`oculomotor.control.explicit.hull_rows`; this saves searching for a region that is
    not there); then the law's tree is descended and the leaf's candidates, lowest index
    first, are tested. A parameter with a NaN entry is held by no law.

    The table is one float buffer ``F`` and one int buffer ``J``, indexed in place: a compiled
    call's dispatch costs ~0.1-0.2 us per argument, and the 28 separate arrays this replaced
    cost 3 us of a 3.2 us call (views cut from a buffer inside the kernel would cost as much
    again). ``J`` opens with the offsets, ``(start, rows, cols)`` per array: the float
    arrays' (:data:`N_FLOAT_OFFSETS` entries, ``fo``), then the int arrays' (``io``, starts
    counted from the start of ``J``); ``F[0]`` is the region test's tolerance. Carrying them in
    the buffers instead of as three more arguments takes ~0.4 us off a ~2.4 us call.

    Float arrays: 0 landing rows, 1 landing bounds, 2/3 domain lower/upper, 4/5/6 per-law box
    lower/upper/mid, 7/8 hull rows/bounds, 9/10 node normals/offsets, 11/12 region rows/bounds,
    13/14 u gain/offset, 15/16 cost gain/offset. Int arrays: 0 roots, 1 clip, 2 pinned,
    3 hull pointers, 4 node children, 5 leaf pointers, 6 leaf candidates, 7 region pointers.
    """
    d = p.shape[0]
    for j in range(d):
        if p[j] != p[j]:  # NaN would slip through every comparison below
            return NONE, -1, 0.0, 0.0
    fo = J[:N_FLOAT_OFFSETS]
    io = J[N_FLOAT_OFFSETS:]
    tol = F[0]
    la, n_land, land_cols, lb = fo[0], fo[1], fo[2], fo[3]
    if n_land > 0:
        landed = True
        for row in range(n_land):
            s = 0.0
            for j in range(land_cols):
                s += F[la + row * land_cols + j] * p[j]
            if s > F[lb + row] + 1e-9:
                landed = False
                break
        if landed:
            return LANDED, -1, 0.0, 0.0
    dlo, dhi, lo0, hi0, mid0 = fo[6], fo[9], fo[12], fo[15], fo[18]
    ha0, hb0, na0, nb0, A0, b0 = fo[21], fo[24], fo[27], fo[30], fo[33], fo[36]
    ug0, uo0, cg0, co0 = fo[39], fo[42], fo[45], fo[48]
    root0, n_laws, clip0, pin0, hp0 = io[0], io[1], io[3], io[6], io[9]
    nch0, lptr0, lcand0, rptr0 = io[12], io[15], io[18], io[21]
    q = np.empty(d)
    for k in range(n_laws):
        outside = False
        for j in range(d):
            v = min(max(p[j], F[dlo + j]), F[dhi + j])
            if J[pin0 + k * d + j]:
                v = F[mid0 + k * d + j]
            lo, hi = F[lo0 + k * d + j], F[hi0 + k * d + j]
            if J[clip0 + k]:
                v = min(max(v, lo), hi)
            elif v < lo or v > hi:
                outside = True
            q[j] = v
        if outside:
            continue
        inside = True
        for row in range(J[hp0 + k], J[hp0 + k + 1]):
            s = 0.0
            for j in range(d):
                s += F[ha0 + row * d + j] * q[j]
            if s > F[hb0 + row] + HULL_MARGIN:
                inside = False
                break
        if not inside:
            continue  # clearly outside the law's hull: no search
        n = J[root0 + k]
        while n >= 0:
            s = 0.0
            for j in range(d):
                s += F[na0 + n * d + j] * q[j]
            n = J[nch0 + 2 * n] if s <= F[nb0 + n] else J[nch0 + 2 * n + 1]
        leaf = -n - 1
        for c in range(J[lptr0 + leaf], J[lptr0 + leaf + 1]):
            r = J[lcand0 + c]
            holds = True
            for row in range(J[rptr0 + r], J[rptr0 + r + 1]):
                s = 0.0
                for j in range(d):
                    s += F[A0 + row * d + j] * q[j]
                if s > F[b0 + row] + tol:
                    holds = False
                    break
            if holds:
                u = F[uo0 + r]
                cost = F[co0 + r]
                for j in range(d):
                    u += F[ug0 + r * d + j] * q[j]
                    cost += F[cg0 + r * d + j] * q[j]
                return k, r, u, cost
    return NONE, -1, 0.0, 0.0


def _pack(
    arrays: Sequence[np.ndarray], dtype: type, start: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """One contiguous buffer of ``arrays`` (1-D or 2-D) and their ``(start, rows, cols)``,
    the starts counted from ``start`` (the entries that will precede the buffer)."""
    flat, offsets = [], []
    for a in arrays:
        a = np.asarray(a, dtype=dtype)
        rows, cols = (a.shape[0], 1) if a.ndim == 1 else a.shape
        flat.append(a.reshape(-1))
        offsets += [start, rows, cols]
        start += rows * cols
    return np.ascontiguousarray(np.concatenate(flat)), np.array(offsets, dtype=np.int64)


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


class _Stacked:
    """The trees, regions and affine laws of ``parts`` stacked end to end, indices shifted: a
    node, leaf, candidate list, region row or region of law ``k`` is numbered after those of
    the laws before it (a leaf ``l`` is stored as ``-(l + 1)`` in the children, as in a
    tree). ``region_base[k]`` is the first region of law ``k``."""

    def __init__(self, parts: Sequence[LawPart], d: int) -> None:
        self.d = d
        self.region_base = np.zeros(len(parts) + 1, dtype=np.int64)
        self.roots = np.zeros(len(parts), dtype=np.int64)
        self.na: list[np.ndarray] = []
        self.nb: list[np.ndarray] = []
        self.nch: list[np.ndarray] = []
        self.lptr: list[np.ndarray] = [np.zeros(1, dtype=np.int64)]
        self.lcand: list[np.ndarray] = []
        self.A: list[np.ndarray] = []
        self.b: list[np.ndarray] = []
        self.rptr: list[np.ndarray] = [np.zeros(1, dtype=np.int64)]
        self.u_gain: list[np.ndarray] = []
        self.u_offset: list[np.ndarray] = []
        self.cost_gain: list[np.ndarray] = []
        self.cost_offset: list[np.ndarray] = []
        self.n_nodes = 0
        leaf0 = cand0 = row0 = reg0 = 0
        for k, part in enumerate(parts):
            t = part.tree
            self._add_tree(k, t, leaf0, cand0, reg0)
            self._add_regions(part, row0)
            leaf0 += t.lptr.size - 1
            cand0 += t.lcand.size
            row0 += part.b.size
            reg0 += part.rptr.size - 1
            self.region_base[k + 1] = reg0

    def _add_tree(self, k: int, t: TreeArrays, leaf0: int, cand0: int, reg0: int) -> None:
        """Tree ``t`` of law ``k``, after ``n_nodes`` nodes, ``leaf0`` leaves, ``cand0``
        candidates and ``reg0`` regions."""
        d, node0 = self.d, self.n_nodes
        n_nodes = t.nb.size
        ch = t.nch.astype(np.int64).reshape(-1, 2)
        # shift nodes by node0 and leaves by leaf0 (leaf l is stored as -(l + 1))
        ch = np.where(ch >= 0, ch + node0, ch - leaf0)
        self.roots[k] = t.root + node0 if t.root >= 0 else t.root - leaf0
        self.na.append(np.asarray(t.na, dtype=float).reshape(n_nodes, d))
        self.nb.append(np.asarray(t.nb, dtype=float))
        self.nch.append(ch)
        self.lptr.append(t.lptr[1:].astype(np.int64) + cand0)
        self.lcand.append(t.lcand.astype(np.int64) + reg0)
        self.n_nodes += n_nodes

    def _add_regions(self, part: LawPart, row0: int) -> None:
        """The regions and affine laws of ``part``, after ``row0`` region rows."""
        d = self.d
        self.A.append(np.asarray(part.A, dtype=float).reshape(-1, d))
        self.b.append(np.asarray(part.b, dtype=float))
        self.rptr.append(part.rptr[1:].astype(np.int64) + row0)
        self.u_gain.append(np.asarray(part.u_gain, dtype=float).reshape(-1, d))
        self.u_offset.append(np.asarray(part.u_offset, dtype=float))
        self.cost_gain.append(np.asarray(part.cost_gain, dtype=float).reshape(-1, d))
        self.cost_offset.append(np.asarray(part.cost_offset, dtype=float))

    def floats(self) -> list[np.ndarray]:
        """The float arrays 9..16 of :func:`evaluate_flat`, in its order."""
        return [
            np.vstack(self.na) if self.n_nodes else np.zeros((0, self.d)),
            np.concatenate(self.nb),
            np.vstack(self.A),
            np.concatenate(self.b),
            np.vstack(self.u_gain),
            np.concatenate(self.u_offset),
            np.vstack(self.cost_gain),
            np.concatenate(self.cost_offset),
        ]

    def ints(self) -> list[np.ndarray]:
        """The int arrays 4..7 of :func:`evaluate_flat`, in its order."""
        return [
            np.vstack(self.nch) if self.n_nodes else np.zeros((0, 2), dtype=np.int64),
            np.concatenate(self.lptr),
            np.concatenate(self.lcand),
            np.concatenate(self.rptr),
        ]


class LawTable:
    """``K`` laws stacked for :func:`evaluate_flat`; ``evaluate(p)`` tries them in order.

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
        self._shape = (d,)
        self.n_laws = len(parts)
        st = _Stacked(parts, d)
        self.region_base = st.region_base
        if landing is None:
            landing_a, landing_b = np.zeros((0, d)), np.zeros(0)
        else:
            landing_a = np.ascontiguousarray(landing[0], dtype=float)
            landing_b = np.ascontiguousarray(landing[1], dtype=float)
        if domain is None:
            dom = (np.full(d, -np.inf), np.full(d, np.inf))
        else:
            dom = (np.asarray(domain[0], dtype=float), np.asarray(domain[1], dtype=float))
        pinned = np.zeros((len(parts), d), dtype=np.bool_)
        for k, part in enumerate(parts):
            pinned[k, np.asarray(part.pinned, dtype=np.int64)] = True
        hull_ptr = np.cumsum([0] + [p.hull_b.size for p in parts]).astype(np.int64)
        hull_a = np.vstack([np.asarray(p.hull_a, dtype=float).reshape(-1, d) for p in parts])
        hull_b = np.concatenate([np.asarray(p.hull_b, dtype=float) for p in parts])
        lo = np.array([p.lower for p in parts], dtype=float)
        hi = np.array([p.upper for p in parts], dtype=float)
        # the order evaluate_flat reads them in (see its docstring): F opens with the
        # tolerance, J with the offsets of both buffers
        floats = [
            *(landing_a, landing_b, dom[0], dom[1], lo, hi, 0.5 * (lo + hi), hull_a, hull_b),
            *st.floats(),
        ]
        ints = [
            st.roots,
            np.array([p.clip for p in parts], dtype=np.int64),
            pinned.astype(np.int64),
            hull_ptr,
            *st.ints(),
        ]
        assert len(floats) == N_FLOAT_ARRAYS
        self._tol = float(tol)
        fbuf, fo = _pack(floats, np.float64, start=1)
        ibuf, io = _pack(ints, np.int64, start=N_FLOAT_OFFSETS + 3 * len(ints))
        self._F = np.concatenate([[self._tol], fbuf])
        self._I = np.concatenate([fo, io, ibuf])
        # what a caller that writes kernel_call in needs: the buffers and p's shape
        self.kernel_args = (self._F, self._I, self._shape)

    def kernel_call(self, p: np.ndarray) -> tuple[int, float, float]:
        """``(k, u, cost)`` of :func:`evaluate_flat`: the per-tick path. A float64 array of
        the right shape goes straight to the kernel (the checks of :meth:`evaluate` cost as
        much as the search); anything else through :meth:`evaluate`."""
        if type(p) is np.ndarray and p.dtype is _F64 and p.shape == self._shape:
            k, _, u, cost = evaluate_flat(p, self._F, self._I)
            return k, u, cost
        k, _, u, cost = self.evaluate(p)
        return k, u, cost

    def evaluate(self, p: np.ndarray) -> tuple[int, int, float, float]:
        """``(k, region, u, cost)``; ``region`` is local to law ``k``. ``p`` : (d,) floats."""
        p = np.asarray(p, dtype=np.float64)
        if p.shape != (self.n_params,):
            raise ValueError(f"expected a parameter of shape ({self.n_params},), got {p.shape}")
        k, r, u, cost = evaluate_flat(p, self._F, self._I)
        if k >= 0:
            r -= int(self.region_base[k])
        return int(k), int(r), float(u), float(cost)
