"""The problems: every CasADi formulation of the controllers, and their online laws.

The robust min-max smooth pursuit over a scenario tree (with its robust invariant terminal
set), the minimum-time saccade LPs and their fallback, the LP assembly they share
(:class:`LPBuilder`, :class:`ParametricLP`: the matrices of ``min c(p)'z s.t. A z <= b(p)``),
the online laws that solve those LPs at every call (HiGHS through CasADi, or DAQP with
its matrices set up once, :class:`DaqpLP`), and the dense QP the mp-QP solver solves
pointwise (:class:`DenseQP`). This is the only place under :mod:`oculomotor.control` that
imports CasADi; the layers above get matrices and solvers from here, never CasADi objects.

May import: numpy, scipy, casadi, :mod:`oculomotor.models`, :mod:`oculomotor.errors` and the
control-level modules :mod:`~oculomotor.control.law`, :mod:`~oculomotor.control.tuning` and
:mod:`~oculomotor.control.polytope`. Nothing from the solver, explicit or planner layers.
"""

from oculomotor.control.problems._builder import (
    LPBuilder,
)
from oculomotor.control.problems._daqp import (
    DaqpLP,
    daqp_available,
)
from oculomotor.control.problems._invariant import (
    PursuitConstraints,
    TerminalSet,
    dlqr,
    pursuit_constraints,
    robust_invariant_set,
)
from oculomotor.control.problems._lp import (
    LPMatrices,
    LPSolution,
    LPSolver,
    LPSolverFactory,
    OnlineLP,
    ParametricLP,
    SolveStatus,
)
from oculomotor.control.problems._pursuit import (
    OnlinePursuitLaw,
    PursuitProblem,
    build_pursuit,
)
from oculomotor.control.problems._qp import (
    DenseQP,
)
from oculomotor.control.problems._saccade import (
    OnlineMinTimeSaccadeLaw,
    SaccadeProblems,
    build_saccades,
    check_landing_inside_pursuit,
    landing_set,
    saccade_domain,
)

__all__ = [
    "DaqpLP",
    "DenseQP",
    "LPBuilder",
    "LPMatrices",
    "LPSolution",
    "LPSolver",
    "LPSolverFactory",
    "OnlineLP",
    "OnlineMinTimeSaccadeLaw",
    "OnlinePursuitLaw",
    "ParametricLP",
    "PursuitConstraints",
    "PursuitProblem",
    "SaccadeProblems",
    "SolveStatus",
    "TerminalSet",
    "build_pursuit",
    "build_saccades",
    "check_landing_inside_pursuit",
    "daqp_available",
    "dlqr",
    "landing_set",
    "pursuit_constraints",
    "robust_invariant_set",
    "saccade_domain",
]
