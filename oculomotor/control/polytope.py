"""Half-space polytopes ``{x : H x <= h}`` and the few operations the controllers need."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.optimize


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
