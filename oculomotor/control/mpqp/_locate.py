"""Point location among the critical regions found so far, while the exploration of
:mod:`._explore` grows them: which known regions hold a parameter. Each region's bounding box
goes into one of a ladder of grids (the finest whose cells are as wide as the box), its rows
into one stacked array; a query reads its cell in every grid, filters by the boxes, then
tests the rows of the few regions left in one vectorised product. Kept apart from the
exploration because it is an index, with no say in what is explored."""

from __future__ import annotations

import itertools

import numpy as np

from oculomotor.control.mpqp._regions import CReg

CELLS = 2.0 ** -np.arange(0, 14)  # sides of the grids of the point location


class RegionIndex:
    """The regions added so far (numbered in order of :meth:`add`), for :meth:`locate`."""

    def __init__(self, d: int):
        self._count = 0
        self._lo = np.zeros((d, 64))  # (d, regions): one row per coordinate
        self._hi = np.zeros((d, 64))
        self._start = np.zeros(64, dtype=np.int64)
        self._len = np.zeros(64, dtype=np.int64)
        self._A = np.zeros((1024, d))
        self._b = np.zeros(1024)
        self._n = 0
        self._cells: list[dict[tuple[int, ...], list[int]]] = [{} for _ in CELLS]
        self._big: list[int] = []

    def add(self, reg: CReg) -> None:
        """Index ``reg`` as the next region."""
        k = self._count
        self._count += 1
        m = reg.A.shape[0]
        self._grow(k, m)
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

    def _grow(self, k: int, m: int) -> None:
        """Double the arrays until region ``k`` and ``m`` more rows fit."""
        if k >= self._lo.shape[1]:
            self._lo = np.hstack([self._lo, np.zeros_like(self._lo)])
            self._hi = np.hstack([self._hi, np.zeros_like(self._hi)])
            self._start = np.concatenate([self._start, np.zeros_like(self._start)])
            self._len = np.concatenate([self._len, np.zeros_like(self._len)])
        while self._n + m > self._A.shape[0]:
            self._A = np.vstack([self._A, np.zeros_like(self._A)])
            self._b = np.concatenate([self._b, np.zeros_like(self._b)])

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
