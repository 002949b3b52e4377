"""Geometric exploration of the critical regions of a reduced mp-QP (see
:mod:`oculomotor.control.mpqp` for the method; everything here is in the unit-box parameter
``theta``)."""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from oculomotor.control.mpqp._reduce import Law, Reduced
from oculomotor.control.polytope import (
    Counter,
    ccw,
    chebyshev,
    clip,
    hull,
    irredundant,
    normalise,
    null_basis,
    restrict,
    rows_cutting,
    vertices,
)

# Tolerances, in units of the unit-box parameter (a box side is 2).
R_REGION = 1e-8  # regions whose inscribed ball is smaller are treated as lower dimensional
R_PIECE = 1e-7  # facet pieces smaller than this (in the facet plane) are not explored
TOUCH = 1e-7  # a region touches a facet plane when it reaches it to within this
CUT = 1e-7  # a region row cuts a facet piece when it is violated there by more than this
GAP = 1e-7  # a gap thinner than this between a facet and the region beyond is tolerated
CELLS = 2.0 ** -np.arange(0, 14)  # sides of the grids of the point location
MAX_DEPTH = 64  # a piece split this many times without being resolved is left unresolved
HOLD = 1e-7  # a region "holds" a point it excludes by at most this (when none holds it exactly)
STEPS = (1e-5, 1e-6, 1e-5, 1e-7, 1e-6, 1e-8, 1e-5, 1e-7)  # step lengths across a facet
LATERAL = (0.0, 0.0, 0.5, 0.0, 0.5, 0.0, 0.9, 0.9)  # lateral jitter, fraction of the radius


@dataclass
class Facet:
    """Facet ``row`` of a region: plane ``theta = origin + Q y``; ``{G y <= g}`` is the facet."""

    row: int
    origin: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    g: np.ndarray
    centre: np.ndarray
    radius: float
    V: np.ndarray | None = None  # (k, n-1) its vertices in y, when known


@dataclass
class CReg:
    """A critical region in theta: ``{A theta <= b}`` (unit rows, irredundant), its law."""

    A: np.ndarray
    b: np.ndarray
    on_domain: np.ndarray  # (m,) bool: row is a domain row (not explored across)
    law: Law
    centre: np.ndarray
    radius: float
    source: np.ndarray  # (m,) reduced row of each row (m + j: multiplier of K[j]; -1: domain)
    lo: np.ndarray  # (d,), (d,): a box holding the region
    hi: np.ndarray
    facets: list[Facet] = field(default_factory=list)
    V: np.ndarray | None = None  # (k, d) its vertices (Qhull's, checked), when known


@dataclass
class Piece:
    """Part ``{G y <= g}`` of facet ``facet`` of region ``region`` not yet known covered."""

    region: int
    facet: int
    G: np.ndarray
    g: np.ndarray
    centre: np.ndarray
    radius: float
    depth: int = 0
    V: np.ndarray | None = None  # (k, n-1) its vertices, when known


