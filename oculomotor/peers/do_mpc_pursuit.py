"""The pursuit problem as do-mpc's robust multi-stage MPC: the peer a user would otherwise pick.

:class:`DoMpcPursuit` builds, from a :class:`~oculomotor.control.problems.PursuitProblem`, the
controller a do-mpc user would write for the same problem, and steps it with the same interface
as :class:`~oculomotor.control.problems.OnlinePursuitLaw` (``law(x) -> (u, info)``).

* Model: ``do_mpc.model.Model('discrete')`` with states ``psi, psi_dot, e, e_dot``, input ``u``
  and the target acceleration ``v`` as an uncertain parameter; ``x+ = A x + B u + E v``.
* Scenario tree: ``set_uncertainty_values(v=[-v_max, v_max])`` with ``n_robust = horizon``, so
  the tree branches at every stage: the same ``2^N``-leaf vertex tree, with one input per node
  (closed-loop, ``open_loop = False``), as our LP.
* Constraints: input bounds ``|u| <= input_bound`` (tightened by pure input rows of
  ``C x + D u <= c``); axis-aligned state rows (the window ``|e| <= w``, the rate limit) as
  state bounds, which do-mpc applies to ``x_1 .. x_N`` of every scenario (terminal bounds
  included); other state rows as nonlinear constraints on the successor
  ``C (A x_k + B u_k + E v) <= c``; mixed rows (the servo's rate-step limit) as nonlinear
  constraints ``C x_k + D u_k <= c`` at ``k = 0 .. N-1`` of every node.
* Terminal set: do-mpc has only box terminal bounds and evaluates ``set_nl_cons`` at
  ``(x_k, u_k, v)`` for ``k = 0 .. N-1``, never at ``x_N``. The polytope ``H x_N <= h`` is
  therefore written on the successor of the last stage, per branch,
  ``H (A x_{N-1} + B u_{N-1} + E v) <= h``, and switched on only at ``k = N-1`` by a
  time-varying parameter ``terminal`` (1 at stage ``N-1``, 0 elsewhere, where the row reads
  ``-1 <= 0``). Every leaf lies in the terminal set exactly as in our LP.

What differs from our formulation (``oculomotor.control.problems._pursuit``):

* Cost. Our LP minimises the worst path cost of weighted 1-norms (an epigraph over the leaves).
  do-mpc sums smooth stage terms over the scenarios, each stage weighted ``1/n_scenarios``
  (the mean over the tree, not the worst path), and IPOPT needs a smooth objective: we use the
  quadratic analogue with the same weights, ``sum_k q . x_{k+1}^2 + r u_k^2`` along each path
  (``lterm = q . x_k^2 + r u^2``, plus ``q . x_N^2`` on the successor at the last stage, where
  the ``terminal`` switch is on; ``mterm`` is left at zero because do-mpc 5.1 evaluates it at
  the wrong scenarios when the last stage branches, do-mpc issue #477). No input-move penalty
  (``set_rterm(u=0)``). The optimal inputs therefore differ from ours; the constraints, the
  tree and the terminal set are the same. The reported cost is that mean quadratic cost
  (do-mpc's objective without its constant ``x_0`` term).
* Initial state. do-mpc never bounds ``x_0`` (our LP is infeasible when ``x_0`` leaves the
  window); the mixed rows do apply at ``x_0``.
* Solver. IPOPT (interior point, MUMPS), warm-started from the previous solution by
  ``make_step``; constraints hold to IPOPT's tolerances (about 1e-8), not to a simplex vertex.
  do-mpc appends every step to ``mpc.data`` (``np.append``, quadratic in the number of steps),
  so the history is cleared every :attr:`DoMpcPursuit.history_limit` calls.
"""

from __future__ import annotations

import warnings
from typing import Any

import casadi as ca
import numpy as np

from oculomotor.control.law import LawInfo, LawStatus
from oculomotor.control.problems import PursuitProblem
from oculomotor.models.plant import TrackingModel

try:
    with warnings.catch_warnings():
        # do-mpc warns at import about optional features (ONNX, opcua, PyTorch) it lacks.
        warnings.filterwarnings("ignore", category=UserWarning, module=r"do_mpc(\.|$)")
        import do_mpc
except ImportError as exc:
    raise ImportError(
        "oculomotor.peers.do_mpc_pursuit needs do-mpc, the optional peer of `oculomotor bench`; "
        "install it with: pip install -e '.[bench]'"
    ) from exc

__all__ = ["DoMpcPursuit"]

STATE_NAMES = ("psi", "psi_dot", "e", "e_dot")
_QUIET = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0}


