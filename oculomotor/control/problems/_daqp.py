"""The parametric LPs solved online by DAQP, a dual active-set solver, set up once per LP.

Why DAQP: measured side by side on the bench's recorded inputs of the default tuning (issue
24), HiGHS through CasADi's conic interface costs ~0.5-1 ms a call, most of it CasADi's and
HiGHS's per-call set-up; DAQP on the same LPs answers in ~15-25 us with the same optimal cost
(within 1e-6) and the same feasibility. Its workspace holds the matrices: per call only the
row bounds change, ``lbg - Gp p - g0 <= Gz z <= ubg - Gp p - g0``, written into arrays
allocated once. Each solve starts from the empty active set (no warm start from the last
call): a law is a function of its parameter alone, so a run replayed is bit-identical.

The LP is solved as the QP ``min c'z + eps/2 |z|^2`` (``eps = 1e-6``, see :data:`QP_EPS`;
DAQP's LP mode agrees as well but carries state between calls), with ``primal_tol = 1e-9``
(the default 1e-6 lets rows be violated by more than the explicit laws' agreement tolerance).
The data come from :meth:`ParametricLP.matrices`, the one CasADi formulation.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from oculomotor.control.problems._lp import LPSolution, ParametricLP, SolveStatus

log = logging.getLogger(__name__)

PRIMAL_TOL = 1e-9
# The Hessian eps * I: a strictly convex QP, whose solve has no state between calls (the LP
# mode's proximal iterations start from the last answer, and a replayed run then differs in
# the last bit); its optimum is within eps/2 |z|^2 of the LP's (the explicit laws' own eps).
QP_EPS = 1e-6
# DAQP's constraint sense flag for an equality row (lower bound == upper bound).
_SENSE_EQUALITY = 5
# DAQP's exit flag for a primal infeasible problem (other negative flags are failures).
_EXIT_INFEASIBLE = -1


def daqp_available() -> bool:
    """Whether the ``daqp`` package is installed (``pip install -e '.[bench]'``)."""
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


class DaqpLP:
    """The LP of ``lp`` solved by DAQP at each call; the same :meth:`solve` contract as
    :class:`~oculomotor.control.problems.OnlineLP` (a status, never an exception).

    Rows that depend on the parameter only are checked before the solve (as OnlineLP does),
    and left out of DAQP's rows (a zero row is degenerate for an active-set method).
    """

    def __init__(self, lp: ParametricLP, *, tol: float = 1e-7, primal_tol: float = PRIMAL_TOL):
        import daqp

        self.lp = lp
        self.tol = tol
        M = lp.matrices()
        rows = np.any(M.Gz != 0.0, axis=1)
        self._pr_G = M.Gp[~rows]
        self._pr_g0 = M.g0[~rows]
        self._pr_lb = M.lbg[~rows]
        self._pr_ub = M.ubg[~rows]
        self._c = M.c
        self._d = M.d
        self._Gp = np.ascontiguousarray(M.Gp[rows])
        nz = lp.nz
        # the row bounds less the constant part (infinite bounds stay infinite, which DAQP
        # takes for no bound); the parameter's part is subtracted per call
        self._lb = M.lbg[rows] - M.g0[rows]
        self._ub = M.ubg[rows] - M.g0[rows]
        # DAQP's bounds: the nz simple bounds first, then the rows (filled in per call)
        self._bl = np.concatenate([M.lbx, self._lb])
        self._bu = np.concatenate([M.ubx, self._ub])
        self._row_l = self._bl[nz:]
        self._row_u = self._bu[nz:]
        sense = np.zeros(nz + int(rows.sum()), dtype=np.intc)
        sense[:nz][M.lbx == M.ubx] = _SENSE_EQUALITY
        sense[nz:][M.lbg[rows] == M.ubg[rows]] = _SENSE_EQUALITY
        self._sense = sense
        self._model: Any = daqp.Model()
        flag, _ = self._model.setup(
            QP_EPS * np.eye(nz),
            np.ascontiguousarray(M.c, dtype=float),
            np.ascontiguousarray(M.Gz[rows], dtype=float),
            self._bu,
            self._bl,
            sense,
        )
        if flag < 0:
            raise RuntimeError(f"{lp.name}: DAQP set-up failed with exit flag {flag}")
        self._model.settings = {"primal_tol": primal_tol}
        self._nan = np.full(nz, np.nan)

    def param_rows_ok(self, p: np.ndarray) -> bool:
        val = self._pr_G @ p + self._pr_g0
        return bool(np.all(val >= self._pr_lb - self.tol) and np.all(val <= self._pr_ub + self.tol))

    def solve(self, p: np.ndarray) -> LPSolution:
        p = np.asarray(p, dtype=float).ravel()
        if not self.param_rows_ok(p):
            return LPSolution(SolveStatus.INFEASIBLE, self._nan.copy(), np.inf, "param-rows")
        shift = self._Gp @ p
        np.subtract(self._lb, shift, out=self._row_l)
        np.subtract(self._ub, shift, out=self._row_u)
        # the sense flags passed again: each solve starts from the empty active set, so the
        # answer is a function of p alone (a law is pure: the same run twice is the same run)
        self._model.update(bupper=self._bu, blower=self._bl, sense=self._sense)
        z, _, flag, _ = self._model.solve()
        if flag > 0:
            z = np.asarray(z, dtype=float)
            return LPSolution(SolveStatus.OPTIMAL, z, float(self._c @ z + self._d @ p), "optimal")
        if flag == _EXIT_INFEASIBLE:
            return LPSolution(SolveStatus.INFEASIBLE, self._nan.copy(), np.inf, "infeasible")
        log.debug("%s: DAQP exit flag %d", self.lp.name, flag)
        return LPSolution(SolveStatus.FAILED, self._nan.copy(), np.inf, f"daqp exit flag {flag}")