class Explorer:
    def __init__(
        self,
        red: Reduced,
        tol: float,
        progress: Callable[[int, int], None] | None,
        seed: int = 0,
    ):
        self.red = red
        self.tol = tol
        self.progress = progress
        self.rng = np.random.default_rng(seed)
        self.counter = Counter()
        self.events: dict[str, int] = {
            "primal_degenerate": 0,
            "weakly_active": 0,
            "lower_dimensional": 0,
            "solver_failures": 0,
            "non_facet_to_facet": 0,
            "retries": 0,
            "unresolved_pieces": 0,
            "gaps_within_tolerance": 0,
            "found_by_sampling": 0,
            "candidates_deferred": 0,
            "predicted_neighbours": 0,
            "touching_regions": 0,
        }
        self.regions: list[CReg] = []
        self.keys: dict[tuple[int, ...], int] = {}
        self.dead: set[tuple[int, ...]] = set()  # active sets without a full-dimensional region
        self._hash = np.random.default_rng(12345).uniform(0.5, 1.5, red.d)
        self.queue: deque[Piece] = deque()
        # point location: bounding boxes, then the stacked rows of the regions
        self._lo = np.zeros((red.d, 64))  # (d, regions): one row per coordinate
        self._hi = np.zeros((red.d, 64))
        self._start = np.zeros(64, dtype=np.int64)
        self._len = np.zeros(64, dtype=np.int64)
        self._A = np.zeros((1024, red.d))
        self._b = np.zeros(1024)
        self._n = 0
        self._cells: list[dict[tuple[int, ...], list[int]]] = [{} for _ in CELLS]
        self._big: list[int] = []

    # ------------------------------------------------------------------ point location
    def _append(self, reg: CReg) -> None:
        k = len(self.regions) - 1
        m = reg.A.shape[0]
        if k >= self._lo.shape[1]:
            self._lo = np.hstack([self._lo, np.zeros_like(self._lo)])
            self._hi = np.hstack([self._hi, np.zeros_like(self._hi)])
            self._start = np.concatenate([self._start, np.zeros_like(self._start)])
            self._len = np.concatenate([self._len, np.zeros_like(self._len)])
        while self._n + m > self._A.shape[0]:
            self._A = np.vstack([self._A, np.zeros_like(self._A)])
            self._b = np.concatenate([self._b, np.zeros_like(self._b)])
        self._lo[:, k] = reg.lo
        self._hi[:, k] = reg.hi
        self._A[self._n : self._n + m] = reg.A
        self._b[self._n : self._n + m] = reg.b
        self._start[k] = self._n
        self._len[k] = m
        self._n += m
        # a grid whose cells are at least as wide as the (widened) box: it meets at most 2^d
        # of them; unbounded boxes go to a list
        w = float(np.max(reg.hi - reg.lo)) + 2e-6
        if not np.isfinite(w) or w > CELLS[0]:
            self._big.append(k)
            return
        level = int(np.flatnonzero(w <= CELLS)[-1])
        h = CELLS[level]
        c_lo = np.floor((reg.lo + 1.0 - 1e-6) / h).astype(int)
        c_hi = np.floor((reg.hi + 1.0 + 1e-6) / h).astype(int)
        cells = self._cells[level]
        for key in itertools.product(*[range(a, b + 1) for a, b in zip(c_lo, c_hi, strict=True)]):
            cells.setdefault(key, []).append(k)

    def locate(self, x: np.ndarray, tol: float) -> list[int]:
        """Regions containing ``x`` to within ``tol`` (at most 1e-6), deepest first: the
        regions of its grid cells and the unbounded ones, their bounding boxes, their rows."""
        keys = np.floor((x + 1.0) / CELLS[:, None]).astype(int).tolist()
        found: list[int] = list(self._big)
        for cells, key in zip(self._cells, keys, strict=True):
            if cells:
                got = cells.get(tuple(key))
                if got is not None:
                    found.extend(got)
        if not found:
            return []
        cand = np.array(found, dtype=np.int64)
        inside = np.all(self._lo[:, cand] <= (x + tol)[:, None], axis=0) & np.all(
            self._hi[:, cand] >= (x - tol)[:, None], axis=0
        )
        cand = cand[inside]
        if cand.size == 0:
            return []
        lens = self._len[cand]
        offs = np.zeros(cand.size, dtype=np.int64)
        np.cumsum(lens[:-1], out=offs[1:])
        rows = np.repeat(self._start[cand] - offs, lens) + np.arange(int(lens.sum()))
        worst = np.maximum.reduceat(self._A[rows] @ x - self._b[rows], offs)
        ok = worst <= tol
        hits, worst = cand[ok], worst[ok]
        return [int(i) for i in hits[np.argsort(worst, kind="stable")]]

    # ------------------------------------------------------------------ regions
    def _candidates(self, theta: np.ndarray, w: np.ndarray) -> Iterator[tuple[int, ...]]:
        """Active sets to try at ``theta`` given the optimiser ``w``: linearly independent
        subsets of the tight rows carrying nonnegative multipliers."""
        red = self.red
        ub = red.b + red.S @ theta
        slack = ub - red.A @ w
        grad = red.H @ w + red.c + red.Cp @ theta
        gscale = 1.0 + float(np.max(np.abs(grad), initial=0.0))
        seen: set[tuple[int, ...]] = set()
        for tol_act in (1e-10, 1e-8, 1e-6):
            J = np.flatnonzero(slack <= tol_act * (1.0 + np.abs(ub)))
            if J.size == 0:
                K: tuple[int, ...] = ()
                if K not in seen:
                    seen.add(K)
                    yield K
                continue
            AJ = red.A[J]
            lam, _ = scipy.optimize.nnls(AJ.T, -grad)
            K = tuple(int(j) for j in J[lam > 1e-11 * gscale])
            if len(K) < J.size:
                rank = np.linalg.matrix_rank(AJ, tol=1e-9)
                self.events["primal_degenerate" if rank < J.size else "weakly_active"] += 1
            if K not in seen:
                seen.add(K)
                yield K
            # tight rows with a zero multiplier may belong to the region beyond: add the
            # independent ones, tightest first
            ext = self._extend(K, J[np.argsort(slack[J])])
            if ext not in seen:
                seen.add(ext)
                yield ext
            # other vertices of {lambda >= 0 : A_J' lambda = -grad}: random LP objectives
            for _ in range(2):
                nj = J.size
                cost = np.concatenate([self.rng.uniform(0.1, 1.0, nj), 1e3 * np.ones(2 * red.nw)])
                Aeq = np.hstack([AJ.T, np.eye(red.nw), -np.eye(red.nw)])
                res = self.counter.lp(cost, None, None, [(0, None)] * (nj + 2 * red.nw), Aeq, -grad)
                if res.status != 0:
                    continue
                K = tuple(int(j) for j in J[res.x[:nj] > 1e-11 * gscale])
                if K not in seen:
                    seen.add(K)
                    yield K

    def _extend(self, K: tuple[int, ...], rows: np.ndarray) -> tuple[int, ...]:
        """``K`` plus the rows of ``rows`` (in order) that keep it linearly independent."""
        A = self.red.A
        basis = list(K)
        for j in rows:
            if j in basis or len(basis) >= self.red.nw:
                continue
            M = A[[*basis, int(j)]]
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] > 1e-9 * s[0]:
                basis.append(int(j))
        return tuple(sorted(basis))

    def _rows(
        self, law: Law, theta: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | str | None:
        """The candidate rows of the region of ``law``: unit rows, constant rows, rows implied
        by the unit box and duplicates dropped; ``(A, b, origin)`` (origin -1: domain row), or
        None when the region is empty, or "excludes" when it excludes ``theta`` (if given) by
        more than ``HOLD``."""
        coef, rhs, origin, ok = self.red.region_rows(law)
        if not ok:
            return None
        A, b, kept, ok = normalise(coef, rhs, zero_tol=0.0)
        if not ok:
            return None
        if theta is not None and A.shape[0] and float(np.max(A @ theta - b)) > HOLD:
            return "excludes"
        origin = origin[kept]
        # rows implied by the unit box
        box_red = (np.abs(A).sum(axis=1) <= b - 1e-12) & (origin >= 0)
        A, b, origin = A[~box_red], b[~box_red], origin[~box_red]
        if A.shape[0] == 0:
            return A, b, origin
        # duplicates: keep the tightest; it is a domain row if a domain row ties with it.
        # Rows are grouped by a random projection of their rounded coefficients, checked.
        R = np.round(A, 9)
        _, inv = np.unique(R @ self._hash[: A.shape[1]], return_inverse=True)
        inv = inv.ravel()
        order = np.lexsort((b, inv))  # by group, tightest first
        first = np.ones(order.size, dtype=bool)
        first[1:] = inv[order[1:]] != inv[order[:-1]]
        sel = order[first]  # the tightest row of each group, groups in order
        if not np.array_equal(R, R[sel][inv]):  # a collision: group exactly
            _, inv = np.unique(R, axis=0, return_inverse=True)
            inv = inv.ravel()
            order = np.lexsort((b, inv))
            first = np.ones(order.size, dtype=bool)
            first[1:] = inv[order[1:]] != inv[order[:-1]]
            sel = order[first]
        ties = (origin < 0) & (b <= b[sel][inv] + 1e-9)
        dom = np.bincount(inv[ties], minlength=sel.size) > 0
        idx = np.argsort(sel)
        sel = sel[idx]
        return A[sel], b[sel], np.where(dom[idx], -1, origin[sel])

    def _build(
        self,
        law: Law,
        rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        hint: np.ndarray | None = None,
    ) -> CReg | None:
        """The region of ``law`` (None if lower dimensional); ``hint``: a point in or near it."""
        if rows is None:
            got = self._rows(law)
            if not isinstance(got, tuple):
                return None
            rows = got
        A, b, origin = rows
        centre, radius = chebyshev(A, b, self.counter, hint=hint)
        if centre is None or radius < R_REGION:
            self.events["lower_dimensional"] += 1
            return None
        d = A.shape[1]
        hv = hull(A, b, centre) if d >= 2 else None
        if hv is None:
            keep = irredundant(A, b, centre, self.counter)
            V = None
        else:
            keep, V = hv
        A, b, origin = A[keep], b[keep], origin[keep]
        if V is None:  # a box from unchecked vertices, generously widened, else the domain's
            Vb = vertices(A, b, centre)
            pad = 1e-6
        else:
            Vb, pad = V, 1e-7
        if Vb is None or Vb.shape[0] == 0:
            lo, hi = np.full(d, -np.inf), np.full(d, np.inf)
        else:
            lo, hi = Vb.min(axis=0) - pad, Vb.max(axis=0) + pad
        reg = CReg(A, b, origin < 0, law, centre, radius, origin, lo, hi, V=V)
        slack = None if V is None else b[:, None] - A @ V.T  # (m, k)
        for i in range(A.shape[0]):
            if reg.on_domain[i]:
                continue
            facet = self._facet(A, b, i, V, slack)
            if facet is not None:
                reg.facets.append(facet)
        return reg

    def _facet(
        self,
        A: np.ndarray,
        b: np.ndarray,
        i: int,
        V: np.ndarray | None,
        slack: np.ndarray | None,
    ) -> Facet | None:
        """Facet ``i`` of the region ``A x <= b`` (vertices ``V`` with their ``slack``
        ``(m, k)``, if known) in its own coordinates, or None if it is too thin to cross."""
        d = A.shape[1]
        others = np.arange(A.shape[0]) != i
        Q = null_basis(A[i])
        o = b[i] * A[i]
        G, g, ok = restrict(A[others], b[others], o, Q)
        if not ok:
            return None
        # centre and radius from the facet's vertices (their mean is in its relative
        # interior; the ball there is a lower bound of the Chebyshev ball); an LP when
        # that ball is too small to tell
        Vy = None
        yc, rho = None, -np.inf
        if V is not None and slack is not None:
            Vi = V[slack[i] <= 1e-9]
            if Vi.shape[0] >= d:
                Vy = (Vi - o) @ Q
                yc = Vy.mean(axis=0)
                rho = float(np.min(g - G @ yc, initial=1.0))
        if yc is None or rho < R_PIECE:
            yc, rho = chebyshev(G, g, self.counter)
            Vy = None
        if yc is None or rho < R_PIECE:
            return None
        return Facet(i, o, Q, G, g, yc, min(rho, 1.0), Vy)

    def _add(self, reg: CReg) -> int:
        rid = len(self.regions)
        self.regions.append(reg)
        self.keys[reg.law.K] = rid
        self._append(reg)
        for k, f in enumerate(reg.facets):
            self.queue.append(Piece(rid, k, f.G, f.g, f.centre, f.radius, 0, f.V))
        if self.progress is not None:
            self.progress(len(self.regions), len(self.queue))
        return rid

    def region_at(self, theta: np.ndarray, classify: bool = True) -> tuple[str, int | None]:
        """Critical region with ``theta`` in its closure: ("ok", id), ("infeasible", None) or
        ("failed", None); without ``classify``, ("unknown", None) when the QP solver fails
        (infeasible or not: the caller tells). New regions met on the way are kept (they are
        all valid)."""
        status, w = self.red.solve_point(theta, self.counter, classify)
        if status != "optimal":
            if status == "failed":
                self.events["solver_failures"] += 1
            return status, None
        rid = self._from_solution(theta, w)
        if rid is None:
            # A QP solver cannot resolve the regularisation of an LP with a tiny eps: try the
            # least-norm LP optimiser, which is the regularised one for eps small enough.
            ok, w2 = self.red.solve_point_least_norm(theta, self.counter)
            if ok:
                rid = self._from_solution(theta, w2)
        if rid is None:
            self.events["retries"] += 1
            return "failed", None
        return "ok", rid

    def _try(self, K: tuple[int, ...], theta: np.ndarray) -> tuple[int | None, float]:
        """The region of active set ``K`` (known, or built and kept) and by how much it
        excludes ``theta``; ``(None, inf)`` when it has no full-dimensional region or clearly
        does not hold ``theta``."""
        if K in self.keys:
            rid = self.keys[K]
        elif K in self.dead:
            return None, np.inf
        else:
            law = self.red.law(K)
            # a region that does not hold theta cannot be the answer here: leave it to the
            # exploration (it may be lower dimensional, which costs an LP to tell)
            rows = None if law is None else self._rows(law, theta)
            if isinstance(rows, str):
                self.events["candidates_deferred"] += 1
                return None, np.inf
            if law is None or rows is None:
                self.dead.add(K)
                return None, np.inf
            reg = self._build(law, rows, theta)
            if reg is None:
                self.dead.add(K)
                return None, np.inf
            rid = self._add(reg)
        r = self.regions[rid]
        return rid, float(np.max(r.A @ theta - r.b))

    def _from_solution(self, theta: np.ndarray, w: np.ndarray) -> int | None:
        best: tuple[float, int | None] = (np.inf, None)
        for K in self._candidates(theta, w):
            rid, viol = self._try(K, theta)
            if rid is None:
                continue
            if viol <= 1e-10:
                return rid
            best = min(best, (viol, rid), key=lambda t: t[0])
        if best[1] is not None and best[0] <= HOLD:
            return best[1]
        return None

    def _across(self, reg: CReg, row: int, xc: np.ndarray, x: np.ndarray) -> int | str | None:
        """The region beyond facet ``row`` of ``reg`` (``xc`` on the facet, ``x`` just across)
        if it is a neighbour the active-set change of that row predicts, and holds ``x``:
        saves a QP solve. A vanishing multiplier: its row leaves; a primal row reaching its
        bound: it joins, and if the active rows cannot take it as they are, the row that the
        dual ratio test at ``xc`` designates leaves (the pivot of the simplex method). When no
        row can leave (the dual ray is unbounded), the parameters beyond are infeasible:
        returns "infeasible" (a hint, which the caller confirms by an LP)."""
        src = int(reg.source[row])
        if src < 0:
            return None
        red = self.red
        law = reg.law
        K = law.K
        cands: list[tuple[int, ...]] = []
        if src >= red.m:
            cands.append(tuple(k for j, k in enumerate(K) if j != src - red.m))
        elif not K:
            cands.append((src,))
        else:
            AK = red.A[list(K)]
            a = red.A[src]
            alpha = np.linalg.solve(AK @ AK.T, AK @ a)  # A_K' alpha = a, least squares
            if len(K) < red.nw and np.linalg.norm(AK.T @ alpha - a) > 1e-9:
                cands.append(tuple(sorted((*K, src))))
            lam = law.Lam[:, : red.d] @ xc + law.Lam[:, red.d]
            pos = np.flatnonzero(alpha > 1e-9)
            ratio = np.maximum(lam[pos], 0.0) / alpha[pos]
            for j in pos[np.argsort(ratio, kind="stable")][:3]:
                cands.append(tuple(sorted((*(k for i, k in enumerate(K) if i != j), src))))
            if not cands:
                return "infeasible"
        for K2 in cands:
            rid, viol = self._try(K2, x)
            if rid is not None and viol <= 1e-10:
                self.events["predicted_neighbours"] += 1
                return rid
        return None

    # ------------------------------------------------------------------ facets
    def _touch(
        self, piece: Piece, f: Facet, rid: int, y: np.ndarray | None = None
    ) -> list[Piece] | None:
        """What is left of ``piece`` once region ``rid`` is taken away (None: no progress);
        ``y``: a point of the piece near which the region was found."""
        reg = self.regions[rid]
        G2, g2, ok = restrict(reg.A, reg.b, f.origin, f.Q, tol=TOUCH, unit=False)
        if not ok:
            return None
        cut = rows_cutting(piece.G, piece.g, piece.centre, G2, g2, self.counter, CUT, piece.V)
        if cut.size == 0:
            return []
        nrm = np.linalg.norm(G2[cut], axis=1)
        G2, g2 = G2[cut] / nrm[:, None], g2[cut] / nrm
        need = min(R_PIECE, 0.25 * piece.radius)
        # the ball at y in the overlap, if wide enough, settles it without the LP
        rho = -np.inf
        if y is not None:
            rho = min(float(np.min(piece.g - piece.G @ y)), float(np.min(g2 - G2 @ y)))
        if rho < need:
            _, rho = chebyshev(
                np.vstack([piece.G, G2]), np.concatenate([piece.g, g2]), self.counter
            )
        # progress when the region covers a ball of the piece: R_PIECE wide, or a quarter of
        # the piece's own ball for pieces barely wider than R_PIECE (which could not
        # otherwise be split; their parts narrower than R_PIECE are dropped). Splits are
        # limited in depth: a piece still left after MAX_DEPTH of them is unresolved.
        if rho < need or piece.depth >= MAX_DEPTH:
            return None
        self.events["non_facet_to_facet"] += 1
        # in a plane, the parts are clipped polygons: their vertices give centres and radii
        # (an LP only when that radius is too small to tell), as for the facets
        poly = None
        if piece.G.shape[1] == 2:
            V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
            poly = None if V is None or V.shape[0] < 3 else ccw(V)
        out = []
        G, g = piece.G, piece.g
        for k in range(G2.shape[0]):
            Gk = np.vstack([G, -G2[k]])
            gk = np.concatenate([g, [-g2[k]]])
            yk, rk, Vk = None, -np.inf, None
            if poly is not None:
                Vk = clip(poly, -G2[k], -g2[k])
                if Vk.shape[0] >= 3:
                    yk = Vk.mean(axis=0)
                    rk = float(np.min(gk - Gk @ yk))
                poly = clip(poly, G2[k], g2[k])
            if yk is None or rk < R_PIECE:
                yk, rk = chebyshev(Gk, gk, self.counter)
            if yk is not None and rk >= R_PIECE:
                Vk = Vk if Vk is not None and Vk.shape[0] >= 3 else None
                out.append(
                    Piece(piece.region, piece.facet, Gk, gk, yk, min(rk, 1.0), piece.depth + 1, Vk)
                )
            G = np.vstack([G, G2[k]])
            g = np.concatenate([g, [g2[k]]])
        return out

    def _gap(self, piece: Piece, f: Facet, n: np.ndarray, rid: int) -> tuple[np.ndarray, float]:
        """Where the region ``rid`` (beyond the facet) leaves the widest gap over the piece:
        a point ``y`` of the piece and the gap's thickness along ``n`` there."""
        reg = self.regions[rid]
        V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
        pts = [piece.centre] if V is None else [piece.centre, *list(V)]
        dots = reg.A @ n

        def thickness(y: np.ndarray) -> float:
            gap = reg.A @ (f.origin + f.Q @ y) - reg.b
            bad = gap > 0.0
            if np.any(bad & (dots >= -1e-12)):
                return np.inf
            return float(np.max(gap[bad] / -dots[bad], initial=0.0))

        aims = [piece.centre] + [
            v + frac * (piece.centre - v) for v in pts[1:] for frac in (0.05, 0.3)
        ]
        th = np.array([thickness(y) for y in aims])
        k = int(np.argmax(th))
        return aims[k], float(th[k])

    def _process(self, piece: Piece) -> None:
        reg = self.regions[piece.region]
        f = reg.facets[piece.facet]
        n = reg.A[f.row]
        plan: list[tuple[np.ndarray | None, float, float]] = [
            (None, st, lat) for st, lat in zip(STEPS, LATERAL, strict=True)
        ]
        aims = 0
        met: list[int] = []  # regions found beyond that made no progress
        while plan:
            y, step, lat = plan.pop(0)
            y = self._jitter(piece, lat) if y is None else y
            xc = f.origin + f.Q @ y
            x = xc + step * n
            if not self.red.in_domain(x):
                if self._leaves_domain(xc, n):
                    return  # the piece lies on the boundary of the domain
                continue
            hits = [h for h in self.locate(x, 1e-10) if h != piece.region]
            rid: int | None = hits[0] if hits else None
            guess = None if rid is not None else self._across(reg, f.row, xc, x)
            if isinstance(guess, int):
                rid = guess
            if rid is None:
                hinted = guess == "infeasible"
                status = "unknown"
                if not hinted:
                    status, rid = self.region_at(x, classify=False)
                if status == "unknown":
                    # infeasible, or a solver failure: how far does feasibility reach across?
                    tmax = self.red.max_step(xc, n, self.counter)
                    if tmax <= 1e-9:
                        return  # the piece lies on the boundary of the feasible set
                    if tmax < step:  # x is infeasible: step less far
                        plan.insert(0, (y, tmax / 2.0, 0.0))
                        continue
                    if hinted:  # x is feasible after all: solve there
                        status, rid = self.region_at(x, classify=False)
                    if status == "unknown":
                        self.events["solver_failures"] += 1
                        continue
                if rid is None or rid == piece.region:
                    continue
            rest = self._touch(piece, f, rid, y)
            if rest is not None:
                self.queue.extend(rest)
                return
            if rid not in met:
                met.append(rid)
            # no progress: aim at the widest gap the region found leaves over the piece
            ya, th = self._gap(piece, f, n, rid)
            if th <= GAP:
                self.events["gaps_within_tolerance"] += 1
                return
            if aims < 4:
                aims += 1
                plan.insert(0, (ya, min(STEPS[0], th / 2.0), 0.0))
                if not np.isfinite(th):
                    plan.insert(1, (ya, STEPS[3], 0.0))
        self._last_resort(piece, f, met)

    def _jitter(self, piece: Piece, lat: float) -> np.ndarray:
        """The piece's centre moved a random ``lat`` share of its radius or less, in a random
        direction (none when ``lat`` is 0)."""
        y = piece.centre
        if lat > 0.0 and y.size:
            u = self.rng.normal(size=y.size)
            y = y + lat * piece.radius * self.rng.uniform() * u / np.linalg.norm(u)
        return y

    def _leaves_domain(self, xc: np.ndarray, n: np.ndarray) -> bool:
        """Whether ``xc`` lies on a face of the domain that the direction ``n`` leaves by."""
        red = self.red
        return bool(np.any((red.P @ n > 1e-9) & (red.P @ xc >= red.q - 1e-9)))

    def _last_resort(self, piece: Piece, f: Facet, met: list[int]) -> None:
        """The known regions that touch ``piece`` itself, other than those ``met`` (a region
        thinner than every step may lie between it and the regions met)."""
        V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
        probes = [piece.centre] + (
            [] if V is None else [v + t * (piece.centre - v) for v in V for t in (0.05, 0.3)]
        )
        near: list[int] = []
        for yp in probes:
            for h in self.locate(f.origin + f.Q @ yp, TOUCH):
                if h != piece.region and h not in met and h not in near:
                    near.append(h)
        for rid in near:
            rest = self._touch(piece, f, rid)
            if rest is not None:
                self.events["touching_regions"] += 1
                self.queue.extend(rest)
                return
        self.events["unresolved_pieces"] += 1

    # ------------------------------------------------------------------ driver
    def seed(self, theta: np.ndarray) -> bool:
        for k in range(10):
            x = theta if k == 0 else theta + 1e-4 * self.rng.uniform(-1, 1, theta.size)
            if not self.red.in_domain(x):
                continue
            status, rid = self.region_at(x)
            if rid is not None:
                return True
            if status == "infeasible":
                return False
        return False

    def run(self, max_regions: int | None = None) -> None:
        while self.queue:
            if max_regions is not None and len(self.regions) >= max_regions:
                break
            self._process(self.queue.popleft())
            if self.progress is not None and len(self.queue) % 200 == 0:
                self.progress(len(self.regions), len(self.queue))

    def sample_check(self, n: int) -> int:
        """Sample ``n`` parameters; explore from every feasible one that no region holds.
        Returns how many such parameters were found."""
        found = 0
        d = self.red.d
        for x in self.rng.uniform(-1.0, 1.0, (n, d)):
            if not self.red.in_domain(x) or self.locate(x, 1e-9):
                continue
            status, _ = self.region_at(x)
            if status == "infeasible":
                continue
            found += 1
            self.events["found_by_sampling"] += 1
            self.run()
        return found