class DoMpcPursuit:
    """do-mpc robust multi-stage MPC of the same pursuit problem.

    ``law(x)`` with ``x = [psi, psi_dot, e, e_dot]`` : (4,) returns the first input and a
    :class:`~oculomotor.control.law.LawInfo` (``OPTIMAL`` when IPOPT succeeded, ``INFEASIBLE``
    when it detected infeasibility, ``FAILED`` otherwise or for a non-finite ``x``; then
    ``u = 0``). See the module doc for what differs from our LP. ``nlpsol_opts`` is merged into
    do-mpc's IPOPT options (e.g. ``{"ipopt.tol": 1e-10}``); output is silenced either way.
    """

    n_params = 4
    history_limit = 500

    def __init__(self, problem: PursuitProblem, *, nlpsol_opts: dict[str, Any] | None = None):
        self.problem = problem
        self.horizon = problem.tuning.horizon
        self._q = np.asarray(problem.tuning.q, dtype=float)
        with warnings.catch_warnings():
            # casadi >= 3.7 warns (FutureWarning) about numpy calls do-mpc's setup makes.
            warnings.filterwarnings("ignore", category=FutureWarning, module=r"casadi(\.|$)")
            self._mpc = self._build(problem, {**(nlpsol_opts or {}), **_QUIET})
        mpc = self._mpc
        self._objective = ca.Function("objective", [mpc.opt_x, mpc.opt_p], [mpc.nlp_obj])
        self._calls = 0

    @staticmethod
    def _build(problem: PursuitProblem, nlpsol_opts: dict[str, Any]) -> Any:
        m, tuning = problem.model, problem.tuning
        N = tuning.horizon
        vmax = tuning.v_max_rad_s2

        model = _discrete_model(m)
        # After setup, expressions must use the model's own symbols (model.x, model.u, ...).
        xs = [model.x[name] for name in STATE_NAMES]
        x = ca.vertcat(*xs)
        u = model.u["u"]
        terminal = model.tvp["terminal"]
        x_next = _successor(model, m)

        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = N
        mpc.settings.n_robust = N
        mpc.settings.open_loop = False
        mpc.settings.t_step = m.period_s
        mpc.settings.use_terminal_bounds = True  # x_N gets the state bounds too
        mpc.settings.store_full_solution = False
        mpc.settings.store_lagr_multiplier = False
        mpc.settings.store_solver_stats = []
        mpc.settings.nlpsol_opts.update(nlpsol_opts)

        q, r = tuning.q, tuning.r

        def state_cost(z: Any) -> Any:
            return sum(q[i] * z[i] ** 2 for i in range(4))

        # The x_N cost sits in the last stage's lterm (on the successor, per branch), not in
        # mterm: do-mpc 5.1 evaluates mterm at x_N of scenario s instead of its children when
        # the last stage branches (n_robust = N), so it would weigh half the leaves twice and
        # skip the others (do-mpc issue #477), which breaks the problem's +/- symmetry.
        lterm = state_cost(xs) + r * u**2 + terminal * state_cost(x_next)
        mpc.set_objective(mterm=ca.DM(0), lterm=lterm)
        mpc.set_rterm(u=0.0)

        _constrain(mpc, problem, (x, u, x_next, terminal))

        tvp = mpc.get_tvp_template()
        tvp["_tvp", :, "terminal"] = 0.0
        tvp["_tvp", N - 1, "terminal"] = 1.0
        mpc.set_tvp_fun(lambda t_now: tvp)
        mpc.set_uncertainty_values(v=np.array([-vmax, vmax]))
        mpc.setup()
        mpc.x0 = np.zeros(4)
        mpc.set_initial_guess()
        return mpc

    def __call__(self, x: np.ndarray) -> tuple[float, LawInfo]:
        mpc = self._mpc
        x0 = np.asarray(x, dtype=float).reshape(4, 1)
        if not np.all(np.isfinite(x0)):  # IPOPT would fail loudly (CasADi prints a warning)
            return 0.0, LawInfo(LawStatus.FAILED, self.horizon, np.inf)
        self._calls += 1
        if self._calls % self.history_limit == 0:
            mpc.reset_history()
        u0 = mpc.make_step(x0)
        stats = mpc.solver_stats
        if stats.get("success", False):
            f = float(self._objective(mpc.opt_x_num, mpc.opt_p_num))
            cost = f - float(self._q @ x0[:, 0] ** 2)
            return float(u0[0, 0]), LawInfo(LawStatus.OPTIMAL, self.horizon, cost)
        infeasible = stats.get("return_status") == "Infeasible_Problem_Detected"
        status = LawStatus.INFEASIBLE if infeasible else LawStatus.FAILED
        return 0.0, LawInfo(status, self.horizon, np.inf)


