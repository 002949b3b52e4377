"""Robust min-max smooth pursuit (paper eq. 2) as one scenario-tree LP, built with CasADi.

For a scalar disturbance ``|v| <= v_max`` the closed-loop min-max problem is exact when written
over the tree of disturbance vertices: depth ``d`` has ``2^d`` nodes, each non-leaf node has its
own input (inputs may depend on past disturbances), every node satisfies the constraints, every
leaf lies in the robust invariant terminal set, and the cost is the worst path cost
(epigraph ``t >= path cost`` for every leaf). Parameter: the state ``x = [psi, psi_dot, e, e_dot]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.problems._builder import LPBuilder
from oculomotor.control.problems._invariant import (
    PursuitConstraints,
    TerminalSet,
    pursuit_constraints,
    robust_invariant_set,
)
from oculomotor.control.problems._lp import (
    LPSolverFactory,
    OnlineLP,
    ParametricLP,
    SolveStatus,
    reset_solvers,
)
from oculomotor.control.tuning import PursuitTuning
from oculomotor.models.plant import TrackingModel


@dataclass(frozen=True)
class PursuitProblem:
    """Everything that defines the pursuit law of one axis."""

    model: TrackingModel
    tuning: PursuitTuning
    constraints: PursuitConstraints
    terminal: TerminalSet
    lp: ParametricLP

    @property
    def u_index(self) -> int:
        """Index of the root input ``u_0`` in the LP's decision vector."""
        return self.lp.labels["u"].start


def build_pursuit(model: TrackingModel, tuning: PursuitTuning) -> PursuitProblem:
    cons = pursuit_constraints(model, tuning.window_rad, tuning.max_accel_rad_s2)
    terminal = robust_invariant_set(
        model, cons, tuning.v_max_rad_s2, np.array(tuning.lqr_q), tuning.lqr_r
    )
    N = tuning.horizon
    A = ca.DM(model.A)
    B = ca.DM(model.B)
    E = ca.DM(model.E)
    vmax = tuning.v_max_rad_s2
    b = LPBuilder(f"pursuit_N{N}", 4)
    u = b.var("u", 2**N - 1, lb=-model.axis.input_bound, ub=model.axis.input_bound)
    t = b.var("t", 1)
    x0 = b.p

    def state_rows(x: ca.SX) -> None:
        for i in range(cons.C.shape[0]):
            if cons.D[i] == 0.0:
                b.le(ca.mtimes(ca.DM(cons.C[i : i + 1]), x), cons.c[i])

    def input_rows(x: ca.SX, ui: ca.SX) -> None:
        for i in range(cons.C.shape[0]):
            if cons.D[i] != 0.0 and np.any(cons.C[i] != 0.0):
                b.le(ca.mtimes(ca.DM(cons.C[i : i + 1]), x) + cons.D[i] * ui, cons.c[i])

    state_rows(x0)  # x_k in X (paper: s.t. x_k in X)
    # Path costs accumulate down the tree; each node holds (state, cost so far).
    level: list[tuple[ca.SX, ca.SX]] = [(x0, ca.SX(0))]
    Hs, hs = terminal.polytope.H, terminal.polytope.h
    for d in range(N):
        nxt: list[tuple[ca.SX, ca.SX]] = []
        for k, (x, cost) in enumerate(level):
            ui = u[2**d - 1 + k]
            input_rows(x, ui)
            cu = b.norm_epigraph([ui], [tuning.r], tuning.norm)
            for v in (-vmax, vmax):
                xn = ca.mtimes(A, x) + B * ui + E * v
                state_rows(xn)
                cx = b.norm_epigraph([xn[i] for i in range(4)], list(tuning.q), tuning.norm)
                nxt.append((xn, cost + cu + cx))
        level = nxt
    for x, cost in level:
        for i in range(Hs.shape[0]):
            b.le(ca.mtimes(ca.DM(Hs[i : i + 1]), x), hs[i])
        b.row(t[0] - cost, 0.0, np.inf)
    lp = b.build(t[0])
    return PursuitProblem(model=model, tuning=tuning, constraints=cons, terminal=terminal, lp=lp)


class OnlinePursuitLaw:
    """The pursuit LP solved online (by ``solver``'s kind: HiGHS by default,
    :class:`~oculomotor.control.problems.DaqpLP` for the fast online backend). ``p = x`` : (4,).
    """

    n_params = 4

    def __init__(self, problem: PursuitProblem, *, solver: LPSolverFactory = OnlineLP):
        self.problem = problem
        self._solver = solver(problem.lp)
        self._iu = problem.u_index

    def reset(self) -> None:
        """Forget the solver's warm start, if it keeps one (a run starts afresh)."""
        reset_solvers([self._solver])

    @property
    def solvers(self) -> tuple[object, ...]:
        """The LP solvers this law calls (the bench times their share of a call)."""
        return (self._solver,)

    def __call__(self, p: np.ndarray) -> tuple[float, LawInfo]:
        sol = self._solver.solve(p)
        N = self.problem.tuning.horizon
        if sol.status is SolveStatus.OPTIMAL:
            return float(sol.z[self._iu]), LawInfo(LawStatus.OPTIMAL, N, sol.cost)
        status = LawStatus.INFEASIBLE if sol.status is SolveStatus.INFEASIBLE else LawStatus.FAILED
        return 0.0, LawInfo(status, N, np.inf)
