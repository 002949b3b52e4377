"""Geometric exploration of the critical regions of a reduced mp-QP (see
:mod:`oculomotor.control.mpqp` for the method; everything here is in the unit-box parameter
``theta``)."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from oculomotor.control.mpqp_geometry import (
    Counter,
    chebyshev,
    irredundant,
    normalise,
    null_basis,
    restrict,
    rows_cutting,
    vertices,
)
from oculomotor.control.mpqp_reduce import Law, Reduced

# Tolerances, in units of the unit-box parameter (a box side is 2).
R_REGION = 1e-8  # regions whose inscribed ball is smaller are treated as lower dimensional
R_PIECE = 1e-7  # facet pieces smaller than this (in the facet plane) are not explored
TOUCH = 1e-7  # a region touches a facet plane when it reaches it to within this
CUT = 1e-7  # a region row cuts a facet piece when it is violated there by more than this
GAP = 1e-7  # a gap thinner than this between a facet and the region beyond is tolerated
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


@dataclass
class CReg:
    """A critical region in theta: ``{A theta <= b}`` (unit rows, irredundant), its law."""

    A: np.ndarray
    b: np.ndarray
    on_domain: np.ndarray  # (m,) bool: row is a domain row (not explored across)
    law: Law
    centre: np.ndarray
    radius: float
    facets: list[Facet] = field(default_factory=list)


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
        }
        self.regions: list[CReg] = []
        self.keys: dict[tuple[int, ...], int] = {}
        self.queue: deque[Piece] = deque()
        d = red.d
        self._A = np.zeros((64, d))
        self._b = np.zeros(64)
        self._n = 0
        self._starts: list[int] = []

    # ------------------------------------------------------------------ point location
    def _append(self, reg: CReg) -> None:
        m = reg.A.shape[0]
        while self._n + m > self._A.shape[0]:
            self._A = np.vstack([self._A, np.zeros_like(self._A)])
            self._b = np.concatenate([self._b, np.zeros_like(self._b)])
        self._A[self._n : self._n + m] = reg.A
        self._b[self._n : self._n + m] = reg.b
        self._starts.append(self._n)
        self._n += m

    def locate(self, x: np.ndarray, tol: float) -> list[int]:
        """Regions containing ``x`` to within ``tol``, deepest first."""
        if not self._starts:
            return []
        viol = self._A[: self._n] @ x - self._b[: self._n]
        worst = np.maximum.reduceat(viol, np.array(self._starts))
        hits = np.flatnonzero(worst <= tol)
        return [int(i) for i in hits[np.argsort(worst[hits])]]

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

    def _build(self, law: Law) -> CReg | None:
        red = self.red
        coef, rhs, origin, ok = red.region_rows(law)
        if not ok:
            return None
        A, b, kept, ok = normalise(coef, rhs, zero_tol=0.0)
        origin = origin[kept]
        # rows implied by the unit box
        box_red = (np.abs(A).sum(axis=1) <= b - 1e-12) & (origin >= 0)
        A, b, origin = A[~box_red], b[~box_red], origin[~box_red]
        # duplicates: keep the tightest; it is a domain row if a domain row ties with it
        groups: dict[bytes, list[int]] = {}
        for i in range(A.shape[0]):
            groups.setdefault(np.round(A[i], 9).tobytes(), []).append(i)
        sel = []
        dom = []
        for idx in groups.values():
            ii = np.array(idx)
            k = int(ii[np.argmin(b[ii])])
            sel.append(k)
            dom.append(bool(np.any((origin[ii] < 0) & (b[ii] <= b[k] + 1e-9))))
        order = np.argsort(sel)
        sel_a = np.array(sel, dtype=int)[order]
        A, b = A[sel_a], b[sel_a]
        origin = np.where(np.array(dom)[order], -1, origin[sel_a])
        centre, radius = chebyshev(A, b, self.counter)
        if centre is None or radius < R_REGION:
            self.events["lower_dimensional"] += 1
            return None
        keep = irredundant(A, b, centre, self.counter)
        A, b, origin = A[keep], b[keep], origin[keep]
        reg = CReg(A, b, origin < 0, law, centre, radius)
        for i in range(A.shape[0]):
            if reg.on_domain[i]:
                continue
            others = np.arange(A.shape[0]) != i
            Q = null_basis(A[i])
            o = b[i] * A[i]
            G, g, ok = restrict(A[others], b[others], o, Q)
            if not ok:
                continue
            yc, rho = chebyshev(G, g, self.counter)
            if yc is None or rho < R_PIECE:
                continue
            reg.facets.append(Facet(i, o, Q, G, g, yc, rho))
        return reg

    def _add(self, reg: CReg) -> int:
        rid = len(self.regions)
        self.regions.append(reg)
        self.keys[reg.law.K] = rid
        self._append(reg)
        for k, f in enumerate(reg.facets):
            self.queue.append(Piece(rid, k, f.G, f.g, f.centre, f.radius))
        if self.progress is not None:
            self.progress(len(self.regions), len(self.queue))
        return rid

    def region_at(self, theta: np.ndarray) -> tuple[str, int | None]:
        """Critical region with ``theta`` in its closure: ("ok", id), ("infeasible", None) or
        ("failed", None). New regions met on the way are kept (they are all valid)."""
        status, w = self.red.solve_point(theta, self.counter)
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

    def _from_solution(self, theta: np.ndarray, w: np.ndarray) -> int | None:
        best: tuple[float, int | None] = (np.inf, None)
        for K in self._candidates(theta, w):
            if K in self.keys:
                rid = self.keys[K]
            else:
                law = self.red.law(K)
                reg = None if law is None else self._build(law)
                if reg is None:
                    continue
                rid = self._add(reg)
            r = self.regions[rid]
            viol = float(np.max(r.A @ theta - r.b))
            if viol <= 1e-10:
                return rid
            best = min(best, (viol, rid), key=lambda t: t[0])
        if best[1] is not None and best[0] <= 1e-7:
            return best[1]
        return None

    # ------------------------------------------------------------------ facets
    def _touch(self, piece: Piece, f: Facet, rid: int) -> list[Piece] | None:
        """What is left of ``piece`` once region ``rid`` is taken away (None: no progress)."""
        reg = self.regions[rid]
        G2, g2, ok = restrict(reg.A, reg.b, f.origin, f.Q, tol=TOUCH, unit=False)
        if not ok:
            return None
        cut = rows_cutting(piece.G, piece.g, piece.centre, G2, g2, self.counter, CUT)
        if cut.size == 0:
            return []
        nrm = np.linalg.norm(G2[cut], axis=1)
        G2, g2 = G2[cut] / nrm[:, None], g2[cut] / nrm
        _, rho = chebyshev(np.vstack([piece.G, G2]), np.concatenate([piece.g, g2]), self.counter)
        if rho < R_PIECE:
            return None
        self.events["non_facet_to_facet"] += 1
        out = []
        G, g = piece.G, piece.g
        for k in range(G2.shape[0]):
            Gk = np.vstack([G, -G2[k]])
            gk = np.concatenate([g, [-g2[k]]])
            yk, rk = chebyshev(Gk, gk, self.counter)
            if yk is not None and rk >= R_PIECE:
                out.append(Piece(piece.region, piece.facet, Gk, gk, yk, rk, piece.depth + 1))
            G = np.vstack([G, G2[k]])
            g = np.concatenate([g, [g2[k]]])
        return out

    def _gap(self, piece: Piece, f: Facet, n: np.ndarray, rid: int) -> tuple[np.ndarray, float]:
        """Where the region ``rid`` (beyond the facet) leaves the widest gap over the piece:
        a point ``y`` of the piece and the gap's thickness along ``n`` there."""
        reg = self.regions[rid]
        V = vertices(piece.G, piece.g, piece.centre)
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
        while plan:
            y, step, lat = plan.pop(0)
            if y is None:
                y = piece.centre
                if lat > 0.0 and y.size:
                    u = self.rng.normal(size=y.size)
                    y = y + lat * piece.radius * self.rng.uniform() * u / np.linalg.norm(u)
            xc = f.origin + f.Q @ y
            x = xc + step * n
            if not self.red.in_domain(x):
                red = self.red
                if np.any((red.P @ n > 1e-9) & (red.P @ xc >= red.q - 1e-9)):
                    return  # the piece lies on the boundary of the domain
                continue
            hits = [h for h in self.locate(x, 1e-10) if h != piece.region]
            rid: int | None = hits[0] if hits else None
            if rid is None:
                status, rid = self.region_at(x)
                if status == "infeasible":
                    tmax = self.red.max_step(xc, n, self.counter)
                    if tmax <= 1e-9:
                        return  # the piece lies on the boundary of the feasible set
                    plan.insert(0, (y, tmax / 2.0, 0.0))
                    continue
                if rid is None or rid == piece.region:
                    continue
            rest = self._touch(piece, f, rid)
            if rest is not None:
                self.queue.extend(rest)
                return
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