def _successor(model: Any, m: TrackingModel) -> Any:
    """``A x + B u + E v`` in ``model``'s symbols."""
    x = ca.vertcat(*(model.x[name] for name in STATE_NAMES))
    return ca.mtimes(ca.DM(m.A), x) + ca.DM(m.B) * model.u["u"] + ca.DM(m.E) * model.p["v"]


def _discrete_model(m: TrackingModel) -> Any:
    """The axis model ``m`` as a set-up do-mpc discrete model: states, the input ``u``, the
    uncertain parameter ``v`` (the target's acceleration) and the tvp ``terminal``."""
    model = do_mpc.model.Model("discrete")
    for name in STATE_NAMES:
        model.set_variable("_x", name)
    model.set_variable("_u", "u")
    model.set_variable("_p", "v")
    model.set_variable("_tvp", "terminal")
    x_next = _successor(model, m)
    for i, name in enumerate(STATE_NAMES):
        model.set_rhs(name, x_next[i])
    model.setup()
    return model


def _split_rows(
    problem: PursuitProblem,
) -> tuple[float, float, np.ndarray, np.ndarray, list[int], list[int]]:
    """The rows ``C x + D u <= c`` of ``problem``'s constraints sorted by what do-mpc can
    take: ``(u_lo, u_hi, lo, hi, state_rows, mixed_rows)``, the input bounds tightened by the
    pure input rows, box bounds ``lo <= x <= hi`` (4,) from the rows on one state, and the
    indices of the rows on several states and of those mixing state and input (nonlinear
    constraints)."""
    cons, input_bound = problem.constraints, problem.model.axis.input_bound
    u_lo, u_hi = -input_bound, input_bound
    lo = np.full(4, -np.inf)
    hi = np.full(4, np.inf)
    state_rows: list[int] = []
    mixed_rows: list[int] = []
    for i in range(cons.C.shape[0]):
        Ci, Di, ci = cons.C[i], float(cons.D[i]), float(cons.c[i])
        nz = np.flatnonzero(Ci)
        if Di == 0.0 and nz.size == 0:
            continue  # 0 <= c: nothing to say
        if Di != 0.0 and nz.size == 0:
            if Di > 0:
                u_hi = min(u_hi, ci / Di)
            else:
                u_lo = max(u_lo, ci / Di)
        elif Di != 0.0:
            mixed_rows.append(i)
        elif nz.size == 1:
            j = int(nz[0])
            if Ci[j] > 0:
                hi[j] = min(hi[j], ci / Ci[j])
            else:
                lo[j] = max(lo[j], ci / Ci[j])
        else:
            state_rows.append(i)
    return u_lo, u_hi, lo, hi, state_rows, mixed_rows


def _constrain(mpc: Any, problem: PursuitProblem, symbols: tuple[Any, Any, Any, Any]) -> None:
    """Set ``problem``'s constraints on ``mpc``: bounds where do-mpc takes them, the other
    rows as nonlinear constraints, and the terminal set; ``symbols`` are the model's ``(x, u,
    x_next, terminal)``."""
    x, u, x_next, terminal = symbols
    cons = problem.constraints
    # Input bounds, tightened by the pure input rows D u <= c.
    u_lo, u_hi, lo, hi, state_rows, mixed_rows = _split_rows(problem)
    mpc.bounds["lower", "_u", "u"] = u_lo
    mpc.bounds["upper", "_u", "u"] = u_hi
    for j, name in enumerate(STATE_NAMES):
        if np.isfinite(lo[j]):
            mpc.bounds["lower", "_x", name] = lo[j]
        if np.isfinite(hi[j]):
            mpc.bounds["upper", "_x", name] = hi[j]

    if mixed_rows:
        Cm = ca.DM(cons.C[mixed_rows])
        Dm = ca.DM(cons.D[mixed_rows])
        mpc.set_nl_cons(
            "mixed", ca.mtimes(Cm, x) + Dm * u, ub=np.asarray(cons.c[mixed_rows], dtype=float)
        )
    if state_rows:
        Cs = ca.DM(cons.C[state_rows])
        mpc.set_nl_cons(
            "state", ca.mtimes(Cs, x_next), ub=np.asarray(cons.c[state_rows], dtype=float)
        )
    # Terminal polytope on the successor of the last stage, switched on by the tvp.
    H, h = problem.terminal.polytope.H, problem.terminal.polytope.h
    term = terminal * (ca.mtimes(ca.DM(H), x_next) - ca.DM(h)) - (1 - terminal)
    mpc.set_nl_cons("terminal", term, ub=np.zeros(H.shape[0]))
