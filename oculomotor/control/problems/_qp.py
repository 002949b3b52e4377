"""A dense convex QP solved pointwise: qpOASES through CasADi's conic interface.

The mp-QP solver (:mod:`oculomotor.control.mpqp`) solves small dense QPs at single parameters
(to start its exploration, and to classify points); the solver is CasADi's, so it is built
here, where every CasADi object of :mod:`oculomotor.control` is built, and the solver's layer
only calls it with arrays.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

QPOASES_OPTS: dict[str, Any] = {"printLevel": "none", "error_on_fail": False}


class DenseQP:
    """``min 1/2 w'H w + g'w  s.t.  a w <= uba`` with ``H`` (n, n) and ``a`` (m, n) dense.

    Built once for its shape, then called with the matrices (qpOASES, no warm start).
    """

    def __init__(self, name: str, n: int, m: int) -> None:
        self._solver = ca.conic(
            name,
            "qpoases",
            {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity.dense(m, n)},
            QPOASES_OPTS,
        )

    def solve(
        self, H: np.ndarray, g: np.ndarray, a: np.ndarray, uba: np.ndarray
    ) -> np.ndarray | None:
        """The optimiser (n,), or None when qpOASES fails or reports no success."""
        try:
            res = self._solver(h=H, g=g, a=a, lba=-np.inf, uba=uba)
            ok = bool(self._solver.stats().get("success", False))
        except RuntimeError:
            ok = False
        return np.asarray(res["x"]).ravel() if ok else None
