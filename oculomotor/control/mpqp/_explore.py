"""Geometric exploration of the critical regions of a reduced mp-QP (see
:mod:`oculomotor.control.mpqp` for the method; everything here is in the unit-box parameter
``theta``).

This module holds the exploration itself: the regions found, the queue of facet pieces not
yet known covered, and the steps across them. Its parts are elsewhere: the construction of a
region from a law (:mod:`._regions`), the active sets to try (:mod:`._activesets`), the
geometry of a piece (:mod:`._pieces`) and the point location among the regions found
(:mod:`._locate`)."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from oculomotor.control.mpqp._activesets import candidate_sets, predicted_sets
from oculomotor.control.mpqp._locate import RegionIndex
from oculomotor.control.mpqp._pieces import jitter, leaves_domain, probes, subtract, widest_gap
from oculomotor.control.mpqp._reduce import Reduced
from oculomotor.control.mpqp._regions import (
    GAP,
    HOLD,
    TOUCH,
    CReg,
    Facet,
    Piece,
    build_region,
    region_rows,
)
from oculomotor.control.polytope import Counter

__all__ = ["CReg", "Explorer", "Facet", "Piece"]

STEPS = (1e-5, 1e-6, 1e-5, 1e-7, 1e-6, 1e-8, 1e-5, 1e-7)  # step lengths across a facet
LATERAL = (0.0, 0.0, 0.5, 0.0, 0.5, 0.0, 0.9, 0.9)  # lateral jitter, fraction of the radius


class Explorer:
    """The regions of ``red`` found so far (``regions``, ``keys``: active set -> region), the
    facet pieces left to explore (``queue``) and what happened on the way (``events``); grown
    by :meth:`seed`, :meth:`run` and :meth:`sample_check`. ``seed`` seeds the random draws
    (the jitter, the LP objectives of the active sets), so an exploration is repeatable."""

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
        self._index = RegionIndex(red.d)

    def locate(self, x: np.ndarray, tol: float) -> list[int]:
        """Regions containing ``x`` to within ``tol`` (at most 1e-6), deepest first."""
        return self._index.locate(x, tol)

    # ------------------------------------------------------------------ regions
    def _add(self, reg: CReg) -> int:
        """Keep ``reg`` as the next region and queue its facets."""
        rid = len(self.regions)
        self.regions.append(reg)
        self.keys[reg.law.K] = rid
        self._index.add(reg)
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
            rows = None if law is None else region_rows(self.red, law, self._hash, theta)
            if isinstance(rows, str):
                self.events["candidates_deferred"] += 1
                return None, np.inf
            if law is None or rows is None:
                self.dead.add(K)
                return None, np.inf
            reg = build_region(law, rows, theta, self.counter, self.events)
            if reg is None:
                self.dead.add(K)
                return None, np.inf
            rid = self._add(reg)
        r = self.regions[rid]
        return rid, float(np.max(r.A @ theta - r.b))

    def _from_solution(self, theta: np.ndarray, w: np.ndarray) -> int | None:
        """The region of the optimiser ``w`` at ``theta``: the first candidate active set
        whose region holds ``theta``, else the one excluding it least (by ``HOLD`` at most)."""
        best: tuple[float, int | None] = (np.inf, None)
        for K in candidate_sets(self.red, theta, w, self.rng, self.counter, self.events):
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
        if it is a neighbour the active-set change of that row predicts (see
        :func:`predicted_sets`), and holds ``x``: saves a QP solve. "infeasible" when no row
        can leave (a hint, which the caller confirms by an LP)."""
        src = int(reg.source[row])
        if src < 0:
            return None
        cands = predicted_sets(self.red, reg.law, src, xc)
        if isinstance(cands, str):
            return cands
        for K2 in cands:
            rid, viol = self._try(K2, x)
            if rid is not None and viol <= 1e-10:
                self.events["predicted_neighbours"] += 1
                return rid
        return None

    # ------------------------------------------------------------------ facets
    def _process(self, piece: Piece) -> None:
        """Resolve ``piece``: step across it (the plan of steps and jitters, then aims at the
        widest gap), find the region beyond and queue what it leaves of the piece; or find
        that the piece lies on the boundary of the domain or of the feasible set."""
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
            y = jitter(piece, lat, self.rng) if y is None else y
            xc = f.origin + f.Q @ y
            x = xc + step * n
            if not self.red.in_domain(x):
                if leaves_domain(self.red, xc, n):
                    return  # the piece lies on the boundary of the domain
                continue
            rid = self._beyond(piece, reg, f.row, xc, x, step, y, plan)
            if isinstance(rid, str):
                return  # "boundary": the piece lies on the boundary of the feasible set
            if rid is None:
                continue
            rest = subtract(piece, f, self.regions[rid], self.counter, self.events, y)
            if rest is not None:
                self.queue.extend(rest)
                return
            if rid not in met:
                met.append(rid)
            # no progress: aim at the widest gap the region found leaves over the piece
            ya, th = widest_gap(piece, f, n, self.regions[rid])
            if th <= GAP:
                self.events["gaps_within_tolerance"] += 1
                return
            if aims < 4:
                aims += 1
                plan.insert(0, (ya, min(STEPS[0], th / 2.0), 0.0))
                if not np.isfinite(th):
                    plan.insert(1, (ya, STEPS[3], 0.0))
        self._last_resort(piece, f, met)

    def _beyond(
        self,
        piece: Piece,
        reg: CReg,
        row: int,
        xc: np.ndarray,
        x: np.ndarray,
        step: float,
        y: np.ndarray,
        plan: list[tuple[np.ndarray | None, float, float]],
    ) -> int | str | None:
        """The region holding ``x``, ``step`` across facet ``row`` of ``reg`` from ``xc`` (point
        ``y`` of ``piece``): a known one, else the predicted neighbour, else the one a QP
        solve finds. "boundary" when the piece lies on the boundary of the feasible set; None
        when nothing usable is there (a shorter step from ``y`` is put first in ``plan`` when
        ``x`` is infeasible but feasibility reaches across)."""
        hits = [h for h in self.locate(x, 1e-10) if h != piece.region]
        rid: int | None = hits[0] if hits else None
        guess = None if rid is not None else self._across(reg, row, xc, x)
        if isinstance(guess, int):
            rid = guess
        if rid is None:
            hinted = guess == "infeasible"
            status = "unknown"
            if not hinted:
                status, rid = self.region_at(x, classify=False)
            if status == "unknown":
                # infeasible, or a solver failure: how far does feasibility reach across?
                tmax = self.red.max_step(xc, reg.A[row], self.counter)
                if tmax <= 1e-9:
                    return "boundary"  # the piece lies on the boundary of the feasible set
                if tmax < step:  # x is infeasible: step less far
                    plan.insert(0, (y, tmax / 2.0, 0.0))
                    return None
                if hinted:  # x is feasible after all: solve there
                    status, rid = self.region_at(x, classify=False)
                if status == "unknown":
                    self.events["solver_failures"] += 1
                    return None
            if rid is None or rid == piece.region:
                return None
        return rid

    def _last_resort(self, piece: Piece, f: Facet, met: list[int]) -> None:
        """The known regions that touch ``piece`` itself, other than those ``met`` (a region
        thinner than every step may lie between it and the regions met)."""
        near: list[int] = []
        for yp in probes(piece):
            for h in self.locate(f.origin + f.Q @ yp, TOUCH):
                if h != piece.region and h not in met and h not in near:
                    near.append(h)
        for rid in near:
            rest = subtract(piece, f, self.regions[rid], self.counter, self.events)
            if rest is not None:
                self.events["touching_regions"] += 1
                self.queue.extend(rest)
                return
        self.events["unresolved_pieces"] += 1

    # ------------------------------------------------------------------ driver
    def seed(self, theta: np.ndarray) -> bool:
        """Find the region at ``theta`` (or at one of 9 points jittered about it) and queue its
        facets; False when none is found or ``theta`` is infeasible."""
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
        """Resolve queued pieces until none is left or ``max_regions`` regions are found."""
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
