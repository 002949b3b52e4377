"""HiGHS called directly (highspy), warm: the reference ``oculomotor bench`` checks every
solver against, and the peer a user who knows HiGHS would write.

The LP's matrices (from :meth:`~oculomotor.control.problems.ParametricLP.matrices`, the one
CasADi formulation) are passed to one ``Highs`` instance once; per call only the row bounds
``lbg - Gp p - g0 <= Gz z <= ubg - Gp p - g0`` change, and HiGHS starts from the last call's
basis (presolve off, so the basis carries over). Same ``solve(p) -> LPSolution`` contract as
:class:`~oculomotor.control.problems.OnlineLP`, so the online laws run on it unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from oculomotor.control.problems import LPSolution, ParametricLP, SolveStatus


class HighsLP:
    """One LP of ``lp`` held by a warm ``highspy.Highs``. Rows that depend on the parameter
    only are checked before the solve (as OnlineLP does)."""

    def __init__(self, lp: ParametricLP, *, tol: float = 1e-7):
        import highspy

        self.lp = lp
        self.tol = tol
        M = lp.matrices()
        rows = np.any(M.Gz != 0.0, axis=1)
        self._pr_G, self._pr_g0 = M.Gp[~rows], M.g0[~rows]
        self._pr_lb, self._pr_ub = M.lbg[~rows], M.ubg[~rows]
        self._Gp = np.ascontiguousarray(M.Gp[rows])
        self._lb = M.lbg[rows] - M.g0[rows]
        self._ub = M.ubg[rows] - M.g0[rows]
        self._c, self._d = M.c, M.d
        self._index = np.arange(int(rows.sum()), dtype=np.int32)
        h: Any = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")
        inf = highspy.kHighsInf
        h.addVars(lp.nz, np.nan_to_num(M.lbx, neginf=-inf), np.nan_to_num(M.ubx, posinf=inf))
        h.changeColsCost(lp.nz, np.arange(lp.nz, dtype=np.int32), M.c)
        A = M.Gz[rows]
        for i in range(A.shape[0]):
            nz_idx = np.flatnonzero(A[i]).astype(np.int32)
            h.addRow(-inf, inf, nz_idx.size, nz_idx, A[i, nz_idx])
        self._h = h
        self._inf = inf
        self._optimal = highspy.HighsModelStatus.kOptimal
        self._infeasible = (
            highspy.HighsModelStatus.kInfeasible,
            highspy.HighsModelStatus.kUnboundedOrInfeasible,
        )

    def solve(self, p: np.ndarray) -> LPSolution:
        p = np.asarray(p, dtype=float).ravel()
        nz = self.lp.nz
        val = self._pr_G @ p + self._pr_g0
        if not (np.all(val >= self._pr_lb - self.tol) and np.all(val <= self._pr_ub + self.tol)):
            return LPSolution(SolveStatus.INFEASIBLE, np.full(nz, np.nan), np.inf, "param-rows")
        shift = self._Gp @ p
        lo = np.nan_to_num(self._lb - shift, neginf=-self._inf)
        hi = np.nan_to_num(self._ub - shift, posinf=self._inf)
        self._h.changeRowsBounds(self._index.size, self._index, lo, hi)
        self._h.run()
        status = self._h.getModelStatus()
        if status == self._optimal:
            z = np.asarray(self._h.getSolution().col_value, dtype=float)
            return LPSolution(SolveStatus.OPTIMAL, z, float(self._c @ z + self._d @ p), "optimal")
        kind = SolveStatus.INFEASIBLE if status in self._infeasible else SolveStatus.FAILED
        return LPSolution(kind, np.full(nz, np.nan), np.inf, str(status))
