"""The parametric LPs solved online by DAQP, a dual active-set solver, set up once per LP.

Why DAQP: measured side by side on the bench's recorded inputs of the default tuning (issue
24), HiGHS through CasADi's conic interface costs ~0.5-1 ms a call, most of it CasADi's and
HiGHS's per-call set-up; DAQP on the same LPs answers with the same optimal cost (within 1e-6)
and the same feasibility. Its workspace holds the matrices: per call only the row bounds
change, ``lbg - Gp p - g0 <= Gz z <= ubg - Gp p - g0``, written into arrays allocated once,
from one product with the parameter (the parameter-only rows' check included).

Each solve starts from the last optimal solve's active set (a control loop's next LP is
nearly the last one: 1-5 iterations instead of ~50 from the empty set, the pursuit LP's
solve ~6 us instead of ~70 us). :meth:`DaqpLP.reset` forgets it, and every run starts with
:func:`~oculomotor.control.law.reset_laws`, so a run replayed is bit-identical whatever was
solved before it in the process. ``warm=False`` solves each call from the empty active set
(the answer a function of the parameter alone: the explicit laws' backstop in holes).

The LP is solved as the QP ``min c'z + eps/2 |z|^2`` (``eps = 1e-6``, see :data:`QP_EPS`;
DAQP's LP mode agrees as well, but its proximal iterations carry the last answer, which no
reset forgets), with ``primal_tol = 1e-9``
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
# The Hessian eps * I: a strictly convex QP, whose only state between calls is the active set
# it starts from (the LP mode's proximal iterations start from the last answer, and a replayed
# run then differs in the last bit); its optimum is within eps/2 |z|^2 of the LP's (the
# explicit laws' own eps).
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
    and left out of DAQP's rows (a zero row is degenerate for an active-set method). With
    ``warm`` (the default) each solve starts from the last optimal one's active set;
    :meth:`reset` (every run starts with it) forgets it. Without, every solve starts from the
    empty active set and the answer is a function of ``p`` alone.
    """

    def __init__(
        self,
        lp: ParametricLP,
        *,
        tol: float = 1e-7,
        primal_tol: float = PRIMAL_TOL,
        warm: bool = True,
    ):
        import daqp

        self.lp = lp
        self.tol = tol
        self.warm = warm
        M = lp.matrices()
        rows = np.any(M.Gz != 0.0, axis=1)
        nz, m = lp.nz, int(rows.sum())
        self._c = M.c
        self._d = M.d
        self._m = m
        # one product per call: DAQP's rows first, then the parameter-only rows as ``G p <= b``
        # both ways (one comparison checks them: a NaN fails it)
        pr = ~rows
        self._G = np.ascontiguousarray(np.vstack([M.Gp[rows], M.Gp[pr], -M.Gp[pr]]))
        self._pr_b = np.concatenate([M.ubg[pr] - M.g0[pr] + tol, -(M.lbg[pr] - M.g0[pr] - tol)])
        self._has_pr = bool(np.any(pr))
        # the row bounds less the constant part (infinite bounds stay infinite, which DAQP
        # takes for no bound); the parameter's part is subtracted per call
        self._lb = M.lbg[rows] - M.g0[rows]
        self._ub = M.ubg[rows] - M.g0[rows]
        # DAQP's bounds: the nz simple bounds first, then the rows (filled in per call)
        self._bl = np.concatenate([M.lbx, self._lb])
        self._bu = np.concatenate([M.ubx, self._ub])
        self._row_l = self._bl[nz:]
        self._row_u = self._bu[nz:]
        sense = np.zeros(nz + m, dtype=np.intc)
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
        self._cold = True  # the next solve starts from the empty active set

    def reset(self) -> None:
        """Forget the last active set: the next solve starts from the empty one (a run
        replayed is then bit-identical, whatever was solved before it)."""
        self._cold = True

    def param_rows_ok(self, p: np.ndarray) -> bool:
        val = self._G.dot(np.asarray(p, dtype=float).ravel())[self._m :]
        return bool((val <= self._pr_b).all())

    def solve(self, p: np.ndarray) -> LPSolution:
        p = np.asarray(p, dtype=float).ravel()
        v = self._G.dot(p)
        if self._has_pr:
            if not (v[self._m :] <= self._pr_b).all():
                return LPSolution(SolveStatus.INFEASIBLE, self._nan.copy(), np.inf, "param-rows")
            v = v[: self._m]
        np.subtract(self._lb, v, out=self._row_l)
        np.subtract(self._ub, v, out=self._row_u)
        model = self._model
        if self._cold or not self.warm:
            # the sense flags passed again: the solve starts from the empty active set
            model.update(bupper=self._bu, blower=self._bl, sense=self._sense)
        else:  # from the last optimal active set (DAQP keeps it when no sense is given)
            model.update(bupper=self._bu, blower=self._bl)
        z, _, flag, _ = model.solve()
        # only an optimal answer is a start worth keeping
        self._cold = flag <= 0
        if flag > 0:
            cost = float(self._c.dot(z)) + float(self._d.dot(p))
            return LPSolution(SolveStatus.OPTIMAL, z, cost, "optimal")
        if flag == _EXIT_INFEASIBLE:
            return LPSolution(SolveStatus.INFEASIBLE, self._nan.copy(), np.inf, "infeasible")
        log.debug("%s: DAQP exit flag %d", self.lp.name, flag)
        return LPSolution(SolveStatus.FAILED, self._nan.copy(), np.inf, f"daqp exit flag {flag}")
